//! The exact conditional log-likelihood when formulas link query variables, by enumeration per
//! connected component.
//!
//! Given the evidence, the query variables (atoms, or `!` blocks) of one world fall into
//! components: two variables are linked when some grounding's truth depends on both. The
//! conditional distribution factorises over components, so `log P(query = data | evidence)` is
//! a sum over components of `score(data) - log sum_s exp(score(s))`, `s` ranging over the
//! component's joint states. When every component has few joint states this is exact and
//! cheap; otherwise the learner falls back to sampling.
//!
//! Which groundings depend on which variables is found by a three-valued evaluation: query
//! atoms unknown, everything else from the data. A grounding whose value is decided by the
//! evidence alone (`near(a, b) ^ ...` with `near(a, b)` false) links nothing; the others are
//! tabulated over the joint values of the query variables they read, and dropped if the table
//! is constant. Scores are kept relative to the data state, as differences of true-grounding
//! counts per formula.

use super::objective::Role;
use super::world::{NO_VALUE, Probe, TrainingWorld};
use mln_syntax::eval::{self, Context};
use mln_syntax::{ConstantId, Formula, FormulaDef, Term, VarId};
use std::collections::HashMap;

/// A component of linked query variables with its joint states enumerated.
#[derive(Debug, Clone, Default)]
struct Component {
    /// Number of joint states.
    n_states: usize,
    /// Per state, the range of its entries in `slots` / `deltas`.
    offsets: Vec<u32>,
    /// Formula slot of each entry.
    slots: Vec<u32>,
    /// True-grounding count of the slot's formula in this state minus in the data state.
    deltas: Vec<i32>,
}

/// One world's exact conditional log-likelihood layout.
#[derive(Debug, Clone, Default)]
pub(crate) struct Layout {
    components: Vec<Component>,
    /// `-sum ln k` over the valued query variables that no grounding depends on.
    constant: f64,
    /// Joint states of the largest component.
    pub largest: u64,
    /// Scratch scores, one per state of the largest component.
    scratch: Vec<f64>,
}

/// A component too large to enumerate: its number of joint states (saturated).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct TooLarge(pub u64);

/// A grounding that depends on query variables: its formula, its variables (dense ids) and
/// its truth for every joint value of them (first variable slowest).
struct Dep {
    slot: u32,
    vars: Vec<u32>,
    table: Vec<bool>,
}

/// The query variables of one world that some grounding reads.
#[derive(Default)]
struct Vars {
    index: HashMap<(u32, usize), u32>,
    /// `(predicate, variable)`, values and data value per dense id.
    list: Vec<(u32, usize)>,
    k: Vec<u32>,
    actual: Vec<u32>,
}

impl Vars {
    fn id(&mut self, world: &TrainingWorld, pred: u32, var: usize) -> u32 {
        if let Some(&i) = self.index.get(&(pred, var)) {
            return i;
        }
        let l = &world.preds[pred as usize];
        let i = self.list.len() as u32;
        self.index.insert((pred, var), i);
        self.list.push((pred, var));
        self.k.push(l.k as u32);
        self.actual.push(l.actual(var));
        i
    }
}

/// Three-valued evaluation (Kleene): `None` when the value depends on a query variable.
/// Pushes every query variable read; a sub-formula whose value is decided drops the variables
/// it pushed, so what is left are those the grounding's value can depend on.
struct Walk<'a> {
    world: &'a TrainingWorld,
    scored: &'a [bool],
    found: Vec<(u32, usize)>,
}

