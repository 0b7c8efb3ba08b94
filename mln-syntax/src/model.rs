//! The checked, typed model: what a `.mln` file means once names are resolved.
//!
//! Everything is addressed by dense ids so that a grounder can use plain vectors:
//! [`DomainId`] indexes [`Model::domains`], [`PredicateId`] indexes [`Model::predicates`],
//! a [`ConstantId`] indexes the constants of *its own* domain (ids are dense per domain, starting
//! at 0), and a [`VarId`] indexes [`FormulaDef::variables`] of the formula it occurs in.
//!
//! A `Model` can be built and edited in code (structure learning adds and removes formulas, the
//! `mln!` macro reads it), and [`crate::print_model`] writes any `Model` back as `.mln` text.

use crate::hash::FastMap;
use crate::span::{SourceFile, Span};
use std::fmt;

/// Index of a domain (a type) in [`Model::domains`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct DomainId(pub u32);

/// Index of a predicate in [`Model::predicates`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct PredicateId(pub u32);

/// Index of a constant within its domain ([`Domain::constants`]); only meaningful together
/// with the domain it belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ConstantId(pub u32);

/// Index of a variable in [`FormulaDef::variables`] of the formula it occurs in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct VarId(pub u32);

/// Index of a formula in [`Model::formulas`].
pub type FormulaId = usize;

impl DomainId {
    /// The id as a vector index.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}
impl PredicateId {
    /// The id as a vector index.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}
impl ConstantId {
    /// The id as a vector index.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}
impl VarId {
    /// The id as a vector index.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// The syntax a file is written in. Auto-detected per file unless overridden in
/// [`crate::ParseOptions`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Dialect {
    /// Alchemy: variables start with a lower-case letter, constants with an upper-case letter
    /// or a digit, or are quoted; `+x`, `!=`.
    #[default]
    Alchemy,
    /// pracmln's PRACGrammar: variables are `?x`, constants may have any case; `+?x`, `=/=`,
    /// `#unique{+?a,+?b}`.
    Pracmln,
}

/// A domain (a type): an ordered list of constants, interned to dense [`ConstantId`]s.
///
/// Invariant: `constants[i]` has id `ConstantId(i)`; names are unique within the domain.
#[derive(Debug, Clone, PartialEq)]
pub struct Domain {
    name: String,
    constants: Vec<String>,
    index: FastMap<String, ConstantId>,
    /// A closed domain was enumerated in the `.mln` file (`person = {Anna, Bob}` or
    /// `time = {0,...,10}`): evidence may not add constants to it. An open domain (only named
    /// in predicate declarations) takes its constants from formulas and evidence.
    pub closed: bool,
    /// Where the domain was declared (its first mention), if it came from a file.
    pub span: Option<Span>,
}

impl Domain {
    /// An empty domain.
    pub fn new(name: impl Into<String>, closed: bool) -> Self {
        Domain {
            name: name.into(),
            constants: Vec::new(),
            index: FastMap::default(),
            closed,
            span: None,
        }
    }

    /// A domain holding `constants` in order (duplicates are interned once).
    pub fn with_constants<S: Into<String>>(
        name: impl Into<String>,
        closed: bool,
        constants: impl IntoIterator<Item = S>,
    ) -> Self {
        let mut domain = Domain::new(name, closed);
        for c in constants {
            domain.intern(c);
        }
        domain
    }

    /// The domain's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// All constants, in id order.
    pub fn constants(&self) -> &[String] {
        &self.constants
    }

    /// Number of constants.
    pub fn len(&self) -> usize {
        self.constants.len()
    }

    /// True if the domain has no constants.
    pub fn is_empty(&self) -> bool {
        self.constants.is_empty()
    }

    /// The id of a constant, if it belongs to the domain.
    pub fn constant_id(&self, name: &str) -> Option<ConstantId> {
        self.index.get(name).copied()
    }

    /// The name of a constant. Panics if `id` is not of this domain.
    pub fn constant_name(&self, id: ConstantId) -> &str {
        &self.constants[id.index()]
    }

