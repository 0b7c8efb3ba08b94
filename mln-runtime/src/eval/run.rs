//! The evaluation loop: per fold, learn on the training scenes (weights for the given
//! formulas, and/or structure plus weights), classify the held-out ones (each MLN and the
//! baseline), and collect confusion matrices; then the learning curve.

use super::bayes::{NaiveBayes, argmax};
use super::metrics::Confusion;
use super::scenes::{Inference, Query, Scene, item_marginals, without, without_formulas};
use super::split::{Fold, Split, folds, subset};
use crate::chains::GibbsConfig;
use crate::learn::{LearnConfig, Learner, Method, Prior};
use crate::structure::{Progress, StructConfig, learn_structure};
use mln_syntax::{ConstantId, Database, Model, PredicateId};
use rayon::prelude::*;

/// What to evaluate and how.
#[derive(Debug, Clone)]
pub struct EvalConfig {
    /// The query predicate (a `!` predicate: one class per item).
    pub query: String,
    /// The split.
    pub split: Split,
    /// Seed of the split, the learning-curve subsets and Gibbs sampling.
    pub seed: u64,
    /// Predicates dropped from evidence and model (the ablation).
    pub without: Vec<String>,
    /// Also run the Naive Bayes baseline.
    pub baseline: bool,
    /// Weight learning (its `query` is set to the query predicate).
    pub learn: LearnConfig,
    /// Exact inference when a scene's network has at most this many states, else Gibbs.
    pub exact_limit: u64,
    /// Gibbs sampling settings (the seed is mixed with the scene's index).
    pub gibbs: GibbsConfig,
    /// Learning-curve fractions of each fold's training scenes (empty: no curve).
    pub curve: Vec<f64>,
    /// Structure learning per fold (its `query` is set to the query predicate): the clauses
    /// are learned from the model's declarations alone and evaluated as the system
    /// [`LEARNED`]. `None`: weights for the model's formulas only.
    pub structure: Option<StructConfig>,
    /// With `structure`: also evaluate the model's own formulas (weights learned per fold) as
    /// the system [`GIVEN`], so the two structures meet on the same folds.
    pub compare_given: bool,
}

/// The name of the system whose structure is the model's formulas.
pub const GIVEN: &str = "MLN";
/// The name of the system whose structure was learned on each fold.
pub const LEARNED: &str = "MLN learned";
/// The name of the baseline.
pub const NAIVE_BAYES: &str = "Naive Bayes";

impl Default for EvalConfig {
    fn default() -> Self {
        let inference = Inference::default();
        EvalConfig {
            query: String::new(),
            split: Split::KFold(10),
            seed: 1,
            without: Vec::new(),
            baseline: false,
            learn: LearnConfig {
                method: Method::Cll,
                prior: Some(Prior::DISCRIMINATIVE),
                ..LearnConfig::default()
            },
            exact_limit: inference.exact_limit,
            gibbs: inference.gibbs,
            curve: Vec::new(),
            structure: None,
            compare_given: false,
        }
    }
}

impl EvalConfig {
    /// The systems evaluated, in report order.
    pub fn systems(&self) -> Vec<&'static str> {
        let mut v = Vec::new();
        if self.structure.is_none() || self.compare_given {
            v.push(GIVEN);
        }
        if self.structure.is_some() {
            v.push(LEARNED);
        }
        if self.baseline {
            v.push(NAIVE_BAYES);
        }
        v
    }
}

/// What the structure learner found on one fold's training scenes (the main run).
#[derive(Debug, Clone, PartialEq)]
pub struct LearnedFold {
    /// The clauses kept, as text, in the order they were accepted.
    pub clauses: Vec<String>,
    /// Weighted formulas after the `+` expansion.
    pub formulas: usize,
    /// The time limit stopped the search (the best model found until then).
    pub timed_out: bool,
}

/// The results of one classifier: one confusion matrix per fold.
#[derive(Debug, Clone, PartialEq)]
pub struct SystemResult {
    /// `MLN` or `Naive Bayes`.
    pub name: String,
    /// Per fold.
    pub folds: Vec<Confusion>,
}

impl SystemResult {
    /// The folds' matrices added up.
    pub fn total(&self) -> Confusion {
        let mut t = self.folds[0].clone();
        for f in &self.folds[1..] {
            t.merge(f);
        }
        t
    }
}

