//! Clausal form: each formula as a conjunction of clauses (disjunctions of literals), each
//! clause linked to its source formula and, under Alchemy's semantics, its share of the weight.
//!
//! Conversion: `=>` and `<=>` are eliminated, negations are pushed to the atoms (negation
//! normal form), universal quantifiers that are not inside an existential are dropped (their
//! variables are free, i.e. universal, already), and `v` is distributed over `^`.
//!
//! **Existentials are kept, not expanded**: the domain of an existential variable may be open
//! and only known once evidence is read, so a sub-formula `EXIST y (F)` (in negation normal
//! form) becomes one [`Literal::Exists`] whose body is `F` in negation normal form. A grounder
//! expands it over the domain of `y` for the world at hand: the literal is true for a binding of
//! the clause's free variables iff `F` is true for some constant(s) of the bound variables, i.e.
//! it stands for the disjunction `F[y:=c1] v F[y:=c2] v ...`. ([`crate::eval`] evaluates it
//! directly.) A universal outside every existential (`FORALL y F`, or `!EXIST y F`, which is
//! `FORALL y !F` in NNF) is dropped: its variables are grounded like free variables (they are
//! listed in [`Clause::variables`]). A universal inside an existential stays in that
//! existential's body.

use crate::model::{Atom, FormulaId, Term, VarId, Weight};

/// The two ways of attaching a formula's weight to the ground network.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Semantics {
    /// Richardson & Domingos, as pracmln does: each true grounding of a weighted formula adds
    /// the formula's weight once. The factor is the *formula*; its clauses carry no weight
    /// ([`Clause::weight`] is `None`) and serve hard-constraint checking and SAT-style
    /// inference only.
    #[default]
    PerFormula,
    /// Alchemy: the formula is converted to clauses and its weight is split evenly among them
    /// (`w / n` each for `n` clauses); each clause is its own factor. For a formula that is
    /// not a single clause (e.g. a conjunction `A ^ B`) this is a *different* distribution from
    /// `PerFormula`: a world satisfying one conjunct gets part of the weight.
    AlchemyClauses,
}

/// A literal of a clause.
#[derive(Debug, Clone, PartialEq)]
pub enum Literal {
    /// `P(..)` (positive) or `!P(..)`.
    Atom {
        /// False for a negated atom.
        positive: bool,
        /// The atom.
        atom: Atom,
    },
    /// `t1 = t2` (positive) or `t1 != t2`.
    Equal {
        /// False for `!=`.
        positive: bool,
        /// Left term.
        left: Term,
        /// Right term.
        right: Term,
    },
    /// `EXIST vars (body)`, body in negation normal form (only `Atom`, `Equal`, `Not` directly
    /// above those two, `And`, `Or`, `Exists`, `Forall`). True iff the body holds for some
    /// constants of the bound variables.
    Exists {
        /// The bound variables.
        vars: Vec<VarId>,
        /// The body, in negation normal form.
        body: crate::model::Formula,
    },
}

/// A disjunction of literals from one formula.
#[derive(Debug, Clone, PartialEq)]
pub struct Clause {
    /// The formula it came from ([`crate::Model::formulas`] index).
    pub formula: FormulaId,
    /// The literals (no duplicates; a clause that is always true is dropped).
    pub literals: Vec<Literal>,
    /// The variables to ground the clause over (free in the clause; may include variables
    /// of dropped universal quantifiers), in id order.
    pub variables: Vec<VarId>,
    /// Under [`Semantics::AlchemyClauses`]: the clause's share of the formula's weight
    /// (`Weight::Soft(w / n)`, or `Hard`/`Unspecified` as the formula's). Under
    /// [`Semantics::PerFormula`]: `None`, the weight belongs to the formula.
    pub weight: Option<Weight>,
}

/// The clausal form of a whole model.
#[derive(Debug, Clone, PartialEq)]
pub struct ClausalForm {
    /// The semantics the weights were attached with.
    pub semantics: Semantics,
    /// All clauses, formula by formula.
    pub clauses: Vec<Clause>,
    /// For each formula, the range of its clauses in `clauses` (an empty range for a formula
    /// that is always true).
    pub formula_clauses: Vec<std::ops::Range<usize>>,
}

