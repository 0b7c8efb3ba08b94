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
//! Only the formulas that link query atoms are grounded here ([`formula_deps`], once per
//! formula and world, kept by the learner): which of their groundings depend on which query
//! atoms is found by a three-valued evaluation (query atoms unknown, everything else from the
//! data). A grounding decided by the evidence alone (`near(a, b) ^ ...` with `near(a, b)`
//! false) links nothing; the others are tabulated over the truth of the query *atoms* they read
//! (`object(a, Cup)`: 2 rows, not one per value of the block), and dropped if the table is
//! constant. Groundings reading two or more variables link them into components. A variable in
//! no component is scored by the ordinary per-variable pass (`objective.rs`, whose count
//! differences are exact for it); a component's variables are taken out of that pass and
//! enumerated here, their single-variable terms (*unary*: from the other formulas' count
//! differences, and the linking formulas' one-variable groundings) kept per value, so that a
//! joint state costs one addition per variable plus its linking groundings. Scores are
//! relative to the data state, as differences of true-grounding counts per formula.

use super::counts::{Entries, VarTable};
use super::objective::Role;
use super::world::{NO_VALUE, Probe, TrainingWorld};
use crate::hash::FxMap;
use mln_syntax::eval::{self, Context};
use mln_syntax::{Atom, ConstantId, Formula, FormulaDef, Term, VarId};

/// A grounding reading more atoms than this is tabulated over its variables' values instead
/// of over the atoms' truths (`2^n` rows).
const MAX_ATOM_READERS: usize = 10;

/// A query variable: `(predicate, variable index)`.
type VarKey = (u32, usize);

/// What a dependency reads of one query variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Reader {
    var: VarKey,
    /// `Some(v)`: only whether the variable has value `v` (2 rows); `None`: its value (`k`
    /// rows).
    value: Option<u32>,
}

/// A grounding of one formula in one world whose truth depends on query atoms: what it reads
/// and its truth for every joint reading (mixed radix, first reader slowest).
#[derive(Debug, Clone)]
pub(crate) struct Dep {
    readers: Vec<Reader>,
    table: Vec<bool>,
}

impl Dep {
    /// Number of distinct variables read (readers of one variable are adjacent).
    fn n_vars(&self) -> usize {
        1 + self
            .readers
            .windows(2)
            .filter(|w| w[0].var != w[1].var)
            .count()
    }
}

/// The leaves of the three-valued evaluation ([`eval::kleene`]) of one grounding: query
/// atoms unknown, everything else from the data, equalities and quantifiers over the binding.
/// Records every query atom read; a sub-formula whose value is decided drops the atoms it
/// pushed, so what is left are those the grounding's value can depend on.
struct Walk<'a> {
    ctx: Context<'a>,
    world: &'a TrainingWorld,
    scored: &'a [bool],
    binding: Vec<ConstantId>,
    /// `(predicate, variable, value)` of every query atom read (value 1 for a plain atom).
    found: Vec<(u32, usize, u32)>,
}

impl Walk<'_> {
    fn resolve(&self, t: Term) -> ConstantId {
        match t {
            Term::Var(v) => self.binding[v.index()],
            Term::Const { id, .. } => id,
        }
    }
}

