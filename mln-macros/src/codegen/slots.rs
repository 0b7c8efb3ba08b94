//! What the records of each query predicate hold: soft slots, dynamic plans, partners (no
//! tokens here).

use super::*;

impl Gen<'_> {
    /// The soft formulas with a position of query predicate `pi`, in plan order: the slots of
    /// its per-atom counts.
    pub(super) fn soft_slots(&self, pi: usize) -> Vec<usize> {
        let mut out = Vec::new();
        for plan in &self.plans {
            if plan.pred == pi
                && plan.dynamic
                && matches!(self.forms[plan.f].kind, Kind::Soft(_))
                && !out.contains(&plan.f)
            {
                out.push(plan.f);
            }
        }
        out
    }

    /// The dynamic plans of query predicate `pi`: the slots of its packed grounding caches.
    pub(super) fn dyn_plans(&self, pi: usize) -> Vec<usize> {
        (0..self.plans.len())
            .filter(|&pl| self.plans[pl].pred == pi && self.plans[pl].dynamic)
            .collect()
    }

    /// The argument position whose constant selects the most plans (e.g. the `!` argument in
    /// `object(c, Plate)`): the sampler dispatches on it instead of visiting every plan.
    pub(super) fn dispatch_position(&self, plans: &[usize]) -> Option<usize> {
        let arity = plans.first().map(|&pl| {
            self.forms[self.plans[pl].f].occs[self.plans[pl].k]
                .args
                .len()
        })?;
        (0..arity)
            .map(|d| {
                let n = plans
                    .iter()
                    .filter(|&&pl| {
                        target_const(&self.forms[self.plans[pl].f].occs[self.plans[pl].k], d)
                            .is_some()
                    })
                    .count();
                (n, d)
            })
            .filter(|&(n, _)| n >= 2)
            .max()
            .map(|(_, d)| d)
    }

    /// Whether the cached groundings of plan `pl` may be *linear* (see
    /// `__rt::LinearGroup`): a soft formula whose other query atoms `__links` reports in full
    /// (none under a quantifier).
    pub(super) fn linear_ok(&self, pl: usize) -> bool {
        let plan = &self.plans[pl];
        let form = &self.forms[plan.f];
        // A target inside a quantifier shares its grounding with the quantifier's other
        // atoms (the same occurrence at other constants), which `__links` does not list.
        matches!(form.kind, Kind::Soft(_) | Kind::SoftTable)
            && !form.occs[plan.k].quantified
            && !form.occs.iter().enumerate().any(|(j, o)| {
                j != plan.k && !plan.guards.contains(&j) && self.preds[o.pred].query && o.quantified
            })
    }

    /// The partner predicates of query predicate `pi`: those whose atoms can be the one other
    /// unknown atom of a linear grounding of its atoms. For a `!` predicate only `!`
    /// predicates (their pairs become energy tables); see also [`Gen::group_partners`].
    pub(super) fn lin_partners(&self, pi: usize) -> Vec<usize> {
        let block = self.preds[pi].block.is_some();
        self.partners_where(pi, |q| !block || self.preds[q].block.is_some())
    }

    /// The partners of `pi` other than itself, each once: the predicates whose state slices
    /// its fast sweep classes read beside its own.
    pub(super) fn other_partners(&self, pi: usize) -> Vec<usize> {
        let mut o: Vec<usize> = self
            .lin_partners(pi)
            .into_iter()
            .filter(|&q| q != pi)
            .collect();
        o.dedup();
        o
    }

    /// The partners of query predicate `pi` whose atoms its linear groups read bit by bit:
    /// every partner of a single atom's predicate; the non-`!` partners of a `!` predicate
    /// (its `!` partners go to pair tables).
    pub(super) fn group_partners(&self, pi: usize) -> Vec<usize> {
        let block = self.preds[pi].block.is_some();
        self.partners_where(pi, |q| !block || self.preds[q].block.is_none())
    }

    /// The query predicates `q` with `keep(q)` that occur beside a position of `pi` in a
    /// linear-capable plan (other than the plan's guards), in order.
    pub(super) fn partners_where(&self, pi: usize, keep: impl Fn(usize) -> bool) -> Vec<usize> {
        let mut out = BTreeSet::new();
        for pl in self.dyn_plans(pi) {
            if !self.linear_ok(pl) {
                continue;
            }
            let plan = &self.plans[pl];
            for (j, o) in self.forms[plan.f].occs.iter().enumerate() {
                if j != plan.k
                    && !plan.guards.contains(&j)
                    && self.preds[o.pred].query
                    && keep(o.pred)
                {
                    out.insert(o.pred);
                }
            }
        }
        out.into_iter().collect()
    }

    /// Whether query predicate `pi` (not a block) has full threshold tables: not when a
    /// formula family with per-member weights touches it (no finite set of log-odds to
    /// tabulate for its generic groundings).
    pub(super) fn full_tables(&self, pi: usize) -> bool {
        self.preds[pi].block.is_none()
            && !self
                .dyn_plans(pi)
                .iter()
                .any(|&pl| matches!(self.forms[self.plans[pl].f].kind, Kind::SoftTable))
    }
}
