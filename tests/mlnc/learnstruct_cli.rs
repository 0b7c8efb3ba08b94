//! `mlnc learnstruct`: a focused run writes a model that parses back, byte for byte the same
//! on a second run; inputs are never overwritten; errors name the file.

use crate::common;

use common::{TempDir, assert_error, mlnc};

const DECLS: &str = "class = {Cup, Plate}\nshp = {Cylinder, Disc}\n\
                     object(cluster, class!)\nshape(cluster, shp)\nflat(cluster)\n";

/// Worlds where the shape almost always gives the class away.
fn scenes(n: usize) -> String {
    let mut out = String::new();
    for s in 0..n {
        if s > 0 {
            out.push_str("---\n");
        }
        for c in 0..3 {
            let cup = (s + c) % 2 == 0;
            let noisy = (s * 3 + c) % 7 == 0;
            let shape = if cup != noisy { "Cylinder" } else { "Disc" };
            let class = if cup { "Cup" } else { "Plate" };
            out.push_str(&format!("object(C{c}, {class})\nshape(C{c}, {shape})\n"));
            if !cup && (s + c) % 3 != 0 {
                out.push_str(&format!("flat(C{c})\n"));
            }
        }
    }
    out
}

#[test]
fn learns_a_model_that_parses_and_is_the_same_twice() {
    let dir = TempDir::new("learnstruct");
    let decls = dir.write("decls.mln", DECLS);
    let train = dir.write("train.db", scenes(12));
    let out = [dir.path("a.mln"), dir.path("b.mln")];
    for o in &out {
        let r = mlnc([
            "learnstruct".as_ref(),
            "-i".as_ref(),
            decls.as_os_str(),
            "-o".as_ref(),
            o.as_os_str(),
            "-t".as_ref(),
            train.as_os_str(),
            "-ne".as_ref(),
            "object".as_ref(),
            "-beamSize".as_ref(),
            "3".as_ref(),
            "--verbose".as_ref(),
        ]);
        assert!(r.ok(), "{r}");
        assert!(r.stderr.contains("added `"), "{r}");
    }
    let a = std::fs::read_to_string(&out[0]).unwrap();
    assert_eq!(a, std::fs::read_to_string(&out[1]).unwrap());
    let m = mln_syntax::parse_model(&a, "a.mln", &Default::default()).unwrap();
    assert!(
        a.lines()
            .any(|l| l.contains("shape(") && l.contains("object(")),
        "{a}"
    );
    assert!(m.predicate_id("flat").is_some());
}

#[test]
fn refuses_to_overwrite_an_input_and_names_broken_files() {
    let dir = TempDir::new("learnstruct-errors");
    let decls = dir.write("decls.mln", DECLS);
    let train = dir.write("train.db", scenes(4));
    let base = |o: &std::path::Path, t: &std::path::Path| {
        vec![
            "learnstruct".into(),
            "-i".into(),
            decls.clone().into_os_string(),
            "-o".into(),
            o.as_os_str().to_owned(),
            "-t".into(),
            t.as_os_str().to_owned(),
            "-ne".into(),
            "object".into(),
        ]
    };
    let r = mlnc(base(&train, &train));
    assert_error(&r, "-o ");
    assert!(r.stderr.contains("never overwritten"), "{r}");
    let broken = dir.write("broken.db", "object(C0, Cup)\nshape(C0, Cylinder\n");
    let r = mlnc(base(&dir.path("out.mln"), &broken));
    assert_error(&r, "");
    assert!(r.stderr.contains("broken.db"), "{r}");
    let mut busl: Vec<std::ffi::OsString> = base(&dir.path("out.mln"), &train);
    busl.extend(["--method".into(), "busl".into()]);
    let r = mlnc(busl);
    assert_error(&r, "--method busl");
    assert!(!dir.path("out.mln").exists());
}

#[test]
fn unlinked_learns_no_clause_of_two_query_atoms_and_needs_the_query() {
    let dir = TempDir::new("learnstruct-unlinked");
    let decls = dir.write("decls.mln", DECLS);
    let train = dir.write("train.db", scenes(12));
    let out = dir.path("out.mln");
    let args = |query: bool, unlinked: bool| {
        let mut a: Vec<std::ffi::OsString> = vec![
            "learnstruct".into(),
            "-i".into(),
            decls.clone().into_os_string(),
            "-o".into(),
            out.clone().into_os_string(),
            "-t".into(),
            train.clone().into_os_string(),
        ];
        if unlinked {
            a.push("--unlinked".into());
        }
        if query {
            a.extend(["-ne".into(), "object".into()]);
        }
        a
    };
    let r = mlnc(args(false, true));
    assert_error(&r, "--unlinked needs the query predicates (-ne)");
    assert!(!out.exists());
    let linked = |learned: &str| learned.lines().any(|l| l.matches("object(").count() > 1);
    // The control: on these scenes (neighbouring clusters alternate classes) the linked
    // search does learn a clause of two query atoms.
    let r = mlnc(args(true, false));
    assert!(r.ok(), "{r}");
    let learned = std::fs::read_to_string(&out).unwrap();
    assert!(linked(&learned), "{learned}");
    let r = mlnc(args(true, true));
    assert!(r.ok(), "{r}");
    let learned = std::fs::read_to_string(&out).unwrap();
    assert!(learned.contains("object("), "{learned}");
    assert!(!linked(&learned), "a linked clause:\n{learned}");
}
