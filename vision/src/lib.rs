//! Point-cloud I/O, RANSAC shape fitting, segmentation, size measures and spatial-relation
//! extraction: turns a sensor capture into MLN evidence.
//!
//! Architecture invariant: vision depends on no MLN crate; it writes evidence as text.

// Index loops over parallel per-point and per-pixel arrays read more clearly than zipped
// iterators in this numeric code.
#![allow(clippy::needless_range_loop)]

pub mod cloud;
pub mod depth;
pub mod eval;
pub mod evidence;
mod font;
pub mod geom;
pub mod grid;
pub mod lzf;
pub mod normals;
pub mod parts;
pub mod pcd;
pub mod pipeline;
pub mod ransac;
pub mod relations;
pub mod render;
pub mod segment;
pub mod shapes;
pub mod size;

pub use cloud::PointCloud;
pub use pcd::{PcdError, PcdFormat, read_pcd, write_pcd};
pub use pipeline::{PerceiveParams, Perception, perceive};
