//! Reading a model from files: `#include` resolution, then the checker.

use crate::ParseOptions;
use crate::ast::{Item, MlnFile};
use crate::check::{SourcedItem, check};
use crate::error::{Diagnostic, Diagnostics, Error};
use crate::model::Model;
use crate::parser::parse_mln;
use crate::span::{FileId, SourceFile, Span};
use std::path::{Path, PathBuf};

/// The most bytes one model, `#include`d or evidence file may hold unless [`MAX_INPUT_ENV`]
/// says otherwise: far past any real model, and small enough that `/dev/zero` given as a model
/// is refused instead of growing to the machine's memory.
pub const DEFAULT_MAX_INPUT_BYTES: u64 = 256 << 20;

/// The environment variable that raises (or lowers) [`DEFAULT_MAX_INPUT_BYTES`], in bytes.
pub const MAX_INPUT_ENV: &str = "MLNC_MAX_INPUT_BYTES";

/// The input limit in force: [`MAX_INPUT_ENV`] if it holds a number, else the default.
pub fn max_input_bytes() -> u64 {
    std::env::var(MAX_INPUT_ENV)
        .ok()
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or(DEFAULT_MAX_INPUT_BYTES)
}

/// Reads a text file of at most [`max_input_bytes`]: a regular file is measured before it is
/// read, anything else (a pipe, `/dev/zero`) is read no further than the limit. The error
/// (without the path, which the caller puts first) names the limit and how to raise it, or
/// the first byte that is not UTF-8 with its line.
pub fn read_input(path: &Path) -> Result<String, String> {
    use std::io::Read;
    let limit = max_input_bytes();
    let too_big = || {
        format!(
            "larger than the input limit of {limit} bytes ({:.1} MiB); raise it with \
             {MAX_INPUT_ENV}=<bytes>",
            limit as f64 / 1048576.0
        )
    };
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    if file
        .metadata()
        .is_ok_and(|m| m.is_file() && m.len() > limit)
    {
        return Err(too_big());
    }
    let mut bytes = Vec::new();
    file.take(limit.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|e| e.to_string())?;
    if bytes.len() as u64 > limit {
        return Err(too_big());
    }
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let line = 1 + e.as_bytes()[..at].iter().filter(|&&b| b == b'\n').count();
        format!("not UTF-8 text: byte {at} (line {line}) is not valid UTF-8")
    })
}

/// `#include` chains deeper than this are refused (a cycle is caught earlier, by path).
const MAX_INCLUDE_DEPTH: usize = 32;

struct Loader<'o> {
    options: &'o ParseOptions,
    files: Vec<SourceFile>,
    asts: Vec<MlnFile>,
    /// Canonical paths of the files read so far: each file is included once.
    seen: Vec<PathBuf>,
    /// (file, item index) in include-expanded order.
    order: Vec<(usize, usize)>,
    diags: Diagnostics,
}

/// Parses and checks a model whose main file has `text`; `path` names it and is the base for
/// `#include`.
pub(crate) fn load_from_text(
    text: &str,
    path: &str,
    options: &ParseOptions,
) -> Result<Model, Error> {
    let mut loader = Loader {
        options,
        files: Vec::new(),
        asts: Vec::new(),
        seen: Vec::new(),
        order: Vec::new(),
        diags: Diagnostics::default(),
    };
    if let Ok(canonical) = Path::new(path).canonicalize() {
        loader.seen.push(canonical);
    }
    loader.add_file(SourceFile::new(path, text), 0);
    let Loader {
        files,
        asts,
        order,
        diags,
        ..
    } = loader;
    if !diags.is_empty() {
        return diags.into_result(Model::new());
    }
    let items: Vec<SourcedItem<'_>> = order
        .iter()
        .map(|&(f, i)| SourcedItem {
            dialect: asts[f].dialect,
            item: &asts[f].items[i],
        })
        .collect();
    let dialect = asts[0].dialect;
    check(&items, files, dialect)
}

/// Reads the file at `path`, then as [`load_from_text`].
pub(crate) fn load_from_path(path: &Path, options: &ParseOptions) -> Result<Model, Error> {
    let shown = path.display().to_string();
    let text = read_input(path)
        .map_err(|e| Error::single(Diagnostic::in_file(&shown, format!("cannot read: {e}"))))?;
    load_from_text(&text, &shown, options)
}

impl Loader<'_> {
    fn add_file(&mut self, file: SourceFile, depth: usize) {
        let index = self.files.len();
        let id = FileId(index as u32);
        let ast = parse_mln(&file, id, self.options, &mut self.diags);
        let base = Path::new(&file.path)
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        self.files.push(file);
        let includes: Vec<(usize, String, Span)> = ast
            .items
            .iter()
            .enumerate()
            .filter_map(|(i, item)| match item {
                Item::Include { path, span } => Some((i, path.clone(), *span)),
                _ => None,
            })
            .collect();
        let item_count = ast.items.len();
        self.asts.push(ast);
        let mut next_include = includes.into_iter().peekable();
        for i in 0..item_count {
            match next_include.next_if(|(at, _, _)| *at == i) {
                Some((_, rel, span)) => self.include(index, &base, &rel, span, depth),
                None => self.order.push((index, i)),
            }
        }
    }

    fn include(&mut self, from: usize, base: &Path, rel: &str, span: Span, depth: usize) {
        let report = |this: &mut Self, msg: String| {
            let file = this.files[from].clone();
            this.diags.report(&file, span, msg);
        };
        if depth + 1 > MAX_INCLUDE_DEPTH {
            return report(
                self,
                format!("`#include` nested more than {MAX_INCLUDE_DEPTH} files deep"),
            );
        }
        let target = base.join(rel);
        let canonical = match target.canonicalize() {
            Ok(c) => c,
            Err(e) => {
                return report(self, format!("cannot read `{}`: {e}", target.display()));
            }
        };
        if self.seen.contains(&canonical) {
            // Included already (or a cycle back to an including file): each file counts once.
            return;
        }
        let text = match read_input(&target) {
            Ok(t) => t,
            Err(e) => return report(self, format!("cannot read `{}`: {e}", target.display())),
        };
        self.seen.push(canonical);
        self.add_file(
            SourceFile::new(target.display().to_string(), text),
            depth + 1,
        );
    }
}

#[cfg(test)]
mod input_tests {
    use super::*;

    #[test]
    fn read_input_names_the_first_bad_byte_and_the_limit() {
        let dir = std::env::temp_dir().join(format!("mln-read-input-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("bad.mln");
        std::fs::write(&p, b"P(x)\n// caf\xe9\n").unwrap();
        let e = read_input(&p).unwrap_err();
        assert_eq!(e, "not UTF-8 text: byte 11 (line 2) is not valid UTF-8");
        std::fs::write(&p, "P(x)\n").unwrap();
        assert_eq!(read_input(&p).unwrap(), "P(x)\n");
        std::fs::remove_dir_all(&dir).ok();
    }
}
