//! `mlnc check`: a summary on success, located errors and exit status 1 on failure.

use std::process::Command;

const EXAMPLES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data/mln-examples");

fn mlnc(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_mlnc"))
        .args(args)
        .output()
        .expect("mlnc runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn check_prints_a_summary_of_model_and_evidence() {
    let model = format!("{EXAMPLES}/vegetarians/mlns/vegetarian-motivation.mln");
    let db = format!("{EXAMPLES}/vegetarians/dbs/learning.db");
    let (ok, stdout, stderr) = mlnc(&["check", &model, &db]);
    assert!(ok, "{stderr}");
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
        assert!(stdout.contains(expected), "{expected:?} not in:\n{stdout}");
    }
}

#[test]
fn check_reports_located_errors_and_fails() {
    let dir = std::env::temp_dir().join(format!("mlnc-check-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let model = dir.join("bad.mln");
    std::fs::write(&model, "P(t)\n1 P(x) ^ Q(x)\n1 P(x, y)\n").unwrap();
    let (ok, stdout, stderr) = mlnc(&["check", model.to_str().unwrap()]);
    assert!(!ok);
    assert!(stdout.is_empty(), "{stdout}");
    assert!(
        stderr.contains("bad.mln:2:10: undeclared predicate `Q`"),
        "{stderr}"
    );
    assert!(
        stderr.contains("bad.mln:3:3: `P` takes 1 argument(s), found 2"),
        "{stderr}"
    );
    assert!(
        stderr.contains("2 | 1 P(x) ^ Q(x)\n  |          ^"),
        "{stderr}"
    );

    let good = dir.join("good.mln");
    std::fs::write(&good, "person = {Anna}\nP(person)\n1 P(x)\n").unwrap();
    let db = dir.join("bad.db");
    std::fs::write(&db, "P(Anna)\n---\nP(Bob)\n").unwrap();
    let (ok, _, stderr) = mlnc(&["check", good.to_str().unwrap(), db.to_str().unwrap()]);
    assert!(!ok);
    assert!(
        stderr.contains("bad.db:3:3: constant `Bob` is not in the closed domain"),
        "{stderr}"
    );
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn check_refuses_unsupported_constructs_by_name() {
    let model = format!("{EXAMPLES}/taxonomies/mlns/senses_and_roles.mln");
    let (ok, _, stderr) = mlnc(&["check", &model]);
    assert!(!ok);
    assert!(
        stderr.contains("senses_and_roles.mln:2:1: unsupported construct `#fuzzy`"),
        "{stderr}"
    );
}

#[test]
fn check_accepts_a_dialect_override() {
    let model = format!("{EXAMPLES}/smokers/mlns/smoking.mln");
    // Forced pracmln, the lower-case `x` are constants: still a valid model.
    let (ok, stdout, stderr) = mlnc(&["check", "--dialect", "pracmln", &model]);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("pracmln syntax"), "{stdout}");
    assert!(stdout.contains("person (open): 2 constant(s)"), "{stdout}");
}
