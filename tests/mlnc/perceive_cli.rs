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

/// `--edge-margin` keeps candidates inside the support plane's outline: on the breakfast
/// counter (recording-like settings that keep small segments) it drops the wall rising at the
/// counter's back edge and the small segments along its base, and keeps every segment of a
/// thousand points or more that is not the wall (plate, bowl, carton, box, cabinet side).
#[test]
fn an_edge_margin_drops_the_wall_at_the_tables_edge() {
    let d = data("robosherlock_depth_1522249987296654516.png");
    let c = data("robosherlock_rgb_1522249987296654516.png");
    let segments = |margin: &str| -> Vec<usize> {
        let out = perceive(&[
            d.as_os_str(),
            "--rgb".as_ref(),
            c.as_os_str(),
            "--intrinsics".as_ref(),
            "525,525,319.75,239.75".as_ref(),
            "--plane-threshold".as_ref(),
            "0.005".as_ref(),
            "--min-height".as_ref(),
            "0.007".as_ref(),
            "--min-segment".as_ref(),
            "60".as_ref(),
            "--edge-margin".as_ref(),
            margin.as_ref(),
        ]);
        assert!(out.ok(), "{out}");
        // The summary lists each segment as `itemN  <points> points at ...`.
        out.stderr
            .lines()
            .filter_map(|l| l.trim_start().strip_prefix("item"))
            .filter_map(|l| l.split_whitespace().nth(1)?.parse().ok())
            .collect()
    };
    let (all, inside) = (segments("0"), segments("0.02"));
    assert!(all.len() >= inside.len() + 5, "{all:?} vs {inside:?}");
    let large = |v: &[usize]| v.iter().filter(|&&n| n >= 1000).count();
    // The wall is the one large segment that goes.
    assert_eq!(large(&inside), large(&all) - 1, "{all:?} vs {inside:?}");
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

/// `perceive ARGS` from strings.
fn perceive_str(args: &[&str]) -> Run {
    let args: Vec<&OsStr> = args.iter().map(OsStr::new).collect();
    perceive(&args)
}

#[test]
fn declarations_cover_what_perceive_writes() {
    let decl = perceive_str(&["--print-declarations"]);
    assert!(decl.ok(), "{decl}");
    assert_eq!(decl.stdout, vision::evidence::DECLARATIONS);
    for p in ["scene(scene)", "hasCylinder(item)", "isAbove(item, item)"] {
        assert!(decl.stdout.lines().any(|l| l == p), "{p}: {decl}");
    }
    // A model that includes them checks against a perceived scene (shapes and relations).
    let dir = TempDir::new("perceive-declarations");
    let model = dir.write(
        "perceived.mln",
        format!("{}0.5 hasCircle(i) => hasCylinder(i)\n", decl.stdout),
    );
    let db = dir.path("s36.db");
    let cap = data("osd_test36.pcd");
    let run = perceive(&[
        cap.as_os_str(),
        "--scene".as_ref(),
        "table".as_ref(),
        "-o".as_ref(),
        db.as_os_str(),
    ]);
    assert!(run.ok(), "{run}");
    let text = std::fs::read_to_string(&db).unwrap();
    assert!(
        text.contains("isLeftTo(") && text.contains("scene(table)"),
        "{text}"
    );
    let check = common::mlnc([OsStr::new("check"), model.as_os_str(), db.as_os_str()]);
    assert!(check.ok(), "{check}");
    assert!(
        check.stderr.is_empty() || !check.stderr.contains("error"),
        "{check}"
    );
    // It takes no capture and no output.
    let r = perceive_str(&["--print-declarations", "-o", "x.db"]);
    assert_eq!(r.code, Some(2), "{r}");
}

/// The shape atoms of an evidence text, other lines left out.
fn shape_atoms(db: &str) -> Vec<&str> {
    db.lines().filter(|l| l.starts_with("has")).collect()
}

#[test]
fn shape_thresholds_are_options_whose_defaults_change_nothing() {
    let cap = data("table_scene_mug_stereo_textured.pcd");
    let cap = cap.to_str().unwrap();
    let plain = perceive_str(&[cap]);
    assert!(plain.ok(), "{plain}");
    let explicit = perceive_str(&[
        cap,
        "--cylinder-share",
        "0.5",
        "--circle-share",
        "0.7",
        "--sphere-share",
        "0.6",
        "--plane-share",
        "0.65",
        "--shape-margin",
        "0.1",
        "--shape-threshold",
        "0.006",
    ]);
    assert_eq!(
        plain.stdout, explicit.stdout,
        "the defaults are the options' values"
    );
    // The summary prints the rule in force, so that the shares it prints explain the atoms.
    assert!(
        plain.stderr.contains(
            "shape rules: hasCylinder if cyl >= 0.50 and cyl >= pln + 0.10; hasCircle if circ \
             >= 0.70; hasSphere if sph >= 0.60 and sph >= pln + 0.10; hasPlane if pln >= 0.65; \
             hasRightAngle if two faces at 90 deg hold >= 0.80 (the second >= 0.08) within 4 mm; \
             isOpen if hasCylinder or hasSphere, and >= 0.15 of its points face its axis; \
             share = fraction of points within 6 mm of the best fit"
        ),
        "{plain}"
    );
    assert!(
        plain
            .stderr
            .contains("isAbove (farther back across the table"),
        "{plain}"
    );
    // A margin of 1 over the plane's share no cylinder can reach: the mug loses hasCylinder,
    // and keeps its other shapes.
    assert!(plain.stdout.contains("hasCylinder(item1)"), "{plain}");
    let strict = perceive_str(&[cap, "--cylinder-share", "0.9", "--shape-margin", "1"]);
    assert!(strict.ok(), "{strict}");
    assert!(!strict.stdout.contains("hasCylinder("), "{strict}");
    let without: Vec<&str> = shape_atoms(&plain.stdout)
        .into_iter()
        .filter(|l| !l.starts_with("hasCylinder(") && !l.starts_with("hasSphere("))
        .collect();
    let strict_atoms: Vec<&str> = shape_atoms(&strict.stdout)
        .into_iter()
        .filter(|l| !l.starts_with("hasSphere("))
        .collect();
    assert_eq!(strict_atoms, without, "{strict}");
    assert!(
        strict
            .stderr
            .contains("hasCylinder if cyl >= 0.90 and cyl >= pln + 1.00"),
        "{strict}"
    );
}

#[test]
fn size_thresholds_are_options_and_the_mug_is_tall() {
    let cap = data("table_scene_mug_stereo_textured.pcd");
    let cap = cap.to_str().unwrap();
    let plain = perceive_str(&[cap]);
    assert!(plain.ok(), "{plain}");
    let explicit = perceive_str(&[
        cap,
        "--long-ratio",
        "3",
        "--large-width",
        "0.1",
        "--tall-height",
        "0.08",
        "--wide-radius",
        "0.09",
        "--touch-distance",
        "0.015",
    ]);
    assert_eq!(
        plain.stdout, explicit.stdout,
        "the defaults are the options' values"
    );
    assert!(
        plain.stderr.contains(
            "size rules: isLong if length >= 3 x width; isLarge if width >= 0.1 m; isTall if \
             height >= 0.08 m; isWide if circle radius >= 0.09 m"
        ),
        "{plain}"
    );
    // The mug (item1, about 10 cm high) is tall; no segment is 50 cm high.
    assert!(plain.stdout.contains("isTall(item1)"), "{plain}");
    let high = perceive_str(&[cap, "--tall-height", "0.5"]);
    assert!(high.ok(), "{high}");
    assert!(!high.stdout.contains("isTall("), "{high}");
    // Only the isTall atoms differ.
    let others = |db: &str| -> Vec<String> {
        db.lines()
            .filter(|l| !l.starts_with("isTall(") && !l.starts_with("//"))
            .map(str::to_string)
            .collect()
    };
    assert_eq!(others(&high.stdout), others(&plain.stdout));
    // The mug's rim is a circle of about 4.3 cm radius: a cup's, not wide; at 4 cm it is.
    assert!(plain.stderr.contains("circle r 4."), "{plain}");
    assert!(!plain.stdout.contains("isWide("), "{plain}");
    let wide = perceive_str(&[cap, "--wide-radius", "0.04"]);
    assert!(wide.stdout.contains("isWide(item1)"), "{wide}");
    // No segment is a hundred times longer than wide; at a ratio of just over 1 more segments
    // are long than at 3. The values print as given.
    let long = |db: &str| db.matches("isLong(").count();
    let strict = perceive_str(&[cap, "--long-ratio", "100", "--large-width", "0.125"]);
    assert!(strict.ok() && long(&strict.stdout) == 0, "{strict}");
    assert!(
        strict
            .stderr
            .contains("isLong if length >= 100 x width; isLarge if width >= 0.125 m"),
        "{strict}"
    );
    let loose = perceive_str(&[cap, "--long-ratio", "1.0001", "--touch-distance", "0.0004"]);
    assert!(loose.ok(), "{loose}");
    assert!(
        long(&loose.stdout) > long(&plain.stdout),
        "{plain}\n{loose}"
    );
    assert!(loose.stderr.contains("touching within 0.0004 m"), "{loose}");
    for (flag, value, says) in [
        ("--long-ratio", "1", "is not a length-to-width ratio"),
        ("--long-ratio", "nan", "is not a length-to-width ratio"),
        ("--large-width", "0", "is not a size"),
        ("--tall-height", "-0.1", "is not a size"),
        ("--tall-height", "inf", "is not a size"),
        ("--wide-radius", "0", "is not a size"),
        ("--touch-distance", "0.5", "is not a touching distance"),
    ] {
        let r = perceive_str(&[cap, flag, value]);
        assert_eq!(r.code, Some(2), "{flag} {value}: {r}");
        assert!(r.stderr.contains(says), "{flag} {value}: {r}");
    }
}

#[test]
fn bad_shape_thresholds_are_refused() {
    let cap = data("table_scene_mug_stereo_textured.pcd");
    let cap = cap.to_str().unwrap();
    for (flag, value, says) in [
        ("--plane-share", "1.5", "is not a share"),
        ("--cylinder-share", "2", "is not a share"),
        ("--shape-margin", "many", "is not a share"),
        ("--shape-threshold", "0", "is not an inlier distance"),
        ("--edge-margin", "nan", "is not a margin"),
        ("--edge-margin", "0.5", "is not a margin"),
    ] {
        let r = perceive_str(&[cap, flag, value]);
        assert_eq!(r.code, Some(2), "{flag} {value}: {r}");
        assert!(r.stderr.starts_with("error: "), "{r}");
        assert!(r.stderr.contains(says), "{flag} {value}: {r}");
    }
}

#[test]
fn help_says_what_is_above_means() {
    let r = perceive_str(&["--help"]);
    assert!(r.ok(), "{r}");
    for text in [
        "farther back across the table",
        "not mean a stands on b",
        "--print-declarations",
        "--shape-threshold",
        "--cylinder-share",
        "--long-ratio",
        "--touch-distance",
        "samePart(a, b)",
    ] {
        assert!(r.stdout.contains(text), "{text}: {r}");
    }
}
