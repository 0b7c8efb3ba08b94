//! Grounding and inference on the pracmln examples, against a brute-force oracle that scores
//! every world with `mln_syntax::eval` over the full (unsimplified) grounding.

use mln_runtime::ground::{GroundError, GroundOptions, Grounding, ground};
use mln_runtime::{GibbsConfig, MaxWalkSatConfig, McSatConfig, exact, gibbs, max_walk_sat, mc_sat};
use mln_syntax::eval::{Context, formula};
use mln_syntax::{ConstantId, Database, GroundAtom, Model, ParseOptions, Semantics};
use std::collections::HashMap;

fn data(rel: &str) -> String {
    format!(
        "{}/../../shared/data/mln-examples/{rel}",
        env!("CARGO_MANIFEST_DIR")
    )
}

fn load(mln: &str, db: &str) -> (Model, Vec<Database>) {
    let model = mln_syntax::load_model(data(mln), &ParseOptions::default()).unwrap();
    let dbs = mln_syntax::load_databases(&model, data(db)).unwrap();
    (model, dbs)
}

/// Exact marginals of the query atoms by scoring every world: the grounder is not involved.
fn oracle(model: &Model, db: &Database, g: &Grounding) -> Vec<f64> {
    oracle_with(model, db, g, Semantics::PerFormula)
}

/// [`oracle`] under either semantics: per formula, or Alchemy's weighted clauses.
fn oracle_with(model: &Model, db: &Database, g: &Grounding, semantics: Semantics) -> Vec<f64> {
    let cf = mln_syntax::clausal_form(model, Semantics::AlchemyClauses).unwrap();
    // The unknowns are exactly the grounding's atoms that are query atoms of open-world
    // predicates: enumerate those, respecting `!` blocks.
    let atoms: Vec<GroundAtom> = g.atoms.clone();
    let n = atoms.len();
    assert!(n <= 22, "oracle too large: {n}");
    let index: HashMap<GroundAtom, usize> = atoms
        .iter()
        .cloned()
        .enumerate()
        .map(|(i, a)| (a, i))
        .collect();
    let sizes: Vec<usize> = db.domains.iter().map(|d| d.len()).collect();
    let mut sums = vec![0.0; n];
    let mut z = 0.0;
    let mut weights = Vec::new();
    let mut worlds = Vec::new();
    for bits in 0u64..1 << n {
        let v = |i: usize| bits >> i & 1 == 1;
        // Blocks: exactly one true among atoms that differ only in the `!` argument.
        let mut ok = true;
        let mut groups: HashMap<(u32, Vec<ConstantId>), usize> = HashMap::new();
        for (i, a) in atoms.iter().enumerate() {
            if let Some(b) = model.predicate(a.predicate).block {
                let mut k = a.args.clone();
                k[b] = ConstantId(u32::MAX);
                *groups.entry((a.predicate.0, k)).or_default() += v(i) as usize;
            }
        }
        if groups.values().any(|&c| c != 1) {
            ok = false;
        }
        if !ok {
            continue;
        }
        let mut lw = 0.0;
        let mut holds = |p: mln_syntax::PredicateId, args: &[ConstantId]| {
            let ga = GroundAtom {
                predicate: p,
                args: args.to_vec(),
            };
            match index.get(&ga) {
                Some(&i) => v(i),
                None => db.truth(&ga).unwrap_or(false),
            }
        };
        // (formula, weight, clause literals or the whole formula, variables to ground)
        let mut units: Vec<(usize, f64, Option<usize>, Vec<mln_syntax::VarId>)> = Vec::new();
        for (fi, def) in model.formulas.iter().enumerate() {
            match semantics {
                Semantics::PerFormula => {
                    units.push((fi, def.weight.value(), None, def.free_variables()))
                }
                Semantics::AlchemyClauses => {
                    for c in cf.formula_clauses[fi].clone() {
                        let cl = &cf.clauses[c];
                        let w = match def.weight {
                            mln_syntax::Weight::Soft(w) => w / cf.formula_clauses[fi].len() as f64,
                            other => other.value(),
                        };
                        units.push((fi, w, Some(c), cl.variables.clone()));
                    }
                }
            }
        }
        'units: for (fi, w, clause, free) in &units {
            let def = &model.formulas[*fi];
            let w = *w;
            if w == 0.0 {
                continue;
            }
            let ctx = Context {
                def,
                domain_sizes: &sizes,
            };
            let mut binding = vec![ConstantId(0); def.variables.len()];
            let total: usize = free
                .iter()
                .map(|v| sizes[def.variables[v.index()].domain.index()])
                .product();
            for mut k in 0..total {
                for fv in free {
                    let s = sizes[def.variables[fv.index()].domain.index()];
                    binding[fv.index()] = ConstantId((k % s) as u32);
                    k /= s;
                }
                let t = match clause {
                    None => formula(&ctx, &def.formula, &mut binding, &mut holds),
                    Some(c) => mln_syntax::eval::clause(
                        &ctx,
                        &cf.clauses[*c].literals,
                        &mut binding,
                        &mut holds,
                    ),
                };
                if w.is_infinite() {
                    if t != (w > 0.0) {
                        lw = f64::NEG_INFINITY;
                        break 'units;
                    }
                } else if t {
                    lw += w;
                }
            }
        }
        if lw > f64::NEG_INFINITY {
            weights.push(lw);
            worlds.push(bits);
        }
    }
    let max = weights.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    for (lw, bits) in weights.iter().zip(&worlds) {
        let p = (lw - max).exp();
        z += p;
        for (i, s) in sums.iter_mut().enumerate() {
            if bits >> i & 1 == 1 {
                *s += p;
            }
        }
    }
    sums.iter().map(|s| s / z).collect()
}

