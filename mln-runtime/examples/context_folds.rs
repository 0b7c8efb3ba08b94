//! 10-fold cross-validation on the synthetic 20-class context scenes of
//! `mln_runtime::learn::synthetic` (what BENCHMARKS.md's learning section records):
//! `cargo run --release -p mln-runtime --example context_folds -- [SCENES] [SEED]`.
//! Per fold, the model without co-occurrence (exact CLL) and with it (DBPLL, the `-d` default
//! when formulas link query atoms) are learned from the other nine tenths and classify the
//! held-out scenes (argmax of each `object` block's Gibbs marginals).

use mln_runtime::learn::{LearnConfig, Learner, Method, Prior, synthetic};
use mln_runtime::{GibbsConfig, GroundOptions, gibbs, ground};
use mln_syntax::{Database, Model, ParseOptions, parse_databases, parse_model};
use std::collections::HashMap;
use std::time::Instant;

/// Right and total held-out clusters of `m` on `dbs` (parsed against the input model).
fn accuracy(m: &Model, dbs: &[Database], seed: u64) -> (usize, usize) {
    let object = m.predicate_id("object").expect("object");
    let (mut right, mut total) = (0, 0);
    for (i, db) in dbs.iter().enumerate() {
        let mut ev = Database::new(m);
        ev.domains = db.domains.clone();
        let mut truth = HashMap::new();
        for a in &db.true_atoms {
            if a.predicate == object {
                truth.insert(a.args[0], a.args[1]);
            } else {
                ev.add(m, a.clone(), true).expect("evidence");
            }
        }
        let opts = GroundOptions {
            queries: vec!["object".into()],
            ..Default::default()
        };
        let g = ground(m, &ev, &opts).expect("grounding");
        let cfg = GibbsConfig {
            samples: 400,
            burn_in: 50,
            seed: seed + i as u64,
            ..Default::default()
        };
        let marg = gibbs(&g.network, &cfg).expect("gibbs");
        let mut best: HashMap<_, (f64, _)> = HashMap::new();
        for (a, atom) in g.atoms.iter().enumerate() {
            if atom.predicate == object {
                let e = best.entry(atom.args[0]).or_insert((-1.0, atom.args[1]));
                if marg.probs[a] > e.0 {
                    *e = (marg.probs[a], atom.args[1]);
                }
            }
        }
        total += truth.len();
        right += truth.iter().filter(|(c, o)| best[*c].1 == **o).count();
    }
    (right, total)
}

fn main() {
    let mut args = std::env::args().skip(1);
    let scenes: usize = args.next().map_or(50, |s| s.parse().expect("SCENES"));
    let seed: u64 = args.next().map_or(1, |s| s.parse().expect("SEED"));
    let text = synthetic::context_scenes(scenes, seed);
    let worlds: Vec<&str> = text.split("---\n").collect();
    for (name, cooc, method) in [
        ("without co-occurrence", false, Method::Cll),
        ("with co-occurrence", true, Method::Dbpll),
    ] {
        let model = parse_model(
            &synthetic::context_model(cooc, false),
            "context.mln",
            &ParseOptions::default(),
        )
        .expect("model");
        let (mut right, mut total, mut secs, mut iters) = (0, 0, 0.0, 0);
        let mut all_converged = true;
        for fold in 0..10 {
            let held: Vec<&str> = worlds.iter().skip(fold).step_by(10).copied().collect();
            let train: Vec<&str> = worlds
                .iter()
                .enumerate()
                .filter(|(i, _)| i % 10 != fold)
                .map(|(_, w)| *w)
                .collect();
            let train = parse_databases(&model, &train.join("---\n"), "train.db").expect("db");
            let cfg = LearnConfig {
                method,
                query: vec!["object".into()],
                prior: Some(Prior::DISCRIMINATIVE),
                ..LearnConfig::default()
            };
            let start = Instant::now();
            let mut l = Learner::new(&model, &train, &cfg).expect("learner");
            let r = l.optimise();
            let t = start.elapsed().as_secs_f64();
            let learned = l.model(false);
            let held = parse_databases(&learned, &held.join("---\n"), "held.db").expect("db");
            let (a, n) = accuracy(&learned, &held, 100 * fold as u64);
            println!(
                "{name}, fold {fold}: {:?}, {} iterations, objective {:.3}, {}, {t:.3} s, {a}/{n}",
                r.kind,
                r.minimum.iterations,
                r.objective,
                if r.converged() {
                    "converged"
                } else {
                    "NOT converged"
                }
            );
            all_converged &= r.converged();
            right += a;
            total += n;
            secs += t;
            iters += r.minimum.iterations;
        }
        println!(
            "{name}: held-out accuracy {:.1}% ({right}/{total}), {:.3} s and {} iterations per \
             fold on average, all converged: {all_converged}",
            100.0 * right as f64 / total as f64,
            secs / 10.0,
            iters / 10
        );
    }
}
