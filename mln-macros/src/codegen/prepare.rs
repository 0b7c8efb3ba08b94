//! Emission of `__prepare`: the prepared grounding `__Ground`, the chain state `__State`, the
//! evidence arrays, join indexes and per-atom grounding caches.

use super::*;
/// The pieces of `__prepare` and of the structs it fills, collected predicate by predicate.
#[derive(Default)]
struct Parts {
    /// Fields of `__Ground`.
    fields: TokenStream,
    /// Fields of `__State`.
    st_fields: TokenStream,
    /// The body of `__State::random`: each query predicate's random start.
    st_init: TokenStream,
    /// The fields of `__State::evidence`: each from the evidence.
    st_from_ev: TokenStream,
    /// The statements of `__prepare` before `__Ground` exists.
    prep: TokenStream,
    /// The field initialisers of `__Ground`.
    prep_fill: TokenStream,
}

impl Gen<'_> {
    pub(super) fn n_expr(&self, d: usize) -> TokenStream {
        quote! { g.n[#d] }
    }

    /// `__Ground`, `__State` and `__prepare`.
    pub(super) fn ground(&self) -> TokenStream {
        let mut parts = Parts::default();
        if self.preds.iter().any(|p| p.block.is_some()) {
            // Whatever the world assumption, a block given all false has no value to be true.
            parts
                .prep
                .extend(quote! { ev.store.check_false_blocks()?; });
        }
        for (pi, p) in self.preds.iter().enumerate() {
            self.evidence_parts(pi, &mut parts);
            if p.query {
                self.unknown_parts(pi, &mut parts);
                self.record_parts(pi, &mut parts);
            }
        }
        let Parts {
            fields,
            prep,
            prep_fill,
            ..
        } = &mut parts;
        for (ip, (pred, bound)) in self.indexes.iter().enumerate() {
            let name = &self.ids.indexes[ip];
            let ev = &self.ids.preds[*pred].ev;
            let dims = &self.ids.preds[*pred].dims;
            fields.extend(quote! { #name: __rt::Csr, });
            prep.extend(quote! { let #name = __rt::build_index(&#ev, &#dims, &[#(#bound),*]); });
            prep_fill.extend(quote! { #name, });
        }
        // Only plans whose groundings can touch another unknown atom cache any.
        for (pl, _) in self.plans.iter().enumerate().filter(|(_, p)| p.dynamic) {
            let c = &self.ids.plans[pl].c;
            let ca = &self.ids.plans[pl].ca;
            fields.extend(quote! { #c: __rt::Csr, #ca: __rt::Csr, });
            prep_fill.extend(quote! { #c: __rt::Csr::default(), #ca: __rt::Csr::default(), });
        }
        let caches = self.caches();
        self.ground_impl(parts, caches)
    }

    /// The evidence array of predicate `pi` (and the closed-block check of a closed `!`
    /// predicate that formulas read).
    fn evidence_parts(&self, pi: usize, parts: &mut Parts) {
        let Parts {
            fields,
            prep,
            prep_fill,
            ..
        } = parts;
        let p = &self.preds[pi];
        let a = p.args.len();
        let dims = &self.ids.preds[pi].dims;
        let ev = &self.ids.preds[pi].ev;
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
    }

    /// The unknown atoms of query predicate `pi`: their indexes, arguments, constant parts,
    /// blocks, and the state's field.
    fn unknown_parts(&self, pi: usize, parts: &mut Parts) {
        let Parts {
            fields,
            st_fields,
            st_init,
            st_from_ev,
            prep,
            prep_fill,
        } = parts;
        let p = &self.preds[pi];
        let a = p.args.len();
        let name = &p.name;
        let dims = &self.ids.preds[pi].dims;
        let ev = &self.ids.preds[pi].ev;
        let unk = &self.ids.preds[pi].unk;
        let uarg = &self.ids.preds[pi].uarg;
        let base = &self.ids.preds[pi].base;
        let hc = &self.ids.preds[pi].hc;
        let pos = &self.ids.preds[pi].pos;
        let off = &self.ids.preds[pi].off;
        let st = &self.ids.preds[pi].s;
        fields.extend(quote! {
            #unk: Vec<u32>, #uarg: Vec<[u32; #a]>, #base: Vec<f64>, #hc: Vec<u8>,
            #pos: Vec<u32>, #off: usize,
        });
        st_fields.extend(quote! { #st: Vec<u8>, });
        st_from_ev.extend(quote! { #st: g.#ev.clone(), });
        if let Some(b) = p.block {
            let blk = &self.ids.preds[pi].blk;
            let bt = &self.ids.preds[pi].bt;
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
            let bof = &self.ids.preds[pi].bof;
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
    }

    /// The record fields of query predicate `pi`, filled when the records are packed (see
    /// [`Gen::tables`]).
    fn record_parts(&self, pi: usize, parts: &mut Parts) {
        let Parts {
            fields, prep_fill, ..
        } = parts;
        let p = &self.preds[pi];
        let meta = &self.ids.preds[pi].meta;
        let items = &self.ids.preds[pi].items;
        let mty = &self.ids.preds[pi].mty;
        let mpos = &self.ids.preds[pi].mpos;
        fields.extend(quote! { #meta: Vec<#mty>, #items: Vec<u32>, #mpos: Vec<u32>, });
        prep_fill.extend(quote! { #meta: Vec::new(), #items: Vec::new(), #mpos: Vec::new(), });
        // Linear neighbours (see `__rt::LinearGroup`), filled when the records are
        // packed.
        let lbase = &self.ids.preds[pi].lbase;
        fields.extend(quote! { #lbase: Vec<f64>, });
        prep_fill.extend(quote! { #lbase: Vec::new(), });
        if p.block.is_none() {
            let lin = &self.ids.preds[pi].lin;
            let lgrp = &self.ids.preds[pi].lgrp;
            let lent = &self.ids.preds[pi].lent;
            let lty = &self.ids.preds[pi].lty;
            fields.extend(
                quote! { #lin: Vec<#lty>, #lgrp: Vec<__rt::LinearGroup>, #lent: Vec<u32>, },
            );
            prep_fill.extend(quote! { #lin: Vec::new(), #lgrp: Vec::new(), #lent: Vec::new(), });
        } else {
            let nb = self.lin_partners(pi).len();
            let lin = &self.ids.preds[pi].lin;
            let lgrp = &self.ids.preds[pi].lgrp;
            let lent = &self.ids.preds[pi].lent;
            let lany = &self.ids.preds[pi].lany;
            let lty = &self.ids.preds[pi].lty;
            fields.extend(quote! {
                #lin: Vec<#lty>, #lgrp: Vec<__rt::LinearGroup>, #lent: Vec<u32>, #lany: Vec<u8>,
            });
            prep_fill.extend(quote! {
                #lin: Vec::new(), #lgrp: Vec::new(), #lent: Vec::new(), #lany: Vec::new(),
            });
            let agen = &self.ids.preds[pi].agen;
            let bgen = &self.ids.preds[pi].bgen;
            let pr = &self.ids.preds[pi].pr;
            let pairs = &self.ids.preds[pi].pairs;
            let pt = &self.ids.preds[pi].pt;
            let xp = &self.ids.preds[pi].xp;
            fields.extend(quote! {
                #agen: Vec<u8>, #bgen: Vec<u8>, #pr: [Vec<u32>; #nb],
                #pairs: [Vec<[u32; 3]>; #nb], #pt: Vec<f64>, #xp: __rt::BlockProducts,
            });
            prep_fill.extend(quote! {
                #agen: Vec::new(), #bgen: Vec::new(), #pr: Default::default(),
                #pairs: Default::default(), #pt: Vec::new(), #xp: Default::default(),
            });
        }
        if p.block.is_none() {
            let sing = &self.ids.preds[pi].sing;
            let th = &self.ids.preds[pi].th;
            let k = self.soft_slots(pi).len();
            fields.extend(quote! { #sing: Vec<u32>, #th: __rt::Thresholds<#k>, });
            prep_fill.extend(quote! { #sing: Vec::new(), #th: Default::default(), });
            let nq = self.lin_partners(pi).len();
            let fast0 = &self.ids.preds[pi].fast0;
            let fast1 = &self.ids.preds[pi].fast1;
            let rest = &self.ids.preds[pi].rest;
            let fastn = &self.ids.preds[pi].fastn;
            let fent = &self.ids.preds[pi].fent;
            let fastc = &self.ids.preds[pi].fastc;
            let fcent = &self.ids.preds[pi].fcent;
            let fcrun = &self.ids.preds[pi].fcrun;
            let w = 2 + 2 * nq;
            fields.extend(quote! {
                #fast0: Vec<(u32, u32)>, #fast1: [Vec<[u32; 4]>; #nq], #rest: Vec<u32>,
                #fastn: Vec<[u32; #w]>, #fent: [Vec<u32>; #nq],
                #fastc: [Vec<[u32; #w]>; #nq], #fcent: [Vec<u32>; #nq],
                #fcrun: [Vec<(u32, u32)>; #nq],
            });
            prep_fill.extend(quote! {
                #fast0: Vec::new(), #fast1: Default::default(), #rest: Vec::new(),
                #fastn: Vec::new(), #fent: Default::default(),
                #fastc: Default::default(), #fcent: Default::default(),
                #fcrun: Default::default(),
            });
        }
    }

    /// Caches and constant parts, plan by plan: every grounding of every unknown atom either
    /// folded into the atom's constant log-odds and hard flags, or cached (plain or aliasing).
    fn caches(&self) -> TokenStream {
        let mut caches = TokenStream::new();
        for (pl, plan) in self.plans.iter().enumerate() {
            let c = &self.ids.plans[pl].c;
            let ca = &self.ids.plans[pl].ca;
            let aliasf = &self.ids.plans[pl].alias;
            let unk = &self.ids.preds[plan.pred].unk;
            let uarg = &self.ids.preds[plan.pred].uarg;
            let base = &self.ids.preds[plan.pred].base;
            let hc = &self.ids.preds[plan.pred].hc;
            let join = &self.ids.plans[pl].join;
            let dynf = &self.ids.plans[pl].dynf;
            let eval = &self.ids.plans[pl].eval;
            let w = plan.loop_vars.len();
            let fold = self.fold_const(plan, quote! { __base[i] }, quote! { __hc[i] });
            if !plan.dynamic {
                // Every grounding folds: no cache, no dynamic test.
                caches.extend(quote! {
                    {
                        let mut __base = ::std::mem::take(&mut g.#base);
                        let mut __hc = ::std::mem::take(&mut g.#hc);
                        {
                            let g = &g;
                            let st = &__st0;
                            for i in 0..g.#unk.len() {
                                let a = &g.#uarg[i];
                                #join(g, a, &mut |item: &[u32]| {
                                    let t = #eval(g, st, a, item, true);
                                    let f = #eval(g, st, a, item, false);
                                    #fold
                                });
                            }
                        }
                        g.#base = __base;
                        g.#hc = __hc;
                    }
                });
                continue;
            }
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
        caches
    }

    /// The assembled items: `__Ground`, `__State`, `__prepare`.
    fn ground_impl(&self, parts: Parts, caches: TokenStream) -> TokenStream {
        let Parts {
            fields,
            st_fields,
            st_init,
            st_from_ev,
            prep,
            prep_fill,
        } = parts;
        let nd = self.doms.len();
        let sizes = self.doms.iter().enumerate().map(|(i, d)| {
            if d.is_enum {
                let n = d.consts.len();
                quote! { #n }
            } else {
                quote! { ev.store.domain_size(#i) }
            }
        });
        let st_names: Vec<&Ident> = self
            .preds
            .iter()
            .enumerate()
            .filter(|(_, p)| p.query)
            .flat_map(|(i, p)| {
                let mut v = vec![&self.ids.preds[i].s];
                if p.block.is_some() {
                    v.push(&self.ids.preds[i].bt);
                }
                v
            })
            .collect();
        let (clusters, any_fns) = self.cluster_parts();
        let (groups, group_fns) = self.group_parts();
        let (groups_field, groups_init) = if self.has_groups() {
            (
                quote! {
                    /// Groups of linked units (blocks, free atoms), resampled jointly (see
                    /// `__rt::block_groups`).
                    groups: Vec<Vec<u32>>,
                },
                quote! { groups: Vec::new(), },
            )
        } else {
            (TokenStream::new(), TokenStream::new())
        };
        let tables = self.tables();
        let meta_defs = self.meta_defs();
        quote! {
            /// Everything inference needs about one evidence, prepared once (public only as
            /// the parameter of `Sampler`).
            #[doc(hidden)]
            pub struct __Ground {
                n: [usize; #nd],
                total: usize,
                /// Sets of unknown atoms tied by hard formulas, resampled jointly (ids as in
                /// the tallies).
                clusters: Vec<Vec<u32>>,
                #groups_field
                #fields
            }
            #any_fns
            #group_fns
            #meta_defs
            /// A chain's world: the values of the query predicates' atoms.
            #[doc(hidden)]
            #[derive(Clone)]
            pub struct __State { #st_fields }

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
                let mut g = __Ground { n: g_n, total: __total, clusters: Vec::new(), #groups_init #prep_fill };
                let __st0 = __State::evidence(&g);
                #caches
                #clusters
                #groups
                #tables
                Ok(g)
            }
            /// Domain sizes, for the dims of `__prepare` before the grounding exists.
            struct __N { n: [usize; #nd] }
        }
    }
}
