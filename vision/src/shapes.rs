//! Shape predicates per segment: `hasPlane`, `hasCylinder`, `hasSphere`, `hasCircle`, each from
//! a RANSAC fit whose inlier share passes a threshold. Several may hold; none may.
//!
//! - plane: share of the segment's points within `threshold` of one plane >= `plane_share`;
//! - cylinder (with normals, radius within `radius`): share >= `cylinder_share` and at least
//!   `margin` above the plane's share (a small box face is also a slice of a wide cylinder);
//! - sphere (radius within `radius`): share >= `sphere_share` and `margin` above the plane's;
//! - circle: the outline of the segment's top view (its points projected onto the support
//!   plane, the farthest point from the centre in each of 32 directions), where an upright
//!   cylinder or a bowl shows a circle and a box a rectangle: a circle of radius within
//!   `radius` holds >= `circle_share` of the outline points within `circle_threshold`.

use crate::geom::{V3, v3};
use crate::normals::{has_normal, knn_normals};
use crate::ransac::{Circle, Cylinder, Data, Plane, RansacParams, Sphere, ransac, ransac_with};

/// Thresholds of the shape predicates (distances in metres, shares in 0..1).
#[derive(Debug, Clone)]
pub struct ShapeParams {
    /// Inlier distance of every fit.
    pub threshold: f64,
    /// Plausible radii of cylinders, spheres and circles.
    pub radius: (f64, f64),
    /// Minimum inlier share for hasPlane.
    pub plane_share: f64,
    /// Minimum inlier share for hasCylinder.
    pub cylinder_share: f64,
    /// Minimum inlier share for hasSphere.
    pub sphere_share: f64,
    /// Minimum inlier share (of the outline) for hasCircle.
    pub circle_share: f64,
    /// Inlier distance of the outline circle fit.
    pub circle_threshold: f64,
    /// Cylinder and sphere shares must beat the plane share by this much.
    pub margin: f64,
    /// Segments are subsampled to at most this many points for fitting.
    pub max_points: usize,
    /// RANSAC hypotheses cap and seed.
    pub ransac: RansacParams,
}

impl Default for ShapeParams {
    fn default() -> Self {
        ShapeParams {
            threshold: 0.006,
            radius: (0.01, 0.25),
            plane_share: 0.65,
            cylinder_share: 0.5,
            sphere_share: 0.6,
            circle_share: 0.7,
            circle_threshold: 0.008,
            margin: 0.1,
            max_points: 1200,
            ransac: RansacParams {
                threshold: 0.006,
                max_iterations: 200,
                min_iterations: 50,
                confidence: 0.999,
                seed: 0x5a9e,
                refits: 2,
            },
        }
    }
}

impl ShapeParams {
    /// When each predicate holds, one `(abbreviation, predicate, condition)` per predicate in
    /// the order of [`Shapes::predicates`]: the condition on the inlier shares under the
    /// abbreviations the summary and the picture print (`cyl`, `circ`, `sph`, `pln`), e.g.
    /// `("cyl", "hasCylinder", "cyl >= 0.50 and cyl >= pln + 0.10")`.
    pub fn rules(&self) -> [(&'static str, &'static str, String); 4] {
        let beats =
            |k: &str, share: f64| format!("{k} >= {share:.2} and {k} >= pln + {:.2}", self.margin);
        [
            ("cyl", "hasCylinder", beats("cyl", self.cylinder_share)),
            (
                "circ",
                "hasCircle",
                format!("circ >= {:.2}", self.circle_share),
            ),
            ("sph", "hasSphere", beats("sph", self.sphere_share)),
            ("pln", "hasPlane", format!("pln >= {:.2}", self.plane_share)),
        ]
    }

    /// What a share is: the fraction of the segment's points (of its top-view outline for
    /// `circ`) within the inlier distance of the best fit.
    pub fn share_meaning(&self) -> String {
        format!(
            "share = fraction of points within {:.0} mm of the best fit (circ: of the top-view \
             outline, within {:.0} mm)",
            self.threshold * 1e3,
            self.circle_threshold * 1e3
        )
    }
}

/// The fitted shapes of one segment: inlier share and the model, per kind.
#[derive(Debug, Clone, Default)]
pub struct Shapes {
    /// Best plane and its inlier share.
    pub plane: Option<(Plane, f64)>,
    /// Best cylinder and its inlier share.
    pub cylinder: Option<(Cylinder, f64)>,
    /// Best sphere and its inlier share.
    pub sphere: Option<(Sphere, f64)>,
    /// Best circle in the support plane and its inlier share.
    pub circle: Option<(Circle, f64)>,
    /// The predicates that hold, in the order hasCylinder, hasCircle, hasSphere, hasPlane.
    pub predicates: Vec<&'static str>,
}

impl Shapes {
    /// Whether any shape predicate holds.
    pub fn any(&self) -> bool {
        !self.predicates.is_empty()
    }

    /// The radius of the circle fitted to the outline, when `hasCircle` holds (the measure
    /// behind `isWide`).
    pub fn circle_radius(&self) -> Option<f64> {
        let holds = self.predicates.contains(&"hasCircle");
        self.circle
            .as_ref()
            .filter(|_| holds)
            .map(|(c, _)| c.radius)
    }
}

