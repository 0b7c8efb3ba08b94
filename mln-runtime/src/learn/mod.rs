//! Weight learning over complete training worlds: pseudo-log-likelihood (per atom, per block,
//! Alchemy's weighted variant) and the exact conditional log-likelihood of query predicates
//! whose blocks are independent given the evidence, with a Gaussian prior, optimised by
//! L-BFGS.
//!
//! Fast by construction: every objective above is a sum over *scored variables* (an atom, or
//! a `!` block) of `log P(variable = data value | everything else)`, which depends on the
//! weights only through how each formula's true-grounding count changes when that variable
//! changes. The `counts` module computes those differences once per (formula, world), sparsely; an
//! evaluation is then a scatter, one pass over the variables, and a gather. Counts are kept
//! per formula, so that [`Learner::add_formula`] and [`Learner::remove_formula`] (what
//! structure learning does in its inner loop) cost only that formula's grounding, and a
//! re-optimisation starts from the current weights. Worlds are evaluated in parallel.
//!
//! ```text
//! Learner::new(model, dbs, cfg)      expand `+` formulas over the training constants,
//!   ├─ world::TrainingWorld          lay out each world (bitsets, variables),
//!   └─ counts::count_formula         count every formula in every world (rayon over worlds)
//! Learner::optimise()                L-BFGS over objective::WorldState::evaluate + prior
//!   └─ objective::WorldState::compile  flat per-world layout, identical variables merged
//! Learner::model()                   the model with the learned weights
//! ```
//!
//! Semantics: a formula's weight counts once per true grounding of the whole formula
//! (Richardson & Domingos, pracmln), i.e. [`mln_syntax::Semantics::PerFormula`].

mod conjunction;
mod counts;
pub mod field_data;
pub mod lbfgs;
mod linked;
mod objective;
pub mod sampled;
pub mod synthetic;
mod world;

pub use lbfgs::{Iteration, LbfgsConfig, Minimum, Stop};
pub use sampled::SampledConfig;

use counts::{Entries, count_formula};
use mln_syntax::{ConstantId, Database, Domain, FormulaDef, Model, Term, Weight};
use objective::{Role, WorldState};
use rayon::prelude::*;
use std::sync::Arc;
use world::TrainingWorld;

/// Training worlds evaluated by one parallel task (fixed, so that the order of summation, and
/// with it every bit of the result, does not depend on the number of threads).
const WORLDS_PER_TASK: usize = 4;

/// The objective.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// Pseudo-log-likelihood over every ground atom, each atom its own variable (`!` blocks
    /// are ignored: their atoms are flipped one at a time).
    Pll,
    /// Alchemy's weighted pseudo-log-likelihood: blocks as variables, each predicate's terms
    /// weighted by one over its number of variables (ground atoms, or blocks) in the world.
    #[default]
    Wpll,
    /// pracmln's block pseudo-log-likelihood: each `!` block is one variable (which of its
    /// values is true), every other atom its own variable; unweighted. Equal to [`Method::Pll`]
    /// on models without blocks.
    Bpll,
    /// Discriminative: the conditional log-likelihood of the query predicates given all
    /// others. Exact when no formula links two query variables (then it factorises into the
    /// query variables' conditionals given the evidence); when formulas link them, exact by
    /// enumerating each connected component of linked query variables if every component has
    /// at most [`LearnConfig::max_component_states`] joint states, and otherwise from MC-SAT
    /// expected counts.
    Cll,
    /// Discriminative pseudo-log-likelihood (pracmln's DPLL): each query atom given the
    /// evidence and the training values of every other query atom.
    Dpll,
    /// Discriminative block pseudo-log-likelihood (pracmln's DBPLL): each query `!` block (or
    /// query atom outside blocks) given the evidence and the training values of the other
    /// query atoms. Convex, deterministic and fast whether or not formulas link query atoms.
    Dbpll,
}

impl Method {
    /// Whether the objective is conditional on the evidence (needs query predicates).
    pub fn is_discriminative(self) -> bool {
        matches!(self, Method::Cll | Method::Dpll | Method::Dbpll)
    }
}

/// A Gaussian prior on every learned weight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prior {
    /// Mean.
    pub mean: f64,
    /// Standard deviation.
    pub stdev: f64,
}

impl Prior {
    /// Alchemy's default for generative learning (mean 0, standard deviation 100).
    pub const GENERATIVE: Prior = Prior {
        mean: 0.0,
        stdev: 100.0,
    };
    /// Alchemy's default for discriminative learning (mean 0, standard deviation 2).
    pub const DISCRIMINATIVE: Prior = Prior {
        mean: 0.0,
        stdev: 2.0,
    };
}

/// What to learn and how.
#[derive(Debug, Clone, PartialEq)]
pub struct LearnConfig {
    /// The objective.
    pub method: Method,
    /// Query predicates (names) for [`Method::Cll`] (Alchemy's `-ne`).
    pub query: Vec<String>,
    /// The prior; `None` for none.
    pub prior: Option<Prior>,
    /// The prior's standard deviation on the weights of formulas that link two query atoms,
    /// as a share of [`LearnConfig::prior`]'s (1: the same prior). A pseudo-likelihood fits
    /// each item's class given its neighbours' true classes, so it overrates links that
    /// inference will read from guessed neighbours; a tighter prior on them is the remedy
    /// the structure learner chooses on held-out worlds.
    pub link_prior_scale: f64,
    /// The optimiser.
    pub lbfgs: LbfgsConfig,
    /// MC-SAT learning, used for [`Method::Cll`] when formulas link query atoms into a
    /// component too large to enumerate.
    pub sampled: SampledConfig,
    /// Most joint states of one component of linked query variables for which
    /// [`Method::Cll`] enumerates the exact conditional likelihood.
    pub max_component_states: u64,
    /// Most groundings to count, over every formula and training world (each grounding
    /// weighted by the ground atoms its `EXIST`/`FORALL` expand into), checked before any is
    /// counted: the same guard as inference's `--max-ground-clauses`.
    pub max_ground_clauses: u64,
}

/// Default of [`LearnConfig::max_component_states`]: two 20-value blocks (400 states) and
/// a dozen linked binary atoms enumerate; three 20-value blocks (8,000) too.
pub const MAX_COMPONENT_STATES: u64 = 1 << 13;

impl Default for LearnConfig {
    fn default() -> Self {
        LearnConfig {
            method: Method::Wpll,
            query: Vec::new(),
            prior: Some(Prior::GENERATIVE),
            link_prior_scale: 1.0,
            lbfgs: LbfgsConfig::default(),
            sampled: SampledConfig::default(),
            max_component_states: MAX_COMPONENT_STATES,
            max_ground_clauses: crate::ground::DEFAULT_MAX_GROUND_CLAUSES,
        }
    }
}

