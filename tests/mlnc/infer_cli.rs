//! `mlnc infer` end to end: flags (Alchemy's and long), result format, reproducibility, MAP,
//! several worlds, errors.

use crate::common;

use common::{TempDir, mlnc};

fn examples(rel: &str) -> String {
    common::example(rel).display().to_string()
}

const SMOKERS: &str = "smokers/mlns/learnt.bpll.smoking-train-smoking.mln";
const SMOKERS_DB: &str = "smokers/dbs/smoking-test.db";

fn parse_result(text: &str) -> Vec<(String, f64)> {
    text.lines()
        .map(|l| {
            let (a, p) = l.rsplit_once(' ').unwrap();
            (a.to_string(), p.parse().unwrap())
        })
        .collect()
}

#[test]
fn exact_result_file_in_alchemy_format() {
    let dir = TempDir::new("infer-exact");
    let result = dir.path("exact.result");
    let r = mlnc([
        "infer",
        "-i",
        &examples(SMOKERS),
        "-e",
        &examples(SMOKERS_DB),
        "-r",
        result.to_str().unwrap(),
        "-q",
        "Smokes,Cancer",
        "--exact",
    ]);
    assert!(r.ok(), "{r}");
    let text = std::fs::read_to_string(&result).unwrap();
    let rows = parse_result(&text);
    // 4 unknown Smokes atoms and 6 Cancer atoms; the observed Smokes atoms are not inferred.
    assert_eq!(rows.len(), 10, "{text}");
    let names: Vec<&str> = rows.iter().map(|r| r.0.as_str()).collect();
    let mut sorted = names.clone();
    sorted.sort();
    assert_eq!(names, sorted);
    assert!(names.contains(&"Cancer(Ivan)") && !names.contains(&"Smokes(Ivan)"));
    for line in text.lines() {
        let p = line.rsplit_once(' ').unwrap().1;
        assert_eq!(p.len(), 6, "four decimals: {line}");
    }
}

#[test]
fn alchemy_flags_and_long_flags_agree_and_are_reproducible() {
    let dir = TempDir::new("infer-flags");
    let a = dir.path("gibbs-a.result");
    let b = dir.path("gibbs-b.result");
    let r = mlnc([
        "infer",
        "-i",
        &examples(SMOKERS),
        "-e",
        &examples(SMOKERS_DB),
        "-r",
        a.to_str().unwrap(),
        "-q",
        "Smokes,Cancer",
        "-p",
        "-maxSteps",
        "20000",
        "-numChains",
        "2",
        "-burnMinSteps",
        "200",
        "-seed",
        "5",
    ]);
    assert!(r.ok(), "{r}");
    let r = mlnc([
        "infer",
        "--input",
        &examples(SMOKERS),
        "--evidence",
        &examples(SMOKERS_DB),
        "--result",
        b.to_str().unwrap(),
        "--query",
        "Smokes,Cancer",
        "--gibbs",
        "--samples",
        "20000",
        "--chains",
        "2",
        "--burn-in",
        "200",
        "--seed",
        "5",
    ]);
    assert!(r.ok(), "{r}");
    let ta = std::fs::read(&a).unwrap();
    assert_eq!(ta, std::fs::read(&b).unwrap(), "same seed, same bytes");

    // Close to exact.
    let r = mlnc([
        "infer",
        "-i",
        &examples(SMOKERS),
        "-e",
        &examples(SMOKERS_DB),
        "-q",
        "Smokes,Cancer",
        "--exact",
    ]);
    assert!(r.ok(), "{r}");
    let exact = parse_result(&r.stdout);
    let gibbs = parse_result(&String::from_utf8(ta).unwrap());
    for (e, g) in exact.iter().zip(&gibbs) {
        assert_eq!(e.0, g.0);
        assert!((e.1 - g.1).abs() < 0.02, "{e:?} vs {g:?}");
    }

    // MC-SAT through Alchemy's -ms.
    let r = mlnc([
        "infer",
        "-i",
        &examples(SMOKERS),
        "-e",
        &examples(SMOKERS_DB),
        "-q",
        "Smokes,Cancer",
        "-ms",
        "-maxSteps",
        "20000",
        "-seed",
        "3",
    ]);
    assert!(r.ok(), "{r}");
    for (e, m) in exact.iter().zip(&parse_result(&r.stdout)) {
        assert!((e.1 - m.1).abs() < 0.02, "{e:?} vs {m:?}");
    }
}

