//! The evaluation loop with structure learning: on scenes whose class the evidence decides,
//! the learned structure must find the deciding predicate and classify every held-out item,
//! beside the given formulas and the baseline on the same folds, reproducibly.

use super::*;
use crate::rng::Rng;
use crate::structure::StructConfig;
use mln_syntax::Model;

const DECLS: &str = "kind = {A, B}\nP(item)\nQ(item)\nobject(item, kind!)\n";

/// `scenes` scenes of 2-4 items, classes drawn at random; `P` holds exactly of the `A`s,
/// `Q` is noise.
fn data(model: &Model, scenes: usize, seed: u64) -> Vec<Scene> {
    let mut rng = Rng::new(seed);
    (0..scenes)
        .map(|s| {
            let mut text = String::new();
            for i in 0..2 + rng.below(3) {
                let a = rng.chance(0.5);
                if a {
                    text.push_str(&format!("P(I{i})\n"));
                }
                if rng.chance(0.5) {
                    text.push_str(&format!("Q(I{i})\n"));
                }
                text.push_str(&format!("object(I{i}, {})\n", if a { "A" } else { "B" }));
            }
            let db = mln_syntax::parse_databases(model, &text, "s.db")
                .unwrap()
                .remove(0);
            Scene {
                name: format!("s{s}"),
                db,
            }
        })
        .collect()
}

#[test]
fn learned_structure_finds_the_deciding_predicate_beside_the_given_one() {
    // The given structure only has the noise predicate.
    let text = format!("{DECLS}0 Q(x) ^ object(x, +k)\n");
    let model = mln_syntax::parse_model(&text, "m.mln", &Default::default()).unwrap();
    for seed in [1, 2] {
        let scenes = data(&model, 8, seed);
        let cfg = EvalConfig {
            query: "object".into(),
            split: Split::KFold(4),
            seed,
            baseline: true,
            structure: Some(StructConfig {
                beam: 1,
                max_len: 2,
                max_clauses: 2,
                ..StructConfig::default()
            }),
            compare_given: true,
            ..EvalConfig::default()
        };
        let r = evaluate(&model, &scenes, &cfg, |_| {}).unwrap();
        let names: Vec<&str> = r.systems.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(names, [GIVEN, LEARNED, NAIVE_BAYES]);
        let learned = &r.systems[1];
        for f in &learned.folds {
            assert_eq!(f.accuracy(), Some(1.0), "seed {seed}: {:?}", r.learned);
        }
        assert_eq!(r.learned.len(), 4, "one structure per fold");
        for l in &r.learned {
            assert!(l.clauses.iter().any(|c| c.contains("P(")), "{l:?}");
            assert!(!l.timed_out);
        }
        // Every item is counted once per system.
        let items: u64 = scenes
            .iter()
            .map(|s| {
                s.db.true_atoms
                    .iter()
                    .filter(|a| a.predicate == model.predicate_id("object").unwrap())
                    .count() as u64
            })
            .sum();
        for s in &r.systems {
            assert_eq!(s.total().total(), items, "{}", s.name);
        }
        assert_eq!(
            r,
            evaluate(&model, &scenes, &cfg, |_| {}).unwrap(),
            "same seed, same report"
        );
        let md = render::markdown(&r);
        assert!(md.contains("| MLN learned |") && md.contains("## Learned structure per fold"));
    }
}

#[test]
fn without_given_formulas_only_the_learned_structure_is_evaluated() {
    let model = mln_syntax::parse_model(DECLS, "m.mln", &Default::default()).unwrap();
    let scenes = data(&model, 6, 3);
    let cfg = EvalConfig {
        query: "object".into(),
        split: Split::KFold(3),
        structure: Some(StructConfig {
            beam: 1,
            max_len: 2,
            max_clauses: 1,
            ..StructConfig::default()
        }),
        ..EvalConfig::default()
    };
    let r = evaluate(&model, &scenes, &cfg, |_| {}).unwrap();
    let names: Vec<&str> = r.systems.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, [LEARNED]);
    // The ablation reaches the learner: without `P` nothing decides the class.
    let cfg = EvalConfig {
        without: vec!["P".into()],
        ..cfg
    };
    let r = evaluate(&model, &scenes, &cfg, |_| {}).unwrap();
    for l in &r.learned {
        assert!(l.clauses.iter().all(|c| !c.contains("P(")), "{l:?}");
    }
}
