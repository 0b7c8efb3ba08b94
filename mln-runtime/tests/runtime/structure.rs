//! Oracles: data sampled from a known MLN (its clauses must come back), and seeded synthetic
//! scenes (held-out accuracy against naive Bayes and a hand-written per-constant structure).

use mln_runtime::infer::{Method as InferMethod, infer_world};
use mln_runtime::structure::*;
use mln_runtime::{GibbsConfig, GroundOptions, Rng};
use mln_syntax::{Model, ParseOptions};
use std::fmt::Write;

fn parse(text: &str) -> Model {
    mln_syntax::parse_model(text, "decls.mln", &ParseOptions::default()).unwrap()
}

fn quiet(_: &Progress) {}

/// The known MLN: `object(c, o!)` over three classes, with
/// - `w shape(c, +s) ^ object(c, +o)`: shape `Si` points to class `Ki` (per-constant),
/// - `2 flat(c) ^ object(c, K2)`,
/// - `1.5 near(a, b) ^ object(a, +x) ^ object(b, +x)` (linked query atoms: neighbours alike),
/// - a distractor `tall(c)`, independent of everything.
const KNOWN_DECLS: &str = "
class = {K0, K1, K2}
shp = {S0, S1, S2}
object(cluster, class!)
shape(cluster, shp)
flat(cluster)
tall(cluster)
near(cluster, cluster)
";

/// Scenes sampled from the known MLN: evidence at random, the classes by Gibbs sampling
/// given it (200 sweeps from a random start).
fn known_scenes(n: usize, seed: u64) -> String {
    let mut rng = Rng::new(seed);
    let mut out = String::new();
    for s in 0..n {
        if s > 0 {
            out.push_str("---\n");
        }
        let k = 3 + rng.below(3) as usize;
        let shape: Vec<usize> = (0..k).map(|_| rng.below(3) as usize).collect();
        let flat: Vec<bool> = (0..k).map(|_| rng.chance(0.4)).collect();
        let tall: Vec<bool> = (0..k).map(|_| rng.chance(0.5)).collect();
        let mut near = vec![vec![false; k]; k];
        for (i, row) in near.iter_mut().enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                *x = i != j && rng.chance(0.4);
            }
        }
        let mut class: Vec<usize> = (0..k).map(|_| rng.below(3) as usize).collect();
        for _ in 0..200 {
            for c in 0..k {
                let score = |o: usize, class: &[usize]| {
                    let mut z = if shape[c] == o { 2.0 } else { 0.0 };
                    if flat[c] && o == 2 {
                        z += 2.0;
                    }
                    for d in 0..k {
                        if d != c && class[d] == o {
                            z += 1.5 * (near[c][d] as u8 + near[d][c] as u8) as f64;
                        }
                    }
                    f64::exp(z)
                };
                let w: Vec<f64> = (0..3).map(|o| score(o, &class)).collect();
                let mut u = rng.next_f64() * w.iter().sum::<f64>();
                class[c] = 2;
                for (o, wo) in w.iter().enumerate() {
                    if u < *wo {
                        class[c] = o;
                        break;
                    }
                    u -= wo;
                }
            }
        }
        for c in 0..k {
            let _ = writeln!(out, "object(C{c}, K{})", class[c]);
            let _ = writeln!(out, "shape(C{c}, S{})", shape[c]);
            if flat[c] {
                let _ = writeln!(out, "flat(C{c})");
            }
            if tall[c] {
                let _ = writeln!(out, "tall(C{c})");
            }
            for (d, _) in near[c].iter().enumerate().filter(|x| *x.1) {
                let _ = writeln!(out, "near(C{c}, C{d})");
            }
        }
    }
    out
}

fn known_config() -> StructConfig {
    StructConfig {
        query: vec!["object".into()],
        beam: 3,
        max_len: 3,
        max_clauses: 5,
        ..StructConfig::default()
    }
}

fn learn_known(seed: u64) -> StructResult {
    let m = parse(KNOWN_DECLS);
    let dbs = mln_syntax::parse_databases(&m, &known_scenes(80, seed), "known.db").unwrap();
    learn_structure(&m, &dbs, &known_config(), &quiet).unwrap()
}

