//! Hostile inputs that used to pass silently or point nowhere: each is refused or warned
//! about with the place it comes from.

use crate::common;

use common::{TempDir, assert_error, mlnc};

#[test]
fn check_warns_about_quantifiers_that_would_pass_the_grounding_limit() {
    let dir = TempDir::new("hostile-exist");
    let consts: Vec<String> = (0..1000).map(|i| format!("C{i}")).collect();
    let m = dir.write(
        "m.mln",
        format!(
            "d = {{{}}}\ns(d)\nr(d,d)\n1.0 s(a) => EXIST b,c,e r(a,b) ^ r(b,c) ^ r(c,e)\n\
             1.0 s(a) => EXIST b r(a,b)\n",
            consts.join(",")
        ),
    );
    let m = m.display().to_string();
    let r = mlnc(["check", &m]);
    assert!(r.ok(), "{r}");
    common::assert_warning(
        &r,
        &format!(
            "{m}:4:1: formula #0: expanding EXIST b,c,e over the domains gives 3000000001 ground atom(s) per grounding"
        ),
    );
    // The small one (1,000 x 1,001) is fine: one warning only.
    assert_eq!(r.stderr.matches("warning:").count(), 1, "{r}");
    // An open domain counts the evidence's constants.
    let open = dir.write(
        "open.mln",
        "S(t)\nR(t)\n1 S(y) => FORALL a,b,c,d,e,f R(a) v R(b) v R(c) v R(d) v R(e) v R(f)\n",
    );
    let names: Vec<String> = (0..30).map(|i| format!("R(K{i})\n")).collect();
    let db = dir.write("e.db", names.concat());
    let r = mlnc(["check".as_ref(), open.as_os_str(), db.as_os_str()]);
    assert!(r.ok(), "{r}");
    assert!(
        r.stderr.contains("warning: ")
            && r.stderr
                .contains("open.mln:3:1: formula #0: expanding FORALL a,b,c,d,e,f"),
        "{r}"
    );
    assert!(mlnc(["check".as_ref(), open.as_os_str()]).stderr.is_empty());
}

#[test]
fn a_contradiction_across_evidence_files_is_located_in_its_file() {
    let dir = TempDir::new("hostile-merge");
    let m = dir
        .write("m.mln", "t = {A, B}\nP(t)\nQ(t)\nP(x) => Q(x).\n")
        .display()
        .to_string();
    let e1 = dir.write("ev1.db", "P(A)\n").display().to_string();
    let e2 = dir.write("ev2.db", "Q(B)\n\n!P(A)\n").display().to_string();
    let r = mlnc(["infer", "-i", &m, "-e", &format!("{e1},{e2}"), "-q", "Q"]);
    assert_error(
        &r,
        &format!("{e2}:3:1: this atom is given both true and false in this world"),
    );
    assert!(r.stderr.contains("3 | !P(A)"), "{r}");
    let r = mlnc(["check", &m, &e1, &e2]);
    assert_eq!(r.code, Some(1), "{r}");
    assert!(
        r.stderr.contains(&format!(
            "error: {e2}:3:1: this atom is given both true and false"
        )),
        "{r}"
    );
    // Each file alone is fine, and files of several worlds are not merged.
    assert!(mlnc(["check", &m, &e1]).ok());
    let worlds = dir
        .write("w.db", "P(A)\n---\n!P(A)\n")
        .display()
        .to_string();
    let r = mlnc(["check", &m, &worlds, &e2]);
    assert!(r.ok(), "{r}");
}

