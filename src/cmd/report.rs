//! How every subcommand speaks on standard error: `error: <message>` and `warning: <message>`,
//! with `file:line:column: ` first when the problem has a place (then the quoted line and a
//! caret, as `mln_syntax` renders its diagnostics), and plain progress lines for the rest.
//! clap's own usage errors have the same `error: ` form.
//!
//! Writing to standard error never panics here: when it is closed or full there is nowhere
//! left to say anything, and the exit status still tells.

use std::fmt;
use std::io::Write;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

/// Whether standard output / standard error were closed when `mlnc` was started. Rust's
/// runtime puts `/dev/null` in place of a closed standard stream before `main` (so that no
/// file opened later takes descriptor 1 or 2), and writing there then succeeds: a closed
/// stream is only seen by [`record_closed_streams`], which runs before the runtime.
static STDOUT_CLOSED: AtomicBool = AtomicBool::new(false);
static STDERR_CLOSED: AtomicBool = AtomicBool::new(false);

/// Records which of descriptors 1 and 2 are closed, before Rust's runtime replaces them.
extern "C" fn record_closed_streams() {
    // SAFETY: `fcntl(F_GETFD)` only asks whether a descriptor is open.
    let closed = |fd| unsafe { libc::fcntl(fd, libc::F_GETFD) } == -1;
    STDOUT_CLOSED.store(closed(1), Ordering::Relaxed);
    STDERR_CLOSED.store(closed(2), Ordering::Relaxed);
}

// Run by the C runtime's initialisers, before `main` and so before Rust's own set-up.
#[cfg(target_os = "linux")]
#[used]
#[unsafe(link_section = ".init_array")]
static RECORD_CLOSED_STREAMS: extern "C" fn() = record_closed_streams;

/// Whether standard output was closed when `mlnc` started.
pub fn stdout_closed() -> bool {
    STDOUT_CLOSED.load(Ordering::Relaxed)
}

fn stderr_closed() -> std::io::Result<()> {
    if STDERR_CLOSED.load(Ordering::Relaxed) {
        return Err(std::io::Error::from_raw_os_error(libc::EBADF));
    }
    Ok(())
}

fn stdout_open() -> std::io::Result<()> {
    if stdout_closed() {
        return Err(std::io::Error::from_raw_os_error(libc::EBADF));
    }
    Ok(())
}

/// A failure of a subcommand, as the user will read it.
#[derive(Debug)]
pub enum Error {
    /// Located diagnostics from the parser or checker (rendered with their own `error: `).
    Located(mln_syntax::Error),
    /// A message without a place in a model or evidence file (a path may lead it).
    Plain(String),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            // `mln_syntax::Diagnostic` already renders `error: file:line:col: message`.
            Error::Located(e) => write!(f, "{e}"),
            Error::Plain(m) => write!(f, "error: {m}"),
        }
    }
}

impl From<mln_syntax::Error> for Error {
    fn from(e: mln_syntax::Error) -> Self {
        Error::Located(e)
    }
}

impl From<String> for Error {
    fn from(m: String) -> Self {
        Error::Plain(m)
    }
}

impl From<&str> for Error {
    fn from(m: &str) -> Self {
        Error::Plain(m.to_string())
    }
}

/// What a subcommand returns: `Ok` or the error to print.
pub type Result<T> = std::result::Result<T, Error>;

/// Set when a line could not be written to standard error: the command then does not exit 0
/// ([`success`]), so that a warning lost to a full or closed stream is not silent.
static STDERR_LOST: AtomicBool = AtomicBool::new(false);

/// Prints `text` and a newline on standard error. A closed or full stream is no reason to
/// stop, but the command's exit status will not be success ([`success`]).
pub fn line(text: impl fmt::Display) {
    let mut err = std::io::stderr().lock();
    let written = stderr_closed()
        .and_then(|()| writeln!(err, "{text}"))
        .and_then(|()| err.flush());
    if written.is_err() {
        STDERR_LOST.store(true, Ordering::Relaxed);
    }
}

