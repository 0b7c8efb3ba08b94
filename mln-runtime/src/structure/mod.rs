//! Structure learning: top-down beam search over clauses (Kok & Domingos 2005), focused on the
//! query predicates (every clause has a query literal, the score is the query's
//! discriminative objective), with per-constant `+` templates.
//!
//! ```text
//! learn_structure(decls, dbs, cfg)
//!   ├─ candidates::Space::base      the query's unit clause (its prior): always in the model
//!   ├─ candidates::Space::seeds     evidence ^ query unit templates, query-query links
//!   │                                (links off: a neighbour's evidence instead)
//!   ├─ search::Search::round        beam search for the one clause that gains most
//!   │    └─ score (in parallel)      clone the learner, add the clause's expansions, a few
//!   │                                L-BFGS iterations warm from the current weights
//!   ├─ accept                        that clause, relearned in full; repeat until none gains
//!   └─ prune                         drop clauses whose removal does not lower the score,
//!                                    then expanded formulas with |w| < min_weight
//! ```
//!
//! The score is [`Learner::objective`](crate::learn::Learner::objective): the exact conditional log-likelihood of the query
//! atoms given the evidence while no clause links two query atoms, and once one does, the
//! query atoms' conditional pseudo-log-likelihood (each query variable given the evidence and
//! the other query atoms), plus the weights' Gaussian log-prior; minus a penalty per weight
//! (`penalty`), which keeps the `+` expansions from fitting noise. Deterministic: candidates
//! are scored on their own copy of the learner and reduced in candidate order, so neither the
//! number of threads nor their timing changes the result (except through `time_limit`).

mod candidates;
mod clause;
mod search;

pub use clause::{Clause, Lit, Var};

use crate::learn::{LearnError, Prior};
use mln_syntax::{Database, Model};
use std::time::Duration;

/// The search method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StructMethod {
    /// Top-down beam search (Kok & Domingos 2005).
    #[default]
    Tdsl,
}

/// What to learn and how.
#[derive(Debug, Clone, PartialEq)]
pub struct StructConfig {
    /// The query predicates (Alchemy's `-ne`): the search is focused on them. Empty: an
    /// unfocused search scored by the weighted pseudo-log-likelihood of every predicate.
    pub query: Vec<String>,
    /// The search method.
    pub method: StructMethod,
    /// Clauses kept in the beam.
    pub beam: usize,
    /// Most literals in a clause.
    pub max_len: usize,
    /// Most variables in a clause.
    pub max_vars: usize,
    /// Domains of at most this many constants (closed ones, and `!` arguments) get `+`
    /// variables.
    pub max_plus_domain: usize,
    /// Candidates expanding to more formulas than this are not scored (and reported).
    pub max_expansions: usize,
    /// Expanded formulas whose final weight is below this in absolute value are dropped.
    pub min_weight: f64,
    /// Score penalty per learned weight (besides the held-out scoring).
    pub penalty: f64,
    /// The weights' prior; `None` for none.
    pub prior: Option<Prior>,
    /// L-BFGS iterations when scoring a candidate (warm start).
    pub candidate_iterations: usize,
    /// L-BFGS iterations of a full relearn.
    pub max_iterations: usize,
    /// The beam search for one clause stops when its best gain has not changed for this many
    /// iterations.
    pub unchanged_limit: usize,
    /// The least gain (in the held-out objective, nats) for a clause to be added.
    pub min_gain: f64,
    /// In one beam search, a longer clause replaces the best shorter one only when it gains
    /// `1 + refine_margin` times as much (0: Kok & Domingos' plain best gain).
    pub refine_margin: f64,
    /// Most clauses accepted (besides the query's unit clauses).
    pub max_clauses: usize,
    /// Stop with the best model so far after this long.
    pub time_limit: Option<Duration>,
    /// Seed for the sample of candidates when there are more than `max_candidates`.
    pub seed: u64,
    /// Most candidates scored per beam iteration (a seeded sample beyond that).
    pub max_candidates: usize,
    /// Focused: start from every `evidence ^ query` unit template that gains on its own
    /// (`shape(c, +s) ^ object(c, +o)`; tried one by one, kept if it raises the score by
    /// `min_gain`), before the beam search; they are pruned like any other clause.
    pub unit_templates: bool,
    /// Whether a clause may link two query atoms (`isLeftTo(a, b) ^ object(a, +x) ^
    /// object(b, +y)`). Off: every clause has one query atom, so an item's class is decided
    /// by its own evidence and its neighbours' (`isLeftTo(a, b) ^ hasCircle(b) ^
    /// object(a, +x)`), the items are independent given the evidence, and the score and the
    /// weights are the exact conditional likelihood rather than the pseudo-likelihood that
    /// overstates the coupling of linked items once all their classes are unknown. On: with
    /// a query of one `!` predicate and enough worlds to hold some out, the linked clauses
    /// found are kept only when inference on the held-out worlds, every class unknown, says
    /// they pay (and with the prior on their weights that it prefers).
    pub link_query_atoms: bool,
    /// The weight learner's grounding bound ([`crate::learn::LearnConfig::max_ground_clauses`]):
    /// a clause whose groundings over the training worlds pass it is refused, naming it.
    pub max_ground_clauses: u64,
}

