//! The `mln!` proc macro: a Markov logic network, compiled into typed, specialised Rust.
//!
//! This crate is the thin proc-macro shell; use the macro through `mln_runtime::mln!` (the
//! runtime re-exports it, and the generated code calls into the runtime). Its documentation
//! there is the tutorial (forms, what is generated, errors), and its example runs as a doctest
//! of mln-runtime (a proc-macro crate's doctests cannot call its own macro). The front end is
//! `mln_syntax` (the one parser of the language); the code generation is a plain
//! code over `proc_macro2` tokens, callable from unit tests.

mod codegen;
mod expand;
mod input;
mod names;
#[cfg(test)]
mod snapshots;
mod source;

use proc_macro::TokenStream;

/// Compiles a Markov logic network into a typed Rust module; the tutorial is the
/// documentation of its re-export, `mln_runtime::mln!`.
#[proc_macro]
pub fn mln(input: TokenStream) -> TokenStream {
    expand::expand_here(input.into()).into()
}
