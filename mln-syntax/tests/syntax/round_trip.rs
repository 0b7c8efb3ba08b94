//! The printer round-trips: for generated models (random declarations and formulas in both
//! dialects, then random edits in code), `parse(print(m)) == m` up to spans.

use mln_syntax::{Dialect, Model, ParseOptions, Weight};
use proptest::prelude::*;

/// A generated formula over typed variable names (`x{domain}_{k}`) and constants.
#[derive(Debug, Clone)]
enum Gen {
    Atom(usize, Vec<GenTerm>),
    Eq(GenTerm, GenTerm, bool),
    Not(Box<Gen>),
    And(Vec<Gen>),
    Or(Vec<Gen>),
    Implies(Box<Gen>, Box<Gen>),
    Equiv(Box<Gen>, Box<Gen>),
    Exists(usize, Box<Gen>),
    Forall(usize, Box<Gen>),
}

#[derive(Debug, Clone)]
enum GenTerm {
    /// Variable number k (its domain is fixed by the argument it fills in the rendering).
    Var(usize, bool),
    /// Constant number k of the pool.
    Const(usize),
}

const CONSTANTS: &[&str] = &[
    "Anna",
    "Bob",
    "C3",
    "0",
    "42",
    "with space",
    "lower",
    "v",
    "quote\"d",
    "_u",
    "Z",
    // pracmln's constants (letters of any script, digits, `_ - ' . : ; $ ~ \ ! /`), written
    // bare in the generated text (see `pracmln_bare`).
    "COR_500.000_",
    "Voll-_Milch_",
    "O'Brien's",
    "Müller",
    "ärger",
    "a:b;c$d~e\\f!g/h",
    "3.5-4",
    "$5",
];

/// A constant that the generated text writes bare although the printer quotes it: the
/// parser reads it whole wherever a constant is expected.
fn pracmln_bare(name: &str) -> bool {
    let special = name
        .chars()
        .any(|c| !c.is_ascii() || "-.'!/$~\\;:".contains(c));
    special && !name.ends_with('.') && !name.contains(' ')
}

struct Sig {
    /// Domain of each predicate argument.
    predicates: Vec<Vec<usize>>,
    blocks: Vec<Option<usize>>,
    closed: Vec<Option<Vec<usize>>>,
}

fn term_strategy() -> impl Strategy<Value = GenTerm> {
    prop_oneof![
        3 => (0..3usize, prop::bool::weighted(0.1)).prop_map(|(k, p)| GenTerm::Var(k, p)),
        1 => (0..CONSTANTS.len()).prop_map(GenTerm::Const),
    ]
}

fn formula_strategy() -> impl Strategy<Value = Gen> {
    let leaf = prop_oneof![
        4 => (0..4usize, prop::collection::vec(term_strategy(), 0..4))
            .prop_map(|(p, ts)| Gen::Atom(p, ts)),
        1 => (term_strategy(), term_strategy(), any::<bool>())
            .prop_map(|(a, b, n)| Gen::Eq(a, b, n)),
    ];
    leaf.prop_recursive(4, 24, 3, |inner| {
        prop_oneof![
            inner.clone().prop_map(|f| Gen::Not(Box::new(f))),
            prop::collection::vec(inner.clone(), 2..4).prop_map(Gen::And),
            prop::collection::vec(inner.clone(), 2..4).prop_map(Gen::Or),
            (inner.clone(), inner.clone())
                .prop_map(|(a, b)| Gen::Implies(Box::new(a), Box::new(b))),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| Gen::Equiv(Box::new(a), Box::new(b))),
            (3..5usize, inner.clone()).prop_map(|(k, f)| Gen::Exists(k, Box::new(f))),
            (3..5usize, inner).prop_map(|(k, f)| Gen::Forall(k, Box::new(f))),
        ]
    })
}

struct Render<'a> {
    sig: &'a Sig,
    dialect: Dialect,
}

