//! Unit tests of the learners against oracles: pracmln's smokers weights, enumerated
//! conditional likelihoods, finite differences.

use super::*;
use mln_syntax::{Formula, ParseOptions, parse_databases, parse_model};

const EXAMPLES: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../shared/data/mln-examples"
);

fn load(model: &str, db: &str) -> (Model, Vec<Database>) {
    let m = mln_syntax::load_model(format!("{EXAMPLES}/{model}"), &ParseOptions::default())
        .expect("model");
    let d = mln_syntax::load_databases(&m, format!("{EXAMPLES}/{db}")).expect("db");
    (m, d)
}

fn text(model: &str, dbs: &str) -> (Model, Vec<Database>) {
    let m = parse_model(model, "test.mln", &ParseOptions::default()).expect("model");
    let d = parse_databases(&m, dbs, "test.db").expect("db");
    (m, d)
}

#[test]
fn smokers_pll_matches_pracmln() {
    let (m, dbs) = load("smokers/mlns/smoking.mln", "smokers/dbs/smoking-train.db");
    let cfg = LearnConfig {
        method: Method::Pll,
        prior: None,
        ..LearnConfig::default()
    };
    let mut l = Learner::new(&m, &dbs, &cfg).unwrap();
    let r = l.optimise();
    let w = l.parameter_weights();
    eprintln!("{w:?} {r:?}");
    assert!((w[0] - 0.646696).abs() < 5e-5, "{w:?}");
    assert!((w[1] - 1.519900).abs() < 5e-5, "{w:?}");
}

// ---------------------------------------------------------------------------------------------
// Brute-force oracles: count true groundings of every formula in an explicit world.

type Truth = std::collections::HashSet<(u32, Vec<u32>)>;

fn truth_of(db: &Database) -> Truth {
    db.true_atoms
        .iter()
        .map(|a| (a.predicate.0, a.args.iter().map(|c| c.0).collect()))
        .collect()
}

/// True groundings of each formula of `m` (already expanded) in world `t` over `sizes`.
fn brute_counts(m: &Model, sizes: &[usize], t: &Truth) -> Vec<f64> {
    use mln_syntax::eval::{Context, formula};
    use mln_syntax::{ConstantId, PredicateId};
    m.formulas
        .iter()
        .map(|def| {
            let free = def.free_variables();
            let dims: Vec<usize> = free
                .iter()
                .map(|v| sizes[def.variables[v.index()].domain.index()])
                .collect();
            let total: usize = dims.iter().product();
            let ctx = Context {
                def,
                domain_sizes: sizes,
            };
            let mut n = 0.0;
            for mut code in 0..total {
                let mut binding = vec![ConstantId(0); def.variables.len()];
                for (v, &d) in free.iter().zip(&dims).rev() {
                    binding[v.index()] = ConstantId((code % d) as u32);
                    code /= d;
                }
                let mut world = |p: PredicateId, args: &[ConstantId]| {
                    t.contains(&(p.0, args.iter().map(|c| c.0).collect::<Vec<_>>()))
                };
                if formula(&ctx, &def.formula, &mut binding, &mut world) {
                    n += 1.0;
                }
            }
            n
        })
        .collect()
}

fn all_args(sizes: &[usize]) -> Vec<Vec<u32>> {
    let mut out = vec![vec![]];
    for &s in sizes {
        out = out
            .into_iter()
            .flat_map(|a| {
                (0..s as u32).map(move |c| {
                    let mut b = a.clone();
                    b.push(c);
                    b
                })
            })
            .collect();
    }
    out
}

/// Score of a world: `sum w n` over soft formulas, `None` if it has fewer true groundings of
/// a hard formula than `hard_ref`.
fn score(w: &[f64], hard: &[bool], n: &[f64], hard_ref: &[f64]) -> Option<f64> {
    let mut s = 0.0;
    for i in 0..n.len() {
        if hard[i] {
            if n[i] < hard_ref[i] {
                return None;
            }
        } else {
            s += w[i] * n[i];
        }
    }
    Some(s)
}

/// Pseudo-log-likelihood and gradient by brute force: every variable's every value,
/// full recount. `blocks`: blocks are variables; `weighted`: WPLL; `only`: scored predicates.
fn brute_pll(
    m: &Model,
    dbs: &[Database],
    w: &[f64],
    blocks: bool,
    weighted: bool,
    only: Option<&[u32]>,
) -> (f64, Vec<f64>) {
    let hard: Vec<bool> = m.formulas.iter().map(|f| f.weight.is_hard()).collect();
    let mut obj = 0.0;
    let mut grad = vec![0.0; w.len()];
    for db in dbs {
        let sizes: Vec<usize> = db.domains.iter().map(|d| d.len()).collect();
        let data = truth_of(db);
        let n0 = brute_counts(m, &sizes, &data);
        for (pi, p) in m.predicates().iter().enumerate() {
            if only.is_some_and(|o| !o.contains(&(pi as u32))) {
                continue;
            }
            let psizes: Vec<usize> = p.args.iter().map(|d| sizes[d.index()]).collect();
            let block = if blocks { p.block } else { None };
            // Variables: lists of alternative worlds (data value first).
            let mut vars: Vec<Vec<Truth>> = Vec::new();
            match block {
                None => {
                    for args in all_args(&psizes) {
                        let mut alt = data.clone();
                        let key = (pi as u32, args);
                        if !alt.remove(&key) {
                            alt.insert(key);
                        }
                        vars.push(vec![data.clone(), alt]);
                    }
                }
                Some(b) => {
                    let mut rest = psizes.clone();
                    rest.remove(b);
                    for other in all_args(&rest) {
                        let with = |v: u32| {
                            let mut a = other.clone();
                            a.insert(b, v);
                            (pi as u32, a)
                        };
                        let Some(actual) = (0..psizes[b] as u32).find(|&v| data.contains(&with(v)))
                        else {
                            continue;
                        };
                        let mut alts = vec![data.clone()];
                        for v in 0..psizes[b] as u32 {
                            if v != actual {
                                let mut alt = data.clone();
                                alt.remove(&with(actual));
                                alt.insert(with(v));
                                alts.push(alt);
                            }
                        }
                        vars.push(alts);
                    }
                }
            }
            let scale = if weighted {
                1.0 / vars.len() as f64
            } else {
                1.0
            };
            for alts in vars {
                let ns: Vec<Vec<f64>> = alts.iter().map(|t| brute_counts(m, &sizes, t)).collect();
                let scores: Vec<Option<f64>> = ns.iter().map(|n| score(w, &hard, n, &n0)).collect();
                let max = scores.iter().flatten().cloned().fold(f64::MIN, f64::max);
                let z: f64 = scores.iter().flatten().map(|s| (s - max).exp()).sum();
                let lz = max + z.ln();
                obj += scale * (scores[0].unwrap() - lz);
                for (n, s) in ns.iter().zip(&scores) {
                    if let Some(s) = s {
                        let p = (s - lz).exp();
                        for (i, g) in grad.iter_mut().enumerate() {
                            *g -= scale * p * (n[i] - n0[i]);
                        }
                    }
                }
            }
        }
    }
    // Gradient of the soft formulas only, in order.
    let g = grad
        .iter()
        .zip(&hard)
        .filter(|(_, h)| !**h)
        .map(|(g, _)| *g)
        .collect();
    (obj, g)
}

