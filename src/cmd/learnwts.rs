//! `mlnc learnwts -i in.mln -o out.mln -t a.db,b.db [-d -ne object] [--method ...]`: learns
//! the formula weights from complete training worlds and writes the model with them.
//!
//! Every world of every training file (files may hold `---`-separated worlds) is its own
//! world with its own constants. Alchemy's spellings (`-ne`, `-priorMean`, `-priorStdDev`,
//! `-noPrior`, `-maxIter`, `-multipleDatabases`) are accepted through [`ALCHEMY_FLAGS`].

use indicatif::{ProgressBar, ProgressStyle};
use mln_runtime::learn::{LearnConfig, Learner, Method, Prior};
use mln_syntax::{Database, Model, ParseOptions};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use super::report;

/// Alchemy's single-dash spellings and the long options they stand for (see
/// [`super::alchemy_args`]).
pub const ALCHEMY_FLAGS: super::alchemy_args::Spellings = &[
    ("-ne", "--ne"),
    ("-priorMean", "--prior-mean"),
    ("-priorStdDev", "--prior-stdev"),
    ("-noPrior", "--no-prior"),
    ("-maxIter", "--max-iter"),
    ("-dNumIter", "--max-iter"),
    ("-multipleDatabases", "--multiple-databases"),
];

/// The `--method` values.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum MethodArg {
    /// Pseudo-log-likelihood, every ground atom its own variable; with -d, of the query
    /// atoms given the evidence and the other query atoms' training values (DPLL).
    Pll,
    /// Weighted pseudo-log-likelihood (Alchemy), the default for generative learning.
    Wpll,
    /// Block pseudo-log-likelihood (pracmln's BPLL): `!` blocks as variables; with -d, of
    /// the query blocks given the evidence and the other query atoms (DBPLL).
    Bpll,
    /// Conditional log-likelihood of the `-ne` predicates (discriminative): exact when the
    /// query atoms are independent given the evidence or their linked components are small
    /// enough to enumerate, from MC-SAT samples otherwise.
    Cll,
    /// Discriminative pseudo-log-likelihood (pracmln's DPLL; `-d --method pll`).
    Dpll,
    /// Discriminative block pseudo-log-likelihood (pracmln's DBPLL; `-d --method bpll`).
    Dbpll,
}

/// Arguments of `mlnc learnwts` (Alchemy's spellings in brackets).
#[derive(clap::Args, Debug)]
pub struct LearnwtsArgs {
    /// The `.mln` model whose weights are learned [-i].
    #[arg(short = 'i', long = "input", value_name = "MLN")]
    pub input: PathBuf,
    /// Where to write the model with the learned weights [-o]; never the input file.
    #[arg(short = 'o', long = "output", value_name = "MLN")]
    pub output: PathBuf,
    /// Training databases, comma-separated [-t]; each world (also each `---`-separated world
    /// within a file) is a separate world.
    #[arg(
        short = 't',
        long = "train",
        value_name = "DB",
        value_delimiter = ',',
        required = true
    )]
    pub train: Vec<PathBuf>,
    /// Discriminative learning of the `-ne` predicates given the others [-d].
    #[arg(short = 'd', long = "discriminative")]
    pub discriminative: bool,
    /// Generative learning (the default) [-g].
    #[arg(short = 'g', long = "generative", conflicts_with = "discriminative")]
    pub generative: bool,
    /// Query (non-evidence) predicates for discriminative learning, comma-separated [-ne].
    #[arg(long = "ne", value_name = "PREDS", value_delimiter = ',')]
    pub non_evidence: Vec<String>,
    /// The objective: wpll by default; with -d, cll when no formula links two query atoms
    /// and dbpll when one does.
    #[arg(long = "method", value_enum)]
    pub method: Option<MethodArg>,
    /// No prior on the weights [-noPrior].
    #[arg(long = "no-prior")]
    pub no_prior: bool,
    /// Mean of the Gaussian prior on every weight [-priorMean] (default 0).
    #[arg(
        long = "prior-mean",
        value_name = "X",
        allow_negative_numbers = true,
        value_parser = super::numbers::finite
    )]
    pub prior_mean: Option<f64>,
    /// Standard deviation of the prior [-priorStdDev] (default 100 generative, 2
    /// discriminative, as Alchemy).
    #[arg(long = "prior-stdev", value_name = "X", value_parser = super::numbers::positive)]
    pub prior_stdev: Option<f64>,
    /// Most L-BFGS iterations [-maxIter].
    #[arg(long = "max-iter", value_name = "N", default_value_t = 1000, value_parser = super::numbers::at_least_one)]
    pub max_iter: usize,
    /// Stop before counting when the formulas have more groundings over the training worlds
    /// than this (each weighted by what its `EXIST`/`FORALL` expand into), as `infer` does.
    #[arg(long = "max-ground-clauses", default_value_t = mln_runtime::ground::DEFAULT_MAX_GROUND_CLAUSES)]
    pub max_ground_clauses: u64,
    /// Leave out formulas whose learned weight is 0.
    #[arg(long = "drop-zero")]
    pub drop_zero: bool,
    /// Print the objective and gradient norm of every iteration.
    #[arg(short = 'v', long = "verbose")]
    pub verbose: bool,
    /// Accepted for Alchemy compatibility; every world is always separate.
    #[arg(long = "multiple-databases", hide = true)]
    pub multiple_databases: bool,
}

/// Runs `mlnc learnwts`.
pub fn run(args: &LearnwtsArgs) -> ExitCode {
    report::finish(learn(args))
}

