//! Evaluating a formula grounding: given constants for a formula's variables and the truth of
//! ground atoms, is the formula (or a clause of it) true? This is what a grounder needs for
//! [`crate::Semantics::PerFormula`], where the formula as a whole is the factor.
//!
//! A *binding* is a slice indexed by [`VarId`] (length `FormulaDef::variables.len()`): the
//! caller fills the free variables; quantified variables are overwritten while their
//! quantifier enumerates `0..domain_sizes[domain]`.

use crate::clause::Literal;
use crate::model::{ConstantId, Formula, FormulaDef, PredicateId, Term, VarId};

/// The truth of ground atoms in the world being scored: `world(predicate, args)`.
pub trait World {
    /// Is `predicate(args)` true?
    fn holds(&mut self, predicate: PredicateId, args: &[ConstantId]) -> bool;
}

impl<F: FnMut(PredicateId, &[ConstantId]) -> bool> World for F {
    fn holds(&mut self, predicate: PredicateId, args: &[ConstantId]) -> bool {
        self(predicate, args)
    }
}

/// Everything an evaluation reads besides the world.
pub struct Context<'a> {
    /// The formula whose variables the binding assigns.
    pub def: &'a FormulaDef,
    /// Number of constants of each domain in this world, indexed by `DomainId`
    /// (quantifiers range over `0..size`).
    pub domain_sizes: &'a [usize],
}

#[inline]
fn resolve(term: Term, binding: &[ConstantId]) -> ConstantId {
    match term {
        Term::Var(v) => binding[v.index()],
        Term::Const { id, .. } => id,
    }
}

fn atom_holds(atom: &crate::model::Atom, binding: &[ConstantId], world: &mut impl World) -> bool {
    // Arities are small: avoid an allocation per atom.
    const INLINE: usize = 16;
    if atom.args.len() <= INLINE {
        let mut buf = [ConstantId(0); INLINE];
        for (slot, &t) in buf.iter_mut().zip(&atom.args) {
            *slot = resolve(t, binding);
        }
        world.holds(atom.predicate, &buf[..atom.args.len()])
    } else {
        let args: Vec<ConstantId> = atom.args.iter().map(|&t| resolve(t, binding)).collect();
        world.holds(atom.predicate, &args)
    }
}

/// The truth of `formula` (a sub-formula of `ctx.def`) under `binding`.
pub fn formula(
    ctx: &Context<'_>,
    formula: &Formula,
    binding: &mut [ConstantId],
    world: &mut impl World,
) -> bool {
    match formula {
        Formula::Atom(atom) => atom_holds(atom, binding, world),
        Formula::Equal(a, b) => resolve(*a, binding) == resolve(*b, binding),
        Formula::Not(f) => !self::formula(ctx, f, binding, world),
        Formula::And(fs) => fs.iter().all(|f| self::formula(ctx, f, binding, world)),
        Formula::Or(fs) => fs.iter().any(|f| self::formula(ctx, f, binding, world)),
        Formula::Implies(a, b) => {
            !self::formula(ctx, a, binding, world) || self::formula(ctx, b, binding, world)
        }
        Formula::Equiv(a, b) => {
            self::formula(ctx, a, binding, world) == self::formula(ctx, b, binding, world)
        }
        Formula::Exists(vars, body) => quantified(ctx, vars, body, true, binding, world),
        Formula::Forall(vars, body) => quantified(ctx, vars, body, false, binding, world),
    }
}

/// `EXIST` (`exists = true`) or `FORALL` over `vars`, enumerating their domains in order.
fn quantified(
    ctx: &Context<'_>,
    vars: &[VarId],
    body: &Formula,
    exists: bool,
    binding: &mut [ConstantId],
    world: &mut impl World,
) -> bool {
    let Some((&first, rest)) = vars.split_first() else {
        return formula(ctx, body, binding, world);
    };
    let size = ctx.domain_sizes[ctx.def.variables[first.index()].domain.index()];
    for c in 0..size as u32 {
        binding[first.index()] = ConstantId(c);
        if quantified(ctx, rest, body, exists, binding, world) == exists {
            return exists;
        }
    }
    !exists
}

/// The truth of one clause literal under `binding`.
pub fn literal(
    ctx: &Context<'_>,
    literal: &Literal,
    binding: &mut [ConstantId],
    world: &mut impl World,
) -> bool {
    match literal {
        Literal::Atom { positive, atom } => atom_holds(atom, binding, world) == *positive,
        Literal::Equal {
            positive,
            left,
            right,
        } => (resolve(*left, binding) == resolve(*right, binding)) == *positive,
        Literal::Exists { vars, body } => quantified(ctx, vars, body, true, binding, world),
    }
}

/// The truth of a clause (a disjunction of literals) under `binding`.
pub fn clause(
    ctx: &Context<'_>,
    literals: &[Literal],
    binding: &mut [ConstantId],
    world: &mut impl World,
) -> bool {
    literals.iter().any(|l| literal(ctx, l, binding, world))
}

