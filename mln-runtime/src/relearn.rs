//! Relearning a model's structure from recorded scenes in a `build.rs`, in the style of
//! prost-build and lalrpop: every input is reported to cargo, unchanged inputs skip learning,
//! the output is the same bytes for the same inputs, and every failure is an error naming
//! the file.
//!
//! ```no_run
//! // build.rs
//! fn main() -> Result<(), mln_runtime::relearn::RelearnError> {
//!     let out = std::path::PathBuf::from(std::env::var("OUT_DIR").unwrap());
//!     mln_runtime::relearn::Relearn::new("models/table.decl.mln")
//!         .data("data/table/")
//!         .query("object")
//!         .write_to(out.join("table.mln"))?;
//!     Ok(())
//! }
//! ```
//!
//! The hash of the inputs (declarations, every scene file, the options, and the running
//! program, which holds the learner) is kept in
//! `<output>.hash` with the hash of the output written; when both still match, learning is
//! skipped. [`RelearnError`]'s `Debug` is its message, so that `main` returning it prints a
//! plain `Error: data/table/x.db:3:1: ...` rather than a struct.

use crate::structure::{StructConfig, learn_structure};
use mln_syntax::{Database, ParseOptions};
use std::fmt;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A relearning job: declarations, scene databases, options.
#[derive(Debug, Clone)]
pub struct Relearn {
    decls: PathBuf,
    data: Vec<PathBuf>,
    cfg: StructConfig,
    cargo: bool,
}

/// What [`Relearn::write_to`] did.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Learned and wrote the model.
    Learned {
        /// The clauses kept.
        clauses: Vec<String>,
        /// Scene worlds learned from.
        worlds: usize,
        /// Seconds spent.
        seconds: f64,
    },
    /// The inputs and the output were as last time: nothing was done.
    Unchanged,
}

/// A failure, naming the file it is about.
#[derive(Clone, PartialEq)]
pub struct RelearnError {
    /// The file (or folder) concerned.
    pub file: PathBuf,
    /// What went wrong (a located parse error carries its own `file:line:column`).
    pub message: String,
}

impl fmt::Display for RelearnError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let path = self.file.display().to_string();
        if self.message.contains(&path) {
            f.write_str(&self.message)
        } else {
            write!(f, "{path}: {}", self.message)
        }
    }
}

impl fmt::Debug for RelearnError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(self, f)
    }
}

impl std::error::Error for RelearnError {}

impl From<crate::data_files::DataPathError> for RelearnError {
    fn from(e: crate::data_files::DataPathError) -> Self {
        RelearnError {
            file: e.path,
            message: e.message,
        }
    }
}

fn fail(file: &Path, message: impl Into<String>) -> RelearnError {
    RelearnError {
        file: file.to_path_buf(),
        message: message.into(),
    }
}

impl Relearn {
    /// A job learning the structure of the declarations (a `.mln` file; formulas in it are
    /// kept) with the default options of [`StructConfig`].
    pub fn new(decls: impl AsRef<Path>) -> Self {
        Relearn {
            decls: decls.as_ref().to_path_buf(),
            data: Vec::new(),
            cfg: StructConfig::default(),
            cargo: true,
        }
    }

    /// Adds training data: a `.db` file, or a folder whose `*.db` files (in name order) are
    /// all read. Every `---`-separated world is its own scene.
    pub fn data(mut self, path: impl AsRef<Path>) -> Self {
        self.data.push(path.as_ref().to_path_buf());
        self
    }

    /// Adds a query predicate (the search is focused on it).
    pub fn query(mut self, predicate: &str) -> Self {
        self.cfg.query.push(predicate.to_string());
        self
    }

    /// Changes the search options.
    pub fn options(mut self, edit: impl FnOnce(&mut StructConfig)) -> Self {
        edit(&mut self.cfg);
        self
    }

    /// Whether to print `cargo:rerun-if-changed` lines (on by default; off outside a build
    /// script, e.g. in tests).
    pub fn cargo_metadata(mut self, on: bool) -> Self {
        self.cargo = on;
        self
    }

    /// The scene files, folders expanded.
    fn scene_files(&self) -> Result<Vec<PathBuf>, RelearnError> {
        if self.data.is_empty() {
            return Err(fail(&self.decls, "no training data given (Relearn::data)"));
        }
        crate::data_files::db_files(&self.data).map_err(RelearnError::from)
    }

