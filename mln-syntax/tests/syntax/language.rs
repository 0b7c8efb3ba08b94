//! One test per construct of the language and per error the parser and checker report.

use mln_syntax::clause::Literal;
use mln_syntax::{
    ConstantId, Dialect, Formula, Model, ParseOptions, Semantics, Term, VarId, Weight,
};

fn parse(text: &str) -> Model {
    mln_syntax::parse_model(text, "test.mln", &ParseOptions::default())
        .unwrap_or_else(|e| panic!("should parse:\n{e}"))
}

fn error(text: &str) -> String {
    match mln_syntax::parse_model(text, "test.mln", &ParseOptions::default()) {
        Ok(m) => panic!("should fail, got {m:?}"),
        Err(e) => e.to_string(),
    }
}

/// Asserts a single located error at `line:column` whose message contains `phrase`.
fn assert_error(text: &str, line: u32, column: u32, phrase: &str) {
    let err = mln_syntax::parse_model(text, "test.mln", &ParseOptions::default())
        .expect_err("should fail");
    let d = &err.diagnostics[0];
    assert!(
        d.message.contains(phrase),
        "{phrase:?} not in {:?}",
        d.message
    );
    assert_eq!((d.line, d.column), (line, column), "{err}");
    let rendered = err.to_string();
    assert!(
        rendered.contains(&format!("test.mln:{line}:{column}: ")),
        "{rendered}"
    );
    assert!(rendered.contains('^'), "{rendered}");
}

fn round_trip(model: &Model) {
    let text = mln_syntax::print_model(model);
    let again = mln_syntax::parse_model(&text, "printed.mln", &ParseOptions::default())
        .unwrap_or_else(|e| panic!("printed text should parse:\n{e}\n{text}"));
    assert_eq!(model.without_spans(), again.without_spans(), "{text}");
}

const SMOKERS: &str = "\
// comment
/* block
   comment */
Friends(person, person)
Smokes(person)
Cancer(person)
1.5 Smokes(x) => Cancer(x)
1.1 Friends(x, y) => (Smokes(x) <=> Smokes(y))
";

#[test]
fn comments_declarations_and_weighted_formulas() {
    let m = parse(SMOKERS);
    assert_eq!(m.dialect, Dialect::Alchemy);
    assert_eq!(m.predicates().len(), 3);
    let person = m.domain_id("person").unwrap();
    assert!(!m.domain(person).closed);
    assert_eq!(
        m.predicate(m.predicate_id("Friends").unwrap()).args,
        [person, person]
    );
    assert_eq!(m.formulas.len(), 2);
    assert_eq!(m.formulas[0].weight, Weight::Soft(1.5));
    assert!(matches!(m.formulas[0].formula, Formula::Implies(..)));
    assert_eq!(m.formulas[1].variables.len(), 2);
    assert_eq!(m.formulas[1].span.unwrap().line, 8);
    round_trip(&m);
}

#[test]
fn domain_lists_and_integer_ranges_are_closed() {
    let m = parse("person = {Anna, Bob}\ntime = {0,...,10}\nAt(person, time)\n");
    let person = m.domain(m.domain_id("person").unwrap());
    assert!(person.closed);
    assert_eq!(person.constants(), ["Anna", "Bob"]);
    let time = m.domain(m.domain_id("time").unwrap());
    assert_eq!(time.len(), 11);
    assert_eq!(time.constant_id("10"), Some(ConstantId(10)));
    round_trip(&m);
}

#[test]
fn block_argument() {
    let m = parse("object(cluster, object!)\n");
    let p = m.predicate(m.predicate_id("object").unwrap());
    assert_eq!(p.block, Some(1));
    round_trip(&m);
}

#[test]
fn hard_formulas_and_unweighted_formulas() {
    let m = parse("P(t)\nQ(t)\nP(x) => Q(x).\nP(x) ^ Q(x)\nP(x)\n");
    assert_eq!(m.formulas[0].weight, Weight::Hard);
    assert_eq!(m.formulas[1].weight, Weight::Unspecified);
    // A bare atom of a declared predicate (with a variable) is a unit formula.
    assert_eq!(m.formulas[2].weight, Weight::Unspecified);
    assert_eq!(m.formulas.len(), 3);
    round_trip(&m);
}

