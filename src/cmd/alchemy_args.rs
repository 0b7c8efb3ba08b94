//! Alchemy's command lines use single-dash long flags (`-priorMean 0`, `-maxSteps 100`), which
//! clap would read as bundles of short flags. Each subcommand lists its spellings; this turns
//! them into the long options clap knows before parsing.

use std::ffi::OsString;

/// Rewrites, in the arguments after the subcommand `subcommand`, every argument equal to a
/// key of `table` into its value; everything else (values such as `-5` included) is kept.
pub fn rewrite(
    args: impl IntoIterator<Item = OsString>,
    subcommand: &str,
    table: &[(&str, &str)],
) -> Vec<OsString> {
    let mut out = Vec::new();
    let mut inside = false;
    for a in args {
        if !inside {
            inside = a == subcommand;
            out.push(a);
            continue;
        }
        let mapped = a
            .to_str()
            .and_then(|s| table.iter().find(|(k, _)| *k == s))
            .map(|(_, long)| OsString::from(*long));
        out.push(mapped.unwrap_or(a));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_after_the_subcommand() {
        let args = ["mlnc", "-x", "learnwts", "-x", "-5", "-y"].map(OsString::from);
        let out = rewrite(args, "learnwts", &[("-x", "--ex")]);
        assert_eq!(
            out,
            ["mlnc", "-x", "learnwts", "--ex", "-5", "-y"].map(OsString::from)
        );
    }
}
