//! The search's own clause form: a conjunction of literals over numbered variables, some of
//! them `+` (one weight per constant). Cheap to refine, compare and turn into a
//! [`FormulaDef`] the weight learner counts.

use mln_syntax::{
    Atom, DomainId, Formula, FormulaDef, Model, PredicateId, Term, VarId, Variable, Weight,
};
use std::fmt;

/// A variable of a [`Clause`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Var {
    /// Its domain.
    pub domain: DomainId,
    /// Written `+v`: one formula (and weight) per constant of the domain.
    pub plus: bool,
}

/// A literal: a predicate over clause variables, true or negated.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Lit {
    /// The predicate.
    pub pred: PredicateId,
    /// False for `!p(..)`.
    pub positive: bool,
    /// Indices into [`Clause::vars`], one per argument.
    pub args: Vec<usize>,
}

/// A conjunction of literals (`shape(c, +s) ^ object(c, +o)`), in a canonical form: literals
/// sorted and variables numbered in order of first appearance, so that equal clauses compare
/// equal whatever order they were built in.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Clause {
    /// The variables.
    pub vars: Vec<Var>,
    /// The literals.
    pub lits: Vec<Lit>,
}

impl Clause {
    /// A clause from literals over `vars`, canonicalised (unused variables dropped): of all
    /// renamings that keep each variable's domain and `+`, the one whose sorted literals are
    /// least, so that clauses equal up to renaming are equal. The groups of variables (one per
    /// domain and `+`) are ordered by where their variables first occur (predicate, argument),
    /// not by domain id, so that a model listing its domains in another order (declared in the
    /// `.mln` or left to the data) names the variables of a clause alike.
    pub fn new(vars: Vec<Var>, lits: Vec<Lit>) -> Clause {
        // Used variables, grouped by kind: renamings only permute within a group.
        let mut used: Vec<usize> = lits.iter().flat_map(|l| l.args.iter().copied()).collect();
        used.sort_unstable();
        used.dedup();
        let mut first: Vec<(Var, (PredicateId, usize))> = Vec::new();
        for l in &lits {
            for (i, &a) in l.args.iter().enumerate() {
                let at = (l.pred, i);
                match first.iter_mut().find(|(k, _)| *k == vars[a]) {
                    Some((_, f)) => *f = (*f).min(at),
                    None => first.push((vars[a], at)),
                }
            }
        }
        let group = |v: usize| {
            let at = first.iter().find(|(k, _)| *k == vars[v]).expect("used").1;
            (at, vars[v].plus, vars[v], v)
        };
        used.sort_by_key(|&v| group(v));
        let new_vars: Vec<Var> = used.iter().map(|&v| vars[v]).collect();
        let mut groups: Vec<(usize, usize)> = Vec::new();
        for (i, v) in new_vars.iter().enumerate() {
            match groups.last_mut() {
                Some(g) if new_vars[g.0] == *v => g.1 = i + 1,
                _ => groups.push((i, i + 1)),
            }
        }
        let mut slot = vec![usize::MAX; vars.len()];
        for (i, &v) in used.iter().enumerate() {
            slot[v] = i;
        }
        // Every permutation within the groups (up to a bound; clauses are short).
        let mut perm: Vec<usize> = (0..used.len()).collect();
        let mut best: Option<Vec<Lit>> = None;
        let mut tried = 0;
        loop {
            let mut mapped: Vec<Lit> = lits
                .iter()
                .map(|l| Lit {
                    pred: l.pred,
                    positive: l.positive,
                    args: l.args.iter().map(|&a| perm[slot[a]]).collect(),
                })
                .collect();
            mapped.sort();
            mapped.dedup();
            if best.as_ref().is_none_or(|b| mapped < *b) {
                best = Some(mapped);
            }
            tried += 1;
            if tried >= 5040 || !next_within_groups(&mut perm, &groups) {
                break;
            }
        }
        Clause {
            vars: new_vars,
            lits: best.unwrap_or_default(),
        }
    }

