//! Run-time support for the code that [`mln!`](crate::mln) generates: what is not specific to
//! one model lives here, once.
//!
//! The generated module of a model holds its types (domains, predicate structs), its weights as
//! constants and one specialised delta function per formula and predicate position. Everything
//! else it borrows from here and from the rest of the runtime: the evidence store
//! ([`EvidenceStore`]), the typed block distribution ([`Distribution`]), the join indexes
//! ([`Csr`]), the single-site and block draws ([`draw_logistic`], [`draw_block`]), the chain,
//! [`Sampler`] and inference entry points behind [`CompiledSampler`], and the shared chain
//! schedule ([`crate::run_chains`]) with its [`crate::Rng`].
//!
//! Its parts, each re-exported here (`mln_runtime::compiled::X`): `api` (the traits of the
//! generated types, [`Distribution`], [`Schema`]), `evidence` ([`EvidenceStore`], the dense
//! evidence arrays and blocks of `__prepare`, [`PrepareError`]), `index` (dense indices,
//! [`Csr`] join indexes), `draw` (single-atom and block draws), `tables` ([`Thresholds`],
//! [`LinearPacker`], [`PairTables`]), `clusters` ([`hard_clusters`], [`resample_cluster`]) and
//! `sampler` ([`CompiledSampler`], the trait the generated `__Ground` implements; [`Sampler`],
//! [`marginals`], [`map_state`]).

mod api;
mod clusters;
mod draw;
mod evidence;
mod index;
mod sampler;
mod tables;

pub use api::*;
pub use clusters::*;
pub use draw::*;
pub use evidence::*;
pub use index::*;
pub use sampler::*;
pub use tables::*;
