//! `mlnc eval -i model.mln -t scenes/ -q object [--folds 10 | --monte-carlo 20
//! --train-fraction 0.8] [--learn weights|structure] [--baseline naive-bayes]
//! [--without isLeftTo,...] [--seed 1] [--out report/] [--json]`: cross validation of a
//! classifier MLN over scenes (see `mln_runtime::eval`), Markdown (or JSON) on stdout,
//! pictures in `--out`.

use indicatif::{ProgressBar, ProgressStyle};
use mln_runtime::eval::{self, EvalConfig, Report, Scene, Split};
use mln_runtime::learn::{Method, Prior};
use mln_runtime::structure::{Progress, StructConfig};
use mln_syntax::{Model, ParseOptions};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use super::report;

/// What `--learn` learns.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum LearnArg {
    /// The weights of the given formulas.
    Weights,
    /// Structure and weights (the structure learner, `mlnc learnstruct`), learned on each
    /// training fold from the declarations of `-i`. When `-i` also has formulas, they are
    /// evaluated too (weights learned on the same folds): rows `MLN` and `MLN learned`.
    Structure,
}

/// The `--baseline` classifiers.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum BaselineArg {
    /// Categorical (Bernoulli) Naive Bayes over the same evidence atoms, Laplace-smoothed.
    NaiveBayes,
}

/// The weight-learning objective per fold.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObjectiveArg {
    /// Conditional log-likelihood of the query (exact when no formula links two items;
    /// MC-SAT-sampled otherwise).
    Cll,
    /// Block pseudo-log-likelihood (generative: every block and evidence atom given the
    /// rest, so the shape and relation atoms are modelled too).
    Bpll,
    /// Discriminative block pseudo-log-likelihood: each item's class given the evidence and
    /// the other items' classes (fast and convex for formulas linking items).
    Dbpll,
}

