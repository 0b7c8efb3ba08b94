//! Source locations: which file, which bytes, which line and column.

use std::sync::Arc;

/// Index of a source file in [`crate::Model::files`] (or in the files a [`crate::Database`]
/// was read from).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct FileId(pub u32);

/// A region of a source file. `line` and `column` are 1-based and count characters, and
/// describe `start`; `start..end` are byte offsets into the file's text.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Span {
    /// The file the region lies in.
    pub file: FileId,
    /// Byte offset of the first byte.
    pub start: u32,
    /// Byte offset one past the last byte.
    pub end: u32,
    /// 1-based line of `start`.
    pub line: u32,
    /// 1-based column (in characters) of `start`.
    pub column: u32,
}

/// A source file that a model or a database was read from: its path as given (used in
/// messages) and its full text (used to quote lines in diagnostics).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SourceFile {
    /// The path as the user wrote it (or a made-up name such as `<string>`).
    pub path: String,
    /// The whole text of the file.
    pub text: Arc<str>,
}

impl SourceFile {
    /// A source file from a path (for messages) and its text. A carriage return that is not
    /// followed by a line feed (classic Mac line ends) becomes a line feed, so every reader of
    /// the text sees `\n`, `\r\n` and `\r` alike as line ends; byte offsets are unchanged.
    pub fn new(path: impl Into<String>, text: impl Into<Arc<str>>) -> Self {
        let text: Arc<str> = text.into();
        let bytes = text.as_bytes();
        let lone_cr = |i: usize| bytes[i] == b'\r' && bytes.get(i + 1) != Some(&b'\n');
        let text = if (0..bytes.len()).any(lone_cr) {
            let fixed: String = text
                .char_indices()
                .map(|(i, c)| if c == '\r' && lone_cr(i) { '\n' } else { c })
                .collect();
            fixed.into()
        } else {
            text
        };
        SourceFile {
            path: path.into(),
            text,
        }
    }

    /// The text of the 1-based line `line`, without its line terminator (empty past the end).
    pub fn line_text(&self, line: u32) -> &str {
        self.text
            .split('\n')
            .nth(line.saturating_sub(1) as usize)
            .map(|l| l.strip_suffix('\r').unwrap_or(l))
            .unwrap_or("")
    }
}
