//! The printer: any [`Model`] back to `.mln` text that parses to the same model.
//!
//! Layout: closed domains (in id order), predicate declarations (in id order), then formulas.
//! Sub-formulas that are not atoms, equalities or negated atoms are parenthesised, so the
//! printed tree is exactly the model's tree (no reliance on precedence or associativity).

use crate::model::{Dialect, Formula, FormulaDef, Model, Predicate, Term, Weight};
use std::fmt::Write;

pub(crate) fn print_model(model: &Model, dialect: Dialect) -> String {
    let text = render(model, dialect, false);
    // Open domains are normally implicit: created by predicate declarations, their constants
    // coming from the formulas. A model edited in code may not be reproduced that way (a
    // constant no formula mentions, a domain no predicate uses, another id order); then every
    // domain is declared explicitly, open ones with the `#open` extension.
    let options = crate::ParseOptions {
        dialect: Some(dialect),
        ..crate::ParseOptions::default()
    };
    match crate::parse_model(&text, "<printed>", &options) {
        Ok(again) if again.domains_without_spans() == model.domains_without_spans() => text,
        _ => render(model, dialect, true),
    }
}

/// A predicate's declaration as `.mln` text: `object(cluster, object!)`.
pub(crate) fn predicate_declaration(model: &Model, p: &Predicate) -> String {
    let args: Vec<String> = p
        .args
        .iter()
        .enumerate()
        .map(|(i, d)| {
            let bang = if p.block == Some(i) { "!" } else { "" };
            format!("{}{bang}", model.domain(*d).name())
        })
        .collect();
    format!("{}({})", p.name, args.join(", "))
}

fn render(model: &Model, dialect: Dialect, explicit_domains: bool) -> String {
    let mut out = String::new();
    let declared: Vec<_> = model
        .domains()
        .iter()
        .filter(|d| d.closed || explicit_domains)
        .collect();
    if !declared.is_empty() {
        out.push_str("// domain declarations\n");
        for d in declared {
            let open = if d.closed { "" } else { "#open " };
            let _ = writeln!(
                out,
                "{open}{} = {{{}}}",
                d.name(),
                domain_values(d, dialect)
            );
        }
        out.push('\n');
    }
    if !model.predicates().is_empty() {
        out.push_str("// predicate declarations\n");
        for p in model.predicates() {
            let _ = writeln!(out, "{}", predicate_declaration(model, p));
        }
        out.push('\n');
    }
    if !model.formulas.is_empty() {
        out.push_str("// formulas\n");
        for f in &model.formulas {
            print_formula_def(&mut out, model, f, dialect);
        }
    }
    out
}

fn domain_values(d: &crate::Domain, dialect: Dialect) -> String {
    let ints: Option<Vec<i64>> = d.constants().iter().map(|c| integer_name(c)).collect();
    if let Some(ints) = ints {
        if ints.len() >= 3 && ints.windows(2).all(|w| w[1] == w[0] + 1) {
            return format!("{},...,{}", ints[0], ints[ints.len() - 1]);
        }
    }
    d.constants()
        .iter()
        .map(|c| constant_text(c, dialect, true))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The integer a constant name spells exactly (`"007"` is not `7`).
fn integer_name(name: &str) -> Option<i64> {
    let v: i64 = name.parse().ok()?;
    (v.to_string() == name).then_some(v)
}

/// A constant as it must be written: bare if the lexer reads it back as one name, else quoted.
fn constant_text(name: &str, dialect: Dialect, in_declaration: bool) -> String {
    // Other constants (`COR_500.000_`, `Voll-_Milch_`, `O'Brien`) would read back bare as
    // well, but only where a constant is expected: quoting them is correct everywhere.
    let ident_shaped = name.chars().next().is_some_and(crate::lexer::is_name_start)
        && name.chars().all(crate::lexer::is_name_char);
    let bare = if integer_name(name).is_some() && !name.starts_with('-') {
        true
    } else if !ident_shaped || name == "v" {
        false
    } else if in_declaration || dialect == Dialect::Pracmln {
        true
    } else {
        // In Alchemy formulas a lower-case name would read as a variable.
        !crate::parser::is_alchemy_variable(name)
    };
    if bare {
        name.to_string()
    } else {
        let escaped = name.replace('\\', "\\\\").replace('"', "\\\"");
        format!("\"{escaped}\"")
    }
}

fn weight_text(w: f64) -> String {
    if w == f64::INFINITY {
        "inf".into()
    } else if w == f64::NEG_INFINITY {
        "-inf".into()
    } else {
        // Rust prints the shortest decimal that reads back as the same f64 (`1e-7` style for
        // very small or large magnitudes).
        format!("{w:?}")
    }
}

fn print_formula_def(out: &mut String, model: &Model, f: &FormulaDef, dialect: Dialect) {
    if f.fixed_weight {
        out.push_str("#fixweight\n");
    }
    for group in &f.unique {
        let names: Vec<String> = group
            .iter()
            .map(|v| format!("+{}", var_text(&f.variables[v.index()].name, dialect)))
            .collect();
        let _ = writeln!(out, "#unique{{{}}}", names.join(","));
    }
    let p = Printer {
        model,
        def: f,
        dialect,
        pracmln_without_variables: dialect == Dialect::Pracmln
            && model.formulas.iter().all(|f| f.variables.is_empty()),
    };
    let mut body = String::new();
    p.formula(&mut body, &f.formula);
    // A formula that starts like a weight (`0 = x`, `+x = y`, `inf = ?x`) is parenthesised.
    let looks_like_weight = body.starts_with(|c: char| c.is_ascii_digit() || "+-.".contains(c))
        || body.starts_with("inf")
        || body.starts_with("Infinity");
    if looks_like_weight {
        body = format!("({body})");
    }
    match f.weight {
        Weight::Soft(w) => {
            // `inf (A ^ B) => C` would read as an atom of a predicate `inf`; `+inf` cannot.
            let weight = match weight_text(w) {
                t if t == "inf" && body.starts_with('(') => "+inf".to_string(),
                t => t,
            };
            let _ = writeln!(out, "{weight} {body}");
        }
        Weight::Hard => {
            let _ = writeln!(out, "{body}.");
        }
        Weight::Unspecified => {
            // A lone atom line would read as a predicate declaration: parenthesise it.
            if matches!(f.formula, Formula::Atom(_)) {
                let _ = writeln!(out, "({body})");
            } else {
                let _ = writeln!(out, "{body}");
            }
        }
    }
}

fn var_text(name: &str, dialect: Dialect) -> String {
    match dialect {
        Dialect::Alchemy => name.to_string(),
        Dialect::Pracmln => format!("?{name}"),
    }
}

struct Printer<'a> {
    model: &'a Model,
    def: &'a FormulaDef,
    dialect: Dialect,
    pracmln_without_variables: bool,
}

