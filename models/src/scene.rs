//! Scenes: a table, 1 to 6 objects placed by context with its conventions (plus variation,
//! clutter and occlusion), and a Kinect-like camera looking down at them.
//!
//! Table frame: x right (as the robot sees it), y away from the robot, z up, the table top at
//! `z = 0`. The conventions: on a set table the fork lies left of the plate, the knife right of
//! it, the spoon above it (beyond it, farther from the robot), a cup or glass above right; in a
//! kitchen the spatula lies right of the pot, the pan left of it, a bowl above it; in a study the
//! pen lies right of the book (or on it), the cup above left.

use crate::objects::{Cutlery, Kind, Material, Object, Shape};
use crate::render::Sensor;
use crate::rng::Rng;
use vision::depth::Intrinsics;
use vision::geom::V3;

/// Where a scene is set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Context {
    /// A set dining table.
    Table,
    /// A kitchen counter.
    Kitchen,
    /// A desk.
    Study,
}

impl Context {
    /// Every context.
    pub const ALL: [Context; 3] = [Context::Table, Context::Kitchen, Context::Study];

    /// The constant naming it in `.db` files (`scene(Table)`).
    pub fn name(self) -> &'static str {
        match self {
            Context::Table => "Table",
            Context::Kitchen => "Kitchen",
            Context::Study => "Study",
        }
    }

    /// The kinds set in this context, the anchor (placed first, the others by it) first, with
    /// how likely each is to be in a scene.
    fn pool(self) -> &'static [(Kind, f64)] {
        match self {
            Context::Table => &[
                (Kind::Plate, 1.0),
                (Kind::Fork, 0.8),
                (Kind::Knife, 0.8),
                (Kind::Spoon, 0.6),
                (Kind::Cup, 0.5),
                (Kind::Glass, 0.4),
                (Kind::Bowl, 0.4),
            ],
            Context::Kitchen => &[
                (Kind::Pot, 1.0),
                (Kind::Spatula, 0.8),
                (Kind::Pan, 0.6),
                (Kind::Bowl, 0.5),
                (Kind::Knife, 0.4),
                (Kind::Cup, 0.3),
                (Kind::Box, 0.3),
            ],
            Context::Study => &[
                (Kind::Book, 1.0),
                (Kind::Pen, 0.9),
                (Kind::Cup, 0.6),
                (Kind::Book, 0.4),
                (Kind::Glass, 0.3),
                (Kind::Pen, 0.3),
            ],
        }
    }
}

/// How a scene was composed and sensed.
///
/// The [`Context`] says where a scene is set, and so which `scene(..)` constant it carries and
/// which model learns from it; the setting says how it was made, which no model sees. It is a
/// separate enum, not a fourth context, because the contexts are the databases' `context =
/// {Table, Kitchen, Study}` and the per-context models: a tabletop scene is a table scene to
/// every learner, and only its composition and its sensor differ.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Setting {
    /// A context's objects placed by its conventions ([`generate`]), seen through
    /// [`Sensor::default`].
    Conventions,
    /// What real Kinect tabletop captures show (mOSD, OSD): packaging boxes, books, cups,
    /// bowls, tubs, cans, tins, bottles, side by side, in front of each other and stacked
    /// ([`crate::tabletop::generate`]), seen through [`Sensor::tabletop`]; context Table.
    Tabletop,
}

impl Setting {
    /// The sensor the scenes of this setting are rendered through.
    pub fn sensor(self) -> Sensor {
        match self {
            Setting::Conventions => Sensor::default(),
            Setting::Tabletop => Sensor::tabletop(),
        }
    }
}

/// The table top: a rectangle of the `z = 0` plane.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// x range.
    pub x: [f64; 2],
    /// y range.
    pub y: [f64; 2],
    /// Base colour.
    pub color: [u8; 3],
}