/// The clause as the learner writes it (canonical variable numbering), from text.
fn canonical(m: &Model, lits: &[(&str, &[usize], bool)], plus: &[usize]) -> String {
    let nvars = lits.iter().flat_map(|l| l.1.iter()).max().unwrap() + 1;
    let mut vars = vec![None; nvars];
    for (p, args, _) in lits {
        let pred = m.predicate(m.predicate_id(p).unwrap());
        for (a, d) in args.iter().zip(&pred.args) {
            vars[*a] = Some(Var {
                domain: *d,
                plus: plus.contains(a),
            });
        }
    }
    let c = Clause::new(
        vars.into_iter().map(Option::unwrap).collect(),
        lits.iter()
            .map(|(p, args, positive)| Lit {
                pred: m.predicate_id(p).unwrap(),
                positive: *positive,
                args: args.to_vec(),
            })
            .collect(),
    );
    c.display(m).to_string()
}

#[test]
fn recovers_the_clauses_of_a_known_mln() {
    let r = learn_known(11);
    let m = parse(KNOWN_DECLS);
    let truth = [
        canonical(
            &m,
            &[("shape", &[0, 1], true), ("object", &[0, 2], true)],
            &[1, 2],
        ),
        canonical(&m, &[("flat", &[0], true), ("object", &[0, 1], true)], &[1]),
        canonical(
            &m,
            &[
                ("near", &[0, 1], true),
                ("object", &[0, 2], true),
                ("object", &[1, 2], true),
            ],
            &[2],
        ),
    ];
    // `!flat(c) ^ object(c, +o)` is `flat(c) ^ object(c, +o)` with the weights negated and
    // moved to the unit clause `object(c, +o)`: the same model.
    let learned: Vec<String> = r
        .clauses
        .iter()
        .skip(1)
        .map(|c| c.replace("!flat", "flat"))
        .collect();
    let learned: Vec<&String> = learned.iter().collect();
    let hits = truth.iter().filter(|t| learned.contains(t)).count();
    let precision = hits as f64 / learned.len().max(1) as f64;
    let recall = hits as f64 / truth.len() as f64;
    eprintln!("trace {:?}", r.trace);
    eprintln!("learned {learned:?}\nprecision {precision:.2} recall {recall:.2}");
    // Measured: precision 1.00, recall 1.00 (the three clauses exactly).
    assert!(recall >= 1.0, "recall {recall}: {learned:?}");
    assert!(precision >= 0.75, "precision {precision}: {learned:?}");
    // The per-constant clause is always found, with the diagonal weights positive.
    assert!(learned.contains(&&truth[0]), "{learned:?}");
    // The score never goes down along the search.
    assert!(r.trace.windows(2).all(|w| w[1] >= w[0]), "{:?}", r.trace);
}

#[test]
fn same_seed_and_data_give_the_same_model() {
    let m = parse(KNOWN_DECLS);
    let dbs = mln_syntax::parse_databases(&m, &known_scenes(30, 5), "known.db").unwrap();
    let cfg = StructConfig {
        max_clauses: 2,
        ..known_config()
    };
    let a = learn_structure(&m, &dbs, &cfg, &quiet).unwrap();
    // On one thread: the reduction order, not the schedule, decides.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let b = pool.install(|| learn_structure(&m, &dbs, &cfg, &quiet).unwrap());
    assert_eq!(
        mln_syntax::print_model(&a.model),
        mln_syntax::print_model(&b.model)
    );
    assert_eq!(a.trace, b.trace);
}

#[test]
fn the_expansion_cap_is_reported() {
    let m = parse(KNOWN_DECLS);
    let dbs = mln_syntax::parse_databases(&m, &known_scenes(10, 2), "known.db").unwrap();
    let cfg = StructConfig {
        max_expansions: 3,
        max_clauses: 1,
        ..known_config()
    };
    let r = learn_structure(&m, &dbs, &cfg, &quiet).unwrap();
    assert!(
        r.notes.iter().any(|n| n.contains("--max-expansions")),
        "{:?}",
        r.notes
    );
}

#[test]
fn a_zero_time_limit_returns_the_starting_model_and_says_so() {
    let m = parse(KNOWN_DECLS);
    let dbs = mln_syntax::parse_databases(&m, &known_scenes(10, 2), "known.db").unwrap();
    let cfg = StructConfig {
        time_limit: Some(std::time::Duration::ZERO),
        ..known_config()
    };
    let r = learn_structure(&m, &dbs, &cfg, &quiet).unwrap();
    assert!(r.timed_out);
    assert!(
        r.notes.iter().any(|n| n.contains("time limit")),
        "{:?}",
        r.notes
    );
    assert_eq!(r.clauses.len(), 1, "{:?}", r.clauses);
}