const SCENE_MODEL: &str = "
sh = {Round, Flat, Long}
obj = {Cup, Plate, Fork}
hasShape(cl, sh)
object(cl, obj!)
near(cl, cl)

1.0 hasShape(c, +s) ^ object(c, +o)
0.5 near(c, d) ^ object(c, Cup) => object(d, Plate)
0.3 EXIST d (near(c, d) ^ object(d, Fork))
-0.4 near(c, d) ^ near(d, c)
object(c, Fork) => !hasShape(c, Round).
";

const SCENE_DBS: &str = "
hasShape(C1, Round)
hasShape(C2, Flat)
hasShape(C2, Long)
hasShape(C3, Long)
object(C1, Cup)
object(C2, Plate)
object(C3, Fork)
near(C1, C2)
near(C2, C1)
near(C2, C3)
---
hasShape(D1, Flat)
object(D1, Plate)
object(D2, Cup)
near(D2, D1)
";

/// Random-ish weights, one per parameter (deterministic).
fn weights(n: usize, seed: u64) -> Vec<f64> {
    let mut r = crate::Rng::new(seed);
    (0..n).map(|_| 2.0 * r.next_f64() - 1.0).collect()
}

fn check_against_brute(method: Method, blocks: bool, weighted: bool, query: Option<&str>) {
    let (m, dbs) = text(SCENE_MODEL, SCENE_DBS);
    let cfg = LearnConfig {
        method,
        prior: None,
        query: query.iter().map(|q| q.to_string()).collect(),
        ..LearnConfig::default()
    };
    let only: Option<Vec<u32>> = query.map(|q| vec![m.predicate_id(q).unwrap().0]);
    let mut l = Learner::new(&m, &dbs, &cfg).unwrap();
    let expanded = l.model(false);
    let np = l.parameters().len();
    assert_eq!(np, 9 + 3);
    for seed in 0..3 {
        let w = weights(np, seed);
        let mut g = vec![0.0; np];
        let f = l.objective(&w, &mut g);
        // The brute force works in each database's own ids: expand over them per world.
        let mut bf = 0.0;
        let mut bg = vec![0.0; np];
        for db in &dbs {
            let per_world = remap_model(&expanded, db);
            let full_w = full_weights(&per_world, &w);
            let (o, gr) = brute_pll(
                &per_world,
                std::slice::from_ref(db),
                &full_w,
                blocks,
                weighted,
                only.as_deref(),
            );
            bf += o;
            for (a, b) in bg.iter_mut().zip(&gr) {
                *a += b;
            }
        }
        assert!(
            (f - bf).abs() < 1e-9 * bf.abs().max(1.0),
            "{method:?}: {f} vs {bf}"
        );
        for (a, b) in g.iter().zip(&bg) {
            assert!((a - b).abs() < 1e-9, "{method:?}: {g:?} vs {bg:?}");
        }
    }
}

/// The expanded model with its constants moved to `db`'s ids (the worlds here contain every
/// constant the formulas mention).
fn remap_model(expanded: &Model, db: &Database) -> Model {
    let mut m = expanded.clone();
    for f in &mut m.formulas {
        *f = world::remap_constants(f, expanded.domains(), &db.domains).expect("constant in world");
    }
    m
}

/// Weights per formula (hard ones get a dummy) from weights per parameter.
fn full_weights(m: &Model, w: &[f64]) -> Vec<f64> {
    let mut it = w.iter();
    m.formulas
        .iter()
        .map(|f| {
            if f.weight.is_hard() {
                0.0
            } else {
                *it.next().unwrap()
            }
        })
        .collect()
}

#[test]
fn bpll_equals_brute_force() {
    check_against_brute(Method::Bpll, true, false, None);
}

#[test]
fn wpll_equals_brute_force() {
    check_against_brute(Method::Wpll, true, true, None);
}

#[test]
fn pll_equals_brute_force() {
    check_against_brute(Method::Pll, false, false, None);
}

#[test]
fn discriminative_pseudo_likelihoods_equal_brute_force() {
    // SCENE_MODEL links query atoms: each query variable is scored given the evidence and
    // the other query atoms' training values.
    check_against_brute(Method::Dbpll, true, false, Some("object"));
    check_against_brute(Method::Dpll, false, false, Some("object"));
}