/// One point of the learning curve.
#[derive(Debug, Clone, PartialEq)]
pub struct CurvePoint {
    /// Fraction of each fold's training scenes used.
    pub fraction: f64,
    /// Training scenes per fold.
    pub train_scenes: Vec<usize>,
    /// Per system (in [`Report::systems`] order), per fold accuracy.
    pub accuracy: Vec<Vec<Option<f64>>>,
}

/// Everything an evaluation measured; rendering is in [`super::render`].
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// The query predicate.
    pub query: String,
    /// The split and seed.
    pub split: Split,
    /// The seed.
    pub seed: u64,
    /// Dropped predicates.
    pub without: Vec<String>,
    /// Scene names, indexed as in `folds`.
    pub scenes: Vec<String>,
    /// The folds.
    pub folds: Vec<Fold>,
    /// The classifiers' results.
    pub systems: Vec<SystemResult>,
    /// The learning curve (empty without one).
    pub curve: Vec<CurvePoint>,
    /// Held-out scene inferences (per MLN system, of the main run) by Gibbs sampling rather
    /// than exact.
    pub sampled_scenes: usize,
    /// Warnings of the learner (deduplicated).
    pub warnings: Vec<String>,
    /// Per fold, the structure learned (empty without structure learning).
    pub learned: Vec<LearnedFold>,
}

/// What the loop reports as it goes: a fold (or a learning-curve fold) is about to run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// Steps done so far.
    pub done: usize,
    /// All steps.
    pub total: usize,
    /// The fold.
    pub fold: usize,
    /// The training fraction (1 for the main run).
    pub fraction: f64,
}

/// Runs the evaluation of `model` on `scenes`; `progress` is called before each step and once
/// at the end (`done == total`).
pub fn evaluate(
    model: &Model,
    scenes: &[Scene],
    cfg: &EvalConfig,
    progress: impl FnMut(Step),
) -> Result<Report, String> {
    evaluate_observed(model, scenes, cfg, progress, &|_| {})
}

/// [`evaluate`], with `observe` hearing the structure learner's progress (from several
/// threads) while a fold learns its structure.
pub fn evaluate_observed(
    model: &Model,
    scenes: &[Scene],
    cfg: &EvalConfig,
    mut progress: impl FnMut(Step),
    observe: &(dyn Fn(&Progress) + Sync),
) -> Result<Report, String> {
    let (model, scenes) = &with_data_domains(model, scenes)?;
    let query = Query::new(model, &cfg.query).map_err(|e| e.to_string())?;
    let drop = dropped(model, &query, &cfg.without)?;
    let folds = folds(scenes.len(), cfg.split, cfg.seed).map_err(|e| e.to_string())?;
    let ablated = without_formulas(model, &drop);
    let classes = model.domain(query.classes).constants().to_vec();
    let mut curve_fracs: Vec<f64> = cfg.curve.iter().copied().filter(|&f| f < 1.0).collect();
    curve_fracs.sort_by(f64::total_cmp);
    curve_fracs.dedup();
    let total = folds.len() * (1 + curve_fracs.len());
    let mut step = Step {
        done: 0,
        total,
        fold: 0,
        fraction: 1.0,
    };
    let mut ctx = Ctx {
        model: &ablated,
        query: &query,
        drop: &drop,
        scenes,
        cfg,
        observe,
        classes,
        sampled: 0,
        warnings: Vec::new(),
        learned: Vec::new(),
    };
    // Per system, per fold.
    let mut run = |ctx: &mut Ctx, fraction: f64| -> Result<Vec<Vec<Confusion>>, String> {
        let mut out: Vec<Vec<Confusion>> = Vec::new();
        for (k, f) in folds.iter().enumerate() {
            step.fold = k;
            step.fraction = fraction;
            progress(step);
            let train = if fraction < 1.0 {
                subset(&f.train, fraction, cfg.seed ^ k as u64)
            } else {
                f.train.clone()
            };
            let per_system = ctx.fold(&train, &f.test, fraction >= 1.0)?;
            for (s, c) in per_system.into_iter().enumerate() {
                if out.len() <= s {
                    out.push(Vec::new());
                }
                out[s].push(c);
            }
            step.done += 1;
        }
        Ok(out)
    };
    let main = run(&mut ctx, 1.0)?;
    let sampled_scenes = ctx.sampled;
    let systems: Vec<SystemResult> = cfg
        .systems()
        .into_iter()
        .zip(&main)
        .map(|(n, f)| SystemResult {
            name: n.to_string(),
            folds: f.clone(),
        })
        .collect();
    let mut curve = Vec::new();
    for &fr in &curve_fracs {
        let r = run(&mut ctx, fr)?;
        curve.push(CurvePoint {
            fraction: fr,
            train_scenes: folds
                .iter()
                .enumerate()
                .map(|(k, f)| subset(&f.train, fr, cfg.seed ^ k as u64).len())
                .collect(),
            accuracy: accuracies(&r),
        });
    }
    if !cfg.curve.is_empty() {
        curve.push(CurvePoint {
            fraction: 1.0,
            train_scenes: folds.iter().map(|f| f.train.len()).collect(),
            accuracy: accuracies(&main),
        });
    }
    progress(Step {
        done: total,
        total,
        fold: folds.len(),
        fraction: 1.0,
    });
    let mut warnings = ctx.warnings;
    warnings.sort();
    warnings.dedup();
    Ok(Report {
        query: cfg.query.clone(),
        split: cfg.split,
        seed: cfg.seed,
        without: cfg.without.clone(),
        scenes: scenes.iter().map(|s| s.name.clone()).collect(),
        folds,
        systems,
        curve,
        sampled_scenes,
        warnings,
        learned: ctx.learned,
    })
}

