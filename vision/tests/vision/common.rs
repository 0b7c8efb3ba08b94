//! Shared helpers of the vision integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

/// The shared captures: `../shared/data/pointclouds` beside the repository (override with
/// `MLNC_POINTCLOUDS`).
pub fn data_dir() -> PathBuf {
    if let Ok(d) = std::env::var("MLNC_POINTCLOUDS") {
        return PathBuf::from(d);
    }
    let here = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    for up in here.ancestors() {
        let cand = up.join("shared/data/pointclouds");
        if cand.join("README.md").exists() {
            return cand;
        }
    }
    here.join("../../shared/data/pointclouds")
}

/// A capture by file name.
pub fn capture(name: &str) -> PathBuf {
    data_dir().join(name)
}

/// Every `.pcd` capture, sorted.
pub fn all_pcds() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(data_dir())
        .expect("shared point clouds present")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "pcd"))
        .collect();
    v.sort();
    v
}
