//! Counting a conjunction of literals (the formulas structure learning proposes), and every
//! expansion of a `+` template of one, in one pass per world: a faster path to the same
//! [`Entries`] as `counts::count_formula`.
//!
//! The groundings are enumerated literal by literal, evidence literals first, and a binding
//! is dropped as soon as an evidence literal is false (then no query variable can change the
//! conjunction): `shape(c, +s) ^ colour(c, +k) ^ object(c, +o)` visits, per cluster, its one
//! shape and one colour and the 20 classes, not all 600 expansions. At a full binding the
//! count differences follow from the literals' truths directly: flipping query variable `V`
//! changes the conjunction only if every literal not on `V` holds in the data, and then to
//! the conjunction of `V`'s own literals at the new value.

use super::counts::{Entries, finish};
use super::world::{NO_VALUE, TrainingWorld};
use mln_syntax::{ConstantId, Formula, FormulaDef, Term};

/// A literal of a conjunction.
#[derive(Debug, Clone)]
pub(crate) struct Literal {
    pred: usize,
    args: Vec<Term>,
    positive: bool,
    /// Of a scored predicate.
    query: bool,
}

/// The literals of `def` when its formula is one literal or a conjunction of literals
/// (atoms, negated atoms) whose every variable is free and in some literal; `None` otherwise.
/// `scored[p]`: predicate `p` is scored. Evidence literals come first.
pub(crate) fn literals(def: &FormulaDef, scored: &[bool]) -> Option<Vec<Literal>> {
    let parts: Vec<&Formula> = match &def.formula {
        Formula::And(gs) => gs.iter().collect(),
        f => vec![f],
    };
    let mut out = Vec::with_capacity(parts.len());
    for f in parts {
        let (atom, positive) = match f {
            Formula::Atom(a) => (a, true),
            Formula::Not(g) => match &**g {
                Formula::Atom(a) => (a, false),
                _ => return None,
            },
            _ => return None,
        };
        out.push(Literal {
            pred: atom.predicate.index(),
            args: atom.args.clone(),
            positive,
            query: scored[atom.predicate.index()],
        });
    }
    let mut used = vec![false; def.variables.len()];
    for l in &out {
        for t in &l.args {
            if let Term::Var(v) = t {
                used[v.index()] = true;
            }
        }
    }
    if def.variables.iter().any(|v| v.quantified) || used.iter().any(|u| !u) {
        return None;
    }
    out.sort_by_key(|l| l.query);
    Some(out)
}

/// How a template's `+` variables pick its expansion in one world: per `+` variable (in
/// variable order), its variable index, the number of constants in the union domains (the
/// expansion's radix), and the union id of each of the world's constants.
pub(crate) struct PlusMap {
    pub vars: Vec<(usize, u32, Vec<u32>)>,
}

impl PlusMap {
    fn expansion(&self, binding: &[u32]) -> usize {
        self.vars.iter().fold(0usize, |e, (v, radix, union)| {
            e * *radix as usize + union[binding[*v] as usize] as usize
        })
    }
}

struct Walk<'a> {
    world: &'a TrainingWorld,
    lits: &'a [Literal],
    sizes: Vec<usize>,
    binding: Vec<u32>,
    bound: Vec<bool>,
    plus: &'a PlusMap,
    /// Per expansion: raw `(target, difference)` pairs and true groundings in the data.
    raw: Vec<Vec<(u32, i32)>>,
    true_groundings: Vec<u64>,
    lookup: &'a mut dyn FnMut(usize, usize) -> u32,
    /// Scratch: per query literal `(predicate, variable, value, truth in the data)`.
    reads: Vec<(usize, usize, u32, bool)>,
}

