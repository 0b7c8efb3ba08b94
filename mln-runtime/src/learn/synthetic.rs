//! Seeded synthetic training data of the kind the vision pipeline produces: scenes of about
//! five clusters (segments), ten evidence predicates (shape, colour, size, flags, spatial
//! relations) and a 20-value `object(cluster, object!)` block, with an object-recognition
//! model of `+` formulas over them. For benchmarks and tests; generated here, so no third-party
//! data is shipped.

use crate::rng::Rng;
use std::fmt::Write;

/// Number of object classes (values of the `object!` block).
pub const OBJECTS: usize = 20;
const SHAPES: [&str; 5] = ["Sphere", "Cylinder", "Box", "Plane", "Cone"];
const COLOURS: [&str; 6] = ["Red", "Green", "Blue", "White", "Black", "Yellow"];
const SIZES: [&str; 3] = ["Small", "Medium", "Large"];

/// The object-recognition model: every evidence predicate paired with every object class
/// through `+` variables (500 weights once expanded), all weights to be learned, and
/// the query atoms of different clusters never in one formula, so that the conditional
/// likelihood of `object` is exact.
pub fn scene_model() -> String {
    let mut m = domain_lines();
    m.push_str(
        "
object(cluster, object!)
shape(cluster, shp)
colour(cluster, col)
size(cluster, siz)
handle(cluster)
flat(cluster)
tall(cluster)
onTable(cluster)
near(cluster, cluster)
leftOf(cluster, cluster)
above(cluster, cluster)

0 shape(c, +s) ^ object(c, +o)
0 colour(c, +k) ^ object(c, +o)
0 size(c, +z) ^ object(c, +o)
0 handle(c) ^ object(c, +o)
0 flat(c) ^ object(c, +o)
0 tall(c) ^ object(c, +o)
0 onTable(c) ^ object(c, +o)
0 near(c, d) ^ tall(d) ^ object(c, +o)
0 leftOf(c, d) ^ shape(d, +s) ^ object(c, +o)
0 above(c, d) ^ flat(d) ^ object(c, +o)
",
    );
    m
}

/// `scenes` worlds separated by `---`, each with 4 to 6 clusters whose evidence depends on
/// their object class (each class has a typical shape, colour, size and flags, observed with
/// noise). The same seed gives the same text.
pub fn scene_databases(scenes: usize, seed: u64) -> String {
    let mut rng = Rng::new(seed);
    // Per class: typical shape, colour, size, and the probability of each flag.
    let mut profile = Rng::new(seed ^ 0x5eed_cafe);
    let classes: Vec<(usize, usize, usize, [f64; 4])> = (0..OBJECTS)
        .map(|_| {
            (
                profile.below(SHAPES.len() as u32) as usize,
                profile.below(COLOURS.len() as u32) as usize,
                profile.below(SIZES.len() as u32) as usize,
                [0.0; 4].map(|_| 0.1 + 0.8 * profile.next_f64()),
            )
        })
        .collect();
    let mut out = String::new();
    for s in 0..scenes {
        if s > 0 {
            out.push_str("---\n");
        }
        let n = 4 + rng.below(3) as usize;
        let names: Vec<String> = (0..n).map(|i| format!("C{i}")).collect();
        for name in &names {
            let o = rng.below(OBJECTS as u32) as usize;
            let (shape, colour, size, flags) = classes[o];
            let noisy = |rng: &mut Rng, typical: usize, k: usize| {
                if rng.chance(0.8) {
                    typical
                } else {
                    rng.below(k as u32) as usize
                }
            };
            let _ = writeln!(out, "object({name}, O{o})");
            let sh = noisy(&mut rng, shape, SHAPES.len());
            let _ = writeln!(out, "shape({name}, {})", SHAPES[sh]);
            let co = noisy(&mut rng, colour, COLOURS.len());
            let _ = writeln!(out, "colour({name}, {})", COLOURS[co]);
            let si = noisy(&mut rng, size, SIZES.len());
            let _ = writeln!(out, "size({name}, {})", SIZES[si]);
            for (flag, p) in ["handle", "flat", "tall", "onTable"].iter().zip(flags) {
                if rng.chance(p) {
                    let _ = writeln!(out, "{flag}({name})");
                }
            }
        }
        for (i, a) in names.iter().enumerate() {
            for (j, b) in names.iter().enumerate() {
                if i == j {
                    continue;
                }
                if rng.chance(0.4) {
                    let _ = writeln!(out, "near({a}, {b})");
                }
                if i < j && rng.chance(0.5) {
                    let _ = writeln!(out, "leftOf({a}, {b})");
                }
                if rng.chance(0.1) {
                    let _ = writeln!(out, "above({a}, {b})");
                }
            }
        }
    }
    out
}

/// Scene contexts of [`context_scenes`] (say kitchen, office, ...): each has 5 typical classes.
pub const CONTEXTS: usize = 4;
/// Classes per context; class `o` is slot `o % SLOTS` of context `o / SLOTS`.
const SLOTS: usize = OBJECTS / CONTEXTS;
const FLAGS: [&str; 3] = ["handle", "flat", "tall"];

