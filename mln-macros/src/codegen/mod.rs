//! Code generation: a checked [`Model`] to the tokens of its module.
//!
//! Analysis first, with no tokens: [`naming`] gives every domain, constant and predicate its
//! Rust name, [`families`] compiles formulas that differ only in constants once over a table,
//! [`plan`] plans, per formula and per position of a query predicate in it, how a grounding
//! holding an atom there binds its variables (join indexes over the evidence of closed-world
//! "guard" atoms, or domain loops), and [`slots`] derives what each predicate's records hold.
//! [`idents`] names every generated item once.
//!
//! Then emission, one module per part of the generated code: [`api`] (schema, domain and atom
//! types, `Evidence`), [`join`] (six functions per plan: `__join_P` enumerates the groundings
//! that hold a given atom, `__dyn_P` says whether one touches another unknown atom, `__links_P`
//! lists those atoms, `__alias_P` whether it holds the atom twice, `__eval_P` / `__evaln_P`
//! evaluate the formula with the atom set to `v`, connectives compiled to Rust operators),
//! [`prepare`] (`__prepare`: evidence arrays, indexes, the joins run once per unknown atom,
//! groundings whose other atoms are all evidence folded into the atom's constant log-odds, the
//! others cached), [`tables`] (the caches packed into per-atom records, linear neighbours,
//! threshold and pair tables, in sweep order), [`clusters`] (hard clusters), [`kernels`] (the
//! per-predicate counts, log-odds and draw of one atom), [`sweep`] (the sweep, ICM, the MAP
//! start and the tally, which `__Ground` offers the runtime's chain and `Sampler` through
//! `mln_runtime::compiled::CompiledSampler`; `Model`) and [`results`] (`Marginals`, `World`).

use crate::names::{self, Namespace};
use mln_syntax::eval::value_when_false;
use mln_syntax::visit::{self, Visitor};
use mln_syntax::{Atom, Formula, FormulaDef, Model, PredicateId, Term, VarId, Weight};
use proc_macro2::{Ident, Span, TokenStream};
use quote::quote;
use std::collections::BTreeSet;

mod api;
mod clusters;
mod families;
mod idents;
mod join;
mod kernels;
mod naming;
mod plan;
mod prepare;
mod results;
mod slots;
mod sweep;
mod tables;

use families::*;
use idents::*;
pub use naming::*;
use plan::*;

/// The generator of one model: its names, compiled formulas and plans, and the generated
/// identifiers.
pub struct Gen<'m> {
    /// The model the plans were made from (borrowed for the generator's life).
    _model: std::marker::PhantomData<&'m Model>,
    /// The domains, in model order.
    doms: Vec<DomInfo>,
    /// The predicates, in model order.
    preds: Vec<PredInfo>,
    /// The compiled formulas (families counted once), in order of first appearance.
    forms: Vec<Form>,
    /// One plan per (formula, position of a query predicate in it).
    plans: Vec<Plan>,
    /// The join indexes the plans use: (predicate, bound argument positions).
    indexes: BTreeSet<(usize, Vec<usize>)>,
    /// Every generated name, built once.
    ids: Idents,
}

impl<'m> Gen<'m> {
    /// Resolves names and plans every formula; `Err` lists every naming problem.
    pub fn new(model: &'m Model, query: &[String]) -> Result<Self, Vec<String>> {
        let (doms, preds) = naming::resolve(model, query)?;
        let forms = families::forms(model);
        let mut g = Gen {
            _model: std::marker::PhantomData,
            doms,
            preds,
            forms,
            plans: Vec::new(),
            indexes: BTreeSet::new(),
            ids: Idents::new(0, 0, 0, 0),
        };
        g.plan_all();
        g.ids = Idents::new(g.preds.len(), g.plans.len(), g.forms.len(), g.indexes.len());
        Ok(g)
    }

    /// The whole module body.
    pub fn module(&self, source_text: &str, tracked: &[std::path::PathBuf]) -> TokenStream {
        let types = self.types();
        let evidence = self.evidence();
        let schema = self.schema();
        let ground = self.ground();
        let kernels = self.kernels();
        let inference = self.inference();
        let results = self.results();
        let track = tracked.iter().map(|p| {
            let s = p.to_string_lossy().into_owned();
            quote! { const _: &[u8] = include_bytes!(#s); }
        });
        quote! {
            #![allow(dead_code, unused_variables, unused_mut, unused_parens, non_snake_case,
                     clippy::all, clippy::pedantic, clippy::nursery)]
            use ::mln_runtime::compiled as __rt;
            pub use ::mln_runtime::GibbsConfig;
            pub use ::mln_runtime::compiled::Distribution;
            #(#track)*
            /// The model's `.mln` text, as compiled.
            pub const SOURCE: &str = #source_text;
            #schema
            #types
            #evidence
            #ground
            #kernels
            #inference
            #results
        }
    }
}

fn ident(s: &str) -> Ident {
    Ident::new(s, Span::call_site())
}

fn term_expr(t: &Term) -> TokenStream {
    match t {
        Term::Var(v) => {
            let n = var_ident(*v);
            quote! { #n }
        }
        Term::Const { id, .. } => {
            let c = id.0;
            quote! { #c }
        }
    }
}

/// `args == a` (the target atom's arguments), as an expression.
fn same_as_target(args: &[Term]) -> TokenStream {
    let conds = args.iter().enumerate().map(|(i, t)| {
        let e = term_expr(t);
        quote! { (#e) == a[#i] }
    });
    quote! { (true #(&& #conds)*) }
}
