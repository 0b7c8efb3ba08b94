//! `mlnc perceive` end to end on the shared captures.

use crate::common;

use common::{Run, TempDir, capture as data};
use std::ffi::OsStr;

/// `mlnc perceive ARGS`.
fn perceive(args: &[&OsStr]) -> Run {
    common::mlnc(std::iter::once(OsStr::new("perceive")).chain(args.iter().copied()))
}

#[test]
fn writes_evidence_picture_and_labels() {
    let dir = TempDir::new("perceive-outputs");
    let (db, png, labels) = (dir.path("s36.db"), dir.path("s36.png"), dir.path("s36.pcd"));
    let cap = data("osd_test36.pcd");
    let out = perceive(&[
        cap.as_os_str(),
        "--scene".as_ref(),
        "table".as_ref(),
        "-o".as_ref(),
        db.as_os_str(),
        "--png".as_ref(),
        png.as_os_str(),
        "--labels".as_ref(),
        labels.as_os_str(),
    ]);
    let stdout = &out.stdout;
    assert!(out.ok(), "{out}");
    assert!(stdout.contains("3 segments"), "{stdout}");
    assert!(stdout.contains("timings ms: read"), "{stdout}");
    let text = std::fs::read_to_string(&db).unwrap();
    assert!(text.lines().any(|l| l == "scene(table)"), "{text}");
    // Three upright cylindrical containers: each shows a circle from above.
    for k in 1..=3 {
        assert!(text.contains(&format!("hasCircle(item{k})")), "{text}");
    }
    assert!(!text.contains("item4"), "{text}");
    assert!(
        text.contains("isLeftTo(item1, item3)") && text.contains("isRightTo(item3, item1)"),
        "{text}"
    );
    let img = std::fs::read(&png).unwrap();
    assert_eq!(&img[1..4], b"PNG");
    let back = vision::read_pcd(&labels).unwrap();
    let l = back.labels.expect("label field");
    assert_eq!(l.len(), 307200);
    assert!(l.iter().all(|&v| v <= 4));
    assert!(l.contains(&1) && l.contains(&4));
}

#[test]
fn evidence_goes_to_stdout_without_output_file() {
    let cap = data("table_scene_mug_stereo_textured.pcd");
    let out = perceive(&[cap.as_os_str()]);
    assert!(out.ok());
    let stdout = &out.stdout;
    assert!(stdout.starts_with("// evidence from"), "{stdout}");
    assert!(stdout.contains("hasCylinder(item1)"), "the mug: {stdout}");
    assert!(out.stderr.contains("segments"), "{out}");
}

#[test]
fn depth_png_with_colour_and_intrinsics() {
    let d = data("robosherlock_depth_1522249987296654516.png");
    let c = data("robosherlock_rgb_1522249987296654516.png");
    let dir = TempDir::new("perceive-depth");
    let png = dir.path("robo.png");
    let out = perceive(&[
        d.as_os_str(),
        "--rgb".as_ref(),
        c.as_os_str(),
        "--intrinsics".as_ref(),
        "525,525,319.75,239.75".as_ref(),
        "--png".as_ref(),
        png.as_os_str(),
        "-o".as_ref(),
        dir.path("robo.db").as_os_str(),
    ]);
    assert!(out.ok(), "{out}");
    assert!(png.exists());
}

#[test]
fn bad_input_is_a_clear_error() {
    let out = perceive(&["/nonexistent/x.pcd".as_ref()]);
    assert!(!out.ok());
    let e = &out.stderr;
    assert!(e.contains("/nonexistent/x.pcd"), "{e}");
    // A truncated copy of a real capture.
    let bytes = std::fs::read(data("colored_cloud.pcd")).unwrap();
    let dir = TempDir::new("perceive-bad");
    let cut = dir.write("cut.pcd", &bytes[..bytes.len() / 2]);
    let out = perceive(&[cut.as_os_str()]);
    assert!(!out.ok());
    let e = &out.stderr;
    assert!(e.contains("cut.pcd: point "), "{e}");
    // All NaN.
    let nan = dir.path("nan.pcd");
    let mut b =
        b"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA ascii\n".to_vec();
    b.extend_from_slice(b"nan nan nan\nnan nan nan\nnan nan nan\n");
    std::fs::write(&nan, b).unwrap();
    let out = perceive(&[nan.as_os_str()]);
    assert!(!out.ok());
    let e = &out.stderr;
    assert!(
        e.contains("nan.pcd: all 3 points are NaN or infinite"),
        "{e}"
    );
    // A bad scene name.
    let out = perceive(&[
        data("milk.pcd").as_os_str(),
        "--scene".as_ref(),
        "a b".as_ref(),
    ]);
    assert!(!out.ok());
}

