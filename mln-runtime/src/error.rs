//! Errors of inference.

use crate::network::NetworkError;

/// Why inference could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InferenceError {
    /// The network could not be built.
    #[error(transparent)]
    Network(#[from] NetworkError),
    /// Local search found no state satisfying every hard factor.
    #[error(
        "found no state satisfying the hard formulas ({violated} still violated after {flips} flips)"
    )]
    HardUnsatisfiable {
        /// Flips made.
        flips: u64,
        /// Hard factors still violated.
        violated: usize,
    },
    /// Exact enumeration was asked for a network that is too large.
    #[error("exact inference needs {states} states (at most {limit}); use --gibbs or --mcsat")]
    TooLargeForExact {
        /// Number of states (saturated).
        states: u64,
        /// The limit.
        limit: u64,
    },
    /// No state has positive probability.
    #[error("no state satisfies the hard formulas")]
    NoModel,
}
