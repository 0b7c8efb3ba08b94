//! Fuzzing the command line's option parsing ([`crate::parse`]: the Alchemy rewrite, then
//! clap with the numeric validators): random argument lists built from every subcommand's
//! own flags and Alchemy spellings, misspelt and unknown ones, and values such as negative
//! numbers, `nan`, `inf`, overflowing counts, empty strings and bytes that are not UTF-8.
//!
//! Each list must parse without a panic into options whose numbers are all finite, or fail
//! with an `error: ` that names what it is about (the flag or value as typed). 1,500 cases
//! run in `cargo test` (about a second); `MLN_FUZZ_SECONDS=600` keeps fuzzing for that long.

use crate::{ALCHEMY_SPELLINGS, Cli, parse};
use clap::CommandFactory;
use clap::error::ErrorKind;
use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestError, TestRunner};
use std::cell::RefCell;
use std::ffi::OsString;
use std::os::unix::ffi::OsStringExt;
use std::time::{Duration, Instant};

const SUBCOMMANDS: &[&str] = &[
    "check",
    "infer",
    "learnwts",
    "learnstruct",
    "perceive",
    "eval",
    "label",
    "record",
    "help",
];

/// Values that options have misread before: signs, non-finite numbers, overflow, lists,
/// empty and odd words.
const VALUES: &[&str] = &[
    "0",
    "1",
    "5",
    "-5",
    "-0",
    "-0.5",
    ".5",
    "-.5",
    "1e400",
    "-1e400",
    "1e-400",
    "nan",
    "NaN",
    "-nan",
    "inf",
    "-inf",
    "infinity",
    "-Infinity",
    "18446744073709551616",
    "99999999999999999999999",
    "4294967296",
    "1025",
    "1000000",
    "0x10",
    "1_000",
    "5,6",
    "-525,525,319.5,239.5",
    "525,525,nan,1",
    "90s",
    "1e30",
    "10m",
    "-1s",
    "Smokes",
    "Smokes(Anna)",
    "R(x,",
    "m.mln",
    "e.db",
    "",
    " ",
    "-",
    "--",
    "---",
    "-=",
    "=",
    "é",
    "per-formula",
    "alchemy",
    "cll",
    "bpll",
    "structure",
];

/// The words a subcommand knows: its long options (`--samples`), short ones (`-q`) and
/// Alchemy spellings (`-maxSteps`).
fn flags_of(name: &str) -> Vec<String> {
    let cmd = Cli::command();
    let Some(sub) = cmd.find_subcommand(name) else {
        return Vec::new();
    };
    let mut out: Vec<String> = sub
        .get_arguments()
        .flat_map(|a| {
            let long = a.get_long().map(|l| format!("--{l}"));
            let short = a.get_short().map(|c| format!("-{c}"));
            long.into_iter().chain(short)
        })
        .collect();
    out.extend(["--help".into(), "-h".into()]);
    for (sub_name, table) in ALCHEMY_SPELLINGS {
        if *sub_name == name {
            out.extend(table.iter().map(|(typed, _)| typed.to_string()));
        }
    }
    out
}

/// One word of an argument list, as generated (kept symbolic for readable shrinking).
#[derive(Clone, Debug)]
enum Word {
    /// A flag of the subcommand, by index (modulo the count).
    Flag(usize),
    /// A flag of the subcommand with one edit: (flag, edit kind, position).
    Misspelt(usize, u8, usize),
    /// A flag with `=` and a value attached.
    Attached(usize, usize),
    /// A value from [`VALUES`].
    Value(usize),
    /// Random text.
    Text(String),
    /// Bytes that are not UTF-8.
    Bytes(Vec<u8>),
}

