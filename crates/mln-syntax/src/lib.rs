//! The MLN language: parser, AST, checker and clausal form for Alchemy syntax and the pracmln
//! dialect. The one implementation shared by the runtime, the learners, the CLI and `mln!`.
//!
//! Architecture invariant: this crate knows nothing of sampling or code generation
//! (no rand, no syn, no quote).