#[test]
fn map_writes_the_true_atoms() {
    let r = mlnc([
        "infer",
        "-i",
        &examples(SMOKERS),
        "-e",
        &examples(SMOKERS_DB),
        "-q",
        "Smokes,Cancer",
        "-m",
        "-seed",
        "2",
    ]);
    assert!(r.ok(), "{r}");
    // Smokers: everyone connected to a smoker smokes and has cancer in the MAP state.
    let lines: Vec<&str> = r.stdout.lines().collect();
    assert!(lines.contains(&"Cancer(Ivan)"), "{r}");
    assert!(lines.iter().all(|l| !l.contains(' ')));
    let r = mlnc([
        "infer",
        "-i",
        &examples(SMOKERS),
        "-e",
        &examples(SMOKERS_DB),
        "-q",
        "Smokes,Cancer",
        "-a",
        "-seed",
        "2",
    ]);
    assert!(r.ok());
    let trues: Vec<&str> = r
        .stdout
        .lines()
        .filter(|l| l.ends_with(" 1"))
        .map(|l| l.trim_end_matches(" 1"))
        .collect();
    assert_eq!(trues, lines);
    assert_eq!(r.stdout.lines().count(), 10);
}

#[test]
fn partially_ground_queries_and_several_worlds() {
    let dir = TempDir::new("infer-worlds");
    let db = dir.write(
        "two-worlds.db",
        "Friends(Anna,Bob)\nFriends(Bob,Anna)\nSmokes(Anna)\n---\nFriends(Anna,Bob)\nFriends(Bob,Anna)\n!Smokes(Anna)\n",
    );
    let r = mlnc([
        "infer",
        "-i",
        &examples(SMOKERS),
        "-e",
        db.to_str().unwrap(),
        "-q",
        "Cancer(Bob),Smokes(Bob)",
        "--exact",
    ]);
    assert!(r.ok(), "{r}");
    let worlds: Vec<&str> = r.stdout.split("---\n").collect();
    assert_eq!(worlds.len(), 2, "{r}");
    let w1 = parse_result(worlds[0]);
    let w2 = parse_result(worlds[1]);
    assert_eq!(w1.len(), 2);
    assert_eq!(w1[0].0, "Cancer(Bob)");
    // Bob's friend smokes in the first world only.
    assert!(w1[1].1 > w2[1].1 + 0.3, "{r}");
}

#[test]
fn contradicting_evidence_and_size_limit_are_errors() {
    let dir = TempDir::new("infer-contradiction");
    let db = dir.write("bad.db", "penguin(Opus)\n!bird(Opus)\n");
    let r = mlnc([
        "infer",
        "-i",
        &examples("tweety/mlns/tweety-kreator.mln"),
        "-e",
        db.to_str().unwrap(),
        "-q",
        "flies",
    ]);
    assert!(!r.ok());
    assert!(
        r.stderr.contains("contradicts hard formula") && r.stderr.contains("!bird(Opus)"),
        "{r}"
    );

    let r = mlnc([
        "infer",
        "-i",
        &examples(SMOKERS),
        "-e",
        &examples(SMOKERS_DB),
        "-q",
        "Smokes,Cancer",
        "--max-ground-clauses",
        "3",
    ]);
    assert!(!r.ok());
    assert!(r.stderr.contains("about 14 ground formulas"), "{r}");
}

#[test]
fn rewrite_leaves_other_commands_alone() {
    let r = mlnc(["infer", "--help"]);
    assert!(r.ok(), "{r}");
}

#[test]
fn query_file() {
    let dir = TempDir::new("infer-query-file");
    let q = dir.write(
        "queries.txt",
        "// the atoms we want\nCancer(Ivan)\nSmokes(John)\n\n",
    );
    let r = mlnc([
        "infer",
        "-i",
        &examples(SMOKERS),
        "-e",
        &examples(SMOKERS_DB),
        "-f",
        q.to_str().unwrap(),
        "--exact",
    ]);
    assert!(r.ok(), "{r}");
    let rows = parse_result(&r.stdout);
    assert_eq!(
        rows.iter().map(|r| r.0.as_str()).collect::<Vec<_>>(),
        ["Cancer(Ivan)", "Smokes(John)"]
    );
}

#[test]
fn the_result_never_overwrites_an_input() {
    let dir = TempDir::new("infer-guard");
    let model = dir.copy(&common::example(SMOKERS), "guard.mln");
    let db = dir.copy(&common::example(SMOKERS_DB), "guard.db");
    let before = std::fs::read(&db).unwrap();
    let (m, d) = (model.to_str().unwrap(), db.to_str().unwrap());
    for (target, what) in [(d, "the evidence file"), (m, "the model")] {
        let r = mlnc(["infer", "-i", m, "-e", d, "-q", "Cancer", "-r", target]);
        assert!(!r.ok());
        assert!(r.stderr.contains(&format!("-r {target} is {what}")), "{r}");
    }
    assert_eq!(std::fs::read(&db).unwrap(), before);
}

