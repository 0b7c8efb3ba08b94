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
        /// Those factors (network factor ids), for naming their formulas.
        factors: Vec<usize>,
    },
    /// Exact enumeration was asked for a network that is too large.
    #[error(
        "exact inference needs {} states for {atoms} unknown atoms (at most {limit}); use --gibbs or --mcsat",
        state_text(*states, *log2_states)
    )]
    TooLargeForExact {
        /// Number of states (`u64::MAX` when there are more).
        states: u64,
        /// Base-2 logarithm of the number of states, exact even past `u64`.
        log2_states: f64,
        /// Unknown atoms (free atoms and atoms in blocks).
        atoms: usize,
        /// The limit.
        limit: u64,
    },
    /// No state has positive probability.
    #[error("no state satisfies the hard formulas")]
    NoModel,
}

/// A state count as a person reads it: the number itself, or `about 2^N (more than 2^64)`
/// when it does not fit in `u64`.
fn state_text(states: u64, log2: f64) -> String {
    if states == u64::MAX && log2 >= 64.0 {
        format!("about 2^{:.0} (more than 2^64)", log2)
    } else {
        states.to_string()
    }
}