#[test]
fn weights_numbers_exponents_infinities_and_expressions() {
    let m = parse(
        "P(t)\n1e-3 P(x)\n-2.5E+2 P(x)\ninf P(x)\n-inf P(x)\nlog(0.9) P(x)\nlogx(0) P(x)\n\
         log(0.9/0.1) P(x)\n-float('inf') P(x)\n.5 P(x)\n2*3-1 P(x)\n+inf (P(x))\n\
         +inf (P(x) ^ P(y)) => P(z)\n",
    );
    let w: Vec<f64> = m.formulas.iter().map(|f| f.weight.value()).collect();
    assert_eq!(w[0], 1e-3);
    assert_eq!(w[1], -250.0);
    assert_eq!(w[2], f64::INFINITY);
    assert_eq!(w[3], f64::NEG_INFINITY);
    assert!((w[4] - 0.9f64.ln()).abs() < 1e-15);
    assert_eq!(w[5], f64::NEG_INFINITY);
    assert!((w[6] - 9f64.ln()).abs() < 1e-12);
    assert_eq!(w[7], f64::NEG_INFINITY);
    assert_eq!(w[8], 0.5);
    assert_eq!(w[9], 5.0);
    assert_eq!(w[10], f64::INFINITY);
    // Found by fuzzing: an infinite weight prints as `+inf` before a parenthesis.
    assert_eq!(w[11], f64::INFINITY);
    round_trip(&m);
}

#[test]
fn error_weight_nan_or_overflowing() {
    // `nan` is a weight that is not a number, not an atom missing its `(`.
    assert_error("P(t)\nnan P(x)\n", 2, 1, "weight nan is not a number");
    assert_error("P(t)\n-NaN P(x)\n", 2, 2, "weight NaN is not a number");
    assert_error("P(t)\ninf - inf P(x)\n", 2, 1, "not a number (NaN)");
    // A finite weight that overflows would silently make the formula hard.
    for (text, column, what) in [
        ("1e400 P(x)", 1, "`1e400`"),
        ("2.1e3093 (P(x) ^ P(y)) => P(z)", 1, "`2.1e3093`"),
        ("1e300 * 1e300 P(x)", 7, "product"),
        ("1e308 + 1e308 P(x)", 7, "sum"),
        ("1 / 1e-320 P(x)", 3, "quotient"),
        ("exp(1000) P(x)", 1, "exp(1000)"),
    ] {
        let model = format!("P(t)\n{text}\n");
        assert_error(&model, 2, column, &format!("the weight {what} overflows"));
        assert!(error(&model).contains("trailing `.`"), "{}", error(&model));
    }
    // Explicit infinities stay what they say.
    let m = parse("P(t)\ninf P(x)\n1e308 P(x)\nlogx(0) * 2 P(x)\n");
    assert_eq!(m.formulas[0].weight.value(), f64::INFINITY);
    assert_eq!(m.formulas[1].weight.value(), 1e308);
    assert_eq!(m.formulas[2].weight.value(), f64::NEG_INFINITY);
}

#[test]
fn carriage_returns_end_lines() {
    // Classic Mac (`\r`), Windows (`\r\n`) and Unix line ends, mixed: three formulas.
    let m = parse("t = {A, B}\rP(t)\r\nQ(t)\n1 P(x) => Q(x)\r2 Q(x)\r");
    assert_eq!(m.formulas.len(), 2);
    assert_eq!(m.formulas[1].weight.value(), 2.0);
    // Errors count `\r` as a line end and quote the right line.
    let e = mln_syntax::parse_model(
        "t = {A}\rP(t)\r1 P(x) => Z(x)\r",
        "test.mln",
        &ParseOptions::default(),
    )
    .unwrap_err();
    let d = &e.diagnostics[0];
    assert_eq!(d.line, 3, "{e}");
    assert!(e.to_string().contains("3 | 1 P(x) => Z(x)\n"), "{e}");
    // The same in evidence.
    let db = mln_syntax::parse_databases(&m, "P(A)\rQ(C)\r", "e.db").unwrap_err();
    assert!(db.to_string().contains("e.db:2:3"), "{db}");
    let worlds = mln_syntax::parse_databases(&m, "P(A)\r!Q(B)\r\nQ(A)\r", "e.db").unwrap();
    assert_eq!(worlds[0].true_atoms.len() + worlds[0].false_atoms.len(), 3);
}

