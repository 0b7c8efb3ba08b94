//! The tabletop scenes: what real Kinect tabletop captures (mOSD, OSD) show, composed without
//! conventions, for the table model to meet real scenes' evidence.
//!
//! 1 to 6 objects: packaging boxes (cereal, muesli, tea, cookie and chocolate boxes, DVD packs,
//! juice and milk cartons) standing upright, lying flat or on a long narrow side; books lying
//! flat or standing; cups; deep bowls and plastic tubs, sometimes upside down; and objects no
//! class fits (truth `Other`, named by [`Object::name`]): cans, bottles, jars, round tins and
//! Pringles tubes. Among the objects with a class about 65% are boxes, 10% books and 7% each
//! cups, bowls and tubs (`Pot`), and there are about half as many again without a class. They
//! stand side by side, in front of each other (one hiding part of another) and stacked: a box
//! lying or standing on a box or a book, books on books offset, a can or a box on a tin. The
//! camera is a robot's (0.8-1.5 m from the scene centre, 30-60 degrees down) or handheld
//! (0.5-1.2 m, 20-70 degrees down, rolled up to 10 degrees), and the sensor is
//! [`Sensor::tabletop`](crate::render::Sensor::tabletop).

use crate::objects::{Kind, Material, Object, Shape};
use crate::rng::Rng;
use crate::scene::{Camera, Context, Rect, Scene, Setting, Table, aim, overlap, pick};
use vision::geom::V3;

/// What a tabletop object is, finer than its [`Kind`]: the kind of box, book, vessel or
/// container, each with its own size range.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Item {
    /// A cereal box: 19-30 x 5-9 x 25-35 cm.
    Cereal,
    /// A muesli box: 12-16 x 5-7 x 20-25 cm.
    Muesli,
    /// A tea box: 6-12 x 5-8 x 12-18 cm.
    Tea,
    /// A cookie or chocolate box: 14-25 x 9-17 x 3.5-7 cm (mostly lying flat).
    Cookies,
    /// A pack of DVDs: 19-23 x 4-7 x 13.5-16 cm.
    Dvd,
    /// A juice or milk carton: 6-9 x 4-9 x 10-25 cm (mostly standing).
    Carton,
    /// A hardcover book: 15-25 x 20-30 x 1.5-5 cm, lying flat or standing on its edge.
    Book,
    /// A cup with a handle: radius 3.5-4.8 cm, 8-11 cm high.
    Cup,
    /// A bowl: rim radius 6-10 cm, 7-11.5 cm high, sometimes upside down.
    Bowl,
    /// A cream plastic tub (truth `Pot`): radius 8-12 cm, 7-14 cm high.
    Tub,
    /// A can: radius 3.2-5 cm, 10-16 cm high.
    Can,
    /// A bottle: radius 3-4.5 cm, 18-30 cm high, a neck of 1.2-1.8 cm.
    Bottle,
    /// A jar: radius 3.5-5.5 cm, 8-15 cm high.
    Jar,
    /// A round tin: wide and low (radius 9-13 cm, 5-10 cm high) or tall (5-6 cm, 15-22 cm).
    Tin,
    /// A Pringles tube: radius 3.7 cm, 23-26 cm long, standing or lying.
    Tube,
}

impl Item {
    /// Every item with its weight in the draw: 96 for the classes (Box 65, Book 10, Cup, Bowl
    /// and Pot 7 each), 48 for the containers without a class.
    pub const WEIGHTS: [(Item, f64); 15] = [
        (Item::Cereal, 18.0),
        (Item::Muesli, 12.0),
        (Item::Tea, 13.0),
        (Item::Cookies, 10.0),
        (Item::Dvd, 4.0),
        (Item::Carton, 8.0),
        (Item::Book, 10.0),
        (Item::Cup, 7.0),
        (Item::Bowl, 7.0),
        (Item::Tub, 7.0),
        (Item::Can, 12.0),
        (Item::Bottle, 8.0),
        (Item::Jar, 8.0),
        (Item::Tin, 13.0),
        (Item::Tube, 7.0),
    ];

    /// The class it is recorded as.
    pub fn kind(self) -> Kind {
        match self {
            Item::Cereal | Item::Muesli | Item::Tea | Item::Cookies | Item::Dvd | Item::Carton => {
                Kind::Box
            }
            Item::Book => Kind::Book,
            Item::Cup => Kind::Cup,
            Item::Bowl => Kind::Bowl,
            Item::Tub => Kind::Pot,
            Item::Can | Item::Bottle | Item::Jar | Item::Tin | Item::Tube => Kind::Other,
        }
    }
}

