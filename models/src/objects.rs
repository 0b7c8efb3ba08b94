//! The objects of the scenes: implicit surfaces (signed distance functions) with realistic
//! sizes, a pose on the table, a colour and a material.
//!
//! Local frame: z up from the table, the object standing (or lying) on `z = 0`; long objects
//! (cutlery, pen, spatula) lie along x with their head or blade at `+x`.

use crate::sdf::{boxed, capsule, cylinder, revolved, segment2, torus_y, vessel};
use vision::geom::V3;

/// What an object is: the classes the recorded scenes know. `Other` is the truth of a segment
/// that is no single object (a piece of the table, two objects without a majority), and of an
/// object no class fits (a can, a bottle, a tin of the tabletop scenes: [`Object::name`] keeps
/// what it is).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Kind {
    /// A flat dinner plate.
    Plate,
    /// A bowl (soup or mixing).
    Bowl,
    /// A cup with a handle.
    Cup,
    /// A drinking glass (transparent).
    Glass,
    /// A fork (metal, thin).
    Fork,
    /// A table knife (metal, thin blade).
    Knife,
    /// A spoon (metal, thin).
    Spoon,
    /// A cooking pot.
    Pot,
    /// A frying pan with a long handle.
    Pan,
    /// A spatula lying flat.
    Spatula,
    /// A pen or marker.
    Pen,
    /// A closed book lying flat.
    Book,
    /// A cardboard box standing up (cereal, tea): clutter.
    Box,
    /// No single object.
    Other,
}

impl Kind {
    /// Every kind, in declaration order.
    pub const ALL: [Kind; 14] = [
        Kind::Plate,
        Kind::Bowl,
        Kind::Cup,
        Kind::Glass,
        Kind::Fork,
        Kind::Knife,
        Kind::Spoon,
        Kind::Pot,
        Kind::Pan,
        Kind::Spatula,
        Kind::Pen,
        Kind::Book,
        Kind::Box,
        Kind::Other,
    ];

    /// The constant naming the kind in `.db` files (`Fork`).
    /// The kind named `name` (as [`Kind::name`] spells it).
    pub fn from_name(name: &str) -> Option<Kind> {
        Kind::ALL.iter().copied().find(|k| k.name() == name)
    }

    pub fn name(self) -> &'static str {
        match self {
            Kind::Plate => "Plate",
            Kind::Bowl => "Bowl",
            Kind::Cup => "Cup",
            Kind::Glass => "Glass",
            Kind::Fork => "Fork",
            Kind::Knife => "Knife",
            Kind::Spoon => "Spoon",
            Kind::Pot => "Pot",
            Kind::Pan => "Pan",
            Kind::Spatula => "Spatula",
            Kind::Pen => "Pen",
            Kind::Book => "Book",
            Kind::Box => "Box",
            Kind::Other => "Other",
        }
    }
}

/// How the sensor sees a surface.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Material {
    /// Diffuse: measured unless at a grazing angle or in a shadow.
    Matte,
    /// Metal: many pixels lose their depth (specular, saturated pattern).
    Shiny,
    /// Glass: most rays pass through to what lies behind or come back empty.
    Transparent,
}

/// Which piece of cutlery.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cutlery {
    /// Handle, neck, head with four tines.
    Fork,
    /// Thick handle, thin blade.
    Knife,
    /// Handle and an oval bowl.
    Spoon,
}