impl Walk<'_> {
    fn truth(&self, l: &Literal) -> bool {
        let args: Vec<ConstantId> = l
            .args
            .iter()
            .map(|t| match *t {
                Term::Var(v) => ConstantId(self.binding[v.index()]),
                Term::Const { id, .. } => id,
            })
            .collect();
        let p = &self.world.preds[l.pred];
        p.holds_index(p.atom_index(&args))
    }

    /// Binds the variables of literal `j` onwards.
    fn step(&mut self, j: usize) {
        if j == self.lits.len() {
            self.emit();
            return;
        }
        let l = &self.lits[j];
        let mut free: Vec<usize> = Vec::new();
        for t in &l.args {
            if let Term::Var(v) = t {
                if !self.bound[v.index()] && !free.contains(&v.index()) {
                    free.push(v.index());
                }
            }
        }
        if free.iter().any(|&v| self.sizes[v] == 0) {
            return;
        }
        for &v in &free {
            self.bound[v] = true;
            self.binding[v] = 0;
        }
        loop {
            if l.query || self.truth(l) == l.positive {
                self.step(j + 1);
            }
            // Next combination of the free variables (last fastest).
            let mut done = true;
            for &v in free.iter().rev() {
                self.binding[v] += 1;
                if (self.binding[v] as usize) < self.sizes[v] {
                    done = false;
                    break;
                }
                self.binding[v] = 0;
            }
            if done {
                break;
            }
        }
        for &v in &free {
            self.bound[v] = false;
        }
    }

    /// One grounding whose evidence literals all hold: its truth and count differences.
    fn emit(&mut self) {
        let e = self.plus.expansion(&self.binding);
        self.reads.clear();
        for l in self.lits.iter().filter(|l| l.query) {
            let args: Vec<ConstantId> = l
                .args
                .iter()
                .map(|t| match *t {
                    Term::Var(v) => ConstantId(self.binding[v.index()]),
                    Term::Const { id, .. } => id,
                })
                .collect();
            let p = &self.world.preds[l.pred];
            let (var, val) = p.var_of(&args);
            let holds = p.holds_index(p.atom_index(&args)) == l.positive;
            self.reads.push((l.pred, var, val, holds));
        }
        let positive: Vec<bool> = self
            .lits
            .iter()
            .filter(|l| l.query)
            .map(|l| l.positive)
            .collect();
        let t0 = self.reads.iter().all(|r| r.3);
        self.true_groundings[e] += t0 as u64;
        for i in 0..self.reads.len() {
            let (pred, var, _, _) = self.reads[i];
            // Each variable once, at its first literal.
            if self.reads[..i].iter().any(|r| r.0 == pred && r.1 == var) {
                continue;
            }
            let mine = |r: &(usize, usize, u32, bool)| r.0 == pred && r.1 == var;
            if !self.reads.iter().filter(|r| !mine(r)).all(|r| r.3) {
                continue;
            }
            let layout = &self.world.preds[pred];
            let actual = layout.actual(var);
            if actual == NO_VALUE {
                continue;
            }
            // The conjunction of this variable's literals at value `x`.
            let reads = &self.reads;
            let at = |x: u32| {
                reads
                    .iter()
                    .zip(&positive)
                    .filter(|(r, _)| mine(r))
                    .all(|(r, &pos)| (x == r.2) == pos)
            };
            let t0 = t0 as i32;
            if layout.block.is_none() {
                let d = at(1 - actual) as i32 - t0;
                if d != 0 {
                    let base = (self.lookup)(pred, var);
                    self.raw[e].push((base, d));
                }
                continue;
            }
            let k = layout.k as u32;
            let mut mentioned: Vec<u32> = reads.iter().filter(|r| mine(r)).map(|r| r.2).collect();
            mentioned.sort_unstable();
            mentioned.dedup();
            let other = (0..k).find(|c| *c != actual && !mentioned.contains(c));
            let base_d = other.map_or(0, |o| at(o) as i32 - t0);
            let mut base = None;
            if base_d != 0 {
                let b = (self.lookup)(pred, var);
                base = Some(b);
                self.raw[e].push((b, base_d));
            }
            for &v in &mentioned {
                if v == actual || v >= k {
                    continue;
                }
                let d = at(v) as i32 - t0 - base_d;
                if d != 0 {
                    let b = *base.get_or_insert_with(|| (self.lookup)(pred, var));
                    self.raw[e].push((b + 1 + v, d));
                }
            }
        }
    }
}

/// Counts the conjunction `lits` of `def` (constants in the world's ids) in `world`, one
/// [`Entries`] per expansion of its `+` variables (`plus`; `n_expansions` of them, one when
/// it has none). `lookup(pred, var)`: the base target of a scored variable (registering it).
pub(crate) fn count_conjunction(
    world: &TrainingWorld,
    def: &FormulaDef,
    lits: &[Literal],
    plus: &PlusMap,
    n_expansions: usize,
    lookup: &mut dyn FnMut(usize, usize) -> u32,
) -> Vec<Entries> {
    let sizes: Vec<usize> = def
        .variables
        .iter()
        .map(|v| world.sizes[v.domain.index()])
        .collect();
    // Every expansion has the same groundings: one per binding of the other variables.
    let groundings: u64 = sizes
        .iter()
        .enumerate()
        .filter(|(v, _)| !plus.vars.iter().any(|p| p.0 == *v))
        .map(|(_, &s)| s as u64)
        .product();
    let n = def.variables.len();
    let mut walk = Walk {
        world,
        lits,
        sizes,
        binding: vec![0; n],
        bound: vec![false; n],
        plus,
        raw: vec![Vec::new(); n_expansions],
        true_groundings: vec![0; n_expansions],
        lookup,
        reads: Vec::new(),
    };
    walk.step(0);
    let Walk {
        raw,
        true_groundings,
        ..
    } = walk;
    raw.into_iter()
        .zip(true_groundings)
        .map(|(r, t)| {
            finish(
                Entries {
                    groundings,
                    true_groundings: t,
                    ..Entries::default()
                },
                r,
            )
        })
        .collect()
}
