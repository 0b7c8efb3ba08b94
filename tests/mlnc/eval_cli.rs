//! `mlnc eval` end to end on a few recorded scenes: the report's tables, the same seed giving
//! the same bytes (report and pictures), the pictures' formats and sizes, structure learning
//! beside the given formulas, the ablation, and the errors users meet.

use crate::common;

use common::{TempDir, assert_error, mlnc};
use std::path::PathBuf;

fn data(rel: &str) -> String {
    let p: PathBuf = [env!("CARGO_MANIFEST_DIR"), "models/data", rel]
        .iter()
        .collect();
    p.display().to_string()
}

/// Six scenes, two per context: small enough for seconds.
fn scenes() -> String {
    [
        "table_000",
        "table_001",
        "kitchen_000",
        "kitchen_001",
        "study_000",
        "study_001",
    ]
    .iter()
    .map(|s| data(&format!("scenes/{s}.db")))
    .collect::<Vec<_>>()
    .join(",")
}

const SHAPES: &str =
    "kind = {Plate, Bowl, Cup, Glass, Fork, Knife, Spoon, Pot, Pan, Spatula, Pen, Book, Box, Other}
context = {Table, Kitchen, Study}
hasCylinder(item)
hasCircle(item)
hasSphere(item)
hasPlane(item)
hasRightAngle(item)
isOpen(item)
isLeftTo(item, item)
isRightTo(item, item)
isAbove(item, item)
isLong(item)
isLarge(item)
isTall(item)
isWide(item)
isVeryTall(item)
isThin(item)
isNarrow(item)
samePart(item, item)
scene(context)
object(item, kind!)
0 object(?c, +?o)
0 hasCylinder(?c) ^ object(?c, +?o)
0 hasCircle(?c) ^ object(?c, +?o)
0 hasPlane(?c) ^ object(?c, +?o)
0 scene(+?s) ^ object(?c, +?o)
0 isAbove(?a, ?b) ^ object(?a, +?x) ^ object(?b, +?y)
";

/// The `(width, height)` of a PNG (its IHDR chunk), checking the signature.
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert!(bytes.len() > 33, "too short for a PNG");
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR");
    let be = |o: usize| u32::from_be_bytes(bytes[o..o + 4].try_into().unwrap());
    (be(16), be(20))
}

/// The `width` and `height` attributes of an SVG's root element.
fn svg_size(svg: &str) -> (u32, u32) {
    let attr = |name: &str| -> u32 {
        let at = svg.find(&format!(" {name}=\"")).unwrap() + name.len() + 3;
        svg[at..].split('"').next().unwrap().parse().unwrap()
    };
    assert!(svg.starts_with("<svg"), "{svg}");
    (attr("width"), attr("height"))
}

/// Every picture of `out` (`<stem>.svg` and `<stem>.png`): drawn, both formats of one size,
/// a sane size, and the text the SVG must carry.
fn check_pictures(out: &std::path::Path, stems: &[(&str, &[&str])]) {
    for (stem, texts) in stems {
        let svg = std::fs::read_to_string(out.join(format!("{stem}.svg"))).unwrap();
        let png = std::fs::read(out.join(format!("{stem}.png"))).unwrap();
        let (w, h) = svg_size(&svg);
        assert_eq!(png_size(&png), (w, h), "{stem}: the PNG is the SVG's size");
        assert!(
            (200..=2000).contains(&w) && (200..=2000).contains(&h),
            "{stem}: {w}x{h}"
        );
        // A blank picture compresses to almost nothing.
        assert!(png.len() > 2000, "{stem}: {} bytes", png.len());
        for t in *texts {
            assert!(svg.contains(t), "{stem}: {t}");
        }
    }
}

#[test]
fn a_report_is_reproducible_and_has_its_tables_and_pictures() {
    let dir = TempDir::new("eval-report");
    let model = dir.write("shapes.mln", SHAPES);
    let args = |out: &str| {
        vec![
            "eval".to_string(),
            "-i".into(),
            model.display().to_string(),
            "-t".into(),
            scenes(),
            "-q".into(),
            "object".into(),
            "--folds".into(),
            "3".into(),
            "--baseline".into(),
            "naive-bayes".into(),
            "--learning-curve".into(),
            "0.5".into(),
            "--seed".into(),
            "4".into(),
            // Seconds, not a minute: `cll` would sample (isAbove links two items).
            "--objective".into(),
            "bpll".into(),
            "--out".into(),
            dir.path(out).display().to_string(),
        ]
    };
    let first = mlnc(args("report"));
    assert!(first.ok(), "{first}");
    for needle in [
        "| MLN |",
        "| Naive Bayes |",
        "## MLN: confusion matrix",
        "## Learning curve",
        "- fold 3: 4 train, 2 test:",
    ] {
        assert!(first.stdout.contains(needle), "{needle}\n{first}");
    }
    assert!(
        first
            .stderr
            .contains("fold 1 (training fraction 1.00) took"),
        "{first}"
    );
    let second = mlnc(args("again"));
    assert_eq!(first.stdout, second.stdout, "same seed, same bytes");
    let (out, again) = (dir.path("report"), dir.path("again"));
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert_eq!(md, first.stdout);
    assert!(out.join("report.json").is_file());
    check_pictures(
        &out,
        &[
            ("confusion-mln", &["MLN: rows truth", "\nPot\n", "\n2\n"]),
            ("confusion-naive-bayes", &["Naive Bayes: rows truth"]),
            (
                "learning-curve",
                &[
                    "Learning curve",
                    "fraction of the training scenes",
                    "\nMLN\n",
                    "\nNaive Bayes\n",
                ],
            ),
        ],
    );
    for f in [
        "confusion-mln.svg",
        "confusion-mln.png",
        "confusion-naive-bayes.png",
        "learning-curve.svg",
        "learning-curve.png",
    ] {
        let (a, b) = (std::fs::read(out.join(f)), std::fs::read(again.join(f)));
        assert!(
            a.unwrap() == b.unwrap(),
            "{f}: same seed, same picture bytes"
        );
    }
}

