//! Gibbs atom updates per second, one core: the sampler that `mln!` generates, the interpreted
//! engine (ground network + `GibbsChain`) and, for smokers, the hand-specialised C ceiling
//! (`../shared/data/bench/ceiling/gibbs.c`, compiled and called by the bench-only crate
//! `ceiling-c`; skipped with a message where it or a C compiler is missing) and the Rust one
//! (`benches/ceiling/smokers.rs`), in one run. `cargo bench --bench compiled_gibbs`; it first
//! prints interleaved comparisons (ratios taken in the same rounds), then criterion's figures.
//!
//! Workloads: smokers N = 1,000 and 10,000 (`shared/data/bench/smokers/`), and an
//! object-recognition model with a 20-value `!` block (`benches/models/objects20.mln`, 300
//! clusters, random evidence).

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

#[path = "ceiling/objects20.rs"]
mod ceiling_objects;

#[path = "ceiling/scene.rs"]
mod scene;
use scene::{Scene, scene};

fn smokers_inputs(n: usize) -> (Model, mln_runtime::syntax::Database) {
    let text = std::fs::read_to_string(format!("{SMOKERS}smokers.mln")).unwrap();
    let model = parse_model(&text, "smokers.mln", &ParseOptions::default()).unwrap();
    let db = load_databases(&model, format!("{SMOKERS}smokers_{n}.db"))
        .unwrap()
        .remove(0);
    (model, db)
}

/// The smokers weights, as in `smokers.mln` and `gibbs.c`.
const W1: f64 = 0.646696;
const W2: f64 = 1.519900;

/// The C ceiling on `g`, or `None` (and why, printed once per call) where it is not built.
fn c_ceiling(g: &ceiling_c::Graph, seed: u64) -> Option<ceiling_c::Gibbs> {
    match ceiling_c::Gibbs::new(g, W1, W2, seed) {
        Ok(c) => Some(c),
        Err(e) => {
            println!("C ceiling skipped: {e}");
            None
        }
    }
}

fn interpreted(model: &Model, db: &mln_runtime::syntax::Database, q: &[&str]) -> GroundNetwork {
    let opts = GroundOptions {
        queries: q.iter().map(|s| s.to_string()).collect(),
        ..Default::default()
    };
    ground(model, db, &opts).unwrap().network
}

fn bench_smokers(c: &mut Criterion) {
    for n in [1000, 10000] {
        let (model, db) = smokers_inputs(n);
        let ev = smokers::Evidence::from_database(&model, &db).unwrap();
        let mut generated = smokers::Model::new().sampler(&ev, 1);
        let atoms = generated.unknown_atoms();
        let mut counts = vec![0u64; atoms];
        let mut ceiling = ceiling::from_database(&model, &db);
        assert_eq!(ceiling.unknown_atoms(), atoms);
        let mut cc = c_ceiling(&ceiling_c::Graph::from_smokers(&model, &db), 12345);

        let mut g = c.benchmark_group(format!("smokers_{n}"));
        g.throughput(Throughput::Elements(atoms as u64));
        g.bench_function("generated", |b| b.iter(|| generated.sweep()));
        if let Some(cc) = cc.as_mut() {
            assert_eq!(cc.updates_per_sweep(), atoms);
            g.bench_function("c_ceiling", |b| b.iter(|| cc.sweep_nocount(1)));
        }
        g.bench_function("generated_tally", |b| {
            b.iter(|| {
                generated.sweep();
                generated.tally(&mut counts)
            })
        });
        if let Some(cc) = cc.as_mut() {
            g.bench_function("c_ceiling_count", |b| b.iter(|| cc.sweep(1)));
        }
        let mut rng2 = Rng::new(2);
        g.bench_function("rust_ceiling", |b| {
            b.iter(|| ceiling.sweep(black_box(&mut rng2)))
        });
        if n == 1000 {
            let net = interpreted(&model, &db, &["Smokes", "Cancer"]);
            assert_eq!(net.n_atoms(), atoms);
            let mut rng = Rng::new(1);
            let values = mln_runtime::state::random_values(&net, &mut rng);
            let mut chain = GibbsChain::new(&net, values);
            g.bench_function("interpreted", |b| b.iter(|| chain.step(&mut rng)));
        }
        g.finish();
    }
}

