//! `mlnc eval -i model.mln -t scenes/ -q object [--folds 10 | --monte-carlo 20
//! --train-fraction 0.8] [--baseline naive-bayes] [--without isLeftTo,...] [--seed 1]
//! [--out report/] [--json]`: cross validation of a classifier MLN over scenes (see
//! `mln_runtime::eval`), Markdown (or JSON) on stdout, pictures in `--out`.

use indicatif::{ProgressBar, ProgressStyle};
use mln_runtime::eval::{self, EvalConfig, Report, Scene, Split};
use mln_runtime::learn::Method;
use mln_syntax::{Model, ParseOptions};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use super::report;

/// What `--learn` learns.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum LearnArg {
    /// The weights of the given formulas.
    Weights,
    /// Structure and weights (the structure learner).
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
    /// Block pseudo-log-likelihood (fast for formulas linking items).
    Bpll,
}

/// Arguments of `mlnc eval`.
#[derive(clap::Args, Debug)]
pub struct EvalArgs {
    /// The model (formulas to learn weights for) or just the declarations.
    #[arg(short = 'i', long = "input", value_name = "MLN")]
    pub input: PathBuf,
    /// Scenes: `.db` files (each `---`-separated world a scene) or directories of them,
    /// comma-separated.
    #[arg(
        short = 't',
        long = "train",
        value_name = "DB",
        value_delimiter = ',',
        required = true
    )]
    pub train: Vec<PathBuf>,
    /// The query predicate, with a `!` argument (the class).
    #[arg(short = 'q', long = "query", value_name = "PRED")]
    pub query: String,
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
        requires = "monte_carlo"
    )]
    pub train_fraction: f64,
    /// What to learn per fold.
    #[arg(long = "learn", value_enum, default_value = "weights")]
    pub learn: LearnArg,
    /// The weight-learning objective.
    #[arg(long = "objective", value_enum, default_value = "cll")]
    pub objective: ObjectiveArg,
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
        value_delimiter = ','
    )]
    pub learning_curve: Vec<f64>,
    /// Seed of the split, the learning-curve subsets and Gibbs sampling.
    #[arg(long = "seed", default_value_t = 1)]
    pub seed: u64,
    /// Directory for the pictures (SVG) and report.md / report.json.
    #[arg(long = "out", value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// JSON instead of Markdown on stdout.
    #[arg(long = "json")]
    pub json: bool,
}

/// Runs `mlnc eval`.
pub fn run(args: &EvalArgs) -> ExitCode {
    report::finish(evaluate(args))
}

/// Every scene of the given files and directories (a directory's `.db` files in name order).
pub fn load_scenes(model: &Model, paths: &[PathBuf]) -> report::Result<Vec<Scene>> {
    let mut files = Vec::new();
    for p in paths {
        if p.is_dir() {
            let rd =
                std::fs::read_dir(p).map_err(|e| format!("cannot read {}: {e}", p.display()))?;
            let mut inside: Vec<PathBuf> = rd
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.extension().is_some_and(|x| x == "db"))
                .collect();
            if inside.is_empty() {
                return Err(format!("{}: no .db files in this directory", p.display()).into());
            }
            inside.sort();
            files.extend(inside);
        } else {
            files.push(p.clone());
        }
    }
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

fn config(args: &EvalArgs) -> report::Result<EvalConfig> {
    if args.learn == LearnArg::Structure {
        return Err(
            "--learn structure is not available yet: the structure learner has not landed \
                    on main; use --learn weights with a hand-made structure"
                .into(),
        );
    }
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
        query: args.query.clone(),
        split,
        seed: args.seed,
        without: args.without.clone(),
        baseline: args.baseline.is_some(),
        curve: args.learning_curve.clone(),
        ..EvalConfig::default()
    };
    if args.objective == ObjectiveArg::Bpll {
        cfg.learn.method = Method::Bpll;
    }
    Ok(cfg)
}

fn evaluate(args: &EvalArgs) -> report::Result<()> {
    let cfg = config(args)?;
    if let Some(out) = &args.out {
        let inputs: Vec<(&str, &Path)> = std::iter::once(("input file", args.input.as_path()))
            .chain(args.train.iter().map(|t| ("scene database", t.as_path())))
            .collect();
        super::output::check_outputs(&inputs, &[("--out", out.as_path())])?;
        std::fs::create_dir_all(out)
            .map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    }
    let model = mln_syntax::load_model(&args.input, &ParseOptions::default())?;
    let scenes = load_scenes(&model, &args.train)?;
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
    let report = eval::evaluate(&model, &scenes, &cfg, |step| {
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
    })?;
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

fn write_outputs(out: &Path, r: &Report) -> report::Result<()> {
    let write = |name: &str, text: &str| {
        std::fs::write(out.join(name), text)
            .map_err(|e| format!("cannot write {}: {e}", out.join(name).display()))
    };
    write("report.md", &eval::render::markdown(r))?;
    write("report.json", &eval::render::json(r))?;
    for s in &r.systems {
        let stem = format!("confusion-{}", slug(&s.name));
        super::eval_plot::confusion(out, &stem, &s.name, &s.total())?;
    }
    if !r.curve.is_empty() {
        super::eval_plot::learning_curve(out, "learning-curve", r)?;
    }
    Ok(())
}

/// `Naive Bayes` -> `naive-bayes`.
fn slug(name: &str) -> String {
    name.to_lowercase().replace(' ', "-")
}
