//! The RANSAC models: plane, sphere, cylinder (with normals), circle and line.

use super::{Data, Model};
use crate::geom::{
    Moments, V3, normal_and_curvature, plane_frame, sym_eigenvalues, sym_eigenvector, v3,
};
use nalgebra::{Matrix3, Matrix4, Vector3, Vector4};

#[inline]
fn pt(d: &Data, i: u32) -> V3 {
    v3(&d.points[i as usize])
}

/// First and second moments of the points `inl` (for least-squares plane and line refits).
fn moments_of(d: &Data, inl: &[u32]) -> Moments {
    let mut m = Moments::default();
    for &i in inl {
        let p = pt(d, i);
        m.add([p.x, p.y, p.z]);
    }
    m
}

/// Distance of point `i` from a round surface of `radius`, given its radial vector (from the
/// sphere's centre, or from the cylinder's axis); infinite when the point's normal is not
/// roughly radial (an outlier on a curved model).
#[inline]
fn radial_residual(d: &Data, i: u32, radial: V3, radius: f64) -> f64 {
    let dist = radial.norm();
    if let Some(n) = nrm(d, i) {
        if dist > 0.0 && (n.dot(&radial) / dist).abs() < NORMAL_COS {
            return f64::INFINITY;
        }
    }
    (dist - radius).abs()
}

/// `radial_residual(d, i, radial, radius) <= thr`, with the distance tested before the normal.
#[inline]
fn radial_inlier(d: &Data, i: u32, radial: V3, radius: f64, thr: f64) -> bool {
    let dist = radial.norm();
    let close = (dist - radius).abs() <= thr;
    if !close {
        return false;
    }
    match nrm(d, i) {
        Some(n) if dist > 0.0 => {
            // The negation of the outlier test, so that NaN goes the same way.
            let off = (n.dot(&radial) / dist).abs() < NORMAL_COS;
            !off
        }
        _ => true,
    }
}

#[inline]
fn nrm(d: &Data, i: u32) -> Option<V3> {
    d.normals.map(|n| v3(&n[i as usize]))
}

/// Normals more than this far from the model's surface normal make a point an outlier
/// (cosine of 30 degrees).
const NORMAL_COS: f64 = 0.866;

/// A plane `n . p + d = 0` with unit normal `n`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// Unit normal.
    pub normal: V3,
    /// Offset.
    pub d: f64,
}

impl Plane {
    /// Signed distance of `p` (positive on the normal's side).
    #[inline]
    pub fn signed_distance(&self, p: &V3) -> f64 {
        self.normal.dot(p) + self.d
    }

    /// The same plane with its normal pointing towards `p`.
    pub fn facing(self, p: &V3) -> Plane {
        if self.signed_distance(p) < 0.0 {
            Plane {
                normal: -self.normal,
                d: -self.d,
            }
        } else {
            self
        }
    }
}

impl Model for Plane {
    const SAMPLE: usize = 3;
    fn from_sample(d: &Data, s: &[u32]) -> Option<Self> {
        let (a, b, c) = (pt(d, s[0]), pt(d, s[1]), pt(d, s[2]));
        let n = (b - a).cross(&(c - a));
        let len = n.norm();
        if len < 1e-12 {
            return None;
        }
        let n = n / len;
        Some(Plane {
            normal: n,
            d: -n.dot(&a),
        })
    }
    #[inline]
    fn residual(&self, d: &Data, i: u32) -> f64 {
        let p = &d.points[i as usize];
        // f32 arithmetic on the hot path; the model itself stays in f64.
        let n = &self.normal;
        (n.x as f32 * p[0] + n.y as f32 * p[1] + n.z as f32 * p[2] + self.d as f32).abs() as f64
    }
    fn refit(d: &Data, inl: &[u32]) -> Option<Self> {
        let m = moments_of(d, inl);
        if m.n < 3.0 {
            return None;
        }
        let c = m.mean();
        let (n, _) = normal_and_curvature(&m.covariance());
        Some(Plane {
            normal: n,
            d: -n.dot(&c),
        })
    }
}

/// A sphere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    /// Centre.
    pub center: V3,
    /// Radius.
    pub radius: f64,
}

