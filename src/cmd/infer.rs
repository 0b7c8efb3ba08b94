//! `mlnc infer -i model.mln -e evidence.db -r out.result -q Smokes,Cancer(Anna)`: grounds the
//! model on each world of the evidence and writes the query atoms' probabilities (or the MAP
//! state) in Alchemy's result format.
//!
//! Alchemy's single-dash long flags (`-maxSteps`, `-numChains`, `-ms`, ...) are accepted:
//! [`ALCHEMY_FLAGS`] lists them; `alchemy_args` turns them into the long options below before
//! clap parses.

use indicatif::{ProgressBar, ProgressStyle};
use mln_runtime::ground::GroundOptions;
use mln_runtime::infer::{Method, infer_world};
use mln_runtime::{GibbsConfig, MaxWalkSatConfig, McSatConfig, SampleSatConfig};
use mln_syntax::{Database, Model, ParseOptions, Semantics};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use super::infer_report::{self, Summary};
use super::numbers;
use super::report;

/// Alchemy's spellings (single dash, several letters) and the long options they stand for
/// (see [`super::alchemy_args`]).
pub const ALCHEMY_FLAGS: super::alchemy_args::Spellings = &[
    ("-ms", "--mcsat"),
    ("-cw", "--cw"),
    ("-ow", "--ow"),
    ("-seed", "--seed"),
    ("-maxSteps", "--samples"),
    ("-mcmcMaxSteps", "--samples"),
    ("-numChains", "--chains"),
    ("-burnMinSteps", "--burn-in"),
    ("-burnMaxSteps", "--burn-max"),
    ("-maxSeconds", "--max-seconds"),
    ("-mwsMaxSteps", "--max-flips"),
    ("-tries", "--tries"),
    ("-targetWt", "--target-cost"),
    ("-saRatio", "--sa-ratio"),
    ("-saTemperature", "--sa-temperature"),
    ("-testConvergence", "--test-convergence"),
    ("-lazy", "--lazy"),
];

