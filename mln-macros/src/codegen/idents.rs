//! The identifier table: every name the generated module derives from a predicate, plan,
//! formula or index number, each pattern spelt once here and built once in [`Gen::new`].
//!
//! The fields double as a glossary of the generated `__Ground` (prepared grounding) and
//! `__State` (a chain's world).

use proc_macro2::Ident;
use quote::format_ident;

/// Every generated name, by what it belongs to.
pub(super) struct Idents {
    /// Per predicate (query or not), in model order.
    pub(super) preds: Vec<PredIdents>,
    /// Per plan, in plan order.
    pub(super) plans: Vec<PlanIdents>,
    /// Per compiled formula (family), in formula order.
    pub(super) forms: Vec<FormIdents>,
    /// `ix_{n}`: the `__Ground` field of join index `n` (`Gen::indexes` order).
    pub(super) indexes: Vec<Ident>,
}

/// The names of predicate `p`'s items. Fields of `__Ground` unless said otherwise; the ones
/// after `off` exist for query predicates only, those marked (block) for `!` predicates only,
/// (single) for the others.
pub(super) struct PredIdents {
    /// `dims_p`: the domain size of each argument.
    pub(super) dims: Ident,
    /// `ev_p`: the dense evidence array (1 true, 0 false, `UNKNOWN`).
    pub(super) ev: Ident,
    /// `unk_p`: the dense index of each unknown atom.
    pub(super) unk: Ident,
    /// `uarg_p`: the arguments of each unknown atom.
    pub(super) uarg: Ident,
    /// `base_p`: each unknown atom's constant log-odds (folded groundings).
    pub(super) base: Ident,
    /// `hc_p`: each unknown atom's constant hard flags.
    pub(super) hc: Ident,
    /// `pos_p`: dense index to unknown-atom index (`u32::MAX`: not unknown).
    pub(super) pos: Ident,
    /// `off_p`: the first global id (tally index) of the predicate's unknown atoms.
    pub(super) off: Ident,
    /// `s_p`: the `__State` field holding the value of every atom (dense).
    pub(super) s: Ident,
    /// `bt_p` (block): the `__State` field holding each block's true atom.
    pub(super) bt: Ident,
    /// `blk_p` (block): each block's first unknown atom and length.
    pub(super) blk: Ident,
    /// `bof_p` (block): the block of each unknown atom.
    pub(super) bof: Ident,
    /// `meta_p`: the per-atom records (type `mty`), in sweep order.
    pub(super) meta: Ident,
    /// `items_p`: the cached generic groundings (loop variables) the records point into.
    pub(super) items: Ident,
    /// `mpos_p`: unknown-atom index to record index.
    pub(super) mpos: Ident,
    /// `lbase_p`: each record's constant log-odds, linear `d0`s included.
    pub(super) lbase: Ident,
    /// `lin_p`: the fast-path records (type `lty`), in sweep order.
    pub(super) lin: Ident,
    /// `lgrp_p`: the linear neighbour groups the records point into.
    pub(super) lgrp: Ident,
    /// `lent_p`: the neighbours of the groups.
    pub(super) lent: Ident,
    /// `lany_p` (block): whether a block has any log-odds group.
    pub(super) lany: Ident,
    /// `agen_p` (block): whether an atom has generic groundings or hard flags.
    pub(super) agen: Ident,
    /// `bgen_p` (block): whether any atom of a block has.
    pub(super) bgen: Ident,
    /// `pr_p` (block): per pair-table partner, each block's range of `pairs`.
    pub(super) pr: Ident,
    /// `pairs_p` (block): per pair-table partner, (neighbour block, its first atom, table).
    pub(super) pairs: Ident,
    /// `pt_p` (block): the pool of pair tables.
    pub(super) pt: Ident,
    /// `xp_p` (block): the product form of the block updates (`__rt::BlockProducts`).
    pub(super) xp: Ident,
    /// `sing_p` (single): the records of the atoms outside hard clusters.
    pub(super) sing: Ident,
    /// `th_p` (single): the threshold tables.
    pub(super) th: Ident,
    /// `fast0_p` (single): atoms with a constant conditional: (state index, threshold).
    pub(super) fast0: Ident,
    /// `fast1_p` (single): per partner, atoms with one linear neighbour: (state index,
    /// neighbour, threshold with the neighbour false, true).
    pub(super) fast1: Ident,
    /// `fastn_p` (single): atoms whose neighbours are all linear with at most one group per
    /// partner, as CSR rows: (state index, table zero, per partner the end of its entries in
    /// `fent_p` and its index effect).
    pub(super) fastn: Ident,
    /// `fent_p` (single): per partner, the neighbours of the `fastn_p` rows, row after row.
    pub(super) fent: Ident,
    /// `fastc_p` (single, two partners or more): per partner `k`, atoms whose neighbours are
    /// all linear, one or more of them (one group) from partner `k` and at most one from each
    /// other partner: (state index, table zero, its number of `k` neighbours (degree), their
    /// index effect, then per other partner its neighbour (`u32::MAX`: none) and index
    /// effect), by degree (most first).
    pub(super) fastc: Ident,
    /// `fcent_p` (single): per partner `k`, the neighbours of the `fastc_p[k]` rows, in row
    /// order, each row's degree of them.
    pub(super) fcent: Ident,
    /// `fcrun_p` (single): per partner `k`, the runs of `fastc_p[k]`: (degree, rows).
    pub(super) fcrun: Ident,
    /// `rest_p` (single): the other records.
    pub(super) rest: Ident,
    /// `__fast_p` (single): function, the sweep's fast classes of the predicate.
    pub(super) fast: Ident,
    /// `__Mp`: the type of a generic-path record.
    pub(super) mty: Ident,
    /// `__Lp`: the type of a fast-path record.
    pub(super) lty: Ident,
    /// `__delta_p`: function, an atom's log-odds and hard flags.
    pub(super) delta: Ident,
    /// `__counts_p`: function, the net counts of an atom's generic groundings.
    pub(super) counts: Ident,
    /// `__draw_p` (single): function, draws an atom from its conditional.
    pub(super) draw: Ident,
    /// `__lie_p` (single): function, the linear neighbours' move of the table index.
    pub(super) lie: Ident,
    /// `__lwe_p`: function, the linear neighbours' part of the log-odds.
    pub(super) lwe: Ident,
    /// `__benergy_p` (block): function, a block's soft energies and forbidden values (groups
    /// of linked blocks).
    pub(super) benergy: Ident,
}

