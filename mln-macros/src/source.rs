//! Reading the model: the file (relative to `CARGO_MANIFEST_DIR` or `OUT_DIR`) or the inline
//! tokens turned back into text, parsed by `mln_syntax` (the one parser), and its diagnostics
//! turned into compile errors that name `file:line:column` and quote the offending text.

use crate::input::Source;
use mln_syntax::{Diagnostic, Model, ParseOptions};
use proc_macro2::{Delimiter, Span, TokenStream, TokenTree};
use std::path::{Path, PathBuf};

/// Where the macro runs: the directories that relative paths resolve against.
#[derive(Clone, Debug, Default)]
pub struct Env {
    /// `CARGO_MANIFEST_DIR` of the crate calling the macro.
    pub manifest_dir: Option<PathBuf>,
    /// `OUT_DIR` of that crate, if it has a build script.
    pub out_dir: Option<PathBuf>,
}

impl Env {
    /// The environment of the current macro expansion.
    pub fn from_process() -> Self {
        Env {
            manifest_dir: std::env::var_os("CARGO_MANIFEST_DIR").map(PathBuf::from),
            out_dir: std::env::var_os("OUT_DIR").map(PathBuf::from),
        }
    }
}

/// A loaded model, the files to track for rebuilds, and its text (embedded as `SOURCE`).
pub struct Loaded {
    pub model: Model,
    pub tracked: Vec<PathBuf>,
    pub text: String,
}

/// Loads and checks the model; every failure is a `syn::Error` at the best span.
pub fn load(source: &Source, env: &Env) -> Result<Loaded, syn::Error> {
    match source {
        Source::File(lit) | Source::OutDir(lit) => {
            let out = matches!(source, Source::OutDir(_));
            let rel = lit.value();
            let span = lit.span();
            if Path::new(&rel).is_absolute() {
                return Err(syn::Error::new(
                    span,
                    "absolute paths are not accepted: write the path relative to the crate's \
                     CARGO_MANIFEST_DIR (or use `out_dir \"..\"` for build-script output)",
                ));
            }
            let base = if out {
                env.out_dir.clone().ok_or_else(|| {
                    syn::Error::new(
                        span,
                        "`out_dir` needs OUT_DIR, which Cargo sets only for a crate with a build \
                         script (build.rs)",
                    )
                })?
            } else {
                env.manifest_dir.clone().ok_or_else(|| {
                    syn::Error::new(span, "CARGO_MANIFEST_DIR is not set (run through Cargo)")
                })?
            };
            let path = base.join(&rel);
            let text = std::fs::read_to_string(&path).map_err(|e| {
                syn::Error::new(span, format!("cannot read `{}`: {e}", path.display()))
            })?;
            let abs = path.to_string_lossy().into_owned();
            let shown = if out {
                format!("$OUT_DIR/{rel}")
            } else {
                rel.clone()
            };
            match mln_syntax::parse_model(&text, &abs, &ParseOptions::default()) {
                Ok(model) => {
                    let tracked = model
                        .files
                        .iter()
                        .map(|f| PathBuf::from(&f.path))
                        .chain(std::iter::once(path.clone()))
                        .collect::<Vec<_>>();
                    let mut tracked = tracked;
                    tracked.sort();
                    tracked.dedup();
                    Ok(Loaded {
                        model,
                        tracked,
                        text,
                    })
                }
                Err(e) => Err(render(&e, span, |d| {
                    if d.file == abs {
                        shown.clone()
                    } else {
                        d.file.clone()
                    }
                })),
            }
        }
        Source::Inline(tokens, span) => {
            let (text, marks) = tokens_to_text(tokens.clone());
            let file = span_file(*span);
            match mln_syntax::parse_model(&text, &file, &ParseOptions::default()) {
                Ok(model) => Ok(Loaded {
                    model,
                    tracked: Vec::new(),
                    text,
                }),
                Err(e) => {
                    // Point rustc at the token the first diagnostic names.
                    let at = e
                        .diagnostics
                        .first()
                        .map(|d| token_at(&marks, d.line, d.column).unwrap_or(*span))
                        .unwrap_or(*span);
                    Err(render(&e, at, |d| d.file.clone()))
                }
            }
        }
    }
}

/// One error carrying every diagnostic (rendered `file:line:column: message`, the quoted line
/// and a caret), on `span`.
fn render(
    e: &mln_syntax::Error,
    span: Span,
    file_of: impl Fn(&Diagnostic) -> String,
) -> syn::Error {
    let mut text = String::new();
    for (i, d) in e.diagnostics.iter().enumerate() {
        if i > 0 {
            text.push_str("\n\n");
        }
        let mut d = d.clone();
        d.file = file_of(&d);
        let s = d.to_string();
        text.push_str(s.strip_prefix("error: ").unwrap_or(&s));
    }
    if e.omitted > 0 {
        text.push_str(&format!("\n\n... and {} more error(s)", e.omitted));
    }
    syn::Error::new(span, text)
}

