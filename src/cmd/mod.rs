//! The subcommands of `mlnc`, one module each.

pub mod alchemy_args;
pub mod check;
pub mod classify;
pub mod eval;
pub mod eval_plot;
pub mod eval_png;
pub mod eval_real;
pub mod infer;
pub mod infer_report;
pub mod label;
pub mod learnstruct;
pub mod learnwts;
pub mod numbers;
pub mod output;
pub mod perceive;
pub mod progress;
pub mod record;
pub mod report;
