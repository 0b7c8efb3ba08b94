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
    let mut m = String::new();
    let objects: Vec<String> = (0..OBJECTS).map(|o| format!("O{o}")).collect();
    let _ = writeln!(m, "object = {{{}}}", objects.join(", "));
    let _ = writeln!(m, "shp = {{{}}}", SHAPES.join(", "));
    let _ = writeln!(m, "col = {{{}}}", COLOURS.join(", "));
    let _ = writeln!(m, "siz = {{{}}}", SIZES.join(", "));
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