    /// Whether the clause says something: no atom both true and negated, no literal twice,
    /// connected (see `is_connected`; `query` flags the query predicates), and every variable of a negated literal also in a positive one (`!above(c, d)` with
    /// `d` nowhere else only says that some cluster is not above `c`).
    pub fn is_meaningful(&self, query: &[bool]) -> bool {
        for (i, a) in self.lits.iter().enumerate() {
            if self.lits[i + 1..]
                .iter()
                .any(|b| a.pred == b.pred && a.args == b.args)
            {
                return false;
            }
        }
        if !self.is_connected(query) {
            return false;
        }
        self.lits.iter().filter(|l| !l.positive).all(|l| {
            l.args
                .iter()
                .all(|v| self.lits.iter().any(|p| p.positive && p.args.contains(v)))
        })
    }

    /// Whether the literals are linked through shared variables other than `+` ones (a
    /// literal of `+` variables only, `scene(+s)`, links to any, and the query literals are
    /// linked to each other, as atoms of one world): a clause of two unrelated parts counts
    /// pairs of unrelated things. The links run through positive literals (and between the
    /// query literals, of either sign): a negated one only constrains variables the others
    /// reached. `isLong(d) ^ !above(d, c) ^ object(c,
    /// +o)` would count every long item in the scene that is not above `c`, a number that
    /// grows with the scene rather than saying anything about `c`'s neighbours, and it is
    /// what a sign flip of `isLong(d) ^ above(d, c) ^ object(c, +o)` gives.
    fn is_connected(&self, query: &[bool]) -> bool {
        let free = |l: &Lit| -> Vec<usize> {
            l.args
                .iter()
                .copied()
                .filter(|&v| !self.vars[v].plus)
                .collect()
        };
        let mut reached = vec![false; self.lits.len()];
        let has_free = |l: &Lit| !free(l).is_empty();
        let first = self
            .lits
            .iter()
            .position(|l| query[l.pred.index()] && has_free(l))
            .or_else(|| self.lits.iter().position(|l| l.positive && has_free(l)))
            .or_else(|| self.lits.iter().position(has_free));
        let Some(first) = first else {
            return true;
        };
        reached[first] = true;
        let mut vars: Vec<usize> = free(&self.lits[first]);
        if query[self.lits[first].pred.index()] {
            for (i, l) in self.lits.iter().enumerate() {
                if query[l.pred.index()] {
                    reached[i] = true;
                    vars.extend(free(l));
                }
            }
        }
        let mut grew = true;
        while grew {
            grew = false;
            for (i, l) in self.lits.iter().enumerate() {
                let f = free(l);
                if !reached[i] && l.positive && f.iter().any(|v| vars.contains(v)) {
                    reached[i] = true;
                    vars.extend(f);
                    grew = true;
                }
            }
        }
        // What is left: literals without free variables, and negated literals over reached
        // variables only.
        self.lits
            .iter()
            .zip(&reached)
            .all(|(l, &r)| r || free(l).iter().all(|v| vars.contains(v)))
    }

    /// Number of literals.
    pub fn len(&self) -> usize {
        self.lits.len()
    }

    /// True for the empty conjunction.
    pub fn is_empty(&self) -> bool {
        self.lits.is_empty()
    }

    /// Whether some literal is of a predicate in `preds`.
    pub fn mentions(&self, preds: &[bool]) -> bool {
        self.lits.iter().any(|l| preds[l.pred.index()])
    }

    /// Whether two literals are of query predicates and differ in an argument other than the
    /// `!` one: the clause links two query atoms.
    pub fn links_query_atoms(&self, model: &Model, query: &[bool]) -> bool {
        let q: Vec<&Lit> = self.lits.iter().filter(|l| query[l.pred.index()]).collect();
        q.iter().enumerate().any(|(i, a)| {
            q[i + 1..].iter().any(|b| {
                if a.pred != b.pred {
                    return true;
                }
                let block = model.predicate(a.pred).block;
                a.args
                    .iter()
                    .zip(&b.args)
                    .enumerate()
                    .any(|(j, (x, y))| Some(j) != block && x != y)
            })
        })
    }

