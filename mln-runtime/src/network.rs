//! The ground Markov network: flat arrays, built once, read by every sampler.
//!
//! Layout (all indices `u32`):
//! - atoms `0..n_atoms` are the unknown ground atoms; evidence is already folded away;
//! - a *factor* is one weighted ground formula in conjunctive normal form: it is satisfied when
//!   all its clauses are. Its clauses are the contiguous range
//!   `factor_start[f]..factor_start[f + 1]`, and clause `c`'s literals are
//!   `lits[clause_start[c]..clause_start[c + 1]]`. Alchemy's clause semantics is the special
//!   case of one clause per factor;
//! - soft unit factors are folded into a per-atom `bias` (energy `bias[a]` when `a` is true);
//! - every weight is positive after building (a negative-weight factor is replaced by its
//!   negation), hard factors have weight `f64::INFINITY`;
//! - per-atom occurrence lists `occ[occ_start[a]..occ_start[a + 1]]` name each clause the atom
//!   occurs in, its sign, and the clause's factor, sorted by clause so that one factor's
//!   occurrences are adjacent;
//! - blocks (`!` arguments): disjoint sets of atoms of which exactly one is true.

use crate::hash::{FxHasher, FxMap};
use std::hash::{Hash, Hasher};

/// Index of an unknown ground atom in a [`GroundNetwork`].
pub type AtomId = u32;

/// Marks an atom that belongs to no block.
pub const NO_BLOCK: u32 = u32::MAX;

/// A literal: an atom and a sign, packed as `atom << 1 | negated`.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct Lit(u32);

impl Lit {
    /// The literal `atom` (true when the atom is true) or `!atom`.
    #[inline]
    pub fn new(atom: AtomId, positive: bool) -> Self {
        Lit(atom << 1 | (!positive) as u32)
    }
    /// The positive literal of `atom`.
    #[inline]
    pub fn pos(atom: AtomId) -> Self {
        Lit::new(atom, true)
    }
    /// The negative literal of `atom`.
    #[inline]
    pub fn neg(atom: AtomId) -> Self {
        Lit::new(atom, false)
    }
    /// The literal's atom.
    #[inline]
    pub fn atom(self) -> AtomId {
        self.0 >> 1
    }
    /// Whether the literal is true when its atom is true.
    #[inline]
    pub fn is_positive(self) -> bool {
        self.0 & 1 == 0
    }
    /// The opposite literal.
    #[inline]
    pub fn negated(self) -> Self {
        Lit(self.0 ^ 1)
    }
    /// The literal's truth value when its atom has value `v`.
    #[inline]
    pub fn eval(self, v: bool) -> bool {
        v == self.is_positive()
    }
}

/// One occurrence of an atom in a clause.
#[derive(Clone, Copy, Debug)]
pub struct Occ {
    /// `clause << 1 | positive`: the clause, and whether the atom occurs positively in it.
    pub clause_sign: u32,
    /// The clause's factor.
    pub factor: u32,
}

impl Occ {
    /// The clause.
    #[inline(always)]
    pub fn clause(self) -> usize {
        (self.clause_sign >> 1) as usize
    }
    /// Whether the atom occurs positively.
    #[inline(always)]
    pub fn positive(self) -> bool {
        self.clause_sign & 1 == 1
    }
}

/// Errors found while building a network.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NetworkError {
    /// A hard factor is false whatever the unknown atoms are (e.g. an empty clause).
    #[error("hard factor with origin {origin} can never be satisfied")]
    UnsatisfiableHard {
        /// The caller's tag of the factor (a formula index when built by the grounder).
        origin: u32,
    },
    /// An atom was put in two blocks, or a block is empty.
    #[error("invalid block: {0}")]
    InvalidBlock(String),
    /// Negating a negative-weight factor would produce too many clauses.
    #[error("negating factor with origin {origin} would need {clauses} clauses")]
    NegationTooLarge {
        /// The caller's tag of the factor.
        origin: u32,
        /// The number of clauses its negation would have.
        clauses: usize,
    },
}

/// The ground network. See the module documentation for the layout.
#[derive(Clone, Debug, Default)]
pub struct GroundNetwork {
    n_atoms: usize,
    pub(crate) bias: Vec<f64>,
    pub(crate) clause_start: Vec<u32>,
    pub(crate) lits: Vec<Lit>,
    pub(crate) factor_start: Vec<u32>,
    pub(crate) weight: Vec<f64>,
    pub(crate) origin: Vec<u32>,
    pub(crate) occ_start: Vec<u32>,
    pub(crate) occ: Vec<Occ>,
    pub(crate) block_of: Vec<u32>,
    pub(crate) block_start: Vec<u32>,
    pub(crate) block_atoms: Vec<AtomId>,
    pub(crate) free_atoms: Vec<AtomId>,
    soft_weight_sum: f64,
}

