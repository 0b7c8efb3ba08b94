//! How much of a classification corpus the evidence can decide at all: for each item, its
//! evidence signature at four depths, and per depth
//!
//! - the **ceiling**: the accuracy of the best classifier that sees exactly that signature,
//!   fitted to the whole corpus (each signature answered with its most frequent class). No
//!   classifier that sees only this evidence does better on these scenes;
//! - the **lookup**: that classifier under cross validation, on the folds `mlnc eval` makes
//!   from the same seed (an unseen signature backs off to the next shallower depth).
//!
//! Depths: 0 the scene's item-free atoms (`scene(Kitchen)`); 1 plus the item's own atoms
//! (`hasPlane(c)`); 2 plus which relations it has to other items, by position
//! (`isLeftTo(c,_)`: the Naive Bayes baseline's features); 3 plus the depth-1 signatures of
//! those other items (`isLeftTo(c,_)` with a `hasSphere` item). Also the depth-1 signatures
//! with their classes: the classes a signature cannot tell apart. With `--test`, the lookup
//! and a Naive Bayes classifier are trained on `-t` and tested on other scenes.
//!
//! ```text
//! cargo run --release --example evidence_ceiling -- -i models/data/decls.mln \
//!     -t models/data/scenes -q object [--folds 10] [--seed 1] [--without isLeftTo,...] \
//!     [--test other/scenes]
//! ```

use clap::Parser;
use mln_runtime::eval::scenes::without;
use mln_runtime::eval::{Fold, NaiveBayes, Query, Scene, Split, folds};
use mln_syntax::{ConstantId, Database, DomainId, Model, ParseOptions, PredicateId};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitCode;

/// Deepest signature.
const DEPTHS: usize = 4;

#[derive(Parser, Debug)]
struct Args {
    /// The declarations (formulas are ignored).
    #[arg(short = 'i')]
    input: PathBuf,
    /// Scene databases or directories of them, comma-separated.
    #[arg(short = 't', value_delimiter = ',', required = true)]
    train: Vec<PathBuf>,
    /// The query predicate (with a `!` argument).
    #[arg(short = 'q')]
    query: String,
    /// Folds of the cross-validated lookup.
    #[arg(long, default_value_t = 10)]
    folds: usize,
    /// Seed of the split (as `mlnc eval --seed`).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Predicates left out of the evidence, comma-separated (as `mlnc eval --without`).
    #[arg(long, value_delimiter = ',')]
    without: Vec<String>,
    /// Other scenes to test on: the lookup and a Naive Bayes classifier are trained on every
    /// scene of `-t` and tested on these, instead of the cross validation.
    #[arg(long, value_delimiter = ',')]
    test: Vec<PathBuf>,
}

/// One labelled item: its signature at each depth and its class.
struct Item {
    scene: usize,
    sig: [String; DEPTHS],
    class: ConstantId,
}

