//! The object-recognition scenes of the `!`-block workloads (objects20's 300 clusters, the
//! robot's 15), written once for the bench and `ceiling-c`'s example: the including crate
//! defines `objects` by `mln!` on `benches/models/objects20.mln` and includes
//! `ceiling/objects20.rs` as `ceiling_objects`.
use super::{ceiling_objects, objects};
use mln_runtime::Rng;

/// An object-recognition scene: clusters of one shape each, with random neighbours.
pub struct Scene {
    /// The typed evidence of the generated model.
    pub ev: objects::Evidence,
    /// The clusters, in the order they were made.
    pub clusters: Vec<objects::Cluster>,
    /// Each cluster's shape, by name (for the ceiling).
    pub shapes: Vec<String>,
    /// The `isNextTo` pairs, both directions, by cluster index.
    pub next: Vec<(u32, u32)>,
}

/// `n` clusters, each of one shape, `k` random neighbours (symmetric), drawn from `seed`.
pub fn scene(n: u32, k: usize, seed: u64) -> Scene {
    let mut ev = objects::Evidence::new();
    let mut rng = Rng::new(seed);
    let clusters: Vec<objects::Cluster> = (0..n).map(|i| ev.cluster(&format!("C{i}"))).collect();
    let (mut shapes, mut next) = (Vec::new(), Vec::new());
    for (i, &c) in clusters.iter().enumerate() {
        let s = objects::Shape::ALL[rng.below(4) as usize];
        ev.assert(objects::ShapeAtom(c, s));
        shapes.push(s.to_string());
        for _ in 0..k {
            let j = rng.below(n);
            let d = clusters[j as usize];
            if d != c {
                ev.assert(objects::IsNextTo(c, d));
                ev.assert(objects::IsNextTo(d, c));
                next.extend([(i as u32, j), (j, i as u32)]);
            }
        }
    }
    Scene {
        ev,
        clusters,
        shapes,
        next,
    }
}

/// The generated sampler and the ceiling on the same distribution: a 4-cluster scene small
/// enough to mix (the 300-cluster graph orders into one value, a different one per chain),
/// `sweeps` sweeps of each; the largest difference of a marginal.
pub fn worst_marginal_gap(mln: &str, sweeps: usize) -> f64 {
    let small = scene(4, 1, 5);
    let mut ceiling = ceiling_objects::Objects20::new(mln, &small.shapes, &small.next, 7);
    let k = ceiling_objects::K;
    let mut freq = vec![0.0f64; 4 * k];
    let mut rng = Rng::new(3);
    for _ in 0..sweeps {
        ceiling.sweep(&mut rng);
        for (c, &v) in ceiling.values().iter().enumerate() {
            freq[c * k + v as usize] += 1.0 / sweeps as f64;
        }
    }
    let cfg = mln_runtime::GibbsConfig {
        samples: sweeps,
        chains: 1,
        ..Default::default()
    };
    let m = objects::Model::new().gibbs(&small.ev, &cfg);
    let mut worst = 0.0f64;
    for (c, &cl) in small.clusters.iter().enumerate() {
        for (v, &o) in objects::Object::ALL.iter().enumerate() {
            worst = worst.max((m.object(cl).prob(o) - freq[c * k + v]).abs());
        }
    }
    worst
}