impl Walk<'_> {
    fn eval(&mut self, ctx: &Context<'_>, f: &Formula, binding: &mut [ConstantId]) -> Option<bool> {
        let mark = self.found.len();
        let r = self.inner(ctx, f, binding);
        if r.is_some() {
            self.found.truncate(mark);
        }
        r
    }

    fn inner(
        &mut self,
        ctx: &Context<'_>,
        f: &Formula,
        binding: &mut [ConstantId],
    ) -> Option<bool> {
        let resolve = |t: &Term, b: &[ConstantId]| match *t {
            Term::Var(v) => b[v.index()],
            Term::Const { id, .. } => id,
        };
        match f {
            Formula::Atom(a) => {
                let args: Vec<ConstantId> = a.args.iter().map(|t| resolve(t, binding)).collect();
                let p = a.predicate.index();
                let l = &self.world.preds[p];
                if self.scored[p] {
                    let (v, _) = l.var_of(&args);
                    // A block without a value in the data is not scored: it stays as it is.
                    if l.block.is_none() || l.value[v] != NO_VALUE {
                        self.found.push((p as u32, v));
                        return None;
                    }
                }
                Some(l.holds_index(l.atom_index(&args)))
            }
            Formula::Equal(a, b) => Some(resolve(a, binding) == resolve(b, binding)),
            Formula::Not(g) => self.eval(ctx, g, binding).map(|x| !x),
            Formula::And(gs) => self.junction(ctx, gs.iter(), binding, false),
            Formula::Or(gs) => self.junction(ctx, gs.iter(), binding, true),
            Formula::Implies(a, b) => {
                let ta = self.eval(ctx, a, binding);
                if ta == Some(false) {
                    return Some(true);
                }
                let tb = self.eval(ctx, b, binding);
                match (ta, tb) {
                    (_, Some(true)) => Some(true),
                    (Some(x), Some(y)) => Some(!x || y),
                    _ => None,
                }
            }
            Formula::Equiv(a, b) => {
                let ta = self.eval(ctx, a, binding);
                let tb = self.eval(ctx, b, binding);
                Some(ta? == tb?)
            }
            Formula::Exists(vs, g) => self.quantified(ctx, vs, g, binding, true),
            Formula::Forall(vs, g) => self.quantified(ctx, vs, g, binding, false),
        }
    }

    /// A conjunction (`decisive = false`) or disjunction (`true`).
    fn junction<'f>(
        &mut self,
        ctx: &Context<'_>,
        gs: impl Iterator<Item = &'f Formula>,
        binding: &mut [ConstantId],
        decisive: bool,
    ) -> Option<bool> {
        let mut out = Some(!decisive);
        for g in gs {
            match self.eval(ctx, g, binding) {
                Some(x) if x == decisive => return Some(decisive),
                Some(_) => {}
                None => out = None,
            }
        }
        out
    }

    fn quantified(
        &mut self,
        ctx: &Context<'_>,
        vars: &[VarId],
        body: &Formula,
        binding: &mut [ConstantId],
        exists: bool,
    ) -> Option<bool> {
        let Some((&first, rest)) = vars.split_first() else {
            return self.eval(ctx, body, binding);
        };
        let size = ctx.domain_sizes[ctx.def.variables[first.index()].domain.index()];
        let mut out = Some(!exists);
        for c in 0..size as u32 {
            binding[first.index()] = ConstantId(c);
            match self.quantified(ctx, rest, body, binding, exists) {
                Some(x) if x == exists => return Some(exists),
                Some(_) => {}
                None => out = None,
            }
        }
        out
    }
}

fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let up = parent[parent[x as usize] as usize];
        parent[x as usize] = up;
        x = up;
    }
    x
}

/// Mixed-radix index of `vals` (first slowest) over radices `ks`.
fn index_of(vals: impl Iterator<Item = (u32, u32)>) -> usize {
    vals.fold(0usize, |i, (v, k)| i * k as usize + v as usize)
}

