//! Emission of the result types: `Marginals` and `World`, one accessor per predicate.

use super::*;

impl Gen<'_> {
    /// `Marginals` and `World`, with their accessors.
    pub(super) fn results(&self) -> TokenStream {
        let mut marg = TokenStream::new();
        let mut world = TokenStream::new();
        let mut by_name = TokenStream::new();
        let mut world_by_name = TokenStream::new();
        for pi in 0..self.preds.len() {
            let [m, w, bm, bw] = self.accessors(pi);
            marg.extend(m);
            world.extend(w);
            by_name.extend(bm);
            world_by_name.extend(bw);
        }
        quote! {
            /// Marginal probabilities given the evidence: one accessor per predicate.
            pub struct Marginals {
                g: ::std::sync::Arc<__Ground>,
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

    /// Predicate `pi`'s accessors on `Marginals` and `World`, and its arms of their
    /// `by_name`s.
    fn accessors(&self, pi: usize) -> [TokenStream; 4] {
        let mut marg = TokenStream::new();
        let mut world = TokenStream::new();
        let p = &self.preds[pi];
        let acc = &p.acc;
        let ev = &self.ids.preds[pi].ev;
        let dims = &self.ids.preds[pi].dims;
        let pos = &self.ids.preds[pi].pos;
        let off = &self.ids.preds[pi].off;
        let s = &self.ids.preds[pi].s;
        let params: Vec<Ident> = (0..p.args.len()).map(param_ident).collect();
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
        let by_name = quote! {
            if pred == SCHEMA.predicates[#pi].name {
                let i = __rt::dense_index(&ids, &self.g.#dims);
                return Some({ #prob_of });
            }
        };
        let world_by_name = quote! {
            if pred == SCHEMA.predicates[#pi].name {
                let i = __rt::dense_index(&ids, &self.g.#dims);
                return Some({ #val_of });
            }
        };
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
                let otys: Vec<&Ident> = others.iter().map(|&i| &self.doms[p.args[i]].ty).collect();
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
        [marg, world, by_name, world_by_name]
    }
}
