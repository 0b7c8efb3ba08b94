//! Fuzzing the `.mln` and `.db` parsers with hostile text (cargo fuzz needs a nightly
//! toolchain; this is the stable substitute): token soup (pracmln's constant characters
//! included), arbitrary Unicode, deep nesting, and random mutations of the real example files.
//!
//! Oracle: no panic, every case finishes in well under a second, every error is located inside
//! the text and renders, and every accepted input round-trips through the printer.
//!
//! By default each target runs a short budget (CI). For a long run, set `MLN_FUZZ_SECONDS`:
//! `MLN_FUZZ_SECONDS=150 cargo test -p mln-syntax --test syntax fuzz:: -- --nocapture --test-threads 1`
//! runs each of the four targets for that long and prints how many cases ran.

use mln_syntax::{Model, ParseOptions};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestError, TestRunner};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// Cases whose input was accepted (and so round-tripped), across all targets.
static ACCEPTED: AtomicU64 = AtomicU64::new(0);

const EXAMPLES: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../shared/data/mln-examples"
);

/// Pieces of MLN syntax and troublemakers, glued at random.
const FRAGMENTS: &[&str] = &[
    "(",
    ")",
    "(",
    ")",
    "!",
    "^",
    " v ",
    "=>",
    "<=>",
    "EXIST ",
    "FORALL ",
    "x",
    "y",
    "?x",
    "?y",
    "+",
    "+x",
    "+?x",
    "A",
    "Bob",
    "P",
    "Q",
    "R",
    "(x)",
    "(x, y)",
    "(A)",
    ",",
    "=",
    "!=",
    "=/=",
    ".",
    "...",
    "{",
    "}",
    "#include ",
    "#unique",
    "#fuzzy",
    "#open ",
    "#fixweight",
    "\"",
    "'",
    "/*",
    "*/",
    "//",
    "\n",
    "\n",
    " ",
    "1.5",
    "-",
    "log(",
    "logx(",
    "float('inf')",
    "inf",
    "0",
    "1e309",
    "-0",
    "P(t)\n",
    "d = {A, B}\n",
    "---\n",
    "\t",
    "é",
    "\u{0}",
    "\r\n",
    "?",
    "#",
    "P(x)",
    "Q(x, y)",
    "R(A)",
    "t",
    "u!",
    "{0,...,3}",
    "\"a b\"",
    "9999999999999999999",
    "*",
    "/",
    "exp(",
    "EXIST x (",
    "\u{feff}",
    "𝔐",
    // pracmln's constant characters.
    "COR_500.000_",
    "Voll-_Milch_",
    "O'Brien",
    "'s",
    "Müller",
    "R(A-b.c)",
    "$",
    "~",
    "\\",
    ";",
    ":",
];

/// Declarations in front of the soup, so that the checker has something to resolve against.
const PRELUDE: &str = "d = {A, B}\nP(t)\nQ(t, u!)\nR(d)\n";

fn soup() -> impl Strategy<Value = String> {
    (
        any::<bool>(),
        prop::collection::vec(prop::sample::select(FRAGMENTS), 0..300),
    )
        .prop_map(|(prelude, parts)| {
            let body: String = parts.concat();
            if prelude {
                format!("{PRELUDE}{body}")
            } else {
                body
            }
        })
}

fn deep() -> impl Strategy<Value = String> {
    (
        prop::sample::select(
            &[
                "(",
                "!",
                "P(x) => ",
                "-",
                "EXIST x ",
                "log(",
                "{",
                "P(x) <=> ",
            ][..],
        ),
        1..150_000usize,
        prop::sample::select(&["P(x)", "", ")", "1 P(x)", "A(x"][..]),
    )
        .prop_map(|(open, n, tail)| format!("{PRELUDE}1 {}{tail}\n", open.repeat(n)))
}

fn example_texts(ext: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut stack = vec![std::path::PathBuf::from(EXAMPLES)];
    while let Some(dir) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == ext) {
                let text = std::fs::read_to_string(&p).unwrap_or_default();
                // The 1 MB meals model is covered by the examples test; keep cases fast.
                if text.len() < 100_000 {
                    out.push(text);
                }
            }
        }
    }
    out.sort();
    assert!(!out.is_empty(), "no example .{ext} files under {EXAMPLES}");
    out
}

