//! Scenes as evaluation units: the query block of each item, the truth, the evidence without
//! the query atoms, and the ablation that drops predicates from evidence and model.

use mln_syntax::{ConstantId, Database, DomainId, Formula, GroundAtom, Model, PredicateId};

/// One unit of a split: a named world.
#[derive(Debug, Clone)]
pub struct Scene {
    /// Its name in the report (file stem, `#k` for the k-th world of a file).
    pub name: String,
    /// The world with its truth.
    pub db: Database,
}

/// The query: a predicate with a `!` argument, whose true value per item is the class.
#[derive(Debug, Clone, PartialEq)]
pub struct Query {
    /// The predicate.
    pub predicate: PredicateId,
    /// Its name.
    pub name: String,
    /// Which argument is the class (`!`).
    pub block: usize,
    /// The class domain.
    pub classes: DomainId,
}

/// What is wrong with the query or the dropped predicates.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum QueryError {
    /// No predicate of that name.
    #[error("no predicate `{0}` is declared")]
    Unknown(String),
    /// The predicate has no `!` argument, so it names no class.
    #[error(
        "the query `{0}` has no `!` argument: evaluation needs a class per item, e.g. `object(item, kind!)`"
    )]
    NoBlock(String),
}

impl Query {
    /// The query predicate `name` of `model`.
    pub fn new(model: &Model, name: &str) -> Result<Query, QueryError> {
        let predicate = model
            .predicate_id(name)
            .ok_or_else(|| QueryError::Unknown(name.to_string()))?;
        let p = model.predicate(predicate);
        let block = p
            .block
            .ok_or_else(|| QueryError::NoBlock(name.to_string()))?;
        Ok(Query {
            predicate,
            name: name.to_string(),
            block,
            classes: p.args[block],
        })
    }

    /// The item of a query atom: its arguments other than the class.
    pub fn item(&self, atom: &GroundAtom) -> Vec<ConstantId> {
        let mut a = atom.args.clone();
        a.remove(self.block);
        a
    }

    /// The class of a query atom.
    pub fn class(&self, atom: &GroundAtom) -> ConstantId {
        atom.args[self.block]
    }

    /// Every item of `db` whose class the truth gives, with that class, in file order.
    pub fn truth(&self, db: &Database) -> Vec<(Vec<ConstantId>, ConstantId)> {
        db.true_atoms
            .iter()
            .filter(|a| a.predicate == self.predicate)
            .map(|a| (self.item(a), self.class(a)))
            .collect()
    }

    /// A printable item name, e.g. `item3` (arguments joined by commas).
    pub fn item_name(&self, model: &Model, db: &Database, item: &[ConstantId]) -> String {
        let p = model.predicate(self.predicate);
        let doms = p.args.iter().enumerate().filter(|&(i, _)| i != self.block);
        doms.zip(item)
            .map(|((_, d), c)| db.domain(*d).constant_name(*c).to_string())
            .collect::<Vec<_>>()
            .join(",")
    }
}

/// `db` without the atoms of `drop` (the query, and ablated predicates): the test evidence.
pub fn without(model: &Model, db: &Database, drop: &[PredicateId]) -> Database {
    let mut out = Database::from_domains(db.domains.clone());
    for (atoms, value) in [(&db.true_atoms, true), (&db.false_atoms, false)] {
        for a in atoms.iter().filter(|a| !drop.contains(&a.predicate)) {
            // The atoms come from a consistent world, so adding them again cannot fail.
            let _ = out.add(model, a.clone(), value);
        }
    }
    out
}

/// `model` without the formulas that mention a predicate of `drop` (the ablation); the
/// declarations stay.
pub fn without_formulas(model: &Model, drop: &[PredicateId]) -> Model {
    let mut m = model.clone();
    m.formulas.retain(|f| !mentions(&f.formula, drop));
    m
}

