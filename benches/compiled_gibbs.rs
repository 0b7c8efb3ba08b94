//! Gibbs atom updates per second, one core: the sampler that `mln!` generates, the interpreted
//! engine (ground network + `GibbsChain`) and, for smokers, a hand-specialised ceiling, in one
//! run. `cargo bench --bench compiled_gibbs`.
//!
//! Workloads: smokers N = 1000 (`shared/data/bench/smokers/`), and an object-recognition model
//! with a 20-value `!` block (`benches/models/objects20.mln`, 300 clusters, random evidence).

use criterion::{Criterion, Throughput, criterion_group};
use mln_runtime::ground::{GroundOptions, ground};
use mln_runtime::syntax::{Model, ParseOptions, load_databases, parse_model};
use mln_runtime::{Chain, GibbsChain, GroundNetwork, Rng};
use std::hint::black_box;

mln_runtime::mln!(mod smokers = "../shared/data/bench/smokers/smokers.mln", query = [Smokes, Cancer]);
mln_runtime::mln!(mod objects = "benches/models/objects20.mln", query = [object]);

const SMOKERS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data/bench/smokers/");

#[path = "ceiling/smokers.rs"]
mod ceiling;

fn smokers_inputs() -> (Model, mln_runtime::syntax::Database) {
    let text = std::fs::read_to_string(format!("{SMOKERS}smokers.mln")).unwrap();
    let model = parse_model(&text, "smokers.mln", &ParseOptions::default()).unwrap();
    let db = load_databases(&model, format!("{SMOKERS}smokers_1000.db"))
        .unwrap()
        .remove(0);
    (model, db)
}

fn interpreted(model: &Model, db: &mln_runtime::syntax::Database, q: &[&str]) -> GroundNetwork {
    let opts = GroundOptions {
        queries: q.iter().map(|s| s.to_string()).collect(),
        ..Default::default()
    };
    ground(model, db, &opts).unwrap().network
}

fn bench_smokers(c: &mut Criterion) {
    let (model, db) = smokers_inputs();
    let net = interpreted(&model, &db, &["Smokes", "Cancer"]);
    let ev = smokers::Evidence::from_database(&model, &db).unwrap();
    let mut generated = smokers::Model::new().sampler(&ev, 1);
    assert_eq!(generated.unknown_atoms(), net.n_atoms());

    let mut ceiling = ceiling::from_database(&model, &db);
    assert_eq!(ceiling.unknown_atoms(), net.n_atoms());

    let mut g = c.benchmark_group("smokers_1000");
    g.throughput(Throughput::Elements(net.n_atoms() as u64));
    g.bench_function("generated", |b| b.iter(|| generated.sweep()));
    let mut rng = Rng::new(1);
    let values = mln_runtime::state::random_values(&net, &mut rng);
    let mut chain = GibbsChain::new(&net, values);
    g.bench_function("interpreted", |b| b.iter(|| chain.step(&mut rng)));
    let mut rng2 = Rng::new(2);
    g.bench_function("ceiling", |b| {
        b.iter(|| ceiling.sweep(black_box(&mut rng2)))
    });
    g.finish();
}

/// The object-recognition workload: 300 clusters, each of one shape, 3 random neighbours
/// (symmetric); the typed evidence, and the model and database for the interpreted engine.
fn objects_inputs() -> (objects::Evidence, Model, mln_runtime::syntax::Database) {
    let mut ev = objects::Evidence::new();
    let mut rng = Rng::new(9);
    let clusters: Vec<objects::Cluster> = (0..300).map(|i| ev.cluster(&format!("C{i}"))).collect();
    for &c in &clusters {
        let s = objects::Shape::ALL[rng.below(4) as usize];
        ev.assert(objects::ShapeAtom(c, s));
        for _ in 0..3 {
            let d = clusters[rng.below(300) as usize];
            if d != c {
                ev.assert(objects::IsNextTo(c, d));
                ev.assert(objects::IsNextTo(d, c));
            }
        }
    }
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/benches/models/objects20.mln"
    ))
    .unwrap();
    let model = parse_model(&text, "objects20.mln", &ParseOptions::default()).unwrap();
    let db = ev.to_database(&model).unwrap();
    (ev, model, db)
}

