//! The one way the CLI tests run `mlnc`: the built binary with arguments, its exit status and
//! output captured, and each test's files in a temporary folder of its own.
//!
//! Each module of the test binary uses only part of it.
#![allow(dead_code)]

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};

/// What one run of `mlnc` did.
#[derive(Debug)]
pub struct Run {
    /// The exit code (`None` if killed by a signal).
    pub code: Option<i32>,
    /// Standard output, lossily decoded.
    pub stdout: String,
    /// Standard error, lossily decoded.
    pub stderr: String,
}

/// The whole run, for assertion messages: exit code, then both streams.
impl std::fmt::Display for Run {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "exit code {:?}\n--- stdout\n{}\n--- stderr\n{}",
            self.code, self.stdout, self.stderr
        )
    }
}

impl Run {
    /// Whether it exited with status 0.
    pub fn ok(&self) -> bool {
        self.code == Some(0)
    }
}

/// Runs the built `mlnc` with `args`.
pub fn mlnc<S: AsRef<OsStr>>(args: impl IntoIterator<Item = S>) -> Run {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_mlnc"));
    cmd.args(args);
    run(cmd)
}

/// Runs the built `mlnc` with `args` and its standard output going to `stdout` (e.g.
/// `/dev/full`); `Run::stdout` is then empty.
pub fn mlnc_with_stdout<S: AsRef<OsStr>>(
    args: impl IntoIterator<Item = S>,
    stdout: std::fs::File,
) -> Run {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_mlnc"));
    cmd.args(args).stdout(stdout);
    run(cmd)
}

fn run(mut cmd: Command) -> Run {
    let out = cmd.output().expect("mlnc runs");
    Run {
        code: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// A file of the shared MLN examples (`../shared/data/mln-examples/<rel>`).
pub fn example(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data/mln-examples")
        .join(rel)
}

/// A shared capture: `$MLNC_POINTCLOUDS/<name>`, by default `../shared/data/pointclouds/<name>`.
pub fn capture(name: &str) -> PathBuf {
    std::env::var_os("MLNC_POINTCLOUDS")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/pointclouds"))
        .join(name)
}

/// A temporary folder of one test, removed when dropped (kept if the test panicked, to look at).
pub struct TempDir {
    path: PathBuf,
}

impl TempDir {
    /// A new empty folder; `tag` names it, so a left-over folder says which test it was.
    pub fn new(tag: &str) -> Self {
        static NEXT: AtomicUsize = AtomicUsize::new(0);
        let n = NEXT.fetch_add(1, Ordering::Relaxed);
        let path = std::env::temp_dir().join(format!("mlnc-test-{tag}-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&path);
        std::fs::create_dir_all(&path).expect("temporary folder");
        TempDir { path }
    }

    /// The path of `name` inside the folder (not created).
    pub fn path(&self, name: &str) -> PathBuf {
        self.path.join(name)
    }

    /// Writes `contents` to `name` in the folder and returns its path.
    pub fn write(&self, name: &str, contents: impl AsRef<[u8]>) -> PathBuf {
        let p = self.path(name);
        std::fs::write(&p, contents).expect("write a test input");
        p
    }

    /// Copies `source` to `name` in the folder (so a test that goes wrong cannot touch shared
    /// data) and returns the copy's path.
    pub fn copy(&self, source: &Path, name: &str) -> PathBuf {
        let p = self.path(name);
        std::fs::copy(source, &p).unwrap_or_else(|e| panic!("copy {}: {e}", source.display()));
        p
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.path);
        }
    }
}

/// Asserts the one error style of every subcommand: the run failed, standard error starts
/// with `error: ` followed by `start` (a located error: `file:line:column: `), and no other
/// prefix (`mlnc perceive: `, a doubled `error: error: `) appears.
pub fn assert_error(r: &Run, start: &str) {
    assert!(!r.ok(), "{r}");
    assert!(
        r.stderr.starts_with(&format!("error: {start}")),
        "expected `error: {start}...`:\n{r}"
    );
    assert!(!r.stderr.contains("error: error"), "{r}");
    assert!(!r.stderr.lines().any(|l| l.starts_with("mlnc")), "{r}");
}

/// Asserts that standard error has a line `warning: ...` containing `text`.
pub fn assert_warning(r: &Run, text: &str) {
    assert!(
        r.stderr
            .lines()
            .any(|l| l.starts_with("warning: ") && l.contains(text)),
        "expected a warning with `{text}`:\n{r}"
    );
}
