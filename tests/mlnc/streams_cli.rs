//! Every subcommand, with its standard output or standard error full (`/dev/full`) or closed:
//! whatever a normal run writes to a stream, losing it is an error (a non-zero status), never a
//! panic (status 101) and never success; a stream the run does not use does not matter.

use crate::common;

use common::TempDir;
use std::os::unix::process::CommandExt;
use std::process::{Command, Stdio};

/// How the stream under test is broken.
#[derive(Clone, Copy, Debug)]
enum Broken {
    Full,
    Closed,
}

/// `mlnc ARGS` with `fd` (1 or 2) broken; the other stream is discarded. The exit status.
fn status_with(args: &[String], fd: i32, how: Broken) -> Option<i32> {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_mlnc"));
    cmd.args(args).stdin(Stdio::null());
    let target = match how {
        Broken::Full => Stdio::from(
            std::fs::OpenOptions::new()
                .write(true)
                .open("/dev/full")
                .unwrap(),
        ),
        Broken::Closed => Stdio::null(),
    };
    if fd == 1 {
        cmd.stdout(target).stderr(Stdio::null());
    } else {
        cmd.stdout(Stdio::null()).stderr(target);
    }
    if let Broken::Closed = how {
        // SAFETY: `close` is async-signal-safe, and the child owns its descriptors.
        unsafe {
            cmd.pre_exec(move || {
                libc::close(fd);
                Ok(())
            });
        }
    }
    cmd.status().unwrap().code()
}

#[test]
fn a_full_or_closed_stream_that_a_command_writes_to_is_an_error() {
    if !std::path::Path::new("/dev/full").exists() {
        return;
    }
    let dir = TempDir::new("streams");
    let p = |name: &str, text: &str| dir.write(name, text).display().to_string();
    let m = p("m.mln", "t = {A, B}\nP(t)\nQ(t)\n1 P(x) => Q(x)\n");
    let bad = p("bad.mln", "t = {A, B}\nP(t)\n1 P(x\n");
    let t = p("t.db", "P(A)\nQ(A)\n");
    let decls = p(
        "decls.mln",
        "class = {Cup, Plate}\nobject(cluster, class!)\nflat(cluster)\n",
    );
    let train = p(
        "train.db",
        "object(C1, Cup)\nobject(C2, Plate)\nflat(C2)\n---\nobject(C1, Plate)\nflat(C1)\n",
    );
    let out = |name: &str| dir.path(name).display().to_string();
    let capture = common::capture("milk.pcd").display().to_string();
    let cases: Vec<Vec<String>> = [
        vec!["--help"],
        vec!["--version"],
        vec!["help", "infer"],
        vec!["infer", "--help"],
        vec!["infer", "-i", &m],
        vec!["check", &m, &t],
        vec!["check", &bad],
        vec!["infer", "-i", &m, "-e", &t, "-q", "Q"],
        vec!["infer", "-i", &m, "-e", &t, "-q", "Q", "-r", &out("r.txt")],
        vec!["learnwts", "-i", &m, "-t", &t, "-o", &out("w.mln")],
        vec![
            "learnstruct",
            "-i",
            &decls,
            "-t",
            &train,
            "-o",
            &out("s.mln"),
            "-ne",
            "object",
            "-beamSize",
            "2",
        ],
        vec!["eval", "-i", &m, "-t", &t, "-q", "P"],
        vec!["perceive", &capture],
        vec!["perceive", &capture, "-o", &out("p.db")],
        vec!["perceive", "--declarations"],
    ]
    .into_iter()
    .map(|a| a.into_iter().map(String::from).collect())
    .collect();
    for args in &cases {
        let normal = common::mlnc(args);
        assert_ne!(normal.code, Some(101), "{args:?}: {normal}");
        for (fd, wrote) in [
            (1, !normal.stdout.is_empty()),
            (2, !normal.stderr.is_empty()),
        ] {
            for how in [Broken::Full, Broken::Closed] {
                let code = status_with(args, fd, how);
                let what = format!("{args:?} with fd {fd} {how:?} (normally {:?})", normal.code);
                assert!(code.is_some() && code != Some(101), "{what}: {code:?}");
                if wrote {
                    assert_ne!(code, Some(0), "{what}: lost output, yet success");
                } else {
                    assert_eq!(code, normal.code, "{what}");
                }
            }
        }
    }
}
