//! The beam search and the scoring of candidates.

use super::candidates::{Space, dedup};
use super::clause::Clause;
use super::{Progress, StructConfig, StructError, StructResult};
use crate::learn::{FormulaHandle, LbfgsConfig, LearnConfig, Learner, Method, lbfgs};
use crate::rng::Rng;
use mln_syntax::{Database, Model, Weight};
use rayon::prelude::*;
use std::collections::HashSet;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// The model being grown: the learners with its clauses, and its score.
#[derive(Clone)]
struct State {
    /// Learns the weights (the training part of the worlds).
    learner: Learner,
    /// Scores them (the held-out part), when there are enough worlds to hold some out.
    valid: Option<Learner>,
    /// Accepted clauses and the formulas each expanded to (the same handles in both
    /// learners: they see the same additions and removals).
    clauses: Vec<(Clause, Vec<FormulaHandle>)>,
    /// Per formula handle: it belongs to a clause linking query atoms (its weight counts
    /// twice in the penalty: each of its groundings enters two query atoms' conditionals).
    linked: Vec<bool>,
    score: f64,
}

struct Search<'a> {
    space: Space,
    base: Model,
    cfg: &'a StructConfig,
    observe: &'a (dyn Fn(&Progress) + Sync),
    start: Instant,
    timed_out: bool,
    scored: usize,
    over_cap: HashSet<Clause>,
    rng: Rng,
}

/// Every `HOLD_OUT`-th world scores the structure instead of training its weights (with at
/// least `2 * HOLD_OUT` worlds).
const HOLD_OUT: usize = 3;

