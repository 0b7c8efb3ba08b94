//! Alchemy's command lines use single-dash long flags (`-priorMean 0`, `-maxSteps 100`), which
//! clap would read as bundles of short flags. Each subcommand lists its spellings; this turns
//! them into the long options clap knows before parsing.
//!
//! Because every single-dash word is then either one of those spellings or a bundle of the
//! subcommand's switches (`-pv`), anything else is refused as typed, with the nearest known
//! flag (`-maxStep` is not read as `-m -a -x ...`). A value that starts with `-` (`-maxSteps
//! -5`, `--intrinsics -525,...`) is attached to its long option (`--samples=-5`), so clap
//! reports what is wrong with the value instead of an unexpected argument.

use std::ffi::OsString;

/// The Alchemy spellings (`-maxSteps`) of one subcommand and the long options they stand for.
pub type Spellings = &'static [(&'static str, &'static str)];

/// The arguments for clap, and the Alchemy spellings that were rewritten (as typed, as long
/// option), so that clap's errors can name the flag the user typed ([`Rewritten::as_typed`]).
pub struct Rewritten {
    /// The arguments to parse.
    pub args: Vec<OsString>,
    /// `(typed, long)` per rewritten spelling, e.g. `("-maxSteps", "--samples")`.
    pub spelled: Vec<(&'static str, &'static str)>,
}

impl Rewritten {
    /// `e` with the option it is about named as typed: `'-maxSteps (--samples <SAMPLES>)'`
    /// instead of `'--samples <SAMPLES>'`.
    pub fn as_typed(&self, mut e: clap::Error) -> clap::Error {
        use clap::error::{ContextKind, ContextValue};
        let Some(ContextValue::String(arg)) = e.get(ContextKind::InvalidArg) else {
            return e;
        };
        let option = arg.split([' ', '=']).next().unwrap_or("");
        if let Some((typed, _)) = self.spelled.iter().find(|(_, long)| *long == option) {
            let named = format!("{typed} ({arg})");
            e.insert(ContextKind::InvalidArg, ContextValue::String(named));
        }
        e
    }
}

/// Rewrites the arguments after the subcommand (the first argument after the program name)
/// for clap: Alchemy spellings become their long options, values starting with `-` are
/// attached to their long option, and an unknown single-dash word is an error naming it.
/// `command` is the whole command line (for the options each subcommand has); `tables` gives
/// the Alchemy spellings per subcommand name.
pub fn rewrite(
    args: impl IntoIterator<Item = OsString>,
    command: &clap::Command,
    tables: &[(&str, Spellings)],
) -> Result<Rewritten, clap::Error> {
    let mut args = args.into_iter();
    let mut out = Rewritten {
        args: args.by_ref().take(2).collect(),
        spelled: Vec::new(),
    };
    let sub = out.args.get(1).and_then(|s| s.to_str());
    let Some(cmd) = sub.and_then(|s| command.find_subcommand(s)) else {
        out.args.extend(args);
        return Ok(out);
    };
    let table = tables
        .iter()
        .find(|(name, _)| Some(*name) == sub)
        .map_or(&[][..], |(_, t)| *t);
    rewrite_subcommand(args, cmd, table, &mut out)?;
    Ok(out)
}

/// Whether `s` is a value rather than a flag although it starts with `-`: a negative number
/// or a list starting with one (`-5`, `-0.5`, `-525,525,...`), or a negative infinity or NaN
/// as Rust spells them (`-inf`, `-infinity`, `-nan`: the option then says what is wrong).
fn is_negative_value(s: &str) -> bool {
    let Some(rest) = s.strip_prefix('-') else {
        return false;
    };
    let word = rest.split(',').next().unwrap_or("").to_ascii_lowercase();
    rest.chars()
        .next()
        .is_some_and(|c| c.is_ascii_digit() || c == '.')
        || matches!(word.as_str(), "inf" | "infinity" | "nan")
}