fn sphere_ls(pts: impl Iterator<Item = V3>) -> Option<Sphere> {
    // |p|^2 = 2 c . p + k, with k = r^2 - |c|^2: linear in (c, k).
    let mut ata = Matrix4::<f64>::zeros();
    let mut atb = Vector4::<f64>::zeros();
    let mut n = 0;
    for p in pts {
        let row = Vector4::new(2.0 * p.x, 2.0 * p.y, 2.0 * p.z, 1.0);
        ata += row * row.transpose();
        atb += row * p.norm_squared();
        n += 1;
    }
    if n < 4 {
        return None;
    }
    let x = ata.lu().solve(&atb)?;
    let c = V3::new(x[0], x[1], x[2]);
    let r2 = x[3] + c.norm_squared();
    if r2.is_nan() || r2 <= 0.0 || !r2.is_finite() {
        return None;
    }
    Some(Sphere {
        center: c,
        radius: r2.sqrt(),
    })
}

impl Model for Sphere {
    const SAMPLE: usize = 4;
    fn from_sample(d: &Data, s: &[u32]) -> Option<Self> {
        sphere_ls(s.iter().map(|&i| pt(d, i)))
    }
    fn residual(&self, d: &Data, i: u32) -> f64 {
        radial_residual(d, i, pt(d, i) - self.center, self.radius)
    }
    #[inline]
    fn inlier(&self, d: &Data, i: u32, thr: f64) -> bool {
        radial_inlier(d, i, pt(d, i) - self.center, self.radius, thr)
    }
    fn refit(d: &Data, inl: &[u32]) -> Option<Self> {
        sphere_ls(inl.iter().map(|&i| pt(d, i)))
    }
}

/// An infinite cylinder: axis through `point` along unit `axis`, and a radius.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder {
    /// A point on the axis.
    pub point: V3,
    /// Unit axis direction.
    pub axis: V3,
    /// Radius.
    pub radius: f64,
}

impl Cylinder {
    /// The vector from the axis out to `p`, perpendicular to the axis.
    pub fn radial(&self, p: &V3) -> V3 {
        let w = p - self.point;
        w - self.axis * w.dot(&self.axis)
    }
}

impl Model for Cylinder {
    const SAMPLE: usize = 2;
    fn from_sample(d: &Data, s: &[u32]) -> Option<Self> {
        let (p1, p2) = (pt(d, s[0]), pt(d, s[1]));
        let (n1, n2) = (nrm(d, s[0])?, nrm(d, s[1])?);
        let a = n1.cross(&n2);
        let len = a.norm();
        if len < 1e-3 {
            return None;
        }
        let axis = a / len;
        // Closest points of the normal lines p1 + t n1 and p2 + u n2: the axis passes there.
        let w0 = p1 - p2;
        let (b, dd, e) = (n1.dot(&n2), n1.dot(&w0), n2.dot(&w0));
        let den = 1.0 - b * b;
        if den < 1e-9 {
            return None;
        }
        let t = (b * e - dd) / den;
        let u = (e - b * dd) / den;
        let c = ((p1 + n1 * t) + (p2 + n2 * u)) * 0.5;
        let cyl = Cylinder {
            point: c,
            axis,
            radius: 0.0,
        };
        let r = cyl.radial(&p1).norm();
        if !r.is_finite() {
            return None;
        }
        Some(Cylinder { radius: r, ..cyl })
    }
    fn residual(&self, d: &Data, i: u32) -> f64 {
        radial_residual(d, i, self.radial(&pt(d, i)), self.radius)
    }
    #[inline]
    fn inlier(&self, d: &Data, i: u32, thr: f64) -> bool {
        radial_inlier(d, i, self.radial(&pt(d, i)), self.radius, thr)
    }
    fn refit(d: &Data, inl: &[u32]) -> Option<Self> {
        // The axis is the direction the inlier normals are all orthogonal to.
        let mut nn = Matrix3::<f64>::zeros();
        for &i in inl {
            let n = nrm(d, i)?;
            nn += n * n.transpose();
        }
        let e = sym_eigenvalues(&nn);
        let axis = sym_eigenvector(&nn, e[0]);
        let (u, v) = plane_frame(&axis);
        let pts: Vec<[f64; 2]> = inl
            .iter()
            .map(|&i| {
                let p = pt(d, i);
                [p.dot(&u), p.dot(&v)]
            })
            .collect();
        let (c, r) = fit_circle_2d(&pts)?;
        Some(Cylinder {
            point: u * c[0] + v * c[1],
            axis,
            radius: r,
        })
    }
}

