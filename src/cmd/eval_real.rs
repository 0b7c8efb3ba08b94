//! `mlnc eval --captures DIR [--table TSV --captures-dir DIR] [--model table | --folds K]
//! [--seed N] [--json]`: perception and a model end to end against labelled real captures,
//! scored per object (`models::real_eval`), beside the most frequent class and naive Bayes
//! trained on the same scenes.

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::eval::EvalArgs;
use super::report;
use mln_runtime::structure::Progress;
use mln_runtime::syntax::{Database, Model};
use models::Kind;
use models::classify::Which;
use models::real::RealRecording;
use models::real_eval::{self, Baselines, Report, Score, System};

/// What `mlnc eval --help` says after the options.
pub const AFTER_HELP: &str = "\
End to end over labelled captures (--captures): each capture is perceived with the recording
settings, and each labelled object is right when the segment with the highest IoU with it
has IoU >= 0.5 and is classified as its class. Objects of no class (Can, Tube, ...) are
counted apart and left out of accuracy. Two protocols:
  --model table   the shipped compiled model: a training figure for captures it learned
                  from (models/data/real, MLNC_SCENES at build time)
  --folds K       leave-scenes-out cross validation: each fold learns a model with the table
                  model's recipe from its simulated scenes and the real captures outside the
                  fold: the honest figure
  mlnc eval --captures ../shared/data/real/mosd-learn --folds 5";

/// The shipped model's real training scenes (`models/data/real`), as this binary was built.
const SHIPPED_REAL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/models/data/real");

fn parse_files(decls: &Model, files: &[PathBuf]) -> report::Result<Vec<Database>> {
    let mut dbs = Vec::new();
    for f in files {
        dbs.extend(mln_syntax::load_databases(decls, f)?);
    }
    Ok(dbs)
}

/// Runs `mlnc eval --captures`.
pub fn evaluate(args: &EvalArgs) -> report::Result<()> {
    let start = Instant::now();
    let table = args.table.as_deref().zip(args.captures_dir.as_deref());
    let captures = super::record::read_captures(&args.captures, table, args.intrinsics.as_deref())?;
    let recs = super::record::record_all(&captures, &args.context)?;
    let decls = real_eval::declarations()?;
    let dbs: Vec<Database> = recs
        .iter()
        .map(|r| real_eval::parse_scene(&decls, &r.db, &r.name))
        .collect::<Result<_, _>>()?;
    let recipe = real_eval::recipe("table").ok_or("no recipe of the table model")?;
    let scenes_dir = args
        .scenes
        .clone()
        .unwrap_or_else(|| PathBuf::from(real_eval::SIMULATED_SCENES));
    let report = match args.folds {
        Some(k) => {
            let sim_files = real_eval::simulated_scene_files(recipe, &scenes_dir)?;
            let sim = parse_files(&decls, &sim_files)?;
            cross_validate(args, k, &decls, recipe, &sim, &recs, &dbs)?
        }
        None => shipped(
            args,
            args.model.unwrap_or(Which::Table),
            &decls,
            &recs,
            &dbs,
        )?,
    };
    report::line(format_args!(
        "evaluated {} captures in {:.1} s",
        recs.len(),
        start.elapsed().as_secs_f64()
    ));
    let text = if args.json {
        report.json()
    } else {
        report.markdown()
    };
    if let Some(out) = &args.out {
        write_out(out, &report, args.json)?;
    }
    report::stdout(&text)
}

/// `--out DIR`: the report and, per system, its confusion matrix of objects as a picture
/// (rows the truth, `Other` for the objects of no class; columns the class of the best
/// segment, `missed` when no segment reaches IoU 0.5).
fn write_out(out: &Path, report: &real_eval::Report, json: bool) -> report::Result<()> {
    std::fs::create_dir_all(out).map_err(|e| format!("--out {}: {e}", out.display()))?;
    let mut files: Vec<(String, Vec<u8>)> = vec![if json {
        ("report.json".into(), report.json().into_bytes())
    } else {
        ("report.md".into(), report.markdown().into_bytes())
    }];
    for s in &report.systems {
        let counts = s.score.confusion();
        let mut kinds: Vec<Kind> = counts
            .keys()
            .flat_map(|&(t, p)| [Some(t), p])
            .flatten()
            .collect();
        kinds.sort();
        kinds.dedup();
        let mut names: Vec<String> = kinds.iter().map(|k| k.name().to_string()).collect();
        names.push("missed".into());
        let mut c = mln_runtime::eval::Confusion::new(names);
        let index = |k: Option<Kind>| {
            k.and_then(|k| kinds.iter().position(|&x| x == k))
                .unwrap_or(kinds.len())
        };
        for (&(t, p), &n) in &counts {
            c.counts[index(Some(t))][index(p)] += n as u64;
        }
        let stem = format!("confusion-{}", super::eval_plot::slug(&s.name));
        files.extend(super::eval_plot::confusion(&stem, &s.name, &c)?);
    }
    super::eval_plot::write_in(out, files)?;
    Ok(())
}

/// The shipped model's training scenes: its recipe's simulated scenes and `models/data/real`.
fn shipped_training(decls: &Model, which: Which) -> report::Result<(Vec<Database>, Vec<String>)> {
    let recipe = real_eval::recipe(which.name()).ok_or("no recipe for the model")?;
    let mut files =
        real_eval::simulated_scene_files(recipe, Path::new(real_eval::SIMULATED_SCENES))?;
    let mut real_names = Vec::new();
    let real = Path::new(SHIPPED_REAL);
    if recipe.real && real.is_dir() {
        let found = mln_runtime::data_files::db_files_in(real).map_err(|e| e.to_string())?;
        real_names = found
            .iter()
            .filter_map(|f| f.file_stem().map(|s| s.to_string_lossy().into_owned()))
            .collect();
        files.extend(found);
    }
    Ok((parse_files(decls, &files)?, real_names))
}