    /// The id of `name`, adding it at the end if it is new (regardless of `closed`: callers
    /// that must respect closedness check it first).
    pub fn intern(&mut self, name: impl Into<String>) -> ConstantId {
        let name = name.into();
        if let Some(&id) = self.index.get(&name) {
            return id;
        }
        let id = ConstantId(self.constants.len() as u32);
        self.index.insert(name.clone(), id);
        self.constants.push(name);
        id
    }
}

/// A predicate declaration: `Friends(person, person)`, `object(cluster, object!)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Predicate {
    /// The predicate's name (case-sensitive).
    pub name: String,
    /// The domain of each argument.
    pub args: Vec<DomainId>,
    /// The argument marked `!` (functional/block argument): for each combination of the other
    /// arguments exactly one value of this argument is true.
    pub block: Option<usize>,
    /// Where it was declared, if it came from a file.
    pub span: Option<Span>,
}

impl Predicate {
    /// Number of arguments.
    pub fn arity(&self) -> usize {
        self.args.len()
    }
}

/// The weight of a formula.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Weight {
    /// A finite or infinite number (`1.5`, `log(0.9)`, `logx(0)` = -inf, `-inf`).
    Soft(f64),
    /// A hard formula (written with a trailing `.` and no weight): must hold in every world.
    Hard,
    /// No weight was written: the formula's weight is to be learned; it counts as 0 until then.
    Unspecified,
}

impl Weight {
    /// The numeric value: `Soft(w)` is `w`, `Hard` is `+inf`, `Unspecified` is 0.
    pub fn value(self) -> f64 {
        match self {
            Weight::Soft(w) => w,
            Weight::Hard => f64::INFINITY,
            Weight::Unspecified => 0.0,
        }
    }

    /// True for [`Weight::Hard`].
    pub fn is_hard(self) -> bool {
        matches!(self, Weight::Hard)
    }
}

/// A term in a checked formula: a variable of the formula or a constant of a domain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Term {
    /// A variable, an index into [`FormulaDef::variables`].
    Var(VarId),
    /// A constant of `domain`.
    Const {
        /// The constant's domain.
        domain: DomainId,
        /// The constant's id within `domain`.
        id: ConstantId,
    },
}

/// An atom `P(t1, ..., tn)` with resolved predicate and terms.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Atom {
    /// The predicate.
    pub predicate: PredicateId,
    /// One term per argument; each term's domain is the predicate's argument domain.
    pub args: Vec<Term>,
}

/// A checked formula. Connectives have their Alchemy precedence in text
/// (`!` > `^` > `v` > `=>` > `<=>`, quantifiers scope as far right as possible);
/// the tree is exact (no implicit flattening of parenthesised sub-formulas).
///
/// Invariant: `And` and `Or` have at least two children.
#[derive(Debug, Clone, PartialEq)]
pub enum Formula {
    /// An atom.
    Atom(Atom),
    /// `t1 = t2` (`t1 != t2` and `t1 =/= t2` are `Not(Equal(..))`).
    Equal(Term, Term),
    /// `!F`.
    Not(Box<Formula>),
    /// `F1 ^ F2 ^ ...` (one chain in the text).
    And(Vec<Formula>),
    /// `F1 v F2 v ...` (one chain in the text).
    Or(Vec<Formula>),
    /// `F1 => F2`.
    Implies(Box<Formula>, Box<Formula>),
    /// `F1 <=> F2`.
    Equiv(Box<Formula>, Box<Formula>),
    /// `EXIST x,y (F)`: the variables are bound (their [`Variable::quantified`] is true).
    Exists(Vec<VarId>, Box<Formula>),
    /// `FORALL x,y (F)`.
    Forall(Vec<VarId>, Box<Formula>),
}

/// A variable of a formula.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Variable {
    /// Its name as written, without `?` or `+` (names may repeat for variables bound by
    /// different quantifiers).
    pub name: String,
    /// Its type, inferred from the predicate arguments it fills.
    pub domain: DomainId,
    /// Written `+x` (`+?x`): the formula stands for one formula per constant of the domain,
    /// each with its own weight; see [`crate::expand_per_constant`].
    pub per_constant: bool,
    /// Bound by `EXIST` or `FORALL` (otherwise free, i.e. implicitly universal).
    pub quantified: bool,
}

