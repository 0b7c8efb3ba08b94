//! Located diagnostics and the crate's one error type.

use crate::span::{SourceFile, Span};
use std::fmt;

/// At most this many diagnostics are kept per file; the rest are counted.
pub const MAX_DIAGNOSTICS_PER_FILE: usize = 20;

/// One problem in one place: `file:line:column: message`, then the quoted line and a caret.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Diagnostic {
    /// The file's path as given (empty if the problem has no location).
    pub file: String,
    /// 1-based line (0 if unlocated).
    pub line: u32,
    /// 1-based column in characters (0 if unlocated).
    pub column: u32,
    /// What is wrong, and what was expected.
    pub message: String,
    /// The text of the offending line.
    pub source_line: String,
    /// How many characters the caret underlines (at least 1 when located).
    pub caret_len: u32,
}

impl Diagnostic {
    /// A diagnostic at `span` of `file`.
    pub fn at(file: &SourceFile, span: Span, message: impl Into<String>) -> Self {
        let source_line = file.line_text(span.line).to_string();
        // Underline the span, but never past the end of its first line.
        let span_chars = file
            .text
            .get(span.start as usize..span.end as usize)
            .map(|s| s.split('\n').next().unwrap_or("").chars().count())
            .unwrap_or(1);
        let rest_of_line = source_line
            .chars()
            .count()
            .saturating_sub(span.column.saturating_sub(1) as usize);
        let caret_len = span_chars.min(rest_of_line).max(1) as u32;
        Diagnostic {
            file: file.path.clone(),
            line: span.line,
            column: span.column,
            message: message.into(),
            source_line,
            caret_len,
        }
    }

    /// A diagnostic with no location (e.g. a file that cannot be read has only a path).
    pub fn unlocated(message: impl Into<String>) -> Self {
        Diagnostic {
            file: String::new(),
            line: 0,
            column: 0,
            message: message.into(),
            source_line: String::new(),
            caret_len: 0,
        }
    }

    /// A diagnostic about a whole file (no line).
    pub fn in_file(path: impl Into<String>, message: impl Into<String>) -> Self {
        Diagnostic {
            file: path.into(),
            ..Diagnostic::unlocated(message)
        }
    }
}

impl fmt::Display for Diagnostic {
    /// `error: file:line:column: message`, the quoted line, and a caret under the column.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            if self.file.is_empty() {
                return write!(f, "error: {}", self.message);
            }
            return write!(f, "error: {}: {}", self.file, self.message);
        }
        writeln!(
            f,
            "error: {}:{}:{}: {}",
            self.file, self.line, self.column, self.message
        )?;
        let gutter = self.line.to_string().len();
        writeln!(f, "{:gutter$} |", "")?;
        writeln!(f, "{} | {}", self.line, self.source_line)?;
        // Keep tabs as tabs so the caret lines up under the quoted text.
        let pad: String = self
            .source_line
            .chars()
            .take(self.column.saturating_sub(1) as usize)
            .map(|c| if c == '\t' { '\t' } else { ' ' })
            .collect();
        write!(
            f,
            "{:gutter$} | {}{}",
            "",
            pad,
            "^".repeat(self.caret_len.max(1) as usize)
        )
    }
}

/// The crate's error: one or more diagnostics, rendered one after the other by `Display`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub struct Error {
    /// The diagnostics, in the order found (at most [`MAX_DIAGNOSTICS_PER_FILE`] per file).
    pub diagnostics: Vec<Diagnostic>,
    /// How many further diagnostics were found but not kept (over the cap).
    pub omitted: usize,
}

impl Error {
    /// An error of one diagnostic.
    pub fn single(diagnostic: Diagnostic) -> Self {
        Error {
            diagnostics: vec![diagnostic],
            omitted: 0,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, d) in self.diagnostics.iter().enumerate() {
            if i > 0 {
                f.write_str("\n\n")?;
            }
            write!(f, "{d}")?;
        }
        if self.omitted > 0 {
            write!(f, "\n\n... and {} more error(s) not shown", self.omitted)?;
        }
        let n = self.diagnostics.len() + self.omitted;
        if n > 1 {
            write!(f, "\n\n{n} errors")?;
        }
        Ok(())
    }
}

/// Collects diagnostics with a per-file cap.
#[derive(Debug, Default)]
pub(crate) struct Diagnostics {
    pub(crate) list: Vec<Diagnostic>,
    pub(crate) omitted: usize,
}

impl Diagnostics {
    pub(crate) fn push(&mut self, d: Diagnostic) {
        let in_same_file = self.list.iter().filter(|x| x.file == d.file).count();
        if in_same_file >= MAX_DIAGNOSTICS_PER_FILE {
            self.omitted += 1;
        } else {
            self.list.push(d);
        }
    }

    /// Reports a problem at `span` of `file`; over the cap it is only counted (and the quoted
    /// line is never computed, so hostile input with many errors stays fast).
    pub(crate) fn report(&mut self, file: &SourceFile, span: Span, message: impl Into<String>) {
        if self.full_for(&file.path) {
            self.omitted += 1;
        } else {
            self.list.push(Diagnostic::at(file, span, message));
        }
    }

    pub(crate) fn is_empty(&self) -> bool {
        self.list.is_empty() && self.omitted == 0
    }

    /// True once `file` has its quota of diagnostics.
    pub(crate) fn full_for(&self, file: &str) -> bool {
        self.list.iter().filter(|x| x.file == file).count() >= MAX_DIAGNOSTICS_PER_FILE
    }

    pub(crate) fn into_result<T>(self, value: T) -> Result<T, Error> {
        if self.is_empty() {
            Ok(value)
        } else {
            Err(Error {
                diagnostics: self.list,
                omitted: self.omitted,
            })
        }
    }
}