impl GroundNetwork {
    /// Number of unknown atoms.
    pub fn n_atoms(&self) -> usize {
        self.n_atoms
    }
    /// Number of factors (soft unit factors folded into biases not counted).
    pub fn n_factors(&self) -> usize {
        self.weight.len()
    }
    /// Number of clauses over all factors.
    pub fn n_clauses(&self) -> usize {
        self.clause_start.len() - 1
    }
    /// Number of literal occurrences.
    pub fn n_literals(&self) -> usize {
        self.lits.len()
    }
    /// Number of blocks.
    pub fn n_blocks(&self) -> usize {
        self.block_start.len() - 1
    }
    /// The atoms of block `b`.
    pub fn block(&self, b: usize) -> &[AtomId] {
        &self.block_atoms[self.block_start[b] as usize..self.block_start[b + 1] as usize]
    }
    /// The block of atom `a`, if any.
    pub fn block_of(&self, a: AtomId) -> Option<usize> {
        let b = self.block_of[a as usize];
        (b != NO_BLOCK).then_some(b as usize)
    }
    /// Atoms in no block.
    pub fn free_atoms(&self) -> &[AtomId] {
        &self.free_atoms
    }
    /// The folded unit weight of atom `a` (energy added when `a` is true).
    pub fn bias(&self, a: AtomId) -> f64 {
        self.bias[a as usize]
    }
    /// Factor `f`'s weight (`f64::INFINITY` when hard).
    pub fn weight(&self, f: usize) -> f64 {
        self.weight[f]
    }
    /// Whether factor `f` is hard.
    pub fn is_hard(&self, f: usize) -> bool {
        self.weight[f].is_infinite()
    }
    /// Factor `f`'s tag as given to the builder (of its first contributor, if merged).
    pub fn origin(&self, f: usize) -> u32 {
        self.origin[f]
    }
    /// The clause indices of factor `f`.
    pub fn factor_clauses(&self, f: usize) -> std::ops::Range<usize> {
        self.factor_start[f] as usize..self.factor_start[f + 1] as usize
    }
    /// The literals of clause `c`.
    #[inline]
    pub fn clause(&self, c: usize) -> &[Lit] {
        &self.lits[self.clause_start[c] as usize..self.clause_start[c + 1] as usize]
    }
    /// The occurrences of atom `a`.
    #[inline(always)]
    pub fn occurrences(&self, a: AtomId) -> &[Occ] {
        let a = a as usize;
        // SAFETY-free fast path: indices come from the builder and are in range.
        &self.occ[self.occ_start[a] as usize..self.occ_start[a + 1] as usize]
    }
    /// Sum of the absolute soft weights (factors and biases): a cost that exceeds every
    /// soft total, used as the cost of a violated hard factor in local search.
    pub fn soft_weight_sum(&self) -> f64 {
        self.soft_weight_sum
    }
    /// Whether factor `f` is satisfied by `values` (one per atom).
    pub fn factor_satisfied(&self, f: usize, values: &[bool]) -> bool {
        self.factor_clauses(f).all(|c| {
            self.clause(c)
                .iter()
                .any(|l| l.eval(values[l.atom() as usize]))
        })
    }
    /// Whether every block has exactly one true atom in `values`.
    pub fn blocks_valid(&self, values: &[bool]) -> bool {
        (0..self.n_blocks()).all(|b| {
            self.block(b)
                .iter()
                .filter(|&&a| values[a as usize])
                .count()
                == 1
        })
    }
    /// Whether `values` satisfies every hard factor and every block.
    pub fn hard_satisfied(&self, values: &[bool]) -> bool {
        self.blocks_valid(values)
            && (0..self.n_factors()).all(|f| !self.is_hard(f) || self.factor_satisfied(f, values))
    }
    /// The log-weight (unnormalised log-probability) of `values`, `-inf` if a hard factor or a
    /// block is violated. Constants dropped while building are not included.
    pub fn log_weight(&self, values: &[bool]) -> f64 {
        if !self.blocks_valid(values) {
            return f64::NEG_INFINITY;
        }
        let mut e = 0.0;
        for (a, &v) in values.iter().enumerate() {
            if v {
                e += self.bias[a];
            }
        }
        for f in 0..self.n_factors() {
            if self.factor_satisfied(f, values) {
                if !self.is_hard(f) {
                    e += self.weight[f];
                }
            } else if self.is_hard(f) {
                return f64::NEG_INFINITY;
            }
        }
        e
    }
}

