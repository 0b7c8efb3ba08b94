//! Join plans: per formula and query position, how the variables of a grounding get their
//! values (no tokens here).

use super::*;

/// How one variable of a grounding gets its value, in order.
pub(super) enum Step {
    /// Loop over the true atoms of guard `occ` matching the bound arguments.
    Index {
        occ: usize,
        pred: usize,
        bound: Vec<usize>,
        /// (argument position, variable) of the arguments the index yields.
        yields: Vec<(usize, VarId)>,
    },
    /// Skip unless guard `occ` (all arguments bound) is true.
    Check { occ: usize },
    /// Loop over a domain.
    Domain { var: VarId, dom: usize },
    /// Loop over the members of a formula family.
    Member { var: VarId },
}

pub(super) struct Plan {
    pub(super) f: usize,
    pub(super) k: usize,
    pub(super) pred: usize,
    pub(super) steps: Vec<Step>,
    pub(super) guards: Vec<usize>,
    /// Variables bound by steps, in order: a cached grounding stores their values.
    pub(super) loop_vars: Vec<VarId>,
    /// Some grounding can touch another unknown atom (otherwise every grounding folds into
    /// the atom's constants and the plan has no code in the sampler).
    pub(super) dynamic: bool,
}

impl Gen<'_> {
    pub(super) fn plan_all(&mut self) {
        for f in 0..self.forms.len() {
            for k in 0..self.forms[f].occs.len() {
                let pred = self.forms[f].occs[k].pred;
                if !self.preds[pred].query {
                    continue;
                }
                let plan = self.plan(f, k);
                for s in &plan.steps {
                    if let Step::Index { pred, bound, .. } = s {
                        self.indexes.insert((*pred, bound.clone()));
                    }
                }
                self.plans.push(plan);
            }
        }
    }

    pub(super) fn plan(&self, f: usize, k: usize) -> Plan {
        let form = &self.forms[f];
        let def = &form.def;
        let target = &form.occs[k];
        let mut bound: Vec<VarId> = Vec::new();
        let mut steps = Vec::new();
        let mut loop_vars = Vec::new();
        if let Some(m) = &form.members {
            steps.push(Step::Member { var: m.member });
            loop_vars.push(m.member);
            bound.push(m.member);
            bound.extend(m.pseudo.iter().copied());
        }
        for t in &target.args {
            if let Term::Var(v) = t {
                if !def.variables[v.index()].quantified && !bound.contains(v) {
                    bound.push(*v);
                }
            }
        }
        let free = def.free_variables();
        let mut guards = Vec::new();
        // Guards: closed-world atoms outside quantifiers whose falsity fixes the formula.
        let candidates: Vec<usize> = (0..form.occs.len())
            .filter(|&j| {
                let o = &form.occs[j];
                !o.quantified
                    && !self.preds[o.pred].query
                    && fixed_when_false(&def.formula, j, &mut 0).is_some()
            })
            .collect();
        let is_bound = |t: &Term, bound: &[VarId]| match t {
            Term::Const { .. } => true,
            Term::Var(v) => bound.contains(v),
        };
        loop {
            // Guards with every argument bound: checks.
            for &j in &candidates {
                if !guards.contains(&j) && form.occs[j].args.iter().all(|t| is_bound(t, &bound)) {
                    guards.push(j);
                    steps.push(Step::Check { occ: j });
                }
            }
            let missing: Vec<VarId> = free
                .iter()
                .copied()
                .filter(|v| !bound.contains(v))
                .collect();
            let Some(&first) = missing.first() else {
                break;
            };
            // The guard with the most bound arguments that binds a missing variable.
            let best = candidates
                .iter()
                .copied()
                .filter(|j| !guards.contains(j))
                .filter(|&j| {
                    form.occs[j]
                        .args
                        .iter()
                        .any(|t| matches!(t, Term::Var(v) if !bound.contains(v)))
                })
                .max_by_key(|&j| {
                    form.occs[j]
                        .args
                        .iter()
                        .filter(|t| is_bound(t, &bound))
                        .count()
                });
            match best {
                Some(j) => {
                    let o = &form.occs[j];
                    let mut b = Vec::new();
                    let mut yields = Vec::new();
                    for (i, t) in o.args.iter().enumerate() {
                        if is_bound(t, &bound) {
                            b.push(i);
                        } else if let Term::Var(v) = t {
                            yields.push((i, *v));
                        }
                    }
                    for &(_, v) in &yields {
                        if !bound.contains(&v) {
                            bound.push(v);
                            loop_vars.push(v);
                        }
                    }
                    guards.push(j);
                    steps.push(Step::Index {
                        occ: j,
                        pred: o.pred,
                        bound: b,
                        yields,
                    });
                }
                None => {
                    let dom = def.variables[first.index()].domain.index();
                    bound.push(first);
                    loop_vars.push(first);
                    steps.push(Step::Domain { var: first, dom });
                }
            }
        }
        let dynamic = form
            .occs
            .iter()
            .enumerate()
            .any(|(j, o)| j != k && !guards.contains(&j) && self.preds[o.pred].query);
        Plan {
            f,
            k,
            pred: target.pred,
            steps,
            guards,
            loop_vars,
            dynamic,
        }
    }
}

/// The constant id at argument `d` of an occurrence, if it is a constant.
pub(super) fn target_const(o: &Occ, d: usize) -> Option<u32> {
    match o.args.get(d) {
        Some(Term::Const { id, .. }) => Some(id.0),
        _ => None,
    }
}

/// The constant value of `f` when atom occurrence `j` is false, whatever the other atoms are
/// (`None` if it still depends on them). `counter` numbers occurrences in pre-order.
pub(super) fn fixed_when_false(f: &Formula, j: usize, counter: &mut usize) -> Option<bool> {
    match f {
        Formula::Atom(_) => {
            let me = *counter;
            *counter += 1;
            if me == j { Some(false) } else { None }
        }
        Formula::Equal(l, r) => (l == r).then_some(true),
        Formula::Not(g) => fixed_when_false(g, j, counter).map(|b| !b),
        Formula::And(gs) => {
            let vals: Vec<_> = gs.iter().map(|g| fixed_when_false(g, j, counter)).collect();
            if vals.contains(&Some(false)) {
                Some(false)
            } else if vals.iter().all(|v| *v == Some(true)) {
                Some(true)
            } else {
                None
            }
        }
        Formula::Or(gs) => {
            let vals: Vec<_> = gs.iter().map(|g| fixed_when_false(g, j, counter)).collect();
            if vals.contains(&Some(true)) {
                Some(true)
            } else if vals.iter().all(|v| *v == Some(false)) {
                Some(false)
            } else {
                None
            }
        }
        Formula::Implies(a, b) => {
            let (x, y) = (
                fixed_when_false(a, j, counter),
                fixed_when_false(b, j, counter),
            );
            match (x, y) {
                (Some(false), _) | (_, Some(true)) => Some(true),
                (Some(true), Some(false)) => Some(false),
                _ => None,
            }
        }
        Formula::Equiv(a, b) => {
            let (x, y) = (
                fixed_when_false(a, j, counter),
                fixed_when_false(b, j, counter),
            );
            match (x, y) {
                (Some(x), Some(y)) => Some(x == y),
                _ => None,
            }
        }
        Formula::Exists(_, b) | Formula::Forall(_, b) => fixed_when_false(b, j, counter),
    }
}
