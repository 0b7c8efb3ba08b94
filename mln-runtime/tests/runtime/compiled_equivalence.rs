//! One set of models, two engines, one assertion: the sampler that `mln!` generates against
//! the interpreted runtime (grounding + Gibbs) and exact enumeration, on the shared examples.

use crate::common;

use mln_runtime::ground::{GroundOptions, ground};
use mln_runtime::syntax::{ParseOptions, load_databases, parse_model};
use mln_runtime::{GibbsConfig, exact, gibbs};

mln_runtime::mln!(mod smokers = "../../shared/data/mln-examples/smokers/mlns/wts.pybpll.smoking-train-smoking.mln",
    query = [Smokes, Cancer]);
mln_runtime::mln!(mod tweety_conj = "../../shared/data/mln-examples/tweety/mlns/tweety-conj.mln",
    query = [flies, penguin, bird]);
mln_runtime::mln!(mod tweety_kreator = "../../shared/data/mln-examples/tweety/mlns/tweety-kreator.mln",
    query = [flies, penguin]);
mln_runtime::mln!(mod tweety_noisyor = "../../shared/data/mln-examples/tweety/mlns/tweety-noisyor.mln",
    query = [flies, flyingBird, flyingPenguin, penguin]);
mln_runtime::mln!(mod vegetarians = "../../shared/data/mln-examples/vegetarians/mlns/vegetarian-motivation.mln",
    query = [vegetarian, vegetarianDish, orders, female, friends]);

const EX: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../shared/data/mln-examples/"
);

fn cfg(seed: u64) -> GibbsConfig {
    GibbsConfig {
        samples: 20_000,
        burn_in: 500,
        chains: 4,
        seed,
        ..Default::default()
    }
}

/// Generated Gibbs, interpreted Gibbs and exact marginals of every query atom agree.
macro_rules! equivalent {
    ($m:ident, $db:expr, [$($q:expr),*], $tol:expr) => {{
        let model = parse_model($m::SOURCE, "model.mln", &ParseOptions::default()).unwrap();
        let dbs = load_databases(&model, format!("{EX}{}", $db)).unwrap();
        for (w, db) in dbs.iter().enumerate() {
            let ev = $m::Evidence::from_database(&model, db).unwrap();
            let opts = GroundOptions { queries: vec![$($q.to_string()),*], ..Default::default() };
            let grounding = ground(&model, db, &opts).unwrap();
            let net = &grounding.network;
            let oracle = exact(net, 1 << 22).unwrap().marginals.probs;
            let interp = gibbs(net, &cfg(11)).unwrap().probs;
            let compiled = $m::Model::new().gibbs(&ev, &cfg(11));
            let mut worst: (f64, String) = (0.0, String::new());
            for a in 0..net.n_atoms() {
                let name = grounding.atom_name(a as u32).to_string();
                let (pred, args) = common::split_atom(&name);
                let got = compiled.by_name(pred, &args).unwrap_or_else(|| panic!("no atom {name}"));
                assert!(
                    (got - oracle[a]).abs() < $tol && (interp[a] - oracle[a]).abs() < $tol,
                    "{} world {w} {name}: exact {:.4} interpreted {:.4} generated {:.4}",
                    stringify!($m), oracle[a], interp[a], got
                );
                let e = (got - oracle[a]).abs();
                if e > worst.0 { worst = (e, name); }
            }
            // Query atoms fixed by evidence are reported as evidence.
            for (atom, v) in &grounding.query_evidence {
                let p = &model.predicate(atom.predicate).name;
                let args: Vec<&str> = atom.args.iter().zip(&model.predicate(atom.predicate).args)
                    .map(|(c, d)| db.domain(*d).constant_name(*c)).collect();
                assert_eq!(compiled.by_name(p, &args), Some(*v as u8 as f64));
            }
            eprintln!("{} world {w}: {} atoms, worst |generated - exact| = {:.4} at {}",
                stringify!($m), net.n_atoms(), worst.0, worst.1);
        }
    }};
}