fn word() -> impl Strategy<Value = Word> {
    prop_oneof![
        4 => any::<usize>().prop_map(Word::Flag),
        2 => (any::<usize>(), 0u8..4, any::<usize>()).prop_map(|(f, k, p)| Word::Misspelt(f, k, p)),
        1 => (any::<usize>(), any::<usize>()).prop_map(|(f, v)| Word::Attached(f, v)),
        4 => any::<usize>().prop_map(Word::Value),
        1 => "-{0,2}[a-zA-Z0-9.,=_+()-]{0,10}".prop_map(Word::Text),
        1 => proptest::collection::vec(any::<u8>(), 1..6)
            .prop_map(|mut b| {
                b.push(0xff);
                Word::Bytes(b)
            }),
    ]
}

/// `flag` with one edit: a character dropped, doubled, swapped with the next, or the flag's
/// dashes changed (`-maxSteps` <-> `--maxSteps`).
fn misspell(flag: &str, kind: u8, pos: usize) -> String {
    let mut c: Vec<char> = flag.chars().collect();
    let i = 1 + pos % c.len().saturating_sub(1).max(1);
    match kind {
        0 if i < c.len() => {
            c.remove(i);
        }
        1 if i < c.len() => c.insert(i, c[i]),
        2 if i + 1 < c.len() => c.swap(i, i + 1),
        _ => {
            return match flag.strip_prefix("--") {
                Some(rest) => format!("-{rest}"),
                None => format!("-{flag}"),
            };
        }
    }
    c.into_iter().collect()
}

fn render(words: &[Word], flags: &[String]) -> Vec<OsString> {
    let flag = |i: usize| flags[i % flags.len()].clone();
    words
        .iter()
        .map(|w| match w {
            Word::Flag(i) => OsString::from(flag(*i)),
            Word::Misspelt(i, k, p) => OsString::from(misspell(&flag(*i), *k, *p)),
            Word::Attached(i, v) => {
                OsString::from(format!("{}={}", flag(*i), VALUES[v % VALUES.len()]))
            }
            Word::Value(v) => OsString::from(VALUES[v % VALUES.len()]),
            Word::Text(t) => OsString::from(t),
            Word::Bytes(b) => OsString::from_vec(b.clone()),
        })
        .collect()
}

/// The pieces of the typed words an error may name: each word, and its parts around `=`.
fn typed_pieces(args: &[OsString]) -> Vec<String> {
    let mut out = Vec::new();
    for a in args.iter().filter_map(|a| a.to_str()) {
        out.push(a.to_string());
        out.extend(a.split('=').map(str::to_string));
    }
    out.retain(|p| !p.trim().is_empty());
    out
}

/// A non-finite number in a parsed option's debug form (`: NaN`, `Some(inf)`, `[-inf`),
/// never a string (which is quoted).
fn non_finite(debug: &str) -> Option<&'static str> {
    for n in ["NaN", "inf", "-inf"] {
        for before in [": ", "(", "[", ", "] {
            for after in [",", ")", "]", " ", "\n"] {
                if debug.contains(&format!("{before}{n}{after}")) {
                    return Some(n);
                }
            }
        }
    }
    None
}

fn check(command: &mut clap::Command, args: Vec<OsString>) -> Result<(), TestCaseError> {
    let typed = typed_pieces(&args[1..]);
    match parse(command, args.clone()) {
        Ok(cli) => {
            let debug = format!("{:?}", cli.command);
            if let Some(n) = non_finite(&debug) {
                return Err(TestCaseError::fail(format!(
                    "{args:?} parsed with a {n} option:\n{debug}"
                )));
            }
        }
        Err(e) => {
            let kind = e.kind();
            let text = e.render().to_string();
            if matches!(kind, ErrorKind::DisplayHelp | ErrorKind::DisplayVersion)
                || kind == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            {
                return Ok(());
            }
            prop_assert!(text.starts_with("error: "), "{args:?}: {text}");
            // An error about a word names it as typed (a missing or conflicting option names
            // the options, which is checked above only as an error).
            let about_a_word = matches!(
                kind,
                ErrorKind::UnknownArgument
                    | ErrorKind::InvalidValue
                    | ErrorKind::ValueValidation
                    | ErrorKind::InvalidSubcommand
            );
            // An empty word cannot be quoted usefully: its option or argument is named instead.
            let empty_named = args
                .iter()
                .any(|a| a.to_str().is_some_and(|a| a.trim().is_empty()))
                && text.contains("a value is required for '");
            if about_a_word && !empty_named {
                prop_assert!(
                    typed.iter().any(|t| text.contains(t.as_str())),
                    "{args:?}: {kind:?} names no word as typed: {text}"
                );
            }
        }
    }
    Ok(())
}

