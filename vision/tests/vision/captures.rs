//! Every shared capture: reads with the README's layout, finds the support plane where there
//! is one, finds the README's number of objects +-2, never panics.

use crate::common;

use common::{all_pcds, capture};
use vision::{PerceiveParams, perceive, read_pcd};

/// (file, points, NaN points, organised, has colour)
const LAYOUT: &[(&str, usize, usize, bool, bool)] = &[
    ("colored_cloud.pcd", 1000, 0, false, true),
    ("milk.pcd", 13704, 0, false, false),
    (
        "milk_cartoon_all_small_clorox.pcd",
        307200,
        65793,
        true,
        true,
    ),
    ("osd_test0.pcd", 307200, 118002, true, true),
    ("osd_test36.pcd", 307200, 133336, true, true),
    ("osd_test43.pcd", 170986, 0, false, true),
    ("osd_test55.pcd", 307200, 132022, true, true),
    ("table_scene_lms400_downsampled.pcd", 41049, 0, false, false),
    (
        "table_scene_mug_stereo_textured.pcd",
        307200,
        97920,
        true,
        true,
    ),
    (
        "table_scene_mug_stereo_textured_rgbfloat.pcd",
        307200,
        97920,
        true,
        true,
    ),
];

#[test]
fn every_capture_reads_with_its_layout() {
    let files = all_pcds();
    assert_eq!(
        files.len(),
        LAYOUT.len(),
        "README lists {} captures",
        LAYOUT.len()
    );
    for &(name, n, nan, org, rgb) in LAYOUT {
        let c = read_pcd(capture(name)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(c.len(), n, "{name}");
        assert_eq!(c.len() - c.valid_count(), nan, "{name}: NaN points");
        assert_eq!(c.is_organized(), org, "{name}");
        assert_eq!(c.colors.is_some(), rgb, "{name}");
    }
}

#[test]
fn packed_float_and_u32_colours_agree() {
    let a = read_pcd(capture("table_scene_mug_stereo_textured.pcd")).unwrap();
    let b = read_pcd(capture("table_scene_mug_stereo_textured_rgbfloat.pcd")).unwrap();
    assert_eq!(a.colors, b.colors, "low 24 bits only");
    assert_eq!(a.points.len(), b.points.len());
    let same = a
        .points
        .iter()
        .zip(&b.points)
        .all(|(p, q)| p == q || (p[0].is_nan() && q[0].is_nan()));
    assert!(same);
}

#[test]
fn colored_cloud_has_normals_and_lms400_skips_extra_fields() {
    let c = read_pcd(capture("colored_cloud.pcd")).unwrap();
    let n = c.normals.as_ref().expect("normal_* fields");
    assert!(
        n.iter()
            .all(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2] - 1.0).abs() < 1e-3)
    );
    let l = read_pcd(capture("table_scene_lms400_downsampled.pcd")).unwrap();
    assert!(
        l.points.iter().all(|p| p[2] < -1.0 && p[2] > -1.93),
        "z of the laser scan"
    );
}

/// (file, objects per README, has a table or floor facing camera-up)
const SCENES: &[(&str, usize, bool)] = &[
    ("milk_cartoon_all_small_clorox.pcd", 4, true),
    ("osd_test0.pcd", 2, true),
    ("osd_test36.pcd", 3, true),
    ("osd_test43.pcd", 7, true),
    ("osd_test55.pcd", 14, true),
    ("table_scene_mug_stereo_textured.pcd", 1, true),
    ("table_scene_mug_stereo_textured_rgbfloat.pcd", 1, true),
    ("milk.pcd", 1, false),
];

#[test]
fn scenes_have_their_plane_and_object_count() {
    let params = PerceiveParams::default();
    for &(name, objects, table) in SCENES {
        let c = read_pcd(capture(name)).unwrap();
        let p = perceive(&c, &params).unwrap_or_else(|e| panic!("{name}: {e}"));
        let seg = &p.segmentation;
        let n = seg.plane.plane.normal;
        if table {
            // Camera frame: y points down, so an upward table normal has a negative y.
            assert!(n.y < -0.6, "{name}: plane normal {n:?} is not camera-up");
            let share = seg.plane.inliers.len() as f64 / c.valid_count() as f64;
            assert!(
                share > 0.25,
                "{name}: plane holds only {share:.2} of the points"
            );
        }
        let k = seg.segments.len();
        assert!(
            k + 2 >= objects && k <= objects + 2,
            "{name}: {k} segments for {objects} objects"
        );
        // Labels: 0 none, 1 plane, 2.. items.
        assert_eq!(seg.point_labels.len(), c.len());
        assert!(seg.point_labels.iter().all(|&l| (l as usize) < k + 2));
    }
}

#[test]
fn no_capture_panics_and_laser_scan_has_no_relations_grid() {
    let params = PerceiveParams::default();
    for f in all_pcds() {
        let c = read_pcd(&f).unwrap();
        let r = perceive(&c, &params);
        if let Ok(p) = &r {
            let db = p.evidence(Some("table")).to_db("x");
            assert!(db.contains("scene(table)"));
            let img = p.render(&c);
            assert_eq!(img.rgb.len(), img.width * img.height * 3);
        }
        if f.ends_with("table_scene_lms400_downsampled.pcd") {
            let p = r.expect("the laser scan has planes");
            assert!(p.relations.is_err(), "z < 0: no camera grid");
        }
    }
}

#[test]
fn robosherlock_depth_png_becomes_an_organised_cloud() {
    use vision::depth::{Intrinsics, depth_to_cloud, read_png};
    let d = read_png(capture("robosherlock_depth_1522249987296654516.png")).unwrap();
    let rgb = read_png(capture("robosherlock_rgb_1522249987296654516.png")).unwrap();
    assert_eq!((d.width, d.height, d.channels, d.bits), (640, 480, 1, 16));
    let intr = Intrinsics {
        cx: 319.75,
        cy: 239.75,
        ..Intrinsics::default()
    };
    let c = depth_to_cloud(&d, Some(&rgb), &intr, 1000.0).unwrap();
    assert!(c.is_organized());
    assert_eq!(c.len() - c.valid_count(), 58104, "0 = invalid depth");
    let p = perceive(&c, &PerceiveParams::default()).unwrap();
    assert!(
        p.segmentation.plane.plane.normal.y < -0.5,
        "counter top faces up"
    );
    let k = p.segmentation.segments.len();
    assert!(
        (3..=9).contains(&k),
        "{k} segments for 7 objects (a glass is mostly missing)"
    );
}

#[test]
fn perceive_is_deterministic() {
    let c = read_pcd(capture("osd_test36.pcd")).unwrap();
    let params = PerceiveParams::default();
    let a = perceive(&c, &params).unwrap();
    let b = perceive(&c, &params).unwrap();
    assert_eq!(a.segmentation.point_labels, b.segmentation.point_labels);
    assert_eq!(a.evidence(None).to_db("x"), b.evidence(None).to_db("x"));
}

#[test]
fn labelled_cloud_round_trips() {
    use vision::pcd::{PcdFormat, parse_pcd, pcd_bytes};
    let c = read_pcd(capture("osd_test0.pcd")).unwrap();
    let p = perceive(&c, &PerceiveParams::default()).unwrap();
    let lc = p.labelled_cloud(&c);
    let back = parse_pcd(&pcd_bytes(&lc, PcdFormat::Binary), "labels.pcd").unwrap();
    assert_eq!(back.labels, lc.labels);
    assert_eq!(back.colors, c.colors);
    assert_eq!((back.width, back.height), (640, 480));
}
