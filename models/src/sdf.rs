//! Signed distance functions of the primitives the objects are built from (metres, local
//! frame, z up). Each is exact or a lower bound of the distance, so sphere tracing never steps
//! through a surface.

use vision::geom::V3;

/// An axis-aligned box centred at `c` with half extents `h`.
pub fn boxed(p: &V3, c: &V3, h: &V3) -> f64 {
    let q = (p - c).abs() - h;
    let out = V3::new(q.x.max(0.0), q.y.max(0.0), q.z.max(0.0)).norm();
    out + q.x.max(q.y).max(q.z).min(0.0)
}

/// A solid cylinder about the z axis through `(cx, cy)`, radius `r`, from `z0` to `z1`.
pub fn cylinder(p: &V3, r: f64, z0: f64, z1: f64) -> f64 {
    let dr = (p.x * p.x + p.y * p.y).sqrt() - r;
    let dz = (p.z - 0.5 * (z0 + z1)).abs() - 0.5 * (z1 - z0);
    dr.max(dz).min(0.0) + (dr.max(0.0).powi(2) + dz.max(0.0).powi(2)).sqrt()
}

/// A capsule: the points within `r` of the segment `a`-`b`.
pub fn capsule(p: &V3, a: &V3, b: &V3, r: f64) -> f64 {
    let (pa, ba) = (p - a, b - a);
    let h = (pa.dot(&ba) / ba.dot(&ba)).clamp(0.0, 1.0);
    (pa - ba * h).norm() - r
}

/// A torus whose ring lies in the plane `y = c.y` around `c`: ring radius `big`, tube `small`.
pub fn torus_y(p: &V3, c: &V3, big: f64, small: f64) -> f64 {
    let d = p - c;
    let ring = (d.x * d.x + d.z * d.z).sqrt() - big;
    (ring * ring + d.y * d.y).sqrt() - small
}

/// Distance from the 2D point `p` to the segment `a`-`b`.
pub fn segment2(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (pa, ba) = ([p[0] - a[0], p[1] - a[1]], [b[0] - a[0], b[1] - a[1]]);
    let h = ((pa[0] * ba[0] + pa[1] * ba[1]) / (ba[0] * ba[0] + ba[1] * ba[1])).clamp(0.0, 1.0);
    ((pa[0] - ba[0] * h).powi(2) + (pa[1] - ba[1] * h).powi(2)).sqrt()
}

/// An open-topped vessel about the z axis: outer radius `r`, height `h`, wall `wall`, bottom
/// `bottom` thick.
pub fn vessel(p: &V3, r: f64, h: f64, wall: f64, bottom: f64) -> f64 {
    cylinder(p, r, 0.0, h).max(-cylinder(p, r - wall, bottom, h + 1.0))
}

/// A solid of revolution about the z axis: `profile` is a closed polygon in the half-plane
/// (distance from the axis, z), listed around its outline and closed back to its first point
/// (it may run along the axis). Exact: the distance to a surface of revolution is the distance
/// to its outline in the meridian half-plane.
pub fn revolved(p: &V3, profile: &[[f64; 2]]) -> f64 {
    let q = [(p.x * p.x + p.y * p.y).sqrt(), p.z];
    let mut d = f64::MAX;
    let mut inside = false;
    for (k, a) in profile.iter().enumerate() {
        let b = profile[(k + 1) % profile.len()];
        d = d.min(segment2(q, *a, b));
        // Even-odd rule: count the edges a ray towards +q crosses.
        if (a[1] > q[1]) != (b[1] > q[1]) {
            let at = a[0] + (q[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
            inside ^= q[0] < at;
        }
    }
    if inside { -d } else { d }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_at_known_points() {
        let o = V3::zeros();
        assert!((boxed(&V3::new(2.0, 0.0, 0.0), &o, &V3::new(1.0, 1.0, 1.0)) - 1.0).abs() < 1e-12);
        assert!((cylinder(&V3::new(0.0, 0.0, 3.0), 1.0, 0.0, 2.0) - 1.0).abs() < 1e-12);
        assert!((cylinder(&V3::new(0.5, 0.0, 1.0), 1.0, 0.0, 2.0) + 0.5).abs() < 1e-12);
        let a = V3::new(0.0, 0.0, 0.0);
        let b = V3::new(1.0, 0.0, 0.0);
        assert!((capsule(&V3::new(0.5, 2.0, 0.0), &a, &b, 0.5) - 1.5).abs() < 1e-12);
        assert!((torus_y(&V3::new(2.0, 0.0, 0.0), &o, 2.0, 0.5) + 0.5).abs() < 1e-12);
        assert!((segment2([0.5, 1.0], [0.0, 0.0], [1.0, 0.0]) - 1.0).abs() < 1e-12);
        // Inside the vessel's cavity, half way down: the inner wall is 0.1 away.
        assert!((vessel(&V3::new(0.0, 0.0, 0.5), 0.2, 1.0, 0.1, 0.1) - 0.1).abs() < 1e-12);
        // A revolved rectangle is the cylinder.
        let rect = [[0.0, 0.0], [1.0, 0.0], [1.0, 2.0], [0.0, 2.0]];
        for q in [
            [0.5, 0.0, 1.0],
            [0.0, 0.3, 3.0],
            [2.0, 0.0, 1.0],
            [0.6, 0.6, 2.5],
        ] {
            let q = V3::new(q[0], q[1], q[2]);
            assert!((revolved(&q, &rect) - cylinder(&q, 1.0, 0.0, 2.0)).abs() < 1e-12);
        }
    }
}