/// Builds the layout of `world`. `formulas`: `(slot, world-space definition)` of every live
/// formula; `scored`: the query predicates; `limit`: most joint states of one component.
/// Components are found before anything is tabulated, so that a world whose query atoms are
/// all linked (scene co-occurrence) is refused after one pass over the groundings.
pub(crate) fn build(
    world: &TrainingWorld,
    formulas: &[(u32, FormulaDef)],
    scored: &[bool],
    limit: u64,
) -> Result<Layout, TooLarge> {
    let mut vars = Vars::default();
    // Groundings that may depend on query variables: formula index, binding, variables.
    let mut pending: Vec<(usize, Vec<ConstantId>, Vec<u32>)> = Vec::new();
    for (fi, (_, def)) in formulas.iter().enumerate() {
        let ctx = Context {
            def,
            domain_sizes: &world.sizes,
        };
        let mut groundings = super::counts::Groundings::new(world, def);
        let mut binding = vec![ConstantId(0); def.variables.len()];
        let mut walk = Walk {
            world,
            scored,
            found: Vec::new(),
        };
        while groundings.next(&mut binding) {
            walk.found.clear();
            if walk.eval(&ctx, &def.formula, &mut binding).is_some() {
                continue;
            }
            walk.found.sort_unstable();
            walk.found.dedup();
            let ids = walk
                .found
                .iter()
                .map(|&(p, v)| vars.id(world, p, v))
                .collect();
            pending.push((fi, binding.clone(), ids));
        }
    }
    // Components: union the variables of every such grounding.
    let nv = vars.list.len();
    let mut parent: Vec<u32> = (0..nv as u32).collect();
    for (_, _, ids) in &pending {
        let r = find(&mut parent, ids[0]);
        for &v in &ids[1..] {
            let s = find(&mut parent, v);
            parent[s as usize] = r;
        }
    }
    let mut root_of: HashMap<u32, usize> = HashMap::new();
    let mut members: Vec<Vec<u32>> = Vec::new();
    for v in 0..nv as u32 {
        let r = find(&mut parent, v);
        let c = *root_of.entry(r).or_insert_with(|| {
            members.push(Vec::new());
            members.len() - 1
        });
        members[c].push(v);
    }
    let mut largest = 0u64;
    for m in &members {
        let n = m
            .iter()
            .try_fold(1u64, |acc, &v| acc.checked_mul(vars.k[v as usize] as u64))
            .unwrap_or(u64::MAX);
        largest = largest.max(n);
    }
    if largest > limit {
        return Err(TooLarge(largest));
    }
    // Tabulate each grounding over its variables; constant ones depend on nothing.
    let mut state: Vec<Vec<u32>> = world
        .preds
        .iter()
        .enumerate()
        .map(|(p, l)| match scored[p] {
            true => (0..l.n_vars).map(|v| l.actual(v)).collect(),
            false => Vec::new(),
        })
        .collect();
    let mut by_comp: Vec<Vec<Dep>> = (0..members.len()).map(|_| Vec::new()).collect();
    for (fi, mut binding, ids) in pending {
        let (slot, def) = &formulas[fi];
        let ctx = Context {
            def,
            domain_sizes: &world.sizes,
        };
        let joint: u64 = ids.iter().map(|&i| vars.k[i as usize] as u64).product();
        let table = tabulate(
            world,
            &ctx,
            def,
            &mut binding,
            &ids,
            &vars,
            scored,
            &mut state,
            joint,
        );
        if table.iter().all(|&t| t == table[0]) {
            continue;
        }
        let c = root_of[&find(&mut parent, ids[0])];
        by_comp[c].push(Dep {
            slot: *slot,
            vars: ids,
            table,
        });
    }
    // Every valued query variable outside the components contributes its uniform term.
    let mut constant = 0.0;
    for (p, l) in world.preds.iter().enumerate() {
        if !scored[p] || l.k == 0 {
            continue;
        }
        let valued = match l.block {
            Some(_) => l.value.iter().filter(|&&v| v != NO_VALUE).count(),
            None => l.n_vars,
        };
        constant -= valued as f64 * (l.k as f64).ln();
    }
    for &k in &vars.k {
        constant += (k as f64).ln();
    }
    let n_slots = formulas
        .iter()
        .map(|(s, _)| *s as usize + 1)
        .max()
        .unwrap_or(0);
    let components = members
        .iter()
        .zip(&by_comp)
        .map(|(m, ds)| enumerate(m, ds, &vars, n_slots))
        .collect();
    Ok(Layout {
        components,
        constant,
        largest,
        scratch: vec![0.0; largest as usize],
    })
}

/// The truth of one grounding for every joint value of its variables `ids`.
#[allow(clippy::too_many_arguments)]
fn tabulate(
    world: &TrainingWorld,
    ctx: &Context<'_>,
    def: &FormulaDef,
    binding: &mut [ConstantId],
    ids: &[u32],
    vars: &Vars,
    scored: &[bool],
    state: &mut [Vec<u32>],
    joint: u64,
) -> Vec<bool> {
    let mut table = Vec::with_capacity(joint as usize);
    for code in 0..joint {
        let mut c = code;
        for &i in ids.iter().rev() {
            let k = vars.k[i as usize] as u64;
            let (p, v) = vars.list[i as usize];
            state[p as usize][v] = (c % k) as u32;
            c /= k;
        }
        let mut probe = Probe {
            world,
            over: None,
            scored,
            record: None,
            state: Some(&*state),
        };
        table.push(eval::formula(ctx, &def.formula, binding, &mut probe));
    }
    for &i in ids {
        let (p, v) = vars.list[i as usize];
        state[p as usize][v] = vars.actual[i as usize];
    }
    table
}

