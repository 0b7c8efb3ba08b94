//! The tokenizer shared by the `.mln` and `.db` parsers. Newlines are tokens (a formula or a
//! declaration is one line); comments and other whitespace are skipped.

use crate::error::Diagnostics;
use crate::span::{FileId, SourceFile, Span};

/// What a token is.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Tok<'a> {
    /// A name: `Friends`, `x`, `v`, `EXIST`, `log`, `_a1`.
    Ident(&'a str),
    /// `?x` (pracmln variable), without the `?`.
    QVar(&'a str),
    /// A number as written (the text is kept: integers are also constants).
    Number(&'a str),
    /// `"..."` or `'...'`, unescaped.
    Str(String),
    /// `#word`, without the `#`.
    Directive(&'a str),
    LParen,
    RParen,
    LBrace,
    RBrace,
    Comma,
    /// `=`
    Eq,
    /// `!=`
    BangEq,
    /// `=/=`
    EqSlashEq,
    /// `!`
    Bang,
    /// `^`
    Caret,
    /// `=>`
    Implies,
    /// `<=>`
    Equiv,
    Dot,
    /// `...`
    Ellipsis,
    /// One of pracmln's further constant characters with no other meaning: `$ ~ \ ; :`, and
    /// `'` glued to the end of a name, a number or a constant character (`O'Brien`; a `'`
    /// elsewhere opens a string).
    /// Only an argument may contain it (see `LineParser::constant_piece`).
    ConstChar(char),
    Plus,
    Minus,
    Star,
    Slash,
    Newline,
}

impl Tok<'_> {
    /// How the token reads in a message.
    pub(crate) fn describe(&self) -> String {
        match self {
            Tok::Ident(s) => format!("`{s}`"),
            Tok::QVar(s) => format!("`?{s}`"),
            Tok::Number(s) => format!("number `{s}`"),
            Tok::Str(s) => format!("string {s:?}"),
            Tok::Directive(s) => format!("`#{s}`"),
            Tok::LParen => "`(`".into(),
            Tok::RParen => "`)`".into(),
            Tok::LBrace => "`{`".into(),
            Tok::RBrace => "`}`".into(),
            Tok::Comma => "`,`".into(),
            Tok::Eq => "`=`".into(),
            Tok::BangEq => "`!=`".into(),
            Tok::EqSlashEq => "`=/=`".into(),
            Tok::Bang => "`!`".into(),
            Tok::Caret => "`^`".into(),
            Tok::Implies => "`=>`".into(),
            Tok::Equiv => "`<=>`".into(),
            Tok::Dot => "`.`".into(),
            Tok::Ellipsis => "`...`".into(),
            Tok::ConstChar(c) => format!("`{c}`"),
            Tok::Plus => "`+`".into(),
            Tok::Minus => "`-`".into(),
            Tok::Star => "`*`".into(),
            Tok::Slash => "`/`".into(),
            Tok::Newline => "the end of the line".into(),
        }
    }
}

/// A token and where it is.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Token<'a> {
    pub(crate) tok: Tok<'a>,
    pub(crate) span: Span,
}

struct Lexer<'a> {
    text: &'a str,
    bytes: &'a [u8],
    pos: usize,
    line: u32,
    line_start: usize,
    file: FileId,
    /// The last column computed (position, column), so that long lines cost linear time.
    column_cache: (usize, u32),
}

impl Lexer<'_> {
    fn column_of(&mut self, pos: usize) -> u32 {
        let (from, column) = if self.column_cache.0 >= self.line_start && self.column_cache.0 <= pos
        {
            self.column_cache
        } else {
            (self.line_start, 1)
        };
        let column = column + self.text[from..pos].chars().count() as u32;
        self.column_cache = (pos, column);
        column
    }

    fn span_from(&self, start: usize, line: u32, column: u32) -> Span {
        Span {
            file: self.file,
            start: start as u32,
            end: self.pos as u32,
            line,
            column,
        }
    }

    fn peek(&self, ahead: usize) -> u8 {
        self.bytes.get(self.pos + ahead).copied().unwrap_or(0)
    }

    fn newline(&mut self) {
        // self.pos is just past the '\n'.
        self.line += 1;
        self.line_start = self.pos;
    }
}

/// A name starts with a letter (any script: pracmln constants have umlauts) or `_`.
pub(crate) fn is_name_start(c: char) -> bool {
    c.is_ascii_alphabetic() || c == '_' || (!c.is_ascii() && c.is_alphabetic())
}