impl Default for StructConfig {
    fn default() -> Self {
        StructConfig {
            query: Vec::new(),
            method: StructMethod::Tdsl,
            beam: 5,
            max_len: 4,
            max_vars: 4,
            max_plus_domain: 64,
            max_expansions: 1000,
            min_weight: 0.01,
            penalty: 0.0,
            prior: Some(Prior::DISCRIMINATIVE),
            candidate_iterations: 8,
            max_iterations: 200,
            unchanged_limit: 2,
            refine_margin: 1.0,
            min_gain: 0.5,
            max_clauses: 30,
            time_limit: None,
            seed: 1,
            max_candidates: 200,
            unit_templates: true,
            link_query_atoms: true,
            max_ground_clauses: crate::ground::DEFAULT_MAX_GROUND_CLAUSES,
        }
    }
}

/// Why structure learning could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StructError {
    /// From the weight learner.
    #[error(transparent)]
    Learn(#[from] LearnError),
    /// A bad setting.
    #[error("{0}")]
    Config(String),
    /// Inference on a held-out world failed while checking the linked clauses.
    #[error("checking the linked clauses on a held-out world: {0}")]
    Inference(String),
}

/// A report while learning.
#[derive(Debug, Clone, PartialEq)]
pub enum Progress {
    /// Candidates scored so far in this beam iteration.
    Scored {
        /// Scored.
        done: usize,
        /// In this iteration.
        total: usize,
        /// Best gain of this round so far.
        best_gain: f64,
        /// The model's current score.
        score: f64,
    },
    /// A clause was added.
    Accepted {
        /// The clause as text.
        clause: String,
        /// Its gain.
        gain: f64,
        /// The score after its full relearn.
        score: f64,
    },
    /// A clause was removed by the final pruning.
    Pruned {
        /// The clause as text.
        clause: String,
        /// The score after its removal.
        score: f64,
    },
}

/// The learned structure.
#[derive(Debug, Clone)]
pub struct StructResult {
    /// The declarations and the learned formulas (`+` expanded) with their weights.
    pub model: Model,
    /// The clauses kept, as text, in the order they were accepted.
    pub clauses: Vec<String>,
    /// The clauses kept.
    pub templates: Vec<Clause>,
    /// The score after the starting model and after each accepted clause (never decreasing).
    pub trace: Vec<f64>,
    /// The final score (penalised objective).
    pub score: f64,
    /// The time limit stopped the search: the model is the best found until then.
    pub timed_out: bool,
    /// Candidates scored.
    pub candidates_scored: usize,
    /// Things the user should know (skipped candidates, pruning).
    pub notes: Vec<String>,
}

/// Learns clauses and weights for the declarations (and any formulas, which are kept and
/// refined) of `decls` from the complete worlds `dbs`; `observe` hears of progress (from
/// several threads).
pub fn learn_structure(
    decls: &Model,
    dbs: &[Database],
    cfg: &StructConfig,
    observe: &(dyn Fn(&Progress) + Sync),
) -> Result<StructResult, StructError> {
    search::run(decls, dbs, cfg, observe)
}