#[test]
fn outputs_never_overwrite_the_capture_or_each_other() {
    // A copy of a capture, so that a failure of the guard could not touch shared data.
    let dir = TempDir::new("perceive-guard");
    let capture = dir.copy(&data("milk.pcd"), "guard.pcd");
    let before = std::fs::read(&capture).unwrap();
    let same = capture.parent().unwrap().join(".").join("guard.pcd");
    let out = perceive(&[capture.as_os_str(), "--labels".as_ref(), same.as_os_str()]);
    assert!(!out.ok());
    let e = &out.stderr;
    assert!(
        e.contains("--labels") && e.contains("is the capture"),
        "{e}"
    );
    assert_eq!(std::fs::read(&capture).unwrap(), before);
    let both = dir.path("guard.out");
    let out = perceive(&[
        capture.as_os_str(),
        "-o".as_ref(),
        both.as_os_str(),
        "--png".as_ref(),
        both.as_os_str(),
    ]);
    assert!(!out.ok());
    let e = &out.stderr;
    assert!(e.contains("--png and -o are the same file"), "{e}");
    assert!(!both.exists());
}

#[test]
fn errors_in_the_one_style() {
    common::assert_error(
        &perceive(&["/nonexistent/x.pcd".as_ref()]),
        "/nonexistent/x.pcd: ",
    );
    let milk = data("milk.pcd");
    common::assert_error(
        &perceive(&[milk.as_os_str(), "--scene".as_ref(), "a b".as_ref()]),
        "--scene `a b` is not a constant",
    );
    common::assert_error(
        &perceive(&[milk.as_os_str(), "--intrinsics".as_ref(), "1,2".as_ref()]),
        "--intrinsics `1,2`",
    );
}

#[test]
fn dashed_values_and_misspelt_flags_are_reported_as_typed() {
    let milk = data("milk.pcd");
    // A negative focal length is judged as the value of --intrinsics.
    common::assert_error(
        &perceive(&[
            milk.as_os_str(),
            "--intrinsics".as_ref(),
            "-525,525,319.5,239.5".as_ref(),
        ]),
        "--intrinsics `-525,525,319.5,239.5`: expected four numbers",
    );
    let r = perceive(&[milk.as_os_str(), "-output".as_ref(), "x.db".as_ref()]);
    common::assert_error(&r, "unexpected argument '-output' found");
    assert!(
        r.stderr.contains("similar argument exists: '--output'"),
        "{r}"
    );
}

#[test]
fn no_segments_says_why_and_what_to_try() {
    let dir = TempDir::new("perceive-empty");
    let db = dir.path("milk.db");
    // The lone carton: the plane found is its face, with nothing above it.
    let out = perceive(&[data("milk.pcd").as_os_str(), "-o".as_ref(), db.as_os_str()]);
    assert!(out.ok(), "{out}");
    common::assert_warning(
        &out,
        "milk.pcd: no segments: the support plane has 8027 inliers",
    );
    common::assert_warning(
        &out,
        "smaller than a table top, and no point lies 1.5 to 100 cm above it",
    );
    common::assert_warning(&out, "use a capture that shows more of the table");
    // A capture with objects says nothing of the kind.
    let out = perceive(&[data("table_scene_mug_stereo_textured.pcd").as_os_str()]);
    assert!(out.ok() && !out.stderr.contains("warning"), "{out}");
}