#[test]
fn smokers() {
    equivalent!(
        smokers,
        "smokers/dbs/smoking-test.db",
        ["Smokes", "Cancer"],
        0.03
    );
}

#[test]
fn tweety() {
    equivalent!(
        tweety_conj,
        "tweety/dbs/query1.db",
        ["flies", "penguin", "bird"],
        0.03
    );
    equivalent!(
        tweety_conj,
        "tweety/dbs/query2.db",
        ["flies", "penguin", "bird"],
        0.03
    );
    equivalent!(
        tweety_kreator,
        "tweety/dbs/query1.db",
        ["flies", "penguin"],
        0.03
    );
    equivalent!(
        tweety_noisyor,
        "tweety/dbs/query2.db",
        ["flies", "flyingBird", "flyingPenguin", "penguin"],
        0.03
    );
}

#[test]
fn vegetarians() {
    equivalent!(
        vegetarians,
        "vegetarians/dbs/vegetarian-2-2.db",
        [
            "vegetarian",
            "vegetarianDish",
            "orders",
            "female",
            "friends"
        ],
        0.03
    );
    equivalent!(
        vegetarians,
        "vegetarians/dbs/vegetarian-2-2-orders-vegdish.db",
        [
            "vegetarian",
            "vegetarianDish",
            "orders",
            "female",
            "friends"
        ],
        0.03
    );
}

/// Same seed, same marginals, bit for bit; another seed, other samples.
#[test]
fn same_seed_same_bits() {
    let model = parse_model(smokers::SOURCE, "model.mln", &ParseOptions::default()).unwrap();
    let db = &load_databases(&model, format!("{EX}smokers/dbs/smoking-test.db")).unwrap()[0];
    let ev = smokers::Evidence::from_database(&model, db).unwrap();
    let c = GibbsConfig {
        samples: 2_000,
        ..cfg(5)
    };
    let a = smokers::Model::new().gibbs(&ev, &c);
    let b = smokers::Model::new().gibbs(&ev, &c);
    let bits = |m: &smokers::Marginals| {
        m.raw()
            .probs
            .iter()
            .map(|p| p.to_bits())
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&a), bits(&b));
    // On any number of threads (whichever thread runs a chain, or runs it twice), and through
    // the batched schedule (a time limit it does not reach): the same bits.
    for threads in [1, 3] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let m = pool.install(|| smokers::Model::new().gibbs(&ev, &c));
        assert_eq!(bits(&m), bits(&a), "{threads} threads");
    }
    let limited = GibbsConfig {
        max_seconds: Some(1e6),
        ..c.clone()
    };
    assert_eq!(bits(&smokers::Model::new().gibbs(&ev, &limited)), bits(&a));
    let other = smokers::Model::new().gibbs(&ev, &GibbsConfig { seed: 6, ..c });
    assert_ne!(bits(&a), bits(&other));
}

// Formula families (same shape, other constants and weights) compiled once over a table, and
// a 3-value block: evidence built with the typed API.
mln_runtime::mln!(mod objects {
    object = {Fork, Knife, Plate}
    shape = {Long, Flat}
    object(cluster, object!)
    shape(cluster, shape)
    isNextTo(cluster, cluster)
    0.3 object(c, Fork)
    -0.2 object(c, Knife)
    1.5 shape(c, Long) ^ object(c, Fork)
    1.2 shape(c, Long) ^ object(c, Knife)
    2.0 shape(c, Flat) ^ object(c, Plate)
    0.8 isNextTo(c, d) ^ object(c, Plate) ^ object(d, Fork)
    0.6 isNextTo(c, d) ^ object(c, Fork) ^ object(d, Knife)
    1.0 isNextTo(c, d) ^ object(c, o) ^ object(d, o)
}, query = [object]);