/// Builds a [`GroundNetwork`] from weighted ground formulas in CNF.
///
/// The builder simplifies: literals are sorted and deduplicated, tautological clauses and
/// always-true factors are dropped, negative weights are turned into positive weights on the
/// negation, soft unit factors become atom biases, and identical factors are merged by adding
/// their weights (turn off with [`NetworkBuilder::merge_duplicates`]).
#[derive(Clone, Debug, Default)]
pub struct NetworkBuilder {
    n_atoms: usize,
    factors: Vec<(f64, u32, Vec<Vec<Lit>>)>,
    blocks: Vec<Vec<AtomId>>,
    no_merge: bool,
}

/// Most clauses that the negation of one negative-weight factor may expand into.
const MAX_NEGATION_CLAUSES: usize = 4096;

impl NetworkBuilder {
    /// An empty builder.
    pub fn new() -> Self {
        Self::default()
    }
    /// Adds a new unknown atom and returns its id.
    pub fn add_atom(&mut self) -> AtomId {
        self.n_atoms += 1;
        (self.n_atoms - 1) as AtomId
    }
    /// Adds `n` atoms; returns the id of the first.
    pub fn add_atoms(&mut self, n: usize) -> AtomId {
        self.n_atoms += n;
        (self.n_atoms - n) as AtomId
    }
    /// Number of atoms so far.
    pub fn n_atoms(&self) -> usize {
        self.n_atoms
    }
    /// Whether identical factors are merged (default `true`). A learner that needs each
    /// grounding's origin turns it off.
    pub fn merge_duplicates(&mut self, merge: bool) -> &mut Self {
        self.no_merge = !merge;
        self
    }
    /// Adds a factor: the conjunction of `clauses` (each a disjunction of literals), with
    /// `weight` (`±f64::INFINITY` for hard) and a caller-defined `origin` tag.
    pub fn add_factor(&mut self, weight: f64, clauses: Vec<Vec<Lit>>, origin: u32) {
        self.factors.push((weight, origin, clauses));
    }
    /// Adds a one-clause factor.
    pub fn add_clause(&mut self, weight: f64, clause: &[Lit], origin: u32) {
        self.factors.push((weight, origin, vec![clause.to_vec()]));
    }
    /// Declares that exactly one of `atoms` is true.
    pub fn add_block(&mut self, atoms: &[AtomId]) {
        self.blocks.push(atoms.to_vec());
    }