impl Table {
    /// A table top reaching `x` (a range) left and right of the origin, 0.32-0.45 m in front
    /// of it and `far` (a range) behind it, in one of the tables' colours.
    pub(crate) fn draw(x: [f64; 2], far: [f64; 2], rng: &mut Rng) -> Table {
        Table {
            x: [-rng.range(x[0], x[1]), rng.range(x[0], x[1])],
            y: [-rng.range(0.32, 0.45), rng.range(far[0], far[1])],
            color: pick(
                rng,
                &[
                    [150, 110, 70],
                    [205, 170, 120],
                    [225, 225, 220],
                    [120, 120, 125],
                ],
            ),
        }
    }
}

/// Where the camera looks: the objects' mean position on the table, jittered by 3 cm.
pub(crate) fn aim(objects: &[Object], rng: &mut Rng) -> V3 {
    let n = objects.len().max(1) as f64;
    let mut target = objects.iter().fold(V3::zeros(), |a, o| a + o.pos) / n;
    target.z = 0.0;
    target + V3::new(rng.normal() * 0.03, rng.normal() * 0.03, 0.0)
}

/// A pinhole camera in the table frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    /// Optical centre.
    pub position: V3,
    /// Camera axes in the table frame: x (image right), y (image down), z (optical axis).
    pub axes: [V3; 3],
    /// Focal lengths, principal point, image size.
    pub intrinsics: Intrinsics,
}

impl Camera {
    /// A camera at `distance` from `target`, looking down at it at `pitch` below the horizon,
    /// turned by `yaw` about the vertical (0 = looking along +y) and rolled by `roll`
    /// (radians).
    pub fn looking_at(target: V3, distance: f64, pitch: f64, yaw: f64, roll: f64) -> Camera {
        let (sp, cp) = pitch.sin_cos();
        let (sy, cy) = yaw.sin_cos();
        let z = V3::new(sy * cp, cy * cp, -sp);
        // Straight down, the horizon gives no right: take it from the yaw.
        let right = if pitch.cos().abs() < 1e-9 {
            V3::new(cy, -sy, 0.0)
        } else {
            z.cross(&V3::z()).normalize()
        };
        let down = z.cross(&right);
        let (sr, cr) = roll.sin_cos();
        let x = right * cr + down * sr;
        let y = z.cross(&x);
        Camera {
            position: target - z * distance,
            axes: [x, y, z],
            intrinsics: Intrinsics::default(),
        }
    }
}

/// A scene: context, table, objects and camera.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// Where it is set.
    pub context: Context,
    /// How it was composed, and so which sensor sees it.
    pub setting: Setting,
    /// The table top.
    pub table: Table,
    /// The objects (their index is their ground-truth id, see [`mod@crate::render`]).
    pub objects: Vec<Object>,
    /// The camera.
    pub camera: Camera,
    /// Camera distance to the scene centre and pitch in degrees (as drawn).
    pub view: [f64; 2],
}

/// A rectangle on the table: centre, half extents, yaw.
pub(crate) type Rect = ([f64; 2], [f64; 2], f64);

/// Whether two oriented rectangles overlap (separating axis test).
pub(crate) fn overlap(a: &Rect, b: &Rect) -> bool {
    let axes = |r: &Rect| {
        let (s, c) = r.2.sin_cos();
        [[c, s], [-s, c]]
    };
    let d = [b.0[0] - a.0[0], b.0[1] - a.0[1]];
    let radius = |r: &Rect, n: [f64; 2]| {
        let [u, v] = axes(r);
        r.1[0] * (u[0] * n[0] + u[1] * n[1]).abs() + r.1[1] * (v[0] * n[0] + v[1] * n[1]).abs()
    };
    axes(a)
        .into_iter()
        .chain(axes(b))
        .all(|n| (d[0] * n[0] + d[1] * n[1]).abs() <= radius(a, n) + radius(b, n))
}

pub(crate) fn pick<T: Copy>(rng: &mut Rng, xs: &[T]) -> T {
    xs[rng.below(xs.len())]
}

