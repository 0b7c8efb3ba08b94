//! MC-SAT and Gibbs against exact enumeration on hundreds of random linked-block models
//! (`common::random_mln`), and the four cases that the old MC-SAT got wrong (issue 10).
//!
//! Settings are the defaults of `mlnc infer` except the number of samples: 4,000 per chain
//! (2 chains) instead of 1,000. At 1,000 the standard error of one marginal alone is up to
//! 0.011, and among the thousands of query atoms below some would pass 0.03 by chance; at
//! 4,000 it is 0.0056, so an error above 0.03 is bias or a chain that does not mix.
//!
//! Limit: the models' weights have standard deviations up to 3, blocks of up to 4 values and
//! up to 4 linked blocks; both samplers rely on resampling linked blocks jointly
//! (`gibbs::block_groups`, at most `gibbs::MAX_GROUP_STATES` joint states), so on larger
//! strongly linked components (more than 64 joint states of strongly coupled blocks) they
//! may still mix slowly.

use crate::common;

use common::random_mln::{RandomMln, random_mln};
use mln_runtime::ground::{GroundOptions, Grounding, ground};
use mln_runtime::syntax::{ParseOptions, Semantics, load_databases, load_model, parse_model};
use mln_runtime::{GibbsConfig, McSatConfig, exact, gibbs, mc_sat};

/// Random models checked.
const MODELS: u64 = 200;
/// Largest error allowed on any query atom.
const TOL: f64 = 0.03;

fn schedule(samples: usize, seed: u64) -> GibbsConfig {
    GibbsConfig {
        samples,
        seed,
        ..Default::default()
    }
}

fn mcsat_cfg(samples: usize, seed: u64) -> McSatConfig {
    McSatConfig {
        schedule: schedule(samples, seed),
        ..Default::default()
    }
}

/// The largest error over the query atoms, with the report of every query atom.
fn worst(g: &Grounding, want: &[f64], got: &[f64]) -> (f64, String) {
    let mut err = 0.0f64;
    let mut report = String::new();
    for &a in &g.query {
        let (w, x) = (want[a as usize], got[a as usize]);
        err = err.max((w - x).abs());
        report += &format!("  {} exact {w:.4} got {x:.4}\n", g.atom_name(a));
    }
    (err, report)
}

fn check_random(method: &str, run: impl Fn(&RandomMln, &Grounding) -> Vec<f64>) {
    let mut failures = Vec::new();
    let mut largest = 0.0f64;
    for seed in 0..MODELS {
        let m = random_mln(seed);
        let (_, _, g) = m.ground();
        let want = exact(&g.network, 1 << 22).unwrap().marginals.probs;
        let got = run(&m, &g);
        let (err, report) = worst(&g, &want, &got);
        largest = largest.max(err);
        if err > TOL {
            failures.push(format!("{m}{method}: max error {err:.4}\n{report}"));
        }
    }
    eprintln!("{method}: largest error {largest:.4} over {MODELS} random models");
    assert!(
        failures.is_empty(),
        "{} of {MODELS} models over {TOL}; the first:\n{}",
        failures.len(),
        failures[0]
    );
}

#[test]
fn mcsat_matches_exact_on_random_linked_models() {
    check_random("MC-SAT", |m, g| {
        mc_sat(&g.network, &mcsat_cfg(4000, m.seed)).unwrap().probs
    });
}

#[test]
fn gibbs_matches_exact_on_random_linked_models() {
    check_random("Gibbs", |m, g| {
        gibbs(&g.network, &schedule(4000, m.seed)).unwrap().probs
    });
}

/// The generator covers what the issue asks for: both semantics, one query atom, linked
/// blocks, hard formulas, existentials, evidence, both signs of weight.
#[test]
fn random_models_cover_the_shapes() {
    let ms: Vec<RandomMln> = (0..MODELS).map(random_mln).collect();
    let count = |f: &dyn Fn(&RandomMln) -> bool| ms.iter().filter(|m| f(m)).count();
    assert!(count(&|m| m.semantics == Semantics::PerFormula) >= 50);
    assert!(count(&|m| m.semantics == Semantics::AlchemyClauses) >= 50);
    assert!(count(&|m| m.queries.len() == 1 && m.queries[0].contains('(')) >= 20);
    assert!(count(&|m| m.mln.contains("EXIST")) >= 20);
    assert!(count(&|m| m.mln.contains(").\n")) >= 20);
    assert!(count(&|m| m.mln.contains("\n-")) >= 100);
    assert!(count(&|m| m.db.contains("object(")) >= 5);
    assert!(count(&|m| m.mln.contains("^ ?c1 =/= ?c2")) == MODELS as usize);
    let sizes: Vec<usize> = ms.iter().map(|m| m.ground().2.query.len()).collect();
    assert!(
        sizes.contains(&1) && sizes.iter().any(|&n| n >= 16),
        "{sizes:?}"
    );
}

fn shared(rel: &str) -> String {
    format!("{}/../../shared/data/{rel}", env!("CARGO_MANIFEST_DIR"))
}

fn ground_text(mln: &str, db: &str, queries: &[&str], semantics: Semantics) -> Grounding {
    let model = parse_model(mln, "model.mln", &ParseOptions::default()).unwrap();
    let db = mln_runtime::syntax::parse_databases(&model, db, "world.db")
        .unwrap()
        .remove(0);
    let opts = GroundOptions {
        queries: queries.iter().map(|q| q.to_string()).collect(),
        semantics,
        ..Default::default()
    };
    ground(&model, &db, &opts).unwrap()
}

