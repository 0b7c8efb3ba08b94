//! Evaluation of a classifier MLN on recorded scenes: cross-validation splits, weight learning
//! (or structure learning, or both side by side) per fold, inference on each held-out scene with the query atoms removed (class = argmax of
//! the block's marginals), a categorical Naive Bayes baseline over the same evidence,
//! per-class metrics with their means and standard deviations over folds, the ablation that
//! drops predicates, and a learning curve. What `mlnc eval` runs.
//!
//! ```text
//! evaluate(model, scenes, cfg)
//!   ├─ split::folds            k-fold / Monte Carlo, from the seed
//!   ├─ per fold: learn::Learner (discriminative on the query) for the given formulas,
//!   │            and/or structure::learn_structure from the declarations alone;
//!   │            ground + exact or Gibbs per held-out scene
//!   ├─ bayes::NaiveBayes       the baseline
//!   └─ metrics::Confusion      accuracy, precision, recall, F1
//! render::markdown / render::json
//! ```

pub mod bayes;
pub mod metrics;
pub mod render;
pub mod run;
pub mod scenes;
pub mod split;

pub use bayes::NaiveBayes;
pub use metrics::{ClassScores, Confusion, mean_std};
pub use run::{
    CurvePoint, EvalConfig, GIVEN, LEARNED, LearnedFold, NAIVE_BAYES, Report, Step, SystemResult,
    evaluate, evaluate_observed,
};
pub use scenes::{Query, Scene};
pub use split::{Fold, Split, folds};

#[cfg(test)]
mod tests;
