//! The Kinect-like sensor: a ray per pixel against the table and the objects' implicit
//! surfaces (sphere tracing), then the sensor's faults, into an organised coloured cloud.
//!
//! The sensor model (Kinect v1 class, structured light):
//! - depth noise: Gaussian with `sigma(z) = 1.2 mm + 1.9 mm * (z - 0.4 m)^2` (grows with the
//!   square of the depth);
//! - quantisation: depth comes from a disparity in 1/8 pixel steps with `fx * baseline` =
//!   525 px * 7.5 cm, so a step is `z^2 / 315` (3.2 mm at 1 m, 7.1 mm at 1.5 m), then
//!   millimetres;
//! - missing depth: outside 0.5 to 4 m; in the projector's shadow (the projector sits 7.5 cm
//!   right of the camera, so objects cast a band of missing depth on their right); at grazing
//!   angles; on metal (a share of pixels, most where the surface faces the camera); on thin parts
//!   (pixels with few neighbours of the same object in a 5x5 window, as the correlation window
//!   loses them) and along depth edges; glass is mostly seen through or missing.
//!
//! Ground truth per point, in the mOSD `label` convention that `vision::eval` reads: 0 = no
//! depth, 1 = table, `10 * (k + 2)` = object `k` of the scene.

use crate::objects::{Material, Object};
use crate::rng::Rng;
use crate::scene::Scene;
use rayon::prelude::*;
use vision::PointCloud;
use vision::cloud::IDENTITY_VIEWPOINT;
use vision::geom::V3;

/// The sensor's parameters (see the module documentation).
#[derive(Debug, Clone)]
pub struct Sensor {
    /// Projector offset along the camera's x axis (metres).
    pub baseline: f64,
    /// Nearest and farthest measured depth.
    pub range: [f64; 2],
    /// Noise sigma at 0.4 m and its growth per square metre beyond.
    pub noise: [f64; 2],
    /// Disparity steps per pixel (0 = no quantisation).
    pub subpixel: f64,
    /// Whether shadows, grazing angles, materials and thin parts lose depth.
    pub dropouts: bool,
    /// Flying pixels: the share of the pixels at a depth step (a 4-neighbour over
    /// [`FLYING_STEP`] nearer or farther) that take a depth between the two surfaces, as the
    /// correlation window mixes them (0 = none).
    pub flying: f64,
    /// Dark surfaces: the chance that a pixel of a black surface loses its depth, falling to 0
    /// at a base colour of luminance [`DARK`] (0 = none; needs `dropouts`).
    pub dark: f64,
    /// The size (metres) of the patches in which metal and dark surfaces lose their depth
    /// (0 = pixel by pixel). Real sensors lose whole specular or dark areas, and pixel-by-pixel
    /// losses over a large surface cut it into many small segments.
    pub patches: f64,
}

/// The depth step (metres) at which flying pixels occur.
pub const FLYING_STEP: f64 = 0.015;

/// The luminance (0-255) below which a surface is dark enough to lose depth.
pub const DARK: f64 = 80.0;

impl Default for Sensor {
    fn default() -> Self {
        Sensor {
            baseline: 0.075,
            range: [0.5, 4.0],
            noise: [0.0012, 0.0019],
            subpixel: 8.0,
            dropouts: true,
            flying: 0.0,
            dark: 0.0,
            patches: 0.0,
        }
    }
}

impl Sensor {
    /// A perfect sensor: exact depth everywhere it sees something.
    pub fn ideal() -> Self {
        Sensor {
            noise: [0.0, 0.0],
            subpixel: 0.0,
            dropouts: false,
            ..Sensor::default()
        }
    }

    /// The sensor of the tabletop scenes: the default's noise, quantisation and dropouts, a
    /// range of 0.5 to 1.7 m (the real captures' depths; nothing beyond, as the mOSD captures
    /// have their floor and walls removed), flying pixels on 30% of the pixels at depth steps,
    /// dark surfaces losing depth, and metal and dark surfaces losing it in 2 cm patches.
    pub fn tabletop() -> Self {
        Sensor {
            range: [0.5, 1.7],
            flying: 0.3,
            dark: 0.6,
            patches: 0.02,
            ..Sensor::default()
        }
    }

    /// Noise sigma at depth `z`.
    pub fn sigma(&self, z: f64) -> f64 {
        self.noise[0] + self.noise[1] * (z - 0.4).powi(2)
    }

    /// The depth step of quantisation at depth `z` (0 without quantisation).
    pub fn step(&self, z: f64, fx: f64) -> f64 {
        if self.subpixel > 0.0 {
            z * z / (self.subpixel * fx * self.baseline)
        } else {
            0.0
        }
    }
}

