//! Inference benches on the smokers workloads (`../shared/data/bench/smokers/`): grounding
//! time, Gibbs atom updates per second on one core, MC-SAT samples per second.
//!
//! `cargo bench --bench inference`; figures are recorded in BENCHMARKS.md (inference section).

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use mln_runtime::ground::{GroundOptions, ground};
use mln_runtime::mcsat::McSatChain;
use mln_runtime::{Chain, GibbsChain, Rng};
use std::hint::black_box;
use std::time::Duration;

fn load(n: usize) -> (mln_syntax::Model, mln_syntax::Database) {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data/bench/smokers");
    let model = mln_syntax::load_model(format!("{dir}/smokers.mln"), &Default::default()).unwrap();
    let mut dbs = mln_syntax::load_databases(&model, format!("{dir}/smokers_{n}.db")).unwrap();
    (model, dbs.remove(0))
}

fn opts() -> GroundOptions {
    GroundOptions {
        queries: vec!["Smokes,Cancer".into()],
        ..Default::default()
    }
}

fn benches(c: &mut Criterion) {
    let sizes = [50, 200, 1000, 10000];
    let mut g = c.benchmark_group("ground");
    g.sample_size(10).measurement_time(Duration::from_secs(3));
    for &n in &sizes {
        let (model, db) = load(n);
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| black_box(ground(&model, &db, &opts()).unwrap()))
        });
    }
    g.finish();

    let mut g = c.benchmark_group("gibbs_sweep");
    g.sample_size(10).measurement_time(Duration::from_secs(3));
    for &n in &sizes {
        let (model, db) = load(n);
        let net = ground(&model, &db, &opts()).unwrap().network;
        g.throughput(Throughput::Elements(net.n_atoms() as u64));
        let mut chain = GibbsChain::new(&net, vec![false; net.n_atoms()]);
        let mut rng = Rng::new(1);
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| chain.step(&mut rng))
        });
    }
    g.finish();

    let mut g = c.benchmark_group("mcsat_sample");
    g.sample_size(10).measurement_time(Duration::from_secs(3));
    for &n in &sizes {
        let (model, db) = load(n);
        let net = ground(&model, &db, &opts()).unwrap().network;
        g.throughput(Throughput::Elements(1));
        let mut chain = McSatChain::new(&net, vec![false; net.n_atoms()], Default::default());
        let mut rng = Rng::new(1);
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| chain.step(&mut rng))
        });
    }
    g.finish();
}

criterion_group!(inference, benches);
criterion_main!(inference);