fn bench_objects(c: &mut Criterion) {
    let (ev, model, db) = objects_inputs();
    let mut rng = Rng::new(9);
    let net = interpreted(&model, &db, &["object"]);
    let mut generated = objects::Model::new().sampler(&ev, 1);
    assert_eq!(generated.unknown_atoms(), net.n_atoms());

    let mut g = c.benchmark_group("objects20_300");
    g.throughput(Throughput::Elements(net.n_atoms() as u64));
    g.bench_function("generated", |b| b.iter(|| generated.sweep()));
    let values = mln_runtime::state::random_values(&net, &mut rng);
    let mut chain = GibbsChain::new(&net, values);
    g.bench_function("interpreted", |b| b.iter(|| chain.step(&mut rng)));
    g.finish();
}

/// Best of `rounds` timings of `sweeps` sweeps, the engines interleaved so that the load of a
/// shared machine hits all of them alike: atom updates per second of each.
fn interleaved(
    rounds: usize,
    sweeps: usize,
    updates: usize,
    engines: &mut [(&str, &mut dyn FnMut())],
) -> Vec<f64> {
    let mut best = vec![f64::INFINITY; engines.len()];
    for _ in 0..rounds {
        for (i, (_, f)) in engines.iter_mut().enumerate() {
            let t = std::time::Instant::now();
            for _ in 0..sweeps {
                f();
            }
            best[i] = best[i].min(t.elapsed().as_secs_f64());
        }
    }
    best.iter().map(|t| (sweeps * updates) as f64 / t).collect()
}

/// The same run's ratios, printed before criterion's own figures.
fn report() {
    let (model, db) = smokers_inputs();
    let net = interpreted(&model, &db, &["Smokes", "Cancer"]);
    let ev = smokers::Evidence::from_database(&model, &db).unwrap();
    let mut generated = smokers::Model::new().sampler(&ev, 1);
    let mut ceiling = ceiling::from_database(&model, &db);
    let mut rng = Rng::new(1);
    let values = mln_runtime::state::random_values(&net, &mut rng);
    let mut chain = GibbsChain::new(&net, values);
    let mut rng2 = Rng::new(2);
    let mut rng3 = Rng::new(3);
    let r = interleaved(
        40,
        200,
        net.n_atoms(),
        &mut [
            ("generated", &mut || generated.sweep()),
            ("interpreted", &mut || chain.step(&mut rng2)),
            ("ceiling", &mut || ceiling.sweep(&mut rng3)),
        ],
    );
    println!(
        "smokers_1000 best-of-40 (M atom updates/s): generated {:.1}, interpreted {:.1}, ceiling {:.1}; generated/interpreted {:.2}, generated/ceiling {:.2}",
        r[0] / 1e6,
        r[1] / 1e6,
        r[2] / 1e6,
        r[0] / r[1],
        r[0] / r[2]
    );
    let (ev, model, db) = objects_inputs();
    let net = interpreted(&model, &db, &["object"]);
    let mut generated = objects::Model::new().sampler(&ev, 1);
    let values = mln_runtime::state::random_values(&net, &mut rng);
    let mut chain = GibbsChain::new(&net, values);
    let r = interleaved(
        40,
        50,
        net.n_atoms(),
        &mut [
            ("generated", &mut || generated.sweep()),
            ("interpreted", &mut || chain.step(&mut rng2)),
        ],
    );
    println!(
        "objects20_300 best-of-40 (M atom updates/s): generated {:.1}, interpreted {:.1}; generated/interpreted {:.2}",
        r[0] / 1e6,
        r[1] / 1e6,
        r[0] / r[1]
    );
}

criterion_group!(benches, bench_smokers, bench_objects);

fn main() {
    report();
    benches();
    Criterion::default().configure_from_args().final_summary();
}