    /// The formula: the conjunction, with `a != b` for every two variables of one domain that
    /// fill the same non-`!` argument of two query literals (two *different* query atoms, so
    /// that `object(a, +x) ^ object(b, +y)` is co-occurrence, not also `object(a, +x)` twice).
    pub fn to_formula(&self, model: &Model, query: &[bool], weight: Weight) -> FormulaDef {
        let mut conj: Vec<Formula> = self
            .lits
            .iter()
            .map(|l| {
                let atom = Formula::Atom(Atom {
                    predicate: l.pred,
                    args: l.args.iter().map(|&v| Term::Var(VarId(v as u32))).collect(),
                });
                if l.positive {
                    atom
                } else {
                    Formula::Not(Box::new(atom))
                }
            })
            .collect();
        let mut distinct: Vec<(usize, usize)> = Vec::new();
        let q: Vec<&Lit> = self.lits.iter().filter(|l| query[l.pred.index()]).collect();
        for (i, a) in q.iter().enumerate() {
            for b in &q[i + 1..] {
                if a.pred != b.pred {
                    continue;
                }
                let block = model.predicate(a.pred).block;
                for (j, (&x, &y)) in a.args.iter().zip(&b.args).enumerate() {
                    let pair = (x.min(y), x.max(y));
                    if Some(j) != block && x != y && !distinct.contains(&pair) {
                        distinct.push(pair);
                    }
                }
            }
        }
        for (x, y) in distinct {
            conj.push(Formula::Not(Box::new(Formula::Equal(
                Term::Var(VarId(x as u32)),
                Term::Var(VarId(y as u32)),
            ))));
        }
        let formula = if conj.len() == 1 {
            conj.pop().expect("one literal")
        } else {
            Formula::And(conj)
        };
        let variables = self
            .vars
            .iter()
            .enumerate()
            .map(|(i, v)| Variable {
                name: var_name(model, v.domain, i),
                domain: v.domain,
                per_constant: v.plus,
                quantified: false,
            })
            .collect();
        FormulaDef::new(formula, variables, weight)
    }

    /// The clause as text (`shape(c0, +s1) ^ object(c0, +o2)`).
    pub fn display<'a>(&'a self, model: &'a Model) -> impl fmt::Display + 'a {
        Shown(self, model)
    }
}

struct Shown<'a>(&'a Clause, &'a Model);

impl fmt::Display for Shown<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (c, m) = (self.0, self.1);
        for (i, l) in c.lits.iter().enumerate() {
            if i > 0 {
                f.write_str(" ^ ")?;
            }
            if !l.positive {
                f.write_str("!")?;
            }
            write!(f, "{}(", m.predicate(l.pred).name)?;
            for (j, &v) in l.args.iter().enumerate() {
                if j > 0 {
                    f.write_str(", ")?;
                }
                if c.vars[v].plus {
                    f.write_str("+")?;
                }
                f.write_str(&var_name(m, c.vars[v].domain, v))?;
            }
            f.write_str(")")?;
        }
        Ok(())
    }
}

/// A variable name valid in both dialects: the domain's first letter (lower case) and the
/// variable's number.
fn var_name(model: &Model, domain: DomainId, i: usize) -> String {
    let first = model
        .domain(domain)
        .name()
        .chars()
        .find(|c| c.is_ascii_alphabetic())
        .map_or('v', |c| c.to_ascii_lowercase());
    format!("{first}{i}")
}

/// Steps `perm` to the next permutation that permutes only within each group `(start, end)`;
/// false after the last one.
fn next_within_groups(perm: &mut [usize], groups: &[(usize, usize)]) -> bool {
    // Odometer: the first group that can step does; the ones before it wrapped around.
    groups
        .iter()
        .any(|&(a, b)| next_permutation(&mut perm[a..b]))
}

