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

    /// The `!` query predicates, in model order (the order of their blocks among the units of
    /// `__rt::block_groups`).
    fn block_preds(&self) -> Vec<usize> {
        (0..self.preds.len())
            .filter(|&pi| self.preds[pi].query && self.preds[pi].block.is_some())
            .collect()
    }

    /// The groups of linked blocks (see `mln_runtime::compiled::block_groups`): their
    /// computation in `__prepare` (from every dynamic grounding's links, before the caches are
    /// packed), and the functions of their joint update. Empty for a model without groundings
    /// that link a block to another unknown atom (see [`Gen::has_groups`]).
    pub(super) fn group_parts(&self) -> (TokenStream, TokenStream) {
        if !self.has_groups() {
            return (TokenStream::new(), TokenStream::new());
        }
        let bps = self.block_preds();
        let nbp = bps.len();
        let mut offsets = TokenStream::new();
        let mut sizes = TokenStream::new();
        let mut unit_arms = TokenStream::new();
        for (k, &pi) in bps.iter().enumerate() {
            let blk = &self.ids.preds[pi].blk;
            let k1 = k + 1;
            offsets.extend(quote! { o[#k1] = o[#k] + g.#blk.len(); });
            sizes.extend(quote! { __bs.extend(g.#blk.iter().map(|b| b.1 as usize)); });
        }
        for (pi, p) in self.preds.iter().enumerate() {
            if !p.query {
                continue;
            }
            let pos = &self.ids.preds[pi].pos;
            let arm = match bps.iter().position(|&q| q == pi) {
                Some(k) => {
                    let bof = &self.ids.preds[pi].bof;
                    quote! { #pi => o[#k] + g.#bof[g.#pos[idx] as usize] as usize, }
                }
                None => {
                    let off = &self.ids.preds[pi].off;
                    quote! { #pi => o[#nbp] + g.#off + g.#pos[idx] as usize, }
                }
            };
            unit_arms.extend(arm);
        }
        let mut links = TokenStream::new();
        for (pl, plan) in self.plans.iter().enumerate() {
            if !plan.dynamic {
                continue;
            }
            let unk = &self.ids.preds[plan.pred].unk;
            let uarg = &self.ids.preds[plan.pred].uarg;
            let me = match bps.iter().position(|&q| q == plan.pred) {
                Some(k) => {
                    let bof = &self.ids.preds[plan.pred].bof;
                    quote! { (__o[#k] + g.#bof[i] as usize) as u32 }
                }
                None => {
                    let off = &self.ids.preds[plan.pred].off;
                    quote! { (__o[#nbp] + g.#off + i) as u32 }
                }
            };
            let lf = &self.ids.plans[pl].links;
            let w = plan.loop_vars.len();
            for c in [&self.ids.plans[pl].c, &self.ids.plans[pl].ca] {
                let iter = if w == 0 {
                    quote! { (0..g.#c.count(i)).map(|_| &[][..]) }
                } else {
                    quote! { g.#c.run(i).chunks_exact(#w) }
                };
                links.extend(quote! {
                    for i in 0..g.#unk.len() {
                        let a = &g.#uarg[i];
                        let me = #me;
                        for item in #iter {
                            #lf(&g, a, item, &mut |q, idx| __gl.push((me, __unit(&g, &__o, q, idx))));
                        }
                    }
                });
            }
        }
        let prepare = quote! {
            {
                let __o = __block_units(&g);
                let mut __gl: Vec<(u32, u32)> = Vec::new();
                #links
                let mut __bs: Vec<usize> = Vec::with_capacity(__o[#nbp]);
                #sizes
                g.groups = __rt::block_groups(&__bs, g.total, &__gl);
            }
        };
        let fns = self.group_fns(&bps, offsets, unit_arms);
        (prepare, fns)
    }

    /// The functions of the joint update of groups: units by number, each block's energies,
    /// the state as `__rt::JointUnits`, and `__groups`.
    fn group_fns(
        &self,
        bps: &[usize],
        offsets: TokenStream,
        unit_arms: TokenStream,
    ) -> TokenStream {
        let nbp = bps.len();
        let nbp1 = nbp + 1;
        let mut energy_fns = TokenStream::new();
        let mut radix = TokenStream::new();
        let mut digit = TokenStream::new();
        let mut step = TokenStream::new();
        let mut put = TokenStream::new();
        let mut ok = TokenStream::new();
        for (k, &pi) in bps.iter().enumerate() {
            let k1 = k + 1;
            let blk = &self.ids.preds[pi].blk;
            let bt = &self.ids.preds[pi].bt;
            let s = &self.ids.preds[pi].s;
            let unk = &self.ids.preds[pi].unk;
            let bgen = &self.ids.preds[pi].bgen;
            let ben = &self.ids.preds[pi].benergy;
            let energy = self.block_energy(pi, true);
            energy_fns.extend(quote! {
                /// The soft energies of block `b`'s values given the rest of the state (into
                /// `e`), and the values a hard formula forbids (bit `j`: value `j`; blocks of at
                /// most 64 values).
                fn #ben(g: &__Ground, st: &mut __State, b: usize, e: &mut [f64]) -> u64 {
                    let (s0, l) = g.#blk[b];
                    let (s0, l) = (s0 as usize, l as usize);
                    let cur = st.#bt[b] as usize;
                    st.#s[g.#unk[cur] as usize] = 0;
                    let e = &mut e[..l];
                    let mut bad = 0u64;
                    {
                        let st = &*st;
                        #energy
                    }
                    st.#s[g.#unk[cur] as usize] = 1;
                    bad
                }
            });
            let at = quote! { let b = u - self.o[#k]; let (s0, l) = g.#blk[b]; let (s0, l) = (s0 as usize, l as usize); };
            let mv = quote! {
                let cur = self.st.#bt[b] as usize;
                self.st.#s[g.#unk[cur] as usize] = 0;
                self.st.#s[g.#unk[s0 + v] as usize] = 1;
                self.st.#bt[b] = (s0 + v) as u32;
            };
            radix.extend(
                quote! { if u < self.o[#k1] { return self.g.#blk[u - self.o[#k]].1 as usize; } },
            );
            digit.extend(quote! { if u < self.o[#k1] { let g = self.g; #at return self.st.#bt[b] as usize - s0; } });
            step.extend(quote! {
                if u < self.o[#k1] {
                    let g = self.g;
                    #at
                    #ben(g, self.st, b, &mut self.e);
                    *energy += self.e[v] - self.e[self.st.#bt[b] as usize - s0];
                    #mv
                    return;
                }
            });
            put.extend(quote! { if u < self.o[#k1] { let g = self.g; #at #mv return; } });
            ok.extend(quote! {
                if u < self.o[#k1] {
                    let g = self.g;
                    #at
                    if g.#bgen[b] == 0 { return true; }
                    let bad = #ben(g, self.st, b, &mut self.e);
                    return bad >> (self.st.#bt[b] as usize - s0) & 1 == 0;
                }
            });
        }
        quote! {
            /// The first unit (see `__rt::block_groups`) of each `!` predicate's blocks; the last
            /// entry is the number of blocks, and free atom `gid` is unit `blocks + gid`.
            fn __block_units(g: &__Ground) -> [usize; #nbp1] {
                let mut o = [0usize; #nbp1];
                #offsets
                o
            }
            /// The unit of unknown atom `idx` (dense index) of query predicate `q`.
            fn __unit(g: &__Ground, o: &[usize; #nbp1], q: usize, idx: usize) -> u32 {
                (match q { #unit_arms _ => unreachable!() }) as u32
            }
            #energy_fns
            /// The chain state as the runtime's joint update of groups sees it (units by number).
            struct __Units<'a> { g: &'a __Ground, st: &'a mut __State, o: [usize; #nbp1], e: [f64; 64] }
            impl __Units<'_> {
                /// Whether the hard formulas around unit `u` hold.
                fn unit_ok(&mut self, u: usize) -> bool {
                    #ok
                    let a = u - self.o[#nbp];
                    let (_, h) = __delta_any(self.g, self.st, a);
                    h & (if __get_any(self.g, self.st, a) { 1 } else { 2 }) == 0
                }
            }
            impl __rt::JointUnits for __Units<'_> {
                fn radix(&self, u: u32) -> usize {
                    let u = u as usize;
                    #radix
                    2
                }
                fn digit(&self, u: u32) -> usize {
                    let u = u as usize;
                    #digit
                    __get_any(self.g, self.st, u - self.o[#nbp]) as usize
                }
                fn step(&mut self, u: u32, v: usize, energy: &mut f64) {
                    let u = u as usize;
                    #step
                    let a = u - self.o[#nbp];
                    let (d, _) = __delta_any(self.g, self.st, a);
                    let cur = __get_any(self.g, self.st, a);
                    *energy += if cur { -d } else { d };
                    __set_any(self.g, self.st, a, !cur);
                }
                fn put(&mut self, u: u32, v: usize) {
                    let u = u as usize;
                    #put
                    __set_any(self.g, self.st, u - self.o[#nbp], v == 1);
                }
                fn feasible(&mut self, units: &[u32]) -> bool {
                    units.iter().all(|&u| self.unit_ok(u as usize))
                }
            }
            /// Resamples (or with `greedy`, maximises) each group of linked blocks jointly.
            fn __groups(g: &__Ground, st: &mut __State, scratch: &mut [f64], rng: &mut ::mln_runtime::Rng, greedy: bool) -> bool {
                let o = __block_units(g);
                __rt::resample_groups(&mut __Units { g, st, o, e: [0.0; 64] }, &g.groups, scratch, rng, greedy)
            }
        }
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