/// One formula of a model, with its variables and weight.
#[derive(Debug, Clone, PartialEq)]
pub struct FormulaDef {
    /// The formula.
    pub formula: Formula,
    /// Its variables; [`VarId`]s in `formula` index this list.
    pub variables: Vec<Variable>,
    /// Its weight.
    pub weight: Weight,
    /// Groups of per-constant variables that must take pairwise distinct constants when the
    /// formula is expanded (`#unique{+?a,+?b}` before the formula).
    pub unique: Vec<Vec<VarId>>,
    /// `#fixweight` before the formula: a learner must keep this weight as it is.
    pub fixed_weight: bool,
    /// Where the formula was written, if it came from a file.
    pub span: Option<Span>,
}

impl FormulaDef {
    /// A formula with the given variables and weight, no `#unique`/`#fixweight`, no span.
    pub fn new(formula: Formula, variables: Vec<Variable>, weight: Weight) -> Self {
        FormulaDef {
            formula,
            variables,
            weight,
            unique: Vec::new(),
            fixed_weight: false,
            span: None,
        }
    }

    /// The free (implicitly universally quantified) variables, in id order. A grounding of the
    /// formula is an assignment of a constant to each of them.
    pub fn free_variables(&self) -> Vec<VarId> {
        (0..self.variables.len() as u32)
            .map(VarId)
            .filter(|v| !self.variables[v.index()].quantified)
            .collect()
    }

    /// True if some variable is written `+x`.
    pub fn has_per_constant_variables(&self) -> bool {
        self.variables.iter().any(|v| v.per_constant)
    }
}

/// A checked model: domains, predicates and weighted formulas.
///
/// Domains and predicates are reached through methods that keep the name indexes in step;
/// formulas are a plain public vector (add, remove, reorder freely).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Model {
    domains: Vec<Domain>,
    domain_index: FastMap<String, DomainId>,
    predicates: Vec<Predicate>,
    predicate_index: FastMap<String, PredicateId>,
    /// The weighted formulas, in file order.
    pub formulas: Vec<FormulaDef>,
    /// The dialect the (main) file was written in; the printer writes this dialect by default.
    pub dialect: Dialect,
    /// The files the model was read from ([`Span::file`] indexes this list), the main file
    /// first, then `#include`d files. Empty for a model built in code.
    pub files: Vec<SourceFile>,
}

/// An error from editing a [`Model`] in code.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ModelError {
    /// A domain of that name exists already.
    #[error("domain `{0}` is declared twice")]
    DuplicateDomain(String),
    /// A predicate of that name exists already.
    #[error("predicate `{0}` is declared twice")]
    DuplicatePredicate(String),
    /// A predicate refers to a domain id that does not exist, or its block index is out of range.
    #[error("predicate `{0}` refers to an unknown domain or has a bad `!` argument index")]
    BadPredicate(String),
}

impl Model {
    /// An empty model.
    pub fn new() -> Self {
        Model::default()
    }

    /// All domains, indexed by [`DomainId`].
    pub fn domains(&self) -> &[Domain] {
        &self.domains
    }

    /// A domain by id. Panics if the id is out of range.
    pub fn domain(&self, id: DomainId) -> &Domain {
        &self.domains[id.index()]
    }

    /// A domain by id, mutably (to add constants; the name cannot change).
    pub fn domain_mut(&mut self, id: DomainId) -> &mut Domain {
        &mut self.domains[id.index()]
    }

    /// Per domain: whether every world sees all its constants (those of all the worlds read
    /// together), rather than only the constants it mentions. A closed domain lists its
    /// constants for every world. An open one is shared when it holds values: the `!`
    /// argument of a predicate (the classes) and any domain that is not an individual of a
    /// world. Individuals are the other arguments of a `!` predicate (the `cluster` of
    /// `object(cluster, object!)`) and any domain two arguments of one predicate relate
    /// (`Friends(person, person)`): a world's items are its own, and another world's `C7` is
    /// no item of this one. So `shape(cluster, shape)` with `shape` left to the data knows
    /// every shape the data uses, in every world, as it would had the `.mln` listed them
    /// (Alchemy's and pracmln's rule: a domain is the constants the evidence uses).
    pub fn shared_domains(&self) -> Vec<bool> {
        let mut block = vec![false; self.domains.len()];
        let mut individual = vec![false; self.domains.len()];
        for p in &self.predicates {
            for (i, d) in p.args.iter().enumerate() {
                match p.block {
                    Some(b) if b == i => block[d.index()] = true,
                    Some(_) => individual[d.index()] = true,
                    None => {}
                }
                if p.args[..i].contains(d) {
                    individual[d.index()] = true;
                }
            }
        }
        self.domains
            .iter()
            .enumerate()
            .map(|(d, dom)| dom.closed || block[d] || !individual[d])
            .collect()
    }