/// The clause count above which a formula's conversion is refused (distribution is
/// exponential in the worst case; so is negation normal form, see [`MAX_NNF_NODES`]).
pub const MAX_CLAUSES_PER_FORMULA: usize = 4096;

use crate::model::{Formula, FormulaDef, Model};

/// Why a formula could not be put in clausal form.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TooManyClauses {
    /// The formula.
    pub formula: FormulaId,
}

/// A formula in negation normal form, with existential literals as leaves.
enum Nnf {
    Lit(Literal),
    And(Vec<Nnf>),
    Or(Vec<Nnf>),
}

/// The node count above which negation normal form is refused: each `<=>` doubles both of its
/// sides, so nested equivalences grow exponentially (`A <=> (B <=> (C <=> ...))`).
pub const MAX_NNF_NODES: usize = 200_000;

/// `f` (negated if `negate`) in negation normal form as a [`Formula`]: only atoms, equalities,
/// `Not` directly above those, `And`, `Or`, `Exists`, `Forall`. `None` if the result would
/// have more than [`MAX_NNF_NODES`] nodes.
pub fn negation_normal_form(f: &Formula, negate: bool) -> Option<Formula> {
    let mut budget = MAX_NNF_NODES;
    nnf(f, negate, &mut budget)
}

fn nnf(f: &Formula, negate: bool, budget: &mut usize) -> Option<Formula> {
    *budget = budget.checked_sub(1)?;
    Some(match f {
        Formula::Atom(_) | Formula::Equal(..) => {
            if negate {
                Formula::Not(Box::new(f.clone()))
            } else {
                f.clone()
            }
        }
        Formula::Not(g) => nnf(g, !negate, budget)?,
        Formula::And(gs) | Formula::Or(gs) => {
            let parts = gs
                .iter()
                .map(|g| nnf(g, negate, budget))
                .collect::<Option<Vec<_>>>()?;
            if matches!(f, Formula::And(_)) != negate {
                Formula::And(parts)
            } else {
                Formula::Or(parts)
            }
        }
        Formula::Implies(a, b) => {
            // A => B is !A v B; its negation is A ^ !B.
            let a = nnf(a, !negate, budget)?;
            let b = nnf(b, negate, budget)?;
            if negate {
                Formula::And(vec![a, b])
            } else {
                Formula::Or(vec![a, b])
            }
        }
        Formula::Equiv(a, b) => {
            // A <=> B is (!A v B) ^ (A v !B); its negation is (A v B) ^ (!A v !B).
            let (pa, na) = (nnf(a, false, budget)?, nnf(a, true, budget)?);
            let (pb, nb) = (nnf(b, false, budget)?, nnf(b, true, budget)?);
            if negate {
                Formula::And(vec![Formula::Or(vec![pa, pb]), Formula::Or(vec![na, nb])])
            } else {
                Formula::And(vec![Formula::Or(vec![na, pb]), Formula::Or(vec![pa, nb])])
            }
        }
        Formula::Exists(vars, body) | Formula::Forall(vars, body) => {
            let body = Box::new(nnf(body, negate, budget)?);
            if matches!(f, Formula::Exists(..)) != negate {
                Formula::Exists(vars.clone(), body)
            } else {
                Formula::Forall(vars.clone(), body)
            }
        }
    })
}

