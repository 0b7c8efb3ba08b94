//! Relearns the object models from the recorded scenes (`data/scenes/*.db`, and for the models
//! a tabletop robot uses the real recordings of `data/real/` and of the folders in
//! `MLNC_SCENES`) with the structure learner (clauses of one query atom: an item's class from
//! its own evidence and its neighbours'), into `OUT_DIR`; `src/lib.rs` compiles each with
//! `mln!`. Which scenes and which settings is `src/recipe.rs`, shared with cross validation.
//! Unchanged inputs skip learning (the relearn API keeps a hash beside each output), so an
//! unchanged rebuild costs milliseconds.

#[path = "src/recipe.rs"]
mod recipe;

use mln_runtime::data_files::db_files_in;
use mln_runtime::relearn::{Outcome, Relearn, RelearnError};
use std::path::{Path, PathBuf};

fn main() {
    if let Err(e) = run() {
        // A build error names the file; no backtrace.
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

/// The real recordings' scene files: `data/real/` (when present) and each folder of
/// `MLNC_SCENES`, which must exist and hold scenes.
fn real_scenes() -> Result<Vec<PathBuf>, RelearnError> {
    let mut files = Vec::new();
    let ours = Path::new(recipe::REAL_SCENES);
    if ours.is_dir() {
        // (A path that does not exist would rerun this script on every build.)
        println!("cargo:rerun-if-changed={}", ours.display());
        // A folder without scenes adds none.
        files.extend(db_files_in(ours).unwrap_or_default());
    } else {
        println!("cargo:rerun-if-changed=data");
    }
    println!("cargo:rerun-if-env-changed={}", recipe::USER_SCENES);
    if let Some(dirs) = std::env::var_os(recipe::USER_SCENES) {
        for dir in std::env::split_paths(&dirs).filter(|d| !d.as_os_str().is_empty()) {
            if dir.is_relative() {
                return Err(RelearnError {
                    file: dir.clone(),
                    message: format!(
                        "{} takes absolute paths (a build script runs in models/, not where                          cargo was started)",
                        recipe::USER_SCENES
                    ),
                });
            }
            println!("cargo:rerun-if-changed={}", dir.display());
            let found = db_files_in(&dir).map_err(|e| RelearnError {
                file: dir.clone(),
                message: format!("{} names it: {}", recipe::USER_SCENES, e.message),
            })?;
            files.extend(found);
        }
    }
    Ok(files)
}

fn run() -> Result<(), RelearnError> {
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    let scenes_dir = Path::new("data/scenes");
    // A scene added or removed changes the folder.
    println!("cargo:rerun-if-changed={}", scenes_dir.display());
    let scenes = db_files_in(scenes_dir)?;
    let real = real_scenes()?;
    // The models learn one after the other: the learner already scores candidates on every
    // core, and one at a time keeps the peak memory of a build low.
    for r in &recipe::MODELS {
        let mut job = Relearn::new("data/decls.mln")
            .query("object")
            .options(|c| recipe::configure(r, c));
        let mut n = 0;
        for f in scenes.iter().filter(|f| {
            let file = f.file_name().and_then(|n| n.to_str()).unwrap_or("");
            recipe::takes(r, file)
        }) {
            job = job.data(f);
            n += 1;
        }
        if n == 0 {
            return Err(RelearnError {
                file: scenes_dir.to_path_buf(),
                message: format!(
                    "no scenes for the `{}` model ({})",
                    r.name,
                    r.prefixes.join(", ")
                ),
            });
        }
        let mut n_real = 0;
        if r.real {
            for f in &real {
                job = job.data(f);
                n_real += 1;
            }
        }
        let target = out.join(format!("{}.mln", r.name));
        // What was learned, and how long it took, goes beside the model (cargo replays a
        // build script's warnings on later builds, so they would claim a relearning that did
        // not happen).
        if let Outcome::Learned {
            clauses, seconds, ..
        } = job.write_to(&target)?
        {
            let log = out.join(format!("{}.log", r.name));
            let text = format!(
                "relearned the {} model from {n} simulated and {n_real} real scenes in {seconds:.1} s:\n{}\n",
                r.name,
                clauses.join("\n")
            );
            std::fs::write(&log, text).map_err(|e| RelearnError {
                file: log.clone(),
                message: format!("cannot write: {e}"),
            })?;
        }
    }
    Ok(())
}