/// Least-squares circle through 2D points (algebraic fit): centre and radius.
pub fn fit_circle_2d(pts: &[[f64; 2]]) -> Option<([f64; 2], f64)> {
    if pts.len() < 3 {
        return None;
    }
    // Centre the data first: the algebraic fit is ill-conditioned far from the origin.
    let (mut mx, mut my) = (0.0, 0.0);
    for p in pts {
        mx += p[0];
        my += p[1];
    }
    mx /= pts.len() as f64;
    my /= pts.len() as f64;
    let mut ata = Matrix3::<f64>::zeros();
    let mut atb = Vector3::<f64>::zeros();
    for p in pts {
        let (x, y) = (p[0] - mx, p[1] - my);
        let row = Vector3::new(2.0 * x, 2.0 * y, 1.0);
        ata += row * row.transpose();
        atb += row * (x * x + y * y);
    }
    let s = ata.lu().solve(&atb)?;
    let r2 = s[2] + s[0] * s[0] + s[1] * s[1];
    if r2.is_nan() || r2 <= 0.0 || !r2.is_finite() {
        return None;
    }
    Some(([s[0] + mx, s[1] + my], r2.sqrt()))
}

/// A circle in 3D: centre, unit normal of its plane, radius.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Circle {
    /// Centre.
    pub center: V3,
    /// Unit normal of the circle's plane.
    pub normal: V3,
    /// Radius.
    pub radius: f64,
}

impl Model for Circle {
    const SAMPLE: usize = 3;
    fn from_sample(d: &Data, s: &[u32]) -> Option<Self> {
        let (a, b, c) = (pt(d, s[0]), pt(d, s[1]), pt(d, s[2]));
        let (ab, ac) = (b - a, c - a);
        let n = ab.cross(&ac);
        let nn = n.norm_squared();
        if nn < 1e-18 {
            return None;
        }
        // Circumcentre of the triangle.
        let center =
            a + (n.cross(&ab) * ac.norm_squared() + ac.cross(&n) * ab.norm_squared()) / (2.0 * nn);
        Some(Circle {
            center,
            normal: n / nn.sqrt(),
            radius: (a - center).norm(),
        })
    }
    fn residual(&self, d: &Data, i: u32) -> f64 {
        let w = pt(d, i) - self.center;
        let h = w.dot(&self.normal);
        let radial = (w - self.normal * h).norm();
        ((radial - self.radius).powi(2) + h * h).sqrt()
    }
    fn refit(d: &Data, inl: &[u32]) -> Option<Self> {
        let plane = Plane::refit(d, inl)?;
        let (u, v) = plane_frame(&plane.normal);
        let pts: Vec<[f64; 2]> = inl
            .iter()
            .map(|&i| {
                let p = pt(d, i);
                [p.dot(&u), p.dot(&v)]
            })
            .collect();
        let (c, r) = fit_circle_2d(&pts)?;
        Some(Circle {
            center: u * c[0] + v * c[1] - plane.normal * plane.d,
            normal: plane.normal,
            radius: r,
        })
    }
}

/// A line through `point` along unit `dir`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Line {
    /// A point on the line.
    pub point: V3,
    /// Unit direction.
    pub dir: V3,
}

impl Model for Line {
    const SAMPLE: usize = 2;
    fn from_sample(d: &Data, s: &[u32]) -> Option<Self> {
        let (a, b) = (pt(d, s[0]), pt(d, s[1]));
        let dir = b - a;
        let len = dir.norm();
        if len < 1e-12 {
            return None;
        }
        Some(Line {
            point: a,
            dir: dir / len,
        })
    }
    fn residual(&self, d: &Data, i: u32) -> f64 {
        let w = pt(d, i) - self.point;
        (w - self.dir * w.dot(&self.dir)).norm()
    }
    fn refit(d: &Data, inl: &[u32]) -> Option<Self> {
        let m = moments_of(d, inl);
        if m.n < 2.0 {
            return None;
        }
        let cov = m.covariance();
        let e = sym_eigenvalues(&cov);
        Some(Line {
            point: m.mean(),
            dir: sym_eigenvector(&cov, e[2]),
        })
    }
}