/// Lexicographic next permutation; on the last one, resets to the first and returns false.
fn next_permutation(v: &mut [usize]) -> bool {
    let n = v.len();
    if n < 2 {
        return false;
    }
    let mut i = n - 1;
    while i > 0 && v[i - 1] >= v[i] {
        i -= 1;
    }
    if i == 0 {
        v.reverse();
        return false;
    }
    let mut j = n - 1;
    while v[j] <= v[i - 1] {
        j -= 1;
    }
    v.swap(i - 1, j);
    v[i..].reverse();
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use mln_syntax::{ParseOptions, parse_model};

    /// `object(c, k!)` queried; `isLong(c)` and `above(c, c)` evidence.
    fn model() -> (Model, Vec<bool>) {
        let text = "kind = {A, B}\nobject(item, kind!)\nisLong(item)\nabove(item, item)\n";
        let m = parse_model(text, "decls.mln", &ParseOptions::default()).unwrap();
        let query = m.predicates().iter().map(|p| p.name == "object").collect();
        (m, query)
    }

    /// The `+` class variable in [`clause`]'s arguments.
    const K: usize = usize::MAX;

    /// A clause over items `0..items` and the `+` class [`K`] from `(predicate, positive,
    /// args)`.
    fn clause(m: &Model, items: usize, lits: &[(&str, bool, &[usize])]) -> Clause {
        let item = m.predicate(m.predicate_id("isLong").unwrap()).args[0];
        let object = m.predicate(m.predicate_id("object").unwrap());
        let mut vars = vec![
            Var {
                domain: item,
                plus: false
            };
            items
        ];
        vars.push(Var {
            domain: object.args[1],
            plus: true,
        });
        let lits = lits
            .iter()
            .map(|&(name, positive, args)| Lit {
                pred: m.predicate_id(name).unwrap(),
                positive,
                args: args
                    .iter()
                    .map(|&a| if a == K { items } else { a })
                    .collect(),
            })
            .collect();
        Clause::new(vars, lits)
    }

    #[test]
    fn neighbours_are_reached_through_positive_literals_only() {
        let (m, q) = model();
        // The long item above c: a neighbour's evidence.
        let above = clause(
            &m,
            2,
            &[
                ("isLong", true, &[1]),
                ("above", true, &[1, 0]),
                ("object", true, &[0, K]),
            ],
        );
        assert!(above.is_meaningful(&q));
        // The same, not above: every long item in the scene that is not above c.
        let not_above = clause(
            &m,
            2,
            &[
                ("isLong", true, &[1]),
                ("above", false, &[1, 0]),
                ("object", true, &[0, K]),
            ],
        );
        assert!(!not_above.is_meaningful(&q));
        // A negated literal over reached variables constrains them: c's neighbour above it
        // that is not long, and c not above that neighbour.
        let short = clause(
            &m,
            2,
            &[
                ("isLong", false, &[1]),
                ("above", true, &[1, 0]),
                ("object", true, &[0, K]),
            ],
        );
        assert!(short.is_meaningful(&q));
        let one_way = clause(
            &m,
            2,
            &[
                ("above", true, &[1, 0]),
                ("above", false, &[0, 1]),
                ("object", true, &[0, K]),
            ],
        );
        assert!(one_way.is_meaningful(&q));
        // Two items touching nothing of c's, joined to it only by a negation.
        let apart = clause(
            &m,
            3,
            &[
                ("above", false, &[0, 1]),
                ("above", true, &[1, 2]),
                ("object", true, &[0, K]),
            ],
        );
        assert!(!apart.is_meaningful(&q));
        // Unfocused: the links start from a positive literal, so a negated one that sorts
        // first does not join what nothing positive joins.
        let none = vec![false; q.len()];
        let split = clause(
            &m,
            4,
            &[
                ("above", false, &[0, 1]),
                ("above", true, &[0, 2]),
                ("above", true, &[1, 3]),
            ],
        );
        assert!(!split.is_meaningful(&none));
        // Without the query literal, linked through the positive relation.
        let plain = clause(
            &m,
            2,
            &[
                ("isLong", true, &[0]),
                ("above", true, &[0, 1]),
                ("isLong", false, &[1]),
            ],
        );
        assert!(plain.is_meaningful(&vec![false; q.len()]));
    }
}
