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

/// Prints `text` and a newline on standard error, ignoring a closed or full stream.
pub fn line(text: impl fmt::Display) {
    let _ = writeln!(std::io::stderr().lock(), "{text}");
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
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => error(&e),
    }
}

/// Writes `text` to standard output; a closed or full stdout is an error, not a panic.
pub fn stdout(text: &str) -> Result<()> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .map_err(|e| Error::Plain(format!("cannot write to standard output: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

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