const OBJECTS20: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/benches/models/objects20.mln");

/// The object-recognition workload: 300 clusters, 3 random neighbours each; the scene, and
/// the model and database for the interpreted engine.
fn objects_inputs() -> (Scene, Model, mln_runtime::syntax::Database) {
    let sc = scene(300, 3, 9);
    let text = std::fs::read_to_string(OBJECTS20).unwrap();
    let model = parse_model(&text, "objects20.mln", &ParseOptions::default()).unwrap();
    let db = sc.ev.to_database(&model).unwrap();
    (sc, model, db)
}

fn objects_ceiling(sc: &Scene, seed: u64) -> ceiling_objects::Objects20 {
    let text = std::fs::read_to_string(OBJECTS20).unwrap();
    ceiling_objects::Objects20::new(&text, &sc.shapes, &sc.next, seed)
}

fn bench_objects(c: &mut Criterion) {
    let (sc, model, db) = objects_inputs();
    let mut rng = Rng::new(9);
    let net = interpreted(&model, &db, &["object"]);
    let mut generated = objects::Model::new().sampler(&sc.ev, 1);
    assert_eq!(generated.unknown_atoms(), net.n_atoms());
    let mut ceiling = objects_ceiling(&sc, 3);
    assert_eq!(ceiling.unknown_atoms(), net.n_atoms());

    let mut g = c.benchmark_group("objects20_300");
    g.throughput(Throughput::Elements(net.n_atoms() as u64));
    g.bench_function("generated", |b| b.iter(|| generated.sweep()));
    let mut rng3 = Rng::new(3);
    g.bench_function("rust_ceiling", |b| {
        b.iter(|| ceiling.sweep(black_box(&mut rng3)))
    });
    let values = mln_runtime::state::random_values(&net, &mut rng);
    let mut chain = GibbsChain::new(&net, values);
    g.bench_function("interpreted", |b| b.iter(|| chain.step(&mut rng)));
    g.finish();
}

/// The robot's latency: one scene of 15 clusters (20-value blocks, 2 random neighbours each),
/// from typed evidence to marginals with 1,000 samples through the generated model
/// (`Model::gibbs`: prepare the evidence, burn-in 100, tally), one chain and the default two.
fn bench_latency(c: &mut Criterion) {
    let sc = scene(15, 2, 21);
    let mut g = c.benchmark_group("robot_scene_15");
    for chains in [1, 2] {
        let cfg = mln_runtime::GibbsConfig {
            samples: 1000,
            chains,
            ..Default::default()
        };
        g.bench_function(format!("gibbs_1000_samples_{chains}_chain"), |b| {
            b.iter(|| objects::Model::new().gibbs(black_box(&sc.ev), &cfg))
        });
    }
    g.finish();
}

#[path = "ceiling/clock.rs"]
mod clock;
use clock::{Engine, interleaved};

/// Prints one interleaved comparison: every engine's rate (best round, median round) and
/// every engine's ratio to the last one named in `base`.
fn print_rates(label: &str, names: &[&str], r: &[(f64, f64)], base: &str) {
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    let load = load
        .split_whitespace()
        .take(3)
        .collect::<Vec<_>>()
        .join(" ");
    println!("{label} (M atom updates/s, best / median round; load {load}):");
    let b = names.iter().position(|n| *n == base);
    for (name, &(best, med)) in names.iter().zip(r) {
        let ratio = b.map_or(String::new(), |b| {
            format!("  {name}/{base} {:.2} / {:.2}", best / r[b].0, med / r[b].1)
        });
        println!("  {name:<16} {:7.1} / {:7.1}{ratio}", best / 1e6, med / 1e6);
    }
}