#[test]
fn families_and_blocks() {
    use objects::{Evidence, IsNextTo, Object, Shape, ShapeAtom};
    let mut ev = Evidence::new();
    let (a, b, c) = (ev.cluster("A"), ev.cluster("B"), ev.cluster("C"));
    ev.assert(ShapeAtom(a, Shape::Long));
    ev.assert(ShapeAtom(b, Shape::Flat));
    for (x, y) in [(a, b), (b, c)] {
        ev.assert(IsNextTo(x, y)).assert(IsNextTo(y, x));
    }
    ev.deny(objects::ObjectAtom(c, Object::Plate));
    let model = parse_model(objects::SOURCE, "objects.mln", &ParseOptions::default()).unwrap();
    let db = ev.to_database(&model).unwrap();
    let opts = GroundOptions {
        queries: vec!["object".into()],
        ..Default::default()
    };
    let grounding = ground(&model, &db, &opts).unwrap();
    let oracle = exact(&grounding.network, 1 << 22).unwrap().marginals.probs;
    let m = objects::Model::new().gibbs(&ev, &cfg(4));
    for (i, x) in [a, b, c].into_iter().enumerate() {
        let d = m.object(x);
        let total: f64 = d.iter().map(|(_, p)| p).sum();
        assert!((total - 1.0).abs() < 1e-9);
        for o in Object::ALL {
            let name = format!("object({},{})", ["A", "B", "C"][i], o);
            let want = (0..grounding.network.n_atoms())
                .find(|&k| grounding.atom_name(k as u32) == name)
                .map(|k| oracle[k])
                .unwrap_or(0.0);
            assert!(
                (d.prob(o) - want).abs() < 0.03,
                "{name}: exact {want:.4} generated {:.4}",
                d.prob(o)
            );
        }
    }
    assert_eq!(m.object(c).prob(Object::Plate), 0.0);
    let (best, p) = m.object(b).argmax();
    assert!(Object::ALL.iter().all(|&o| m.object(b).prob(o) <= p));
    assert_eq!(m.object(b).prob(best), p);
    // The MAP world is exact enumeration's most probable state.
    let best_state = exact(&grounding.network, 1 << 22).unwrap().map.values;
    let world = objects::Model::new().map(&ev);
    for (k, v) in best_state.iter().enumerate() {
        let name = grounding.atom_name(k as u32).to_string();
        let (_, args) = name.split_once('(').unwrap();
        let (cl, o) = args.trim_end_matches(')').split_once(',').unwrap();
        let x = [a, b, c][["A", "B", "C"].iter().position(|n| *n == cl).unwrap()];
        if *v {
            assert_eq!(
                world.object(x),
                o.parse::<Object>().unwrap(),
                "MAP differs at {name}"
            );
        }
        // By names, the same world: every atom, true and false.
        let (pred, args) = common::split_atom(&name);
        assert_eq!(world.by_name(pred, &args), Some(*v), "{name}");
    }
    assert_eq!(world.by_name("object", &["A"]), None);
    assert_eq!(world.by_name("object", &["Nobody", "Fork"]), None);
    assert_eq!(world.by_name("shape", &["A", "Long"]), Some(true));
    assert_eq!("Knife".parse::<Object>(), Ok(Object::Knife));
    assert_eq!(Object::Fork.to_string(), "Fork");
}

/// Asserts that the generated marginal of every atom of `grounding` (by name) is within 0.03
/// of exact enumeration; returns the exact marginals and the largest difference.
fn assert_exact(
    grounding: &mln_runtime::ground::Grounding,
    generated: impl Fn(&str, &[&str]) -> Option<f64>,
) -> (Vec<f64>, f64) {
    let oracle = exact(&grounding.network, 1 << 22).unwrap().marginals.probs;
    let mut worst = 0.0f64;
    for (a, want) in oracle.iter().enumerate() {
        let name = grounding.atom_name(a as u32).to_string();
        let (pred, args) = common::split_atom(&name);
        let got = generated(pred, &args).unwrap_or_else(|| panic!("no atom {name}"));
        assert!(
            (got - want).abs() < 0.03,
            "{name}: exact {want:.4} generated {got:.4}"
        );
        worst = worst.max((got - want).abs());
    }
    (oracle, worst)
}

