//! `mlnc label`, `mlnc record` and `mlnc eval --captures` on labelled real captures: a few
//! scenes of `../shared/data/real/mosd-learn` copied into a temporary folder.

use crate::common::{TempDir, assert_error, mlnc};
use std::path::{Path, PathBuf};

fn mosd(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data/real/mosd-learn")
        .join(name)
}

/// A folder with the per-pixel captures `scenes` and a labels.tsv of their rows.
fn per_pixel_folder(tag: &str, scenes: &[&str]) -> TempDir {
    let dir = TempDir::new(tag);
    let table = std::fs::read_to_string(mosd("labels.tsv")).unwrap();
    let mut rows = vec![table.lines().next().unwrap().to_string()];
    for s in scenes {
        for ext in ["depth.png", "rgb.png", "labels.png"] {
            dir.copy(&mosd(&format!("{s}.{ext}")), &format!("{s}.{ext}"));
        }
        rows.extend(
            table
                .lines()
                .filter(|l| l.split('\t').next() == Some(s))
                .map(str::to_string),
        );
    }
    dir.write("labels.tsv", rows.join("\n") + "\n");
    dir
}

fn arg(p: &Path) -> String {
    p.display().to_string()
}

#[test]
fn label_writes_a_file_that_record_reads_back_once_filled_in() {
    let dir = TempDir::new("label");
    let depth = dir.copy(&mosd("learn0.depth.png"), "learn0.depth.png");
    dir.copy(&mosd("learn0.rgb.png"), "learn0.rgb.png");
    let r = mlnc(["label", &arg(&depth), "--samples", "200"]);
    assert!(r.ok(), "{r}");
    let labels = dir.path("learn0.labels.txt");
    let text = std::fs::read_to_string(&labels).unwrap();
    assert!(dir.path("learn0.segments.png").is_file(), "{r}");
    let items: Vec<&str> = text.lines().filter(|l| l.starts_with("item")).collect();
    assert!(!items.is_empty(), "{text}");
    assert!(
        items
            .iter()
            .all(|l| l.contains(" ?  // ") && l.contains(" points; the table model says ")),
        "{text}"
    );
    // Not filled in yet: record names the first line still without a class.
    let out = dir.path("out");
    let r = mlnc(["record", &arg(dir.path("").as_path()), "--out", &arg(&out)]);
    assert_error(&r, &arg(&labels));
    assert!(r.stderr.contains("has no class yet"), "{r}");
    // Filled in: item1 a Box, the rest a Tube.
    let filled: String = text
        .lines()
        .map(|l| {
            if l.starts_with("item1 ") {
                l.replacen(" ? ", " Box ", 1)
            } else {
                l.replacen(" ? ", " Tube ", 1)
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(&labels, filled).unwrap();
    let r = mlnc(["record", &arg(dir.path("").as_path()), "--out", &arg(&out)]);
    assert!(r.ok(), "{r}");
    let db = std::fs::read_to_string(out.join("learn0.db")).unwrap();
    assert!(db.starts_with("// evidence from "), "{db}");
    assert!(db.contains("object(item1, Box)\n"), "{db}");
    let others = db.lines().filter(|l| l.ends_with(", Other)")).count();
    assert_eq!(others, items.len() - 1, "{db}");
    assert!(
        std::fs::read_to_string(out.join("summary.md"))
            .unwrap()
            .contains("| Box | 1 | 1 | 1 |")
    );
    // A segmentation that no longer matches (item1's point count changed) is refused at
    // item1's line.
    let filled = std::fs::read_to_string(&labels).unwrap();
    let line = 1 + filled
        .lines()
        .position(|l| l.starts_with("item1 "))
        .unwrap();
    let item1 = filled.lines().nth(line - 1).unwrap();
    let count: usize = item1
        .split("// ")
        .nth(1)
        .and_then(|c| c.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap();
    let stale = filled.replacen(
        &format!("// {count} points"),
        &format!("// {} points", count + 1),
        1,
    );
    std::fs::write(&labels, stale).unwrap();
    let r = mlnc(["record", &arg(dir.path("").as_path()), "--out", &arg(&out)]);
    assert_error(
        &r,
        &format!("{}:{line}: item1 had {} points", arg(&labels), count + 1),
    );
}

#[test]
fn label_never_overwrites_a_labels_file() {
    let dir = TempDir::new("label-keep");
    let depth = dir.copy(&mosd("learn1.depth.png"), "learn1.depth.png");
    let mine = dir.write("learn1.labels.txt", "item1 Box\n");
    let r = mlnc(["label", &arg(&depth)]);
    assert_error(&r, &arg(&mine));
    assert!(r.stderr.contains("never overwrites"), "{r}");
    assert_eq!(std::fs::read_to_string(&mine).unwrap(), "item1 Box\n");
    assert!(!dir.path("learn1.segments.png").exists());
}

#[test]
fn record_writes_a_scene_per_capture_with_the_labelled_classes() {
    let dir = per_pixel_folder("record", &["learn0", "learn13"]);
    let out = dir.path("scenes");
    let r = mlnc(["record", &arg(dir.path("").as_path()), "--out", &arg(&out)]);
    assert!(r.ok(), "{r}");
    assert!(r.stderr.contains("recorded 2 scenes"), "{r}");
    for (scene, objects) in [("learn0", 2), ("learn13", 3)] {
        let db = std::fs::read_to_string(out.join(format!("{scene}.db"))).unwrap();
        assert!(db.starts_with("// evidence from "), "{db}");
        assert!(db.contains("scene(Table)\n"), "{db}");
        // Every object is a Box, matched by its own segment: as many Box items as objects.
        let boxes = db
            .lines()
            .filter(|l| l.starts_with("object(") && l.ends_with(", Box)"));
        assert_eq!(boxes.count(), objects, "{db}");
        assert!(
            db.lines()
                .filter(|l| l.starts_with("object("))
                .all(|l| l.ends_with(", Box)") || l.ends_with(", Other)")),
            "{db}"
        );
    }
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(summary.contains("| Box | 5 | 5 |"), "{summary}");
    // The same inputs give the same bytes, and a recording is replaced.
    let before = std::fs::read(out.join("learn0.db")).unwrap();
    let r = mlnc(["record", &arg(dir.path("").as_path()), "--out", &arg(&out)]);
    assert!(r.ok(), "{r}");
    assert_eq!(std::fs::read(out.join("learn0.db")).unwrap(), before);
}

#[test]
fn record_refuses_to_overwrite_a_file_that_is_not_a_recording() {
    let dir = per_pixel_folder("record-keep", &["learn0"]);
    let out = dir.path("scenes");
    std::fs::create_dir_all(&out).unwrap();
    let mine = out.join("learn0.db");
    std::fs::write(&mine, "// my hand-written scene\nisTall(item1)\n").unwrap();
    let r = mlnc(["record", &arg(dir.path("").as_path()), "--out", &arg(&out)]);
    assert_error(&r, &arg(&mine));
    assert!(r.stderr.contains("is not a recording"), "{r}");
    assert!(
        std::fs::read_to_string(&mine)
            .unwrap()
            .starts_with("// my hand-written")
    );
    assert!(!out.join("summary.md").exists(), "nothing is written");
}

#[test]
fn a_typo_in_a_class_is_an_error_at_its_line() {
    let dir = per_pixel_folder("typo", &["learn0"]);
    let table = std::fs::read_to_string(dir.path("labels.tsv")).unwrap();
    let tsv = dir.write(
        "labels.tsv",
        table
            .replacen("\tBox\t", "\tBoxx\t", 2)
            .replacen("\tBoxx\t", "\tBox\t", 1),
    );
    let r = mlnc([
        "record",
        &arg(dir.path("").as_path()),
        "--out",
        &arg(&dir.path("o")),
    ]);
    assert_error(&r, &format!("{}:3: `Boxx` is no class", arg(&tsv)));
}

#[test]
fn eval_with_the_shipped_model_reports_per_class() {
    let dir = per_pixel_folder("eval", &["learn0", "learn30"]);
    let r = mlnc([
        "eval",
        "--captures",
        &arg(dir.path("").as_path()),
        "--model",
        "table",
    ]);
    assert!(r.ok(), "{r}");
    let md = &r.stdout;
    assert!(md.contains("2 captures"), "{md}");
    assert!(
        md.contains("| class | objects | right | recall | precision |"),
        "{md}"
    );
    // learn0: 2 boxes; learn30: 2 boxes (one the grey cuboid) and a tube.
    assert!(md.contains("\n| Box | 3 | "), "{md}");
    assert!(md.contains("Objects of no class: 1 in all"), "{md}");
    // Both captures are among the scenes the shipped model learned from.
    assert!(md.contains("2 of the 2 captures share a name"), "{md}");
    for system in ["MLN (table model)", "Most frequent class", "Naive Bayes"] {
        assert!(md.contains(&format!("## {system}")), "{md}");
    }
    let r = mlnc(["eval", "--captures", &arg(dir.path("").as_path()), "--json"]);
    assert!(r.ok(), "{r}");
    assert!(r.stdout.contains("\"balanced_accuracy\""), "{}", r.stdout);
    // --out: the report as printed, and a confusion picture per system.
    let out = dir.path("report");
    let r = mlnc([
        "eval",
        "--captures",
        &arg(dir.path("").as_path()),
        "--out",
        &arg(&out),
    ]);
    assert!(r.ok(), "{r}");
    assert_eq!(
        std::fs::read_to_string(out.join("report.md")).unwrap(),
        r.stdout
    );
    for stem in [
        "confusion-mln-table-model",
        "confusion-most-frequent-class",
        "confusion-naive-bayes",
    ] {
        let png = std::fs::read(out.join(format!("{stem}.png"))).unwrap();
        assert!(png.starts_with(b"\x89PNG"), "{stem}");
        let svg = std::fs::read_to_string(out.join(format!("{stem}.svg"))).unwrap();
        // Rows name the truths: the boxes, and the tube as `Other` (no class).
        assert!(
            svg.contains("\nBox\n") && svg.contains("\nOther\n"),
            "{stem}: {svg}"
        );
    }
}
