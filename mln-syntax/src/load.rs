//! Reading a model from files: `#include` resolution, then the checker.

use crate::ParseOptions;
use crate::ast::{Item, MlnFile};
use crate::check::{SourcedItem, check};
use crate::error::{Diagnostic, Diagnostics, Error};
use crate::model::Model;
use crate::parser::parse_mln;
use crate::span::{FileId, SourceFile, Span};
use std::path::{Path, PathBuf};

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
    let text = std::fs::read_to_string(path)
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
        let text = match std::fs::read_to_string(&target) {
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
