//! Weight learning: counting (once per world), one objective evaluation, and a full learn, on
//! synthetic scene databases (5 and 50 scenes, `learn::synthetic`, seeded) and on the smokers
//! N = 200 world of `../shared/data/bench/smokers/`.
//!
//! `cargo bench --bench learning`; figures in BENCHMARKS.md, section "learning".

use criterion::{Criterion, criterion_group, criterion_main};
use mln_runtime::learn::{LearnConfig, Learner, Method, Prior, synthetic};
use mln_syntax::{Database, Model, ParseOptions};
use std::hint::black_box;
use std::time::Duration;

fn scenes(n: usize) -> (Model, Vec<Database>) {
    let m = mln_syntax::parse_model(
        &synthetic::scene_model(),
        "scenes.mln",
        &ParseOptions::default(),
    )
    .unwrap();
    let d =
        mln_syntax::parse_databases(&m, &synthetic::scene_databases(n, 7), "scenes.db").unwrap();
    (m, d)
}

fn smokers() -> (Model, Vec<Database>) {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data/bench/smokers");
    let m = mln_syntax::load_model(format!("{dir}/smokers.mln"), &ParseOptions::default()).unwrap();
    let d = mln_syntax::load_databases(&m, format!("{dir}/smokers_200.db")).unwrap();
    (m, d)
}

fn config(method: Method, query: &[&str]) -> LearnConfig {
    LearnConfig {
        method,
        query: query.iter().map(|s| s.to_string()).collect(),
        prior: Some(if method == Method::Cll {
            Prior::DISCRIMINATIVE
        } else {
            Prior::GENERATIVE
        }),
        ..LearnConfig::default()
    }
}

fn bench_case(c: &mut Criterion, name: &str, data: &(Model, Vec<Database>), cfg: &LearnConfig) {
    let (m, dbs) = data;
    let mut g = c.benchmark_group(name);
    g.sample_size(10).measurement_time(Duration::from_secs(3));
    g.bench_function("count", |b| {
        b.iter(|| black_box(Learner::new(m, dbs, cfg).unwrap()))
    });
    let mut l = Learner::new(m, dbs, cfg).unwrap();
    let w: Vec<f64> = (0..l.parameters().len())
        .map(|i| (i % 7) as f64 * 0.1 - 0.3)
        .collect();
    let mut grad = vec![0.0; w.len()];
    g.bench_function("evaluation", |b| {
        b.iter(|| black_box(l.objective(black_box(&w), &mut grad)))
    });
    g.bench_function("full learn", |b| {
        b.iter(|| {
            let mut l = Learner::new(m, dbs, cfg).unwrap();
            black_box(l.optimise())
        })
    });
    g.finish();
    let mut l = Learner::new(m, dbs, cfg).unwrap();
    let r = l.optimise();
    eprintln!(
        "{name}: {} weights, {:?}; {} iterations, {} evaluations, {:?}",
        l.parameters().len(),
        l.stats(),
        r.minimum.iterations,
        r.minimum.evaluations,
        r.minimum.stop
    );
}

fn learning(c: &mut Criterion) {
    let s5 = scenes(5);
    let s50 = scenes(50);
    bench_case(c, "scenes5_cll", &s5, &config(Method::Cll, &["object"]));
    bench_case(c, "scenes5_bpll", &s5, &config(Method::Bpll, &[]));
    bench_case(c, "scenes50_cll", &s50, &config(Method::Cll, &["object"]));
    bench_case(c, "scenes50_bpll", &s50, &config(Method::Bpll, &[]));
    bench_case(c, "scenes50_wpll", &s50, &config(Method::Wpll, &[]));
    let sm = smokers();
    bench_case(c, "smokers200_pll", &sm, &config(Method::Pll, &[]));
    bench_case(c, "smokers200_wpll", &sm, &config(Method::Wpll, &[]));
}

criterion_group!(benches, learning);
criterion_main!(benches);
