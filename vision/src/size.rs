//! Size predicates per segment: `isLong`, `isLarge`, `isTall`, `isVeryTall`, `isThin`, from
//! the segment's points in the support plane's frame, and `isWide`, `isNarrow`, from the circle
//! fitted to its outline for `hasCircle`.
//!
//! The points are projected onto the support plane (its in-plane axes `u`, `v`); the
//! footprint's principal axis (2D PCA of the projected points) is its length direction, the
//! perpendicular its width direction. Extents are trimmed ranges (from the `trim` to the
//! `1 - trim` quantile along each axis) so that a few stray points at a depth edge do not make
//! a segment longer; the height is the `1 - trim` quantile of the points' distances above the
//! plane. Each predicate is one threshold on these measures, named after what it separates
//! among objects on a table (sizes in metres):
//!
//! - `isLong`: length at least `long_ratio` times the width (pens, spatulas and cutlery seen
//!   whole are four to ten times longer than wide; plates and bowls are round, a book at most
//!   twice as long as wide). A segment that shows only part of an object measures that part:
//!   the handle end of a fork lying flat is a short blob, not long;
//! - `isLarge`: at least `large_width` across in the width direction (plates, books, pots,
//!   pans and most bowls are more than a hand wide; cups, cutlery and pens are not);
//! - `isTall`: its top at least `tall_height` above the plane (cups, pots, glasses and
//!   standing boxes; plates, cutlery, pens and books lying flat stay lower, and so do the
//!   rims of bowls and pans, 4-7 cm high);
//! - `isWide`: the segment's round outline (the circle `hasCircle` fitted, when it holds) has
//!   a radius of at least `wide_radius`: pots, pans and plates, not bowls or cups. A vessel
//!   seen from the front often becomes two segments, its near wall and its far inner wall,
//!   each an arc: the arc's footprint is narrower than the vessel (not `isLarge`), but the
//!   circle through it has the vessel's radius. A thin straight segment (a pen) fits a large
//!   circle too, as a nearly straight arc, so `isWide` fires on most pens; `isLong` tells
//!   them apart;
//! - `isVeryTall`: its top at least `very_tall_height` above the plane: packaging standing
//!   upright (a standing cereal, tea or muesli box, a carton), tall tins, bottles and tubes;
//!   not a cup or a mug (8-11 cm), a bowl or a tub;
//! - `isThin`: its own thickness (its top above its lowest point, so that a book lying on
//!   another book measures itself) under `thin_thickness`: a book lying flat (1.5-4 cm), a
//!   plate, cutlery; not a box lying flat (real packaging lies 5.5 cm high and more);
//! - `isNarrow`: the circle fitted for `hasCircle` has a radius under `narrow_radius`: a cup,
//!   a can, a bottle (3-5 cm); not a bowl, a tub or a pot (7 cm and more).
//!
//! The thresholds come from real Kinect captures (`../shared/data/real/`: 71 labelled real
//! boxes standing, lying and stacked, and the labelled shared captures' books, bowls, tub, tins
//! and cans); EVALUATION.md has the measures per class, real against simulated.
//!
//! What the camera does not see is not measured: a segment is the visible part of an object,
//! so a pot split into two segments has two smaller footprints.

use crate::geom::{V3, v3};
use crate::ransac::Plane;

/// Thresholds of the size predicates (metres, except the ratio).
#[derive(Debug, Clone, PartialEq)]
pub struct SizeParams {
    /// `isLong` holds when length >= `long_ratio` x width.
    pub long_ratio: f64,
    /// `isLarge` holds when the width (the footprint's narrow extent) is at least this.
    pub large_width: f64,
    /// `isTall` holds when the segment's top is at least this high above the support plane.
    pub tall_height: f64,
    /// `isWide` holds when the circle fitted to the segment's outline (`hasCircle`) has at
    /// least this radius (a thin straight outline, a pen's, fits a large circle too).
    pub wide_radius: f64,
    /// `isVeryTall` holds when the segment's top is at least this high above the plane.
    pub very_tall_height: f64,
    /// `isThin` holds when the segment's thickness (its top above its own bottom) is under
    /// this.
    pub thin_thickness: f64,
    /// `isNarrow` holds when the circle fitted for `hasCircle` has a radius under this.
    pub narrow_radius: f64,
    /// The share of points trimmed at each end of every extent and at the top (robustness to
    /// stray points).
    pub trim: f64,
}