/// See [`super::learn_structure`].
pub(super) fn run(
    decls: &Model,
    dbs: &[Database],
    cfg: &StructConfig,
    observe: &(dyn Fn(&Progress) + Sync),
) -> Result<StructResult, StructError> {
    if cfg.beam == 0 || cfg.max_len == 0 {
        return Err(StructError::Config(
            "the beam and the clause length must be at least 1".into(),
        ));
    }
    let lcfg = LearnConfig {
        method: if cfg.query.is_empty() {
            Method::Wpll
        } else {
            Method::Cll
        },
        query: cfg.query.clone(),
        prior: cfg.prior,
        lbfgs: LbfgsConfig::default(),
        max_ground_clauses: cfg.max_ground_clauses,
        ..LearnConfig::default()
    };
    // The union domains of all worlds, so that `+` sees every constant in both parts.
    let all = Learner::new(decls, dbs, &lcfg)?;
    let base = all.base_model().clone();
    let (learner, valid) = if dbs.len() >= 2 * HOLD_OUT {
        // Built over the union domains, so that both parts expand `+` formulas alike (and
        // hand out the same formula handles); but a world's individuals stay its own, as
        // declared: a model that listed every world's `C1..C8` would give a held-out world
        // of four items four more, unobserved, items linked to its own.
        let mut decls_all = base.clone();
        decls_all.formulas = decls.formulas.clone();
        for (d, shared) in base.shared_domains().into_iter().enumerate() {
            if !shared {
                let id = mln_syntax::DomainId(d as u32);
                *decls_all.domain_mut(id) = decls.domain(id).clone();
            }
        }
        let (train, held): (Vec<_>, Vec<_>) = dbs
            .iter()
            .enumerate()
            .partition(|(i, _)| i % HOLD_OUT != HOLD_OUT - 1);
        let strip =
            |v: Vec<(usize, &Database)>| v.into_iter().map(|(_, d)| d.clone()).collect::<Vec<_>>();
        let vcfg = LearnConfig {
            prior: None,
            ..lcfg.clone()
        };
        let held = strip(held);
        let valid = Learner::new(&decls_all, &held, &vcfg)?;
        (
            Learner::new(&decls_all, &strip(train), &lcfg)?,
            Some((valid, held)),
        )
    } else {
        (all.clone(), None)
    };
    let (valid, held) = valid.unzip();
    let mut query = vec![false; base.predicates().len()];
    for q in &cfg.query {
        // Learner::new checked the names.
        if let Some(p) = base.predicate_id(q) {
            query[p.index()] = true;
        }
    }
    let support = support(&base, dbs);
    let space = Space::new(
        base.clone(),
        query,
        &support,
        cfg.max_len,
        cfg.max_vars,
        cfg.max_plus_domain,
        cfg.link_query_atoms,
    );
    let mut s = Search {
        space,
        base,
        cfg,
        observe,
        start: Instant::now(),
        timed_out: false,
        scored: 0,
        over_cap: HashSet::new(),
        rng: Rng::new(cfg.seed),
    };
    let mut state = State {
        learner,
        valid,
        clauses: Vec::new(),
        linked: Vec::new(),
        score: 0.0,
    };
    for c in s.space.base() {
        s.add(&mut state, c)?;
    }
    state.score = s.optimise(&mut state, cfg.max_iterations);
    let mut trace = vec![state.score];
    // The unit templates, each kept if it gains (the search then adds what they miss).
    if cfg.unit_templates {
        for c in s.space.unit_templates() {
            if s.out_of_time() {
                break;
            }
            let text = c.display(&s.base).to_string();
            let mut next = state.clone();
            s.add(&mut next, c)?;
            next.score = s.optimise(&mut next, cfg.max_iterations);
            if next.score > state.score + self_min_gain(cfg) {
                (s.observe)(&Progress::Accepted {
                    clause: text,
                    gain: next.score - state.score,
                    score: next.score,
                });
                state = next;
                trace.push(state.score);
            }
        }
    }
    // The unit templates taken one by one can stop short of them all (each alone gains too
    // little on the held-out worlds while together they pay): all of them together are the
    // other start, and the search goes on from the better one, so it never ends below them.
    if cfg.unit_templates && !s.out_of_time() {
        let units = s.space.unit_templates();
        let kept = state.clauses.len() - s.space.base().len();
        if units.len() > kept {
            let mut all = state.clone();
            for c in units {
                if !all.clauses.iter().any(|(m, _)| *m == c) {
                    s.add(&mut all, c)?;
                }
            }
            all.score = s.optimise(&mut all, cfg.max_iterations);
            if all.score > state.score {
                (s.observe)(&Progress::Accepted {
                    clause: "every unit template".into(),
                    gain: all.score - state.score,
                    score: all.score,
                });
                state = all;
                trace.push(state.score);
            }
        }
    }
    let mut accepted = 0;
    while accepted < cfg.max_clauses && !s.out_of_time() {
        let Some(clause) = s.round(&state)? else {
            break;
        };
        let text = clause.display(&s.base).to_string();
        // The candidate's few iterations again (the same numbers as when it was scored), then
        // the full relearn; the better of the two is kept, so the score never goes down.
        let before = state.score;
        let mut next = state.clone();
        s.add(&mut next, clause)?;
        next.score = s.optimise(&mut next, cfg.candidate_iterations);
        let mut full = next.clone();
        full.score = s.optimise(&mut full, cfg.max_iterations);
        if full.score >= next.score {
            next = full;
        }
        if next.score <= before + self_min_gain(cfg) {
            break;
        }
        state = next;
        let score = state.score;
        (s.observe)(&Progress::Accepted {
            clause: text,
            gain: score - before,
            score,
        });
        trace.push(score);
        accepted += 1;
    }
    let mut notes = Vec::new();
    s.prune(&mut state, &mut notes);
    let mut link_prior_scale = 1.0;
    if let Some(held) = &held
        && cfg.link_query_atoms
        && !s.out_of_time()
    {
        (state, link_prior_scale) = s.check_links(state, held, &mut notes)?;
    }
    // The final weights: every world, the kept clauses.
    let mut fin = State {
        learner: all,
        valid: None,
        clauses: Vec::new(),
        linked: Vec::new(),
        score: 0.0,
    };
    fin.learner.set_link_prior_scale(link_prior_scale);
    for (c, _) in &state.clauses {
        s.add(&mut fin, c.clone())?;
    }
    s.optimise(&mut fin, cfg.max_iterations);
    s.drop_small(&mut fin, &mut notes);
    if !s.over_cap.is_empty() {
        notes.push(format!(
            "{} candidate clause(s) were not scored: each expands to more than {} formulas \
             through its `+` variables (raise the cap with --max-expansions)",
            s.over_cap.len(),
            cfg.max_expansions
        ));
    }
    if s.timed_out {
        notes.push(format!(
            "the time limit ({:.1} s) stopped the search: the model is the best found until then",
            cfg.time_limit.map_or(0.0, |t| t.as_secs_f64())
        ));
    }
    Ok(StructResult {
        model: fin.learner.model(false),
        clauses: fin
            .clauses
            .iter()
            .map(|(c, _)| c.display(&s.base).to_string())
            .collect(),
        templates: fin.clauses.iter().map(|(c, _)| c.clone()).collect(),
        trace,
        score: state.score,
        timed_out: s.timed_out,
        candidates_scored: s.scored,
        notes,
    })
}