impl Printer<'_> {
    fn term(&self, out: &mut String, t: Term) {
        match t {
            Term::Var(v) => {
                let var = &self.def.variables[v.index()];
                if var.per_constant {
                    out.push('+');
                }
                out.push_str(&var_text(&var.name, self.dialect));
            }
            Term::Const { domain, id } => {
                let name = self.model.domain(domain).constant_name(id);
                // pracmln text without any `?x` reads as Alchemy when auto-detected, where a
                // bare lower-case constant would be a variable: quote those then.
                let dialect = if self.pracmln_without_variables {
                    Dialect::Alchemy
                } else {
                    self.dialect
                };
                out.push_str(&constant_text(name, dialect, false));
            }
        }
    }

    /// Atoms, equalities and `!` of those print without parentheses.
    fn is_simple(f: &Formula) -> bool {
        match f {
            Formula::Atom(_) | Formula::Equal(..) => true,
            Formula::Not(inner) => Self::is_simple(inner),
            _ => false,
        }
    }

    fn operand(&self, out: &mut String, f: &Formula) {
        if Self::is_simple(f) {
            self.formula(out, f);
        } else {
            out.push('(');
            self.formula(out, f);
            out.push(')');
        }
    }

    fn formula(&self, out: &mut String, f: &Formula) {
        match f {
            Formula::Atom(a) => {
                out.push_str(&self.model.predicate(a.predicate).name);
                out.push('(');
                for (i, &t) in a.args.iter().enumerate() {
                    if i > 0 {
                        out.push_str(", ");
                    }
                    self.term(out, t);
                }
                out.push(')');
            }
            Formula::Equal(l, r) => {
                self.term(out, *l);
                out.push_str(" = ");
                self.term(out, *r);
            }
            Formula::Not(inner) => {
                if let Formula::Equal(l, r) = inner.as_ref() {
                    self.term(out, *l);
                    out.push_str(match self.dialect {
                        Dialect::Alchemy => " != ",
                        Dialect::Pracmln => " =/= ",
                    });
                    self.term(out, *r);
                } else {
                    out.push('!');
                    self.operand(out, inner);
                }
            }
            Formula::And(parts) | Formula::Or(parts) => {
                let op = if matches!(f, Formula::And(_)) {
                    " ^ "
                } else {
                    " v "
                };
                for (i, part) in parts.iter().enumerate() {
                    if i > 0 {
                        out.push_str(op);
                    }
                    self.operand(out, part);
                }
            }
            Formula::Implies(a, b) | Formula::Equiv(a, b) => {
                self.operand(out, a);
                out.push_str(if matches!(f, Formula::Implies(..)) {
                    " => "
                } else {
                    " <=> "
                });
                self.operand(out, b);
            }
            Formula::Exists(vars, body) | Formula::Forall(vars, body) => {
                out.push_str(if matches!(f, Formula::Exists(..)) {
                    "EXIST "
                } else {
                    "FORALL "
                });
                for (i, v) in vars.iter().enumerate() {
                    if i > 0 {
                        out.push(',');
                    }
                    out.push_str(&var_text(&self.def.variables[v.index()].name, self.dialect));
                }
                out.push_str(" (");
                self.formula(out, body);
                out.push(')');
            }
        }
    }
}

/// Writes databases as `.db` text (worlds separated by `---`): first the constants each world
/// adds to the model's domains, then its true atoms, then its false atoms, in their orders.
pub(crate) fn print_databases(model: &Model, worlds: &[crate::Database]) -> String {
    let mut out = String::new();
    for (i, db) in worlds.iter().enumerate() {
        if i > 0 {
            out.push_str("---\n");
        }
        for (domain, base) in db.domains.iter().zip(model.domains()) {
            if domain.len() > base.len() {
                let added: Vec<String> = domain.constants()[base.len()..]
                    .iter()
                    .map(|c| constant_text(c, Dialect::Pracmln, true))
                    .collect();
                let _ = writeln!(out, "{} = {{{}}}", domain.name(), added.join(", "));
            }
        }
        for (atoms, prefix) in [(&db.true_atoms, ""), (&db.false_atoms, "!")] {
            for atom in atoms {
                let predicate = model.predicate(atom.predicate);
                let args: Vec<String> = atom
                    .args
                    .iter()
                    .zip(&predicate.args)
                    .map(|(c, d)| {
                        constant_text(db.domain(*d).constant_name(*c), Dialect::Pracmln, true)
                    })
                    .collect();
                let _ = writeln!(out, "{prefix}{}({})", predicate.name, args.join(", "));
            }
        }
    }
    out
}
