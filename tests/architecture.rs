//! ARCHITECTURE.md stays true to the workspace: every member crate appears in its code map.

use std::path::Path;

#[test]
fn every_workspace_member_is_in_the_code_map() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let manifest = std::fs::read_to_string(root.join("Cargo.toml")).expect("Cargo.toml");
    let architecture =
        std::fs::read_to_string(root.join("ARCHITECTURE.md")).expect("ARCHITECTURE.md");
    let members_start = manifest.find("members = [").expect("a members list");
    let members_end = members_start + manifest[members_start..].find(']').expect("end of members");
    let members: Vec<&str> = manifest[members_start..members_end]
        .split('"')
        .skip(1)
        .step_by(2)
        .collect();
    assert!(members.len() >= 5, "members: {members:?}");
    for member in members {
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