/// A new object of `kind` at the origin with random size and colour.
pub fn make(kind: Kind, rng: &mut Rng) -> Object {
    const BRIGHT: [[u8; 3]; 6] = [
        [200, 40, 40],
        [40, 90, 190],
        [240, 200, 60],
        [60, 150, 80],
        [235, 235, 230],
        [120, 60, 140],
    ];
    const METAL: [u8; 3] = [185, 185, 190];
    let (shape, color, material) = match kind {
        Kind::Plate => {
            let centre = rng.range(0.012, 0.02);
            let s = Shape::Plate {
                r: rng.range(0.12, 0.14),
                centre,
                rim: centre + rng.range(0.007, 0.014),
            };
            (
                s,
                pick(rng, &[[240, 240, 235], [230, 225, 210], [70, 110, 160]]),
                Material::Matte,
            )
        }
        Kind::Bowl => {
            let r = rng.range(0.06, 0.09);
            let s = Shape::Bowl {
                r,
                h: r * rng.range(0.55, 0.85),
            };
            (s, pick(rng, &BRIGHT), Material::Matte)
        }
        Kind::Cup => {
            let s = Shape::Cup {
                r: rng.range(0.035, 0.045),
                h: rng.range(0.08, 0.105),
            };
            (s, pick(rng, &BRIGHT), Material::Matte)
        }
        Kind::Glass => {
            let s = Shape::Glass {
                r: rng.range(0.03, 0.04),
                h: rng.range(0.1, 0.14),
            };
            (s, [200, 215, 220], Material::Transparent)
        }
        Kind::Fork | Kind::Knife | Kind::Spoon => {
            let which = match kind {
                Kind::Fork => Cutlery::Fork,
                Kind::Knife => Cutlery::Knife,
                _ => Cutlery::Spoon,
            };
            let rise = match which {
                Cutlery::Knife => rng.range(0.004, 0.012),
                _ => rng.range(0.01, 0.026),
            };
            let len = match which {
                Cutlery::Knife => rng.range(0.19, 0.21),
                Cutlery::Fork => rng.range(0.18, 0.2),
                Cutlery::Spoon => rng.range(0.17, 0.19),
            };
            (Shape::Cutlery { which, len, rise }, METAL, Material::Shiny)
        }
        Kind::Pot => {
            let s = Shape::Pot {
                r: rng.range(0.09, 0.12),
                h: rng.range(0.1, 0.16),
                long_handle: rng.chance(0.4),
                lid: rng.chance(0.3),
            };
            let c = pick(rng, &[METAL, [40, 40, 45], [170, 40, 30]]);
            let m = if c == METAL {
                Material::Shiny
            } else {
                Material::Matte
            };
            (s, c, m)
        }
        Kind::Pan => {
            let s = Shape::Pan {
                r: rng.range(0.1, 0.14),
                h: rng.range(0.04, 0.06),
                handle: rng.range(0.16, 0.2),
            };
            (s, [45, 45, 50], Material::Matte)
        }
        Kind::Spatula => {
            let s = Shape::Spatula {
                len: rng.range(0.26, 0.32),
            };
            (
                s,
                pick(rng, &[[30, 30, 30], [200, 60, 40], [220, 220, 210]]),
                Material::Matte,
            )
        }
        Kind::Pen => {
            let s = Shape::Pen {
                len: rng.range(0.13, 0.15),
                r: rng.range(0.004, 0.008),
            };
            (s, pick(rng, &BRIGHT), Material::Matte)
        }
        Kind::Book => {
            let s = Shape::Book {
                w: rng.range(0.15, 0.22),
                d: rng.range(0.21, 0.3),
                h: rng.range(0.015, 0.045),
            };
            (s, pick(rng, &BRIGHT), Material::Matte)
        }
        Kind::Box | Kind::Other => {
            let s = Shape::Box {
                w: rng.range(0.14, 0.25),
                d: rng.range(0.05, 0.09),
                h: rng.range(0.12, 0.3),
            };
            (s, pick(rng, &BRIGHT), Material::Matte)
        }
    };
    Object {
        kind,
        shape,
        pos: V3::zeros(),
        yaw: 0.0,
        color,
        material,
    }
}