impl Default for SizeParams {
    fn default() -> Self {
        SizeParams {
            // Between a book (at most 2:1) and a spatula (4:1) or a knife (8:1).
            long_ratio: 3.0,
            // A hand's width: wider than a cup (7-9 cm) or a spatula's blade, narrower than a
            // plate, a book or a pot.
            large_width: 0.10,
            // Above a lying book (up to 4.5 cm), a plate's rim and the rim of a bowl or a pan
            // (mostly 4-7 cm); a cup (8 cm and more), a pot or a standing box reach it.
            tall_height: 0.08,
            // 18 cm across: a saucepan (18-24 cm), a frying pan or a plate is wider, a bowl
            // (12-18 cm) or a cup narrower.
            wide_radius: 0.09,
            // Real mugs are 8-11 cm high (the real mug: 9.7 cm), real bowls and tubs at most
            // 11 cm; real packaging standing up is 13.5 cm and more (real boxes: 13.5-27 cm),
            // a real can 12.7 cm.
            very_tall_height: 0.12,
            // Real boxes lying flat measure 4.2 cm thick and more (tops 5.5-7.5 cm above the
            // table, the segment starting 7 mm above it; a box on a box hides its own bottom
            // edge), real books lying flat 0.5-3 cm (a book 4 cm thick measures 3.3 cm).
            thin_thickness: 0.038,
            // Real cups, cans and bottles fit circles of 3-5 cm, real bowls and tubs 7.5-9 cm.
            narrow_radius: 0.06,
            trim: 0.02,
        }
    }
}

impl SizeParams {
    /// When each predicate holds, one `(predicate, condition)` per predicate in the order of
    /// [`Size::predicates`], e.g. `("isLong", "length >= 3 x width")`.
    pub fn rules(&self) -> [(&'static str, String); 7] {
        // The values as given (metres), not rounded: 0.125 m must not read as 12 cm.
        [
            ("isLong", format!("length >= {} x width", self.long_ratio)),
            ("isLarge", format!("width >= {} m", self.large_width)),
            ("isTall", format!("height >= {} m", self.tall_height)),
            ("isWide", format!("circle radius >= {} m", self.wide_radius)),
            (
                "isVeryTall",
                format!("height >= {} m", self.very_tall_height),
            ),
            ("isThin", format!("thickness < {} m", self.thin_thickness)),
            (
                "isNarrow",
                format!("circle radius < {} m", self.narrow_radius),
            ),
        ]
    }
}

/// The measured size of one segment and the predicates that hold.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Size {
    /// Extent along the footprint's principal axis (metres).
    pub length: f64,
    /// Extent across it, in the support plane (metres).
    pub width: f64,
    /// Height of the segment's top above the support plane (metres).
    pub height: f64,
    /// Its top above its own bottom (metres): the height less that of its lowest points.
    pub thickness: f64,
    /// The predicates that hold, in the order of [`SizeParams::rules`].
    pub predicates: Vec<&'static str>,
}

