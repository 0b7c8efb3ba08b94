//! `mlnc eval` end to end on a few recorded scenes: the report's tables, the same seed giving
//! the same bytes, the pictures, the ablation, and the errors users meet.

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
isLeftTo(item, item)
isRightTo(item, item)
isAbove(item, item)
scene(context)
object(item, kind!)
0 object(?c, +?o)
0 hasCylinder(?c) ^ object(?c, +?o)
0 hasCircle(?c) ^ object(?c, +?o)
0 hasPlane(?c) ^ object(?c, +?o)
0 scene(+?s) ^ object(?c, +?o)
0 isAbove(?a, ?b) ^ object(?a, +?x) ^ object(?b, +?y)
";

#[test]
fn a_report_is_reproducible_and_has_its_tables_and_pictures() {
    let dir = TempDir::new("eval-report");
    let model = dir.write("shapes.mln", SHAPES);
    let out = dir.path("report");
    let args = |out: Option<&str>| {
        let mut a = vec![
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
        ];
        if let Some(o) = out {
            a.extend(["--out".to_string(), o.to_string()]);
        }
        a
    };
    let first = mlnc(args(Some(out.to_str().unwrap())));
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
    let second = mlnc(args(None));
    assert_eq!(first.stdout, second.stdout, "same seed, same bytes");
    for f in [
        "confusion-mln.svg",
        "confusion-naive-bayes.svg",
        "learning-curve.svg",
        "report.json",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert_eq!(md, first.stdout);
    let svg = std::fs::read_to_string(out.join("confusion-mln.svg")).unwrap();
    assert!(svg.contains("Pot") && svg.starts_with("<svg"), "{svg}");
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
        &run(&["-q", "object", "--learn", "structure"]),
        "--learn structure is not available yet",
    );
    assert_error(&run(&["-q", "object", "--out", m]), "--out");
}
