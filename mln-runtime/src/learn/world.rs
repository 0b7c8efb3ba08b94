//! A complete training world: every ground atom's truth in a dense bitset per predicate, and
//! the layout of the *variables* the pseudo-likelihood scores (a single atom, or a whole `!`
//! block: the atoms that differ only in the block argument).
//!
//! Training data is complete: an atom that the database does not give as true is false
//! (closed world for every predicate, as pracmln's and Alchemy's learners assume).

use super::LearnError;
use mln_syntax::eval::World;
use mln_syntax::visit;
use mln_syntax::{
    ConstantId, Database, Domain, DomainId, Formula, FormulaDef, Model, PredicateId, Term,
};

/// Most ground atoms of one predicate in one world (1 GiB of bits): beyond this the
/// pseudo-likelihood over all atoms is not a sensible objective anyway.
const MAX_ATOMS_PER_PREDICATE: usize = 1 << 33;

/// Marks a block variable that has no true value in the data.
pub(crate) const NO_VALUE: u32 = u32::MAX;

/// Layout and truth of one predicate in one world.
#[derive(Debug, Clone)]
pub(crate) struct PredLayout {
    /// Domain size of each argument.
    pub sizes: Vec<usize>,
    /// The block argument, if blocks are variables in this objective.
    pub block: Option<usize>,
    /// Number of variables (atoms, or blocks when `block` is set).
    pub n_vars: usize,
    /// Values per variable: 2 for an atom, the block domain's size for a block.
    pub k: usize,
    /// Offset of this predicate's variables in the world's variable key space.
    pub var_offset: u64,
    /// Truth of every atom (mixed-radix index over the arguments, first argument slowest).
    pub truth: Vec<u64>,
    /// For a block variable: the true value in the data, or [`NO_VALUE`].
    pub value: Vec<u32>,
}

impl PredLayout {
    #[inline]
    pub fn atom_index(&self, args: &[ConstantId]) -> usize {
        let mut i = 0usize;
        for (a, &s) in args.iter().zip(&self.sizes) {
            i = i * s + a.index();
        }
        i
    }

    /// The variable an atom belongs to and the atom's value index within it (the block
    /// argument for a block, 1 for a plain atom).
    #[inline]
    pub fn var_of(&self, args: &[ConstantId]) -> (usize, u32) {
        match self.block {
            None => (self.atom_index(args), 1),
            Some(b) => {
                let mut i = 0usize;
                for (j, (a, &s)) in args.iter().zip(&self.sizes).enumerate() {
                    if j != b {
                        i = i * s + a.index();
                    }
                }
                (i, args[b].0)
            }
        }
    }

    #[inline]
    pub fn holds_index(&self, i: usize) -> bool {
        self.truth[i >> 6] >> (i & 63) & 1 == 1
    }

    /// The actual value of variable `v`: the true block value, or 0/1 for an atom.
    #[inline]
    pub fn actual(&self, v: usize) -> u32 {
        match self.block {
            None => self.holds_index(v) as u32,
            Some(_) => self.value[v],
        }
    }
}

/// One training world.
#[derive(Debug, Clone)]
pub(crate) struct TrainingWorld {
    /// The world's domains (its database's, block-value domains extended to the union).
    pub domains: Vec<Domain>,
    /// `domains[i].len()`.
    pub sizes: Vec<usize>,
    /// Per predicate.
    pub preds: Vec<PredLayout>,
}

impl TrainingWorld {
    /// Lays out `db` against `model` (over the union domains of all worlds).
    /// `use_blocks`: blocks are variables; otherwise every atom is its own variable.
    pub fn new(
        model: &Model,
        db: &Database,
        use_blocks: bool,
    ) -> Result<TrainingWorld, LearnError> {
        // The block-value domains (the labels) are shared: `Learner::new` moved every world onto
        // all of them (`mln_syntax::share_constants`), so a block has the same values in every
        // world.
        let domains = db.domains.clone();
        let sizes: Vec<usize> = domains.iter().map(|d| d.len()).collect();
        let mut preds = Vec::with_capacity(model.predicates().len());
        let mut offset = 0u64;
        for p in model.predicates() {
            let psizes: Vec<usize> = p.args.iter().map(|d| sizes[d.index()]).collect();
            let n_atoms = psizes
                .iter()
                .try_fold(1usize, |acc, &s| acc.checked_mul(s))
                .filter(|&n| n <= MAX_ATOMS_PER_PREDICATE)
                .ok_or_else(|| {
                    LearnError::TooLarge(format!(
                        "predicate `{}` has too many ground atoms in a training world",
                        p.name
                    ))
                })?;
            let block = if use_blocks { p.block } else { None };
            let (n_vars, k) = match block {
                Some(b) if psizes[b] > 0 => (n_atoms / psizes[b], psizes[b]),
                Some(_) => (0, 0),
                None => (n_atoms, 2),
            };
            preds.push(PredLayout {
                sizes: psizes,
                block,
                n_vars,
                k,
                var_offset: offset,
                truth: vec![0; n_atoms.div_ceil(64)],
                value: if block.is_some() {
                    vec![NO_VALUE; n_vars]
                } else {
                    Vec::new()
                },
            });
            offset += n_vars as u64;
        }
        for atom in &db.true_atoms {
            let l = &mut preds[atom.predicate.index()];
            let i = l.atom_index(&atom.args);
            l.truth[i >> 6] |= 1 << (i & 63);
            if l.block.is_some() {
                let (v, val) = l.var_of(&atom.args);
                l.value[v] = val;
            }
        }
        Ok(TrainingWorld {
            domains,
            sizes,
            preds,
        })
    }