/// Arguments of `mlnc eval`.
#[derive(clap::Args, Debug)]
pub struct EvalArgs {
    /// The model (formulas to learn weights for) or just the declarations.
    #[arg(
        short = 'i',
        long = "input",
        value_name = "MLN",
        required_unless_present = "captures"
    )]
    pub input: Option<PathBuf>,
    /// Scenes: `.db` files (each `---`-separated world a scene) or directories of them,
    /// comma-separated.
    #[arg(
        short = 't',
        long = "train",
        value_name = "DB",
        value_delimiter = ',',
        required_unless_present = "captures"
    )]
    pub train: Vec<PathBuf>,
    /// The query predicate, with a `!` argument (the class).
    #[arg(
        short = 'q',
        long = "query",
        value_name = "PRED",
        required_unless_present = "captures"
    )]
    pub query: Option<String>,
    /// k-fold cross validation (the default, 10).
    #[arg(long = "folds", value_name = "K", conflicts_with = "monte_carlo")]
    pub folds: Option<usize>,
    /// Monte Carlo cross validation with this many random splits.
    #[arg(long = "monte-carlo", value_name = "RUNS")]
    pub monte_carlo: Option<usize>,
    /// Training share of each Monte Carlo split.
    #[arg(
        long = "train-fraction",
        value_name = "X",
        default_value_t = 0.8,
        requires = "monte_carlo",
        value_parser = super::numbers::open_fraction
    )]
    pub train_fraction: f64,
    /// What to learn per fold. `structure` with a model that has formulas compares the two
    /// structures: the given formulas with learned weights (`MLN`) and the learned structure
    /// (`MLN learned`), on the same folds.
    #[arg(long = "learn", value_enum, default_value = "weights")]
    pub learn: LearnArg,
    /// With `--learn structure`: clauses kept in the beam (learnstruct's --beam) [default: 5].
    #[arg(
        long = "beam",
        value_name = "N",
        value_parser = super::numbers::at_least_one,
        help_heading = "Structure learning"
    )]
    pub beam: Option<usize>,
    /// Most literals in a learned clause [default: 4].
    #[arg(
        long = "max-len",
        value_name = "N",
        value_parser = super::numbers::at_least_one,
        help_heading = "Structure learning"
    )]
    pub max_len: Option<usize>,
    /// Most variables in a learned clause [default: 4].
    #[arg(
        long = "max-vars",
        value_name = "N",
        value_parser = super::numbers::at_least_one,
        help_heading = "Structure learning"
    )]
    pub max_vars: Option<usize>,
    /// Most clauses added per fold [default: 30].
    #[arg(
        long = "max-clauses",
        value_name = "N",
        help_heading = "Structure learning"
    )]
    pub max_clauses: Option<usize>,
    /// Learn only clauses with one query atom (as `learnstruct --unlinked`).
    #[arg(long = "unlinked", help_heading = "Structure learning")]
    pub unlinked: bool,
    /// The least gain (nats) for a clause to be added [default: 0.5].
    #[arg(
        long = "min-gain",
        value_name = "X",
        value_parser = super::numbers::non_negative,
        help_heading = "Structure learning"
    )]
    pub min_gain: Option<f64>,
    /// Score penalty per learned weight [default: 0].
    #[arg(
        long = "penalty",
        value_name = "X",
        value_parser = super::numbers::non_negative,
        help_heading = "Structure learning"
    )]
    pub penalty: Option<f64>,
    /// L-BFGS iterations when scoring a candidate clause [default: 8].
    #[arg(
        long = "candidate-iter",
        value_name = "N",
        value_parser = super::numbers::at_least_one,
        help_heading = "Structure learning"
    )]
    pub candidate_iter: Option<usize>,
    /// Stop each fold's structure search after this long (`90s`, `10m`), keeping the best
    /// model found until then. Makes the report depend on the machine's speed.
    #[arg(
        long = "time-limit",
        value_name = "TIME",
        value_parser = super::learnstruct::parse_duration,
        help_heading = "Structure learning"
    )]
    pub time_limit: Option<Duration>,
    /// Stop a fold before counting when the formulas (or a learned clause) have more
    /// groundings over its training scenes than this, as `learnwts` does.
    #[arg(long = "max-ground-clauses", default_value_t = mln_runtime::ground::DEFAULT_MAX_GROUND_CLAUSES)]
    pub max_ground_clauses: u64,
    /// The weight-learning objective.
    #[arg(long = "objective", value_enum, default_value = "cll")]
    pub objective: ObjectiveArg,
    /// Standard deviation of the Gaussian prior on the given formulas' weights [default: 2].
    #[arg(long = "prior-stdev", value_name = "X", value_parser = super::numbers::positive)]
    pub prior_stdev: Option<f64>,
    /// Gibbs samples per held-out scene too large for exact inference [default: 500].
    #[arg(long = "samples", value_name = "N")]
    pub samples: Option<usize>,
    /// A baseline run on the same folds.
    #[arg(long = "baseline", value_enum)]
    pub baseline: Option<BaselineArg>,
    /// Predicates dropped from evidence and model, comma-separated (the ablation).
    #[arg(long = "without", value_name = "PREDS", value_delimiter = ',')]
    pub without: Vec<String>,
    /// Learning curve at these fractions of each fold's training scenes, comma-separated.
    #[arg(
        long = "learning-curve",
        value_name = "FRACTIONS",
        value_delimiter = ',',
        value_parser = super::numbers::fraction
    )]
    pub learning_curve: Vec<f64>,
    /// Seed of the split, the learning-curve subsets and Gibbs sampling.
    #[arg(long = "seed", default_value_t = 1)]
    pub seed: u64,
    /// Directory for the pictures (SVG and PNG: a confusion matrix per system) and report.md
    /// / report.json (with --captures too).
    #[arg(long = "out", value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// JSON instead of Markdown on stdout.
    #[arg(long = "json")]
    pub json: bool,
    /// End to end over labelled real captures instead of `.db` scenes: folders of them (a
    /// labels.tsv, or NAME.labels.txt files; see `mlnc record --help`), comma-separated.
    /// Perception and the model against the labels, scored per object; with `--model` (the
    /// default: table) or `--folds K` (leave-scenes-out cross validation, each fold learned
    /// with the table model's recipe).
    #[arg(
        long = "captures",
        value_name = "DIR",
        value_delimiter = ',',
        conflicts_with_all = ["input", "train", "query", "monte_carlo"],
        help_heading = CAPTURES
    )]
    pub captures: Vec<PathBuf>,
    /// With --captures: a labels table of captures kept elsewhere (--captures-dir), e.g.
    /// shared-captures.tsv's `gt` rows.
    #[arg(long = "table", value_name = "TSV", requires_all = ["captures", "captures_dir"], help_heading = CAPTURES)]
    pub table: Option<PathBuf>,
    /// The folder of --table's captures.
    #[arg(long = "captures-dir", value_name = "DIR", requires = "table", help_heading = CAPTURES)]
    pub captures_dir: Option<PathBuf>,
    /// With --captures: classify with this shipped compiled model (a training figure for
    /// captures it learned from: models/data/real).
    #[arg(long = "model", value_name = "MODEL", value_parser = super::classify::parse_model, conflicts_with = "folds", requires = "captures", help_heading = CAPTURES)]
    pub model: Option<models::classify::Which>,
    /// With --captures: the `scene(..)` evidence of the captures.
    #[arg(long = "context", value_name = "NAME", default_value = "Table", requires = "captures", help_heading = CAPTURES)]
    pub context: String,
    /// With --captures: pinhole intrinsics `fx,fy,cx,cy` of depth PNG captures.
    #[arg(long = "intrinsics", value_name = "FX,FY,CX,CY", requires = "captures", help_heading = CAPTURES)]
    pub intrinsics: Option<String>,
    /// With --captures --folds: the folder of the simulated scenes the recipe learns from
    /// besides the real ones [default: the models crate's data/scenes].
    #[arg(long = "scenes", value_name = "DIR", requires = "folds", help_heading = CAPTURES)]
    pub scenes: Option<PathBuf>,
}

