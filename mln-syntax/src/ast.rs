//! The syntax tree of one `.mln` file, before names are resolved (see [`crate::model`] for the
//! checked form). Every node carries the [`Span`] it was parsed from.

use crate::model::Dialect;
use crate::span::Span;

/// A name with its location.
#[derive(Debug, Clone, PartialEq)]
pub struct Ident {
    /// The name (for quoted constants, without the quotes).
    pub name: String,
    /// Where it was written.
    pub span: Span,
}

/// One parsed `.mln` file.
#[derive(Debug, Clone, PartialEq)]
pub struct MlnFile {
    /// The dialect the file was parsed in (detected or forced).
    pub dialect: Dialect,
    /// Its declarations and formulas, in order.
    pub items: Vec<Item>,
}

/// A top-level line of a `.mln` file.
#[derive(Debug, Clone, PartialEq)]
pub enum Item {
    /// `person = {Anna, Bob}` or `time = {0,...,10}` (or `#open name = {..}`).
    Domain(DomainDecl),
    /// `object(cluster, object!)`: unambiguously a declaration (it has a `!` argument).
    Predicate(PredicateDecl),
    /// `Friends(person, person)` on its own: a declaration if the predicate is not declared yet,
    /// otherwise an unweighted unit formula; the checker decides, in file order.
    BareAtom(BareAtom),
    /// A formula with its weight.
    Formula(FormulaDecl),
    /// `#include "other.mln"`.
    Include {
        /// The path as written (relative to the including file).
        path: String,
        /// Where the directive was written.
        span: Span,
    },
}

/// The values of a domain declaration.
#[derive(Debug, Clone, PartialEq)]
pub enum DomainValues {
    /// `{A, B, C}`.
    List(Vec<Ident>),
    /// `{0,...,10}`: the integers from..=to.
    Range {
        /// First integer.
        from: i64,
        /// Last integer.
        to: i64,
    },
}

/// `name = {..}`.
#[derive(Debug, Clone, PartialEq)]
pub struct DomainDecl {
    /// The domain's name.
    pub name: Ident,
    /// Its constants.
    pub values: DomainValues,
    /// Written `#open name = {..}` (an mlnc extension the printer emits only when needed): the
    /// domain starts with these constants but stays open to more from formulas and evidence.
    pub open: bool,
    /// The whole declaration.
    pub span: Span,
}

/// One argument of a predicate declaration: a domain name, maybe marked `!`.
#[derive(Debug, Clone, PartialEq)]
pub struct ArgDecl {
    /// The domain's name.
    pub domain: Ident,
    /// Marked `!`.
    pub block: bool,
}

/// `pred(type, type!)`.
#[derive(Debug, Clone, PartialEq)]
pub struct PredicateDecl {
    /// The predicate's name.
    pub name: Ident,
    /// Its arguments.
    pub args: Vec<ArgDecl>,
    /// The whole declaration.
    pub span: Span,
}

/// An atom line with no weight, no `.`, and only plain lower-case names as arguments.
#[derive(Debug, Clone, PartialEq)]
pub struct BareAtom {
    /// The predicate's name.
    pub name: Ident,
    /// The argument names.
    pub args: Vec<Ident>,
    /// The whole line's content.
    pub span: Span,
}

/// The weight written before a formula.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WeightSyntax {
    /// No weight written.
    None,
    /// A number or an evaluated expression such as `log(0.9)`.
    Value(f64),
}

/// A formula line.
#[derive(Debug, Clone, PartialEq)]
pub struct FormulaDecl {
    /// The weight written, if any.
    pub weight: WeightSyntax,
    /// Ends in `.` (hard).
    pub hard: bool,
    /// The formula.
    pub formula: Formula,
    /// `#unique{..}` groups written just before it.
    pub unique: Vec<Vec<Ident>>,
    /// `#fixweight` written just before it.
    pub fixed_weight: bool,
    /// The whole line's content.
    pub span: Span,
}

/// A term as written.
#[derive(Debug, Clone, PartialEq)]
pub enum Term {
    /// A variable (`x`, `?x`); `plus` for `+x`/`+?x`.
    Var {
        /// The name without `?` and `+`.
        name: Ident,
        /// Written with `+`.
        plus: bool,
    },
    /// A constant (`Anna`, `"a b"`, `3`; any case in the pracmln dialect).
    Const(Ident),
}

impl Term {
    /// The term's location.
    pub fn span(&self) -> Span {
        match self {
            Term::Var { name, .. } | Term::Const(name) => name.span,
        }
    }
}

/// A formula as written (same shape as [`crate::model::Formula`], with names).
#[derive(Debug, Clone, PartialEq)]
pub enum Formula {
    /// `P(t1, .., tn)`.
    Atom {
        /// The predicate's name.
        predicate: Ident,
        /// The arguments.
        args: Vec<Term>,
    },
    /// `t1 = t2`, or `t1 != t2` / `t1 =/= t2` when `negated`.
    Equality {
        /// Left term.
        left: Term,
        /// Right term.
        right: Term,
        /// `!=` or `=/=`.
        negated: bool,
        /// The operator's location.
        span: Span,
    },
    /// `!F`.
    Not(Box<Formula>),
    /// A `^` chain.
    And(Vec<Formula>),
    /// A `v` chain.
    Or(Vec<Formula>),
    /// `F => G`.
    Implies(Box<Formula>, Box<Formula>),
    /// `F <=> G`.
    Equiv(Box<Formula>, Box<Formula>),
    /// `EXIST x,y F`.
    Exists(Vec<Ident>, Box<Formula>),
    /// `FORALL x,y F`.
    Forall(Vec<Ident>, Box<Formula>),
}