/// Smokers N: the generated sampler against the C ceiling (with and without marginal counts
/// in the loop), the Rust ceiling and (N = 1,000) the interpreted engine, interleaved.
fn report_smokers(n: usize) {
    let (model, db) = smokers_inputs(n);
    let ev = smokers::Evidence::from_database(&model, &db).unwrap();
    let mut generated = smokers::Model::new().sampler(&ev, 1);
    let atoms = generated.unknown_atoms();
    let mut counts = vec![0u64; atoms];
    let mut tallied = smokers::Model::new().sampler(&ev, 2);
    let mut ceiling = ceiling::from_database(&model, &db);
    let graph = ceiling_c::Graph::from_smokers(&model, &db);
    let mut cc = c_ceiling(&graph, 12345);
    let mut ccount = c_ceiling(&graph, 54321);
    let base = if cc.is_some() {
        "c_ceiling"
    } else {
        "rust_ceiling"
    };
    let net = (n <= 1000).then(|| interpreted(&model, &db, &["Smokes", "Cancer"]));
    let mut rng = Rng::new(1);
    let mut chain = net.as_ref().map(|net| {
        let values = mln_runtime::state::random_values(net, &mut rng);
        GibbsChain::new(net, values)
    });
    let (mut rng2, mut rng3) = (Rng::new(2), Rng::new(3));
    // About 2 M updates per round for the fast engines.
    let sweeps = 2_000_000 / atoms;
    let mut gen_sweep = || generated.sweep();
    let mut gen_tally = || {
        tallied.sweep();
        tallied.tally(&mut counts)
    };
    let mut rust = || ceiling.sweep(&mut rng3);
    let mut c_plain = cc.as_mut().map(|c| move || c.sweep_nocount(1));
    let mut c_count = ccount.as_mut().map(|c| move || c.sweep(1));
    let mut interp = chain.as_mut().map(|c| move || c.step(&mut rng2));
    let mut engines: Vec<Engine> = vec![
        ("generated", sweeps, &mut gen_sweep),
        ("generated+tally", sweeps, &mut gen_tally),
        ("rust_ceiling", sweeps, &mut rust),
    ];
    if let (Some(a), Some(b)) = (c_plain.as_mut(), c_count.as_mut()) {
        engines.push(("c_ceiling", sweeps, a));
        engines.push(("c_ceiling+count", sweeps, b));
    }
    if let Some(f) = interp.as_mut() {
        engines.push(("interpreted", (sweeps / 10).max(1), f));
    }
    let names: Vec<&str> = engines.iter().map(|e| e.0).collect();
    let r = interleaved(20, atoms, &mut engines);
    drop(engines);
    print_rates(&format!("smokers_{n}"), &names, &r, base);
    if let (Some(g), Some(b)) = (
        names.iter().position(|n| *n == "generated+tally"),
        names.iter().position(|n| *n == "c_ceiling+count"),
    ) {
        println!(
            "  generated+tally/c_ceiling+count {:.2} / {:.2}",
            r[g].0 / r[b].0,
            r[g].1 / r[b].1
        );
    }
    if let Some(c) = ccount.as_mut() {
        // The same chain, marginals: the C ceiling's mean against the generated sampler's.
        c.reset_counts();
        c.sweep(2000);
        let (ms, mc) = c.mean_marginals();
        let q = c.updates_per_sweep() - graph.n;
        let c_mean = (ms * q as f64 + mc * graph.n as f64) / atoms as f64;
        let cfg = mln_runtime::GibbsConfig {
            samples: 2000,
            chains: 1,
            ..Default::default()
        };
        let m = smokers::Model::new().gibbs(&ev, &cfg);
        let g_mean = m.raw().probs.iter().sum::<f64>() / atoms as f64;
        println!("  mean marginal over the unknown atoms: C {c_mean:.4}, generated {g_mean:.4}");
    }
}

