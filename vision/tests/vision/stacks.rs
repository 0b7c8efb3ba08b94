//! Stacks on synthetic organised clouds: a box standing on a box and a book lying on a book
//! split at the support face; a single box, a single cylinder and an open cup do not split.
//!
//! The clouds are ray-cast from a Kinect-like camera (525 px focal length, 640x480) 1 m from
//! the table and looking down at 45 degrees, with exact geometry (no noise), so each case
//! takes a few tens of milliseconds.

use vision::PointCloud;
use vision::eval::score;
use vision::grid::Grid;
use vision::segment::{SegmentParams, segment};

type V = [f64; 3];

fn sub(a: V, b: V) -> V {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: V, b: V) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn norm(a: V) -> V {
    let l = dot(a, a).sqrt();
    [a[0] / l, a[1] / l, a[2] / l]
}

/// A solid in world coordinates (metres, z up, the table top at z = 0).
#[derive(Clone, Copy)]
enum Solid {
    /// Axis-aligned box: min and max corner.
    Cuboid(V, V),
    /// Upright cylinder on the table: centre (x, y), radius, height; with `Some((wall, floor))`
    /// an open cup whose wall is `wall` thick and whose inner bottom is `floor` above the
    /// table.
    Cylinder([f64; 2], f64, f64, Option<(f64, f64)>),
}

/// Nearest hit of the ray `o + t d` (t > 0) with a box (slab method).
fn hit_box(o: V, d: V, lo: V, hi: V) -> Option<f64> {
    let (mut t0, mut t1) = (1e-9f64, f64::INFINITY);
    for k in 0..3 {
        if d[k].abs() < 1e-12 {
            if o[k] < lo[k] || o[k] > hi[k] {
                return None;
            }
            continue;
        }
        let (a, b) = ((lo[k] - o[k]) / d[k], (hi[k] - o[k]) / d[k]);
        t0 = t0.max(a.min(b));
        t1 = t1.min(a.max(b));
    }
    (t0 <= t1).then_some(t0)
}

/// Both roots of the ray with the infinite vertical cylinder of radius `r` about `c`.
fn cyl_roots(o: V, d: V, c: [f64; 2], r: f64) -> Option<(f64, f64)> {
    let (ox, oy) = (o[0] - c[0], o[1] - c[1]);
    let a = d[0] * d[0] + d[1] * d[1];
    let b = 2.0 * (ox * d[0] + oy * d[1]);
    let cc = ox * ox + oy * oy - r * r;
    let disc = b * b - 4.0 * a * cc;
    (a > 0.0 && disc >= 0.0).then(|| {
        let s = disc.sqrt();
        ((-b - s) / (2.0 * a), (-b + s) / (2.0 * a))
    })
}

/// Nearest hit of the ray with a cylinder (outer wall, top or rim, inner wall, inner bottom).
fn hit_cylinder(o: V, d: V, c: [f64; 2], r: f64, h: f64, cup: Option<(f64, f64)>) -> Option<f64> {
    let at = |t: f64| [o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]];
    let rad = |p: V| ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2)).sqrt();
    let mut best = f64::INFINITY;
    let mut take = |t: f64, ok: bool| {
        if ok && t > 1e-9 && t < best {
            best = t;
        }
    };
    if let Some((t, _)) = cyl_roots(o, d, c, r) {
        let z = at(t)[2];
        take(t, (0.0..=h).contains(&z));
    }
    let ri = cup.map_or(0.0, |(wall, _)| r - wall);
    if d[2].abs() > 1e-12 {
        let t = (h - o[2]) / d[2];
        let q = rad(at(t));
        take(t, q <= r && q >= ri);
    }
    if let Some((_, floor)) = cup {
        if let Some((a, b)) = cyl_roots(o, d, c, ri) {
            for t in [a, b] {
                let z = at(t)[2];
                take(t, z >= floor && z <= h);
            }
        }
        if d[2].abs() > 1e-12 {
            let t = (floor - o[2]) / d[2];
            take(t, rad(at(t)) <= ri);
        }
    }
    best.is_finite().then_some(best)
}

/// The camera: at 0.7 m height, 0.7 m in front of the scene's centre, looking at it.
/// Returns the organised cloud with the mOSD label convention (1 table, 20 + 10 k solid k).
fn render(solids: &[Solid]) -> PointCloud {
    let (w, h, f) = (640usize, 480usize, 525.0);
    let eye: V = [0.0, -0.7, 0.7];
    let zc = norm([0.0, 0.7, -0.7]);
    let xc: V = [1.0, 0.0, 0.0];
    // y (image down) = z x x.
    let yc: V = [
        zc[1] * xc[2] - zc[2] * xc[1],
        zc[2] * xc[0] - zc[0] * xc[2],
        zc[0] * xc[1] - zc[1] * xc[0],
    ];
    let mut points = Vec::with_capacity(w * h);
    let mut labels = Vec::with_capacity(w * h);
    for v in 0..h {
        for u in 0..w {
            let (a, b) = ((u as f64 - 319.5) / f, (v as f64 - 239.5) / f);
            let d = [
                xc[0] * a + yc[0] * b + zc[0],
                xc[1] * a + yc[1] * b + zc[1],
                xc[2] * a + yc[2] * b + zc[2],
            ];
            let mut best = (f64::INFINITY, 0u32);
            // The table: 1.2 m x 1 m.
            if d[2] < 0.0 {
                let t = -eye[2] / d[2];
                let (x, y) = (eye[0] + t * d[0], eye[1] + t * d[1]);
                if x.abs() < 0.6 && y.abs() < 0.5 {
                    best = (t, 1);
                }
            }
            for (k, s) in solids.iter().enumerate() {
                let t = match *s {
                    Solid::Cuboid(lo, hi) => hit_box(eye, d, lo, hi),
                    Solid::Cylinder(c, r, ht, cup) => hit_cylinder(eye, d, c, r, ht, cup),
                };
                if let Some(t) = t {
                    if t < best.0 {
                        best = (t, 20 + 10 * k as u32);
                    }
                }
            }
            if best.0.is_finite() {
                let p = [
                    eye[0] + best.0 * d[0],
                    eye[1] + best.0 * d[1],
                    eye[2] + best.0 * d[2],
                ];
                let q = sub(p, eye);
                points.push([dot(q, xc) as f32, dot(q, yc) as f32, dot(q, zc) as f32]);
                labels.push(best.1);
            } else {
                points.push([f32::NAN; 3]);
                labels.push(0);
            }
        }
    }
    let mut c = PointCloud::from_points(points);
    c.width = w;
    c.height = h;
    c.labels = Some(labels);
    c
}

