//! Compile-time behaviour of `mln!`: what a misuse looks like to the user (trybuild).
//! One file per misuse in `tests/ui/`, each with its expected `.stderr`.
//!
//! It lives in mln-runtime, not in the root package, because trybuild checks the cases in a
//! crate of its own that depends on this package and all its dev-dependencies: here that is
//! mln-runtime's small tree, not the CLI's (vision, clap, criterion, ...).

#[test]
fn ui() {
    // trybuild builds the cases in `<target>/tests/trybuild/mln-runtime/`, whose
    // CARGO_MANIFEST_DIR is where `mln!` resolves `"broken.mln"`: put the broken file there.
    let tmp = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    let project = tmp.parent().unwrap().join("tests/trybuild/mln-runtime");
    std::fs::create_dir_all(&project).unwrap();
    std::fs::copy(
        concat!(env!("CARGO_MANIFEST_DIR"), "/tests/ui/broken.mln"),
        project.join("broken.mln"),
    )
    .unwrap();
    let t = trybuild::TestCases::new();
    t.compile_fail("tests/ui/*.rs");
}