/// The file a span lies in, as rustc names it.
fn span_file(span: Span) -> String {
    let f = span.file();
    if f.is_empty() { "<inline>".into() } else { f }
}

/// Where each token starts: (1-based line, 1-based column, span).
type Marks = Vec<(u32, u32, Span)>;

/// The tokens written back as text, each at its own line and column when rustc reports them,
/// so that the parser's line:column are the Rust file's. Without locations, tokens are joined
/// by their spacing (columns are then only approximate).
fn tokens_to_text(tokens: TokenStream) -> (String, Marks) {
    let mut out = String::new();
    let mut marks = Vec::new();
    let mut cursor = (1u32, 1u32);
    let located = first_line(tokens.clone()).is_some_and(|l| l > 0);
    write_tokens(tokens, &mut out, &mut marks, &mut cursor, located);
    (out, marks)
}

fn first_line(tokens: TokenStream) -> Option<u32> {
    tokens
        .into_iter()
        .next()
        .map(|t| t.span().start().line as u32)
}

fn place(out: &mut String, cursor: &mut (u32, u32), span: Span, text: &str, located: bool) {
    if located {
        let lc = span.start();
        let (line, col) = (lc.line as u32, lc.column as u32 + 1);
        if line > cursor.0 {
            for _ in cursor.0..line {
                out.push('\n');
            }
            *cursor = (line, 1);
        }
        if line == cursor.0 && col > cursor.1 {
            for _ in cursor.1..col {
                out.push(' ');
            }
            cursor.1 = col;
        } else if line < cursor.0 || col < cursor.1 {
            out.push(' ');
            cursor.1 += 1;
        }
    } else if !out.is_empty() && !out.ends_with(['(', '[', '{']) {
        out.push(' ');
    }
    out.push_str(text);
    // Tokens are single-line except string literals, which may span lines.
    for ch in text.chars() {
        if ch == '\n' {
            cursor.0 += 1;
            cursor.1 = 1;
        } else {
            cursor.1 += 1;
        }
    }
}

fn write_tokens(
    tokens: TokenStream,
    out: &mut String,
    marks: &mut Marks,
    cursor: &mut (u32, u32),
    located: bool,
) {
    let mut joint = false;
    for t in tokens {
        match t {
            TokenTree::Group(g) => {
                let (open, close) = match g.delimiter() {
                    Delimiter::Parenthesis => ("(", ")"),
                    Delimiter::Brace => ("{", "}"),
                    Delimiter::Bracket => ("[", "]"),
                    Delimiter::None => ("", ""),
                };
                mark(marks, g.span_open(), cursor, located);
                place(out, cursor, g.span_open(), open, located);
                write_tokens(g.stream(), out, marks, cursor, located);
                place_tight(out, cursor, g.span_close(), close, located);
                joint = false;
            }
            TokenTree::Punct(p) => {
                mark(marks, p.span(), cursor, located);
                let s = p.as_char().to_string();
                if joint && !located {
                    out.push_str(&s);
                } else {
                    place(out, cursor, p.span(), &s, located);
                }
                joint = p.spacing() == proc_macro2::Spacing::Joint;
            }
            other => {
                mark(marks, other.span(), cursor, located);
                place(out, cursor, other.span(), &other.to_string(), located);
                joint = false;
            }
        }
    }
}

fn place_tight(out: &mut String, cursor: &mut (u32, u32), span: Span, text: &str, located: bool) {
    if located {
        place(out, cursor, span, text, located);
    } else {
        out.push_str(text);
    }
}

fn mark(marks: &mut Marks, span: Span, cursor: &(u32, u32), located: bool) {
    if located {
        let lc = span.start();
        marks.push((lc.line as u32, lc.column as u32 + 1, span));
    } else {
        marks.push((cursor.0, cursor.1, span));
    }
}

/// The last token starting at or before `line:column`.
fn token_at(marks: &Marks, line: u32, column: u32) -> Option<Span> {
    marks
        .iter()
        .filter(|(l, c, _)| (*l, *c) <= (line, column))
        .max_by_key(|(l, c, _)| (*l, *c))
        .map(|m| m.2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inline_text_keeps_operators() {
        let ts: TokenStream = "Smokes(person)\nCancer(person)\n1.5 Smokes(x) => Cancer(x)\n2 Smokes(x) <=> !Cancer(x)"
            .parse()
            .unwrap();
        let (text, _) = tokens_to_text(ts);
        assert!(text.contains("=>"), "{text}");
        assert!(text.contains("<=>"), "{text}");
        let m = mln_syntax::parse_model(&text, "<t>", &ParseOptions::default()).unwrap();
        assert_eq!(m.formulas.len(), 2);
    }
}
