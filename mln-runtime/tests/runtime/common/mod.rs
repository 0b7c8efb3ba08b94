//! Helpers shared by the integration tests that compare the generated sampler with the
//! interpreted engine.
#![allow(dead_code)] // each test crate uses a different part

/// `pred(a, b)` (a ground atom as the grounding names it) to its predicate and arguments, the
/// form `Marginals::by_name` of a generated model takes.
pub fn split_atom(name: &str) -> (&str, Vec<&str>) {
    let (pred, args) = name
        .split_once('(')
        .expect("an atom name has an argument list");
    let args = args
        .trim_end_matches(')')
        .split(',')
        .map(str::trim)
        .collect();
    (pred, args)
}

pub mod random_mln;
