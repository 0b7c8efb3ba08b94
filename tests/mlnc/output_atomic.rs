//! Every file `mlnc` writes is replaced whole: a writer killed mid-write leaves the old file,
//! two writers leave one complete result, and a failure after one output was written says so.

use crate::common;

use common::{TempDir, capture, mlnc};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A model of `n` independent atoms `P(Ck)`, each with probability sigmoid(1).
fn write_model(dir: &TempDir, n: usize) -> std::path::PathBuf {
    let consts: Vec<String> = (0..n).map(|k| format!("C{k}")).collect();
    dir.write(
        "m.mln",
        format!("t = {{{}}}\nP(t)\n1.0 P(x)\n", consts.join(", ")),
    )
}

fn infer_args<'a>(model: &'a Path, result: &'a Path) -> Vec<&'a std::ffi::OsStr> {
    vec![
        "infer".as_ref(),
        "-i".as_ref(),
        model.as_os_str(),
        "-r".as_ref(),
        result.as_os_str(),
        "-q".as_ref(),
        "P".as_ref(),
        "--gibbs".as_ref(),
        "--samples".as_ref(),
        "20".as_ref(),
    ]
}

/// The temporary files `write_atomic` made beside `result`.
fn temporaries(result: &Path) -> Vec<std::path::PathBuf> {
    let name = result.file_name().unwrap().to_string_lossy().into_owned();
    std::fs::read_dir(result.parent().unwrap())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            let f = p.file_name().unwrap().to_string_lossy();
            f.starts_with(&format!(".{name}.mlnc-")) && f.ends_with(".tmp")
        })
        .collect()
}

/// A complete result of `write_model(_, n)`: `n` lines `P(Ck) 0.dddd`.
fn is_complete(text: &str, n: usize) -> bool {
    let line = |l: &str| {
        l.split_once(' ').is_some_and(|(a, p)| {
            a.starts_with("P(C") && a.ends_with(')') && p.len() == 6 && p.parse::<f64>().is_ok()
        })
    };
    text.ends_with('\n') && text.lines().count() == n && text.lines().all(line)
}

#[test]
fn a_writer_killed_mid_write_leaves_the_old_result() {
    let dir = TempDir::new("atomic-kill");
    let n = 2000;
    let model = write_model(&dir, n);
    let result = dir.write("out.result", "P(C0) 0.5000\n");
    // The hook stops the writer after half of the temporary file is on disk; it is killed
    // there, as a kill -9 or a power cut would.
    let mut child = Command::new(env!("CARGO_BIN_EXE_mlnc"))
        .args(infer_args(&model, &result))
        .env("MLNC_TEST_STALL_WRITE", "60")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    let half_written = loop {
        let tmp = temporaries(&result);
        if let Some(t) = tmp.first() {
            if std::fs::metadata(t).is_ok_and(|m| m.len() > 0) {
                break t.clone();
            }
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no temporary file appeared"
        );
        std::thread::sleep(Duration::from_millis(5));
    };
    child.kill().unwrap();
    child.wait().unwrap();
    let partial = std::fs::read_to_string(&half_written).unwrap();
    assert!(
        !partial.is_empty() && !is_complete(&partial, n),
        "killed halfway"
    );
    assert_eq!(
        std::fs::read_to_string(&result).unwrap(),
        "P(C0) 0.5000\n",
        "the old result is intact"
    );
    // The next run replaces it whole, the stray temporary file notwithstanding.
    let r = mlnc(infer_args(&model, &result));
    assert!(r.ok(), "{r}");
    assert!(is_complete(&std::fs::read_to_string(&result).unwrap(), n));
}

#[test]
fn kills_at_any_moment_leave_the_old_or_the_new_result() {
    let dir = TempDir::new("atomic-kill-any");
    let n = 20_000;
    let model = write_model(&dir, n);
    let result = dir.path("out.result");
    let old = "P(C0) 0.5000\n";
    // One full run gives the span over which to spread the kills.
    let t = Instant::now();
    assert!(mlnc(infer_args(&model, &result)).ok());
    let span = t.elapsed();
    let new = std::fs::read_to_string(&result).unwrap();
    assert!(is_complete(&new, n));
    for k in 0..8u32 {
        std::fs::write(&result, old).unwrap();
        let mut child = Command::new(env!("CARGO_BIN_EXE_mlnc"))
            .args(infer_args(&model, &result))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(span * (k + 4) / 12);
        let _ = child.kill();
        child.wait().unwrap();
        let text = std::fs::read_to_string(&result).unwrap();
        assert!(
            text == old || text == new,
            "kill {k}: a mixture of {} bytes",
            text.len()
        );
    }
}

#[test]
fn two_writers_of_one_result_leave_one_of_them_whole() {
    let dir = TempDir::new("atomic-two");
    let model = write_model(&dir, 5000);
    let result = dir.path("out.result");
    let mut runs = Vec::new();
    for q in ["P", "P(C1)"] {
        let mut args = infer_args(&model, &result);
        args[6] = q.as_ref();
        runs.push(
            Command::new(env!("CARGO_BIN_EXE_mlnc"))
                .args(args)
                .stderr(Stdio::null())
                .spawn()
                .unwrap(),
        );
    }
    for mut c in runs {
        assert!(c.wait().unwrap().success());
    }
    let text = std::fs::read_to_string(&result).unwrap();
    assert!(
        is_complete(&text, 5000) || (is_complete(&text, 1) && text.starts_with("P(C1) ")),
        "a mixture: {} lines",
        text.lines().count()
    );
    assert!(temporaries(&result).is_empty());
}