/// Central finite differences of the objective against its gradient.
fn finite_difference_check(l: &mut Learner, seed: u64) {
    let np = l.parameters().len();
    let w = weights(np, seed);
    let mut g = vec![0.0; np];
    l.objective(&w, &mut g);
    let mut scratch = vec![0.0; np];
    for i in 0..np {
        let h = 1e-5;
        let mut wp = w.clone();
        wp[i] += h;
        let fp = l.objective(&wp, &mut scratch);
        wp[i] -= 2.0 * h;
        let fm = l.objective(&wp, &mut scratch);
        let fd = (fp - fm) / (2.0 * h);
        assert!(
            (fd - g[i]).abs() < 1e-6 * fd.abs().max(1.0),
            "parameter {i}: {fd} vs {}",
            g[i]
        );
    }
}

#[test]
fn gradient_matches_finite_differences() {
    for method in [Method::Pll, Method::Bpll, Method::Wpll] {
        let (m, dbs) = text(SCENE_MODEL, SCENE_DBS);
        let cfg = LearnConfig {
            method,
            prior: Some(Prior {
                mean: 0.5,
                stdev: 1.5,
            }),
            ..LearnConfig::default()
        };
        let mut l = Learner::new(&m, &dbs, &cfg).unwrap();
        finite_difference_check(&mut l, 11);
    }
    let (m, dbs) = load("smokers/mlns/smoking.mln", "smokers/dbs/smoking-train.db");
    let mut l = Learner::new(&m, &dbs, &LearnConfig::default()).unwrap();
    finite_difference_check(&mut l, 5);
}

const CLL_MODEL: &str = "
sh = {Round, Flat, Long}
obj = {Cup, Plate, Fork}
hasShape(cl, sh)
object(cl, obj!)
near(cl, cl)

1.0 hasShape(c, +s) ^ object(c, +o)
0.3 EXIST d (near(c, d) ^ object(c, Cup))
0.7 near(c, d) => object(c, Plate)
-0.2 near(c, d)
object(c, Fork) => !hasShape(c, Round).
";

/// The conditional log-likelihood of `object` given the rest and its gradient, by
/// enumerating every joint assignment of the object blocks.
fn brute_cll(m: &Model, dbs: &[Database], w: &[f64], query: u32) -> (f64, Vec<f64>) {
    let hard: Vec<bool> = m.formulas.iter().map(|f| f.weight.is_hard()).collect();
    let mut obj = 0.0;
    let mut grad = vec![0.0; m.formulas.len()];
    for db in dbs {
        let sizes: Vec<usize> = db.domains.iter().map(|d| d.len()).collect();
        let data = truth_of(db);
        let p = m.predicate(mln_syntax::PredicateId(query));
        let (ncl, nval) = (sizes[p.args[0].index()], sizes[p.args[1].index()]);
        let evidence: Truth = data.iter().filter(|a| a.0 != query).cloned().collect();
        let n0 = brute_counts(m, &sizes, &data);
        let totals: Vec<f64> = brute_counts(m, &sizes, &Truth::new())
            .iter()
            .enumerate()
            .map(|(i, _)| {
                // A hard formula must hold in all groundings.
                let def = &m.formulas[i];
                def.free_variables()
                    .iter()
                    .map(|v| sizes[def.variables[v.index()].domain.index()] as f64)
                    .product()
            })
            .collect();
        let mut states: Vec<(f64, Vec<f64>)> = Vec::new();
        for code in 0..nval.pow(ncl as u32) {
            let mut t = evidence.clone();
            let mut c = code;
            for cl in 0..ncl {
                t.insert((query, vec![cl as u32, (c % nval) as u32]));
                c /= nval;
            }
            let n = brute_counts(m, &sizes, &t);
            if let Some(s) = score(w, &hard, &n, &totals) {
                states.push((s, n));
            }
        }
        let max = states.iter().map(|s| s.0).fold(f64::MIN, f64::max);
        let lz = max + states.iter().map(|s| (s.0 - max).exp()).sum::<f64>().ln();
        obj += score(w, &hard, &n0, &totals).unwrap() - lz;
        for (i, g) in grad.iter_mut().enumerate() {
            let e: f64 = states.iter().map(|(s, n)| (s - lz).exp() * n[i]).sum();
            *g += n0[i] - e;
        }
    }
    let g = grad
        .iter()
        .zip(&hard)
        .filter(|(_, h)| !**h)
        .map(|(g, _)| *g)
        .collect();
    (obj, g)
}

#[test]
fn cll_equals_enumerated_conditional_likelihood() {
    let (m, dbs) = text(CLL_MODEL, SCENE_DBS);
    let cfg = LearnConfig {
        method: Method::Cll,
        query: vec!["object".into()],
        prior: None,
        ..LearnConfig::default()
    };
    let mut l = Learner::new(&m, &dbs, &cfg).unwrap();
    let expanded = l.model(false);
    let np = l.parameters().len();
    let q = m.predicate_id("object").unwrap().0;
    for seed in 0..3 {
        let w = weights(np, seed);
        let mut g = vec![0.0; np];
        let f = l.objective(&w, &mut g);
        let (mut bf, mut bg) = (0.0, vec![0.0; np]);
        for db in &dbs {
            let pm = remap_model(&expanded, db);
            let (o, gr) = brute_cll(&pm, std::slice::from_ref(db), &full_weights(&pm, &w), q);
            bf += o;
            for (a, b) in bg.iter_mut().zip(&gr) {
                *a += b;
            }
        }
        assert!((f - bf).abs() < 1e-9 * bf.abs().max(1.0), "{f} vs {bf}");
        for (a, b) in g.iter().zip(&bg) {
            assert!((a - b).abs() < 1e-9, "{g:?} vs {bg:?}");
        }
    }
    finite_difference_check(&mut l, 3);
    // Formulas without query atoms are reported.
    assert!(
        l.warnings()
            .iter()
            .any(|w| w.contains("fixed by the evidence")),
        "{:?}",
        l.warnings()
    );
}

