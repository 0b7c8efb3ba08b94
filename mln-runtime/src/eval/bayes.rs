//! The baseline: a categorical Naive Bayes classifier over the same evidence atoms the MLN
//! sees, with Laplace smoothing.
//!
//! Features of an item `c` (the query's arguments other than the class): for every evidence
//! predicate `p` and every argument position `i` of `p` over the item's domain, the Bernoulli
//! feature "some true atom of `p` has `c` at position `i`" (`hasCylinder(c)`, `isLeftTo(c, _)`,
//! `isLeftTo(_, c)`), except where every other argument is a value of another domain
//! (`shape(c, box)`): there the categorical feature "the values of `p` with `c` at position
//! `i`" (`box`; `box cylinder` when two hold; nothing); for every predicate with no argument
//! over that domain, one categorical feature: the set of its true atoms in the scene
//! (`scene(Kitchen)`). Classes and values are compared by name, so worlds whose domains list
//! their constants in other orders (domains left to the data) train one classifier. The design's Gaussian
//! form does not fit boolean evidence; this is its categorical/Bernoulli counterpart.

use super::scenes::{Query, Scene};
use mln_syntax::{ConstantId, Database, DomainId, Model, PredicateId};
use std::collections::BTreeMap;

/// Laplace smoothing: one pseudo-count per value.
const ALPHA: f64 = 1.0;

#[derive(Debug, Clone, PartialEq)]
enum Feature {
    /// Some true atom of the predicate has the item at this position.
    Has(PredicateId, usize),
    /// The other arguments of the true atoms of the predicate with the item at this
    /// position, as text (`box`): the predicate relates the item to values, not to items.
    Values(PredicateId, usize),
    /// The scene's true atoms of the predicate, as text.
    Scene(PredicateId),
}

/// A trained classifier.
#[derive(Debug, Clone)]
pub struct NaiveBayes {
    query: Query,
    features: Vec<Feature>,
    /// Class names: the model's, then those the training scenes add.
    class_names: Vec<String>,
    /// Training items per class.
    class_counts: Vec<f64>,
    /// Per feature, per value (0/1 for Bernoulli; an index into `values` for categorical),
    /// per class: training items.
    counts: Vec<BTreeMap<usize, Vec<f64>>>,
    /// Categorical values seen in training, per feature.
    values: Vec<Vec<String>>,
    /// Names of the features, for reports.
    names: Vec<String>,
}

/// The query's item must be a single constant of one domain for the per-item features.
fn item_domain(model: &Model, query: &Query) -> Option<DomainId> {
    let p = model.predicate(query.predicate);
    let rest: Vec<DomainId> = p
        .args
        .iter()
        .enumerate()
        .filter(|&(i, _)| i != query.block)
        .map(|(_, d)| *d)
        .collect();
    (rest.len() == 1).then(|| rest[0])
}