#[test]
fn learnwts_replaces_its_output_whole() {
    let dir = TempDir::new("atomic-learn");
    let model = dir.write("m.mln", "t = {A, B}\nP(t)\n0 P(x)\n");
    let train = dir.write("t.db", "P(A)\n");
    let out = dir.write("out.mln", "old\n");
    let r = mlnc([
        "learnwts".as_ref(),
        "-i".as_ref(),
        model.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
        "-t".as_ref(),
        train.as_os_str(),
    ]);
    assert!(r.ok(), "{r}");
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("P(x)") && !text.contains("old"), "{text}");
    assert!(temporaries(&out).is_empty());
}

#[test]
fn a_failed_png_after_the_evidence_says_the_evidence_was_written() {
    let dir = TempDir::new("atomic-perceive");
    let db = dir.path("s.db");
    // A missing folder would be created: a file where the folder should be cannot be.
    dir.write("not-a-folder", "");
    let png = dir.path("not-a-folder/s.png");
    let labels = dir.path("l.pcd");
    let cap = capture("milk.pcd");
    let r = mlnc([
        "perceive".as_ref(),
        cap.as_os_str(),
        "-o".as_ref(),
        db.as_os_str(),
        "--png".as_ref(),
        png.as_os_str(),
        "--labels".as_ref(),
        labels.as_os_str(),
    ]);
    // (milk.pcd's warning that it has no segments comes first.)
    assert!(
        !r.ok() && r.stderr.contains("\nerror: cannot write --png "),
        "{r}"
    );
    assert!(r.stderr.contains("already written: -o "), "{r}");
    assert!(r.stderr.contains("not written: --labels "), "{r}");
    assert!(
        std::fs::read_to_string(&db)
            .unwrap()
            .starts_with("// evidence from")
    );
    assert!(!labels.exists());
}

#[test]
fn a_hard_link_to_an_input_is_never_overwritten() {
    let dir = TempDir::new("atomic-link");
    let model = write_model(&dir, 3);
    let ev = dir.write("ev.db", "P(C0)\n");
    let link = dir.path("out.result");
    std::fs::hard_link(&ev, &link).unwrap();
    let r = mlnc([
        "infer".as_ref(),
        "-i".as_ref(),
        model.as_os_str(),
        "-e".as_ref(),
        ev.as_os_str(),
        "-r".as_ref(),
        link.as_os_str(),
        "-q".as_ref(),
        "P".as_ref(),
    ]);
    common::assert_error(&r, "-r ");
    assert!(r.stderr.contains("is the evidence file"), "{r}");
    assert_eq!(std::fs::read_to_string(&ev).unwrap(), "P(C0)\n");
}

/// An output in a folder that does not exist yet (`-r out/x.result` on a fresh clone) is
/// written, the folder created.
#[test]
fn a_missing_output_folder_is_created() {
    let dir = TempDir::new("missing-folder");
    let model = write_model(&dir, 3);
    let result = dir.path("new/deeper/p.result");
    let out = mlnc(infer_args(&model, &result));
    assert!(out.ok(), "{out}");
    let text = std::fs::read_to_string(&result).expect("the result is written");
    assert!(is_complete(&text, 3), "{text}");
}

/// `eval --out` replaces its report and pictures whole: killed while writing report.md, the
/// old report is intact; a full run then writes every file.
#[test]
fn eval_killed_mid_report_leaves_the_old_report() {
    let dir = TempDir::new("atomic-eval");
    let model = dir.write(
        "c.mln",
        "object = {Cup, Plate}\nshape = {Cyl, Flat}\nobject(item, object!)\n\
         shape(item, shape!)\n1.0 shape(x, +s) ^ object(x, +o)\n",
    );
    std::fs::create_dir_all(dir.path("scenes")).unwrap();
    for i in 0..6 {
        dir.write(
            &format!("scenes/s{i}.db"),
            format!(
                "shape(I{i}, Cyl)\nobject(I{i}, Cup)\nshape(J{i}, Flat)\nobject(J{i}, Plate)\n"
            ),
        );
    }
    let scenes = dir.path("scenes");
    let out = dir.path("report");
    std::fs::create_dir_all(&out).unwrap();
    let report = dir.write("report/report.md", "old report\n");
    let args = [
        "eval".as_ref(),
        "-i".as_ref(),
        model.as_os_str(),
        "-t".as_ref(),
        scenes.as_os_str(),
        "-q".as_ref(),
        "object".as_ref(),
        "--folds".as_ref(),
        "3".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ];
    let mut child = Command::new(env!("CARGO_BIN_EXE_mlnc"))
        .args(args)
        .env("MLNC_TEST_STALL_WRITE", "60")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while temporaries(&report).is_empty() {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no temporary report appeared"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(std::fs::read_to_string(&report).unwrap(), "old report\n");
    let r = mlnc(args);
    assert!(r.ok(), "{r}");
    let text = std::fs::read_to_string(&report).unwrap();
    assert!(text.contains("3-fold cross validation"), "{text}");
    for f in ["report.json", "confusion-mln.svg", "confusion-mln.png"] {
        assert!(out.join(f).exists(), "{f}");
    }
}
