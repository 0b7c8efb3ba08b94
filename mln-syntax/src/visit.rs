//! The one walk over a checked [`Formula`]: its atoms, equalities and terms in text order
//! (pre-order, left to right), each with the variables its enclosing quantifiers bind.
//!
//! Implement [`Visitor`] for a walk of your own, or use the ready-made collections
//! [`atoms`], [`terms`] and [`variables`]; [`for_each_term_mut`] rewrites terms in place.

use crate::model::{Atom, Formula, Term, VarId};

/// What a [`walk`] calls at the leaves of a formula. `bound` lists the variables bound by the
/// quantifiers enclosing the leaf, outermost first (empty outside any quantifier).
///
/// The default [`Visitor::atom`] and [`Visitor::equality`] call [`Visitor::term`] on each of
/// their terms, so a visitor that only cares about terms overrides `term` alone.
pub trait Visitor<'f> {
    /// An atom occurrence.
    fn atom(&mut self, atom: &'f Atom, bound: &[VarId]) {
        for t in &atom.args {
            self.term(t, bound);
        }
    }

    /// An equality `left = right` (also under a `Not` for `!=`).
    fn equality(&mut self, left: &'f Term, right: &'f Term, bound: &[VarId]) {
        self.term(left, bound);
        self.term(right, bound);
    }

    /// A term of an atom or an equality.
    fn term(&mut self, _term: &'f Term, _bound: &[VarId]) {}
}

/// Calls `visitor` on every leaf of `formula`, in text order.
pub fn walk<'f>(formula: &'f Formula, visitor: &mut impl Visitor<'f>) {
    let mut bound = Vec::new();
    walk_in(formula, visitor, &mut bound);
}

fn walk_in<'f>(f: &'f Formula, v: &mut impl Visitor<'f>, bound: &mut Vec<VarId>) {
    match f {
        Formula::Atom(a) => v.atom(a, bound),
        Formula::Equal(l, r) => v.equality(l, r, bound),
        Formula::Not(g) => walk_in(g, v, bound),
        Formula::And(gs) | Formula::Or(gs) => gs.iter().for_each(|g| walk_in(g, v, bound)),
        Formula::Implies(a, b) | Formula::Equiv(a, b) => {
            walk_in(a, v, bound);
            walk_in(b, v, bound);
        }
        Formula::Exists(vars, body) | Formula::Forall(vars, body) => {
            let len = bound.len();
            bound.extend_from_slice(vars);
            walk_in(body, v, bound);
            bound.truncate(len);
        }
    }
}

/// Every atom occurrence of `formula`, in text order (repeats included).
pub fn atoms(formula: &Formula) -> Vec<&Atom> {
    struct Atoms<'f>(Vec<&'f Atom>);
    impl<'f> Visitor<'f> for Atoms<'f> {
        fn atom(&mut self, atom: &'f Atom, _: &[VarId]) {
            self.0.push(atom);
        }
    }
    let mut out = Atoms(Vec::new());
    walk(formula, &mut out);
    out.0
}

/// Every term of `formula`'s atoms and equalities, in text order (repeats included).
pub fn terms(formula: &Formula) -> Vec<Term> {
    struct Terms(Vec<Term>);
    impl Visitor<'_> for Terms {
        fn term(&mut self, term: &Term, _: &[VarId]) {
            self.0.push(*term);
        }
    }
    let mut out = Terms(Vec::new());
    walk(formula, &mut out);
    out.0
}

/// The variables occurring in `formula`'s atoms and equalities, each once, in order of first
/// occurrence; with `free_only`, those bound by a quantifier of `formula` are left out.
pub fn variables(formula: &Formula, free_only: bool) -> Vec<VarId> {
    struct Vars {
        free_only: bool,
        out: Vec<VarId>,
    }
    impl Visitor<'_> for Vars {
        fn term(&mut self, term: &Term, bound: &[VarId]) {
            if let Term::Var(v) = term {
                let skipped = self.free_only && bound.contains(v);
                if !skipped && !self.out.contains(v) {
                    self.out.push(*v);
                }
            }
        }
    }
    let mut vars = Vars {
        free_only,
        out: Vec::new(),
    };
    walk(formula, &mut vars);
    vars.out
}