/// How a box lies on the table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Pose {
    /// On its bottom: the height up.
    Upright,
    /// On its largest face: the thickness up.
    Flat,
    /// On a long narrow side: the width up.
    Side,
}

/// Printed colours: saturated, white, and some dark.
const PRINT: [[u8; 3]; 12] = [
    [200, 35, 35],
    [230, 120, 30],
    [240, 205, 50],
    [60, 150, 60],
    [40, 90, 190],
    [130, 50, 150],
    [235, 235, 228],
    [220, 60, 120],
    [90, 190, 200],
    [30, 30, 35],
    [30, 45, 95],
    [25, 70, 40],
];

const METAL: [u8; 3] = [185, 185, 190];

/// A box of size `a` x `b` x `c` (width, thickness, height when upright) in `pose`.
fn carton(a: f64, b: f64, c: f64, pose: Pose) -> Shape {
    match pose {
        Pose::Upright => Shape::Box { w: a, d: b, h: c },
        Pose::Flat => Shape::Box { w: c, d: a, h: b },
        Pose::Side => Shape::Box { w: c, d: b, h: a },
    }
}

fn pose(rng: &mut Rng, upright: f64, flat: f64) -> Pose {
    let x = rng.uniform();
    if x < upright {
        Pose::Upright
    } else if x < upright + flat {
        Pose::Flat
    } else {
        Pose::Side
    }
}

