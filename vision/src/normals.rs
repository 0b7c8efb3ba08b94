//! Surface normals and curvature: PCA of a pixel window on the image grid, or of the k nearest
//! neighbours (kd-tree) for clouds without one. Normals point towards the sensor (origin).

use crate::geom::{Moments, normal_and_curvature, v3};
use crate::grid::{EMPTY, Grid};
use kiddo::{KdTree, SquaredEuclidean};
use rayon::prelude::*;

/// A unit normal and PCL's curvature (surface variation); NaN normal when undefined.
pub type NormalCurv = ([f32; 3], f32);

const NONE: NormalCurv = ([f32::NAN; 3], f32::NAN);

/// Whether a normal is defined.
#[inline]
pub fn has_normal(n: &[f32; 3]) -> bool {
    n[0].is_finite()
}

fn finish(m: &Moments, p: &[f32; 3], min: f64) -> NormalCurv {
    if m.n < min {
        return NONE;
    }
    let (n, c) = normal_and_curvature(&m.covariance());
    let n = if n.dot(&v3(p)) > 0.0 { -n } else { n };
    ([n.x as f32, n.y as f32, n.z as f32], c as f32)
}

/// Normals per pixel of `grid` for pixels with `mask[px]`, from the masked pixels within
/// `radius` whose depth differs by less than `jump(z)` = `max_jump` x z (so edges stay sharp).
pub fn grid_normals(
    points: &[[f32; 3]],
    grid: &Grid,
    mask: &[bool],
    radius: usize,
    max_jump: f32,
) -> Vec<NormalCurv> {
    let (w, h) = (grid.width, grid.height);
    let r = radius as isize;
    // Wide windows are sampled every other pixel: same support, a quarter of the work.
    let step = if radius >= 3 { 2 } else { 1 };
    let mut out = vec![NONE; w * h];
    out.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        for (x, o) in row.iter_mut().enumerate() {
            let px = y * w + x;
            if !mask[px] {
                continue;
            }
            let p = &points[grid.index[px] as usize];
            let tol = max_jump * p[2];
            let mut m = Moments::default();
            for dy in (-r..=r).step_by(step) {
                let yy = y as isize + dy;
                if yy < 0 || yy >= h as isize {
                    continue;
                }
                for dx in (-r..=r).step_by(step) {
                    let xx = x as isize + dx;
                    if xx < 0 || xx >= w as isize {
                        continue;
                    }
                    let q = yy as usize * w + xx as usize;
                    if !mask[q] {
                        continue;
                    }
                    let qp = &points[grid.index[q] as usize];
                    if (qp[2] - p[2]).abs() > tol {
                        continue;
                    }
                    // Relative to p: keeps the covariance sums well conditioned in f64.
                    m.add([
                        (qp[0] - p[0]) as f64,
                        (qp[1] - p[1]) as f64,
                        (qp[2] - p[2]) as f64,
                    ]);
                }
            }
            *o = finish(&m, p, 4.0);
        }
    });
    let _ = EMPTY;
    out
}

/// Normals of `indices` from their `k` nearest neighbours among `indices` (kd-tree).
pub fn knn_normals(points: &[[f32; 3]], indices: &[u32], k: usize) -> Vec<NormalCurv> {
    let tree = build_tree(points, indices);
    let k = k.max(3);
    indices
        .par_iter()
        .map(|&i| {
            let p = &points[i as usize];
            let mut m = Moments::default();
            for j in tree.nearest_n(p, k) {
                let q = &points[j as usize];
                m.add([
                    (q[0] - p[0]) as f64,
                    (q[1] - p[1]) as f64,
                    (q[2] - p[2]) as f64,
                ]);
            }
            finish(&m, p, 3.0)
        })
        .collect()
}

/// A kd-tree over some points of a cloud that tolerates any number of identical points
/// (kiddo's fixed-size buckets panic at more than 32 items at exactly one position): the tree
/// holds each distinct position once, and queries expand it to every point there. Points that
/// are not finite are left out (they are nobody's neighbour).
pub struct PointTree {
    tree: KdTree<f32, 3>,
    /// The point indices at each distinct position (the tree's items index this).
    groups: Vec<Vec<u32>>,
}

impl PointTree {
    /// The tree over `points[i]` for each `i` in `indices`.
    pub fn new(points: &[[f32; 3]], indices: &[u32]) -> Self {
        let mut at: std::collections::HashMap<[u32; 3], usize> =
            std::collections::HashMap::with_capacity(indices.len());
        let mut groups: Vec<Vec<u32>> = Vec::with_capacity(indices.len());
        let mut tree: KdTree<f32, 3> = KdTree::with_capacity(indices.len().max(1));
        for &i in indices {
            let p = points[i as usize];
            if !crate::cloud::is_finite(&p) {
                continue;
            }
            // `+ 0.0` makes -0.0 and 0.0 one key, as they are one position to the tree.
            let key = p.map(|c| (c + 0.0).to_bits());
            let g = *at.entry(key).or_insert_with(|| {
                tree.add(&p, groups.len() as u64);
                groups.push(Vec::new());
                groups.len() - 1
            });
            groups[g].push(i);
        }
        PointTree { tree, groups }
    }

    /// The `k` points nearest to `p`, nearest first (ties at one position in index order).
    pub fn nearest_n(&self, p: &[f32; 3], k: usize) -> Vec<u32> {
        let mut out = Vec::with_capacity(k);
        // k distinct positions hold at least k points.
        for nn in self.tree.nearest_n::<SquaredEuclidean>(p, k) {
            for &i in &self.groups[nn.item as usize] {
                if out.len() == k {
                    return out;
                }
                out.push(i);
            }
        }
        out
    }

    /// Every point within squared distance `r2` of `p`, in no particular order.
    pub fn within(&self, p: &[f32; 3], r2: f32) -> impl Iterator<Item = u32> + '_ {
        self.tree
            .within_unsorted::<SquaredEuclidean>(p, r2)
            .into_iter()
            .flat_map(|nn| self.groups[nn.item as usize].iter().copied())
    }
}

/// A kd-tree over the given points (see [`PointTree`]).
pub fn build_tree(points: &[[f32; 3]], indices: &[u32]) -> PointTree {
    PointTree::new(points, indices)
}
