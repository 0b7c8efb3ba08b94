//! Integration tests of mln-syntax: the language, the printer's round trip, the parsers fuzzed.
//!
//! One test binary per package (each `tests/*.rs` would be its own crate and its own link):
//! one module per former file. Run one module with `cargo test --test syntax MODULE::`.

mod fuzz;
mod language;
mod round_trip;
