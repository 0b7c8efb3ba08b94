//! ARCHITECTURE.md stays true to the workspace: the crates sit at the top level, as the design
//! draws them, and every member crate appears in the code map.

use std::path::Path;

/// The top level the design names, in its order: a reader's first listing is the architecture.
const DESIGN_LAYOUT: [&str; 8] = [
    "Cargo.toml",
    "mln-syntax",
    "mln-runtime",
    "mln-macros",
    "vision",
    "models",
    "tests",
    "benches",
];

fn workspace_members(manifest: &str) -> Vec<&str> {
    let members_start = manifest.find("members = [").expect("a members list");
    let members_end = members_start + manifest[members_start..].find(']').expect("end of members");
    manifest[members_start..members_end]
        .split('"')
        .skip(1)
        .step_by(2)
        .collect()
}

#[test]
fn the_design_layout_is_the_top_level() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for entry in DESIGN_LAYOUT {
        assert!(root.join(entry).exists(), "{entry} is not at the top level");
    }
    assert!(
        !root.join("crates").exists(),
        "crates/ is back: members belong at the top level"
    );
}

#[test]
fn every_workspace_member_is_a_top_level_crate_in_the_code_map() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let manifest = std::fs::read_to_string(root.join("Cargo.toml")).expect("Cargo.toml");
    let architecture =
        std::fs::read_to_string(root.join("ARCHITECTURE.md")).expect("ARCHITECTURE.md");
    let members = workspace_members(&manifest);
    assert!(members.len() >= 5, "members: {members:?}");
    for member in members {
        assert!(
            !member.contains('/'),
            "{member} is nested: members sit at the top level"
        );
        assert!(
            root.join(member).join("Cargo.toml").exists(),
            "{member} has no manifest"
        );
        assert!(
            architecture.contains(&format!("`{member}`")),
            "ARCHITECTURE.md's code map does not name `{member}`"
        );
    }
}
