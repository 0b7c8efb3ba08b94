//! The sampler `mln!` generates against exact enumeration on a fixed handful of random
//! linked-block models (issue 10): `!` blocks linked by soft conjunctions and `near`
//! implications, hard formulas, an `EXIST`, evidence, weights of both signs with standard
//! deviation 3, 6 to 11 query atoms. Each model is the one `common::random_mln` makes from the
//! seed in its name (`random_mln_with(seed, 3.0, PerFormula)`; the interpreted oracle checks
//! hundreds of those at run time, `mln!` needs them at compile time), compiled into this crate.
//!
//! Settings as `sampler_oracle`: the default schedule with 4,000 samples per chain (2 chains),
//! so that an error above 0.03 is bias or a chain that does not mix rather than chance.
//!
//! What it guards: single-block updates stall when blocks are strongly coupled, and so the
//! generated sampler resamples small groups of linked blocks jointly, as the interpreted
//! `GibbsChain` does (`mln_runtime::compiled::block_groups`, at most
//! `compiled::MAX_GROUP_STATES` joint states; larger components are resampled pair by pair
//! and may still mix slowly). Without the joint update `r214` and `r274` fail here (BENCHMARKS.md).

use crate::common;

use mln_runtime::ground::{GroundOptions, ground};
use mln_runtime::syntax::{ParseOptions, parse_databases, parse_model};
use mln_runtime::{GibbsConfig, exact};

/// Largest error allowed on any query atom.
const TOL: f64 = 0.03;

/// The generated marginals of every query atom against exact enumeration: the largest error
/// (the test fails above [`TOL`], listing every atom).
macro_rules! oracle {
    ($m:ident, $db:expr, [$($q:expr),*]) => {{
        let model = parse_model($m::SOURCE, "model.mln", &ParseOptions::default()).unwrap();
        let db = parse_databases(&model, $db, "world.db").unwrap().remove(0);
        let opts = GroundOptions { queries: vec![$($q.to_string()),*], ..Default::default() };
        let g = ground(&model, &db, &opts).unwrap();
        let want = exact(&g.network, 1 << 22).unwrap().marginals.probs;
        let ev = $m::Evidence::from_database(&model, &db).unwrap();
        let cfg = GibbsConfig { samples: 4000, seed: 1, ..Default::default() };
        let got = $m::Model::new().gibbs(&ev, &cfg);
        let mut worst = 0.0f64;
        let mut report = String::new();
        for &a in &g.query {
            let name = g.atom_name(a).to_string();
            let (pred, args) = common::split_atom(&name);
            let p = got.by_name(pred, &args).unwrap_or_else(|| panic!("no atom {name}"));
            let w = want[a as usize];
            worst = worst.max((p - w).abs());
            report += &format!("  {name} exact {w:.4} generated {p:.4}\n");
        }
        eprintln!("{}: {} query atoms, largest error {worst:.4}", stringify!($m), g.query.len());
        assert!(g.query.len() >= 6, "{}: {} query atoms", stringify!($m), g.query.len());
        assert!(worst <= TOL, "{}: largest error {worst:.4}\n{report}", stringify!($m));
    }};
}

mln_runtime::mln!(mod r172 {
    cluster = {C0, C1, C2}
    kind = {K0, K1, K2, K3}
    col = {Red, Blue}
    object(cluster, kind!)
    color(cluster, col)
    near(cluster, cluster)
    flag(cluster)

    -1.440 color(?c, Red) ^ object(?c, K2)
    1.426 object(?c1, K1) ^ object(?c2, K1) ^ ?c1 =/= ?c2
    -3.041 object(?c1, K3) ^ object(?c2, K2) ^ ?c1 =/= ?c2
    2.321 near(?a, ?b) ^ object(?a, K3) => object(?b, K2)
    -2.016 near(?a, ?b) ^ object(?a, K1) => object(?b, K2)
    4.263 object(?c, K3) => EXIST ?d (near(?c, ?d) ^ object(?d, K1))
    2.026 flag(?c) => object(?c, K1)
    5.051 flag(?c)
    -4.551 flag(?c) ^ object(?c, K3)
    flag(?c) => !object(?c, K1).
}, query = [object, flag]);