impl NaiveBayes {
    /// Trains on the items of `scenes` whose class the truth gives, using every predicate
    /// except the query and `drop`.
    pub fn train(
        model: &Model,
        query: &Query,
        drop: &[PredicateId],
        scenes: &[&Scene],
    ) -> Result<NaiveBayes, String> {
        let item = item_domain(model, query).ok_or_else(|| {
            format!(
                "the Naive Bayes baseline needs a query with one argument besides the class; `{}` has {}",
                query.name,
                model.predicate(query.predicate).args.len() - 1
            )
        })?;
        let mut features = Vec::new();
        let mut names = Vec::new();
        for (k, p) in model.predicates().iter().enumerate() {
            let id = PredicateId(k as u32);
            if id == query.predicate || drop.contains(&id) {
                continue;
            }
            let positions: Vec<usize> = (0..p.args.len()).filter(|&i| p.args[i] == item).collect();
            if positions.is_empty() {
                features.push(Feature::Scene(id));
                names.push(p.name.clone());
            }
            for i in positions {
                let values =
                    p.args.len() > 1 && (0..p.args.len()).all(|j| j == i || p.args[j] != item);
                features.push(if values {
                    Feature::Values(id, i)
                } else {
                    Feature::Has(id, i)
                });
                let args: Vec<&str> = (0..p.args.len())
                    .map(|j| match (j == i, values) {
                        (true, _) => "c",
                        (false, true) => "?",
                        (false, false) => "_",
                    })
                    .collect();
                names.push(format!("{}({})", p.name, args.join(",")));
            }
        }
        let mut class_names: Vec<String> = model.domain(query.classes).constants().to_vec();
        for s in scenes {
            for c in s.db.domain(query.classes).constants() {
                if !class_names.contains(c) {
                    class_names.push(c.clone());
                }
            }
        }
        let classes = class_names.len();
        let mut nb = NaiveBayes {
            query: query.clone(),
            class_names,
            class_counts: vec![0.0; classes],
            counts: vec![BTreeMap::new(); features.len()],
            values: vec![Vec::new(); features.len()],
            features,
            names,
        };
        for s in scenes {
            for (it, class) in query.truth(&s.db) {
                let x = nb.observe(model, &s.db, &it, true);
                let name = s.db.domain(query.classes).constant_name(class);
                let k = nb
                    .class_names
                    .iter()
                    .position(|c| c == name)
                    .expect("listed");
                nb.class_counts[k] += 1.0;
                for (f, v) in x.into_iter().enumerate() {
                    let v = v.unwrap_or(usize::MAX);
                    nb.counts[f].entry(v).or_insert_with(|| vec![0.0; classes])[k] += 1.0;
                }
            }
        }
        Ok(nb)
    }

    /// The feature names, in order.
    pub fn feature_names(&self) -> &[String] {
        &self.names
    }

    /// The raw value of each feature for `item`: `Ok(bit)` or `Err(text)` (categorical).
    fn raw(&self, model: &Model, db: &Database, item: &[ConstantId]) -> Vec<Result<usize, String>> {
        self.features
            .iter()
            .map(|feat| match *feat {
                Feature::Has(p, i) => Ok(db
                    .true_atoms
                    .iter()
                    .any(|a| a.predicate == p && a.args[i] == item[0])
                    as usize),
                Feature::Values(p, i) => {
                    let mut values: Vec<String> = db
                        .true_atoms
                        .iter()
                        .filter(|a| a.predicate == p && a.args[i] == item[0])
                        .map(|a| {
                            let decl = model.predicate(p);
                            let others = (0..a.args.len()).filter(|&j| j != i);
                            others
                                .map(|j| db.domain(decl.args[j]).constant_name(a.args[j]))
                                .collect::<Vec<_>>()
                                .join(",")
                        })
                        .collect();
                    values.sort();
                    Err(values.join(" "))
                }
                Feature::Scene(p) => {
                    let mut atoms: Vec<String> = db
                        .true_atoms
                        .iter()
                        .filter(|a| a.predicate == p)
                        .map(|a| crate::ground::format_atom(model, db, a))
                        .collect();
                    atoms.sort();
                    Err(atoms.join(" "))
                }
            })
            .collect()
    }

    /// The value index of each feature for `item` (`None`: a categorical value never seen in
    /// training). With `learn`, new categorical values are added.
    fn observe(
        &mut self,
        model: &Model,
        db: &Database,
        item: &[ConstantId],
        learn: bool,
    ) -> Vec<Option<usize>> {
        let raw = self.raw(model, db, item);
        raw.into_iter()
            .enumerate()
            .map(|(f, r)| match r {
                Ok(bit) => Some(bit),
                Err(text) => {
                    let vals = &mut self.values[f];
                    match vals.iter().position(|v| *v == text) {
                        Some(k) => Some(k),
                        None if learn => {
                            vals.push(text);
                            Some(vals.len() - 1)
                        }
                        None => None,
                    }
                }
            })
            .collect()
    }