#[test]
fn cll_with_linked_query_atoms_samples_the_exact_gradient() {
    let (m, dbs) = text(SCENE_MODEL, SCENE_DBS);
    let mut cfg = LearnConfig {
        method: Method::Cll,
        query: vec!["object".into()],
        prior: None,
        ..LearnConfig::default()
    };
    cfg.sampled.samples = 4000;
    cfg.sampled.burn_in = 100;
    // Components of 9 and 27 joint states: refuse to enumerate them, so that it samples.
    cfg.max_component_states = 8;
    let mut l = Learner::new(&m, &dbs, &cfg).unwrap();
    assert!(l.is_sampled());
    assert_eq!(
        l.objective_kind(),
        ObjectiveKind::CllSampled {
            largest: 27,
            limit: 8
        }
    );
    assert!(
        l.warnings()
            .iter()
            .any(|w| w.contains("two different query atoms")),
        "{:?}",
        l.warnings()
    );
    let expanded = l.model(false);
    let q = m.predicate_id("object").unwrap().0;
    let np = l.parameters().len();
    let w = weights(np, 4);
    let (g, _) = l.sampled_gradient(&w, 0).unwrap();
    let mut bg = vec![0.0; np];
    for db in &dbs {
        let pm = remap_model(&expanded, db);
        let (_, gr) = brute_cll(&pm, std::slice::from_ref(db), &full_weights(&pm, &w), q);
        for (a, b) in bg.iter_mut().zip(&gr) {
            *a += b;
        }
    }
    let worst = g
        .iter()
        .zip(&bg)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    eprintln!("sampled vs exact gradient: largest difference {worst}");
    for (i, (a, b)) in g.iter().zip(&bg).enumerate() {
        assert!(
            (a - b).abs() < 0.15,
            "parameter {i}: sampled {a} vs exact {b}\n{g:?}\n{bg:?}"
        );
    }
    // A short sampled learn runs and gives finite weights.
    l.cfg.sampled = SampledConfig {
        iterations: 20,
        samples: 100,
        ..SampledConfig::default()
    };
    let mut reported = Vec::new();
    let r = l.optimise_with(|it| reported.push(it.f));
    assert!(l.parameter_weights().iter().all(|w| w.is_finite()));
    // The reported objective is the pseudo-likelihood at the learned weights, every
    // iteration's value finite; it stops early only on an averaged gradient within noise.
    assert_eq!(reported.len(), r.minimum.iterations);
    assert!(reported.len() == 20 || r.minimum.stop == Stop::Gradient);
    assert!(reported.iter().all(|f| f.is_finite()), "{reported:?}");
    let mut g = vec![0.0; np];
    let w = l.parameter_weights();
    assert_eq!(r.objective, l.objective(&w, &mut g));
    assert_eq!(r.minimum.f, -r.objective);
    assert_eq!(r.converged(), r.minimum.stop == Stop::Gradient);
}

// ---------------------------------------------------------------------------------------------
// Weight recovery from worlds sampled (Gibbs, through the grounder) from a known MLN.

const KNOWN: &str = "
k = {A, B, C}
Smokes(person)
Cancer(person)
kind(person, k!)

1.2 Smokes(x) => Cancer(x)
-0.8 Cancer(x)
0.9 kind(x, A) ^ Smokes(x)
0.5 kind(x, B)
";

/// `worlds` worlds of `people` people each, sampled from `m` by Gibbs sampling (thinned).
fn sample_worlds(m: &Model, worlds: usize, people: usize, seed: u64) -> Vec<Database> {
    use crate::chains::Chain;
    let person = m.domain_id("person").unwrap();
    let mut db = Database::new(m);
    for i in 0..people {
        db.domains[person.index()].intern(format!("P{i}"));
    }
    let opts = crate::GroundOptions {
        queries: vec!["Smokes".into(), "Cancer".into(), "kind".into()],
        ..Default::default()
    };
    let g = crate::ground(m, &db, &opts).unwrap();
    let net = &g.network;
    let mut values = vec![false; net.n_atoms()];
    for b in 0..net.n_blocks() {
        values[net.block(b)[0] as usize] = true;
    }
    let mut chain = crate::GibbsChain::new(net, values);
    let mut rng = crate::Rng::new(seed);
    for _ in 0..200 {
        chain.step(&mut rng);
    }
    (0..worlds)
        .map(|_| {
            for _ in 0..10 {
                chain.step(&mut rng);
            }
            let mut w = db.clone();
            for (a, &v) in chain.values().iter().enumerate() {
                if v {
                    w.add(m, g.atoms[a].clone(), true).unwrap();
                }
            }
            w
        })
        .collect()
}

#[test]
fn recovers_weights_of_sampled_worlds() {
    let m = parse_model(KNOWN, "known.mln", &ParseOptions::default()).unwrap();
    let truth: Vec<f64> = m.formulas.iter().map(|f| f.weight.value()).collect();
    let mut errors = Vec::new();
    for (worlds, seed) in [(10, 1), (40, 2), (160, 3), (640, 4)] {
        let dbs = sample_worlds(&m, worlds, 10, seed);
        let cfg = LearnConfig {
            method: Method::Bpll,
            prior: None,
            ..LearnConfig::default()
        };
        let mut l = Learner::new(&m, &dbs, &cfg).unwrap();
        // Start away from the truth.
        for h in l.parameters() {
            l.set_weight(h, 0.0);
        }
        l.optimise();
        let w = l.parameter_weights();
        let err = w
            .iter()
            .zip(&truth)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        eprintln!("{worlds} worlds: {w:?} error {err}");
        // Standard error shrinks like 1/sqrt(worlds); 10 people per world.
        let tol = 2.0 / (worlds as f64).sqrt();
        assert!(
            err < tol,
            "{worlds} worlds: {w:?} vs {truth:?}, error {err} > {tol}"
        );
        errors.push(err);
    }
    assert!(errors[3] < errors[0], "{errors:?}");
}

