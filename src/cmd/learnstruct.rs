//! `mlnc learnstruct -i decls.mln -o learned.mln -t scenes.db[,more.db] [-ne object] ...`:
//! learns clauses and their weights from complete training worlds (top-down beam search,
//! focused on the `-ne` predicates) and writes the declarations with the learned formulas.
//!
//! Alchemy's spellings (`-ne`, `-beamSize`, `-maxNumPredicates`, `-maxVars`, `-minWt`,
//! `-penalty`, `-priorMean`, `-priorStdDev`, `-noPrior`, `-looseMaxIter`, `-tightMaxIter`,
//! `-bestGainUnchangedLimit`, `-multipleDatabases`) are accepted through
//! [`super::alchemy_args::rewrite`].

use super::{numbers, report};
use indicatif::{ProgressBar, ProgressStyle};
use mln_runtime::learn::Prior;
use mln_runtime::structure::{Progress, StructConfig, learn_structure};
use mln_syntax::ParseOptions;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// Alchemy's single-dash spellings and the long options they stand for (see
/// [`super::alchemy_args`]).
pub const ALCHEMY_FLAGS: super::alchemy_args::Spellings = &[
    ("-ne", "--ne"),
    ("-beamSize", "--beam"),
    ("-maxNumPredicates", "--max-len"),
    ("-maxVars", "--max-vars"),
    ("-minWt", "--min-weight"),
    ("-penalty", "--penalty"),
    ("-priorMean", "--prior-mean"),
    ("-priorStdDev", "--prior-stdev"),
    ("-noPrior", "--no-prior"),
    ("-looseMaxIter", "--candidate-iter"),
    ("-tightMaxIter", "--max-iter"),
    ("-bestGainUnchangedLimit", "--unchanged-limit"),
    ("-multipleDatabases", "--multiple-databases"),
];

/// The `--method` values.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum StructMethodArg {
    /// Top-down beam search (Kok & Domingos 2005).
    Tdsl,
    /// Bottom-up structure learning (Mihalkova & Mooney 2007): not implemented yet.
    Busl,
}