/// Per domain of `base` (the union domains), per constant: in how many of `dbs` an atom
/// mentions it.
fn support(base: &Model, dbs: &[Database]) -> Vec<Vec<u32>> {
    let mut out: Vec<Vec<u32>> = base.domains().iter().map(|d| vec![0; d.len()]).collect();
    for db in dbs {
        let mut here: Vec<Vec<bool>> = base
            .domains()
            .iter()
            .map(|d| vec![false; d.len()])
            .collect();
        for a in db.true_atoms.iter().chain(&db.false_atoms) {
            for (d, c) in base.predicate(a.predicate).args.iter().zip(&a.args) {
                let name = db.domain(*d).constant_name(*c);
                if let Some(id) = base.domain(*d).constant_id(name) {
                    here[d.index()][id.index()] = true;
                }
            }
        }
        for (o, h) in out.iter_mut().zip(here) {
            for (n, seen) in o.iter_mut().zip(h) {
                *n += seen as u32;
            }
        }
    }
    out
}

/// The least gain that counts (rounding aside).
fn self_min_gain(cfg: &StructConfig) -> f64 {
    cfg.min_gain.max(1e-6)
}

impl Search<'_> {
    fn out_of_time(&mut self) -> bool {
        if let Some(t) = self.cfg.time_limit {
            if self.start.elapsed() >= t {
                self.timed_out = true;
            }
        }
        self.timed_out
    }

    /// Adds a clause and its expansions to the model (weights start at 0).
    fn add(&self, st: &mut State, c: Clause) -> Result<(), StructError> {
        let def = c.to_formula(&self.base, &self.space.query, Weight::Unspecified);
        let linked = c.links_query_atoms(&self.base, &self.space.query);
        if let Some(v) = &mut st.valid {
            v.add_template_over(def.clone(), &self.space.only)?;
        }
        let handles = st.learner.add_template_over(def, &self.space.only)?;
        for h in &handles {
            if st.linked.len() <= h.0 {
                st.linked.resize(h.0 + 1, false);
            }
            st.linked[h.0] = linked;
        }
        st.clauses.push((c, handles));
        Ok(())
    }

    /// The structure penalty: `penalty` per weight that matters (at least `min_weight` in
    /// absolute value; a weight that no data moves stays at the prior's mean and costs
    /// nothing), twice for the weights of clauses linking query atoms.
    fn penalty(&self, st: &State) -> f64 {
        let l = &st.learner;
        let floor = self.cfg.min_weight.max(1e-9);
        let prior_mean = self.cfg.prior.map_or(0.0, |p| p.mean);
        l.parameters()
            .iter()
            .filter(|h| {
                l.weight(**h)
                    .is_some_and(|w| (w - prior_mean).abs() >= floor)
            })
            .map(|h| if st.linked[h.0] { 2.0 } else { 1.0 })
            .sum::<f64>()
            * self.cfg.penalty
    }

    /// Maximises the objective from the current weights for at most `iterations` L-BFGS
    /// iterations; returns the penalised score. The learner's own objective is used (not
    /// [`Learner::optimise`], which samples once query atoms are linked), so that every
    /// score of the search is one deterministic function.
    fn optimise(&self, st: &mut State, iterations: usize) -> f64 {
        let l = &mut st.learner;
        let params = l.parameters();
        let x0 = l.parameter_weights();
        let cfg = LbfgsConfig {
            max_iterations: iterations,
            f_tolerance: 1e-10,
            gradient_tolerance: 1e-6,
            ..LbfgsConfig::default()
        };
        let min = lbfgs::minimize(
            |w, g| {
                let v = l.objective(w, g);
                for gi in g.iter_mut() {
                    *gi = -*gi;
                }
                -v
            },
            &x0,
            &cfg,
            |_| {},
        );
        for (h, &w) in params.iter().zip(&min.x) {
            l.set_weight(*h, w);
        }
        let fit = match &mut st.valid {
            // The held-out worlds' objective at the trained weights (no prior).
            Some(v) => {
                let mut g = vec![0.0; min.x.len()];
                v.objective(&min.x, &mut g)
            }
            None => -min.f,
        };
        fit - self.penalty(st)
    }

    /// Scores candidates against `state`, each on its own copy of the learner, in parallel;
    /// the gains come back in candidate order. Candidates past the time limit score `None`.
    fn score_all(&mut self, state: &State, cands: &[Clause], best: f64) -> Vec<Option<f64>> {
        let done = AtomicUsize::new(0);
        let total = cands.len();
        let start = self.start;
        let limit = self.cfg.time_limit;
        let this = &*self;
        let gains: Vec<Option<f64>> = cands
            .par_iter()
            .map(|c| {
                if limit.is_some_and(|t| start.elapsed() >= t) {
                    return None;
                }
                let mut st = state.clone();
                let gain = match this.add(&mut st, c.clone()) {
                    Ok(()) => this.optimise(&mut st, this.cfg.candidate_iterations) - state.score,
                    Err(_) => f64::NEG_INFINITY,
                };
                let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                (this.observe)(&Progress::Scored {
                    done: n,
                    total,
                    best_gain: best.max(gain),
                    score: state.score,
                });
                Some(gain)
            })
            .collect();
        self.scored += gains.iter().flatten().count();
        if gains.iter().any(Option::is_none) {
            self.timed_out = true;
        }
        gains
    }

    /// Keeps candidates not in the model, within the expansion cap, not scored yet this
    /// round; samples (seeded) down to `max_candidates`.
    fn admit(
        &mut self,
        state: &State,
        cands: Vec<Clause>,
        seen: &mut HashSet<Clause>,
    ) -> Vec<Clause> {
        let mut out = Vec::new();
        for c in dedup(cands) {
            if state.clauses.iter().any(|(m, _)| *m == c) || !seen.insert(c.clone()) {
                continue;
            }
            if self.space.expansions(&c) > self.cfg.max_expansions as u128 {
                self.over_cap.insert(c);
                continue;
            }
            out.push(c);
        }
        if out.len() > self.cfg.max_candidates {
            // A seeded partial shuffle: the first `max_candidates` are a uniform sample.
            for i in 0..self.cfg.max_candidates {
                let j = i + self.rng.below((out.len() - i) as u32) as usize;
                out.swap(i, j);
            }
            out.truncate(self.cfg.max_candidates);
        }
        out
    }

    /// One beam search: the clause whose addition gains most, if any gains.
    fn round(&mut self, state: &State) -> Result<Option<Clause>, StructError> {
        let mut seen = HashSet::new();
        // The first beam: the seeds, and refinements of the clauses in the model.
        // (Only the newest clause's refinements: the older ones' were candidates before.)
        let mut first = self.space.seeds();
        if let Some((c, _)) = state.clauses.last() {
            first.extend(self.space.refinements(c));
        }
        let mut cands = self.admit(state, first, &mut seen);
        let mut best: Option<(Clause, f64)> = None;
        let mut unchanged = 0;
        while !cands.is_empty() {
            let bg = best.as_ref().map_or(0.0, |b| b.1);
            let gains = self.score_all(state, &cands, bg);
            let mut ranked: Vec<(usize, f64)> = gains
                .iter()
                .enumerate()
                .filter_map(|(i, g)| g.filter(|g| *g > self_min_gain(self.cfg)).map(|g| (i, g)))
                .collect();
            // Best gain first; ties by candidate order (deterministic).
            ranked.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
            ranked.truncate(self.cfg.beam);
            // A longer clause must gain `1 + refine_margin` times what the best shorter one
            // did: otherwise the greedy search prefers `shape ^ size` (which gains a little
            // more than `shape` alone, once) to `shape` and `size` apart (which gain more
            // together, over two rounds, with fewer weights).
            let margin = 1.0 + self.cfg.refine_margin;
            let beats = |c: &Clause, g: f64, b: &(Clause, f64)| {
                if c.len() > b.0.len() {
                    g > b.1 * margin
                } else {
                    g > b.1
                }
            };
            match ranked.first() {
                Some(&(i, g)) if best.as_ref().is_none_or(|b| beats(&cands[i], g, b)) => {
                    best = Some((cands[i].clone(), g));
                    unchanged = 0;
                }
                _ => unchanged += 1,
            }
            if ranked.is_empty() || unchanged >= self.cfg.unchanged_limit || self.out_of_time() {
                break;
            }
            let mut next = Vec::new();
            for &(i, _) in &ranked {
                next.extend(self.space.refinements(&cands[i]));
            }
            cands = self.admit(state, next, &mut seen);
        }
        Ok(best.map(|b| b.0))
    }

    /// Drops every clause whose removal does not lower the score (the query's unit clauses
    /// stay).
    fn prune(&mut self, state: &mut State, notes: &mut Vec<String>) {
        let n_base = self.space.base().len();
        let mut i = n_base;
        while i < state.clauses.len() && !self.out_of_time() {
            let mut trial = state.clone();
            let (c, hs) = trial.clauses.remove(i);
            for &h in &hs {
                trial.learner.remove_formula(h);
                if let Some(v) = &mut trial.valid {
                    v.remove_formula(h);
                }
            }
            let score = self.optimise(&mut trial, self.cfg.candidate_iterations * 4);
            if score >= state.score {
                trial.score = self
                    .optimise(&mut trial, self.cfg.max_iterations)
                    .max(score);
                let text = c.display(&self.base).to_string();
                (self.observe)(&Progress::Pruned {
                    clause: text.clone(),
                    score: trial.score,
                });
                notes.push(format!(
                    "pruned `{text}`: the model scores as well without it"
                ));
                *state = trial;
            } else {
                i += 1;
            }
        }
    }

    /// The structure's clauses that link two query atoms, checked the way the model will be
    /// used: every item's class unknown at once. The pseudo-likelihood that scores the search
    /// reads each item's neighbours at their true classes, so it overrates links. Variants:
    /// the structure without its linked clauses, as it is, and without them but with one
    /// co-occurrence seed `q(a, +x) ^ q(b, +y)` it lacks; the linked ones each with the prior
    /// on their links 1, 1/2, 1/4 and 1/8 as wide. Each is trained on the training part and
    /// scored by the total log-probability that inference (exact per component, else Gibbs,
    /// as `eval`) gives the held-out items' true classes. A linked variant must beat the
    /// unlinked one by `min_gain`. Returns the chosen structure with its prior scale.
    fn check_links(
        &self,
        state: State,
        held: &[Database],
        notes: &mut Vec<String>,
    ) -> Result<(State, f64), StructError> {
        let [name] = self.cfg.query.as_slice() else {
            return Ok((state, 1.0));
        };
        let Ok(query) = crate::eval::Query::new(&self.base, name) else {
            return Ok((state, 1.0));
        };
        let links = |c: &Clause| c.links_query_atoms(&self.base, &self.space.query);
        let mut unlinked = state.clone();
        unlinked.valid = None;
        for (c, hs) in &state.clauses {
            if links(c) {
                for &h in hs {
                    unlinked.learner.remove_formula(h);
                }
            }
        }
        unlinked.clauses.retain(|(c, _)| !links(c));
        let mut variants = vec![unlinked.clone()];
        if unlinked.clauses.len() < state.clauses.len() {
            let mut as_is = state.clone();
            as_is.valid = None;
            variants.push(as_is);
        }
        for seed in self.space.seeds() {
            let absent = !state.clauses.iter().any(|(m, _)| *m == seed);
            if seed.len() == 2
                && links(&seed)
                && absent
                && self.space.expansions(&seed) <= self.cfg.max_expansions as u128
            {
                let mut with = variants[0].clone();
                self.add(&mut with, seed)?;
                variants.push(with);
            }
        }
        if variants.len() == 1 {
            return Ok((state, 1.0));
        }
        let scales: &[f64] = if self.cfg.prior.is_some() {
            &[1.0, 0.5, 0.25, 0.125]
        } else {
            &[1.0]
        };
        let mut tried: Vec<(usize, f64)> = vec![(0, 1.0)];
        for v in 1..variants.len() {
            tried.extend(scales.iter().map(|&sc| (v, sc)));
        }
        let scored: Vec<Result<(State, f64, usize), StructError>> = tried
            .par_iter()
            .map(|&(v, scale)| {
                let mut st = variants[v].clone();
                st.learner.set_link_prior_scale(scale);
                self.optimise(&mut st, self.cfg.max_iterations);
                let model = st.learner.model(false);
                let (total, items) = held_out_log_marginal(&model, held, &query, self.cfg.seed)?;
                Ok((st, total, items))
            })
            .collect();
        // Totals over the held-out items. A linked variant must beat the unlinked one by the
        // search's own least gain (sampling noise alone must not buy links); among the linked
        // ones, ties go to the earlier (fewer links, wider prior).
        let mut best: Option<(usize, State, f64)> = None;
        let mut items = 0;
        for (i, r) in scored.into_iter().enumerate() {
            let (st, total, n) = r?;
            items = n;
            let bar = match &best {
                None => f64::NEG_INFINITY,
                Some((0, _, b)) => b + self_min_gain(self.cfg),
                Some((_, _, b)) => *b,
            };
            if total > bar {
                best = Some((i, st, total));
            }
        }
        let (i, mut chosen, total) = best.expect("the unlinked variant was scored");
        let fit = total / items.max(1) as f64;
        // The search's score stays the one reported (the held-out pseudo-likelihood).
        chosen.score = state.score;
        let (_, scale) = tried[i];
        let linked: Vec<String> = chosen
            .clauses
            .iter()
            .filter(|(c, _)| links(c))
            .map(|(c, _)| format!("`{}`", c.display(&self.base)))
            .collect();
        notes.push(if linked.is_empty() {
            format!(
                "links checked by inference on the held-out worlds: none kept (without them: \
                 {fit:.4} log-probability per item)"
            )
        } else {
            format!(
                "links checked by inference on the held-out worlds: kept {} with the prior on \
                 them {scale} as wide ({fit:.4} log-probability per item)",
                linked.join(", ")
            )
        });
        Ok((chosen, scale))
    }

    /// Drops the expanded formulas whose weight is below `min_weight` and relearns.
    fn drop_small(&self, state: &mut State, notes: &mut Vec<String>) {
        if self.cfg.min_weight <= 0.0 {
            return;
        }
        let mut dropped = 0;
        for (_, hs) in &mut state.clauses {
            hs.retain(|&h| {
                let w = state.learner.weight(h).unwrap_or(0.0);
                let keep = w.abs() >= self.cfg.min_weight;
                if !keep {
                    state.learner.remove_formula(h);
                    dropped += 1;
                }
                keep
            });
        }
        state.clauses.retain(|(_, hs)| !hs.is_empty());
        if dropped > 0 {
            self.optimise(state, self.cfg.max_iterations);
            notes.push(format!(
                "dropped {dropped} expanded formula(s) with |weight| < {}",
                self.cfg.min_weight
            ));
        }
    }
}