#[test]
fn synthetic_scenes_learn_discriminatively() {
    let model = synthetic::scene_model();
    let dbs = synthetic::scene_databases(50, 7);
    let (m, dbs) = text(&model, &dbs);
    assert_eq!(dbs.len(), 50);
    let start = std::time::Instant::now();
    let cfg = LearnConfig {
        method: Method::Cll,
        query: vec!["object".into()],
        prior: Some(Prior::DISCRIMINATIVE),
        ..LearnConfig::default()
    };
    let mut l = Learner::new(&m, &dbs, &cfg).unwrap();
    let counted = start.elapsed();
    let r = l.optimise();
    eprintln!(
        "50 scenes: {} weights, {:?}, counted in {counted:?}, total {:?}: {:?}",
        l.parameters().len(),
        l.stats(),
        start.elapsed(),
        r.minimum.stop
    );
    assert_eq!(l.parameters().len(), 500);
    // Converged: a line search that fails at the limit of floating point is fine too, as long
    // as the gradient is that of an optimum.
    assert!(
        r.minimum.stop != Stop::MaxIterations,
        "{:?}",
        r.minimum.stop
    );
    assert!(
        r.minimum.gradient_norm < 1e-4,
        "gradient norm {} at stop {:?}",
        r.minimum.gradient_norm,
        r.minimum.stop
    );
    finite_difference_check(&mut l, 9);
}

#[test]
fn adding_and_removing_a_formula_is_incremental() {
    // What structure learning does: add a candidate, re-optimise, remove it again.
    let (m, dbs) = text(SCENE_MODEL, SCENE_DBS);
    let cfg = LearnConfig {
        method: Method::Bpll,
        ..LearnConfig::default()
    };
    let mut l = Learner::new(&m, &dbs, &cfg).unwrap();
    let mut without = m.clone();
    let candidate = without.formulas.remove(2); // the EXIST formula
    let mut small = Learner::new(&without, &dbs, &cfg).unwrap();
    let before = small.stats().entries;
    small.optimise();
    let h = small.add_formula(candidate.clone()).unwrap();
    assert_eq!(small.stats().entries, l.stats().entries);
    assert!(small.stats().entries > before);
    // Same objective as a learner built with the formula from the start (parameters are in
    // order of addition: move the candidate's weight accordingly).
    let np = l.parameters().len();
    let w = weights(np, 8);
    let mut g = vec![0.0; np];
    let f_full = l.objective(&w, &mut g);
    let pos = 9 + 1; // 9 expanded formulas, then formula 1, then the candidate
    let mut w_small: Vec<f64> = w.clone();
    let moved = w_small.remove(pos);
    w_small.push(moved);
    let mut g_small = vec![0.0; np];
    let f_small = small.objective(&w_small, &mut g_small);
    assert!((f_full - f_small).abs() < 1e-12, "{f_full} vs {f_small}");
    let r = small.optimise();
    let full = l.optimise();
    assert!((r.objective - full.objective).abs() < 1e-8);
    // Removing it restores the smaller objective.
    small.remove_formula(h);
    let mut g2 = vec![0.0; np - 1];
    let w2 = weights(np - 1, 3);
    let f_removed = small.objective(&w2, &mut g2);
    let mut fresh = Learner::new(&without, &dbs, &cfg).unwrap();
    let mut g3 = vec![0.0; np - 1];
    assert!((fresh.objective(&w2, &mut g3) - f_removed).abs() < 1e-12);
    assert_eq!(small.formulas().len(), without.formulas.len() + 8);
}

#[test]
fn learned_weights_do_not_depend_on_the_thread_count() {
    let model = synthetic::scene_model();
    let dbs = synthetic::scene_databases(23, 3);
    let (m, dbs) = text(&model, &dbs);
    let cfg = LearnConfig {
        method: Method::Cll,
        query: vec!["object".into()],
        prior: Some(Prior::DISCRIMINATIVE),
        ..LearnConfig::default()
    };
    let learn_with = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("thread pool");
        pool.install(|| {
            let mut l = Learner::new(&m, &dbs, &cfg).unwrap();
            let r = l.optimise();
            (
                r.objective.to_bits(),
                r.minimum.x.iter().map(|w| w.to_bits()).collect::<Vec<_>>(),
            )
        })
    };
    let one = learn_with(1);
    assert_eq!(one, learn_with(2));
    assert_eq!(one, learn_with(5));
}