/// The predicates `--without` names, checked.
fn dropped(model: &Model, query: &Query, names: &[String]) -> Result<Vec<PredicateId>, String> {
    let mut drop = Vec::new();
    for name in names {
        let id = model
            .predicate_id(name)
            .ok_or_else(|| format!("--without: no predicate `{name}` is declared"))?;
        if id == query.predicate {
            return Err(format!("--without: `{name}` is the query"));
        }
        drop.push(id);
    }
    Ok(drop)
}

/// `model` with the shared domains holding the constants of all the scenes, and the scenes
/// moved onto it ([`mln_syntax::share_constants`]): every fold sees the same shapes and
/// classes in the same order whether the `.mln` lists them or the data does (a constant is
/// no label; the learners count only their training scenes).
fn with_data_domains(model: &Model, scenes: &[Scene]) -> Result<(Model, Vec<Scene>), String> {
    let worlds: Vec<Database> = scenes.iter().map(|s| s.db.clone()).collect();
    let (m, moved) = mln_syntax::share_constants(model, &worlds).map_err(|e| e.to_string())?;
    let scenes = scenes
        .iter()
        .zip(moved)
        .map(|(s, db)| Scene {
            name: s.name.clone(),
            db,
        })
        .collect();
    Ok((m, scenes))
}

/// Per system, per fold accuracy.
fn accuracies(per_system: &[Vec<Confusion>]) -> Vec<Vec<Option<f64>>> {
    per_system
        .iter()
        .map(|fs| fs.iter().map(Confusion::accuracy).collect())
        .collect()
}

/// (truth, predicted) class per item of a scene, and whether it was sampled.
type Classified = (Vec<(usize, usize)>, bool);

/// What every fold shares.
struct Ctx<'a> {
    model: &'a Model,
    query: &'a Query,
    drop: &'a [PredicateId],
    scenes: &'a [Scene],
    cfg: &'a EvalConfig,
    observe: &'a (dyn Fn(&Progress) + Sync),
    /// The report's class names (a confusion matrix's index is a position in it).
    classes: Vec<String>,
    sampled: usize,
    warnings: Vec<String>,
    learned: Vec<LearnedFold>,
}