fn args() -> impl Strategy<Value = (usize, Vec<Word>)> {
    (
        0..SUBCOMMANDS.len() + 1,
        proptest::collection::vec(word(), 0..9),
    )
}

#[test]
fn random_command_lines_parse_or_fail_with_a_named_error() {
    let flags: Vec<Vec<String>> = SUBCOMMANDS.iter().map(|s| flags_of(s)).collect();
    let command = RefCell::new({
        let mut c = Cli::command();
        c.build();
        c
    });
    let budget = std::env::var("MLN_FUZZ_SECONDS")
        .ok()
        .and_then(|s| s.parse::<u64>().ok())
        .map(Duration::from_secs);
    let start = Instant::now();
    let mut cases = 0;
    loop {
        let mut runner = TestRunner::new(Config {
            cases: 1500,
            failure_persistence: None,
            ..Config::default()
        });
        let result = runner.run(&args(), |(sub, words)| {
            let mut argv = vec![OsString::from("mlnc")];
            let pool: &[String] = match SUBCOMMANDS.get(sub) {
                Some(name) => {
                    argv.push(OsString::from(*name));
                    &flags[sub]
                }
                // No subcommand, or an unknown one: the infer flags as noise.
                None => {
                    argv.push(OsString::from("infr"));
                    &flags[1]
                }
            };
            let pool = if pool.is_empty() { &flags[1] } else { pool };
            argv.extend(render(&words, pool));
            check(&mut command.borrow_mut(), argv)
        });
        match result {
            Ok(()) => {}
            Err(TestError::Fail(why, input)) => panic!("{why}\nminimal input: {input:?}"),
            Err(e) => panic!("{e}"),
        }
        cases += 1500;
        if budget.is_none_or(|b| start.elapsed() >= b) {
            break;
        }
    }
    println!(
        "command lines: {cases} cases in {:.1} s, no failure",
        start.elapsed().as_secs_f64()
    );
}

/// Hand-picked lines that were misread before: each fails naming the word typed.
#[test]
fn known_hostile_lines_name_what_is_wrong() {
    let mut command = Cli::command();
    command.build();
    for (line, named) in [
        ("infer -i m.mln -q P -maxSteps -5", "'-5'"),
        ("infer -i m.mln -q P -maxSteps nan", "'nan'"),
        ("infer -i m.mln -q P -fooBar 3", "'-fooBar'"),
        ("infer -i m.mln -q P -numChains 0", "-numChains"),
        ("learnwts -i m.mln -o o.mln -t t.db -priorMean inf", "'inf'"),
        (
            "learnstruct -i m.mln -o o.mln -t t.db --prior-mean nan",
            "'nan'",
        ),
        (
            "learnstruct -i m.mln -o o.mln -t t.db --penalty inf",
            "'inf'",
        ),
        ("learnstruct -i m.mln -o o.mln -t t.db --max-iter 0", "'0'"),
        (
            "learnstruct -i m.mln -o o.mln -t t.db --time-limit 1e30",
            "longer than any run",
        ),
        ("eval -i m.mln -t s -q o --min-gain nan", "'nan'"),
        (
            "eval -i m.mln -t s -q o --time-limit 99999999999999999999999",
            "longer than any run",
        ),
        ("perceive c.pcd --samples 0", "'0'"),
    ] {
        let argv = std::iter::once("mlnc")
            .chain(line.split(' '))
            .map(OsString::from);
        let e = match parse(&mut command, argv) {
            Ok(_) => panic!("`{line}` parsed"),
            Err(e) => e.render().to_string(),
        };
        assert!(
            e.starts_with("error: ") && e.contains(named),
            "`{line}`: {e}"
        );
    }
}