fn main() -> ExitCode {
    match run(&Args::parse()) {
        Ok(text) => {
            print!("{text}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &Args) -> Result<String, String> {
    let model =
        mln_syntax::load_model(&args.input, &ParseOptions::default()).map_err(|e| e.to_string())?;
    let query = Query::new(&model, &args.query).map_err(|e| e.to_string())?;
    let mut drop = vec![query.predicate];
    for w in &args.without {
        drop.push(
            model
                .predicate_id(w)
                .ok_or_else(|| format!("--without: no predicate `{w}`"))?,
        );
    }
    let item_dom = item_domain(&model, &query)?;
    let dbs = load(&model, &args.train)?;
    let tests = load(&model, &args.test)?;
    let mut items = Vec::new();
    for (s, db) in dbs.iter().chain(&tests).enumerate() {
        items.extend(signatures(&model, db, &query, item_dom, &drop, s));
    }
    let split = if tests.is_empty() {
        folds(dbs.len(), Split::KFold(args.folds), args.seed).map_err(|e| e.to_string())?
    } else {
        vec![Fold {
            train: (0..dbs.len()).collect(),
            test: (dbs.len()..dbs.len() + tests.len()).collect(),
        }]
    };
    let lookup_name = if tests.is_empty() {
        format!("lookup ({}-fold, seed {})", args.folds, args.seed)
    } else {
        format!(
            "lookup (trained on `-t`, tested on {} `--test` scenes)",
            tests.len()
        )
    };
    // The ceiling is of the scenes classified.
    let judged: Vec<&Item> = items
        .iter()
        .filter(|it| tests.is_empty() || it.scene >= dbs.len())
        .collect();
    let classes = model.domain(query.classes);
    let mut out = format!(
        "# Evidence ceiling of `{}`: {} scenes, {} items{}\n\n\
         | depth | signature | signatures | ceiling (fitted to all) | {lookup_name} |\n\
         |---|---|---|---|---|\n",
        args.query,
        dbs.len() + tests.len(),
        judged.len(),
        if args.without.is_empty() {
            String::new()
        } else {
            format!(", without {}", args.without.join(", "))
        },
    );
    let names = [
        "context",
        "+ own atoms",
        "+ relations by position",
        "+ related items' own atoms",
    ];
    for (d, name) in names.iter().enumerate() {
        let table = tally(judged.iter().copied(), d);
        let best: usize = table.values().map(|c| c.values().max().unwrap_or(&0)).sum();
        let lookup = cross_validated(&items, &split, d);
        out.push_str(&format!(
            "| {d} | {name} | {} | {:.3} | {:.3} |\n",
            table.len(),
            best as f64 / judged.len().max(1) as f64,
            lookup
        ));
    }
    if !tests.is_empty() {
        let scenes: Vec<Scene> = dbs
            .iter()
            .map(|db| Scene {
                name: String::new(),
                db: db.clone(),
            })
            .collect();
        let refs: Vec<&Scene> = scenes.iter().collect();
        let nb = NaiveBayes::train(&model, &query, &drop[1..], &refs)?;
        let (mut right, mut n) = (0usize, 0usize);
        for db in &tests {
            let ev = without(&model, db, &drop);
            for (item, class) in query.truth(db) {
                right += usize::from(
                    nb.classify(&model, &ev, &item)
                        == db.domain(query.classes).constant_name(class),
                );
                n += 1;
            }
        }
        out.push_str(&format!(
            "\nNaive Bayes (as `mlnc eval --baseline naive-bayes`), trained on `-t`: {:.3} on \
             the {n} `--test` items.\n",
            right as f64 / n.max(1) as f64
        ));
    }
    out.push_str("\n## Depth 1: the classes each signature holds\n\n| signature | items | classes |\n|---|---|---|\n");
    let mut rows: Vec<_> = tally(judged.iter().copied(), 1).into_iter().collect();
    rows.sort_by(|a, b| total(&b.1).cmp(&total(&a.1)).then(a.0.cmp(&b.0)));
    for (sig, counts) in rows {
        let n = total(&counts);
        let mut cs: Vec<_> = counts.into_iter().collect();
        cs.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
        let cs: Vec<String> = cs
            .iter()
            .map(|(c, k)| format!("{} {k}", classes.constant_name(*c)))
            .collect();
        out.push_str(&format!("| `{sig}` | {n} | {} |\n", cs.join(", ")));
    }
    Ok(out)
}

/// Every world of the given files and directories.
fn load(model: &Model, paths: &[PathBuf]) -> Result<Vec<Database>, String> {
    let mut dbs = Vec::new();
    if paths.is_empty() {
        return Ok(dbs);
    }
    for f in mln_runtime::data_files::db_files(paths).map_err(|e| e.to_string())? {
        dbs.extend(mln_syntax::load_databases(model, &f).map_err(|e| e.to_string())?);
    }
    Ok(dbs)
}

fn total(c: &BTreeMap<ConstantId, usize>) -> usize {
    c.values().sum()
}

/// The query's item domain (its one argument besides the class).
fn item_domain(model: &Model, query: &Query) -> Result<DomainId, String> {
    let p = model.predicate(query.predicate);
    let rest: Vec<DomainId> = (0..p.args.len())
        .filter(|&i| i != query.block)
        .map(|i| p.args[i])
        .collect();
    match rest[..] {
        [d] => Ok(d),
        _ => Err(format!(
            "`{}` needs one argument besides the class",
            query.name
        )),
    }
}

/// Per signature, per class: items.
fn tally<'a>(
    items: impl Iterator<Item = &'a Item>,
    depth: usize,
) -> BTreeMap<String, BTreeMap<ConstantId, usize>> {
    let mut t: BTreeMap<String, BTreeMap<ConstantId, usize>> = BTreeMap::new();
    for it in items {
        *t.entry(it.sig[depth].clone())
            .or_default()
            .entry(it.class)
            .or_default() += 1;
    }
    t
}

/// The most frequent class of a signature's counts (ties: the first class).
fn majority(c: &BTreeMap<ConstantId, usize>) -> Option<ConstantId> {
    c.iter()
        .max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(a.0)))
        .map(|(k, _)| *k)
}