// Every path of the generated update in one model: linear neighbours of a single atom (same
// and other predicates, asymmetric pairs, a `!` partner read bit by bit), pair tables between
// blocks (a family with per-member weights, and a block shortened by evidence), log-odds
// groups of block atoms whose neighbour is a single atom, generic groundings (three unknown
// atoms, an `EXIST`), and a hard formula tying atoms into clusters.
mln_runtime::mln!(mod mixed {
    kind = {A, B, C}
    label(item, kind!)
    flag(item)
    hot(item)
    near(item, item)
    0.4 flag(x)
    -0.3 hot(x)
    0.9 near(x, y) ^ flag(x) => flag(y)
    0.7 near(x, y) ^ flag(x) ^ flag(y) => hot(x)
    1.1 label(x, A) => flag(x)
    0.6 flag(x) ^ label(x, B)
    -0.4 flag(x) ^ label(x, C)
    0.8 near(x, y) ^ label(x, A) ^ label(y, A)
    0.5 near(x, y) ^ label(x, B) ^ label(y, C)
    -0.6 near(x, y) ^ label(x, C) ^ label(y, C)
    -0.5 label(x, B) ^ hot(x)
    0.6 (EXIST y (near(x, y) ^ hot(y))) => flag(x)
    flag(x) ^ hot(x) => !label(x, C).
}, query = [label, flag, hot]);

#[test]
fn linear_pair_and_generic_paths_agree_with_exact() {
    use mixed::{Evidence, Flag, Hot, Kind, Label, Near};
    let mut ev = Evidence::new();
    let it: Vec<mixed::Item> = (0..4).map(|i| ev.item(&format!("I{i}"))).collect();
    for (x, y) in [(0, 1), (1, 2), (2, 0), (1, 0), (3, 2)] {
        ev.assert(Near(it[x], it[y]));
    }
    ev.assert(Flag(it[3]));
    ev.deny(Hot(it[0]));
    ev.deny(Label(it[2], Kind::B));
    let model = parse_model(mixed::SOURCE, "mixed.mln", &ParseOptions::default()).unwrap();
    let db = ev.to_database(&model).unwrap();
    let opts = GroundOptions {
        queries: vec!["label".into(), "flag".into(), "hot".into()],
        ..Default::default()
    };
    let grounding = ground(&model, &db, &opts).unwrap();
    let compiled = mixed::Model::new().gibbs(&ev, &cfg(21));
    let (oracle, worst) = assert_exact(&grounding, |p, a| compiled.by_name(p, a));
    // The oracle is not trivial: some marginals are far from 1/2 and from each other.
    let spread = oracle.iter().fold(0.0f64, |m, p| m.max((p - 0.5).abs()));
    assert!(spread > 0.2, "{oracle:?}");
    eprintln!(
        "mixed: {} atoms, worst |generated - exact| = {worst:.4}",
        oracle.len()
    );
}

// Single atoms whose neighbours come many from one partner and one from each other partner
// (the sweep's `fastc` rows), beside the other classes: `Smokes` reads its friends' `Smokes`
// and its own `Cancer` and `Stress`; `Stress` its friends' `Stress` (the second partner) and
// its own `Smokes`; `Cancer` only its own `Smokes`.
mln_runtime::mln!(mod stressed {
    Friends(person, person)
    Smokes(person)
    Cancer(person)
    Stress(person)
    0.65 Smokes(x) => Cancer(x)
    1.2 Friends(x, y) => (Smokes(x) <=> Smokes(y))
    -0.8 Stress(x) ^ Smokes(x)
    0.9 Friends(x, y) ^ Stress(x) => Stress(y)
    0.3 Cancer(x)
}, query = [Smokes, Cancer, Stress]);