/// Arguments of `mlnc infer` (Alchemy's spellings in brackets).
#[derive(clap::Args, Debug)]
// One group for `-q` and `-f`, so that the usage line and the missing-argument error agree.
#[command(group(
    clap::ArgGroup::new("queries")
        .required(true)
        .multiple(true)
        .args(["query", "query_file"])
))]
pub struct InferArgs {
    /// The `.mln` model [-i].
    #[arg(short = 'i', long = "input", value_name = "MLN")]
    pub input: PathBuf,
    /// Evidence `.db` files, comma-separated [-e]. Files holding one world each are merged
    /// into one world (Alchemy); a file with `---`-separated worlds gives one result per world.
    #[arg(
        short = 'e',
        long = "evidence",
        value_name = "DB",
        value_delimiter = ','
    )]
    pub evidence: Vec<PathBuf>,
    /// The result file [-r]; standard output if absent.
    #[arg(short = 'r', long = "result", value_name = "FILE")]
    pub result: Option<PathBuf>,
    /// Query predicates or (partially) ground atoms, comma-separated [-q]:
    /// `Smokes,Cancer(Anna),Friends(Anna,y)`.
    #[arg(short = 'q', long = "query", value_name = "QUERIES")]
    pub query: Vec<String>,
    /// A file of query atoms, one per line (`//` comments allowed) [-f].
    #[arg(short = 'f', long = "query-file", value_name = "FILE")]
    pub query_file: Option<PathBuf>,
    /// Closed-world predicates, comma-separated [-cw].
    #[arg(long = "cw", value_name = "PREDS", value_delimiter = ',')]
    pub closed_world: Vec<String>,
    /// Open-world predicates, comma-separated [-ow].
    #[arg(long = "ow", value_name = "PREDS", value_delimiter = ',')]
    pub open_world: Vec<String>,

    /// MAP inference, writing the true query atoms [-m].
    #[arg(short = 'm', long = "map", group = "method")]
    pub map: bool,
    /// MAP inference, writing every query atom with 1 or 0 [-a].
    #[arg(short = 'a', long = "map-all", group = "method")]
    pub map_all: bool,
    /// Gibbs sampling [-p]. Linked `!` blocks (and the free atoms they share formulas with)
    /// are resampled jointly when their joint space has at most 64 states, else pair by pair;
    /// larger strongly coupled groups may still mix slowly: check the R-hat warning.
    #[arg(short = 'p', long = "gibbs", group = "method")]
    pub gibbs: bool,
    /// MC-SAT, the default [-ms]: each step a slice move (SampleSAT, then one sweep uniform
    /// over the slice) and one Gibbs sweep. Checked against exact inference on random models
    /// with weights of stdev up to 3 and up to 4 linked blocks of 4 values (largest error
    /// 0.03 at 4,000 samples).
    #[arg(long = "mcsat", group = "method")]
    pub mcsat: bool,
    /// Exact enumeration (networks of up to about 25 unknown atoms).
    #[arg(long = "exact", group = "method")]
    pub exact: bool,

    /// Sampling steps per chain after burn-in [-maxSteps].
    #[arg(long = "samples", default_value_t = 1000, value_parser = numbers::at_least_one)]
    pub samples: usize,
    /// Burn-in steps per chain [-burnMinSteps].
    #[arg(long = "burn-in", default_value_t = 100)]
    pub burn_in: usize,
    /// Burn-in may continue past `--burn-in`, up to this many steps, until the chains agree
    /// (Gelman-Rubin below `--convergence`, 1.05 by default; needs 2+ chains)
    /// [-burnMaxSteps].
    #[arg(long = "burn-max", value_name = "STEPS")]
    pub burn_max: Option<usize>,
    /// Chains, run in parallel, 1 to 1024 [-numChains].
    #[arg(long = "chains", default_value_t = 2, value_parser = numbers::chains)]
    pub chains: usize,
    /// Seed: the same seed gives the same result file [-seed].
    #[arg(long = "seed", default_value_t = 1, allow_negative_numbers = true)]
    pub seed: i64,
    /// Stop sampling early once the Gelman-Rubin statistic of every atom is below this.
    #[arg(long = "convergence", value_name = "RHAT", value_parser = numbers::rhat)]
    pub convergence: Option<f64>,
    /// A wall-clock limit on burn-in and sampling (or on the MAP search), per world, checked
    /// between batches of sweeps (of flips) [-maxSeconds]. A run cut short by it depends on the machine's speed (a warning
    /// says how many samples were taken); without it, a seed gives the same result file.
    #[arg(long = "max-seconds", value_name = "SECONDS", value_parser = positive_seconds)]
    pub max_seconds: Option<f64>,
    /// Stop sampling early at R-hat < 1.05 [-testConvergence].
    #[arg(long = "test-convergence")]
    pub test_convergence: bool,

    /// MaxWalkSAT flips per try [-mwsMaxSteps].
    #[arg(long = "max-flips", default_value_t = 100_000, value_parser = numbers::at_least_one)]
    pub max_flips: usize,
    /// MaxWalkSAT tries [-tries].
    #[arg(long = "tries", default_value_t = 1, value_parser = numbers::at_least_one)]
    pub tries: usize,
    /// MaxWalkSAT noise: probability of a random move.
    #[arg(long = "noise", default_value_t = 0.5, value_parser = numbers::probability)]
    pub noise: f64,
    /// MaxWalkSAT stops at this violated weight [-targetWt].
    #[arg(
        long = "target-cost",
        default_value_t = 0.0,
        allow_negative_numbers = true,
        value_parser = numbers::finite
    )]
    pub target_cost: f64,
    /// SampleSAT: percentage of simulated-annealing moves [-saRatio].
    #[arg(long = "sa-ratio", value_parser = numbers::percent)]
    pub sa_ratio: Option<f64>,
    /// SampleSAT: annealing temperature [-saTemperature].
    #[arg(long = "sa-temperature", value_parser = numbers::positive)]
    pub sa_temperature: Option<f64>,

    /// How formula weights attach: per formula (pracmln, Richardson & Domingos) or split
    /// over the formula's clauses (Alchemy).
    #[arg(long = "semantics", value_enum, default_value_t = SemanticsArg::PerFormula)]
    pub semantics: SemanticsArg,
    /// Stop before grounding when the network would have more ground formulas than this.
    #[arg(long = "max-ground-clauses", default_value_t = mln_runtime::ground::DEFAULT_MAX_GROUND_CLAUSES)]
    pub max_ground_clauses: u64,
    /// Accepted for Alchemy compatibility: grounding is always lazy (query-driven) [-lazy].
    #[arg(long = "lazy", hide = true)]
    pub lazy: bool,
    /// Print grounding figures and timings to standard error.
    #[arg(short = 'v', long = "verbose")]
    pub verbose: bool,
}

/// The `--semantics` values.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum SemanticsArg {
    /// One factor per ground formula with the formula's weight.
    PerFormula,
    /// Alchemy: the weight split evenly over the formula's clauses.
    Alchemy,
}

