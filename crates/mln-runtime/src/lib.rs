//! Grounding, inference and learning for Markov Logic Networks.
//!
//! Builds on [`mln_syntax`] for the language. Inference and learning arrive with their issues.

pub use mln_syntax as syntax;
