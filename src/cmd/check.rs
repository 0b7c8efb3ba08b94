//! `mlnc check model.mln [evidence.db ...]`: parse and check a model and its evidence, then
//! print a summary, or the located errors (exit status 1).

use mln_syntax::{Database, Dialect, Model, ParseOptions, Semantics, Weight};
use std::fmt::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use super::report;

/// Arguments of `mlnc check`.
#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    /// The `.mln` model (its `#include`s are read relative to it).
    pub model: PathBuf,
    /// Evidence `.db` files to check against the model.
    pub evidence: Vec<PathBuf>,
    /// Read the model in this dialect instead of detecting it per file.
    #[arg(long, value_enum)]
    pub dialect: Option<DialectArg>,
}

/// The `--dialect` values.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum DialectArg {
    /// Alchemy syntax (lower-case variables, capitalised constants).
    Alchemy,
    /// pracmln's dialect (`?x` variables).
    Pracmln,
}

/// Runs `mlnc check`.
pub fn run(args: &CheckArgs) -> ExitCode {
    let options = ParseOptions {
        dialect: args.dialect.map(|d| match d {
            DialectArg::Alchemy => Dialect::Alchemy,
            DialectArg::Pracmln => Dialect::Pracmln,
        }),
        ..ParseOptions::default()
    };
    let mut failed = false;
    let model = match mln_syntax::load_model(&args.model, &options) {
        Ok(m) => m,
        Err(e) => return report::error(&e.into()),
    };
    if model.predicates().is_empty() && model.formulas.is_empty() {
        report::warning(format_args!(
            "{}: the model is empty: no predicate and no formula (is it the right file?)",
            args.model.display()
        ));
    }
    let mut out = summary(&model);
    match mln_syntax::clausal_form(&model, Semantics::PerFormula) {
        Ok(cnf) => {
            let _ = writeln!(out, "clauses: {}", cnf.clauses.len());
        }
        Err(e) => {
            report::error(&e.into());
            failed = true;
        }
    }
    let mut one_world_each = true;
    let mut worlds = Vec::new();
    for path in &args.evidence {
        match mln_syntax::load_databases(&model, path) {
            Ok(w) => {
                one_world_each &= w.len() == 1;
                database_summary(&mut out, &model, &path.display().to_string(), &w);
                worlds.extend(w);
            }
            Err(e) => {
                report::error(&e.into());
                failed = true;
            }
        }
    }
    warn_expansions(&model, &worlds);
    // `infer -e a.db,b.db` reads one-world files as one world: check them together too.
    if args.evidence.len() > 1 && one_world_each && !failed {
        if let Err(e) = super::infer::merged_evidence(&model, &args.evidence) {
            report::line(
                "note: the evidence files together, as `infer -e` merges them into one world:",
            );
            report::error(&e);
            failed = true;
        }
    }
    if let Err(e) = report::stdout(&out) {
        return report::error(&e);
    }
    if failed {
        ExitCode::FAILURE
    } else {
        report::success()
    }
}

/// Warns about each formula whose `EXIST`/`FORALL`, expanded over the domains (the model's,
/// or the largest evidence world's), would pass `infer`'s default grounding limit: `infer`
/// and `learnwts` would refuse it.
fn warn_expansions(model: &Model, worlds: &[Database]) {
    let sizes: Vec<usize> = (0..model.domains().len())
        .map(|d| {
            worlds
                .iter()
                .map(|w| w.domains[d].len())
                .chain([model.domains()[d].len()])
                .max()
                .unwrap_or(0)
        })
        .collect();
    let limit = mln_runtime::ground::DEFAULT_MAX_GROUND_CLAUSES;
    for (i, def) in model.formulas.iter().enumerate() {
        let quantifiers = mln_runtime::ground::quantifier_text(&def.formula, def);
        if quantifiers.is_empty() {
            continue;
        }
        let per = mln_runtime::ground::expansion_size(&def.formula, def, &sizes);
        let groundings = def
            .free_variables()
            .iter()
            .map(|v| sizes[def.variables[v.index()].domain.index()] as u128)
            .fold(1u128, u128::saturating_mul);
        let total = per.saturating_mul(groundings);
        if total <= limit as u128 {
            continue;
        }
        let shown = |n: u128| match n {
            u128::MAX => "more than 2^127".to_string(),
            n => n.to_string(),
        };
        let d = model.diagnostic(
            def.span,
            format!(
                "formula #{i}: expanding {quantifiers} over the domains gives {} ground atom(s) \
                 per grounding, {} over its {} grounding(s): more than the default \
                 --max-ground-clauses ({limit}), so `infer` and `learnwts` will refuse it",
                shown(per),
                shown(total),
                shown(groundings)
            ),
        );
        let rendered = d.to_string();
        report::line(rendered.replacen("error: ", "warning: ", 1));
    }
}