/// The kinds of a scene of `context`: 1 to 6, the anchor and then weighted draws without
/// replacement from the rest of its pool (kept in pool order), sometimes with one piece of
/// clutter from elsewhere.
fn choose_kinds(context: Context, rng: &mut Rng) -> Vec<Kind> {
    let n = 1 + rng.below(6);
    let (anchor, rest) = context
        .pool()
        .split_first()
        .expect("every pool has an anchor");
    let mut taken = vec![false; rest.len()];
    for _ in 1..n.min(rest.len() + 1) {
        let total: f64 = rest
            .iter()
            .zip(&taken)
            .filter(|(_, t)| !**t)
            .map(|(k, _)| k.1)
            .sum();
        let mut x = rng.uniform() * total;
        let mut free = (0..rest.len()).filter(|&k| !taken[k]);
        // The last free kind takes what rounding leaves of x.
        let k = free.clone().find(|&k| {
            x -= rest[k].1;
            x < 0.0
        });
        if let Some(k) = k.or_else(|| free.next_back()) {
            taken[k] = true;
        }
    }
    let mut kinds = vec![anchor.0];
    kinds.extend(
        rest.iter()
            .zip(&taken)
            .filter(|(_, t)| **t)
            .map(|(k, _)| k.0),
    );
    if kinds.len() >= 2 && rng.chance(0.25) {
        let foreign: &[Kind] = match context {
            Context::Table => &[Kind::Book, Kind::Box, Kind::Pen, Kind::Pot],
            Context::Kitchen => &[Kind::Plate, Kind::Glass, Kind::Spoon, Kind::Book],
            Context::Study => &[Kind::Plate, Kind::Box, Kind::Bowl, Kind::Fork],
        };
        let at = 1 + rng.below(kinds.len() - 1);
        kinds[at] = pick(rng, foreign);
    }
    kinds
}

/// Where convention puts `kind` relative to the anchor at the origin: position, yaw, and
/// whether it rests on the anchor.
fn convention(
    context: Context,
    kind: Kind,
    anchor: &Shape,
    obj: &Shape,
    rng: &mut Rng,
) -> Option<(V3, f64, bool)> {
    use std::f64::consts::FRAC_PI_2;
    let [ax, ay] = anchor.footprint();
    let [ox, oy] = obj.footprint();
    let gap = rng.range(0.02, 0.05);
    let along_y = FRAC_PI_2 + rng.range(-0.15, 0.15);
    let along_x = rng.range(-0.15, 0.15);
    let v = |x: f64, y: f64| V3::new(x, y, 0.0);
    Some(match (context, kind) {
        (Context::Table, Kind::Fork) => (v(-ax - oy - gap, 0.0), along_y, false),
        (Context::Table, Kind::Knife) => (v(ax + oy + gap, 0.0), along_y, false),
        (Context::Table, Kind::Spoon) => {
            (v(0.0, ay + oy + gap), along_x + std::f64::consts::PI, false)
        }
        (Context::Table, Kind::Cup) => (v(ax + 0.06, ay + ox + gap), rng.range(-0.6, 0.6), false),
        (Context::Table, Kind::Glass) => (v(ax * 0.4, ay + ox + 0.06), 0.0, false),
        (Context::Table, Kind::Bowl) if rng.chance(0.5) => (v(0.0, 0.0), 0.0, true),
        (Context::Table, Kind::Bowl) => (v(-ax - 0.06, ay + ox), 0.0, false),
        (Context::Kitchen, Kind::Spatula) => (v(ax + oy + gap, 0.0), along_y, false),
        (Context::Kitchen, Kind::Pan) => (v(-ax - ox - gap, 0.05), std::f64::consts::PI, false),
        (Context::Kitchen, Kind::Bowl) => (v(0.0, ay + ox + gap), 0.0, false),
        (Context::Kitchen, Kind::Knife) => (v(ax + 0.1, -ay + 0.05), along_x, false),
        (Context::Study, Kind::Pen) if rng.chance(0.3) => (v(0.0, 0.0), along_x, true),
        (Context::Study, Kind::Pen) => (v(ax + oy + gap, 0.0), along_y, false),
        (Context::Study, Kind::Cup) => (v(-ax - ox, ay + gap), rng.range(-0.6, 0.6), false),
        (Context::Study, Kind::Book) if rng.chance(0.4) => {
            (v(0.0, 0.0), rng.range(-0.4, 0.4), true)
        }
        (Context::Study, Kind::Book) => (v(-ax - ox - gap, 0.0), rng.range(-0.3, 0.3), false),
        (Context::Study, Kind::Glass) => (v(ax + 0.05, ay + 0.05), 0.0, false),
        _ => return None,
    })
}

