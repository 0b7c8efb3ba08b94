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

pub struct DomInfo {
    pub name: String,
    pub ty: Ident,
    pub ctor: Ident,
    pub is_enum: bool,
    pub consts: Vec<String>,
    pub variants: Vec<Ident>,
}

pub struct PredInfo {
    pub name: String,
    pub ty: Ident,
    pub acc: Ident,
    pub args: Vec<usize>,
    pub block: Option<usize>,
    pub query: bool,
}

#[derive(Clone, Copy, PartialEq)]
enum Kind {
    Soft(f64),
    /// Must be true.
    HardTrue,
    /// Must be false (a `-inf` weight).
    HardFalse,
    /// Soft, one weight per member of a formula family (`__W{f}[member]`).
    SoftTable,
}

/// An atom occurrence in a formula, in pre-order.
struct Occ {
    pred: usize,
    args: Vec<Term>,
    /// Inside `EXIST`/`FORALL`.
    quantified: bool,
}

struct Form {
    def: FormulaDef,
    kind: Kind,
    occs: Vec<Occ>,
    /// A family of formulas that differ only in constants (and weights): compiled once, the
    /// constants read from a table per member.
    members: Option<Members>,
}

/// A family being collected: kind, abstracted formula, members' constants, weights, indices.
type Group = (Kind, FormulaDef, Vec<Vec<u32>>, Vec<f64>, Vec<usize>);

/// The members of a formula family.
struct Members {
    /// Each member's constants, one per constant slot (in order of appearance).
    consts: Vec<Vec<u32>>,
    /// Each member's weight (soft families).
    weights: Vec<f64>,
    /// The variables standing for the constant slots.
    pseudo: Vec<VarId>,
    /// The variable holding the member index.
    member: VarId,
}

/// How one variable of a grounding gets its value, in order.
enum Step {
    /// Loop over the true atoms of guard `occ` matching the bound arguments.
    Index {
        occ: usize,
        pred: usize,
        bound: Vec<usize>,
        /// (argument position, variable) of the arguments the index yields.
        yields: Vec<(usize, VarId)>,
    },
    /// Skip unless guard `occ` (all arguments bound) is true.
    Check { occ: usize },
    /// Loop over a domain.
    Domain { var: VarId, dom: usize },
    /// Loop over the members of a formula family.
    Member { var: VarId },
}

struct Plan {
    f: usize,
    k: usize,
    pred: usize,
    steps: Vec<Step>,
    guards: Vec<usize>,
    /// Variables bound by steps, in order: a cached grounding stores their values.
    loop_vars: Vec<VarId>,
    /// Some grounding can touch another unknown atom (otherwise every grounding folds into
    /// the atom's constants and the plan has no code in the sampler).
    dynamic: bool,
}

pub struct Gen<'m> {
    _model: std::marker::PhantomData<&'m Model>,
    pub doms: Vec<DomInfo>,
    pub preds: Vec<PredInfo>,
    forms: Vec<Form>,
    plans: Vec<Plan>,
    indexes: BTreeSet<(usize, Vec<usize>)>,
}