#[test]
fn a_block_the_evidence_makes_all_false_is_an_error_under_any_world() {
    let dir = TempDir::new("hostile-block");
    let m = dir
        .write(
            "m.mln",
            "t = {A, B}\nc = {X, Y}\nIs(t, c!)\nR(t)\n1.0 Is(x, X) => R(x)\n",
        )
        .display()
        .to_string();
    let e = dir
        .write("e.db", "Is(A, X)\n!Is(B, X)\n!Is(B, Y)\n")
        .display()
        .to_string();
    for world in [&["--ow", "Is"][..], &[][..], &["--cw", "Is"][..]] {
        let mut args = vec!["infer", "-i", &m, "-e", &e, "-q", "R"];
        args.extend_from_slice(world);
        let r = mlnc(&args);
        assert_error(
            &r,
            "the evidence gives every value of `Is(B, ?)` false, but `!` requires exactly one to be true",
        );
    }
    // One value left open is fine: it must be the true one.
    let e = dir
        .write("ok.db", "Is(A, X)\n!Is(B, X)\n")
        .display()
        .to_string();
    let r = mlnc(["infer", "-i", &m, "-e", &e, "-q", "R", "--ow", "Is"]);
    assert!(r.ok(), "{r}");
}

#[test]
fn unsatisfiable_hard_formulas_are_named() {
    let dir = TempDir::new("hostile-unsat");
    let m = dir
        .write(
            "m.mln",
            "t = {A, B}\nP(t)\nQ(t)\nP(x) => Q(x).\nP(x).\n!Q(A).\n",
        )
        .display()
        .to_string();
    for method in ["--mcsat", "--gibbs", "--map"] {
        let r = mlnc(["infer", "-i", &m, "-q", "P,Q", method]);
        assert_error(
            &r,
            "found no state satisfying the hard formulas (1 ground formula(s) still violated after ",
        );
        // Whichever of the three the search leaves violated, it is named with its place.
        assert!(
            ["`P(x) => Q(x). (at ", "`P(x). (at ", "`!Q(A). (at ",]
                .iter()
                .any(|t| r.stderr.contains(t)),
            "{r}"
        );
        assert!(
            r.stderr.contains(&format!("{m}:")) && r.stderr.contains("1 grounding(s), e.g. over "),
            "{r}"
        );
    }
}

/// A small classifier: two shapes decide two objects, in six scenes of two items.
fn classifier(dir: &TempDir) -> (String, String) {
    let m = dir
        .write(
            "c.mln",
            "object = {Cup, Plate}\nshape = {Cyl, Flat}\nobject(item, object!)\n\
             shape(item, shape!)\n1.0 shape(x, +s) ^ object(x, +o)\n",
        )
        .display()
        .to_string();
    std::fs::create_dir_all(dir.path("scenes")).unwrap();
    for i in 0..6 {
        dir.write(
            &format!("scenes/s{i}.db"),
            format!(
                "shape(I{i}, Cyl)\nobject(I{i}, Cup)\nshape(J{i}, Flat)\nobject(J{i}, Plate)\n"
            ),
        );
    }
    (m, dir.path("scenes").display().to_string())
}

#[test]
fn learners_name_their_grounding_limit_by_an_option_they_have() {
    let dir = TempDir::new("hostile-learn-limit");
    let (m, scenes) = classifier(&dir);
    let train = format!("{scenes}/s0.db");
    let out = dir.path("o.mln").display().to_string();
    // learnstruct and eval said "raise it with --max-ground-clauses" without having it.
    let r = mlnc([
        "learnstruct",
        "-i",
        &m,
        "-o",
        &out,
        "-t",
        &train,
        "--ne",
        "object",
        "--max-ground-clauses",
        "3",
    ]);
    assert_error(&r, "");
    assert!(
        r.stderr
            .contains("more than the limit of 3; raise it with --max-ground-clauses"),
        "{r}"
    );
    let r = mlnc([
        "learnstruct",
        "-i",
        &m,
        "-o",
        &out,
        "-t",
        &train,
        "--ne",
        "object",
        "--max-ground-clauses",
        "1000",
    ]);
    assert!(r.ok(), "{r}");
    let r = mlnc([
        "eval",
        "-i",
        &m,
        "-t",
        &scenes,
        "-q",
        "object",
        "--folds",
        "3",
        "--max-ground-clauses",
        "3",
    ]);
    assert!(
        !r.ok()
            && r.stderr
                .contains("more than the limit of 3; raise it with --max-ground-clauses"),
        "{r}"
    );
}