/// The long option `--name` of `cmd`, if it exists and takes a value.
fn takes_value(cmd: &clap::Command, long: &str) -> bool {
    let name = long.trim_start_matches("--");
    cmd.get_arguments()
        .any(|a| a.get_long() == Some(name) && a.get_action().takes_values())
}

fn rewrite_subcommand(
    args: impl Iterator<Item = OsString>,
    cmd: &clap::Command,
    table: Spellings,
    rewritten: &mut Rewritten,
) -> Result<(), clap::Error> {
    let out = &mut rewritten.args;
    let mut args = args.peekable();
    while let Some(a) = args.next() {
        let Some(s) = a.to_str() else {
            out.push(a);
            continue;
        };
        if s == "--" {
            out.push(a);
            out.extend(args.by_ref());
            break;
        }
        let long = if let Some(&(typed, long)) = table.iter().find(|(k, _)| *k == s) {
            rewritten.spelled.push((typed, long));
            long.to_string()
        } else if s.starts_with("--") {
            s.to_string()
        } else if is_unknown_word(cmd, s) {
            return Err(unknown_flag(cmd, table, s));
        } else {
            out.push(a);
            continue;
        };
        // A value that looks like a flag is attached, so that clap judges it as a value.
        let next_is_dashed_value = args
            .peek()
            .and_then(|n| n.to_str())
            .is_some_and(is_negative_value);
        if !long.contains('=') && next_is_dashed_value && takes_value(cmd, &long) {
            let value = args.next().unwrap_or_default();
            let mut joined = OsString::from(format!("{long}="));
            joined.push(value);
            out.push(joined);
        } else {
            out.push(OsString::from(long));
        }
    }
    Ok(())
}

/// A single-dash word (`-fooBar`, `-maxStep`) that is neither a negative number nor a bundle
/// of the subcommand's switches (short flags that take no value, such as `-pv`).
fn is_unknown_word(cmd: &clap::Command, s: &str) -> bool {
    let Some(word) = s.strip_prefix('-') else {
        return false;
    };
    if word.chars().count() < 2 || word.starts_with('-') || is_negative_value(s) {
        return false;
    }
    let is_switch = |c: char| {
        cmd.get_arguments()
            .any(|a| a.get_short() == Some(c) && !a.get_action().takes_values())
            || c == 'h'
    };
    !word.chars().all(is_switch)
}