/// Names the generated module itself uses.
const RESERVED_TYPES: &[(&str, &str)] = &[
    ("Evidence", "the generated `Evidence` type"),
    ("Model", "the generated `Model` type"),
    ("Marginals", "the generated `Marginals` type"),
    ("World", "the generated `World` type"),
    ("Sampler", "the generated `Sampler` type"),
    ("Distribution", "the re-exported `Distribution` type"),
    ("GibbsConfig", "the re-exported `GibbsConfig` type"),
    ("SOURCE", "the generated `SOURCE` constant"),
    ("SCHEMA", "the generated `SCHEMA` constant"),
];
const RESERVED_EVIDENCE: &[(&str, &str)] = &[
    ("new", "`Evidence::new`"),
    ("assert", "`Evidence::assert`"),
    ("deny", "`Evidence::deny`"),
    ("try_assert", "`Evidence::try_assert`"),
    ("try_deny", "`Evidence::try_deny`"),
    ("from_database", "`Evidence::from_database`"),
    ("to_database", "`Evidence::to_database`"),
    ("store", "`Evidence::store`"),
];
const RESERVED_RESULT: &[(&str, &str)] = &[
    ("by_name", "`Marginals::by_name`"),
    ("raw", "`Marginals::raw`"),
];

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

    fn plan_all(&mut self) {
        for f in 0..self.forms.len() {
            for k in 0..self.forms[f].occs.len() {
                let pred = self.forms[f].occs[k].pred;
                if !self.preds[pred].query {
                    continue;
                }
                let plan = self.plan(f, k);
                for s in &plan.steps {
                    if let Step::Index { pred, bound, .. } = s {
                        self.indexes.insert((*pred, bound.clone()));
                    }
                }
                self.plans.push(plan);
            }
        }
    }

    fn plan(&self, f: usize, k: usize) -> Plan {
        let form = &self.forms[f];
        let def = &form.def;
        let target = &form.occs[k];
        let mut bound: Vec<VarId> = Vec::new();
        let mut steps = Vec::new();
        let mut loop_vars = Vec::new();
        if let Some(m) = &form.members {
            steps.push(Step::Member { var: m.member });
            loop_vars.push(m.member);
            bound.push(m.member);
            bound.extend(m.pseudo.iter().copied());
        }
        for t in &target.args {
            if let Term::Var(v) = t {
                if !def.variables[v.index()].quantified && !bound.contains(v) {
                    bound.push(*v);
                }
            }
        }
        let free = def.free_variables();
        let mut guards = Vec::new();
        // Guards: closed-world atoms outside quantifiers whose falsity fixes the formula.
        let candidates: Vec<usize> = (0..form.occs.len())
            .filter(|&j| {
                let o = &form.occs[j];
                !o.quantified
                    && !self.preds[o.pred].query
                    && fixed_when_false(&def.formula, j, &mut 0).is_some()
            })
            .collect();
        let is_bound = |t: &Term, bound: &[VarId]| match t {
            Term::Const { .. } => true,
            Term::Var(v) => bound.contains(v),
        };
        loop {
            // Guards with every argument bound: checks.
            for &j in &candidates {
                if !guards.contains(&j) && form.occs[j].args.iter().all(|t| is_bound(t, &bound)) {
                    guards.push(j);
                    steps.push(Step::Check { occ: j });
                }
            }
            let missing: Vec<VarId> = free
                .iter()
                .copied()
                .filter(|v| !bound.contains(v))
                .collect();
            let Some(&first) = missing.first() else {
                break;
            };
            // The guard with the most bound arguments that binds a missing variable.
            let best = candidates
                .iter()
                .copied()
                .filter(|j| !guards.contains(j))
                .filter(|&j| {
                    form.occs[j]
                        .args
                        .iter()
                        .any(|t| matches!(t, Term::Var(v) if !bound.contains(v)))
                })
                .max_by_key(|&j| {
                    form.occs[j]
                        .args
                        .iter()
                        .filter(|t| is_bound(t, &bound))
                        .count()
                });
            match best {
                Some(j) => {
                    let o = &form.occs[j];
                    let mut b = Vec::new();
                    let mut yields = Vec::new();
                    for (i, t) in o.args.iter().enumerate() {
                        if is_bound(t, &bound) {
                            b.push(i);
                        } else if let Term::Var(v) = t {
                            yields.push((i, *v));
                        }
                    }
                    for &(_, v) in &yields {
                        if !bound.contains(&v) {
                            bound.push(v);
                            loop_vars.push(v);
                        }
                    }
                    guards.push(j);
                    steps.push(Step::Index {
                        occ: j,
                        pred: o.pred,
                        bound: b,
                        yields,
                    });
                }
                None => {
                    let dom = def.variables[first.index()].domain.index();
                    bound.push(first);
                    loop_vars.push(first);
                    steps.push(Step::Domain { var: first, dom });
                }
            }
        }
        let dynamic = form
            .occs
            .iter()
            .enumerate()
            .any(|(j, o)| j != k && !guards.contains(&j) && self.preds[o.pred].query);
        Plan {
            f,
            k,
            pred: target.pred,
            steps,
            guards,
            loop_vars,
            dynamic,
        }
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

    fn schema(&self) -> TokenStream {
        let doms = self.doms.iter().map(|d| {
            let name = &d.name;
            if d.is_enum {
                let cs = &d.consts;
                quote! { __rt::DomainSchema { name: #name, constants: Some(&[#(#cs),*]) } }
            } else {
                quote! { __rt::DomainSchema { name: #name, constants: None } }
            }
        });
        let preds = self.preds.iter().map(|p| {
            let name = &p.name;
            let args = &p.args;
            let block = match p.block {
                Some(b) => quote! { Some(#b) },
                None => quote! { None },
            };
            quote! { __rt::PredicateSchema { name: #name, args: &[#(#args),*], block: #block } }
        });
        quote! {
            /// Names of the model's domains and predicates (for evidence conversions).
            pub static SCHEMA: __rt::Schema = __rt::Schema {
                domains: &[#(#doms),*],
                predicates: &[#(#preds),*],
            };
        }
    }

    fn types(&self) -> TokenStream {
        let mut out = TokenStream::new();
        for (di, d) in self.doms.iter().enumerate() {
            let ty = &d.ty;
            let dname = &d.name;
            if d.is_enum {
                let vs = &d.variants;
                let cs = &d.consts;
                let nv = vs.len();
                let doc = format!(
                    "Domain `{}` of the model: its constants as an enum.",
                    d.name
                );
                out.extend(quote! {
                    #[doc = #doc]
                    #[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
                    pub enum #ty { #(#[doc = #cs] #vs),* }
                    impl #ty {
                        /// Every constant, in the model's order.
                        pub const ALL: [#ty; #nv] = [#(#ty::#vs),*];
                        /// The constant as the model spells it.
                        pub fn name(self) -> &'static str { match self { #(#ty::#vs => #cs),* } }
                    }
                    impl __rt::DomainValue for #ty {
                        #[inline(always)]
                        fn from_index(i: usize) -> Self { Self::ALL[i] }
                        #[inline(always)]
                        fn index(self) -> usize { self as usize }
                    }
                    impl __rt::EnumDomain for #ty {
                        const ALL: &'static [Self] = &Self::ALL;
                        fn name(self) -> &'static str { #ty::name(self) }
                    }
                    impl ::std::fmt::Display for #ty {
                        fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                            f.write_str(self.name())
                        }
                    }
                    impl ::std::str::FromStr for #ty {
                        type Err = __rt::UnknownConstant;
                        fn from_str(s: &str) -> Result<Self, Self::Err> {
                            match s {
                                #(#cs => Ok(#ty::#vs),)*
                                _ => Err(__rt::UnknownConstant { domain: #dname, text: s.to_string() }),
                            }
                        }
                    }
                });
                let _ = di;
            } else {
                let doc = format!(
                    "Domain `{}` of the model: a constant that arrived with the evidence (made by `Evidence::{}`).",
                    d.name, d.ctor
                );
                out.extend(quote! {
                    #[doc = #doc]
                    #[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
                    pub struct #ty(u32);
                    impl __rt::DomainValue for #ty {
                        #[inline(always)]
                        fn from_index(i: usize) -> Self { #ty(i as u32) }
                        #[inline(always)]
                        fn index(self) -> usize { self.0 as usize }
                    }
                });
            }
        }
        for (pi, p) in self.preds.iter().enumerate() {
            let ty = &p.ty;
            let arg_tys = p.args.iter().map(|&d| &self.doms[d].ty);
            let fields = (0..p.args.len()).map(syn::Index::from);
            let doc = format!(
                "An atom of predicate `{}({})`{}.",
                p.name,
                p.args
                    .iter()
                    .enumerate()
                    .map(|(i, &d)| format!(
                        "{}{}",
                        self.doms[d].name,
                        if p.block == Some(i) { "!" } else { "" }
                    ))
                    .collect::<Vec<_>>()
                    .join(", "),
                if p.query {
                    ", open world (a query predicate)"
                } else {
                    ", closed world"
                }
            );
            out.extend(quote! {
                #[doc = #doc]
                #[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
                pub struct #ty(#(pub #arg_tys),*);
                impl __rt::AtomOf<Evidence> for #ty {
                    fn record(self, ev: &mut Evidence, value: bool) -> Result<(), ::mln_runtime::syntax::EvidenceError> {
                        ev.store.set(#pi, &[#(__rt::DomainValue::index(self.#fields) as u32),*], value)
                    }
                }
            });
        }
        out
    }

    fn evidence(&self) -> TokenStream {
        let ctors = self.doms.iter().enumerate().filter(|(_, d)| !d.is_enum).map(|(i, d)| {
            let ctor = &d.ctor;
            let ty = &d.ty;
            let doc = format!("The `{}` constant called `name` (the same name gives the same value).", d.name);
            let name_fn = format_ident!("{}_name", d.ctor);
            let doc2 = format!("The name of a `{}` constant.", d.name);
            quote! {
                #[doc = #doc]
                pub fn #ctor(&mut self, name: &str) -> #ty { #ty(self.store.domains[#i].intern(name)) }
                #[doc = #doc2]
                pub fn #name_fn(&self, c: #ty) -> &str { self.store.domains[#i].name(c.0) }
            }
        });
        quote! {
            /// Evidence: the constants of the open domains and the atoms known true or false.
            /// Atoms of query predicates not given are unknown; of other predicates, false.
            #[derive(Clone, Debug)]
            pub struct Evidence {
                /// The model-independent store behind it.
                pub store: __rt::EvidenceStore,
            }
            impl Default for Evidence {
                fn default() -> Self { Self::new() }
            }
            impl Evidence {
                /// No constants, no atoms.
                pub fn new() -> Self { Evidence { store: __rt::EvidenceStore::new(&SCHEMA) } }
                #(#ctors)*
                /// Gives `atom` as true. Panics if it contradicts earlier evidence
                /// (see [`Evidence::try_assert`]).
                pub fn assert<A: __rt::AtomOf<Evidence>>(&mut self, atom: A) -> &mut Self {
                    if let Err(e) = atom.record(self, true) { panic!("evidence: {e}"); }
                    self
                }
                /// Gives `atom` as false. Panics if it contradicts earlier evidence.
                pub fn deny<A: __rt::AtomOf<Evidence>>(&mut self, atom: A) -> &mut Self {
                    if let Err(e) = atom.record(self, false) { panic!("evidence: {e}"); }
                    self
                }
                /// Gives `atom` as true, or says why it cannot be.
                pub fn try_assert<A: __rt::AtomOf<Evidence>>(&mut self, atom: A) -> Result<(), ::mln_runtime::syntax::EvidenceError> {
                    atom.record(self, true)
                }
                /// Gives `atom` as false, or says why it cannot be.
                pub fn try_deny<A: __rt::AtomOf<Evidence>>(&mut self, atom: A) -> Result<(), ::mln_runtime::syntax::EvidenceError> {
                    atom.record(self, false)
                }
                /// Evidence from a database of the same model parsed at run time (e.g. a `.db`
                /// file read with `mln_syntax::load_databases`).
                pub fn from_database(model: &::mln_runtime::syntax::Model, db: &::mln_runtime::syntax::Database) -> Result<Self, ::mln_runtime::syntax::EvidenceError> {
                    Ok(Evidence { store: __rt::EvidenceStore::from_database(&SCHEMA, model, db)? })
                }
                /// The evidence as a database of the same model parsed at run time (for the
                /// interpreted engine).
                pub fn to_database(&self, model: &::mln_runtime::syntax::Model) -> Result<::mln_runtime::syntax::Database, ::mln_runtime::syntax::EvidenceError> {
                    self.store.to_database(model)
                }
            }
        }
    }

    fn n_expr(&self, d: usize) -> TokenStream {
        quote! { g.n[#d] }
    }

    /// Fields of the prepared grounding and the chain state.
    fn ground(&self) -> TokenStream {
        let mut fields = TokenStream::new();
        let mut st_fields = TokenStream::new();
        let mut st_init = TokenStream::new();
        let mut st_from_ev = TokenStream::new();
        let mut prep = TokenStream::new();
        let mut prep_fill = TokenStream::new();
        let mut total = quote! { 0usize };
        for (pi, p) in self.preds.iter().enumerate() {
            let a = p.args.len();
            let dims = format_ident!("dims_{}", pi);
            let ev = format_ident!("ev_{}", pi);
            let name = &p.name;
            let dim_exprs = p.args.iter().map(|&d| self.n_expr(d));
            let open = p.query;
            fields.extend(quote! { #dims: [usize; #a], #ev: Vec<u8>, });
            prep.extend(quote! {
                let #dims: [usize; #a] = [#(#dim_exprs),*];
                let mut #ev = __rt::evidence_array(#name, &ev.store.facts[#pi], &#dims, #open)?;
            });
            if !p.query
                && p.block.is_some()
                && self
                    .forms
                    .iter()
                    .any(|f| f.occs.iter().any(|o| o.pred == pi))
            {
                prep.extend(quote! { ev.store.check_closed_blocks(#pi)?; });
            }
            let fill_ev = quote! { #ev, #dims, };
            prep_fill.extend(fill_ev);
            if p.query {
                let unk = format_ident!("unk_{}", pi);
                let uarg = format_ident!("uarg_{}", pi);
                let base = format_ident!("base_{}", pi);
                let hc = format_ident!("hc_{}", pi);
                let pos = format_ident!("pos_{}", pi);
                let off = format_ident!("off_{}", pi);
                let st = format_ident!("s_{}", pi);
                fields.extend(quote! {
                    #unk: Vec<u32>, #uarg: Vec<[u32; #a]>, #base: Vec<f64>, #hc: Vec<u8>,
                    #pos: Vec<u32>, #off: usize,
                });
                st_fields.extend(quote! { #st: Vec<u8>, });
                st_from_ev.extend(quote! { #st: g.#ev.clone(), });
                if let Some(b) = p.block {
                    let blk = format_ident!("blk_{}", pi);
                    let bt = format_ident!("bt_{}", pi);
                    fields.extend(quote! { #blk: Vec<(u32, u32)>, });
                    st_fields.extend(quote! { #bt: Vec<u32>, });
                    st_from_ev.extend(quote! { #bt: Vec::new(), });
                    st_init.extend(quote! {
                        let mut #bt = Vec::with_capacity(g.#blk.len());
                        for &(s, l) in &g.#blk {
                            for k in s..s + l {
                                #st[g.#unk[k as usize] as usize] = 0;
                            }
                            let j = s + rng.below(l);
                            #st[g.#unk[j as usize] as usize] = 1;
                            #bt.push(j);
                        }
                    });
                    prep.extend(quote! {
                        let __runs = __rt::resolve_blocks(#name, &mut #ev, &#dims, #b)?;
                        let mut #unk: Vec<u32> = Vec::new();
                        let mut #blk: Vec<(u32, u32)> = Vec::new();
                        for r in __runs {
                            #blk.push((#unk.len() as u32, r.len() as u32));
                            #unk.extend(r);
                        }
                    });
                    let bof = format_ident!("bof_{}", pi);
                    fields.extend(quote! { #bof: Vec<u32>, });
                    prep.extend(quote! {
                        // The block of each unknown atom.
                        let #bof: Vec<u32> = #blk.iter().enumerate()
                            .flat_map(|(b, &(_, l))| ::std::iter::repeat_n(b as u32, l as usize)).collect();
                    });
                    prep_fill.extend(quote! { #blk, #bof, });
                } else {
                    st_init.extend(quote! {
                        for &a in &g.#unk {
                            #st[a as usize] = (rng.next_u64() >> 63) as u8;
                        }
                    });
                    prep.extend(quote! {
                        let #unk: Vec<u32> = #ev.iter().enumerate()
                            .filter(|(_, v)| **v == __rt::UNKNOWN).map(|(i, _)| i as u32).collect();
                    });
                }
                prep.extend(quote! {
                    let #uarg: Vec<[u32; #a]> = #unk.iter().map(|&i| __rt::decode(i as usize, &#dims)).collect();
                    let mut #pos = vec![u32::MAX; #ev.len()];
                    for (k, &i) in #unk.iter().enumerate() { #pos[i as usize] = k as u32; }
                    let #off = __total;
                    __total += #unk.len();
                    let #base = vec![0.0f64; #unk.len()];
                    let #hc = vec![0u8; #unk.len()];
                });
                prep_fill.extend(quote! { #unk, #uarg, #base, #hc, #pos, #off, });
                let meta = format_ident!("meta_{}", pi);
                let items = format_ident!("items_{}", pi);
                let mty = format_ident!("__M{}", pi);
                let mpos = format_ident!("mpos_{}", pi);
                fields.extend(quote! { #meta: Vec<#mty>, #items: Vec<u32>, #mpos: Vec<u32>, });
                prep_fill
                    .extend(quote! { #meta: Vec::new(), #items: Vec::new(), #mpos: Vec::new(), });
                // Linear neighbours (see `__rt::LinearGroup`), filled when the records are
                // packed.
                let lbase = format_ident!("lbase_{}", pi);
                fields.extend(quote! { #lbase: Vec<f64>, });
                prep_fill.extend(quote! { #lbase: Vec::new(), });
                if p.block.is_none() {
                    let lin = format_ident!("lin_{}", pi);
                    let lgrp = format_ident!("lgrp_{}", pi);
                    let lent = format_ident!("lent_{}", pi);
                    let lty = format_ident!("__L{}", pi);
                    fields.extend(
                        quote! { #lin: Vec<#lty>, #lgrp: Vec<__rt::LinearGroup>, #lent: Vec<u32>, },
                    );
                    prep_fill
                        .extend(quote! { #lin: Vec::new(), #lgrp: Vec::new(), #lent: Vec::new(), });
                } else {
                    let nb = self.lin_partners(pi).len();
                    let lin = format_ident!("lin_{}", pi);
                    let lgrp = format_ident!("lgrp_{}", pi);
                    let lent = format_ident!("lent_{}", pi);
                    let lany = format_ident!("lany_{}", pi);
                    let lty = format_ident!("__L{}", pi);
                    fields.extend(quote! {
                        #lin: Vec<#lty>, #lgrp: Vec<__rt::LinearGroup>, #lent: Vec<u32>, #lany: Vec<u8>,
                    });
                    prep_fill.extend(quote! {
                        #lin: Vec::new(), #lgrp: Vec::new(), #lent: Vec::new(), #lany: Vec::new(),
                    });
                    let agen = format_ident!("agen_{}", pi);
                    let bgen = format_ident!("bgen_{}", pi);
                    let pr = format_ident!("pr_{}", pi);
                    let pairs = format_ident!("pairs_{}", pi);
                    let pt = format_ident!("pt_{}", pi);
                    fields.extend(quote! {
                        #agen: Vec<u8>, #bgen: Vec<u8>, #pr: [Vec<u32>; #nb],
                        #pairs: [Vec<[u32; 3]>; #nb], #pt: Vec<f64>,
                    });
                    prep_fill.extend(quote! {
                        #agen: Vec::new(), #bgen: Vec::new(), #pr: Default::default(),
                        #pairs: Default::default(), #pt: Vec::new(),
                    });
                }
                if p.block.is_none() {
                    let sing = format_ident!("sing_{}", pi);
                    let th = format_ident!("th_{}", pi);
                    let k = self.soft_slots(pi).len();
                    fields.extend(quote! { #sing: Vec<u32>, #th: __rt::Thresholds<#k>, });
                    prep_fill.extend(quote! { #sing: Vec::new(), #th: Default::default(), });
                    let nq = self.lin_partners(pi).len();
                    let fast0 = format_ident!("fast0_{}", pi);
                    let fast1 = format_ident!("fast1_{}", pi);
                    let rest = format_ident!("rest_{}", pi);
                    fields.extend(quote! {
                        #fast0: Vec<(u32, u32)>, #fast1: [Vec<[u32; 3]>; #nq], #rest: Vec<u32>,
                    });
                    prep_fill.extend(quote! {
                        #fast0: Vec::new(), #fast1: Default::default(), #rest: Vec::new(),
                    });
                }
                total = quote! { #total + g.#unk.len() };
            }
        }
        for (ip, (pred, bound)) in self.indexes.iter().enumerate() {
            let name = format_ident!("ix_{}", ip);
            let ev = format_ident!("ev_{}", pred);
            let dims = format_ident!("dims_{}", pred);
            fields.extend(quote! { #name: __rt::Csr, });
            prep.extend(quote! { let #name = __rt::build_index(&#ev, &#dims, &[#(#bound),*]); });
            prep_fill.extend(quote! { #name, });
        }
        for (pl, _) in self.plans.iter().enumerate() {
            let c = format_ident!("c_{}", pl);
            let ca = format_ident!("ca_{}", pl);
            fields.extend(quote! { #c: __rt::Csr, #ca: __rt::Csr, });
            prep_fill.extend(quote! { #c: __rt::Csr::default(), #ca: __rt::Csr::default(), });
        }
        // Caches and constant parts, plan by plan.
        let mut caches = TokenStream::new();
        for (pl, plan) in self.plans.iter().enumerate() {
            let c = format_ident!("c_{}", pl);
            let ca = format_ident!("ca_{}", pl);
            let aliasf = format_ident!("__alias_{}", pl);
            let unk = format_ident!("unk_{}", plan.pred);
            let uarg = format_ident!("uarg_{}", plan.pred);
            let base = format_ident!("base_{}", plan.pred);
            let hc = format_ident!("hc_{}", plan.pred);
            let join = format_ident!("__join_{}", pl);
            let dynf = format_ident!("__dyn_{}", pl);
            let eval = format_ident!("__eval_{}", pl);
            let w = plan.loop_vars.len();
            let fold = self.fold_const(plan, quote! { __base[i] }, quote! { __hc[i] });
            caches.extend(quote! {
                {
                    let mut __b = __rt::CsrBuilder::new(#w);
                    let mut __ba = __rt::CsrBuilder::new(#w);
                    let mut __base = ::std::mem::take(&mut g.#base);
                    let mut __hc = ::std::mem::take(&mut g.#hc);
                    {
                        let g = &g;
                        let st = &__st0;
                        for i in 0..g.#unk.len() {
                            let a = &g.#uarg[i];
                            #join(g, a, &mut |item: &[u32]| {
                                if #dynf(g, a, item) {
                                    if #aliasf(g, a, item) { __ba.push(item); } else { __b.push(item); }
                                } else {
                                    let t = #eval(g, st, a, item, true);
                                    let f = #eval(g, st, a, item, false);
                                    #fold
                                }
                            });
                            __b.end_key();
                            __ba.end_key();
                        }
                    }
                    g.#base = __base;
                    g.#hc = __hc;
                    g.#c = __b.finish();
                    g.#ca = __ba.finish();
                }
            });
        }
        // (assembled below with explicit parts; see `ground_impl`)
        self.ground_impl(
            fields, st_fields, st_init, st_from_ev, prep, prep_fill, caches, total,
        )
    }

    #[allow(clippy::too_many_arguments)]
    fn ground_impl(
        &self,
        fields: TokenStream,
        st_fields: TokenStream,
        st_init: TokenStream,
        st_from_ev: TokenStream,
        prep: TokenStream,
        prep_fill: TokenStream,
        caches: TokenStream,
        total: TokenStream,
    ) -> TokenStream {
        let nd = self.doms.len();
        let sizes = self.doms.iter().enumerate().map(|(i, d)| {
            if d.is_enum {
                let n = d.consts.len();
                quote! { #n }
            } else {
                quote! { ev.store.domain_size(#i) }
            }
        });
        let st_names: Vec<Ident> = self
            .preds
            .iter()
            .enumerate()
            .filter(|(_, p)| p.query)
            .flat_map(|(i, p)| {
                let mut v = vec![format_ident!("s_{}", i)];
                if p.block.is_some() {
                    v.push(format_ident!("bt_{}", i));
                }
                v
            })
            .collect();
        let _ = total;
        let (clusters, any_fns) = self.cluster_parts();
        let tables = self.tables();
        let meta_defs = self.meta_defs();
        quote! {
            /// Everything inference needs about one evidence, prepared once.
            struct __Ground {
                n: [usize; #nd],
                total: usize,
                /// Sets of unknown atoms tied by hard formulas, resampled jointly (ids as in
                /// the tallies).
                clusters: Vec<Vec<u32>>,
                #fields
            }
            #any_fns
            #meta_defs
            /// A chain's world: the values of the query predicates' atoms.
            #[derive(Clone)]
            struct __State { #st_fields }

            impl __State {
                fn evidence(g: &__Ground) -> Self { __State { #st_from_ev } }
                fn random(g: &__Ground, rng: &mut ::mln_runtime::Rng) -> Self {
                    let __State { #(mut #st_names),* } = Self::evidence(g);
                    #st_init
                    __State { #(#st_names),* }
                }
            }

            fn __prepare(ev: &Evidence) -> Result<__Ground, __rt::PrepareError> {
                let n: [usize; #nd] = [#(#sizes),*];
                let g_n = n;
                let mut __total = 0usize;
                let g = __N { n };
                #prep
                let mut g = __Ground { n: g_n, total: __total, clusters: Vec::new(), #prep_fill };
                let __st0 = __State::evidence(&g);
                #caches
                #clusters
                #tables
                Ok(g)
            }
            /// Domain sizes, for the dims of `__prepare` before the grounding exists.
            struct __N { n: [usize; #nd] }
        }
    }

    /// The soft formulas with a position of query predicate `pi`, in plan order: the slots of
    /// its per-atom counts.
    fn soft_slots(&self, pi: usize) -> Vec<usize> {
        let mut out = Vec::new();
        for plan in &self.plans {
            if plan.pred == pi
                && plan.dynamic
                && matches!(self.forms[plan.f].kind, Kind::Soft(_))
                && !out.contains(&plan.f)
            {
                out.push(plan.f);
            }
        }
        out
    }

    /// The dynamic plans of query predicate `pi`: the slots of its packed grounding caches.
    fn dyn_plans(&self, pi: usize) -> Vec<usize> {
        (0..self.plans.len())
            .filter(|&pl| self.plans[pl].pred == pi && self.plans[pl].dynamic)
            .collect()
    }

    /// The argument position whose constant selects the most plans (e.g. the `!` argument in
    /// `object(c, Plate)`): the sampler dispatches on it instead of visiting every plan.
    fn dispatch_position(&self, plans: &[usize]) -> Option<usize> {
        let arity = plans.first().map(|&pl| {
            self.forms[self.plans[pl].f].occs[self.plans[pl].k]
                .args
                .len()
        })?;
        (0..arity)
            .map(|d| {
                let n = plans
                    .iter()
                    .filter(|&&pl| {
                        target_const(&self.forms[self.plans[pl].f].occs[self.plans[pl].k], d)
                            .is_some()
                    })
                    .count();
                (n, d)
            })
            .filter(|&(n, _)| n >= 2)
            .max()
            .map(|(_, d)| d)
    }

    /// Whether the cached groundings of plan `pl` may be *linear* (see
    /// `__rt::LinearGroup`): a soft formula whose other query atoms `__links` reports in full
    /// (none under a quantifier).
    fn linear_ok(&self, pl: usize) -> bool {
        let plan = &self.plans[pl];
        let form = &self.forms[plan.f];
        matches!(form.kind, Kind::Soft(_) | Kind::SoftTable)
            && !form.occs.iter().enumerate().any(|(j, o)| {
                j != plan.k && !plan.guards.contains(&j) && self.preds[o.pred].query && o.quantified
            })
    }

    /// The partner predicates of query predicate `pi`: those whose atoms can be the one other
    /// unknown atom of a linear grounding of its atoms. For a `!` predicate only `!`
    /// predicates (their pairs become energy tables); see also [`Gen::group_partners`].
    fn lin_partners(&self, pi: usize) -> Vec<usize> {
        let block = self.preds[pi].block.is_some();
        self.partners_where(pi, |q| !block || self.preds[q].block.is_some())
    }

    /// The partners of query predicate `pi` whose atoms its linear groups read bit by bit:
    /// every partner of a single atom's predicate; the non-`!` partners of a `!` predicate
    /// (its `!` partners go to pair tables).
    fn group_partners(&self, pi: usize) -> Vec<usize> {
        let block = self.preds[pi].block.is_some();
        self.partners_where(pi, |q| !block || self.preds[q].block.is_none())
    }

    /// The query predicates `q` with `keep(q)` that occur beside a position of `pi` in a
    /// linear-capable plan (other than the plan's guards), in order.
    fn partners_where(&self, pi: usize, keep: impl Fn(usize) -> bool) -> Vec<usize> {
        let mut out = BTreeSet::new();
        for pl in self.dyn_plans(pi) {
            if !self.linear_ok(pl) {
                continue;
            }
            let plan = &self.plans[pl];
            for (j, o) in self.forms[plan.f].occs.iter().enumerate() {
                if j != plan.k
                    && !plan.guards.contains(&j)
                    && self.preds[o.pred].query
                    && keep(o.pred)
                {
                    out.insert(o.pred);
                }
            }
        }
        out.into_iter().collect()
    }

    /// Whether query predicate `pi` (not a block) has full threshold tables: not when a
    /// formula family with per-member weights touches it (no finite set of log-odds to
    /// tabulate for its generic groundings).
    fn full_tables(&self, pi: usize) -> bool {
        self.preds[pi].block.is_none()
            && !self
                .dyn_plans(pi)
                .iter()
                .any(|&pl| matches!(self.forms[self.plans[pl].f].kind, Kind::SoftTable))
    }

    /// The packing of `__prepare`: per query predicate, each atom's records, cached generic
    /// groundings, linear neighbours and threshold table, in sweep order.
    fn tables(&self) -> TokenStream {
        let mut out = TokenStream::new();
        // A scratch world for classifying groundings: evidence values, one neighbour set at a
        // time.
        out.extend(quote! { let mut __sc = __State::evidence(&g); });
        // Pack each atom's record and its cached groundings, in sweep order.
        for (pi, p) in self.preds.iter().enumerate() {
            if !p.query {
                continue;
            }
            let unk = format_ident!("unk_{}", pi);
            let uarg = format_ident!("uarg_{}", pi);
            let hc = format_ident!("hc_{}", pi);
            let th = format_ident!("th_{}", pi);
            let meta = format_ident!("meta_{}", pi);
            let items = format_ident!("items_{}", pi);
            let mty = format_ident!("__M{}", pi);
            let dyn_plans = self.dyn_plans(pi);
            let np = dyn_plans.len();
            let k = self.soft_slots(pi).len();
            let mut fill = TokenStream::new();
            let mut free = TokenStream::new();
            let is_block = p.block.is_some();
            let partners = self.lin_partners(pi);
            let groups = self.group_partners(pi);
            let slots = self.soft_slots(pi);
            // Maps a partner predicate (run time `q`) to its slot: for a `!` predicate, its
            // pair-table partners first, then its group partners (offset by `npair`).
            let npair = if is_block { partners.len() } else { 0 };
            let mut all = if is_block {
                partners.clone()
            } else {
                Vec::new()
            };
            all.extend(&groups);
            let qk_arms = all
                .iter()
                .enumerate()
                .map(|(qk, &q)| quote! { #q => Some(#qk), });
            let qk_of = quote! { match q { #(#qk_arms)* _ => None::<usize> } };
            for (j, &pl) in dyn_plans.iter().enumerate() {
                let w = self.plans[pl].loop_vars.len();
                for (part, c) in [format_ident!("c_{}", pl), format_ident!("ca_{}", pl)]
                    .into_iter()
                    .enumerate()
                {
                    let r = 2 * j + part;
                    fill.extend(quote! { r[#r] = __items.len() as u32; });
                    if part == 0 && self.linear_ok(pl) && !all.is_empty() {
                        // A grounding whose one other unknown atom `u` is a partner's: its
                        // count is `d0 + b * u`, found by evaluating with `u` false and true.
                        let plan = &self.plans[pl];
                        let links = format_ident!("__links_{}", pl);
                        let evaln = format_ident!("__evaln_{}", pl);
                        let weight = match self.forms[plan.f].kind {
                            Kind::Soft(w) => quote! { #w },
                            _ => {
                                let wt = format_ident!("__W{}", plan.f);
                                quote! { #wt[item[0] as usize] }
                            }
                        };
                        let slot = match self.forms[plan.f].kind {
                            Kind::Soft(_) => slots.iter().position(|&f| f == plan.f),
                            _ => None,
                        };
                        let slot_code = match slot {
                            Some(sj) => quote! {
                                __an[#sj] += d0 as i64;
                                let ie = __stride[#sj] as i64 * b as i64;
                            },
                            None => quote! { let ie = 0i64; },
                        };
                        let record = if is_block {
                            let bof = format_ident!("bof_{}", pi);
                            quote! {
                                if qk < #npair {
                                    let (bq, s0q, lq, loc) = __blk_of(&g, q, idx);
                                    // An atom of the block itself is false while the block is
                                    // drawn: only `d0` counts.
                                    if !(q == #pi && bq == g.#bof[i]) {
                                        __pt.add(qk, bq, s0q, lq, __ol, loc, i as u32 - __os0, w * b as f64);
                                    }
                                } else {
                                    __lp.push(qk - #npair, idx, 0, w * b as f64);
                                }
                                let _ = ie;
                            }
                        } else {
                            quote! { __lp.push(qk, idx, ie, w * b as f64); }
                        };
                        let (items_iter, generic) = if w == 0 {
                            (
                                quote! { (0..g.#c.count(i)).map(|_| &[][..]) },
                                quote! { __items.push(0); },
                            )
                        } else {
                            (
                                quote! { g.#c.run(i).chunks_exact(#w) },
                                quote! { __items.extend_from_slice(item); },
                            )
                        };
                        fill.extend(quote! {
                            for item in #items_iter {
                                __others.clear();
                                #links(&g, a, item, &mut |q, idx| __others.push((q, idx)));
                                __others.sort_unstable();
                                __others.dedup();
                                let mut linear = false;
                                if let [(q, idx)] = __others[..] {
                                    if let Some(qk) = #qk_of {
                                        let old = __get_q(&__sc, q, idx);
                                        __set_q(&mut __sc, q, idx, 0);
                                        let d0 = #evaln(&g, &__sc, a, item, true) as i32 - #evaln(&g, &__sc, a, item, false) as i32;
                                        __set_q(&mut __sc, q, idx, 1);
                                        let d1 = #evaln(&g, &__sc, a, item, true) as i32 - #evaln(&g, &__sc, a, item, false) as i32;
                                        __set_q(&mut __sc, q, idx, old);
                                        let b = d1 - d0;
                                        let w: f64 = #weight;
                                        __aw += w * d0 as f64;
                                        #slot_code
                                        #record
                                        linear = true;
                                    }
                                }
                                if !linear { #generic }
                            }
                        });
                        continue;
                    }
                    if w == 0 {
                        fill.extend(quote! { for _ in 0..g.#c.count(i) { __items.push(0); } });
                    } else {
                        fill.extend(quote! { __items.extend_from_slice(g.#c.run(i)); });
                    }
                }
            }
            for (pl, plan) in self.plans.iter().enumerate() {
                if plan.pred == pi {
                    let c = format_ident!("c_{}", pl);
                    let ca = format_ident!("ca_{}", pl);
                    free.extend(
                        quote! { g.#c = __rt::Csr::default(); g.#ca = __rt::Csr::default(); },
                    );
                }
            }
            // Sweep and memory order: atoms with the same numbers of cached groundings per
            // plan next to each other (most first), so that the inner loops' trip counts repeat
            // and their exits are predicted, and records are read in memory order, as the
            // hand-written sampler's degree order does. Blocks keep their order (contiguous).
            let mut key_parts = TokenStream::new();
            for (j, &pl) in dyn_plans.iter().enumerate() {
                let c = format_ident!("c_{}", pl);
                let ca = format_ident!("ca_{}", pl);
                let (r0, r1) = (2 * j, 2 * j + 1);
                key_parts.extend(
                    quote! { k[#r0] = g.#c.count(i) as u32; k[#r1] = g.#ca.count(i) as u32; },
                );
            }
            let sort = if p.block.is_none() {
                quote! {
                    order.sort_by_key(|&i| {
                        let i = i as usize;
                        let mut k = [0u32; 2 * #np];
                        #key_parts
                        ::std::cmp::Reverse(k)
                    });
                }
            } else {
                quote! {}
            };
            let sing = format_ident!("sing_{}", pi);
            let mpos = format_ident!("mpos_{}", pi);
            let resing = if p.block.is_none() {
                let nq = partners.len();
                let lin = format_ident!("lin_{}", pi);
                let lgrp = format_ident!("lgrp_{}", pi);
                let lent = format_ident!("lent_{}", pi);
                let fast0 = format_ident!("fast0_{}", pi);
                let fast1 = format_ident!("fast1_{}", pi);
                let rest = format_ident!("rest_{}", pi);
                quote! {
                    let mut sing: Vec<u32> = g.#sing.iter().map(|&i| g.#mpos[i as usize]).collect();
                    sing.sort_unstable();
                    // The sweep's classes of free atoms: a constant conditional (one
                    // threshold), one linear neighbour (a two-entry table), and the rest.
                    let mut fast0: Vec<(u32, u32)> = Vec::new();
                    let mut fast1: [Vec<[u32; 3]>; #nq] = Default::default();
                    let mut rest: Vec<u32> = Vec::new();
                    for &mi in &sing {
                        let l = &g.#lin[mi as usize];
                        let groups = l.lr[#nq] - l.lr[0];
                        if l.generic == 0 && l.zero != u32::MAX && groups == 0 {
                            fast0.push((l.idx, g.#th.table[l.zero as usize]));
                            continue;
                        }
                        if l.generic == 0 && l.zero != u32::MAX && groups == 1 {
                            let grp = g.#lgrp[l.lr[0] as usize];
                            if grp.end == l.le0 + 1 && grp.ie == 1 {
                                let qk = (0..#nq).find(|&k| l.lr[k + 1] > l.lr[k]).unwrap_or(0);
                                fast1[qk].push([l.idx, l.zero, g.#lent[l.le0 as usize]]);
                                continue;
                            }
                        }
                        rest.push(mi);
                    }
                    g.#fast0 = fast0;
                    g.#fast1 = fast1;
                    g.#rest = rest;
                    g.#sing = sing;
                }
            } else {
                quote! {}
            };
            let base_id = format_ident!("base_{}", pi);
            let full = self.full_tables(pi);
            let stride = if full {
                quote! { __rt::Thresholds::<#k>::strides(&__cnt) }
            } else {
                quote! { [0u32; #k] }
            };
            // Dynamic groundings per soft slot: the ranges of a full table.
            let mut cnt_fill = TokenStream::new();
            for (pl, plan) in self.plans.iter().enumerate() {
                if plan.pred != pi || !plan.dynamic {
                    continue;
                }
                let Some(j) = slots.iter().position(|&f| f == plan.f) else {
                    continue;
                };
                let c = format_ident!("c_{}", pl);
                let ca = format_ident!("ca_{}", pl);
                cnt_fill.extend(quote! { __cnt[#j] += (g.#c.count(i) + g.#ca.count(i)) as u32; });
            }
            let ws: Vec<f64> = slots
                .iter()
                .map(|&f| match self.forms[f].kind {
                    Kind::Soft(w) => w,
                    _ => 0.0,
                })
                .collect();
            let full_zero = if full {
                quote! { __table.push_full(g.#base_id[i], &__cnt, &[#(#ws),*]) }
            } else {
                quote! { u32::MAX }
            };
            let lbase = format_ident!("lbase_{}", pi);
            let base = format_ident!("base_{}", pi);
            let nq = partners.len();
            let (lin_init, lin_atom, lin_store) = if is_block {
                let agen = format_ident!("agen_{}", pi);
                let bgen = format_ident!("bgen_{}", pi);
                let pr = format_ident!("pr_{}", pi);
                let pairs = format_ident!("pairs_{}", pi);
                let pt = format_ident!("pt_{}", pi);
                let blk = format_ident!("blk_{}", pi);
                let bof = format_ident!("bof_{}", pi);
                let lin = format_ident!("lin_{}", pi);
                let lgrp = format_ident!("lgrp_{}", pi);
                let lent = format_ident!("lent_{}", pi);
                let lany = format_ident!("lany_{}", pi);
                let lty = format_ident!("__L{}", pi);
                let ng = groups.len();
                let ng1 = ng + 1;
                (
                    quote! {
                        let mut __lp = __rt::LinearPacker::default();
                        let mut __lin: Vec<#lty> = Vec::with_capacity(g.#unk.len());
                        let mut __lgrp: Vec<__rt::LinearGroup> = Vec::new();
                        let mut __lent: Vec<u32> = Vec::new();
                        let mut __lany: Vec<u8> = Vec::with_capacity(g.#blk.len());
                        let mut __bgrp = false;
                        let mut __pt = __rt::PairTables::default();
                        let mut __pairs: [Vec<[u32; 3]>; #nq] = Default::default();
                        let mut __pr: [Vec<u32>; #nq] = ::std::array::from_fn(|_| vec![0u32]);
                        let mut __agen: Vec<u8> = Vec::with_capacity(g.#unk.len());
                        let mut __bgen: Vec<u8> = Vec::with_capacity(g.#blk.len());
                        let mut __bany = false;
                    },
                    quote! {
                        __lbase.push(g.#base[i] + __aw);
                        __agen.push(__gen as u8);
                        __bany |= __gen;
                        // Neighbours outside blocks: log-odds groups, as for single atoms.
                        let __le0 = __lent.len() as u32;
                        let lr = __lp.pack::<#ng1>(&mut __lgrp, &mut __lent);
                        __bgrp |= lr[#ng] > lr[0];
                        __lin.push(#lty { idx: g.#unk[i], zero: u32::MAX, le0: __le0, generic: __gen as u32, lr });
                        if i as u32 + 1 == __os0 + __ol {
                            __pt.flush(__ol, &mut __pairs);
                            for (pr, pairs) in __pr.iter_mut().zip(&__pairs) { pr.push(pairs.len() as u32); }
                            __bgen.push(__bany as u8);
                            __bany = false;
                            __lany.push(__bgrp as u8);
                            __bgrp = false;
                        }
                    },
                    quote! {
                        g.#lin = __lin;
                        g.#lgrp = __lgrp;
                        g.#lent = __lent;
                        g.#lany = __lany;
                        g.#agen = __agen;
                        g.#bgen = __bgen;
                        g.#pr = __pr;
                        g.#pairs = __pairs;
                        g.#pt = __pt.pool;
                        let _ = &g.#bof;
                    },
                )
            } else {
                let lin = format_ident!("lin_{}", pi);
                let lgrp = format_ident!("lgrp_{}", pi);
                let lent = format_ident!("lent_{}", pi);
                let lty = format_ident!("__L{}", pi);
                let nq1 = nq + 1;
                (
                    quote! {
                        let mut __lp = __rt::LinearPacker::default();
                        let mut __table = __rt::Thresholds::<#k>::default();
                        let mut __lin: Vec<#lty> = Vec::with_capacity(g.#unk.len());
                        let mut __lgrp: Vec<__rt::LinearGroup> = Vec::new();
                        let mut __lent: Vec<u32> = Vec::new();
                    },
                    quote! {
                        let __le0 = __lent.len() as u32;
                        let (lr, __zero) = if __gen {
                            // The full table, its zero moved by the linear groundings' `d0`s.
                            let mut z: u32 = #full_zero;
                            if z != u32::MAX {
                                let mut zz = z as i64;
                                for (s, n) in __stride.iter().zip(&__an) { zz += *s as i64 * *n; }
                                z = zz as u32;
                            }
                            (__lp.pack::<#nq1>(&mut __lgrp, &mut __lent), z)
                        } else {
                            __lp.pack_table::<#nq1>(g.#base[i] + __aw, &mut __lgrp, &mut __lent, &mut __table.table)
                        };
                        __lin.push(#lty { idx: g.#unk[i], zero: __zero, le0: __le0, generic: __gen as u32, lr });
                        __lbase.push(g.#base[i] + __aw);
                    },
                    quote! {
                        g.#th = __table;
                        g.#lin = __lin;
                        g.#lgrp = __lgrp;
                        g.#lent = __lent;
                    },
                )
            };
            let block_pos = if is_block {
                let blk = format_ident!("blk_{}", pi);
                let bof = format_ident!("bof_{}", pi);
                quote! { let (__os0, __ol) = g.#blk[g.#bof[i] as usize]; }
            } else {
                quote! {}
            };
            out.extend(quote! {
                {
                    let mut __items: Vec<u32> = Vec::new();
                    let mut __meta: Vec<#mty> = Vec::with_capacity(g.#unk.len());
                    let mut order: Vec<u32> = (0..g.#unk.len() as u32).collect();
                    #sort
                    let mut __mpos = vec![0u32; g.#unk.len()];
                    let mut __others: Vec<(usize, usize)> = Vec::new();
                    let mut __lbase: Vec<f64> = Vec::with_capacity(g.#unk.len());
                    #lin_init
                    for (mi, &i) in order.iter().enumerate() {
                        let i = i as usize;
                        __mpos[i] = mi as u32;
                        let a = &g.#uarg[i];
                        let mut __cnt = [0u32; #k];
                        #cnt_fill
                        let __stride: [u32; #k] = #stride;
                        let mut __an = [0i64; #k];
                        let mut __aw = 0.0f64;
                        #block_pos
                        let __start = __items.len() as u32;
                        let mut r = [0u32; 2 * #np + 1];
                        #fill
                        r[2 * #np] = __items.len() as u32;
                        let __gen = r[2 * #np] > __start || g.#hc[i] != 0;
                        #lin_atom
                        __meta.push(#mty { i: i as u32, stride: __stride, r, args: g.#uarg[i], hc: g.#hc[i] });
                    }
                    g.#items = __items;
                    g.#meta = __meta;
                    g.#mpos = __mpos;
                    g.#lbase = __lbase;
                    #lin_store
                    #free
                    #resing
                }
            });
        }
        out
    }

    /// The per-atom record type of each query predicate.
    fn meta_defs(&self) -> TokenStream {
        let mut out = TokenStream::new();
        for (pi, p) in self.preds.iter().enumerate() {
            if !p.query {
                continue;
            }
            let mty = format_ident!("__M{}", pi);
            let np = self.dyn_plans(pi).len();
            let k = self.soft_slots(pi).len();
            let a = p.args.len();
            out.extend(quote! {
                /// What the generic part of an update reads, together: the atom's index among
                /// the unknown atoms, the strides of its full threshold table, the ranges of its cached generic
                /// groundings per dynamic plan, its arguments and constant hard flags.
                #[derive(Clone, Copy, Debug)]
                struct #mty { i: u32, stride: [u32; #k], r: [u32; 2 * #np + 1], args: [u32; #a], hc: u8 }
            });
            {
                let lty = format_ident!("__L{}", pi);
                let nq1 = self.group_partners(pi).len() + 1;
                out.extend(quote! {
                    /// What the fast path of an update reads: the atom's state index, its
                    /// threshold-table entry with every linear neighbour false (`u32::MAX`: no
                    /// table), where its linear entries start, whether generic groundings or
                    /// constant hard flags need the full path, and its groups per partner.
                    #[derive(Clone, Copy, Debug)]
                    struct #lty { idx: u32, zero: u32, le0: u32, generic: u32, lr: [u32; #nq1] }
                });
            }
        }
        out
    }

    /// The hard-cluster computation of `__prepare`, and the functions that reach an unknown
    /// atom of any predicate by its global id.
    fn cluster_parts(&self) -> (TokenStream, TokenStream) {
        let mut links = TokenStream::new();
        for (pl, plan) in self.plans.iter().enumerate() {
            if matches!(self.forms[plan.f].kind, Kind::Soft(_) | Kind::SoftTable) {
                continue;
            }
            let c = format_ident!("c_{}", pl);
            let unk = format_ident!("unk_{}", plan.pred);
            let uarg = format_ident!("uarg_{}", plan.pred);
            let off = format_ident!("off_{}", plan.pred);
            let lf = format_ident!("__links_{}", pl);
            let w = plan.loop_vars.len();
            for c in [c.clone(), format_ident!("ca_{}", pl)] {
                let iter = if w == 0 {
                    quote! { (0..g.#c.count(i)).map(|_| &[][..]) }
                } else {
                    quote! { g.#c.run(i).chunks_exact(#w) }
                };
                links.extend(quote! {
                    for i in 0..g.#unk.len() {
                        let a = &g.#uarg[i];
                        let me = (g.#off + i) as u32;
                        for item in #iter {
                            #lf(&g, a, item, &mut |q, idx| __links.push((me, __gid(&g, q, idx) as u32)));
                        }
                    }
                });
            }
        }
        let mut blocks = TokenStream::new();
        let mut sings = TokenStream::new();
        let mut gid_arms = TokenStream::new();
        let mut delta_arms = TokenStream::new();
        let mut get_arms = TokenStream::new();
        let mut set_arms = TokenStream::new();
        for (pi, p) in self.preds.iter().enumerate() {
            if !p.query {
                continue;
            }
            let unk = format_ident!("unk_{}", pi);
            let off = format_ident!("off_{}", pi);
            let pos = format_ident!("pos_{}", pi);
            let s = format_ident!("s_{}", pi);
            let delta = format_ident!("__delta_{}", pi);
            gid_arms.extend(quote! { #pi => g.#off + g.#pos[idx] as usize, });
            if p.block.is_some() {
                blocks
                    .extend(quote! { for i in 0..g.#unk.len() { __in_block[g.#off + i] = true; } });
            } else {
                let sing = format_ident!("sing_{}", pi);
                sings.extend(quote! {
                    g.#sing = (0..g.#unk.len() as u32).filter(|&i| !__member[g.#off + i as usize]).collect();
                });
                let range = quote! { gid >= g.#off && gid < g.#off + g.#unk.len() };
                delta_arms.extend(quote! { if #range { return #delta(g, st, gid - g.#off); } });
                get_arms.extend(
                    quote! { if #range { return st.#s[g.#unk[gid - g.#off] as usize] != 0; } },
                );
                set_arms.extend(quote! { if #range { st.#s[g.#unk[gid - g.#off] as usize] = v as u8; return; } });
            }
        }
        let clusters = quote! {
            {
                let mut __links: Vec<(u32, u32)> = Vec::new();
                #links
                let mut __in_block = vec![false; g.total];
                #blocks
                let (cl, __member) = __rt::hard_clusters(g.total, &__links, &__in_block);
                g.clusters = cl;
                #sings
            }
        };
        let any_fns = quote! {
            /// The global id (tally index) of unknown atom `idx` of query predicate `q`.
            fn __gid(g: &__Ground, q: usize, idx: usize) -> usize {
                match q { #gid_arms _ => unreachable!() }
            }
            #[inline]
            fn __delta_any(g: &__Ground, st: &__State, gid: usize) -> (f64, u8) {
                #delta_arms
                unreachable!()
            }
            #[inline]
            fn __get_any(g: &__Ground, st: &__State, gid: usize) -> bool {
                #get_arms
                unreachable!()
            }
            #[inline]
            fn __set_any(g: &__Ground, st: &mut __State, gid: usize, v: bool) {
                #set_arms
                unreachable!()
            }
            /// Resamples (or with `greedy`, maximises) the atoms of each hard cluster jointly:
            /// their `2^k` states in Gray-code order, infeasible states excluded.
            fn __clusters(g: &__Ground, st: &mut __State, scratch: &mut [f64], rng: &mut ::mln_runtime::Rng, greedy: bool) -> bool {
                let mut changed = false;
                for atoms in &g.clusters {
                    let k = atoms.len();
                    let feasible = |st: &__State| atoms.iter().all(|&a| {
                        let (_, h) = __delta_any(g, st, a as usize);
                        h & (if __get_any(g, st, a as usize) { 1 } else { 2 }) == 0
                    });
                    let mut energy = 0.0;
                    let mut mask = 0usize;
                    scratch[0] = if feasible(st) { 0.0 } else { f64::NEG_INFINITY };
                    for i in 1..1usize << k {
                        let j = i.trailing_zeros() as usize;
                        let a = atoms[j] as usize;
                        let (d, _) = __delta_any(g, st, a);
                        let cur = __get_any(g, st, a);
                        energy += if cur { -d } else { d };
                        __set_any(g, st, a, !cur);
                        mask ^= 1 << j;
                        scratch[mask] = if feasible(st) { energy } else { f64::NEG_INFINITY };
                    }
                    let e = &mut scratch[..1usize << k];
                    let pick = if greedy {
                        let mut best: Option<usize> = None;
                        for m in 0..e.len() {
                            if e[m] > f64::NEG_INFINITY && best.is_none_or(|b| e[m] > e[b]) { best = Some(m); }
                        }
                        best.unwrap_or(0)
                    } else {
                        __rt::draw_block(rng, e).unwrap_or(0)
                    };
                    if pick != 0 { changed = true; }
                    let mut diff = mask ^ pick;
                    while diff != 0 {
                        let j = diff.trailing_zeros() as usize;
                        let a = atoms[j] as usize;
                        let cur = __get_any(g, st, a);
                        __set_any(g, st, a, !cur);
                        diff &= diff - 1;
                    }
                }
                changed
            }
        };
        (clusters, any_fns)
    }

    /// Adds a folded grounding's `t`/`f` to the atom's constant part.
    fn fold_const(&self, plan: &Plan, base: TokenStream, hc: TokenStream) -> TokenStream {
        match self.forms[plan.f].kind {
            Kind::Soft(w) => quote! { #base += #w * ((t as i32 - f as i32) as f64); },
            Kind::SoftTable => {
                let wt = format_ident!("__W{}", plan.f);
                quote! { #base += #wt[item[0] as usize] * ((t as i32 - f as i32) as f64); }
            }
            Kind::HardTrue => quote! { #hc |= (!t) as u8 | (((!f) as u8) << 1); },
            Kind::HardFalse => quote! { #hc |= (t as u8) | ((f as u8) << 1); },
        }
    }

    /// The specialised functions of every plan, and the per-predicate delta and update.
    fn kernels(&self) -> TokenStream {
        let mut out = TokenStream::new();
        // Access to any query atom by (predicate, dense index), for `__prepare`.
        let mut get_arms = TokenStream::new();
        let mut set_arms = TokenStream::new();
        let mut blk_arms = TokenStream::new();
        for (pi, p) in self.preds.iter().enumerate() {
            if !p.query {
                continue;
            }
            let s = format_ident!("s_{}", pi);
            get_arms.extend(quote! { #pi => st.#s[idx], });
            set_arms.extend(quote! { #pi => st.#s[idx] = v, });
            if p.block.is_some() {
                let pos = format_ident!("pos_{}", pi);
                let bof = format_ident!("bof_{}", pi);
                let blk = format_ident!("blk_{}", pi);
                blk_arms.extend(quote! {
                    #pi => {
                        let k = g.#pos[idx];
                        let b = g.#bof[k as usize];
                        let (s0, l) = g.#blk[b as usize];
                        (b, s0, l, k - s0)
                    }
                });
            }
        }
        out.extend(quote! {
            fn __get_q(st: &__State, q: usize, idx: usize) -> u8 {
                match q { #get_arms _ => unreachable!() }
            }
            fn __set_q(st: &mut __State, q: usize, idx: usize, v: u8) {
                match q { #set_arms _ => unreachable!() }
            }
            /// The block of unknown atom `idx` of `!` predicate `q`: its index, first unknown
            /// atom, length, and the atom's place in it.
            fn __blk_of(g: &__Ground, q: usize, idx: usize) -> (u32, u32, u32, u32) {
                match q { #blk_arms _ => unreachable!() }
            }
        });
        for (f, form) in self.forms.iter().enumerate() {
            let Some(m) = &form.members else { continue };
            let kt = format_ident!("__K{}", f);
            let n = m.consts.len();
            let slots = m.pseudo.len();
            let rows = m.consts.iter().map(|r| quote! { [#(#r),*] });
            out.extend(quote! { static #kt: [[u32; #slots]; #n] = [#(#rows),*]; });
            if matches!(form.kind, Kind::SoftTable) {
                let wt = format_ident!("__W{}", f);
                let ws = &m.weights;
                out.extend(quote! { static #wt: [f64; #n] = [#(#ws),*]; });
            }
        }
        for (pl, plan) in self.plans.iter().enumerate() {
            out.extend(self.plan_fns(pl, plan));
        }
        for (pi, p) in self.preds.iter().enumerate() {
            if !p.query {
                continue;
            }
            let a = p.args.len();
            let delta = format_ident!("__delta_{}", pi);
            let hc = format_ident!("hc_{}", pi);
            let uarg = format_ident!("uarg_{}", pi);
            let mut counters = TokenStream::new();
            let mut sum = quote! { __dx };
            let soft_forms = self.soft_slots(pi);
            counters.extend(quote! { let mut __dx = 0.0f64; });
            for f in &soft_forms {
                let n = format_ident!("n_{}", f);
                counters.extend(quote! { let mut #n = 0i32; });
            }
            let items = format_ident!("items_{}", pi);
            let dyn_plans = self.dyn_plans(pi);
            let dispatch = self.dispatch_position(&dyn_plans);
            let mut generic = TokenStream::new();
            let mut arms: std::collections::BTreeMap<u32, TokenStream> = Default::default();
            for (slot, &pl) in dyn_plans.iter().enumerate() {
                let plan = &self.plans[pl];
                let eval = format_ident!("__eval_{}", pl);
                let w = plan.loop_vars.len();
                let acc = match self.forms[plan.f].kind {
                    Kind::Soft(_) => {
                        let n = format_ident!("n_{}", plan.f);
                        quote! { #n += t as i32 - f as i32; }
                    }
                    Kind::SoftTable => {
                        let wt = format_ident!("__W{}", plan.f);
                        quote! { __dx += #wt[item[0] as usize] * ((t as i32 - f as i32) as f64); }
                    }
                    Kind::HardTrue => quote! { h |= (!t) as u8 | (((!f) as u8) << 1); },
                    Kind::HardFalse => quote! { h |= (t as u8) | ((f as u8) << 1); },
                };
                let evaln = format_ident!("__evaln_{}", pl);
                let (r0, r1, r2) = (2 * slot, 2 * slot + 1, 2 * slot + 2);
                let plain = quote! { g.#items[m.r[#r0] as usize..m.r[#r1] as usize] };
                let alias = quote! { g.#items[m.r[#r1] as usize..m.r[#r2] as usize] };
                let code = if w == 0 {
                    quote! {
                        for _ in #plain.iter() {
                            let t = #evaln(g, st, a, &[], true);
                            let f = #evaln(g, st, a, &[], false);
                            #acc
                        }
                        for _ in #alias.iter() {
                            let t = #eval(g, st, a, &[], true);
                            let f = #eval(g, st, a, &[], false);
                            #acc
                        }
                    }
                } else {
                    quote! {
                        for item in #plain.chunks_exact(#w) {
                            let t = #evaln(g, st, a, item, true);
                            let f = #evaln(g, st, a, item, false);
                            #acc
                        }
                        for item in #alias.chunks_exact(#w) {
                            let t = #eval(g, st, a, item, true);
                            let f = #eval(g, st, a, item, false);
                            #acc
                        }
                    }
                };
                match dispatch.and_then(|d| target_const(&self.forms[plan.f].occs[plan.k], d)) {
                    Some(c) => arms.entry(c).or_default().extend(code),
                    None => generic.extend(code),
                }
            }
            let mut body = generic;
            if let Some(d) = dispatch {
                let arms = arms.iter().map(|(c, code)| quote! { #c => { #code } });
                body.extend(quote! { match a[#d] { #(#arms)* _ => {} } });
            }
            let _ = (hc, uarg);
            for &f in &soft_forms {
                let n = format_ident!("n_{}", f);
                let Kind::Soft(w) = self.forms[f].kind else {
                    unreachable!()
                };
                sum = quote! { #sum + #w * (#n as f64) };
            }
            let counts = format_ident!("__counts_{}", pi);
            let meta = format_ident!("meta_{}", pi);
            let mpos = format_ident!("mpos_{}", pi);
            let draw = format_ident!("__draw_{}", pi);
            let th = format_ident!("th_{}", pi);
            let k = soft_forms.len();
            let ns: Vec<Ident> = soft_forms
                .iter()
                .map(|f| format_ident!("n_{}", f))
                .collect();
            let idx_terms = (0..k).map(|j| {
                let n = &ns[j];
                quote! { + (#n as i64) * (m.stride[#j] as i64) }
            });
            out.extend(quote! {
                /// Net counts of the dynamic groundings each soft formula gains when unknown
                /// atom `i` is true, and its hard flags (bit 0: a hard formula is violated if
                /// the atom is true, bit 1: if false).
                #[inline(always)]
                fn #counts(g: &__Ground, st: &__State, mi: usize) -> ([i32; #k], f64, u8) {
                    let m = &g.#meta[mi];
                    let a: &[u32; #a] = &m.args;
                    let mut h = m.hc;
                    #counters
                    #body
                    ([#(#ns),*], __dx, h)
                }
            });
            let lin = format_ident!("lin_{}", pi);
            let lgrp = format_ident!("lgrp_{}", pi);
            let lent = format_ident!("lent_{}", pi);
            let lbase = format_ident!("lbase_{}", pi);
            let lty = format_ident!("__L{}", pi);
            let lie = format_ident!("__lie_{}", pi);
            let lwe = format_ident!("__lwe_{}", pi);
            // Sums of neighbour bits per group, per partner predicate's state.
            let walk = |field: TokenStream, acc_ty: TokenStream| {
                let loops = self
                    .group_partners(pi)
                    .into_iter()
                    .enumerate()
                    .map(|(qk, q)| {
                        let sq = format_ident!("s_{}", q);
                        let q1 = qk + 1;
                        quote! {
                            for grp in &g.#lgrp[l.lr[#qk] as usize..l.lr[#q1] as usize] {
                                let end = grp.end as usize;
                                let mut n = 0u32;
                                for &u in &g.#lent[e..end] { n += st.#sq[u as usize] as u32; }
                                acc += grp.#field * (n as #acc_ty);
                                e = end;
                            }
                        }
                    });
                quote! {
                    let mut e = l.le0 as usize;
                    let mut acc: #acc_ty = Default::default();
                    #(#loops)*
                    acc
                }
            };
            let lwe_body = walk(quote! { we }, quote! { f64 });
            if p.block.is_some() {
                out.extend(quote! {
                    /// The generic groundings' part of the log-odds of block atom `i` (the
                    /// constant and pairwise parts are `lbase` and the pair tables), and its
                    /// hard flags.
                    #[inline(always)]
                    fn #delta(g: &__Ground, st: &__State, i: usize) -> (f64, u8) {
                        let ([#(#ns),*], __dx, h) = #counts(g, st, g.#mpos[i] as usize);
                        (#sum, h)
                    }
                    /// The log-odds groups of block atom `l`'s neighbours outside blocks.
                    #[inline(always)]
                    fn #lwe(g: &__Ground, st: &__State, l: &#lty) -> f64 { #lwe_body }
                });
                continue;
            }
            let lie_body = walk(quote! { ie }, quote! { i32 });
            let lwe_body = walk(quote! { we }, quote! { f64 });
            out.extend(quote! {
                /// The linear neighbours' move of atom `l`'s threshold-table index.
                #[inline(always)]
                fn #lie(g: &__Ground, st: &__State, l: &#lty) -> i32 { #lie_body }
                /// The linear neighbours' part of atom `l`'s log-odds.
                #[inline(always)]
                fn #lwe(g: &__Ground, st: &__State, l: &#lty) -> f64 { #lwe_body }
                /// Log-odds of unknown atom `i` and its hard flags.
                #[inline(always)]
                fn #delta(g: &__Ground, st: &__State, i: usize) -> (f64, u8) {
                    let mi = g.#mpos[i] as usize;
                    let l = &g.#lin[mi];
                    let d = g.#lbase[mi] + #lwe(g, st, l);
                    if l.generic == 0 {
                        return (d, 0);
                    }
                    let ([#(#ns),*], __dx, h) = #counts(g, st, mi);
                    (d + #sum, h)
                }
                /// Draws unknown atom `mi` (in sweep order; not in a block) from its
                /// conditional: with only linear neighbours and a table, one sum of neighbour
                /// bits, one table lookup and one random draw.
                #[inline(always)]
                fn #draw(g: &__Ground, st: &__State, mi: usize, cur: bool, rng: &mut ::mln_runtime::Rng) -> bool {
                    let l = &g.#lin[mi];
                    if l.generic == 0 {
                        return if l.zero != u32::MAX {
                            let idx = (l.zero as i32 + #lie(g, st, l)) as usize;
                            __rt::draw_threshold32(rng, g.#th.table[idx])
                        } else {
                            __rt::draw_logistic(rng, g.#lbase[mi] + #lwe(g, st, l))
                        };
                    }
                    let ([#(#ns),*], __dx, h) = #counts(g, st, mi);
                    match h {
                        0 => {
                            if l.zero != u32::MAX {
                                let m = &g.#meta[mi];
                                let idx = (l.zero as i64 + #lie(g, st, l) as i64 #(#idx_terms)*) as usize;
                                __rt::draw_threshold32(rng, g.#th.table[idx])
                            } else {
                                __rt::draw_logistic(rng, g.#lbase[mi] + #lwe(g, st, l) + #sum)
                            }
                        }
                        1 => false,
                        2 => true,
                        _ => cur,
                    }
                }
            });
        }
        out
    }

    fn plan_fns(&self, pl: usize, plan: &Plan) -> TokenStream {
        let form = &self.forms[plan.f];
        let def = &form.def;
        let target = &form.occs[plan.k];
        let a = target.args.len();
        let pseudo: Vec<VarId> = form
            .members
            .as_ref()
            .map(|m| m.pseudo.clone())
            .unwrap_or_default();
        let mut member_checks = Vec::new();
        let join = format_ident!("__join_{}", pl);
        let dynf = format_ident!("__dyn_{}", pl);
        let eval = format_ident!("__eval_{}", pl);
        // Target checks: constants and repeated variables.
        let mut checks = Vec::new();
        let mut binds = TokenStream::new();
        let mut seen: Vec<(VarId, usize)> = Vec::new();
        for (i, t) in target.args.iter().enumerate() {
            match t {
                Term::Const { id, .. } => {
                    let c = id.0;
                    checks.push(quote! { a[#i] == #c });
                }
                Term::Var(v) if pseudo.contains(v) => {
                    let name = var_ident(*v);
                    member_checks.push(quote! { a[#i] == #name });
                }
                Term::Var(v) => {
                    if let Some(&(_, j)) = seen.iter().find(|(u, _)| u == v) {
                        checks.push(quote! { a[#i] == a[#j] });
                    } else {
                        seen.push((*v, i));
                        if !def.variables[v.index()].quantified {
                            let name = var_ident(*v);
                            binds.extend(quote! { let #name: u32 = a[#i]; });
                        }
                    }
                }
            }
        }
        let check = if checks.is_empty() {
            quote! {}
        } else {
            quote! { if !(#(#checks)&&*) { return; } }
        };
        // Earlier occurrences of the same predicate that may hold the atom: counted there.
        let mut dedup = Vec::new();
        for (j, o) in form.occs.iter().enumerate().take(plan.k) {
            if o.pred != plan.pred {
                continue;
            }
            let mut conds = Vec::new();
            let mut qseen: Vec<(VarId, usize)> = Vec::new();
            for (i, t) in o.args.iter().enumerate() {
                match t {
                    Term::Const { id, .. } => {
                        let c = id.0;
                        conds.push(quote! { a[#i] == #c });
                    }
                    Term::Var(v) if !def.variables[v.index()].quantified => {
                        let name = var_ident(*v);
                        conds.push(quote! { #name == a[#i] });
                    }
                    Term::Var(v) => {
                        if let Some(&(_, k)) = qseen.iter().find(|(u, _)| u == v) {
                            conds.push(quote! { a[#i] == a[#k] });
                        } else {
                            qseen.push((*v, i));
                        }
                    }
                }
            }
            let _ = j;
            dedup.push(if conds.is_empty() {
                quote! { true }
            } else {
                quote! { (#(#conds)&&*) }
            });
        }
        let item_vars: Vec<Ident> = plan.loop_vars.iter().map(|v| var_ident(*v)).collect();
        let emit = if dedup.is_empty() {
            quote! { sink(&[#(#item_vars),*]); }
        } else {
            quote! { if !(#(#dedup)||*) { sink(&[#(#item_vars),*]); } }
        };
        // Build the loop nest inside out.
        let mut nest = emit;
        for (si, s) in plan.steps.iter().enumerate().rev() {
            nest = match s {
                Step::Domain { var, dom } => {
                    let name = var_ident(*var);
                    let n = self.n_expr(*dom);
                    quote! { for #name in 0..(#n as u32) { #nest } }
                }
                Step::Member { var } => {
                    let name = var_ident(*var);
                    let m = form.members.as_ref().expect("a family");
                    let count = m.consts.len() as u32;
                    let kt = format_ident!("__K{}", plan.f);
                    let binds = m.pseudo.iter().enumerate().map(|(j, v)| {
                        let pv = var_ident(*v);
                        quote! { let #pv: u32 = #kt[#name as usize][#j]; }
                    });
                    let mc = if member_checks.is_empty() {
                        quote! {}
                    } else {
                        quote! { if !(#(#member_checks)&&*) { continue; } }
                    };
                    quote! { for #name in 0..#count { #(#binds)* #mc #nest } }
                }
                Step::Check { occ } => {
                    let o = &form.occs[*occ];
                    let idx = self.index_expr(o.pred, &o.args);
                    let ev = format_ident!("ev_{}", o.pred);
                    quote! { if g.#ev[#idx] == 1 { #nest } }
                }
                Step::Index {
                    occ,
                    pred,
                    bound,
                    yields,
                } => {
                    let o = &form.occs[*occ];
                    let ip = self
                        .indexes
                        .iter()
                        .position(|(p, b)| p == pred && b == bound)
                        .expect("index was registered");
                    let ix = format_ident!("ix_{}", ip);
                    let dims = format_ident!("dims_{}", pred);
                    let mut key = quote! { 0usize };
                    for &b in bound {
                        let e = term_expr(&o.args[b]);
                        key = quote! { (#key * g.#dims[#b] + (#e) as usize) };
                    }
                    let width = yields.len();
                    let mut lets = TokenStream::new();
                    let mut eqs = Vec::new();
                    let mut firsts: Vec<VarId> = Vec::new();
                    for (wi, (_, v)) in yields.iter().enumerate() {
                        let name = var_ident(*v);
                        if firsts.contains(v) {
                            eqs.push(quote! { #name == __it[#wi] });
                        } else {
                            firsts.push(*v);
                            lets.extend(quote! { let #name: u32 = __it[#wi]; });
                        }
                    }
                    let guard_eq = if eqs.is_empty() {
                        quote! {}
                    } else {
                        quote! { if !(#(#eqs)&&*) { continue; } }
                    };
                    let label = format_ident!("__s{}", si);
                    let _ = label;
                    quote! {
                        for __it in g.#ix.run(#key).chunks_exact(#width) {
                            #lets
                            #guard_eq
                            #nest
                        }
                    }
                }
            };
        }
        // The dynamic test: another occurrence of a query predicate that is unknown.
        let mut dyn_terms = Vec::new();
        for (j, o) in form.occs.iter().enumerate() {
            if j == plan.k || plan.guards.contains(&j) || !self.preds[o.pred].query {
                continue;
            }
            if o.quantified {
                dyn_terms.push(quote! { true });
                continue;
            }
            let ev = format_ident!("ev_{}", o.pred);
            let idx = self.index_expr(o.pred, &o.args);
            if o.pred == plan.pred {
                let same = same_as_target(&o.args);
                dyn_terms.push(quote! { (!(#same) && g.#ev[#idx] == __rt::UNKNOWN) });
            } else {
                dyn_terms.push(quote! { (g.#ev[#idx] == __rt::UNKNOWN) });
            }
        }
        let dyn_expr = if dyn_terms.is_empty() {
            quote! { false }
        } else {
            quote! { #(#dyn_terms)||* }
        };
        let mut item_binds: TokenStream = plan
            .loop_vars
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let name = var_ident(*v);
                quote! { let #name: u32 = item[#i]; }
            })
            .collect();
        if let Some(m) = &form.members {
            let mv = var_ident(m.member);
            let kt = format_ident!("__K{}", plan.f);
            for (j, v) in m.pseudo.iter().enumerate() {
                let pv = var_ident(*v);
                item_binds.extend(quote! { let #pv: u32 = #kt[#mv as usize][#j]; });
            }
        }
        // The other unknown atoms of a grounding (for hard clusters).
        let links_fn = format_ident!("__links_{}", pl);
        let mut link_stmts = TokenStream::new();
        for (j, o) in form.occs.iter().enumerate() {
            if j == plan.k || plan.guards.contains(&j) || !self.preds[o.pred].query || o.quantified
            {
                continue;
            }
            let ev = format_ident!("ev_{}", o.pred);
            let idx = self.index_expr(o.pred, &o.args);
            let q = o.pred;
            let skip = if o.pred == plan.pred {
                let same = same_as_target(&o.args);
                quote! { !(#same) && }
            } else {
                quote! {}
            };
            link_stmts.extend(quote! {
                { let i = #idx; if #skip g.#ev[i] == __rt::UNKNOWN { f(#q, i); } }
            });
        }
        let mut counter = 0;
        let body = self.eval_expr(&def.formula, form, plan, &mut counter, false);
        let mut counter = 0;
        let body_plain = self.eval_expr(&def.formula, form, plan, &mut counter, true);
        let evaln = format_ident!("__evaln_{}", pl);
        let aliasf = format_ident!("__alias_{}", pl);
        let alias_terms: Vec<TokenStream> = form
            .occs
            .iter()
            .enumerate()
            .filter(|(j, o)| {
                *j != plan.k && !plan.guards.contains(j) && o.pred == plan.pred && !o.quantified
            })
            .map(|(_, o)| same_as_target(&o.args))
            .collect();
        let alias_expr = if alias_terms.is_empty() {
            quote! { false }
        } else {
            quote! { #(#alias_terms)||* }
        };
        let w = plan.loop_vars.len();
        let _ = w;
        quote! {
            #[inline(always)]
            fn #join(g: &__Ground, a: &[u32; #a], sink: &mut impl FnMut(&[u32])) {
                #check
                #binds
                #nest
            }
            #[inline(always)]
            fn #dynf(g: &__Ground, a: &[u32; #a], item: &[u32]) -> bool {
                #binds
                #item_binds
                #dyn_expr
            }
            fn #links_fn(g: &__Ground, a: &[u32; #a], item: &[u32], f: &mut impl FnMut(usize, usize)) {
                #binds
                #item_binds
                #link_stmts
            }
            /// Whether another atom of the grounding is the resampled atom itself.
            #[inline(always)]
            fn #aliasf(g: &__Ground, a: &[u32; #a], item: &[u32]) -> bool {
                #binds
                #item_binds
                #alias_expr
            }
            /// The formula with the resampled atom set to `v`, for a grounding that does not
            /// hold the atom twice.
            #[inline(always)]
            fn #evaln(g: &__Ground, st: &__State, a: &[u32; #a], item: &[u32], v: bool) -> bool {
                #binds
                #item_binds
                #body_plain
            }
            #[inline(always)]
            fn #eval(g: &__Ground, st: &__State, a: &[u32; #a], item: &[u32], v: bool) -> bool {
                #binds
                #item_binds
                #body
            }
        }
    }

    /// Dense index of `pred(args)` with arguments as expressions.
    fn index_expr(&self, pred: usize, args: &[Term]) -> TokenStream {
        let dims = format_ident!("dims_{}", pred);
        let mut e = quote! { 0usize };
        for (i, t) in args.iter().enumerate() {
            let te = term_expr(t);
            e = if i == 0 {
                quote! { ((#te) as usize) }
            } else {
                quote! { (#e * g.#dims[#i] + (#te) as usize) }
            };
        }
        e
    }

    /// The formula as a Rust boolean expression, with the target atom's value `v`.
    fn eval_expr(
        &self,
        f: &Formula,
        form: &Form,
        plan: &Plan,
        counter: &mut usize,
        plain: bool,
    ) -> TokenStream {
        match f {
            Formula::Atom(atom) => {
                let j = *counter;
                *counter += 1;
                if plan.guards.contains(&j) {
                    return quote! { true };
                }
                let o = &form.occs[j];
                if j == plan.k && !o.quantified {
                    return quote! { v };
                }
                let p = atom.predicate.index();
                let idx = self.index_expr(p, &atom.args);
                let look = if self.preds[p].query {
                    let s = format_ident!("s_{}", p);
                    quote! { (st.#s[#idx] != 0) }
                } else {
                    let ev = format_ident!("ev_{}", p);
                    quote! { (g.#ev[#idx] != 0) }
                };
                // In a grounding known not to alias the atom (`plain`), a same-predicate atom
                // outside quantifiers is just looked up.
                if p == plan.pred && (!plain || o.quantified) {
                    let same = same_as_target(&atom.args);
                    quote! { (if #same { v } else { #look }) }
                } else {
                    look
                }
            }
            Formula::Equal(l, r) => {
                let (l, r) = (term_expr(l), term_expr(r));
                quote! { ((#l) == (#r)) }
            }
            Formula::Not(g) => {
                let g = self.eval_expr(g, form, plan, counter, plain);
                quote! { (!#g) }
            }
            Formula::And(gs) => {
                let parts: Vec<_> = gs
                    .iter()
                    .map(|g| self.eval_expr(g, form, plan, counter, plain))
                    .collect();
                quote! { (#(#parts)&&*) }
            }
            Formula::Or(gs) => {
                let parts: Vec<_> = gs
                    .iter()
                    .map(|g| self.eval_expr(g, form, plan, counter, plain))
                    .collect();
                quote! { (#(#parts)||*) }
            }
            Formula::Implies(x, y) => {
                let x = self.eval_expr(x, form, plan, counter, plain);
                let y = self.eval_expr(y, form, plan, counter, plain);
                quote! { (!#x || #y) }
            }
            Formula::Equiv(x, y) => {
                let x = self.eval_expr(x, form, plan, counter, plain);
                let y = self.eval_expr(y, form, plan, counter, plain);
                quote! { (#x == #y) }
            }
            Formula::Exists(vars, body) | Formula::Forall(vars, body) => {
                let exists = matches!(f, Formula::Exists(..));
                let mut e = self.eval_expr(body, form, plan, counter, plain);
                for v in vars.iter().rev() {
                    let name = var_ident(*v);
                    let d = form.def.variables[v.index()].domain.index();
                    let n = self.n_expr(d);
                    e = if exists {
                        quote! { (0..(#n as u32)).any(|#name: u32| #e) }
                    } else {
                        quote! { (0..(#n as u32)).all(|#name: u32| #e) }
                    };
                }
                quote! { (#e) }
            }
        }
    }

    fn inference(&self) -> TokenStream {
        let mut sweep = TokenStream::new();
        let mut tally = TokenStream::new();
        let mut icm = TokenStream::new();
        let mut max_block = quote! { 0usize };
        let has_block = self.preds.iter().any(|p| p.query && p.block.is_some());
        for (pi, p) in self.preds.iter().enumerate() {
            if !p.query {
                continue;
            }
            let delta = format_ident!("__delta_{}", pi);
            let unk = format_ident!("unk_{}", pi);
            let off = format_ident!("off_{}", pi);
            let s = format_ident!("s_{}", pi);
            tally.extend(quote! {
                {
                    let c = &mut counts[g.#off..g.#off + g.#unk.len()];
                    for (c, &a) in c.iter_mut().zip(&g.#unk) {
                        *c += self.st.#s[a as usize] as u64;
                    }
                }
            });
            if p.block.is_some() {
                let blk = format_ident!("blk_{}", pi);
                let bt = format_ident!("bt_{}", pi);
                max_block = quote! { #max_block.max(g.#blk.iter().map(|b| b.1 as usize).max().unwrap_or(0)) };
                let lbase = format_ident!("lbase_{}", pi);
                let bgen = format_ident!("bgen_{}", pi);
                let agen = format_ident!("agen_{}", pi);
                let pr = format_ident!("pr_{}", pi);
                let pairs = format_ident!("pairs_{}", pi);
                let pt = format_ident!("pt_{}", pi);
                let lany = format_ident!("lany_{}", pi);
                let lin = format_ident!("lin_{}", pi);
                let lwe = format_ident!("__lwe_{}", pi);
                let pair_loops: TokenStream = self
                    .lin_partners(pi)
                    .into_iter()
                    .enumerate()
                    .map(|(qk, q)| {
                        let btq = format_ident!("bt_{}", q);
                        quote! {
                            for p in &g.#pairs[#qk][g.#pr[#qk][b] as usize..g.#pr[#qk][b + 1] as usize] {
                                let row = (st.#btq[p[0] as usize] - p[1]) as usize;
                                let t = &g.#pt[p[2] as usize + row * l..][..l];
                                for (x, y) in e.iter_mut().zip(t) { *x += *y; }
                            }
                        }
                    })
                    .collect();
                let block_update = |greedy: bool| {
                    let pick = if greedy {
                        quote! {
                            let mut best: Option<usize> = None;
                            for j in 0..l {
                                if e[j] > f64::NEG_INFINITY && best.is_none_or(|b| e[j] > e[b]) { best = Some(j); }
                            }
                            best
                        }
                    } else {
                        quote! { __rt::draw_block_memo(rng, e, memo.get_mut(g.#off + s0..g.#off + s0 + l).unwrap_or_default()) }
                    };
                    quote! {
                        for b in 0..g.#blk.len() {
                            let (s0, l) = g.#blk[b];
                            let (s0, l) = (s0 as usize, l as usize);
                            let cur = st.#bt[b] as usize;
                            st.#s[g.#unk[cur] as usize] = 0;
                            // Energies: constants, one table column per neighbour block,
                            // then the generic groundings of the atoms that have any.
                            let e = &mut scratch[..l];
                            e.copy_from_slice(&g.#lbase[s0..s0 + l]);
                            #pair_loops
                            if g.#lany[b] != 0 {
                                for (j, x) in e.iter_mut().enumerate() {
                                    *x += #lwe(g, st, &g.#lin[s0 + j]);
                                }
                            }
                            if g.#bgen[b] != 0 {
                                let mut need = 0usize;
                                let mut needed = 0usize;
                                for j in 0..l {
                                    if g.#agen[s0 + j] == 0 { continue; }
                                    let (d, h) = #delta(g, st, s0 + j);
                                    e[j] = if h & 1 != 0 { f64::NEG_INFINITY } else { e[j] + d };
                                    if h & 2 != 0 { needed += 1; need = j; }
                                }
                                if needed >= 1 {
                                    for j in 0..l {
                                        if needed > 1 || j != need { e[j] = f64::NEG_INFINITY; }
                                    }
                                }
                            }
                            let pick: Option<usize> = { #pick };
                            let on = match pick { Some(j) => s0 + j, None => cur };
                            st.#s[g.#unk[on] as usize] = 1;
                            st.#bt[b] = on as u32;
                        }
                    }
                };
                let upd = block_update(false);
                sweep.extend(upd);
                let upd = block_update(true);
                icm.extend(quote! {
                    {
                        let before = st.#bt.clone();
                        #upd
                        if st.#bt != before { changed = true; }
                    }
                });
            } else {
                let sing = format_ident!("sing_{}", pi);
                let draw = format_ident!("__draw_{}", pi);
                let meta = format_ident!("meta_{}", pi);
                let lin = format_ident!("lin_{}", pi);
                let fast0 = format_ident!("fast0_{}", pi);
                let fast1 = format_ident!("fast1_{}", pi);
                let rest = format_ident!("rest_{}", pi);
                let th = format_ident!("th_{}", pi);
                let fast1_loops = self
                    .lin_partners(pi)
                    .into_iter()
                    .enumerate()
                    .map(|(qk, q)| {
                        let sq = format_ident!("s_{}", q);
                        quote! {
                            for &[a, zero, u] in &g.#fast1[#qk] {
                                let t = g.#th.table[(zero + st.#sq[u as usize] as u32) as usize];
                                st.#s[a as usize] = __rt::draw_threshold32(rng, t) as u8;
                            }
                        }
                    });
                sweep.extend(quote! {
                    // The free atoms not in a hard cluster, class by class (see `__prepare`).
                    for &(a, t) in &g.#fast0 {
                        st.#s[a as usize] = __rt::draw_threshold32(rng, t) as u8;
                    }
                    #(#fast1_loops)*
                    for &mi in &g.#rest {
                        let mi = mi as usize;
                        let a = g.#lin[mi].idx as usize;
                        let new = #draw(g, st, mi, st.#s[a] != 0, rng);
                        st.#s[a] = new as u8;
                    }
                });
                icm.extend(quote! {
                    for &mi in &g.#sing {
                        let i = g.#meta[mi as usize].i as usize;
                        let (d, h) = #delta(g, st, i);
                        let a = g.#unk[i] as usize;
                        let cur = st.#s[a] != 0;
                        let new = match h { 0 => if d == 0.0 { cur } else { d > 0.0 }, 1 => false, 2 => true, _ => cur };
                        if new != cur { changed = true; }
                        st.#s[a] = new as u8;
                    }
                });
            }
        }
        // Set the MAP start from marginals.
        let mut from_marg = TokenStream::new();
        for (pi, p) in self.preds.iter().enumerate() {
            if !p.query {
                continue;
            }
            let unk = format_ident!("unk_{}", pi);
            let off = format_ident!("off_{}", pi);
            let s = format_ident!("s_{}", pi);
            if p.block.is_some() {
                let blk = format_ident!("blk_{}", pi);
                let bt = format_ident!("bt_{}", pi);
                from_marg.extend(quote! {
                    for b in 0..g.#blk.len() {
                        let (s0, l) = g.#blk[b];
                        let cur = st.#bt[b] as usize;
                        st.#s[g.#unk[cur] as usize] = 0;
                        let mut best = s0 as usize;
                        for j in s0 as usize..(s0 + l) as usize {
                            if probs[g.#off + j] > probs[g.#off + best] { best = j; }
                        }
                        st.#s[g.#unk[best] as usize] = 1;
                        st.#bt[b] = best as u32;
                    }
                });
            } else {
                from_marg.extend(quote! {
                    for i in 0..g.#unk.len() {
                        st.#s[g.#unk[i] as usize] = (probs[g.#off + i] >= 0.5) as u8;
                    }
                });
            }
        }
        quote! {
            /// One Gibbs chain of the compiled model.
            struct __Chain<'g> {
                g: &'g __Ground,
                st: __State,
                scratch: Vec<f64>,
                // Per block atom: its last energy and that energy's `exp` (see `draw_block_memo`).
                memo: Vec<[f64; 2]>,
            }
            impl<'g> __Chain<'g> {
                fn new(g: &'g __Ground, rng: &mut ::mln_runtime::Rng) -> Self {
                    let scratch = vec![0.0; (#max_block).max(g.clusters.iter().map(|c| 1usize << c.len()).max().unwrap_or(0))];
                    let memo = if #has_block { vec![[0.0, 1.0]; g.total] } else { Vec::new() };
                    let mut c = __Chain { g, st: __State::random(g, rng), scratch, memo };
                    // A few sweeps that let the hard formulas settle before burn-in counts.
                    for _ in 0..3 { ::mln_runtime::Chain::step(&mut c, rng); }
                    c
                }
            }
            #[inline(always)]
            fn __sweep(g: &__Ground, st: &mut __State, scratch: &mut [f64], memo: &mut [[f64; 2]], rng_out: &mut ::mln_runtime::Rng) {
                let _ = &memo;
                // A local copy keeps the generator's state in registers through the loops.
                let mut rng_local = rng_out.clone();
                let rng = &mut rng_local;
                #sweep
                if !g.clusters.is_empty() { __clusters(g, st, scratch, rng, false); }
                *rng_out = rng_local;
            }
            /// Iterated conditional modes: each atom (block) to its most probable value given
            /// the rest; true if something changed.
            fn __icm(g: &__Ground, st: &mut __State, scratch: &mut [f64]) -> bool {
                let mut changed = false;
                #icm
                if !g.clusters.is_empty() {
                    let mut rng = ::mln_runtime::Rng::new(0);
                    changed |= __clusters(g, st, scratch, &mut rng, true);
                }
                changed
            }
            fn __from_marginals(g: &__Ground, st: &mut __State, probs: &[f64]) {
                #from_marg
            }
            impl ::mln_runtime::Chain for __Chain<'_> {
                #[inline]
                fn step(&mut self, rng: &mut ::mln_runtime::Rng) {
                    __sweep(self.g, &mut self.st, &mut self.scratch, &mut self.memo, rng);
                }
                fn tally(&self, counts: &mut [u64]) {
                    let g = self.g;
                    #tally
                }
            }

            /// One Gibbs chain of the compiled model, driven sweep by sweep.
            pub struct Sampler {
                g: __Ground,
                st: __State,
                scratch: Vec<f64>,
                memo: Vec<[f64; 2]>,
                rng: ::mln_runtime::Rng,
            }
            impl Sampler {
                /// One sweep: every unknown atom (block, hard cluster) resampled once.
                #[inline]
                pub fn sweep(&mut self) {
                    __sweep(&self.g, &mut self.st, &mut self.scratch, &mut self.memo, &mut self.rng);
                }
                /// Unknown atoms, i.e. atom updates per sweep.
                pub fn unknown_atoms(&self) -> usize {
                    self.g.total
                }
                /// Adds the current state of every unknown atom to `counts` (length
                /// [`Sampler::unknown_atoms`]).
                pub fn tally(&self, counts: &mut [u64]) {
                    let c = __Chain { g: &self.g, st: self.st.clone(), scratch: Vec::new(), memo: Vec::new() };
                    ::mln_runtime::Chain::tally(&c, counts);
                }
            }

            /// The compiled model: weights are constants of the generated code.
            #[derive(Clone, Copy, Debug, Default)]
            pub struct Model;

            impl Model {
                /// The model (it has no run-time state).
                pub fn new() -> Self { Model }

                /// Gibbs marginals of every atom given `ev`, on the shared chain schedule
                /// (`cfg.chains` chains, seeded by `cfg.seed`). Panics if the evidence leaves a
                /// block with no possible value (see [`Model::try_gibbs`]).
                pub fn gibbs(&self, ev: &Evidence, cfg: &GibbsConfig) -> Marginals {
                    self.try_gibbs(ev, cfg).unwrap_or_else(|e| panic!("{e}"))
                }

                /// [`Model::gibbs`], returning evidence problems as errors.
                pub fn try_gibbs(&self, ev: &Evidence, cfg: &GibbsConfig) -> Result<Marginals, __rt::PrepareError> {
                    let g = __prepare(ev)?;
                    let raw = Self::run(&g, cfg);
                    Ok(Marginals { g, raw, store: ev.store.clone() })
                }

                fn run(g: &__Ground, cfg: &GibbsConfig) -> ::mln_runtime::Marginals {
                    let r: Result<_, ::std::convert::Infallible> = ::mln_runtime::run_chains(
                        cfg, g.total, |_, rng| Ok(__Chain::new(g, rng)), None);
                    match r { Ok(m) => m, Err(e) => match e {} }
                }

                /// One chain on `ev` seeded with `seed`, to drive sweep by sweep (benchmarks,
                /// custom schedules). Panics like [`Model::gibbs`].
                pub fn sampler(&self, ev: &Evidence, seed: u64) -> Sampler {
                    let g = __prepare(ev).unwrap_or_else(|e| panic!("{e}"));
                    let mut rng = ::mln_runtime::Rng::new(seed);
                    let (st, scratch, memo) = {
                        let c = __Chain::new(&g, &mut rng);
                        (c.st, c.scratch, c.memo)
                    };
                    Sampler { g, st, scratch, memo, rng }
                }

                /// A most probable world given `ev`: Gibbs marginals (a short run), rounded,
                /// then iterated conditional modes to a local optimum.
                pub fn map(&self, ev: &Evidence) -> World {
                    self.map_with(ev, &GibbsConfig { samples: 500, burn_in: 100, chains: 1, ..GibbsConfig::default() })
                }

                /// [`Model::map`] with the schedule of the marginal run.
                pub fn map_with(&self, ev: &Evidence, cfg: &GibbsConfig) -> World {
                    let g = __prepare(ev).unwrap_or_else(|e| panic!("{e}"));
                    let raw = Self::run(&g, cfg);
                    let mut rng = ::mln_runtime::Rng::new(cfg.seed);
                    let mut st = __State::random(&g, &mut rng);
                    let mut scratch = vec![0.0; { let g = &g; (#max_block).max(g.clusters.iter().map(|c| 1usize << c.len()).max().unwrap_or(0)) }];
                    __from_marginals(&g, &mut st, &raw.probs);
                    for _ in 0..100 {
                        if !__icm(&g, &mut st, &mut scratch) { break; }
                    }
                    World { g, st, store: ev.store.clone() }
                }
            }
        }
    }

    fn results(&self) -> TokenStream {
        let mut marg = TokenStream::new();
        let mut world = TokenStream::new();
        let mut by_name = TokenStream::new();
        let mut world_by_name = TokenStream::new();
        for (pi, p) in self.preds.iter().enumerate() {
            let acc = &p.acc;
            let ev = format_ident!("ev_{}", pi);
            let dims = format_ident!("dims_{}", pi);
            let pos = format_ident!("pos_{}", pi);
            let off = format_ident!("off_{}", pi);
            let s = format_ident!("s_{}", pi);
            let params: Vec<Ident> = (0..p.args.len()).map(|i| format_ident!("a{}", i)).collect();
            let idx_args: Vec<TokenStream> = params
                .iter()
                .map(|x| quote! { __rt::DomainValue::index(#x) as u32 })
                .collect();
            let prob_of = if p.query {
                quote! {
                    let k = self.g.#pos[i];
                    if k != u32::MAX { self.raw.probs[self.g.#off + k as usize] } else { (self.g.#ev[i] == 1) as u8 as f64 }
                }
            } else {
                quote! { (self.g.#ev[i] == 1) as u8 as f64 }
            };
            let val_of = if p.query {
                quote! { self.st.#s[i] == 1 }
            } else {
                quote! { self.g.#ev[i] == 1 }
            };
            by_name.extend(quote! {
                if pred == SCHEMA.predicates[#pi].name {
                    let i = __rt::dense_index(&ids, &self.g.#dims);
                    return Some({ #prob_of });
                }
            });
            world_by_name.extend(quote! {
                if pred == SCHEMA.predicates[#pi].name {
                    let i = __rt::dense_index(&ids, &self.g.#dims);
                    return Some({ #val_of });
                }
            });
            match p.block {
                None => {
                    let tys: Vec<&Ident> = p.args.iter().map(|&d| &self.doms[d].ty).collect();
                    let doc = format!("P({}(..)) given the evidence.", p.name);
                    let wdoc = format!("The value of `{}(..)` in this world.", p.name);
                    marg.extend(quote! {
                        #[doc = #doc]
                        pub fn #acc(&self, #(#params: #tys),*) -> f64 {
                            let i = __rt::dense_index(&[#(#idx_args),*], &self.g.#dims);
                            #prob_of
                        }
                    });
                    world.extend(quote! {
                        #[doc = #wdoc]
                        pub fn #acc(&self, #(#params: #tys),*) -> bool {
                            let i = __rt::dense_index(&[#(#idx_args),*], &self.g.#dims);
                            #val_of
                        }
                    });
                }
                Some(b) => {
                    let others: Vec<usize> = (0..p.args.len()).filter(|&i| i != b).collect();
                    let oparams: Vec<&Ident> = others.iter().map(|&i| &params[i]).collect();
                    let otys: Vec<&Ident> =
                        others.iter().map(|&i| &self.doms[p.args[i]].ty).collect();
                    let vty = &self.doms[p.args[b]].ty;
                    let full: Vec<TokenStream> = (0..p.args.len())
                        .map(|i| {
                            if i == b {
                                quote! { j as u32 }
                            } else {
                                let x = &params[i];
                                quote! { __rt::DomainValue::index(#x) as u32 }
                            }
                        })
                        .collect();
                    let doc = format!(
                        "The distribution of the `!` argument of `{}(..)` given the evidence.",
                        p.name
                    );
                    let wdoc = format!(
                        "The value of the `!` argument of `{}(..)` in this world.",
                        p.name
                    );
                    marg.extend(quote! {
                        #[doc = #doc]
                        pub fn #acc(&self, #(#oparams: #otys),*) -> Distribution<#vty> {
                            let probs = (0..self.g.#dims[#b]).map(|j| {
                                let i = __rt::dense_index(&[#(#full),*], &self.g.#dims);
                                #prob_of
                            }).collect();
                            Distribution::from_probs(probs)
                        }
                    });
                    world.extend(quote! {
                        #[doc = #wdoc]
                        pub fn #acc(&self, #(#oparams: #otys),*) -> #vty {
                            for j in 0..self.g.#dims[#b] {
                                let i = __rt::dense_index(&[#(#full),*], &self.g.#dims);
                                if #val_of { return <#vty as __rt::DomainValue>::from_index(j); }
                            }
                            <#vty as __rt::DomainValue>::from_index(0)
                        }
                    });
                }
            }
        }
        quote! {
            /// Marginal probabilities given the evidence: one accessor per predicate.
            pub struct Marginals {
                g: __Ground,
                raw: ::mln_runtime::Marginals,
                store: __rt::EvidenceStore,
            }
            impl Marginals {
                #marg
                /// The probability of `pred(args)` by names (`None` for an unknown name).
                pub fn by_name(&self, pred: &str, args: &[&str]) -> Option<f64> {
                    let ids = __ids_by_name(&self.store, pred, args)?;
                    #by_name
                    None
                }
                /// The shared result type: probabilities of the unknown atoms, tallies, R-hat.
                pub fn raw(&self) -> &::mln_runtime::Marginals { &self.raw }
            }
            /// The constant ids of `pred(args)` given by names, if the predicate, the arity and
            /// every constant are known.
            fn __ids_by_name(store: &__rt::EvidenceStore, pred: &str, args: &[&str]) -> Option<Vec<u32>> {
                let p = SCHEMA.predicates.iter().position(|p| p.name == pred)?;
                let ds = SCHEMA.predicates[p].args;
                if ds.len() != args.len() { return None; }
                args.iter().zip(ds).map(|(a, &d)| store.domains[d].get(a)).collect()
            }
            /// A complete world (the MAP state): one accessor per predicate.
            pub struct World {
                g: __Ground,
                st: __State,
                store: __rt::EvidenceStore,
            }
            impl World {
                #world
                /// The truth of `pred(args)` in this world by names (`None` for an unknown
                /// name).
                pub fn by_name(&self, pred: &str, args: &[&str]) -> Option<bool> {
                    let ids = __ids_by_name(&self.store, pred, args)?;
                    #world_by_name
                    None
                }
            }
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

/// `def` with each constant replaced by a fresh free variable (appended to its variables, in
/// order of appearance), and the constants' ids: the shape shared by a formula family.
fn abstract_constants(def: &FormulaDef) -> (FormulaDef, Vec<u32>) {
    fn walk(f: &mut Formula, vars: &mut Vec<mln_syntax::Variable>, consts: &mut Vec<u32>) {
        let mut term = |t: &mut Term, vars: &mut Vec<mln_syntax::Variable>| {
            if let Term::Const { domain, id } = *t {
                *t = Term::Var(VarId(vars.len() as u32));
                vars.push(mln_syntax::Variable {
                    name: format!("k{}", consts.len()),
                    domain,
                    per_constant: false,
                    quantified: false,
                });
                consts.push(id.0);
            }
        };
        match f {
            Formula::Atom(a) => a.args.iter_mut().for_each(|t| term(t, vars)),
            Formula::Equal(l, r) => {
                term(l, vars);
                term(r, vars);
            }
            Formula::Not(g) => walk(g, vars, consts),
            Formula::And(gs) | Formula::Or(gs) => gs.iter_mut().for_each(|g| walk(g, vars, consts)),
            Formula::Implies(a, b) | Formula::Equiv(a, b) => {
                walk(a, vars, consts);
                walk(b, vars, consts);
            }
            Formula::Exists(_, b) | Formula::Forall(_, b) => walk(b, vars, consts),
        }
    }
    let mut out = def.clone();
    let mut consts = Vec::new();
    walk(&mut out.formula, &mut out.variables, &mut consts);
    out.weight = Weight::Unspecified;
    out.span = None;
    (out, consts)
}

/// The constant id at argument `d` of an occurrence, if it is a constant.
fn target_const(o: &Occ, d: usize) -> Option<u32> {
    match o.args.get(d) {
        Some(Term::Const { id, .. }) => Some(id.0),
        _ => None,
    }
}

fn collect_occs(f: &Formula, quantified: bool, out: &mut Vec<Occ>) {
    match f {
        Formula::Atom(a) => out.push(Occ {
            pred: a.predicate.index(),
            args: a.args.clone(),
            quantified,
        }),
        Formula::Equal(..) => {}
        Formula::Not(g) => collect_occs(g, quantified, out),
        Formula::And(gs) | Formula::Or(gs) => {
            gs.iter().for_each(|g| collect_occs(g, quantified, out))
        }
        Formula::Implies(a, b) | Formula::Equiv(a, b) => {
            collect_occs(a, quantified, out);
            collect_occs(b, quantified, out);
        }
        Formula::Exists(_, b) | Formula::Forall(_, b) => collect_occs(b, true, out),
    }
}

/// The constant value of `f` when atom occurrence `j` is false, whatever the other atoms are
/// (`None` if it still depends on them). `counter` numbers occurrences in pre-order.
fn fixed_when_false(f: &Formula, j: usize, counter: &mut usize) -> Option<bool> {
    match f {
        Formula::Atom(_) => {
            let me = *counter;
            *counter += 1;
            if me == j { Some(false) } else { None }
        }
        Formula::Equal(l, r) => (l == r).then_some(true),
        Formula::Not(g) => fixed_when_false(g, j, counter).map(|b| !b),
        Formula::And(gs) => {
            let vals: Vec<_> = gs.iter().map(|g| fixed_when_false(g, j, counter)).collect();
            if vals.contains(&Some(false)) {
                Some(false)
            } else if vals.iter().all(|v| *v == Some(true)) {
                Some(true)
            } else {
                None
            }
        }
        Formula::Or(gs) => {
            let vals: Vec<_> = gs.iter().map(|g| fixed_when_false(g, j, counter)).collect();
            if vals.contains(&Some(true)) {
                Some(true)
            } else if vals.iter().all(|v| *v == Some(false)) {
                Some(false)
            } else {
                None
            }
        }
        Formula::Implies(a, b) => {
            let (x, y) = (
                fixed_when_false(a, j, counter),
                fixed_when_false(b, j, counter),
            );
            match (x, y) {
                (Some(false), _) | (_, Some(true)) => Some(true),
                (Some(true), Some(false)) => Some(false),
                _ => None,
            }
        }
        Formula::Equiv(a, b) => {
            let (x, y) = (
                fixed_when_false(a, j, counter),
                fixed_when_false(b, j, counter),
            );
            match (x, y) {
                (Some(x), Some(y)) => Some(x == y),
                _ => None,
            }
        }
        Formula::Exists(_, b) | Formula::Forall(_, b) => fixed_when_false(b, j, counter),
    }
}