fn summary(model: &Model) -> String {
    let mut out = String::new();
    let dialect = match model.dialect {
        Dialect::Alchemy => "Alchemy",
        Dialect::Pracmln => "pracmln",
    };
    let path = model.files.first().map(|f| f.path.as_str()).unwrap_or("");
    let _ = writeln!(
        out,
        "model: {path} ({dialect} syntax, {} file(s))",
        model.files.len()
    );
    let _ = writeln!(out, "domains: {}", model.domains().len());
    for d in model.domains() {
        let kind = if d.closed { "closed" } else { "open" };
        let _ = writeln!(out, "  {} ({kind}): {} constant(s)", d.name(), d.len());
    }
    let _ = writeln!(out, "predicates: {}", model.predicates().len());
    for p in model.predicates() {
        let _ = writeln!(out, "  {}", mln_syntax::predicate_declaration(model, p));
    }
    let count =
        |pred: fn(&Weight) -> bool| model.formulas.iter().filter(|f| pred(&f.weight)).count();
    let per_constant = model
        .formulas
        .iter()
        .filter(|f| f.has_per_constant_variables())
        .count();
    let _ = writeln!(
        out,
        "formulas: {} ({} soft, {} hard, {} unweighted, {} with `+` variables)",
        model.formulas.len(),
        count(|w| matches!(w, Weight::Soft(_))),
        count(|w| matches!(w, Weight::Hard)),
        count(|w| matches!(w, Weight::Unspecified)),
        per_constant
    );
    out
}

fn database_summary(out: &mut String, model: &Model, path: &str, worlds: &[Database]) {
    let _ = writeln!(out, "evidence: {path}: {} database(s)", worlds.len());
    for (i, db) in worlds.iter().enumerate() {
        let added: Vec<String> = db
            .domains
            .iter()
            .zip(model.domains())
            .filter(|(w, m)| w.len() > m.len())
            .map(|(w, m)| format!("{} +{}", w.name(), w.len() - m.len()))
            .collect();
        let added = if added.is_empty() {
            String::new()
        } else {
            format!("; new constants: {}", added.join(", "))
        };
        let _ = writeln!(
            out,
            "  database {}: {} true, {} false atom(s){added}",
            i + 1,
            db.true_atoms.len(),
            db.false_atoms.len()
        );
    }
    // What learning makes of the domains the `.mln` leaves open (Model::shared_domains).
    let shared = model.shared_domains();
    let Ok((with_data, _)) = mln_syntax::share_constants(model, worlds) else {
        return;
    };
    let from_data: Vec<String> = model
        .domains()
        .iter()
        .enumerate()
        .filter(|(_, d)| !d.closed)
        .map(|(k, d)| {
            if shared[k] {
                let all = with_data.domains()[k].len();
                format!("{} {all} (every world's)", d.name())
            } else {
                let most = worlds.iter().map(|w| w.domains[k].len()).max().unwrap_or(0);
                format!("{} up to {most} per world (each world's own)", d.name())
            }
        })
        .collect();
    if !from_data.is_empty() {
        let _ = writeln!(out, "  domains from the data: {}", from_data.join(", "));
    }
}