/// clap's "unexpected argument" error for `typed`, with the nearest Alchemy spelling or long
/// option, and a word on short options with an attached value (`-qSmokes`).
fn unknown_flag(cmd: &clap::Command, table: Spellings, typed: &str) -> clap::Error {
    let longs: Vec<String> = cmd
        .get_arguments()
        .filter(|a| !a.is_hide_set())
        .filter_map(|a| a.get_long().map(|l| format!("--{l}")))
        .collect();
    // Spellings are compared without their dashes, so `-output` finds `--output`.
    let bare = |s: &str| s.trim_start_matches('-').to_string();
    let candidates: Vec<(String, &str)> = table
        .iter()
        .map(|(k, _)| (bare(k), *k))
        .chain(longs.iter().map(|l| (bare(l), l.as_str())))
        .collect();
    let nearest = super::report::nearest(&bare(typed), candidates.iter().map(|(b, _)| b.as_str()))
        .and_then(|n| candidates.iter().find(|(b, _)| b == n))
        .map(|(_, original)| *original);
    let mut msg = format!("unexpected argument '{typed}' found");
    let first = typed.chars().nth(1).unwrap_or('-');
    let short_with_value = cmd
        .get_arguments()
        .find(|a| a.get_short() == Some(first) && a.get_action().takes_values());
    if let Some(n) = nearest {
        msg.push_str(&format!("\n\n  tip: a similar argument exists: '{n}'"));
    } else if let Some(a) = short_with_value {
        let rest: String = typed.chars().skip(2).collect();
        let long = a
            .get_long()
            .map(|l| format!(" (--{l})"))
            .unwrap_or_default();
        msg.push_str(&format!(
            "\n\n  tip: for -{first}{long} with the value '{rest}', write '-{first} {rest}'"
        ));
    }
    let mut cmd = cmd.clone();
    clap::Error::raw(clap::error::ErrorKind::UnknownArgument, msg).format(&mut cmd)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::{Arg, ArgAction, Command};

    fn cli() -> Command {
        Command::new("mlnc").subcommand(
            Command::new("infer")
                .arg(Arg::new("samples").long("samples"))
                .arg(Arg::new("query").short('q').long("query"))
                .arg(
                    Arg::new("gibbs")
                        .short('p')
                        .long("gibbs")
                        .action(ArgAction::SetTrue),
                )
                .arg(
                    Arg::new("verbose")
                        .short('v')
                        .long("verbose")
                        .action(ArgAction::SetTrue),
                ),
        )
    }

    const TABLE: Spellings = &[("-maxSteps", "--samples"), ("-ms", "--mcsat")];

    fn run(args: &[&str]) -> Result<Vec<String>, String> {
        rewrite(args.iter().map(OsString::from), &cli(), &[("infer", TABLE)])
            .map(|r| {
                r.args
                    .into_iter()
                    .map(|s| s.into_string().unwrap())
                    .collect()
            })
            .map_err(|e| e.to_string())
    }

    #[test]
    fn spellings_become_long_options_after_the_subcommand_only() {
        assert_eq!(
            run(&["mlnc", "infer", "-maxSteps", "5", "-pv", "-q", "P"]).unwrap(),
            ["mlnc", "infer", "--samples", "5", "-pv", "-q", "P"]
        );
        assert_eq!(run(&["mlnc", "-maxSteps"]).unwrap(), ["mlnc", "-maxSteps"]);
    }

    #[test]
    fn dashed_values_are_attached_to_their_option() {
        assert_eq!(
            run(&["mlnc", "infer", "-maxSteps", "-5"]).unwrap(),
            ["mlnc", "infer", "--samples=-5"]
        );
        assert_eq!(
            run(&["mlnc", "infer", "--samples", "-0.5,1"]).unwrap(),
            ["mlnc", "infer", "--samples=-0.5,1"]
        );
        for v in ["-inf", "-Infinity", "-nan"] {
            assert_eq!(
                run(&["mlnc", "infer", "-maxSteps", v]).unwrap(),
                ["mlnc", "infer", &format!("--samples={v}")]
            );
        }
        // A flag that merely starts like one stays a flag.
        assert!(run(&["mlnc", "infer", "-maxSteps", "-info"]).is_err());
        // A flag's own value is left alone; `--` ends the rewriting.
        assert_eq!(
            run(&["mlnc", "infer", "-q", "-5", "--", "-fooBar"]).unwrap(),
            ["mlnc", "infer", "-q", "-5", "--", "-fooBar"]
        );
    }

    #[test]
    fn unknown_words_are_reported_as_typed() {
        let e = run(&["mlnc", "infer", "-maxStep", "10"]).unwrap_err();
        assert!(e.contains("unexpected argument '-maxStep'"), "{e}");
        assert!(e.contains("similar argument exists: '-maxSteps'"), "{e}");
        let e = run(&["mlnc", "infer", "-fooBar", "3"]).unwrap_err();
        assert!(e.contains("'-fooBar'") && !e.contains("similar"), "{e}");
        let e = run(&["mlnc", "infer", "-qSmokes"]).unwrap_err();
        assert!(e.contains("write '-q Smokes'"), "{e}");
        let e = run(&["mlnc", "infer", "-gibbs"]).unwrap_err();
        assert!(e.contains("similar argument exists: '--gibbs'"), "{e}");
    }
}