#[derive(Debug, Clone)]
enum Mutation {
    Delete(usize, usize),
    Insert(usize, &'static str),
    Duplicate(usize, usize),
    Truncate(usize),
}

fn mutated(texts: Vec<String>) -> impl Strategy<Value = String> {
    let mutation = prop_oneof![
        (any::<usize>(), 1..40usize).prop_map(|(a, n)| Mutation::Delete(a, n)),
        (any::<usize>(), prop::sample::select(FRAGMENTS)).prop_map(|(a, f)| Mutation::Insert(a, f)),
        (any::<usize>(), 1..80usize).prop_map(|(a, n)| Mutation::Duplicate(a, n)),
        any::<usize>().prop_map(Mutation::Truncate),
    ];
    (
        prop::sample::select(texts),
        prop::collection::vec(mutation, 1..8),
    )
        .prop_map(|(text, mutations)| {
            let mut bytes = text.into_bytes();
            for m in mutations {
                let len = bytes.len().max(1);
                match m {
                    Mutation::Delete(a, n) => {
                        let a = a % len;
                        let b = (a + n).min(bytes.len());
                        if a < b {
                            bytes.drain(a..b);
                        }
                    }
                    Mutation::Insert(a, f) => {
                        let a = a % (bytes.len() + 1);
                        bytes.splice(a..a, f.bytes());
                    }
                    Mutation::Duplicate(a, n) => {
                        let a = a % len;
                        let b = (a + n).min(bytes.len());
                        if a < b {
                            let piece: Vec<u8> = bytes[a..b].to_vec();
                            bytes.splice(a..a, piece);
                        }
                    }
                    Mutation::Truncate(a) => bytes.truncate(a % len),
                }
            }
            // Mutations may split a UTF-8 sequence; the parsers take &str.
            String::from_utf8_lossy(&bytes).into_owned()
        })
}

fn check_errors(text: &str, err: &mln_syntax::Error) -> Result<(), TestCaseError> {
    let lines = text.split('\n').count() as u32;
    for d in &err.diagnostics {
        if d.line > 0 {
            prop_assert!(
                d.line <= lines,
                "line {} past the end ({lines}): {}",
                d.line,
                d
            );
            prop_assert!(d.column >= 1);
        }
    }
    prop_assert!(!err.to_string().is_empty());
    Ok(())
}

fn timed<T>(what: &str, f: impl FnOnce() -> T) -> Result<T, TestCaseError> {
    let start = Instant::now();
    let out = f();
    let took = start.elapsed();
    prop_assert!(took < Duration::from_secs(2), "{what} took {took:?}");
    Ok(out)
}

fn mln_case(text: &str) -> Result<(), TestCaseError> {
    let result = timed("parse_model", || {
        mln_syntax::parse_model(text, "fuzz.mln", &ParseOptions::default())
    })?;
    match result {
        Err(e) => check_errors(text, &e),
        Ok(model) => {
            ACCEPTED.fetch_add(1, Ordering::Relaxed);
            let printed = timed("print", || mln_syntax::print_model(&model))?;
            let again = mln_syntax::parse_model(&printed, "printed.mln", &ParseOptions::default())
                .map_err(|e| {
                    TestCaseError::fail(format!(
                        "accepted, but its printout fails:\n{e}\n{printed}"
                    ))
                })?;
            let mut expected = model.without_spans();
            expected.dialect = again.dialect;
            prop_assert_eq!(expected, again.without_spans(), "{}", printed);
            let _ = timed("clausal form", || {
                mln_syntax::clausal_form(&model, mln_syntax::Semantics::AlchemyClauses)
            })?;
            Ok(())
        }
    }
}

fn db_model() -> Model {
    mln_syntax::parse_model(
        "person = {Anna, Bob}\nSmokes(person)\nFriends(person, person)\nat(item, place!)\n",
        "m.mln",
        &ParseOptions::default(),
    )
    .expect("fixed model")
}

fn db_case(model: &Model, text: &str) -> Result<(), TestCaseError> {
    match timed("parse_databases", || {
        mln_syntax::parse_databases(model, text, "fuzz.db")
    })? {
        Err(e) => check_errors(text, &e),
        Ok(worlds) => {
            ACCEPTED.fetch_add(1, Ordering::Relaxed);
            let printed = mln_syntax::print_databases(model, &worlds);
            let again =
                mln_syntax::parse_databases(model, &printed, "printed.db").map_err(|e| {
                    TestCaseError::fail(format!(
                        "accepted, but its printout fails:\n{e}\n{printed}"
                    ))
                })?;
            let strip =
                |w: &[mln_syntax::Database]| w.iter().map(|d| d.without_span()).collect::<Vec<_>>();
            prop_assert_eq!(strip(&worlds), strip(&again));
            Ok(())
        }
    }
}

/// Runs `test` on values of `strategy` for the time budget (or a fixed number of cases) and
/// reports how many ran.
fn run<S: Strategy>(name: &str, strategy: S, test: impl Fn(S::Value) -> Result<(), TestCaseError>)
where
    S::Value: std::fmt::Debug,
{
    let budget = std::env::var("MLN_FUZZ_SECONDS")
        .ok()
        .and_then(|s| s.parse::<u64>().ok())
        .map(Duration::from_secs);
    let start = Instant::now();
    let accepted_before = ACCEPTED.load(Ordering::Relaxed);
    let mut cases = 0u64;
    loop {
        let batch = if budget.is_some() { 200 } else { 64 };
        let mut runner = TestRunner::new(Config {
            cases: batch,
            failure_persistence: None,
            ..Config::default()
        });
        match runner.run(&strategy, &test) {
            Ok(()) => {}
            Err(TestError::Fail(why, input)) => {
                panic!("{name}: {why}\nminimal input: {input:?}")
            }
            Err(e) => panic!("{name}: {e}"),
        }
        cases += u64::from(batch);
        match budget {
            Some(b) if start.elapsed() < b => continue,
            _ => break,
        }
    }
    println!(
        "fuzz {name}: {cases} cases in {:.1} s, no failure (about {} accepted and round-tripped)",
        start.elapsed().as_secs_f64(),
        ACCEPTED.load(Ordering::Relaxed) - accepted_before
    );
}

#[test]
fn fuzz_mln_token_soup_and_unicode() {
    run(
        "mln token soup",
        prop_oneof![3 => soup(), 1 => any::<String>(), 1 => deep()],
        |text| mln_case(&text),
    );
}

#[test]
fn fuzz_mln_mutated_examples() {
    run(
        "mln mutated examples",
        mutated(example_texts("mln")),
        |text| mln_case(&text),
    );
}

#[test]
fn fuzz_db_token_soup_and_unicode() {
    let model = db_model();
    let db_fragments = prop::collection::vec(
        prop::sample::select(
            &[
                "Smokes(Anna)",
                "!Smokes(Bob)",
                "Friends(Anna, Carl)",
                "at(I1, Kitchen)",
                "at(I1, Hall)",
                "\n",
                "---",
                "\n---\n",
                "person = {Anna}",
                "item = {I1, I2}",
                "place={0,...,3}",
                "(",
                ")",
                ",",
                "!",
                "0.5 ",
                "?x",
                "\"",
                "/*",
                "//",
                "é",
                "Smokes",
                "Nobody(A)",
                " ",
                "-",
                "at(I-1.5, K:1)",
                "at(Voll-_Milch_, COR_500.000_)",
                "at(O'Brien, Müller)",
                "item = {a.b, $c}",
                "Müller",
                "$",
                "~",
                ";",
                ":",
                "\\",
                "'",
                ".",
                "/",
                "_",
            ][..],
        ),
        0..200,
    )
    .prop_map(|v| v.concat());
    run(
        "db token soup",
        prop_oneof![3 => db_fragments, 1 => any::<String>()],
        |text| db_case(&model, &text),
    );
}

#[test]
fn fuzz_db_mutated_examples() {
    let model = db_model();
    // Against the fixed model most example atoms are undeclared predicates: also use the
    // smokers and vegetarian models so that accepted worlds occur.
    let smokers = mln_syntax::parse_model(
        "Friends(person, person)\nSmokes(person)\nCancer(person)\n",
        "s.mln",
        &ParseOptions::default(),
    )
    .expect("smokers");
    let veg = mln_syntax::parse_model(
        "vegetarian(person)\nvegetarianDish(dish)\norders(person, dish!)\nfemale(person)\n\
         friends(person, person)\n",
        "v.mln",
        &ParseOptions::default(),
    )
    .expect("vegetarians");
    let models = [model, smokers, veg];
    run(
        "db mutated examples",
        (mutated(example_texts("db")), 0..3usize),
        |(text, m)| db_case(&models[m], &text),
    );
}