impl eval::Kleene for Walk<'_> {
    fn atom(&mut self, a: &Atom) -> Option<bool> {
        let args: Vec<ConstantId> = a.args.iter().map(|&t| self.resolve(t)).collect();
        let p = a.predicate.index();
        let l = &self.world.preds[p];
        if self.scored[p] {
            let (v, val) = l.var_of(&args);
            // A block without a value in the data is not scored: it stays as it is.
            if l.block.is_none() || l.value[v] != NO_VALUE {
                self.found.push((p as u32, v, val));
                return None;
            }
        }
        Some(l.holds_index(l.atom_index(&args)))
    }

    fn equal(&mut self, l: Term, r: Term) -> Option<bool> {
        Some(self.resolve(l) == self.resolve(r))
    }

    fn quantified(&mut self, vars: &[VarId], exists: bool, body: &Formula) -> Option<bool> {
        let Some((&first, rest)) = vars.split_first() else {
            return eval::kleene(body, self);
        };
        let size = self.ctx.domain_sizes[self.ctx.def.variables[first.index()].domain.index()];
        eval::kleene_fold(
            exists,
            (0..size as u32).map(|c| {
                self.binding[first.index()] = ConstantId(c);
                self.quantified(rest, exists, body)
            }),
        )
    }

    fn mark(&mut self) -> usize {
        self.found.len()
    }

    fn decided(&mut self, mark: usize) {
        self.found.truncate(mark);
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

/// The groundings of `def` (constants in the world's ids) whose truth depends on query atoms,
/// each tabulated over what it reads.
pub(crate) fn formula_deps(world: &TrainingWorld, def: &FormulaDef, scored: &[bool]) -> Vec<Dep> {
    let mut groundings = super::counts::Groundings::new(world, def);
    let mut binding = vec![ConstantId(0); def.variables.len()];
    let mut walk = Walk {
        ctx: Context {
            def,
            domain_sizes: &world.sizes,
        },
        world,
        scored,
        binding: binding.clone(),
        found: Vec::new(),
    };
    let mut state: Vec<Vec<u32>> = world
        .preds
        .iter()
        .enumerate()
        .map(|(p, l)| match scored[p] {
            true => (0..l.n_vars).map(|v| l.actual(v)).collect(),
            false => Vec::new(),
        })
        .collect();
    let mut out = Vec::new();
    while groundings.next(&mut binding) {
        walk.found.clear();
        walk.binding.copy_from_slice(&binding);
        if eval::kleene(&def.formula, &mut walk).is_some() {
            continue;
        }
        walk.found.sort_unstable();
        walk.found.dedup();
        let readers: Vec<Reader> = if walk.found.len() <= MAX_ATOM_READERS {
            walk.found
                .iter()
                .map(|&(p, v, val)| Reader {
                    var: (p, v),
                    value: Some(val),
                })
                .collect()
        } else {
            let mut vars: Vec<VarKey> = walk.found.iter().map(|&(p, v, _)| (p, v)).collect();
            vars.dedup();
            vars.into_iter()
                .map(|var| Reader { var, value: None })
                .collect()
        };
        let table = tabulate(world, &walk.ctx, &mut binding, &readers, scored, &mut state);
        if table.iter().any(|&t| t != table[0]) {
            out.push(Dep { readers, table });
        }
    }
    out
}

/// Rows of a reader: 2 for one atom, the variable's values for a whole variable.
fn radix(world: &TrainingWorld, r: &Reader) -> usize {
    match r.value {
        Some(_) => 2,
        None => world.preds[r.var.0 as usize].k,
    }
}

/// The truth of one grounding for every joint reading (first reader slowest).
fn tabulate(
    world: &TrainingWorld,
    ctx: &Context<'_>,
    binding: &mut [ConstantId],
    readers: &[Reader],
    scored: &[bool],
    state: &mut [Vec<u32>],
) -> Vec<bool> {
    let radices: Vec<usize> = readers.iter().map(|r| radix(world, r)).collect();
    let rows: usize = radices.iter().product();
    let mut atoms: Vec<(u32, usize, u32, bool)> = readers
        .iter()
        .filter_map(|r| r.value.map(|x| (r.var.0, r.var.1, x, false)))
        .collect();
    let mut table = Vec::with_capacity(rows);
    for code in 0..rows {
        let mut c = code;
        let mut a = atoms.len();
        for (r, &k) in readers.iter().zip(&radices).rev() {
            let digit = c % k;
            c /= k;
            match r.value {
                Some(_) => {
                    a -= 1;
                    atoms[a].3 = digit == 1;
                }
                None => state[r.var.0 as usize][r.var.1] = digit as u32,
            }
        }
        let mut probe = Probe {
            world,
            over: None,
            scored,
            record: None,
            state: Some(&*state),
            atoms: Some(&atoms),
        };
        table.push(eval::formula(ctx, &ctx.def.formula, binding, &mut probe));
    }
    for r in readers.iter().filter(|r| r.value.is_none()) {
        state[r.var.0 as usize][r.var.1] = world.preds[r.var.0 as usize].actual(r.var.1);
    }
    table
}

/// A dependency inside a component: per reader the component-local variable, the value (or
/// `None`) and the radix.
#[derive(Debug, Clone)]
struct LocalDep {
    slot: u32,
    readers: Vec<(u32, Option<u32>, u32)>,
    table: Vec<bool>,
}

impl LocalDep {
    fn truth(&self, vals: &[u32]) -> bool {
        let mut i = 0usize;
        for &(v, x, k) in &self.readers {
            let val = vals[v as usize];
            i = match x {
                Some(x) => i * 2 + (val == x) as usize,
                None => i * k as usize + val as usize,
            };
        }
        self.table[i]
    }
}

/// A component of linked query variables with its joint states enumerated.
#[derive(Debug, Clone, Default)]
struct Component {
    /// Values of each variable, and where its values start in the unary scores.
    ks: Vec<u32>,
    starts: Vec<u32>,
    /// Single-variable terms: `(start + value, slot, count difference)`.
    unary: Vec<(u32, u32, i32)>,
    /// Number of joint states (last variable fastest).
    n_states: usize,
    /// Per state, the range of its linking entries in `slots` / `deltas`.
    offsets: Vec<u32>,
    /// Formula slot of each linking entry.
    slots: Vec<u32>,
    /// The linking groundings' true count in this state minus in the data state, per slot.
    deltas: Vec<i32>,
}

/// One world's exact conditional log-likelihood layout (its components only).
#[derive(Debug, Clone, Default)]
pub(crate) struct Layout {
    components: Vec<Component>,
    /// `+ln k` per component variable: cancels its uniform term in the per-variable pass.
    constant: f64,
    /// Keys (`TrainingWorld::key`) of the component variables, sorted: the per-variable pass
    /// leaves them out.
    pub excluded: Vec<u64>,
    /// Joint states of the largest component.
    pub largest: u64,
    /// Scratch: per state scores; per value unary scores and marginals.
    scratch: Vec<f64>,
    unary_score: Vec<f64>,
    marginal: Vec<f64>,
}

/// A component too large to enumerate: its number of joint states (saturated).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct TooLarge(pub u64);

/// Builds the layout of `world`. `linking`: `(slot, dependencies)` of the formulas that link
/// query atoms; `others`: `(slot, counts)` of every other formula (their count differences
/// are the unary terms of component variables); `table`: the world's counted variables;
/// `limit`: most joint states of one component.
pub(crate) fn build<'a>(
    world: &TrainingWorld,
    table: &VarTable,
    linking: &[(u32, &[Dep])],
    others: impl Iterator<Item = (u32, &'a Entries)>,
    limit: u64,
) -> Result<Layout, TooLarge> {
    // Dense ids of the variables of multi-variable groundings.
    let mut index: FxMap<VarKey, u32> = FxMap::default();
    let mut list: Vec<VarKey> = Vec::new();
    let mut id = |v: VarKey| -> u32 {
        *index.entry(v).or_insert_with(|| {
            list.push(v);
            list.len() as u32 - 1
        })
    };
    let mut multi: Vec<(u32, &Dep)> = Vec::new();
    let mut pairs: Vec<(u32, u32)> = Vec::new();
    for &(slot, deps) in linking {
        for d in deps.iter().filter(|d| d.n_vars() > 1) {
            let first = id(d.readers[0].var);
            for r in &d.readers[1..] {
                pairs.push((first, id(r.var)));
            }
            multi.push((slot, d));
        }
    }
    let nv = list.len();
    let mut parent: Vec<u32> = (0..nv as u32).collect();
    for &(a, b) in &pairs {
        let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
        parent[rb as usize] = ra;
    }
    // Components in order of their first variable; each variable's local index.
    let mut comp_of_root: FxMap<u32, usize> = FxMap::default();
    let mut members: Vec<Vec<u32>> = Vec::new();
    let mut place = vec![(0u32, 0u32); nv];
    for v in 0..nv as u32 {
        let r = find(&mut parent, v);
        let c = *comp_of_root.entry(r).or_insert_with(|| {
            members.push(Vec::new());
            members.len() - 1
        });
        place[v as usize] = (c as u32, members[c].len() as u32);
        members[c].push(v);
    }
    let k_of = |v: VarKey| world.preds[v.0 as usize].k as u32;
    let mut largest = 0u64;
    for m in &members {
        let n = m
            .iter()
            .try_fold(1u64, |acc, &v| {
                acc.checked_mul(k_of(list[v as usize]) as u64)
            })
            .unwrap_or(u64::MAX);
        largest = largest.max(n);
    }
    if largest > limit {
        return Err(TooLarge(largest));
    }
    let mut comps: Vec<Component> = members
        .iter()
        .map(|m| {
            let ks: Vec<u32> = m.iter().map(|&v| k_of(list[v as usize])).collect();
            let starts = ks
                .iter()
                .scan(0u32, |acc, &k| {
                    let s = *acc;
                    *acc += k;
                    Some(s)
                })
                .collect();
            Component {
                n_states: ks.iter().map(|&k| k as usize).product(),
                ks,
                starts,
                ..Component::default()
            }
        })
        .collect();
    let actual = |v: VarKey| world.preds[v.0 as usize].actual(v.1);
    // Unary terms from the other formulas' count differences: every target of a component
    // variable, with its variable and offset.
    let mut at_target: FxMap<u32, (u32, u32, u32)> = FxMap::default();
    for (v, &key) in list.iter().enumerate() {
        if let Some(i) = table.index(world.key(key.0 as usize, key.1)) {
            let a = &table.vars[i];
            let len = if a.binary { 1 } else { 1 + a.k };
            for off in 0..len {
                at_target.insert(a.base + off, (place[v].0, place[v].1, off));
            }
        }
    }
    let mut raw: Vec<(u32, u32, u32, i32)> = Vec::new();
    if !at_target.is_empty() {
        for (slot, e) in others {
            for (&t, &d) in e.targets.iter().zip(&e.deltas) {
                let Some(&(c, i, off)) = at_target.get(&t) else {
                    continue;
                };
                let key = list[members[c as usize][i as usize] as usize];
                let (k, a) = (k_of(key), actual(key));
                let start = comps[c as usize].starts[i as usize];
                if world.preds[key.0 as usize].block.is_none() {
                    raw.push((c, start + 1 - a, slot, d));
                } else if off == 0 {
                    for v in (0..k).filter(|&v| v != a) {
                        raw.push((c, start + v, slot, d));
                    }
                } else if off - 1 != a {
                    raw.push((c, start + off - 1, slot, d));
                }
            }
        }
    }
    // Unary terms of the linking formulas' one-variable groundings; the rest per state.
    let mut local: Vec<Vec<LocalDep>> = vec![Vec::new(); comps.len()];
    for &(slot, deps) in linking {
        for d in deps {
            let Some(&g) = index.get(&d.readers[0].var) else {
                continue; // one variable in no component: the per-variable pass has it
            };
            let (c, _) = place[g as usize];
            let ld = LocalDep {
                slot,
                readers: d
                    .readers
                    .iter()
                    .map(|r| {
                        let (_, i) = place[index[&r.var] as usize];
                        (i, r.value, k_of(r.var))
                    })
                    .collect(),
                table: d.table.clone(),
            };
            if d.n_vars() > 1 {
                local[c as usize].push(ld);
                continue;
            }
            let comp = &comps[c as usize];
            let i = ld.readers[0].0 as usize;
            let a = actual(d.readers[0].var);
            let mut vals = vec![0u32; comp.ks.len()];
            vals[i] = a;
            let t0 = ld.truth(&vals) as i32;
            for v in (0..comp.ks[i]).filter(|&v| v != a) {
                vals[i] = v;
                let dt = ld.truth(&vals) as i32 - t0;
                if dt != 0 {
                    raw.push((c, comp.starts[i] + v, slot, dt));
                }
            }
        }
    }
    raw.sort_unstable();
    for (c, pos, slot, d) in raw {
        let u = &mut comps[c as usize].unary;
        match u.last_mut() {
            Some(last) if last.0 == pos && last.1 == slot => last.2 += d,
            _ => u.push((pos, slot, d)),
        }
    }
    for ((c, deps), m) in comps.iter_mut().zip(&local).zip(&members) {
        c.unary.retain(|e| e.2 != 0);
        let data: Vec<u32> = m.iter().map(|&v| actual(list[v as usize])).collect();
        enumerate(c, deps, &data);
    }
    let mut excluded: Vec<u64> = list
        .iter()
        .map(|&(p, v)| world.key(p as usize, v))
        .collect();
    excluded.sort_unstable();
    let constant = list.iter().map(|&v| (k_of(v) as f64).ln()).sum();
    let width = comps
        .iter()
        .map(|c| c.ks.iter().sum::<u32>())
        .max()
        .unwrap_or(0) as usize;
    Ok(Layout {
        components: comps,
        constant,
        excluded,
        largest,
        scratch: vec![0.0; largest as usize],
        unary_score: vec![0.0; width],
        marginal: vec![0.0; width],
    })
}

/// Advances `vals` to the next joint state (last variable fastest).
fn advance(vals: &mut [u32], ks: &[u32]) {
    for i in (0..vals.len()).rev() {
        vals[i] += 1;
        if vals[i] < ks[i] {
            return;
        }
        vals[i] = 0;
    }
}

/// Fills a component's per-state linking entries: per state, the count differences of the
/// linking groundings per formula slot. Sparse: a grounding adds entries only at the states
/// where its truth differs from the data's, found row by row of its table (the states that
/// give that row), so a grounding of `object(a, Cup) ^ object(b, Plate)` costs a state or
/// two, not all of the component's.
fn enumerate(c: &mut Component, deps: &[LocalDep], data: &[u32]) {
    let mut triples: Vec<(u32, u32, i32)> = Vec::new();
    let n = c.ks.len();
    let mut allowed: Vec<Vec<u32>> = vec![Vec::new(); n];
    for dep in deps {
        let t0 = dep.truth(data);
        let radices: Vec<usize> = dep
            .readers
            .iter()
            .map(|&(_, x, k)| if x.is_some() { 2 } else { k as usize })
            .collect();
        for (row, &t) in dep.table.iter().enumerate() {
            if t == t0 {
                continue;
            }
            // The values each variable may take in this row.
            for (i, a) in allowed.iter_mut().enumerate() {
                a.clear();
                a.extend(0..c.ks[i]);
            }
            let mut rest = row;
            for (&(v, x, _), &r) in dep.readers.iter().zip(&radices).rev() {
                let digit = (rest % r) as u32;
                rest /= r;
                let a = &mut allowed[v as usize];
                match x {
                    Some(x) if digit == 1 => a.retain(|&val| val == x),
                    Some(x) => a.retain(|&val| val != x),
                    None => a.retain(|&val| val == digit),
                }
            }
            if allowed.iter().any(Vec::is_empty) {
                continue;
            }
            let d = t as i32 - t0 as i32;
            let mut pick = vec![0usize; n];
            'states: loop {
                let state = (0..n).fold(0usize, |s, i| {
                    s * c.ks[i] as usize + allowed[i][pick[i]] as usize
                });
                triples.push((state as u32, dep.slot, d));
                for i in (0..n).rev() {
                    pick[i] += 1;
                    if pick[i] < allowed[i].len() {
                        continue 'states;
                    }
                    pick[i] = 0;
                }
                break;
            }
        }
    }
    triples.sort_unstable_by_key(|e| (e.0, e.1));
    c.offsets = Vec::with_capacity(c.n_states + 1);
    let mut next = 0;
    for s in 0..c.n_states as u32 {
        c.offsets.push(c.slots.len() as u32);
        while next < triples.len() && triples[next].0 == s {
            let (_, slot, mut d) = triples[next];
            next += 1;
            while next < triples.len() && triples[next].0 == s && triples[next].1 == slot {
                d += triples[next].2;
                next += 1;
            }
            if d != 0 {
                c.slots.push(slot);
                c.deltas.push(d);
            }
        }
    }
    c.offsets.push(c.slots.len() as u32);
}

