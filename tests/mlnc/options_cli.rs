//! Numeric options that cannot mean anything (`nan`, infinities, zero counts, a million
//! chains) are refused as typed; `--cw` on a query predicate is refused; a summary lost to a
//! full standard error is not an exit 0.

use crate::common;

use common::{TempDir, assert_error, mlnc};
use std::process::{Command, Stdio};

fn model(dir: &TempDir) -> String {
    dir.write("m.mln", "t = {A, B}\nP(t)\nQ(t)\n1.0 P(x) => Q(x)\n")
        .display()
        .to_string()
}

#[test]
fn infer_refuses_meaningless_numbers_as_typed() {
    let dir = TempDir::new("options-infer");
    let m = model(&dir);
    let cases: &[(&[&str], &str)] = &[
        (
            &["-maxSteps", "0"],
            "invalid value '0' for '-maxSteps (--samples",
        ),
        (&["--samples", "0"], "invalid value '0' for '--samples"),
        (&["-numChains", "0"], "invalid value '0' for '-numChains"),
        (&["-numChains", "1000000"], "more than 1024"),
        (&["-m", "-tries", "0"], "invalid value '0' for '-tries"),
        (
            &["-m", "-mwsMaxSteps", "0"],
            "invalid value '0' for '-mwsMaxSteps",
        ),
        (&["-m", "--noise", "nan"], "'nan' for '--noise"),
        (&["-m", "--noise", "1.5"], "not a probability"),
        (&["-m", "-targetWt", "nan"], "'nan' for '-targetWt"),
        (&["-m", "-targetWt", "inf"], "`inf` is not a finite number"),
        (&["--convergence", "nan"], "'nan' for '--convergence"),
        (
            &["--convergence", "0.9"],
            "Gelman-Rubin statistic is at least 1",
        ),
        (&["-saRatio", "nan"], "'nan' for '-saRatio"),
        (&["-saRatio", "150"], "not a percentage"),
        (&["-saTemperature", "inf"], "'inf' for '-saTemperature"),
        (&["-saTemperature", "0"], "not above 0"),
    ];
    for (extra, start) in cases {
        let mut args = vec!["infer", "-i", &m, "-q", "Q"];
        args.extend_from_slice(extra);
        let r = mlnc(&args);
        assert!(!r.ok() && r.stderr.starts_with("error: "), "{extra:?}: {r}");
        assert!(
            r.stderr.contains(start),
            "{extra:?}: expected `{start}`:\n{r}"
        );
        assert!(!r.stderr.contains("NaN"), "the value as typed: {r}");
    }
    // The limits themselves are accepted.
    let r = mlnc([
        "infer",
        "-i",
        &m,
        "-q",
        "Q",
        "-maxSteps",
        "1",
        "-numChains",
        "1",
    ]);
    assert!(r.ok(), "{r}");
    assert_eq!(r.stdout.lines().count(), 2, "{r}");
}

#[test]
fn learnwts_refuses_a_prior_that_is_not_a_number() {
    let dir = TempDir::new("options-learn");
    let m = model(&dir);
    let t = dir.write("t.db", "P(A)\nQ(A)\n").display().to_string();
    let out = dir.path("out.mln").display().to_string();
    for (flag, v) in [
        ("-priorMean", "nan"),
        ("-priorMean", "inf"),
        // Negative infinities and NaNs after a single-dash flag are values, judged as such.
        ("-priorMean", "-inf"),
        ("-priorMean", "-NaN"),
        ("-priorStdDev", "-infinity"),
        ("--prior-mean=-inf", ""),
        ("-priorStdDev", "nan"),
        ("-priorStdDev", "0"),
    ] {
        let mut args = vec!["learnwts", "-i", &m, "-o", &out, "-t", &t, flag];
        if v.is_empty() {
            let r = mlnc(&args);
            assert_error(&r, "invalid value '-inf' for '--prior-mean");
            continue;
        }
        args.push(v);
        let r = mlnc(&args);
        assert_error(&r, &format!("invalid value '{v}' for '{flag} ("));
    }
    assert!(!std::path::Path::new(&out).exists());
}

#[test]
fn a_query_predicate_in_cw_is_refused() {
    let dir = TempDir::new("options-cw");
    let m = model(&dir);
    let r = mlnc(["infer", "-i", &m, "-q", "P,Q(A)", "--cw", "Q"]);
    assert_error(
        &r,
        "--cw names the query predicate `Q`: query atoms are always open world",
    );
    let r = mlnc(["infer", "-i", &m, "-q", "Q", "-cw", "P", "-ow", "P"]);
    assert_error(&r, "`P` is in both --cw and --ow");
    let r = mlnc(["infer", "-i", &m, "-q", "Q", "-cw", "P"]);
    assert!(r.ok(), "{r}");
}

/// `mlnc ARGS` with standard error going to /dev/full: the exit status.
fn status_with_full_stderr(args: &[&str]) -> Option<i32> {
    let full = std::fs::OpenOptions::new().write(true).open("/dev/full");
    let Ok(full) = full else { return Some(1) };
    Command::new(env!("CARGO_BIN_EXE_mlnc"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(full)
        .status()
        .unwrap()
        .code()
}

#[test]
fn a_summary_lost_to_a_full_stderr_is_not_success() {
    let dir = TempDir::new("options-full");
    let m = model(&dir);
    let t = dir.write("t.db", "P(A)\nQ(A)\n").display().to_string();
    let out = dir.path("out.mln").display().to_string();
    let result = dir.path("r.txt").display().to_string();
    let learn = ["learnwts", "-i", &m, "-o", &out, "-t", &t];
    assert!(mlnc(learn).ok());
    assert_eq!(status_with_full_stderr(&learn), Some(1));
    // The output itself was written before the summary was lost.
    assert!(
        std::fs::read_to_string(&out)
            .unwrap()
            .contains("P(x) => Q(x)")
    );
    let infer = ["infer", "-i", &m, "-q", "Q", "-r", &result];
    assert_eq!(status_with_full_stderr(&infer), Some(1));
}

#[test]
fn exact_on_a_large_network_says_how_large() {
    let dir = TempDir::new("options-exact");
    let model = |n: usize| {
        let consts: Vec<String> = (0..n).map(|k| format!("C{k}")).collect();
        let text = format!("t = {{{}}}\nP(t)\n1.0 P(x)\n", consts.join(", "));
        dir.write(&format!("m{n}.mln"), text).display().to_string()
    };
    let m = model(2000);
    let r = mlnc(["infer", "-i", &m, "-q", "P", "--exact"]);
    assert_error(
        &r,
        "exact inference needs about 2^2000 (more than 2^64) states for 2000 unknown atoms",
    );
    assert!(!r.stderr.contains("18446744073709551615"), "{r}");
    let m = model(30);
    let r = mlnc(["infer", "-i", &m, "-q", "P", "--exact"]);
    assert_error(
        &r,
        "exact inference needs 1073741824 states for 30 unknown atoms",
    );
}