#[test]
fn r172_evidence_exist_and_a_hard_formula() {
    oracle!(
        r172,
        "color(C2, Red)\nnear(C0, C2)\nnear(C1, C0)\nnear(C2, C0)\nnear(C2, C1)\nobject(C0, K2)\n",
        ["object", "flag"]
    );
}

mln_runtime::mln!(mod r234 {
    cluster = {C0, C1, C2}
    kind = {K0, K1, K2}
    col = {Red, Blue}
    object(cluster, kind!)
    color(cluster, col)
    near(cluster, cluster)
    flag(cluster)

    1.740 object(?c, K0)
    0.650 object(?c, K2)
    1.217 color(?c, Red) ^ object(?c, K1)
    -2.332 color(?c, Red) ^ object(?c, K1)
    -5.159 object(?c1, K0) ^ object(?c2, K2) ^ ?c1 =/= ?c2
    2.592 near(?a, ?b) ^ object(?a, K2) => object(?b, K1)
    4.611 flag(?c)
    -0.571 flag(?c) ^ object(?c, K2)
    flag(?c) => !object(?c, K1).
}, query = [object, flag]);

#[test]
fn r234_evidence_and_a_strong_negative_pair() {
    oracle!(
        r234,
        "color(C1, Red)\ncolor(C2, Red)\nnear(C0, C1)\nnear(C0, C2)\nnear(C1, C2)\nnear(C2, C0)\nobject(C0, K1)\n",
        ["object", "flag"]
    );
}

mln_runtime::mln!(mod r190 {
    cluster = {C0, C1, C2}
    kind = {K0, K1}
    col = {Red, Blue}
    object(cluster, kind!)
    color(cluster, col)
    near(cluster, cluster)
    flag(cluster)

    2.364 color(?c, Blue) ^ object(?c, K1)
    3.305 object(?c1, K1) ^ object(?c2, K1) ^ ?c1 =/= ?c2
    9.087 object(?c1, K1) ^ object(?c2, K0) ^ ?c1 =/= ?c2
    -6.203 object(?c1, K1) ^ object(?c2, K0) ^ ?c1 =/= ?c2
    0.211 near(?a, ?b) ^ object(?a, K0) => object(?b, K0)
    -0.833 near(?a, ?b) ^ object(?a, K1) => object(?b, K1)
    -1.720 flag(?c) ^ object(?c, K0)
    !(object(?c1, K0) ^ object(?c2, K0) ^ near(?c1, ?c2)).
}, query = [object, flag]);

#[test]
fn r190_strong_pairs_and_a_hard_pair() {
    oracle!(
        r190,
        "color(C0, Blue)\nnear(C0, C1)\nnear(C0, C2)\nnear(C1, C0)\nnear(C2, C1)\n",
        ["object", "flag"]
    );
}

mln_runtime::mln!(mod r274 {
    cluster = {C0, C1, C2, C3}
    kind = {K0, K1}
    col = {Red, Blue}
    object(cluster, kind!)
    color(cluster, col)
    near(cluster, cluster)

    4.809 color(?c, Red) ^ object(?c, K1)
    1.902 color(?c, Blue) ^ object(?c, K1)
    0.300 object(?c1, K1) ^ object(?c2, K0) ^ ?c1 =/= ?c2
    1.038 near(?a, ?b) ^ object(?a, K1) => object(?b, K0)
    1.118 near(?a, ?b) ^ object(?a, K1) => object(?b, K1)
    0.522 near(?a, ?b) ^ object(?a, K1) => object(?b, K0)
    4.002 object(?c, K1) => EXIST ?d (near(?c, ?d) ^ object(?d, K0))
    !(object(?c1, K0) ^ object(?c2, K0) ^ near(?c1, ?c2)).
}, query = [object]);