/// Why learning could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LearnError {
    /// No training database was given.
    #[error("no training databases")]
    NoDatabases,
    /// A query predicate name is not declared.
    #[error("unknown query predicate `{0}`")]
    UnknownPredicate(String),
    /// Discriminative learning without query predicates.
    #[error("discriminative learning needs query predicates (-ne)")]
    NoQuery,
    /// A world or formula is too large.
    #[error("{0}")]
    TooLarge(String),
    /// An error from the language crate (expansion).
    #[error("{0}")]
    Syntax(String),
    /// A formula that cannot be added here.
    #[error("{0}")]
    BadFormula(String),
    /// The exact conditional likelihood does not apply.
    #[error("{0}")]
    Unsupported(String),
}

/// What adding one formula would have warned about (summed up per template).
#[derive(Debug, Default)]
struct Notice {
    /// Why it links query atoms.
    linked: Option<String>,
    /// Every grounding is fixed by the evidence.
    fixed: bool,
}

/// A sampled gradient and the variance of each count, per parameter.
type GradientAndVariance = (Vec<f64>, Vec<f64>);

/// A formula in a [`Learner`]: stable across additions and removals of other formulas.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct FormulaHandle(pub usize);

#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Learned,
    Fixed,
    Hard(i32),
}

#[derive(Debug, Clone)]
struct Slot {
    /// Shared by the learner's clones.
    def: Arc<FormulaDef>,
    kind: Kind,
    weight: f64,
    /// Counts per world (shared by the learner's clones: a structure search clones the
    /// learner per candidate).
    counts: Arc<Vec<Entries>>,
    /// Per world, the groundings that depend on query atoms (formulas linking query atoms
    /// only; made on demand for the enumerated conditional likelihood).
    deps: Option<Arc<Vec<Vec<linked::Dep>>>>,
    /// Groundings reading a query atom, per world (sampled learning only; made on demand).
    query: Option<Vec<sampled::QueryGroundings>>,
    /// It links query atoms.
    linked: bool,
}

/// The result of [`Learner::optimise`].
#[derive(Debug, Clone, PartialEq)]
pub struct LearnResult {
    /// The maximised objective (log-(pseudo-)likelihood plus log-prior, up to the prior's
    /// constant).
    pub objective: f64,
    /// The optimiser's report (it minimises the negated objective).
    pub minimum: Minimum,
    /// Which objective ran.
    pub kind: ObjectiveKind,
}

impl LearnResult {
    /// Whether the optimiser reached an optimum: L-BFGS stopped on a small gradient or on no
    /// further progress, or its line search failed at the limit of floating point with a
    /// small gradient; sampled learning stopped because its averaged gradient was within
    /// sampling noise of zero.
    pub fn converged(&self) -> bool {
        match self.minimum.stop {
            Stop::Gradient | Stop::NoProgress => true,
            Stop::LineSearch => self.minimum.gradient_norm <= 1e-4 * self.minimum.f.abs().max(1.0),
            Stop::MaxIterations => false,
        }
    }
}

/// Which objective a [`Learner`] optimises (what `mlnc learnwts` reports).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObjectiveKind {
    /// A generative pseudo-likelihood ([`Method::Pll`], [`Method::Bpll`], [`Method::Wpll`]).
    PseudoLikelihood(Method),
    /// A discriminative pseudo-likelihood ([`Method::Dpll`], [`Method::Dbpll`]).
    DiscriminativePseudoLikelihood(Method),
    /// The exact conditional likelihood, query variables independent given the evidence.
    CllIndependent,
    /// The exact conditional likelihood, enumerated per component of linked query
    /// variables.
    CllEnumerated {
        /// Components, all worlds.
        components: usize,
        /// Joint states of the largest.
        largest: u64,
    },
    /// The conditional likelihood's gradient from MC-SAT samples: some component is too
    /// large to enumerate.
    CllSampled {
        /// Joint states of the largest component (saturated at `u64::MAX`).
        largest: u64,
        /// The enumeration limit.
        limit: u64,
    },
}

impl std::fmt::Display for ObjectiveKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            ObjectiveKind::PseudoLikelihood(m) => write!(f, "{m:?} (pseudo-log-likelihood)"),
            ObjectiveKind::DiscriminativePseudoLikelihood(m) => write!(
                f,
                "{m:?} (discriminative pseudo-log-likelihood: each query {} given the evidence \
                 and the training values of the other query atoms)",
                if m == Method::Dbpll { "block" } else { "atom" }
            ),
            ObjectiveKind::CllIndependent => write!(
                f,
                "CLL (exact conditional log-likelihood; query variables independent given the evidence)"
            ),
            ObjectiveKind::CllEnumerated {
                components,
                largest,
            } => write!(
                f,
                "CLL (exact conditional log-likelihood, enumerated over {components} component(s) \
                 of linked query variables, the largest with {largest} joint states)"
            ),
            ObjectiveKind::CllSampled { largest, limit } => {
                let size = match largest {
                    u64::MAX => "too many".to_string(),
                    n => n.to_string(),
                };
                write!(
                    f,
                    "CLL from MC-SAT expected counts (a component of linked query variables has \
                     {size} joint states, above the enumeration limit {limit}); the objective \
                     reported is the query atoms' block pseudo-log-likelihood"
                )
            }
        }
    }
}

/// Figures about the learner's cached counts.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CountStats {
    /// Worlds.
    pub worlds: usize,
    /// Formulas.
    pub formulas: usize,
    /// Stored count differences, all formulas and worlds.
    pub entries: usize,
    /// Scored variables with counts (all worlds).
    pub active_variables: usize,
    /// Groundings enumerated (all formulas and worlds).
    pub groundings: u64,
    /// Classes of identical variables evaluated (all worlds; 0 before the first evaluation).
    pub classes: usize,
    /// Count differences after merging identical variables (what an evaluation reads).
    pub compiled_entries: usize,
}

/// A weight learner over fixed training worlds; formulas can be added and removed.
#[derive(Debug, Clone)]
pub struct Learner {
    /// The expanded model over the union domains, without formulas.
    model: Model,
    /// The input model without formulas: the declarations the output keeps.
    declared: Model,
    worlds: Vec<WorldState>,
    scored: Vec<bool>,
    scales: Vec<Vec<f64>>,
    slots: Vec<Option<Slot>>,
    cfg: LearnConfig,
    warnings: Vec<String>,
    /// The training worlds (kept for sampled learning's evidence).
    dbs: Vec<Database>,
    /// Formulas that link query atoms: the conditional likelihood is enumerated per
    /// component, or sampled.
    linked: usize,
    /// Per world, the enumerated conditional likelihood (made on demand when formulas link
    /// query atoms), or the size of a component too large for it.
    exact: Option<Result<Vec<linked::Layout>, u64>>,
}

