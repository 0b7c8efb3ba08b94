//! The `.mln` parser: hand-written recursive descent, one line at a time (a declaration or a
//! formula is one line), so that an error costs only its line and the rest of the file is
//! still checked. Nesting is bounded by [`crate::ParseOptions::max_depth`].

use crate::ParseOptions;
use crate::ast::Formula as F;
use crate::ast::{
    ArgDecl, BareAtom, DomainDecl, DomainValues, FormulaDecl, Ident, Item, MlnFile, Term,
    WeightSyntax,
};
use crate::error::Diagnostics;
use crate::lexer::{Tok, Token, tokenize};
use crate::model::Dialect;
use crate::span::{FileId, SourceFile, Span};

/// Ranges larger than this (`{0,...,n}`) are refused: a typo must not allocate gigabytes.
pub(crate) const MAX_RANGE_LEN: i64 = 1_000_000;

/// A parse error: where, and what was expected.
pub(crate) struct PError {
    pub(crate) span: Span,
    pub(crate) message: String,
}

pub(crate) type PResult<T> = Result<T, PError>;

/// Picks the dialect of a file from its tokens: pracmln if it uses `?x`, `=/=` or `#unique`.
pub(crate) fn detect_dialect(tokens: &[Token<'_>]) -> Dialect {
    let pracmln = tokens.iter().any(|t| match &t.tok {
        Tok::QVar(_) | Tok::EqSlashEq => true,
        Tok::Directive(d) => *d == "unique",
        _ => false,
    });
    if pracmln {
        Dialect::Pracmln
    } else {
        Dialect::Alchemy
    }
}

/// Splits a token list into lines (without the newline tokens), skipping empty lines.
pub(crate) fn lines<'a>(tokens: &'a [Token<'a>]) -> impl Iterator<Item = &'a [Token<'a>]> {
    tokens
        .split(|t| t.tok == Tok::Newline)
        .filter(|l| !l.is_empty())
}

/// Parses one `.mln` file. Every problem goes to `diags`; the returned file holds the items
/// that parsed.
pub(crate) fn parse_mln(
    file: &SourceFile,
    id: FileId,
    options: &ParseOptions,
    diags: &mut Diagnostics,
) -> MlnFile {
    let tokens = tokenize(file, id, diags);
    let dialect = options.dialect.unwrap_or_else(|| detect_dialect(&tokens));
    let mut items = Vec::new();
    let mut pending = Pending::default();
    for line in lines(&tokens) {
        let mut p = LineParser::new(line, dialect, options.max_depth);
        match p.item(&mut pending) {
            Ok(Some(item)) => items.push(item),
            Ok(None) => {}
            Err(e) => {
                pending = Pending::default();
                diags.report(file, e.span, e.message);
            }
        }
    }
    if let Some(span) = pending.first_span {
        diags.report(
            file,
            span,
            "this directive applies to the next formula, but the file ends here",
        );
    }
    MlnFile { dialect, items }
}

/// Directives (`#unique`, `#fixweight`) waiting for the formula they apply to.
#[derive(Default)]
pub(crate) struct Pending {
    unique: Vec<Vec<Ident>>,
    fixed_weight: bool,
    first_span: Option<Span>,
}

/// A parser over the tokens of one line.
pub(crate) struct LineParser<'t> {
    toks: &'t [Token<'t>],
    pos: usize,
    dialect: Dialect,
    max_depth: usize,
    depth: usize,
}

fn join(a: Span, b: Span) -> Span {
    Span {
        end: b.end.max(a.end),
        ..a
    }
}