/// Turns an NNF formula into the clause tree; universals outside existentials vanish (their
/// variables are grounded like free ones), existentials become literals.
fn to_tree(f: Formula) -> Nnf {
    match f {
        Formula::Atom(atom) => Nnf::Lit(Literal::Atom {
            positive: true,
            atom,
        }),
        Formula::Equal(left, right) => Nnf::Lit(Literal::Equal {
            positive: true,
            left,
            right,
        }),
        Formula::Not(inner) => match *inner {
            Formula::Atom(atom) => Nnf::Lit(Literal::Atom {
                positive: false,
                atom,
            }),
            Formula::Equal(left, right) => Nnf::Lit(Literal::Equal {
                positive: false,
                left,
                right,
            }),
            other => unreachable!("not in negation normal form: !{other:?}"),
        },
        Formula::And(parts) => Nnf::And(parts.into_iter().map(to_tree).collect()),
        Formula::Or(parts) => Nnf::Or(parts.into_iter().map(to_tree).collect()),
        Formula::Forall(_, body) => to_tree(*body),
        Formula::Exists(vars, body) => Nnf::Lit(Literal::Exists { vars, body: *body }),
        Formula::Implies(..) | Formula::Equiv(..) => unreachable!("eliminated by NNF"),
    }
}

/// Distributes `v` over `^`; `None` if more than [`MAX_CLAUSES_PER_FORMULA`] clauses result.
fn distribute(n: Nnf) -> Option<Vec<Vec<Literal>>> {
    match n {
        Nnf::Lit(l) => Some(vec![vec![l]]),
        Nnf::And(parts) => {
            let mut clauses = Vec::new();
            for p in parts {
                clauses.extend(distribute(p)?);
                if clauses.len() > MAX_CLAUSES_PER_FORMULA {
                    return None;
                }
            }
            Some(clauses)
        }
        Nnf::Or(parts) => {
            let mut acc: Vec<Vec<Literal>> = vec![Vec::new()];
            // The longest clause of `acc`: every clause of the product is a concatenation.
            let mut acc_width = 0;
            for p in parts {
                let sub = distribute(p)?;
                if acc.len().saturating_mul(sub.len()) > MAX_CLAUSES_PER_FORMULA {
                    return None;
                }
                // Bound the literal total too.
                let width = acc_width + sub.iter().map(Vec::len).max().unwrap_or(0);
                if (acc.len() * sub.len()).saturating_mul(width) > MAX_NNF_NODES {
                    return None;
                }
                acc_width = width;
                // One clause (a literal of a long disjunction): extend in place, since copying
                // every partial clause once per literal is quadratic in the disjunction.
                if let [only] = sub.as_slice() {
                    for a in &mut acc {
                        a.extend(only.iter().cloned());
                    }
                    continue;
                }
                let mut next = Vec::with_capacity(acc.len() * sub.len());
                for a in &acc {
                    for s in &sub {
                        let mut c = a.clone();
                        c.extend(s.iter().cloned());
                        next.push(c);
                    }
                }
                acc = next;
            }
            Some(acc)
        }
    }
}

fn complementary(a: &Literal, b: &Literal) -> bool {
    match (a, b) {
        (
            Literal::Atom {
                positive: pa,
                atom: x,
            },
            Literal::Atom {
                positive: pb,
                atom: y,
            },
        ) => pa != pb && x == y,
        (
            Literal::Equal {
                positive: pa,
                left: la,
                right: ra,
            },
            Literal::Equal {
                positive: pb,
                left: lb,
                right: rb,
            },
        ) => pa != pb && ((la == lb && ra == rb) || (la == rb && ra == lb)),
        _ => false,
    }
}

/// Removes duplicate and always-false literals; `None` if the clause is always true. Atom
/// literals are compared through a hash map (a clause of 100,000 literals must not compare
/// every pair); the rarer equality and existential literals among themselves.
fn simplify(literals: Vec<Literal>) -> Option<Vec<Literal>> {
    let mut out: Vec<Literal> = Vec::with_capacity(literals.len());
    let mut atoms: crate::hash::FastMap<Atom, bool> = Default::default();
    let mut others: Vec<Literal> = Vec::new();
    for l in literals {
        if let Literal::Atom { positive, atom } = &l {
            match atoms.get(atom) {
                Some(p) if p != positive => return None,
                Some(_) => continue,
                None => {
                    atoms.insert(atom.clone(), *positive);
                    out.push(l);
                    continue;
                }
            }
        }
        if let Literal::Equal {
            positive,
            left,
            right,
        } = &l
        {
            if left == right {
                if *positive {
                    return None; // x = x
                }
                continue; // x != x is false: drop the literal
            }
        }
        if others.iter().any(|o| complementary(o, &l)) {
            return None;
        }
        if !others.contains(&l) {
            others.push(l.clone());
            out.push(l);
        }
    }
    Some(out)
}

