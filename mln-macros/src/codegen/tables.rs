//! Emission of the packed tables of `__prepare`: per-atom records, linear neighbours,
//! threshold and pair tables, in sweep order.

use super::*;

impl Gen<'_> {
    /// The packing of `__prepare`: per query predicate, each atom's records, cached generic
    /// groundings, linear neighbours and threshold table, in sweep order.
    pub(super) fn tables(&self) -> TokenStream {
        let mut out = TokenStream::new();
        // A scratch world for classifying groundings: evidence values, one neighbour set at a
        // time.
        out.extend(quote! { let mut __sc = __State::evidence(&g); });
        // Pack each atom's record and its cached groundings, in sweep order.
        for (pi, p) in self.preds.iter().enumerate() {
            if p.query {
                out.extend(self.pack(pi));
            }
        }
        out
    }

    /// The packing of query predicate `pi`'s atoms: records, caches, linear neighbours and
    /// tables, in sweep order.
    fn pack(&self, pi: usize) -> TokenStream {
        let is_block = self.preds[pi].block.is_some();
        let unk = &self.ids.preds[pi].unk;
        let uarg = &self.ids.preds[pi].uarg;
        let hc = &self.ids.preds[pi].hc;
        let meta = &self.ids.preds[pi].meta;
        let items = &self.ids.preds[pi].items;
        let mty = &self.ids.preds[pi].mty;
        let dyn_plans = self.dyn_plans(pi);
        let np = dyn_plans.len();
        let k = self.soft_slots(pi).len();
        let mpos = &self.ids.preds[pi].mpos;
        let lbase = &self.ids.preds[pi].lbase;
        let fill = self.fill(pi);
        let mut free = TokenStream::new();
        for (pl, plan) in self.plans.iter().enumerate() {
            if plan.pred == pi && plan.dynamic {
                let c = &self.ids.plans[pl].c;
                let ca = &self.ids.plans[pl].ca;
                free.extend(quote! { g.#c = __rt::Csr::default(); g.#ca = __rt::Csr::default(); });
            }
        }
        let sort = if is_block {
            quote! {}
        } else {
            self.sweep_order(pi)
        };
        let resing = if is_block {
            quote! {}
        } else {
            self.sweep_classes(pi)
        };
        let (stride, cnt_fill, full_zero) = self.full_table(pi);
        let (lin_init, lin_atom, lin_store) = if is_block {
            self.block_linear(pi)
        } else {
            self.single_linear(pi, full_zero)
        };
        let block_pos = if is_block {
            let blk = &self.ids.preds[pi].blk;
            let bof = &self.ids.preds[pi].bof;
            quote! { let (__os0, __ol) = g.#blk[g.#bof[i] as usize]; }
        } else {
            quote! {}
        };
        quote! {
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
        }
    }

    /// Per atom of query predicate `pi`: the ranges of its cached groundings per dynamic plan
    /// (`r`), the linear ones with a partner turned into linear terms.
    fn fill(&self, pi: usize) -> TokenStream {
        let is_block = self.preds[pi].block.is_some();
        let dyn_plans = self.dyn_plans(pi);
        let mut fill = TokenStream::new();
        let partners = self.lin_partners(pi);
        let groups = self.group_partners(pi);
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
            for (part, c) in [&self.ids.plans[pl].c, &self.ids.plans[pl].ca]
                .into_iter()
                .enumerate()
            {
                let r = 2 * j + part;
                fill.extend(quote! { r[#r] = __items.len() as u32; });
                if part == 0 && self.linear_ok(pl) && !all.is_empty() {
                    fill.extend(self.linear_fill(pi, pl, c, npair, &qk_of));
                    continue;
                }
                if w == 0 {
                    fill.extend(quote! { for _ in 0..g.#c.count(i) { __items.push(0); } });
                } else {
                    fill.extend(quote! { __items.extend_from_slice(g.#c.run(i)); });
                }
            }
        }
        fill
    }

    /// The loop over cached plain groundings `c` of plan `pl` that finds the linear ones: a
    /// grounding whose one other unknown atom `u` is a partner's counts `d0 + b * u`, found by
    /// evaluating it with `u` false and true.
    fn linear_fill(
        &self,
        pi: usize,
        pl: usize,
        c: &Ident,
        npair: usize,
        qk_of: &TokenStream,
    ) -> TokenStream {
        let is_block = self.preds[pi].block.is_some();
        let slots = self.soft_slots(pi);
        let w = self.plans[pl].loop_vars.len();
        let plan = &self.plans[pl];
        let links = &self.ids.plans[pl].links;
        let evaln = &self.ids.plans[pl].evaln;
        let weight = match self.forms[plan.f].kind {
            Kind::Soft(w) => quote! { #w },
            _ => {
                let wt = &self.ids.forms[plan.f].weights;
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
            let bof = &self.ids.preds[pi].bof;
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
        quote! {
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
        }
    }

    /// The sweep and memory order of single atoms of `pi`.
    fn sweep_order(&self, pi: usize) -> TokenStream {
        let dyn_plans = self.dyn_plans(pi);
        let np = dyn_plans.len();
        // Sweep and memory order: atoms with the same numbers of cached groundings per
        // plan next to each other (most first), so that the inner loops' trip counts repeat
        // and their exits are predicted, and records are read in memory order, as the
        // hand-written sampler's degree order does. Blocks keep their order (contiguous).
        let mut key_parts = TokenStream::new();
        for (j, &pl) in dyn_plans.iter().enumerate() {
            let c = &self.ids.plans[pl].c;
            let ca = &self.ids.plans[pl].ca;
            let (r0, r1) = (2 * j, 2 * j + 1);
            key_parts
                .extend(quote! { k[#r0] = g.#c.count(i) as u32; k[#r1] = g.#ca.count(i) as u32; });
        }
        quote! {
            order.sort_by_key(|&i| {
                let i = i as usize;
                let mut k = [0u32; 2 * #np];
                #key_parts
                ::std::cmp::Reverse(k)
            });
        }
    }

    /// The sweep's classes of the single atoms of `pi` outside hard clusters.
    fn sweep_classes(&self, pi: usize) -> TokenStream {
        let partners = self.lin_partners(pi);
        let th = &self.ids.preds[pi].th;
        let sing = &self.ids.preds[pi].sing;
        let mpos = &self.ids.preds[pi].mpos;
        let nq = partners.len();
        let lin = &self.ids.preds[pi].lin;
        let lgrp = &self.ids.preds[pi].lgrp;
        let lent = &self.ids.preds[pi].lent;
        let fast0 = &self.ids.preds[pi].fast0;
        let fast1 = &self.ids.preds[pi].fast1;
        let rest = &self.ids.preds[pi].rest;
        let fastn = &self.ids.preds[pi].fastn;
        let fent = &self.ids.preds[pi].fent;
        let fastc = &self.ids.preds[pi].fastc;
        let fcent = &self.ids.preds[pi].fcent;
        let w = 2 + 2 * nq;
        let (class_c, layout_c) = self.fastc_class(pi);
        let fcrun = &self.ids.preds[pi].fcrun;
        quote! {
            let mut sing: Vec<u32> = g.#sing.iter().map(|&i| g.#mpos[i as usize]).collect();
            sing.sort_unstable();
            // The sweep's classes of free atoms: a constant conditional (one
            // threshold), one linear neighbour (a two-entry table), many neighbours from one
            // partner and at most one from each other (`fastc`, in runs of one degree),
            // linear neighbours in at most one group per partner (a CSR row), and the rest.
            let mut fast0: Vec<(u32, u32)> = Vec::new();
            let mut fast1: [Vec<[u32; 4]>; #nq] = Default::default();
            let mut fastn: Vec<[u32; #w]> = Vec::new();
            let mut fent: [Vec<u32>; #nq] = Default::default();
            let mut fastc: [Vec<[u32; #w]>; #nq] = Default::default();
            let mut fcent: [Vec<u32>; #nq] = Default::default();
            let mut fcrun: [Vec<(u32, u32)>; #nq] = Default::default();
            let mut fcrows: [Vec<([u32; #w], usize)>; #nq] = Default::default();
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
                        let z = l.zero as usize;
                        let t = &g.#th.table[z..z + 2];
                        fast1[qk].push([l.idx, g.#lent[l.le0 as usize], t[0], t[1]]);
                        continue;
                    }
                }
                // At most one group per partner: a compact table, whose index effects are its
                // strides (positive), so the row's index is `zero + sum_k ie_k * (true
                // neighbours of partner k)`.
                if l.generic == 0 && l.zero != u32::MAX && (0..#nq).all(|k| l.lr[k + 1] - l.lr[k] <= 1) {
                    // Per partner: its group's entries and index effect (none: empty, 0).
                    let mut span = [(0usize, 0usize, 0u32); #nq];
                    let mut e = l.le0 as usize;
                    for (k, sp) in span.iter_mut().enumerate() {
                        if l.lr[k + 1] > l.lr[k] {
                            let grp = g.#lgrp[l.lr[k] as usize];
                            *sp = (e, grp.end as usize, grp.ie as u32);
                            e = grp.end as usize;
                        }
                    }
                    #class_c
                    let mut row = [0u32; #w];
                    row[0] = l.idx;
                    row[1] = l.zero;
                    for (k, &(a, b, ie)) in span.iter().enumerate() {
                        fent[k].extend_from_slice(&g.#lent[a..b]);
                        row[2 + #nq + k] = ie;
                        row[2 + k] = fent[k].len() as u32;
                    }
                    fastn.push(row);
                    continue;
                }
                rest.push(mi);
            }
            g.#fast0 = fast0;
            g.#fast1 = fast1;
            g.#fastn = fastn;
            g.#fent = fent;
            #layout_c
            g.#fastc = fastc;
            g.#fcrun = fcrun;
            g.#fcent = fcent;
            g.#rest = rest;
            g.#sing = sing;
        }
    }

    /// The `fastc` class in the sweep's classes of single predicate `pi` (two partners or
    /// more; inside the loop over the records `l`, for a compact one, its groups' `span`
    /// computed): rows whose neighbours are many from one
    /// partner and at most one from each other one: the sweep reads the single ones directly
    /// (no loop, no CSR range) and the many in runs of rows of one degree.
    fn fastc_class(&self, pi: usize) -> (TokenStream, TokenStream) {
        let nq = self.lin_partners(pi).len();
        let lent = &self.ids.preds[pi].lent;
        let w = 2 + 2 * nq;
        if nq < 2 {
            return (quote! {}, quote! {});
        }
        let record = quote! {
            let len = |k: usize| span[k].1 - span[k].0;
            let k0 = (0..#nq).fold(0, |b, k| if len(k) > len(b) { k } else { b });
            if len(k0) >= 1 && (0..#nq).all(|k| k == k0 || len(k) <= 1) {
                let (a, b, ie) = span[k0];
                let mut row = [0u32; #w];
                row[0] = l.idx;
                row[1] = l.zero;
                row[2] = (b - a) as u32;
                row[3] = ie;
                for (j, k) in (0..#nq).filter(|&k| k != k0).enumerate() {
                    let (a, b, ie) = span[k];
                    row[4 + 2 * j] = if b > a { g.#lent[a] } else { u32::MAX };
                    row[5 + 2 * j] = ie;
                }
                fcrows[k0].push((row, a));
                continue;
            }
        };
        // Rows of equal degree next to each other (most first, in sweep order within a
        // degree), in runs of (degree, rows): a run's inner loops have one trip count.
        let layout = quote! {
            for k0 in 0..#nq {
                fcrows[k0].sort_by_key(|r| ::std::cmp::Reverse(r.0[2]));
                for &(row, a) in &fcrows[k0] {
                    let d = row[2];
                    fcent[k0].extend_from_slice(&g.#lent[a..a + d as usize]);
                    fastc[k0].push(row);
                    match fcrun[k0].last_mut() {
                        Some(run) if run.0 == d => run.1 += 1,
                        _ => fcrun[k0].push((d, 1)),
                    }
                }
            }
        };
        (record, layout)
    }

    /// The full threshold table of an atom of `pi` (single atoms whose families have one
    /// weight each): its strides, the counts of its dynamic groundings per soft slot, and the
    /// entry with every count zero (`u32::MAX`: none).
    fn full_table(&self, pi: usize) -> (TokenStream, TokenStream, TokenStream) {
        let k = self.soft_slots(pi).len();
        let slots = self.soft_slots(pi);
        let base_id = &self.ids.preds[pi].base;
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
            let c = &self.ids.plans[pl].c;
            let ca = &self.ids.plans[pl].ca;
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
        (stride, cnt_fill, full_zero)
    }

    /// The linear parts of packing a `!` predicate: neighbours outside blocks as log-odds
    /// groups, neighbour blocks as pair tables (set up, per atom, stored).
    fn block_linear(&self, pi: usize) -> (TokenStream, TokenStream, TokenStream) {
        let groups = self.group_partners(pi);
        let nq = self.lin_partners(pi).len();
        let base = &self.ids.preds[pi].base;
        let unk = &self.ids.preds[pi].unk;
        let agen = &self.ids.preds[pi].agen;
        let bgen = &self.ids.preds[pi].bgen;
        let pr = &self.ids.preds[pi].pr;
        let pairs = &self.ids.preds[pi].pairs;
        let pt = &self.ids.preds[pi].pt;
        let blk = &self.ids.preds[pi].blk;
        let bof = &self.ids.preds[pi].bof;
        let lin = &self.ids.preds[pi].lin;
        let lgrp = &self.ids.preds[pi].lgrp;
        let lent = &self.ids.preds[pi].lent;
        let lany = &self.ids.preds[pi].lany;
        let lty = &self.ids.preds[pi].lty;
        let ng = groups.len();
        let ng1 = ng + 1;
        let xp = &self.ids.preds[pi].xp;
        let lbase = &self.ids.preds[pi].lbase;
        let xp_pairs = self
            .lin_partners(pi)
            .into_iter()
            .enumerate()
            .map(|(qk, q)| {
                let blkq = &self.ids.preds[q].blk;
                quote! { (&g.#pr[#qk][..], &g.#pairs[#qk][..], &g.#blkq[..]) }
            });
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
                g.#xp = __rt::BlockProducts::new(
                    &g.#blk, &g.#lbase, &g.#lany, &g.#bgen, &[#(#xp_pairs),*], &g.#pt,
                );
                let _ = &g.#bof;
            },
        )
    }

    /// The linear parts of packing single atoms: log-odds groups, and a compact or full
    /// threshold table (set up, per atom, stored).
    fn single_linear(
        &self,
        pi: usize,
        full_zero: TokenStream,
    ) -> (TokenStream, TokenStream, TokenStream) {
        let nq = self.lin_partners(pi).len();
        let k = self.soft_slots(pi).len();
        let unk = &self.ids.preds[pi].unk;
        let th = &self.ids.preds[pi].th;
        let base = &self.ids.preds[pi].base;
        let lin = &self.ids.preds[pi].lin;
        let lgrp = &self.ids.preds[pi].lgrp;
        let lent = &self.ids.preds[pi].lent;
        let lty = &self.ids.preds[pi].lty;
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
    }

    /// The per-atom record type of each query predicate.
    pub(super) fn meta_defs(&self) -> TokenStream {
        let mut out = TokenStream::new();
        for (pi, p) in self.preds.iter().enumerate() {
            if !p.query {
                continue;
            }
            let mty = &self.ids.preds[pi].mty;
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
                let lty = &self.ids.preds[pi].lty;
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
}
