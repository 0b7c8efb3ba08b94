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
