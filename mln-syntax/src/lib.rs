//! The MLN language: parser, AST, checker and clausal form for Alchemy syntax and the pracmln
//! dialect. The one implementation shared by the runtime, the learners, the CLI and `mln!`.
//!
//! Architecture invariant: this crate knows nothing of sampling or code generation
//! (no rand, no syn, no quote).
//!
//! ```text
//! .mln text --parse--> ast::MlnFile --check--> Model --clausal_form--> ClausalForm
//! .db text  --parse + check against a Model--> Vec<Database>
//! Model --print_model--> .mln text (parses back to the same Model)
//! ```
//!
//! Entry points: [`load_model`] / [`parse_model`], [`load_databases`] / [`parse_databases`],
//! [`parse_queries`], [`clausal_form`], [`expand_per_constant`], [`print_model`], [`eval`] for
//! evaluating a formula grounding (and [`eval::value_when_false`], the guard test), and
//! [`visit`] for walking a formula's atoms and terms.

pub mod ast;
pub mod clause;
pub mod database;
pub mod error;
pub mod eval;
pub mod model;
pub mod span;
pub mod visit;

pub mod expand;

mod check;
mod dbparse;
mod hash;
mod lexer;
mod load;
mod parser;
mod print;
mod query;

pub use clause::{ClausalForm, Clause, Literal, Semantics};
pub use database::{Database, EvidenceError, GroundAtom, RebaseError};
pub use error::{Diagnostic, Error};
pub use load::{DEFAULT_MAX_INPUT_BYTES, MAX_INPUT_ENV, max_input_bytes, read_input};
pub use model::{
    Atom, ConstantId, Dialect, Domain, DomainId, Formula, FormulaDef, FormulaId, Model, ModelError,
    Predicate, PredicateId, Term, VarId, Variable, Weight,
};
pub use query::{QueryArg, QueryAtom};
pub use span::{FileId, SourceFile, Span};

use std::path::Path;

/// Default limit on the nesting depth of a formula (parentheses, `!`, quantifiers).
pub const DEFAULT_MAX_DEPTH: usize = 128;

/// How to read `.mln` text.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParseOptions {
    /// Force a dialect; `None` detects it per file (pracmln if the file uses `?x` variables,
    /// `=/=` or `#unique`, Alchemy otherwise).
    pub dialect: Option<Dialect>,
    /// Formulas nested deeper than this are an error (protects the stack).
    pub max_depth: usize,
}

impl Default for ParseOptions {
    fn default() -> Self {
        ParseOptions {
            dialect: None,
            max_depth: DEFAULT_MAX_DEPTH,
        }
    }
}

/// Reads, parses and checks a `.mln` file; `#include "x.mln"` is resolved relative to the
/// including file (each file is read once, so include cycles and diamonds are harmless).
pub fn load_model(path: impl AsRef<Path>, options: &ParseOptions) -> Result<Model, Error> {
    load::load_from_path(path.as_ref(), options)
}

/// Parses and checks `.mln` text; `path` names it in messages and is the base for `#include`.
pub fn parse_model(text: &str, path: &str, options: &ParseOptions) -> Result<Model, Error> {
    load::load_from_text(text, path, options)
}

/// Parses one `.mln` text into its syntax tree, without checking it or following `#include`.
pub fn parse_ast(text: &str, path: &str, options: &ParseOptions) -> Result<ast::MlnFile, Error> {
    let mut diags = error::Diagnostics::default();
    let file = SourceFile::new(path, text);
    let ast = parser::parse_mln(&file, FileId(0), options, &mut diags);
    diags.into_result(ast)
}

/// Parses query atoms (`Smokes`, `Cancer(Anna)`, `Friends(Anna, y)`; several per line,
/// separated by commas), reading arguments as variables or constants by the language's rule
/// in `dialect` (the model's). Names are not resolved: predicates and constants are the
/// caller's to look up. `path` names the text in messages.
pub fn parse_queries(text: &str, path: &str, dialect: Dialect) -> Result<Vec<QueryAtom>, Error> {
    let mut diags = error::Diagnostics::default();
    let file = SourceFile::new(path, text);
    let queries = query::parse_queries(&file, dialect, &mut diags);
    diags.into_result(queries)
}

/// Reads a `.db` file and checks each of its databases (separated by `---` lines) against
/// `model`.
pub fn load_databases(model: &Model, path: impl AsRef<Path>) -> Result<Vec<Database>, Error> {
    let path = path.as_ref();
    let shown = path.display().to_string();
    let text = load::read_input(path)
        .map_err(|e| Error::single(Diagnostic::in_file(&shown, format!("cannot read: {e}"))))?;
    parse_databases(model, &text, &shown)
}