impl Learner {
    /// Prepares learning `model`'s weights from the complete worlds `dbs` (closed world: an
    /// atom not given true is false). `+` formulas are expanded over the constants of all
    /// training worlds; every formula is counted in every world.
    pub fn new(model: &Model, dbs: &[Database], cfg: &LearnConfig) -> Result<Learner, LearnError> {
        if dbs.is_empty() {
            return Err(LearnError::NoDatabases);
        }
        // Every world sees every shared constant (shapes, classes), in one order.
        let (_, shared_worlds) = mln_syntax::share_constants(model, dbs)
            .map_err(|e| LearnError::Syntax(e.to_string()))?;
        let dbs = &shared_worlds[..];
        let union = world::union_domains(model, dbs);
        let expanded = mln_syntax::expand_per_constant(model, &union)
            .map_err(|e| LearnError::Syntax(e.to_string()))?;
        let np = model.predicates().len();
        // Every query name is checked, whatever the method (a misspelt `-ne` of generative
        // learning, which scores every predicate, would otherwise pass without a word).
        if let Some(name) = cfg.query.iter().find(|q| model.predicate_id(q).is_none()) {
            return Err(LearnError::UnknownPredicate(name.clone()));
        }
        let scored = match cfg.method {
            Method::Cll | Method::Dpll | Method::Dbpll => {
                if cfg.query.is_empty() {
                    return Err(LearnError::NoQuery);
                }
                let mut s = vec![false; np];
                for name in &cfg.query {
                    let p = model
                        .predicate_id(name)
                        .ok_or_else(|| LearnError::UnknownPredicate(name.clone()))?;
                    s[p.index()] = true;
                }
                s
            }
            _ => vec![true; np],
        };
        let use_blocks = !matches!(cfg.method, Method::Pll | Method::Dpll);
        let built: Result<Vec<TrainingWorld>, LearnError> = dbs
            .par_iter()
            .map(|db| TrainingWorld::new(&expanded, db, use_blocks))
            .collect();
        let built = built?;
        let mut warnings = Vec::new();
        let valueless: usize = built
            .iter()
            .zip(&scored)
            .map(|(w, _)| {
                w.preds
                    .iter()
                    .enumerate()
                    .filter(|(p, _)| scored[*p])
                    .map(|(_, l)| l.value.iter().filter(|&&v| v == world::NO_VALUE).count())
                    .sum::<usize>()
            })
            .sum();
        if valueless > 0 {
            warnings.push(format!(
                "{valueless} `!` block(s) have no true value in the training data; they are not scored"
            ));
        }
        let scales: Vec<Vec<f64>> = built
            .iter()
            .map(|w| {
                w.preds
                    .iter()
                    .map(|l| match cfg.method {
                        Method::Wpll if l.n_vars > 0 => 1.0 / l.n_vars as f64,
                        _ => 1.0,
                    })
                    .collect()
            })
            .collect();
        let worlds = built
            .into_iter()
            .zip(&scales)
            .map(|(w, s)| WorldState::new(w, &scored, s))
            .collect();
        let mut out_model = expanded.clone();
        out_model.formulas.clear();
        let mut declared = model.clone();
        declared.formulas.clear();
        let mut learner = Learner {
            model: out_model,
            declared,
            worlds,
            scored,
            scales,
            slots: Vec::new(),
            cfg: cfg.clone(),
            warnings,
            dbs: if cfg.method == Method::Cll {
                dbs.to_vec()
            } else {
                Vec::new()
            },
            linked: 0,
            exact: None,
        };
        // The whole model's size first, so that a model too large is refused at once.
        let mut total = 0u128;
        for (i, def) in expanded.formulas.iter().enumerate() {
            let size = learner.grounding_size(def);
            learner.check_size(def, i, size)?;
            total = total.saturating_add(size);
        }
        if total > learner.cfg.max_ground_clauses as u128 {
            return Err(LearnError::TooLarge(format!(
                "the {} formula(s) have about {total} groundings over the {} training world(s), \
                 more than the limit of {}; raise it with --max-ground-clauses",
                expanded.formulas.len(),
                learner.worlds.len(),
                learner.cfg.max_ground_clauses
            )));
        }
        for def in expanded.formulas {
            learner.add_formula(def)?;
        }
        Ok(learner)
    }

    /// The groundings of `def` over every training world, each weighted by the ground atoms
    /// its quantifiers expand into (saturating): what counting it costs.
    fn grounding_size(&self, def: &FormulaDef) -> u128 {
        let free = def.free_variables();
        let quantified = def.variables.iter().any(|v| v.quantified);
        self.worlds
            .iter()
            .map(|ws| {
                let sizes = &ws.world.sizes;
                let n = free
                    .iter()
                    .map(|v| sizes[def.variables[v.index()].domain.index()] as u128)
                    .fold(1u128, u128::saturating_mul);
                let per = if quantified {
                    crate::ground::expansion_size(&def.formula, def, sizes)
                } else {
                    1
                };
                n.saturating_mul(per)
            })
            .fold(0u128, u128::saturating_add)
    }

    /// An error naming formula `def` (number `index`) if its `size` passes the limit.
    fn check_size(&self, def: &FormulaDef, index: usize, size: u128) -> Result<(), LearnError> {
        let limit = self.cfg.max_ground_clauses;
        if size <= limit as u128 {
            return Ok(());
        }
        let size = if size == u128::MAX {
            "more than 2^127".to_string()
        } else {
            size.to_string()
        };
        let place = def
            .span
            .map(|sp| self.declared.diagnostic(Some(sp), ""))
            .filter(|d| !d.file.is_empty())
            .map(|d| format!(" (at {}:{}:{})", d.file, d.line, d.column))
            .unwrap_or_default();
        let what = self.describe(def, index);
        let what: String = if what.chars().count() > 100 {
            what.chars().take(97).chain("...".chars()).collect()
        } else {
            what
        };
        Err(LearnError::TooLarge(format!(
            "{what}{place} has {size} groundings to count over the {} training world(s) \
             (expanding its EXIST/FORALL, if any), more than the limit of {limit}; raise it with \
             --max-ground-clauses",
            self.worlds.len()
        )))
    }

    /// Adds a formula (no `+` variables; constants in the ids of [`Learner::domains`]) and
    /// counts it in every world. Its initial weight is the formula's (0 if unspecified).
    pub fn add_formula(&mut self, def: FormulaDef) -> Result<FormulaHandle, LearnError> {
        if def.has_per_constant_variables() {
            return Err(LearnError::BadFormula(
                "a formula with `+` variables must be expanded before it is added".into(),
            ));
        }
        self.check_size(&def, self.slots.len(), self.grounding_size(&def))?;
        let counts = self.count(&def);
        let (h, _) = self.push_slot(def, counts, true);
        Ok(h)
    }

    /// Adds a formula that may have `+` variables: its expansions over [`Learner::domains`]
    /// (in the order of [`mln_syntax::expand_per_constant`]), each as by
    /// [`Learner::add_formula`]. A conjunction of literals is counted once for all its
    /// expansions (one pass over its groundings per world, evidence literals first); the
    /// warnings about its expansions are summed up in one per template.
    pub fn add_template(&mut self, def: FormulaDef) -> Result<Vec<FormulaHandle>, LearnError> {
        self.add_template_over(def, &[])
    }