#[test]
fn a_byte_order_mark_is_skipped() {
    let text = "t = {A, B}\r\nP(t)\r\n1.5 P(x)\r\n";
    let plain = parse(text);
    let marked = parse(&format!("\u{feff}{text}"));
    assert_eq!(
        mln_syntax::print_model(&marked),
        mln_syntax::print_model(&plain)
    );
    // Columns count from after the mark.
    let e =
        mln_syntax::parse_model("\u{feff}P(t) Q", "bom.mln", &ParseOptions::default()).unwrap_err();
    assert_eq!(
        (e.diagnostics[0].line, e.diagnostics[0].column),
        (1, 6),
        "{e}"
    );
    let worlds = mln_syntax::parse_databases(&plain, "\u{feff}P(A)\r\n!P(B)\r\n", "e.db").unwrap();
    assert_eq!(worlds[0].true_atoms.len() + worlds[0].false_atoms.len(), 2);
    // Only first: elsewhere it is still a stray character, with its place.
    let e = mln_syntax::parse_databases(&plain, "P(A)\n\u{feff}P(B)\n", "e.db").unwrap_err();
    assert!(e.to_string().contains("e.db:2:1"), "{e}");
}

#[test]
fn precedence_not_and_or_implies_equiv() {
    let m = parse("A(t)\nB(t)\nC(t)\nD(t)\n1 !A(x) ^ B(x) v C(x) => D(x) <=> A(x)\n");
    let Formula::Equiv(left, _) = &m.formulas[0].formula else {
        panic!("<=> binds loosest")
    };
    let Formula::Implies(or, _) = left.as_ref() else {
        panic!("then =>")
    };
    let Formula::Or(parts) = or.as_ref() else {
        panic!("then v")
    };
    let Formula::And(conj) = &parts[0] else {
        panic!("then ^")
    };
    assert!(matches!(conj[0], Formula::Not(_)));
    round_trip(&m);
}

#[test]
fn implication_is_right_associative_and_chains_are_flat() {
    let m = parse("A(t)\n1 A(x) => A(y) => A(z)\n1 A(x) ^ A(y) ^ A(z)\n1 (A(x) ^ A(y)) ^ A(z)\n");
    let Formula::Implies(_, right) = &m.formulas[0].formula else {
        panic!()
    };
    assert!(matches!(right.as_ref(), Formula::Implies(..)));
    assert!(matches!(&m.formulas[1].formula, Formula::And(v) if v.len() == 3));
    assert!(matches!(&m.formulas[2].formula, Formula::And(v) if v.len() == 2));
    round_trip(&m);
}

#[test]
fn quantifiers_bind_variables() {
    let m =
        parse("R(t, t)\nP(t)\n1 P(x) => EXIST y,z (R(x, y) ^ R(y, z))\n1 FORALL x (P(x)) v P(y)\n");
    let f = &m.formulas[0];
    let Formula::Implies(_, ex) = &f.formula else {
        panic!()
    };
    let Formula::Exists(vars, _) = ex.as_ref() else {
        panic!()
    };
    assert_eq!(vars.len(), 2);
    assert!(f.variables[vars[0].index()].quantified);
    assert_eq!(f.free_variables(), [VarId(0)]);
    round_trip(&m);
}

#[test]
fn equality_and_inequality() {
    let m = parse("person = {A, B}\nP(person)\n1 P(x) ^ P(y) ^ x != y\n1 P(x) => x = A\n");
    let Formula::And(parts) = &m.formulas[0].formula else {
        panic!()
    };
    assert!(matches!(&parts[2], Formula::Not(inner) if matches!(**inner, Formula::Equal(..))));
    let Formula::Implies(_, eq) = &m.formulas[1].formula else {
        panic!()
    };
    let person = m.domain_id("person").unwrap();
    assert_eq!(
        **eq,
        Formula::Equal(
            Term::Var(VarId(0)),
            Term::Const {
                domain: person,
                id: ConstantId(0)
            }
        )
    );
    round_trip(&m);
}

#[test]
fn constants_capitalised_integers_and_quoted() {
    let m = parse("At(place, time)\n1 At(Home, 3)\n1 At(\"the kitchen\", 4)\n");
    let place = m.domain(m.domain_id("place").unwrap());
    assert_eq!(place.constants(), ["Home", "the kitchen"]);
    round_trip(&m);
}

#[test]
fn constants_in_formulas_extend_open_domains() {
    let m = parse("state(t, st!)\n1 state(x, N) ^ state(y, V)\n");
    let st = m.domain(m.domain_id("st").unwrap());
    assert!(!st.closed);
    assert_eq!(st.constants(), ["N", "V"]);
}

#[test]
fn per_constant_variables_and_expansion() {
    let m = parse("role = {Theme, Goal}\nP(word, role)\n0 P(w, +r)\n");
    let f = &m.formulas[0];
    assert!(f.variables.iter().any(|v| v.per_constant));
    let expanded = mln_syntax::expand_per_constant(&m, m.domains()).unwrap();
    assert_eq!(expanded.formulas.len(), 2);
    assert!(!expanded.formulas[0].has_per_constant_variables());
    assert_eq!(expanded.formulas[1].variables.len(), 1);
    round_trip(&m);
    round_trip(&expanded);
}

