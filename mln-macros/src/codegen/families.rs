//! Formula families: formulas that differ only in constants and weights, compiled once (no
//! tokens here).

use super::*;

#[derive(Clone, Copy, PartialEq)]
pub(super) enum Kind {
    Soft(f64),
    /// Must be true.
    HardTrue,
    /// Must be false (a `-inf` weight).
    HardFalse,
    /// Soft, one weight per member of a formula family (`__W{f}[member]`).
    SoftTable,
}

/// An atom occurrence in a formula, in pre-order.
pub(super) struct Occ {
    pub(super) pred: usize,
    pub(super) args: Vec<Term>,
    /// Inside `EXIST`/`FORALL`.
    pub(super) quantified: bool,
}

pub(super) struct Form {
    pub(super) def: FormulaDef,
    pub(super) kind: Kind,
    pub(super) occs: Vec<Occ>,
    /// A family of formulas that differ only in constants (and weights): compiled once, the
    /// constants read from a table per member.
    pub(super) members: Option<Members>,
}

/// A family being collected: kind, abstracted formula, members' constants, weights, indices.
pub(super) type Group = (Kind, FormulaDef, Vec<Vec<u32>>, Vec<f64>, Vec<usize>);

/// The members of a formula family.
pub(super) struct Members {
    /// Each member's constants, one per constant slot (in order of appearance).
    pub(super) consts: Vec<Vec<u32>>,
    /// Each member's weight (soft families).
    pub(super) weights: Vec<f64>,
    /// The variables standing for the constant slots.
    pub(super) pseudo: Vec<VarId>,
    /// The variable holding the member index.
    pub(super) member: VarId,
}

/// `def` with each constant replaced by a fresh free variable (appended to its variables, in
/// order of appearance), and the constants' ids: the shape shared by a formula family.
pub(super) fn abstract_constants(def: &FormulaDef) -> (FormulaDef, Vec<u32>) {
    pub(super) fn walk(
        f: &mut Formula,
        vars: &mut Vec<mln_syntax::Variable>,
        consts: &mut Vec<u32>,
    ) {
        let mut term = |t: &mut Term, vars: &mut Vec<mln_syntax::Variable>| {
            if let Term::Const { domain, id } = *t {
                *t = Term::Var(VarId(vars.len() as u32));
                vars.push(mln_syntax::Variable {
                    name: format!("k{}", consts.len()),
                    domain,
                    per_constant: false,
                    quantified: false,
                });
                consts.push(id.0);
            }
        };
        match f {
            Formula::Atom(a) => a.args.iter_mut().for_each(|t| term(t, vars)),
            Formula::Equal(l, r) => {
                term(l, vars);
                term(r, vars);
            }
            Formula::Not(g) => walk(g, vars, consts),
            Formula::And(gs) | Formula::Or(gs) => gs.iter_mut().for_each(|g| walk(g, vars, consts)),
            Formula::Implies(a, b) | Formula::Equiv(a, b) => {
                walk(a, vars, consts);
                walk(b, vars, consts);
            }
            Formula::Exists(_, b) | Formula::Forall(_, b) => walk(b, vars, consts),
        }
    }
    let mut out = def.clone();
    let mut consts = Vec::new();
    walk(&mut out.formula, &mut out.variables, &mut consts);
    out.weight = Weight::Unspecified;
    out.span = None;
    (out, consts)
}

pub(super) fn collect_occs(f: &Formula, quantified: bool, out: &mut Vec<Occ>) {
    match f {
        Formula::Atom(a) => out.push(Occ {
            pred: a.predicate.index(),
            args: a.args.clone(),
            quantified,
        }),
        Formula::Equal(..) => {}
        Formula::Not(g) => collect_occs(g, quantified, out),
        Formula::And(gs) | Formula::Or(gs) => {
            gs.iter().for_each(|g| collect_occs(g, quantified, out))
        }
        Formula::Implies(a, b) | Formula::Equiv(a, b) => {
            collect_occs(a, quantified, out);
            collect_occs(b, quantified, out);
        }
        Formula::Exists(_, b) | Formula::Forall(_, b) => collect_occs(b, true, out),
    }
}