#[test]
fn max_seconds_bounds_a_long_run() {
    let dir = TempDir::new("infer-timed");
    let out = dir.path("timed.result");
    let o = out.to_str().unwrap();
    let (m, d) = (examples(SMOKERS), examples(SMOKERS_DB));
    // Alchemy's spelling, a run planned for far longer than the limit.
    let r = mlnc([
        "infer",
        "-i",
        &m,
        "-e",
        &d,
        "-q",
        "Cancer",
        "-r",
        o,
        "-p",
        "-maxSteps",
        "1000000000",
        "-maxSeconds",
        "0.3",
    ]);
    assert!(r.ok(), "{r}");
    assert!(r.stderr.contains("--max-seconds limit"), "{r}");
    let got = parse_result(&std::fs::read_to_string(&out).unwrap());
    assert!(!got.is_empty() && got.iter().all(|(_, p)| (0.0..=1.0).contains(p)));
    let r = mlnc([
        "infer",
        "-i",
        &m,
        "-e",
        &d,
        "-q",
        "Cancer",
        "--max-seconds",
        "0",
    ]);
    assert!(
        !r.ok() && r.stderr.contains("not a positive number of seconds"),
        "{r}"
    );
}

#[test]
fn adaptive_burn_in_is_reproducible() {
    let (m, d) = (examples(SMOKERS), examples(SMOKERS_DB));
    let args = [
        "infer",
        "-i",
        &m,
        "-e",
        &d,
        "-q",
        "Cancer",
        "-p",
        "-numChains",
        "3",
        "-burnMinSteps",
        "10",
        "-burnMaxSteps",
        "3000",
        "-maxSteps",
        "2000",
        "-seed",
        "4",
    ];
    let first = mlnc(args);
    assert!(first.ok(), "{first}");
    let second = mlnc(args);
    assert_eq!(first.stdout, second.stdout);
    let got = parse_result(&first.stdout);
    assert!(!got.is_empty() && got.iter().all(|(_, p)| (0.0..=1.0).contains(p)));
}

#[test]
fn errors_in_the_one_style() {
    let dir = TempDir::new("infer-style");
    let bad = dir.write("bad.mln", "P(t)\n1 Q(x)\n");
    let b = bad.to_str().unwrap();
    common::assert_error(
        &mlnc(["infer", "-i", b, "-q", "P"]),
        &format!("{b}:2:3: undeclared predicate `Q`"),
    );
    let m = examples(SMOKERS);
    common::assert_error(
        &mlnc(["infer", "-i", &m, "-q", "Smokes(Anna"]),
        "bad query `Smokes(Anna`",
    );
    let missing = dir.path("q.txt");
    let q = missing.to_str().unwrap();
    common::assert_error(
        &mlnc(["infer", "-i", &m, "-f", q]),
        &format!("cannot read {q}"),
    );
    let db = dir.write("ev.db", "Smokes(Anna\n");
    common::assert_error(
        &mlnc([
            "infer",
            "-i",
            &m,
            "-e",
            db.to_str().unwrap(),
            "-q",
            "Cancer",
        ]),
        &format!("{}:1:", db.display()),
    );
}

#[test]
fn misspelt_flags_are_reported_as_typed_with_the_nearest() {
    let (m, d) = (examples(SMOKERS), examples(SMOKERS_DB));
    let base = ["infer", "-i", &m, "-e", &d, "-q", "Cancer"];
    for (typed, near) in [("-maxStep", "-maxSteps"), ("-numChain", "-numChains")] {
        let r = mlnc(base.iter().copied().chain([typed, "10"]));
        assert_eq!(r.code, Some(2), "{r}");
        common::assert_error(&r, &format!("unexpected argument '{typed}' found"));
        assert!(
            r.stderr
                .contains(&format!("a similar argument exists: '{near}'")),
            "{r}"
        );
    }
    // Nothing near: not read as `-f ooBar` either.
    let r = mlnc(base.iter().copied().chain(["-fooBar", "3"]));
    common::assert_error(&r, "unexpected argument '-fooBar' found");
    assert!(r.stderr.contains("write '-f ooBar'"), "{r}");
    // A negative value is judged as the option's value.
    let r = mlnc(base.iter().copied().chain(["-maxSteps", "-5"]));
    common::assert_error(
        &r,
        "invalid value '-5' for '-maxSteps (--samples <SAMPLES>)'",
    );
}