impl InferArgs {
    fn method(&self) -> Method {
        let schedule = GibbsConfig {
            samples: self.samples,
            burn_in: self.burn_in,
            chains: self.chains,
            seed: self.seed as u64,
            convergence: self.convergence.or(self.test_convergence.then_some(1.05)),
            max_seconds: self.max_seconds,
            burn_in_max: self.burn_max,
            ..GibbsConfig::default()
        };
        if self.map || self.map_all {
            Method::Map(MaxWalkSatConfig {
                tries: self.tries,
                max_flips: self.max_flips,
                noise: self.noise,
                target_cost: self.target_cost,
                seed: self.seed as u64,
                max_seconds: self.max_seconds,
            })
        } else if self.gibbs {
            Method::Gibbs(schedule)
        } else if self.exact {
            Method::exact()
        } else {
            let mut sample_sat = SampleSatConfig::default();
            if let Some(r) = self.sa_ratio {
                sample_sat.anneal_prob = (r / 100.0).clamp(0.0, 1.0);
            }
            if let Some(t) = self.sa_temperature {
                sample_sat.temperature = t;
            }
            Method::McSat(McSatConfig {
                schedule,
                sample_sat,
            })
        }
    }
}

/// `--max-seconds`: a positive, finite number of seconds.
fn positive_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x > 0.0 && x.is_finite() => Ok(x),
        _ => Err(format!("`{s}` is not a positive number of seconds")),
    }
}

/// Runs `mlnc infer`.
pub fn run(args: &InferArgs) -> ExitCode {
    report::finish(run_inner(args))
}

fn run_inner(args: &InferArgs) -> report::Result<()> {
    let run_start = Instant::now();
    if let Some(result) = &args.result {
        let mut inputs = vec![("model", args.input.as_path())];
        inputs.extend(args.evidence.iter().map(|e| ("evidence file", e.as_path())));
        inputs.extend(args.query_file.iter().map(|q| ("query file", q.as_path())));
        super::output::check_outputs(&inputs, &[("-r", result)])?;
    }
    let model = mln_syntax::load_model(&args.input, &ParseOptions::default())?;
    let worlds = load_worlds(&model, &args.evidence)?;
    let mut queries = args.query.clone();
    if let Some(f) = &args.query_file {
        let text =
            mln_syntax::read_input(f).map_err(|e| format!("cannot read {}: {e}", f.display()))?;
        for line in text.lines() {
            let line = line.split("//").next().unwrap_or("").trim();
            if !line.is_empty() {
                queries.push(line.to_string());
            }
        }
    }
    if queries
        .iter()
        .all(|q| q.trim().trim_matches(',').trim().is_empty())
    {
        // `-q ''` (or a query file of comments) would infer nothing and say it succeeded.
        return Err("no query atoms: -q and -f name none (give e.g. -q Smokes,Cancer)".into());
    }
    infer_report::check_world_flags(&queries, &args.closed_world, &args.open_world)?;
    let opts = GroundOptions {
        queries,
        semantics: match args.semantics {
            SemanticsArg::PerFormula => Semantics::PerFormula,
            SemanticsArg::Alchemy => Semantics::AlchemyClauses,
        },
        closed_world: args.closed_world.clone(),
        open_world: args.open_world.clone(),
        max_ground_clauses: args.max_ground_clauses,
    };
    let method = args.method();
    let mut summary = Summary {
        lines: 0,
        worlds: worlds.len(),
        samples: None,
        chains: None,
    };
    let mut out = String::new();
    for (w, db) in worlds.iter().enumerate() {
        let start = Instant::now();
        let bar = LazyBar::new(start);
        let progress = |done: u64, total: u64| bar.update(done, total);
        let r = infer_world(&model, db, &opts, &method, Some(&progress)).map_err(|e| {
            let e = infer_report::explain(&model, &e);
            match worlds.len() {
                1 => e,
                _ => format!("world {}: {e}", w + 1),
            }
        })?;
        bar.finish();
        let numbered = (worlds.len() > 1).then_some(w + 1);
        infer_report::warn_unmatched(&model, &opts, &r.grounding, numbered);
        summary.add_samples(r.samples);
        if let (Some(limit), Some((chains, burn_in))) = (args.max_seconds, r.chains_and_burn_in) {
            summary.add_chains(chains);
            if chains < args.chains {
                report::warning(format_args!(
                    "world {}: only {chains} of {} chains were started within the --max-seconds limit ({limit} s); a run cut short by time depends on the machine's speed",
                    w + 1,
                    args.chains
                ));
            }
            if burn_in < args.burn_in {
                report::warning(format_args!(
                    "world {}: burn-in stopped at the --max-seconds limit ({limit} s) after {burn_in} of {} steps per chain: the samples may not be from the model's distribution",
                    w + 1,
                    args.burn_in
                ));
            }
        }
        if let (Some(limit), Some(n)) = (args.max_seconds, r.samples) {
            if n < args.samples {
                let why = if args.convergence.is_some() || args.test_convergence {
                    "at convergence or the time limit".to_string()
                } else {
                    format!("at the --max-seconds limit ({limit} s)")
                };
                report::warning(format_args!(
                    "world {}: sampling stopped {why} after {n} of {} samples per chain; a run cut short by time depends on the machine's speed",
                    w + 1,
                    args.samples
                ));
            }
        }
        if let (Some(limit), Some((flips, true))) = (args.max_seconds, r.map_flips) {
            report::warning(format_args!(
                "world {}: the MAP search stopped at the --max-seconds limit ({limit} s) after {flips} flips, with the best state found by then; a run cut short by time depends on the machine's speed",
                w + 1
            ));
        }
        if let Some(rhat) = r.rhat.filter(|&x| x > mln_runtime::infer::RHAT_WARNING) {
            report::warning(format_args!(
                "world {}: the chains disagree at the end (largest R-hat {rhat:.3} > {}): the marginals may be off; try more --samples or --chains",
                w + 1,
                mln_runtime::infer::RHAT_WARNING
            ));
        }
        if args.verbose {
            let net = &r.grounding.network;
            report::line(format_args!(
                "world {}: {} query atoms, network of {} atoms, {} factors, {} clauses ({} groundings kept, estimate {}); {:.3}s",
                w + 1,
                r.grounding.query.len(),
                net.n_atoms(),
                net.n_factors(),
                net.n_clauses(),
                r.grounding.stats.kept,
                r.grounding.stats.estimate,
                start.elapsed().as_secs_f64()
            ));
        }
        if w > 0 {
            out.push_str("---\n");
        }
        for (atom, p) in &r.atoms {
            summary.lines += usize::from(!args.map || *p > 0.5);
            if args.map {
                if *p > 0.5 {
                    out.push_str(atom);
                    out.push('\n');
                }
            } else if args.map_all {
                out.push_str(&format!("{atom} {}\n", *p as u8));
            } else {
                out.push_str(&format!("{atom} {p:.4}\n"));
            }
        }
    }
    let dest = match &args.result {
        Some(path) => {
            super::output::write_atomic(path, out.as_bytes())
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
            path.display().to_string()
        }
        None => {
            report::stdout(&out)?;
            "standard output".to_string()
        }
    };
    summary.print(&method, &dest, run_start.elapsed().as_secs_f64())
}