#[test]
fn r274_four_clusters_exist_and_a_hard_pair() {
    oracle!(
        r274,
        "near(C1, C0)\nnear(C1, C3)\nnear(C2, C0)\nnear(C2, C3)\nnear(C3, C0)\n",
        ["object"]
    );
}

mln_runtime::mln!(mod r181 {
    cluster = {C0, C1, C2}
    kind = {K0, K1, K2}
    col = {Red, Blue}
    object(cluster, kind!)
    color(cluster, col)
    near(cluster, cluster)

    1.639 object(?c, K2)
    -2.046 object(?c, K1)
    1.790 object(?c1, K1) ^ object(?c2, K0) ^ ?c1 =/= ?c2
    -0.098 object(?c1, K1) ^ object(?c2, K1) ^ ?c1 =/= ?c2
    0.452 object(?c1, K0) ^ object(?c2, K1) ^ ?c1 =/= ?c2
    3.258 near(?a, ?b) ^ object(?a, K0) => object(?b, K2)
    4.134 near(?a, ?b) ^ object(?a, K0) => object(?b, K0)
    !(object(?c1, K0) ^ object(?c2, K0) ^ near(?c1, ?c2)).
}, query = [object]);

#[test]
fn r181_implications_against_a_hard_pair() {
    oracle!(
        r181,
        "color(C0, Red)\ncolor(C1, Blue)\ncolor(C2, Blue)\nnear(C0, C1)\nnear(C0, C2)\nnear(C2, C0)\nnear(C2, C1)\n",
        ["object"]
    );
}

mln_runtime::mln!(mod r214 {
    cluster = {C0, C1, C2}
    kind = {K0, K1}
    col = {Red, Blue}
    object(cluster, kind!)
    color(cluster, col)
    near(cluster, cluster)
    flag(cluster)

    4.167 object(?c, K0)
    2.488 object(?c, K1)
    0.841 color(?c, Red) ^ object(?c, K0)
    -4.498 color(?c, Blue) ^ object(?c, K1)
    -0.307 object(?c1, K1) ^ object(?c2, K1) ^ ?c1 =/= ?c2
    4.976 near(?a, ?b) ^ object(?a, K0) => object(?b, K1)
    2.905 near(?a, ?b) ^ object(?a, K1) => object(?b, K0)
    1.158 near(?a, ?b) ^ object(?a, K1) => object(?b, K1)
    -7.498 flag(?c) ^ object(?c, K1)
    7.244 flag(?c) ^ object(?c, K1)
    -0.714 flag(?c) ^ object(?c, K0)
    !(object(?c1, K0) ^ object(?c2, K0) ^ near(?c1, ?c2)).
}, query = [object, flag]);

#[test]
fn r214_flags_linked_to_blocks() {
    oracle!(
        r214,
        "color(C1, Red)\ncolor(C2, Blue)\nnear(C0, C2)\nnear(C1, C2)\n",
        ["object", "flag"]
    );
}

/// The models are the generator's: a change to `random_mln` that changes them is caught here
/// (the compiled copies would silently stop being what the doc says).
#[test]
fn the_models_are_the_generators() {
    use common::random_mln::random_mln_with;
    use mln_runtime::syntax::Semantics;
    for (seed, source) in [
        (172, r172::SOURCE),
        (234, r234::SOURCE),
        (190, r190::SOURCE),
        (274, r274::SOURCE),
        (181, r181::SOURCE),
        (214, r214::SOURCE),
    ] {
        let m = random_mln_with(seed, 3.0, Semantics::PerFormula);
        let lines = |t: &str| -> Vec<String> {
            t.lines()
                .map(|l| l.split_whitespace().collect::<Vec<_>>().join(" "))
                .filter(|l| !l.is_empty())
                .collect()
        };
        assert_eq!(lines(source), lines(&m.mln), "seed {seed}");
    }
}
