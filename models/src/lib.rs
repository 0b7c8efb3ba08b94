//! The recorded scenes and the models learned from them.
//!
//! The design learned from 40 Kinect scenes that are not public, so this crate records its
//! own: [`mod@scene`] draws table, kitchen and study scenes (1 to 6 objects placed by the
//! context's conventions, with variation and clutter), [`mod@render`] turns one into an organised
//! coloured point cloud through a Kinect-like sensor model, and [`mod@record`] runs `vision` on it
//! and writes the evidence database with the truth attached (`object(item1, Fork)`).
//! `cargo run --release -p models --example record -- --out models/data --seed 1` regenerates
//! `models/data/` byte for byte (see models/README.md).
//!
//! No model is learned here yet.

pub mod objects;
pub mod record;
pub mod render;
pub mod rng;
pub mod scene;
pub mod sdf;

pub use objects::{Kind, Material, Object, Shape};
pub use record::{Encoding, Recording, record};
pub use render::{Sensor, render};
pub use scene::{Camera, Context, Scene, generate};