/// The names of plan `pl`'s items.
pub(super) struct PlanIdents {
    /// `c_pl`: the `__Ground` field caching the plan's groundings that do not alias the atom.
    pub(super) c: Ident,
    /// `ca_pl`: the same for groundings that hold the atom twice.
    pub(super) ca: Ident,
    /// `__join_pl`: function, enumerates the groundings holding an atom at the position.
    pub(super) join: Ident,
    /// `__dyn_pl`: function, whether a grounding touches another unknown atom.
    pub(super) dynf: Ident,
    /// `__links_pl`: function, the other unknown atoms of a grounding.
    pub(super) links: Ident,
    /// `__alias_pl`: function, whether another atom of the grounding is the atom itself.
    pub(super) alias: Ident,
    /// `__eval_pl`: function, the formula with the atom set to `v`.
    pub(super) eval: Ident,
    /// `__evaln_pl`: the same for a grounding that does not alias the atom.
    pub(super) evaln: Ident,
}

/// The names of compiled formula `f`'s items.
pub(super) struct FormIdents {
    /// `__Kf`: static, the constants of each member of a family.
    pub(super) consts: Ident,
    /// `__Wf`: static, the weight of each member of a soft family.
    pub(super) weights: Ident,
    /// `n_f`: local of the count kernels, the net count of the formula's groundings.
    pub(super) count: Ident,
}

impl Idents {
    /// The names for `preds` predicates, `plans` plans, `forms` formulas, `indexes` indexes.
    pub(super) fn new(preds: usize, plans: usize, forms: usize, indexes: usize) -> Self {
        Idents {
            preds: (0..preds).map(PredIdents::new).collect(),
            plans: (0..plans).map(PlanIdents::new).collect(),
            forms: (0..forms).map(FormIdents::new).collect(),
            indexes: (0..indexes).map(|i| format_ident!("ix_{}", i)).collect(),
        }
    }
}

impl PredIdents {
    fn new(p: usize) -> Self {
        let f = |prefix: &str| format_ident!("{}{}", prefix, p);
        PredIdents {
            dims: f("dims_"),
            ev: f("ev_"),
            unk: f("unk_"),
            uarg: f("uarg_"),
            base: f("base_"),
            hc: f("hc_"),
            pos: f("pos_"),
            off: f("off_"),
            s: f("s_"),
            bt: f("bt_"),
            blk: f("blk_"),
            bof: f("bof_"),
            meta: f("meta_"),
            items: f("items_"),
            mpos: f("mpos_"),
            lbase: f("lbase_"),
            lin: f("lin_"),
            lgrp: f("lgrp_"),
            lent: f("lent_"),
            lany: f("lany_"),
            agen: f("agen_"),
            bgen: f("bgen_"),
            pr: f("pr_"),
            pairs: f("pairs_"),
            pt: f("pt_"),
            xp: f("xp_"),
            sing: f("sing_"),
            th: f("th_"),
            fast0: f("fast0_"),
            fast1: f("fast1_"),
            fastn: f("fastn_"),
            fent: f("fent_"),
            fastc: f("fastc_"),
            fcent: f("fcent_"),
            fcrun: f("fcrun_"),
            rest: f("rest_"),
            fast: f("__fast_"),
            mty: f("__M"),
            lty: f("__L"),
            delta: f("__delta_"),
            counts: f("__counts_"),
            draw: f("__draw_"),
            lie: f("__lie_"),
            lwe: f("__lwe_"),
            benergy: f("__benergy_"),
        }
    }
}

impl PlanIdents {
    fn new(pl: usize) -> Self {
        let f = |prefix: &str| format_ident!("{}{}", prefix, pl);
        PlanIdents {
            c: f("c_"),
            ca: f("ca_"),
            join: f("__join_"),
            dynf: f("__dyn_"),
            links: f("__links_"),
            alias: f("__alias_"),
            eval: f("__eval_"),
            evaln: f("__evaln_"),
        }
    }
}

impl FormIdents {
    fn new(f: usize) -> Self {
        FormIdents {
            consts: format_ident!("__K{}", f),
            weights: format_ident!("__W{}", f),
            count: format_ident!("n_{}", f),
        }
    }
}

/// `x{v}`: the generated local holding variable `v` of a formula.
pub(super) fn var_ident(v: mln_syntax::VarId) -> Ident {
    format_ident!("x{}", v.0)
}

/// `a{i}`: the `i`-th parameter of a generated accessor.
pub(super) fn param_ident(i: usize) -> Ident {
    format_ident!("a{}", i)
}
