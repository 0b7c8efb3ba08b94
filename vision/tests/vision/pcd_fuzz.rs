//! Fuzzing the PCD reader with proptest (cargo fuzz needs a nightly toolchain): hostile
//! headers built from real keywords with lying values, mutated real files, and random bytes
//! after a valid header. The property: `parse_pcd` returns, never panics, never allocates
//! what the data cannot back. Also: random clouds round-trip through binary and ascii.

use crate::common;

use proptest::prelude::*;
use vision::cloud::PointCloud;
use vision::pcd::{PcdFormat, parse_pcd, pcd_bytes};

fn header_line() -> impl Strategy<Value = String> {
    let num = prop_oneof![
        Just("0".to_string()),
        Just("1".to_string()),
        Just("4294967295".to_string()),
        Just("18446744073709551615".to_string()),
        Just("-1".to_string()),
        Just("nan".to_string()),
        (0u64..5000).prop_map(|v| v.to_string()),
    ];
    let fields = prop::collection::vec(
        prop_oneof![
            Just("x"),
            Just("y"),
            Just("z"),
            Just("rgb"),
            Just("rgba"),
            Just("label"),
            Just("normal_x"),
            Just("normal_y"),
            Just("normal_z"),
            Just("w")
        ],
        0..7,
    );
    let sizes = prop::collection::vec(
        prop_oneof![Just("1"), Just("2"), Just("4"), Just("8"), Just("3")],
        0..7,
    );
    let types = prop::collection::vec(
        prop_oneof![Just("F"), Just("U"), Just("I"), Just("Q")],
        0..7,
    );
    prop_oneof![
        fields.prop_map(|f| format!("FIELDS {}", f.join(" "))),
        sizes.prop_map(|s| format!("SIZE {}", s.join(" "))),
        types.prop_map(|t| format!("TYPE {}", t.join(" "))),
        prop::collection::vec(num.clone(), 0..7).prop_map(|c| format!("COUNT {}", c.join(" "))),
        num.clone().prop_map(|v| format!("WIDTH {v}")),
        num.clone().prop_map(|v| format!("HEIGHT {v}")),
        num.prop_map(|v| format!("POINTS {v}")),
        Just("VERSION 0.7".to_string()),
        Just("VIEWPOINT 0 0 0 1 0 0 0".to_string()),
        Just("# comment".to_string()),
        prop_oneof![
            Just("ascii"),
            Just("binary"),
            Just("binary_compressed"),
            Just("zip")
        ]
        .prop_map(|d| format!("DATA {d}")),
    ]
}

proptest! {
    // PCD_FUZZ_CASES=200000 for a long run; CI runs the default.
    #![proptest_config(ProptestConfig {
        cases: std::env::var("PCD_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(3000),
        ..ProptestConfig::default()
    })]

    #[test]
    fn hostile_headers_never_panic(
        lines in prop::collection::vec(header_line(), 0..12),
        body in prop::collection::vec(any::<u8>(), 0..400),
    ) {
        let mut b = lines.join("\n").into_bytes();
        b.push(b'\n');
        b.extend_from_slice(&body);
        let _ = parse_pcd(&b, "fuzz.pcd");
    }

    #[test]
    fn random_bytes_after_valid_headers_never_panic(
        kind in 0usize..3,
        w in 0usize..50,
        h in 0usize..4,
        body in prop::collection::vec(any::<u8>(), 0..2000),
        sizes in (any::<u32>(), any::<u32>()),
    ) {
        let data = ["ascii", "binary", "binary_compressed"][kind];
        let mut b = format!(
            "FIELDS x y z rgb label\nSIZE 4 4 4 4 4\nTYPE F F F U U\nCOUNT 1 1 1 1 1\nWIDTH {w}\nHEIGHT {h}\nPOINTS {}\nDATA {data}\n",
            w * h
        ).into_bytes();
        if kind == 2 && body.len() % 2 == 0 {
            // Sometimes plausible size words, sometimes random ones.
            b.extend_from_slice(&(body.len() as u32).to_le_bytes());
            b.extend_from_slice(&((w * h * 20) as u32).to_le_bytes());
        } else if kind == 2 {
            b.extend_from_slice(&sizes.0.to_le_bytes());
            b.extend_from_slice(&sizes.1.to_le_bytes());
        }
        b.extend_from_slice(&body);
        let _ = parse_pcd(&b, "fuzz.pcd");
    }

    #[test]
    fn mutated_real_files_never_panic(
        which in 0usize..2,
        flips in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8),
        cut in any::<prop::sample::Index>(),
    ) {
        let name = ["colored_cloud.pcd", "milk.pcd"][which];
        let mut b = std::fs::read(common::capture(name)).unwrap();
        for (i, v) in flips {
            let k = i.index(b.len());
            b[k] = v;
        }
        let c = cut.index(b.len() + 1);
        b.truncate(c.max(1));
        let _ = parse_pcd(&b, "mutated.pcd");
    }

    #[test]
    fn random_clouds_round_trip(
        pts in prop::collection::vec(prop::array::uniform3(prop_oneof![
            any::<f32>().prop_filter("finite", |v| v.is_finite()),
            Just(f32::NAN),
        ]), 0..60),
        colour in any::<bool>(),
        labels in any::<bool>(),
    ) {
        let n = pts.len();
        let mut c = PointCloud::from_points(pts);
        if colour {
            c.colors = Some((0..n).map(|i| [i as u8, (i * 7) as u8, 255 - i as u8]).collect());
        }
        if labels {
            c.labels = Some((0..n as u32).collect());
        }
        for f in [PcdFormat::Binary, PcdFormat::Ascii, PcdFormat::BinaryCompressed] {
            let back = parse_pcd(&pcd_bytes(&c, f), "rt.pcd").unwrap();
            prop_assert_eq!(back.len(), n);
            prop_assert_eq!(&back.colors, &c.colors);
            prop_assert_eq!(&back.labels, &c.labels);
            for (p, q) in c.points.iter().zip(&back.points) {
                for k in 0..3 {
                    prop_assert!(p[k].to_bits() == q[k].to_bits() || (p[k].is_nan() && q[k].is_nan()));
                }
            }
        }
    }
}
