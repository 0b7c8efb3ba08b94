//! How the object models are learned: which recorded scenes each model learns from, and the
//! structure learner's settings. `build.rs` includes this file (`#[path]`), and cross
//! validation over labelled captures (`mlnc eval --captures --folds`) learns each fold with
//! the same recipe (the simulated scenes, and the real captures outside the fold in place of
//! the shipped real scenes), so that a cross-validated figure is one of a model learned as the
//! shipped one is.

use mln_runtime::structure::StructConfig;

/// One learned model.
#[derive(Debug, Clone, Copy)]
pub struct Recipe {
    /// The model's name (`table` learns `table.mln`).
    pub name: &'static str,
    /// The simulated scenes it learns from: the file-name prefixes in `data/scenes/`.
    pub prefixes: &'static [&'static str],
    /// Whether it also learns from the real recordings (`data/real/`, and the folders of
    /// [`USER_SCENES`]): the models a tabletop robot uses.
    pub real: bool,
    /// The most clauses the search adds besides the class prior and the unit templates. The
    /// search stops earlier when no clause gains on the held-out scenes; the bound keeps a
    /// bigger corpus's build bounded.
    pub max_clauses: usize,
}

/// The models, in build order.
pub const MODELS: [Recipe; 4] = [
    // A robot's table holds whatever people leave on it: the table model learns from every
    // simulated scene as well as the real ones (with the set-table and tabletop scenes alone,
    // it scored 0.700 on held-out simulated set tables, the model over every scene 0.850).
    Recipe {
        name: "table",
        prefixes: &["table_", "tabletop_", "kitchen_", "study_"],
        real: true,
        max_clauses: 16,
    },
    Recipe {
        name: "kitchen",
        prefixes: &["kitchen_"],
        real: false,
        max_clauses: 12,
    },
    Recipe {
        name: "study",
        prefixes: &["study_"],
        real: false,
        max_clauses: 12,
    },
    Recipe {
        name: "all",
        prefixes: &["table_", "tabletop_", "kitchen_", "study_"],
        real: true,
        max_clauses: 12,
    },
];

/// The folder (relative to the `models` crate) of the real recordings' training scenes,
/// derived from `../shared/data/real/` by `mlnc record` (README.md, "Your own recordings"). The
/// build works without it.
pub const REAL_SCENES: &str = "data/real";

/// The environment variable that adds a user's own recorded scenes (folders of `.db` files
/// written by `mlnc record`, absolute paths separated as in `PATH`) to the models that learn
/// from real recordings.
pub const USER_SCENES: &str = "MLNC_SCENES";

/// Whether a scene file (by its name) is one of `recipe`'s simulated scenes.
pub fn takes(recipe: &Recipe, file_name: &str) -> bool {
    recipe.prefixes.iter().any(|p| file_name.starts_with(p))
}

/// The structure learner's settings for `recipe`.
pub fn configure(recipe: &Recipe, c: &mut StructConfig) {
    c.max_clauses = recipe.max_clauses;
    // Context through the neighbours' evidence, not their classes: the pseudo-likelihood
    // that scores and weights linked clauses conditions on the neighbours' true classes and
    // overstates the coupling once all are unknown (kitchen, 5 folds: 0.287 with the linked
    // clauses, 0.498 without).
    c.link_query_atoms = false;
}