#[test]
fn meaningless_names_and_queries_are_refused() {
    let dir = TempDir::new("hostile-names");
    let (m, scenes) = classifier(&dir);
    let train = format!("{scenes}/s0.db");
    let out = dir.path("o.mln").display().to_string();
    // A misspelt -ne of generative learning was ignored without a word.
    let r = mlnc([
        "learnwts", "-i", &m, "-o", &out, "-t", &train, "--ne", "objcet",
    ]);
    assert_error(&r, "unknown query predicate `objcet`");
    assert!(!dir.path("o.mln").exists());
    // An empty query inferred nothing and reported success.
    for q in [&["-q", ""][..], &["-q", " , "][..]] {
        let mut args = vec!["infer", "-i", &m, "-e", &train];
        args.extend_from_slice(q);
        let r = mlnc(&args);
        assert_error(&r, "no query atoms: -q and -f name none");
    }
    let qf = dir
        .write("q.txt", "// nothing but comments\n\n")
        .display()
        .to_string();
    let r = mlnc(["infer", "-i", &m, "-e", &train, "-f", &qf]);
    assert_error(&r, "no query atoms");
}

#[test]
fn learner_numbers_that_mean_nothing_are_refused_as_typed() {
    let dir = TempDir::new("hostile-learn-numbers");
    let (m, scenes) = classifier(&dir);
    let train = format!("{scenes}/s0.db");
    let out = dir.path("o.mln").display().to_string();
    let base = [
        "learnstruct",
        "-i",
        &m,
        "-o",
        &out,
        "-t",
        &train,
        "--ne",
        "object",
    ];
    for (flag, value, why) in [
        ("--prior-mean", "nan", "is not a finite number"),
        ("-priorMean", "inf", "is not a finite number"),
        ("--prior-stdev", "0", "is not above 0"),
        ("--penalty", "inf", "is not a finite number"),
        ("--min-weight", "-1", "is below 0"),
        ("--min-gain", "nan", "is not a finite number"),
        ("--refine-margin", "inf", "is not a finite number"),
        ("--beam", "0", "at least 1"),
        ("--max-vars", "0", "at least 1"),
        ("--max-iter", "0", "at least 1"),
        ("--candidate-iter", "0", "at least 1"),
        ("-bestGainUnchangedLimit", "0", "at least 1"),
        ("--time-limit", "1e30", "is longer than any run"),
        (
            "--time-limit",
            "99999999999999999999999",
            "is longer than any run",
        ),
    ] {
        let mut args = base.to_vec();
        args.extend([flag, value]);
        let r = mlnc(&args);
        assert_eq!(r.code, Some(2), "{flag} {value}: {r}");
        assert!(
            r.stderr
                .contains(&format!("invalid value '{value}' for '{flag}"))
                && r.stderr.contains(why),
            "{flag} {value}: {r}"
        );
    }
    let r = mlnc([
        "learnwts", "-i", &m, "-o", &out, "-t", &train, "-maxIter", "0",
    ]);
    assert!(r.stderr.contains("invalid value '0' for '-maxIter"), "{r}");
    for (flag, value) in [
        ("--min-gain", "inf"),
        ("--penalty", "nan"),
        ("--max-vars", "0"),
    ] {
        let r = mlnc([
            "eval",
            "-i",
            &m,
            "-t",
            &scenes,
            "-q",
            "object",
            "--learn",
            "structure",
            flag,
            value,
        ]);
        assert!(
            r.code == Some(2)
                && r.stderr
                    .contains(&format!("invalid value '{value}' for '{flag}")),
            "{flag} {value}: {r}"
        );
    }
    assert!(!dir.path("o.mln").exists());
}
