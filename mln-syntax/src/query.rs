//! Query atoms, as `mlnc infer -q` and query files write them: `Smokes`, `Cancer(Anna)`,
//! `Friends(Anna, y)`, several on a line separated by commas. Arguments follow the language's
//! own term rule in the model's dialect (the same [`crate::parser`] code reads them): in
//! Alchemy a lower-case name is a variable and a capitalised name, a number or a quoted string
//! a constant; in pracmln `?x` is a variable and any other name a constant.

use crate::ast::Term;
use crate::error::Diagnostics;
use crate::lexer::{Tok, tokenize};
use crate::model::{Model, PredicateId};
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

/// A query atom: a predicate and, unless the whole predicate is queried, its arguments.
#[derive(Debug, Clone, PartialEq)]
pub struct QueryAtom {
    /// The predicate.
    pub predicate: PredicateId,
    /// `None` for a bare predicate name (every atom of it); otherwise one entry per argument.
    pub args: Option<Vec<QueryArg>>,
    /// The atom as written (for messages).
    pub text: String,
    /// Where it was written.
    pub span: Span,
}

/// Parses query atoms against `model` (predicates and arities are checked); `path` names the
/// text in messages. Each line holds one or more atoms separated by commas; `//` comments are
/// skipped.
pub(crate) fn parse_queries(
    model: &Model,
    file: &SourceFile,
    diags: &mut Diagnostics,
) -> Vec<QueryAtom> {
    let tokens = tokenize(file, FileId(0), diags);
    let mut out = Vec::new();
    for line in lines(&tokens) {
        let mut p = LineParser::new(line, model.dialect, 1);
        loop {
            match query_atom(model, file, &mut p) {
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

fn query_atom(model: &Model, file: &SourceFile, p: &mut LineParser<'_>) -> PResult<QueryAtom> {
    let Some(Tok::Ident(name)) = p.peek() else {
        return p.expected("a predicate name such as `Smokes` or an atom such as `Cancer(Anna)`");
    };
    let name_span = p.bump().span;
    let Some(predicate) = model.predicate_id(name) else {
        return Err(PError {
            span: name_span,
            message: format!("undeclared predicate `{name}` (not in the model)"),
        });
    };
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
        let arity = model.predicate(predicate).arity();
        if args.len() != arity {
            return Err(PError {
                span: name_span,
                message: format!("`{name}` takes {arity} argument(s), found {}", args.len()),
            });
        }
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
        predicate,
        args,
        text,
        span,
    })
}

#[cfg(test)]
mod tests {
    use super::QueryArg::{Const, Var};
    use super::*;
    use crate::{ParseOptions, parse_model};

    fn model(text: &str) -> Model {
        parse_model(text, "m.mln", &ParseOptions::default()).unwrap()
    }

    fn args(m: &Model, q: &str) -> Vec<Option<Vec<QueryArg>>> {
        crate::parse_queries(m, q, "query")
            .unwrap()
            .into_iter()
            .map(|q| q.args)
            .collect()
    }

    #[test]
    fn alchemy_rule_lower_case_is_a_variable() {
        let m = model("Friends(person, person)\nSmokes(person)\n1 Friends(x, y) => Smokes(x)\n");
        let q = crate::parse_queries(&m, "Smokes, Friends(Anna, y)\nFriends(\"anna\", 3)", "q")
            .unwrap();
        assert_eq!(q.len(), 3);
        assert_eq!(q[0].args, None);
        assert_eq!(q[1].args, Some(vec![Const("Anna".into()), Var("y".into())]));
        assert_eq!(q[1].text, "Friends(Anna, y)");
        assert_eq!(
            q[2].args,
            Some(vec![Const("anna".into()), Const("3".into())])
        );
        assert_eq!((q[2].span.line, q[2].span.column), (2, 1));
        assert_eq!(
            args(&m, "Friends(_a, B)"),
            [Some(vec![Var("_a".into()), Const("B".into())])]
        );
    }

    #[test]
    fn pracmln_rule_question_mark_is_a_variable() {
        let m = model("object(cluster, kind!)\n1 object(?c, Fork)\n");
        assert_eq!(
            args(&m, "object(?c, fork)"),
            [Some(vec![Var("c".into()), Const("fork".into())])]
        );
        // pracmln's constant characters, as in evidence.
        assert_eq!(
            args(&m, "object(C1, Big-Cup.1), object(?c, coffee.n.01)"),
            [
                Some(vec![Const("C1".into()), Const("Big-Cup.1".into())]),
                Some(vec![Var("c".into()), Const("coffee.n.01".into())])
            ]
        );
    }

    #[test]
    fn located_errors() {
        let m = model("Friends(person, person)\nSmokes(person)\n1 Friends(x, y) => Smokes(x)\n");
        let err = |q: &str| {
            let e = crate::parse_queries(&m, q, "query").unwrap_err();
            let d = &e.diagnostics[0];
            (d.column, d.message.clone())
        };
        let (col, msg) = err("Smokes, Cancer(Anna)");
        assert_eq!(col, 9);
        assert!(msg.contains("undeclared predicate `Cancer`"), "{msg}");
        let (col, msg) = err("Friends(Anna)");
        assert_eq!(col, 1);
        assert!(msg.contains("takes 2 argument(s), found 1"), "{msg}");
        let (col, msg) = err("Friends(Anna, ?y)");
        assert_eq!(col, 15);
        assert!(msg.contains("pracmln variable"), "{msg}");
        let (col, msg) = err("Smokes(Anna");
        assert_eq!(col, 12);
        assert!(msg.contains("expected `,` or `)`"), "{msg}");
        let (_, msg) = err("Smokes Cancer");
        assert!(
            msg.contains("expected `,` between two query atoms"),
            "{msg}"
        );
        let (_, msg) = err("Smokes(+x)");
        assert!(msg.contains("no meaning in a query"), "{msg}");
    }
}
