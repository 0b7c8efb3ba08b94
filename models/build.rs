//! Relearns the object models from the recorded scenes (`data/scenes/*.db`) with the
//! structure learner (clauses of one query atom: an item's class from its own evidence and
//! its neighbours'), one per context and one over all of them, into `OUT_DIR`; `src/lib.rs`
//! compiles each with `mln!`. Unchanged inputs skip learning (the relearn API keeps a hash
//! beside each output), so an unchanged rebuild costs milliseconds.

use mln_runtime::data_files::db_files_in;
use mln_runtime::relearn::{Outcome, Relearn, RelearnError};
use std::path::{Path, PathBuf};

/// The models: the name of the output, the scene-file prefixes it learns from, and the most
/// clauses the search adds (besides the class prior and the unit templates). The search
/// stops earlier when no clause gains `min_gain` on the held-out scenes (on the recorded
/// corpus after 4-8 clauses); the bound keeps a bigger corpus's build bounded.
const MODELS: [(&str, &[&str], usize); 4] = [
    ("table", &["table_"], 12),
    ("kitchen", &["kitchen_"], 12),
    ("study", &["study_"], 12),
    ("all", &["table_", "kitchen_", "study_"], 12),
];

fn main() {
    if let Err(e) = run() {
        // A build error names the file; no backtrace.
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), RelearnError> {
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    let scenes_dir = Path::new("data/scenes");
    // A scene added or removed changes the folder.
    println!("cargo:rerun-if-changed={}", scenes_dir.display());
    let scenes = db_files_in(scenes_dir)?;
    // The models learn one after the other: the learner already scores candidates on every
    // core, and one at a time keeps the peak memory of a build low.
    for (name, prefixes, max_clauses) in MODELS {
        let mut job = Relearn::new("data/decls.mln").query("object").options(|c| {
            c.max_clauses = max_clauses;
            // Context through the neighbours' evidence, not their classes: the
            // pseudo-likelihood that scores and weights linked clauses conditions on the
            // neighbours' true classes and overstates the coupling once all are unknown
            // (kitchen, 5 folds: 0.287 with the linked clauses, 0.498 without).
            c.link_query_atoms = false;
        });
        let mut n = 0;
        for f in scenes.iter().filter(|f| {
            let file = f.file_name().and_then(|n| n.to_str()).unwrap_or("");
            prefixes.iter().any(|p| file.starts_with(p))
        }) {
            job = job.data(f);
            n += 1;
        }
        if n == 0 {
            return Err(RelearnError {
                file: scenes_dir.to_path_buf(),
                message: format!("no scenes for the `{name}` model ({})", prefixes.join(", ")),
            });
        }
        let target = out.join(format!("{name}.mln"));
        // What was learned, and how long it took, goes beside the model (cargo replays a
        // build script's warnings on later builds, so they would claim a relearning that did
        // not happen).
        if let Outcome::Learned {
            clauses, seconds, ..
        } = job.write_to(&target)?
        {
            let log = out.join(format!("{name}.log"));
            let text = format!(
                "relearned the {name} model from {n} scenes in {seconds:.1} s:\n{}\n",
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