/// Places the objects: the anchor near the origin, the others by convention (with probability
/// 0.85, jittered) or anywhere free; an object that finds no free spot is left out.
fn place(context: Context, kinds: &[Kind], rng: &mut Rng) -> Vec<Object> {
    let mut placed: Vec<Object> = Vec::new();
    let anchor_kind = context.pool()[0].0;
    let mut anchor = make(anchor_kind, rng);
    anchor.yaw = match anchor_kind {
        Kind::Book => rng.range(-0.3, 0.3),
        _ => rng.range(-3.0, 3.0),
    };
    anchor.pos = V3::new(rng.range(-0.04, 0.04), rng.range(-0.03, 0.03), 0.0);
    for (k, &kind) in kinds.iter().enumerate() {
        if k == 0 && kind == anchor_kind {
            placed.push(anchor.clone());
            continue;
        }
        let mut obj = make(kind, rng);
        let conv = if rng.chance(0.85) {
            convention(context, kind, &anchor.shape, &obj.shape, rng)
        } else {
            None
        };
        let anchor_here = placed.first().is_some_and(|o| o.kind == anchor_kind);
        for attempt in 0..30 {
            let (pos, yaw, stacked) = match conv {
                Some((p, y, s)) if attempt < 10 => {
                    let j = 0.01 + 0.004 * attempt as f64;
                    let p = anchor.pos + p + V3::new(rng.normal() * j, rng.normal() * j, 0.0);
                    (p, y + rng.normal() * 0.05, s && anchor_here)
                }
                _ => {
                    let p = V3::new(rng.range(-0.4, 0.4), rng.range(-0.25, 0.4), 0.0);
                    (p, rng.range(-3.1, 3.1), false)
                }
            };
            obj.pos = pos;
            obj.yaw = yaw;
            if stacked {
                obj.pos.z = anchor.shape.support();
            }
            let fp = obj.footprint();
            let free = placed.iter().enumerate().all(|(i, o)| {
                (stacked && i == 0) || (o.pos.z > 0.0) || !overlap(&fp, &o.footprint())
            });
            let on_table = fp.0[0].abs() < 0.5 && fp.0[1] > -0.3 && fp.0[1] < 0.5;
            if free && on_table {
                placed.push(obj);
                break;
            }
        }
    }
    placed
}

/// Draws a scene of `context` from `seed`.
pub fn generate(context: Context, seed: u64) -> Scene {
    let mut rng = Rng::new(seed);
    let kinds = choose_kinds(context, &mut rng);
    let objects = place(context, &kinds, &mut rng);
    let table = Table::draw([0.6, 0.9], [0.5, 0.7], &mut rng);
    let target = aim(&objects, &mut rng);
    let distance = rng.range(0.8, 1.5);
    let pitch = rng.range(30.0, 60.0);
    let camera = Camera::looking_at(
        target,
        distance,
        pitch.to_radians(),
        rng.range(-12.0f64, 12.0).to_radians(),
        rng.range(-2.0f64, 2.0).to_radians(),
    );
    Scene {
        context,
        setting: Setting::Conventions,
        table,
        objects,
        camera,
        view: [distance, pitch],
    }
}