/// Fits the shapes of one segment. `normals` are per point of `points` (NaN where unknown);
/// when absent they are estimated from 12 nearest neighbours. `support` is the support plane.
pub fn fit_shapes(
    points: &[[f32; 3]],
    normals: Option<&[[f32; 3]]>,
    segment: &[u32],
    support: &Plane,
    params: &ShapeParams,
) -> Shapes {
    let mut out = Shapes::default();
    if segment.len() < 10 {
        return out;
    }
    // Deterministic subsample: an even stride through the segment.
    let step = segment.len().div_ceil(params.max_points.max(10));
    let sub: Vec<u32> = segment.iter().step_by(step).copied().collect();
    // Compact local arrays: the fits index 0..n.
    let pts: Vec<[f32; 3]> = sub.iter().map(|&i| points[i as usize]).collect();
    let local: Vec<u32> = (0..pts.len() as u32).collect();
    let nrm: Vec<[f32; 3]> = match normals {
        Some(n) if sub.iter().all(|&i| has_normal(&n[i as usize])) => {
            sub.iter().map(|&i| n[i as usize]).collect()
        }
        _ => knn_normals(&pts, &local, 12)
            .into_iter()
            .map(|(n, _)| n)
            .collect(),
    };
    let with_n: Vec<u32> = local
        .iter()
        .copied()
        .filter(|&i| has_normal(&nrm[i as usize]))
        .collect();
    let n = pts.len() as f64;
    let mut rp = params.ransac;
    rp.threshold = params.threshold;
    let (rmin, rmax) = params.radius;
    let data = Data {
        points: &pts,
        normals: None,
        indices: &local,
    };
    if let Some(f) = ransac::<Plane>(&data, &rp) {
        out.plane = Some((f.model, f.inliers.len() as f64 / n));
    }
    let ndata = Data {
        points: &pts,
        normals: Some(&nrm),
        indices: &with_n,
    };
    if let Some(f) = ransac_with::<Cylinder>(&ndata, &rp, |c| {
        c.radius >= rmin && c.radius <= rmax && c.point.norm() < 10.0
    }) {
        out.cylinder = Some((f.model, f.inliers.len() as f64 / n));
    }
    if let Some(f) = ransac_with::<Sphere>(&ndata, &rp, |s| s.radius >= rmin && s.radius <= rmax) {
        out.sphere = Some((f.model, f.inliers.len() as f64 / n));
    }
    // Top view: project onto the support plane, then keep the outline.
    let flat: Vec<V3> = pts
        .iter()
        .map(|p| {
            let q = v3(p);
            q - support.normal * support.signed_distance(&q)
        })
        .collect();
    let outline = top_outline(&flat, &support.normal, 32);
    if outline.len() >= 12 {
        let local_o: Vec<u32> = (0..outline.len() as u32).collect();
        let fdata = Data {
            points: &outline,
            normals: None,
            indices: &local_o,
        };
        let sn = support.normal;
        let mut cp = rp;
        cp.threshold = params.circle_threshold;
        if let Some(f) = ransac_with::<Circle>(&fdata, &cp, |c| {
            c.radius >= rmin && c.radius <= rmax && c.normal.dot(&sn).abs() > 0.95
        }) {
            out.circle = Some((f.model, f.inliers.len() as f64 / outline.len() as f64));
        }
    }
    let share = |x: Option<f64>| x.unwrap_or(0.0);
    let pl = share(out.plane.map(|c| c.1));
    let cy = share(out.cylinder.map(|c| c.1));
    if cy >= params.cylinder_share && cy >= pl + params.margin {
        out.predicates.push("hasCylinder");
    }
    if share(out.circle.map(|c| c.1)) >= params.circle_share {
        out.predicates.push("hasCircle");
    }
    let sp = share(out.sphere.map(|c| c.1));
    if sp >= params.sphere_share && sp >= pl + params.margin {
        out.predicates.push("hasSphere");
    }
    if share(out.plane.map(|c| c.1)) >= params.plane_share {
        out.predicates.push("hasPlane");
    }
    out
}

/// The outline of points lying in a plane with normal `n`: the farthest point from their mean
/// in each of `bins` directions.
fn top_outline(flat: &[V3], n: &V3, bins: usize) -> Vec<[f32; 3]> {
    if flat.is_empty() {
        return Vec::new();
    }
    let c = flat.iter().fold(V3::zeros(), |a, p| a + p) / flat.len() as f64;
    let (u, v) = crate::geom::plane_frame(n);
    let mut best: Vec<Option<(f64, usize)>> = vec![None; bins];
    for (i, p) in flat.iter().enumerate() {
        let d = p - c;
        let (a, b) = (d.dot(&u), d.dot(&v));
        let ang = b.atan2(a) + std::f64::consts::PI;
        let k = ((ang / std::f64::consts::TAU) * bins as f64) as usize % bins;
        let r = a * a + b * b;
        if best[k].is_none_or(|(rb, _)| r > rb) {
            best[k] = Some((r, i));
        }
    }
    best.into_iter()
        .flatten()
        .map(|(_, i)| [flat[i].x as f32, flat[i].y as f32, flat[i].z as f32])
        .collect()
}
