//! Parsing + checking speed of the language crate on the largest example model,
//! `../shared/data/mln-examples/meals/mlns/meals_any_for.mln` (19,648 lines).
//!
//! `cargo bench --bench parse`; the figure is recorded in BENCHMARKS.md (mln-syntax section).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use mln_syntax::{ParseOptions, Semantics};
use std::hint::black_box;

const MEALS: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../shared/data/mln-examples/meals/mlns/meals_any_for.mln"
);

fn benches(c: &mut Criterion) {
    let text = std::fs::read_to_string(MEALS).expect("the meals example is readable");
    let options = ParseOptions::default();
    let mut g = c.benchmark_group("mln-syntax");
    g.throughput(Throughput::Bytes(text.len() as u64));
    g.sample_size(20);
    g.bench_function("parse+check meals_any_for.mln", |b| {
        b.iter(|| mln_syntax::parse_model(black_box(&text), MEALS, &options).expect("parses"))
    });
    let model = mln_syntax::parse_model(&text, MEALS, &options).expect("parses");
    g.bench_function("clausal form meals_any_for.mln", |b| {
        b.iter(|| mln_syntax::clausal_form(black_box(&model), Semantics::PerFormula).expect("cnf"))
    });
    g.bench_function("print meals_any_for.mln", |b| {
        b.iter(|| mln_syntax::print_model(black_box(&model)))
    });
    g.finish();
}

criterion_group!(parse, benches);
criterion_main!(parse);