/// `mlnc perceive --model table`'s segmentation settings.
fn params() -> SegmentParams {
    vision::PerceiveParams::recording().segment
}

/// Segments, and solids matched at IoU >= 0.5 of all solids.
fn run(solids: &[Solid], p: &SegmentParams) -> (usize, usize, usize, String) {
    let c = render(solids);
    let grid = Grid::of_cloud(&c, &vision::depth::Intrinsics::default());
    let s = segment(&c, grid, p).unwrap();
    let sc = score(c.labels.as_ref().unwrap(), &s.point_labels);
    let sizes: Vec<usize> = s.segments.iter().map(|x| x.points.len()).collect();
    (
        s.segments.len(),
        sc.matched,
        sc.objects,
        format!("segments {sizes:?}, best IoU {:?}", sc.best_iou),
    )
}

fn no_split() -> SegmentParams {
    SegmentParams {
        stack_min_face: f64::INFINITY,
        ..params()
    }
}

// The solids stand right of the camera's axis, so that their left sides face it.

/// A 30 x 20 x 8 cm box lying on the table and a 16 x 12 x 12 cm box standing on it, set back
/// 5 cm from its front (a strip of its top shows there) and with its left side 2 mm inside the
/// lower one's: region growing makes the two left sides one patch, and without the split that
/// patch joins the boxes.
fn box_on_box() -> Vec<Solid> {
    vec![
        Solid::Cuboid([0.05, -0.10, 0.0], [0.35, 0.10, 0.08]),
        Solid::Cuboid([0.052, -0.05, 0.08], [0.21, 0.07, 0.20]),
    ]
}

/// A 24 x 17 x 3 cm book and a 22 x 15 x 3 cm one lying on it, offset 3 cm back (a strip of
/// the lower cover shows in front; the upper one overhangs at the back) and 5 mm to the right.
fn book_on_book() -> Vec<Solid> {
    vec![
        Solid::Cuboid([0.06, -0.085, 0.0], [0.30, 0.085, 0.03]),
        Solid::Cuboid([0.065, -0.055, 0.03], [0.285, 0.095, 0.06]),
    ]
}

#[test]
fn a_box_standing_on_a_box_splits_at_its_top_face() {
    let (n, m, t, what) = run(&box_on_box(), &params());
    assert_eq!((n, m, t), (2, 2, 2), "{what}");
}

#[test]
fn a_book_on_a_book_comes_apart() {
    let (n, m, t, what) = run(&book_on_book(), &params());
    assert_eq!((n, m, t), (2, 2, 2), "{what}");
}

#[test]
fn without_the_split_the_stacks_merge() {
    // The control: the cases above test the split, not a seam the merging keeps anyway.
    for (name, scene) in [("box", box_on_box()), ("book", book_on_book())] {
        let (n, _, _, what) = run(&scene, &no_split());
        assert_eq!(n, 1, "{name} on {name} without the split: {what}");
    }
}

#[test]
fn a_single_box_does_not_split() {
    // 20 x 14 x 12 cm: its top is a level face 12 cm up with nothing on it.
    let scene = [Solid::Cuboid([0.10, -0.07, 0.0], [0.30, 0.07, 0.12])];
    let (n, m, t, what) = run(&scene, &params());
    assert_eq!((n, m, t), (1, 1, 1), "{what}");
}

#[test]
fn a_single_cylinder_and_an_open_cup_do_not_split() {
    let tin = [Solid::Cylinder([0.15, 0.0], 0.05, 0.10, None)];
    let (n, m, t, what) = run(&tin, &params());
    assert_eq!((n, m, t), (1, 1, 1), "tin: {what}");
    // An open cup 12 cm wide with its inner bottom 2 cm up: a level face above the minimum
    // height and larger than the minimum face, with the inner wall rising from it all round.
    // The wall encloses it, so nothing splits off.
    let cup = [Solid::Cylinder(
        [0.15, 0.0],
        0.06,
        0.09,
        Some((0.005, 0.02)),
    )];
    let (n, _, _, what) = run(&cup, &params());
    assert_eq!(n, 1, "cup: {what}");
    // The control: without the enclosure test the inner wall splits off its bottom.
    let open = SegmentParams {
        stack_enclosed: 1.1,
        ..params()
    };
    let (n, _, _, what) = run(&cup, &open);
    assert_eq!(n, 2, "cup without the enclosure test: {what}");
}
