//! Emission of the typed API: the schema, one type per domain and predicate, `Evidence`.

use super::*;

impl Gen<'_> {
    pub(super) fn schema(&self) -> TokenStream {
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

    pub(super) fn types(&self) -> TokenStream {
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

    pub(super) fn evidence(&self) -> TokenStream {
        let ctors = self.doms.iter().enumerate().filter(|(_, d)| !d.is_enum).map(|(i, d)| {
            let ctor = &d.ctor;
            let ty = &d.ty;
            let doc = format!("The `{}` constant called `name` (the same name gives the same value).", d.name);
            let name_fn = &d.name_of;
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
}
