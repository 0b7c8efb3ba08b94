//! Integration tests of mln-runtime: grounding, the samplers against exact enumeration, the code `mln!` generates.
//!
//! One test binary per package (each `tests/*.rs` would be its own crate and its own link):
//! one module per former file. Run one module with `cargo test --test runtime MODULE::`.

mod common;
mod compiled_equivalence;
mod compiled_meals;
mod compiled_oracle;
mod field_data;
mod grounding;
mod macro_tutorial;
mod macro_ui;
mod relearn;
mod sampler_oracle;
mod samplers;
mod structure;