/// Arguments of `mlnc learnstruct` (Alchemy's spellings in brackets).
#[derive(clap::Args, Debug)]
pub struct LearnstructArgs {
    /// The `.mln` declarations (formulas in it are kept, their weights relearned) [-i].
    #[arg(short = 'i', long = "input", value_name = "MLN")]
    pub input: PathBuf,
    /// Where to write the learned model [-o]; never an input file.
    #[arg(short = 'o', long = "output", value_name = "MLN")]
    pub output: PathBuf,
    /// Training databases, comma-separated [-t]; every `---`-separated world is its own world.
    #[arg(
        short = 't',
        long = "train",
        value_name = "DB",
        value_delimiter = ',',
        required = true
    )]
    pub train: Vec<PathBuf>,
    /// Query predicates, comma-separated [-ne]: the search is focused on them and scored by
    /// their conditional likelihood. Without: unfocused, scored by the weighted
    /// pseudo-log-likelihood of every predicate.
    #[arg(long = "ne", value_name = "PREDS", value_delimiter = ',')]
    pub non_evidence: Vec<String>,
    /// Clauses kept in the beam [-beamSize].
    #[arg(long = "beam", value_name = "N", default_value_t = 5, value_parser = numbers::at_least_one)]
    pub beam: usize,
    /// Most literals in a clause [-maxNumPredicates].
    #[arg(long = "max-len", value_name = "N", default_value_t = 4, value_parser = numbers::at_least_one)]
    pub max_len: usize,
    /// Most variables in a clause [-maxVars].
    #[arg(long = "max-vars", value_name = "N", default_value_t = 4, value_parser = numbers::at_least_one)]
    pub max_vars: usize,
    /// Drop learned formulas whose weight is below this in absolute value [-minWt].
    #[arg(long = "min-weight", value_name = "X", default_value_t = 0.01, value_parser = numbers::non_negative)]
    pub min_weight: f64,
    /// Score penalty per learned weight [-penalty].
    #[arg(long = "penalty", value_name = "X", default_value_t = 0.0, value_parser = numbers::non_negative)]
    pub penalty: f64,
    /// The least gain (held-out objective, nats) for a clause to be added.
    #[arg(long = "min-gain", value_name = "X", default_value_t = 0.5, value_parser = numbers::non_negative)]
    pub min_gain: f64,
    /// A longer clause replaces a shorter one in a beam search only when it gains
    /// `1 + X` times as much (0: plain best gain).
    #[arg(long = "refine-margin", value_name = "X", default_value_t = 1.0, value_parser = numbers::non_negative)]
    pub refine_margin: f64,
    /// Candidates expanding to more formulas than this (through `+` variables) are skipped.
    #[arg(long = "max-expansions", value_name = "N", default_value_t = 1000)]
    pub max_expansions: usize,
    /// A `+` variable's domain of more than N constants expands over its N constants read in
    /// the most training worlds (and in at least two), not over all of them.
    #[arg(long = "max-plus-domain", value_name = "N", default_value_t = 64, value_parser = numbers::at_least_one)]
    pub max_plus_domain: usize,
    /// No prior on the weights [-noPrior].
    #[arg(long = "no-prior")]
    pub no_prior: bool,
    /// Mean of the Gaussian prior on every weight [-priorMean] (default 0).
    #[arg(
        long = "prior-mean",
        value_name = "X",
        allow_negative_numbers = true,
        value_parser = numbers::finite
    )]
    pub prior_mean: Option<f64>,
    /// Standard deviation of the prior [-priorStdDev] (default 2 focused, 100 unfocused).
    #[arg(long = "prior-stdev", value_name = "X", value_parser = numbers::positive)]
    pub prior_stdev: Option<f64>,
    /// L-BFGS iterations when scoring a candidate [-looseMaxIter].
    #[arg(long = "candidate-iter", value_name = "N", default_value_t = 8, value_parser = numbers::at_least_one)]
    pub candidate_iter: usize,
    /// L-BFGS iterations of a full relearn [-tightMaxIter].
    #[arg(long = "max-iter", value_name = "N", default_value_t = 200, value_parser = numbers::at_least_one)]
    pub max_iter: usize,
    /// Stop a beam search when its best gain has not changed for this many iterations
    /// [-bestGainUnchangedLimit].
    #[arg(long = "unchanged-limit", value_name = "N", default_value_t = 2, value_parser = numbers::at_least_one)]
    pub unchanged_limit: usize,
    /// Most clauses added.
    #[arg(long = "max-clauses", value_name = "N", default_value_t = 30)]
    pub max_clauses: usize,
    /// Only clauses with one query atom: an item's class from its own evidence and its
    /// neighbours' (`isLeftTo(c, d) ^ hasCircle(d) ^ object(c, +k)`), never from their
    /// classes. The score and the weights are then the exact conditional likelihood.
    #[arg(long = "unlinked")]
    pub unlinked: bool,
    /// Stop with the best model so far after this long (`90`, `90s`, `10m`, `1h`).
    #[arg(long = "time-limit", value_name = "TIME", value_parser = parse_duration)]
    pub time_limit: Option<Duration>,
    /// Stop before counting when a clause has more groundings over the training worlds
    /// than this (each weighted by what its `EXIST`/`FORALL` expand into), as `learnwts` does.
    #[arg(long = "max-ground-clauses", default_value_t = mln_runtime::ground::DEFAULT_MAX_GROUND_CLAUSES)]
    pub max_ground_clauses: u64,
    /// Seed (for the sample of candidates when a beam iteration has too many).
    #[arg(long = "seed", value_name = "N", default_value_t = 1)]
    pub seed: u64,
    /// The search method.
    #[arg(long = "method", value_enum, default_value = "tdsl")]
    pub method: StructMethodArg,
    /// Print every accepted and pruned clause.
    #[arg(short = 'v', long = "verbose")]
    pub verbose: bool,
    /// Accepted for Alchemy compatibility; every world is always separate.
    #[arg(long = "multiple-databases", hide = true)]
    pub multiple_databases: bool,
}

/// `90` (seconds), `90s`, `10m`, `1.5h`: a number, then an optional unit.
pub fn parse_duration(s: &str) -> Result<Duration, String> {
    let t = s.trim();
    let num = t.trim_end_matches(|c: char| c.is_ascii_alphabetic());
    let scale = match &t[num.len()..] {
        "" | "s" => 1.0,
        "m" | "min" => 60.0,
        "h" => 3600.0,
        unit => return Err(format!("`{s}`: the unit `{unit}` is not s, m or h")),
    };
    let secs = match num.trim().parse::<f64>() {
        Ok(x) if x >= 0.0 && x.is_finite() => x * scale,
        _ => return Err(format!("`{s}` is not a duration (e.g. 90s, 10m)")),
    };
    Duration::try_from_secs_f64(secs).map_err(|_| format!("`{s}` is longer than any run"))
}

/// Runs `mlnc learnstruct`.
pub fn run(args: &LearnstructArgs) -> ExitCode {
    report::finish(learn(args))
}

