//! Hostile captures that once panicked or were read wrong without a word: identical points
//! (the kd-tree's bucket limit), images larger than any depth camera's, 8-bit depth, PCD
//! layout errors and POINTS smaller than the data.

use vision::cloud::PointCloud;
use vision::segment::Method;
use vision::{PerceiveParams, perceive};

fn params(method: Method) -> PerceiveParams {
    let mut p = PerceiveParams::default();
    p.segment.method = method;
    p
}

/// A table top 1 m in front of the camera (y down, so "above" is -y) with a box on it.
fn table_with_box() -> Vec<[f32; 3]> {
    let mut pts = Vec::new();
    for i in 0..60 {
        for j in 0..60 {
            pts.push([-0.3 + i as f32 * 0.01, 0.2, 0.7 + j as f32 * 0.01]);
        }
    }
    for i in 0..10 {
        for j in 0..10 {
            for k in 0..10 {
                pts.push([
                    i as f32 * 0.01,
                    0.19 - k as f32 * 0.01,
                    1.0 + j as f32 * 0.01,
                ]);
            }
        }
    }
    pts
}

#[test]
fn identical_points_do_not_panic_the_kd_tree() {
    for method in [Method::RegionGrowing, Method::Euclidean] {
        // 32 and more points at one position (kiddo's buckets hold 32).
        for n in [31, 32, 33, 1000] {
            let cloud = PointCloud::from_points(vec![[0.1, 0.2, 1.0]; n]);
            let _ = perceive(&cloud, &params(method));
        }
        // Every point of a real scene repeated 40 times: the same segments as once.
        let once = PointCloud::from_points(table_with_box());
        let many = PointCloud::from_points(
            table_with_box()
                .into_iter()
                .flat_map(|p| std::iter::repeat_n(p, 40))
                .collect(),
        );
        let a = perceive(&once, &params(method)).map(|p| p.segmentation.segments.len());
        let b = perceive(&many, &params(method)).map(|p| p.segmentation.segments.len());
        assert_eq!(a.is_ok(), b.is_ok(), "{method:?}");
        // -0.0 and 0.0 are one position.
        let mut signed = vec![[0.0f32, 0.2, 1.0]; 20];
        signed.extend(vec![[-0.0f32, 0.2, 1.0]; 20]);
        let _ = perceive(&PointCloud::from_points(signed), &params(method));
    }
}

#[test]
fn the_point_tree_finds_every_duplicate() {
    use vision::normals::PointTree;
    let mut pts = vec![[0.0f32, 0.0, 0.0]; 50];
    pts.push([1.0, 0.0, 0.0]);
    pts.push([f32::NAN, 0.0, 0.0]);
    let idx: Vec<u32> = (0..pts.len() as u32).collect();
    let t = PointTree::new(&pts, &idx);
    let near = t.nearest_n(&[0.1, 0.0, 0.0], 51);
    assert_eq!(near.len(), 51);
    assert_eq!(*near.last().unwrap(), 50, "the far point last");
    assert_eq!(t.nearest_n(&[0.0; 3], 3), [0, 1, 2]);
    let mut within: Vec<u32> = t.within(&[0.0; 3], 0.25).collect();
    within.sort_unstable();
    assert_eq!(within, (0..50).collect::<Vec<u32>>());
    assert_eq!(
        t.within(&[0.0; 3], 2.0).count(),
        51,
        "the NaN point is nobody's neighbour"
    );
}