#[test]
fn pracmln_dialect_is_detected() {
    let text = "role = {theme, goal}\naction_role(word, role!)\nis_a(sense, concept)\n\
                #unique{+?r1,+?r2}\n0 action_role(?w1, +?r1) ^ action_role(?w2, +?r2) ^ ?w1=/=?w2\n\
                1 is_a(?s, coffee)\n";
    let m = parse(text);
    assert_eq!(m.dialect, Dialect::Pracmln);
    let f = &m.formulas[0];
    assert_eq!(f.unique.len(), 1);
    assert_eq!(f.unique[0].len(), 2);
    // Lower-case `coffee` is a constant in pracmln.
    let concept = m.domain(m.domain_id("concept").unwrap());
    assert_eq!(concept.constants(), ["coffee"]);
    // #unique: the two roles differ, so 2 of the 4 combinations remain.
    let expanded = mln_syntax::expand_per_constant(&m, m.domains()).unwrap();
    assert_eq!(expanded.formulas.len(), 2 + 1);
    round_trip(&m);
    round_trip(&expanded);
}

#[test]
fn dialect_override() {
    let options = ParseOptions {
        dialect: Some(Dialect::Pracmln),
        ..ParseOptions::default()
    };
    // Forced pracmln: lower-case `x` is a constant.
    let m = mln_syntax::parse_model("P(t)\n1 P(x)\n", "t.mln", &options).unwrap();
    assert!(m.formulas[0].variables.is_empty());
    let forced_alchemy = ParseOptions {
        dialect: Some(Dialect::Alchemy),
        ..ParseOptions::default()
    };
    let e = mln_syntax::parse_model("P(t)\n1 P(?x)\n", "t.mln", &forced_alchemy).unwrap_err();
    assert!(e.to_string().contains("pracmln variable"), "{e}");
}

#[test]
fn fixweight_directive() {
    let m = parse("P(t)\n#fixweight\n1 P(x)\n");
    assert!(m.formulas[0].fixed_weight);
    round_trip(&m);
}