#[test]
fn cll_with_linked_query_atoms_enumerates_components() {
    let (m, dbs) = text(SCENE_MODEL, SCENE_DBS);
    let cfg = LearnConfig {
        method: Method::Cll,
        query: vec!["object".into()],
        prior: None,
        ..LearnConfig::default()
    };
    let mut l = Learner::new(&m, &dbs, &cfg).unwrap();
    assert!(l.is_linked());
    assert!(!l.is_sampled());
    // World 1: C1, C2, C3 linked through `near` (27 states); world 2: D1 and D2 (9).
    assert_eq!(
        l.objective_kind(),
        ObjectiveKind::CllEnumerated {
            components: 2,
            largest: 27
        }
    );
    let expanded = l.model(false);
    let q = m.predicate_id("object").unwrap().0;
    let np = l.parameters().len();
    for seed in 0..3 {
        let w = weights(np, seed + 20);
        let mut g = vec![0.0; np];
        let f = l.objective(&w, &mut g);
        let (mut bf, mut bg) = (0.0, vec![0.0; np]);
        for db in &dbs {
            let pm = remap_model(&expanded, db);
            let (o, gr) = brute_cll(&pm, std::slice::from_ref(db), &full_weights(&pm, &w), q);
            bf += o;
            for (a, b) in bg.iter_mut().zip(&gr) {
                *a += b;
            }
        }
        assert!((f - bf).abs() < 1e-9 * bf.abs().max(1.0), "{f} vs {bf}");
        for (a, b) in g.iter().zip(&bg) {
            assert!((a - b).abs() < 1e-9, "{g:?} vs {bg:?}");
        }
    }
    finite_difference_check(&mut l, 6);
    let r = l.optimise();
    assert!(r.converged(), "{:?}", r.minimum);
    assert!(matches!(r.kind, ObjectiveKind::CllEnumerated { .. }));
}

#[test]
fn enumerated_cll_equals_the_factorised_one_without_links() {
    // No formula links query atoms: the per-component enumeration (forced here by a linking
    // formula of weight 0 that is fixed) gives the factorised objective.
    let (m, dbs) = text(CLL_MODEL, SCENE_DBS);
    let cfg = LearnConfig {
        method: Method::Cll,
        query: vec!["object".into()],
        prior: None,
        ..LearnConfig::default()
    };
    let mut plain = Learner::new(&m, &dbs, &cfg).unwrap();
    let linked_model =
        format!("{CLL_MODEL}\n#fixweight\n0 near(c, d) ^ object(c, Cup) ^ object(d, Cup)\n");
    let (lm, _) = text(&linked_model, SCENE_DBS);
    let mut linked = Learner::new(&lm, &dbs, &cfg).unwrap();
    assert!(matches!(
        linked.objective_kind(),
        ObjectiveKind::CllEnumerated { .. }
    ));
    let np = plain.parameters().len();
    assert_eq!(np, linked.parameters().len());
    let w = weights(np, 2);
    let (mut g1, mut g2) = (vec![0.0; np], vec![0.0; np]);
    let f1 = plain.objective(&w, &mut g1);
    let f2 = linked.objective(&w, &mut g2);
    assert!((f1 - f2).abs() < 1e-9, "{f1} vs {f2}");
    for (a, b) in g1.iter().zip(&g2) {
        assert!((a - b).abs() < 1e-9, "{g1:?} vs {g2:?}");
    }
}

// ---------------------------------------------------------------------------------------------
// Weight recovery from worlds sampled exactly from a known model whose formulas link blocks.

const LINKED: &str = "
k = {A, B, C}
obj(cl, k!)
feat(cl)
near(cl, cl)

1.0 feat(c) ^ obj(c, A)
-0.7 obj(c, C)
1.5 near(c, d) ^ obj(c, A) ^ obj(d, B)
-1.0 near(c, d) ^ obj(c, B) ^ obj(d, B)
";

/// Clusters per group in [`sample_linked_worlds`], and groups per world.
const GROUP: u32 = 4;
const GROUPS: u32 = 16;

/// `worlds` worlds of 16 independent groups of 4 clusters with random evidence (`feat` with
/// probability 0.5, `near` between distinct clusters of a group with 0.6), each group's `obj`
/// blocks drawn exactly from the model's conditional distribution given the evidence (all 81
/// joint states of the group enumerated in a world of its own, then renamed into the world).
fn sample_linked_worlds(m: &Model, worlds: usize, seed: u64) -> Vec<Database> {
    let (cl, feat, near, obj) = (
        m.domain_id("cl").unwrap(),
        m.predicate_id("feat").unwrap(),
        m.predicate_id("near").unwrap(),
        m.predicate_id("obj").unwrap(),
    );
    let w: Vec<f64> = m.formulas.iter().map(|f| f.weight.value()).collect();
    let mut rng = crate::Rng::new(seed);
    let atom = |p: mln_syntax::PredicateId, args: Vec<u32>| mln_syntax::GroundAtom {
        predicate: p,
        args: args.into_iter().map(mln_syntax::ConstantId).collect(),
    };
    // One group: its true atoms over clusters 0..GROUP.
    let group = |rng: &mut crate::Rng| {
        let mut t = Truth::new();
        for i in 0..GROUP {
            if rng.chance(0.5) {
                t.insert((feat.0, vec![i]));
            }
            for j in 0..GROUP {
                if i != j && rng.chance(0.6) {
                    t.insert((near.0, vec![i, j]));
                }
            }
        }
        let mut sizes: Vec<usize> = m.domains().iter().map(|d| d.len()).collect();
        sizes[cl.index()] = GROUP as usize;
        let states = 3u32.pow(GROUP);
        let value = |code: u32, c: u32| code / 3u32.pow(c) % 3;
        let scores: Vec<f64> = (0..states)
            .map(|code| {
                let mut s = t.clone();
                for c in 0..GROUP {
                    s.insert((obj.0, vec![c, value(code, c)]));
                }
                let n = brute_counts(m, &sizes, &s);
                n.iter().zip(&w).map(|(n, w)| n * w).sum()
            })
            .collect();
        let max = scores.iter().cloned().fold(f64::MIN, f64::max);
        let total: f64 = scores.iter().map(|s| (s - max).exp()).sum();
        let mut u = rng.next_f64() * total;
        let mut code = states - 1;
        for (i, s) in scores.iter().enumerate() {
            u -= (s - max).exp();
            if u <= 0.0 {
                code = i as u32;
                break;
            }
        }
        for c in 0..GROUP {
            t.insert((obj.0, vec![c, value(code, c)]));
        }
        t
    };
    (0..worlds)
        .map(|_| {
            let mut db = Database::new(m);
            for i in 0..GROUP * GROUPS {
                db.domains[cl.index()].intern(format!("X{i}"));
            }
            for g in 0..GROUPS {
                let mut atoms: Vec<(u32, Vec<u32>)> = group(&mut rng).into_iter().collect();
                atoms.sort();
                for (p, mut args) in atoms {
                    // Cluster arguments move to the group's clusters; `obj`'s value stays.
                    let n = if p == obj.0 { 1 } else { args.len() };
                    for a in &mut args[..n] {
                        *a += g * GROUP;
                    }
                    db.add(m, atom(mln_syntax::PredicateId(p), args), true)
                        .unwrap();
                }
            }
            db
        })
        .collect()
}