/// The worlds to infer: one per database when a file holds several (`---`), otherwise the
/// files' evidence merged into one world, as Alchemy does with `-e a.db,b.db`.
fn load_worlds(model: &Model, files: &[PathBuf]) -> report::Result<Vec<Database>> {
    if files.is_empty() {
        return Ok(mln_syntax::parse_databases(model, "", "<no evidence>")?);
    }
    let mut per_file = Vec::new();
    for f in files {
        let worlds = mln_syntax::load_databases(model, f)?;
        infer_report::warn_if_empty(f, &worlds);
        per_file.push(worlds);
    }
    if files.len() == 1 || per_file.iter().any(|w| w.len() > 1) {
        return Ok(per_file.into_iter().flatten().collect());
    }
    Ok(vec![merged_evidence(model, files)?])
}

/// The evidence of several one-world files as one world, each error located in its own file
/// (an atom given true in one file and false in another, at the second).
pub(super) fn merged_evidence(model: &Model, files: &[PathBuf]) -> report::Result<Database> {
    let mut texts = Vec::new();
    for f in files {
        let t =
            mln_syntax::read_input(f).map_err(|e| format!("cannot read {}: {e}", f.display()))?;
        texts.push((f.display().to_string(), t));
    }
    let refs: Vec<(&str, &str)> = texts
        .iter()
        .map(|(p, t)| (p.as_str(), t.as_str()))
        .collect();
    Ok(mln_syntax::parse_merged_database(model, &refs)?)
}

/// A progress bar on standard error that appears only on a terminal and only once a run has
/// taken more than a second.
struct LazyBar {
    start: Instant,
    tty: bool,
    bar: Mutex<Option<ProgressBar>>,
}

impl LazyBar {
    fn new(start: Instant) -> Self {
        LazyBar {
            start,
            tty: std::io::stderr().is_terminal(),
            bar: Mutex::new(None),
        }
    }

    fn update(&self, done: u64, total: u64) {
        if !self.tty || self.start.elapsed() < Duration::from_secs(1) {
            return;
        }
        let mut guard = self.bar.lock().unwrap();
        let bar = guard.get_or_insert_with(|| {
            let b = ProgressBar::new(total);
            if let Ok(style) = ProgressStyle::with_template(
                "{spinner} sampling [{bar:40}] {pos}/{len} steps ({eta})",
            ) {
                b.set_style(style.progress_chars("=> "));
            }
            b
        });
        bar.set_length(total);
        bar.set_position(done);
    }

    fn finish(&self) {
        if let Some(b) = self.bar.lock().unwrap().take() {
            b.finish_and_clear();
        }
    }
}