    /// [`Learner::add_template`], with the `+` variables of some domains taking only some of
    /// their constants: `only[d]`, when given, lists the ids (in [`Learner::domains`]) that a
    /// `+` variable of domain `d` takes, in increasing order; a domain past the end of `only`,
    /// or `None`, takes all. Expansions keep the order of [`mln_syntax::expand_per_constant`]
    /// over the restricted domains. (The structure learner's rule for a domain too large to
    /// expand in full: its frequent constants only.)
    pub fn add_template_over(
        &mut self,
        def: FormulaDef,
        only: &[Option<Vec<ConstantId>>],
    ) -> Result<Vec<FormulaHandle>, LearnError> {
        if !def.has_per_constant_variables() {
            return Ok(vec![self.add_formula(def)?]);
        }
        let union = self.model.domains().to_vec();
        let restricted: Vec<Domain> = union
            .iter()
            .enumerate()
            .map(|(d, dom)| match only.get(d).and_then(Option::as_ref) {
                Some(ids) => Domain::with_constants(
                    dom.name(),
                    dom.closed,
                    ids.iter().map(|&c| dom.constant_name(c).to_string()),
                ),
                None => dom.clone(),
            })
            .collect();
        let mut m = self.model.clone();
        m.formulas = vec![def.clone()];
        let expanded: Vec<FormulaDef> = mln_syntax::expand_per_constant(&m, &restricted)
            .map_err(|e| LearnError::Syntax(e.to_string()))?
            .formulas
            .iter()
            .map(|f| {
                world::remap_constants(f, &restricted, &union)
                    .expect("the restricted domains hold constants of the union")
            })
            .collect();
        let fast = conjunction::literals(&def, &self.scored).filter(|_| def.unique.is_empty());
        let Some(lits) = fast else {
            return expanded.into_iter().map(|f| self.add_formula(f)).collect();
        };
        for (i, f) in expanded.iter().enumerate() {
            self.check_size(f, self.slots.len() + i, self.grounding_size(f))?;
        }
        // Counted over every expansion of the union, then the restricted ones picked out:
        // each restricted combination (odometer, last `+` variable fastest) at its place in
        // the union's odometer.
        let plus: Vec<usize> = (0..def.variables.len())
            .filter(|&v| def.variables[v].per_constant)
            .map(|v| def.variables[v].domain.index())
            .collect();
        let full: usize = plus.iter().map(|&d| union[d].len()).product();
        let mut picked = Vec::with_capacity(expanded.len());
        let mut choice = vec![0usize; plus.len()];
        if plus.iter().all(|&d| !restricted[d].is_empty()) {
            'combinations: loop {
                let mut index = 0;
                for (&d, &k) in plus.iter().zip(&choice) {
                    let id = union[d]
                        .constant_id(restricted[d].constant_name(ConstantId(k as u32)))
                        .expect("a constant of the union");
                    index = index * union[d].len() + id.index();
                }
                picked.push(index);
                for k in (0..choice.len()).rev() {
                    choice[k] += 1;
                    if choice[k] < restricted[plus[k]].len() {
                        continue 'combinations;
                    }
                    choice[k] = 0;
                }
                break;
            }
        }
        debug_assert_eq!(picked.len(), expanded.len());
        let per_world = self.count_template(&def, &lits, full);
        let mut per_world: Vec<std::vec::IntoIter<Entries>> = per_world
            .into_iter()
            .map(|mut w| {
                picked
                    .iter()
                    .map(|&i| std::mem::take(&mut w[i]))
                    .collect::<Vec<_>>()
                    .into_iter()
            })
            .collect();
        let (mut fixed, mut linked) = (0usize, None);
        let mut handles = Vec::with_capacity(expanded.len());
        for f in expanded {
            let counts = per_world
                .iter_mut()
                .map(|w| w.next().expect("one count per expansion"))
                .collect();
            let (h, notice) = self.push_slot(f, counts, false);
            fixed += notice.fixed as usize;
            linked = linked.or(notice.linked);
            handles.push(h);
        }
        let n = handles.len();
        let index = handles.first().map_or(0, |h| h.0);
        if let Some(why) = linked {
            let msg = format!(
                "{} (its {n} expansions): {why}, so the conditional likelihood does not \
                 factorise; it is enumerated per component of linked query atoms where they are \
                 small, and sampled (MC-SAT) otherwise",
                self.describe(&def, index)
            );
            self.warnings.push(msg);
        }
        if fixed > 0 {
            let msg = format!(
                "{}: every grounding of {fixed} of its {n} expansions is fixed by the evidence \
                 (no scored atom changes its truth); their weights cannot be learned",
                self.describe(&def, index)
            );
            self.warnings.push(msg);
        }
        Ok(handles)
    }

    /// Per world, the counts of every expansion of the conjunction `lits` of template `def`.
    fn count_template(
        &mut self,
        def: &FormulaDef,
        lits: &[conjunction::Literal],
        n: usize,
    ) -> Vec<Vec<Entries>> {
        let union = self.model.domains();
        let plus: Vec<usize> = (0..def.variables.len())
            .filter(|&v| def.variables[v].per_constant)
            .collect();
        self.worlds
            .par_iter_mut()
            .zip(&self.scales)
            .map(|(ws, scales)| {
                let Some(local) = world::remap_constants(def, union, &ws.world.domains) else {
                    return vec![Entries::default(); n];
                };
                let world = &ws.world;
                let map = conjunction::PlusMap {
                    vars: plus
                        .iter()
                        .map(|&v| {
                            let d = def.variables[v].domain.index();
                            let ids = world.domains[d]
                                .constants()
                                .iter()
                                .map(|c| {
                                    union[d]
                                        .constant_id(c)
                                        .expect("the union has every world's constants")
                                        .0
                                })
                                .collect();
                            (v, union[d].len() as u32, ids)
                        })
                        .collect(),
                };
                let table = &mut ws.table;
                let mut lookup = |p: usize, v: usize| table.base(world, scales, p, v);
                let mut out =
                    conjunction::count_conjunction(world, &local, lits, &map, n, &mut lookup);
                // An expansion naming a constant this world lacks has no groundings here.
                let present: Vec<Vec<bool>> = map
                    .vars
                    .iter()
                    .map(|(_, radix, ids)| {
                        let mut p = vec![false; *radix as usize];
                        for &i in ids {
                            p[i as usize] = true;
                        }
                        p
                    })
                    .collect();
                if present.iter().any(|p| p.iter().any(|x| !x)) {
                    for (e, entries) in out.iter_mut().enumerate() {
                        let mut rest = e;
                        let mut here = true;
                        for ((_, radix, _), p) in map.vars.iter().zip(&present).rev() {
                            here &= p[rest % *radix as usize];
                            rest /= *radix as usize;
                        }
                        if !here {
                            entries.groundings = 0;
                        }
                    }
                }
                out
            })
            .collect()
    }

    /// Counts `def` (no `+` variables) in every world.
    fn count(&mut self, def: &FormulaDef) -> Vec<Entries> {
        let union = self.model.domains();
        let scored = &self.scored;
        self.worlds
            .par_iter_mut()
            .zip(&self.scales)
            .map(|(ws, scales)| {
                match world::remap_constants(def, union, &ws.world.domains) {
                    Some(local) => count_formula(&ws.world, &mut ws.table, &local, scored, scales),
                    // A constant this world does not have: no groundings here.
                    None => Entries::default(),
                }
            })
            .collect()
    }

    /// Adds a counted formula; `report`: push its warnings (else only return them).
    fn push_slot(
        &mut self,
        def: FormulaDef,
        counts: Vec<Entries>,
        report: bool,
    ) -> (FormulaHandle, Notice) {
        let index = self.slots.len();
        let mut notice = Notice::default();
        let mut linked = false;
        if self.cfg.method == Method::Cll {
            if let Err(why) = query_independent(&self.model, &def, &self.scored) {
                if report {
                    let msg = format!(
                        "{}: {why}, so the conditional likelihood does not factorise; it is \
                         enumerated per component of linked query atoms where they are small, and \
                         sampled (MC-SAT) otherwise",
                        self.describe(&def, index)
                    );
                    self.warnings.push(msg);
                }
                notice.linked = Some(why);
                linked = true;
            }
        }
        let (kind, weight) = match def.weight {
            Weight::Hard => (Kind::Hard(1), 0.0),
            Weight::Soft(w) if w == f64::INFINITY => (Kind::Hard(1), 0.0),
            Weight::Soft(w) if w == f64::NEG_INFINITY => (Kind::Hard(-1), 0.0),
            Weight::Soft(w) if def.fixed_weight => (Kind::Fixed, w),
            Weight::Soft(w) => (Kind::Learned, w),
            Weight::Unspecified => (Kind::Learned, 0.0),
        };
        if let Kind::Hard(sign) = kind {
            for (ws, e) in self.worlds.iter_mut().zip(&counts) {
                ws.apply_hard(e, sign);
            }
            let violated: u64 = counts
                .iter()
                .map(|e| match sign {
                    1 => e.groundings - e.true_groundings,
                    _ => e.true_groundings,
                })
                .sum();
            if violated > 0 {
                let msg = format!(
                    "{}: hard, but {violated} of its groundings are violated by the training data",
                    self.describe(&def, index)
                );
                self.warnings.push(msg);
            }
        } else if counts.iter().all(|e| e.len() == 0) {
            notice.fixed = true;
        }
        if notice.fixed && report {
            let msg = format!(
                "{}: every grounding is fixed by the evidence (no scored atom changes its truth); \
                 its weight cannot be learned and {}",
                self.describe(&def, index),
                match (kind, self.cfg.prior) {
                    (Kind::Fixed, _) => "it is kept".to_string(),
                    (_, Some(p)) => format!("it goes to the prior mean {}", p.mean),
                    (_, None) => format!("it stays at {weight}"),
                }
            );
            self.warnings.push(msg);
        }
        self.slots.push(Some(Slot {
            def: Arc::new(def),
            kind,
            weight,
            counts: Arc::new(counts),
            deps: None,
            query: None,
            linked,
        }));
        self.linked += linked as usize;
        self.invalidate();
        (FormulaHandle(index), notice)
    }

    /// Removes a formula and its counts.
    pub fn remove_formula(&mut self, h: FormulaHandle) {
        if let Some(slot) = self.slots.get_mut(h.0).and_then(Option::take) {
            self.linked -= slot.linked as usize;
            self.invalidate();
            if let Kind::Hard(sign) = slot.kind {
                for (ws, e) in self.worlds.iter_mut().zip(slot.counts.iter()) {
                    ws.apply_hard(e, -sign);
                }
            }
        }
    }

    /// Drops the compiled evaluation layouts (after the formula set changed).
    fn invalidate(&mut self) {
        for ws in &mut self.worlds {
            ws.compiled = None;
        }
        self.exact = None;
    }

    /// The formulas present, in order of addition.
    pub fn formulas(&self) -> Vec<FormulaHandle> {
        (0..self.slots.len())
            .filter(|&i| self.slots[i].is_some())
            .map(FormulaHandle)
            .collect()
    }

    /// A formula's definition.
    pub fn formula(&self, h: FormulaHandle) -> Option<&FormulaDef> {
        self.slots.get(h.0)?.as_ref().map(|s| &*s.def)
    }

    /// A formula's current weight (`+-inf` for hard ones).
    pub fn weight(&self, h: FormulaHandle) -> Option<f64> {
        let s = self.slots.get(h.0)?.as_ref()?;
        Some(match s.kind {
            Kind::Hard(sign) => sign as f64 * f64::INFINITY,
            _ => s.weight,
        })
    }

    /// Sets [`LearnConfig::link_prior_scale`] for the next optimisations.
    pub fn set_link_prior_scale(&mut self, scale: f64) {
        self.cfg.link_prior_scale = scale;
    }

    /// Sets a soft formula's weight (e.g. a start point).
    pub fn set_weight(&mut self, h: FormulaHandle, w: f64) {
        if let Some(Some(s)) = self.slots.get_mut(h.0) {
            if !matches!(s.kind, Kind::Hard(_)) {
                s.weight = w;
                if s.kind == Kind::Fixed {
                    // Fixed weights are folded into the compiled layouts (not the enumerated
                    // ones, which keep formula slots).
                    for ws in &mut self.worlds {
                        ws.compiled = None;
                    }
                }
            }
        }
    }

    /// The learned formulas (soft, not `#fixweight`): the optimiser's parameters, in order.
    pub fn parameters(&self) -> Vec<FormulaHandle> {
        self.slots
            .iter()
            .enumerate()
            .filter(|(_, s)| s.as_ref().is_some_and(|s| s.kind == Kind::Learned))
            .map(|(i, _)| FormulaHandle(i))
            .collect()
    }

    /// The domains formulas refer to: the model's, extended by every training world's
    /// constants.
    pub fn domains(&self) -> &[Domain] {
        self.model.domains()
    }

    /// The model (expanded, over [`Learner::domains`]) without formulas: what new formulas
    /// are built against.
    pub fn base_model(&self) -> &Model {
        &self.model
    }

    /// Warnings found while counting (formulas whose weight cannot be learned, violated hard
    /// formulas, blocks without a value).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Figures about the cached counts.
    pub fn stats(&self) -> CountStats {
        let live: Vec<&Slot> = self.slots.iter().flatten().collect();
        CountStats {
            worlds: self.worlds.len(),
            formulas: live.len(),
            entries: live
                .iter()
                .map(|s| s.counts.iter().map(Entries::len).sum::<usize>())
                .sum(),
            active_variables: self.worlds.iter().map(|w| w.table.vars.len()).sum(),
            groundings: live
                .iter()
                .map(|s| s.counts.iter().map(|e| e.groundings).sum::<u64>())
                .sum(),
            classes: self.worlds.iter().map(|w| w.compiled_size().0).sum(),
            compiled_entries: self.worlds.iter().map(|w| w.compiled_size().1).sum(),
        }
    }

    /// Each live formula's role in an evaluation, in slot order.
    fn roles(&self) -> Vec<(Role, usize)> {
        let mut roles = Vec::with_capacity(self.slots.len());
        let mut next = 0;
        for (i, s) in self.slots.iter().enumerate() {
            let Some(s) = s else { continue };
            let role = match s.kind {
                Kind::Learned => {
                    next += 1;
                    Role::Param(next - 1)
                }
                Kind::Fixed => Role::Fixed(s.weight),
                Kind::Hard(sign) => Role::Hard(sign),
            };
            roles.push((role, i));
        }
        roles
    }

    /// The objective (to be maximised) at `weights` (one per [`Learner::parameters`]); writes
    /// its gradient into `grad`. For [`Method::Cll`] with linked query atoms in components too
    /// large to enumerate ([`ObjectiveKind::CllSampled`]) this is the query variables' block
    /// pseudo-log-likelihood.
    pub fn objective(&mut self, weights: &[f64], grad: &mut [f64]) -> f64 {
        let params = self.parameters();
        assert_eq!(weights.len(), params.len(), "one weight per parameter");
        assert_eq!(grad.len(), params.len(), "one gradient entry per parameter");
        let roles = self.roles();
        let np = params.len();
        let partials = if self.enumerates() {
            let mut by_slot = vec![None; self.slots.len()];
            for &(role, i) in &roles {
                by_slot[i] = Some(role);
            }
            let layouts = match self.exact.as_mut() {
                Some(Ok(l)) => l,
                _ => unreachable!("enumerates() made the layouts"),
            };
            let slots = &self.slots;
            // Fixed chunks, added in order: bit-for-bit the same for any thread count. Each
            // world: the per-variable pass without the components' variables, then the
            // components.
            self.worlds
                .par_chunks_mut(WORLDS_PER_TASK)
                .zip(layouts.par_chunks_mut(WORLDS_PER_TASK))
                .enumerate()
                .map(|(c, (worlds, layouts))| {
                    let mut g = vec![0.0; np];
                    let mut o = 0.0;
                    for (k, (ws, l)) in worlds.iter_mut().zip(layouts).enumerate() {
                        let j = c * WORLDS_PER_TASK + k;
                        if ws.compiled.is_none() {
                            ws.compile(
                                roles.iter().map(|&(role, i)| {
                                    let s = slots[i].as_ref().expect("live slot");
                                    (role, &s.counts[j])
                                }),
                                &l.excluded,
                            );
                        }
                        o += ws.evaluate(weights, &mut g);
                        o += l.evaluate(&by_slot, weights, &mut g);
                    }
                    (o, g)
                })
                .collect::<Vec<_>>()
        } else {
            let slots = &self.slots;
            // Worlds are evaluated in parallel in fixed chunks and the partial sums added in
            // chunk order: a rayon fold/reduce would add them in an order that depends on work
            // stealing, and the same seed and data must give the same weights bit for bit.
            self.worlds
                .par_chunks_mut(WORLDS_PER_TASK)
                .enumerate()
                .map(|(c, chunk)| {
                    let mut g = vec![0.0; np];
                    let mut o = 0.0;
                    for (k, ws) in chunk.iter_mut().enumerate() {
                        let j = c * WORLDS_PER_TASK + k;
                        if ws.compiled.is_none() {
                            ws.compile(
                                roles.iter().map(|&(role, i)| {
                                    let s = slots[i].as_ref().expect("live slot");
                                    (role, &s.counts[j])
                                }),
                                &[],
                            );
                        }
                        o += ws.evaluate(weights, &mut g);
                    }
                    (o, g)
                })
                .collect::<Vec<_>>()
        };
        let mut obj = 0.0;
        let mut g = vec![0.0; np];
        for (o, gp) in &partials {
            obj += o;
            for (a, b) in g.iter_mut().zip(gp) {
                *a += b;
            }
        }
        grad.copy_from_slice(&g);
        if let Some(p) = self.cfg.prior {
            let stdevs = self.prior_stdevs(&params, p);
            for ((w, g), sd) in weights.iter().zip(grad.iter_mut()).zip(stdevs) {
                let var = sd * sd;
                obj -= (w - p.mean).powi(2) / (2.0 * var);
                *g -= (w - p.mean) / var;
            }
        }
        obj
    }

    /// The prior's standard deviation on each of `params`: [`LearnConfig::link_prior_scale`]
    /// times `prior`'s on formulas linking query atoms, `prior`'s on the others.
    fn prior_stdevs(&self, params: &[FormulaHandle], prior: Prior) -> Vec<f64> {
        params
            .iter()
            .map(|h| {
                let linked = self.slots[h.0].as_ref().is_some_and(|s| s.linked);
                if linked {
                    prior.stdev * self.cfg.link_prior_scale
                } else {
                    prior.stdev
                }
            })
            .collect()
    }

    /// Whether the objective is the conditional likelihood enumerated per component (making
    /// the layouts on first use after the formulas changed).
    fn enumerates(&mut self) -> bool {
        if self.linked == 0 || self.cfg.method != Method::Cll {
            return false;
        }
        if self.exact.is_none() {
            self.make_deps();
            let slots = &self.slots;
            let limit = self.cfg.max_component_states;
            // Every world is built, then reduced in a fixed way: collecting straight into a
            // `Result` would return whichever world's error a thread met first.
            let built: Vec<Result<linked::Layout, linked::TooLarge>> = self
                .worlds
                .par_iter()
                .enumerate()
                .map(|(j, ws)| {
                    let linking: Vec<(u32, &[linked::Dep])> = slots
                        .iter()
                        .enumerate()
                        .filter_map(|(i, s)| {
                            let s = s.as_ref()?;
                            Some((i as u32, s.deps.as_ref()?[j].as_slice()))
                        })
                        .collect();
                    let others = slots.iter().enumerate().filter_map(|(i, s)| {
                        let s = s.as_ref().filter(|s| !s.linked)?;
                        Some((i as u32, &s.counts[j]))
                    });
                    linked::build(&ws.world, &ws.table, &linking, others, limit)
                })
                .collect();
            let largest_refused = built
                .iter()
                .filter_map(|b| b.as_ref().err())
                .map(|e| e.0)
                .max();
            self.exact = Some(match largest_refused {
                Some(largest) => Err(largest),
                None => Ok(built.into_iter().flatten().collect()),
            });
        }
        matches!(self.exact, Some(Ok(_)))
    }

    /// Grounds the formulas that link query atoms for the enumerated conditional likelihood
    /// (once per formula: kept across additions and removals of others).
    fn make_deps(&mut self) {
        let union = self.model.domains();
        let scored = &self.scored;
        let worlds = &self.worlds;
        for s in self.slots.iter_mut().flatten() {
            if s.linked && s.deps.is_none() {
                let deps = worlds
                    .par_iter()
                    .map(
                        |ws| match world::remap_constants(&s.def, union, &ws.world.domains) {
                            Some(local) => linked::formula_deps(&ws.world, &local, scored),
                            None => Vec::new(),
                        },
                    )
                    .collect();
                s.deps = Some(Arc::new(deps));
            }
        }
    }

    /// Which objective [`Learner::optimise`] runs with the current formulas (for
    /// [`Method::Cll`] with linked query atoms this finds the components).
    pub fn objective_kind(&mut self) -> ObjectiveKind {
        match self.cfg.method {
            m @ (Method::Pll | Method::Bpll | Method::Wpll) => ObjectiveKind::PseudoLikelihood(m),
            m @ (Method::Dpll | Method::Dbpll) => ObjectiveKind::DiscriminativePseudoLikelihood(m),
            Method::Cll if self.linked == 0 => ObjectiveKind::CllIndependent,
            Method::Cll => {
                self.enumerates();
                match self.exact.as_ref().expect("made by enumerates") {
                    Ok(layouts) => ObjectiveKind::CllEnumerated {
                        components: layouts.iter().map(|l| l.components()).sum(),
                        largest: layouts.iter().map(|l| l.largest).max().unwrap_or(0),
                    },
                    Err(largest) => ObjectiveKind::CllSampled {
                        largest: *largest,
                        limit: self.cfg.max_component_states,
                    },
                }
            }
        }
    }

    /// Current weights of the parameters.
    pub fn parameter_weights(&self) -> Vec<f64> {
        self.parameters()
            .iter()
            .map(|h| self.slots[h.0].as_ref().expect("live").weight)
            .collect()
    }

    /// Maximises the objective from the current weights; the learned weights are kept.
    pub fn optimise(&mut self) -> LearnResult {
        self.optimise_with(|_| {})
    }

    /// [`Learner::optimise`], calling `observe` after every iteration (the value reported is
    /// the minimised negated objective).
    pub fn optimise_with(&mut self, mut observe: impl FnMut(&Iteration)) -> LearnResult {
        let kind = self.objective_kind();
        if let ObjectiveKind::CllSampled { .. } = kind {
            return self.optimise_sampled(&mut observe, kind);
        }
        let params = self.parameters();
        let x0 = self.parameter_weights();
        let cfg = self.cfg.lbfgs.clone();
        let min = lbfgs::minimize(
            |w, g| {
                let v = self.objective(w, g);
                for gi in g.iter_mut() {
                    *gi = -*gi;
                }
                -v
            },
            &x0,
            &cfg,
            observe,
        );
        for (h, &w) in params.iter().zip(&min.x) {
            self.slots[h.0].as_mut().expect("live").weight = w;
        }
        LearnResult {
            objective: -min.f,
            minimum: min,
            kind,
        }
    }

    /// Whether [`Learner::optimise`] samples (MC-SAT expected counts) instead of evaluating
    /// the exact conditional likelihood: [`Method::Cll`] with a component of linked query
    /// atoms too large to enumerate. Then [`Learner::objective`] is the pseudo-likelihood of
    /// the query variables.
    pub fn is_sampled(&mut self) -> bool {
        matches!(self.objective_kind(), ObjectiveKind::CllSampled { .. })
    }

    /// Whether some formula links query atoms ([`Method::Cll`] only).
    pub fn is_linked(&self) -> bool {
        self.linked > 0
    }

    /// The gradient of the conditional log-likelihood (without prior) at `weights`, with the
    /// expectations from MC-SAT, and the sampled variance of each count: what sampled
    /// learning steps on. `update`: which update this is (selects the random streams).
    pub fn sampled_gradient(
        &mut self,
        weights: &[f64],
        update: u64,
    ) -> Result<(Vec<f64>, Vec<f64>), LearnError> {
        let params = self.parameters();
        assert_eq!(weights.len(), params.len(), "one weight per parameter");
        let union = self.model.domains().to_vec();
        let scored = self.scored.clone();
        // The groundings that read query atoms, once per formula.
        for slot in self.slots.iter_mut().flatten() {
            if slot.query.is_none() {
                let q = self
                    .worlds
                    .par_iter()
                    .map(
                        |ws| match world::remap_constants(&slot.def, &union, &ws.world.domains) {
                            Some(local) => sampled::query_groundings(&ws.world, &local, &scored),
                            None => sampled::QueryGroundings::default(),
                        },
                    )
                    .collect();
                slot.query = Some(q);
            }
        }
        let mut next = 0;
        let live: Vec<(usize, Option<usize>)> = self
            .slots
            .iter()
            .enumerate()
            .filter_map(|(i, s)| {
                let s = s.as_ref()?;
                Some((
                    i,
                    (s.kind == Kind::Learned).then(|| {
                        next += 1;
                        next - 1
                    }),
                ))
            })
            .collect();
        let np = params.len();
        let slots = &self.slots;
        let base = &self.model;
        let cfg = &self.cfg;
        let n_worlds = self.worlds.len() as u64;
        let per_world: Result<Vec<GradientAndVariance>, LearnError> = self
            .worlds
            .par_iter()
            .zip(&self.dbs)
            .enumerate()
            .map(|(j, (ws, db))| {
                let mut defs = Vec::new();
                let mut which = Vec::new();
                for &(i, param) in &live {
                    let s = slots[i].as_ref().expect("live");
                    let Some(mut local) = world::remap_constants(&s.def, &union, &ws.world.domains)
                    else {
                        continue;
                    };
                    local.weight = match (s.kind, param) {
                        (Kind::Learned, Some(p)) => Weight::Soft(weights[p]),
                        (Kind::Fixed, _) => Weight::Soft(s.weight),
                        (Kind::Hard(1), _) => Weight::Hard,
                        _ => Weight::Soft(f64::NEG_INFINITY),
                    };
                    let q = &s.query.as_ref().expect("made above")[j];
                    defs.push((local, q));
                    which.push((param, q.true_in_data as f64));
                }
                let m = sampled::world_moments(
                    base,
                    &ws.world,
                    db,
                    &defs,
                    &scored,
                    &cfg.query,
                    &cfg.sampled,
                    update * n_worlds + j as u64,
                )
                .map_err(LearnError::Unsupported)?;
                let (mut g, mut v) = (vec![0.0; np], vec![0.0; np]);
                for (k, (param, data)) in which.into_iter().enumerate() {
                    if let Some(p) = param {
                        g[p] += data - m.mean[k];
                        v[p] += m.var[k];
                    }
                }
                Ok((g, v))
            })
            .collect();
        let (mut g, mut v) = (vec![0.0; np], vec![0.0; np]);
        for (gw, vw) in per_world? {
            for p in 0..np {
                g[p] += gw[p];
                v[p] += vw[p];
            }
        }
        Ok((g, v))
    }

    /// Sampled learning: diagonal Newton steps on MC-SAT gradients averaged over iterations
    /// (Alchemy's approach, with the average), the weights of the second half averaged
    /// unless the averaged gradient fell within sampling noise of zero first.
    /// The conditional likelihood itself would need the partition function, so the objective
    /// reported (per iteration and in the result) is [`Learner::objective`]'s: the query
    /// variables' pseudo-log-likelihood plus the log-prior, at the current weights.
    fn optimise_sampled(
        &mut self,
        observe: &mut dyn FnMut(&Iteration),
        kind: ObjectiveKind,
    ) -> LearnResult {
        let params = self.parameters();
        let mut w = self.parameter_weights();
        let mut scratch = vec![0.0; w.len()];
        let sc = self.cfg.sampled.clone();
        let (mut gnorm, mut done, mut quiet) = (f64::NAN, 0, 0);
        let mut stop = Stop::MaxIterations;
        // The gradient averaged over iterations, and the iterates of the second half summed
        // (Polyak averaging): each sampled gradient is noisy, their average much less so.
        let mut avg = vec![0.0; w.len()];
        let (mut sum_w, mut n_sum) = (vec![0.0; w.len()], 0usize);
        for it in 0..sc.iterations {
            let (mut g, var) = match self.sampled_gradient(&w, it as u64) {
                Ok(x) => x,
                Err(e) => {
                    self.warnings.push(format!("sampled learning stopped: {e}"));
                    break;
                }
            };
            let stdevs = self.cfg.prior.map(|p| self.prior_stdevs(&params, p));
            let curvature_floor = |i: usize| match &stdevs {
                Some(sd) => 1.0 / (sd[i] * sd[i]),
                None => 1e-2,
            };
            if let (Some(p), Some(sd)) = (self.cfg.prior, &stdevs) {
                for ((gi, wi), s) in g.iter_mut().zip(&w).zip(sd) {
                    *gi -= (wi - p.mean) / (s * s);
                }
            }
            // Half the new gradient, half the running average: the noise falls by about
            // sqrt(3) for a lag of about one update.
            for (a, gi) in avg.iter_mut().zip(&g) {
                *a = if it == 0 { *gi } else { 0.5 * *a + 0.5 * gi };
            }
            for (i, ((wi, ai), vi)) in w.iter_mut().zip(&avg).zip(&var).enumerate() {
                let step = ai / (vi + curvature_floor(i));
                *wi += step.clamp(-sc.max_step, sc.max_step);
            }
            if it >= sc.iterations / 2 {
                for (s, wi) in sum_w.iter_mut().zip(&w) {
                    *s += wi;
                }
                n_sum += 1;
            }
            gnorm = avg.iter().map(|x| x * x).sum::<f64>().sqrt();
            done = it + 1;
            observe(&Iteration {
                iteration: done,
                f: -self.objective(&w, &mut scratch),
                gradient_norm: gnorm,
                evaluations: done,
            });
            // Converged when, five updates running, every averaged component is within two
            // standard errors of the sampled counts (or 1e-3) of zero.
            let samples = sc.samples.max(1) as f64;
            let within = avg
                .iter()
                .zip(&var)
                .all(|(a, v)| a.abs() <= (2.0 * (v / samples).sqrt()).max(1e-3));
            quiet = if within { quiet + 1 } else { 0 };
            if quiet >= 5 {
                stop = Stop::Gradient;
                break;
            }
        }
        if stop == Stop::MaxIterations && n_sum > 0 {
            w = sum_w.iter().map(|s| s / n_sum as f64).collect();
        }
        let f = self.objective(&w, &mut scratch);
        for (h, &wi) in params.iter().zip(&w) {
            self.slots[h.0].as_mut().expect("live").weight = wi;
        }
        LearnResult {
            objective: f,
            minimum: Minimum {
                x: w,
                f: -f,
                gradient_norm: gnorm,
                iterations: done,
                evaluations: done,
                stop,
            },
            kind,
        }
    }

    /// The model with the current weights: the input's declarations, its formulas with `+`
    /// expanded, hard ones hard. `drop_zero` leaves out soft formulas whose weight is 0.
    /// Domains keep the input's constants plus those the formulas mention (not every training
    /// constant), so that the text printed from it parses back to it.
    pub fn model(&self, drop_zero: bool) -> Model {
        let mut m = self.declared.clone();
        let union = self.model.domains();
        for s in self.slots.iter().flatten() {
            let mut def = (*s.def).clone();
            if s.kind == Kind::Learned {
                if drop_zero && s.weight == 0.0 {
                    continue;
                }
                def.weight = Weight::Soft(s.weight);
            }
            world::for_each_constant(&def.formula, &mut |domain, id| {
                let name = union[domain.index()].constant_name(id).to_string();
                m.domain_mut(domain).intern(name);
            });
            let def = world::remap_constants(&def, union, m.domains())
                .expect("every constant was just interned");
            m.formulas.push(def);
        }
        m
    }

    fn describe(&self, def: &FormulaDef, index: usize) -> String {
        // The formula as the printer writes it (the last line of a one-formula model).
        let mut m = self.model.clone();
        m.formulas = vec![def.clone()];
        let text = mln_syntax::print_model(&m);
        let line = text
            .lines()
            .rev()
            .find(|l| !l.trim().is_empty())
            .unwrap_or("");
        format!("formula #{index} `{}`", line.trim())
    }
}