    /// Learns (unless nothing changed since the last call) and writes the model to `out`,
    /// with the inputs' hash beside it in `<out>.hash`.
    pub fn write_to(self, out: impl AsRef<Path>) -> Result<Outcome, RelearnError> {
        let out = out.as_ref();
        let start = Instant::now();
        if self.cargo {
            println!("cargo:rerun-if-changed={}", self.decls.display());
            for d in &self.data {
                println!("cargo:rerun-if-changed={}", d.display());
            }
        }
        let files = self.scene_files()?;
        if self.cargo {
            for f in &files {
                println!("cargo:rerun-if-changed={}", f.display());
            }
        }
        let read = |p: &Path| std::fs::read(p).map_err(|e| fail(p, format!("cannot read: {e}")));
        let decls_bytes = read(&self.decls)?;
        let mut h = Fnv::new();
        h.add(b"mlnc relearn 1");
        h.add(&decls_bytes);
        let mut texts = Vec::new();
        for f in &files {
            let bytes = read(f)?;
            h.add(f.file_name().map_or(&[][..], |n| n.as_encoded_bytes()));
            h.add(&bytes);
            texts.push(bytes);
        }
        h.add(format!("{:?}", self.cfg).as_bytes());
        // The learner itself is an input: a build script is rebuilt when mln-runtime changes,
        // and a changed learner may learn another model from the same scenes.
        if let Some(exe) = std::env::current_exe()
            .ok()
            .and_then(|p| std::fs::read(p).ok())
        {
            h.add(&exe);
        }
        let inputs = h.finish();
        let stamp_path = PathBuf::from(format!("{}.hash", out.display()));
        if let (Ok(stamp), Ok(old)) = (std::fs::read_to_string(&stamp_path), std::fs::read(out)) {
            let mut ho = Fnv::new();
            ho.add(&old);
            if stamp.trim() == format!("inputs {inputs:016x} output {:016x}", ho.finish()) {
                return Ok(Outcome::Unchanged);
            }
        }
        let decls_text = String::from_utf8(decls_bytes)
            .map_err(|_| fail(&self.decls, "the declarations are not UTF-8 text"))?;
        let path_text = self.decls.display().to_string();
        let model = mln_syntax::parse_model(&decls_text, &path_text, &ParseOptions::default())
            .map_err(|e| fail(&self.decls, e.to_string()))?;
        let mut worlds: Vec<Database> = Vec::new();
        for (f, bytes) in files.iter().zip(texts) {
            let text = String::from_utf8(bytes).map_err(|_| fail(f, "not UTF-8 text"))?;
            let dbs = mln_syntax::parse_databases(&model, &text, &f.display().to_string())
                .map_err(|e| fail(f, e.to_string()))?;
            worlds.extend(dbs);
        }
        let r = learn_structure(&model, &worlds, &self.cfg, &|_| {})
            .map_err(|e| fail(&self.decls, format!("structure learning failed: {e}")))?;
        if r.timed_out {
            return Err(fail(
                &self.decls,
                "structure learning reached its time limit; raise it (Relearn::options) or \
                 give fewer scenes",
            ));
        }
        let text = mln_syntax::print_model(&r.model);
        if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| fail(dir, format!("cannot create: {e}")))?;
        }
        // Written whole, then renamed: a failed build never leaves half a model behind.
        let tmp = PathBuf::from(format!("{}.tmp", out.display()));
        std::fs::write(&tmp, &text).map_err(|e| fail(&tmp, format!("cannot write: {e}")))?;
        std::fs::rename(&tmp, out).map_err(|e| fail(out, format!("cannot write: {e}")))?;
        let mut ho = Fnv::new();
        ho.add(text.as_bytes());
        let stamp = format!("inputs {inputs:016x} output {:016x}\n", ho.finish());
        std::fs::write(&stamp_path, stamp)
            .map_err(|e| fail(&stamp_path, format!("cannot write: {e}")))?;
        Ok(Outcome::Learned {
            clauses: r.clauses,
            worlds: worlds.len(),
            seconds: start.elapsed().as_secs_f64(),
        })
    }
}

/// 64-bit FNV-1a over length-prefixed parts (so that moving bytes between parts changes it).
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    fn add(&mut self, bytes: &[u8]) {
        for &b in (bytes.len() as u64).to_le_bytes().iter().chain(bytes) {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }
    fn finish(&self) -> u64 {
        self.0
    }
}
