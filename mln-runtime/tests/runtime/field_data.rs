//! The structure learner on data sets in the shape of real ones from the field (domains left
//! to the data, evidence with constant arguments, a text domain of hundreds of constants),
//! against two oracles: the generating model (its Bayes-optimal accuracy on the same held-out
//! scenes) and the learner's own seed (every per-constant unit template, weights learned).

use mln_runtime::eval::{EvalConfig, Report, Scene, Split, evaluate};
use mln_runtime::learn::field_data::{FieldData, FieldSpec};
use mln_runtime::structure::{StructConfig, StructResult, learn_structure};
use mln_syntax::{Model, parse_databases, parse_model};

fn scenes(model: &Model, data: &FieldData) -> Vec<Scene> {
    parse_databases(model, &data.databases(), "scenes.db")
        .unwrap()
        .into_iter()
        .enumerate()
        .map(|(i, db)| Scene {
            name: format!("scenes#{}", i + 1),
            db,
        })
        .collect()
}

fn cross_validate(model: &Model, scenes: &[Scene], structure: bool) -> Report {
    cross_validate_with(model, scenes, 5, structure.then(StructConfig::default))
}

fn cross_validate_with(
    model: &Model,
    scenes: &[Scene],
    folds: usize,
    structure: Option<StructConfig>,
) -> Report {
    let cfg = EvalConfig {
        query: "object".into(),
        split: Split::KFold(folds),
        structure,
        ..EvalConfig::default()
    };
    evaluate(model, scenes, &cfg, |_| {}).unwrap()
}

/// The structure learned from all the scenes of `data` (its domains left to the data), with
/// the settings used.
fn learn_on_all(data: &FieldData) -> (StructConfig, StructResult) {
    let decls = parse_model(&data.declarations(&[]), "decls.mln", &Default::default()).unwrap();
    let dbs = parse_databases(&decls, &data.databases(), "scenes.db").unwrap();
    let cfg = StructConfig {
        query: vec!["object".into()],
        ..StructConfig::default()
    };
    let r = learn_structure(&decls, &dbs, &cfg, &|_| {}).unwrap();
    (cfg, r)
}

/// Whether a learned clause links two items' classes.
fn links(clause: &str) -> bool {
    clause.matches("object(").count() >= 2
}

#[test]
fn learned_structure_recovers_the_generating_templates_and_nears_its_accuracy() {
    let spec = FieldSpec {
        scenes: 150,
        seed: 3,
        ..FieldSpec::default()
    };
    let data = FieldData::generate(&spec);
    let decls = parse_model(&data.declarations(&[]), "decls.mln", &Default::default()).unwrap();
    let scenes = scenes(&decls, &data);
    let learned = cross_validate(&decls, &scenes, true);
    // Every evidence predicate that the generator made depend on the class is found as its
    // per-constant template, in every fold, though no domain is declared.
    for (k, fold) in learned.learned.iter().enumerate() {
        for p in ["shape", "color", "size", "linemod", "goggles_Text", "scene"] {
            let found = fold.clauses.iter().any(|c| {
                c.starts_with(&format!("{p}(")) && c.matches(" ^ ").count() == 1 && {
                    let lit = c.split(" ^ ").next().unwrap();
                    lit.contains('+')
                }
            });
            assert!(
                found,
                "fold {k}: no `{p}(.., +v) ^ object` in {:?}",
                fold.clauses
            );
        }
    }
    let accuracy = learned.systems[0].total().accuracy().unwrap();
    // Every scene is tested once: the generating model's accuracy on the same scenes.
    let all: Vec<usize> = (0..spec.scenes).collect();
    let optimal = data.optimal_accuracy(&all);
    assert!(
        accuracy > optimal - 0.1,
        "learned {accuracy:.3}, the generating model {optimal:.3}"
    );
    // The search never ends below its own seed: every unit template, weights learned on the
    // same folds.
    let mut units = data.declarations(&[]);
    for p in ["shape", "color", "size", "linemod", "goggles_Text"] {
        units.push_str(&format!("0 {p}(c, +v) ^ object(c, +o)\n"));
    }
    units.push_str("0 object(c, +o)\n0 scene(+s) ^ object(c, +o)\n");
    let units = parse_model(&units, "units.mln", &Default::default()).unwrap();
    let seed = cross_validate(&units, &scenes, false);
    let seed_accuracy = seed.systems[0].total().accuracy().unwrap();
    assert!(
        accuracy > seed_accuracy - 0.02,
        "learned {accuracy:.3}, every unit template {seed_accuracy:.3}"
    );
}

