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

/// The leaves of a three-valued (Kleene) evaluation by [`kleene`]: what each atom and
/// equality is (`None`: unknown), and how a quantifier is read.
///
/// The connectives are Kleene's strong ones: `!None = None`; a conjunction is false as soon
/// as one conjunct is, true if all are, else unknown (dually for disjunctions); `a => b` is
/// true when `a` is false or `b` true; `a <=> b` is known when both sides are.
pub trait Kleene {
    /// The value of an atom occurrence.
    fn atom(&mut self, atom: &crate::model::Atom) -> Option<bool>;
    /// The value of the equality `left = right`.
    fn equal(&mut self, left: Term, right: Term) -> Option<bool>;
    /// The value of `EXIST vars body` (`exists`) or `FORALL vars body`. By default the body's
    /// value (right when the leaves do not depend on the bound variables); a grounded
    /// evaluation expands the quantifier over its domains with [`kleene_fold`].
    fn quantified(&mut self, vars: &[VarId], exists: bool, body: &Formula) -> Option<bool> {
        let _ = (vars, exists);
        kleene(body, self)
    }
    /// Called before each sub-formula is evaluated; the value is handed back to
    /// [`Kleene::decided`]. A walk that records what the value depends on (the atoms it met)
    /// returns its record's length here.
    fn mark(&mut self) -> usize {
        0
    }
    /// Called when the sub-formula begun at `mark` has a known value: nothing it read can
    /// change that value, so a record can forget what was read since `mark`.
    fn decided(&mut self, mark: usize) {
        let _ = mark;
    }
}

/// The three-valued (Kleene) value of `formula` with leaves from `k`: `Some` when the known
/// leaves decide it, `None` when it depends on an unknown one. Conjunctions, disjunctions and
/// `=>` stop at the first operand that decides them (later operands are not visited).
pub fn kleene<K: Kleene + ?Sized>(formula: &Formula, k: &mut K) -> Option<bool> {
    let mark = k.mark();
    let value = match formula {
        Formula::Atom(a) => k.atom(a),
        Formula::Equal(l, r) => k.equal(*l, *r),
        Formula::Not(f) => kleene(f, k).map(|b| !b),
        Formula::And(fs) => kleene_fold(false, fs.iter().map(|f| kleene(f, k))),
        Formula::Or(fs) => kleene_fold(true, fs.iter().map(|f| kleene(f, k))),
        Formula::Implies(a, b) => match kleene(a, k) {
            Some(false) => Some(true),
            va => match (va, kleene(b, k)) {
                (_, Some(true)) => Some(true),
                (Some(true), Some(false)) => Some(false),
                _ => None,
            },
        },
        Formula::Equiv(a, b) => {
            let (va, vb) = (kleene(a, k), kleene(b, k));
            Some(va? == vb?)
        }
        Formula::Exists(vs, f) => k.quantified(vs, true, f),
        Formula::Forall(vs, f) => k.quantified(vs, false, f),
    };
    if value.is_some() {
        k.decided(mark);
    }
    value
}

/// A Kleene disjunction (`decisive = true`) or conjunction (`false`) of `values`, consumed
/// lazily: the first value equal to `decisive` decides it (the rest are not drawn); otherwise
/// it is `!decisive` if every value is known, else unknown. Also a quantifier over its
/// instances (`EXIST` is a disjunction, `FORALL` a conjunction).
pub fn kleene_fold(decisive: bool, values: impl IntoIterator<Item = Option<bool>>) -> Option<bool> {
    let mut out = Some(!decisive);
    for v in values {
        match v {
            Some(x) if x == decisive => return Some(decisive),
            Some(_) => {}
            None => out = None,
        }
    }
    out
}

/// The leaves of [`value_when_false`]: the guard atom false, every other atom unknown.
struct WhenFalse<'a>(&'a crate::model::Atom);

impl Kleene for WhenFalse<'_> {
    fn atom(&mut self, atom: &crate::model::Atom) -> Option<bool> {
        (atom == self.0).then_some(false)
    }

    fn equal(&mut self, l: Term, r: Term) -> Option<bool> {
        match (l, r) {
            _ if l == r => Some(true),
            (Term::Const { domain: a, .. }, Term::Const { domain: b, .. }) if a == b => Some(false),
            _ => None,
        }
    }
}

