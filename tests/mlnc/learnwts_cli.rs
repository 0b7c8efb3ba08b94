//! `mlnc learnwts` end to end: pracmln's smokers weights, Alchemy's flag spellings, several
//! worlds, discriminative learning, the output parsing back, refusing to overwrite the input.

use crate::common;

use common::{TempDir, mlnc};
use mln_syntax::{ParseOptions, Weight};
use std::path::Path;

fn examples(rel: &str) -> String {
    common::example(rel).display().to_string()
}

fn weights(path: &Path) -> Vec<f64> {
    let m = mln_syntax::load_model(path, &ParseOptions::default()).unwrap();
    m.formulas
        .iter()
        .map(|f| match f.weight {
            Weight::Soft(w) => w,
            other => panic!("{other:?}"),
        })
        .collect()
}

const SMOKERS: &str = "smokers/mlns/smoking.mln";
const TRAIN: &str = "smokers/dbs/smoking-train.db";

#[test]
fn smokers_pll_gives_pracmln_weights() {
    let dir = TempDir::new("learnwts-pll");
    let out = dir.path("smokers-pll.mln");
    let r = mlnc([
        "learnwts",
        "-i",
        &examples(SMOKERS),
        "-o",
        out.to_str().unwrap(),
        "-t",
        &examples(TRAIN),
        "--method",
        "pll",
        "--no-prior",
    ]);
    assert!(r.ok(), "{r}");
    let w = weights(&out);
    assert!(
        (w[0] - 0.646696).abs() < 5e-5 && (w[1] - 1.519900).abs() < 5e-5,
        "{w:?}"
    );
    // The printed model parses back to the same formulas and weights.
    let m = mln_syntax::load_model(&out, &ParseOptions::default()).unwrap();
    let again = mln_syntax::parse_model(
        &mln_syntax::print_model(&m),
        "again.mln",
        &ParseOptions::default(),
    )
    .unwrap();
    assert_eq!(m.without_spans().formulas, again.without_spans().formulas);
}

#[test]
fn alchemy_spellings_equal_long_options() {
    let dir = TempDir::new("learnwts-spellings");
    let (a, b) = (dir.path("alchemy.mln"), dir.path("long.mln"));
    let r = mlnc([
        "learnwts",
        "-i",
        &examples(SMOKERS),
        "-o",
        a.to_str().unwrap(),
        "-t",
        &examples(TRAIN),
        "-g",
        "-priorMean",
        "0.5",
        "-priorStdDev",
        "1.5",
        "-maxIter",
        "200",
        "-multipleDatabases",
    ]);
    assert!(r.ok(), "{r}");
    let r = mlnc([
        "learnwts",
        "--input",
        &examples(SMOKERS),
        "--output",
        b.to_str().unwrap(),
        "--train",
        &examples(TRAIN),
        "--method",
        "wpll",
        "--prior-mean",
        "0.5",
        "--prior-stdev",
        "1.5",
        "--max-iter",
        "200",
    ]);
    assert!(r.ok(), "{r}");
    assert_eq!(
        std::fs::read_to_string(&a).unwrap(),
        std::fs::read_to_string(&b).unwrap()
    );
    // A prior pulls the weights towards its mean, away from the unregularised optimum.
    let w = weights(&a);
    assert!((w[0] - 0.646696).abs() > 1e-3, "{w:?}");
}

#[test]
fn several_worlds_sum() {
    // The same world twice, as two files and as one `---` file: the unregularised optimum
    // is that of one world.
    let text = std::fs::read_to_string(examples(TRAIN)).unwrap();
    let dir = TempDir::new("learnwts-worlds");
    let two = dir.write("two.db", format!("{text}\n---\n{text}\n"));
    for train in [
        format!("{},{}", examples(TRAIN), examples(TRAIN)),
        two.display().to_string(),
    ] {
        let out = dir.path("twice.mln");
        let r = mlnc([
            "learnwts",
            "-i",
            &examples(SMOKERS),
            "-o",
            out.to_str().unwrap(),
            "-t",
            &train,
            "--method",
            "bpll",
            "-noPrior",
        ]);
        assert!(r.ok(), "{r}");
        assert!(r.stderr.contains("from 2 world(s)"), "{r}");
        let w = weights(&out);
        assert!(
            (w[0] - 0.646696).abs() < 5e-5 && (w[1] - 1.519900).abs() < 5e-5,
            "{w:?}"
        );
    }
}

#[test]
fn never_overwrites_the_input() {
    let dir = TempDir::new("learnwts-guard");
    let input = dir.copy(&common::example(SMOKERS), "input.mln");
    let before = std::fs::read_to_string(&input).unwrap();
    let r = mlnc([
        "learnwts",
        "-i",
        input.to_str().unwrap(),
        "-o",
        input.to_str().unwrap(),
        "-t",
        &examples(TRAIN),
    ]);
    assert!(!r.ok());
    assert!(r.stderr.contains("is the input file"), "{r}");
    assert_eq!(std::fs::read_to_string(&input).unwrap(), before);
}