/// The exit status of a command that succeeded: success, unless something it had to say on
/// standard error was lost.
pub fn success() -> ExitCode {
    if STDERR_LOST.load(Ordering::Relaxed) {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}

/// Prints a command's closing summary on standard error. Unlike [`line()`], a summary that
/// cannot be written is an error: the command then exits non-zero rather than 0 with its
/// report lost (the output files are written by then, and the status says the rest failed).
pub fn summary(text: impl fmt::Display) -> Result<()> {
    let mut err = std::io::stderr().lock();
    stderr_closed()
        .and_then(|()| writeln!(err, "{text}"))
        .and_then(|()| err.flush())
        .map_err(|e| Error::Plain(format!("cannot write the summary to standard error: {e}")))
}

/// Prints `warning: <message>`.
pub fn warning(message: impl fmt::Display) {
    line(format_args!("warning: {message}"));
}

/// Prints the error and returns the failing exit status.
pub fn error(e: &Error) -> ExitCode {
    line(e);
    ExitCode::FAILURE
}

/// The exit status of a subcommand's result, printing the error if there is one.
pub fn finish(result: Result<()>) -> ExitCode {
    match result {
        Ok(()) => success(),
        Err(e) => error(&e),
    }
}

/// Writes `text` to standard output; a closed or full stdout is an error, not a panic.
pub fn stdout(text: &str) -> Result<()> {
    let mut out = std::io::stdout().lock();
    stdout_open()
        .and_then(|()| out.write_all(text.as_bytes()))
        .and_then(|()| out.flush())
        .map_err(|e| Error::Plain(format!("cannot write to standard output: {e}")))
}

/// Prints what clap has to say (help, version, a usage error) and exits with clap's status,
/// or with status 1 and an error when it cannot be written (a full or closed stream): clap's
/// own `exit` ignores that and would exit 0 with the help lost.
pub fn exit_with_clap(e: clap::Error) -> ! {
    let to_stderr = e.use_stderr();
    let printed = if to_stderr {
        stderr_closed()
            .and_then(|()| e.print())
            .and_then(|()| std::io::stderr().flush())
    } else {
        stdout_open()
            .and_then(|()| e.print())
            .and_then(|()| std::io::stdout().flush())
    };
    match printed {
        Ok(()) => std::process::exit(e.exit_code()),
        Err(io) => {
            let what = if to_stderr {
                "standard error"
            } else {
                "standard output"
            };
            line(format_args!("error: cannot write to {what}: {io}"));
            std::process::exit(if to_stderr { e.exit_code() } else { 1 });
        }
    }
}

/// Writes `help` (clap's help text) to standard output like [`stdout`].
pub fn help(help: impl fmt::Display) -> Result<()> {
    stdout(&help.to_string())
}

/// The candidate nearest to `name` by edit distance (case differences count half), if it is
/// near enough to be what was meant: at most a third of the longer name's length.
pub fn nearest<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let mut best: Option<(usize, &str)> = None;
    for c in candidates {
        let d = distance(name, c);
        if best.is_none_or(|(b, _)| d < b) {
            best = Some((d, c));
        }
    }
    let (d, c) = best?;
    let limit = name.chars().count().max(c.chars().count()).max(3);
    // Distances are doubled (a case change costs 1, any other edit 2).
    (d <= 2 * limit / 3).then_some(c)
}

/// `; did you mean `X`?` for the nearest candidate, or nothing.
pub fn did_you_mean<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> String {
    nearest(name, candidates)
        .map(|c| format!("; did you mean `{c}`?"))
        .unwrap_or_default()
}

/// Doubled Levenshtein distance where changing only a letter's case costs 1 instead of 2.
fn distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).map(|j| 2 * j).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut row = vec![2 * (i + 1); b.len() + 1];
        for (j, &cb) in b.iter().enumerate() {
            let swap = if ca == cb {
                0
            } else if ca.eq_ignore_ascii_case(&cb) {
                1
            } else {
                2
            };
            row[j + 1] = (prev[j] + swap).min(prev[j + 1] + 2).min(row[j] + 2);
        }
        prev = row;
    }
    prev[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_nearest_name_is_suggested_only_when_near() {
        let flags = ["-maxSteps", "-mcmcMaxSteps", "-numChains", "-seed"];
        assert_eq!(nearest("-maxStep", flags), Some("-maxSteps"));
        assert_eq!(nearest("-numChain", flags), Some("-numChains"));
        assert_eq!(nearest("-maxsteps", flags), Some("-maxSteps"));
        assert_eq!(nearest("-fooBar", flags), None);
        assert_eq!(
            nearest("Smoke", ["Smokes", "Cancer", "Friends"]),
            Some("Smokes")
        );
        assert_eq!(nearest("x", ["Smokes"]), None);
        assert_eq!(nearest("x", []), None);
        assert_eq!(
            did_you_mean("Cancr", ["Cancer"]),
            "; did you mean `Cancer`?"
        );
    }

    #[test]
    fn errors_share_one_prefix() {
        assert_eq!(
            Error::from("x.pcd: no points").to_string(),
            "error: x.pcd: no points"
        );
        let located = mln_syntax::parse_model("P(x\n", "m.mln", &Default::default()).unwrap_err();
        let text = Error::from(located).to_string();
        assert!(text.starts_with("error: m.mln:1:"), "{text}");
    }
}
