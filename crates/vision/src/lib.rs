//! Point-cloud I/O, RANSAC shape fitting, segmentation and spatial-relation extraction: turns a
//! sensor capture into MLN evidence.
//!
//! Architecture invariant: vision depends on no MLN crate; it writes evidence as text.