fn max_err(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn opts(queries: &[&str]) -> GroundOptions {
    GroundOptions {
        queries: queries.iter().map(|s| s.to_string()).collect(),
        ..Default::default()
    }
}

fn schedule(seed: u64) -> GibbsConfig {
    GibbsConfig {
        samples: 25_000,
        burn_in: 500,
        chains: 4,
        seed,
        ..Default::default()
    }
}

/// Exact, Gibbs and MC-SAT against the oracle on one example.
fn check(mln: &str, db: &str, queries: &[&str], with_gibbs: bool) {
    let (model, dbs) = load(mln, db);
    let g = ground(&model, &dbs[0], &opts(queries)).unwrap();
    let want = oracle(&model, &dbs[0], &g);
    let ex = exact(&g.network, 1 << 24).unwrap();
    let e = max_err(&want, &ex.marginals.probs);
    assert!(e < 1e-9, "{mln}: exact differs from the oracle by {e}");
    if with_gibbs {
        let gi = gibbs(&g.network, &schedule(11)).unwrap();
        let e = max_err(&want, &gi.probs);
        assert!(e < 0.02, "{mln}: gibbs error {e}\n{want:?}\n{:?}", gi.probs);
    }
    let mc = mc_sat(
        &g.network,
        &McSatConfig {
            schedule: schedule(12),
            ..Default::default()
        },
    )
    .unwrap();
    let e = max_err(&want, &mc.probs);
    assert!(
        e < 0.02,
        "{mln}: mc-sat error {e}\n{want:?}\n{:?}",
        mc.probs
    );
    // MAP: MaxWalkSAT reaches the brute-force optimum.
    let map = max_walk_sat(
        &g.network,
        &MaxWalkSatConfig {
            tries: 3,
            max_flips: 50_000,
            target_cost: f64::NEG_INFINITY,
            ..Default::default()
        },
    );
    assert_eq!(map.hard_violations, 0);
    assert!(
        (map.cost - ex.map.cost).abs() < 1e-9,
        "{mln}: map {} vs {}",
        map.cost,
        ex.map.cost
    );
}

#[test]
fn smokers_test_network() {
    for mln in [
        "smokers/mlns/learnt.bpll.smoking-train-smoking.mln",
        "smokers/mlns/learnt.bpll_cg.smoking-train-smoking.mln",
        "smokers/mlns/wts.pybpll.smoking-train-smoking.mln",
    ] {
        check(
            mln,
            "smokers/dbs/smoking-test.db",
            &["Smokes", "Cancer"],
            true,
        );
    }
}

#[test]
fn block_argument_model() {
    check(
        "vegetarians/mlns/vegetarian-motivation.mln",
        "vegetarians/dbs/vegetarian-2-2-orders-vegdish.db",
        &["vegetarian", "vegetarianDish", "orders", "female"],
        true,
    );
}

#[test]
fn hard_formulas_and_exist() {
    check(
        "alarm/mlns/alarm-noisyor.mln",
        "alarm/dbs/query1.db",
        &["alarm", "alarmFromBurglary", "alarmFromTornado"],
        true,
    );
    check(
        "tweety/mlns/tweety-noisyor.mln",
        "tweety/dbs/query1.db",
        &["flies", "flyingBird", "flyingPenguin", "penguin"],
        true,
    );
}

#[test]
fn alchemy_clause_semantics() {
    for (mln, db, q) in [
        (
            "smokers/mlns/learnt.bpll.smoking-train-smoking.mln",
            "smokers/dbs/smoking-test.db",
            "Smokes,Cancer",
        ),
        (
            "tweety/mlns/tweety-conj.mln",
            "tweety/dbs/query2.db",
            "flies,penguin",
        ),
    ] {
        let (model, dbs) = load(mln, db);
        let o = GroundOptions {
            semantics: Semantics::AlchemyClauses,
            ..opts(&[q])
        };
        let g = ground(&model, &dbs[0], &o).unwrap();
        let want = oracle_with(&model, &dbs[0], &g, Semantics::AlchemyClauses);
        let got = exact(&g.network, 1 << 24).unwrap().marginals.probs;
        assert!(max_err(&want, &got) < 1e-9, "{mln}: {want:?} vs {got:?}");
    }
}

#[test]
fn contradicting_evidence_is_reported() {
    let model = mln_syntax::load_model(data("tweety/mlns/tweety-kreator.mln"), &Default::default())
        .unwrap();
    let dbs = mln_syntax::parse_databases(
        &model,
        "penguin(Opus)\n!bird(Opus)\nbird(Tweety)\n",
        "bad.db",
    )
    .unwrap();
    let err = ground(&model, &dbs[0], &opts(&["flies"])).unwrap_err();
    match &err {
        GroundError::Contradiction { formula, atoms, .. } => {
            assert_eq!(*formula, 2);
            assert!(atoms.contains(&"penguin(Opus)".to_string()), "{atoms:?}");
            assert!(atoms.contains(&"!bird(Opus)".to_string()), "{atoms:?}");
        }
        other => panic!("expected a contradiction, got {other:?}"),
    }
    let msg = err.to_string();
    eprintln!("{msg}");
    assert!(msg.contains("penguin(x) => bird(x)"), "{msg}");
}

#[test]
fn a_guard_that_makes_a_hard_formula_false_hides_no_contradiction() {
    // `Friends` is closed world and never true: every grounding of the hard conjunction is
    // false. A guard skipping the groundings with `Friends` false used to hide that.
    let model = mln_syntax::parse_model(
        "person = {A, B}\nFriends(person, person)\nSmokes(person)\nFriends(x, y) ^ Smokes(x).\n",
        "h.mln",
        &Default::default(),
    )
    .unwrap();
    let dbs = mln_syntax::parse_databases(&model, "Smokes(A)\n", "h.db").unwrap();
    match ground(&model, &dbs[0], &opts(&["Smokes"])) {
        Err(GroundError::Contradiction { formula, atoms, .. }) => {
            assert_eq!(formula, 0);
            assert!(
                atoms.iter().any(|a| a.starts_with("!Friends(")),
                "{atoms:?}"
            );
        }
        other => panic!("expected a contradiction, got {other:?}"),
    }
    // With every pair friends the same formula holds where Smokes is given and constrains the
    // rest: no error, and `Smokes(B)` is forced true.
    let dbs = mln_syntax::parse_databases(
        &model,
        "Smokes(A)\nFriends(A, A)\nFriends(A, B)\nFriends(B, A)\nFriends(B, B)\n",
        "h.db",
    )
    .unwrap();
    let g = ground(&model, &dbs[0], &opts(&["Smokes"])).unwrap();
    let p = exact(&g.network, 1 << 20).unwrap().marginals.probs;
    assert_eq!(p.len(), 1);
    assert!(p[0] > 1.0 - 1e-9, "{p:?}");
}

#[test]
fn size_limit_reports_the_estimate() {
    let (model, dbs) = load(
        "smokers/mlns/learnt.bpll.smoking-train-smoking.mln",
        "smokers/dbs/smoking-test.db",
    );
    let o = GroundOptions {
        max_ground_clauses: 5,
        ..opts(&["Smokes,Cancer"])
    };
    match ground(&model, &dbs[0], &o) {
        Err(GroundError::TooLarge { estimate, limit }) => {
            assert_eq!(limit, 5);
            // 6 groundings of Smokes => Cancer, 8 true Friends atoms for the guarded formula.
            assert_eq!(estimate, 14);
        }
        other => panic!("expected TooLarge, got {other:?}"),
    }
}

#[test]
fn partial_queries_and_world_overrides() {
    let (model, dbs) = load(
        "smokers/mlns/learnt.bpll.smoking-train-smoking.mln",
        "smokers/dbs/smoking-test.db",
    );
    let db = &dbs[0];
    let full = ground(&model, db, &opts(&["Smokes,Cancer"])).unwrap();
    let p_full = exact(&full.network, 1 << 24).unwrap().marginals.probs;
    let name = |g: &Grounding, a: u32| g.atom_name(a).to_string();
    let ivan = full
        .query
        .iter()
        .find(|&&a| name(&full, a) == "Cancer(Ivan)")
        .copied()
        .unwrap();

    // A partially ground query: the closure of Cancer(Ivan) stops at the evidence Smokes(Ivan).
    let one = ground(&model, db, &opts(&["Cancer(Ivan)", "Smokes"])).unwrap();
    assert_eq!(one.query.len(), 5); // Cancer(Ivan) and the 4 unknown Smokes atoms
    let p_one = exact(&one.network, 1 << 24).unwrap().marginals.probs;
    let i1 = one
        .query
        .iter()
        .find(|&&a| name(&one, a) == "Cancer(Ivan)")
        .copied()
        .unwrap();
    assert!((p_one[i1 as usize] - p_full[ivan as usize]).abs() < 1e-12);
    let only = ground(&model, db, &opts(&["Cancer(Ivan)"])).unwrap();
    assert_eq!(only.network.n_atoms(), 1);

    // Arguments read as the language reads them: a lower-case name is a variable, a quoted
    // name a constant; a name that is no constant is a located error.
    let row = ground(&model, db, &opts(&["Friends(Ivan, y)"])).unwrap();
    let atoms: Vec<_> = row.query.iter().map(|&a| name(&row, a)).collect();
    assert!(
        atoms.iter().all(|a| a.starts_with("Friends(Ivan,")),
        "{atoms:?}"
    );
    let quoted = ground(&model, db, &opts(&["Friends(\"Ivan\", y)"])).unwrap();
    assert_eq!(quoted.query.len(), row.query.len());
    let persons = db.domains.iter().map(|d| d.len()).max().unwrap();
    assert!(!row.query.is_empty() && row.query.len() + row.query_evidence.len() == persons);
    match ground(&model, db, &opts(&["Smokes", "Friends(Ivan, Zed)"])) {
        Err(GroundError::BadQuery(q, why)) => {
            assert_eq!(q, "Friends(Ivan, Zed)");
            assert!(
                why.contains("`Zed` is not a constant of domain `person`"),
                "{why}"
            );
        }
        other => panic!("expected BadQuery, got {other:?}"),
    }
    match ground(&model, db, &opts(&["Smokes", "Cancr(Ivan)"])) {
        Err(GroundError::BadQuery(q, why)) => {
            assert_eq!((&*q, &*why), ("Cancr(Ivan)", "no such predicate"))
        }
        other => panic!("expected BadQuery, got {other:?}"),
    }
    match ground(&model, db, &opts(&["Cancer(Ivan", "Smokes"])) {
        Err(GroundError::BadQuery(q, why)) => {
            assert_eq!(q, "Cancer(Ivan");
            assert!(why.starts_with("column 12: expected"), "{why}");
        }
        other => panic!("expected BadQuery, got {other:?}"),
    }

    // -cw Smokes: the Smokes atoms not given are false, nothing to infer for them.
    let cw = GroundOptions {
        closed_world: vec!["Smokes".into()],
        ..opts(&["Smokes,Cancer"])
    };
    let g = ground(&model, db, &cw).unwrap();
    assert_eq!(g.network.n_atoms(), 6);
    assert_eq!(g.query_evidence.len(), 6);

    // -ow Smokes with query Cancer: Smokes atoms are hidden unknowns.
    let ow = GroundOptions {
        open_world: vec!["Smokes".into()],
        ..opts(&["Cancer"])
    };
    let g = ground(&model, db, &ow).unwrap();
    assert_eq!(g.network.n_atoms(), 10);
    assert_eq!(g.query.len(), 6);
    let p = exact(&g.network, 1 << 24).unwrap().marginals.probs;
    let i = g
        .query
        .iter()
        .find(|&&a| name(&g, a) == "Cancer(Ivan)")
        .copied()
        .unwrap();
    assert!((p[i as usize] - p_full[ivan as usize]).abs() < 1e-12);
}

#[test]
fn samples_never_violate_hard_formulas_of_real_models() {
    use mln_runtime::Chain;
    let (model, dbs) = load(
        "vegetarians/mlns/vegetarian-motivation.mln",
        "vegetarians/dbs/vegetarian-3-2.db",
    );
    let g = ground(
        &model,
        &dbs[0],
        &opts(&["vegetarian,vegetarianDish,orders,female"]),
    )
    .unwrap();
    let net = &g.network;
    let init = max_walk_sat(net, &MaxWalkSatConfig::default());
    assert_eq!(init.hard_violations, 0);
    let mut rng = mln_runtime::Rng::new(5);
    let mut gc = mln_runtime::GibbsChain::new(net, init.values.clone());
    let mut mc = mln_runtime::mcsat::McSatChain::new(net, init.values, Default::default());
    for _ in 0..3000 {
        gc.step(&mut rng);
        mc.step(&mut rng);
        assert!(net.hard_satisfied(gc.values()));
        assert!(net.hard_satisfied(mc.values()));
    }
}

#[test]
fn a_closed_world_block_without_a_value_is_an_error() {
    let text = "object = {Fork, Knife}\nobject(cluster, object!)\nlong(cluster)\ngrasp(cluster)\n\
                1.0 long(c) ^ object(c, Knife) => grasp(c)\n";
    let model = mln_syntax::parse_model(text, "m.mln", &ParseOptions::default()).unwrap();
    let db = "object(C1, Fork)\nlong(C1)\nlong(C2)\n";
    let dbs = mln_syntax::parse_databases(&model, db, "scene.db").unwrap();
    // `object` is evidence (closed world): C2 would have no object at all.
    let err = ground(&model, &dbs[0], &opts(&["grasp"])).unwrap_err();
    assert!(
        matches!(&err, GroundError::ClosedBlockWithoutValue(atom, p) if atom == "object(C2, ?)" && p == "object"),
        "{err:?}"
    );
    assert!(err.to_string().contains("-ow object"), "{err}");
    // Open world (or queried), its value is inferred.
    let open = GroundOptions {
        open_world: vec!["object".into()],
        ..opts(&["grasp"])
    };
    assert!(ground(&model, &dbs[0], &open).is_ok());
    assert!(ground(&model, &dbs[0], &opts(&["grasp", "object"])).is_ok());
    // Every block given: fine.
    let full =
        mln_syntax::parse_databases(&model, &format!("{db}object(C2, Knife)\n"), "s.db").unwrap();
    assert!(ground(&model, &full[0], &opts(&["grasp"])).is_ok());
}
