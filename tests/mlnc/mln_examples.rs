//! Every `.mln` and `.db` file under `../shared/data/mln-examples/` parses, checks and
//! round-trips through the printer, or is refused with a located error that names the reason.

use mln_syntax::{Model, ParseOptions, Semantics};
use std::path::{Path, PathBuf};

const EXAMPLES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data/mln-examples");

/// Files refused on purpose, with a phrase the (located) error must contain.
const REFUSED: &[(&str, &str)] = &[
    // pracmln's fuzzy predicates.
    (
        "taxonomies/mlns/senses_and_roles.mln",
        "unsupported construct `#fuzzy`",
    ),
    (
        "taxonomies/mlns/wts.learned.taxonomy.mln",
        "unsupported construct `#fuzzy`",
    ),
    // Probability constraints `P(F) = p`.
    (
        "vegetarians/mlns/vegetarian-motivation-probconstraints2.mln",
        "unsupported construct probability constraint",
    ),
    // The file uses `Seq` without declaring it (a genuine error in the file, see the README).
    ("hmm/mlns/hmm.mln", "undeclared predicate `Seq`"),
    // Soft evidence (`0.2 is_a(s1, coffee)`).
    (
        "taxonomies/dbs/evidence.db",
        "unsupported construct soft evidence",
    ),
    (
        "taxonomies/dbs/training.db",
        "unsupported construct soft evidence",
    ),
];

fn files(ext: &str) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![PathBuf::from(EXAMPLES)];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).expect("examples folder is readable") {
            let path = entry.expect("entry").path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == ext) {
                out.push(path);
            }
        }
    }
    out.sort();
    out
}

fn relative(path: &Path) -> String {
    path.strip_prefix(EXAMPLES)
        .expect("under the examples folder")
        .to_string_lossy()
        .replace('\\', "/")
}

fn refusal(path: &Path) -> Option<&'static str> {
    let rel = relative(path);
    REFUSED.iter().find(|(f, _)| *f == rel).map(|(_, why)| *why)
}

fn assert_located_refusal(path: &Path, err: &mln_syntax::Error, why: &str) {
    let text = err.to_string();
    assert!(
        text.contains(why),
        "{}: expected {why:?}, got:\n{text}",
        relative(path)
    );
    let d = &err.diagnostics[0];
    assert!(
        d.line > 0 && d.column > 0,
        "{}: error is not located: {text}",
        relative(path)
    );
    assert!(text.contains('^'), "{}: no caret: {text}", relative(path));
}

fn assert_round_trip(path: &Path, model: &Model) {
    let text = mln_syntax::print_model(model);
    let again = mln_syntax::parse_model(&text, "<printed>", &ParseOptions::default())
        .unwrap_or_else(|e| {
            panic!(
                "{}: printed model does not parse:\n{e}\n---\n{text}",
                relative(path)
            )
        });
    assert_eq!(
        model.without_spans(),
        again.without_spans(),
        "{}: printed model differs:\n{text}",
        relative(path)
    );
    assert_eq!(
        text,
        mln_syntax::print_model(&again),
        "{}: printer is not stable",
        relative(path)
    );
}

/// The model of an example folder that the `.db` files are checked against.
fn models_of(db: &Path) -> Vec<(PathBuf, Model)> {
    let folder = db
        .parent()
        .and_then(Path::parent)
        .expect("<example>/dbs/<file>.db");
    let mut out = Vec::new();
    for mln in files("mln").into_iter().filter(|m| m.starts_with(folder)) {
        if let Ok(model) = mln_syntax::load_model(&mln, &ParseOptions::default()) {
            out.push((mln, model));
        } else if relative(&mln).starts_with("taxonomies/") {
            // The taxonomy models are refused for `#fuzzy`; check their evidence against the
            // same model read as Boolean (the `#fuzzy` line removed).
            let text = std::fs::read_to_string(&mln)
                .expect("readable")
                .replace("#fuzzy", "");
            let model = mln_syntax::parse_model(
                &text,
                &mln.display().to_string(),
                &ParseOptions::default(),
            )
            .expect("the taxonomy model parses without `#fuzzy`");
            out.push((mln, model));
        }
    }
    out
}

#[test]
fn every_example_model_parses_checks_and_round_trips_or_is_refused() {
    let models = files("mln");
    assert!(models.len() >= 15, "found only {} .mln files", models.len());
    for path in models {
        let result = mln_syntax::load_model(&path, &ParseOptions::default());
        match (result, refusal(&path)) {
            (Ok(model), None) => {
                assert!(!model.predicates().is_empty(), "{}", relative(&path));
                for semantics in [Semantics::PerFormula, Semantics::AlchemyClauses] {
                    mln_syntax::clausal_form(&model, semantics)
                        .unwrap_or_else(|e| panic!("{}: {e}", relative(&path)));
                }
                assert_round_trip(&path, &model);
            }
            (Err(e), Some(why)) => assert_located_refusal(&path, &e, why),
            (Ok(_), Some(why)) => panic!("{}: expected a refusal ({why})", relative(&path)),
            (Err(e), None) => panic!("{}: unexpected error:\n{e}", relative(&path)),
        }
    }
}

#[test]
fn every_example_database_parses_checks_and_round_trips_or_is_refused() {
    let dbs = files("db");
    assert!(dbs.len() >= 30, "found only {} .db files", dbs.len());
    for path in dbs {
        let models = models_of(&path);
        assert!(
            !models.is_empty(),
            "{}: no model to check against",
            relative(&path)
        );
        for (mln, model) in &models {
            let context = format!("{} against {}", relative(&path), relative(mln));
            match (mln_syntax::load_databases(model, &path), refusal(&path)) {
                (Ok(worlds), None) => {
                    assert!(!worlds.is_empty(), "{context}");
                    let text = mln_syntax::print_databases(model, &worlds);
                    let again = mln_syntax::parse_databases(model, &text, "<printed>")
                        .unwrap_or_else(|e| panic!("{context}: printed db does not parse:\n{e}"));
                    let strip = |ws: &[mln_syntax::Database]| {
                        ws.iter().map(|w| w.without_span()).collect::<Vec<_>>()
                    };
                    assert_eq!(strip(&worlds), strip(&again), "{context}:\n{text}");
                }
                (Err(e), Some(why)) => assert_located_refusal(&path, &e, why),
                (Ok(_), Some(why)) => panic!("{context}: expected a refusal ({why})"),
                (Err(e), None) => panic!("{context}: unexpected error:\n{e}"),
            }
        }
    }
}

#[test]
fn meals_model_has_the_expected_shape() {
    let path = Path::new(EXAMPLES).join("meals/mlns/meals_any_for.mln");
    let model = mln_syntax::load_model(&path, &ParseOptions::default()).expect("meals parses");
    assert_eq!(model.predicates().len(), 10);
    assert_eq!(
        model.domain(model.domain_id("domutensilT").unwrap()).len(),
        9
    );
    assert!(model.formulas.len() > 19_000);
    let worlds =
        mln_syntax::load_databases(&model, Path::new(EXAMPLES).join("meals/dbs/query1.db"))
            .expect("query1 checks");
    assert_eq!(worlds.len(), 1);
    let person = model.domain_id("objType_p").unwrap();
    assert_eq!(worlds[0].domain(person).constants(), ["P1", "P2", "P3"]);
}