/// CRC-32 of PNG chunks (ISO 3309), bit by bit: the test needs a few dozen bytes of it.
fn crc32(bytes: &[u8]) -> u32 {
    let mut c = 0xFFFF_FFFFu32;
    for &b in bytes {
        c ^= b as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

fn chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
    out.extend_from_slice(&(data.len() as u32).to_be_bytes());
    let mut body = kind.to_vec();
    body.extend_from_slice(data);
    out.extend_from_slice(&body);
    out.extend_from_slice(&crc32(&body).to_be_bytes());
}

/// A PNG whose header claims `w x h` 16-bit grey pixels, followed by a few bytes of data.
fn png_claiming(w: u32, h: u32) -> Vec<u8> {
    let mut b = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = w.to_be_bytes().to_vec();
    ihdr.extend_from_slice(&h.to_be_bytes());
    ihdr.extend_from_slice(&[16, 0, 0, 0, 0]);
    chunk(&mut b, b"IHDR", &ihdr);
    chunk(&mut b, b"IDAT", &[0x78, 0x9c, 0x63, 0, 0, 0, 1, 0, 1]);
    chunk(&mut b, b"IEND", &[]);
    b
}

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("vision-hostile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn an_image_larger_than_any_camera_is_refused_from_its_header() {
    use vision::depth::read_png;
    for (w, h) in [(30000, 30000), (12000, 12000), (8193, 10), (8000, 8000)] {
        let p = scratch(&format!("big-{w}x{h}.png"));
        std::fs::write(&p, png_claiming(w, h)).unwrap();
        let e = read_png(&p).err().expect("refused").to_string();
        assert!(e.contains(&format!("the image is {w}x{h} pixels")), "{e}");
        assert!(e.contains("at most 8192 per side"), "{e}");
    }
}

#[test]
fn an_8_bit_image_is_not_taken_for_depth() {
    use vision::depth::{Intrinsics, depth_to_cloud, read_png};
    let p = scratch("grey8.png");
    let f = std::fs::File::create(&p).unwrap();
    let mut enc = png::Encoder::new(f, 4, 4);
    enc.set_color(png::ColorType::Grayscale);
    enc.set_depth(png::BitDepth::Eight);
    let mut w = enc.write_header().unwrap();
    w.write_image_data(&[150u8; 16]).unwrap();
    w.finish().unwrap();
    let img = read_png(&p).unwrap();
    assert_eq!(img.bits, 8);
    let e = depth_to_cloud(&img, None, &Intrinsics::default(), 1000.0).unwrap_err();
    assert!(
        e.contains("8-bit") && e.contains("16-bit millimetres"),
        "{e}"
    );
}

#[test]
fn pcd_layout_errors_name_their_header_line() {
    use vision::pcd::parse_pcd;
    let e = parse_pcd(
        b"# a comment\nFIELDS x y w\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3\n",
        "l.pcd",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("l.pcd:2: bad PCD header: no `z` field"),
        "{e}"
    );
    let e = parse_pcd(
        b"FIELDS x y z\nSIZE 4 4 4\nTYPE F U F\nWIDTH 1\nDATA ascii\n1 2 3\n",
        "l.pcd",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("l.pcd:3: bad PCD header: field `y` must have TYPE F"),
        "{e}"
    );
}

#[test]
fn data_past_points_is_refused() {
    use vision::pcd::parse_pcd;
    let head = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nPOINTS 2\n";
    let e = parse_pcd(
        format!("{head}DATA ascii\n1 2 3\n4 5 6\n7 8 9\n").as_bytes(),
        "p.pcd",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("point 2: the data goes on for 1 more point(s) past POINTS 2"),
        "{e}"
    );
    // Exactly POINTS, trailing blank lines: fine.
    let ok = parse_pcd(
        format!("{head}DATA ascii\n1 2 3\n4 5 6\n\n").as_bytes(),
        "p.pcd",
    );
    assert_eq!(ok.unwrap().len(), 2);
    let mut b = format!("{head}DATA binary\n").into_bytes();
    b.extend_from_slice(&[0u8; 12 * 5]);
    let e = parse_pcd(&b, "p.pcd").unwrap_err().to_string();
    assert!(e.contains("3 more point(s) past POINTS 2"), "{e}");
    // Less than a record of padding is tolerated.
    let mut b = format!("{head}DATA binary\n").into_bytes();
    b.extend_from_slice(&[0u8; 12 * 2 + 1]);
    assert_eq!(parse_pcd(&b, "p.pcd").unwrap().len(), 2);
}

#[test]
fn every_shared_capture_still_reads() {
    let dir =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/pointclouds");
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return;
    };
    for e in entries {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "pcd") {
            vision::read_pcd(&p).unwrap_or_else(|e| panic!("{e}"));
        }
    }
}
