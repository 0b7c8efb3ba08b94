//! One evaluation of the (pseudo-)log-likelihood and its gradient in one world: scatter the
//! weighted count differences into per-target scores, one pass over the active variables for
//! their log-conditionals and probabilities, then gather the gradient formula by formula.
//!
//! For a variable `V` with data value `a`, `log P(V = a | rest) = -log sum_v exp(z_v)` with
//! `z_a = 0` and `z_v = sum_f w_f delta_f(V, v)`; its derivative in `w_f` is
//! `-sum_v P(V = v | rest) delta_f(V, v)`. Values made impossible by a hard formula get
//! probability 0.

use super::counts::{Entries, VarTable};
use super::world::TrainingWorld;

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

/// A training world with its counts layout and scratch space.
#[derive(Debug, Clone)]
pub(crate) struct WorldState {
    pub world: TrainingWorld,
    pub table: VarTable,
    /// Per target: sum of the hard formulas' count differences (signed by [`Role::Hard`]).
    pub hard: Vec<i32>,
    /// `sum scale * -ln k` over every scored variable (active or not).
    pub log_uniform: f64,
    score: Vec<f64>,
    prob: Vec<f64>,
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
            world,
            table: VarTable::default(),
            hard: Vec::new(),
            log_uniform,
            score: Vec::new(),
            prob: Vec::new(),
        }
    }

    /// Adds (`sign = 1`) or removes (`-1`) a hard formula's counts.
    pub fn apply_hard(&mut self, e: &Entries, sign: i32) {
        self.hard.resize(self.table.n_targets, 0);
        for (&t, &d) in e.targets.iter().zip(&e.deltas) {
            self.hard[t as usize] += sign * d;
        }
    }

    /// The world's objective term; adds `d/dw` of it to `grad` (indexed by parameter).
    /// `formulas` yields each formula's role and its entries in this world.
    pub fn evaluate<'a>(
        &mut self,
        formulas: impl Iterator<Item = (Role, &'a Entries)> + Clone,
        weights: &[f64],
        grad: &mut [f64],
    ) -> f64 {
        let n = self.table.n_targets;
        self.hard.resize(n, 0);
        self.score.clear();
        self.score.resize(n, 0.0);
        self.prob.resize(n, 0.0);
        let score = &mut self.score[..];
        for (role, e) in formulas.clone() {
            let w = match role {
                Role::Param(i) => weights[i],
                Role::Fixed(w) => w,
                Role::Hard(_) => continue,
            };
            if w == 0.0 {
                continue;
            }
            for (&t, &d) in e.targets.iter().zip(&e.deltas) {
                score[t as usize] += w * d as f64;
            }
        }
        let hard = &self.hard[..];
        let prob = &mut self.prob[..];
        // Start from the uniform log-probability of every scored variable, then correct the
        // active ones.
        let mut obj = self.log_uniform + self.table.active_log_k;
        for v in &self.table.vars {
            let b = v.base as usize;
            if v.binary {
                if hard[b] < 0 {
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
                obj += v.scale * lp;
                prob[b] = v.scale * p;
            } else {
                let k = v.k as usize;
                let a = v.actual as usize;
                let (hb, sb) = (hard[b], score[b]);
                let mut max = 0.0f64;
                for j in 0..k {
                    let t = b + 1 + j;
                    let z = if j == a || hb + hard[t] < 0 {
                        f64::NEG_INFINITY
                    } else {
                        sb + score[t]
                    };
                    prob[t] = z;
                    max = max.max(z);
                }
                let mut sum = (-max).exp();
                for j in 0..k {
                    sum += (prob[b + 1 + j] - max).exp();
                }
                let lse = max + sum.ln();
                obj -= v.scale * lse;
                let mut others = 0.0;
                for j in 0..k {
                    let t = b + 1 + j;
                    let p = (prob[t] - lse).exp();
                    others += p;
                    prob[t] = v.scale * p;
                }
                prob[b] = v.scale * others;
            }
        }
        for (role, e) in formulas {
            if let Role::Param(i) = role {
                let mut g = 0.0;
                for (&t, &d) in e.targets.iter().zip(&e.deltas) {
                    g += prob[t as usize] * d as f64;
                }
                grad[i] -= g;
            }
        }
        obj
    }
}
