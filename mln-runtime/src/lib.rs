//! Grounding, inference and learning for Markov Logic Networks.
//!
//! Builds on [`mln_syntax`] for the language. The engine works on a [`GroundNetwork`]: flat
//! arrays of factors, clauses and literals over the unknown ground atoms, with per-atom
//! occurrence lists and `!` blocks. On it run [`exact()`] enumeration (the oracle), [`gibbs()`]
//! sampling, [`mc_sat`] and [`max_walk_sat`], all seeded through [`Rng`] and scheduled by
//! [`run_chains`], which the code that `mln!` generates shares.
//!
//! ```
//! use mln_runtime::{GibbsConfig, Lit, NetworkBuilder, exact, gibbs};
//! let mut b = NetworkBuilder::new();
//! let smokes = b.add_atom();
//! let cancer = b.add_atom();
//! b.add_clause(1.5, &[Lit::neg(smokes), Lit::pos(cancer)], 0); // Smokes => Cancer
//! b.add_clause(0.5, &[Lit::pos(smokes)], 1);
//! let net = b.build().unwrap();
//! let oracle = exact(&net, 1 << 20).unwrap().marginals;
//! let est = gibbs(&net, &GibbsConfig { samples: 20_000, seed: 7, ..Default::default() }).unwrap();
//! assert!((oracle.probs[1] - est.probs[1]).abs() < 0.02);
//! ```

pub use mln_syntax as syntax;

pub mod chains;
pub mod compiled;
pub mod data_files;
pub mod error;
pub mod eval;
pub mod exact;
pub mod gibbs;
pub mod ground;
mod hash;
pub mod infer;
pub mod learn;
pub mod maxwalksat;
pub mod mcsat;
pub mod network;
pub mod odometer;
pub mod relearn;
pub mod rng;
mod search;
pub mod state;
pub mod structure;

pub use chains::{
    Chain, ChainSource, GibbsConfig, Marginals, Progress, run_chains, run_chains_owned,
};
pub use error::InferenceError;
pub use exact::{DEFAULT_EXACT_LIMIT, ExactResult, exact};
pub use gibbs::{GibbsChain, gibbs, gibbs_with_progress};
pub use ground::{GroundError, GroundOptions, Grounding, ground};
pub use infer::{InferError, Method, WorldResult, infer_world};
pub use learn::{
    FormulaHandle, LearnConfig, LearnError, Learner, Method as LearnMethod, Prior, learn_weights,
};
pub use maxwalksat::{MapState, MaxWalkSatConfig, max_walk_sat};
pub use mcsat::{McSatConfig, SampleSatConfig, mc_sat, mc_sat_with_progress};
pub use network::{AtomId, GroundNetwork, Lit, NetworkBuilder, NetworkError};
pub use rng::Rng;
pub use state::State;

/// Compiles a `.mln` model into a typed Rust module (see [`compiled`] for its run-time support).
///
#[doc = include_str!("mln_tutorial.md")]
pub use mln_macros::mln;

// The README's code blocks (the `mln!` example) compile and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../../README.md")]
struct ReadmeDoctests;
