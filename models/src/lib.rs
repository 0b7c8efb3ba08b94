//! The recorded scenes and the models learned from them.
//!
//! The design learned from 40 Kinect scenes that are not public, so this crate records its
//! own: [`mod@scene`] draws table, kitchen and study scenes (1 to 6 objects placed by the
//! context's conventions, with variation and clutter), [`mod@render`] turns one into an organised
//! coloured point cloud through a Kinect-like sensor model, and [`mod@record`] runs `vision` on it
//! and writes the evidence database with the truth attached (`object(item1, Fork)`).
//! [`mod@tabletop`] draws a second kind of table scene, what real Kinect tabletop captures show
//! (packaging boxes, books, cups, bowls, tubs, cans and tins, side by side, occluding each
//! other and stacked, seen by a robot's or a handheld sensor with flying pixels), recorded as
//! `tabletop_<nnn>.db` with `scene(Table)`.
//! `cargo run --release -p models --example record -- --out models/data --seed 1` regenerates
//! `models/data/` byte for byte (see models/README.md).
//!
//! The build script relearns one object model per context and one over all contexts from
//! those scenes (structure and weights, focused on `object`, each item's class from its own
//! and its neighbours' evidence), and `mln!` compiles each into a
//! typed module: [`table::Model`], [`kitchen::Model`], [`study::Model`] and [`all::Model`].
//! Their learned text is [`table::SOURCE`] and so on.
//!
//! A class is a variant of the model's `Kind` enum, so a query for a class the model does not
//! know is a compile error:
//!
//! ```
//! let fork = models::table::Kind::Fork;
//! assert_eq!(fork.to_string(), "Fork");
//! ```
//!
//! ```compile_fail,E0599
//! let spork = models::table::Kind::Spork; // no such class: error[E0599]
//! ```
//!
//! (The same for a query, with the compiler's message, is the trybuild case
//! `mln-runtime/tests/ui/unknown_class_in_query.rs`.)

pub mod classify;
pub mod objects;
pub mod real;
pub mod real_eval;
pub mod recipe;
pub mod record;
pub mod render;
pub mod rng;
pub mod scene;
pub mod sdf;
pub mod tabletop;

/// A recorded table scene bundled with mlnc (`data/clouds/table_000.pcd`: a plate, a bowl, a
/// cup and a knife; `data/index.tsv` lists each scene's objects and segments), as `(name, PCD
/// bytes)`: what `cargo run --release` classifies.
pub const BUNDLED_CAPTURE: (&str, &[u8]) = (
    "models/data/clouds/table_000.pcd",
    include_bytes!("../data/clouds/table_000.pcd"),
);

pub use objects::{Kind, Material, Object, Shape};
pub use record::{Encoding, Recording, record};
pub use render::{Sensor, render};
pub use scene::{Camera, Context, Scene, Setting, generate};

mln_runtime::mln!(
    /// The table model, for a tabletop robot: learned from the set-table scenes (plates,
    /// bowls, cups, glasses, cutlery), the tabletop scenes (boxes, books, cups, bowls, tubs,
    /// and objects of no class as `Other`) and the real recordings (`data/real/`,
    /// `MLNC_SCENES`).
    pub mod table = out_dir "table.mln", query = [object]
);
mln_runtime::mln!(
    /// The kitchen model (pots, pans, spatulas, bowls), learned from the kitchen scenes.
    pub mod kitchen = out_dir "kitchen.mln", query = [object]
);
mln_runtime::mln!(
    /// The study model (books, pens, cups), learned from the study scenes.
    pub mod study = out_dir "study.mln", query = [object]
);
mln_runtime::mln!(
    /// One model over every context, with the context as `scene(Table|Kitchen|Study)` evidence.
    pub mod all = out_dir "all.mln", query = [object]
);