/// Whether every grounding of `def` touches at most one query variable: all atoms of query
/// predicates are of one predicate and agree on every argument but its `!` one, and none of
/// those arguments is bound by a quantifier.
fn query_independent(model: &Model, def: &FormulaDef, query: &[bool]) -> Result<(), String> {
    let found: Vec<_> = mln_syntax::visit::atoms(&def.formula)
        .into_iter()
        .filter(|a| query[a.predicate.index()])
        .collect();
    let Some(first) = found.first() else {
        return Ok(());
    };
    let block = model.predicate(first.predicate).block;
    for a in &found {
        if a.predicate != first.predicate {
            return Err("it links atoms of two query predicates".into());
        }
        for (j, (t, u)) in a.args.iter().zip(&first.args).enumerate() {
            if Some(j) == block {
                continue;
            }
            if t != u {
                return Err("it links two different query atoms".into());
            }
            if let Term::Var(v) = t {
                if def.variables[v.index()].quantified {
                    return Err("a query atom's argument is bound by a quantifier".into());
                }
            }
        }
    }
    Ok(())
}

/// The formulas of `model` (indices into `model.formulas`) that link query atoms of the
/// predicates `query`: what makes [`Method::Cll`] enumerate or sample instead of factorise,
/// and `mlnc learnwts -d` choose [`Method::Dbpll`].
pub fn linking_formulas(model: &Model, query: &[String]) -> Result<Vec<usize>, LearnError> {
    let mut scored = vec![false; model.predicates().len()];
    for name in query {
        let p = model
            .predicate_id(name)
            .ok_or_else(|| LearnError::UnknownPredicate(name.clone()))?;
        scored[p.index()] = true;
    }
    Ok(model
        .formulas
        .iter()
        .enumerate()
        .filter(|(_, f)| query_independent(model, f, &scored).is_err())
        .map(|(i, _)| i)
        .collect())
}

/// Learns the weights of `model` from `dbs` in one call: [`Learner::new`] then
/// [`Learner::optimise`]; returns the model with learned weights and the learner's warnings.
pub fn learn_weights(
    model: &Model,
    dbs: &[Database],
    cfg: &LearnConfig,
) -> Result<(Model, LearnResult, Vec<String>), LearnError> {
    let mut l = Learner::new(model, dbs, cfg)?;
    let r = l.optimise();
    Ok((l.model(false), r, l.warnings().to_vec()))
}

#[cfg(test)]
mod tests;