    /// The variable key of `(predicate, variable index)`.
    #[inline]
    pub fn key(&self, pred: usize, var: usize) -> u64 {
        self.preds[pred].var_offset + var as u64
    }
}

/// A variable whose value is overridden during an evaluation.
#[derive(Clone, Copy)]
pub(crate) struct Override {
    pub pred: u32,
    pub var: usize,
    /// The value: a block value, or 0/1 for an atom.
    pub value: u32,
}

/// The world as [`mln_syntax::eval`] sees it: the data, with at most one variable overridden,
/// optionally recording every scored variable that the evaluation reads.
pub(crate) struct Probe<'a> {
    pub world: &'a TrainingWorld,
    pub over: Option<Override>,
    /// Which predicates' variables are recorded (the scored ones).
    pub scored: &'a [bool],
    /// `(pred, var, value read)` for every scored atom read, when recording.
    pub record: Option<&'a mut Vec<(u32, usize, u32)>>,
    /// Values of the scored predicates' variables replacing the data (sampled learning).
    pub state: Option<&'a [Vec<u32>]>,
    /// Truths of single scored atoms `(pred, var, value, truth)` replacing the data (and
    /// `state`): tabulating a grounding over the atoms it reads.
    pub atoms: Option<&'a [(u32, usize, u32, bool)]>,
}

impl World for Probe<'_> {
    #[inline]
    fn holds(&mut self, predicate: PredicateId, args: &[ConstantId]) -> bool {
        let p = predicate.index();
        let l = &self.world.preds[p];
        if let Some(rec) = self.record.as_deref_mut() {
            if self.scored[p] {
                let (v, val) = l.var_of(args);
                rec.push((p as u32, v, val));
            }
        }
        if let Some(o) = self.over {
            if o.pred as usize == p {
                let (v, val) = l.var_of(args);
                if v == o.var {
                    return match l.block {
                        Some(_) => val == o.value,
                        None => o.value == 1,
                    };
                }
            }
        }
        if let Some(atoms) = self.atoms {
            if self.scored[p] {
                let (v, val) = l.var_of(args);
                let found = atoms
                    .iter()
                    .find(|a| a.0 as usize == p && a.1 == v && a.2 == val);
                if let Some(a) = found {
                    return a.3;
                }
            }
        }
        if let Some(state) = self.state {
            if self.scored[p] {
                let (v, val) = l.var_of(args);
                return match l.block {
                    Some(_) => state[p][v] == val,
                    None => state[p][v] == 1,
                };
            }
        }
        l.holds_index(l.atom_index(args))
    }
}

/// The union of the worlds' domains: the model's constants first, then every database's, in
/// order of first appearance.
pub(crate) fn union_domains(model: &Model, dbs: &[Database]) -> Vec<Domain> {
    let mut union: Vec<Domain> = model.domains().to_vec();
    for db in dbs {
        for (u, d) in union.iter_mut().zip(&db.domains) {
            for c in d.constants() {
                u.intern(c.clone());
            }
        }
    }
    union
}

/// `def` with its constants moved from the ids of `from` to those of `to` (by name); `None`
/// if `to` lacks one of them.
pub(crate) fn remap_constants(
    def: &FormulaDef,
    from: &[Domain],
    to: &[Domain],
) -> Option<FormulaDef> {
    fn term(t: Term, from: &[Domain], to: &[Domain]) -> Option<Term> {
        match t {
            Term::Var(_) => Some(t),
            Term::Const { domain, id } => {
                let d = domain.index();
                if from[d].len() == to[d].len() && id.index() < from[d].len() {
                    // Same prefix of constants in both (the common case): ids agree.
                    if to[d].constants()[id.index()] == from[d].constants()[id.index()] {
                        return Some(t);
                    }
                }
                let name = from[d].constant_name(id);
                to[d].constant_id(name).map(|id| Term::Const { domain, id })
            }
        }
    }
    let mut out = def.clone();
    let mut complete = true;
    visit::for_each_term_mut(&mut out.formula, &mut |t| match term(*t, from, to) {
        Some(moved) => *t = moved,
        None => complete = false,
    });
    complete.then_some(out)
}

/// Calls `f` on every constant of `formula`, in order of appearance.
pub(crate) fn for_each_constant(formula: &Formula, f: &mut impl FnMut(DomainId, ConstantId)) {
    for t in visit::terms(formula) {
        if let Term::Const { domain, id } = t {
            f(domain, id);
        }
    }
}