/// The interpreter's grounding of `stressed` on `ev`, every predicate queried: what
/// [`assert_exact`] enumerates.
fn stressed_grounding(ev: &stressed::Evidence) -> mln_runtime::ground::Grounding {
    let model = parse_model(stressed::SOURCE, "stressed.mln", &ParseOptions::default()).unwrap();
    let db = ev.to_database(&model).unwrap();
    let opts = GroundOptions {
        queries: vec!["Smokes".into(), "Cancer".into(), "Stress".into()],
        ..Default::default()
    };
    ground(&model, &db, &opts).unwrap()
}

/// Random evidence and friendships on six people around a planted core, against exact
/// enumeration. The core puts rows in every shape of the class: `Smokes(P0)` (two friends
/// both ways: one group of two, `Cancer` and `Stress` single), `Smokes(P3)` (`Cancer(P3)` is
/// evidence: no `Cancer` neighbour), `Stress(P3)` (two friends one way: many from the second
/// partner, `Smokes` single from the first). Friendships one way and both ways give other
/// atoms two groups per partner (the CSR and generic classes).
#[test]
fn many_from_one_partner_single_from_the_others_agree_with_exact() {
    use stressed::{Cancer, Evidence, Friends, Smokes, Stress};
    for seed in 0..4u64 {
        let mut rng = mln_runtime::Rng::new(seed);
        let mut ev = Evidence::new();
        let p: Vec<stressed::Person> = (0..6).map(|i| ev.person(&format!("P{i}"))).collect();
        for (x, y) in [(0, 1), (1, 0), (0, 2), (2, 0), (3, 4), (3, 1)] {
            ev.assert(Friends(p[x], p[y]));
        }
        ev.assert(Cancer(p[3]));
        // Random friendships and evidence away from the planted rows.
        let free = [1, 2, 4, 5];
        for &x in &free {
            for &y in &free {
                if x != y && rng.chance(0.3) {
                    ev.assert(Friends(p[x], p[y]));
                }
            }
        }
        for &x in &[4, 5] {
            match rng.below(4) {
                0 => {
                    ev.assert(Smokes(p[x]));
                }
                1 => {
                    ev.deny(Stress(p[x]));
                }
                2 => {
                    ev.deny(Cancer(p[x]));
                }
                _ => {}
            }
        }
        let grounding = stressed_grounding(&ev);
        let compiled = stressed::Model::new().gibbs(&ev, &cfg(31 + seed));
        let (oracle, worst) = assert_exact(&grounding, |p, a| compiled.by_name(p, a));
        assert!(oracle.len() >= 14, "{} atoms", oracle.len());
        let spread = oracle.iter().fold(0.0f64, |m, p| m.max((p - 0.5).abs()));
        assert!(spread > 0.1, "{oracle:?}");
        eprintln!(
            "stressed seed {seed}: {} atoms, worst |generated - exact| = {worst:.4}",
            oracle.len()
        );
    }
}

/// A hub with 16 friends (one way: one group), the sweep's last unrolled run, and with 17,
/// more than the unrolled runs take: its row is drawn by the loop of any degree. The friends'
/// `Cancer` and `Stress` are evidence, so the query is the `Smokes` atoms and the hub's
/// `Cancer` and `Stress`; the evidence pulls most friends away from smoking more strongly
/// than the hub pulls them towards it, so that the hub does not hold a mode of its own (the
/// chains mix).
#[test]
fn a_hub_of_more_neighbours_than_the_unrolled_runs_agrees_with_exact() {
    use stressed::{Cancer, Evidence, Friends, Stress};
    for friends in [16, 17] {
        let mut ev = Evidence::new();
        let hub = ev.person("H");
        for i in 0..friends {
            let f = ev.person(&format!("F{i}"));
            ev.assert(Friends(hub, f)).deny(Cancer(f));
            if i % 4 == 0 {
                ev.deny(Stress(f));
            } else {
                ev.assert(Stress(f));
            }
        }
        let grounding = stressed_grounding(&ev);
        let compiled = stressed::Model::new().gibbs(&ev, &cfg(41));
        let (oracle, worst) = assert_exact(&grounding, |p, a| compiled.by_name(p, a));
        assert_eq!(oracle.len(), friends + 3);
        eprintln!("stressed hub of {friends}: worst |generated - exact| = {worst:.4}");
    }
}

