//! One evaluation of the (pseudo-)log-likelihood and its gradient in one world: scatter the
//! weighted count differences into per-target scores, one pass over the variables for their
//! log-conditionals and probabilities, then gather the gradient.
//!
//! For a variable `V` with data value `a`, `log P(V = a | rest) = -log sum_v exp(z_v)` with
//! `z_a = 0` and `z_v = sum_f w_f delta_f(V, v)`; its derivative in `w_f` is
//! `-sum_v P(V = v | rest) delta_f(V, v)`. Values made impossible by a hard formula get
//! probability 0.
//!
//! The per-formula counts are what adding and removing formulas edits; evaluation runs on a
//! *compiled* copy per world, rebuilt after such edits (its cost is about one evaluation):
//! - one flat array of `(target, parameter, delta)` for all formulas, no per-formula loop;
//! - fixed (`#fixweight`) formulas folded into constant scores, hard ones into a feasibility
//!   mask;
//! - variables with identical counts (same values, data value, weight and differences: e.g.
//!   most `Friends` atoms of a social network) merged into one class evaluated once and
//!   counted with its multiplicity.

use super::counts::{Entries, VarTable};
use super::world::TrainingWorld;
use crate::hash::FxMap;

/// What a formula contributes to an evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Role {
    /// A learned weight: parameter index.
    Param(usize),
    /// A soft weight kept as it is (`#fixweight`).
    Fixed(f64),
    /// Hard (`+1`: must hold; `-1`: a `-inf` weight, must not hold): excludes values.
    Hard(i32),
}

/// A class of identical variables.
#[derive(Debug, Clone, Copy)]
struct Class {
    base: u32,
    k: u32,
    actual: u32,
    binary: bool,
    /// The variables' objective weight times the class size.
    weight: f64,
}

/// The evaluation layout of one world.
#[derive(Debug, Clone, Default)]
pub(crate) struct Compiled {
    classes: Vec<Class>,
    /// Per compiled target: constant score (fixed formulas) and hard feasibility.
    fixed: Vec<f64>,
    forbidden: Vec<bool>,
    targets: Vec<u32>,
    params: Vec<u32>,
    deltas: Vec<f64>,
    score: Vec<f64>,
    prob: Vec<f64>,
    /// `-sum scale * ln k` over the active variables left out (enumerated elsewhere).
    offset: f64,
}

/// A training world with its counts layout.
#[derive(Debug)]
pub(crate) struct WorldState {
    /// Shared by the learner's clones (never changed after it is laid out).
    pub world: std::sync::Arc<TrainingWorld>,
    pub table: VarTable,
    /// Per target: sum of the hard formulas' count differences (signed by [`Role::Hard`]).
    pub hard: Vec<i32>,
    /// `sum scale * -ln k` over every scored variable (active or not).
    pub log_uniform: f64,
    /// The evaluation layout; `None` after an edit.
    pub compiled: Option<Compiled>,
}

impl Clone for WorldState {
    /// A clone without the evaluation layout (rebuilt on its first evaluation): clones are
    /// what structure learning edits, so a copied layout would be dropped unused.
    fn clone(&self) -> Self {
        WorldState {
            world: self.world.clone(),
            table: self.table.clone(),
            hard: self.hard.clone(),
            log_uniform: self.log_uniform,
            compiled: None,
        }
    }
}

impl WorldState {
    pub fn new(world: TrainingWorld, scored: &[bool], scales: &[f64]) -> Self {
        let mut log_uniform = 0.0;
        for (p, l) in world.preds.iter().enumerate() {
            if scored[p] && l.k > 0 {
                let valued = match l.block {
                    Some(_) => l
                        .value
                        .iter()
                        .filter(|&&v| v != super::world::NO_VALUE)
                        .count(),
                    None => l.n_vars,
                };
                log_uniform -= scales[p] * valued as f64 * (l.k as f64).ln();
            }
        }
        WorldState {
            world: std::sync::Arc::new(world),
            table: VarTable::default(),
            hard: Vec::new(),
            log_uniform,
            compiled: None,
        }
    }

