//! The learned models through the CLI: the main job (`mlnc` with no arguments) and
//! `mlnc perceive --model` on a real capture.

use crate::common;

use common::{TempDir, capture as data};
use std::process::Command;

/// One item of `--json`'s output: name, centroid and most probable class.
#[derive(Debug)]
struct Item {
    item: String,
    centroid: [f64; 3],
    class: String,
    probability: f64,
}

/// Reads the items of `perceive --model --json` (a flat format: one object per item, fields
/// in a fixed order), without a JSON dependency.
fn items(json: &str) -> Vec<Item> {
    let field = |s: &str, key: &str| -> String {
        let at = s.find(&format!("\"{key}\":")).expect(key) + key.len() + 3;
        let rest = &s[at..];
        let end = rest.find([',', '}']).unwrap();
        rest[..end].trim_matches('"').to_string()
    };
    json.split("{\"item\":")
        .skip(1)
        .map(|s| {
            let s = format!("\"item\":{s}");
            let c = s.find("\"centroid\":[").unwrap() + 12;
            let xyz: Vec<f64> = s[c..s[c..].find(']').unwrap() + c]
                .split(',')
                .map(|v| v.parse().unwrap())
                .collect();
            Item {
                item: field(&s, "item"),
                centroid: [xyz[0], xyz[1], xyz[2]],
                class: field(&s, "class"),
                probability: field(&s, "probability").parse().unwrap(),
            }
        })
        .collect()
}

/// The item whose centroid is nearest to `at` (metres, camera frame).
fn nearest(items: &[Item], at: [f64; 3]) -> &Item {
    let d = |i: &Item| (0..3).map(|k| (i.centroid[k] - at[k]).powi(2)).sum::<f64>();
    items
        .iter()
        .min_by(|a, b| d(a).total_cmp(&d(b)))
        .expect("some item")
}

#[test]
fn the_main_job_classifies_the_bundled_scene_and_draws_it() {
    let dir = TempDir::new("main-job");
    let run = |dir: &TempDir| {
        let out = Command::new(env!("CARGO_BIN_EXE_mlnc"))
            .current_dir(dir.path(""))
            .output()
            .expect("mlnc runs");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout).unwrap()
    };
    let first = run(&dir);
    assert!(
        first.contains("classified by the learned table model"),
        "{first}"
    );
    // One line per segment of the bundled scene, as many as its recording found.
    let index = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/models/data/index.tsv"
    ))
    .unwrap();
    let recorded: usize = index
        .lines()
        .find_map(|l| l.strip_prefix("table_000\t"))
        .and_then(|l| l.split('\t').nth(4))
        .expect("index.tsv lists table_000 with its segments")
        .parse()
        .unwrap();
    assert_eq!(
        first
            .lines()
            .filter(|l| l.trim_start().starts_with("item"))
            .count(),
        recorded,
        "{first}"
    );
    let png = std::fs::read(dir.path("out/scene.png")).expect("the main job writes out/scene.png");
    assert_eq!(&png[1..4], b"PNG");
    // Deterministic: the same output and picture again.
    assert_eq!(run(&dir), first);
    assert_eq!(std::fs::read(dir.path("out/scene.png")).unwrap(), png);
}

/// `perceive --model --json` on a real capture (the RoboSherlock breakfast counter): every
/// segment gets a class with a probability, and the same run gives the same bytes.
#[test]
fn a_real_capture_is_classified_deterministically() {
    let out = breakfast("table");
    assert!(out.ok(), "{out}");
    let items = items(&out.stdout);
    assert!(items.len() >= 6, "{out}");
    for i in &items {
        assert!((0.0..=1.0).contains(&i.probability), "{i:?}");
        assert!(!i.class.is_empty(), "{i:?}");
    }
    assert_eq!(breakfast("table").stdout, out.stdout);
}

/// The breakfast counter through `perceive`: a plate with a bowl on it (a spoon in the bowl),
/// a knife, a glass, a juice carton, a cereal box, the wall behind.
fn breakfast(model: &str) -> common::Run {
    let d = data("robosherlock_depth_1522249987296654516.png");
    let c = data("robosherlock_rgb_1522249987296654516.png");
    common::mlnc([
        "perceive".as_ref(),
        d.as_os_str(),
        "--rgb".as_ref(),
        c.as_os_str(),
        "--intrinsics".as_ref(),
        "525,525,319.75,239.75".as_ref(),
        "--model".as_ref(),
        model.as_ref(),
        "--json".as_ref(),
    ])
}

/// The breakfast counter's wall and the cabinet side rise at the counter's edge: the
/// recording's 2 cm margin inside the support plane's outline keeps them and the noise where
/// they meet the counter out of the evidence (without it, eight small segments lined the
/// wall's base, right of the cereal box, and tied the classes together), and the bowl on the
/// plate comes out as a bowl.
#[test]
fn the_breakfast_counter_wall_gives_no_segments_and_the_bowl_is_a_bowl() {
    let out = breakfast("table");
    assert!(out.ok(), "{out}");
    let items = items(&out.stdout);
    let at_wall_base = |i: &&Item| i.centroid[0] > 0.28 && i.centroid[1] < -0.17;
    assert_eq!(items.iter().filter(at_wall_base).count(), 0, "{out}");
    let bowl = nearest(&items, [0.02, 0.0, 1.05]);
    assert_eq!(bowl.class, "Bowl", "{bowl:?}\n{out}");
}

/// What issue 13 asks of the learned table model on a real capture: the plate under the bowl
/// is a plate and the bowl a bowl. (With clauses linking two items' classes, the plate came
/// out as a Bowl: it shows a rim and an annulus, as the simulator's bowls do when split in
/// two, and the linked `isAbove(a, b) ^ object(a, Bowl) ^ object(b, Bowl)` pulled it along.)
#[test]
fn the_breakfast_counter_plate_and_bowl_come_out_as_plate_and_bowl() {
    let out = breakfast("table");
    assert!(out.ok(), "{out}");
    let items = items(&out.stdout);
    // Where the plate and the bowl are in this capture (camera frame, metres): the bowl's
    // centroid sits above and behind the plate's rim centre.
    let plate = nearest(&items, [0.02, 0.05, 1.04]);
    let bowl = nearest(&items, [0.02, 0.0, 1.05]);
    assert_ne!(plate.item, bowl.item, "{out}");
    assert_eq!(plate.class, "Plate", "{plate:?}\n{out}");
    assert_eq!(bowl.class, "Bowl", "{bowl:?}\n{out}");
}

#[test]
fn an_unknown_model_names_the_models() {
    let out = common::mlnc(["perceive", "x.pcd", "--model", "tabl"]);
    assert!(!out.ok());
    assert!(out.stderr.contains("did you mean"), "{out}");
    assert!(out.stderr.contains("table, kitchen, study, all"), "{out}");
}