// Two `!` predicates: pair tables between blocks of different predicates (the same cluster and
// neighbours), next to a single atom that reads both.
mln_runtime::mln!(mod two_blocks {
    object = {Cup, Plate, Fork}
    spot = {Table, Shelf}
    object(item, object!)
    place(item, spot!)
    near(item, item)
    moved(item)
    0.7 object(x, Cup) ^ place(x, Shelf)
    -0.4 object(x, Plate) ^ place(x, Shelf)
    0.9 near(x, y) ^ place(x, Table) ^ object(y, Fork)
    0.5 near(x, y) ^ place(x, s) ^ place(y, s)
    1.2 moved(x) => place(x, Shelf)
    -0.3 moved(x)
}, query = [object, place, moved]);

#[test]
fn pair_tables_between_two_block_predicates_agree_with_exact() {
    use two_blocks::{Evidence, Near, Object, ObjectAtom};
    let mut ev = Evidence::new();
    let it: Vec<two_blocks::Item> = (0..3).map(|i| ev.item(&format!("I{i}"))).collect();
    for (x, y) in [(0, 1), (1, 2), (2, 1)] {
        ev.assert(Near(it[x], it[y]));
    }
    ev.deny(ObjectAtom(it[1], Object::Cup));
    let model = parse_model(
        two_blocks::SOURCE,
        "two_blocks.mln",
        &ParseOptions::default(),
    )
    .unwrap();
    let db = ev.to_database(&model).unwrap();
    let opts = GroundOptions {
        queries: vec!["object".into(), "place".into(), "moved".into()],
        ..Default::default()
    };
    let grounding = ground(&model, &db, &opts).unwrap();
    let compiled = two_blocks::Model::new().gibbs(&ev, &cfg(5));
    assert_exact(&grounding, |p, a| compiled.by_name(p, a));
}

mln_runtime::mln!(mod closed_block {
    object = {Fork, Knife}
    object(cluster, object!)
    long(cluster)
    grasp(cluster)
    1.0 long(c) ^ object(c, Knife) => grasp(c)
}, query = [grasp]);

#[test]
fn a_closed_world_block_without_a_value_is_a_prepare_error() {
    use closed_block::{Evidence, Long, Object, ObjectAtom};
    let mut ev = Evidence::new();
    let (c1, c2) = (ev.cluster("C1"), ev.cluster("C2"));
    ev.assert(ObjectAtom(c1, Object::Fork))
        .assert(Long(c1))
        .assert(Long(c2));
    let model = closed_block::Model::new();
    let err = model.try_gibbs(&ev, &cfg(1)).err().expect("an error");
    assert_eq!(
        err,
        mln_runtime::compiled::PrepareError::ClosedBlockWithoutValue(
            "object(C2, ?)".into(),
            "object"
        )
    );
    ev.assert(ObjectAtom(c2, Object::Knife));
    let m = model.gibbs(&ev, &cfg(1));
    assert!(m.grasp(c2) > m.grasp(c1));
}

mln_runtime::mln!(mod unread_block {
    colour = {Red, Blue}
    colour(item, colour!)
    long(item)
    1.0 long(x)
}, query = [long]);