/// Calls `f` on every term of `formula`'s atoms and equalities, in text order, letting it
/// rewrite the term (quantifier variable lists are not terms and are left as they are).
pub fn for_each_term_mut(formula: &mut Formula, f: &mut impl FnMut(&mut Term)) {
    match formula {
        Formula::Atom(a) => a.args.iter_mut().for_each(&mut *f),
        Formula::Equal(l, r) => {
            f(l);
            f(r);
        }
        Formula::Not(g) | Formula::Exists(_, g) | Formula::Forall(_, g) => for_each_term_mut(g, f),
        Formula::And(gs) | Formula::Or(gs) => gs.iter_mut().for_each(|g| for_each_term_mut(g, f)),
        Formula::Implies(a, b) | Formula::Equiv(a, b) => {
            for_each_term_mut(a, f);
            for_each_term_mut(b, f);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{ParseOptions, parse_model};

    fn first(text: &str) -> crate::FormulaDef {
        let m = parse_model(text, "t.mln", &ParseOptions::default()).unwrap();
        m.formulas[0].clone()
    }

    const DECLS: &str = "P(t)\nQ(t, t)\n";

    #[test]
    fn atoms_in_text_order_with_repeats() {
        let def = first(&format!(
            "{DECLS}1 P(x) ^ EXIST y (Q(x, y) v P(x)) => !Q(x, x)\n"
        ));
        let names: Vec<(u32, Vec<Term>)> = atoms(&def.formula)
            .iter()
            .map(|a| (a.predicate.0, a.args.clone()))
            .collect();
        let (x, y) = (Term::Var(VarId(0)), Term::Var(VarId(1)));
        assert_eq!(
            names,
            [(0, vec![x]), (1, vec![x, y]), (0, vec![x]), (1, vec![x, x])]
        );
    }

    #[test]
    fn free_and_all_variables() {
        let def = first(&format!("{DECLS}1 EXIST y (Q(y, x)) ^ z = x ^ P(A)\n"));
        let name = |v: &VarId| def.variables[v.index()].name.clone();
        let all: Vec<_> = variables(&def.formula, false).iter().map(name).collect();
        let free: Vec<_> = variables(&def.formula, true).iter().map(name).collect();
        assert_eq!(all, ["y", "x", "z"]);
        assert_eq!(free, ["x", "z"]);
        // Every term, the constant included, in order.
        assert_eq!(terms(&def.formula).len(), 5);
    }

    #[test]
    fn visitor_sees_the_binding_quantifiers() {
        struct Depths(Vec<usize>);
        impl Visitor<'_> for Depths {
            fn atom(&mut self, _: &Atom, bound: &[VarId]) {
                self.0.push(bound.len());
            }
        }
        let def = first(&format!(
            "{DECLS}1 P(x) ^ FORALL y ((EXIST z (Q(y, z))) v P(y))\n"
        ));
        let mut d = Depths(Vec::new());
        walk(&def.formula, &mut d);
        assert_eq!(d.0, [0, 2, 1]);
    }

    #[test]
    fn terms_rewritten_in_place() {
        let mut def = first(&format!("{DECLS}1 P(x) => Q(x, A) ^ x = y\n"));
        let mut seen = 0;
        for_each_term_mut(&mut def.formula, &mut |t| {
            seen += 1;
            if let Term::Var(_) = t {
                *t = Term::Var(VarId(9));
            }
        });
        assert_eq!(seen, 5);
        let vars = variables(&def.formula, false);
        assert_eq!(vars, [VarId(9)]);
    }
}
