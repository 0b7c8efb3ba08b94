//! Evaluation of a classifier MLN on recorded scenes: cross-validation splits, weight learning
//! per fold, inference on each held-out scene with the query atoms removed (class = argmax of
//! the block's marginals), a categorical Naive Bayes baseline over the same evidence,
//! per-class metrics with their means and standard deviations over folds, the ablation that
//! drops predicates, and a learning curve. What `mlnc eval` runs.
//!
//! ```text
//! evaluate(model, scenes, cfg)
//!   ├─ split::folds            k-fold / Monte Carlo, from the seed
//!   ├─ per fold: learn::Learner (discriminative on the query), ground + exact or Gibbs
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
pub use run::{CurvePoint, EvalConfig, Report, Step, SystemResult, evaluate};
pub use scenes::{Query, Scene};
pub use split::{Fold, Split, folds};