/// Measures the segment `segment` (indices into `points`) in the frame of the support plane
/// (`plane`, with in-plane axes `u` and `v`). `circle_radius` is the radius of the circle
/// fitted to its outline when `hasCircle` holds ([`crate::shapes::Shapes::circle_radius`]).
/// Fewer than three finite points measure zero and no predicate holds.
pub fn measure(
    points: &[[f32; 3]],
    segment: &[u32],
    plane: &Plane,
    u: &V3,
    v: &V3,
    circle_radius: Option<f64>,
    params: &SizeParams,
) -> Size {
    let pts: Vec<V3> = segment
        .iter()
        .filter_map(|&i| points.get(i as usize))
        .map(v3)
        .filter(|p| p.iter().all(|x| x.is_finite()))
        .collect();
    if pts.len() < 3 {
        return Size::default();
    }
    let flat: Vec<[f64; 2]> = pts.iter().map(|p| [p.dot(u), p.dot(v)]).collect();
    let trim = params.trim.clamp(0.0, 0.49);
    let (a, b) = principal_axes(&core(&flat, trim));
    let along: Vec<f64> = flat.iter().map(|q| q[0] * a[0] + q[1] * a[1]).collect();
    let across: Vec<f64> = flat.iter().map(|q| q[0] * b[0] + q[1] * b[1]).collect();
    let heights: Vec<f64> = pts.iter().map(|p| plane.signed_distance(p)).collect();
    let length = trimmed_range(along, trim);
    let width = trimmed_range(across, trim);
    let height = quantile(heights.clone(), 1.0 - trim).max(0.0);
    let thickness = (height - quantile(heights, trim).max(0.0)).max(0.0);
    let mut predicates = Vec::new();
    if length >= params.long_ratio * width && length > 0.0 {
        predicates.push("isLong");
    }
    if width >= params.large_width {
        predicates.push("isLarge");
    }
    if height >= params.tall_height {
        predicates.push("isTall");
    }
    if circle_radius.is_some_and(|r| r >= params.wide_radius) {
        predicates.push("isWide");
    }
    if height >= params.very_tall_height {
        predicates.push("isVeryTall");
    }
    if thickness < params.thin_thickness {
        predicates.push("isThin");
    }
    if circle_radius.is_some_and(|r| r < params.narrow_radius) {
        predicates.push("isNarrow");
    }
    Size {
        length,
        width,
        height,
        thickness,
        predicates,
    }
}

/// The points nearest the median: all but the `trim` share farthest from it (the axes of a
/// covariance follow a few far strays).
fn core(q: &[[f64; 2]], trim: f64) -> Vec<[f64; 2]> {
    let median = [0, 1].map(|k| quantile(q.iter().map(|p| p[k]).collect(), 0.5));
    let dist = |p: &[f64; 2]| (p[0] - median[0]).hypot(p[1] - median[1]);
    let limit = quantile(q.iter().map(dist).collect(), 1.0 - trim);
    q.iter().filter(|p| dist(p) <= limit).copied().collect()
}

