//! Join plans: per formula and query position, how the variables of a grounding get their
//! values (no tokens here).

use super::*;

/// How one variable of a grounding gets its value, in order.
pub(super) enum Step {
    /// Loop over the true atoms of guard `occ` matching the bound arguments.
    Index {
        /// The guard's occurrence in the formula.
        occ: usize,
        /// Its predicate.
        pred: usize,
        /// The argument positions already bound (the index key, in position order).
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

/// How to enumerate the groundings of formula `f` that hold a given atom of `pred` at
/// occurrence `k`.
pub(super) struct Plan {
    /// The compiled formula.
    pub(super) f: usize,
    /// The occurrence (pre-order) of the target atom.
    pub(super) k: usize,
    /// The target's predicate (a query predicate).
    pub(super) pred: usize,
    /// The binding steps, outermost first.
    pub(super) steps: Vec<Step>,
    /// The occurrences used as guards (indexes or checks): true in every enumerated grounding.
    pub(super) guards: Vec<usize>,
    /// Variables bound by steps, in order: a cached grounding stores their values.
    pub(super) loop_vars: Vec<VarId>,
    /// Some grounding can touch another unknown atom (otherwise every grounding folds into
    /// the atom's constants and the plan has no code in the sampler).
    pub(super) dynamic: bool,
}

impl Gen<'_> {
    /// Plans every (formula, query position) and registers the join indexes they use.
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

    /// Whether some grounding can link an unknown atom of a `!` predicate to another unknown
    /// atom: then the sampler also resamples groups of linked blocks jointly (see
    /// `mln_runtime::compiled::block_groups`); models without such groundings get no group
    /// code at all.
    pub(super) fn has_groups(&self) -> bool {
        self.plans
            .iter()
            .any(|p| p.dynamic && self.preds[p.pred].block.is_some())
    }

    /// The plan of occurrence `k` of formula `f`: the target's variables bound first, then
    /// guards (closed-world atoms whose falsity fixes the formula) as checks once bound, else
    /// the guard with the most bound arguments as an index, else a domain loop.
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
                    && value_when_false(&def.formula, &o.atom()).is_some()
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
        // A target inside a quantifier: the quantifier reads the occurrence at other
        // constants too.
        let dynamic = target.quantified
            || form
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

#[cfg(test)]
mod tests {
    use super::*;

    fn gen_of(text: &str, query: &[&str]) -> Gen<'static> {
        let model = mln_syntax::parse_model(text, "t.mln", &Default::default()).expect("parses");
        let model: &'static Model = Box::leak(Box::new(model));
        let query: Vec<String> = query.iter().map(|s| s.to_string()).collect();
        Gen::new(model, &query).unwrap_or_else(|e| panic!("{e:?}"))
    }

    #[test]
    fn a_closed_world_guard_becomes_an_index_and_the_rest_is_dynamic() {
        let g = gen_of(
            "Friends(person, person)\nSmokes(person)\nCancer(person)\n\
             0.6 Smokes(x) => Cancer(x)\n1.5 Friends(x, y) => (Smokes(x) <=> Smokes(y))\n",
            &["Smokes", "Cancer"],
        );
        // Two plans for the first formula, two for the second (`Friends` is evidence).
        assert_eq!(g.plans.len(), 4);
        let p = &g.plans[2];
        assert_eq!((p.f, p.k, p.pred), (1, 1, 1));
        // `x` comes from the target, `y` from the index of true `Friends(x, _)`.
        match &p.steps[..] {
            [
                Step::Index {
                    occ,
                    pred,
                    bound,
                    yields,
                },
            ] => {
                assert_eq!((*occ, *pred, bound.as_slice()), (0, 0, &[0][..]));
                assert_eq!(yields, &[(1, VarId(1))]);
            }
            _ => panic!("one index step expected"),
        }
        assert_eq!(p.guards, vec![0]);
        assert_eq!(p.loop_vars, vec![VarId(1)]);
        assert!(p.dynamic);
        assert!(g.indexes.contains(&(0, vec![0])) && g.indexes.contains(&(0, vec![1])));
        // `Smokes(x) => Cancer(x)` at `Cancer`: no loop; still dynamic through `Smokes(x)`.
        assert!(g.plans[1].steps.is_empty() && g.plans[1].dynamic);
    }

    #[test]
    fn a_plan_without_another_query_atom_is_static_and_loops_over_domains() {
        let g = gen_of(
            "Near(item, item)\nHot(item)\n0.5 Hot(x) ^ Near(y, z)\n1.0 Hot(x) v Near(x, y)\n",
            &["Hot"],
        );
        assert_eq!(g.plans.len(), 2);
        // `Near(y, z)` fixes a conjunction when false: a guard, indexed with nothing bound.
        assert!(matches!(&g.plans[0].steps[..], [Step::Index { bound, .. }] if bound.is_empty()));
        // In a disjunction a false `Near` fixes nothing: `y` is a domain loop.
        assert!(matches!(
            &g.plans[1].steps[..],
            [Step::Domain {
                var: VarId(1),
                dom: 0
            }]
        ));
        assert!(g.plans.iter().all(|p| !p.dynamic));
        assert!(g.soft_slots(0).is_empty() && g.dyn_plans(0).is_empty());
    }

    #[test]
    fn the_guard_test_follows_the_connectives() {
        let g = gen_of(
            "A(t)\nB(t)\nC(t)\n1 A(x) ^ (B(x) v C(x))\n1 A(x) => B(x)\n1 !A(x) v B(x) <=> C(x)\n",
            &["C"],
        );
        let guard = |i: usize, j: usize| {
            value_when_false(&g.forms[i].def.formula, &g.forms[i].occs[j].atom())
        };
        assert_eq!(guard(0, 0), Some(false));
        assert_eq!(guard(0, 1), None);
        assert_eq!(guard(1, 0), Some(true));
        assert_eq!(guard(1, 1), None);
        assert_eq!(guard(2, 0), None);
    }
}