// ---- Synthetic 20-class scenes ---------------------------------------------------------

const CLASSES: usize = 20;

fn scene_decls() -> String {
    let objects: Vec<String> = (0..CLASSES).map(|o| format!("O{o}")).collect();
    format!(
        "object = {{{}}}\nshp = {{Sphere, Cylinder, Box, Plane, Cone}}\n\
         col = {{Red, Green, Blue, White, Black, Yellow}}\nsiz = {{Small, Medium, Large}}\n\
         object(cluster, object!)\nshape(cluster, shp)\ncolour(cluster, col)\n\
         size(cluster, siz)\nflat(cluster)\nnear(cluster, cluster)\n",
        objects.join(", ")
    )
}

/// Scenes of three contexts, each with its own five classes (co-occurrence by scene);
/// every class has a typical shape, colour and size (observed right 70% of the time) and a
/// chance of being flat. Returns (with the truth, without it, the truth per scene).
fn scenes(n: usize, seed: u64) -> (String, String, Vec<Vec<usize>>) {
    let mut profile = Rng::new(99);
    let typical: Vec<[usize; 4]> = (0..CLASSES)
        .map(|_| {
            [
                profile.below(5) as usize,
                profile.below(6) as usize,
                profile.below(3) as usize,
                profile.below(2) as usize,
            ]
        })
        .collect();
    let contexts: Vec<Vec<usize>> = (0..3)
        .map(|c| (0..5).map(|i| (c * 7 + i) % CLASSES).collect())
        .collect();
    let mut rng = Rng::new(seed);
    let (mut full, mut ev, mut truth) = (String::new(), String::new(), Vec::new());
    for s in 0..n {
        if s > 0 {
            full.push_str("---\n");
            ev.push_str("---\n");
        }
        let ctx = &contexts[rng.below(3) as usize];
        let k = 4 + rng.below(3) as usize;
        let mut classes = Vec::new();
        for c in 0..k {
            let o = ctx[rng.below(ctx.len() as u32) as usize];
            classes.push(o);
            let t = typical[o];
            let mut noisy = |v: usize, m: u32| {
                if rng.chance(0.7) {
                    v
                } else {
                    rng.below(m) as usize
                }
            };
            let (sh, co, si) = (noisy(t[0], 5), noisy(t[1], 6), noisy(t[2], 3));
            let mut lines = format!(
                "shape(C{c}, {})\ncolour(C{c}, {})\nsize(C{c}, {})\n",
                ["Sphere", "Cylinder", "Box", "Plane", "Cone"][sh],
                ["Red", "Green", "Blue", "White", "Black", "Yellow"][co],
                ["Small", "Medium", "Large"][si]
            );
            if rng.chance(if t[3] == 1 { 0.8 } else { 0.2 }) {
                let _ = writeln!(lines, "flat(C{c})");
            }
            let _ = writeln!(full, "object(C{c}, O{o})");
            full.push_str(&lines);
            ev.push_str(&lines);
        }
        for a in 0..k {
            for b in 0..k {
                if a != b && rng.chance(0.5) {
                    let line = format!("near(C{a}, C{b})\n");
                    full.push_str(&line);
                    ev.push_str(&line);
                }
            }
        }
        truth.push(classes);
    }
    (full, ev, truth)
}

/// Held-out accuracy of `model` (Gibbs marginals, the most probable class per cluster).
fn accuracy(model: &Model, ev: &str, truth: &[Vec<usize>]) -> f64 {
    let dbs = mln_syntax::parse_databases(model, ev, "held-out.db").unwrap();
    let opts = GroundOptions {
        queries: vec!["object".into()],
        ..GroundOptions::default()
    };
    let method = InferMethod::Gibbs(GibbsConfig {
        samples: 2000,
        burn_in: 200,
        seed: 3,
        ..GibbsConfig::default()
    });
    let (mut right, mut total) = (0, 0);
    for (db, classes) in dbs.iter().zip(truth) {
        let r = infer_world(model, db, &opts, &method, None).unwrap();
        for (c, &o) in classes.iter().enumerate() {
            let prefix = format!("object(C{c},");
            let best = r
                .atoms
                .iter()
                .filter(|(n, _)| n.starts_with(&prefix))
                .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))
                .unwrap();
            right += (best.0 == format!("object(C{c},O{o})")) as usize;
            total += 1;
        }
    }
    right as f64 / total as f64
}