/// What a ray hit: 0 nothing, 1 the table, `k + 2` object `k`.
#[derive(Debug, Clone, Copy)]
struct Hit {
    id: u32,
    t: f64,
    normal: V3,
}

const MISS: Hit = Hit {
    id: 0,
    t: f64::INFINITY,
    normal: V3::new(0.0, 0.0, 1.0),
};

/// Ray-sphere entry and exit distances along a unit direction.
fn sphere_span(o: &V3, d: &V3, c: &V3, r: f64) -> Option<(f64, f64)> {
    let oc = o - c;
    let b = oc.dot(d);
    let disc = b * b - (oc.norm_squared() - r * r);
    (disc > 0.0).then(|| {
        let s = disc.sqrt();
        (-b - s, -b + s)
    })
}

/// Sphere-traces object `obj` along the unit ray from `t0` to `t1`.
fn trace_object(obj: &Object, o: &V3, d: &V3, t0: f64, t1: f64) -> Option<f64> {
    let mut t = t0.max(0.0);
    for _ in 0..400 {
        if t > t1 {
            return None;
        }
        let dist = obj.sdf(&(o + d * t));
        if dist < 1e-4 {
            return Some(t);
        }
        t += dist.max(2e-5);
    }
    None
}

fn object_normal(obj: &Object, p: &V3) -> V3 {
    let e = 4e-4;
    let g = |k: usize| {
        let mut a = *p;
        let mut b = *p;
        a[k] += e;
        b[k] -= e;
        obj.sdf(&a) - obj.sdf(&b)
    };
    let n = V3::new(g(0), g(1), g(2));
    if n.norm() > 0.0 {
        n.normalize()
    } else {
        V3::z()
    }
}

/// The nearest surface along the unit ray, skipping object `skip`-ids for which `skip` holds.
fn trace(scene: &Scene, bounds: &[(V3, f64)], o: &V3, d: &V3, skip: impl Fn(usize) -> bool) -> Hit {
    let mut best = MISS;
    let t = &scene.table;
    if d.z < 0.0 {
        let tt = -o.z / d.z;
        let p = o + d * tt;
        if p.x >= t.x[0] && p.x <= t.x[1] && p.y >= t.y[0] && p.y <= t.y[1] {
            best = Hit {
                id: 1,
                t: tt,
                normal: V3::z(),
            };
        }
    }
    for (k, obj) in scene.objects.iter().enumerate() {
        if skip(k) {
            continue;
        }
        let (c, r) = bounds[k];
        let Some((t0, t1)) = sphere_span(o, d, &c, r) else {
            continue;
        };
        if t0 >= best.t || t1 < 0.0 {
            continue;
        }
        if let Some(th) = trace_object(obj, o, d, t0, t1.min(best.t)) {
            best = Hit {
                id: k as u32 + 2,
                t: th,
                normal: object_normal(obj, &(o + d * th)),
            };
        }
    }
    best
}

/// Whether the segment from `p` to `q` passes through an opaque object.
fn blocked(scene: &Scene, bounds: &[(V3, f64)], p: &V3, q: &V3) -> bool {
    let len = (q - p).norm();
    let d = (q - p) / len;
    scene.objects.iter().enumerate().any(|(k, obj)| {
        if obj.material == Material::Transparent {
            return false;
        }
        let (c, r) = bounds[k];
        match sphere_span(p, &d, &c, r) {
            Some((t0, t1)) if t1 > 0.0 && t0 < len => {
                trace_object(obj, p, &d, t0, t1.min(len)).is_some()
            }
            _ => false,
        }
    })
}

/// One pixel after geometry: the surface measured (if any) and whether it is shadowed.
#[derive(Debug, Clone, Copy)]
struct Sample {
    hit: Hit,
    /// Unit ray direction (table frame) and its z component in the camera frame.
    dir: V3,
    dz: f64,
    /// Lost before the sensor model (shadow, glass returning nothing).
    lost: bool,
}