#[test]
fn include_is_resolved_relative_to_the_file() {
    let dir = std::env::temp_dir().join(format!("mln-include-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    std::fs::write(
        dir.join("sub/decls.mln"),
        "P(t)\n#include \"../main.mln\"\n",
    )
    .unwrap();
    std::fs::write(dir.join("main.mln"), "#include \"sub/decls.mln\"\n1 P(x)\n").unwrap();
    let m = mln_syntax::load_model(dir.join("main.mln"), &ParseOptions::default()).unwrap();
    assert_eq!(m.predicates().len(), 1);
    assert_eq!(m.formulas.len(), 1);
    assert_eq!(m.files.len(), 2);
    let e = mln_syntax::parse_model(
        "#include \"missing.mln\"\n",
        "x.mln",
        &ParseOptions::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("x.mln:1:1: cannot read"), "{e}");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn clausal_form_and_the_two_semantics() {
    let m = parse("A(t)\nB(t)\nC(t)\n3 A(x) ^ (B(x) v C(x))\n2 A(x) <=> B(x)\nA(x) => B(x).\n");
    let per_formula = mln_syntax::clausal_form(&m, Semantics::PerFormula).unwrap();
    assert_eq!(per_formula.formula_clauses[0].len(), 2);
    assert_eq!(per_formula.formula_clauses[1].len(), 2);
    assert!(per_formula.clauses.iter().all(|c| c.weight.is_none()));
    let alchemy = mln_syntax::clausal_form(&m, Semantics::AlchemyClauses).unwrap();
    assert_eq!(alchemy.clauses[0].weight, Some(Weight::Soft(1.5)));
    assert_eq!(alchemy.clauses[2].weight, Some(Weight::Soft(1.0)));
    assert_eq!(alchemy.clauses[4].weight, Some(Weight::Hard));
    // A => B is the clause !A v B.
    let hard = &alchemy.clauses[4];
    assert!(matches!(
        hard.literals[0],
        Literal::Atom {
            positive: false,
            ..
        }
    ));
    assert!(matches!(
        hard.literals[1],
        Literal::Atom { positive: true, .. }
    ));
    assert_eq!(hard.variables, [VarId(0)]);
}

#[test]
fn clausal_form_keeps_existentials_and_drops_tautologies() {
    let m = parse(
        "R(t, t)\nP(t)\n1 P(x) => EXIST y (R(x, y))\n1 P(x) v !P(x)\n1 !(EXIST y (R(x, y)))\n",
    );
    let cnf = mln_syntax::clausal_form(&m, Semantics::PerFormula).unwrap();
    let first = &cnf.clauses[cnf.formula_clauses[0].clone()][0];
    assert!(matches!(first.literals[1], Literal::Exists { .. }));
    assert_eq!(first.variables, [VarId(0)], "y is bound by the existential");
    assert!(
        cnf.formula_clauses[1].is_empty(),
        "a tautology has no clauses"
    );
    // !EXIST y R(x,y) is FORALL y !R(x,y): y is grounded like a free variable.
    let third = &cnf.clauses[cnf.formula_clauses[2].clone()][0];
    assert!(matches!(
        third.literals[0],
        Literal::Atom {
            positive: false,
            ..
        }
    ));
    assert_eq!(third.variables, [VarId(0), VarId(1)]);
}

#[test]
fn clausal_form_refuses_exponential_formulas() {
    // Found by fuzzing: nested `<=>` doubles the formula at each level.
    let text = format!("A(t)\n1 {}A(x)\n", "A(x) <=> ".repeat(60));
    let m = parse(&text);
    let err = mln_syntax::clausal_form(&m, Semantics::PerFormula).unwrap_err();
    assert!(
        err.to_string()
            .contains("test.mln:2:1: formula 0 needs more than"),
        "{err}"
    );
    let wide = format!("A(t)\n1 {}\n", vec!["(A(x) ^ A(y))"; 40].join(" v "));
    assert!(mln_syntax::clausal_form(&parse(&wide), Semantics::PerFormula).is_err());
}

#[test]
fn evaluating_a_grounding() {
    let m = parse("person = {A, B}\nR(person, person)\nP(person)\n1 P(x) => EXIST y (R(x, y))\n");
    let def = &m.formulas[0];
    let ctx = mln_syntax::eval::Context {
        def,
        domain_sizes: &[2],
    };
    let p = m.predicate_id("P").unwrap();
    let mut world = |pred: mln_syntax::PredicateId, args: &[ConstantId]| {
        // P(A) true, R(A, B) true, everything else false.
        if pred == p {
            args == [ConstantId(0)]
        } else {
            args == [ConstantId(0), ConstantId(1)]
        }
    };
    let mut binding = vec![ConstantId(0); def.variables.len()];
    assert!(mln_syntax::eval::formula(
        &ctx,
        &def.formula,
        &mut binding,
        &mut world
    ));
    binding[0] = ConstantId(1);
    assert!(mln_syntax::eval::formula(
        &ctx,
        &def.formula,
        &mut binding,
        &mut world
    ));
}

// ---- databases ----

const VEG: &str = "person = {P1, P2}\nvegetarian(person)\norders(person, dish!)\n";

fn db(model: &Model, text: &str) -> Vec<mln_syntax::Database> {
    mln_syntax::parse_databases(model, text, "test.db")
        .unwrap_or_else(|e| panic!("should parse:\n{e}"))
}

fn db_error(model: &Model, text: &str, line: u32, column: u32, phrase: &str) {
    let err = mln_syntax::parse_databases(model, text, "test.db").expect_err("should fail");
    let d = &err.diagnostics[0];
    assert!(
        d.message.contains(phrase),
        "{phrase:?} not in {:?}",
        d.message
    );
    assert_eq!((d.line, d.column), (line, column), "{err}");
}

#[test]
fn databases_atoms_negations_domains_and_separators() {
    let m = parse(VEG);
    let worlds = db(
        &m,
        "dish = {D1, D2}\nvegetarian(P1)\n!vegetarian(P2)\norders(P1, D1)\n---\norders(P2, D3)\n",
    );
    assert_eq!(worlds.len(), 2);
    assert_eq!(worlds[0].true_atoms.len(), 2);
    assert_eq!(worlds[0].false_atoms.len(), 1);
    let dish = m.domain_id("dish").unwrap();
    assert_eq!(worlds[0].domain(dish).constants(), ["D1", "D2"]);
    // Each world has its own constants.
    assert_eq!(worlds[1].domain(dish).constants(), ["D3"]);
    let veg = m.predicate_id("vegetarian").unwrap();
    let atom = mln_syntax::GroundAtom {
        predicate: veg,
        args: vec![ConstantId(1)],
    };
    assert_eq!(worlds[0].truth(&atom), Some(false));
    let text = mln_syntax::print_databases(&m, &worlds);
    let again = db(&m, &text);
    let strip = |w: &[mln_syntax::Database]| w.iter().map(|d| d.without_span()).collect::<Vec<_>>();
    assert_eq!(strip(&worlds), strip(&again));
}

#[test]
fn database_errors() {
    let m = parse(VEG);
    db_error(
        &m,
        "vegetarian(P3)\n",
        1,
        12,
        "not in the closed domain `person`",
    );
    db_error(
        &m,
        "orders(P1, D1)\norders(P1, D2)\n",
        2,
        1,
        "second true value",
    );
    db_error(
        &m,
        "vegetarian(P1)\n!vegetarian(P1)\n",
        2,
        1,
        "both true and false",
    );
    db_error(&m, "smokes(P1)\n", 1, 1, "undeclared predicate `smokes`");
    db_error(
        &m,
        "vegetarian(P1, P2)\n",
        1,
        1,
        "takes 1 argument(s), found 2",
    );
    db_error(&m, "0.3 vegetarian(P1)\n", 1, 1, "soft evidence");
    db_error(&m, "vegetarian(?x)\n", 1, 12, "variables are not allowed");
    db_error(&m, "food = {A}\n", 1, 1, "unknown domain `food`");
    db_error(&m, "vegetarian(P1\n", 1, 14, "expected `,` or `)`");
}

// ---- errors in models ----

#[test]
fn error_undeclared_predicate() {
    assert_error("P(t)\n1 P(x) ^ Q(x)\n", 2, 10, "undeclared predicate `Q`");
}

#[test]
fn error_wrong_arity() {
    assert_error(
        "P(t)\n1 P(x, y)\n",
        2,
        3,
        "`P` takes 1 argument(s), found 2",
    );
}

#[test]
fn error_variable_used_at_two_types() {
    assert_error(
        "P(a)\nQ(b)\n1 P(x) ^ Q(x)\n",
        3,
        12,
        "variable `x` is used here as `b` but as `a`",
    );
}

#[test]
fn error_constant_outside_closed_domain() {
    assert_error(
        "person = {Anna}\nP(person)\n1 P(Bob)\n",
        3,
        5,
        "`Bob` is not in the closed domain",
    );
}

#[test]
fn error_duplicate_declarations() {
    assert_error("P(t)\nP(t)\n", 2, 1, "predicate `P` is declared twice");
    assert_error("d = {A}\nd = {B}\n", 2, 1, "domain `d` is declared twice");
    assert_error("d = {A, A}\n", 1, 9, "listed twice");
    assert_error("P(t!, u!)\n", 1, 7, "more than one `!`");
}

#[test]
fn error_untyped_variable() {
    assert_error(
        "P(t)\n1 P(x) ^ y = z\n",
        2,
        10,
        "cannot infer the type of variable `y`",
    );
}

#[test]
fn error_syntax_expected() {
    assert_error("P(t)\n1 P(x) ^\n", 2, 9, "expected a formula");
    assert_error("P(t)\n1 (P(x)\n", 2, 8, "expected `)`");
    assert_error(
        "P(t)\n1 P(x) P(x)\n",
        2,
        8,
        "expected `^`, `v`, `=>`, `<=>`, `.`",
    );
    assert_error("P(t)\n1 P(x) & P(x)\n", 2, 8, "unexpected character '&'");
    assert_error(
        "P(t)\n1 P(x).\n",
        2,
        7,
        "hard formula (ending in `.`) takes no weight",
    );
    assert_error("P(t)\nlog(-1) P(x)\n", 2, 1, "`log` of a negative number");
    assert_error("P(t)\n1/0 P(x)\n", 2, 2, "division by zero");
    assert_error("d = {0,...,-5}\n", 1, 12, "empty range");
    assert_error("P(t)\n/* open\n", 2, 1, "unterminated `/*` comment");
    assert_error("P(t)\n1 P(\"abc)\n", 2, 5, "unterminated string");
    assert_error("P(t)\n1 P(+A)\n", 2, 6, "`+` must precede a variable");
    assert_error(
        "P(t)\n1 EXIST +x (P(x))\n",
        2,
        9,
        "expected a variable after the quantifier",
    );
}

#[test]
fn error_unsupported_constructs_are_named() {
    assert_error("#fuzzy\nP(t)\n", 1, 1, "unsupported construct `#fuzzy`");
    assert_error("#foo\n", 1, 1, "unsupported construct `#foo`");
    assert_error(
        "P(t)\nP(P(x)) = 0.5\n",
        2,
        1,
        "unsupported construct probability constraint",
    );
}

#[test]
fn error_directive_not_followed_by_a_formula() {
    assert_error("#fixweight\nP(t)\n", 1, 1, "must be followed by a formula");
    assert_error("P(t)\n#fixweight\n", 2, 1, "the file ends here");
}

#[test]
fn error_unique_names_a_plus_variable() {
    let text = "P(a, b)\n#unique{+?x,+?z}\n0 P(+?x, +?y)\n";
    assert_error(text, 2, 14, "`#unique` names `z`");
}

#[test]
fn error_plus_on_a_quantified_variable() {
    assert_error(
        "P(t)\n1 EXIST x (P(+x))\n",
        2,
        15,
        "`+` cannot mark the quantified variable",
    );
}

#[test]
fn error_deep_nesting_is_refused_without_overflow() {
    let n = 100_000;
    let text = format!("P(t)\n1 {}P(x){}\n", "(".repeat(n), ")".repeat(n));
    let e = error(&text);
    assert!(e.contains("nested too deeply"), "{e}");
    let bangs = format!("P(t)\n1 {}P(x)\n", "!".repeat(n));
    assert!(error(&bangs).contains("nested too deeply"));
    let implications = format!("P(t)\n1 {}P(x)\n", "P(x) => ".repeat(n));
    assert!(error(&implications).contains("nested too deeply"));
    let weight = format!("P(t)\n{}1{} P(x)\n", "(".repeat(n), ")".repeat(n));
    // A weight cannot start with `(`: this reads as a formula, which is nested too deeply.
    assert!(error(&weight).contains("nested too deeply"));
    let minus = format!("P(t)\n{}1 P(x)\n", "-".repeat(n));
    assert!(error(&minus).contains("nested too deeply"));
}

#[test]
fn several_errors_are_reported_up_to_a_cap() {
    let text = "P(t)\n1 Q(x)\n1 R(x)\n1 P(x, x)\n";
    let err = mln_syntax::parse_model(text, "test.mln", &ParseOptions::default()).unwrap_err();
    assert_eq!(err.diagnostics.len(), 3);
    assert!(err.to_string().ends_with("3 errors"));
    let many: String = "P(t)\n".to_string() + &"1 Q(x)\n".repeat(100);
    let err = mln_syntax::parse_model(&many, "test.mln", &ParseOptions::default()).unwrap_err();
    assert_eq!(
        err.diagnostics.len(),
        mln_syntax::error::MAX_DIAGNOSTICS_PER_FILE
    );
    assert_eq!(
        err.omitted,
        100 - mln_syntax::error::MAX_DIAGNOSTICS_PER_FILE
    );
    assert!(err.to_string().contains("more error(s) not shown"));
    // Syntax errors past the cap are counted too.
    let syntax: String = "P(t)\n".to_string() + &"1 P(x) ^\n".repeat(30);
    let err = mln_syntax::parse_model(&syntax, "test.mln", &ParseOptions::default()).unwrap_err();
    assert_eq!(err.diagnostics.len() + err.omitted, 30);
}

#[test]
fn rendering_quotes_the_line_with_a_caret() {
    let e = error("P(t)\n1 P(x) ^ Q(x)\n");
    let expected = "\
error: test.mln:2:10: undeclared predicate `Q`: declare it first, as in `Q(type, ...)`
  |
2 | 1 P(x) ^ Q(x)
  |          ^";
    assert_eq!(e, expected);
}

#[test]
fn models_built_in_code_print_and_parse() {
    use mln_syntax::{Atom, Domain, FormulaDef, Predicate, Variable};
    let mut m = Model::new();
    let person = m
        .add_domain(Domain::with_constants("person", true, ["Anna", "Bob"]))
        .unwrap();
    let smokes = m
        .add_predicate(Predicate {
            name: "Smokes".into(),
            args: vec![person],
            block: None,
            span: None,
        })
        .unwrap();
    let x = Variable {
        name: "x".into(),
        domain: person,
        per_constant: false,
        quantified: false,
    };
    m.formulas.push(FormulaDef::new(
        Formula::Atom(Atom {
            predicate: smokes,
            args: vec![Term::Var(VarId(0))],
        }),
        vec![x],
        Weight::Soft(0.25),
    ));
    assert!(m.add_domain(Domain::new("person", false)).is_err());
    round_trip(&m);
    m.formulas.remove(0);
    round_trip(&m);
}

#[test]
fn printer_leaves_open_domains_implicit_when_the_text_reproduces_them() {
    // Open domains come from predicate declarations and formula constants; the printer must
    // not fall back to the explicit `#open` extension for an ordinary model.
    let model =
        parse("Smokes(person)\nCancer(person)\n1.5 Smokes(x) => Cancer(x)\n0.5 Smokes(Anna)\n");
    let text = mln_syntax::print_model(&model);
    assert!(!text.contains("#open"), "printed:\n{text}");
    round_trip(&model);
}

/// The constants of one `.db` text against a pracmln text-evidence model, in world order.
fn text_constants(db: &str) -> Result<Vec<String>, mln_syntax::Error> {
    let m = mln_syntax::parse_model(
        "goggles_Text(cluster, text)\nplace(cluster, spot!)\n",
        "t.mln",
        &ParseOptions::default(),
    )
    .unwrap();
    let worlds = mln_syntax::parse_databases(&m, db, "t.db")?;
    let text = m.domain_id("text").unwrap();
    Ok(worlds[0].domain(text).constants().to_vec())
}

#[test]
fn pracmln_constants_in_evidence() {
    // OCR text evidence: pracmln's constant characters, glued without spaces.
    let got = text_constants(
        "goggles_Text(c0, COR_500.000_)\ngoggles_Text(c1, Voll-_Milch_)\n\
         goggles_Text(c2, O'Brien's)\ngoggles_Text(c3, Müller)\n\
         goggles_Text(c4, a:b;c$d~e\\f!g/h)\ngoggles_Text(c5, \"two words, quoted\")\n\
         goggles_Text(c6, 3.5-4)\ngoggles_Text(c7, -2)\ngoggles_Text(c8, $5)\n\
         goggles_Text(c9, 'single')\ngoggles_Text(c10, 1.0.)\n\
         goggles_Text(c11, coffee.n.01)\n",
    )
    .unwrap();
    assert_eq!(
        got,
        [
            "COR_500.000_",
            "Voll-_Milch_",
            "O'Brien's",
            "Müller",
            "a:b;c$d~e\\f!g/h",
            "two words, quoted",
            "3.5-4",
            "-2",
            "$5",
            "single",
            "1.0.",
            "coffee.n.01",
        ]
    );
    // A space ends a constant; the `!` of a negated atom is not part of one.
    let got = text_constants("!goggles_Text(c0, A)\ngoggles_Text(c1,B.C)\n").unwrap();
    assert_eq!(got, ["A", "B.C"]);
}

#[test]
fn pracmln_constants_errors_are_located() {
    let err = text_constants("goggles_Text(c0, COR 500)\n").unwrap_err();
    let d = &err.diagnostics[0];
    assert_eq!((d.line, d.column), (1, 22), "{err}");
    assert!(d.message.contains("expected `,` or `)`"), "{err}");
    let err = text_constants("goggles_Text(c0, A)\ngoggles_Text(c1, @x)\n").unwrap_err();
    let d = &err.diagnostics[0];
    assert_eq!((d.line, d.column), (2, 18), "{err}");
    assert!(d.message.contains("unexpected character '@'"), "{err}");
    let err = text_constants("goggles_Text(c0, $)\nplace$(c0, A)\n").unwrap_err();
    let d = &err.diagnostics[0];
    assert_eq!((d.line, d.column), (2, 6), "{err}");
    assert!(d.message.contains("expected `(`, found `$`"), "{err}");
}

#[test]
fn pracmln_constants_in_formulas_and_domains() {
    let m = parse(
        "text = {COR_500.000_, Voll-_Milch_, Müller}\nseen(text)\n\
         1 seen(COR_500.000_) ^ seen(Voll-_Milch_)\nseen(x) => x = Müller.\n",
    );
    let text = m.domain(m.domain_id("text").unwrap());
    assert_eq!(text.constants(), ["COR_500.000_", "Voll-_Milch_", "Müller"]);
    // The final `.` is the hard marker, not part of `Müller`.
    assert_eq!(m.formulas[1].weight, Weight::Hard);
    assert_eq!(m.formulas.len(), 2);
    round_trip(&m);
    let printed = mln_syntax::print_model(&m);
    assert!(printed.contains("\"COR_500.000_\""), "{printed}");
    // In Alchemy a lower-case name glued to more characters is a constant, not a variable.
    let m = parse("seen(text)\n1 seen(voll-milch) v seen(x)\n");
    assert_eq!(m.formulas[0].variables.len(), 1);
    round_trip(&m);
    // Predicate declarations keep their `!`.
    let m = parse("object(cluster, kind!)\n1 object(?c, Big-Cup)\n");
    assert_eq!(m.predicates()[0].block, Some(1));
    assert_eq!(m.domains()[1].constants(), ["Big-Cup"]);
}
