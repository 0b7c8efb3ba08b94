//! Evidence: one [`Database`] per world of a `.db` file.

use crate::hash::FastMap;
use crate::model::{ConstantId, Domain, DomainId, Model, PredicateId};
use crate::span::Span;

/// A ground atom: a predicate applied to constants (each constant of the predicate's argument
/// domain, ids as in [`Database::domains`]).
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct GroundAtom {
    /// The predicate.
    pub predicate: PredicateId,
    /// One constant per argument.
    pub args: Vec<ConstantId>,
}

/// One world of evidence: the constants of every domain, the atoms known true and the atoms
/// known false (written `!P(..)`). Everything else is unknown; whether unknown means false
/// (closed world) or a query variable (open world) is the grounder's choice, per predicate.
///
/// Invariants: `domains` has one entry per domain of the model it was checked against, in the
/// same order; each starts with the model's constants under the same ids and continues with the
/// constants this world adds (only to open domains). An atom is never both true and false, and
/// no two true atoms share the values of all but a predicate's `!` argument.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Database {
    /// The domains as this world sees them (model constants first, then evidence constants).
    pub domains: Vec<Domain>,
    /// Atoms given as true, in file order.
    pub true_atoms: Vec<GroundAtom>,
    /// Atoms given as false (`!P(..)`), in file order.
    pub false_atoms: Vec<GroundAtom>,
    /// Where this world starts in its file (None if built in code).
    pub span: Option<Span>,
    truth: FastMap<GroundAtom, bool>,
    /// For predicates with a `!` argument: the true atom's arguments with the `!` argument
    /// blanked out, to find a second true value in constant time.
    block_keys: FastMap<GroundAtom, ConstantId>,
}

/// An inconsistency found when adding evidence in code.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum EvidenceError {
    /// The atom is already given with the other truth value.
    #[error("the atom is given both true and false")]
    Contradiction,
    /// Another value of the predicate's `!` argument is already true for the same other
    /// arguments.
    #[error("two values of a `!` argument are true for the same other arguments")]
    BlockViolation,
    /// Wrong number of arguments, or a constant id outside its domain.
    #[error("wrong number of arguments or a constant outside its domain")]
    BadAtom,
}

/// Why a world cannot be moved onto a model's domains ([`Database::rebase`]).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RebaseError {
    /// The world uses a constant that a closed domain of the model does not list.
    #[error("constant `{constant}` is not one of the constants of the domain `{domain}`")]
    NotInClosedDomain {
        /// The domain's name.
        domain: String,
        /// The constant.
        constant: String,
    },
    /// The world has another number of domains than the model (it was read against another
    /// model's declarations).
    #[error("the evidence has {world} domain(s) and the model {model}")]
    Domains {
        /// The world's domains.
        world: usize,
        /// The model's.
        model: usize,
    },
}

impl Database {
    /// An empty world over the model's domains (a copy of them, ready to be extended).
    pub fn new(model: &Model) -> Self {
        Database {
            domains: model.domains().to_vec(),
            ..Database::default()
        }
    }

    /// An empty world over the given domains (e.g. the domains of another world, or of a
    /// model extended in code). They must be the model's domains in order, possibly with more
    /// constants.
    pub fn from_domains(domains: Vec<Domain>) -> Self {
        Database {
            domains,
            ..Database::default()
        }
    }

    /// This world over `model`'s domains: each domain starts with the model's constants under
    /// the model's ids and goes on with this world's other constants in their order; every
    /// atom is moved by name. A world read against a model's declarations needs it before a
    /// model of the same declarations but other constants (a learned one, whose domains hold
    /// what its formulas mention) grounds it, since constant ids are per domain and per model.
    pub fn rebase(&self, model: &Model) -> Result<Database, RebaseError> {
        if self.domains.len() != model.domains().len() {
            return Err(RebaseError::Domains {
                world: self.domains.len(),
                model: model.domains().len(),
            });
        }
        let mut domains = model.domains().to_vec();
        let mut moved: Vec<Vec<ConstantId>> = Vec::with_capacity(domains.len());
        for (to, from) in domains.iter_mut().zip(&self.domains) {
            let ids = from
                .constants()
                .iter()
                .map(|c| match to.constant_id(c) {
                    Some(id) => Ok(id),
                    None if to.closed => Err(RebaseError::NotInClosedDomain {
                        domain: to.name().to_string(),
                        constant: c.clone(),
                    }),
                    None => Ok(to.intern(c.clone())),
                })
                .collect::<Result<Vec<_>, _>>()?;
            moved.push(ids);
        }
        let mut out = Database {
            span: self.span,
            ..Database::from_domains(domains)
        };
        for (atoms, value) in [(&self.true_atoms, true), (&self.false_atoms, false)] {
            for a in atoms {
                let args = model.predicate(a.predicate).args.iter().zip(&a.args);
                let atom = GroundAtom {
                    predicate: a.predicate,
                    args: args.map(|(d, c)| moved[d.index()][c.index()]).collect(),
                };
                // A consistent world moved constant by constant stays consistent.
                out.add(model, atom, value)
                    .expect("a consistent world stays consistent under a renaming");
            }
        }
        Ok(out)
    }

    /// Whether every domain of this world starts with `model`'s constants under the same ids
    /// (what grounding `model` on it relies on).
    pub fn extends(&self, model: &Model) -> bool {
        self.domains.len() == model.domains().len()
            && self
                .domains
                .iter()
                .zip(model.domains())
                .all(|(w, m)| w.len() >= m.len() && w.constants()[..m.len()] == *m.constants())
    }

    /// A copy without its span (for comparing worlds read from different texts).
    pub fn without_span(&self) -> Database {
        Database {
            span: None,
            ..self.clone()
        }
    }

    /// A domain of this world.
    pub fn domain(&self, id: DomainId) -> &Domain {
        &self.domains[id.index()]
    }

    /// The truth value the evidence gives an atom: `Some(true)`, `Some(false)`, or `None` if
    /// the atom is not mentioned.
    pub fn truth(&self, atom: &GroundAtom) -> Option<bool> {
        self.truth.get(atom).copied()
    }

    /// Adds an atom with a truth value, checking arity, constant ranges, contradictions and
    /// `!` arguments against `model`. Adding the same fact twice is harmless.
    pub fn add(
        &mut self,
        model: &Model,
        atom: GroundAtom,
        value: bool,
    ) -> Result<(), EvidenceError> {
        let predicate = model.predicate(atom.predicate);
        if predicate.args.len() != atom.args.len()
            || predicate
                .args
                .iter()
                .zip(&atom.args)
                .any(|(d, c)| c.index() >= self.domains[d.index()].len())
        {
            return Err(EvidenceError::BadAtom);
        }
        match self.truth.get(&atom) {
            Some(&v) if v == value => return Ok(()),
            Some(_) => return Err(EvidenceError::Contradiction),
            None => {}
        }
        if let (true, Some(block)) = (value, predicate.block) {
            let mut key = atom.clone();
            key.args[block] = ConstantId(u32::MAX);
            match self.block_keys.get(&key) {
                Some(&other) if other != atom.args[block] => {
                    return Err(EvidenceError::BlockViolation);
                }
                _ => {
                    self.block_keys.insert(key, atom.args[block]);
                }
            }
        }
        self.truth.insert(atom.clone(), value);
        if value {
            self.true_atoms.push(atom);
        } else {
            self.false_atoms.push(atom);
        }
        Ok(())
    }
}
