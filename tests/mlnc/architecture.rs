//! ARCHITECTURE.md stays true to the workspace: the crates sit at the top level (no `crates/`
//! folder), every member crate appears in the code map, and every file it names exists.

use std::path::Path;

/// The top level: a reader's first listing of the repository shows the architecture.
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
        // The one exception: bench-only support crates live beside the benches they serve
        // (`benches/ceiling-c`, the C ceiling), outside the product's layout.
        let bench_support =
            member.starts_with("benches/") && !member["benches/".len()..].contains('/');
        assert!(
            !member.contains('/') || bench_support,
            "{member} is nested: members sit at the top level"
        );
        assert!(
            root.join(member).join("Cargo.toml").exists(),
            "{member} has no manifest"
        );
        assert!(
            architecture.contains(&format!("`{member}`"))
                || architecture.contains(&format!("`{member}/`")),
            "ARCHITECTURE.md's code map does not name `{member}`"
        );
    }
}

/// Every name of a file in `dir` and below, skipping `target` and hidden folders.
fn file_names(dir: &Path, out: &mut Vec<String>) {
    for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let path = entry.path();
        let name = entry.file_name().to_string_lossy().into_owned();
        if path.is_dir() {
            if name != "target" && !name.starts_with('.') {
                file_names(&path, out);
            }
        } else {
            out.push(name);
        }
    }
}

#[test]
fn every_file_architecture_md_names_exists() {
    // rapier's lesson: a document that names folders which are gone misleads. A path is looked
    // up from the root, a member crate, or a member's `src/`; a bare file name anywhere.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let manifest = std::fs::read_to_string(root.join("Cargo.toml")).expect("Cargo.toml");
    let architecture =
        std::fs::read_to_string(root.join("ARCHITECTURE.md")).expect("ARCHITECTURE.md");
    let members = workspace_members(&manifest);
    let mut names = Vec::new();
    file_names(root, &mut names);
    let is_path_char = |c: char| c.is_ascii_alphanumeric() || "_./-".contains(c);
    let mut checked = 0;
    for (k, quoted) in architecture.split('`').enumerate() {
        let is_file = [".rs", ".md", ".toml"].iter().any(|e| quoted.ends_with(e));
        if k % 2 == 0 || !(is_file || quoted.ends_with('/')) || !quoted.chars().all(is_path_char) {
            continue;
        }
        checked += 1;
        let found = if quoted.contains('/') {
            let p = quoted.trim_end_matches('/');
            root.join(p).exists()
                || members.iter().any(|m| {
                    root.join(m).join(p).exists() || root.join(m).join("src").join(p).exists()
                })
        } else {
            names.iter().any(|n| n == quoted)
        };
        assert!(
            found,
            "ARCHITECTURE.md names `{quoted}`, which does not exist"
        );
    }
    assert!(
        checked > 50,
        "only {checked} file names found in ARCHITECTURE.md"
    );
}

/// The README's build-time relearning snippets are what `models/` really builds: its `mln!`
/// line is in `models/src/lib.rs`, its `Relearn` calls in `models/build.rs`, and every line of
/// its classification snippet in `models/examples/classify.rs` (which `cargo test` builds), so
/// a change there that the README does not follow fails here.
#[test]
fn the_readme_relearning_snippets_are_what_models_builds() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let read = |p: &str| std::fs::read_to_string(root.join(p)).unwrap();
    let squash = |s: &str| s.split_whitespace().collect::<String>();
    let readme = read("README.md");
    let section = &readme[readme
        .find("`models/build.rs` is the complete example")
        .unwrap()..];
    let blocks: Vec<&str> = section
        .split("```rust,ignore")
        .skip(1)
        .map(|b| &b[..b.find("```").unwrap()])
        .collect();
    assert_eq!(
        blocks.len(),
        2,
        "the build.rs and the classification snippets"
    );
    let code_lines = |b: &str| -> Vec<String> {
        b.lines()
            .map(|l| l.split(" //").next().unwrap().trim().to_string())
            .filter(|l| !l.is_empty() && !l.starts_with("//"))
            .collect()
    };
    // Comments (the modules' doc comments inside the `mln!` calls) aside.
    let uncommented = |s: &str| -> String {
        s.lines()
            .filter(|l| !l.trim_start().starts_with("//"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    let lib = squash(&uncommented(&read("models/src/lib.rs")));
    let build = squash(&read("models/build.rs"));
    let example = squash(&read("models/examples/classify.rs"));
    let (first, second) = (blocks[0], blocks[1]);
    let mln_line = code_lines(first)
        .into_iter()
        .find(|l| l.starts_with("mln_runtime::mln!"))
        .expect("the snippet's mln! line");
    assert!(
        lib.contains(&squash(&mln_line)),
        "not in models/src/lib.rs: {mln_line}"
    );
    for call in [
        "Relearn::new(\"data/decls.mln\")",
        ".query(\"object\")",
        ".write_to(",
    ] {
        assert!(first.contains(call) && build.contains(call), "{call}");
    }
    let lines = code_lines(second);
    assert!(lines.len() >= 10);
    for line in lines {
        assert!(
            example.contains(&squash(&line)),
            "README line not in models/examples/classify.rs: {line}"
        );
    }
}