/// Enumerates a component's joint states: per state, the count differences per formula.
fn enumerate(members: &[u32], deps: &[Dep], vars: &Vars, n_slots: usize) -> Component {
    let local: HashMap<u32, usize> = members.iter().enumerate().map(|(i, &v)| (v, i)).collect();
    let ks: Vec<u32> = members.iter().map(|&v| vars.k[v as usize]).collect();
    let n_states: usize = ks.iter().map(|&k| k as usize).product();
    let dep_local: Vec<Vec<usize>> = deps
        .iter()
        .map(|d| d.vars.iter().map(|v| local[v]).collect())
        .collect();
    let dep_index =
        |d: usize, vals: &[u32]| index_of(dep_local[d].iter().map(|&i| (vals[i], ks[i])));
    let data_vals: Vec<u32> = members.iter().map(|&v| vars.actual[v as usize]).collect();
    let data_truth: Vec<bool> = (0..deps.len())
        .map(|d| deps[d].table[dep_index(d, &data_vals)])
        .collect();
    let mut acc = vec![0i32; n_slots];
    let mut touched: Vec<u32> = Vec::new();
    let mut c = Component {
        n_states,
        offsets: Vec::with_capacity(n_states + 1),
        ..Default::default()
    };
    let mut vals = vec![0u32; members.len()];
    for _ in 0..n_states {
        c.offsets.push(c.slots.len() as u32);
        for (d, dep) in deps.iter().enumerate() {
            let t = dep.table[dep_index(d, &vals)];
            if t != data_truth[d] {
                let s = dep.slot as usize;
                if acc[s] == 0 && !touched.contains(&dep.slot) {
                    touched.push(dep.slot);
                }
                acc[s] += t as i32 - data_truth[d] as i32;
            }
        }
        touched.sort_unstable();
        for &s in &touched {
            if acc[s as usize] != 0 {
                c.slots.push(s);
                c.deltas.push(acc[s as usize]);
            }
            acc[s as usize] = 0;
        }
        touched.clear();
        // Next state (last variable fastest).
        for i in (0..vals.len()).rev() {
            vals[i] += 1;
            if vals[i] < ks[i] {
                break;
            }
            vals[i] = 0;
        }
    }
    c.offsets.push(c.slots.len() as u32);
    c
}

impl Layout {
    /// The world's conditional log-likelihood at `weights`; adds its gradient to `grad`.
    /// `roles[slot]`: what each formula slot contributes (`None`: removed).
    pub fn evaluate(&mut self, roles: &[Option<Role>], weights: &[f64], grad: &mut [f64]) -> f64 {
        let mut obj = self.constant;
        let score = &mut self.scratch;
        for c in &self.components {
            let mut max = f64::NEG_INFINITY;
            for (s, out) in score[..c.n_states].iter_mut().enumerate() {
                let (a, b) = (c.offsets[s] as usize, c.offsets[s + 1] as usize);
                let mut z = 0.0;
                for e in a..b {
                    let d = c.deltas[e];
                    match roles[c.slots[e] as usize] {
                        Some(Role::Param(p)) => z += weights[p] * d as f64,
                        Some(Role::Fixed(w)) => z += w * d as f64,
                        // Fewer true groundings of a hard formula than the data has.
                        Some(Role::Hard(sign)) if sign * d < 0 => {
                            z = f64::NEG_INFINITY;
                            break;
                        }
                        _ => {}
                    }
                }
                *out = z;
                max = max.max(z);
            }
            let sum: f64 = score[..c.n_states].iter().map(|z| (z - max).exp()).sum();
            let lz = max + sum.ln();
            obj -= lz;
            for (s, z) in score[..c.n_states].iter().enumerate() {
                let p = (z - lz).exp();
                if p == 0.0 {
                    continue;
                }
                for e in c.offsets[s] as usize..c.offsets[s + 1] as usize {
                    if let Some(Role::Param(i)) = roles[c.slots[e] as usize] {
                        grad[i] -= p * c.deltas[e] as f64;
                    }
                }
            }
        }
        obj
    }

    /// Number of components.
    pub fn components(&self) -> usize {
        self.components.len()
    }
}