    /// The log-posterior (up to a constant) of every class of [`NaiveBayes::classes`] for
    /// `item` of `db`.
    pub fn log_posterior(&self, model: &Model, db: &Database, item: &[ConstantId]) -> Vec<f64> {
        let x: Vec<Option<usize>> = self
            .raw(model, db, item)
            .into_iter()
            .enumerate()
            .map(|(f, r)| match r {
                Ok(bit) => Some(bit),
                Err(text) => self.values[f].iter().position(|v| *v == text),
            })
            .collect();
        let total: f64 = self.class_counts.iter().sum();
        let classes = self.class_names.len();
        (0..classes)
            .map(|c| {
                let nc = self.class_counts[c];
                let mut lp = ((nc + ALPHA) / (total + ALPHA * classes as f64)).ln();
                for (f, v) in x.iter().enumerate() {
                    // Bernoulli features have 2 values; categorical ones the values seen plus
                    // one for "unseen".
                    let arity = match self.features[f] {
                        Feature::Has(..) => 2.0,
                        Feature::Values(..) | Feature::Scene(_) => {
                            self.values[f].len() as f64 + 1.0
                        }
                    };
                    let n = v
                        .and_then(|v| self.counts[f].get(&v))
                        .map_or(0.0, |row| row[c]);
                    lp += ((n + ALPHA) / (nc + ALPHA * arity)).ln();
                }
                lp
            })
            .collect()
    }

    /// The most probable class of `item` (ties: the first class of [`NaiveBayes::classes`]).
    pub fn classify(&self, model: &Model, db: &Database, item: &[ConstantId]) -> &str {
        let lp = self.log_posterior(model, db, item);
        &self.class_names[argmax(&lp)]
    }

    /// The classes, in the order of [`NaiveBayes::log_posterior`]: the model's, then those
    /// the training scenes added.
    pub fn classes(&self) -> &[String] {
        &self.class_names
    }

    /// The query this classifier answers.
    pub fn query(&self) -> &Query {
        &self.query
    }
}

/// The index of the largest value (the first of equals); 0 for an empty slice.
pub fn argmax(v: &[f64]) -> usize {
    let mut best = 0;
    for (i, &x) in v.iter().enumerate() {
        if x > v[best] {
            best = i;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn posterior_matches_a_hand_computed_case() {
        let m = mln_syntax::parse_model(
            "kind = {A, B}\nctx = {K, T}\nP(item)\nscene(ctx)\nobject(item, kind!)\n",
            "m.mln",
            &Default::default(),
        )
        .unwrap();
        let text = "scene(K)\nP(I1)\nobject(I1, A)\nobject(I2, A)\n---\n\
                    scene(T)\nP(I1)\nobject(I1, B)\n";
        let scenes: Vec<Scene> = mln_syntax::parse_databases(&m, text, "s.db")
            .unwrap()
            .into_iter()
            .map(|db| Scene {
                name: String::new(),
                db,
            })
            .collect();
        let refs: Vec<&Scene> = scenes.iter().collect();
        let q = Query::new(&m, "object").unwrap();
        let nb = NaiveBayes::train(&m, &q, &[], &refs).unwrap();
        assert_eq!(nb.feature_names(), ["P(c)", "scene"]);
        // Training: A twice (P true once, scene K twice), B once (P true, scene T).
        // Test item: P true in scene K.
        let test = mln_syntax::parse_databases(&m, "scene(K)\nP(J)\n", "t.db").unwrap();
        let j = test[0].domains[m.predicate(q.predicate).args[0].index()]
            .constant_id("J")
            .unwrap();
        let lp = nb.log_posterior(&m, &test[0], &[j]);
        // prior (n_c + 1) / (3 + 2); P: (n + 1) / (n_c + 2); scene: values {K, T} + unseen.
        let a = (3.0 / 5.0) * (2.0 / 4.0) * (3.0 / 5.0);
        let b = (2.0 / 5.0) * (2.0 / 3.0) * (1.0 / 4.0);
        assert!((lp[0] - f64::ln(a)).abs() < 1e-12, "{lp:?}");
        assert!((lp[1] - f64::ln(b)).abs() < 1e-12, "{lp:?}");
        assert_eq!(nb.classify(&m, &test[0], &[j]), "A");
        // An unseen scene value takes the "unseen" bucket: 1 / (n_c + 3).
        let t2 = mln_syntax::parse_databases(&m, "P(J)\n", "t.db").unwrap();
        let lp2 = nb.log_posterior(&m, &t2[0], &[j]);
        let b2 = (2.0 / 5.0) * (2.0 / 3.0) * (1.0 / 4.0);
        assert!((lp2[1] - f64::ln(b2)).abs() < 1e-12);
    }
}
