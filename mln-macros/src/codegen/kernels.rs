//! Emission of the update kernels: per query predicate, the counts, log-odds and draw of one
//! atom.

use super::*;

impl Gen<'_> {
    /// The specialised functions of every plan, and the per-predicate delta and update.
    pub(super) fn kernels(&self) -> TokenStream {
        let mut out = self.access_fns();
        out.extend(self.family_tables());
        for (pl, plan) in self.plans.iter().enumerate() {
            out.extend(self.plan_fns(pl, plan));
        }
        for (pi, p) in self.preds.iter().enumerate() {
            if !p.query {
                continue;
            }
            out.extend(self.counts_fn(pi));
            out.extend(if p.block.is_some() {
                self.block_update_fns(pi)
            } else {
                self.single_update_fns(pi)
            });
        }
        out
    }

    /// Access to any query atom by (predicate, dense index), for `__prepare`.
    fn access_fns(&self) -> TokenStream {
        let mut get_arms = TokenStream::new();
        let mut set_arms = TokenStream::new();
        let mut blk_arms = TokenStream::new();
        for (pi, p) in self.preds.iter().enumerate() {
            if !p.query {
                continue;
            }
            let s = &self.ids.preds[pi].s;
            get_arms.extend(quote! { #pi => st.#s[idx], });
            set_arms.extend(quote! { #pi => st.#s[idx] = v, });
            if p.block.is_some() {
                let pos = &self.ids.preds[pi].pos;
                let bof = &self.ids.preds[pi].bof;
                let blk = &self.ids.preds[pi].blk;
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
        quote! {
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
        }
    }

    /// The constants (and weights) of each formula family's members, as statics.
    fn family_tables(&self) -> TokenStream {
        let mut out = TokenStream::new();
        for (f, form) in self.forms.iter().enumerate() {
            let Some(m) = &form.members else { continue };
            let kt = &self.ids.forms[f].consts;
            let n = m.consts.len();
            let slots = m.pseudo.len();
            let rows = m.consts.iter().map(|r| quote! { [#(#r),*] });
            out.extend(quote! { static #kt: [[u32; #slots]; #n] = [#(#rows),*]; });
            if matches!(form.kind, Kind::SoftTable) {
                let wt = &self.ids.forms[f].weights;
                let ws = &m.weights;
                out.extend(quote! { static #wt: [f64; #n] = [#(#ws),*]; });
            }
        }
        out
    }

    /// The net counts of query predicate `pi`'s generic groundings: the counters, then their
    /// loops over the record's cached groundings plan by plan (dispatched on the constant of
    /// the atom's most selective argument).
    fn count_loops(&self, pi: usize) -> (TokenStream, TokenStream) {
        let mut counters = TokenStream::new();
        let soft_forms = self.soft_slots(pi);
        counters.extend(quote! { let mut __dx = 0.0f64; });
        for f in &soft_forms {
            let n = &self.ids.forms[*f].count;
            counters.extend(quote! { let mut #n = 0i32; });
        }
        let items = &self.ids.preds[pi].items;
        let dyn_plans = self.dyn_plans(pi);
        let dispatch = self.dispatch_position(&dyn_plans);
        let mut generic = TokenStream::new();
        let mut arms: std::collections::BTreeMap<u32, TokenStream> = Default::default();
        for (slot, &pl) in dyn_plans.iter().enumerate() {
            let plan = &self.plans[pl];
            let eval = &self.ids.plans[pl].eval;
            let w = plan.loop_vars.len();
            let acc = match self.forms[plan.f].kind {
                Kind::Soft(_) => {
                    let n = &self.ids.forms[plan.f].count;
                    quote! { #n += t as i32 - f as i32; }
                }
                Kind::SoftTable => {
                    let wt = &self.ids.forms[plan.f].weights;
                    quote! { __dx += #wt[item[0] as usize] * ((t as i32 - f as i32) as f64); }
                }
                Kind::HardTrue => quote! { h |= (!t) as u8 | (((!f) as u8) << 1); },
                Kind::HardFalse => quote! { h |= (t as u8) | ((f as u8) << 1); },
            };
            let evaln = &self.ids.plans[pl].evaln;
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
        (counters, body)
    }

    /// The log-odds of the generic part: `__dx` plus each soft slot's weight times its count.
    fn soft_sum(&self, pi: usize) -> TokenStream {
        let mut sum = quote! { __dx };
        for f in self.soft_slots(pi) {
            let n = &self.ids.forms[f].count;
            let Kind::Soft(w) = self.forms[f].kind else {
                unreachable!()
            };
            sum = quote! { #sum + #w * (#n as f64) };
        }
        sum
    }

    /// The count variables of the soft slots of `pi`.
    fn slot_counts(&self, pi: usize) -> Vec<&Ident> {
        let soft = self.soft_slots(pi);
        soft.iter().map(|&f| &self.ids.forms[f].count).collect()
    }

    /// `__counts_p`: the net counts and hard flags of an atom's generic groundings.
    fn counts_fn(&self, pi: usize) -> TokenStream {
        let a = self.preds[pi].args.len();
        let (counters, body) = self.count_loops(pi);
        let counts = &self.ids.preds[pi].counts;
        let meta = &self.ids.preds[pi].meta;
        let k = self.soft_slots(pi).len();
        let ns = self.slot_counts(pi);
        quote! {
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
        }
    }

    /// The sums of neighbour bits per group, per partner predicate's state, times the groups'
    /// `field` (`ie`: table index moves, `we`: log-odds), as `acc_ty`.
    fn lin_walk(&self, pi: usize, field: TokenStream, acc_ty: TokenStream) -> TokenStream {
        let lgrp = &self.ids.preds[pi].lgrp;
        let lent = &self.ids.preds[pi].lent;
        let loops = self
            .group_partners(pi)
            .into_iter()
            .enumerate()
            .map(|(qk, q)| {
                let sq = &self.ids.preds[q].s;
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
    }

    /// The update functions of block atoms of `pi`: their generic log-odds, and their
    /// log-odds groups.
    fn block_update_fns(&self, pi: usize) -> TokenStream {
        let delta = &self.ids.preds[pi].delta;
        let counts = &self.ids.preds[pi].counts;
        let mpos = &self.ids.preds[pi].mpos;
        let lty = &self.ids.preds[pi].lty;
        let lwe = &self.ids.preds[pi].lwe;
        let ns = self.slot_counts(pi);
        let sum = self.soft_sum(pi);
        let lwe_body = self.lin_walk(pi, quote! { we }, quote! { f64 });
        quote! {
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
        }
    }

    /// The update functions of single atoms of `pi`: the linear neighbours' parts, the
    /// log-odds, and the draw.
    fn single_update_fns(&self, pi: usize) -> TokenStream {
        let delta = &self.ids.preds[pi].delta;
        let counts = &self.ids.preds[pi].counts;
        let meta = &self.ids.preds[pi].meta;
        let mpos = &self.ids.preds[pi].mpos;
        let draw = &self.ids.preds[pi].draw;
        let th = &self.ids.preds[pi].th;
        let lin = &self.ids.preds[pi].lin;
        let lbase = &self.ids.preds[pi].lbase;
        let lty = &self.ids.preds[pi].lty;
        let lie = &self.ids.preds[pi].lie;
        let lwe = &self.ids.preds[pi].lwe;
        let ns = self.slot_counts(pi);
        let sum = self.soft_sum(pi);
        let idx_terms = ns.iter().enumerate().map(|(j, n)| {
            quote! { + (#n as i64) * (m.stride[#j] as i64) }
        });
        let lie_body = self.lin_walk(pi, quote! { ie }, quote! { i32 });
        let lwe_body = self.lin_walk(pi, quote! { we }, quote! { f64 });
        quote! {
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
        }
    }
}