impl Render<'_> {
    fn var(&self, k: usize, domain: usize) -> String {
        match self.dialect {
            Dialect::Alchemy => format!("x{domain}_{k}"),
            Dialect::Pracmln => format!("?x{domain}_{k}"),
        }
    }

    fn constant(&self, k: usize, domain: usize) -> String {
        // In a closed domain, only its own constants.
        let name = match &self.sig.closed[domain] {
            Some(list) if !list.is_empty() => CONSTANTS[list[k % list.len()]],
            Some(_) => return String::new(),
            None => CONSTANTS[k],
        };
        if pracmln_bare(name) {
            return name.to_string();
        }
        let bare_ok = name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
            && name != "v"
            && match self.dialect {
                Dialect::Alchemy => {
                    name.starts_with(|c: char| c.is_ascii_uppercase() || c.is_ascii_digit())
                }
                Dialect::Pracmln => true,
            };
        if bare_ok {
            name.to_string()
        } else {
            format!("\"{}\"", name.replace('"', "\\\""))
        }
    }

    fn term(&self, t: &GenTerm, domain: usize) -> Option<String> {
        Some(match t {
            GenTerm::Var(k, plus) => {
                format!("{}{}", if *plus { "+" } else { "" }, self.var(*k, domain))
            }
            GenTerm::Const(k) => {
                let c = self.constant(*k, domain);
                if c.is_empty() {
                    return None;
                }
                c
            }
        })
    }

    /// The formula as text, or None if it cannot be typed (e.g. an argument count mismatch is
    /// fixed by truncating, a constant of an empty closed domain is impossible).
    fn formula(&self, f: &Gen) -> Option<String> {
        Some(match f {
            Gen::Atom(p, ts) => {
                let p = p % self.sig.predicates.len();
                let domains = &self.sig.predicates[p];
                let mut args = Vec::new();
                for (i, &d) in domains.iter().enumerate() {
                    let t = ts.get(i).cloned().unwrap_or(GenTerm::Var(i, false));
                    args.push(self.term(&t, d)?);
                }
                format!("P{p}({})", args.join(", "))
            }
            Gen::Eq(a, b, negated) => {
                // Both sides in the domain of predicate 0's first argument, if any; the
                // variables also appear in an atom so that their type is known.
                let d = *self.sig.predicates[0].first()?;
                let (a, b) = (self.term(a, d)?, self.term(b, d)?);
                let op = match (negated, self.dialect) {
                    (false, _) => "=",
                    (true, Dialect::Alchemy) => "!=",
                    (true, Dialect::Pracmln) => "=/=",
                };
                let typing: Vec<String> = [&a, &b]
                    .iter()
                    .filter(|s| s.contains("x"))
                    .map(|s| {
                        let rest = vec![self.var(0, 0); self.sig.predicates[0].len() - 1];
                        let mut args = vec![s.trim_start_matches('+').to_string()];
                        args.extend(
                            rest.into_iter()
                                .enumerate()
                                .map(|(i, _)| self.var(i + 1, self.sig.predicates[0][i + 1])),
                        );
                        format!("P0({})", args.join(", "))
                    })
                    .collect();
                if typing.is_empty() {
                    return None;
                }
                format!("({a} {op} {b} ^ {})", typing.join(" ^ "))
            }
            Gen::Not(g) => format!("!({})", self.formula(g)?),
            Gen::And(gs) | Gen::Or(gs) => {
                let op = if matches!(f, Gen::And(_)) {
                    " ^ "
                } else {
                    " v "
                };
                let parts: Option<Vec<String>> = gs
                    .iter()
                    .map(|g| self.formula(g).map(|s| format!("({s})")))
                    .collect();
                parts?.join(op)
            }
            Gen::Implies(a, b) => format!("({}) => ({})", self.formula(a)?, self.formula(b)?),
            Gen::Equiv(a, b) => format!("({}) <=> ({})", self.formula(a)?, self.formula(b)?),
            Gen::Exists(k, body) | Gen::Forall(k, body) => {
                let q = if matches!(f, Gen::Exists(..)) {
                    "EXIST"
                } else {
                    "FORALL"
                };
                // The bound variable fills predicate 0's first argument, so it has a type.
                let d = *self.sig.predicates[0].first()?;
                let v = self.var(*k, d);
                let mut args = vec![v.clone()];
                for (i, &dd) in self.sig.predicates[0].iter().enumerate().skip(1) {
                    args.push(self.var(i, dd));
                }
                format!(
                    "{q} {v} (P0({}) ^ ({}))",
                    args.join(", "),
                    self.formula(body)?
                )
            }
        })
    }
}

