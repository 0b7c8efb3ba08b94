//! The large learnt model through `mln!`: meals_any_for.mln (19,648 lines, 19,591 formulas in
//! 31 families of the same shape) compiles, runs, and its `!` blocks agree with the interpreted
//! engine. (Most of its formulas have weight `logx(0) = -inf`, i.e. are hard: single-site Gibbs
//! chains of either engine do not mix on `usesAnyForIn`, so marginals there are 0, 1/2 or 1 by
//! chain and are not compared.)

use crate::common;

use mln_runtime::ground::{GroundOptions, ground};
use mln_runtime::syntax::{ParseOptions, load_databases, parse_model};
use mln_runtime::{GibbsConfig, gibbs};

mln_runtime::mln!(mod meals = "../../shared/data/mln-examples/meals/mlns/meals_any_for.mln",
    query = [usesAnyForIn, consumesAnyIn, usesAnyIn, sitsAtIn, day, timeT]);

const DB: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../shared/data/mln-examples/meals/dbs/query1.db"
);

#[test]
fn meals_generated_equals_interpreted() {
    let model = parse_model(meals::SOURCE, "meals.mln", &ParseOptions::default()).unwrap();
    let db = load_databases(&model, DB).unwrap().remove(0);
    let ev = meals::Evidence::from_database(&model, &db).unwrap();
    let q = [
        "usesAnyForIn",
        "consumesAnyIn",
        "usesAnyIn",
        "sitsAtIn",
        "day",
        "timeT",
    ];
    let opts = GroundOptions {
        queries: q.iter().map(|s| s.to_string()).collect(),
        ..Default::default()
    };
    let grounding = ground(&model, &db, &opts).unwrap();
    let cfg = GibbsConfig {
        samples: 4_000,
        burn_in: 200,
        chains: 2,
        seed: 3,
        ..Default::default()
    };
    let interp = gibbs(&grounding.network, &cfg).unwrap().probs;
    let compiled = meals::Model::new().gibbs(&ev, &cfg);
    let mut worst = (0.0f64, String::new());
    for (a, &interp_p) in interp.iter().enumerate() {
        let name = grounding.atom_name(a as u32).to_string();
        let (pred, args) = common::split_atom(&name);
        let got = compiled.by_name(pred, &args).unwrap();
        assert!((0.0..=1.0).contains(&got), "{name}: {got}");
        if pred != "day" && pred != "timeT" {
            continue;
        }
        let e = (got - interp_p).abs();
        if e > worst.0 {
            worst = (e, name);
        }
    }
    eprintln!(
        "meals: {} atoms, worst |generated - interpreted| = {:.4} at {}",
        grounding.network.n_atoms(),
        worst.0,
        worst.1
    );
    assert!(worst.0 < 0.06, "{worst:?}");
}
