//! `+x` expansion: one formula per constant (combination) of the `+` variables' domains.

use crate::model::{ConstantId, Domain, Formula, FormulaDef, Model, Term, VarId};

/// Expansions larger than this many formulas from one template are refused.
pub const MAX_EXPANSION: usize = 1_000_000;

/// An expansion that would be too large.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("formula {formula} expands to more than {MAX_EXPANSION} formulas")]
pub struct ExpansionTooLarge {
    /// The template formula's index in the model.
    pub formula: usize,
}

/// See [`crate::expand_per_constant`].
pub fn expand_per_constant(model: &Model, domains: &[Domain]) -> Result<Model, ExpansionTooLarge> {
    assert_eq!(
        domains.len(),
        model.domains().len(),
        "expand_per_constant: `domains` must be the model's domains, possibly extended"
    );
    let mut out = model.clone();
    out.replace_domains(domains.to_vec());
    out.formulas.clear();
    for (index, def) in model.formulas.iter().enumerate() {
        let plus: Vec<VarId> = (0..def.variables.len() as u32)
            .map(VarId)
            .filter(|v| def.variables[v.index()].per_constant)
            .collect();
        if plus.is_empty() {
            out.formulas.push(def.clone());
            continue;
        }
        let sizes: Vec<usize> = plus
            .iter()
            .map(|v| domains[def.variables[v.index()].domain.index()].len())
            .collect();
        let total = sizes.iter().try_fold(1usize, |acc, &s| acc.checked_mul(s));
        if total.is_none_or(|t| t > MAX_EXPANSION) {
            return Err(ExpansionTooLarge { formula: index });
        }
        // Renumber the variables that stay.
        let mut new_id = vec![None; def.variables.len()];
        let mut kept = Vec::new();
        for (i, v) in def.variables.iter().enumerate() {
            if !v.per_constant {
                new_id[i] = Some(VarId(kept.len() as u32));
                kept.push(v.clone());
            }
        }
        let mut choice = vec![0usize; plus.len()];
        'combinations: loop {
            if sizes.contains(&0) {
                break;
            }
            let distinct = def.unique.iter().all(|group| {
                group.iter().enumerate().all(|(i, a)| {
                    group[i + 1..].iter().all(|b| {
                        let ia = plus.iter().position(|p| p == a).expect("a + variable");
                        let ib = plus.iter().position(|p| p == b).expect("a + variable");
                        let da = def.variables[a.index()].domain;
                        let db = def.variables[b.index()].domain;
                        let name_a =
                            domains[da.index()].constant_name(ConstantId(choice[ia] as u32));
                        let name_b =
                            domains[db.index()].constant_name(ConstantId(choice[ib] as u32));
                        name_a != name_b
                    })
                })
            });
            if distinct {
                let substitute = |t: Term| match t {
                    Term::Var(v) => match plus.iter().position(|p| *p == v) {
                        Some(k) => Term::Const {
                            domain: def.variables[v.index()].domain,
                            id: ConstantId(choice[k] as u32),
                        },
                        None => Term::Var(new_id[v.index()].expect("kept variable")),
                    },
                    c => c,
                };
                let renumber = |v: VarId| new_id[v.index()].expect("bound variables are kept");
                out.formulas.push(FormulaDef {
                    formula: map_formula(&def.formula, &substitute, &renumber),
                    variables: kept.clone(),
                    weight: def.weight,
                    unique: Vec::new(),
                    fixed_weight: def.fixed_weight,
                    span: def.span,
                });
            }
            // Next combination (odometer, last variable fastest).
            for k in (0..choice.len()).rev() {
                choice[k] += 1;
                if choice[k] < sizes[k] {
                    continue 'combinations;
                }
                choice[k] = 0;
            }
            break;
        }
    }
    Ok(out)
}

fn map_formula(
    f: &Formula,
    term: &impl Fn(Term) -> Term,
    var: &impl Fn(VarId) -> VarId,
) -> Formula {
    let rec = |g: &Formula| map_formula(g, term, var);
    match f {
        Formula::Atom(a) => Formula::Atom(crate::model::Atom {
            predicate: a.predicate,
            args: a.args.iter().map(|&t| term(t)).collect(),
        }),
        Formula::Equal(l, r) => Formula::Equal(term(*l), term(*r)),
        Formula::Not(g) => Formula::Not(Box::new(rec(g))),
        Formula::And(gs) => Formula::And(gs.iter().map(rec).collect()),
        Formula::Or(gs) => Formula::Or(gs.iter().map(rec).collect()),
        Formula::Implies(a, b) => Formula::Implies(Box::new(rec(a)), Box::new(rec(b))),
        Formula::Equiv(a, b) => Formula::Equiv(Box::new(rec(a)), Box::new(rec(b))),
        Formula::Exists(vs, body) => {
            Formula::Exists(vs.iter().map(|&v| var(v)).collect(), Box::new(rec(body)))
        }
        Formula::Forall(vs, body) => {
            Formula::Forall(vs.iter().map(|&v| var(v)).collect(), Box::new(rec(body)))
        }
    }
}