/// A new tabletop object of `item` at the origin, with its size drawn from the item's range.
pub fn make(item: Item, rng: &mut Rng) -> Object {
    let kind = item.kind();
    let print = pick(rng, &PRINT);
    let (shape, color, material) = match item {
        Item::Cereal => {
            let (a, b, c) = (
                rng.range(0.19, 0.3),
                rng.range(0.05, 0.09),
                rng.range(0.25, 0.35),
            );
            // Calibrated on the real captures: 63% of the real box segments are 13 cm tall
            // or more (50% in the tabletop scenes at 0.5 upright).
            let p = pose(rng, 0.6, 0.25);
            (carton(a, b, c, p), print, Material::Matte)
        }
        Item::Muesli => {
            let (a, b, c) = (
                rng.range(0.12, 0.16),
                rng.range(0.05, 0.07),
                rng.range(0.2, 0.25),
            );
            let p = pose(rng, 0.6, 0.25);
            (carton(a, b, c, p), print, Material::Matte)
        }
        Item::Tea => {
            let (a, b, c) = (
                rng.range(0.06, 0.12),
                rng.range(0.05, 0.08),
                rng.range(0.12, 0.18),
            );
            let p = pose(rng, 0.55, 0.3);
            (carton(a, b, c, p), print, Material::Matte)
        }
        Item::Cookies => {
            let (a, b, c) = (
                rng.range(0.14, 0.25),
                rng.range(0.035, 0.07),
                rng.range(0.09, 0.17),
            );
            let p = pose(rng, 0.2, 0.65);
            (carton(a, b, c, p), print, Material::Matte)
        }
        Item::Dvd => {
            let (a, b, c) = (
                rng.range(0.19, 0.23),
                rng.range(0.04, 0.07),
                rng.range(0.135, 0.16),
            );
            let p = pose(rng, 0.5, 0.35);
            (carton(a, b, c, p), print, Material::Matte)
        }
        Item::Carton => {
            let (a, b, c) = (
                rng.range(0.06, 0.09),
                rng.range(0.04, 0.09),
                rng.range(0.1, 0.25),
            );
            let p = pose(rng, 0.75, 0.15);
            (carton(a, b, c, p), print, Material::Matte)
        }
        Item::Book => {
            let (w, d, h) = (
                rng.range(0.15, 0.25),
                rng.range(0.2, 0.3),
                rng.range(0.015, 0.05),
            );
            let s = if rng.chance(0.15) {
                Shape::Book { w: h, d: w, h: d }
            } else {
                Shape::Book { w, d, h }
            };
            (s, print, Material::Matte)
        }
        Item::Cup => {
            let s = Shape::Cup {
                r: rng.range(0.035, 0.048),
                h: rng.range(0.08, 0.11),
            };
            let c = if rng.chance(0.5) {
                [240, 240, 236]
            } else {
                print
            };
            (s, c, Material::Matte)
        }
        Item::Bowl => {
            let r = rng.range(0.06, 0.1);
            let s = Shape::DeepBowl {
                r,
                // Real bowls are deep: both labelled real bowls stand 8.8 cm high at a rim
                // radius of 8-9 cm (isTall on all four of their segments, on 67% of the
                // simulated ones at 6-11 cm), so the height is drawn on its own.
                h: rng.range(0.07, 0.115).min(1.2 * r),
                foot: r * rng.range(0.4, 0.55),
                upside_down: rng.chance(0.2),
            };
            let c = if rng.chance(0.6) {
                [242, 242, 238]
            } else {
                print
            };
            (s, c, Material::Matte)
        }
        Item::Tub => {
            let s = Shape::Tub {
                r: rng.range(0.08, 0.12),
                h: rng.range(0.07, 0.14),
                lid: rng.chance(0.5),
                upside_down: rng.chance(0.3),
            };
            (s, [236, 228, 200], Material::Matte)
        }
        Item::Can => {
            let s = Shape::Can {
                r: rng.range(0.032, 0.05),
                h: rng.range(0.1, 0.16),
            };
            if rng.chance(0.75) {
                (s, METAL, Material::Shiny)
            } else {
                (s, print, Material::Matte)
            }
        }
        Item::Bottle => {
            let s = Shape::Bottle {
                r: rng.range(0.03, 0.045),
                h: rng.range(0.18, 0.3),
                neck: rng.range(0.012, 0.018),
            };
            (s, print, Material::Matte)
        }
        Item::Jar => {
            let s = Shape::Jar {
                r: rng.range(0.035, 0.055),
                h: rng.range(0.08, 0.15),
            };
            (s, print, Material::Matte)
        }
        Item::Tin => {
            let s = if rng.chance(0.6) {
                Shape::Tin {
                    r: rng.range(0.09, 0.13),
                    h: rng.range(0.05, 0.1),
                }
            } else {
                Shape::Tin {
                    r: rng.range(0.05, 0.06),
                    h: rng.range(0.15, 0.22),
                }
            };
            if rng.chance(0.5) {
                (s, METAL, Material::Shiny)
            } else {
                (s, print, Material::Matte)
            }
        }
        Item::Tube => {
            let s = Shape::Tube {
                r: 0.037,
                h: rng.range(0.23, 0.26),
                lying: rng.chance(0.35),
            };
            (s, print, Material::Matte)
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

/// One weighted draw from [`Item::WEIGHTS`].
pub fn draw_item(rng: &mut Rng) -> Item {
    let total: f64 = Item::WEIGHTS.iter().map(|w| w.1).sum();
    let mut x = rng.uniform() * total;
    for &(item, w) in &Item::WEIGHTS {
        x -= w;
        if x < 0.0 {
            return item;
        }
    }
    Item::Tube
}

/// Whether `upper` may stand on `lower`: boxes and books on a box or book lying with its top
/// at most 25 cm up, a can, a jar or a box on a tin, a can on a can.
fn stacks_on(upper: &Object, lower: &Object) -> bool {
    let low_top = lower.pos.z + lower.shape.top();
    if low_top > 0.25 || lower.shape.flat_top().is_none() {
        return false;
    }
    let flat = |s: &Shape| match *s {
        Shape::Box { w, d, h } | Shape::Book { w, d, h } => h < w.min(d),
        _ => false,
    };
    // Nothing much larger than the top it stands on.
    let [ux, uy] = upper.shape.footprint();
    let [lx, ly] = lower.shape.flat_top().unwrap_or([0.0, 0.0]);
    if ux * uy > 1.2 * lx * ly && !matches!(upper.shape, Shape::Book { .. }) {
        return false;
    }
    match (&upper.shape, &lower.shape) {
        (Shape::Box { .. } | Shape::Book { .. }, Shape::Box { .. } | Shape::Book { .. }) => {
            flat(&lower.shape) && (!matches!(upper.shape, Shape::Book { .. }) || flat(&upper.shape))
        }
        (Shape::Can { .. } | Shape::Jar { .. }, Shape::Tin { .. }) => true,
        (Shape::Box { .. }, Shape::Tin { r, .. }) => *r >= 0.09,
        (Shape::Can { .. }, Shape::Can { .. }) => true,
        (Shape::Can { .. } | Shape::Tin { .. }, Shape::Box { .. } | Shape::Book { .. }) => {
            flat(&lower.shape)
        }
        _ => false,
    }
}

/// Whether two objects' footprints overlap at some common height (objects that touch only at
/// a face, one resting on the other, do not).
fn collide(a: &Object, b: &Object) -> bool {
    let (a0, a1) = (a.pos.z, a.pos.z + a.shape.top());
    let (b0, b1) = (b.pos.z, b.pos.z + b.shape.top());
    let fa: Rect = a.footprint();
    a0 < b1 - 1e-9 && b0 < a1 - 1e-9 && overlap(&fa, &b.footprint())
}

/// Places the objects: each is stacked on one placed before it (with probability 0.35 when
/// one can hold it), set beside or in front of one (0.6), or anywhere on the middle of the
/// table; one that finds no free spot in 40 tries is left out.
fn place(items: &[Item], rng: &mut Rng) -> Vec<Object> {
    let mut placed: Vec<Object> = Vec::new();
    for &item in items {
        let mut obj = make(item, rng);
        let bases: Vec<usize> = (0..placed.len())
            .filter(|&k| stacks_on(&obj, &placed[k]))
            .collect();
        let stack = !bases.is_empty() && rng.chance(0.35);
        for _ in 0..40 {
            let yaw = rng.range(-3.1, 3.1);
            if stack {
                let base = &placed[pick(rng, &bases)];
                let [hx, hy] = base.shape.flat_top().unwrap_or([0.0, 0.0]);
                // Anywhere over the inner 60% of its top: books lie offset, boxes askew.
                let local = V3::new(rng.range(-0.6, 0.6) * hx, rng.range(-0.6, 0.6) * hy, 0.0);
                obj.pos = base.pos + base.to_world_dir(&local);
                obj.pos.z = base.pos.z + base.shape.top();
                obj.yaw = base.yaw + rng.range(-0.5, 0.5);
            } else if !placed.is_empty() && rng.chance(0.6) {
                // Beside or in front of another, 0 to 6 cm from its footprint.
                let near = &placed[rng.below(placed.len())];
                let ([cx, cy], [hx, hy], _) = near.footprint();
                let [ox, oy] = obj.shape.footprint();
                let a = rng.range(-std::f64::consts::PI, std::f64::consts::PI);
                let reach = hx.max(hy) + ox.max(oy) + rng.range(0.0, 0.06);
                obj.pos = V3::new(cx + reach * a.cos(), cy + reach * a.sin(), 0.0);
                obj.yaw = yaw;
            } else {
                obj.pos = V3::new(rng.range(-0.3, 0.3), rng.range(-0.2, 0.25), 0.0);
                obj.yaw = yaw;
            }
            let fp = obj.footprint();
            let on_table = fp.0[0].abs() < 0.45 && fp.0[1] > -0.3 && fp.0[1] < 0.45;
            if on_table && placed.iter().all(|o| !collide(&obj, o)) {
                placed.push(obj);
                break;
            }
        }
    }
    placed
}

/// Draws a tabletop scene from `seed` (context Table, setting [`Setting::Tabletop`]).
pub fn generate(seed: u64) -> Scene {
    let mut rng = Rng::new(seed);
    let n = 1 + rng.below(6);
    let mut items: Vec<Item> = (0..n).map(|_| draw_item(&mut rng)).collect();
    // Supports first, so that what stacks finds something to stand on.
    items.sort_by_key(|&i| {
        std::cmp::Reverse(matches!(i, Item::Book | Item::Tin | Item::Cookies) as u8)
    });
    let objects = place(&items, &mut rng);
    let table = Table::draw([0.5, 0.8], [0.45, 0.65], &mut rng);
    let target = aim(&objects, &mut rng);
    let handheld = rng.chance(0.4);
    let (distance, pitch, yaw, roll) = if handheld {
        (
            rng.range(0.5, 1.2),
            rng.range(20.0, 70.0),
            rng.range(-20.0f64, 20.0),
            rng.range(-10.0f64, 10.0),
        )
    } else {
        (
            rng.range(0.8, 1.5),
            rng.range(30.0, 60.0),
            rng.range(-12.0f64, 12.0),
            rng.range(-2.0f64, 2.0),
        )
    };
    let camera = Camera::looking_at(
        target,
        distance,
        pitch.to_radians(),
        yaw.to_radians(),
        roll.to_radians(),
    );
    Scene {
        context: Context::Table,
        setting: Setting::Tabletop,
        table,
        objects,
        camera,
        view: [distance, pitch],
    }
}

/// The seed of tabletop scene `index` in a corpus recorded with `seed` (a stream apart from
/// every context's, see [`crate::scene::scene_seed`]).
pub fn scene_seed(seed: u64, index: usize) -> u64 {
    Rng::stream(seed, (Context::ALL.len() as u64) << 32 | index as u64).next_u64()
}