/// The value `formula` takes when `atom` is false, whatever the truth of every other atom
/// (`None` if it still depends on them): Kleene's three-valued evaluation ([`kleene`]) with
/// `atom` false and the other atoms unknown. This is the guard test of the grounder and of
/// `mln!`: where it is `Some`, only the groundings in which `atom` is true need to be visited.
///
/// Every occurrence equal to `atom` is false (the same terms name the same ground atom under
/// any binding). An equality is fixed when its sides are the same term (`x = x` holds) or two
/// different constants of one domain (`A = B` fails: constants are distinct); otherwise it
/// depends on the binding. A quantifier takes its body's value when that is fixed: `atom` is
/// meant to hold only free variables, so its value does not vary with the bound ones.
pub fn value_when_false(formula: &Formula, atom: &crate::model::Atom) -> Option<bool> {
    kleene(formula, &mut WhenFalse(atom))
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

    /// Leaves for the randomised test: atom `i` (a nullary predicate) known from `known[i]`,
    /// recording the unknown atoms it reads and forgetting those of decided sub-formulas.
    struct Partial<'a> {
        known: &'a [Option<bool>],
        read: Vec<usize>,
    }

    impl super::Kleene for Partial<'_> {
        fn atom(&mut self, atom: &Atom) -> Option<bool> {
            let i = atom.predicate.index();
            if self.known[i].is_none() {
                self.read.push(i);
            }
            self.known[i]
        }
        fn equal(&mut self, l: Term, r: Term) -> Option<bool> {
            Some(l == r)
        }
        fn mark(&mut self) -> usize {
            self.read.len()
        }
        fn decided(&mut self, mark: usize) {
            self.read.truncate(mark);
        }
    }

    /// A random formula over nullary atoms `0..n`, at most `depth` connectives deep.
    fn random_formula(seed: &mut u64, n: u64, depth: u32) -> Formula {
        let mut next = |m: u64| {
            *seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (*seed >> 33) % m
        };
        let atom = |i: u64| {
            Formula::Atom(Atom {
                predicate: PredicateId(i as u32),
                args: Vec::new(),
            })
        };
        if depth == 0 {
            return atom(next(n));
        }
        let (op, a) = (next(7), next(n));
        let mut sub = || random_formula(seed, n, depth - 1);
        match op {
            0 => atom(a),
            1 => Formula::Not(Box::new(sub())),
            2 => Formula::And(vec![sub(), sub(), sub()]),
            3 => Formula::Or(vec![sub(), sub()]),
            4 => Formula::Implies(Box::new(sub()), Box::new(sub())),
            5 => Formula::Equiv(Box::new(sub()), Box::new(sub())),
            _ => Formula::Exists(vec![VarId(0)], Box::new(sub())),
        }
    }

    /// Oracle: every completion of the unknown atoms, evaluated two-valued. A known value of
    /// `kleene` is the value of every completion, and the value of a completion depends only
    /// on the unknown atoms the walk kept as read.
    #[test]
    fn kleene_is_sound_and_keeps_what_the_value_depends_on() {
        let n = 4usize;
        let mut seed = 7u64;
        let def = dummy_def();
        let ctx = crate::eval::Context {
            def: &def,
            domain_sizes: &[1],
        };
        for case in 0..3000 {
            let f = random_formula(&mut seed, n as u64, 1 + case % 4);
            let known: Vec<Option<bool>> = (0..n)
                .map(|i| match (seed >> (2 * i + 20)) % 3 {
                    0 => None,
                    v => Some(v == 1),
                })
                .collect();
            let mut leaves = Partial {
                known: &known,
                read: Vec::new(),
            };
            let value = super::kleene(&f, &mut leaves);
            let read = leaves.read;
            assert_eq!(value.is_some(), read.is_empty(), "{f:?} {known:?}");
            let mut by_read = std::collections::HashMap::new();
            for bits in 0..1u32 << n {
                let world: Vec<bool> = (0..n)
                    .map(|i| known[i].unwrap_or(bits >> i & 1 == 1))
                    .collect();
                let t = crate::eval::formula(
                    &ctx,
                    &f,
                    &mut [ConstantId(0)],
                    &mut |p: PredicateId, _: &[ConstantId]| world[p.index()],
                );
                if let Some(v) = value {
                    assert_eq!(t, v, "{f:?} {known:?}");
                }
                let key: Vec<bool> = read.iter().map(|&i| world[i]).collect();
                assert_eq!(
                    *by_read.entry(key).or_insert(t),
                    t,
                    "{f:?} {known:?} {read:?}"
                );
            }
        }
    }

    /// A formula definition with one variable of domain 0 (the quantifiers' `VarId(0)`).
    fn dummy_def() -> crate::model::FormulaDef {
        let m = parse_model(
            "t = {A}\nS(t)\n1 EXIST x S(x)\n",
            "t.mln",
            &ParseOptions::default(),
        )
        .unwrap();
        m.formulas[0].clone()
    }
}