impl Ctx<'_> {
    /// Learns on `train`, classifies `test`: one confusion matrix per system (in
    /// [`EvalConfig::systems`] order). `main`: the full training set (recorded in the report).
    fn fold(
        &mut self,
        train: &[usize],
        test: &[usize],
        main: bool,
    ) -> Result<Vec<Confusion>, String> {
        let classes = self.classes.clone();
        let train_dbs: Vec<Database> = train
            .iter()
            .map(|&i| without(self.model, &self.scenes[i].db, self.drop))
            .collect();
        let mut out = Vec::new();
        if self.cfg.structure.is_none() || self.cfg.compare_given {
            let learned = self.learn_weights(&train_dbs)?;
            out.push(self.classify_all(&learned, test, &classes)?);
        }
        if let Some(sc) = &self.cfg.structure {
            let learned = self.learn_structure(sc, &train_dbs, main)?;
            out.push(self.classify_all(&learned, test, &classes)?);
        }
        if self.cfg.baseline {
            let refs: Vec<_> = train.iter().map(|&i| &self.scenes[i]).collect();
            let nb = NaiveBayes::train(self.model, self.query, self.drop, &refs)?;
            let mut drop_q = self.drop.to_vec();
            drop_q.push(self.query.predicate);
            let mut c = Confusion::new(classes);
            for &i in test {
                let db = &self.scenes[i].db;
                let ev = without(self.model, db, &drop_q);
                for (item, class) in self.query.truth(db) {
                    let truth =
                        self.class_index(db.domain(self.query.classes).constant_name(class));
                    let predicted = self.class_index(nb.classify(self.model, &ev, &item));
                    c.add(truth, predicted);
                }
            }
            out.push(c);
        }
        Ok(out)
    }

    /// The position of class `name` in the report's list (every class a scene or the model
    /// names is listed; one that neither names cannot be predicted).
    fn class_index(&self, name: &str) -> usize {
        self.classes
            .iter()
            .position(|c| c == name)
            .expect("the report lists every class of the model and the scenes")
    }

    /// The model's formulas with weights learned discriminatively on the query.
    fn learn_weights(&mut self, train_dbs: &[Database]) -> Result<Model, String> {
        let mut lc = self.cfg.learn.clone();
        lc.query = vec![self.query.name.clone()];
        let mut learner =
            Learner::new(self.model, train_dbs, &lc).map_err(|e| format!("learning: {e}"))?;
        self.warnings.extend(learner.warnings().iter().cloned());
        learner.optimise();
        Ok(learner.model(false))
    }

    /// Clauses and weights learned from the model's declarations alone (its formulas are
    /// the other structure, not a starting point).
    fn learn_structure(
        &mut self,
        sc: &StructConfig,
        train_dbs: &[Database],
        main: bool,
    ) -> Result<Model, String> {
        let mut decls = self.model.clone();
        decls.formulas.clear();
        let mut sc = sc.clone();
        sc.query = vec![self.query.name.clone()];
        let r = learn_structure(&decls, train_dbs, &sc, self.observe)
            .map_err(|e| format!("structure learning: {e}"))?;
        self.warnings
            .extend(r.notes.iter().map(|n| format!("structure learning: {n}")));
        if main {
            self.learned.push(LearnedFold {
                clauses: r.clauses.clone(),
                formulas: r.model.formulas.len(),
                timed_out: r.timed_out,
            });
        }
        Ok(r.model)
    }

    /// Classifies every scene of `test` with `learned`.
    fn classify_all(
        &mut self,
        learned: &Model,
        test: &[usize],
        classes: &[String],
    ) -> Result<Confusion, String> {
        let mut drop_q = self.drop.to_vec();
        drop_q.push(self.query.predicate);
        let results: Vec<Result<Classified, String>> = test
            .par_iter()
            .map(|&i| self.classify_mln(learned, i, &drop_q))
            .collect();
        let mut c = Confusion::new(classes.to_vec());
        for r in results {
            let (pairs, sampled) = r?;
            self.sampled += sampled as usize;
            for (t, p) in pairs {
                c.add(t, p);
            }
        }
        Ok(c)
    }

    /// (truth, predicted) per item of scene `i`, and whether it was sampled.
    fn classify_mln(
        &self,
        learned: &Model,
        i: usize,
        drop_q: &[PredicateId],
    ) -> Result<Classified, String> {
        let scene = &self.scenes[i];
        let mut inference = Inference {
            exact_limit: self.cfg.exact_limit,
            gibbs: self.cfg.gibbs.clone(),
        };
        inference.gibbs.seed = crate::rng::Rng::stream(self.cfg.seed, i as u64).next_u64();
        let (db, items, sampled) =
            item_marginals(learned, &scene.db, self.query, drop_q, &inference)
                .map_err(|e| format!("{}: {e}", scene.name))?;
        // Each item: the class with the largest marginal, mapped by name.
        let world_classes = db.domain(self.query.classes);
        let name = |c: usize| world_classes.constant_name(ConstantId(c as u32));
        let pairs = items
            .iter()
            .map(|it| {
                // An item with no query atom (no class to choose from) counts as the first.
                let pred = if it.probs.is_empty() {
                    0
                } else {
                    argmax(&it.probs)
                };
                (
                    self.class_index(name(it.truth.index())),
                    self.class_index(name(pred)),
                )
            })
            .collect();
        Ok((pairs, sampled))
    }
}