const SCENE: &str = "
obj = {Cup, Plate, Fork}
sh = {Round, Flat, Long}
hasShape(cl, sh)
object(cl, obj!)
0 hasShape(c, +s) ^ object(c, +o)
object(c, Fork) => !hasShape(c, Round).
";

const SCENE_DB: &str = "
hasShape(C1, Round)
object(C1, Cup)
hasShape(C2, Flat)
object(C2, Plate)
hasShape(C3, Long)
object(C3, Fork)
---
hasShape(D1, Round)
object(D1, Cup)
hasShape(D2, Long)
object(D2, Fork)
";

#[test]
fn discriminative_per_constant_formulas() {
    let dir = TempDir::new("learnwts-scene");
    let (model, db) = (
        dir.write("scene.mln", SCENE),
        dir.write("scene.db", SCENE_DB),
    );
    let out = dir.path("scene-out.mln");
    let r = mlnc([
        "learnwts",
        "-i",
        model.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "-t",
        db.to_str().unwrap(),
        "-d",
        "-ne",
        "object",
        "--verbose",
    ]);
    assert!(r.ok(), "{r}");
    assert!(r.stderr.contains("iteration 1: objective"), "{r}");
    let m = mln_syntax::load_model(&out, &ParseOptions::default()).unwrap();
    // 3 x 3 expanded formulas, then the hard one, still hard.
    assert_eq!(m.formulas.len(), 10);
    assert!(m.formulas[9].weight.is_hard());
    let text = std::fs::read_to_string(&out).unwrap();
    // Seen together: positive weight; never seen together: negative.
    let weight_of = |needle: &str| -> f64 {
        let line = text.lines().find(|l| l.contains(needle)).unwrap();
        line.split_whitespace().next().unwrap().parse().unwrap()
    };
    assert!(
        weight_of("hasShape(c, Round) ^ object(c, Cup)") > 0.5,
        "{text}"
    );
    assert!(
        weight_of("hasShape(c, Round) ^ object(c, Plate)") < -0.5,
        "{text}"
    );
    // Without -ne, discriminative learning is refused with a clear message.
    let r = mlnc([
        "learnwts",
        "-i",
        model.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "-t",
        db.to_str().unwrap(),
        "-d",
    ]);
    assert!(!r.ok() && r.stderr.contains("-ne"), "{r}");
}

#[test]
fn fixed_formulas_are_reported_and_drop_zero_leaves_them_out() {
    // Discriminative on Cancer: the Friends/Smokes formula has no query atom, so its weight
    // cannot be learned (a warning) and stays at the prior mean 0: it is dropped.
    let dir = TempDir::new("learnwts-drop-zero");
    let text = std::fs::read_to_string(examples(SMOKERS)).unwrap();
    let model = dir.write("drop-zero-in.mln", format!("{text}\n0 Cancer(x)\n"));
    let out = dir.path("drop-zero.mln");
    let r = mlnc([
        "learnwts",
        "-i",
        model.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "-t",
        &examples(TRAIN),
        "-d",
        "-ne",
        "Cancer",
        "--drop-zero",
    ]);
    assert!(r.ok(), "{r}");
    common::assert_warning(&r, "fixed by the evidence");
    let m = mln_syntax::load_model(&out, &ParseOptions::default()).unwrap();
    let printed = std::fs::read_to_string(&out).unwrap();
    assert_eq!(m.formulas.len(), 2, "{printed}");
    assert!(!printed.contains("Friends(x, y) =>"), "{printed}");
    assert!(weights(&out)[1] < 0.0, "{printed}");
}

#[test]
fn errors_in_the_one_style() {
    let dir = TempDir::new("learnwts-style");
    let (m, t) = (examples(SMOKERS), examples(TRAIN));
    let out = dir.path("out.mln");
    let o = out.to_str().unwrap();
    common::assert_error(
        &mlnc(["learnwts", "-i", &m, "-o", o, "-t", &t, "-d"]),
        "discriminative learning needs the query predicates",
    );
    let db = dir.write("bad.db", "Smokes(Anna)\nCancer(Anna, Bob)\n");
    let d = db.to_str().unwrap();
    common::assert_error(
        &mlnc(["learnwts", "-i", &m, "-o", o, "-t", d]),
        &format!("{d}:2:1: "),
    );
    common::assert_error(
        &mlnc(["learnwts", "-i", &m, "-o", &m, "-t", &t]),
        &format!("-o {m} is the input file"),
    );
}

