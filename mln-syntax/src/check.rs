//! The checker: from the syntax trees of a model's files to a typed [`Model`].
//!
//! Pass 1 declares domains (explicitly enumerated domains first, so they are closed and get
//! the lowest ids), then predicates in file order (domains only named in predicate
//! declarations are created open, in order of first mention). Pass 2 resolves each formula:
//! variable types come from the predicate arguments they fill, constants are looked up in
//! (closed) or added to (open) their argument's domain.

use crate::ast::{self, DomainValues, Item};
use crate::error::{Diagnostics, Error};
use crate::hash::FastMap;
use crate::model::{
    Atom, Dialect, Domain, DomainId, Formula, FormulaDef, Model, Predicate, Term, VarId, Variable,
    Weight,
};
use crate::parser::is_alchemy_variable;
use crate::span::{SourceFile, Span};

/// An item of some file of the model, in include-expanded order.
pub(crate) struct SourcedItem<'a> {
    pub(crate) dialect: Dialect,
    pub(crate) item: &'a Item,
}

struct Checker<'a> {
    files: &'a [SourceFile],
    model: Model,
    diags: Diagnostics,
    /// Where each domain was enumerated (for "declared twice" messages).
    domain_decl_spans: FastMap<DomainId, Span>,
}

impl Checker<'_> {
    fn error(&mut self, span: Span, message: impl Into<String>) {
        let file = &self.files[span.file.0 as usize];
        self.diags.report(file, span, message);
    }

    fn location(&self, span: Span) -> String {
        let file = &self.files[span.file.0 as usize];
        if span.file.0 == 0 {
            format!("line {}:{}", span.line, span.column)
        } else {
            format!("{}:{}:{}", file.path, span.line, span.column)
        }
    }
}

