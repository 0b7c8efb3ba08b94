//! Emission of the hard clusters: their computation in `__prepare` and the joint update.

use super::*;

impl Gen<'_> {
    /// The hard-cluster computation of `__prepare`, and the functions that reach an unknown
    /// atom of any predicate by its global id.
    pub(super) fn cluster_parts(&self) -> (TokenStream, TokenStream) {
        let mut links = TokenStream::new();
        for (pl, plan) in self.plans.iter().enumerate() {
            if !plan.dynamic || matches!(self.forms[plan.f].kind, Kind::Soft(_) | Kind::SoftTable) {
                continue;
            }
            let c = &self.ids.plans[pl].c;
            let unk = &self.ids.preds[plan.pred].unk;
            let uarg = &self.ids.preds[plan.pred].uarg;
            let off = &self.ids.preds[plan.pred].off;
            let lf = &self.ids.plans[pl].links;
            let w = plan.loop_vars.len();
            for c in [c, &self.ids.plans[pl].ca] {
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
            let unk = &self.ids.preds[pi].unk;
            let off = &self.ids.preds[pi].off;
            let pos = &self.ids.preds[pi].pos;
            let s = &self.ids.preds[pi].s;
            let delta = &self.ids.preds[pi].delta;
            gid_arms.extend(quote! { #pi => g.#off + g.#pos[idx] as usize, });
            if p.block.is_some() {
                blocks
                    .extend(quote! { for i in 0..g.#unk.len() { __in_block[g.#off + i] = true; } });
            } else {
                let sing = &self.ids.preds[pi].sing;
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
            /// The chain state as the runtime's joint update of hard clusters sees it (atoms by
            /// global id).
            struct __Joint<'a> { g: &'a __Ground, st: &'a mut __State }
            impl __rt::JointAtoms for __Joint<'_> {
                #[inline]
                fn log_odds(&mut self, a: u32) -> f64 { __delta_any(self.g, self.st, a as usize).0 }
                #[inline]
                fn value(&self, a: u32) -> bool { __get_any(self.g, self.st, a as usize) }
                #[inline]
                fn flip(&mut self, a: u32) {
                    let cur = __get_any(self.g, self.st, a as usize);
                    __set_any(self.g, self.st, a as usize, !cur);
                }
                #[inline]
                fn feasible(&self, atoms: &[u32]) -> bool {
                    atoms.iter().all(|&a| {
                        let (_, h) = __delta_any(self.g, self.st, a as usize);
                        h & (if __get_any(self.g, self.st, a as usize) { 1 } else { 2 }) == 0
                    })
                }
            }
            /// Resamples (or with `greedy`, maximises) the atoms of each hard cluster jointly.
            fn __clusters(g: &__Ground, st: &mut __State, scratch: &mut [f64], rng: &mut ::mln_runtime::Rng, greedy: bool) -> bool {
                __rt::resample_clusters(&mut __Joint { g, st }, &g.clusters, scratch, rng, greedy)
            }
        };
        (clusters, any_fns)
    }

    /// Adds a folded grounding's `t`/`f` to the atom's constant part.
    pub(super) fn fold_const(
        &self,
        plan: &Plan,
        base: TokenStream,
        hc: TokenStream,
    ) -> TokenStream {
        match self.forms[plan.f].kind {
            Kind::Soft(w) => quote! { #base += #w * ((t as i32 - f as i32) as f64); },
            Kind::SoftTable => {
                let wt = &self.ids.forms[plan.f].weights;
                quote! { #base += #wt[item[0] as usize] * ((t as i32 - f as i32) as f64); }
            }
            Kind::HardTrue => quote! { #hc |= (!t) as u8 | (((!f) as u8) << 1); },
            Kind::HardFalse => quote! { #hc |= (t as u8) | ((f as u8) << 1); },
        }
    }
}