/// The geometry of an object (metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// Radius, height of the flat centre, height of the rim.
    Plate { r: f64, centre: f64, rim: f64 },
    /// Rim radius and height (a spherical shell cut flat at the bottom).
    Bowl { r: f64, h: f64 },
    /// Radius, height; a handle on `+x`.
    Cup { r: f64, h: f64 },
    /// Radius, height (thin wall).
    Glass { r: f64, h: f64 },
    /// Radius, height, a long handle (else two side handles), a lid.
    Pot {
        r: f64,
        h: f64,
        long_handle: bool,
        lid: bool,
    },
    /// Radius, height, handle length.
    Pan { r: f64, h: f64, handle: f64 },
    /// Which piece, length, how high the handle end rises above the table.
    Cutlery { which: Cutlery, len: f64, rise: f64 },
    /// Length.
    Spatula { len: f64 },
    /// Length, radius (lying).
    Pen { len: f64, r: f64 },
    /// Size along x, y and z (lying flat, `h` is the thickness; a standing book has a small `w`).
    Book { w: f64, d: f64, h: f64 },
    /// Size along x, y and z (standing, or lying when `h` is its smallest side).
    Box { w: f64, d: f64, h: f64 },
    /// A closed can: radius, height.
    Can { r: f64, h: f64 },
    /// A bottle: body radius, height, neck radius (shoulder from 0.62 h, neck from 0.85 h).
    Bottle { r: f64, h: f64, neck: f64 },
    /// A jar: radius, height, a lid a little narrower than the body over its top 14%.
    Jar { r: f64, h: f64 },
    /// A round tin: body radius, height; its lid overhangs the body by 3 mm over the top 1.5 cm.
    Tin { r: f64, h: f64 },
    /// A tube (Pringles): radius, length; standing, or lying along x.
    Tube { r: f64, h: f64, lying: bool },
    /// A deep bowl: rim radius, height, foot radius, a 3 mm wall flaring from the foot;
    /// sometimes upside down (rim on the table).
    DeepBowl {
        r: f64,
        h: f64,
        foot: f64,
        upside_down: bool,
    },
    /// A plastic tub (cream, margarine): rim radius, height, base radius 0.85 r, a 5 mm flange
    /// and two 12 mm tabs at the rim, sometimes a lid, sometimes upside down.
    Tub {
        r: f64,
        h: f64,
        lid: bool,
        upside_down: bool,
    },
}

/// The outline of a deep bowl in the meridian half-plane (distance from the axis, z), upright.
fn deep_bowl_profile(r: f64, h: f64, foot: f64) -> [[f64; 2]; 16] {
    const N: usize = 7;
    let wall = 0.003;
    let mut pts = [[0.0; 2]; 16];
    // Outer wall from the foot to the rim: steep near the rim, flaring near the foot.
    for i in 0..N {
        let s = i as f64 / (N - 1) as f64;
        pts[1 + i] = [foot + (r - foot) * (1.0 - (1.0 - s).powi(2)), s * h];
    }
    // Inner wall back down, the bottom 6 mm thick.
    for i in 0..N {
        let s = 1.0 - i as f64 / (N - 1) as f64;
        let z = (s * h).max(0.006);
        pts[1 + N + i] = [foot + (r - foot) * (1.0 - (1.0 - s).powi(2)) - wall, z];
    }
    pts[15] = [0.0, 0.006];
    pts
}

/// The outline of a tub in the meridian half-plane, upright and open.
fn tub_profile(r: f64, h: f64) -> [[f64; 2]; 8] {
    let base = 0.85 * r;
    [
        [0.0, 0.0],
        [base, 0.0],
        [r, h - 0.003],
        [r + 0.005, h - 0.003],
        [r + 0.005, h],
        [r - 0.0025, h],
        [base - 0.0025, 0.003],
        [0.0, 0.003],
    ]
}

impl Shape {
    /// A local point in the frame of the upright shape (z from the top for one upside down).
    fn flip(&self, p: &V3) -> V3 {
        match *self {
            Shape::DeepBowl {
                h,
                upside_down: true,
                ..
            }
            | Shape::Tub {
                h,
                upside_down: true,
                ..
            } => V3::new(p.x, p.y, h - p.z),
            _ => *p,
        }
    }
}

