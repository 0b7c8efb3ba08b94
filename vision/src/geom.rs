//! Small geometric helpers: 3x3 symmetric eigen decomposition, covariance accumulation, planar
//! frames, 2D convex hulls.

use nalgebra::{Matrix3, Vector3};

/// A 3D vector in f64 (geometry is computed in f64, points are stored in f32).
pub type V3 = Vector3<f64>;

/// Converts a stored point to f64.
#[inline]
pub fn v3(p: &[f32; 3]) -> V3 {
    V3::new(p[0] as f64, p[1] as f64, p[2] as f64)
}

/// Running sums for a mean and covariance.
#[derive(Debug, Clone, Copy, Default)]
pub struct Moments {
    /// Number of points.
    pub n: f64,
    /// Sum of points.
    pub s: [f64; 3],
    /// Sum of products: xx, xy, xz, yy, yz, zz.
    pub ss: [f64; 6],
}

impl Moments {
    /// Adds a point.
    #[inline]
    pub fn add(&mut self, p: [f64; 3]) {
        self.n += 1.0;
        for k in 0..3 {
            self.s[k] += p[k];
        }
        self.ss[0] += p[0] * p[0];
        self.ss[1] += p[0] * p[1];
        self.ss[2] += p[0] * p[2];
        self.ss[3] += p[1] * p[1];
        self.ss[4] += p[1] * p[2];
        self.ss[5] += p[2] * p[2];
    }

    /// Merges another set of sums.
    pub fn merge(&mut self, o: &Moments) {
        self.n += o.n;
        for k in 0..3 {
            self.s[k] += o.s[k];
        }
        for k in 0..6 {
            self.ss[k] += o.ss[k];
        }
    }

    /// The mean.
    pub fn mean(&self) -> V3 {
        V3::new(self.s[0], self.s[1], self.s[2]) / self.n.max(1.0)
    }

    /// The covariance (divided by n).
    pub fn covariance(&self) -> Matrix3<f64> {
        let n = self.n.max(1.0);
        let m = self.mean();
        let c = |a: f64, i: usize, j: usize| a / n - m[i] * m[j];
        let xx = c(self.ss[0], 0, 0);
        let xy = c(self.ss[1], 0, 1);
        let xz = c(self.ss[2], 0, 2);
        let yy = c(self.ss[3], 1, 1);
        let yz = c(self.ss[4], 1, 2);
        let zz = c(self.ss[5], 2, 2);
        Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
    }
}