#[test]
fn unknown_predicates_get_the_nearest_predicate() {
    let (m, d) = (examples(SMOKERS), examples(SMOKERS_DB));
    let r = mlnc(["infer", "-i", &m, "-e", &d, "-q", "Smoke"]);
    common::assert_error(
        &r,
        "bad query `Smoke`: no such predicate; did you mean `Smokes`?",
    );
    let r = mlnc([
        "infer", "-i", &m, "-e", &d, "-q", "Cancer", "--cw", "Friend",
    ]);
    common::assert_error(
        &r,
        "unknown predicate `Friend` in -cw/-ow; did you mean `Friends`?",
    );
    // Nothing near: no guess.
    let r = mlnc(["infer", "-i", &m, "-e", &d, "-q", "Xyzzy(A)"]);
    common::assert_error(&r, "bad query `Xyzzy(A)`: no such predicate");
    assert!(!r.stderr.contains("did you mean"), "{r}");
}

#[test]
fn infer_says_what_it_wrote() {
    let dir = TempDir::new("infer-summary");
    let (m, d) = (examples(SMOKERS), examples(SMOKERS_DB));
    let out = dir.path("out.result");
    let o = out.to_str().unwrap();
    let r = mlnc(["infer", "-i", &m, "-e", &d, "-q", "Smokes,Cancer", "-r", o]);
    assert!(r.ok(), "{r}");
    assert!(
        r.stderr
            .contains(&format!("wrote 10 query atoms (1 world) to {o} in ")),
        "{r}"
    );
    assert!(
        r.stderr
            .contains(": MC-SAT, 1000 samples per chain x 2 chains"),
        "{r}"
    );
    let r = mlnc(["infer", "-i", &m, "-e", &d, "-q", "Cancer", "-m"]);
    let written = r.stdout.lines().count();
    assert!(
        r.stderr.contains(&format!(
            "wrote {written} query atom{} (1 world) to standard output",
            if written == 1 { "" } else { "s" }
        )) && r
            .stderr
            .contains("MAP by MaxWalkSAT, 1 try of up to 100000 flips"),
        "{r}"
    );
    let r = mlnc(["infer", "-i", &m, "-e", &d, "-q", "Cancer", "--exact"]);
    assert!(
        r.stderr.contains("6 query atoms (1 world)") && r.stderr.contains("exact enumeration"),
        "{r}"
    );
}

#[test]
fn empty_evidence_and_queries_with_nothing_to_infer_warn() {
    let dir = TempDir::new("infer-warnings");
    let m = examples(SMOKERS);
    let empty = dir.write("empty.db", "// nothing yet\n");
    let e = empty.to_str().unwrap();
    let r = mlnc(["infer", "-i", &m, "-e", e, "-q", "Cancer", "--exact"]);
    assert!(r.ok(), "{r}");
    common::assert_warning(&r, &format!("{e}: the evidence file gives no atom"));
    // No constants at all: no atom exists.
    common::assert_warning(&r, "nothing to infer for `Cancer`: no such atom exists");
    assert!(r.stdout.is_empty(), "{r}");
    // Every queried atom given.
    let db = dir.write("given.db", "Smokes(Anna)\n!Smokes(Bob)\n");
    let r = mlnc([
        "infer",
        "-i",
        &m,
        "-e",
        db.to_str().unwrap(),
        "-q",
        "Smokes(Anna),Cancer",
        "--exact",
    ]);
    assert!(r.ok(), "{r}");
    common::assert_warning(
        &r,
        "nothing to infer for `Smokes`: the evidence gives every one of its 1 queried atom(s)",
    );
    assert!(!r.stderr.contains("for `Cancer`"), "{r}");
    // A query predicate also closed world: refused (tests/mlnc/options_cli.rs).
    let r = mlnc([
        "infer",
        "-i",
        &m,
        "-e",
        db.to_str().unwrap(),
        "-q",
        "Cancer",
        "--cw",
        "Cancer",
    ]);
    common::assert_error(&r, "--cw names the query predicate `Cancer`");
}

#[test]
fn the_usage_line_and_the_missing_argument_error_agree() {
    let usage = |text: &str| {
        let line = text
            .lines()
            .find(|l| l.starts_with("Usage: "))
            .unwrap_or_else(|| panic!("no usage line in {text}"))
            .to_string();
        line.replace(" [OPTIONS]", "")
    };
    let help = mlnc(["infer", "--help"]);
    assert!(help.ok(), "{help}");
    let missing = mlnc(["infer", "-i", "m.mln"]);
    common::assert_error(
        &missing,
        "the following required arguments were not provided",
    );
    assert_eq!(usage(&help.stdout), usage(&missing.stderr));
    assert!(usage(&help.stdout).contains("--query <QUERIES>|--query-file <FILE>"));
}