#[test]
fn recovers_weights_of_worlds_sampled_from_a_linked_model() {
    let m = parse_model(LINKED, "linked.mln", &ParseOptions::default()).unwrap();
    let truth: Vec<f64> = m.formulas.iter().map(|f| f.weight.value()).collect();
    for method in [Method::Cll, Method::Dbpll] {
        let mut errors = Vec::new();
        for (worlds, seed) in [(10, 1), (40, 2), (160, 3)] {
            let dbs = sample_linked_worlds(&m, worlds, seed);
            let cfg = LearnConfig {
                method,
                query: vec!["obj".into()],
                prior: None,
                ..LearnConfig::default()
            };
            let mut l = Learner::new(&m, &dbs, &cfg).unwrap();
            for h in l.parameters() {
                l.set_weight(h, 0.0);
            }
            let r = l.optimise();
            assert!(r.converged(), "{method:?}: {:?}", r.minimum);
            if method == Method::Cll {
                assert!(matches!(r.kind, ObjectiveKind::CllEnumerated { .. }));
            }
            let w = l.parameter_weights();
            let err = w
                .iter()
                .zip(&truth)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            eprintln!(
                "{method:?}, {worlds} worlds: {w:?} error {err}, {} iterations",
                r.minimum.iterations
            );
            let tol = 2.0 / (worlds as f64).sqrt();
            assert!(
                err < tol,
                "{method:?}, {worlds} worlds: {w:?} vs {truth:?}, error {err} > {tol}"
            );
            errors.push(err);
        }
        assert!(errors[2] < errors[0], "{method:?}: {errors:?}");
    }
}

// ---------------------------------------------------------------------------------------------
// The 20-class context scenes: co-occurrence must not hurt held-out classification.

/// Share of the held-out clusters in `text` whose most probable class (argmax of the `object`
/// block's marginals, by Gibbs sampling given the other predicates) is the true one.
fn held_out_accuracy(m: &Model, text: &str, seed: u64) -> f64 {
    let dbs = parse_databases(m, text, "held-out.db").unwrap();
    let object = m.predicate_id("object").unwrap();
    let (mut right, mut total) = (0usize, 0usize);
    for (i, db) in dbs.iter().enumerate() {
        let mut ev = Database::new(m);
        ev.domains = db.domains.clone();
        let mut truth = std::collections::HashMap::new();
        for a in &db.true_atoms {
            if a.predicate == object {
                truth.insert(a.args[0], a.args[1]);
            } else {
                ev.add(m, a.clone(), true).unwrap();
            }
        }
        let opts = crate::GroundOptions {
            queries: vec!["object".into()],
            ..Default::default()
        };
        let g = crate::ground(m, &ev, &opts).unwrap();
        let cfg = crate::GibbsConfig {
            samples: 400,
            burn_in: 50,
            seed: seed + i as u64,
            ..Default::default()
        };
        let marg = crate::gibbs(&g.network, &cfg).unwrap();
        let mut best: std::collections::HashMap<_, (f64, _)> = std::collections::HashMap::new();
        for (a, atom) in g.atoms.iter().enumerate() {
            if atom.predicate == object {
                let p = marg.probs[a];
                let e = best.entry(atom.args[0]).or_insert((-1.0, atom.args[1]));
                if p > e.0 {
                    *e = (p, atom.args[1]);
                }
            }
        }
        for (c, o) in &truth {
            total += 1;
            right += (best[c].1 == *o) as usize;
        }
    }
    right as f64 / total as f64
}

/// Learns `model` from `train` with `method` and the discriminative prior; returns the
/// learned model, the result and the wall time of counting plus optimising.
fn learn_scenes(model: &str, train: &str, method: Method) -> (Model, LearnResult, f64) {
    let (m, dbs) = text(model, train);
    let cfg = LearnConfig {
        method,
        query: vec!["object".into()],
        prior: Some(Prior::DISCRIMINATIVE),
        ..LearnConfig::default()
    };
    let start = std::time::Instant::now();
    let mut l = Learner::new(&m, &dbs, &cfg).unwrap();
    let r = l.optimise();
    let secs = start.elapsed().as_secs_f64();
    (l.model(false), r, secs)
}