    /// The id of the domain called `name`.
    pub fn domain_id(&self, name: &str) -> Option<DomainId> {
        self.domain_index.get(name).copied()
    }

    /// Adds a domain; fails if the name is taken.
    pub fn add_domain(&mut self, domain: Domain) -> Result<DomainId, ModelError> {
        if self.domain_index.contains_key(domain.name()) {
            return Err(ModelError::DuplicateDomain(domain.name().to_string()));
        }
        let id = DomainId(self.domains.len() as u32);
        self.domain_index.insert(domain.name().to_string(), id);
        self.domains.push(domain);
        Ok(id)
    }

    /// The id of the domain called `name`, adding an empty open domain if there is none.
    pub fn domain_or_insert(&mut self, name: &str) -> DomainId {
        match self.domain_id(name) {
            Some(id) => id,
            None => self
                .add_domain(Domain::new(name, false))
                .expect("name was checked to be free"),
        }
    }

    /// All predicates, indexed by [`PredicateId`].
    pub fn predicates(&self) -> &[Predicate] {
        &self.predicates
    }

    /// A predicate by id. Panics if the id is out of range.
    pub fn predicate(&self, id: PredicateId) -> &Predicate {
        &self.predicates[id.index()]
    }

    /// The id of the predicate called `name`.
    pub fn predicate_id(&self, name: &str) -> Option<PredicateId> {
        self.predicate_index.get(name).copied()
    }

    /// Adds a predicate; fails if the name is taken or it refers to unknown domains.
    pub fn add_predicate(&mut self, predicate: Predicate) -> Result<PredicateId, ModelError> {
        if self.predicate_index.contains_key(&predicate.name) {
            return Err(ModelError::DuplicatePredicate(predicate.name));
        }
        let bad_domain = predicate
            .args
            .iter()
            .any(|d| d.index() >= self.domains.len());
        let bad_block = predicate.block.is_some_and(|b| b >= predicate.args.len());
        if bad_domain || bad_block {
            return Err(ModelError::BadPredicate(predicate.name));
        }
        let id = PredicateId(self.predicates.len() as u32);
        self.predicate_index.insert(predicate.name.clone(), id);
        self.predicates.push(predicate);
        Ok(id)
    }

    /// Replaces all domains at once (same names in the same order, possibly more constants),
    /// e.g. by a database's extended domains.
    pub(crate) fn replace_domains(&mut self, domains: Vec<Domain>) {
        debug_assert!(
            domains
                .iter()
                .zip(&self.domains)
                .all(|(a, b)| a.name() == b.name())
        );
        self.domains = domains;
    }

    /// The domain of a term occurring in `formula`.
    pub fn term_domain(formula: &FormulaDef, term: Term) -> DomainId {
        match term {
            Term::Var(v) => formula.variables[v.index()].domain,
            Term::Const { domain, .. } => domain,
        }
    }

    /// A copy with every span and the source files removed: two models that mean the same
    /// compare equal after this (used by the printer round-trip tests).
    pub fn without_spans(&self) -> Model {
        let mut m = self.clone();
        m.files.clear();
        for d in &mut m.domains {
            d.span = None;
        }
        for p in &mut m.predicates {
            p.span = None;
        }
        for f in &mut m.formulas {
            f.span = None;
        }
        m
    }

    /// The domains with their spans removed (as a model printed and parsed again has them).
    pub(crate) fn domains_without_spans(&self) -> Vec<Domain> {
        let mut domains = self.domains.clone();
        for d in &mut domains {
            d.span = None;
        }
        domains
    }

    /// A diagnostic located at `span` of one of the model's files (for errors found later,
    /// e.g. while grounding); without a span or files, a diagnostic with no location.
    pub fn diagnostic(&self, span: Option<Span>, message: impl Into<String>) -> crate::Diagnostic {
        match span.and_then(|s| self.files.get(s.file.0 as usize).map(|f| (s, f))) {
            Some((span, file)) => crate::Diagnostic::at(file, span, message),
            None => crate::Diagnostic::unlocated(message),
        }
    }
}

impl fmt::Display for Model {
    /// The model as `.mln` text in its own dialect (see [`crate::print_model`]).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&crate::print::print_model(self, self.dialect))
    }
}
