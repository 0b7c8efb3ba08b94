//! Where the search starts and how it moves: seed clauses (the query's unit clause,
//! `evidence ^ query` unit templates, and either templates linking two query atoms or, with
//! links off, templates reading a neighbour's evidence) and the refinements of a clause (add a
//! literal, flip a sign, remove a literal).

use super::clause::{Clause, Lit, Var};
use mln_syntax::{ConstantId, DomainId, Model, PredicateId};
use std::collections::HashSet;

/// What a clause may look like.
#[derive(Debug, Clone)]
pub(crate) struct Space {
    pub model: Model,
    /// Per predicate: a query predicate.
    pub query: Vec<bool>,
    /// Whether the search is focused on query predicates (every clause has a query literal).
    pub focused: bool,
    /// Per domain: a variable of it may be `+` (see [`Space::new`]).
    pub small: Vec<bool>,
    /// Per domain: the constants a `+` variable takes when not all of them (a domain of more
    /// than `max_plus` constants: its frequent ones), as for
    /// [`crate::learn::Learner::add_template_over`].
    pub only: Vec<Option<Vec<ConstantId>>>,
    pub max_len: usize,
    pub max_vars: usize,
    /// Whether a clause may link two query atoms ([`super::StructConfig::link_query_atoms`]).
    pub links: bool,
}

impl Space {
    /// The search space of `model` (over the training worlds' union domains), whose
    /// constants occur in `support[d][c]` training worlds.
    ///
    /// Which domains get `+` variables: focused, every domain that is not an item of a query
    /// predicate (an argument of it other than `!`), whether the `.mln` lists its constants or
    /// leaves them to the data: the `!` domain (`object(c, +o)`) and the values evidence
    /// relates an item to (`shape(c, +s)`, `scene(+t)`); unfocused, the `!` domains and the
    /// domains the `.mln` lists. A domain of at most `max_plus` constants expands over all of
    /// them; a larger one (hundreds of texts read on objects) over its constants that occur in
    /// at least two training worlds, the `max_plus` most frequent (ties: in domain order): a
    /// constant seen once says nothing a held-out world can use. A domain with no such
    /// constant gets no `+`.
    pub fn new(
        model: Model,
        query: Vec<bool>,
        support: &[Vec<u32>],
        max_len: usize,
        max_vars: usize,
        max_plus: usize,
        links: bool,
    ) -> Self {
        let focused = query.iter().any(|&q| q);
        let nd = model.domains().len();
        let mut block = vec![false; nd];
        let mut item = vec![false; nd];
        for (k, p) in model.predicates().iter().enumerate() {
            if let Some(b) = p.block {
                block[p.args[b].index()] = true;
            }
            if query[k] {
                for (i, d) in p.args.iter().enumerate() {
                    item[d.index()] |= Some(i) != p.block;
                }
            }
        }
        let mut small = Vec::with_capacity(nd);
        let mut only = Vec::with_capacity(nd);
        for (d, dom) in model.domains().iter().enumerate() {
            let plus = block[d] || if focused { !item[d] } else { dom.closed };
            if !plus || dom.is_empty() {
                small.push(false);
                only.push(None);
            } else if dom.len() <= max_plus {
                small.push(true);
                only.push(None);
            } else {
                let seen = |c: usize| support.get(d).and_then(|s| s.get(c)).copied().unwrap_or(0);
                let mut frequent: Vec<usize> = (0..dom.len()).filter(|&c| seen(c) >= 2).collect();
                frequent.sort_by(|&a, &b| seen(b).cmp(&seen(a)).then(a.cmp(&b)));
                frequent.truncate(max_plus);
                frequent.sort_unstable();
                small.push(!frequent.is_empty());
                only.push(
                    (!frequent.is_empty())
                        .then(|| frequent.into_iter().map(|c| ConstantId(c as u32)).collect()),
                );
            }
        }
        Space {
            model,
            query,
            focused,
            small,
            only,
            max_len,
            max_vars,
            links,
        }
    }