#[test]
fn misspelt_alchemy_flags_are_reported_as_typed() {
    let (m, t) = (examples(SMOKERS), examples(TRAIN));
    let r = mlnc([
        "learnwts",
        "-i",
        &m,
        "-o",
        "out.mln",
        "-t",
        &t,
        "-priorStdev",
        "2",
    ]);
    assert_eq!(r.code, Some(2), "{r}");
    common::assert_error(&r, "unexpected argument '-priorStdev' found");
    assert!(
        r.stderr
            .contains("a similar argument exists: '-priorStdDev'"),
        "{r}"
    );
    let r = mlnc([
        "learnwts",
        "-i",
        &m,
        "-o",
        "out.mln",
        "-t",
        &t,
        "-priorMean",
        "-0.5",
        "-maxIter",
        "x",
    ]);
    common::assert_error(&r, "invalid value 'x' for '-maxIter (--max-iter <N>)'");
}

/// A model whose formulas link query blocks: `near` pairs and pracmln's co-occurrence idiom.
const LINKED: &str = "
kind = {Cup, Plate, Fork}
object(cluster, kind!)
round(cluster)
near(cluster, cluster)

0 round(?c) ^ object(?c, +?k)
0 near(?a, ?b) ^ object(?a, Fork) ^ object(?b, Plate)
#unique{+?t1, +?t2}
0 object(?c1, +?t1) ^ object(?c2, +?t2) ^ ?c1 =/= ?c2
";

const LINKED_DB: &str = "
round(A1)
round(A2)
object(A1, Cup)
object(A2, Plate)
object(A3, Fork)
near(A3, A2)
---
round(B1)
object(B1, Plate)
object(B2, Fork)
near(B2, B1)
---
round(C1)
object(C1, Cup)
object(C2, Cup)
";

/// `mlnc learnwts -d -ne object` on [`LINKED`] with `extra` flags: the run and the output.
fn learn_linked(dir: &TempDir, extra: &[&str]) -> (common::Run, std::path::PathBuf) {
    let model = dir.write("linked.mln", LINKED);
    let db = dir.write("linked.db", LINKED_DB);
    let out = dir.path(&format!("linked-out{}.mln", extra.join("")));
    let mut args = vec![
        "learnwts",
        "-i",
        model.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "-t",
        db.to_str().unwrap(),
        "-d",
        "-ne",
        "object",
    ];
    args.extend_from_slice(extra);
    (mlnc(&args), out)
}

#[test]
fn discriminative_learning_on_linked_blocks_converges_and_says_so() {
    let dir = TempDir::new("learnwts-linked");
    // -d alone: formulas link query atoms, so the discriminative block pseudo-likelihood.
    let (r, out) = learn_linked(&dir, &[]);
    assert!(r.ok(), "{r}");
    assert!(r.stderr.contains("objective: Dbpll"), "{r}");
    assert!(r.stderr.contains(", converged ("), "{r}");
    assert_eq!(weights(&out).len(), 3 + 1 + 6);
    // --method cll: the worlds' linked components (at most 27 joint states) are enumerated.
    let (r, out) = learn_linked(&dir, &["--method", "cll"]);
    assert!(r.ok(), "{r}");
    assert!(
        r.stderr
            .contains("objective: CLL (exact conditional log-likelihood, enumerated over"),
        "{r}"
    );
    assert!(r.stderr.contains("the largest with 27 joint states"), "{r}");
    assert!(r.stderr.contains(", converged ("), "{r}");
    assert_eq!(weights(&out).len(), 3 + 1 + 6);
    // --method pll with -d: DPLL.
    let (r, _) = learn_linked(&dir, &["--method", "pll"]);
    assert!(r.ok() && r.stderr.contains("objective: Dpll"), "{r}");
    // wpll is generative.
    let (r, _) = learn_linked(&dir, &["--method", "wpll"]);
    common::assert_error(&r, "-d (discriminative) takes --method cll, pll or bpll");
}

#[test]
fn discriminative_learning_on_linked_scenes_converges() {
    // The 20-class context scenes with scene co-occurrence: every query block of a scene is
    // linked to every other (up to 20^8 joint states), so -d runs DBPLL.
    let dir = TempDir::new("learnwts-context");
    let model = dir.write(
        "ctx.mln",
        mln_runtime::learn::synthetic::context_model(true, false),
    );
    let db = dir.write(
        "ctx.db",
        mln_runtime::learn::synthetic::context_scenes(50, 1),
    );
    let out = dir.path("ctx-out.mln");
    let r = mlnc([
        "learnwts",
        "-i",
        model.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "-t",
        db.to_str().unwrap(),
        "-d",
        "-ne",
        "object",
    ]);
    assert!(r.ok(), "{r}");
    assert!(r.stderr.contains("objective: Dbpll"), "{r}");
    assert!(r.stderr.contains(", converged ("), "{r}");
    // Class priors, shape, colour, size and three flags per class, and the pairs.
    assert_eq!(weights(&out).len(), 20 * (1 + 5 + 6 + 3 + 3) + 380);
}