#[derive(Debug, Clone)]
struct GenModel {
    domains: Vec<Option<Vec<usize>>>,
    predicates: Vec<(Vec<usize>, Option<usize>)>,
    formulas: Vec<(u8, f64, Gen)>,
    dialect: Dialect,
}

fn model_strategy() -> impl Strategy<Value = GenModel> {
    let domains = prop::collection::vec(
        prop::option::weighted(0.5, prop::collection::btree_set(0..CONSTANTS.len(), 1..5))
            .prop_map(|s| s.map(|s| s.into_iter().collect::<Vec<_>>())),
        1..4,
    );
    let weight = prop_oneof![
        any::<f64>().prop_filter("not NaN", |w| !w.is_nan()),
        -10.0..10.0f64,
        Just(f64::NEG_INFINITY),
    ];
    (
        domains,
        prop::collection::vec(
            (
                prop::collection::vec(0..8usize, 1..4),
                prop::option::weighted(0.2, 0..3usize),
            ),
            4,
        ),
        prop::collection::vec((0..4u8, weight, formula_strategy()), 0..6),
        prop_oneof![Just(Dialect::Alchemy), Just(Dialect::Pracmln)],
    )
        .prop_map(|(domains, predicates, formulas, dialect)| {
            let n = domains.len();
            let predicates = predicates
                .into_iter()
                .map(|(args, block)| {
                    let args: Vec<usize> = args.into_iter().map(|d| d % n).collect();
                    let block = block.filter(|&b| b < args.len());
                    (args, block)
                })
                .collect();
            GenModel {
                domains,
                predicates,
                formulas,
                dialect,
            }
        })
}

fn render(g: &GenModel) -> String {
    let sig = Sig {
        predicates: g.predicates.iter().map(|(a, _)| a.clone()).collect(),
        blocks: g.predicates.iter().map(|(_, b)| *b).collect(),
        closed: g.domains.clone(),
    };
    let r = Render {
        sig: &sig,
        dialect: g.dialect,
    };
    let mut text = String::new();
    for (i, d) in g.domains.iter().enumerate() {
        if let Some(list) = d {
            let names: Vec<String> = list
                .iter()
                .map(|&k| match CONSTANTS[k] {
                    c if pracmln_bare(c) => c.to_string(),
                    c => format!("\"{}\"", c.replace('"', "\\\"")),
                })
                .collect();
            text.push_str(&format!("d{i} = {{{}}}\n", names.join(", ")));
        }
    }
    for (p, args) in sig.predicates.iter().enumerate() {
        let args: Vec<String> = args
            .iter()
            .enumerate()
            .map(|(i, d)| format!("d{d}{}", if sig.blocks[p] == Some(i) { "!" } else { "" }))
            .collect();
        text.push_str(&format!("P{p}({})\n", args.join(", ")));
    }
    for (kind, w, f) in &g.formulas {
        let Some(body) = r.formula(f) else { continue };
        match kind {
            0 => text.push_str(&format!("{body}.\n")),
            1 => text.push_str(&format!("({body})\n")),
            _ => text.push_str(&format!("{w:?} {body}\n").replace("inf ", "inf ")),
        }
    }
    text
}

fn assert_round_trip(model: &Model) -> Result<(), TestCaseError> {
    let text = mln_syntax::print_model(model);
    let again = mln_syntax::parse_model(&text, "printed.mln", &ParseOptions::default())
        .map_err(|e| TestCaseError::fail(format!("printed text does not parse:\n{e}\n{text}")))?;
    // The dialect is presentation only (a pracmln model without variables reads as Alchemy).
    let mut expected = model.without_spans();
    expected.dialect = again.dialect;
    prop_assert_eq!(expected, again.without_spans(), "{}", text);
    prop_assert_eq!(text, mln_syntax::print_model(&again));
    Ok(())
}