/// Whether `f` has an atom of a predicate in `preds`.
pub fn mentions(f: &Formula, preds: &[PredicateId]) -> bool {
    match f {
        Formula::Atom(a) => preds.contains(&a.predicate),
        Formula::Equal(..) => false,
        Formula::Not(g) | Formula::Exists(_, g) | Formula::Forall(_, g) => mentions(g, preds),
        Formula::And(gs) | Formula::Or(gs) => gs.iter().any(|g| mentions(g, preds)),
        Formula::Implies(a, b) | Formula::Equiv(a, b) => mentions(a, preds) || mentions(b, preds),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DECLS: &str = "kind = {A, B}\nP(item)\nR(item, item)\nobject(item, kind!)\n\
                         1 P(x) ^ object(x, A)\n1 R(x, y) ^ object(x, A)\n";

    #[test]
    fn truth_evidence_and_ablation() {
        let m = mln_syntax::parse_model(DECLS, "m.mln", &Default::default()).unwrap();
        let dbs = mln_syntax::parse_databases(
            &m,
            "P(I1)\nR(I1, I2)\nobject(I1, A)\nobject(I2, B)\n",
            "s.db",
        )
        .unwrap();
        let q = Query::new(&m, "object").unwrap();
        let truth = q.truth(&dbs[0]);
        assert_eq!(truth.len(), 2);
        assert_eq!(q.item_name(&m, &dbs[0], &truth[1].0), "I2");
        let r = m.predicate_id("R").unwrap();
        let ev = without(&m, &dbs[0], &[q.predicate, r]);
        assert_eq!(ev.true_atoms.len(), 1, "only P(I1) is left");
        assert_eq!(without_formulas(&m, &[r]).formulas.len(), 1);
        assert_eq!(
            Query::new(&m, "P").unwrap_err(),
            QueryError::NoBlock("P".into())
        );
        assert!(Query::new(&m, "Q").is_err());
    }
}

/// One item of a scene: its class in the data and the model's marginal of every class, both
/// as constants of the world's class domain.
#[derive(Debug, Clone, PartialEq)]
pub struct ItemMarginals {
    /// The class the data gives it.
    pub truth: ConstantId,
    /// `P(class | evidence)` per class constant; `-inf` for a class it has no query atom of.
    /// Empty when the item has no query atom at all.
    pub probs: Vec<f64>,
}

/// How [`item_marginals`] infers.
#[derive(Debug, Clone)]
pub struct Inference {
    /// Exact per component when every component has at most this many states.
    pub exact_limit: u64,
    /// Gibbs otherwise (its seed is used as given).
    pub gibbs: crate::chains::GibbsConfig,
}

impl Default for Inference {
    /// Evaluation's defaults: exact up to 4096 states, else 500 Gibbs samples after 100.
    fn default() -> Self {
        Inference {
            exact_limit: 1 << 12,
            gibbs: crate::chains::GibbsConfig {
                samples: 500,
                burn_in: 100,
                chains: 1,
                ..crate::chains::GibbsConfig::default()
            },
        }
    }
}

/// Every labelled item of `db` with its class marginals under `learned`, given the evidence
/// without the atoms of `drop` (which should hold the query): `db` is moved onto `learned`'s
/// constants by name first, so the classes are `db.rebase(learned)`'s. Also whether Gibbs
/// sampling was needed. Evaluation and the structure learner's check of linked clauses
/// classify alike through this.
pub fn item_marginals(
    learned: &Model,
    db: &Database,
    query: &Query,
    drop: &[PredicateId],
    inference: &Inference,
) -> Result<(Database, Vec<ItemMarginals>, bool), String> {
    use crate::error::InferenceError;
    use crate::ground::{GroundOptions, ground};
    use std::collections::BTreeMap;
    let db = db.rebase(learned).map_err(|e| e.to_string())?;
    let ev = without(learned, &db, drop);
    let opts = GroundOptions {
        queries: vec![query.name.clone()],
        ..GroundOptions::default()
    };
    let g = ground(learned, &ev, &opts).map_err(|e| e.to_string())?;
    let net = &g.network;
    // Exact per component of linked query atoms (each item alone when no formula links two);
    // Gibbs when one component is too large to enumerate.
    let (probs, sampled) = match crate::exact::exact_by_component(net, inference.exact_limit) {
        Ok(m) => (m.probs, false),
        Err(InferenceError::TooLargeForExact { .. }) => {
            let m = crate::gibbs::gibbs(net, &inference.gibbs).map_err(|e| e.to_string())?;
            (m.probs, true)
        }
        Err(e) => return Err(e.to_string()),
    };
    let n_classes = db.domain(query.classes).len();
    let mut blocks: BTreeMap<Vec<ConstantId>, Vec<f64>> = BTreeMap::new();
    for &a in &g.query {
        let atom = &g.atoms[a as usize];
        blocks
            .entry(query.item(atom))
            .or_insert_with(|| vec![f64::NEG_INFINITY; n_classes])[query.class(atom).index()] =
            probs[a as usize];
    }
    let items = query
        .truth(&db)
        .into_iter()
        .map(|(item, truth)| ItemMarginals {
            truth,
            probs: blocks.remove(&item).unwrap_or_default(),
        })
        .collect();
    Ok((db, items, sampled))
}