    /// Builds the network.
    pub fn build(self) -> Result<GroundNetwork, NetworkError> {
        let n = self.n_atoms;
        let mut bias = vec![0.0; n];
        let mut block_of = vec![NO_BLOCK; n];
        for (b, atoms) in self.blocks.iter().enumerate() {
            if atoms.is_empty() {
                return Err(NetworkError::InvalidBlock(format!("block {b} is empty")));
            }
            for &a in atoms {
                if a as usize >= n || block_of[a as usize] != NO_BLOCK {
                    return Err(NetworkError::InvalidBlock(format!(
                        "atom {a} is out of range or in two blocks"
                    )));
                }
                block_of[a as usize] = b as u32;
            }
        }

        // Normalise every factor to positive weight and canonical CNF, then merge.
        let mut merged: Vec<(f64, u32, Vec<Vec<Lit>>)> = Vec::with_capacity(self.factors.len());
        // Merging: factors by the hash of their canonical CNF, collisions chained.
        const NONE: usize = usize::MAX;
        let mut heads: FxMap<u64, usize> = FxMap::default();
        let mut next: Vec<usize> = Vec::new();
        for (w, origin, clauses) in self.factors {
            if w == 0.0 || w.is_nan() {
                continue;
            }
            let Some(mut cnf) = normalise(clauses) else {
                continue; // always true: a constant
            };
            let mut w = w;
            if cnf.iter().any(|c| c.is_empty()) {
                // Always false: a constant, unless hard.
                if w == f64::INFINITY {
                    return Err(NetworkError::UnsatisfiableHard { origin });
                }
                continue;
            }
            if w < 0.0 {
                let size = cnf
                    .iter()
                    .try_fold(1usize, |acc, c| acc.checked_mul(c.len()));
                match size {
                    Some(s) if s <= MAX_NEGATION_CLAUSES => {}
                    _ => {
                        return Err(NetworkError::NegationTooLarge {
                            origin,
                            clauses: size.unwrap_or(usize::MAX),
                        });
                    }
                }
                let neg = negate(&cnf);
                match normalise(neg) {
                    None => {
                        // Negation always true: the factor was always false.
                        continue;
                    }
                    Some(c) => {
                        if c.iter().any(|c| c.is_empty()) {
                            if w == f64::NEG_INFINITY {
                                return Err(NetworkError::UnsatisfiableHard { origin });
                            }
                            continue;
                        }
                        cnf = c;
                    }
                }
                w = -w;
            }
            if cnf.len() == 1 && cnf[0].len() == 1 && w.is_finite() {
                let l = cnf[0][0];
                if l.is_positive() {
                    bias[l.atom() as usize] += w;
                } else {
                    bias[l.atom() as usize] -= w;
                }
                continue;
            }
            if self.no_merge {
                merged.push((w, origin, cnf));
                continue;
            }
            let mut h = FxHasher::default();
            cnf.hash(&mut h);
            let h = h.finish();
            let head = heads.get(&h).copied().unwrap_or(NONE);
            let mut i = head;
            while i != NONE && merged[i].2 != cnf {
                i = next[i];
            }
            if i != NONE {
                merged[i].0 += w;
            } else {
                heads.insert(h, merged.len());
                next.push(head);
                merged.push((w, origin, cnf));
            }
        }
        drop(heads);

        let mut clause_start = vec![0u32];
        let mut lits = Vec::new();
        let mut factor_start = vec![0u32];
        let mut weight = Vec::with_capacity(merged.len());
        let mut origin = Vec::with_capacity(merged.len());
        let mut occ_count = vec![0u32; n + 1];
        let mut soft_weight_sum: f64 = bias.iter().map(|b| b.abs()).sum();
        for (w, o, cnf) in &merged {
            for c in cnf {
                for l in c {
                    occ_count[l.atom() as usize + 1] += 1;
                }
                lits.extend_from_slice(c);
                clause_start.push(lits.len() as u32);
            }
            factor_start.push((clause_start.len() - 1) as u32);
            weight.push(*w);
            origin.push(*o);
            if w.is_finite() {
                soft_weight_sum += w;
            }
        }
        for a in 0..n {
            occ_count[a + 1] += occ_count[a];
        }
        let occ_start = occ_count.clone();
        let mut fill = occ_count;
        let mut occ = vec![
            Occ {
                clause_sign: 0,
                factor: 0
            };
            lits.len()
        ];
        for f in 0..weight.len() {
            for c in factor_start[f] as usize..factor_start[f + 1] as usize {
                for l in &lits[clause_start[c] as usize..clause_start[c + 1] as usize] {
                    let a = l.atom() as usize;
                    occ[fill[a] as usize] = Occ {
                        clause_sign: (c as u32) << 1 | l.is_positive() as u32,
                        factor: f as u32,
                    };
                    fill[a] += 1;
                }
            }
        }

        let mut block_start = vec![0u32];
        let mut block_atoms = Vec::new();
        for atoms in &self.blocks {
            block_atoms.extend_from_slice(atoms);
            block_start.push(block_atoms.len() as u32);
        }
        let free_atoms = (0..n as u32)
            .filter(|&a| block_of[a as usize] == NO_BLOCK)
            .collect();
        Ok(GroundNetwork {
            n_atoms: n,
            bias,
            clause_start,
            lits,
            factor_start,
            weight,
            origin,
            occ_start,
            occ,
            block_of,
            block_start,
            block_atoms,
            free_atoms,
            soft_weight_sum,
        })
    }
}

/// Sorts and deduplicates literals and clauses; drops tautologies. `None` when the CNF is
/// always true (no clause left).
fn normalise(clauses: Vec<Vec<Lit>>) -> Option<Vec<Vec<Lit>>> {
    let mut out: Vec<Vec<Lit>> = Vec::with_capacity(clauses.len());
    'clauses: for mut c in clauses {
        c.sort_unstable();
        c.dedup();
        for w in c.windows(2) {
            if w[0].atom() == w[1].atom() {
                continue 'clauses; // x v !x
            }
        }
        out.push(c);
    }
    if out.is_empty() {
        return None;
    }
    out.sort_unstable();
    out.dedup();
    // A clause that contains another is implied by it.
    if out.len() > 1 && out.len() <= 64 {
        let mut keep = vec![true; out.len()];
        for i in 0..out.len() {
            for j in 0..out.len() {
                if i != j && keep[j] && out[i] != out[j] && is_subset(&out[j], &out[i]) {
                    keep[i] = false;
                    break;
                }
            }
        }
        let mut k = keep.iter();
        out.retain(|_| *k.next().unwrap());
    }
    Some(out)
}

/// Whether sorted `a` is a subset of sorted `b`.
fn is_subset(a: &[Lit], b: &[Lit]) -> bool {
    let mut j = 0;
    for x in a {
        while j < b.len() && b[j] < *x {
            j += 1;
        }
        if j == b.len() || b[j] != *x {
            return false;
        }
        j += 1;
    }
    true
}

/// The CNF of the negation of a CNF: one clause per choice of one literal from each clause.
fn negate(cnf: &[Vec<Lit>]) -> Vec<Vec<Lit>> {
    let mut out: Vec<Vec<Lit>> = vec![Vec::new()];
    for c in cnf {
        let mut next = Vec::with_capacity(out.len() * c.len());
        for partial in &out {
            for l in c {
                let mut p = partial.clone();
                p.push(l.negated());
                next.push(p);
            }
        }
        out = next;
    }
    out
}
