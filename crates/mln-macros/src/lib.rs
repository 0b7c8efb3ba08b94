//! The `mln!` proc macro (not yet implemented: its issue builds it on the language crate and the
//! runtime). This crate is a thin shell; the code generation will live in a plain library module
//! that unit tests can call.
