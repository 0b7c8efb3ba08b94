//! Emission of the sweep and the chain-facing items: the sweep, ICM, the MAP start and the
//! tally behind the runtime's `CompiledSampler`, `Sampler` (the runtime's) and `Model`.

use super::*;

impl Gen<'_> {
    /// The sweep, ICM and MAP start over every query predicate, and the items around them.
    pub(super) fn inference(&self) -> TokenStream {
        let mut sweep = TokenStream::new();
        let mut tally = TokenStream::new();
        let mut icm = TokenStream::new();
        let mut from_marg = TokenStream::new();
        let mut items = TokenStream::new();
        let mut max_block = quote! { 0usize };
        let has_block = self.preds.iter().any(|p| p.query && p.block.is_some());
        for (pi, p) in self.preds.iter().enumerate() {
            if !p.query {
                continue;
            }
            let unk = &self.ids.preds[pi].unk;
            let off = &self.ids.preds[pi].off;
            let s = &self.ids.preds[pi].s;
            if p.block.is_some() {
                // One true atom per block, which the block's state names: one addition per
                // block instead of one per atom.
                let bt = &self.ids.preds[pi].bt;
                tally.extend(quote! {
                    {
                        let c = &mut counts[g.#off..g.#off + g.#unk.len()];
                        for &on in &st.#bt {
                            c[on as usize] += 1;
                        }
                    }
                });
            } else {
                tally.extend(quote! {
                    {
                        let c = &mut counts[g.#off..g.#off + g.#unk.len()];
                        for (c, &a) in c.iter_mut().zip(&g.#unk) {
                            *c += st.#s[a as usize] as u64;
                        }
                    }
                });
            }
            let (s, i) = if p.block.is_some() {
                let blk = &self.ids.preds[pi].blk;
                max_block = quote! { #max_block.max(g.#blk.iter().map(|b| b.1 as usize).max().unwrap_or(0)) };
                self.block_updates(pi)
            } else {
                let (s, i, item) = self.single_updates(pi);
                items.extend(item);
                (s, i)
            };
            sweep.extend(s);
            icm.extend(i);
            from_marg.extend(self.map_start(pi));
        }
        if self.has_groups() {
            // Groups of linked blocks, after every single update (as the interpreted chain).
            sweep.extend(
                quote! { if !g.groups.is_empty() { __groups(g, st, scratch, rng, false); } },
            );
            icm.extend(quote! {
                if !g.groups.is_empty() {
                    let mut rng = ::mln_runtime::Rng::new(0);
                    changed |= __groups(g, st, scratch, &mut rng, true);
                }
            });
            max_block = quote! { #max_block.max(if g.groups.is_empty() { 0 } else { __rt::MAX_GROUP_STATES }) };
        }
        let chain = self.chain_items(sweep, icm, from_marg, tally, &max_block, has_block);
        let api = self.model_items();
        quote! {
            #items
            #chain
            #api
        }
    }

    /// The update of every block of `!` predicate `pi`, drawn (for the sweep) and maximised
    /// (for ICM).
    fn block_updates(&self, pi: usize) -> (TokenStream, TokenStream) {
        let unk = &self.ids.preds[pi].unk;
        let off = &self.ids.preds[pi].off;
        let s = &self.ids.preds[pi].s;
        let blk = &self.ids.preds[pi].blk;
        let bt = &self.ids.preds[pi].bt;
        let xp = &self.ids.preds[pi].xp;
        let energy = self.block_energy(pi, false);
        let product = self.block_product(pi);
        let block_update = |greedy: bool| {
            let pick = if greedy {
                quote! { #energy __rt::argmax_feasible(e) }
            } else {
                quote! {
                    if g.#xp.ok[b] != 0 {
                        let e = &mut xe[..l.div_ceil(4)];
                        #product
                        __rt::draw_product(&mut w, e)
                    } else {
                        #energy
                        __rt::draw_block_memo(rng, e, memo.get_mut(g.#off + s0..g.#off + s0 + l).unwrap_or_default())
                    }
                }
            };
            let buffer = if greedy {
                quote! {}
            } else {
                quote! { let mut xe = [[0f32; 4]; __rt::MAX_PRODUCT_VALUES / 4]; }
            };
            quote! {
                #buffer
                for b in 0..g.#blk.len() {
                    let (s0, l) = g.#blk[b];
                    let (s0, l) = (s0 as usize, l as usize);
                    let cur = st.#bt[b] as usize;
                    st.#s[g.#unk[cur] as usize] = 0;
                    let e = &mut scratch[..l];
                    let pick: Option<usize> = { #pick };
                    let on = match pick { Some(j) => s0 + j, None => cur };
                    st.#s[g.#unk[on] as usize] = 1;
                    st.#bt[b] = on as u32;
                }
            }
        };
        let sweep = block_update(false);
        let upd = block_update(true);
        let icm = quote! {
            {
                let before = st.#bt.clone();
                #upd
                if st.#bt != before { changed = true; }
            }
        };
        (sweep, icm)
    }

    /// The weights `e` of the values of block `b` of `!` predicate `pi` in product form
    /// (`__rt::BlockProducts`, for a block whose `ok` is set): `exp` of its constants times one
    /// row of `exp` factors per neighbour block.
    fn block_product(&self, pi: usize) -> TokenStream {
        let xp = &self.ids.preds[pi].xp;
        let pr = &self.ids.preds[pi].pr;
        let pairs = &self.ids.preds[pi].pairs;
        let loops: TokenStream = self
            .lin_partners(pi)
            .into_iter()
            .enumerate()
            .map(|(qk, q)| {
                let btq = &self.ids.preds[q].bt;
                quote! {
                    let r = g.#pr[#qk][b] as usize..g.#pr[#qk][b + 1] as usize;
                    for (p, &o) in g.#pairs[#qk][r.clone()].iter().zip(&g.#xp.poff[#qk][r]) {
                        let row = (st.#btq[p[0] as usize] - p[1]) as usize;
                        let t = &g.#xp.pt[o as usize + row * e.len()..][..e.len()];
                        for (x, y) in e.iter_mut().zip(t) {
                            for (x, y) in x.iter_mut().zip(y) { *x *= *y; }
                        }
                    }
                }
            })
            .collect();
        quote! {
            e.copy_from_slice(&g.#xp.base[g.#xp.boff[b] as usize..][..e.len()]);
            #loops
        }
    }

    /// The energies `e` of the values of block `b` of `!` predicate `pi` (`s0`, `l`: its first
    /// atom and length; its atoms all false in `st`): constants, one table column per neighbour
    /// block, then the generic groundings of the atoms that have any. A value a hard formula
    /// forbids gets `-inf`, or with `mask` keeps its soft energy and sets its bit in `bad`.
    pub(super) fn block_energy(&self, pi: usize, mask: bool) -> TokenStream {
        let delta = &self.ids.preds[pi].delta;
        let lbase = &self.ids.preds[pi].lbase;
        let bgen = &self.ids.preds[pi].bgen;
        let agen = &self.ids.preds[pi].agen;
        let pr = &self.ids.preds[pi].pr;
        let pairs = &self.ids.preds[pi].pairs;
        let pt = &self.ids.preds[pi].pt;
        let lany = &self.ids.preds[pi].lany;
        let lin = &self.ids.preds[pi].lin;
        let lwe = &self.ids.preds[pi].lwe;
        let pair_loops: TokenStream = self
            .lin_partners(pi)
            .into_iter()
            .enumerate()
            .map(|(qk, q)| {
                let btq = &self.ids.preds[q].bt;
                quote! {
                    for p in &g.#pairs[#qk][g.#pr[#qk][b] as usize..g.#pr[#qk][b + 1] as usize] {
                        let row = (st.#btq[p[0] as usize] - p[1]) as usize;
                        let t = &g.#pt[p[2] as usize + row * l..][..l];
                        for (x, y) in e.iter_mut().zip(t) { *x += *y; }
                    }
                }
            })
            .collect();
        let (forbid, forbid_unneeded) = if mask {
            (
                quote! { e[j] += d; if h & 1 != 0 { bad |= 1u64 << j; } },
                quote! { bad |= 1u64 << j; },
            )
        } else {
            (
                quote! { e[j] = if h & 1 != 0 { f64::NEG_INFINITY } else { e[j] + d }; },
                quote! { e[j] = f64::NEG_INFINITY; },
            )
        };
        quote! {
            // Energies: constants, one table column per neighbour block,
            // then the generic groundings of the atoms that have any.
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
                    #forbid
                    if h & 2 != 0 { needed += 1; need = j; }
                }
                if needed >= 1 {
                    for j in 0..l {
                        if needed > 1 || j != need { #forbid_unneeded }
                    }
                }
            }
        }
    }

    /// The update of the single atoms of query predicate `pi` outside hard clusters, drawn
    /// class by class (for the sweep) and maximised (for ICM), and the function of its fast
    /// classes.
    fn single_updates(&self, pi: usize) -> (TokenStream, TokenStream, TokenStream) {
        let delta = &self.ids.preds[pi].delta;
        let unk = &self.ids.preds[pi].unk;
        let s = &self.ids.preds[pi].s;
        let sing = &self.ids.preds[pi].sing;
        let draw = &self.ids.preds[pi].draw;
        let meta = &self.ids.preds[pi].meta;
        let lin = &self.ids.preds[pi].lin;
        let fast0 = &self.ids.preds[pi].fast0;
        let fast1 = &self.ids.preds[pi].fast1;
        let rest = &self.ids.preds[pi].rest;
        let th = &self.ids.preds[pi].th;
        let fast = &self.ids.preds[pi].fast;
        let fastn = &self.ids.preds[pi].fastn;
        let fent = &self.ids.preds[pi].fent;
        let partners = self.lin_partners(pi);
        let nq = partners.len();
        let fast1_loops = partners.iter().enumerate().map(|(qk, &q)| {
            let sq = &self.ids.preds[q].s;
            quote! {
                for &[a, u, t0, t1] in &g.#fast1[#qk] {
                    let t = if #sq[u as usize] != 0 { t1 } else { t0 };
                    #s[a as usize] = w.draw32(t) as u8;
                }
            }
        });
        // One CSR row: per partner, the true neighbours among its entries times its index
        // effect; the entries of a partner are contiguous from row to row.
        let fastn_parts: TokenStream = partners
            .iter()
            .enumerate()
            .map(|(qk, &q)| {
                let sq = &self.ids.preds[q].s;
                let end = 2 + qk;
                let ie = 2 + nq + qk;
                quote! {
                    let end = r[#end] as usize;
                    let mut n = 0u32;
                    for &u in &g.#fent[#qk][e[#qk]..end] {
                        n += #sq[u as usize] as u32;
                    }
                    t += r[#ie] * n;
                    e[#qk] = end;
                }
            })
            .collect();
        let fastc_loops = self.fastc_loops(pi);
        // The fast classes read and write the predicate's state and read its partners':
        // one slice each, passed as parameters so that the loops keep them (and the
        // generator) in registers, and the state's byte stores cannot alias them.
        let others = self.other_partners(pi);
        let other_params = others.iter().map(|&q| {
            let sq = &self.ids.preds[q].s;
            quote! { #sq: &[u8] }
        });
        let other_args = others.iter().map(|&q| {
            let sq = &self.ids.preds[q].s;
            quote! { &st.#sq }
        });
        let item = quote! {
            /// The sweep's fast classes of the predicate's free atoms (see `__prepare`), drawn
            /// with the sweep's generator `w`: a constant conditional, one linear neighbour,
            /// rows of many neighbours from one partner and single ones from the others, CSR
            /// rows of linear neighbours.
            #[inline(never)]
            fn #fast(g: &__Ground, #s: &mut [u8], #(#other_params,)* mut w: __rt::SweepRng) -> __rt::SweepRng {
                for &(a, t) in &g.#fast0 {
                    #s[a as usize] = w.draw32(t) as u8;
                }
                #(#fast1_loops)*
                #fastc_loops
                let mut e = [0usize; #nq];
                for r in &g.#fastn {
                    let mut t = r[1];
                    #fastn_parts
                    #s[r[0] as usize] = w.draw32(g.#th.table[t as usize]) as u8;
                }
                w
            }
        };
        let sweep = quote! {
            // The free atoms not in a hard cluster: the fast classes, then the rest.
            w = #fast(g, &mut st.#s, #(#other_args,)* w);
            for &mi in &g.#rest {
                let mi = mi as usize;
                let a = g.#lin[mi].idx as usize;
                let new = #draw(g, st, mi, st.#s[a] != 0, rng);
                st.#s[a] = new as u8;
            }
        };
        let icm = quote! {
            for &mi in &g.#sing {
                let i = g.#meta[mi as usize].i as usize;
                let (d, h) = #delta(g, st, i);
                let a = g.#unk[i] as usize;
                let cur = st.#s[a] != 0;
                let new = match h { 0 => if d == 0.0 { cur } else { d > 0.0 }, 1 => false, 2 => true, _ => cur };
                if new != cur { changed = true; }
                st.#s[a] = new as u8;
            }
        };
        (sweep, icm, item)
    }

    /// The sweep's loops over the `fastc` rows of single predicate `pi` (two partners or
    /// more): per partner `k0`, its many neighbours summed in runs of rows of one degree
    /// (`chunks_exact(d)`, unrolled up to `FASTC_UNROLLED`), the single neighbour of each
    /// other partner read directly (`u32::MAX`, none, reads as false).
    fn fastc_loops(&self, pi: usize) -> TokenStream {
        /// Degrees up to this one get a loop of their own, unrolled.
        const FASTC_UNROLLED: usize = 16;
        let s = &self.ids.preds[pi].s;
        let th = &self.ids.preds[pi].th;
        let partners = self.lin_partners(pi);
        let nq = partners.len();
        let fastc = &self.ids.preds[pi].fastc;
        let fcent = &self.ids.preds[pi].fcent;
        let fcrun = &self.ids.preds[pi].fcrun;
        let w = 2 + 2 * nq;
        let others: Vec<&Ident> = self
            .other_partners(pi)
            .into_iter()
            .map(|q| &self.ids.preds[q].s)
            .collect();
        let other_params: Vec<TokenStream> =
            others.iter().map(|sq| quote! { #sq: &[u8] }).collect();
        if nq >= 2 {
            partners
                .iter()
                .enumerate()
                .map(|(k0, &q0)| {
                    let sq0 = &self.ids.preds[q0].s;
                    let singles = partners
                        .iter()
                        .enumerate()
                        .filter(|&(k, _)| k != k0)
                        .enumerate()
                        .map(|(j, (_, &q))| {
                            let sq = &self.ids.preds[q].s;
                            let (u, ie) = (4 + 2 * j, 5 + 2 * j);
                            quote! {
                                t += r[#ie] * #sq.get(r[#u] as usize).map_or(0, |&v| v as u32);
                            }
                        });
                    let other_params = other_params.clone();
                    let others = &others;
                    let body = quote! {
                        let mut n = 0u32;
                        for &u in nb {
                            n += #sq0[u as usize] as u32;
                        }
                        let mut t = r[1] + r[3] * n;
                        #(#singles)*
                        #s[r[0] as usize] = w.draw32(g.#th.table[t as usize]) as u8;
                    };
                    let arms = (1..=FASTC_UNROLLED).map(|d| {
                        quote! { #d => run::<#d>(g, rows, ents, #s, #(#others,)* w), }
                    });
                    quote! {
                        {
                        // A run of rows of degree `D`: the neighbour loop unrolled (`D` is a constant).
                        #[inline(always)]
                        fn run<const D: usize>(g: &__Ground, rows: &[[u32; #w]], ents: &[u32], #s: &mut [u8], #(#other_params,)* mut w: __rt::SweepRng) -> __rt::SweepRng {
                            for (r, nb) in rows.iter().zip(ents.chunks_exact(D)) {
                                #body
                            }
                            w
                        }
                        let (mut r0, mut e0) = (0usize, 0usize);
                        for &(d, n) in &g.#fcrun[#k0] {
                            let (d, n) = (d as usize, n as usize);
                            let rows = &g.#fastc[#k0][r0..r0 + n];
                            let ents = &g.#fcent[#k0][e0..e0 + d * n];
                            (r0, e0) = (r0 + n, e0 + d * n);
                            w = match d {
                                #(#arms)*
                                _ => {
                                    for (r, nb) in rows.iter().zip(ents.chunks_exact(d)) {
                                        #body
                                    }
                                    w
                                }
                            };
                        }
                        }
                    }
                })
                .collect()
        } else {
            TokenStream::new()
        }
    }

    /// The MAP start of query predicate `pi` from marginals: each block's most probable atom,
    /// each single atom rounded.
    fn map_start(&self, pi: usize) -> TokenStream {
        let unk = &self.ids.preds[pi].unk;
        let off = &self.ids.preds[pi].off;
        let s = &self.ids.preds[pi].s;
        if self.preds[pi].block.is_some() {
            let blk = &self.ids.preds[pi].blk;
            let bt = &self.ids.preds[pi].bt;
            quote! {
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
            }
        } else {
            quote! {
                for i in 0..g.#unk.len() {
                    st.#s[g.#unk[i] as usize] = (probs[g.#off + i] >= 0.5) as u8;
                }
            }
        }
    }

    /// The model-shaped part of a chain: the sweep, ICM, the MAP start and the tally, and
    /// `__Ground`'s implementation of the runtime's `CompiledSampler` that calls them (the
    /// chain itself is the runtime's).
    fn chain_items(
        &self,
        sweep: TokenStream,
        icm: TokenStream,
        from_marg: TokenStream,
        tally: TokenStream,
        max_block: &TokenStream,
        has_block: bool,
    ) -> TokenStream {
        quote! {
        #[inline(always)]
        fn __sweep(g: &__Ground, st: &mut __State, scratch: &mut [f64], memo: &mut [[f64; 2]], rng_out: &mut ::mln_runtime::Rng) {
            let _ = &memo;
            // A local copy keeps the generator's state in registers through the loops.
            let mut rng_local = rng_out.clone();
            let rng = &mut rng_local;
            // The fast classes' generator, seeded from the chain's (see `SweepRng`).
            let mut w = __rt::SweepRng::new(rng);
            let _ = &w;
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
        impl __rt::CompiledSampler for __Ground {
            type State = __State;
            fn unknown_atoms(&self) -> usize { self.total }
            fn scratch_len(&self) -> usize {
                let g = self;
                (#max_block).max(g.clusters.iter().map(|c| 1usize << c.len()).max().unwrap_or(0))
            }
            fn has_blocks(&self) -> bool { #has_block }
            fn random_state(&self, rng: &mut ::mln_runtime::Rng) -> __State { __State::random(self, rng) }
            #[inline]
            fn sweep(&self, st: &mut __State, scratch: &mut [f64], memo: &mut [[f64; 2]], rng: &mut ::mln_runtime::Rng) {
                __sweep(self, st, scratch, memo, rng);
            }
            fn icm(&self, st: &mut __State, scratch: &mut [f64]) -> bool { __icm(self, st, scratch) }
            fn set_from_marginals(&self, st: &mut __State, probs: &[f64]) { __from_marginals(self, st, probs) }
            fn tally(&self, st: &__State, counts: &mut [u64]) {
                let g = self;
                let _ = (st, &counts);
                #tally
            }
        }
        }
    }

    /// The public items of inference: `Sampler` (the runtime's, on this model's `__Ground`)
    /// and `Model`, whose methods prepare the evidence and call the runtime.
    fn model_items(&self) -> TokenStream {
        quote! {
        /// One Gibbs chain of the compiled model, driven sweep by sweep.
        pub type Sampler = __rt::Sampler<__Ground>;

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
                let (g, raw) = __rt::marginals_owned(__prepare(ev)?, cfg);
                Ok(Marginals { g, raw, store: ev.store.clone() })
            }

            /// One chain on `ev` seeded with `seed`, to drive sweep by sweep (benchmarks,
            /// custom schedules). Panics like [`Model::gibbs`].
            pub fn sampler(&self, ev: &Evidence, seed: u64) -> Sampler {
                __rt::Sampler::new(__prepare(ev).unwrap_or_else(|e| panic!("{e}")), seed)
            }

            /// A most probable world given `ev`: Gibbs marginals (a short run), rounded,
            /// then iterated conditional modes to a local optimum.
            pub fn map(&self, ev: &Evidence) -> World {
                self.map_with(ev, &__rt::map_schedule())
            }

            /// [`Model::map`] with the schedule of the marginal run.
            pub fn map_with(&self, ev: &Evidence, cfg: &GibbsConfig) -> World {
                let g = __prepare(ev).unwrap_or_else(|e| panic!("{e}"));
                let st = __rt::map_state(&g, cfg);
                World { g, st, store: ev.store.clone() }
            }
        }
        }
    }
}