fn config(args: &LearnstructArgs) -> report::Result<StructConfig> {
    if args.method == StructMethodArg::Busl {
        return Err(
            "--method busl (bottom-up structure learning) is not implemented yet; \
                    use --method tdsl"
                .into(),
        );
    }
    let focused = !args.non_evidence.is_empty();
    if args.unlinked && !focused {
        // Without query predicates there are no query atoms to keep apart.
        return Err("--unlinked needs the query predicates (-ne)".into());
    }
    let default = if focused {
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
    Ok(StructConfig {
        query: args.non_evidence.clone(),
        beam: args.beam,
        max_len: args.max_len,
        max_vars: args.max_vars,
        max_expansions: args.max_expansions,
        max_plus_domain: args.max_plus_domain,
        min_weight: args.min_weight,
        penalty: args.penalty,
        min_gain: args.min_gain,
        refine_margin: args.refine_margin,
        prior,
        candidate_iterations: args.candidate_iter,
        max_iterations: args.max_iter,
        unchanged_limit: args.unchanged_limit.max(1),
        max_clauses: args.max_clauses,
        time_limit: args.time_limit,
        seed: args.seed,
        max_ground_clauses: args.max_ground_clauses,
        link_query_atoms: !args.unlinked,
        ..StructConfig::default()
    })
}

fn learn(args: &LearnstructArgs) -> report::Result<()> {
    let mut inputs = vec![("input file", args.input.as_path())];
    inputs.extend(
        args.train
            .iter()
            .map(|t| ("training database", t.as_path())),
    );
    super::output::check_outputs(&inputs, &[("-o", &args.output)])?;
    let cfg = config(args)?;
    let start = Instant::now();
    let model = mln_syntax::load_model(&args.input, &ParseOptions::default())?;
    let worlds = super::learnwts::load_worlds(&model, &args.train)?;
    let bar = std::io::stderr().is_terminal().then(|| {
        let b = ProgressBar::new_spinner();
        if let Ok(style) = ProgressStyle::with_template("{spinner} learning structure: {msg}") {
            b.set_style(style);
        }
        b
    });
    let verbose = args.verbose;
    let say = |line: String| match &bar {
        Some(b) => b.println(line),
        None => report::line(line),
    };
    let observe = |p: &Progress| match p {
        Progress::Scored {
            done,
            total,
            best_gain,
            score,
        } => {
            if let Some(b) = &bar {
                b.set_message(format!(
                    "{done}/{total} candidates scored, best gain {best_gain:.3}, score {score:.3}"
                ));
                b.tick();
            }
        }
        Progress::Accepted {
            clause,
            gain,
            score,
        } if verbose => say(format!(
            "added `{clause}` (gain {gain:.4}, score {score:.4})"
        )),
        Progress::Pruned { clause, score } if verbose => {
            say(format!("pruned `{clause}` (score {score:.4})"))
        }
        _ => {}
    };
    let result = learn_structure(&model, &worlds, &cfg, &observe).map_err(|e| e.to_string())?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    for n in &result.notes {
        report::line(format_args!("note: {n}"));
    }
    let text = mln_syntax::print_model(&result.model);
    super::output::write_atomic(&args.output, text.as_bytes())
        .map_err(|e| format!("cannot write {}: {e}", args.output.display()))?;
    report::summary(format_args!(
        "learned {} clause(s), {} weighted formula(s) from {} world(s) in {:.2} s \
         ({} candidates scored); score {:.4}{}; wrote {}",
        result.clauses.len(),
        result.model.formulas.len(),
        worlds.len(),
        start.elapsed().as_secs_f64(),
        result.candidates_scored,
        result.score,
        if result.timed_out {
            " (time limit reached: the best model found until then)"
        } else {
            ""
        },
        args.output.display()
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations() {
        assert_eq!(parse_duration("90"), Ok(Duration::from_secs(90)));
        assert_eq!(parse_duration("10m"), Ok(Duration::from_secs(600)));
        assert_eq!(parse_duration("1.5h"), Ok(Duration::from_secs(5400)));
        assert!(parse_duration("3 weeks").is_err());
        assert!(parse_duration("-1s").is_err());
        // Exponents are numbers, not units; durations past Duration's range are refused.
        assert_eq!(parse_duration("1e2s"), Ok(Duration::from_secs(100)));
        assert_eq!(parse_duration("1e1m"), Ok(Duration::from_secs(600)));
        for huge in ["1e30", "99999999999999999999999", "100000000000000000h"] {
            let e = parse_duration(huge).unwrap_err();
            assert!(e.contains("longer than any run"), "{huge}: {e}");
        }
        assert!(parse_duration("5 weeks").unwrap_err().contains("`weeks`"));
        assert!(parse_duration("nan").is_err() && parse_duration("inf").is_err());
    }
}
