//! `mlnc infer` end to end: flags (Alchemy's and long), result format, reproducibility, MAP,
//! several worlds, errors.

use std::path::PathBuf;
use std::process::Command;

fn examples(rel: &str) -> String {
    format!(
        "{}/../shared/data/mln-examples/{rel}",
        env!("CARGO_MANIFEST_DIR")
    )
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mlnc-infer-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn mlnc(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_mlnc"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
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
    let r = tmp("exact.result");
    let (ok, _, err) = mlnc(&[
        "infer",
        "-i",
        &examples(SMOKERS),
        "-e",
        &examples(SMOKERS_DB),
        "-r",
        r.to_str().unwrap(),
        "-q",
        "Smokes,Cancer",
        "--exact",
    ]);
    assert!(ok, "{err}");
    let text = std::fs::read_to_string(&r).unwrap();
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
    let a = tmp("gibbs-a.result");
    let b = tmp("gibbs-b.result");
    let (ok, _, err) = mlnc(&[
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
    assert!(ok, "{err}");
    let (ok, _, err) = mlnc(&[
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
    assert!(ok, "{err}");
    let ta = std::fs::read(&a).unwrap();
    assert_eq!(ta, std::fs::read(&b).unwrap(), "same seed, same bytes");

    // Close to exact.
    let (ok, exact, err) = mlnc(&[
        "infer",
        "-i",
        &examples(SMOKERS),
        "-e",
        &examples(SMOKERS_DB),
        "-q",
        "Smokes,Cancer",
        "--exact",
    ]);
    assert!(ok, "{err}");
    let exact = parse_result(&exact);
    let gibbs = parse_result(&String::from_utf8(ta).unwrap());
    for (e, g) in exact.iter().zip(&gibbs) {
        assert_eq!(e.0, g.0);
        assert!((e.1 - g.1).abs() < 0.02, "{e:?} vs {g:?}");
    }

    // MC-SAT through Alchemy's -ms.
    let (ok, out, err) = mlnc(&[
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
    assert!(ok, "{err}");
    for (e, m) in exact.iter().zip(&parse_result(&out)) {
        assert!((e.1 - m.1).abs() < 0.02, "{e:?} vs {m:?}");
    }
}

#[test]
fn map_writes_the_true_atoms() {
    let (ok, out, err) = mlnc(&[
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
    assert!(ok, "{err}");
    // Smokers: everyone connected to a smoker smokes and has cancer in the MAP state.
    let lines: Vec<&str> = out.lines().collect();
    assert!(lines.contains(&"Cancer(Ivan)"), "{out}");
    assert!(lines.iter().all(|l| !l.contains(' ')));
    let (ok, all, _) = mlnc(&[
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
    assert!(ok);
    let trues: Vec<&str> = all
        .lines()
        .filter(|l| l.ends_with(" 1"))
        .map(|l| l.trim_end_matches(" 1"))
        .collect();
    assert_eq!(trues, lines);
    assert_eq!(all.lines().count(), 10);
}

#[test]
fn partially_ground_queries_and_several_worlds() {
    let db = tmp("two-worlds.db");
    std::fs::write(
        &db,
        "Friends(Anna,Bob)\nFriends(Bob,Anna)\nSmokes(Anna)\n---\nFriends(Anna,Bob)\nFriends(Bob,Anna)\n!Smokes(Anna)\n",
    )
    .unwrap();
    let (ok, out, err) = mlnc(&[
        "infer",
        "-i",
        &examples(SMOKERS),
        "-e",
        db.to_str().unwrap(),
        "-q",
        "Cancer(Bob),Smokes(Bob)",
        "--exact",
    ]);
    assert!(ok, "{err}");
    let worlds: Vec<&str> = out.split("---\n").collect();
    assert_eq!(worlds.len(), 2, "{out}");
    let w1 = parse_result(worlds[0]);
    let w2 = parse_result(worlds[1]);
    assert_eq!(w1.len(), 2);
    assert_eq!(w1[0].0, "Cancer(Bob)");
    // Bob's friend smokes in the first world only.
    assert!(w1[1].1 > w2[1].1 + 0.3, "{out}");
}

#[test]
fn contradicting_evidence_and_size_limit_are_errors() {
    let db = tmp("bad.db");
    std::fs::write(&db, "penguin(Opus)\n!bird(Opus)\n").unwrap();
    let (ok, _, err) = mlnc(&[
        "infer",
        "-i",
        &examples("tweety/mlns/tweety-kreator.mln"),
        "-e",
        db.to_str().unwrap(),
        "-q",
        "flies",
    ]);
    assert!(!ok);
    assert!(
        err.contains("contradicts hard formula") && err.contains("!bird(Opus)"),
        "{err}"
    );

    let (ok, _, err) = mlnc(&[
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
    assert!(!ok);
    assert!(err.contains("about 14 ground formulas"), "{err}");
}

#[test]
fn rewrite_leaves_other_commands_alone() {
    let (ok, _, err) = mlnc(&["infer", "--help"]);
    assert!(ok, "{err}");
}

#[test]
fn query_file() {
    let q = tmp("queries.txt");
    std::fs::write(&q, "// the atoms we want\nCancer(Ivan)\nSmokes(John)\n\n").unwrap();
    let (ok, out, err) = mlnc(&[
        "infer",
        "-i",
        &examples(SMOKERS),
        "-e",
        &examples(SMOKERS_DB),
        "-f",
        q.to_str().unwrap(),
        "--exact",
    ]);
    assert!(ok, "{err}");
    let rows = parse_result(&out);
    assert_eq!(
        rows.iter().map(|r| r.0.as_str()).collect::<Vec<_>>(),
        ["Cancer(Ivan)", "Smokes(John)"]
    );
}

#[test]
fn the_result_never_overwrites_an_input() {
    let (model, db) = (tmp("guard.mln"), tmp("guard.db"));
    std::fs::copy(examples(SMOKERS), &model).unwrap();
    std::fs::copy(examples(SMOKERS_DB), &db).unwrap();
    let before = std::fs::read(&db).unwrap();
    let (m, d) = (model.to_str().unwrap(), db.to_str().unwrap());
    for (target, what) in [(d, "the evidence file"), (m, "the model")] {
        let (ok, _, err) = mlnc(&["infer", "-i", m, "-e", d, "-q", "Cancer", "-r", target]);
        assert!(!ok);
        assert!(err.contains(&format!("-r {target} is {what}")), "{err}");
    }
    assert_eq!(std::fs::read(&db).unwrap(), before);
}

#[test]
fn max_seconds_bounds_a_long_run() {
    let out = tmp("timed.result");
    let o = out.to_str().unwrap();
    let (m, d) = (examples(SMOKERS), examples(SMOKERS_DB));
    // Alchemy's spelling, a run planned for far longer than the limit.
    let (ok, _, err) = mlnc(&[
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
    assert!(ok, "{err}");
    assert!(err.contains("--max-seconds limit"), "{err}");
    let got = parse_result(&std::fs::read_to_string(&out).unwrap());
    assert!(!got.is_empty() && got.iter().all(|(_, p)| (0.0..=1.0).contains(p)));
    let (ok, _, err) = mlnc(&[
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
        !ok && err.contains("not a positive number of seconds"),
        "{err}"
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
    let (ok, first, err) = mlnc(&args);
    assert!(ok, "{err}");
    let (_, second, _) = mlnc(&args);
    assert_eq!(first, second);
    let got = parse_result(&first);
    assert!(!got.is_empty() && got.iter().all(|(_, p)| (0.0..=1.0).contains(p)));
}
