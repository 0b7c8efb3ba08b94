//! Clausal form: each formula as a conjunction of clauses (disjunctions of literals), each
//! clause linked to its source formula and, under Alchemy's semantics, its share of the weight.
//!
//! Conversion: `=>` and `<=>` are eliminated, negations are pushed to the atoms (negation
//! normal form), universal quantifiers that are not inside an existential are dropped (their
//! variables are free, i.e. universal, already), and `v` is distributed over `^`.
//!
//! **Existentials are kept, not expanded**: the domain of an existential variable may be open
//! and only known once evidence is read, so a sub-formula `EXIST y (F)` (in negation normal
//! form) becomes one [`Literal::Exists`] whose body is `F` in negation normal form. A grounder
//! expands it over the domain of `y` for the world at hand: the literal is true for a binding of
//! the clause's free variables iff `F` is true for some constant(s) of the bound variables, i.e.
//! it stands for the disjunction `F[y:=c1] v F[y:=c2] v ...`. ([`crate::eval`] evaluates it
//! directly.) `!EXIST y F` becomes `FORALL y !F` in NNF, which is kept as a
//! [`Literal::Forall`] when it occurs inside an existential, or dropped to free variables when
//! it does not.

use crate::model::{Atom, FormulaId, Term, VarId, Weight};

/// The two ways of attaching a formula's weight to the ground network.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Semantics {
    /// Richardson & Domingos, as pracmln does: each true grounding of a weighted formula adds
    /// the formula's weight once. The factor is the *formula*; its clauses carry no weight
    /// ([`Clause::weight`] is `None`) and serve hard-constraint checking and SAT-style
    /// inference only.
    #[default]
    PerFormula,
    /// Alchemy: the formula is converted to clauses and its weight is split evenly among them
    /// (`w / n` each for `n` clauses); each clause is its own factor. For a formula that is
    /// not a single clause (e.g. a conjunction `A ^ B`) this is a *different* distribution from
    /// `PerFormula`: a world satisfying one conjunct gets part of the weight.
    AlchemyClauses,
}

/// A literal of a clause.
#[derive(Debug, Clone, PartialEq)]
pub enum Literal {
    /// `P(..)` (positive) or `!P(..)`.
    Atom {
        /// False for a negated atom.
        positive: bool,
        /// The atom.
        atom: Atom,
    },
    /// `t1 = t2` (positive) or `t1 != t2`.
    Equal {
        /// False for `!=`.
        positive: bool,
        /// Left term.
        left: Term,
        /// Right term.
        right: Term,
    },
    /// `EXIST vars (body)`, body in negation normal form (only `Atom`, `Equal`, `Not` directly
    /// above those two, `And`, `Or`, `Exists`, `Forall`). True iff the body holds for some
    /// constants of the bound variables.
    Exists {
        /// The bound variables.
        vars: Vec<VarId>,
        /// The body, in negation normal form.
        body: crate::model::Formula,
    },
    /// `FORALL vars (body)` inside an existential's scope (never at the top level of a clause,
    /// where universals become free variables), body in negation normal form.
    Forall {
        /// The bound variables.
        vars: Vec<VarId>,
        /// The body, in negation normal form.
        body: crate::model::Formula,
    },
}

/// A disjunction of literals from one formula.
#[derive(Debug, Clone, PartialEq)]
pub struct Clause {
    /// The formula it came from ([`crate::Model::formulas`] index).
    pub formula: FormulaId,
    /// The literals (no duplicates; a clause that is always true is dropped).
    pub literals: Vec<Literal>,
    /// Under [`Semantics::AlchemyClauses`]: the clause's share of the formula's weight
    /// (`Weight::Soft(w / n)`, or `Hard`/`Unspecified` as the formula's). Under
    /// [`Semantics::PerFormula`]: `None`, the weight belongs to the formula.
    pub weight: Option<Weight>,
}

/// The clausal form of a whole model.
#[derive(Debug, Clone, PartialEq)]
pub struct ClausalForm {
    /// The semantics the weights were attached with.
    pub semantics: Semantics,
    /// All clauses, formula by formula.
    pub clauses: Vec<Clause>,
    /// For each formula, the range of its clauses in `clauses` (an empty range for a formula
    /// that is always true).
    pub formula_clauses: Vec<std::ops::Range<usize>>,
}

/// The clause count above which a formula's conversion is refused (distribution is
/// exponential in the worst case).
pub const MAX_CLAUSES_PER_FORMULA: usize = 4096;