/// Accuracy of the lookup at `depth` (backing off to shallower depths) over the folds.
fn cross_validated(items: &[Item], split: &[mln_runtime::eval::Fold], depth: usize) -> f64 {
    let (mut right, mut n) = (0usize, 0usize);
    for f in split {
        let train = items
            .iter()
            .filter(|it| f.train.binary_search(&it.scene).is_ok());
        let mut tables: Vec<_> = (0..=depth).map(|_| BTreeMap::new()).collect();
        for it in train {
            for (d, t) in tables.iter_mut().enumerate() {
                let e: &mut BTreeMap<ConstantId, usize> = t.entry(it.sig[d].clone()).or_default();
                *e.entry(it.class).or_default() += 1;
            }
        }
        for it in items
            .iter()
            .filter(|it| f.test.binary_search(&it.scene).is_ok())
        {
            let guess = (0..=depth)
                .rev()
                .find_map(|d| tables[d].get(&it.sig[d]).and_then(majority));
            right += usize::from(guess == Some(it.class));
            n += 1;
        }
    }
    right as f64 / n.max(1) as f64
}

/// The labelled items of one scene with their signatures.
fn signatures(
    model: &Model,
    db: &Database,
    query: &Query,
    item_dom: DomainId,
    drop: &[PredicateId],
    scene: usize,
) -> Vec<Item> {
    let evidence: Vec<_> = db
        .true_atoms
        .iter()
        .filter(|a| !drop.contains(&a.predicate))
        .collect();
    let name = |a: &mln_syntax::GroundAtom, me: Option<ConstantId>| -> String {
        let p = model.predicate(a.predicate);
        let args: Vec<String> = a
            .args
            .iter()
            .zip(&p.args)
            .map(|(c, d)| match (*d == item_dom, Some(*c) == me) {
                (true, true) => "c".to_string(),
                (true, false) => "_".to_string(),
                (false, _) => db.domain(*d).constant_name(*c).to_string(),
            })
            .collect();
        format!("{}({})", p.name, args.join(","))
    };
    let on_items = |a: &mln_syntax::GroundAtom| -> Vec<ConstantId> {
        let p = model.predicate(a.predicate);
        (0..p.args.len())
            .filter(|&i| p.args[i] == item_dom)
            .map(|i| a.args[i])
            .collect()
    };
    let mut context: Vec<String> = evidence
        .iter()
        .filter(|a| on_items(a).is_empty())
        .map(|a| name(a, None))
        .collect();
    context.sort();
    let context = context.join(" ");
    // Depth 1 of any item: its own atoms.
    let own = |c: ConstantId| -> String {
        let mut v: Vec<String> = evidence
            .iter()
            .filter(|a| {
                let on = on_items(a);
                !on.is_empty() && on.iter().all(|x| *x == c)
            })
            .map(|a| name(a, Some(c)))
            .collect();
        v.sort();
        v.join(" ")
    };
    query
        .truth(db)
        .into_iter()
        .map(|(item, class)| {
            let c = item[0];
            let linked: Vec<_> = evidence
                .iter()
                .filter(|a| {
                    let on = on_items(a);
                    on.contains(&c) && on.iter().any(|x| *x != c)
                })
                .collect();
            let mut rel: Vec<String> = linked.iter().map(|a| name(a, Some(c))).collect();
            rel.sort();
            rel.dedup();
            let mut deep: Vec<String> = linked
                .iter()
                .map(|a| {
                    let others: Vec<String> = on_items(a)
                        .into_iter()
                        .filter(|x| *x != c)
                        .map(|x| format!("[{}]", own(x)))
                        .collect();
                    format!("{}{}", name(a, Some(c)), others.join(""))
                })
                .collect();
            deep.sort();
            let d0 = context.clone();
            let d1 = format!("{d0}; {}", own(c));
            let d2 = format!("{d1}; {}", rel.join(" "));
            let d3 = format!("{d1}; {}", deep.join(" "));
            Item {
                scene,
                sig: [d0, d1, d2, d3],
                class,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const DECLS: &str = "kind = {A, B}\nP(item)\nR(item, item)\nobject(item, kind!)\n";

    /// Three scenes, classes by hand: `P` holds of two As and one B; only that B has an
    /// `R` partner (an A without `P`).
    const SCENES: [&str; 3] = [
        "P(I1)\nobject(I1, A)\nobject(I2, B)\n",
        "P(I1)\nobject(I1, A)\n",
        "P(I1)\nR(I1, I2)\nobject(I1, B)\nobject(I2, A)\n",
    ];

    fn items() -> (Model, Vec<Item>) {
        let model = mln_syntax::parse_model(DECLS, "d.mln", &ParseOptions::default()).unwrap();
        let query = Query::new(&model, "object").unwrap();
        let dom = item_domain(&model, &query).unwrap();
        let mut items = Vec::new();
        for (s, text) in SCENES.iter().enumerate() {
            let db = &mln_syntax::parse_databases(&model, text, "s.db").unwrap()[0];
            items.extend(signatures(&model, db, &query, dom, &[query.predicate], s));
        }
        (model, items)
    }

    fn ceiling(items: &[Item], depth: usize) -> usize {
        tally(items.iter(), depth)
            .values()
            .map(|c| *c.values().max().unwrap())
            .sum()
    }

    #[test]
    fn the_ceiling_is_the_majority_per_signature_counted_by_hand() {
        let (_, items) = items();
        assert_eq!(items.len(), 5);
        // Depth 0: one signature, 3 As and 2 Bs.
        assert_eq!(ceiling(&items, 0), 3);
        // Depth 1: `P` (A, A, B) and nothing (B, A): 2 + 1.
        assert_eq!(ceiling(&items, 1), 3);
        // Depth 2: the B with `P` has `R(c,_)`, the last A `R(_,c)`: every item decided.
        assert_eq!(ceiling(&items, 2), 5);
        assert_eq!(items[4].sig[2], "; ; R(_,c)");
        // The partner's own atoms, as its depth-1 signature names them.
        assert_eq!(items[4].sig[3], "; ; R(_,c)[P(c)]");
    }

    #[test]
    fn the_lookup_backs_off_to_shallower_signatures() {
        let (_, items) = items();
        // Train on the first two scenes, test on the third: neither of its depth-2
        // signatures was seen, so depth 1 answers: `P` -> A (wrong), nothing -> B (wrong).
        let split = [Fold {
            train: vec![0, 1],
            test: vec![2],
        }];
        assert_eq!(cross_validated(&items, &split, 2), 0.0);
        // Tested on the first scene after training on the others: `P` is one A and one B,
        // a tie broken towards the first class (A, right); the no-`P` B meets the third
        // scene's no-`P` A and is wrong.
        let split = [Fold {
            train: vec![1, 2],
            test: vec![0],
        }];
        assert_eq!(cross_validated(&items, &split, 1), 0.5);
    }
}
