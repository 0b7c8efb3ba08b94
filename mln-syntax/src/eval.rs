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