fn cases() -> u32 {
    std::env::var("MLN_PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(256)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), ..ProptestConfig::default() })]

    #[test]
    fn printed_models_parse_back_to_the_same_model(g in model_strategy()) {
        let text = render(&g);
        let model = match mln_syntax::parse_model(&text, "gen.mln", &ParseOptions::default()) {
            Ok(m) => m,
            // The generator does not track which variable is typed where; those are skipped.
            Err(e) if e.to_string().contains("cannot infer the type")
                || e.to_string().contains("is used here as")
                || e.to_string().contains("different types")
                || e.to_string().contains("`+` cannot mark") => return Ok(()),
            Err(e) => return Err(TestCaseError::fail(format!("generated text fails:\n{e}\n{text}"))),
        };
        if text.contains('?') {
            prop_assert_eq!(model.dialect, Dialect::Pracmln);
        }
        assert_round_trip(&model)?;
    }

    #[test]
    fn models_edited_in_code_round_trip(g in model_strategy(), weights in prop::collection::vec(any::<f64>(), 6), drop in 0..6usize) {
        let text = render(&g);
        let Ok(mut model) = mln_syntax::parse_model(&text, "gen.mln", &ParseOptions::default()) else {
            return Ok(());
        };
        for (f, w) in model.formulas.iter_mut().zip(&weights) {
            if !w.is_nan() {
                f.weight = Weight::Soft(*w);
            }
        }
        if drop < model.formulas.len() {
            model.formulas.remove(drop);
        }
        for dialect in [Dialect::Alchemy, Dialect::Pracmln] {
            model.dialect = dialect;
            assert_round_trip(&model)?;
        }
    }
}

/// A constant in pracmln's character set that reads bare: letters (umlauts included), digits
/// and `_ - ' . : ; $ ~ \ ! /`, not starting with `'` (a string) nor made of a lone
/// character that means something else, and without `//`, `/*` (comments) or `...`.
fn pracmln_constant() -> impl Strategy<Value = String> {
    let first = prop::sample::select("AZaz_09äÖßé$~\\;:-!/.".chars().collect::<Vec<_>>());
    let rest = prop::collection::vec(
        prop::sample::select("Aaz_09üÉ-'.:;$~\\!/".chars().collect::<Vec<_>>()),
        0..8,
    );
    (first, rest)
        .prop_map(|(c, rest)| std::iter::once(c).chain(rest).collect::<String>())
        .prop_filter("reads as one constant", |s| {
            let lone = s.len() == 1 && "-!/.".contains(s.as_str());
            !lone && !s.contains("//") && !s.contains("/*") && !s.contains("...")
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), ..ProptestConfig::default() })]

    #[test]
    fn bare_pracmln_constants_read_as_written_and_print_back(
        names in prop::collection::vec(pracmln_constant(), 1..6),
        quoted in prop::collection::vec(any::<String>(), 0..3),
    ) {
        let model = mln_syntax::parse_model(
            "goggles_Text(cluster, text)\nshape(cluster, kind!)\n",
            "m.mln",
            &ParseOptions::default(),
        )
        .unwrap();
        let mut db = String::new();
        for (i, n) in names.iter().enumerate() {
            db.push_str(&format!("goggles_Text(C{i}, {n})\nshape(C{i},{n})\n"));
        }
        let quoted: Vec<String> = quoted.into_iter().filter(|q| !q.contains(['\n', '\r'])).collect();
        for (i, q) in quoted.iter().enumerate() {
            let escaped = q.replace('\\', "\\\\").replace('"', "\\\"");
            db.push_str(&format!("goggles_Text(Q{i}, \"{escaped}\")\n"));
        }
        let worlds = mln_syntax::parse_databases(&model, &db, "t.db")
            .map_err(|e| TestCaseError::fail(format!("{e}\n{db}")))?;
        let text = model.domain_id("text").unwrap();
        let kind = model.domain_id("kind").unwrap();
        let mut want: Vec<&str> = Vec::new();
        for n in names.iter().map(String::as_str).chain(quoted.iter().map(String::as_str)) {
            if !want.contains(&n) {
                want.push(n);
            }
        }
        prop_assert_eq!(worlds[0].domain(text).constants(), &want[..]);
        prop_assert!(worlds[0].domain(kind).len() <= names.len());
        let printed = mln_syntax::print_databases(&model, &worlds);
        let again = mln_syntax::parse_databases(&model, &printed, "printed.db")
            .map_err(|e| TestCaseError::fail(format!("{e}\n{printed}")))?;
        let strip = |w: &[mln_syntax::Database]| w.iter().map(|d| d.without_span()).collect::<Vec<_>>();
        prop_assert_eq!(strip(&worlds), strip(&again), "{}", printed);
    }
}