    /// How many formulas `c` expands to: the product of its `+` variables' constants.
    pub fn expansions(&self, c: &Clause) -> u128 {
        c.vars
            .iter()
            .filter(|v| v.plus)
            .map(|v| match &self.only[v.domain.index()] {
                Some(ids) => ids.len() as u128,
                None => self.model.domain(v.domain).len() as u128,
            })
            .product()
    }

    fn new_var(&self, d: DomainId) -> Var {
        Var {
            domain: d,
            plus: self.small[d.index()],
        }
    }

    /// A literal of `p` with fresh variables.
    fn fresh(&self, p: PredicateId, vars: &mut Vec<Var>) -> Lit {
        let args = self
            .model
            .predicate(p)
            .args
            .iter()
            .map(|&d| {
                vars.push(self.new_var(d));
                vars.len() - 1
            })
            .collect();
        Lit {
            pred: p,
            positive: true,
            args,
        }
    }

    fn preds(&self) -> impl Iterator<Item = PredicateId> + '_ {
        (0..self.model.predicates().len() as u32).map(PredicateId)
    }

    /// The clauses every model starts with: each query predicate's unit clause (its prior).
    /// Unfocused: none.
    pub fn base(&self) -> Vec<Clause> {
        self.preds()
            .filter(|p| self.query[p.index()])
            .map(|q| {
                let mut vars = Vec::new();
                let l = self.fresh(q, &mut vars);
                Clause::new(vars, vec![l])
            })
            .collect()
    }

    /// The `evidence ^ query` unit templates (the seeds that link no two query atoms, of two
    /// literals): cheap, and what the learned structure is built on (`shape(c, +s) ^ object(c,
    /// +o)`), so the search starts from them instead of having to find each first. Unfocused:
    /// none.
    pub fn unit_templates(&self) -> Vec<Clause> {
        if !self.focused {
            return Vec::new();
        }
        self.seeds()
            .into_iter()
            .filter(|c| c.len() == 2 && !c.links_query_atoms(&self.model, &self.query))
            .collect()
    }

    /// The first beam. Focused: `evidence ^ query` unit templates for every evidence predicate
    /// and every way of sharing the query's variables, and unless links are off, the query's
    /// co-occurrence template `q(a, +x) ^ q(b, +y)` and `e(a, b) ^ q(a, +x) ^ q(b, +y)` for
    /// every evidence predicate relating two of the query's arguments; with links off, the
    /// neighbour-evidence seeds instead. Unfocused: the unit clause of every predicate.
    pub fn seeds(&self) -> Vec<Clause> {
        let mut out = Vec::new();
        if !self.focused {
            for p in self.preds() {
                let mut vars = Vec::new();
                let l = self.fresh(p, &mut vars);
                out.push(Clause::new(vars, vec![l]));
            }
            return dedup(out);
        }
        for q in self.preds().filter(|p| self.query[p.index()]) {
            let mut vars = Vec::new();
            let fresh = self.fresh(q, &mut vars);
            let unit = Clause::new(vars, vec![fresh]);
            // The literal over the unit's (canonical) variables.
            let ql = unit.lits[0].clone();
            for e in self.preds().filter(|p| !self.query[p.index()]) {
                let shares = self
                    .model
                    .predicate(e)
                    .args
                    .iter()
                    .any(|d| unit.vars.iter().any(|v| v.domain == *d));
                if shares {
                    out.extend(self.add_literal(&unit, e, true));
                } else {
                    // Nothing to share (`scene(+s) ^ object(c, +o)`): a per-constant pair.
                    let mut vars = unit.vars.clone();
                    let el = self.fresh(e, &mut vars);
                    if el.args.iter().all(|&a| vars[a].plus) {
                        out.push(Clause::new(vars, vec![el, ql.clone()]));
                    }
                }
            }
            if !self.links {
                out.extend(self.neighbour_seeds(&unit));
            }
            // Two query atoms: co-occurrence (any two values, or the same value), then
            // through each relation.
            let mut vars = unit.vars.clone();
            let q2 = self.fresh(q, &mut vars);
            let any = Clause::new(vars.clone(), vec![ql.clone(), q2.clone()]);
            let mut same_args = q2.args.clone();
            if let Some(b) = self.model.predicate(q).block {
                same_args[b] = ql.args[b];
            }
            let same = Clause::new(
                vars,
                vec![
                    ql.clone(),
                    Lit {
                        args: same_args,
                        ..q2
                    },
                ],
            );
            for pair in dedup(vec![any, same]) {
                if !self.links || !pair.links_query_atoms(&self.model, &self.query) {
                    continue;
                }
                out.push(pair.clone());
                for e in self.preds().filter(|p| !self.query[p.index()]) {
                    for c in self.add_literal(&pair, e, true) {
                        if c.len() == 3 && joins_both(&c, &self.query) {
                            out.push(c);
                        }
                    }
                }
            }
        }
        dedup(out)
    }

    /// Without links, what stands in for the linking seeds: the query atom with a relation to
    /// another item and that item's evidence (`near(c, d) ^ flat(d) ^ object(c, +o)`, the
    /// neighbour's observation instead of its class). Seeds, because the relation alone
    /// rarely gains (it counts neighbours of any kind), so the beam would not refine it.
    fn neighbour_seeds(&self, unit: &Clause) -> Vec<Clause> {
        let mut out = Vec::new();
        if self.max_len < 3 {
            return out;
        }
        let evidence: Vec<PredicateId> = self.preds().filter(|p| !self.query[p.index()]).collect();
        let non_plus = |c: &Clause| c.vars.iter().filter(|v| !v.plus).count();
        for &rel in &evidence {
            for pair in self.add_literal(unit, rel, true) {
                // The relation must bring the neighbour (a new variable that is not `+`).
                if non_plus(&pair) == non_plus(unit) {
                    continue;
                }
                for &e in &evidence {
                    for c in self.add_literal(&pair, e, true) {
                        // (`Clause::new` orders literals and variables canonically, so the
                        // new literal is found by what it reads: the neighbour alone.)
                        let item: Vec<usize> = c
                            .lits
                            .iter()
                            .filter(|l| self.query[l.pred.index()])
                            .flat_map(|l| l.args.iter().copied())
                            .filter(|&v| !c.vars[v].plus)
                            .collect();
                        let on_neighbour = c.lits.iter().any(|l| {
                            let free: Vec<usize> = l
                                .args
                                .iter()
                                .copied()
                                .filter(|&v| !c.vars[v].plus)
                                .collect();
                            !free.is_empty() && free.iter().all(|v| !item.contains(v))
                        });
                        if non_plus(&c) == non_plus(&pair) && on_neighbour {
                            out.push(c);
                        }
                    }
                }
            }
        }
        out
    }

    /// Every clause one step from `c`: one literal added (every predicate, both signs unless
    /// the literal brings a new variable, every assignment sharing a variable of `c`), one
    /// sign flipped (literals without `+` variables), one literal removed. Focused: every
    /// result keeps a query literal. Links off: no result links two query atoms.
    pub fn refinements(&self, c: &Clause) -> Vec<Clause> {
        let mut out = Vec::new();
        if c.len() < self.max_len {
            for p in self.preds() {
                for positive in [true, false] {
                    out.extend(self.add_literal(c, p, positive));
                }
            }
        }
        for i in 0..c.len() {
            let l = &c.lits[i];
            if l.args.iter().any(|&v| c.vars[v].plus) {
                continue;
            }
            let mut lits = c.lits.clone();
            lits[i].positive = !lits[i].positive;
            out.push(Clause::new(c.vars.clone(), lits));
        }
        if c.len() > 1 {
            for i in 0..c.len() {
                let mut lits = c.lits.clone();
                lits.remove(i);
                out.push(Clause::new(c.vars.clone(), lits));
            }
        }
        out.retain(|r| {
            r != c
                && r.is_meaningful(&self.query)
                && (!self.focused || r.mentions(&self.query))
                && (self.links || !r.links_query_atoms(&self.model, &self.query))
        });
        dedup(out)
    }

    /// `c` with one literal of `p` added, for every assignment of `p`'s arguments to variables
    /// of `c` (of the same domain, not twice in the literal) or new ones, sharing at least one.
    fn add_literal(&self, c: &Clause, p: PredicateId, positive: bool) -> Vec<Clause> {
        let pred = self.model.predicate(p);
        let mut out = Vec::new();
        let mut choice: Vec<Option<usize>> = Vec::with_capacity(pred.arity());
        self.assign(c, p, positive, &mut choice, &mut out);
        out
    }

    fn assign(
        &self,
        c: &Clause,
        p: PredicateId,
        positive: bool,
        choice: &mut Vec<Option<usize>>,
        out: &mut Vec<Clause>,
    ) {
        let pred = self.model.predicate(p);
        let j = choice.len();
        if j == pred.arity() {
            // Sharing only `+` variables (`colour(d, +k)` beside `colour(c, +k)`) ties the
            // literal to no atom of the clause: it would just count other clusters.
            if choice.iter().flatten().all(|&v| c.vars[v].plus) {
                return;
            }
            let mut vars = c.vars.clone();
            let args: Vec<usize> = choice
                .iter()
                .zip(&pred.args)
                .map(|(ch, &d)| {
                    ch.unwrap_or_else(|| {
                        vars.push(self.new_var(d));
                        vars.len() - 1
                    })
                })
                .collect();
            // A negated literal brings no new variable: `!above(c, d)` with `d` new says only
            // that some cluster is not above `c`, and `!shape(c, +s)` only repeats what the
            // positive template's weights say.
            let brings_new = vars.len() > c.vars.len();
            if vars.len() > self.max_vars || (brings_new && !positive) {
                return;
            }
            if self.same_query_atom(c, p, &args) {
                return;
            }
            let mut lits = c.lits.clone();
            lits.push(Lit {
                pred: p,
                positive,
                args,
            });
            out.push(Clause::new(vars, lits));
            return;
        }
        let d = pred.args[j];
        for v in 0..c.vars.len() {
            if c.vars[v].domain == d && !choice.contains(&Some(v)) {
                choice.push(Some(v));
                self.assign(c, p, positive, choice, out);
                choice.pop();
            }
        }
        choice.push(None);
        self.assign(c, p, positive, choice, out);
        choice.pop();
    }

    /// A second literal of a `!` query predicate on the same atom (all arguments but the
    /// `!` one equal): true of no world, or the same literal.
    fn same_query_atom(&self, c: &Clause, p: PredicateId, args: &[usize]) -> bool {
        let Some(block) = self.model.predicate(p).block else {
            return false;
        };
        c.lits.iter().any(|l| {
            l.pred == p
                && l.args
                    .iter()
                    .zip(args)
                    .enumerate()
                    .all(|(j, (a, b))| j == block || a == b)
        })
    }
}

/// The non-query literal of a three-literal clause reads a variable of each query literal.
fn joins_both(c: &Clause, query: &[bool]) -> bool {
    let q: Vec<&Lit> = c.lits.iter().filter(|l| query[l.pred.index()]).collect();
    let Some(e) = c.lits.iter().find(|l| !query[l.pred.index()]) else {
        return false;
    };
    q.len() == 2
        && q.iter().all(|l| {
            l.args
                .iter()
                .any(|a| !c.vars[*a].plus && e.args.contains(a))
        })
}

/// Keeps the first of equal clauses, in order.
pub(crate) fn dedup(v: Vec<Clause>) -> Vec<Clause> {
    let mut seen = HashSet::new();
    v.into_iter().filter(|c| seen.insert(c.clone())).collect()
}
