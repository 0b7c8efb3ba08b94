//! Integration tests of the `mlnc` package: the CLI end to end, the shared examples and
//! ARCHITECTURE.md.
//!
//! One test binary per package (each `tests/*.rs` would be its own crate and its own link):
//! one module per former file. Run one module with `cargo test --test mlnc MODULE::`.

mod architecture;
mod classify_cli;
mod cli_check;
mod common;
mod data_domains_cli;
mod eval_cli;
mod hostile_cli;
mod infer_cli;
mod learnstruct_cli;
mod learnwts_cli;
mod mln_examples;
mod options_cli;
mod output_atomic;
mod perceive_cli;
mod real_cli;
mod streams_cli;
