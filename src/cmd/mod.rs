//! The subcommands of `mlnc`, one module each.

pub mod check;
pub mod infer;
pub mod perceive;
