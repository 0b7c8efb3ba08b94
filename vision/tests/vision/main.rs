//! Integration tests of vision: bad input, the shared captures, RANSAC on synthetic clouds, segmentation scores, listings.
//!
//! One test binary per package (each `tests/*.rs` would be its own crate and its own link):
//! one module per former file. Run one module with `cargo test --test vision MODULE::`.

mod bad_input;
mod captures;
mod common;
mod pcd_fuzz;
mod ransac_synthetic;
mod segmentation_score;
mod sequence_listing;
mod stacks;
