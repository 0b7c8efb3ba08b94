//! Code generation: a checked [`Model`] to the tokens of its module.
//!
//! Per formula and per position of a query predicate in it, three specialised functions:
//! `__join_F_K` enumerates the formula's groundings that contain a given atom at that position
//! (binding the rest of the variables through join indexes over the evidence of closed-world
//! "guard" atoms, or over a domain), `__dyn_F_K` says whether a grounding touches another
//! unknown atom, and `__eval_F_K` evaluates the formula with the atom set to `v`, connectives
//! compiled to Rust operators. Preparing inference runs the joins once per unknown atom:
//! groundings whose other atoms are all evidence fold into the atom's constant log-odds, the
//! others are cached (their loop variables only), so a Gibbs update walks its cache and
//! evaluates straight-line code.

use crate::names::{self, Namespace};
use mln_syntax::{Formula, FormulaDef, Model, Term, VarId, Weight};
use proc_macro2::{Ident, Span, TokenStream};
use quote::{format_ident, quote};
use std::collections::BTreeSet;

mod api;
mod clusters;
mod families;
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
pub use naming::*;
use plan::*;

pub struct Gen<'m> {
    _model: std::marker::PhantomData<&'m Model>,
    pub doms: Vec<DomInfo>,
    pub preds: Vec<PredInfo>,
    forms: Vec<Form>,
    plans: Vec<Plan>,
    indexes: BTreeSet<(usize, Vec<usize>)>,
}

impl<'m> Gen<'m> {
    /// Resolves names and plans every formula; `Err` lists every naming problem.
    pub fn new(model: &'m Model, query: &[String]) -> Result<Self, Vec<String>> {
        let mut errors = Vec::new();
        let mut types = Namespace::with_reserved(RESERVED_TYPES);
        let mut ev_methods = Namespace::with_reserved(RESERVED_EVIDENCE);
        let mut accessors = Namespace::with_reserved(RESERVED_RESULT);
        let pred_camels: Vec<String> = model
            .predicates()
            .iter()
            .map(|p| names::camel(&p.name))
            .collect();
        let mut doms = Vec::new();
        for d in model.domains() {
            let camel = names::camel(d.name());
            types.claim(&camel, &format!("domain `{}`", d.name()));
            let is_enum = !d.is_empty();
            let ctor = names::snake(d.name());
            let mut variants = Vec::new();
            if is_enum {
                let mut vs = Namespace::default();
                for c in d.constants() {
                    let v = names::variant(c);
                    vs.claim(&v, &format!("constant `{c}` of domain `{}`", d.name()));
                    variants.push(ident(&v));
                }
                errors.extend(vs.errors);
            } else {
                ev_methods.claim(&ctor, &format!("the constructor of domain `{}`", d.name()));
            }
            doms.push(DomInfo {
                name: d.name().to_string(),
                ty: ident(&camel),
                ctor: ident(&ctor),
                is_enum,
                consts: d.constants().to_vec(),
                variants,
            });
        }
        let mut preds = Vec::new();
        for (i, p) in model.predicates().iter().enumerate() {
            let mut camel = pred_camels[i].clone();
            if doms.iter().any(|d| d.ty == camel.as_str()) {
                camel.push_str("Atom");
            }
            types.claim(&camel, &format!("predicate `{}`", p.name));
            let acc = names::snake(&p.name);
            accessors.claim(&acc, &format!("the accessor of predicate `{}`", p.name));
            preds.push(PredInfo {
                name: p.name.clone(),
                ty: ident(&camel),
                acc: ident(&acc),
                args: p.args.iter().map(|d| d.index()).collect(),
                block: p.block,
                query: query.iter().any(|q| q == &p.name),
            });
        }
        errors.extend(types.errors);
        errors.extend(ev_methods.errors);
        errors.extend(accessors.errors);
        if !errors.is_empty() {
            return Err(errors);
        }
        // Group formulas that differ only in their constants and weights into families.
        let mut groups: Vec<Group> = Vec::new();
        let mut by_key: std::collections::HashMap<String, usize> = Default::default();
        for (fi, def) in model.formulas.iter().enumerate() {
            let kind = match def.weight {
                Weight::Hard => Kind::HardTrue,
                Weight::Unspecified => continue,
                Weight::Soft(w) if w == 0.0 || w.is_nan() => continue,
                Weight::Soft(w) if w == f64::INFINITY => Kind::HardTrue,
                Weight::Soft(w) if w == f64::NEG_INFINITY => Kind::HardFalse,
                Weight::Soft(w) => Kind::Soft(w),
            };
            let (abstracted, consts) = abstract_constants(def);
            let tag = match kind {
                Kind::Soft(_) | Kind::SoftTable => 0,
                Kind::HardTrue => 1,
                Kind::HardFalse => 2,
            };
            let key = format!(
                "{tag}|{:?}|{:?}",
                abstracted.formula,
                abstracted
                    .variables
                    .iter()
                    .map(|v| (v.domain, v.quantified))
                    .collect::<Vec<_>>()
            );
            let w = match kind {
                Kind::Soft(w) => w,
                _ => 0.0,
            };
            match by_key.get(&key) {
                Some(&gi) => {
                    groups[gi].2.push(consts);
                    groups[gi].3.push(w);
                    groups[gi].4.push(fi);
                }
                None => {
                    by_key.insert(key, groups.len());
                    groups.push((kind, abstracted, vec![consts], vec![w], vec![fi]));
                }
            }
        }
        let mut forms = Vec::new();
        for (kind, abstracted, consts, weights, members) in groups {
            let (def, kind, members) = if members.len() == 1 {
                (model.formulas[members[0]].clone(), kind, None)
            } else {
                let n = model.formulas[members[0]].variables.len() as u32;
                let slots = consts[0].len() as u32;
                let mut def = abstracted;
                let member = VarId(n + slots);
                def.variables.push(mln_syntax::Variable {
                    name: "member".into(),
                    domain: mln_syntax::DomainId(0),
                    per_constant: false,
                    quantified: false,
                });
                let kind = if matches!(kind, Kind::Soft(_)) {
                    Kind::SoftTable
                } else {
                    kind
                };
                (
                    def,
                    kind,
                    Some(Members {
                        consts,
                        weights,
                        pseudo: (n..n + slots).map(VarId).collect(),
                        member,
                    }),
                )
            };
            let mut occs = Vec::new();
            collect_occs(&def.formula, false, &mut occs);
            forms.push(Form {
                def,
                kind,
                occs,
                members,
            });
        }
        let mut g = Gen {
            _model: std::marker::PhantomData,
            doms,
            preds,
            forms,
            plans: Vec::new(),
            indexes: BTreeSet::new(),
        };
        g.plan_all();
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

fn var_ident(v: VarId) -> Ident {
    format_ident!("x{}", v.0)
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