/// The objective from `--method` and `-d`; `linked`: whether some formula links query atoms
/// (decides `-d` without `--method`).
fn choose_method(args: &LearnwtsArgs, linked: bool) -> report::Result<Method> {
    Ok(match (args.method, args.discriminative) {
        (Some(MethodArg::Cll), _) => Method::Cll,
        (None, true) if linked => Method::Dbpll,
        (None, true) => Method::Cll,
        (Some(MethodArg::Dpll), _) | (Some(MethodArg::Pll), true) => Method::Dpll,
        (Some(MethodArg::Dbpll), _) | (Some(MethodArg::Bpll), true) => Method::Dbpll,
        (Some(MethodArg::Wpll), true) => {
            return Err(
                "-d (discriminative) takes --method cll, pll or bpll; wpll is generative".into(),
            );
        }
        (Some(MethodArg::Pll), false) => Method::Pll,
        (Some(MethodArg::Bpll), false) => Method::Bpll,
        (Some(MethodArg::Wpll), false) | (None, false) => Method::Wpll,
    })
}

fn config(args: &LearnwtsArgs, linked: bool) -> report::Result<LearnConfig> {
    let method = choose_method(args, linked)?;
    if method.is_discriminative() && args.non_evidence.is_empty() {
        return Err("discriminative learning needs the query predicates: -ne PRED,...".into());
    }
    let default = if method.is_discriminative() {
        Prior::DISCRIMINATIVE
    } else {
        Prior::GENERATIVE
    };
    let prior = if args.no_prior {
        None
    } else {
        let stdev = args.prior_stdev.unwrap_or(default.stdev);
        if !(stdev > 0.0 && stdev.is_finite()) {
            return Err(format!("--prior-stdev must be positive, not {stdev}").into());
        }
        Some(Prior {
            mean: args.prior_mean.unwrap_or(default.mean),
            stdev,
        })
    };
    let mut cfg = LearnConfig {
        method,
        query: args.non_evidence.clone(),
        prior,
        max_ground_clauses: args.max_ground_clauses,
        ..LearnConfig::default()
    };
    cfg.lbfgs.max_iterations = args.max_iter;
    Ok(cfg)
}

/// Every world of every training file, in order (each `---`-separated world its own).
pub(super) fn load_worlds(model: &Model, files: &[PathBuf]) -> report::Result<Vec<Database>> {
    let mut worlds = Vec::new();
    for f in files {
        worlds.extend(mln_syntax::load_databases(model, f)?);
    }
    Ok(worlds)
}

fn learn(args: &LearnwtsArgs) -> report::Result<()> {
    let mut inputs = vec![("input file", args.input.as_path())];
    inputs.extend(
        args.train
            .iter()
            .map(|t| ("training database", t.as_path())),
    );
    super::output::check_outputs(&inputs, &[("-o", &args.output)])?;
    // Flags are checked before anything is read (the query names once the model is).
    config(args, false)?;
    let start = Instant::now();
    let model = mln_syntax::load_model(&args.input, &ParseOptions::default())?;
    let linked = args.discriminative
        && !mln_runtime::learn::linking_formulas(&model, &args.non_evidence)
            .map_err(|e| e.to_string())?
            .is_empty();
    let cfg = config(args, linked)?;
    let worlds = load_worlds(&model, &args.train)?;
    let mut learner = Learner::new(&model, &worlds, &cfg).map_err(|e| e.to_string())?;
    for w in learner.warnings() {
        report::warning(w);
    }
    let counted = start.elapsed();
    let bar = std::io::stderr().is_terminal().then(|| {
        let b = ProgressBar::new_spinner();
        if let Ok(style) = ProgressStyle::with_template("{spinner} learning weights: {msg}") {
            b.set_style(style);
        }
        b
    });
    let verbose = args.verbose;
    let kind = learner.objective_kind();
    report::line(format_args!("objective: {kind}"));
    let result = learner.optimise_with(|it| {
        if verbose {
            let line = format!(
                "iteration {}: objective {:.10} gradient norm {:.3e} ({} evaluations)",
                it.iteration, -it.f, it.gradient_norm, it.evaluations
            );
            match &bar {
                Some(b) => b.println(line),
                None => report::line(line),
            }
        }
        if let Some(b) = &bar {
            b.set_message(format!(
                "iteration {}, objective {:.6}, gradient norm {:.2e}",
                it.iteration, -it.f, it.gradient_norm
            ));
            b.tick();
        }
    });
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let learned = learner.model(args.drop_zero);
    let text = mln_syntax::print_model(&learned);
    super::output::write_atomic(&args.output, text.as_bytes())
        .map_err(|e| format!("cannot write {}: {e}", args.output.display()))?;
    let stats = learner.stats();
    let status = if result.converged() {
        format!("converged ({:?})", result.minimum.stop)
    } else {
        format!("did not converge ({:?})", result.minimum.stop)
    };
    report::summary(format_args!(
        "learned {} weights ({:?}) from {} world(s) in {:.3} s (counting {:.3} s, {} count differences); \
         {} iterations, {} evaluations, objective {:.6}, gradient norm {:.2e}, {status}; wrote {}",
        learner.parameters().len(),
        cfg.method,
        stats.worlds,
        start.elapsed().as_secs_f64(),
        counted.as_secs_f64(),
        stats.entries,
        result.minimum.iterations,
        result.minimum.evaluations,
        result.objective,
        result.minimum.gradient_norm,
        args.output.display()
    ))
}