/// The value `formula` takes when `atom` is false, whatever the truth of every other atom
/// (`None` if it still depends on them): Kleene's three-valued evaluation with `atom` false
/// and the other atoms unknown. This is the guard test of the grounder and of `mln!`: where
/// it is `Some`, only the groundings in which `atom` is true need to be visited.
///
/// Every occurrence equal to `atom` is false (the same terms name the same ground atom under
/// any binding). An equality is fixed when its sides are the same term (`x = x` holds) or two
/// different constants of one domain (`A = B` fails: constants are distinct); otherwise it
/// depends on the binding. A quantifier takes its body's value when that is fixed: `atom` is
/// meant to hold only free variables, so its value does not vary with the bound ones.
pub fn value_when_false(formula: &Formula, atom: &crate::model::Atom) -> Option<bool> {
    let v = |f: &Formula| value_when_false(f, atom);
    match formula {
        Formula::Atom(a) => (a == atom).then_some(false),
        Formula::Equal(l, r) => match (l, r) {
            _ if l == r => Some(true),
            (Term::Const { domain: a, .. }, Term::Const { domain: b, .. }) if a == b => Some(false),
            _ => None,
        },
        Formula::Not(f) => v(f).map(|b| !b),
        Formula::And(fs) => {
            let mut all = Some(true);
            for f in fs {
                match v(f) {
                    Some(false) => return Some(false),
                    None => all = None,
                    Some(true) => {}
                }
            }
            all
        }
        Formula::Or(fs) => {
            let mut any = Some(false);
            for f in fs {
                match v(f) {
                    Some(true) => return Some(true),
                    None => any = None,
                    Some(false) => {}
                }
            }
            any
        }
        Formula::Implies(a, b) => match (v(a), v(b)) {
            (Some(false), _) | (_, Some(true)) => Some(true),
            (Some(true), Some(false)) => Some(false),
            _ => None,
        },
        Formula::Equiv(a, b) => match (v(a), v(b)) {
            (Some(x), Some(y)) => Some(x == y),
            _ => None,
        },
        Formula::Exists(_, f) | Formula::Forall(_, f) => v(f),
    }
}

#[cfg(test)]
mod tests {
    use super::value_when_false;
    use crate::model::{Atom, ConstantId, DomainId, Formula, PredicateId, Term, VarId};
    use crate::{ParseOptions, parse_model};

    /// The value when the first atom of the model's first formula is false.
    fn guard(formula: &str) -> Option<bool> {
        let text = format!("t = {{A, B}}\nF(t, t)\nS(t)\nC(t)\n1 {formula}\n");
        let m = parse_model(&text, "t.mln", &ParseOptions::default()).unwrap();
        let f = &m.formulas[0].formula;
        let first = crate::visit::atoms(f)[0].clone();
        value_when_false(f, &first)
    }

    #[test]
    fn connectives() {
        assert_eq!(guard("F(x, y) => (S(x) <=> S(y))"), Some(true));
        assert_eq!(guard("F(x, y) ^ S(x)"), Some(false));
        assert_eq!(guard("F(x, y) v S(x)"), None);
        assert_eq!(guard("!F(x, y) v S(x)"), Some(true));
        assert_eq!(guard("F(x, y) <=> S(x)"), None);
        assert_eq!(guard("S(x) => C(x)"), Some(true));
        assert_eq!(guard("S(x) ^ EXIST y (F(x, y) v C(y))"), Some(false));
        assert_eq!(guard("S(x) v EXIST y (F(x, y) v C(y))"), None);
        assert_eq!(guard("F(x, x) ^ EXIST y (S(y))"), Some(false));
    }

    #[test]
    fn every_occurrence_of_the_atom_is_false() {
        // The second `S(x)` is the same ground atom as the first, whatever x is.
        assert_eq!(guard("S(x) v (C(x) ^ S(x))"), Some(false));
        assert_eq!(guard("S(x) v (C(x) ^ S(y))"), None);
        assert_eq!(guard("(S(x) <=> S(x)) v C(x)"), Some(true));
    }

    #[test]
    fn equalities() {
        // `x = x` always holds: the generator's rule, which the grounder's lacked.
        assert_eq!(guard("F(x, y) ^ x = x"), Some(false));
        assert_eq!(guard("F(x, y) v x = x"), Some(true));
        assert_eq!(guard("F(x, y) v !(y = y)"), Some(false));
        // `x = y` depends on the binding.
        assert_eq!(guard("F(x, y) v x = y"), None);
        assert_eq!(guard("F(x, y) v x != y"), None);
        assert_eq!(guard("F(x, y) => x != y"), Some(true));
        assert_eq!(guard("F(x, y) v x = A"), None);

        // Two constants (as `expand_per_constant` leaves them): equal iff the same constant.
        let d = DomainId(0);
        let (a, b) = (
            Term::Const {
                domain: d,
                id: ConstantId(0),
            },
            Term::Const {
                domain: d,
                id: ConstantId(1),
            },
        );
        let g = Atom {
            predicate: PredicateId(0),
            args: vec![Term::Var(VarId(0))],
        };
        let or = |e: Formula| Formula::Or(vec![Formula::Atom(g.clone()), e]);
        assert_eq!(value_when_false(&or(Formula::Equal(a, b)), &g), Some(false));
        assert_eq!(value_when_false(&or(Formula::Equal(a, a)), &g), Some(true));
        // Constants of two domains are not compared.
        let c = Term::Const {
            domain: DomainId(1),
            id: ConstantId(1),
        };
        assert_eq!(value_when_false(&or(Formula::Equal(a, c)), &g), None);
    }
}