/// A name continues with letters (any script), ASCII digits and `_`.
pub(crate) fn is_name_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_' || (!c.is_ascii() && c.is_alphabetic())
}

impl Lexer<'_> {
    /// The character at byte `at` (`'\0'` past the end).
    fn char_at(&self, at: usize) -> char {
        self.text
            .get(at..)
            .and_then(|t| t.chars().next())
            .unwrap_or('\0')
    }

    /// Moves past the name characters at the current position.
    fn skip_name_chars(&mut self) {
        while self.pos < self.bytes.len() {
            let c = self.char_at(self.pos);
            if !is_name_char(c) {
                break;
            }
            self.pos += c.len_utf8();
        }
    }

    /// True if the character before `at` may end a constant (a name, a number or one of
    /// pracmln's constant characters): a `'` at `at` then continues the constant.
    fn glued_to_word(&self, at: usize) -> bool {
        self.text[..at]
            .chars()
            .next_back()
            .is_some_and(|c| is_name_char(c) || "'-.!/$~\\;:".contains(c))
    }
}

/// Splits `file`'s text into tokens. Problems (a stray character, an unterminated string or
/// comment) are reported to `diags` and skipped, so the parser still sees the rest.
pub(crate) fn tokenize<'a>(
    file: &'a SourceFile,
    id: FileId,
    diags: &mut Diagnostics,
) -> Vec<Token<'a>> {
    let text: &str = &file.text;
    // A byte-order mark (what some Windows editors put first in a UTF-8 file) is not text:
    // skipped, and columns count from after it.
    let bom = if text.starts_with('\u{feff}') { 3 } else { 0 };
    let mut lx = Lexer {
        text,
        bytes: text.as_bytes(),
        pos: bom,
        line: 1,
        line_start: bom,
        file: id,
        column_cache: (bom, 1),
    };
    let mut out = Vec::with_capacity(text.len() / 3);
    while lx.pos < lx.bytes.len() {
        let b = lx.bytes[lx.pos];
        let start = lx.pos;
        let line = lx.line;
        let column = lx.column_of(start);
        let error = |lx: &Lexer<'_>, diags: &mut Diagnostics, msg: String| {
            diags.report(file, lx.span_from(start, line, column), msg);
        };
        let simple = |lx: &mut Lexer<'_>, len: usize, tok: Tok<'a>| -> Token<'a> {
            lx.pos += len;
            Token {
                tok,
                span: lx.span_from(start, line, column),
            }
        };
        let token = match b {
            b'\n' => {
                let t = simple(&mut lx, 1, Tok::Newline);
                lx.newline();
                t
            }
            b' ' | b'\t' | b'\r' | 0x0c => {
                lx.pos += 1;
                continue;
            }
            b'/' if lx.peek(1) == b'/' => {
                while lx.pos < lx.bytes.len() && lx.bytes[lx.pos] != b'\n' {
                    lx.pos += 1;
                }
                continue;
            }
            b'/' if lx.peek(1) == b'*' => {
                lx.pos += 2;
                let mut closed = false;
                while lx.pos < lx.bytes.len() {
                    if lx.bytes[lx.pos] == b'*' && lx.peek(1) == b'/' {
                        lx.pos += 2;
                        closed = true;
                        break;
                    }
                    lx.pos += 1;
                    if lx.bytes[lx.pos - 1] == b'\n' {
                        lx.newline();
                    }
                }
                if !closed {
                    diags.report(
                        file,
                        Span {
                            file: id,
                            start: start as u32,
                            end: start as u32 + 2,
                            line,
                            column,
                        },
                        "unterminated `/*` comment: expected `*/` before the end of the file",
                    );
                }
                continue;
            }
            b'(' => simple(&mut lx, 1, Tok::LParen),
            b')' => simple(&mut lx, 1, Tok::RParen),
            b'{' => simple(&mut lx, 1, Tok::LBrace),
            b'}' => simple(&mut lx, 1, Tok::RBrace),
            b',' => simple(&mut lx, 1, Tok::Comma),
            b'^' => simple(&mut lx, 1, Tok::Caret),
            b'+' => simple(&mut lx, 1, Tok::Plus),
            b'-' => simple(&mut lx, 1, Tok::Minus),
            b'*' => simple(&mut lx, 1, Tok::Star),
            b'/' => simple(&mut lx, 1, Tok::Slash),
            b'!' if lx.peek(1) == b'=' => simple(&mut lx, 2, Tok::BangEq),
            b'!' => simple(&mut lx, 1, Tok::Bang),
            b'=' if lx.peek(1) == b'>' => simple(&mut lx, 2, Tok::Implies),
            b'=' if lx.peek(1) == b'/' && lx.peek(2) == b'=' => simple(&mut lx, 3, Tok::EqSlashEq),
            b'=' => simple(&mut lx, 1, Tok::Eq),
            b'<' if lx.peek(1) == b'=' && lx.peek(2) == b'>' => simple(&mut lx, 3, Tok::Equiv),
            b'.' if lx.peek(1) == b'.' && lx.peek(2) == b'.' => simple(&mut lx, 3, Tok::Ellipsis),
            b'.' if lx.peek(1).is_ascii_digit() => lex_number(&mut lx, start, line, column),
            b'.' => simple(&mut lx, 1, Tok::Dot),
            b'0'..=b'9' => lex_number(&mut lx, start, line, column),
            b'\'' if lx.glued_to_word(start) => simple(&mut lx, 1, Tok::ConstChar('\'')),
            b'$' | b'~' | b'\\' | b';' | b':' => simple(&mut lx, 1, Tok::ConstChar(b as char)),
            b'"' | b'\'' => {
                let quote = b;
                lx.pos += 1;
                let mut value = String::new();
                let mut closed = false;
                while lx.pos < lx.bytes.len() {
                    let c = lx.bytes[lx.pos];
                    if c == b'\n' {
                        break;
                    }
                    if c == quote {
                        lx.pos += 1;
                        closed = true;
                        break;
                    }
                    if c == b'\\' && lx.pos + 1 < lx.bytes.len() && lx.bytes[lx.pos + 1] != b'\n' {
                        lx.pos += 1;
                    }
                    let ch = text[lx.pos..].chars().next().unwrap_or('\u{fffd}');
                    value.push(ch);
                    lx.pos += ch.len_utf8();
                }
                if !closed {
                    error(
                        &lx,
                        diags,
                        "unterminated string: expected a closing quote on the same line".into(),
                    );
                    continue;
                }
                Token {
                    tok: Tok::Str(value),
                    span: lx.span_from(start, line, column),
                }
            }
            b'?' if is_name_start(lx.char_at(start + 1)) => {
                lx.pos += 1;
                let name_start = lx.pos;
                lx.skip_name_chars();
                Token {
                    tok: Tok::QVar(&text[name_start..lx.pos]),
                    span: lx.span_from(start, line, column),
                }
            }
            b'#' => {
                lx.pos += 1;
                let name_start = lx.pos;
                lx.skip_name_chars();
                Token {
                    tok: Tok::Directive(&text[name_start..lx.pos]),
                    span: lx.span_from(start, line, column),
                }
            }
            _ if is_name_start(lx.char_at(start)) => {
                lx.skip_name_chars();
                Token {
                    tok: Tok::Ident(&text[start..lx.pos]),
                    span: lx.span_from(start, line, column),
                }
            }
            _ => {
                let ch = text[start..].chars().next().unwrap_or('\u{fffd}');
                lx.pos += ch.len_utf8();
                error(&lx, diags, format!("unexpected character {ch:?}"));
                continue;
            }
        };
        out.push(token);
    }
    out
}