/// Parses `.db` text (several worlds separated by `---` lines) against `model`. Each world
/// starts from the model's domains; constants it mentions extend open domains (for that world
/// only); a constant outside a closed domain is an error.
pub fn parse_databases(model: &Model, text: &str, path: &str) -> Result<Vec<Database>, Error> {
    let mut diags = error::Diagnostics::default();
    let file = SourceFile::new(path, text);
    let worlds = dbparse::parse_databases(model, &file, FileId(0), &mut diags);
    diags.into_result(worlds)
}

/// `model` with each domain [`Model::shared_domains`] marks holding the constants of all
/// `worlds` (the model's first, then in order of first appearance), and the worlds moved onto
/// it ([`Database::rebase`]): every world then sees the same shapes, colours and classes, in
/// the same order, whether the `.mln` lists them or leaves them to the data. Individuals stay
/// each world's own.
pub fn share_constants(
    model: &Model,
    worlds: &[Database],
) -> Result<(Model, Vec<Database>), RebaseError> {
    let shared = model.shared_domains();
    let mut m = model.clone();
    for w in worlds {
        for (d, dom) in w.domains.iter().enumerate() {
            let id = DomainId(d as u32);
            if shared.get(d) == Some(&true) && !m.domain(id).closed {
                for c in dom.constants() {
                    m.domain_mut(id).intern(c.clone());
                }
            }
        }
    }
    let moved = worlds
        .iter()
        .map(|w| w.rebase(&m))
        .collect::<Result<Vec<_>, _>>()?;
    Ok((m, moved))
}

/// Parses several `.db` texts, `(path, text)` each, as one world (Alchemy's `-e a.db,b.db`):
/// the atoms of all of them together, so an atom given true in one and false in another is a
/// contradiction, located in the file and line that gave it second. A `---` separator is an
/// error here.
pub fn parse_merged_database(model: &Model, files: &[(&str, &str)]) -> Result<Database, Error> {
    let mut diags = error::Diagnostics::default();
    let mut worlds = vec![Database::new(model)];
    for (i, (path, text)) in files.iter().enumerate() {
        let file = SourceFile::new(*path, *text);
        dbparse::parse_into(
            model,
            &file,
            FileId(i as u32),
            &mut diags,
            &mut worlds,
            false,
        );
    }
    let world = worlds.pop().expect("one world");
    diags.into_result(world)
}

/// The clausal form of every formula of `model`, weights attached per `semantics`. Fails with
/// a located error for a formula needing more than [`clause::MAX_CLAUSES_PER_FORMULA`] clauses
/// or [`clause::MAX_NNF_NODES`] nodes (nested `<=>` grow exponentially).
pub fn clausal_form(model: &Model, semantics: Semantics) -> Result<ClausalForm, Error> {
    clause::clausal_form(model, semantics).map_err(|failures| {
        let mut diags = error::Diagnostics::default();
        for f in failures {
            diags.push(model.diagnostic(
                model.formulas[f.formula].span,
                format!(
                    "formula {} needs more than {} clauses (or {} nodes) in clausal form; \
                     split it into smaller formulas",
                    f.formula,
                    clause::MAX_CLAUSES_PER_FORMULA,
                    clause::MAX_NNF_NODES
                ),
            ));
        }
        diags.into_result(()).expect_err("at least one failure")
    })
}

/// Expands every formula with `+x` variables into one formula per combination of constants of
/// those variables' domains, taken from `domains` (indexed by [`DomainId`]: the model's own
/// [`Model::domains`], or a training [`Database::domains`], which extend them). Each expanded
/// formula keeps the template's weight and has the `+` variables replaced by constants;
/// `#unique` groups take pairwise distinct constants. The result's domains are `domains`.
/// Formulas without `+` are kept as they are.
///
/// Panics if `domains` does not have one entry per model domain.
pub fn expand_per_constant(model: &Model, domains: &[Domain]) -> Result<Model, Error> {
    expand::expand_per_constant(model, domains)
        .map_err(|e| Error::single(model.diagnostic(model.formulas[e.formula].span, e.to_string())))
}

/// A predicate's declaration as `.mln` text, e.g. `object(cluster, object!)`.
pub fn predicate_declaration(model: &Model, predicate: &Predicate) -> String {
    print::predicate_declaration(model, predicate)
}

/// Writes `model` as `.mln` text in its own dialect; the text parses back to the same model
/// (up to spans).
pub fn print_model(model: &Model) -> String {
    print::print_model(model, model.dialect)
}

/// Writes databases as `.db` text (worlds separated by `---` lines) that parses back, against
/// the same model, to the same databases (up to spans).
pub fn print_databases(model: &Model, worlds: &[Database]) -> String {
    print::print_databases(model, worlds)
}

/// Writes `model` as `.mln` text in the given dialect.
pub fn print_model_in(model: &Model, dialect: Dialect) -> String {
    print::print_model(model, dialect)
}