/// The clauses of one formula (literal lists), without weights.
pub fn formula_clauses(def: &FormulaDef) -> Option<Vec<Vec<Literal>>> {
    let tree = to_tree(negation_normal_form(&def.formula, false)?);
    let clauses = distribute(tree)?;
    Some(clauses.into_iter().filter_map(simplify).collect())
}

/// The clausal form of every formula of `model`. Fails (naming the formulas) if a formula
/// needs more than [`MAX_CLAUSES_PER_FORMULA`] clauses.
pub fn clausal_form(
    model: &Model,
    semantics: Semantics,
) -> Result<ClausalForm, Vec<TooManyClauses>> {
    let mut clauses = Vec::new();
    let mut formula_clauses_ranges = Vec::with_capacity(model.formulas.len());
    let mut failures = Vec::new();
    for (index, def) in model.formulas.iter().enumerate() {
        let start = clauses.len();
        match formula_clauses(def) {
            Some(list) => {
                let n = list.len();
                for literals in list {
                    let weight = match semantics {
                        Semantics::PerFormula => None,
                        Semantics::AlchemyClauses => Some(match def.weight {
                            Weight::Soft(w) => Weight::Soft(w / n as f64),
                            other => other,
                        }),
                    };
                    clauses.push(Clause {
                        formula: index,
                        variables: clause_variables(&literals),
                        literals,
                        weight,
                    });
                }
            }
            None => failures.push(TooManyClauses { formula: index }),
        }
        formula_clauses_ranges.push(start..clauses.len());
    }
    if failures.is_empty() {
        Ok(ClausalForm {
            semantics,
            clauses,
            formula_clauses: formula_clauses_ranges,
        })
    } else {
        Err(failures)
    }
}

/// The variables a clause must be grounded over: those occurring in it outside the scope of
/// its existential literals' own bound variables, in id order.
pub fn clause_variables(literals: &[Literal]) -> Vec<VarId> {
    fn term_vars(t: &Term, bound: &[VarId], out: &mut Vec<VarId>) {
        if let Term::Var(v) = t {
            if !bound.contains(v) && !out.contains(v) {
                out.push(*v);
            }
        }
    }
    fn formula_vars(f: &Formula, bound: &mut Vec<VarId>, out: &mut Vec<VarId>) {
        match f {
            Formula::Atom(a) => a.args.iter().for_each(|t| term_vars(t, bound, out)),
            Formula::Equal(l, r) => {
                term_vars(l, bound, out);
                term_vars(r, bound, out);
            }
            Formula::Not(g) => formula_vars(g, bound, out),
            Formula::And(gs) | Formula::Or(gs) => {
                gs.iter().for_each(|g| formula_vars(g, bound, out))
            }
            Formula::Implies(a, b) | Formula::Equiv(a, b) => {
                formula_vars(a, bound, out);
                formula_vars(b, bound, out);
            }
            Formula::Exists(vs, body) | Formula::Forall(vs, body) => {
                let len = bound.len();
                bound.extend(vs);
                formula_vars(body, bound, out);
                bound.truncate(len);
            }
        }
    }
    let mut out = Vec::new();
    let mut bound = Vec::new();
    for l in literals {
        match l {
            Literal::Atom { atom, .. } => atom
                .args
                .iter()
                .for_each(|t| term_vars(t, &bound, &mut out)),
            Literal::Equal { left, right, .. } => {
                term_vars(left, &bound, &mut out);
                term_vars(right, &bound, &mut out);
            }
            Literal::Exists { vars, body } => {
                bound.extend(vars);
                formula_vars(body, &mut bound, &mut out);
                bound.clear();
            }
        }
    }
    out.sort();
    out
}
