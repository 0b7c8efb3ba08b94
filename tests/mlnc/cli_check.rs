//! `mlnc check`: a summary on success, located errors and exit status 1 on failure.

use crate::common;

use common::{TempDir, example, mlnc};
use std::ffi::OsStr;

#[test]
fn check_prints_a_summary_of_model_and_evidence() {
    let model = example("vegetarians/mlns/vegetarian-motivation.mln");
    let db = example("vegetarians/dbs/learning.db");
    let r = mlnc([OsStr::new("check"), model.as_ref(), db.as_ref()]);
    assert!(r.ok(), "{r}");
    for expected in [
        "domains: 2",
        "person (open): 0 constant(s)",
        "predicates: 5",
        "orders(person, dish!)",
        "formulas: 7 (6 soft, 1 hard, 0 unweighted, 0 with `+` variables)",
        "clauses: 7",
        "learning.db: 1 database(s)",
        "database 1: 6 true, 0 false atom(s); new constants: person +3, dish +2",
    ] {
        assert!(r.stdout.contains(expected), "{expected:?} not in:\n{r}");
    }
}

#[test]
fn check_reports_located_errors_and_fails() {
    let dir = TempDir::new("check-errors");
    let model = dir.write("bad.mln", "P(t)\n1 P(x) ^ Q(x)\n1 P(x, y)\n");
    let r = mlnc([OsStr::new("check"), model.as_ref()]);
    assert!(!r.ok());
    assert!(r.stdout.is_empty(), "{r}");
    assert!(
        r.stderr.contains("bad.mln:2:10: undeclared predicate `Q`"),
        "{r}"
    );
    assert!(
        r.stderr
            .contains("bad.mln:3:3: `P` takes 1 argument(s), found 2"),
        "{r}"
    );
    assert!(
        r.stderr.contains("2 | 1 P(x) ^ Q(x)\n  |          ^"),
        "{r}"
    );

    let good = dir.write("good.mln", "person = {Anna}\nP(person)\n1 P(x)\n");
    let db = dir.write("bad.db", "P(Anna)\n---\nP(Bob)\n");
    let r = mlnc([OsStr::new("check"), good.as_ref(), db.as_ref()]);
    assert!(!r.ok());
    assert!(
        r.stderr
            .contains("bad.db:3:3: constant `Bob` is not in the closed domain"),
        "{r}"
    );
}

#[test]
fn check_refuses_unsupported_constructs_by_name() {
    let model = example("taxonomies/mlns/senses_and_roles.mln");
    let r = mlnc([OsStr::new("check"), model.as_ref()]);
    assert!(!r.ok());
    assert!(
        r.stderr
            .contains("senses_and_roles.mln:2:1: unsupported construct `#fuzzy`"),
        "{r}"
    );
}

#[test]
fn check_accepts_a_dialect_override() {
    let model = example("smokers/mlns/smoking.mln");
    // Forced pracmln, the lower-case `x` are constants: still a valid model.
    let r = mlnc([
        OsStr::new("check"),
        "--dialect".as_ref(),
        "pracmln".as_ref(),
        model.as_ref(),
    ]);
    assert!(r.ok(), "{r}");
    assert!(r.stdout.contains("pracmln syntax"), "{r}");
    assert!(r.stdout.contains("person (open): 2 constant(s)"), "{r}");
}

#[test]
fn errors_in_the_one_style() {
    let dir = TempDir::new("check-style");
    let model = dir.write("m.mln", "P(t)\n1 Q(x)\n");
    common::assert_error(
        &mlnc([OsStr::new("check"), model.as_ref()]),
        &format!("{}:2:3: undeclared predicate `Q`", model.display()),
    );
    let good = dir.write("good.mln", "P(t)\n1 P(x)\n");
    let db = dir.write("e.db", "P(A, B)\n");
    common::assert_error(
        &mlnc([OsStr::new("check"), good.as_ref(), db.as_ref()]),
        &format!("{}:1:1: ", db.display()),
    );
    let missing = dir.path("missing.mln");
    common::assert_error(
        &mlnc([OsStr::new("check"), missing.as_ref()]),
        &missing.display().to_string(),
    );
}

