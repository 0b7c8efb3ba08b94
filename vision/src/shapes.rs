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
//!   `radius` holds >= `circle_share` of the outline points within `circle_threshold`;
//! - right angle: two planar faces meet at a right angle, as a box's front and top do. The
//!   best plane, then the best plane among the points off it whose normal is within
//!   `right_angle_tolerance` of perpendicular to the first: together they hold >=
//!   `faces_share` of the points (within `face_threshold`, tighter than the other fits so that
//!   a curved wall does not pass as a face) and the second at least `second_face_share`. A
//!   can's lid and a strip of its wall, or a bowl's rim, leave too much of the segment off
//!   both faces; a book lying flat shows one face (its edges are a few points);
//! - open (`isOpen`): the camera sees inside a vessel. Of the points of the curved fit that
//!   holds (`hasCylinder` or `hasSphere`, the better one), at least `open_share` face its axis
//!   or centre (their normal, turned towards the camera, points inwards): a cup's or a tub's
//!   far inner wall, a bowl's inside. A can, a bottle, a tin or a jar, closed, shows only
//!   its outside; a box's faces fit no curved shape.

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
    /// Inlier distance of the two faces of hasRightAngle.
    pub face_threshold: f64,
    /// Minimum share of the points on the two faces for hasRightAngle.
    pub faces_share: f64,
    /// Minimum share of the points on the second face for hasRightAngle.
    pub second_face_share: f64,
    /// The largest |cos| between the two faces' normals (0 = exactly perpendicular).
    pub right_angle_tolerance: f64,
    /// Minimum share of the curved fit's points that face its axis (or centre) for isOpen.
    pub open_share: f64,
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
            // Real boxes at 0.5-1.7 m: faces within 4 mm (the Kinect's depth steps are
            // 1-9 mm over that range, and a face's own noise is within them).
            face_threshold: 0.004,
            faces_share: 0.8,
            second_face_share: 0.08,
            // 90 +- 15 degrees: a box face seen at a slant, with normals from a noisy fit.
            right_angle_tolerance: 0.26,
            // A mug seen from 30-60 degrees above shows a quarter to a half of its far inner
            // wall; a closed can none (noise turns a few normals: under 5%).
            open_share: 0.15,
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
    pub fn rules(&self) -> [(&'static str, &'static str, String); 6] {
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
            (
                "faces",
                "hasRightAngle",
                format!(
                    "two faces at 90 deg hold >= {:.2} (the second >= {:.2}) within {:.0} mm",
                    self.faces_share,
                    self.second_face_share,
                    self.face_threshold * 1e3
                ),
            ),
            (
                "open",
                "isOpen",
                format!(
                    "hasCylinder or hasSphere, and >= {:.2} of its points face its axis",
                    self.open_share
                ),
            ),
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
    /// The two faces of hasRightAngle: the shares of the points on the first and on the
    /// second (perpendicular) face.
    pub faces: Option<(f64, f64)>,
    /// The shares of the cylinder's and of the sphere's inliers that face the axis or the
    /// centre (isOpen).
    pub inside: (f64, f64),
    /// The predicates that hold, in the order hasCylinder, hasCircle, hasSphere, hasPlane,
    /// hasRightAngle, isOpen.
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
    out.faces = two_faces(&pts, &local, params);
    let ndata = Data {
        points: &pts,
        normals: Some(&nrm),
        indices: &with_n,
    };
    if let Some(f) = ransac_with::<Cylinder>(&ndata, &rp, |c| {
        c.radius >= rmin && c.radius <= rmax && c.point.norm() < 10.0
    }) {
        out.inside.0 = facing_inwards(&pts, &nrm, &f.inliers, |p| f.model.radial(p));
        out.cylinder = Some((f.model, f.inliers.len() as f64 / n));
    }
    if let Some(f) = ransac_with::<Sphere>(&ndata, &rp, |s| s.radius >= rmin && s.radius <= rmax) {
        out.inside.1 = facing_inwards(&pts, &nrm, &f.inliers, |p| p - f.model.center);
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
    if out
        .faces
        .is_some_and(|(a, b)| a + b >= params.faces_share && b >= params.second_face_share)
    {
        out.predicates.push("hasRightAngle");
    }
    // The curved fit that holds, the better one if both do.
    let curved = [
        ("hasCylinder", cy, out.inside.0),
        ("hasSphere", sp, out.inside.1),
    ]
    .into_iter()
    .filter(|(p, _, _)| out.predicates.contains(p))
    .max_by(|a, b| a.1.total_cmp(&b.1));
    if curved.is_some_and(|(_, _, inside)| inside >= params.open_share) {
        out.predicates.push("isOpen");
    }
    out
}

/// The share of `inliers` whose normal, turned towards the camera (at the origin of the
/// capture's frame), points against `radial(p)` (the direction from the fit's axis or centre
/// out to `p`): surface the camera sees from the inside.
fn facing_inwards(
    pts: &[[f32; 3]],
    nrm: &[[f32; 3]],
    inliers: &[u32],
    radial: impl Fn(&V3) -> V3,
) -> f64 {
    if inliers.is_empty() {
        return 0.0;
    }
    let inwards = inliers
        .iter()
        .filter(|&&i| {
            let (p, n) = (v3(&pts[i as usize]), v3(&nrm[i as usize]));
            let towards_camera = if n.dot(&p) > 0.0 { -n } else { n };
            towards_camera.dot(&radial(&p)) < 0.0
        })
        .count();
    inwards as f64 / inliers.len() as f64
}

/// The shares of `local`'s points on the best plane and on the best plane at a right angle to
/// it among the rest (both within `face_threshold`); `None` when not even one plane fits.
fn two_faces(pts: &[[f32; 3]], local: &[u32], params: &ShapeParams) -> Option<(f64, f64)> {
    let mut rp = params.ransac;
    rp.threshold = params.face_threshold;
    let n = local.len() as f64;
    let data = Data {
        points: pts,
        normals: None,
        indices: local,
    };
    let first = ransac::<Plane>(&data, &rp)?;
    let mut on_first = vec![false; pts.len()];
    for &i in &first.inliers {
        on_first[i as usize] = true;
    }
    let rest: Vec<u32> = local
        .iter()
        .copied()
        .filter(|&i| !on_first[i as usize])
        .collect();
    let n1 = first.model.normal;
    let second = ransac_with::<Plane>(
        &Data {
            points: pts,
            normals: None,
            indices: &rest,
        },
        &rp,
        |p| p.normal.dot(&n1).abs() <= params.right_angle_tolerance,
    )
    // The refit may tilt the second face; it must still meet the first at a right angle.
    .filter(|g| g.model.normal.dot(&n1).abs() <= params.right_angle_tolerance);
    let a = first.inliers.len() as f64 / n;
    Some((a, second.map_or(0.0, |g| g.inliers.len() as f64 / n)))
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64Mcg;

    /// The table: z = 0, normal up.
    fn table() -> Plane {
        Plane {
            normal: V3::z(),
            d: 0.0,
        }
    }

    /// 1.5 mm of noise along each axis (the Kinect's at about a metre).
    fn noisy(p: V3, rng: &mut Pcg64Mcg) -> [f32; 3] {
        let mut e = || (rng.random::<f64>() - 0.5) * 0.003;
        [(p.x + e()) as f32, (p.y + e()) as f32, (p.z + e()) as f32]
    }

    /// What a camera above and in front sees of a box `l x w x h` turned by `yaw`: its top and
    /// the face towards the camera, sampled in proportion to their areas.
    fn box_faces(l: f64, w: f64, h: f64, yaw: f64, rng: &mut Pcg64Mcg) -> Vec<[f32; 3]> {
        let (c, s) = (yaw.cos(), yaw.sin());
        let turn = |x: f64, y: f64, z: f64| V3::new(c * x - s * y, s * x + c * y, z);
        let (top, front) = (l * w, l * h);
        (0..1500)
            .map(|_| {
                let a = rng.random::<f64>() - 0.5;
                let b = rng.random::<f64>();
                let p = if rng.random::<f64>() < top / (top + front) {
                    turn(a * l, (b - 0.5) * w, h)
                } else {
                    turn(a * l, -0.5 * w, b * h)
                };
                noisy(p, rng)
            })
            .collect()
    }

    /// The near half of a can's wall (radius `r`, `h` high) and its lid.
    fn can(r: f64, h: f64, rng: &mut Pcg64Mcg) -> Vec<[f32; 3]> {
        (0..1500)
            .map(|_| {
                let p = if rng.random::<f64>() < 0.35 {
                    let (rr, t) = (r * rng.random::<f64>().sqrt(), rng.random::<f64>() * 6.3);
                    V3::new(rr * t.cos(), rr * t.sin(), h)
                } else {
                    let t = -std::f64::consts::PI * rng.random::<f64>();
                    V3::new(r * t.cos(), r * t.sin(), h * rng.random::<f64>())
                };
                noisy(p, rng)
            })
            .collect()
    }

    /// The inside of a bowl (a spherical cap of radius `r` cut at its rim) seen from above.
    fn bowl(r: f64, rng: &mut Pcg64Mcg) -> Vec<[f32; 3]> {
        (0..1500)
            .map(|_| {
                let (t, f) = (rng.random::<f64>() * 6.3, rng.random::<f64>() * 1.2);
                let p = V3::new(
                    r * f.sin() * t.cos(),
                    r * f.sin() * t.sin(),
                    r - r * f.cos(),
                );
                noisy(p, rng)
            })
            .collect()
    }

    fn right_angle(pts: &[[f32; 3]]) -> (bool, Option<(f64, f64)>) {
        let idx: Vec<u32> = (0..pts.len() as u32).collect();
        let fit = fit_shapes(pts, None, &idx, &table(), &ShapeParams::default());
        (fit.predicates.contains(&"hasRightAngle"), fit.faces)
    }

    #[test]
    fn boxes_show_a_right_angle_and_cans_bowls_and_single_faces_do_not() {
        let mut rng = Pcg64Mcg::seed_from_u64(5);
        for _ in 0..12 {
            // Packaging over real sizes: cereal, tea and muesli boxes, standing or lying.
            let (l, w, h) = (
                rng.random_range(0.07..0.30),
                rng.random_range(0.05..0.20),
                rng.random_range(0.05..0.30),
            );
            let yaw = rng.random_range(-0.6..0.6);
            let (holds, faces) = right_angle(&box_faces(l, w, h, yaw, &mut rng));
            assert!(holds, "box {l:.2} x {w:.2} x {h:.2}: {faces:?}");
            let (r, h) = (rng.random_range(0.03..0.06), rng.random_range(0.08..0.2));
            let (holds, faces) = right_angle(&can(r, h, &mut rng));
            assert!(!holds, "can r {r:.3} h {h:.2}: {faces:?}");
            let r = rng.random_range(0.06..0.1);
            let (holds, faces) = right_angle(&bowl(r, &mut rng));
            assert!(!holds, "bowl r {r:.3}: {faces:?}");
        }
        // A book's top alone: one face, no second.
        let top: Vec<[f32; 3]> = (0..800)
            .map(|_| {
                let p = V3::new(rng.random::<f64>() * 0.2, rng.random::<f64>() * 0.28, 0.03);
                noisy(p, &mut rng)
            })
            .collect();
        let (holds, faces) = right_angle(&top);
        assert!(!holds, "{faces:?}");
        assert!(
            faces.is_some_and(|(a, b)| a > 0.95 && b < 0.05),
            "{faces:?}"
        );
    }
}

#[cfg(test)]
mod open_tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64Mcg;

    /// Objects stand 0.8 m ahead of the camera (at the origin) and 0.6 m below it, on a table
    /// `z = -0.6`, so that the camera looks down at them at about 37 degrees.
    const AT: [f64; 3] = [0.0, 0.8, -0.6];

    fn point(x: f64, y: f64, z: f64, rng: &mut Pcg64Mcg) -> [f32; 3] {
        let mut e = || (rng.random::<f64>() - 0.5) * 0.003;
        [
            (AT[0] + x + e()) as f32,
            (AT[1] + y + e()) as f32,
            (AT[2] + z + e()) as f32,
        ]
    }

    /// What the camera sees of a vessel of radius `r` and height `h`: the near half of its
    /// outside wall, and either its open inside (the far half of the inner wall, its upper
    /// part) or its lid.
    fn vessel(r: f64, h: f64, open: bool, rng: &mut Pcg64Mcg) -> Vec<[f32; 3]> {
        use std::f64::consts::PI;
        (0..1500)
            .map(|_| {
                if rng.random::<f64>() < 0.6 {
                    // t in (pi, 2 pi): the side facing the camera (towards -y).
                    let t = PI + PI * rng.random::<f64>();
                    point(r * t.cos(), r * t.sin(), h * rng.random::<f64>(), rng)
                } else if open {
                    let (t, ri) = (PI * rng.random::<f64>(), r - 0.003);
                    let z = h * (0.4 + 0.6 * rng.random::<f64>());
                    point(ri * t.cos(), ri * t.sin(), z, rng)
                } else {
                    let (rr, t) = (
                        r * rng.random::<f64>().sqrt(),
                        2.0 * PI * rng.random::<f64>(),
                    );
                    point(rr * t.cos(), rr * t.sin(), h, rng)
                }
            })
            .collect()
    }

    /// The inside of a bowl (a spherical cap of radius `r`) seen from above.
    fn bowl(r: f64, rng: &mut Pcg64Mcg) -> Vec<[f32; 3]> {
        (0..1500)
            .map(|_| {
                let (t, f) = (rng.random::<f64>() * 6.3, rng.random::<f64>() * 1.2);
                point(
                    r * f.sin() * t.cos(),
                    r * f.sin() * t.sin(),
                    r - r * f.cos(),
                    rng,
                )
            })
            .collect()
    }

    fn open(pts: &[[f32; 3]]) -> (bool, (f64, f64), Vec<&'static str>) {
        let idx: Vec<u32> = (0..pts.len() as u32).collect();
        let table = Plane {
            normal: V3::z(),
            d: -AT[2],
        };
        let fit = fit_shapes(pts, None, &idx, &table, &ShapeParams::default());
        (
            fit.predicates.contains(&"isOpen"),
            fit.inside,
            fit.predicates,
        )
    }

    #[test]
    fn cups_and_bowls_are_open_and_cans_are_not() {
        let mut rng = Pcg64Mcg::seed_from_u64(9);
        for _ in 0..10 {
            let (r, h) = (rng.random_range(0.035..0.05), rng.random_range(0.08..0.11));
            let (holds, inside, preds) = open(&vessel(r, h, true, &mut rng));
            assert!(holds, "cup r {r:.3} h {h:.3}: {inside:?} {preds:?}");
            let (holds, inside, preds) = open(&vessel(r, h + 0.03, false, &mut rng));
            assert!(!holds, "can r {r:.3} h {h:.3}: {inside:?} {preds:?}");
            let r = rng.random_range(0.06..0.1);
            let (holds, inside, preds) = open(&bowl(r, &mut rng));
            assert!(holds, "bowl r {r:.3}: {inside:?} {preds:?}");
        }
    }
}