/// The model for [`context_scenes`] (pracmln's syntax): a prior weight per class and unit
/// templates of every evidence predicate with the `object!` block (a weight per class and
/// shape, colour or size value, and per class and flag: 360 weights). `cooccurrence` adds
/// pracmln's scene co-occurrence idiom, a weight per ordered pair of distinct classes seen on
/// two distinct clusters of one scene (380 weights), which links every query block of a scene
/// to every other. `noise` adds `noise(?c) ^ object(?c, +?o)`, whose evidence is independent of
/// the class: a formula without information.
pub fn context_model(cooccurrence: bool, noise: bool) -> String {
    let mut m = domain_lines();
    m.push_str(
        "
object(cluster, object!)
shape(cluster, shp)
colour(cluster, col)
size(cluster, siz)
handle(cluster)
flat(cluster)
tall(cluster)
noise(cluster)

0 object(?c, +?o)
0 shape(?c, +?s) ^ object(?c, +?o)
0 colour(?c, +?k) ^ object(?c, +?o)
0 size(?c, +?z) ^ object(?c, +?o)
0 handle(?c) ^ object(?c, +?o)
0 flat(?c) ^ object(?c, +?o)
0 tall(?c) ^ object(?c, +?o)
",
    );
    if cooccurrence {
        m.push_str("#unique{+?t1, +?t2}\n0 object(?c1, +?t1) ^ object(?c2, +?t2) ^ ?c1 =/= ?c2\n");
    }
    if noise {
        m.push_str("0 noise(?c) ^ object(?c, +?o)\n");
    }
    m
}

/// `scenes` worlds (`---`-separated) for [`context_model`]. Each scene has a hidden context
/// and 3 to 6 clusters; a cluster's class is one of its context's 5 classes (probability 0.85)
/// or any class. The 4 classes of one slot (one per context) look alike: shape and size
/// depend on the slot only (observed right with probability 0.8), the flags too; only the
/// colour, right with probability 0.4, depends on the context as well. So a cluster's own
/// evidence tells the slot but hardly the context, and the classes of the other clusters of
/// its scene tell the context: what the co-occurrence formula can learn. `noise(c)` holds
/// with probability 0.5 whatever the class. The same seed gives the same text.
pub fn context_scenes(scenes: usize, seed: u64) -> String {
    let mut rng = Rng::new(seed);
    let mut profile = Rng::new(0xc0_0c_c0);
    let flags: Vec<[f64; 3]> = (0..SLOTS)
        .map(|_| [0.0; 3].map(|_| 0.1 + 0.8 * profile.next_f64()))
        .collect();
    let mut out = String::new();
    for s in 0..scenes {
        if s > 0 {
            out.push_str("---\n");
        }
        let context = rng.below(CONTEXTS as u32) as usize;
        let n = 4 + rng.below(5) as usize;
        for i in 0..n {
            let o = if rng.chance(0.85) {
                context * SLOTS + rng.below(SLOTS as u32) as usize
            } else {
                rng.below(OBJECTS as u32) as usize
            };
            let (slot, ctx) = (o % SLOTS, o / SLOTS);
            let mut noisy = |typical: usize, k: usize, right: f64| {
                if rng.chance(right) {
                    typical
                } else {
                    rng.below(k as u32) as usize
                }
            };
            let sh = noisy(slot % SHAPES.len(), SHAPES.len(), 0.85);
            let si = noisy((slot + ctx) % SIZES.len(), SIZES.len(), 0.7);
            let co = noisy((slot + 2 * ctx) % COLOURS.len(), COLOURS.len(), 0.6);
            let _ = writeln!(out, "object(C{i}, O{o})");
            let _ = writeln!(out, "shape(C{i}, {})", SHAPES[sh]);
            let _ = writeln!(out, "colour(C{i}, {})", COLOURS[co]);
            let _ = writeln!(out, "size(C{i}, {})", SIZES[si]);
            for (flag, &p) in FLAGS.iter().zip(&flags[slot]) {
                if rng.chance(p) {
                    let _ = writeln!(out, "{flag}(C{i})");
                }
            }
            if rng.chance(0.5) {
                let _ = writeln!(out, "noise(C{i})");
            }
        }
    }
    out
}

/// The closed domains both scene models declare: the classes and the feature values.
fn domain_lines() -> String {
    let mut m = String::new();
    let objects: Vec<String> = (0..OBJECTS).map(|o| format!("O{o}")).collect();
    let _ = writeln!(m, "object = {{{}}}", objects.join(", "));
    let _ = writeln!(m, "shp = {{{}}}", SHAPES.join(", "));
    let _ = writeln!(m, "col = {{{}}}", COLOURS.join(", "));
    let _ = writeln!(m, "siz = {{{}}}", SIZES.join(", "));
    m
}