/// The interpreted grounding's refusal of `ev` (queries `queries`, `open` open world).
fn runtime_refusal(
    source: &str,
    db: &mln_runtime::syntax::Database,
    queries: &[&str],
    open: &[&str],
) -> String {
    let model = parse_model(source, "model.mln", &ParseOptions::default()).unwrap();
    let opts = GroundOptions {
        queries: queries.iter().map(|q| q.to_string()).collect(),
        open_world: open.iter().map(|q| q.to_string()).collect(),
        ..Default::default()
    };
    match ground(&model, db, &opts) {
        Ok(_) => panic!("the runtime grounds it"),
        Err(e) => e.to_string(),
    }
}

/// A `!` block whose every value the evidence gives false is refused by the generated model
/// as by the runtime, with the same message, whether the predicate is a query (open world),
/// closed world and read by a formula, or read by none; one value left open is the true one.
#[test]
fn a_block_given_all_false_is_refused_as_the_runtime_refuses_it() {
    use mln_runtime::compiled::PrepareError;
    let want = |block: &str| PrepareError::FalseBlock(block.into());

    // Query predicate (open world).
    use two_blocks::{Object, ObjectAtom};
    let mut ev = two_blocks::Evidence::new();
    let (i0, i1) = (ev.item("I0"), ev.item("I1"));
    ev.assert(ObjectAtom(i0, Object::Cup));
    ev.deny(ObjectAtom(i1, Object::Cup))
        .deny(ObjectAtom(i1, Object::Plate));
    let model = two_blocks::Model::new();
    // One value left: it is the true one.
    let m = model.gibbs(&ev, &cfg(3));
    assert_eq!(m.by_name("object", &["I1", "Fork"]), Some(1.0));
    ev.deny(ObjectAtom(i1, Object::Fork));
    let err = model.try_gibbs(&ev, &cfg(3)).err().expect("an error");
    assert_eq!(err, want("object(I1, ?)"));
    let parsed = parse_model(two_blocks::SOURCE, "m.mln", &ParseOptions::default()).unwrap();
    let db = ev.to_database(&parsed).unwrap();
    let queries = ["object", "place", "moved"];
    assert_eq!(
        runtime_refusal(two_blocks::SOURCE, &db, &queries, &[]),
        err.to_string()
    );

    // Closed world, read by a formula (the runtime under either world assumption).
    use closed_block::{Long, Object as O};
    let mut ev = closed_block::Evidence::new();
    let c1 = ev.cluster("C1");
    ev.assert(Long(c1))
        .deny(closed_block::ObjectAtom(c1, O::Fork))
        .deny(closed_block::ObjectAtom(c1, O::Knife));
    let err = closed_block::Model::new()
        .try_gibbs(&ev, &cfg(1))
        .err()
        .expect("an error");
    assert_eq!(err, want("object(C1, ?)"));
    let parsed = parse_model(closed_block::SOURCE, "m.mln", &ParseOptions::default()).unwrap();
    let db = ev.to_database(&parsed).unwrap();
    for open in [&[][..], &["object"][..]] {
        assert_eq!(
            runtime_refusal(closed_block::SOURCE, &db, &["grasp"], open),
            err.to_string()
        );
    }

    // Read by no formula.
    use unread_block::{Colour, ColourAtom};
    let mut ev = unread_block::Evidence::new();
    let it = ev.item("A");
    ev.deny(ColourAtom(it, Colour::Red))
        .deny(ColourAtom(it, Colour::Blue));
    let err = unread_block::Model::new()
        .try_gibbs(&ev, &cfg(1))
        .err()
        .expect("an error");
    assert_eq!(err, want("colour(A, ?)"));
    let parsed = parse_model(unread_block::SOURCE, "m.mln", &ParseOptions::default()).unwrap();
    let db = ev.to_database(&parsed).unwrap();
    assert_eq!(
        runtime_refusal(unread_block::SOURCE, &db, &["long"], &[]),
        err.to_string()
    );
}