/// Eigenvalues (ascending) of a symmetric 3x3 matrix, in closed form (trigonometric method).
pub fn sym_eigenvalues(a: &Matrix3<f64>) -> [f64; 3] {
    let p1 = a[(0, 1)].powi(2) + a[(0, 2)].powi(2) + a[(1, 2)].powi(2);
    let q = a.trace() / 3.0;
    if p1 <= 1e-30 * (1.0 + q * q) {
        let mut e = [a[(0, 0)], a[(1, 1)], a[(2, 2)]];
        e.sort_by(|x, y| x.total_cmp(y));
        return e;
    }
    let p2 = (a[(0, 0)] - q).powi(2) + (a[(1, 1)] - q).powi(2) + (a[(2, 2)] - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    let b = (a - Matrix3::identity() * q) / p;
    let r = (b.determinant() / 2.0).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    let e_max = q + 2.0 * p * phi.cos();
    let e_min = q + 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos();
    let e_mid = 3.0 * q - e_max - e_min;
    [e_min, e_mid, e_max]
}

/// Unit eigenvector of symmetric `a` for eigenvalue `lambda` (cross product of two rows of
/// `a - lambda I`, the best conditioned pair).
pub fn sym_eigenvector(a: &Matrix3<f64>, lambda: f64) -> V3 {
    let m = a - Matrix3::identity() * lambda;
    let r0 = m.row(0).transpose();
    let r1 = m.row(1).transpose();
    let r2 = m.row(2).transpose();
    let c = [r0.cross(&r1), r0.cross(&r2), r1.cross(&r2)];
    let best = c
        .iter()
        .max_by(|x, y| x.norm_squared().total_cmp(&y.norm_squared()))
        .copied()
        .unwrap_or(V3::z());
    let n = best.norm();
    if n > 1e-300 {
        best / n
    } else {
        // Degenerate (repeated eigenvalue): any vector orthogonal to the others works.
        let rows = [r0, r1, r2];
        let r = rows
            .iter()
            .max_by(|x, y| x.norm_squared().total_cmp(&y.norm_squared()))
            .copied()
            .unwrap_or(V3::x());
        if r.norm() < 1e-300 {
            V3::z()
        } else {
            any_orthogonal(&r.normalize())
        }
    }
}

/// Smallest eigenvalue's eigenvector (a plane normal) and the surface variation
/// `l0 / (l0 + l1 + l2)` (PCL's curvature) of a covariance matrix.
pub fn normal_and_curvature(cov: &Matrix3<f64>) -> (V3, f64) {
    let e = sym_eigenvalues(cov);
    let n = sym_eigenvector(cov, e[0]);
    let sum = e[0].max(0.0) + e[1].max(0.0) + e[2].max(0.0);
    let curv = if sum > 0.0 { e[0].max(0.0) / sum } else { 0.0 };
    (n, curv)
}

/// A unit vector orthogonal to unit `n`.
pub fn any_orthogonal(n: &V3) -> V3 {
    let a = if n.x.abs() < 0.9 { V3::x() } else { V3::y() };
    n.cross(&a).normalize()
}

/// An orthonormal frame `(u, v)` spanning the plane with unit normal `n`.
pub fn plane_frame(n: &V3) -> (V3, V3) {
    let u = any_orthogonal(n);
    let v = n.cross(&u);
    (u, v)
}

/// Convex hull of 2D points (Andrew's monotone chain), counter-clockwise, no repeated end.
pub fn convex_hull(mut pts: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: &[f64; 2], a: &[f64; 2], b: &[f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut h: Vec<[f64; 2]> = Vec::with_capacity(2 * pts.len());
    for p in pts.iter() {
        while h.len() >= 2 && cross(&h[h.len() - 2], &h[h.len() - 1], p) <= 0.0 {
            h.pop();
        }
        h.push(*p);
    }
    let lower = h.len() + 1;
    for p in pts.iter().rev().skip(1) {
        while h.len() >= lower && cross(&h[h.len() - 2], &h[h.len() - 1], p) <= 0.0 {
            h.pop();
        }
        h.push(*p);
    }
    h.pop();
    h
}

/// Whether `p` is inside the counter-clockwise convex polygon `hull` (boundary counts).
pub fn in_convex(hull: &[[f64; 2]], p: [f64; 2]) -> bool {
    if hull.len() < 3 {
        return false;
    }
    // Edges (a, b) in order, the last closing the polygon (no modulo in the loop).
    let edges = hull.iter().zip(hull.iter().skip(1).chain(&hull[..1]));
    for (a, b) in edges {
        if (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) < 0.0 {
            return false;
        }
    }
    true
}

/// Whether `p` lies inside the convex polygon `hull` (counter-clockwise) by at least `margin`:
/// its distance to every edge's line is `margin` or more. A margin of zero is [`in_convex`].
pub fn in_convex_by(hull: &[[f64; 2]], p: [f64; 2], margin: f64) -> bool {
    if hull.len() < 3 {
        return false;
    }
    let edges = hull.iter().zip(hull.iter().skip(1).chain(&hull[..1]));
    for (a, b) in edges {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let cross = dx * (p[1] - a[1]) - dy * (p[0] - a[0]);
        // cross / |edge| is the signed distance from the edge's line (positive inside).
        if cross < margin * dx.hypot(dy) {
            return false;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_margin_keeps_points_that_far_inside_the_hull() {
        // The unit square, counter-clockwise.
        let sq = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        assert!(in_convex_by(&sq, [0.5, 0.5], 0.0) && in_convex_by(&sq, [0.5, 0.5], 0.49));
        assert!(!in_convex_by(&sq, [0.5, 0.5], 0.51));
        assert!(in_convex_by(&sq, [0.9, 0.5], 0.09) && !in_convex_by(&sq, [0.9, 0.5], 0.11));
        // A slanted edge measures the true distance, not the coordinate difference.
        let tri = [[0.0, 0.0], [2.0, 0.0], [0.0, 2.0]];
        // (0.9, 0.9) is nearest to the slanted edge x + y = 2.
        let d = (2.0 - 0.9 - 0.9) / 2f64.sqrt();
        assert!(in_convex_by(&tri, [0.9, 0.9], d - 1e-9));
        assert!(!in_convex_by(&tri, [0.9, 0.9], d + 1e-9));
        for p in [[0.3, 0.2], [1.5, 0.9], [-0.1, 0.5]] {
            assert_eq!(in_convex_by(&sq, p, 0.0), in_convex(&sq, p), "{p:?}");
        }
    }

    #[test]
    fn eigen_matches_nalgebra() {
        let a = Matrix3::new(4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 1.0);
        let e = sym_eigenvalues(&a);
        let mut r: Vec<f64> = a.symmetric_eigen().eigenvalues.iter().copied().collect();
        r.sort_by(|x, y| x.total_cmp(y));
        for k in 0..3 {
            assert!((e[k] - r[k]).abs() < 1e-9);
            let v = sym_eigenvector(&a, e[k]);
            assert!((a * v - v * e[k]).norm() < 1e-8);
        }
    }

    #[test]
    fn hull_of_square() {
        let h = convex_hull(vec![
            [0.0, 0.0],
            [1.0, 0.0],
            [1.0, 1.0],
            [0.0, 1.0],
            [0.5, 0.5],
        ]);
        assert_eq!(h.len(), 4);
        assert!(in_convex(&h, [0.5, 0.2]));
        assert!(!in_convex(&h, [1.5, 0.2]));
    }
}