/// A formula slot's contribution to a score: `Some(z)` to add, `None` for a value a hard
/// formula excludes.
#[inline]
fn term(role: Option<Role>, weights: &[f64], d: i32) -> Option<f64> {
    match role {
        Some(Role::Param(p)) => Some(weights[p] * d as f64),
        Some(Role::Fixed(w)) => Some(w * d as f64),
        // Fewer true groundings of a hard formula than the data has.
        Some(Role::Hard(sign)) if sign * d < 0 => None,
        _ => Some(0.0),
    }
}

impl Layout {
    /// The components' conditional log-likelihood at `weights` (plus the constant that
    /// cancels their variables' terms in the per-variable pass); adds its gradient to `grad`.
    /// `roles[slot]`: what each formula slot contributes (`None`: removed).
    pub fn evaluate(&mut self, roles: &[Option<Role>], weights: &[f64], grad: &mut [f64]) -> f64 {
        let mut obj = self.constant;
        for c in &self.components {
            let width = c.ks.iter().sum::<u32>() as usize;
            let u = &mut self.unary_score[..width];
            u.fill(0.0);
            for &(pos, slot, d) in &c.unary {
                match term(roles[slot as usize], weights, d) {
                    Some(z) => u[pos as usize] += z,
                    None => u[pos as usize] = f64::NEG_INFINITY,
                }
            }
            let score = &mut self.scratch[..c.n_states];
            let mut vals = vec![0u32; c.ks.len()];
            let mut max = f64::NEG_INFINITY;
            for (s, out) in score.iter_mut().enumerate() {
                let mut z: f64 = c
                    .starts
                    .iter()
                    .zip(&vals)
                    .map(|(&st, &v)| u[(st + v) as usize])
                    .sum();
                for e in c.offsets[s] as usize..c.offsets[s + 1] as usize {
                    match term(roles[c.slots[e] as usize], weights, c.deltas[e]) {
                        Some(t) => z += t,
                        None => {
                            z = f64::NEG_INFINITY;
                            break;
                        }
                    }
                }
                *out = z;
                max = max.max(z);
                advance(&mut vals, &c.ks);
            }
            let sum: f64 = score.iter().map(|z| (z - max).exp()).sum();
            let lz = max + sum.ln();
            obj -= lz;
            let m = &mut self.marginal[..width];
            m.fill(0.0);
            vals.fill(0);
            for (s, z) in score.iter().enumerate() {
                let p = (z - lz).exp();
                if p > 0.0 {
                    for (&st, &v) in c.starts.iter().zip(&vals) {
                        m[(st + v) as usize] += p;
                    }
                    for e in c.offsets[s] as usize..c.offsets[s + 1] as usize {
                        if let Some(Role::Param(i)) = roles[c.slots[e] as usize] {
                            grad[i] -= p * c.deltas[e] as f64;
                        }
                    }
                }
                advance(&mut vals, &c.ks);
            }
            for &(pos, slot, d) in &c.unary {
                if let Some(Role::Param(i)) = roles[slot as usize] {
                    grad[i] -= m[pos as usize] * d as f64;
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