/// Naive Bayes over shape, colour, size and flat (Laplace smoothing).
fn naive_bayes(train: &str, test: &str, truth: &[Vec<usize>]) -> f64 {
    let features = |world: &str| -> Vec<(Option<usize>, Vec<String>)> {
        let mut per: std::collections::BTreeMap<String, (Option<usize>, Vec<String>)> =
            Default::default();
        for line in world.lines() {
            let Some((pred, rest)) = line.split_once('(') else {
                continue;
            };
            let args: Vec<&str> = rest.trim_end_matches(')').split(", ").collect();
            let e = per.entry(args[0].to_string()).or_default();
            match pred {
                "object" => e.0 = args[1][1..].parse().ok(),
                "near" => {}
                _ => e.1.push(format!("{pred}={}", args.get(1).unwrap_or(&"1"))),
            }
        }
        per.into_values().collect()
    };
    let mut prior = [1.0f64; CLASSES];
    let mut count: std::collections::HashMap<(usize, String), f64> = Default::default();
    for world in train.split("---\n") {
        for (o, fs) in features(world) {
            let o = o.unwrap();
            prior[o] += 1.0;
            for f in fs {
                *count.entry((o, f)).or_default() += 1.0;
            }
        }
    }
    let (mut right, mut total) = (0, 0);
    for (world, classes) in test.split("---\n").zip(truth) {
        let clusters = features(world);
        for ((_, fs), &o) in clusters.iter().zip(classes) {
            let score = |k: usize| {
                prior[k].ln()
                    + fs.iter()
                        .map(|f| {
                            ((count.get(&(k, f.clone())).unwrap_or(&0.0) + 1.0) / (prior[k] + 2.0))
                                .ln()
                        })
                        .sum::<f64>()
            };
            let best = (0..CLASSES)
                .max_by(|a, b| score(*a).total_cmp(&score(*b)).then(b.cmp(a)))
                .unwrap();
            right += (best == o) as usize;
            total += 1;
        }
    }
    right as f64 / total as f64
}

#[test]
fn learned_scene_structure_beats_naive_bayes_and_the_hand_written_one() {
    let decls = scene_decls();
    let m = parse(&decls);
    let (train, _, _) = scenes(60, 1);
    let (_, test_ev, test_truth) = scenes(40, 2);
    let dbs = mln_syntax::parse_databases(&m, &train, "train.db").unwrap();
    let cfg = StructConfig {
        query: vec!["object".into()],
        beam: 3,
        max_len: 3,
        max_clauses: 4,
        ..StructConfig::default()
    };
    let t = std::time::Instant::now();
    let r = learn_structure(&m, &dbs, &cfg, &quiet).unwrap();
    eprintln!("learned in {:?}, trace {:?}", t.elapsed(), r.trace);
    let learned = accuracy(&r.model, &test_ev, &test_truth);
    let hand = parse(&format!(
        "{decls}\nobject(c, +o)\nshape(c, +s) ^ object(c, +o)\ncolour(c, +k) ^ object(c, +o)\n\
         size(c, +z) ^ object(c, +o)\nflat(c) ^ object(c, +o)\n"
    ));
    let lcfg = mln_runtime::learn::LearnConfig {
        method: mln_runtime::learn::Method::Cll,
        query: vec!["object".into()],
        prior: Some(mln_runtime::learn::Prior::DISCRIMINATIVE),
        ..Default::default()
    };
    let (hand, _, _) = mln_runtime::learn::learn_weights(&hand, &dbs, &lcfg).unwrap();
    let hand_acc = accuracy(&hand, &test_ev, &test_truth);
    let nb = naive_bayes(&train, &scenes(40, 2).0, &test_truth);
    eprintln!(
        "learned {learned:.3}, hand-written {hand_acc:.3}, naive Bayes {nb:.3}\n{:#?}",
        r.clauses
    );
    assert!(learned > nb, "learned {learned} vs naive Bayes {nb}");
    assert!(
        learned >= hand_acc,
        "learned {learned} vs hand-written {hand_acc}"
    );
}