#[test]
fn an_empty_model_passes_with_a_warning() {
    let dir = TempDir::new("check-empty");
    let model = dir.write("empty.mln", "// a model to be\n");
    let r = mlnc([OsStr::new("check"), model.as_ref()]);
    assert!(r.ok(), "{r}");
    common::assert_warning(&r, &format!("{}: the model is empty", model.display()));
    let r = mlnc([
        OsStr::new("check"),
        example("smokers/mlns/smoking.mln").as_ref(),
    ]);
    assert!(r.ok() && !r.stderr.contains("warning"), "{r}");
}

#[test]
fn help_works_for_help_and_every_subcommand() {
    let r = mlnc(["help", "--help"]);
    assert!(r.ok(), "{r}");
    assert!(r.stdout.contains("Usage: mlnc help [COMMAND]"), "{r}");
    let r = mlnc(["help"]);
    assert!(r.ok() && r.stdout.contains("Usage: mlnc [COMMAND]"), "{r}");
    for sub in ["check", "infer", "learnwts", "perceive"] {
        let r = mlnc(["help", sub]);
        assert!(r.ok(), "{r}");
        assert!(r.stdout.contains(&format!("Usage: mlnc {sub} ")), "{r}");
    }
    let r = mlnc(["help", "infr"]);
    common::assert_error(&r, "no subcommand `infr`; did you mean `infer`?");
    // Unknown single-dash words are refused as typed for every subcommand.
    let r = mlnc(["check", "m.mln", "-dialect", "alchemy"]);
    common::assert_error(&r, "unexpected argument '-dialect' found");
    assert!(
        r.stderr.contains("similar argument exists: '--dialect'"),
        "{r}"
    );
}

#[test]
fn a_full_standard_output_is_an_error_not_a_panic() {
    // Linux's /dev/full refuses every write; elsewhere there is nothing to test.
    let Ok(full) = std::fs::File::options().write(true).open("/dev/full") else {
        return;
    };
    let model = example("smokers/mlns/smoking.mln");
    let r = common::mlnc_with_stdout([OsStr::new("check"), model.as_ref()], full);
    assert_eq!(r.code, Some(1), "{r}");
    common::assert_error(&r, "cannot write to standard output");
}

#[test]
fn invalid_utf8_and_carriage_returns_are_located() {
    let dir = TempDir::new("check-bytes");
    let m = dir.write("m.mln", b"t = {A, B}\nP(t)\n1 P(x) // caf\xe9\n".as_slice());
    let r = mlnc([OsStr::new("check"), m.as_ref()]);
    common::assert_error(
        &r,
        &format!(
            "{}: cannot read: not UTF-8 text: byte 29 (line 3)",
            m.display()
        ),
    );
    let good = dir.write("g.mln", "t = {A, B}\nP(t)\n1 P(x)\n");
    let db = dir.write("e.db", b"P(A)\r\nP(\xff)\n".as_slice());
    let r = mlnc([OsStr::new("check"), good.as_ref(), db.as_ref()]);
    common::assert_error(
        &r,
        &format!(
            "{}: cannot read: not UTF-8 text: byte 8 (line 2)",
            db.display()
        ),
    );
    // Classic Mac line ends: three lines, not one comment; the error is on line 3.
    let cr = dir.write("cr.mln", "t = {A, B}\rP(t)\r1 P(x) => Q(x)\r");
    let r = mlnc([OsStr::new("check"), cr.as_ref()]);
    common::assert_error(&r, &format!("{}:3:", cr.display()));
    assert!(r.stderr.contains("3 | 1 P(x) => Q(x)\n"), "{r}");
    let cr = dir.write("ok.mln", "t = {A, B}\rP(t)\r1 P(x)\r");
    let r = mlnc([OsStr::new("check"), cr.as_ref()]);
    assert!(r.ok() && r.stdout.contains("formulas: 1 (1 soft"), "{r}");
}
