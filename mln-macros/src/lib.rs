//! The `mln!` proc macro: a Markov logic network, compiled into typed, specialised Rust.
//!
//! This crate is the thin proc-macro shell; use the macro through `mln_runtime::mln!` (the
//! runtime re-exports it, and the generated code calls into the runtime). The front end is
//! `mln_syntax` (the one parser of the language); the code generation is a plain
//! code over `proc_macro2` tokens, callable from unit tests.
//!
//! # Tutorial
//!
//! A model file, `models/smoking.mln` in the crate that uses it:
//!
//! ```text
//! Friends(person, person)
//! Smokes(person)
//! Cancer(person)
//! 0.65 Smokes(x) => Cancer(x)
//! 1.52 Friends(x, y) => (Smokes(x) <=> Smokes(y))
//! ```
//!
//! The macro turns it into a module with one type per domain and per predicate, an `Evidence`
//! builder, a `Model` whose weights are constants of the generated code, and result types with
//! one accessor per predicate:
//!
//! ```ignore
//! // (Run as the integration test `mln-runtime/tests/macro_tutorial.rs`.)
//! mln_runtime::mln!(pub mod smoking {
//!     Friends(person, person)
//!     Smokes(person)
//!     Cancer(person)
//!     0.65 Smokes(x) => Cancer(x)
//!     1.52 Friends(x, y) => (Smokes(x) <=> Smokes(y))
//! }, query = [Smokes, Cancer]);
//! // With a file instead: mln_runtime::mln!(pub mod smoking = "models/smoking.mln",
//! //                                        query = [Smokes, Cancer]);
//!
//! let mut ev = smoking::Evidence::new();
//! let anna = ev.person("Anna"); // `person` is an open domain: constants come with evidence
//! let bob = ev.person("Bob");
//! ev.assert(smoking::Friends(anna, bob));
//! ev.assert(smoking::Friends(bob, anna));
//! ev.assert(smoking::Smokes(anna));
//! let model = smoking::Model::new();
//! let cfg = mln_runtime::GibbsConfig { samples: 5_000, seed: 7, ..Default::default() };
//! let m = model.gibbs(&ev, &cfg);
//! assert!(m.cancer(anna) > m.cancer(bob)); // Anna smokes; Bob only has a smoking friend
//! assert_eq!(m.smokes(anna), 1.0); // evidence stays evidence
//! let world = model.map(&ev);
//! assert!(world.smokes(bob)); // friends agree in the most probable world
//! ```
//!
//! # Forms
//!
//! - `mln!(pub mod name = "path.mln", query = [..])`: a file, relative to the calling crate's
//!   `CARGO_MANIFEST_DIR`; editing it rebuilds the crate.
//! - `mln!(mod name = out_dir "path.mln", query = [..])`: a file that the crate's build script
//!   wrote into `OUT_DIR`.
//! - `mln!(mod name { .. model text .. }, query = [..])`: the model inline (it must consist of
//!   Rust tokens: no `'` quotes).
//!
//! `query` names the open-world predicates (Alchemy's `-q`): their atoms are unknown unless
//! the evidence gives them. Every other predicate is closed world (not given = false).
//!
//! # What is generated
//!
//! - A domain with constants in the model becomes an `enum` (CamelCase variants, `Display` and
//!   `FromStr` with the model's spelling); any other domain a `Copy` newtype made by
//!   `Evidence::<domain>(name)`.
//! - A predicate becomes a tuple struct of its argument types (`Friends(Person, Person)`); when
//!   its CamelCase name is a domain's, it takes the suffix `Atom` (`ObjectAtom`).
//! - `Marginals::<predicate>(args) -> f64`, or `-> Distribution<T>` for a predicate with a `!`
//!   argument (`.prob(v)`, `.argmax()`, `.iter()`); `World::<predicate>(args) -> bool` or `T`;
//!   both also by names (`by_name("object", &["c1", "Fork"])`).
//! - Per formula and per position of a query predicate in it, straight-line code that
//!   enumerates the groundings holding an atom there (joining through indexes of the evidence)
//!   and evaluates the formula with the atom true and false; `!` blocks are sampled as blocks.
//!   The chain schedule, RNG and configuration are the runtime's.
//!
//! Errors in the model (syntax, types), unknown `query` names and name clashes are compile
//! errors at the macro call, with `file:line:column` and the offending line.

mod codegen;
mod expand;
mod input;
mod names;
#[cfg(test)]
mod snapshots;
mod source;

use proc_macro::TokenStream;

/// Compiles a Markov logic network into a typed Rust module; see the crate documentation.
#[proc_macro]
pub fn mln(input: TokenStream) -> TokenStream {
    expand::expand_here(input.into()).into()
}