/// Issue 10, case 1: one query atom. The old MC-SAT printed `Cancer(Ivan) 0.0000` for seeds 1
/// and 2 (exact 0.6563): SampleSAT started from the current state and made exactly
/// `2 * atoms` moves, so on one free atom it always came back to where it started.
#[test]
fn one_query_atom() {
    let model = load_model(
        shared("mln-examples/smokers/mlns/learnt.bpll.smoking-train-smoking.mln"),
        &ParseOptions::default(),
    )
    .unwrap();
    let db = load_databases(&model, shared("mln-examples/smokers/dbs/smoking-test.db"))
        .unwrap()
        .remove(0);
    let opts = GroundOptions {
        queries: vec!["Cancer(Ivan)".into()],
        ..Default::default()
    };
    let g = ground(&model, &db, &opts).unwrap();
    let want = exact(&g.network, 1 << 20).unwrap().marginals.probs;
    for seed in 1..=3 {
        let got = mc_sat(&g.network, &mcsat_cfg(1000, seed)).unwrap().probs;
        let (err, report) = worst(&g, &want, &got);
        assert!(err < TOL, "seed {seed}\n{report}");
    }
    // The same with a `!` block of one cluster (exact 0.7311 for K1).
    let g = ground_text(
        "kind = {K0, K1}\nobject(cluster, kind!)\n1 object(?c, K1)\n",
        "cluster = {X}\n",
        &["object"],
        Semantics::PerFormula,
    );
    let want = exact(&g.network, 1 << 20).unwrap().marginals.probs;
    for seed in 1..=3 {
        let got = mc_sat(&g.network, &mcsat_cfg(1000, seed)).unwrap().probs;
        let (err, report) = worst(&g, &want, &got);
        assert!(err < TOL, "seed {seed}\n{report}");
    }
}

/// Issue 10, case 2: a negative weight under per-formula semantics. The old MC-SAT gave
/// 0.2500 / 0.7500 (exact 0.0001 / 0.9999) at -10, and 0.2737 against 0.0866 at -3.
#[test]
fn negative_weight_per_formula() {
    let text = std::fs::read_to_string(shared("mln-examples/smokers/mlns/smoking.mln")).unwrap();
    let db = std::fs::read_to_string(shared("mln-examples/smokers/dbs/smoking-test.db")).unwrap();
    for w in ["-10", "-3"] {
        let mln = text.replace(
            "0 Smokes(x) => Cancer(x)",
            &format!("{w} Smokes(x) => Cancer(x)"),
        );
        assert_ne!(mln, text);
        for semantics in [Semantics::PerFormula, Semantics::AlchemyClauses] {
            let g = ground_text(&mln, &db, &["Cancer(John)", "Smokes(John)"], semantics);
            let want = exact(&g.network, 1 << 20).unwrap().marginals.probs;
            for seed in [1, 3] {
                let got = mc_sat(&g.network, &mcsat_cfg(1000, seed)).unwrap().probs;
                let (err, report) = worst(&g, &want, &got);
                assert!(err < TOL, "weight {w} {semantics:?} seed {seed}\n{report}");
                let mut one = mcsat_cfg(1000, seed);
                one.schedule.chains = 1;
                let got = mc_sat(&g.network, &one).unwrap().probs;
                let (err, report) = worst(&g, &want, &got);
                assert!(
                    err < TOL,
                    "one chain: weight {w} {semantics:?} seed {seed}\n{report}"
                );
            }
        }
    }
}

/// Issue 10, case 3: two symmetric linked clusters. The old MC-SAT gave 0.5345 and 0.4276
/// after 100,000 steps where both are 0.4804.
#[test]
fn linked_blocks_are_unbiased() {
    let g = ground_text(
        "kind = {A, B}\nobject(cluster, kind!)\ncolor(cluster, col)\n\n\
         -2.5 color(?c, blue) ^ object(?c, A)\n\
         5.0 object(?c1, A) ^ object(?c2, B) ^ ?c1 =/= ?c2\n",
        "color(X1, blue)\ncolor(X2, blue)\n",
        &["object"],
        Semantics::PerFormula,
    );
    let want = exact(&g.network, 1 << 20).unwrap().marginals.probs;
    let a1 = g
        .query
        .iter()
        .find(|&&a| g.atom_name(a) == "object(X1,A)")
        .unwrap();
    assert!((want[*a1 as usize] - 0.4804).abs() < 1e-4);
    let got = mc_sat(&g.network, &mcsat_cfg(20_000, 1)).unwrap().probs;
    let (err, report) = worst(&g, &want, &got);
    assert!(err < 0.01, "{report}");
}

/// Issue 10, case 4: the shared smokers benchmark, where every query `Smokes` atom is
/// 0.99999 (long Gibbs runs and a hand-written sampler agree). The old MC-SAT left 16 of the
/// 140 atoms of `smokers_200` at exactly 0 after 1,000 steps (69 of 700 on `smokers_1000`).
#[test]
fn smokers_bench_atoms_are_not_stuck() {
    let model = load_model(
        shared("bench/smokers/smokers.mln"),
        &ParseOptions::default(),
    )
    .unwrap();
    let db = load_databases(&model, shared("bench/smokers/smokers_200.db"))
        .unwrap()
        .remove(0);
    let opts = GroundOptions {
        queries: vec!["Smokes".into()],
        ..Default::default()
    };
    let g = ground(&model, &db, &opts).unwrap();
    let got = mc_sat(&g.network, &mcsat_cfg(1000, 1)).unwrap().probs;
    let smokes: Vec<f64> = g.query.iter().map(|&a| got[a as usize]).collect();
    assert_eq!(smokes.len(), 140);
    let low: Vec<_> = g
        .query
        .iter()
        .filter(|&&a| got[a as usize] < 0.97)
        .map(|&a| (g.atom_name(a), got[a as usize]))
        .collect();
    assert!(low.is_empty(), "{low:?}");
}
