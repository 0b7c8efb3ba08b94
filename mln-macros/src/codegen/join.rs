//! Emission of the specialised functions of each plan: the join, the dynamic and alias tests,
//! the links, and the formula evaluated with the atom set.

use super::*;

impl Gen<'_> {
    /// The functions of plan `pl` (see the module header): all six for a plan whose
    /// groundings can touch another unknown atom, only `__join_P` and `__eval_P` (what
    /// `__prepare` folds with) for the others.
    pub(super) fn plan_fns(&self, pl: usize, plan: &Plan) -> TokenStream {
        let form = &self.forms[plan.f];
        let def = &form.def;
        let a = form.occs[plan.k].args.len();
        let join = &self.ids.plans[pl].join;
        let eval = &self.ids.plans[pl].eval;
        let (check, binds, member_checks) = self.target_binds(plan);
        let nest = self.loop_nest(plan, self.join_emit(plan), &member_checks);
        let item_binds = self.item_binds(plan);
        let mut counter = 0;
        let body = self.eval_expr(&def.formula, form, plan, &mut counter, false);
        let dynamic = if plan.dynamic {
            self.dynamic_fns(pl, plan, &binds, &item_binds)
        } else {
            quote! {}
        };
        quote! {
            #[inline(always)]
            fn #join(g: &__Ground, a: &[u32; #a], sink: &mut impl FnMut(&[u32])) {
                #check
                #binds
                #nest
            }
            #dynamic
            #[inline(always)]
            fn #eval(g: &__Ground, st: &__State, a: &[u32; #a], item: &[u32], v: bool) -> bool {
                #binds
                #item_binds
                #body
            }
        }
    }

    /// The functions of a dynamic plan that the sampler and the packing use: the dynamic test,
    /// the links, the alias test and the plain evaluation.
    fn dynamic_fns(
        &self,
        pl: usize,
        plan: &Plan,
        binds: &TokenStream,
        item_binds: &TokenStream,
    ) -> TokenStream {
        let form = &self.forms[plan.f];
        let a = form.occs[plan.k].args.len();
        let dynf = &self.ids.plans[pl].dynf;
        let links_fn = &self.ids.plans[pl].links;
        let evaln = &self.ids.plans[pl].evaln;
        let aliasf = &self.ids.plans[pl].alias;
        let dyn_expr = self.dyn_expr(plan);
        let link_stmts = self.link_stmts(plan);
        let alias_expr = self.alias_expr(plan);
        let mut counter = 0;
        let body_plain = self.eval_expr(&form.def.formula, form, plan, &mut counter, true);
        quote! {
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
        }
    }

    /// The checks on the target atom's arguments (constants, repeated variables) and the
    /// bindings of its variables; the member checks of a family's constant slots.
    fn target_binds(&self, plan: &Plan) -> (TokenStream, TokenStream, Vec<TokenStream>) {
        let form = &self.forms[plan.f];
        let def = &form.def;
        let target = &form.occs[plan.k];
        let pseudo: Vec<VarId> = form
            .members
            .as_ref()
            .map(|m| m.pseudo.clone())
            .unwrap_or_default();
        let mut member_checks = Vec::new();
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
        (check, binds, member_checks)
    }

    /// The innermost statement of the join: hand the grounding's loop variables to `sink`,
    /// unless an earlier occurrence of the same predicate holds the atom (counted there).
    fn join_emit(&self, plan: &Plan) -> TokenStream {
        let form = &self.forms[plan.f];
        let def = &form.def;
        let mut dedup = Vec::new();
        for o in form.occs.iter().take(plan.k) {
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
            dedup.push(if conds.is_empty() {
                quote! { true }
            } else {
                quote! { (#(#conds)&&*) }
            });
        }
        let item_vars: Vec<Ident> = plan.loop_vars.iter().map(|v| var_ident(*v)).collect();
        if dedup.is_empty() {
            quote! { sink(&[#(#item_vars),*]); }
        } else {
            quote! { if !(#(#dedup)||*) { sink(&[#(#item_vars),*]); } }
        }
    }

    /// The join's loop nest around `emit`, built inside out from the plan's steps.
    fn loop_nest(
        &self,
        plan: &Plan,
        emit: TokenStream,
        member_checks: &[TokenStream],
    ) -> TokenStream {
        let form = &self.forms[plan.f];
        let mut nest = emit;
        for s in plan.steps.iter().rev() {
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
                    let kt = &self.ids.forms[plan.f].consts;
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
                    let ev = &self.ids.preds[o.pred].ev;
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
                    let ix = &self.ids.indexes[ip];
                    let dims = &self.ids.preds[*pred].dims;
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
        nest
    }

    /// The dynamic test: another occurrence of a query predicate that is unknown.
    fn dyn_expr(&self, plan: &Plan) -> TokenStream {
        let form = &self.forms[plan.f];
        // A target inside a quantifier: the quantifier also reads the same occurrence at
        // other constants, unknown atoms in general.
        if form.occs[plan.k].quantified {
            return quote! { true };
        }
        let mut dyn_terms = Vec::new();
        for (j, o) in form.occs.iter().enumerate() {
            if j == plan.k || plan.guards.contains(&j) || !self.preds[o.pred].query {
                continue;
            }
            if o.quantified {
                dyn_terms.push(quote! { true });
                continue;
            }
            let ev = &self.ids.preds[o.pred].ev;
            let idx = self.index_expr(o.pred, &o.args);
            if o.pred == plan.pred {
                let same = same_as_target(&o.args);
                dyn_terms.push(quote! { (!(#same) && g.#ev[#idx] == __rt::UNKNOWN) });
            } else {
                dyn_terms.push(quote! { (g.#ev[#idx] == __rt::UNKNOWN) });
            }
        }
        if dyn_terms.is_empty() {
            quote! { false }
        } else {
            quote! { #(#dyn_terms)||* }
        }
    }

    /// The bindings of a cached grounding's loop variables (and a family member's constants).
    fn item_binds(&self, plan: &Plan) -> TokenStream {
        let form = &self.forms[plan.f];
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
            let kt = &self.ids.forms[plan.f].consts;
            for (j, v) in m.pseudo.iter().enumerate() {
                let pv = var_ident(*v);
                item_binds.extend(quote! { let #pv: u32 = #kt[#mv as usize][#j]; });
            }
        }
        item_binds
    }

    /// The other unknown atoms of a grounding (for hard clusters and linear neighbours).
    fn link_stmts(&self, plan: &Plan) -> TokenStream {
        let form = &self.forms[plan.f];
        let mut link_stmts = TokenStream::new();
        for (j, o) in form.occs.iter().enumerate() {
            if j == plan.k || plan.guards.contains(&j) || !self.preds[o.pred].query || o.quantified
            {
                continue;
            }
            let ev = &self.ids.preds[o.pred].ev;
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
        link_stmts
    }

    /// Whether another atom of a grounding (same predicate, outside quantifiers) is the atom.
    fn alias_expr(&self, plan: &Plan) -> TokenStream {
        let form = &self.forms[plan.f];
        let alias_terms: Vec<TokenStream> = form
            .occs
            .iter()
            .enumerate()
            .filter(|(j, o)| {
                *j != plan.k && !plan.guards.contains(j) && o.pred == plan.pred && !o.quantified
            })
            .map(|(_, o)| same_as_target(&o.args))
            .collect();
        if alias_terms.is_empty() {
            quote! { false }
        } else {
            quote! { #(#alias_terms)||* }
        }
    }

    /// Dense index of `pred(args)` with arguments as expressions.
    pub(super) fn index_expr(&self, pred: usize, args: &[Term]) -> TokenStream {
        let dims = &self.ids.preds[pred].dims;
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
    pub(super) fn eval_expr(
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
                    let s = &self.ids.preds[p].s;
                    quote! { (st.#s[#idx] != 0) }
                } else {
                    let ev = &self.ids.preds[p].ev;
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
}