/// The sum over the labelled items of `held` of the log-probability that `model` gives each
/// item's true class, every class unknown at once (floored at 1e-4: a Gibbs marginal can be
/// 0), and the number of items. Worlds are inferred in parallel, each with its own stream of
/// `seed`, and summed in order.
fn held_out_log_marginal(
    model: &Model,
    held: &[Database],
    query: &crate::eval::Query,
    seed: u64,
) -> Result<(f64, usize), StructError> {
    use crate::eval::scenes::{Inference, item_marginals};
    let per_world: Vec<Result<(f64, usize), String>> = held
        .par_iter()
        .enumerate()
        .map(|(i, db)| {
            let mut inference = Inference::default();
            inference.gibbs.seed = Rng::stream(seed, i as u64).next_u64();
            let (_, items, _) = item_marginals(model, db, query, &[query.predicate], &inference)?;
            let sum = items
                .iter()
                .map(|it| {
                    let p = it.probs.get(it.truth.index()).copied().unwrap_or(0.0);
                    p.max(1e-4).ln()
                })
                .sum::<f64>();

            Ok((sum, items.len()))
        })
        .collect();
    let (mut sum, mut n) = (0.0, 0usize);
    for r in per_world {
        let (s, k) = r.map_err(StructError::Inference)?;
        sum += s;
        n += k;
    }
    Ok((sum, n))
}
