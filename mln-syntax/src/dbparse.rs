//! The `.db` parser: ground atoms, `!` negated atoms and domain declarations, one per line;
//! a line of three or more `-` separates two databases (worlds).

use crate::ast::DomainValues;
use crate::database::{Database, EvidenceError, GroundAtom};
use crate::error::Diagnostics;
use crate::lexer::{Tok, Token, tokenize};
use crate::model::{Dialect, DomainId, Model};
use crate::parser::{LineParser, PError, PResult, lines};
use crate::span::{FileId, SourceFile, Span};

/// Parses every database of a `.db` file against `model`.
pub(crate) fn parse_databases(
    model: &Model,
    file: &SourceFile,
    id: FileId,
    diags: &mut Diagnostics,
) -> Vec<Database> {
    let mut worlds = vec![Database::new(model)];
    parse_into(model, file, id, diags, &mut worlds, true);
    worlds
}

/// Parses one `.db` file into `worlds`, its atoms added to the last world (Alchemy's
/// `-e a.db,b.db` reads several files into one world this way, each error in its own file).
/// `---` starts a new world if `separators`, and is an error otherwise.
pub(crate) fn parse_into(
    model: &Model,
    file: &SourceFile,
    id: FileId,
    diags: &mut Diagnostics,
    worlds: &mut Vec<Database>,
    separators: bool,
) {
    let tokens = tokenize(file, id, diags);
    for line in lines(&tokens) {
        if is_separator(line) {
            if !separators {
                diags.report(
                    file,
                    line[0].span,
                    "a `---` world separator in evidence files merged into one world",
                );
                continue;
            }
            worlds.push(Database::new(model));
            continue;
        }
        let db = worlds.last_mut().expect("at least one world");
        if db.span.is_none() {
            db.span = Some(line[0].span);
        }
        if let Err(e) = evidence_line(model, db, line) {
            diags.report(file, e.span, e.message);
        }
    }
}

fn is_separator(line: &[Token<'_>]) -> bool {
    line.len() >= 3 && line.iter().all(|t| t.tok == Tok::Minus)
}

fn evidence_line(model: &Model, db: &mut Database, line: &[Token<'_>]) -> PResult<()> {
    let mut p = LineParser::new(line, Dialect::Alchemy, 1);
    if let (Some(Tok::Ident(_)), Some(Tok::Eq)) = (p.peek(), p.peek_at(1)) {
        return domain_line(model, db, &mut p);
    }
    if let Some(Tok::Number(_)) = p.peek() {
        return Err(PError {
            span: p.here(),
            message: "unsupported construct soft evidence (a truth value before an atom): \
                      mlnc reads Boolean evidence only; write `P(..)` or `!P(..)`"
                .into(),
        });
    }
    let value = !p.eat(&Tok::Bang);
    let Some(Tok::Ident(name)) = p.peek() else {
        return p.expected("a ground atom such as `Smokes(Anna)`, `!Smokes(Anna)` or a domain");
    };
    let name_span = p.bump().span;
    let Some(pid) = model.predicate_id(name) else {
        return Err(PError {
            span: name_span,
            message: format!("undeclared predicate `{name}` (not in the model)"),
        });
    };
    p.expect(&Tok::LParen, "`(`")?;
    let mut args = Vec::new();
    if !p.eat(&Tok::RParen) {
        loop {
            if let Some(Tok::QVar(_)) = p.peek() {
                return Err(PError {
                    span: p.here(),
                    message: "evidence atoms are ground: variables are not allowed".into(),
                });
            }
            args.push(p.constant_name("a constant")?);
            if p.eat(&Tok::RParen) {
                break;
            }
            p.expect(&Tok::Comma, "`,` or `)`")?;
        }
    }
    if !p.at_end() {
        return p.expected("the end of the line");
    }
    let predicate = model.predicate(pid);
    if predicate.arity() != args.len() {
        return Err(PError {
            span: name_span,
            message: format!(
                "`{name}` takes {} argument(s), found {}",
                predicate.arity(),
                args.len()
            ),
        });
    }
    let mut ids = Vec::with_capacity(args.len());
    for (arg, &domain) in args.iter().zip(&predicate.args) {
        ids.push(intern(db, domain, &arg.name, arg.span)?);
    }
    let atom_span = Span {
        end: line[line.len() - 1].span.end,
        ..line[0].span
    };
    db.add(
        model,
        GroundAtom {
            predicate: pid,
            args: ids,
        },
        value,
    )
    .map_err(|e| PError {
        span: atom_span,
        message: match e {
            EvidenceError::Contradiction => {
                "this atom is given both true and false in this world".into()
            }
            EvidenceError::BlockViolation => format!(
                "a second true value for the `!` argument of `{name}`: exactly one value may be \
                 true for the same other arguments"
            ),
            EvidenceError::BadAtom => "malformed atom".into(),
        },
    })
}

/// The id of `name` in the world's copy of `domain`, adding it if the domain is open.
fn intern(
    db: &mut Database,
    domain: DomainId,
    name: &str,
    span: Span,
) -> PResult<crate::ConstantId> {
    let d = &mut db.domains[domain.index()];
    if let Some(id) = d.constant_id(name) {
        return Ok(id);
    }
    if d.closed {
        return Err(PError {
            span,
            message: format!(
                "constant `{name}` is not in the closed domain `{}` declared in the model",
                d.name()
            ),
        });
    }
    Ok(d.intern(name))
}

fn domain_line(model: &Model, db: &mut Database, p: &mut LineParser<'_>) -> PResult<()> {
    let decl = p.domain_decl()?;
    let Some(domain) = model.domain_id(&decl.name.name) else {
        return Err(PError {
            span: decl.name.span,
            message: format!(
                "unknown domain `{}`: no predicate of the model uses it",
                decl.name.name
            ),
        });
    };
    match decl.values {
        DomainValues::List(values) => {
            for v in values {
                intern(db, domain, &v.name, v.span)?;
            }
        }
        DomainValues::Range { from, to } => {
            for v in from..=to {
                intern(db, domain, &v.to_string(), decl.span)?;
            }
        }
    }
    Ok(())
}