/// The C program itself on the same graph (its own loader and timer), as a cross-check of the
/// structures `ceiling_c` builds for it.
fn report_c_main(n: usize) {
    let (model, db) = smokers_inputs(n);
    let path = std::env::temp_dir().join(format!("mlnc-ceiling-smokers_{n}.txt"));
    if std::fs::write(&path, ceiling_c::Graph::from_smokers(&model, &db).to_text()).is_err() {
        return;
    }
    let sweeps = (4_000_000 / (1.7 * n as f64) as usize).to_string();
    let p = path.to_string_lossy();
    let args = [
        &p[..],
        &sweeps,
        "--reps",
        "5",
        "--burnin",
        "200",
        "--order",
        "degree",
    ];
    if let Err(e) = ceiling_c::run_main(&args) {
        println!("C ceiling program skipped: {e}");
    }
}

/// The same run's ratios, printed before criterion's own figures.
fn report() {
    println!(
        "C ceiling: {} ({})",
        ceiling_c::source().unwrap_or("not built"),
        ceiling_c::flags().unwrap_or("-")
    );
    for n in [1000, 10000] {
        report_smokers(n);
        report_c_main(n);
    }
    report_objects();
    report_latency();
}

/// Objects20: the generated sampler against the hand-written ceiling and the interpreted
/// engine, interleaved; and the marginals of generated and ceiling side by side.
fn report_objects() {
    let (sc, model, db) = objects_inputs();
    let net = interpreted(&model, &db, &["object"]);
    let mut generated = objects::Model::new().sampler(&sc.ev, 1);
    let mut ceiling = objects_ceiling(&sc, 3);
    let mut rng = Rng::new(1);
    let values = mln_runtime::state::random_values(&net, &mut rng);
    let mut chain = GibbsChain::new(&net, values);
    let mut rng3 = Rng::new(3);
    let mut gen_sweep = || generated.sweep();
    let mut ceil = || ceiling.sweep(&mut rng3);
    let mut interp = || chain.step(&mut rng);
    let mut engines: Vec<Engine> = vec![
        ("generated", 50, &mut gen_sweep),
        ("rust_ceiling", 50, &mut ceil),
        ("interpreted", 5, &mut interp),
    ];
    let names: Vec<&str> = engines.iter().map(|e| e.0).collect();
    let r = interleaved(20, net.n_atoms(), &mut engines);
    drop(engines);
    print_rates("objects20_300", &names, &r, "rust_ceiling");
    println!(
        "  generated/interpreted {:.2} / {:.2}",
        r[0].0 / r[2].0,
        r[0].1 / r[2].1
    );
    let sweeps = 40_000;
    let text = std::fs::read_to_string(OBJECTS20).unwrap();
    let worst = scene::worst_marginal_gap(&text, sweeps);
    println!(
        "  4-cluster scene, {sweeps} sweeps each: largest difference of a marginal, generated vs ceiling {worst:.4}"
    );
}

/// The robot's latency (see `bench_latency`), median and best of 50 calls, wall clock.
fn report_latency() {
    let sc = scene(15, 2, 21);
    for chains in [1, 2] {
        let cfg = mln_runtime::GibbsConfig {
            samples: 1000,
            chains,
            ..Default::default()
        };
        let mut t: Vec<f64> = (0..50)
            .map(|_| {
                let t0 = std::time::Instant::now();
                black_box(objects::Model::new().gibbs(black_box(&sc.ev), &cfg));
                t0.elapsed().as_secs_f64()
            })
            .collect();
        t.sort_by(f64::total_cmp);
        let mut p: Vec<f64> = (0..50)
            .map(|_| {
                let t0 = std::time::Instant::now();
                black_box(objects::Model::new().sampler(black_box(&sc.ev), 1));
                t0.elapsed().as_secs_f64()
            })
            .collect();
        p.sort_by(f64::total_cmp);
        println!(
            "robot_scene_15: prepare + 3 sweeps (Model::sampler) median {:.3} ms",
            p[25] * 1e3
        );
        println!(
            "robot_scene_15 ({} unknown atoms) evidence -> marginals, 1,000 samples, {chains} chain(s): median {:.3} ms, best {:.3} ms (wall, 50 calls)",
            15 * ceiling_objects::K,
            t[25] * 1e3,
            t[0] * 1e3
        );
    }
}

criterion_group!(benches, bench_smokers, bench_objects, bench_latency);

fn main() {
    report();
    benches();
    Criterion::default().configure_from_args().final_summary();
}
