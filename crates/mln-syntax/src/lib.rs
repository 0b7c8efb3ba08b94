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
//! [`clausal_form`], [`expand_per_constant`], [`print_model`], and [`eval`] for evaluating a
//! formula grounding.

pub mod ast;
pub mod clause;
pub mod database;
pub mod error;
pub mod eval;
pub mod model;
pub mod span;

mod print;

pub use clause::{ClausalForm, Clause, Literal, Semantics};
pub use database::{Database, EvidenceError, GroundAtom};
pub use error::{Diagnostic, Error};
pub use model::{
    Atom, ConstantId, Dialect, Domain, DomainId, Formula, FormulaDef, FormulaId, Model, ModelError,
    Predicate, PredicateId, Term, VarId, Variable, Weight,
};
pub use span::{FileId, SourceFile, Span};

use std::path::Path;

/// Default limit on the nesting depth of a formula (parentheses, `!`, quantifiers).
pub const DEFAULT_MAX_DEPTH: usize = 256;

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
/// including file.
pub fn load_model(path: impl AsRef<Path>, options: &ParseOptions) -> Result<Model, Error> {
    let _ = (path.as_ref(), options);
    Err(not_yet("load_model"))
}

/// Parses and checks `.mln` text; `path` names it in messages and is the base for `#include`.
pub fn parse_model(text: &str, path: &str, options: &ParseOptions) -> Result<Model, Error> {
    let _ = (text, path, options);
    Err(not_yet("parse_model"))
}

/// Reads a `.db` file and checks each of its databases (separated by `---` lines) against
/// `model`.
pub fn load_databases(model: &Model, path: impl AsRef<Path>) -> Result<Vec<Database>, Error> {
    let _ = (model, path.as_ref());
    Err(not_yet("load_databases"))
}

/// Parses `.db` text (several worlds separated by `---` lines) against `model`.
pub fn parse_databases(model: &Model, text: &str, path: &str) -> Result<Vec<Database>, Error> {
    let _ = (model, text, path);
    Err(not_yet("parse_databases"))
}

/// The clausal form of every formula of `model`, weights attached per `semantics`.
pub fn clausal_form(model: &Model, semantics: Semantics) -> Result<ClausalForm, Error> {
    let _ = (model, semantics);
    Err(not_yet("clausal_form"))
}

/// Expands every formula with `+x` variables into one formula per combination of constants of
/// those variables' domains, taken from `domains` (indexed by [`DomainId`], e.g. a training
/// [`Database::domains`], which extend the model's). Each expanded formula keeps the template's
/// weight; `#unique` groups take pairwise distinct constants. The result's domains are
/// `domains`. Formulas without `+` are kept as they are.
pub fn expand_per_constant(model: &Model, domains: &[Domain]) -> Model {
    let _ = domains;
    model.clone()
}

/// Writes `model` as `.mln` text in its own dialect; the text parses back to the same model
/// (up to spans).
pub fn print_model(model: &Model) -> String {
    print::print_model(model, model.dialect)
}

/// Writes `model` as `.mln` text in the given dialect.
pub fn print_model_in(model: &Model, dialect: Dialect) -> String {
    print::print_model(model, dialect)
}

fn not_yet(what: &str) -> Error {
    Error::single(Diagnostic::unlocated(format!(
        "{what} is not implemented yet"
    )))
}