#[test]
fn a_learned_structure_is_evaluated_beside_the_given_formulas() {
    let dir = TempDir::new("eval-structure");
    let model = dir.write("shapes.mln", SHAPES);
    let out = dir.path("report");
    let r = mlnc([
        "eval",
        "-i",
        model.to_str().unwrap(),
        "-t",
        &scenes(),
        "-q",
        "object",
        "--folds",
        "3",
        "--learn",
        "structure",
        "--beam",
        "1",
        "--max-len",
        "2",
        "--max-clauses",
        "2",
        "--objective",
        "bpll",
        "--baseline",
        "naive-bayes",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(r.ok(), "{r}");
    for needle in [
        "| MLN |",
        "| MLN learned |",
        "| Naive Bayes |",
        "## MLN learned: confusion matrix",
        "## Learned structure per fold",
        "- fold 3: ",
        "  - `object(",
    ] {
        assert!(r.stdout.contains(needle), "{needle}\n{r}");
    }
    check_pictures(
        &out,
        &[("confusion-mln-learned", &["MLN learned: rows truth"])],
    );
    let json = std::fs::read_to_string(out.join("report.json")).unwrap();
    assert!(
        json.contains("\"learned\":[{\"clauses\":[\"object("),
        "{json}"
    );
    assert!(json.contains("\"name\":\"MLN learned\""), "{json}");
}

#[test]
fn the_ablation_drops_formulas_and_evidence_and_json_is_for_machines() {
    let dir = TempDir::new("eval-ablation");
    let model = dir.write("shapes.mln", SHAPES);
    let r = mlnc([
        "eval",
        "-i",
        model.to_str().unwrap(),
        "-t",
        &scenes(),
        "-q",
        "object",
        "--monte-carlo",
        "2",
        "--train-fraction",
        "0.5",
        "--without",
        "isAbove,isLeftTo",
        "--json",
    ]);
    assert!(r.ok(), "{r}");
    assert!(r.stdout.starts_with("{\"query\":\"object\""), "{r}");
    assert!(
        r.stdout.contains("\"without\":[\"isAbove\",\"isLeftTo\"]"),
        "{r}"
    );
    assert!(
        r.stdout.contains("\"kind\":\"monte-carlo\",\"runs\":2"),
        "{r}"
    );
}

#[test]
fn bad_queries_predicates_and_splits_are_clear_errors() {
    let dir = TempDir::new("eval-errors");
    let model = dir.write("shapes.mln", SHAPES);
    let m = model.to_str().unwrap();
    let s = scenes();
    let run = |extra: &[&str]| {
        let mut a = vec!["eval", "-i", m, "-t", &s];
        a.extend_from_slice(extra);
        mlnc(a)
    };
    assert_error(
        &run(&["-q", "hasPlane"]),
        "the query `hasPlane` has no `!` argument",
    );
    assert_error(
        &run(&["-q", "object", "--without", "isBelow"]),
        "--without: no predicate `isBelow`",
    );
    assert_error(
        &run(&["-q", "object", "--folds", "7"]),
        "cannot make 7 folds of 6 scene(s)",
    );
    assert_error(
        &run(&["-q", "object", "--beam", "2"]),
        "--beam needs --learn structure",
    );
    assert_error(
        &run(&["-q", "object", "--learn", "structure", "--beam", "0"]),
        "invalid value '0' for '--beam <N>': 0 would do nothing; give at least 1",
    );
    assert_error(&run(&["-q", "object", "--out", m]), "--out");
    assert_error(
        &run(&["-q", "object", "--samples", "0"]),
        "--samples must be at least 1",
    );
    assert_error(
        &run(&["-q", "object", "--prior-stdev", "0"]),
        "invalid value '0' for '--prior-stdev <X>': 0 is not above 0",
    );
}

#[test]
fn the_objective_and_the_prior_reach_the_weight_learner() {
    let dir = TempDir::new("eval-objective");
    let model = dir.write("shapes.mln", SHAPES);
    let s = scenes();
    let run = |extra: &[&str]| {
        let mut a = vec![
            "eval",
            "-i",
            model.to_str().unwrap(),
            "-t",
            &s,
            "-q",
            "object",
            "--folds",
            "3",
        ];
        a.extend_from_slice(extra);
        let r = mlnc(a);
        assert!(r.ok(), "{r}");
        r.stdout
    };
    let dbpll = run(&["--objective", "dbpll"]);
    assert!(dbpll.contains("| MLN |"), "{dbpll}");
    assert_eq!(
        dbpll,
        run(&["--objective", "dbpll"]),
        "same seed, same bytes"
    );
    let bpll = run(&["--objective", "bpll"]);
    assert_ne!(
        dbpll, bpll,
        "the discriminative objective learns other weights"
    );
    // A prior this narrow keeps every weight at 0: every class is as likely, so the
    // report changes.
    let narrow = run(&["--objective", "dbpll", "--prior-stdev", "0.000001"]);
    assert_ne!(dbpll, narrow);
}