impl Shape {
    /// Signed distance (a lower bound) from local point `p`.
    pub fn sdf(&self, p: &V3) -> f64 {
        match *self {
            Shape::Plate { r, centre, rim } => {
                let q = [(p.x * p.x + p.y * p.y).sqrt(), p.z];
                let top = segment2(q, [0.0, centre], [0.62 * r, centre]).min(segment2(
                    q,
                    [0.62 * r, centre],
                    [r, rim],
                ));
                let foot = segment2(q, [0.45 * r, 0.003], [0.45 * r, centre]);
                (top - 0.002).min(foot - 0.003)
            }
            Shape::Bowl { r, h } => {
                // The sphere of radius r centred at rim height, cut at the rim and the table.
                let c = V3::new(0.0, 0.0, h);
                let shell = ((p - c).norm() - r).abs() - 0.002;
                let cut = shell.max(p.z - h).max(-p.z);
                let foot = (r * r - h * h).max(0.0).sqrt() + 0.003;
                cut.min(cylinder(p, foot, 0.0, 0.005))
            }
            Shape::Cup { r, h } => {
                let body = vessel(p, r, h, 0.004, 0.006);
                let big = (0.35 * h).min(0.028);
                let c = V3::new(r + 0.003, 0.0, 0.55 * h);
                let handle = torus_y(p, &c, big, 0.005).max(r - 0.002 - p.x);
                body.min(handle)
            }
            Shape::Glass { r, h } => vessel(p, r, h, 0.0025, 0.008),
            Shape::Pot {
                r,
                h,
                long_handle,
                lid,
            } => {
                let mut d = vessel(p, r, h, 0.004, 0.006);
                if long_handle {
                    let a = V3::new(r - 0.005, 0.0, h - 0.012);
                    let b = V3::new(r + 0.17, 0.0, h + 0.01);
                    d = d.min(capsule(p, &a, &b, 0.011));
                } else {
                    let half = V3::new(0.02, 0.03, 0.006);
                    for s in [-1.0, 1.0] {
                        let c = V3::new(s * (r + 0.015), 0.0, h - 0.015);
                        d = d.min(boxed(p, &c, &half));
                    }
                }
                if lid {
                    d = d.min(cylinder(p, r + 0.004, h, h + 0.006)).min(cylinder(
                        p,
                        0.015,
                        h + 0.006,
                        h + 0.028,
                    ));
                }
                d
            }
            Shape::Pan { r, h, handle } => {
                let a = V3::new(r - 0.004, 0.0, 0.7 * h);
                let b = V3::new(r + handle, 0.0, h + 0.02);
                vessel(p, r, h, 0.004, 0.005).min(capsule(p, &a, &b, 0.01))
            }
            Shape::Cutlery { which, len, rise } => cutlery(p, which, len, rise),
            Shape::Spatula { len } => {
                let a = V3::new(-0.5 * len + 0.011, 0.0, 0.011);
                let b = V3::new(0.15 * len, 0.0, 0.007);
                let blade = boxed(
                    p,
                    &V3::new(0.32 * len, 0.0, 0.003),
                    &V3::new(0.18 * len, 0.035, 0.002),
                );
                capsule(p, &a, &b, 0.011).min(blade)
            }
            Shape::Pen { len, r } => {
                let a = V3::new(-0.5 * len + r, 0.0, r);
                let b = V3::new(0.5 * len - r, 0.0, r);
                capsule(p, &a, &b, r)
            }
            Shape::Book { w, d, h } | Shape::Box { w, d, h } => {
                let half = V3::new(0.5 * w - 0.002, 0.5 * d - 0.002, 0.5 * h - 0.002);
                boxed(p, &V3::new(0.0, 0.0, 0.5 * h), &half) - 0.002
            }
            Shape::Can { r, h } => cylinder(p, r - 0.002, 0.002, h - 0.002) - 0.002,
            Shape::Bottle { r, h, neck } => revolved(
                p,
                &[
                    [0.0, 0.0],
                    [r, 0.0],
                    [r, 0.62 * h],
                    [neck, 0.85 * h],
                    [neck, h],
                    [0.0, h],
                ],
            ),
            Shape::Jar { r, h } => revolved(
                p,
                &[
                    [0.0, 0.0],
                    [r, 0.0],
                    [r, 0.8 * h],
                    [0.85 * r, 0.86 * h],
                    [0.9 * r, 0.86 * h],
                    [0.9 * r, h],
                    [0.0, h],
                ],
            ),
            Shape::Tin { r, h } => revolved(
                p,
                &[
                    [0.0, 0.0],
                    [r, 0.0],
                    [r, h - 0.015],
                    [r + 0.003, h - 0.015],
                    [r + 0.003, h],
                    [0.0, h],
                ],
            ),
            Shape::Tube { r, h, lying } => {
                if lying {
                    let q = V3::new(p.z - r, p.y, p.x + 0.5 * h);
                    cylinder(&q, r, 0.0, h)
                } else {
                    cylinder(p, r, 0.0, h)
                }
            }
            Shape::DeepBowl { r, h, foot, .. } => {
                revolved(&self.flip(p), &deep_bowl_profile(r, h, foot))
            }
            Shape::Tub { r, h, lid, .. } => {
                let q = self.flip(p);
                let mut d = revolved(&q, &tub_profile(r, h));
                let half = V3::new(0.006, 0.012, 0.0015);
                for s in [-1.0, 1.0] {
                    let c = V3::new(s * (r + 0.011), 0.0, h - 0.0015);
                    d = d.min(boxed(&q, &c, &half));
                }
                if lid {
                    d = d.min(cylinder(&q, r + 0.004, h - 0.004, h));
                }
                d
            }
        }
    }

