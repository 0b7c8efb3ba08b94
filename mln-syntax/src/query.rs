//! Query atoms, as `mlnc infer -q` and query files write them: `Smokes`, `Cancer(Anna)`,
//! `Friends(Anna, y)`, several on a line separated by commas. Arguments follow the language's
//! own term rule in the model's dialect (the same `LineParser::term` reads them): in Alchemy a
//! lower-case name is a variable and a capitalised name, a number or a quoted string a
//! constant; in pracmln `?x` is a variable and any other name a constant. Names are resolved
//! by the caller (the grounder), which also knows the world's constants.

use crate::ast::Term;
use crate::error::Diagnostics;
use crate::lexer::{Tok, tokenize};
use crate::model::Dialect;
use crate::parser::{LineParser, PError, PResult, lines};
use crate::span::{FileId, SourceFile, Span};

/// One argument of a query atom.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum QueryArg {
    /// A constant, by name (resolved against the world's domain by the caller, since evidence
    /// may add constants to open domains).
    Const(String),
    /// A variable: every constant of the argument's domain.
    Var(String),
}

/// A query atom: a predicate name and, unless the whole predicate is queried, its arguments.
#[derive(Debug, Clone, PartialEq)]
pub struct QueryAtom {
    /// The predicate's name.
    pub predicate: String,
    /// `None` for a bare predicate name (every atom of it); otherwise one entry per argument.
    pub args: Option<Vec<QueryArg>>,
    /// The atom as written (for messages).
    pub text: String,
    /// Where it was written.
    pub span: Span,
}

/// Parses query atoms in `dialect`. Each line holds one or more atoms separated by commas;
/// `//` comments are skipped.
pub(crate) fn parse_queries(
    file: &SourceFile,
    dialect: Dialect,
    diags: &mut Diagnostics,
) -> Vec<QueryAtom> {
    let tokens = tokenize(file, FileId(0), diags);
    let mut out = Vec::new();
    for line in lines(&tokens) {
        let mut p = LineParser::new(line, dialect, 1);
        loop {
            match query_atom(file, &mut p) {
                Ok(q) => out.push(q),
                Err(e) => {
                    diags.report(file, e.span, e.message);
                    break;
                }
            }
            if p.at_end() {
                break;
            }
            if let Err(e) = p.expect(&Tok::Comma, "`,` between two query atoms") {
                diags.report(file, e.span, e.message);
                break;
            }
        }
    }
    out
}

fn query_atom(file: &SourceFile, p: &mut LineParser<'_>) -> PResult<QueryAtom> {
    let Some(Tok::Ident(name)) = p.peek() else {
        return p.expected("a predicate name such as `Smokes` or an atom such as `Cancer(Anna)`");
    };
    let name_span = p.bump().span;
    let mut end = name_span;
    let args = if p.eat(&Tok::LParen) {
        let mut args = Vec::new();
        if p.peek() != Some(&Tok::RParen) {
            loop {
                args.push(match p.term()? {
                    Term::Var { name, plus: true } => {
                        return Err(PError {
                            span: name.span,
                            message: "`+` (one weight per constant) has no meaning in a query"
                                .into(),
                        });
                    }
                    Term::Var { name, .. } => QueryArg::Var(name.name),
                    Term::Const(name) => QueryArg::Const(name.name),
                });
                if p.peek() == Some(&Tok::RParen) {
                    break;
                }
                p.expect(&Tok::Comma, "`,` or `)` in the argument list")?;
            }
        }
        end = p.expect(&Tok::RParen, "`)`")?;
        Some(args)
    } else {
        None
    };
    let span = Span {
        end: end.end,
        ..name_span
    };
    let text = file
        .text
        .get(span.start as usize..span.end as usize)
        .unwrap_or(name)
        .to_string();
    Ok(QueryAtom {
        predicate: name.to_string(),
        args,
        text,
        span,
    })
}

#[cfg(test)]
mod tests {
    use super::QueryArg::{Const, Var};
    use super::*;

    fn args(q: &str, dialect: Dialect) -> Vec<(String, Option<Vec<QueryArg>>)> {
        crate::parse_queries(q, "query", dialect)
            .unwrap()
            .into_iter()
            .map(|q| (q.predicate, q.args))
            .collect()
    }

    #[test]
    fn alchemy_rule_lower_case_is_a_variable() {
        let q = crate::parse_queries(
            "Smokes, Friends(Anna, y)\nFriends(\"anna\", 3)",
            "q",
            Dialect::Alchemy,
        )
        .unwrap();
        assert_eq!(q.len(), 3);
        assert_eq!((q[0].predicate.as_str(), &q[0].args), ("Smokes", &None));
        assert_eq!(q[1].args, Some(vec![Const("Anna".into()), Var("y".into())]));
        assert_eq!(q[1].text, "Friends(Anna, y)");
        assert_eq!(
            q[2].args,
            Some(vec![Const("anna".into()), Const("3".into())])
        );
        assert_eq!((q[2].span.line, q[2].span.column), (2, 1));
        assert_eq!(
            args("Friends(_a, B)", Dialect::Alchemy)[0].1,
            Some(vec![Var("_a".into()), Const("B".into())])
        );
        assert_eq!(args("P()", Dialect::Alchemy)[0].1, Some(vec![]));
    }

    #[test]
    fn pracmln_rule_question_mark_is_a_variable() {
        assert_eq!(
            args("object(?c, fork)", Dialect::Pracmln)[0].1,
            Some(vec![Var("c".into()), Const("fork".into())])
        );
        // pracmln's constant characters, as in evidence.
        let got = args(
            "object(C1, Big-Cup.1), object(?c, coffee.n.01)",
            Dialect::Pracmln,
        );
        assert_eq!(
            got[0].1,
            Some(vec![Const("C1".into()), Const("Big-Cup.1".into())])
        );
        assert_eq!(
            got[1].1,
            Some(vec![Var("c".into()), Const("coffee.n.01".into())])
        );
    }

    #[test]
    fn located_errors() {
        let err = |q: &str| {
            let e = crate::parse_queries(q, "query", Dialect::Alchemy).unwrap_err();
            let d = &e.diagnostics[0];
            (d.column, d.message.clone())
        };
        let (col, msg) = err("Friends(Anna, ?y)");
        assert_eq!(col, 15);
        assert!(msg.contains("pracmln variable"), "{msg}");
        let (col, msg) = err("Smokes(Anna");
        assert_eq!(col, 12);
        assert!(msg.contains("expected `,` or `)`"), "{msg}");
        let (col, msg) = err("Smokes Cancer");
        assert_eq!(col, 8);
        assert!(
            msg.contains("expected `,` between two query atoms"),
            "{msg}"
        );
        let (_, msg) = err("Smokes(+x)");
        assert!(msg.contains("no meaning in a query"), "{msg}");
        let (col, msg) = err("Smokes, (A)");
        assert_eq!(col, 9);
        assert!(msg.contains("expected a predicate name"), "{msg}");
    }
}