    /// Adds (`sign = 1`) or removes (`-1`) a hard formula's counts.
    pub fn apply_hard(&mut self, e: &Entries, sign: i32) {
        self.hard.resize(self.table.n_targets, 0);
        for (&t, &d) in e.targets.iter().zip(&e.deltas) {
            self.hard[t as usize] += sign * d;
        }
    }

    /// Builds the evaluation layout from the formulas' roles and their entries in this world,
    /// leaving out the variables whose keys are in `excluded` (their terms are computed
    /// elsewhere: the linked components).
    pub fn compile<'a>(
        &mut self,
        formulas: impl Iterator<Item = (Role, &'a Entries)>,
        excluded: &[u64],
    ) {
        let n = self.table.n_targets;
        self.hard.resize(n, 0);
        // Owner variable of every target.
        let mut owner = vec![0u32; n];
        for (i, v) in self.table.vars.iter().enumerate() {
            let len = if v.binary { 1 } else { 1 + v.k as usize };
            owner[v.base as usize..v.base as usize + len].fill(i as u32);
        }
        // Each variable's learned entries `(offset, param, delta)` and fixed scores.
        let nv = self.table.vars.len();
        let mut fixed = vec![0.0; n];
        let mut per_var: Vec<Vec<(u32, u32, i32)>> = vec![Vec::new(); nv];
        for (role, e) in formulas {
            match role {
                Role::Param(p) => {
                    for (&t, &d) in e.targets.iter().zip(&e.deltas) {
                        let v = owner[t as usize] as usize;
                        let off = t - self.table.vars[v].base;
                        per_var[v].push((off, p as u32, d));
                    }
                }
                Role::Fixed(w) => {
                    for (&t, &d) in e.targets.iter().zip(&e.deltas) {
                        fixed[t as usize] += w * d as f64;
                    }
                }
                Role::Hard(_) => {}
            }
        }
        // Merge identical variables.
        #[derive(PartialEq, Eq, Hash)]
        struct Key {
            k: u32,
            actual: u32,
            binary: bool,
            scale: u64,
            hard: Vec<bool>,
            fixed: Vec<u64>,
            entries: Vec<(u32, u32, i32)>,
        }
        let mut index: FxMap<Key, usize> = FxMap::default();
        let mut c = Compiled::default();
        let mut reps: Vec<usize> = Vec::new();
        let mut skip = vec![false; nv];
        for &key in excluded {
            if let Some(i) = self.table.index(key) {
                skip[i] = true;
            }
        }
        for (i, v) in self.table.vars.iter().enumerate() {
            if skip[i] {
                c.offset -= v.scale * (v.k as f64).ln();
                continue;
            }
            let len = if v.binary { 1 } else { 1 + v.k as usize };
            let (b, entries) = (v.base as usize, std::mem::take(&mut per_var[i]));
            let mut entries = entries;
            entries.sort_unstable();
            let key = Key {
                k: v.k,
                actual: v.actual,
                binary: v.binary,
                scale: v.scale.to_bits(),
                hard: self.forbidden_run(v.binary, b, len),
                fixed: fixed[b..b + len].iter().map(|x| x.to_bits()).collect(),
                entries,
            };
            match index.get(&key) {
                Some(&cl) => c.classes[cl].weight += v.scale,
                None => {
                    let base = c.fixed.len() as u32;
                    c.fixed.extend_from_slice(&fixed[b..b + len]);
                    c.forbidden.extend_from_slice(&key.hard);
                    for &(off, p, d) in &key.entries {
                        c.targets.push(base + off);
                        c.params.push(p);
                        c.deltas.push(d as f64);
                    }
                    index.insert(key, c.classes.len());
                    reps.push(i);
                    c.classes.push(Class {
                        base,
                        k: v.k,
                        actual: v.actual,
                        binary: v.binary,
                        weight: v.scale,
                    });
                }
            }
        }
        c.score = vec![0.0; c.fixed.len()];
        c.prob = vec![0.0; c.fixed.len()];
        self.compiled = Some(c);
    }

