//! Sparse count differences: for one formula in one world, how the number of true groundings
//! changes when one scored variable takes another value. Computed once per (formula, world);
//! every objective evaluation afterwards is a pass over these numbers only.
//!
//! A variable with values `0..k` and actual value `a` owns a run of *targets* in its world:
//! target `base` stands for "every value other than `a`" and targets `base + 1 + v` for value
//! `v` alone (blocks only; an atom has just `base`, its one other value). The score of value
//! `v != a` is `sum_f w_f * (delta_f[base] + delta_f[base + 1 + v])`. Most groundings of a
//! formula over a block mention only a few of its values, and the rest all behave alike, which
//! the `base` target captures in one number instead of `k - 1`.
//!
//! Which variables can change a grounding's truth: exactly those the evaluator reads. An
//! evaluation that never reads an atom would take the same path, and give the same result,
//! whatever that atom's value; so the evaluator's reads, recorded once in the data world, are a
//! complete candidate list (short-circuiting keeps it short) and `EXIST`/`FORALL` need no
//! special case.

use super::world::{NO_VALUE, Override, Probe, TrainingWorld};
use crate::hash::FxMap;
use mln_syntax::eval::{self, Context};
use mln_syntax::{ConstantId, FormulaDef, VarId};

/// One scored variable that some formula's counts refer to.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ActiveVar {
    /// First target (the "any other value" target).
    pub base: u32,
    /// Number of values (2 for an atom).
    pub k: u32,
    /// The value in the data.
    pub actual: u32,
    /// Weight of the variable's term in the objective (1, or WPLL's 1/groundings).
    pub scale: f64,
    /// An atom rather than a block.
    pub binary: bool,
}

/// The scored variables of one world that have counts, and their targets. Grows only:
/// a variable left without counts (its formulas removed) scores exactly like one never seen.
#[derive(Debug, Clone, Default)]
pub(crate) struct VarTable {
    map: FxMap<u64, u32>,
    /// The active variables.
    pub vars: Vec<ActiveVar>,
    /// Number of targets.
    pub n_targets: usize,
    /// `sum scale * ln k` over the active variables.
    pub active_log_k: f64,
}

impl VarTable {
    /// The index in [`VarTable::vars`] of the variable with key `key`, if it has counts.
    pub fn index(&self, key: u64) -> Option<usize> {
        self.map.get(&key).map(|&i| i as usize)
    }

    /// The base target of variable `var` of predicate `pred`, registering it if new.
    pub fn base(&mut self, world: &TrainingWorld, scales: &[f64], pred: usize, var: usize) -> u32 {
        let key = world.key(pred, var);
        if let Some(&i) = self.map.get(&key) {
            return self.vars[i as usize].base;
        }
        let l = &world.preds[pred];
        let binary = l.block.is_none();
        let base = self.n_targets as u32;
        let k = l.k as u32;
        self.n_targets += if binary { 1 } else { 1 + l.k };
        self.active_log_k += scales[pred] * (l.k as f64).ln();
        self.map.insert(key, self.vars.len() as u32);
        self.vars.push(ActiveVar {
            base,
            k,
            actual: l.actual(var),
            scale: scales[pred],
            binary,
        });
        base
    }
}

/// One formula's counts in one world.
#[derive(Debug, Clone, Default)]
pub(crate) struct Entries {
    /// Targets (sorted, distinct).
    pub targets: Vec<u32>,
    /// Count difference at each target.
    pub deltas: Vec<i32>,
    /// Groundings of the formula in the world.
    pub groundings: u64,
    /// Groundings true in the data.
    pub true_groundings: u64,
}

impl Entries {
    /// Number of stored count differences.
    pub fn len(&self) -> usize {
        self.targets.len()
    }
}