#[test]
fn cooccurrence_does_not_hurt_held_out_scenes() {
    // 50 scenes is what the learning time is about (and what BENCHMARKS.md records: there
    // the held-out difference goes either way with the seed, the 380 pair weights being
    // barely determined); with 200 the co-occurrence weights are, and must pay.
    let small = synthetic::context_scenes(50, 1);
    let train = synthetic::context_scenes(200, 1);
    let test = synthetic::context_scenes(50, 2);
    let plain = synthetic::context_model(false, false);
    let cooc = synthetic::context_model(true, false);
    let (_, r50, t50) = learn_scenes(&cooc, &small, Method::Dbpll);
    assert!(r50.converged(), "{r50:?}");
    let (m0, r0, t0) = learn_scenes(&plain, &train, Method::Cll);
    let (m1, r1, t1) = learn_scenes(&cooc, &train, Method::Dbpll);
    assert_eq!(r0.kind, ObjectiveKind::CllIndependent);
    assert_eq!(
        r1.kind,
        ObjectiveKind::DiscriminativePseudoLikelihood(Method::Dbpll)
    );
    assert!(r0.converged() && r1.converged(), "{r0:?}\n{r1:?}");
    let (a0, a1) = (
        held_out_accuracy(&m0, &test, 3),
        held_out_accuracy(&m1, &test, 3),
    );
    eprintln!(
        "50 scenes with co-occurrence (DBPLL): {} iterations, {t50:.3} s; 200 scenes: without \
         co-occurrence (CLL) {a0:.3} held out ({} iterations, {t0:.3} s), with (DBPLL) {a1:.3} \
         ({} iterations, {t1:.3} s)",
        r50.minimum.iterations, r0.minimum.iterations, r1.minimum.iterations
    );
    assert!(a1 >= a0, "with co-occurrence {a1} < without {a0}");
}

/// Mean and largest magnitude of the weights of `m`'s conjunctions that mention `pred`.
fn weights_mentioning(m: &Model, pred: &str) -> (f64, f64, usize) {
    let p = m.predicate_id(pred).unwrap();
    let (mut largest, mut sum, mut n): (f64, f64, usize) = (0.0, 0.0, 0);
    for f in &m.formulas {
        let Formula::And(gs) = &f.formula else {
            continue;
        };
        if gs
            .iter()
            .any(|g| matches!(g, Formula::Atom(a) if a.predicate == p))
        {
            largest = largest.max(f.weight.value().abs());
            sum += f.weight.value().abs();
            n += 1;
        }
    }
    (sum / n as f64, largest, n)
}

#[test]
fn a_formula_without_information_stays_near_zero() {
    let train = synthetic::context_scenes(200, 1);
    let test = synthetic::context_scenes(50, 2);
    let (m0, _, _) = learn_scenes(&synthetic::context_model(false, false), &train, Method::Cll);
    let (m1, r1, _) = learn_scenes(&synthetic::context_model(false, true), &train, Method::Cll);
    assert!(r1.converged());
    let (mean, largest, n) = weights_mentioning(&m1, "noise");
    let (shape_mean, _, _) = weights_mentioning(&m1, "shape");
    let (a0, a1) = (
        held_out_accuracy(&m0, &test, 5),
        held_out_accuracy(&m1, &test, 5),
    );
    eprintln!(
        "{n} noise weights: mean magnitude {mean:.3} (shape weights {shape_mean:.3}), largest \
         {largest:.3}; accuracy {a0:.3} without, {a1:.3} with"
    );
    assert_eq!(n, 20);
    // Near zero: within sampling noise (a class has about 60 clusters here, half of them with
    // `noise`), well below what the informative shape templates get.
    assert!(
        mean < 0.5 && mean < shape_mean / 2.5,
        "{mean} vs {shape_mean}"
    );
    // Not worse beyond the sampling noise of 20 such weights: at most 1.5 points (4 or 5 of
    // the 300 held-out clusters).
    assert!(a1 >= a0 - 0.015, "{a1} < {a0}");
}

#[test]
fn a_template_counted_in_one_pass_equals_its_expansions_counted_apart() {
    let decls: String = SCENE_MODEL
        .lines()
        .take_while(|l| !l.starts_with(|c: char| c.is_ascii_digit()))
        .map(|l| format!("{l}\n"))
        .collect();
    let templates = [
        "hasShape(c, +s) ^ object(c, +o)",
        "near(c, d) ^ !hasShape(d, Round) ^ object(c, +o)",
        "near(c, d) ^ object(c, +o) ^ object(d, +p)",
        "object(c, +o) ^ !object(c, Cup)",
        "object(c, +o) ^ object(d, +o) ^ near(d, c)",
        "!near(c, d) ^ hasShape(c, +s) ^ object(d, +o)",
        "near(c, d) ^ object(d, Fork)",
    ];
    for (method, query) in [
        (Method::Cll, vec!["object".to_string()]),
        (Method::Bpll, vec![]),
    ] {
        let cfg = LearnConfig {
            method,
            query,
            prior: None,
            ..LearnConfig::default()
        };
        let (m, dbs) = text(&decls, SCENE_DBS);
        let mut one = Learner::new(&m, &dbs, &cfg).unwrap();
        let mut apart = one.clone();
        for t in templates {
            let (tm, _) = text(&format!("{decls}\n0 {t}\n"), SCENE_DBS);
            let def = tm.formulas[0].clone();
            let handles = one.add_template(def.clone()).unwrap();
            let mut single = apart.base_model().clone();
            single.formulas = vec![def];
            let expanded = mln_syntax::expand_per_constant(&single, apart.domains()).unwrap();
            let mut hs = Vec::new();
            for f in expanded.formulas {
                hs.push(apart.add_formula(f).unwrap());
            }
            assert_eq!(handles, hs, "{t}");
        }
        let np = one.parameters().len();
        for seed in 0..3 {
            let w = weights(np, seed + 40);
            let (mut g1, mut g2) = (vec![0.0; np], vec![0.0; np]);
            let f1 = one.objective(&w, &mut g1);
            let f2 = apart.objective(&w, &mut g2);
            assert!(
                (f1 - f2).abs() < 1e-9 * f1.abs().max(1.0),
                "{method:?}: {f1} vs {f2}"
            );
            for (a, b) in g1.iter().zip(&g2) {
                assert!((a - b).abs() < 1e-9, "{method:?}: {g1:?} vs {g2:?}");
            }
        }
        assert_eq!(one.stats().groundings, apart.stats().groundings);
        assert_eq!(one.stats().entries, apart.stats().entries);
    }
}