fn geometry_pass(scene: &Scene, sensor: &Sensor, seed: u64) -> Vec<Sample> {
    let cam = &scene.camera;
    let intr = cam.intrinsics;
    let (w, h) = (intr.width, intr.height);
    let bounds: Vec<(V3, f64)> = scene.objects.iter().map(Object::bound).collect();
    let projector = cam.position + cam.axes[0] * sensor.baseline;
    (0..h)
        .into_par_iter()
        .flat_map_iter(|v| {
            let bounds = &bounds;
            (0..w).map(move |u| {
                let mut rng = Rng::stream(seed, (v * w + u) as u64);
                let c = V3::new(
                    (u as f64 - intr.cx) / intr.fx,
                    (v as f64 - intr.cy) / intr.fy,
                    1.0,
                );
                let cn = c.normalize();
                let dir = cam.axes[0] * cn.x + cam.axes[1] * cn.y + cam.axes[2] * cn.z;
                let o = cam.position;
                let mut hit = trace(scene, bounds, &o, &dir, |_| false);
                let mut lost = false;
                let glass = |id: u32| {
                    id >= 2 && scene.objects[id as usize - 2].material == Material::Transparent
                };
                if sensor.dropouts && glass(hit.id) {
                    let x = rng.uniform();
                    if x < 0.6 {
                        hit = trace(scene, bounds, &o, &dir, |k| {
                            scene.objects[k].material == Material::Transparent
                        });
                    } else if x < 0.9 {
                        lost = true;
                    }
                }
                if sensor.dropouts && hit.id > 0 && !lost {
                    let p = o + dir * hit.t;
                    lost = blocked(scene, bounds, &(p + hit.normal * 2e-3), &projector);
                }
                Sample {
                    hit,
                    dir,
                    dz: cn.z,
                    lost,
                }
            })
        })
        .collect()
}

/// Shading of a surface colour: ambient plus Lambert under a light above and behind the robot
/// (no colour noise: vision reads no colour, and flat colour keeps the clouds small).
fn shade(base: [u8; 3], n: &V3, texture: f64) -> [u8; 3] {
    let light = V3::new(0.3, -0.4, 1.0).normalize();
    let k = (0.5 + 0.5 * n.dot(&light).max(0.0)) * texture;
    base.map(|c| (c as f64 * k).clamp(0.0, 255.0) as u8)
}

/// Renders `scene` through `sensor`; `seed` drives the sensor's noise. The cloud carries the
/// ground truth in its `label` field (see the module documentation).
pub fn render(scene: &Scene, sensor: &Sensor, seed: u64) -> PointCloud {
    let intr = scene.camera.intrinsics;
    let (w, h) = (intr.width, intr.height);
    let samples = geometry_pass(scene, sensor, seed);
    let ids: Vec<u32> = samples
        .iter()
        .map(|s| if s.lost { 0 } else { s.hit.id })
        .collect();
    let fx = intr.fx;
    let rows: Vec<Vec<Reading>> = (0..h)
        .into_par_iter()
        .map(|v| {
            (0..w)
                .map(|u| {
                    let i = v * w + u;
                    // A separate stream from the geometry pass: the same pixel, new draws.
                    let mut rng = Rng::stream(seed ^ 0x5e75_0a11, i as u64);
                    pixel(scene, sensor, &samples, &ids, u, v, fx, seed, &mut rng)
                })
                .collect()
        })
        .collect();
    let mut cloud = PointCloud {
        width: w,
        height: h,
        points: Vec::with_capacity(w * h),
        colors: Some(Vec::with_capacity(w * h)),
        normals: None,
        labels: Some(Vec::with_capacity(w * h)),
        viewpoint: IDENTITY_VIEWPOINT,
    };
    for (p, c, l) in rows.into_iter().flatten() {
        cloud.points.push(p);
        if let Some(cs) = cloud.colors.as_mut() {
            cs.push(c);
        }
        if let Some(ls) = cloud.labels.as_mut() {
            ls.push(l);
        }
    }
    cloud
}

/// The sensor's reading of one pixel: point (NaN when missing), colour, truth label.
type Reading = ([f32; 3], [u8; 3], u32);

