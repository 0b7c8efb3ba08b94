//! End to end: scenes the learner did not see (another seed), rendered by the simulator and
//! perceived by vision with the recording's settings, classified by the compiled models. The
//! accuracy must clear a floor, and over all contexts the models must do at least as well as
//! a naive Bayes classifier trained on the same recorded scenes (the design's baseline).

use mln_runtime::GibbsConfig;
use mln_runtime::eval::bayes::NaiveBayes;
use mln_runtime::eval::scenes::{Query, Scene};
use mln_runtime::syntax::{ParseOptions, parse_databases, parse_model};
use models::classify::{Which, classify};
use models::record::{Recording, perception};
use models::scene::scene_seed;
use models::{Context, Encoding, generate, record};

/// Not the corpus's seed (1): these scenes are new to the learner.
const HELD_OUT_SEED: u64 = 20_261_215;
/// Held-out scenes per context.
const SCENES: usize = 12;
/// The least accuracy over every held-out segment, for the context models and the model over
/// all contexts.
const FLOOR: f64 = 0.7;

fn held_out(context: Context) -> Vec<Recording> {
    (0..SCENES)
        .map(|i| {
            let seed = scene_seed(HELD_OUT_SEED, context, i);
            record(
                &generate(context, seed),
                seed,
                "held-out.pcd",
                Encoding::Object,
                &perception(),
            )
        })
        .collect()
}

/// The evidence of a recording: its database without the truth.
fn evidence(rec: &Recording) -> String {
    rec.db
        .lines()
        .filter(|l| !l.starts_with("object("))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Naive Bayes over the recorded corpus (every context), the baseline.
fn naive_bayes() -> (mln_runtime::syntax::Model, NaiveBayes) {
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data");
    let decls = std::fs::read_to_string(data.join("decls.mln")).unwrap();
    let model = parse_model(&decls, "decls.mln", &ParseOptions::default()).unwrap();
    let mut scenes = Vec::new();
    let files = mln_runtime::data_files::db_files_in(&data.join("scenes")).unwrap();
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        for db in parse_databases(&model, &text, &f.display().to_string()).unwrap() {
            scenes.push(Scene {
                name: f.display().to_string(),
                db,
            });
        }
    }
    let query = Query::new(&model, "object").unwrap();
    let refs: Vec<&Scene> = scenes.iter().collect();
    let nb = NaiveBayes::train(&model, &query, &[], &refs).unwrap();
    (model, nb)
}

#[test]
fn held_out_scenes_are_classified_at_least_as_well_as_by_naive_bayes() {
    let (decls, nb) = naive_bayes();
    let query = Query::new(&decls, "object").unwrap();
    let config = GibbsConfig {
        samples: 1000,
        seed: 1,
        ..Default::default()
    };
    let mut report = Vec::new();
    let (mut all_right, mut all_total) = (0usize, 0usize);
    let (mut bayes_right, mut by_all_right) = (0usize, 0usize);
    let mut context_beats = Vec::new();
    for context in Context::ALL {
        let which = Which::from_name(&context.name().to_lowercase()).unwrap();
        let (mut mln, mut all, mut bayes, mut total) = (0, 0, 0, 0);
        for rec in held_out(context) {
            let items: Vec<String> = (1..=rec.segments.len())
                .map(|k| format!("item{k}"))
                .collect();
            if items.is_empty() {
                continue;
            }
            let ev = evidence(&rec);
            let by_context = classify(which, &ev, "held-out.db", &items, &config).unwrap();
            let by_all = classify(Which::All, &ev, "held-out.db", &items, &config).unwrap();
            let db = &parse_databases(&decls, &rec.db, "held-out.db").unwrap()[0];
            let truth = query.truth(db);
            for (k, seg) in rec.segments.iter().enumerate() {
                let name = seg.kind.name();
                total += 1;
                mln += usize::from(by_context[k].best().0 == name);
                all += usize::from(by_all[k].best().0 == name);
                let item = truth
                    .iter()
                    .find(|(it, _)| query.item_name(&decls, db, it) == items[k])
                    .map(|(it, _)| it.clone())
                    .expect("every segment has its truth");
                bayes += usize::from(nb.classify(&decls, db, &item) == name);
            }
        }
        let acc = |n: usize| n as f64 / total.max(1) as f64;
        report.push(format!(
            "{}: {total} segments, {which} model {:.3}, all model {:.3}, naive Bayes {:.3}",
            context.name(),
            acc(mln),
            acc(all),
            acc(bayes)
        ));
        assert!(total >= 10, "{}: only {total} segments", context.name());
        // Every context model at least as good as the baseline (measured with the real
        // recordings' evidence: table 0.850 against 0.783, kitchen 0.932 against 0.795,
        // study 0.939 against 0.909; the table model learned from the set-table and tabletop
        // scenes alone scored 0.700, under the baseline: it now learns from every scene). With clauses linking two items' classes, weighted by
        // pseudo-likelihood, and before the size predicates, the kitchen model scored 0.375.
        context_beats.push((context, mln, bayes));
        bayes_right += bayes;
        by_all_right += all;
        all_right += mln;
        all_total += total;
    }
    let acc = |n: usize| n as f64 / all_total as f64;
    report.push(format!(
        "overall: {all_total} segments, context models {:.3}, all model {:.3}, naive Bayes {:.3}",
        acc(all_right),
        acc(by_all_right),
        acc(bayes_right)
    ));
    let report = report.join("\n");
    eprintln!("{report}");
    assert!(
        acc(all_right) >= FLOOR,
        "held-out accuracy under {FLOOR}:\n{report}"
    );
    assert!(
        acc(by_all_right) >= FLOOR,
        "held-out accuracy under {FLOOR}:\n{report}"
    );
    // Over every context, the model over all contexts beats the baseline (measured: 0.906
    // against 0.773 on 181 segments; the context models 0.851).
    assert!(by_all_right >= bayes_right, "{report}");
    for (context, mln, bayes) in context_beats {
        assert!(mln >= bayes, "{context:?}: {mln} < {bayes}\n{report}");
    }
}
