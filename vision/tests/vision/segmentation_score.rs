//! Segmentation quality on the mOSD captures with ground truth: the share of ground-truth
//! objects that some segment matches with IoU >= 0.5 (Open3D's plane + DBSCAN scores 0.50).

use crate::common;

use common::capture;
use vision::eval::score;
use vision::segment::Method;
use vision::{PerceiveParams, perceive, read_pcd};

const FILES: [&str; 4] = [
    "osd_test0.pcd",
    "osd_test36.pcd",
    "osd_test43.pcd",
    "osd_test55.pcd",
];

fn run(method: Method) -> (usize, usize, Vec<String>) {
    let mut params = PerceiveParams::default();
    params.segment.method = method;
    let (mut m, mut t) = (0, 0);
    let mut lines = Vec::new();
    for f in FILES {
        let c = read_pcd(capture(f)).unwrap();
        let p = perceive(&c, &params).unwrap();
        let s = score(c.labels.as_ref().unwrap(), &p.segmentation.point_labels);
        lines.push(format!("{f}: {}/{} {:?}", s.matched, s.objects, s.best_iou));
        m += s.matched;
        t += s.objects;
    }
    (m, t, lines)
}

#[test]
fn region_growing_reaches_the_target() {
    let (m, t, lines) = run(Method::RegionGrowing);
    for l in &lines {
        println!("{l}");
    }
    assert_eq!(t, 26, "2 + 3 + 7 + 14 ground-truth objects");
    let share = m as f64 / t as f64;
    // Measured: 25/26 (0.96); the target is 0.85.
    assert!(share >= 0.85, "matched {m}/{t} = {share:.2}: {lines:#?}");
    assert!(
        m >= 25,
        "regression: measured 25/26, got {m}/{t}: {lines:#?}"
    );
}

#[test]
fn euclidean_baseline_merges_touching_objects() {
    let (m, t, lines) = run(Method::Euclidean);
    for l in &lines {
        println!("{l}");
    }
    // The baseline, like Open3D's DBSCAN, merges touching objects.
    assert!(
        m < 23,
        "baseline {m}/{t} should stay below the target: {lines:#?}"
    );
}