/// The sensor's reading of pixel `(u, v)`.
#[allow(clippy::too_many_arguments)]
fn pixel(
    scene: &Scene,
    sensor: &Sensor,
    samples: &[Sample],
    ids: &[u32],
    u: usize,
    v: usize,
    fx: f64,
    seed: u64,
    rng: &mut Rng,
) -> Reading {
    let intr = scene.camera.intrinsics;
    let (w, h) = (intr.width, intr.height);
    let s = samples[v * w + u];
    let id = ids[v * w + u];
    let nan = [f32::NAN; 3];
    let p_world = scene.camera.position + s.dir * s.hit.t.min(1e3);
    let color = match s.hit.id {
        0 => [55, 55, 60],
        1 => {
            let grain = 1.0 + 0.06 * (60.0 * p_world.x + 4.0 * (7.0 * p_world.y).sin()).sin();
            shade(scene.table.color, &s.hit.normal, grain)
        }
        k => shade(scene.objects[k as usize - 2].color, &s.hit.normal, 1.0),
    };
    if id == 0 {
        return (nan, color, 0);
    }
    let z = s.hit.t * s.dz;
    let mut missing = z < sensor.range[0] || z > sensor.range[1];
    if sensor.dropouts && !missing {
        let cos = s.hit.normal.dot(&s.dir).abs();
        missing = cos < 0.12 || (cos < 0.3 && rng.chance((0.3 - cos) / 0.18));
        if id >= 2 {
            let obj = &scene.objects[id as usize - 2];
            // Smooth noise in [0, 1) over the surface, one field per object.
            let patch = |p: &V3| value_noise(seed ^ (id as u64) << 48, &(p / sensor.patches));
            if obj.material == Material::Shiny {
                if sensor.patches > 0.0 {
                    // Specular where it faces the camera, and patches elsewhere.
                    missing |= rng.chance(0.8 * cos.powi(16)) || patch(&p_world) < 0.3;
                } else {
                    missing |= rng.chance(0.3 + 0.5 * cos.powi(16));
                }
            }
            // The correlation window loses thin parts and depth edges.
            let mut same = 0;
            let mut edge = false;
            for dv in -2i64..=2 {
                for du in -2i64..=2 {
                    let (uu, vv) = (u as i64 + du, v as i64 + dv);
                    if uu < 0 || vv < 0 || uu >= w as i64 || vv >= h as i64 {
                        continue;
                    }
                    let j = vv as usize * w + uu as usize;
                    if ids[j] == id {
                        same += 1;
                    } else if du.abs() + dv.abs() == 1 && samples[j].hit.t > s.hit.t + 0.03 {
                        edge = true;
                    }
                }
            }
            missing |= same < 11 && rng.chance(0.6);
            missing |= edge && rng.chance(0.25);
            if sensor.dark > 0.0 {
                let [r, g, b] = obj.color.map(f64::from);
                let lum = 0.299 * r + 0.587 * g + 0.114 * b;
                let p = sensor.dark * (1.0 - lum / DARK);
                missing |= lum < DARK
                    && if sensor.patches > 0.0 {
                        patch(&(p_world + V3::new(7.3, 1.1, 3.7))) < p
                    } else {
                        rng.chance(p)
                    };
            }
        }
    }
    if missing {
        return (nan, color, 0);
    }
    let mut z = z;
    if sensor.flying > 0.0 {
        // The 4-neighbour across the largest depth step, if any is over FLYING_STEP.
        let mut other: Option<f64> = None;
        for (du, dv) in [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)] {
            let (uu, vv) = (u as i64 + du, v as i64 + dv);
            if uu < 0 || vv < 0 || uu >= w as i64 || vv >= h as i64 {
                continue;
            }
            let n = samples[vv as usize * w + uu as usize];
            if n.hit.id == 0 {
                continue;
            }
            let zn = n.hit.t * n.dz;
            if (zn - z).abs() > FLYING_STEP && other.is_none_or(|o| (zn - z).abs() > (o - z).abs())
            {
                other = Some(zn);
            }
        }
        if let Some(zn) = other {
            if rng.chance(sensor.flying) {
                z += (zn - z) * rng.range(0.15, 0.85);
            }
        }
    }
    let mut zm = z + sensor.sigma(z) * rng.normal();
    if sensor.subpixel > 0.0 {
        let k = sensor.subpixel * fx * sensor.baseline;
        zm = k / (k / zm).round();
        zm = (zm * 1000.0).round() / 1000.0;
    }
    let x = (u as f64 - intr.cx) * zm / intr.fx;
    let y = (v as f64 - intr.cy) * zm / intr.fy;
    let label = if id == 1 { 1 } else { 10 * id };
    ([x as f32, y as f32, zm as f32], color, label)
}

/// Value noise: smooth in `p` (lattice spacing 1), in `[0, 1)`, one field per `seed`.
fn value_noise(seed: u64, p: &V3) -> f64 {
    let f = [p.x.floor(), p.y.floor(), p.z.floor()];
    let t = [p.x - f[0], p.y - f[1], p.z - f[2]].map(|t| t * t * (3.0 - 2.0 * t));
    let at = |dx: i64, dy: i64, dz: i64| {
        let i = [f[0] as i64 + dx, f[1] as i64 + dy, f[2] as i64 + dz];
        let key = (i[0].wrapping_mul(73_856_093) ^ i[1].wrapping_mul(19_349_663))
            ^ i[2].wrapping_mul(83_492_791);
        Rng::stream(seed, key as u64).uniform()
    };
    let lerp = |a: f64, b: f64, t: f64| a + (b - a) * t;
    let plane = |dz: i64| {
        lerp(
            lerp(at(0, 0, dz), at(1, 0, dz), t[0]),
            lerp(at(0, 1, dz), at(1, 1, dz), t[0]),
            t[1],
        )
    };
    lerp(plane(0), plane(1), t[2])
}

/// The object index of a truth label (`None` for no depth and the table).
pub fn truth_object(label: u32) -> Option<usize> {
    (label >= 20).then(|| (label / 10) as usize - 2)
}