    /// Half extents of the footprint on the table (local x, y), for placement.
    pub fn footprint(&self) -> [f64; 2] {
        match *self {
            Shape::Plate { r, .. } | Shape::Bowl { r, .. } | Shape::Glass { r, .. } => [r, r],
            Shape::Cup { r, h } => {
                let big = (0.35 * h).min(0.028);
                [r + 0.5 * big + 0.01, r]
            }
            Shape::Pot { r, long_handle, .. } => {
                if long_handle {
                    [r + 0.09, r]
                } else {
                    [r + 0.035, r]
                }
            }
            Shape::Pan { r, handle, .. } => [r + 0.5 * handle, r],
            Shape::Cutlery { which, len, .. } => {
                let w = if which == Cutlery::Spoon { 0.02 } else { 0.013 };
                [0.5 * len, w]
            }
            Shape::Spatula { len } => [0.5 * len, 0.036],
            Shape::Pen { len, r } => [0.5 * len, r],
            Shape::Book { w, d, .. } | Shape::Box { w, d, .. } => [0.5 * w, 0.5 * d],
            Shape::Can { r, .. } | Shape::Bottle { r, .. } | Shape::Jar { r, .. } => [r, r],
            Shape::Tin { r, .. } => [r + 0.003, r + 0.003],
            Shape::Tube { r, h, lying } => {
                if lying {
                    [0.5 * h, r]
                } else {
                    [r, r]
                }
            }
            Shape::DeepBowl { r, .. } => [r, r],
            Shape::Tub { r, .. } => [r + 0.017, r + 0.005],
        }
    }

    /// Centre offset (local x) of the footprint: handles make some shapes lopsided.
    pub fn footprint_shift(&self) -> f64 {
        match *self {
            Shape::Cup { h, .. } => 0.5 * (0.35 * h).min(0.028) + 0.005,
            Shape::Pot {
                long_handle: true, ..
            } => 0.09,
            Shape::Pan { handle, .. } => 0.5 * handle,
            _ => 0.0,
        }
    }

    /// A local bounding sphere: centre and radius.
    pub fn bound(&self) -> (V3, f64) {
        let [hx, hy] = self.footprint();
        let top = self.top() + 0.03;
        let c = V3::new(self.footprint_shift(), 0.0, 0.5 * top);
        (c, (hx * hx + hy * hy + 0.25 * top * top).sqrt() + 0.01)
    }

    /// Height of the top above the object's base (for stacking and bounds).
    pub fn top(&self) -> f64 {
        match *self {
            Shape::Plate { rim, .. } => rim + 0.002,
            Shape::Bowl { h, .. } | Shape::Cup { h, .. } | Shape::Glass { h, .. } => h,
            Shape::Pot { h, lid, .. } => h + if lid { 0.028 } else { 0.02 },
            Shape::Pan { h, .. } => h + 0.03,
            Shape::Cutlery { rise, .. } => rise + 0.012,
            Shape::Spatula { .. } => 0.022,
            Shape::Pen { r, .. } => 2.0 * r,
            Shape::Book { h, .. } | Shape::Box { h, .. } => h,
            Shape::Can { h, .. }
            | Shape::Bottle { h, .. }
            | Shape::Jar { h, .. }
            | Shape::Tin { h, .. }
            | Shape::DeepBowl { h, .. }
            | Shape::Tub { h, .. } => h,
            Shape::Tube { r, h, lying } => {
                if lying {
                    2.0 * r
                } else {
                    h
                }
            }
        }
    }

