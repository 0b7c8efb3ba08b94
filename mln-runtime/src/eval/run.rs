//! The evaluation loop: per fold, learn on the training scenes, classify the held-out ones
//! (MLN and baseline), and collect confusion matrices; then the learning curve.

use super::bayes::{NaiveBayes, argmax};
use super::metrics::Confusion;
use super::scenes::{Query, Scene, without, without_formulas};
use super::split::{Fold, Split, folds, subset};
use crate::chains::GibbsConfig;
use crate::exact::{exact, state_count};
use crate::gibbs::gibbs;
use crate::ground::{GroundOptions, ground};
use crate::learn::{LearnConfig, Learner, Method, Prior};
use mln_syntax::{ConstantId, Database, Model, PredicateId};
use rayon::prelude::*;
use std::collections::BTreeMap;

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
}

impl Default for EvalConfig {
    fn default() -> Self {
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
            exact_limit: 1 << 12,
            gibbs: GibbsConfig {
                samples: 500,
                burn_in: 100,
                chains: 1,
                ..GibbsConfig::default()
            },
            curve: Vec::new(),
        }
    }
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
    /// Held-out scenes inferred by Gibbs sampling rather than exactly.
    pub sampled_scenes: usize,
    /// Warnings of the learner (deduplicated).
    pub warnings: Vec<String>,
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
    mut progress: impl FnMut(Step),
) -> Result<Report, String> {
    let query = Query::new(model, &cfg.query).map_err(|e| e.to_string())?;
    let mut drop: Vec<PredicateId> = Vec::new();
    for name in &cfg.without {
        let id = model
            .predicate_id(name)
            .ok_or_else(|| format!("--without: no predicate `{name}` is declared"))?;
        if id == query.predicate {
            return Err(format!("--without: `{name}` is the query"));
        }
        drop.push(id);
    }
    let folds = folds(scenes.len(), cfg.split, cfg.seed).map_err(|e| e.to_string())?;
    let ablated = without_formulas(model, &drop);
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
        sampled: 0,
        warnings: Vec::new(),
    };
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
            let per_system = ctx.fold(&train, &f.test)?;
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
    let mut names = vec!["MLN".to_string()];
    if cfg.baseline {
        names.push("Naive Bayes".to_string());
    }
    let systems: Vec<SystemResult> = names
        .iter()
        .zip(&main)
        .map(|(n, f)| SystemResult {
            name: n.clone(),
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
            accuracy: r
                .iter()
                .map(|fs| fs.iter().map(Confusion::accuracy).collect())
                .collect(),
        });
    }
    if !cfg.curve.is_empty() {
        curve.push(CurvePoint {
            fraction: 1.0,
            train_scenes: folds.iter().map(|f| f.train.len()).collect(),
            accuracy: main
                .iter()
                .map(|fs| fs.iter().map(Confusion::accuracy).collect())
                .collect(),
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
    })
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
    sampled: usize,
    warnings: Vec<String>,
}

impl Ctx<'_> {
    /// Learns on `train`, classifies `test`: one confusion matrix per system.
    fn fold(&mut self, train: &[usize], test: &[usize]) -> Result<Vec<Confusion>, String> {
        let classes: Vec<String> = self.model.domain(self.query.classes).constants().to_vec();
        let train_dbs: Vec<Database> = train
            .iter()
            .map(|&i| without(self.model, &self.scenes[i].db, self.drop))
            .collect();
        let mut lc = self.cfg.learn.clone();
        lc.query = vec![self.query.name.clone()];
        let mut learner =
            Learner::new(self.model, &train_dbs, &lc).map_err(|e| format!("learning: {e}"))?;
        self.warnings.extend(learner.warnings().iter().cloned());
        learner.optimise();
        let learned = learner.model(false);
        let mut drop_q = self.drop.to_vec();
        drop_q.push(self.query.predicate);
        let results: Vec<Result<Classified, String>> = test
            .par_iter()
            .map(|&i| self.classify_mln(&learned, i, &drop_q))
            .collect();
        let mut mln = Confusion::new(classes.clone());
        for r in results {
            let (pairs, sampled) = r?;
            self.sampled += sampled as usize;
            for (t, p) in pairs {
                mln.add(t, p);
            }
        }
        let mut out = vec![mln];
        if self.cfg.baseline {
            let refs: Vec<_> = train.iter().map(|&i| &self.scenes[i]).collect();
            let nb = NaiveBayes::train(self.model, self.query, self.drop, &refs)?;
            let mut c = Confusion::new(classes);
            for &i in test {
                let ev = without(self.model, &self.scenes[i].db, &drop_q);
                for (item, class) in self.query.truth(&self.scenes[i].db) {
                    c.add(class.index(), nb.classify(self.model, &ev, &item).index());
                }
            }
            out.push(c);
        }
        Ok(out)
    }

    /// (truth, predicted) per item of scene `i`, and whether it was sampled.
    fn classify_mln(
        &self,
        learned: &Model,
        i: usize,
        drop_q: &[PredicateId],
    ) -> Result<Classified, String> {
        let scene = &self.scenes[i];
        let ev = without(self.model, &scene.db, drop_q);
        let opts = GroundOptions {
            queries: vec![self.query.name.clone()],
            ..GroundOptions::default()
        };
        let g = ground(learned, &ev, &opts).map_err(|e| format!("{}: {e}", scene.name))?;
        let net = &g.network;
        let sampled = state_count(net) > self.cfg.exact_limit;
        let probs = if sampled {
            let mut gc = self.cfg.gibbs.clone();
            gc.seed = crate::rng::Rng::stream(self.cfg.seed, i as u64).next_u64();
            gibbs(net, &gc)
                .map_err(|e| format!("{}: {e}", scene.name))?
                .probs
        } else {
            exact(net, self.cfg.exact_limit)
                .map_err(|e| format!("{}: {e}", scene.name))?
                .marginals
                .probs
        };
        // Each item's block: the class with the largest marginal.
        let n_classes = learned.domain(self.query.classes).len();
        let mut blocks: BTreeMap<Vec<ConstantId>, Vec<f64>> = BTreeMap::new();
        for &a in &g.query {
            let atom = &g.atoms[a as usize];
            blocks
                .entry(self.query.item(atom))
                .or_insert_with(|| vec![f64::NEG_INFINITY; n_classes])
                [self.query.class(atom).index()] = probs[a as usize];
        }
        let pairs = self
            .query
            .truth(&scene.db)
            .into_iter()
            .map(|(item, class)| {
                let pred = blocks.get(&item).map_or(0, |p| argmax(p));
                (class.index(), pred)
            })
            .collect();
        Ok((pairs, sampled))
    }
}