/// Checks the items of a model's files. `files[0]` is the main file.
pub(crate) fn check(
    items: &[SourcedItem<'_>],
    files: Vec<SourceFile>,
    dialect: Dialect,
) -> Result<Model, Error> {
    let mut c = Checker {
        files: &files,
        model: Model::new(),
        diags: Diagnostics::default(),
        domain_decl_spans: FastMap::default(),
    };
    c.model.dialect = dialect;

    // Pass 1a: enumerated domains (closed, or `#open`).
    for it in items {
        if let Item::Domain(decl) = it.item {
            declare_domain(&mut c, decl);
        }
    }
    // Pass 1b: predicates, in order; a bare atom of a declared predicate is a formula.
    let mut formulas: Vec<(&SourcedItem<'_>, Option<ast::FormulaDecl>)> = Vec::new();
    for it in items {
        match it.item {
            Item::Predicate(decl) => declare_predicate(&mut c, &decl.name, &decl.args, decl.span),
            Item::BareAtom(bare) => match c.model.predicate_id(&bare.name.name) {
                None => {
                    let args: Vec<ast::ArgDecl> = bare
                        .args
                        .iter()
                        .map(|a| ast::ArgDecl {
                            domain: a.clone(),
                            block: false,
                        })
                        .collect();
                    declare_predicate(&mut c, &bare.name, &args, bare.span);
                }
                Some(id) => {
                    let declared = &c.model.predicate(id).args;
                    let same_types = declared.len() == bare.args.len()
                        && declared
                            .iter()
                            .zip(&bare.args)
                            .all(|(d, a)| c.model.domain(*d).name() == a.name);
                    if same_types {
                        let first = c.model.predicate(id).span;
                        let where_ = first.map(|s| c.location(s)).unwrap_or_default();
                        c.error(
                            bare.name.span,
                            format!(
                                "predicate `{}` is declared twice (first at {where_})",
                                bare.name.name
                            ),
                        );
                    } else {
                        formulas.push((it, Some(bare_atom_formula(bare, it.dialect))));
                    }
                }
            },
            Item::Formula(_) => formulas.push((it, None)),
            Item::Domain(_) | Item::Include { .. } => {}
        }
    }
    // Pass 2: formulas.
    for (it, converted) in formulas {
        let decl = match (&converted, it.item) {
            (Some(decl), _) => decl,
            (None, Item::Formula(decl)) => decl,
            _ => continue,
        };
        if let Some(def) = check_formula(&mut c, decl) {
            c.model.formulas.push(def);
        }
    }
    let Checker {
        mut model, diags, ..
    } = c;
    model.files = files;
    diags.into_result(model)
}

fn declare_domain(c: &mut Checker<'_>, decl: &ast::DomainDecl) {
    if let Some(id) = c.model.domain_id(&decl.name.name) {
        let first = c.location(c.domain_decl_spans[&id]);
        c.error(
            decl.name.span,
            format!(
                "domain `{}` is declared twice (first at {first})",
                decl.name.name
            ),
        );
        return;
    }
    let mut domain = Domain::new(decl.name.name.clone(), !decl.open);
    domain.span = Some(decl.span);
    match &decl.values {
        DomainValues::List(values) => {
            for v in values {
                if domain.constant_id(&v.name).is_some() {
                    c.error(
                        v.span,
                        format!(
                            "constant `{}` is listed twice in domain `{}`",
                            v.name, decl.name.name
                        ),
                    );
                }
                domain.intern(v.name.clone());
            }
        }
        DomainValues::Range { from, to } => {
            for v in *from..=*to {
                domain.intern(v.to_string());
            }
        }
    }
    let id = c
        .model
        .add_domain(domain)
        .expect("the name was checked to be free");
    c.domain_decl_spans.insert(id, decl.name.span);
}

fn declare_predicate(c: &mut Checker<'_>, name: &ast::Ident, args: &[ast::ArgDecl], span: Span) {
    if let Some(id) = c.model.predicate_id(&name.name) {
        let first = c.model.predicate(id).span;
        let where_ = first.map(|s| c.location(s)).unwrap_or_default();
        c.error(
            name.span,
            format!(
                "predicate `{}` is declared twice (first at {where_})",
                name.name
            ),
        );
        return;
    }
    let blocks: Vec<usize> = (0..args.len()).filter(|&i| args[i].block).collect();
    if blocks.len() > 1 {
        c.error(
            args[blocks[1]].domain.span,
            format!(
                "predicate `{}` has more than one `!` argument; at most one is allowed",
                name.name
            ),
        );
        return;
    }
    let arg_domains = args
        .iter()
        .map(|a| c.model.domain_or_insert(&a.domain.name))
        .collect();
    for a in args {
        let id = c.model.domain_or_insert(&a.domain.name);
        if c.model.domain(id).span.is_none() {
            c.model.domain_mut(id).span = Some(a.domain.span);
        }
    }
    c.model
        .add_predicate(Predicate {
            name: name.name.clone(),
            args: arg_domains,
            block: blocks.first().copied(),
            span: Some(span),
        })
        .expect("name and domains were checked");
}

/// A bare atom line of a declared predicate, read as an unweighted unit formula.
fn bare_atom_formula(bare: &ast::BareAtom, dialect: Dialect) -> ast::FormulaDecl {
    let args = bare
        .args
        .iter()
        .map(|a| {
            if dialect == Dialect::Alchemy && is_alchemy_variable(&a.name) {
                ast::Term::Var {
                    name: a.clone(),
                    plus: false,
                }
            } else {
                ast::Term::Const(a.clone())
            }
        })
        .collect();
    ast::FormulaDecl {
        weight: ast::WeightSyntax::None,
        hard: false,
        formula: ast::Formula::Atom {
            predicate: bare.name.clone(),
            args,
        },
        unique: Vec::new(),
        fixed_weight: false,
        span: bare.span,
    }
}

/// What the formula walker knows of a variable.
struct VarInfo {
    name: String,
    domain: Option<DomainId>,
    /// Where the domain was first inferred (for type-conflict messages).
    typed_at: Option<Span>,
    first_span: Span,
    per_constant: bool,
    quantified: bool,
    conflict_reported: bool,
}

/// Walks one formula twice with identical scoping: the first walk creates the variables and
/// types them from atoms (and `x = y` links); the second builds the checked formula, when all
/// types are known (needed for constants in equalities, e.g. `x = Anna` before `P(x)`).
struct FormulaWalker {
    vars: Vec<VarInfo>,
    building: bool,
    next_var: usize,
    scopes: Vec<(String, VarId)>,
    free: FastMap<String, VarId>,
    var_links: Vec<(VarId, VarId, Span)>,
    failed: bool,
}

fn check_formula(c: &mut Checker<'_>, decl: &ast::FormulaDecl) -> Option<FormulaDef> {
    let mut w = FormulaWalker {
        vars: Vec::new(),
        building: false,
        next_var: 0,
        scopes: Vec::new(),
        free: FastMap::default(),
        var_links: Vec::new(),
        failed: false,
    };
    walk(c, &mut w, &decl.formula);
    // Propagate types along `x = y` until nothing changes.
    let mut changed = true;
    while changed {
        changed = false;
        for &(a, b, span) in &w.var_links.clone() {
            match (w.vars[a.index()].domain, w.vars[b.index()].domain) {
                (Some(da), None) => {
                    w.vars[b.index()].domain = Some(da);
                    changed = true;
                }
                (None, Some(db)) => {
                    w.vars[a.index()].domain = Some(db);
                    changed = true;
                }
                (Some(da), Some(db)) if da != db => {
                    if !w.failed {
                        let msg = format!(
                            "`{}` (of type `{}`) and `{}` (of type `{}`) are compared but have \
                             different types",
                            w.vars[a.index()].name,
                            c.model.domain(da).name(),
                            w.vars[b.index()].name,
                            c.model.domain(db).name()
                        );
                        c.error(span, msg);
                    }
                    w.failed = true;
                }
                _ => {}
            }
        }
    }
    for v in &w.vars {
        if v.domain.is_none() {
            c.error(
                v.first_span,
                format!(
                    "cannot infer the type of variable `{}`: it fills no predicate argument",
                    v.name
                ),
            );
            w.failed = true;
        }
    }
    if w.failed {
        return None;
    }
    w.building = true;
    w.next_var = 0;
    w.scopes.clear();
    w.free.clear();
    let formula = walk(c, &mut w, &decl.formula)?;
    if w.failed {
        return None;
    }
    let variables: Vec<Variable> = w
        .vars
        .iter()
        .map(|v| Variable {
            name: v.name.clone(),
            domain: v.domain.expect("all typed"),
            per_constant: v.per_constant,
            quantified: v.quantified,
        })
        .collect();
    let mut unique = Vec::new();
    for group in &decl.unique {
        let mut ids = Vec::new();
        for name in group {
            match w.free.get(&name.name) {
                Some(&id) if variables[id.index()].per_constant => ids.push(id),
                _ => {
                    c.error(
                        name.span,
                        format!(
                            "`#unique` names `{}`, which is not a `+` variable of the next \
                             formula",
                            name.name
                        ),
                    );
                    return None;
                }
            }
        }
        unique.push(ids);
    }
    let weight = match (decl.weight, decl.hard) {
        (ast::WeightSyntax::Value(w), _) => Weight::Soft(w),
        (ast::WeightSyntax::None, true) => Weight::Hard,
        (ast::WeightSyntax::None, false) => Weight::Unspecified,
    };
    Some(FormulaDef {
        formula,
        variables,
        weight,
        unique,
        fixed_weight: decl.fixed_weight,
        span: Some(decl.span),
    })
}

/// Finds or creates the variable `name` in scope.
fn lookup_var(w: &mut FormulaWalker, name: &ast::Ident) -> VarId {
    if let Some((_, id)) = w.scopes.iter().rev().find(|(n, _)| *n == name.name) {
        return *id;
    }
    if let Some(&id) = w.free.get(&name.name) {
        return id;
    }
    let id = new_var(w, name, false);
    w.free.insert(name.name.clone(), id);
    id
}

fn new_var(w: &mut FormulaWalker, name: &ast::Ident, quantified: bool) -> VarId {
    let id = VarId(w.next_var as u32);
    w.next_var += 1;
    if !w.building {
        w.vars.push(VarInfo {
            name: name.name.clone(),
            domain: None,
            typed_at: None,
            first_span: name.span,
            per_constant: false,
            quantified,
            conflict_reported: false,
        });
    }
    id
}

fn walk(c: &mut Checker<'_>, w: &mut FormulaWalker, f: &ast::Formula) -> Option<Formula> {
    use ast::Formula as A;
    let built = match f {
        A::Atom { predicate, args } => {
            let Some(pid) = c.model.predicate_id(&predicate.name) else {
                if !w.building {
                    c.error(
                        predicate.span,
                        format!(
                            "undeclared predicate `{}`: declare it first, as in `{}(type, ...)`",
                            predicate.name, predicate.name
                        ),
                    );
                    w.failed = true;
                }
                return None;
            };
            let arity = c.model.predicate(pid).arity();
            if arity != args.len() {
                if !w.building {
                    c.error(
                        predicate.span,
                        format!(
                            "`{}` takes {} argument(s), found {}",
                            predicate.name,
                            arity,
                            args.len()
                        ),
                    );
                    w.failed = true;
                }
                return None;
            }
            let mut terms = Vec::with_capacity(args.len());
            for (i, arg) in args.iter().enumerate() {
                let domain = c.model.predicate(pid).args[i];
                terms.push(term(c, w, arg, Some(domain))?);
            }
            Formula::Atom(Atom {
                predicate: pid,
                args: terms,
            })
        }
        A::Equality {
            left,
            right,
            negated,
            span,
        } => {
            let (l, r) = equality(c, w, left, right, *span)?;
            let eq = Formula::Equal(l, r);
            if *negated {
                Formula::Not(Box::new(eq))
            } else {
                eq
            }
        }
        A::Not(g) => Formula::Not(Box::new(walk(c, w, g)?)),
        A::And(gs) => Formula::And(walk_all(c, w, gs)?),
        A::Or(gs) => Formula::Or(walk_all(c, w, gs)?),
        A::Implies(a, b) => {
            let a = walk(c, w, a);
            let b = walk(c, w, b);
            Formula::Implies(Box::new(a?), Box::new(b?))
        }
        A::Equiv(a, b) => {
            let a = walk(c, w, a);
            let b = walk(c, w, b);
            Formula::Equiv(Box::new(a?), Box::new(b?))
        }
        A::Exists(names, body) | A::Forall(names, body) => {
            let scope_len = w.scopes.len();
            let mut ids = Vec::with_capacity(names.len());
            for name in names {
                let id = new_var(w, name, true);
                w.scopes.push((name.name.clone(), id));
                ids.push(id);
            }
            let body = walk(c, w, body);
            w.scopes.truncate(scope_len);
            let body = Box::new(body?);
            if matches!(f, A::Exists(..)) {
                Formula::Exists(ids, body)
            } else {
                Formula::Forall(ids, body)
            }
        }
    };
    Some(built)
}

fn walk_all(
    c: &mut Checker<'_>,
    w: &mut FormulaWalker,
    fs: &[ast::Formula],
) -> Option<Vec<Formula>> {
    // Walk every operand even after a failure, so that all errors are reported.
    let parts: Vec<Option<Formula>> = fs.iter().map(|g| walk(c, w, g)).collect();
    parts.into_iter().collect()
}

/// Resolves a term that fills an argument of type `domain` (`None` inside an equality, where
/// the type comes from the other side).
fn term(
    c: &mut Checker<'_>,
    w: &mut FormulaWalker,
    t: &ast::Term,
    domain: Option<DomainId>,
) -> Option<Term> {
    match t {
        ast::Term::Var { name, plus } => {
            let id = lookup_var(w, name);
            if w.building {
                return Some(Term::Var(id));
            }
            let info = &mut w.vars[id.index()];
            if *plus {
                if info.quantified {
                    c.error(
                        name.span,
                        format!(
                            "`+` cannot mark the quantified variable `{}`: only free variables \
                             can be expanded per constant",
                            name.name
                        ),
                    );
                    w.failed = true;
                }
                info.per_constant = true;
            }
            if let Some(d) = domain {
                match info.domain {
                    None => {
                        info.domain = Some(d);
                        info.typed_at = Some(name.span);
                    }
                    Some(existing) if existing != d && !info.conflict_reported => {
                        info.conflict_reported = true;
                        let at = info.typed_at.map(|s| c.location(s)).unwrap_or_default();
                        let msg = format!(
                            "variable `{}` is used here as `{}` but as `{}` at {at}",
                            name.name,
                            c.model.domain(d).name(),
                            c.model.domain(existing).name()
                        );
                        c.error(name.span, msg);
                        w.failed = true;
                    }
                    _ => {}
                }
            }
            Some(Term::Var(id))
        }
        ast::Term::Const(name) => {
            let domain = domain?;
            if !w.building {
                // Constants are resolved when building, once; the first walk only types.
                return Some(Term::Var(VarId(u32::MAX)));
            }
            constant(c, w, name, domain)
        }
    }
}

fn constant(
    c: &mut Checker<'_>,
    w: &mut FormulaWalker,
    name: &ast::Ident,
    domain: DomainId,
) -> Option<Term> {
    let d = c.model.domain(domain);
    if let Some(id) = d.constant_id(&name.name) {
        return Some(Term::Const { domain, id });
    }
    if d.closed {
        let shown: Vec<&str> = d.constants().iter().take(8).map(String::as_str).collect();
        let more = if d.len() > 8 { ", ..." } else { "" };
        let msg = format!(
            "constant `{}` is not in the closed domain `{}` ({{{}{more}}})",
            name.name,
            d.name(),
            shown.join(", ")
        );
        c.error(name.span, msg);
        w.failed = true;
        return None;
    }
    let id = c.model.domain_mut(domain).intern(name.name.clone());
    Some(Term::Const { domain, id })
}

fn equality(
    c: &mut Checker<'_>,
    w: &mut FormulaWalker,
    left: &ast::Term,
    right: &ast::Term,
    span: Span,
) -> Option<(Term, Term)> {
    use ast::Term as T;
    match (left, right) {
        (T::Const(_), T::Const(_)) => {
            if !w.building {
                c.error(
                    span,
                    "an equality between two constants has no type to check against: \
                     compare a variable with a constant or a variable",
                );
                w.failed = true;
            }
            None
        }
        (T::Var { .. }, T::Var { .. }) => {
            let l = term(c, w, left, None)?;
            let r = term(c, w, right, None)?;
            if let (false, Term::Var(a), Term::Var(b)) = (w.building, l, r) {
                w.var_links.push((a, b, span));
            }
            Some((l, r))
        }
        (T::Var { .. }, T::Const(k)) | (T::Const(k), T::Var { .. }) => {
            let var_side = if matches!(left, T::Var { .. }) {
                left
            } else {
                right
            };
            let v = term(c, w, var_side, None)?;
            if !w.building {
                return Some((v, v));
            }
            let Term::Var(id) = v else { return None };
            let domain = w.vars[id.index()].domain?;
            let k = constant(c, w, k, domain)?;
            Some(if matches!(left, T::Var { .. }) {
                (v, k)
            } else {
                (k, v)
            })
        }
    }
}