    /// Half extents of the flat top another object can stand on (centred on the local
    /// origin), if it has one: boxes, books, and the lids of cans, jars and tins.
    pub fn flat_top(&self) -> Option<[f64; 2]> {
        match *self {
            Shape::Book { w, d, .. } | Shape::Box { w, d, .. } => {
                Some([0.5 * w - 0.002, 0.5 * d - 0.002])
            }
            Shape::Can { r, .. } | Shape::Tin { r, .. } => Some([0.7 * r, 0.7 * r]),
            Shape::Jar { r, .. } => Some([0.6 * r, 0.6 * r]),
            _ => None,
        }
    }

    /// What the object is when no class fits it (`Can`, `Bottle`, `Jar`, `Tin`, `Tube`).
    pub fn fine_name(&self) -> Option<&'static str> {
        match self {
            Shape::Can { .. } => Some("Can"),
            Shape::Bottle { .. } => Some("Bottle"),
            Shape::Jar { .. } => Some("Jar"),
            Shape::Tin { .. } => Some("Tin"),
            Shape::Tube { .. } => Some("Tube"),
            _ => None,
        }
    }

    /// Height of the surface another object can rest on (plate centre, book cover).
    pub fn support(&self) -> f64 {
        match *self {
            Shape::Plate { centre, .. } => centre + 0.002,
            Shape::Book { h, .. } => h,
            _ => self.top(),
        }
    }
}

/// Width, thickness and centre height of a piece of cutlery at `s` (0 = handle end, 1 = head
/// tip) and lateral offset `y`.
fn cutlery_profile(which: Cutlery, s: f64, y: f64, rise: f64) -> (f64, f64, f64) {
    let lerp = |a: f64, b: f64, t: f64| a + (b - a) * t.clamp(0.0, 1.0);
    // The handle end lifts off the table along a parabola.
    let lift = |end: f64| {
        if s < end {
            rise * ((end - s) / end).powi(2)
        } else {
            0.0
        }
    };
    match which {
        Cutlery::Fork => {
            let w = if s < 0.6 {
                lerp(0.02, 0.01, s / 0.6)
            } else {
                lerp(0.01, 0.025, (s - 0.6) / 0.12)
            };
            let tip = if s > 0.75 {
                0.008 * ((s - 0.75) / 0.25).powi(2)
            } else {
                0.0
            };
            (w, 0.0025, 0.00125 + lift(0.45) + tip)
        }
        Cutlery::Knife => {
            if s < 0.45 {
                (0.017, 0.009, 0.0045 + 0.5 * lift(0.45))
            } else {
                (lerp(0.021, 0.012, (s - 0.45) / 0.55), 0.002, 0.002)
            }
        }
        Cutlery::Spoon => {
            if s < 0.7 {
                (lerp(0.016, 0.009, s / 0.7), 0.003, 0.0015 + lift(0.5))
            } else {
                let a = (s - 0.85) / 0.15;
                let wb = 0.038 * (1.0 - a * a).max(0.0).sqrt();
                let e = a * a + (2.0 * y / 0.038).powi(2);
                (wb.max(0.009), 0.003, 0.0015 + 0.009 * e.min(1.0))
            }
        }
    }
}

fn cutlery(p: &V3, which: Cutlery, len: f64, rise: f64) -> f64 {
    let s = (p.x / len + 0.5).clamp(0.0, 1.0);
    let (w, th, zc) = cutlery_profile(which, s, p.y, rise);
    let mut d = (p.x.abs() - 0.5 * len)
        .max(p.y.abs() - 0.5 * w)
        .max((p.z - zc).abs() - 0.5 * th);
    if which == Cutlery::Fork && s > 0.8 {
        // Three slots between four tines.
        let slot = [-0.3125, 0.0, 0.3125]
            .iter()
            .map(|k| (p.y - k * 0.025).abs() - 0.0016)
            .fold(f64::MAX, f64::min)
            .max(0.8 * len - (p.x + 0.5 * len));
        d = d.max(-slot);
    }
    // The bent centre line and varying width make this a loose bound: step conservatively.
    0.6 * d
}