    /// Which values of a variable's targets are excluded by hard formulas: for an atom, its
    /// one target; for a block, `base` then one per value (a value is out when its total hard
    /// difference, base plus own, is negative).
    fn forbidden_run(&self, binary: bool, b: usize, len: usize) -> Vec<bool> {
        if binary {
            vec![self.hard[b] < 0]
        } else {
            let hb = self.hard[b];
            std::iter::once(false)
                .chain(self.hard[b + 1..b + len].iter().map(|&h| hb + h < 0))
                .collect()
        }
    }

    /// Number of variable classes and of compiled entries (after [`WorldState::compile`]).
    pub fn compiled_size(&self) -> (usize, usize) {
        self.compiled
            .as_ref()
            .map_or((0, 0), |c| (c.classes.len(), c.targets.len()))
    }

    /// The world's objective term; adds `d/dw` of it to `grad` (indexed by parameter).
    /// Needs [`WorldState::compile`] first.
    pub fn evaluate(&mut self, weights: &[f64], grad: &mut [f64]) -> f64 {
        let c = self.compiled.as_mut().expect("compiled before evaluation");
        c.score.copy_from_slice(&c.fixed);
        let score = &mut c.score[..];
        for ((&t, &p), &d) in c.targets.iter().zip(&c.params).zip(&c.deltas) {
            score[t as usize] += weights[p as usize] * d;
        }
        let (forbidden, prob) = (&c.forbidden[..], &mut c.prob[..]);
        // Start from the uniform log-probability of every scored variable, then correct the
        // active ones (class by class).
        let mut obj = self.log_uniform + self.table.active_log_k + c.offset;
        for v in &c.classes {
            let b = v.base as usize;
            if v.binary {
                if forbidden[b] {
                    prob[b] = 0.0;
                    continue;
                }
                let z = score[b];
                // -ln(1 + e^z) and the logistic function, stably.
                let (lp, p) = if z > 0.0 {
                    let e = (-z).exp();
                    (-z - e.ln_1p(), 1.0 / (1.0 + e))
                } else {
                    let e = z.exp();
                    (-e.ln_1p(), e / (1.0 + e))
                };
                obj += v.weight * lp;
                prob[b] = v.weight * p;
            } else {
                let k = v.k as usize;
                let a = v.actual as usize;
                let sb = score[b];
                let mut max = 0.0f64;
                for j in 0..k {
                    let t = b + 1 + j;
                    let z = if j == a || forbidden[t] {
                        f64::NEG_INFINITY
                    } else {
                        sb + score[t]
                    };
                    prob[t] = z;
                    max = max.max(z);
                }
                // Values without counts of their own all score `sb`: one exponential for
                // them (most of a block's values), one per value with counts.
                let eb = (sb - max).exp();
                let mut sum = (-max).exp();
                for j in 0..k {
                    let t = b + 1 + j;
                    let z = prob[t];
                    let e = if z == f64::NEG_INFINITY {
                        0.0
                    } else if score[t] == 0.0 {
                        eb
                    } else {
                        (z - max).exp()
                    };
                    prob[t] = e;
                    sum += e;
                }
                obj -= v.weight * (max + sum.ln());
                let inv = 1.0 / sum;
                let mut others = 0.0;
                for j in 0..k {
                    let t = b + 1 + j;
                    let p = prob[t] * inv;
                    others += p;
                    prob[t] = v.weight * p;
                }
                prob[b] = v.weight * others;
            }
        }
        for ((&t, &p), &d) in c.targets.iter().zip(&c.params).zip(&c.deltas) {
            grad[p as usize] -= prob[t as usize] * d;
        }
        obj
    }
}