/// Counts `def` (constants in the world's ids) in `world`, registering the variables it
/// touches in `table`. `scored[p]`: predicate `p`'s variables are in the objective;
/// `scales[p]`: their weight.
pub(crate) fn count_formula(
    world: &TrainingWorld,
    table: &mut VarTable,
    def: &FormulaDef,
    scored: &[bool],
    scales: &[f64],
) -> Entries {
    let mut out = Entries::default();
    let ctx = Context {
        def,
        domain_sizes: &world.sizes,
    };
    let mut groundings = Groundings::new(world, def);
    let mut binding = vec![ConstantId(0); def.variables.len()];
    let mut rec: Vec<(u32, usize, u32)> = Vec::new();
    let mut raw: Vec<(u32, i32)> = Vec::new();
    let mut values: Vec<u32> = Vec::new();

    let eval_with = |binding: &mut [ConstantId], over: Override| -> i32 {
        let mut probe = Probe {
            world,
            over: Some(over),
            scored,
            record: None,
            state: None,
            atoms: None,
        };
        eval::formula(&ctx, &def.formula, binding, &mut probe) as i32
    };

    while groundings.next(&mut binding) {
        rec.clear();
        let t0 = {
            let mut probe = Probe {
                world,
                over: None,
                scored,
                record: Some(&mut rec),
                state: None,
                atoms: None,
            };
            eval::formula(&ctx, &def.formula, &mut binding, &mut probe) as i32
        };
        out.groundings += 1;
        out.true_groundings += t0 as u64;
        if !rec.is_empty() {
            rec.sort_unstable();
            rec.dedup();
            let mut i = 0;
            while i < rec.len() {
                let (pred, var, _) = rec[i];
                let mut j = i;
                values.clear();
                while j < rec.len() && rec[j].0 == pred && rec[j].1 == var {
                    values.push(rec[j].2);
                    j += 1;
                }
                i = j;
                let l = &world.preds[pred as usize];
                let actual = l.actual(var);
                if actual == NO_VALUE {
                    continue;
                }
                let over = |value| Override { pred, var, value };
                if l.block.is_none() {
                    let d = eval_with(&mut binding, over(1 - actual)) - t0;
                    if d != 0 {
                        let base = table.base(world, scales, pred as usize, var);
                        raw.push((base, d));
                    }
                    continue;
                }
                // A value that this grounding does not mention (nor the actual one): every
                // such value gives the same truth.
                let k = l.k as u32;
                let mut other = None;
                {
                    let mut c = 0u32;
                    let mut it = values.iter().peekable();
                    while c < k {
                        while it.peek().is_some_and(|&&v| v < c) {
                            it.next();
                        }
                        if c != actual && it.peek() != Some(&&c) {
                            other = Some(c);
                            break;
                        }
                        c += 1;
                    }
                }
                let base_d = other.map_or(0, |o| eval_with(&mut binding, over(o)) - t0);
                let mut base = None;
                if base_d != 0 {
                    let b = table.base(world, scales, pred as usize, var);
                    base = Some(b);
                    raw.push((b, base_d));
                }
                for &v in values.iter() {
                    if v == actual || v >= k {
                        continue;
                    }
                    let d = eval_with(&mut binding, over(v)) - t0 - base_d;
                    if d != 0 {
                        let b = *base
                            .get_or_insert_with(|| table.base(world, scales, pred as usize, var));
                        raw.push((b + 1 + v, d));
                    }
                }
            }
        }
    }
    finish(out, raw)
}

/// Every grounding of a formula's free variables in a training world, in odometer order (last
/// variable fastest): the one enumeration behind counting and the sampled query groundings.
pub(super) struct Groundings {
    /// The free variables, in the order their values advance.
    pub free: Vec<VarId>,
    odometer: crate::odometer::Odometer,
}

impl Groundings {
    /// The groundings of `def`'s free variables over `world`'s domains.
    pub fn new(world: &TrainingWorld, def: &FormulaDef) -> Self {
        let free = def.free_variables();
        let sizes = free
            .iter()
            .map(|v| world.sizes[def.variables[v.index()].domain.index()])
            .collect();
        Groundings {
            free,
            odometer: crate::odometer::Odometer::new(sizes),
        }
    }

    /// Writes the next grounding's constants into `binding` (indexed by variable); false once
    /// every grounding has been visited, or at once when a domain is empty.
    pub fn next(&mut self, binding: &mut [ConstantId]) -> bool {
        let Some(digits) = self.odometer.next() else {
            return false;
        };
        for (&v, &d) in self.free.iter().zip(digits) {
            binding[v.index()] = ConstantId(d);
        }
        true
    }
}

pub(super) fn finish(mut out: Entries, mut raw: Vec<(u32, i32)>) -> Entries {
    raw.sort_unstable_by_key(|e| e.0);
    for (t, d) in raw {
        if out.targets.last() == Some(&t) {
            *out.deltas.last_mut().expect("parallel vectors") += d;
        } else {
            out.targets.push(t);
            out.deltas.push(d);
        }
    }
    // Differences that cancelled out are dropped.
    let mut keep = 0;
    for i in 0..out.targets.len() {
        if out.deltas[i] != 0 {
            out.targets[keep] = out.targets[i];
            out.deltas[keep] = out.deltas[i];
            keep += 1;
        }
    }
    out.targets.truncate(keep);
    out.deltas.truncate(keep);
    out.targets.shrink_to_fit();
    out.deltas.shrink_to_fit();
    out
}