/// `12`, `0.5`, `.5`, `1e-3`, `2.5E+10`.
fn lex_number<'a>(lx: &mut Lexer<'a>, start: usize, line: u32, column: u32) -> Token<'a> {
    while lx.pos < lx.bytes.len() && lx.bytes[lx.pos].is_ascii_digit() {
        lx.pos += 1;
    }
    // A '.' is part of the number only if a digit follows ("3." ends a hard formula).
    if lx.peek(0) == b'.' && lx.peek(1).is_ascii_digit() {
        lx.pos += 1;
        while lx.pos < lx.bytes.len() && lx.bytes[lx.pos].is_ascii_digit() {
            lx.pos += 1;
        }
    }
    if matches!(lx.peek(0), b'e' | b'E') {
        let sign = usize::from(matches!(lx.peek(1), b'+' | b'-'));
        if lx.peek(1 + sign).is_ascii_digit() {
            lx.pos += 1 + sign;
            while lx.pos < lx.bytes.len() && lx.bytes[lx.pos].is_ascii_digit() {
                lx.pos += 1;
            }
        }
    }
    // Names such as `1st` or `2a`: an identifier glued to digits is one constant.
    lx.skip_name_chars();
    Token {
        tok: Tok::Number(&lx.text[start..lx.pos]),
        span: lx.span_from(start, line, column),
    }
}