/// The help heading of the options of `--captures`.
const CAPTURES: &str = "End to end over labelled captures";

/// Runs `mlnc eval`.
pub fn run(args: &EvalArgs) -> ExitCode {
    if !args.captures.is_empty() {
        return report::finish(super::eval_real::evaluate(args));
    }
    report::finish(evaluate(args))
}

/// Every scene of the given files and directories (a directory's `.db` files in name order).
pub fn load_scenes(model: &Model, paths: &[PathBuf]) -> report::Result<Vec<Scene>> {
    let files = mln_runtime::data_files::db_files(paths).map_err(|e| e.to_string())?;
    let mut scenes = Vec::new();
    for f in &files {
        let worlds = mln_syntax::load_databases(model, f)?;
        let stem = f.file_stem().map_or_else(
            || f.display().to_string(),
            |s| s.to_string_lossy().into_owned(),
        );
        let many = worlds.len() > 1;
        for (k, db) in worlds.into_iter().enumerate() {
            let name = if many {
                format!("{stem}#{}", k + 1)
            } else {
                stem.clone()
            };
            scenes.push(Scene { name, db });
        }
    }
    Ok(scenes)
}

/// The structure learner's settings (the seed is `--seed`), or an error when they are given
/// without `--learn structure`.
fn structure_config(args: &EvalArgs) -> report::Result<Option<StructConfig>> {
    let given = [
        ("--beam", args.beam.is_some()),
        ("--max-len", args.max_len.is_some()),
        ("--max-vars", args.max_vars.is_some()),
        ("--max-clauses", args.max_clauses.is_some()),
        ("--min-gain", args.min_gain.is_some()),
        ("--penalty", args.penalty.is_some()),
        ("--candidate-iter", args.candidate_iter.is_some()),
        ("--time-limit", args.time_limit.is_some()),
        ("--unlinked", args.unlinked),
    ];
    if args.learn != LearnArg::Structure {
        return match given.iter().find(|g| g.1) {
            Some((flag, _)) => Err(format!("{flag} needs --learn structure").into()),
            None => Ok(None),
        };
    }
    let d = StructConfig::default();
    let (min_gain, penalty) = (
        args.min_gain.unwrap_or(d.min_gain),
        args.penalty.unwrap_or(d.penalty),
    );
    if !(min_gain >= 0.0 && penalty >= 0.0) {
        return Err("--min-gain and --penalty must not be negative".into());
    }
    let (beam, max_len) = (
        args.beam.unwrap_or(d.beam),
        args.max_len.unwrap_or(d.max_len),
    );
    if beam == 0 || max_len < 2 {
        return Err("--beam must be at least 1 and --max-len at least 2".into());
    }
    Ok(Some(StructConfig {
        beam,
        max_len,
        max_vars: args.max_vars.unwrap_or(d.max_vars),
        max_clauses: args.max_clauses.unwrap_or(d.max_clauses),
        min_gain,
        penalty,
        candidate_iterations: args.candidate_iter.unwrap_or(d.candidate_iterations),
        time_limit: args.time_limit,
        seed: args.seed,
        max_ground_clauses: args.max_ground_clauses,
        link_query_atoms: !args.unlinked,
        ..d
    }))
}

