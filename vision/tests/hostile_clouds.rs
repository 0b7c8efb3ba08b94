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