/// The unit principal axis of 2D points and its perpendicular (the larger eigenvector of their
/// covariance first); for a round footprint any direction.
fn principal_axes(q: &[[f64; 2]]) -> ([f64; 2], [f64; 2]) {
    let n = q.len() as f64;
    let (mx, my) = q
        .iter()
        .fold((0.0, 0.0), |(x, y), p| (x + p[0] / n, y + p[1] / n));
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in q {
        let (dx, dy) = (p[0] - mx, p[1] - my);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    // The angle of the major axis of a 2x2 symmetric matrix, in closed form.
    let theta = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let a = [theta.cos(), theta.sin()];
    (a, [-a[1], a[0]])
}

/// The `p` quantile of `xs` (nearest rank; `xs` not empty).
fn quantile(mut xs: Vec<f64>, p: f64) -> f64 {
    let k = ((xs.len() - 1) as f64 * p.clamp(0.0, 1.0)).round() as usize;
    let (_, x, _) = xs.select_nth_unstable_by(k, f64::total_cmp);
    *x
}

/// The range from the `trim` to the `1 - trim` quantile of `xs` (not empty).
fn trimmed_range(xs: Vec<f64>, trim: f64) -> f64 {
    let lo = quantile(xs.clone(), trim);
    let hi = quantile(xs, 1.0 - trim);
    (hi - lo).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64Mcg;

    /// A table plane z = 0.7 (normal up) with its axes, and points sampled on a body.
    fn table() -> (Plane, V3, V3) {
        let plane = Plane {
            normal: V3::z(),
            d: -0.7,
        };
        (plane, V3::x(), V3::y())
    }

    fn measure_all(pts: &[[f32; 3]], params: &SizeParams) -> Size {
        let (plane, u, v) = table();
        let idx: Vec<u32> = (0..pts.len() as u32).collect();
        measure(pts, &idx, &plane, &u, &v, None, params)
    }

    /// Points filling a box of `l x w x h` on the table, rotated by `yaw` about the vertical.
    fn boxed(l: f64, w: f64, h: f64, yaw: f64, n: usize, rng: &mut Pcg64Mcg) -> Vec<[f32; 3]> {
        let (c, s) = (yaw.cos(), yaw.sin());
        (0..n)
            .map(|_| {
                let x = (rng.random::<f64>() - 0.5) * l;
                let y = (rng.random::<f64>() - 0.5) * w;
                let z = rng.random::<f64>() * h;
                [
                    (0.3 + c * x - s * y) as f32,
                    (-0.1 + s * x + c * y) as f32,
                    (0.7 + z) as f32,
                ]
            })
            .collect()
    }

    /// Points on the top of a disc of radius `r` at height `h` (a plate seen from above).
    fn disc(r: f64, h: f64, n: usize, rng: &mut Pcg64Mcg) -> Vec<[f32; 3]> {
        (0..n)
            .map(|_| {
                let rr = r * rng.random::<f64>().sqrt();
                let t = rng.random::<f64>() * std::f64::consts::TAU;
                [
                    (rr * t.cos()) as f32,
                    (rr * t.sin()) as f32,
                    (0.7 + h * rng.random::<f64>()) as f32,
                ]
            })
            .collect()
    }

    #[test]
    fn known_shapes_have_their_sizes_and_predicates() {
        let p = SizeParams::default();
        let mut rng = Pcg64Mcg::seed_from_u64(7);
        // A knife: 20 x 2 x 1.5 cm at any yaw is long, not large, not tall.
        for yaw in [0.0, 0.4, 1.3, 2.9] {
            let s = measure_all(&boxed(0.20, 0.02, 0.015, yaw, 2000, &mut rng), &p);
            assert!((s.length - 0.20).abs() < 0.012, "{yaw}: {s:?}");
            assert!((s.width - 0.02).abs() < 0.003, "{yaw}: {s:?}");
            assert_eq!(s.predicates, ["isLong", "isThin"], "{yaw}");
        }
        // A plate: a disc of radius 13 cm, 2.5 cm high: large and thin.
        let s = measure_all(&disc(0.13, 0.025, 4000, &mut rng), &p);
        assert!(
            s.length > 0.22 && s.length < 0.27 && s.width > 0.22,
            "{s:?}"
        );
        assert_eq!(s.predicates, ["isLarge", "isThin"]);
        // A book: 21 x 28 x 3 cm: large, not long (4:3), thin.
        let s = measure_all(&boxed(0.28, 0.21, 0.03, 0.7, 4000, &mut rng), &p);
        assert_eq!(s.predicates, ["isLarge", "isThin"], "{s:?}");
        assert!((s.thickness - 0.03).abs() < 0.003, "{s:?}");
        // A cereal box lying flat, 25 x 18 x 6 cm: large, not thin.
        let s = measure_all(&boxed(0.25, 0.18, 0.06, 0.3, 4000, &mut rng), &p);
        assert_eq!(s.predicates, ["isLarge"], "{s:?}");
        // The same book lying on that box: its thickness is its own, its top the stack's.
        let mut on_box = boxed(0.28, 0.21, 0.03, 0.7, 4000, &mut rng);
        on_box.iter_mut().for_each(|q| q[2] += 0.06);
        let s = measure_all(&on_box, &p);
        assert_eq!(s.predicates, ["isLarge", "isTall", "isThin"], "{s:?}");
        assert!((s.height - 0.09).abs() < 0.003, "{s:?}");
        // A cup: 8 cm across, 9.5 cm high: tall only.
        let s = measure_all(&boxed(0.08, 0.08, 0.095, 0.2, 3000, &mut rng), &p);
        assert!((s.height - 0.095).abs() < 0.005, "{s:?}");
        assert_eq!(s.predicates, ["isTall"]);
        // A pot: 22 cm across, 12 cm high: large and tall.
        let s = measure_all(&disc(0.11, 0.12, 4000, &mut rng), &p);
        assert_eq!(s.predicates, ["isLarge", "isTall"], "{s:?}");
        // A spatula 30 x 7 cm, flat: long and thin; a standing box 20 x 7 x 25 cm: very tall,
        // not long.
        let s = measure_all(&boxed(0.30, 0.07, 0.02, 0.0, 2000, &mut rng), &p);
        assert_eq!(s.predicates, ["isLong", "isThin"], "{s:?}");
        let s = measure_all(&boxed(0.20, 0.07, 0.25, 0.0, 2000, &mut rng), &p);
        assert_eq!(s.predicates, ["isTall", "isVeryTall"], "{s:?}");
    }

    /// Points on a quarter of a vertical cylinder's wall (radius `r`, `h` high, standing on
    /// the table, facing `yaw`), 1 mm of noise, with their radial normals: the near wall of a
    /// vessel that the camera sees as a segment of its own.
    fn arc_wall(
        r: f64,
        h: f64,
        yaw: f64,
        n: usize,
        rng: &mut Pcg64Mcg,
    ) -> Vec<([f32; 3], [f32; 3])> {
        (0..n)
            .map(|_| {
                let t = yaw + (rng.random::<f64>() - 0.5) * std::f64::consts::FRAC_PI_2;
                let rr = r + (rng.random::<f64>() - 0.5) * 0.002;
                let z = 0.7 + h * rng.random::<f64>();
                let p = [(0.2 + rr * t.cos()) as f32, (rr * t.sin()) as f32, z as f32];
                (p, [t.cos() as f32, t.sin() as f32, 0.0])
            })
            .collect()
    }

    #[test]
    fn wide_follows_the_circle_through_an_arc_not_its_footprint() {
        use crate::shapes::{ShapeParams, fit_shapes};
        let p = SizeParams::default();
        let (plane, u, v) = table();
        let mut rng = Pcg64Mcg::seed_from_u64(11);
        // Cups, bowls, pots and pans: their radius decides, whatever the side seen.
        for (r, wide) in [(0.04, false), (0.075, false), (0.11, true), (0.13, true)] {
            for _ in 0..4 {
                let yaw = rng.random::<f64>() * std::f64::consts::TAU;
                let wall = arc_wall(r, 0.05, yaw, 1500, &mut rng);
                let (pts, nrm): (Vec<_>, Vec<_>) = wall.into_iter().unzip();
                let idx: Vec<u32> = (0..pts.len() as u32).collect();
                let fit = fit_shapes(&pts, Some(&nrm), &idx, &plane, &ShapeParams::default());
                let radius = fit.circle_radius().expect("an arc has a circle");
                assert!((radius - r).abs() < 0.1 * r, "{r} at {yaw}: {radius}");
                let s = measure(&pts, &idx, &plane, &u, &v, fit.circle_radius(), &p);
                assert_eq!(
                    s.predicates.contains(&"isWide"),
                    wide,
                    "{r} at {yaw}: {s:?}"
                );
                // A cup's wall fits a narrow circle, a bowl's, a tub's or a pot's does not.
                assert_eq!(
                    s.predicates.contains(&"isNarrow"),
                    r < 0.06,
                    "{r} at {yaw}: {s:?}"
                );
                // A quarter arc is at most r (1 - cos 45) across: never large by its footprint.
                assert!(!s.predicates.contains(&"isLarge"), "{r}: {s:?}");
            }
        }
        // No circle (hasCircle does not hold), no isWide; the threshold moves it.
        let pts = arc_wall(0.11, 0.05, 0.0, 500, &mut rng);
        let pts: Vec<[f32; 3]> = pts.into_iter().map(|(q, _)| q).collect();
        let idx: Vec<u32> = (0..pts.len() as u32).collect();
        let wide = |circle: Option<f64>, params: &SizeParams| {
            let s = measure(&pts, &idx, &plane, &u, &v, circle, params);
            s.predicates.contains(&"isWide")
        };
        let narrow = SizeParams {
            wide_radius: 0.12,
            ..p.clone()
        };
        assert!(wide(Some(0.11), &p));
        assert!(!wide(None, &p));
        assert!(!wide(Some(0.11), &narrow));
        // A circle fitted below hasCircle's share gives no radius to measure.
        let circle = crate::ransac::Circle {
            center: V3::zeros(),
            normal: V3::z(),
            radius: 0.11,
        };
        let mut fit = crate::shapes::Shapes {
            circle: Some((circle, 0.4)),
            ..Default::default()
        };
        assert_eq!(fit.circle_radius(), None);
        fit.predicates.push("hasCircle");
        assert_eq!(fit.circle_radius(), Some(0.11));
    }

    #[test]
    fn thresholds_move_the_predicates_and_stray_points_do_not() {
        let mut rng = Pcg64Mcg::seed_from_u64(3);
        let mut pts = boxed(0.12, 0.05, 0.05, 0.0, 2000, &mut rng);
        let p = SizeParams::default();
        // 12 x 5 cm is 2.4:1, not long at 3, long at 2.
        assert!(measure_all(&pts, &p).predicates.is_empty());
        let loose = SizeParams {
            long_ratio: 2.0,
            large_width: 0.04,
            tall_height: 0.04,
            ..p.clone()
        };
        assert_eq!(
            measure_all(&pts, &loose).predicates,
            ["isLong", "isLarge", "isTall"]
        );
        // Ten flyers half a metre away and above (1 in 200) move nothing past the trim.
        let before = measure_all(&pts, &p);
        pts.extend((0..10).map(|k| [0.8 + 0.01 * k as f32, 0.5, 1.2]));
        let after = measure_all(&pts, &p);
        assert!(
            (after.length - before.length).abs() < 0.01,
            "{before:?} {after:?}"
        );
        assert!(
            (after.height - before.height).abs() < 0.01,
            "{before:?} {after:?}"
        );
        assert_eq!(after.predicates, before.predicates);
    }

    #[test]
    fn degenerate_segments_measure_without_panicking() {
        let p = SizeParams::default();
        let (plane, u, v) = table();
        let one = [[0.0f32, 0.0, 0.8]];
        for (pts, idx) in [
            (&one[..], &[][..]),
            (&one[..], &[0][..]),
            // Out-of-range indices and non-finite points are skipped.
            (&one[..], &[0, 5, 9][..]),
            (&[[f32::NAN, 0.0, 0.8]; 5][..], &[0, 1, 2, 3, 4][..]),
        ] {
            assert_eq!(
                measure(pts, idx, &plane, &u, &v, Some(0.2), &p),
                Size::default()
            );
        }
        // All points at one spot: zero extents; one above the plane: tall, not long.
        let same = [[0.1f32, 0.1, 0.8]; 50];
        let idx: Vec<u32> = (0..50).collect();
        let s = measure(&same, &idx, &plane, &u, &v, None, &p);
        assert_eq!((s.length, s.width), (0.0, 0.0));
        assert_eq!(s.predicates, ["isTall", "isThin"]);
        // Points on a line: zero width, long.
        let line: Vec<[f32; 3]> = (0..50).map(|k| [0.002 * k as f32, 0.0, 0.71]).collect();
        let s = measure(&line, &idx, &plane, &u, &v, None, &p);
        assert!(s.width < 1e-6 && s.length > 0.09, "{s:?}");
        assert_eq!(s.predicates, ["isLong", "isThin"]);
    }
}