#[test]
fn a_large_text_domain_is_expanded_over_its_frequent_constants_only() {
    let spec = FieldSpec {
        scenes: 120,
        noise_texts: 400,
        seed: 5,
        ..FieldSpec::default()
    };
    let data = FieldData::generate(&spec);
    let (cfg, r) = learn_on_all(&data);
    let text = mln_syntax::print_model(&r.model);
    // The texts the learned formulas name, and in how many scenes each was read.
    let worlds_with = |t: &str| {
        data.databases()
            .split("---\n")
            .filter(|w| w.contains("goggles_Text(") && w.contains(&format!(", {t})")))
            .count()
    };
    let named: Vec<String> = text
        .lines()
        .filter_map(|l| l.split("goggles_Text(c0, ").nth(1))
        .map(|rest| {
            rest.split(')')
                .next()
                .unwrap()
                .trim_matches('"')
                .to_string()
        })
        .collect();
    assert!(!named.is_empty(), "no text template learned:\n{text}");
    let distinct: std::collections::BTreeSet<&String> = named.iter().collect();
    assert!(distinct.len() <= cfg.max_plus_domain, "{distinct:?}");
    for t in distinct {
        assert!(
            worlds_with(t) >= 2,
            "`{t}` is read in fewer than two scenes"
        );
    }
}

#[test]
fn linked_clauses_pay_where_the_other_items_tell_the_scene() {
    // The scene kind is hidden and picks its classes strongly: only the other items' classes
    // tell it, and they are worth several points to the Bayes-optimal classifier.
    let spec = FieldSpec {
        scenes: 100,
        observe_scene: false,
        kind_focus: 0.9,
        seed: 11,
        ..FieldSpec::default()
    };
    let data = FieldData::generate(&spec);
    let all: Vec<usize> = (0..spec.scenes).collect();
    let (optimal, alone) = (
        data.optimal_accuracy(&all),
        data.optimal_alone_accuracy(&all),
    );
    assert!(
        optimal > alone + 0.04,
        "context worth {optimal:.3} - {alone:.3}"
    );
    let decls = parse_model(&data.declarations(&[]), "decls.mln", &Default::default()).unwrap();
    let scenes = scenes(&decls, &data);
    let run = |link_query_atoms: bool| {
        let cfg = StructConfig {
            link_query_atoms,
            ..StructConfig::default()
        };
        cross_validate_with(&decls, &scenes, 4, Some(cfg))
    };
    let (linked, unlinked) = (run(true), run(false));
    let accuracy = |r: &Report| r.systems[0].total().accuracy().unwrap();
    let kept = linked
        .learned
        .iter()
        .filter(|f| f.clauses.iter().any(|c| links(c)))
        .count();
    assert!(kept >= 3, "a linked clause in {kept} of 4 folds");
    assert!(
        accuracy(&linked) > accuracy(&unlinked) + 0.02,
        "linked {:.3}, unlinked {:.3} (Bayes-optimal {optimal:.3}, each item alone {alone:.3})",
        accuracy(&linked),
        accuracy(&unlinked)
    );
}

#[test]
fn no_linked_clause_is_kept_where_the_items_are_independent() {
    // One kind of scene: the items are drawn independently (the other items are worth
    // exactly nothing, see `FieldData::optimal_alone`), so a link can only fit noise.
    let spec = FieldSpec {
        scenes: 90,
        scene_kinds: 1,
        observe_scene: false,
        seed: 12,
        ..FieldSpec::default()
    };
    let data = FieldData::generate(&spec);
    let (_, r) = learn_on_all(&data);
    let linked: Vec<&String> = r.clauses.iter().filter(|c| links(c)).collect();
    assert!(linked.is_empty(), "kept {linked:?}; notes {:?}", r.notes);
}