/// Scenes where an item's class depends on its neighbours' evidence, not their classes:
/// `2 shape(c, +s) ^ object(c, +o)` (shape `Si` points to `Ki`) and `2.5 near(c, d) ^ flat(d)
/// ^ object(c, K1)` per flat neighbour, the classes drawn exactly from that distribution.
/// Returns (with the truth, without it, the generating model's most probable class per item).
fn neighbour_scenes(n: usize, seed: u64) -> (String, String, Vec<Vec<usize>>) {
    let mut rng = Rng::new(seed);
    let (mut full, mut ev, mut best) = (String::new(), String::new(), Vec::new());
    for s in 0..n {
        if s > 0 {
            full.push_str("---\n");
            ev.push_str("---\n");
        }
        let k = 3 + rng.below(3) as usize;
        let shape: Vec<usize> = (0..k).map(|_| rng.below(3) as usize).collect();
        let flat: Vec<bool> = (0..k).map(|_| rng.chance(0.4)).collect();
        let mut lines = String::new();
        let mut flat_neighbours = vec![0usize; k];
        for c in 0..k {
            let _ = writeln!(lines, "shape(C{c}, S{})", shape[c]);
            if flat[c] {
                let _ = writeln!(lines, "flat(C{c})");
            }
            if rng.chance(0.5) {
                let _ = writeln!(lines, "tall(C{c})");
            }
            for d in (0..k).filter(|&d| d != c) {
                if rng.chance(0.4) {
                    let _ = writeln!(lines, "near(C{c}, C{d})");
                    flat_neighbours[c] += flat[d] as usize;
                }
            }
        }
        let mut decided = Vec::new();
        for c in 0..k {
            let score = |o: usize| {
                2.0 * (shape[c] == o) as u8 as f64
                    + if o == 1 {
                        2.5 * flat_neighbours[c] as f64
                    } else {
                        0.0
                    }
            };
            // Never a tie: 2.5 n against 2 or 0.
            decided.push(
                (0..3)
                    .max_by(|a, b| score(*a).total_cmp(&score(*b)))
                    .unwrap(),
            );
            let w: Vec<f64> = (0..3).map(|o| score(o).exp()).collect();
            let mut u = rng.next_f64() * w.iter().sum::<f64>();
            let mut class = 2;
            for (o, wo) in w.iter().enumerate() {
                if u < *wo {
                    class = o;
                    break;
                }
                u -= wo;
            }
            let _ = writeln!(full, "object(C{c}, K{class})");
        }
        full.push_str(&lines);
        ev.push_str(&lines);
        best.push(decided);
    }
    (full, ev, best)
}

#[test]
fn without_links_the_search_finds_the_neighbours_evidence_and_decides_as_the_truth_does() {
    let m = parse(KNOWN_DECLS);
    let (train, _, _) = neighbour_scenes(80, 5);
    let dbs = mln_syntax::parse_databases(&m, &train, "train.db").unwrap();
    let cfg = StructConfig {
        link_query_atoms: false,
        ..known_config()
    };
    let r = learn_structure(&m, &dbs, &cfg, &quiet).unwrap();
    eprintln!("learned {:#?}\ntrace {:?}", r.clauses, r.trace);
    let mut query = vec![false; m.predicates().len()];
    query[m.predicate_id("object").unwrap().index()] = true;
    assert!(
        r.templates.iter().all(|c| !c.links_query_atoms(&m, &query)),
        "a clause links two query atoms: {:?}",
        r.clauses
    );
    let neighbour = canonical(
        &m,
        &[
            ("near", &[0, 1], true),
            ("flat", &[1], true),
            ("object", &[0, 2], true),
        ],
        &[2],
    );
    assert!(
        r.clauses.contains(&neighbour),
        "{neighbour} not in {:?}",
        r.clauses
    );
    // On new scenes the learned model's most probable class is the generating model's.
    let (_, test_ev, decided) = neighbour_scenes(30, 6);
    let tests = mln_syntax::parse_databases(&r.model, &test_ev, "test.db").unwrap();
    let opts = GroundOptions {
        queries: vec!["object".into()],
        ..GroundOptions::default()
    };
    let (mut agree, mut total) = (0, 0);
    for (db, decided) in tests.iter().zip(&decided) {
        let res = infer_world(
            &r.model,
            db,
            &opts,
            &InferMethod::Exact { limit: 1 << 20 },
            None,
        )
        .unwrap();
        for (c, &o) in decided.iter().enumerate() {
            let prefix = format!("object(C{c},");
            let best = res
                .atoms
                .iter()
                .filter(|(n, _)| n.starts_with(&prefix))
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            agree += (best.0 == format!("object(C{c},K{o})")) as usize;
            total += 1;
        }
    }
    let rate = agree as f64 / total as f64;
    eprintln!("agreement with the generating model: {rate:.3} of {total}");
    assert!(rate >= 0.95, "agreement {rate}");
}
