//! Bad input: clear errors naming the file and the line or point, never a panic.

use crate::common;

use common::capture;
use vision::cloud::PointCloud;
use vision::pcd::parse_pcd;
use vision::segment::SegmentError;
use vision::{PerceiveParams, perceive, read_pcd};

const HEAD: &str = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n";

fn err(bytes: &[u8]) -> String {
    parse_pcd(bytes, "bad.pcd").unwrap_err().to_string()
}

#[test]
fn lying_headers_are_named() {
    // POINTS larger than the binary data.
    let mut b = format!("{HEAD}WIDTH 10\nHEIGHT 1\nPOINTS 10\nDATA binary\n").into_bytes();
    b.extend_from_slice(&[0u8; 12 * 3]);
    let e = err(&b);
    assert!(e.starts_with("bad.pcd: point 3:"), "{e}");
    // WIDTH x HEIGHT != POINTS.
    let e = err(format!("{HEAD}WIDTH 4\nHEIGHT 4\nPOINTS 15\nDATA ascii\n").as_bytes());
    assert!(
        e.contains("bad.pcd:8") && e.contains("POINTS 15 but WIDTH x HEIGHT"),
        "{e}"
    );
    // Unknown TYPE.
    let e = err(b"FIELDS x y z\nSIZE 4 4 4\nTYPE F F X\nWIDTH 1\nDATA ascii\n1 2 3\n");
    assert!(
        e.contains("bad.pcd:3") && e.contains("unknown TYPE `X`"),
        "{e}"
    );
    // SIZE/TYPE count mismatch.
    let e = err(b"FIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3\n");
    assert!(
        e.contains("bad.pcd:2") && e.contains("SIZE has 2 entries"),
        "{e}"
    );
    // Compressed sizes that lie.
    let mut b = format!("{HEAD}WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA binary_compressed\n").into_bytes();
    b.extend_from_slice(&100u32.to_le_bytes());
    b.extend_from_slice(&24u32.to_le_bytes());
    b.extend_from_slice(&[0u8; 10]);
    let e = err(&b);
    assert!(
        e.contains("compressed size 100 but only 10 bytes follow"),
        "{e}"
    );
    // Ascii line with a bad value.
    let e = err(format!("{HEAD}WIDTH 2\nPOINTS 2\nDATA ascii\n1 2 3\n1 two 3\n").as_bytes());
    assert!(e.contains("point 1") && e.contains("`two`"), "{e}");
    // A missing file.
    let e = read_pcd("/nonexistent/cloud.pcd").unwrap_err().to_string();
    assert!(e.starts_with("/nonexistent/cloud.pcd:"), "{e}");
}

#[test]
fn every_truncation_of_a_real_file_is_an_error() {
    let bytes = std::fs::read(capture("colored_cloud.pcd")).unwrap();
    let comp = std::fs::read(capture("milk.pcd")).unwrap();
    let asc = std::fs::read(capture("table_scene_lms400_downsampled.pcd")).unwrap();
    // PCL pads compressed files to a page: only cuts before the end of the LZF block matter.
    let tag = b"DATA binary_compressed\n";
    let at = comp.windows(tag.len()).position(|w| w == tag).unwrap() + tag.len();
    let csize = u32::from_le_bytes(comp[at..at + 4].try_into().unwrap()) as usize;
    for (b, end) in [(&bytes, bytes.len()), (&comp, at + 8 + csize)] {
        for cut in (0..end).step_by(97) {
            assert!(parse_pcd(&b[..cut], "cut.pcd").is_err(), "cut at {cut}");
        }
        assert!(parse_pcd(&b[..end], "whole.pcd").is_ok());
    }
    // Ascii cut mid-file: the first missing point is named.
    let e = parse_pcd(&asc[..asc.len() / 2], "half.pcd")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("half.pcd: point "), "{e}");
}

#[test]
fn empty_all_nan_and_planeless_clouds() {
    let params = PerceiveParams::default();
    let e = perceive(&PointCloud::from_points(vec![]), &params).unwrap_err();
    assert_eq!(e, SegmentError::Empty);
    let nan = PointCloud::from_points(vec![[f32::NAN, 0.0, 1.0]; 500]);
    let e = perceive(&nan, &params).unwrap_err();
    assert_eq!(e, SegmentError::AllInvalid(500));
    assert_eq!(e.to_string(), "all 500 points are NaN or infinite");
    let inf = PointCloud::from_points(vec![[f32::INFINITY, 0.0, 1.0]; 5]);
    assert!(perceive(&inf, &params).is_err());
    // Uniform noise in a cube: no plane holds 10% of the points within 1 cm.
    let mut s = 12345u64;
    let mut r = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 40) as f32 / (1u64 << 24) as f32
    };
    let pts: Vec<[f32; 3]> = (0..5000)
        .map(|_| [r() - 0.5, r() - 0.5, 1.0 + r()])
        .collect();
    let e = perceive(&PointCloud::from_points(pts), &params).unwrap_err();
    assert!(matches!(e, SegmentError::NoPlane { .. }), "{e}");
    assert!(e.to_string().starts_with("no supporting plane"), "{e}");
    // A plane and nothing on it: an empty result, not an error.
    let flat: Vec<[f32; 3]> = (0..4000)
        .map(|i| [(i % 64) as f32 * 0.01, 0.3, 1.0 + (i / 64) as f32 * 0.01])
        .collect();
    let p = perceive(&PointCloud::from_points(flat), &params).unwrap();
    assert!(p.segmentation.segments.is_empty());
    assert!(
        p.evidence(None)
            .to_db("flat")
            .lines()
            .all(|l| l.starts_with("//"))
    );
}

#[test]
fn a_single_column_cloud_is_not_a_grid() {
    let c = read_pcd(capture("colored_cloud.pcd")).unwrap();
    assert_eq!((c.width, c.height), (1, 1000));
    assert!(!c.is_organized());
    let _ = perceive(&c, &PerceiveParams::default());
}