impl<'t> LineParser<'t> {
    pub(crate) fn new(toks: &'t [Token<'t>], dialect: Dialect, max_depth: usize) -> Self {
        LineParser {
            toks,
            pos: 0,
            dialect,
            max_depth,
            depth: 0,
        }
    }

    pub(crate) fn peek(&self) -> Option<&'t Tok<'t>> {
        self.toks.get(self.pos).map(|t| &t.tok)
    }

    pub(crate) fn peek_at(&self, ahead: usize) -> Option<&'t Tok<'t>> {
        self.toks.get(self.pos + ahead).map(|t| &t.tok)
    }

    /// The span of the current token, or just past the last one at the end of the line.
    pub(crate) fn here(&self) -> Span {
        match self.toks.get(self.pos) {
            Some(t) => t.span,
            None => {
                let last = self.toks.last().map(|t| t.span).unwrap_or_default();
                Span {
                    start: last.end,
                    end: last.end + 1,
                    column: last.column + (last.end - last.start).max(1),
                    ..last
                }
            }
        }
    }

    /// True if the current token is the name `word` (without allocating).
    fn peek_is_ident(&self, word: &str) -> bool {
        matches!(self.peek(), Some(Tok::Ident(n)) if *n == word)
    }

    pub(crate) fn at_end(&self) -> bool {
        self.pos >= self.toks.len()
    }

    pub(crate) fn bump(&mut self) -> &'t Token<'t> {
        let t = &self.toks[self.pos];
        self.pos += 1;
        t
    }

    pub(crate) fn eat(&mut self, tok: &Tok) -> bool {
        if self.peek() == Some(tok) {
            self.pos += 1;
            true
        } else {
            false
        }
    }

    pub(crate) fn found(&self) -> String {
        match self.peek() {
            Some(t) => t.describe(),
            None => "the end of the line".into(),
        }
    }

    pub(crate) fn expected<T>(&self, what: &str) -> PResult<T> {
        Err(PError {
            span: self.here(),
            message: format!("expected {what}, found {}", self.found()),
        })
    }

    pub(crate) fn expect(&mut self, tok: &Tok, what: &str) -> PResult<Span> {
        if self.peek() == Some(tok) {
            Ok(self.bump().span)
        } else {
            self.expected(what)
        }
    }

    fn enter(&mut self) -> PResult<()> {
        self.depth += 1;
        if self.depth > self.max_depth {
            return Err(PError {
                span: self.here(),
                message: format!(
                    "formula nested too deeply (more than {} levels of parentheses, `!`, \
                     quantifiers or `=>`/`<=>`)",
                    self.max_depth
                ),
            });
        }
        Ok(())
    }

    fn leave(&mut self) {
        self.depth -= 1;
    }

    fn ident(&mut self, what: &str) -> PResult<Ident> {
        match self.peek() {
            Some(Tok::Ident(name)) => {
                let span = self.bump().span;
                Ok(Ident {
                    name: name.to_string(),
                    span,
                })
            }
            _ => self.expected(what),
        }
    }

    fn unsupported<T>(&self, span: Span, construct: &str, reason: &str) -> PResult<T> {
        Err(PError {
            span,
            message: format!("unsupported construct {construct}: {reason}"),
        })
    }

    /// One line of a `.mln` file.
    fn item(&mut self, pending: &mut Pending) -> PResult<Option<Item>> {
        let first = self.toks[0].span;
        if let Some(Tok::Directive(d)) = self.peek() {
            self.bump();
            return self.directive(d, first, pending);
        }
        let item = self.declaration_or_formula(pending)?;
        if let (false, Some(span)) = (matches!(item, Item::Formula(_)), pending.first_span) {
            return Err(PError {
                span,
                message: "`#unique` and `#fixweight` must be followed by a formula, \
                          not a declaration"
                    .into(),
            });
        }
        Ok(Some(item))
    }

    fn directive(
        &mut self,
        name: &str,
        span: Span,
        pending: &mut Pending,
    ) -> PResult<Option<Item>> {
        match name {
            "include" => {
                let path = match self.peek() {
                    Some(Tok::Str(s)) => s.to_string(),
                    _ => return self.expected("a quoted file name after `#include`"),
                };
                self.bump();
                self.end_of_line()?;
                Ok(Some(Item::Include { path, span }))
            }
            "unique" => {
                self.expect(&Tok::LBrace, "`{` after `#unique`")?;
                let mut group = Vec::new();
                loop {
                    self.eat(&Tok::Plus);
                    let var = match (self.peek(), self.dialect) {
                        (Some(Tok::QVar(name)), _) => name.to_string(),
                        (Some(Tok::Ident(name)), Dialect::Alchemy) => name.to_string(),
                        _ => return self.expected("a variable in `#unique{..}`"),
                    };
                    let span = self.bump().span;
                    group.push(Ident {
                        name: var.to_string(),
                        span,
                    });
                    if !self.eat(&Tok::Comma) {
                        break;
                    }
                }
                self.expect(&Tok::RBrace, "`,` or `}`")?;
                self.end_of_line()?;
                pending.unique.push(group);
                pending.first_span.get_or_insert(span);
                Ok(None)
            }
            "open" => {
                let mut decl = self.domain_decl()?;
                decl.open = true;
                Ok(Some(Item::Domain(decl)))
            }
            "fixweight" => {
                self.end_of_line()?;
                pending.fixed_weight = true;
                pending.first_span.get_or_insert(span);
                Ok(None)
            }
            "fuzzy" => self.unsupported(
                span,
                "`#fuzzy`",
                "fuzzy predicates (truth values in [0,1]) are not part of the Boolean MLN \
                 semantics mlnc implements",
            ),
            other => self.unsupported(
                span,
                &format!("`#{other}`"),
                "the known directives are `#include`, `#unique`, `#fixweight` and `#open`",
            ),
        }
    }

    fn end_of_line(&self) -> PResult<()> {
        if self.at_end() {
            Ok(())
        } else {
            self.expected("the end of the line")
        }
    }

    fn declaration_or_formula(&mut self, pending: &mut Pending) -> PResult<Item> {
        if let (Some(Tok::Ident(_)), Some(Tok::Eq), Some(Tok::LBrace)) =
            (self.peek(), self.peek_at(1), self.peek_at(2))
        {
            return self.domain_decl().map(Item::Domain);
        }
        if let Some(item) = self.try_predicate_decl() {
            return Ok(item);
        }
        self.probability_constraint_check()?;
        let start = self.here();
        let weight = self.weight()?;
        let formula = self.formula()?;
        let mut hard = false;
        if self.peek() == Some(&Tok::Dot) {
            let dot = self.bump().span;
            hard = true;
            if weight != WeightSyntax::None {
                return Err(PError {
                    span: dot,
                    message: "a hard formula (ending in `.`) takes no weight: remove the weight \
                              or the `.`"
                        .into(),
                });
            }
        }
        if !self.at_end() {
            return self.expected("`^`, `v`, `=>`, `<=>`, `.` or the end of the line");
        }
        let end = self.toks[self.toks.len() - 1].span;
        let pending = std::mem::take(pending);
        Ok(Item::Formula(FormulaDecl {
            weight,
            hard,
            formula,
            unique: pending.unique,
            fixed_weight: pending.fixed_weight,
            span: join(start, end),
        }))
    }

    /// `name = {A, B}` or `name = {0, ..., 10}` (also used by the `.db` parser).
    pub(crate) fn domain_decl(&mut self) -> PResult<DomainDecl> {
        let name = self.ident("a domain name")?;
        self.expect(&Tok::Eq, "`=`")?;
        self.expect(&Tok::LBrace, "`{`")?;
        let mut values = Vec::new();
        let mut range_from: Option<(i64, Span)> = None;
        let mut range = None;
        if !self.eat(&Tok::RBrace) {
            loop {
                if self.peek() == Some(&Tok::Ellipsis) {
                    let dots = self.bump().span;
                    let from = match (values.len(), range_from) {
                        (1, Some((from, _))) => from,
                        _ => {
                            return Err(PError {
                                span: dots,
                                message: "`...` must follow exactly one integer, as in \
                                          `{0,...,10}`"
                                    .into(),
                            });
                        }
                    };
                    self.expect(&Tok::Comma, "`,` after `...`")?;
                    let (to, to_span) = self.integer("the last integer of the range")?;
                    if to < from {
                        return Err(PError {
                            span: to_span,
                            message: format!("empty range: {to} is less than {from}"),
                        });
                    }
                    if to.saturating_sub(from) >= MAX_RANGE_LEN {
                        return Err(PError {
                            span: to_span,
                            message: format!(
                                "range too large: at most {MAX_RANGE_LEN} integers are allowed"
                            ),
                        });
                    }
                    range = Some((from, to));
                    self.expect(&Tok::RBrace, "`}` after the range")?;
                    break;
                }
                let value = self.constant_name("a constant")?;
                range_from = value.name.parse::<i64>().ok().map(|v| (v, value.span));
                values.push(value);
                if self.eat(&Tok::RBrace) {
                    break;
                }
                self.expect(&Tok::Comma, "`,` or `}`")?;
            }
        }
        self.end_of_line()?;
        let span = join(name.span, self.toks[self.toks.len() - 1].span);
        let values = match range {
            Some((from, to)) => DomainValues::Range { from, to },
            None => DomainValues::List(values),
        };
        Ok(DomainDecl {
            name,
            values,
            open: false,
            span,
        })
    }

    fn integer(&mut self, what: &str) -> PResult<(i64, Span)> {
        let start = self.here();
        let negative = self.eat(&Tok::Minus);
        match self.peek() {
            Some(Tok::Number(text)) => match text.parse::<i64>() {
                Ok(v) => {
                    let span = join(start, self.bump().span);
                    Ok((if negative { -v } else { v }, span))
                }
                Err(_) => self.expected(what),
            },
            _ => self.expected(what),
        }
    }

    /// A constant in a domain declaration or a `.db` atom: any name, number or quoted string,
    /// in pracmln's wider character set (see [`LineParser::glue_constant`]).
    pub(crate) fn constant_name(&mut self, what: &str) -> PResult<Ident> {
        let start = self.here();
        let mut name = match self.peek() {
            Some(Tok::Str(s)) => {
                let name = s.clone();
                let span = self.bump().span;
                return Ok(Ident { name, span });
            }
            Some(Tok::Ident(s) | Tok::Number(s)) => s.to_string(),
            Some(Tok::ConstChar(c)) => c.to_string(),
            // `-3`, also written `- 3` (a negative integer in a `.db` file).
            Some(Tok::Minus) => match self.peek_at(1) {
                Some(Tok::Number(n)) if self.glued_at(self.pos + 1).is_none() => {
                    self.bump();
                    format!("-{n}")
                }
                _ if self.glued_at(self.pos + 1).is_some() => "-".to_string(),
                _ => return self.expected(what),
            },
            // Characters with a meaning of their own elsewhere may start a longer constant.
            Some(tok @ (Tok::Bang | Tok::Slash | Tok::Dot))
                if self.glued_at(self.pos + 1).is_some() =>
            {
                match tok {
                    Tok::Bang => "!",
                    Tok::Slash => "/",
                    _ => ".",
                }
                .to_string()
            }
            _ => return self.expected(what),
        };
        let mut span = join(start, self.bump().span);
        self.glue_constant(&mut name, &mut span);
        Ok(Ident { name, span })
    }

    /// The text of token `at` if it continues a constant written without spaces up to it:
    /// pracmln's constants are made of letters, digits and `_ - ' . : ; $ ~ \ ! /`, so
    /// `COR_500.000_` lexes as a name glued to a number, and `Voll-_Milch_` as a name, a `-` and
    /// a name. A `.` that ends the line is the hard-formula marker, never part of a constant.
    fn glued_at(&self, at: usize) -> Option<&'t str> {
        let (prev, t) = (self.toks.get(at.checked_sub(1)?)?, self.toks.get(at)?);
        if t.span.start != prev.span.end {
            return None;
        }
        Some(match &t.tok {
            Tok::Ident(s) | Tok::Number(s) => s,
            Tok::Minus => "-",
            Tok::Bang => "!",
            Tok::Slash => "/",
            Tok::Dot if at + 1 < self.toks.len() => ".",
            Tok::ConstChar(c) => match c {
                '$' => "$",
                '~' => "~",
                '\\' => "\\",
                ';' => ";",
                ':' => ":",
                _ => "'",
            },
            _ => return None,
        })
    }

    /// Appends to the constant `name` (spanning `span`, ending at the previous token) every
    /// token glued to it.
    fn glue_constant(&mut self, name: &mut String, span: &mut Span) {
        while let Some(piece) = self.glued_at(self.pos) {
            name.push_str(piece);
            *span = join(*span, self.bump().span);
        }
    }

    /// `pred(type, type!)` on a line of its own; `None` (and no tokens consumed) if the line
    /// is not of that shape.
    fn try_predicate_decl(&mut self) -> Option<Item> {
        let toks = self.toks;
        let Tok::Ident(name) = &toks.first()?.tok else {
            return None;
        };
        if toks.get(1)?.tok != Tok::LParen || toks.last()?.tok != Tok::RParen {
            return None;
        }
        let mut args = Vec::new();
        let mut i = 2;
        if toks[i].tok != Tok::RParen {
            loop {
                let Tok::Ident(domain) = &toks.get(i)?.tok else {
                    return None;
                };
                let domain = Ident {
                    name: domain.to_string(),
                    span: toks[i].span,
                };
                i += 1;
                let block = toks.get(i)?.tok == Tok::Bang;
                if block {
                    i += 1;
                }
                args.push(ArgDecl { domain, block });
                match toks.get(i)?.tok {
                    Tok::Comma => i += 1,
                    Tok::RParen => break,
                    _ => return None,
                }
            }
        }
        if i != toks.len() - 1 {
            return None;
        }
        self.pos = toks.len();
        let name = Ident {
            name: name.to_string(),
            span: toks[0].span,
        };
        let span = join(toks[0].span, toks[i].span);
        Some(if args.iter().any(|a| a.block) {
            Item::Predicate(crate::ast::PredicateDecl { name, args, span })
        } else {
            Item::BareAtom(BareAtom {
                name,
                args: args.into_iter().map(|a| a.domain).collect(),
                span,
            })
        })
    }

    /// pracmln's `P(F) = p` constraints: refused by name rather than with a confusing error.
    fn probability_constraint_check(&self) -> PResult<()> {
        if !self.peek_is_ident("P") || self.peek_at(1) != Some(&Tok::LParen) {
            return Ok(());
        }
        let mut depth = 0usize;
        for (i, t) in self.toks.iter().enumerate().skip(1) {
            match t.tok {
                Tok::LParen => depth += 1,
                Tok::RParen => {
                    depth -= 1;
                    if depth == 0 {
                        if self.toks.get(i + 1).map(|t| &t.tok) == Some(&Tok::Eq) {
                            return self.unsupported(
                                self.toks[0].span,
                                "probability constraint `P(formula) = p`",
                                "pracmln's constraint-based weight fitting is not implemented; \
                                 write a weighted formula instead",
                            );
                        }
                        return Ok(());
                    }
                }
                _ => {}
            }
        }
        Ok(())
    }

    // ---- weights ----

    /// An optional weight before a formula.
    fn weight(&mut self) -> PResult<WeightSyntax> {
        let starts_weight = match self.peek() {
            Some(Tok::Number(_) | Tok::Minus) => true,
            // `+x` starts a formula (a per-constant variable in an equality), `+1` a weight.
            Some(Tok::Plus) => match self.peek_at(1) {
                Some(Tok::QVar(_)) => false,
                Some(Tok::Ident(n)) => *n == "inf" || *n == "Infinity" || !is_alchemy_variable(n),
                _ => true,
            },
            Some(Tok::Ident(name)) => {
                let next = self.peek_at(1);
                match *name {
                    // `log(..)` could be a predicate: a weight only if a formula follows.
                    "log" | "logx" | "exp" | "float" if next == Some(&Tok::LParen) => {
                        let (save_pos, save_depth) = (self.pos, self.depth);
                        let parsed = self.weight_expr().is_ok() && !self.at_end();
                        (self.pos, self.depth) = (save_pos, save_depth);
                        // `log(-1)`, `log(0.5/0)`: clearly a weight, with an error to report.
                        let numeric = matches!(
                            self.peek_at(2),
                            Some(Tok::Number(_) | Tok::Minus | Tok::Plus | Tok::Str(_))
                        );
                        parsed || numeric
                    }
                    // `nan P(x)`: a weight, refused as one (not an atom missing its `(`).
                    "inf" | "Infinity" | "nan" | "NaN" | "NAN" => {
                        next.is_some() && next != Some(&Tok::LParen)
                    }
                    _ => false,
                }
            }
            _ => false,
        };
        if !starts_weight {
            return Ok(WeightSyntax::None);
        }
        let start = self.here();
        let value = self.weight_expr()?;
        if value.is_nan() {
            return Err(PError {
                span: join(start, self.toks[self.pos.saturating_sub(1)].span),
                message: "the weight is not a number (NaN)".into(),
            });
        }
        Ok(WeightSyntax::Value(value))
    }

    /// `value`, or an error at `span` when it is infinite although `operands` are finite: a
    /// weight that overflows (`1e400`, `exp(1000)`, `1e300 * 1e300`) would silently make the
    /// formula hard, which is written with a trailing `.` (or an explicit `inf`) instead.
    fn finite(&self, value: f64, operands: &[f64], span: Span, what: &str) -> PResult<f64> {
        if value.is_infinite() && operands.iter().all(|v| v.is_finite()) {
            return Err(PError {
                span,
                message: format!(
                    "the weight {what} overflows to infinity (the largest number is about \
                     1.8e308); a hard formula is written without a weight and with a \
                     trailing `.`"
                ),
            });
        }
        Ok(value)
    }

    fn weight_expr(&mut self) -> PResult<f64> {
        self.enter()?;
        let mut value = self.weight_term()?;
        loop {
            // `1 +x = y`: a `+` before a variable starts the formula, it does not add.
            let operand_follows = match self.peek_at(1) {
                Some(Tok::Number(_) | Tok::LParen | Tok::Minus | Tok::Plus) => true,
                Some(Tok::Ident(n)) => {
                    matches!(*n, "inf" | "Infinity" | "log" | "logx" | "exp" | "float")
                }
                _ => false,
            };
            if !operand_follows {
                break;
            }
            let span = self.here();
            if self.eat(&Tok::Plus) {
                let b = self.weight_term()?;
                value = self.finite(value + b, &[value, b], span, "sum")?;
            } else if self.eat(&Tok::Minus) {
                let b = self.weight_term()?;
                value = self.finite(value - b, &[value, b], span, "difference")?;
            } else {
                break;
            }
        }
        self.leave();
        Ok(value)
    }

    fn weight_term(&mut self) -> PResult<f64> {
        let mut value = self.weight_unary()?;
        loop {
            if self.peek() == Some(&Tok::Star) {
                let span = self.bump().span;
                let b = self.weight_unary()?;
                value = self.finite(value * b, &[value, b], span, "product")?;
            } else if self.peek() == Some(&Tok::Slash) {
                let span = self.bump().span;
                let divisor = self.weight_unary()?;
                if divisor == 0.0 {
                    return Err(PError {
                        span,
                        message: "division by zero in the weight".into(),
                    });
                }
                value = self.finite(value / divisor, &[value, divisor], span, "quotient")?;
            } else {
                break;
            }
        }
        Ok(value)
    }

    fn weight_unary(&mut self) -> PResult<f64> {
        if self.eat(&Tok::Minus) {
            self.enter()?;
            let v = self.weight_unary();
            self.leave();
            return Ok(-v?);
        }
        if self.eat(&Tok::Plus) {
            self.enter()?;
            let v = self.weight_unary();
            self.leave();
            return v;
        }
        match self.peek() {
            Some(Tok::Number(text)) => {
                let span = self.here();
                match text.parse::<f64>() {
                    Ok(v) => {
                        self.bump();
                        self.finite(v, &[], span, &format!("`{text}`"))
                    }
                    Err(_) => Err(PError {
                        span,
                        message: format!("`{text}` is not a number"),
                    }),
                }
            }
            Some(Tok::LParen) => {
                self.bump();
                let v = self.weight_expr()?;
                self.expect(&Tok::RParen, "`)` in the weight")?;
                Ok(v)
            }
            Some(Tok::Ident(name)) => {
                let span = self.here();
                match *name {
                    "inf" | "Infinity" => {
                        self.bump();
                        Ok(f64::INFINITY)
                    }
                    "nan" | "NaN" | "NAN" => Err(PError {
                        span,
                        message: format!("weight {name} is not a number"),
                    }),
                    "float" => {
                        self.bump();
                        self.expect(&Tok::LParen, "`(` after `float`")?;
                        let v = match self.peek() {
                            Some(Tok::Str(s)) => parse_float_string(s),
                            _ => None,
                        };
                        let Some(v) = v else {
                            return self.expected("a quoted number such as 'inf' in `float(..)`");
                        };
                        self.bump();
                        self.expect(&Tok::RParen, "`)`")?;
                        Ok(v)
                    }
                    "log" | "logx" | "exp" => {
                        let name: &str = name;
                        self.bump();
                        self.expect(&Tok::LParen, "`(`")?;
                        let arg = self.weight_expr()?;
                        self.expect(&Tok::RParen, "`)`")?;
                        match name {
                            "exp" => self.finite(arg.exp(), &[arg], span, &format!("exp({arg})")),
                            _ if arg < 0.0 => Err(PError {
                                span,
                                message: format!("`{name}` of a negative number ({arg})"),
                            }),
                            // logx(0) = -inf, as in pracmln; ln(0) is -inf as well.
                            _ => Ok(arg.ln()),
                        }
                    }
                    _ => self.expected("a weight (a number, `inf`, `log(..)`, `logx(..)`)"),
                }
            }
            _ => self.expected("a number"),
        }
    }

    // ---- formulas ----

    /// A formula: `<=>` binds loosest, then `=>`, `v`, `^`, `!`; quantifiers take the rest.
    pub(crate) fn formula(&mut self) -> PResult<F> {
        self.enter()?;
        let f = self.equiv();
        self.leave();
        f
    }

    fn equiv(&mut self) -> PResult<F> {
        let left = self.implies()?;
        if self.eat(&Tok::Equiv) {
            self.enter()?;
            let right = self.equiv();
            self.leave();
            return Ok(F::Equiv(Box::new(left), Box::new(right?)));
        }
        Ok(left)
    }

    fn implies(&mut self) -> PResult<F> {
        let left = self.disjunction()?;
        if self.eat(&Tok::Implies) {
            self.enter()?;
            let right = self.implies();
            self.leave();
            return Ok(F::Implies(Box::new(left), Box::new(right?)));
        }
        Ok(left)
    }

    fn disjunction(&mut self) -> PResult<F> {
        let first = self.conjunction()?;
        let mut items = vec![first];
        while self.peek_is_ident("v") {
            self.bump();
            items.push(self.conjunction()?);
        }
        Ok(if items.len() == 1 {
            items.pop().expect("one item")
        } else {
            F::Or(items)
        })
    }

    fn conjunction(&mut self) -> PResult<F> {
        let first = self.unary()?;
        let mut items = vec![first];
        while self.eat(&Tok::Caret) {
            items.push(self.unary()?);
        }
        Ok(if items.len() == 1 {
            items.pop().expect("one item")
        } else {
            F::And(items)
        })
    }

    fn unary(&mut self) -> PResult<F> {
        if self.eat(&Tok::Bang) {
            self.enter()?;
            let inner = self.unary();
            self.leave();
            return Ok(F::Not(Box::new(inner?)));
        }
        if let Some(Tok::Ident(word)) = self.peek() {
            let exists = matches!(*word, "EXIST" | "EXISTS");
            if exists || *word == "FORALL" {
                self.bump();
                let mut vars = Vec::new();
                loop {
                    vars.push(self.bound_variable()?);
                    if !self.eat(&Tok::Comma) {
                        break;
                    }
                }
                let body = Box::new(self.formula()?);
                return Ok(if exists {
                    F::Exists(vars, body)
                } else {
                    F::Forall(vars, body)
                });
            }
        }
        self.primary()
    }

    fn bound_variable(&mut self) -> PResult<Ident> {
        match (self.peek(), self.dialect) {
            (Some(Tok::QVar(name)), _) => {
                let span = self.bump().span;
                Ok(Ident {
                    name: name.to_string(),
                    span,
                })
            }
            (Some(Tok::Ident(name)), Dialect::Alchemy) if is_alchemy_variable(name) => {
                let span = self.bump().span;
                Ok(Ident {
                    name: name.to_string(),
                    span,
                })
            }
            _ => self.expected("a variable after the quantifier"),
        }
    }

    fn primary(&mut self) -> PResult<F> {
        if self.eat(&Tok::LParen) {
            let f = self.formula()?;
            self.expect(&Tok::RParen, "`)`")?;
            return Ok(f);
        }
        if let (Some(Tok::Ident(name)), Some(Tok::LParen)) = (self.peek(), self.peek_at(1)) {
            let predicate = Ident {
                name: name.to_string(),
                span: self.bump().span,
            };
            self.bump();
            let mut args = Vec::new();
            if !self.eat(&Tok::RParen) {
                loop {
                    args.push(self.term()?);
                    if self.eat(&Tok::RParen) {
                        break;
                    }
                    self.expect(&Tok::Comma, "`,` or `)` in the argument list")?;
                }
            }
            return Ok(F::Atom { predicate, args });
        }
        let starts_term = matches!(
            self.peek(),
            Some(
                Tok::Plus
                    | Tok::QVar(_)
                    | Tok::Ident(_)
                    | Tok::Str(_)
                    | Tok::Number(_)
                    | Tok::ConstChar(_)
            )
        );
        if !starts_term {
            return self.expected("a formula (an atom, `!`, `(`, `EXIST` or `FORALL`)");
        }
        let left = self.term()?;
        let negated = match self.peek() {
            Some(Tok::Eq) => false,
            Some(Tok::BangEq | Tok::EqSlashEq) => true,
            _ => return self.expected("`(` (an atom) or `=`/`!=` (an equality)"),
        };
        let span = self.bump().span;
        let right = self.term()?;
        Ok(F::Equality {
            left,
            right,
            negated,
            span,
        })
    }

    /// A term in the dialect's rule (also used by the query parser).
    pub(crate) fn term(&mut self) -> PResult<Term> {
        let plus = self.eat(&Tok::Plus);
        let span = self.here();
        let ident = |name: &str| Ident {
            name: name.to_string(),
            span,
        };
        let term = match (self.peek(), self.dialect) {
            (Some(Tok::QVar(name)), Dialect::Pracmln) => Term::Var {
                name: ident(name),
                plus,
            },
            (Some(Tok::QVar(name)), Dialect::Alchemy) => {
                return Err(PError {
                    span,
                    message: format!(
                        "`?{name}` is a pracmln variable, but this file is read as Alchemy \
                         (write `{name}`, or choose the pracmln dialect)"
                    ),
                });
            }
            (Some(Tok::Ident(name)), Dialect::Alchemy)
                if is_alchemy_variable(name) && self.glued_at(self.pos + 1).is_none() =>
            {
                Term::Var {
                    name: ident(name),
                    plus,
                }
            }
            (Some(Tok::Str(name)), _) => {
                if plus {
                    return Err(PError {
                        span,
                        message: format!("`+` must precede a variable, not the constant `{name}`"),
                    });
                }
                Term::Const(ident(name))
            }
            (
                Some(
                    Tok::Ident(_)
                    | Tok::Number(_)
                    | Tok::ConstChar(_)
                    | Tok::Minus
                    | Tok::Bang
                    | Tok::Slash
                    | Tok::Dot,
                ),
                _,
            ) => {
                let name = self.constant_name("a variable or a constant")?;
                if plus {
                    return Err(PError {
                        span,
                        message: format!(
                            "`+` must precede a variable, not the constant `{}`",
                            name.name
                        ),
                    });
                }
                return Ok(Term::Const(name));
            }
            _ => return self.expected("a variable or a constant"),
        };
        self.bump();
        Ok(term)
    }
}

/// In Alchemy syntax a name is a variable iff it starts with a lower-case letter (or `_`).
pub(crate) fn is_alchemy_variable(name: &str) -> bool {
    name.chars()
        .next()
        .is_some_and(|c| c.is_ascii_lowercase() || c == '_')
}

/// pracmln writes `float('inf')`; accept what Python's `float()` accepts that is not NaN.
fn parse_float_string(s: &str) -> Option<f64> {
    let t = s.trim().to_ascii_lowercase();
    let v = match t.as_str() {
        "inf" | "+inf" | "infinity" | "+infinity" => f64::INFINITY,
        "-inf" | "-infinity" => f64::NEG_INFINITY,
        _ => t.parse::<f64>().ok()?,
    };
    (!v.is_nan()).then_some(v)
}