fn shipped(
    args: &EvalArgs,
    which: Which,
    decls: &Model,
    recs: &[RealRecording],
    dbs: &[Database],
) -> report::Result<Report> {
    let (train, real_names) = shipped_training(decls, which)?;
    let baselines = Baselines::train(decls, &train)?;
    let config = mln_runtime::GibbsConfig {
        samples: 1000,
        seed: args.seed,
        ..Default::default()
    };
    let mut systems = [Score::default(), Score::default(), Score::default()];
    let bar = super::progress::bar(recs.len(), "captures classified");
    for (r, db) in recs.iter().zip(dbs) {
        let n = r.segments.len();
        let items: Vec<String> = (0..n).map(vision::evidence::item_name).collect();
        let ev = r.perception.evidence(Some(&args.context)).to_db(&r.name);
        let mln: Vec<Kind> = models::classify::classify(which, &ev, &r.name, &items, &config)?
            .iter()
            .map(|c| Kind::from_name(c.best().0).unwrap_or(Kind::Other))
            .collect();
        systems[0].add(r, &mln);
        systems[1].add(r, &vec![baselines.most_frequent(); n]);
        systems[2].add(r, &baselines.bayes(decls, db, n)?);
        if let Some(b) = &bar {
            b.inc(1);
        }
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let in_training = recs.iter().filter(|r| real_names.contains(&r.name)).count();
    let mut notes = vec![format!(
        "if these captures were in the {which} model's training data (models/data/real, or MLNC_SCENES when it was built), this is a training figure; `--folds K` gives the held-out one"
    )];
    if in_training > 0 {
        notes.push(format!(
            "{in_training} of the {} captures share a name with a scene of models/data/real, which the {which} model learned from: a training figure",
            recs.len()
        ));
    }
    Ok(Report {
        protocol: format!(
            "the shipped {which} model (compiled Gibbs sampler, 1000 samples, seed {}); the baselines trained on the model's own training scenes ({} scenes)",
            args.seed,
            train.len()
        ),
        notes,
        scenes: recs.len(),
        systems: named(&format!("{which} model"), systems),
    })
}

fn named(model: &str, [mln, freq, nb]: [Score; 3]) -> Vec<System> {
    let freq_name = "Most frequent class".to_string();
    vec![
        System {
            name: format!("MLN ({model})"),
            score: mln,
        },
        System {
            name: freq_name,
            score: freq,
        },
        System {
            name: "Naive Bayes".into(),
            score: nb,
        },
    ]
}

fn cross_validate(
    args: &EvalArgs,
    k: usize,
    decls: &Model,
    recipe: &models::recipe::Recipe,
    sim: &[Database],
    recs: &[RealRecording],
    dbs: &[Database],
) -> report::Result<Report> {
    let folds = real_eval::scene_folds(recs.len(), k, args.seed)?;
    let mut predicted: Vec<Option<[Vec<Kind>; 3]>> = vec![None; recs.len()];
    let bar = super::progress::bar(folds.len(), "folds");
    let observe = |p: &Progress| {
        if let (Some(b), Progress::Scored { done, total, .. }) = (&bar, p) {
            b.set_message(format!("(learning structure: {done}/{total} candidates)"));
        }
    };
    let mut most_frequent = Vec::new();
    for (f, fold) in folds.iter().enumerate() {
        let t = Instant::now();
        let mut train: Vec<Database> = sim.to_vec();
        train.extend(fold.train.iter().map(|&i| dbs[i].clone()));
        let model = real_eval::learn(recipe, decls, &train, args.seed, &observe)?;
        let baselines = Baselines::train(decls, &train)?;
        most_frequent.push(baselines.most_frequent().name());
        for &i in &fold.test {
            let n = recs[i].segments.len();
            let seed = mln_runtime::Rng::stream(args.seed, i as u64).next_u64();
            predicted[i] = Some([
                real_eval::classify_interpreted(&model, &dbs[i], n, seed)?,
                vec![baselines.most_frequent(); n],
                baselines.bayes(decls, &dbs[i], n)?,
            ]);
        }
        let line = format!(
            "fold {} of {}: learned from {} simulated and {} real scenes, {} held out, in {:.1} s",
            f + 1,
            folds.len(),
            sim.len(),
            fold.train.len(),
            fold.test.len(),
            t.elapsed().as_secs_f64()
        );
        match &bar {
            Some(b) => {
                b.println(line);
                b.inc(1);
            }
            None => report::line(line),
        }
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let mut systems = [Score::default(), Score::default(), Score::default()];
    for (r, p) in recs.iter().zip(&predicted) {
        let p = p.as_ref().ok_or("a capture was in no fold")?;
        for (s, classes) in systems.iter_mut().zip(p) {
            s.add(r, classes);
        }
    }
    most_frequent.dedup();
    Ok(Report {
        protocol: format!(
            "{k}-fold leave-scenes-out cross validation (seed {}): each fold learns with the {} model's recipe from its {} simulated scenes and the real captures outside the fold, and classifies the fold's captures with the interpreter (exact marginals up to 4096 states, else Gibbs); the baselines train on the same scenes (most frequent class: {})",
            args.seed,
            recipe.name,
            sim.len(),
            most_frequent.join(", ")
        ),
        notes: Vec::new(),
        scenes: recs.len(),
        systems: named(
            &format!("{} recipe, learned per fold", recipe.name),
            systems,
        ),
    })
}