fn config(args: &EvalArgs) -> report::Result<EvalConfig> {
    let structure = structure_config(args)?;
    if let Some(f) = args
        .learning_curve
        .iter()
        .find(|f| !(**f > 0.0 && **f <= 1.0))
    {
        return Err(format!("--learning-curve: {f} is not a fraction in (0, 1]").into());
    }
    let split = match args.monte_carlo {
        Some(runs) => Split::MonteCarlo {
            runs,
            train_fraction: args.train_fraction,
        },
        None => Split::KFold(args.folds.unwrap_or(10)),
    };
    let mut cfg = EvalConfig {
        query: args.query.clone().unwrap_or_default(),
        split,
        seed: args.seed,
        without: args.without.clone(),
        baseline: args.baseline.is_some(),
        curve: args.learning_curve.clone(),
        structure,
        ..EvalConfig::default()
    };
    cfg.learn.max_ground_clauses = args.max_ground_clauses;
    cfg.learn.method = match args.objective {
        ObjectiveArg::Cll => Method::Cll,
        ObjectiveArg::Bpll => Method::Bpll,
        ObjectiveArg::Dbpll => Method::Dbpll,
    };
    if let Some(stdev) = args.prior_stdev {
        cfg.learn.prior = Some(Prior { mean: 0.0, stdev });
    }
    if let Some(samples) = args.samples {
        if samples == 0 {
            return Err("--samples must be at least 1".into());
        }
        cfg.gibbs.samples = samples;
    }
    Ok(cfg)
}

fn evaluate(args: &EvalArgs) -> report::Result<()> {
    let mut cfg = config(args)?;
    let input = args
        .input
        .as_deref()
        .ok_or("-i MODEL is needed (or --captures)")?;
    if let Some(out) = &args.out {
        let inputs: Vec<(&str, &Path)> = std::iter::once(("input file", input))
            .chain(args.train.iter().map(|t| ("scene database", t.as_path())))
            .collect();
        super::output::check_outputs(&inputs, &[("--out", out.as_path())])?;
        std::fs::create_dir_all(out)
            .map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    }
    let model = mln_syntax::load_model(input, &ParseOptions::default())?;
    let scenes = load_scenes(&model, &args.train)?;
    // Learning a structure from a model that has formulas: they are the other structure.
    cfg.compare_given = cfg.structure.is_some() && !model.formulas.is_empty();
    let bar = std::io::stderr().is_terminal().then(|| {
        let b = ProgressBar::new(0);
        if let Ok(style) =
            ProgressStyle::with_template("{bar:30} {pos}/{len} folds {msg} [{elapsed}]")
        {
            b.set_style(style);
        }
        b
    });
    let mut last: Option<(Instant, eval::Step)> = None;
    let start = Instant::now();
    // The structure learner's progress within a fold (from its threads).
    let observe = |p: &Progress| {
        if let (Some(b), Progress::Scored { done, total, .. }) = (&bar, p) {
            b.set_message(format!("(learning structure: {done}/{total} candidates)"));
        }
    };
    let on_step = |step: eval::Step| {
        if let Some((t, prev)) = last {
            let line = format!(
                "fold {} (training fraction {:.2}) took {:.2} s",
                prev.fold + 1,
                prev.fraction,
                t.elapsed().as_secs_f64()
            );
            match &bar {
                Some(b) => b.println(line),
                None => report::line(line),
            }
        }
        if let Some(b) = &bar {
            b.set_length(step.total as u64);
            b.set_position(step.done as u64);
            b.set_message(format!("(fraction {:.2})", step.fraction));
        }
        last = (step.done < step.total).then(|| (Instant::now(), step));
    };
    let report = eval::evaluate_observed(&model, &scenes, &cfg, on_step, &observe)?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    // The learner warns per formula (hundreds for per-constant structures): a few suffice.
    for w in report.warnings.iter().take(3) {
        report::warning(w);
    }
    if report.warnings.len() > 3 {
        report::warning(format_args!(
            "and {} more from the weight learner",
            report.warnings.len() - 3
        ));
    }
    report::line(format_args!(
        "evaluated {} scenes in {:.1} s",
        scenes.len(),
        start.elapsed().as_secs_f64()
    ));
    let text = if args.json {
        eval::render::json(&report)
    } else {
        eval::render::markdown(&report)
    };
    if let Some(out) = &args.out {
        write_outputs(out, &report)?;
    }
    report::stdout(&text)
}

/// report.md, report.json and the pictures, each replaced whole (a kill mid-write leaves the
/// old file), and a failure naming what was and was not written.
fn write_outputs(out: &Path, r: &Report) -> report::Result<()> {
    let mut files: super::eval_plot::Files = vec![
        ("report.md".into(), eval::render::markdown(r).into_bytes()),
        ("report.json".into(), eval::render::json(r).into_bytes()),
    ];
    for s in &r.systems {
        let stem = format!("confusion-{}", super::eval_plot::slug(&s.name));
        files.extend(super::eval_plot::confusion(&stem, &s.name, &s.total())?);
    }
    if !r.curve.is_empty() {
        files.extend(super::eval_plot::learning_curve("learning-curve", r)?);
    }
    super::eval_plot::write_in(out, files)?;
    Ok(())
}