/// One object in a scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Object {
    /// The class.
    pub kind: Kind,
    /// The geometry.
    pub shape: Shape,
    /// Position of the local origin in the table frame (x right, y away, z up; z is the height
    /// of what it stands on).
    pub pos: V3,
    /// Rotation about z (radians).
    pub yaw: f64,
    /// Base colour.
    pub color: [u8; 3],
    /// Surface material.
    pub material: Material,
}

impl Object {
    /// A point of the table frame in the object's local frame.
    pub fn to_local(&self, p: &V3) -> V3 {
        let d = p - self.pos;
        let (s, c) = self.yaw.sin_cos();
        V3::new(c * d.x + s * d.y, -s * d.x + c * d.y, d.z)
    }

    /// A local direction in the table frame.
    pub fn to_world_dir(&self, v: &V3) -> V3 {
        let (s, c) = self.yaw.sin_cos();
        V3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z)
    }

    /// What it is: its kind's name, or for an object of kind `Other` what it is (`Can`,
    /// `Tin`): the name in the databases' comments, the index and the summary.
    pub fn name(&self) -> &'static str {
        match (self.kind, self.shape.fine_name()) {
            (Kind::Other, Some(n)) => n,
            (k, _) => k.name(),
        }
    }

    /// Signed distance from a table-frame point.
    pub fn sdf(&self, p: &V3) -> f64 {
        self.shape.sdf(&self.to_local(p))
    }

    /// Bounding sphere in the table frame.
    pub fn bound(&self) -> (V3, f64) {
        let (c, r) = self.shape.bound();
        (self.pos + self.to_world_dir(&c), r)
    }

    /// The footprint as an oriented rectangle: centre, half extents, yaw.
    pub fn footprint(&self) -> ([f64; 2], [f64; 2], f64) {
        let c = self.pos + self.to_world_dir(&V3::new(self.shape.footprint_shift(), 0.0, 0.0));
        ([c.x, c.y], self.shape.footprint(), self.yaw)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inside(s: &Shape, p: [f64; 3]) -> bool {
        s.sdf(&V3::new(p[0], p[1], p[2])) < 0.0
    }

    #[test]
    fn shapes_have_their_sizes() {
        let plate = Shape::Plate {
            r: 0.13,
            centre: 0.015,
            rim: 0.025,
        };
        assert!(inside(&plate, [0.0, 0.0, 0.016]) && !inside(&plate, [0.0, 0.0, 0.02]));
        assert!(inside(&plate, [0.129, 0.0, 0.025]) && !inside(&plate, [0.14, 0.0, 0.025]));
        let cup = Shape::Cup { r: 0.04, h: 0.09 };
        assert!(inside(&cup, [0.038, 0.0, 0.05]) && !inside(&cup, [0.0, 0.0, 0.05]));
        assert!(
            inside(&cup, [0.04 + 0.003 + 0.025, 0.0, 0.05]),
            "the handle"
        );
        let fork = Shape::Cutlery {
            which: Cutlery::Fork,
            len: 0.19,
            rise: 0.02,
        };
        assert!(inside(&fork, [0.0, 0.0, 0.001]) && !inside(&fork, [0.0, 0.0, 0.004]));
        assert!(inside(&fork, [-0.094, 0.0, 0.021]), "the raised handle end");
        assert!(
            !inside(&fork, [0.09, 0.0039, 0.003]),
            "a slot between the tines"
        );
        let bowl = Shape::Bowl { r: 0.08, h: 0.06 };
        assert!(inside(&bowl, [0.08, 0.0, 0.059]) && !inside(&bowl, [0.0, 0.0, 0.03]));
        assert!(inside(&bowl, [0.0, 0.0, 0.002]), "the foot");
        for s in [plate, cup, fork, bowl] {
            let (c, r) = s.bound();
            // A point on the surface lies inside the bound.
            assert!((V3::new(0.0, 0.0, s.top() - 0.001) - c).norm() < r);
        }
    }
}