/// The seed of scene `index` of `context` in a corpus recorded with `seed`: each scene has its
/// own, so one can be regenerated alone.
pub fn scene_seed(seed: u64, context: Context, index: usize) -> u64 {
    let c = Context::ALL.iter().position(|&x| x == context).unwrap_or(0) as u64;
    Rng::stream(seed, c << 32 | index as u64).next_u64()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rectangles_overlap_by_separating_axes() {
        let a: Rect = ([0.0, 0.0], [1.0, 0.1], 0.0);
        assert!(overlap(&a, &([0.0, 0.5], [0.1, 1.0], 0.0)));
        assert!(!overlap(&a, &([0.0, 0.5], [1.0, 0.1], 0.0)));
        // A thin bar turned 45 degrees beside the box's corner misses it.
        assert!(!overlap(
            &a,
            &([1.3, 0.5], [0.3, 0.01], -std::f64::consts::FRAC_PI_4)
        ));
    }

    #[test]
    fn scenes_hold_one_to_six_objects_and_keep_the_conventions() {
        let (mut left, mut right, mut forks, mut knives) = (0, 0, 0, 0);
        for seed in 0..200 {
            let s = generate(Context::Table, seed);
            assert!((1..=6).contains(&s.objects.len()), "seed {seed}");
            assert!((30.0..=60.0).contains(&s.view[1]) && (0.8..=1.5).contains(&s.view[0]));
            let Some(plate) = s.objects.iter().find(|o| o.kind == Kind::Plate) else {
                continue;
            };
            for o in &s.objects {
                match o.kind {
                    Kind::Fork => {
                        forks += 1;
                        left += usize::from(o.pos.x < plate.pos.x);
                    }
                    Kind::Knife => {
                        knives += 1;
                        right += usize::from(o.pos.x > plate.pos.x);
                    }
                    _ => {}
                }
            }
        }
        // Mostly by convention, not always.
        assert!(forks > 50 && left as f64 > 0.8 * forks as f64 && left < forks);
        assert!(knives > 50 && right as f64 > 0.8 * knives as f64);
    }

    /// Each kind of a context's pool is set in some of its scenes, about as often as its
    /// weight says (a draw that ignored the weights set only the first kinds of the pool).
    #[test]
    fn every_kind_of_a_pool_is_set_about_as_often_as_its_weight_says() {
        for context in Context::ALL {
            let mut seen = std::collections::BTreeMap::<Kind, usize>::new();
            let scenes = 400;
            for seed in 0..scenes {
                let kinds = choose_kinds(context, &mut Rng::new(seed));
                assert_eq!(kinds[0], context.pool()[0].0, "the anchor comes first");
                assert!((1..=6).contains(&kinds.len()));
                for k in kinds {
                    *seen.entry(k).or_default() += 1;
                }
            }
            for &(kind, weight) in &context.pool()[1..] {
                let share = seen.get(&kind).copied().unwrap_or(0) as f64 / scenes as f64;
                // Heavier kinds are drawn more often; every kind at least now and then.
                assert!(share > 0.1 * weight, "{context:?} {kind:?}: {share}");
            }
            // The heaviest and the lightest kind listed once (Study lists Book and Pen twice).
            let once: Vec<_> = context.pool()[1..]
                .iter()
                .filter(|(k, _)| context.pool().iter().filter(|(j, _)| j == k).count() == 1)
                .collect();
            let count = |k: &Kind| seen.get(k).copied().unwrap_or(0);
            let heavy = once.iter().max_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
            let light = once.iter().min_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
            assert!(
                count(&heavy.0) > count(&light.0),
                "{context:?}: {heavy:?} {} vs {light:?} {}",
                count(&heavy.0),
                count(&light.0)
            );
        }
    }
}
