//! Grounding: from a checked [`Model`] and one [`Database`] to the [`GroundNetwork`] that the
//! query needs.
//!
//! - The network is the Markov-blanket closure of the query atoms (Richardson & Domingos):
//!   starting from the unknown query atoms, every grounding of a formula that contains a
//!   reached unknown atom is built; its unknown atoms are reached in turn. Evidence atoms stop
//!   the closure.
//! - World assumption per predicate: closed world (an atom not given is false) for evidence
//!   predicates, open world (an atom not given is unknown) for query predicates, as Alchemy;
//!   [`GroundOptions::closed_world`] and [`GroundOptions::open_world`] override.
//! - Each grounding is evaluated against the evidence as it is built: true and false atoms
//!   become constants, `EXIST`/`FORALL` are expanded over the world's constants, and what is
//!   left is put in CNF. A grounding whose value the evidence fixes is dropped; a hard one that
//!   the evidence makes false is reported with the formula and the atoms.
//! - Groundings are enumerated through a *guard* where the formula has one: an atom of a
//!   closed-world predicate whose falsity fixes the formula's value (`Friends(x, y)` in
//!   `Friends(x, y) => (Smokes(x) <=> Smokes(y))`), so only the guard's true atoms are visited.
//! - The number of groundings is estimated before anything is built; above
//!   [`GroundOptions::max_ground_clauses`] grounding stops with the estimate.

use crate::network::{AtomId, GroundNetwork, Lit, NetworkBuilder, NetworkError};
use crate::odometer::{Odometer, closed_block_without_value};
use mln_syntax::eval::value_when_false;
use mln_syntax::visit;
use mln_syntax::{
    Atom, ConstantId, Database, Formula, FormulaDef, GroundAtom, Literal, Model, PredicateId,
    QueryArg, Semantics, Term, VarId,
};
use std::rc::Rc;

/// Default limit on ground formulas (estimated and built).
pub const DEFAULT_MAX_GROUND_CLAUSES: u64 = 20_000_000;

/// Most clauses one grounding may expand into when put in CNF.
const MAX_CNF_CLAUSES: usize = 4096;

/// What to ground and how.
#[derive(Clone, Debug, PartialEq)]
pub struct GroundOptions {
    /// Query atoms: a predicate name (`Smokes`) or a partially ground atom (`Cancer(Anna)`,
    /// `Friends(Anna, y)`: arguments that are not constants of the domain are variables).
    pub queries: Vec<String>,
    /// How weights attach to formulas.
    pub semantics: Semantics,
    /// Predicates forced to closed world (Alchemy's `-cw`).
    pub closed_world: Vec<String>,
    /// Predicates forced to open world (Alchemy's `-ow`).
    pub open_world: Vec<String>,
    /// Limit on the number of ground formulas, estimated before grounding.
    pub max_ground_clauses: u64,
}

impl Default for GroundOptions {
    fn default() -> Self {
        GroundOptions {
            queries: Vec::new(),
            semantics: Semantics::PerFormula,
            closed_world: Vec::new(),
            open_world: Vec::new(),
            max_ground_clauses: DEFAULT_MAX_GROUND_CLAUSES,
        }
    }
}

/// Why grounding failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GroundError {
    /// The world's domains do not start with the model's constants: it was read against
    /// another model (see [`mln_syntax::Database::rebase`]). Grounding it would read the
    /// model's constant ids as other constants.
    #[error(
        "the evidence was read against other declarations than the model's (its constants do not start with the model's); rebase it onto the model first"
    )]
    ForeignEvidence,
    /// The estimated (or built) number of ground formulas exceeds the limit.
    #[error(
        "the ground network would have about {estimate} ground formulas, more than the limit of {limit}; raise it with --max-ground-clauses"
    )]
    TooLarge {
        /// The estimate.
        estimate: u64,
        /// The limit.
        limit: u64,
    },
    /// The evidence makes a hard formula false.
    #[error(
        "the evidence contradicts hard formula #{formula} `{text}`: with {} it is false",
        atoms.join(", ")
    )]
    Contradiction {
        /// Index of the formula in the model.
        formula: usize,
        /// The formula as written (or its location).
        text: String,
        /// The evidence atoms of the violated grounding, with their values (`!P(A)` if false).
        atoms: Vec<String>,
    },
    /// Expanding a formula's `EXIST`/`FORALL` over the world's constants would build more
    /// than the limit allows.
    #[error(
        "formula #{formula} `{text}`: expanding its quantifiers ({quantifiers}) over the domains gives {} ground atom(s) per grounding, {} over its {} grounding(s), more than the limit of {limit}; raise it with --max-ground-clauses, or give the quantified variables smaller domains",
        big(*per_grounding), big(*total), big(*groundings)
    )]
    ExpansionTooLarge {
        /// Index of the formula in the model.
        formula: usize,
        /// The formula as written and its location.
        text: String,
        /// The quantifiers, as `EXIST b,c,e`.
        quantifiers: String,
        /// Ground atoms one grounding expands into (saturating).
        per_grounding: u128,
        /// Groundings of the formula (an upper bound).
        groundings: u128,
        /// The product, saturating.
        total: u128,
        /// The limit.
        limit: u64,
    },
    /// The queries name more ground atoms than the limit allows (each is made, and each
    /// costs its name and its place in the network, whether or not a formula mentions it).
    #[error(
        "the queries name {} ground atoms, more than the limit of {limit}; raise it with --max-ground-clauses, or query fewer (a constant in an argument: `R(A, y)`)",
        big(*atoms)
    )]
    TooManyQueryAtoms {
        /// The number of query atoms (saturating).
        atoms: u128,
        /// The limit.
        limit: u64,
    },
    /// A query names an unknown predicate or is malformed.
    #[error("bad query `{0}`: {1}")]
    BadQuery(String, String),
    /// A `-cw`/`-ow` name is not a predicate.
    #[error("unknown predicate `{0}` in -cw/-ow")]
    UnknownPredicate(String),
    /// The evidence leaves a `!` block with no possible true value.
    #[error("the evidence makes every value of `{0}` false, but one must be true")]
    EmptyBlock(String),
    /// A closed-world `!` predicate has a block that the evidence gives no true value.
    #[error(
        "the evidence gives `{0}` no true value, but `!` requires exactly one and `{1}` is closed world (not given = false): give its value, or make `{1}` open world (-ow {1}, or query it)"
    )]
    ClosedBlockWithoutValue(String, String),
    /// The evidence gives every value of a `!` block false (open world or closed).
    #[error(
        "the evidence gives every value of `{0}` false, but `!` requires exactly one to be true: give its true value, or remove a false one"
    )]
    FalseBlock(String),
    /// A grounding is too large to put in CNF.
    #[error("a grounding of formula #{0} needs more than {MAX_CNF_CLAUSES} clauses in CNF")]
    CnfTooLarge(usize),
    /// The clausal form could not be computed.
    #[error("{0}")]
    Syntax(String),
    /// The network could not be built.
    #[error(transparent)]
    Network(#[from] NetworkError),
}

/// `n` in digits, or `more than 2^127` where a count saturated.
fn big(n: u128) -> String {
    if n == u128::MAX {
        "more than 2^127".to_string()
    } else {
        n.to_string()
    }
}

/// Ground atoms that one grounding of `f` expands into: its atom and equality leaves, each
/// `EXIST`/`FORALL` multiplying its body by the number of bindings of its variables (saturating).
/// A formula without quantifiers counts its leaves.
pub fn expansion_size(f: &Formula, def: &FormulaDef, sizes: &[usize]) -> u128 {
    match f {
        Formula::Atom(_) | Formula::Equal(..) => 1,
        Formula::Not(x) => expansion_size(x, def, sizes),
        Formula::And(xs) | Formula::Or(xs) => xs.iter().fold(0u128, |n, x| {
            n.saturating_add(expansion_size(x, def, sizes))
        }),
        Formula::Implies(a, b) | Formula::Equiv(a, b) => {
            expansion_size(a, def, sizes).saturating_add(expansion_size(b, def, sizes))
        }
        Formula::Exists(vars, body) | Formula::Forall(vars, body) => vars
            .iter()
            .map(|v| sizes[def.variables[v.index()].domain.index()] as u128)
            .fold(expansion_size(body, def, sizes), u128::saturating_mul),
    }
}

/// The quantifiers of `f` as written (`EXIST b,c,e; FORALL y`), shortened past 80
/// characters; empty if it has none.
pub fn quantifier_text(f: &Formula, def: &FormulaDef) -> String {
    let mut qs = Vec::new();
    quantifiers(f, def, &mut qs);
    shorten(&qs.join("; "))
}

/// The quantifiers of `f` as written (`EXIST b,c,e`), for messages.
fn quantifiers(f: &Formula, def: &FormulaDef, out: &mut Vec<String>) {
    match f {
        Formula::Atom(_) | Formula::Equal(..) => {}
        Formula::Not(x) => quantifiers(x, def, out),
        Formula::And(xs) | Formula::Or(xs) => xs.iter().for_each(|x| quantifiers(x, def, out)),
        Formula::Implies(a, b) | Formula::Equiv(a, b) => {
            quantifiers(a, def, out);
            quantifiers(b, def, out);
        }
        Formula::Exists(vars, body) | Formula::Forall(vars, body) => {
            let names: Vec<&str> = vars
                .iter()
                .map(|v| def.variables[v.index()].name.as_str())
                .collect();
            let q = if matches!(f, Formula::Exists(..)) {
                "EXIST"
            } else {
                "FORALL"
            };
            out.push(format!("{q} {}", names.join(",")));
            quantifiers(body, def, out);
        }
    }
}

/// A formula's text as written (shortened past 80 characters) and its place, `P(x) => Q(x)
/// (at m.mln:4:1)`, or `formula #i` for a formula built in code.
pub fn formula_text(model: &Model, formula: usize) -> String {
    let def = &model.formulas[formula];
    let Some(span) = def.span else {
        return format!("formula {formula}");
    };
    let d = model.diagnostic(Some(span), "");
    let snippet = model
        .files
        .get(span.file.0 as usize)
        .and_then(|f| f.text.get(span.start as usize..span.end as usize))
        .unwrap_or("")
        .trim();
    format!(
        "{} (at {}:{}:{})",
        shorten(snippet),
        d.file,
        d.line,
        d.column
    )
}

/// `text`, cut to 80 characters with `...` when longer (a formula of 100,000 conjuncts is
/// not quoted whole).
fn shorten(text: &str) -> String {
    if text.chars().count() > 80 {
        text.chars().take(77).chain("...".chars()).collect()
    } else {
        text.to_string()
    }
}

/// The atom occurrences of one predicate in the templates, indexed so that a ground atom
/// meets only the occurrences it can unify with: `+x` expansion makes one template per
/// constant (`P(C1) => Q(C1)`, ...), and trying each atom against all of them was quadratic.
#[derive(Clone, Debug, Default)]
struct Occurrences {
    /// `(template, occurrence)`, in the order the templates were made.
    all: Vec<(usize, Atom)>,
    /// Indices into `all` of the occurrences without a constant argument.
    general: Vec<usize>,
    /// Indices into `all` by the position and constant of an occurrence's first constant
    /// argument (an atom unifies only if it has that constant there).
    by_constant: FxMap<(u32, u32), Vec<usize>>,
}

impl Occurrences {
    fn push(&mut self, template: usize, atom: Atom) {
        let i = self.all.len();
        let first = atom.args.iter().enumerate().find_map(|(pos, t)| match t {
            Term::Const { id, .. } => Some((pos as u32, id.0)),
            Term::Var(_) => None,
        });
        match first {
            Some(k) => self.by_constant.entry(k).or_default().push(i),
            None => self.general.push(i),
        }
        self.all.push((template, atom));
    }

    /// The occurrences that `args` may unify with, in template order (so that factors are
    /// built in the same order as by trying every occurrence).
    fn candidates(&self, args: &[ConstantId]) -> Vec<usize> {
        let mut out = self.general.clone();
        for (pos, c) in args.iter().enumerate() {
            if let Some(v) = self.by_constant.get(&(pos as u32, c.0)) {
                out.extend_from_slice(v);
            }
        }
        if out.len() > self.general.len() {
            out.sort_unstable();
        }
        out
    }
}

/// Figures about one grounding.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GroundStats {
    /// The estimate made before grounding (an upper bound on the groundings visited).
    pub estimate: u64,
    /// Groundings visited.
    pub visited: u64,
    /// Groundings kept as factors (before merging duplicates).
    pub kept: u64,
}

/// A ground network together with the ground atom behind each network atom.
#[derive(Clone, Debug)]
pub struct Grounding {
    /// The network over the unknown atoms.
    pub network: GroundNetwork,
    /// The ground atom of each network atom.
    pub atoms: Vec<GroundAtom>,
    /// The network atoms that are query atoms, in query order (then enumeration order).
    pub query: Vec<AtomId>,
    /// Query atoms fixed by the evidence, with their values (not inferred).
    pub query_evidence: Vec<(GroundAtom, bool)>,
    /// Figures.
    pub stats: GroundStats,
    names: Vec<String>,
}

impl Grounding {
    /// The text of network atom `a`, `Pred(C1,C2)`.
    pub fn atom_name(&self, a: AtomId) -> &str {
        &self.names[a as usize]
    }
}

/// Writes `P(A,B)`.
pub fn format_atom(model: &Model, db: &Database, atom: &GroundAtom) -> String {
    let p = model.predicate(atom.predicate);
    let mut s = p.name.clone();
    s.push('(');
    for (i, (c, d)) in atom.args.iter().zip(&p.args).enumerate() {
        if i > 0 {
            s.push(',');
        }
        s.push_str(db.domain(*d).constant_name(*c));
    }
    s.push(')');
    s
}

use crate::hash::{FxMap, FxSet};

/// A ground atom packed as `(predicate, mixed-radix index of its arguments)`.
type Key = (u32, u128);

/// The truth of a ground atom given the evidence and the world assumption.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Truth {
    True,
    False,
    Unknown,
}

/// A grounded formula over local atom indices, simplified as it is built.
#[derive(Clone, Debug)]
enum Prop {
    T,
    F,
    /// A literal over a local atom index.
    L(u32, bool),
    And(Vec<Prop>),
    Or(Vec<Prop>),
}

fn and(mut parts: Vec<Prop>) -> Prop {
    if parts.iter().any(|p| matches!(p, Prop::F)) {
        return Prop::F;
    }
    parts.retain(|p| !matches!(p, Prop::T));
    match parts.len() {
        0 => Prop::T,
        1 => parts.pop().unwrap(),
        _ => Prop::And(parts),
    }
}

fn or(mut parts: Vec<Prop>) -> Prop {
    if parts.iter().any(|p| matches!(p, Prop::T)) {
        return Prop::T;
    }
    parts.retain(|p| !matches!(p, Prop::F));
    match parts.len() {
        0 => Prop::F,
        1 => parts.pop().unwrap(),
        _ => Prop::Or(parts),
    }
}

/// The negation of a proposition, pushed to the literals.
fn negate(p: &Prop) -> Prop {
    match p {
        Prop::T => Prop::F,
        Prop::F => Prop::T,
        Prop::L(a, s) => Prop::L(*a, !*s),
        Prop::And(ps) => Prop::Or(ps.iter().map(negate).collect()),
        Prop::Or(ps) => Prop::And(ps.iter().map(negate).collect()),
    }
}

/// CNF of a proposition by distribution; `None` if it exceeds [`MAX_CNF_CLAUSES`].
fn cnf(p: &Prop) -> Option<Vec<Vec<Lit>>> {
    Some(match p {
        Prop::T => vec![],
        Prop::F => vec![vec![]],
        Prop::L(a, s) => vec![vec![Lit::new(*a, *s)]],
        Prop::And(ps) => {
            let mut out = Vec::new();
            for q in ps {
                out.extend(cnf(q)?);
                if out.len() > MAX_CNF_CLAUSES {
                    return None;
                }
            }
            out
        }
        Prop::Or(ps) => {
            let mut out: Vec<Vec<Lit>> = vec![vec![]];
            for q in ps {
                let c = cnf(q)?;
                if out.len() * c.len() > MAX_CNF_CLAUSES {
                    return None;
                }
                let mut next = Vec::with_capacity(out.len() * c.len());
                for a in &out {
                    for b in &c {
                        let mut x = a.clone();
                        x.extend_from_slice(b);
                        next.push(x);
                    }
                }
                out = next;
            }
            out
        }
    })
}

/// One weighted first-order factor to ground.
struct Template {
    formula: usize,
    weight: f64,
    /// The whole formula, or one clause of its clausal form as a disjunction.
    body: Rc<Formula>,
    /// The free variables its groundings assign, in order.
    vars: Vec<VarId>,
    /// Per variable of the formula: whether it is one of `vars`.
    free: Vec<bool>,
    /// Atoms (free variables and constants only) whose falsity fixes the body's value.
    guards: Vec<Atom>,
}

/// Per closed-world guard predicate: its true atoms and an index by (argument, constant).
struct TrueIndex {
    atoms: Vec<Vec<ConstantId>>,
    by_arg: Vec<FxMap<u32, Vec<u32>>>,
}

/// A callback over complete bindings (or matching ground atoms' arguments).
type Visit<'v, 'a> = &'v mut dyn FnMut(&mut Grounder<'a>, &[ConstantId]) -> Result<(), GroundError>;

struct Grounder<'a> {
    model: &'a Model,
    db: &'a Database,
    sizes: Vec<usize>,
    closed: Vec<bool>,
    evidence: FxMap<Key, bool>,
    /// Block predicates: the key with the `!` argument set to 0 -> the true value.
    block_true: FxMap<Key, u32>,
    index: FxMap<u32, TrueIndex>,
    templates: Vec<Template>,
    /// Predicate -> its (template, atom occurrence) pairs.
    occurrences: Vec<Occurrences>,
    registry: FxMap<Key, AtomId>,
    atoms: Vec<GroundAtom>,
    queue: Vec<AtomId>,
    blocks: Vec<Vec<AtomId>>,
    block_seen: FxSet<Key>,
    /// Groundings built, per template: the binding packed in mixed radix when it fits in
    /// 128 bits (`seen`), else as a slice (`seen_wide`).
    seen: Vec<FxSet<u128>>,
    seen_wide: Vec<FxSet<Box<[u32]>>>,
    factors: Vec<(f64, u32, Vec<Vec<Lit>>)>,
    stats: GroundStats,
    limit: u64,
    /// Scratch: the atoms of the grounding being built.
    local: Vec<Key>,
    /// Scratch: the evidence atoms the grounding being built read.
    trace: Vec<(Key, bool)>,
}

/// Grounds `model` on world `db` for `opts.queries`.
pub fn ground(
    model: &Model,
    db: &Database,
    opts: &GroundOptions,
) -> Result<Grounding, GroundError> {
    if !db.extends(model) {
        return Err(GroundError::ForeignEvidence);
    }
    ground_world_ids(model, db, opts)
}

/// [`ground`] for a model whose formulas already name constants by `db`'s own ids (the
/// learner's world-space formulas), so its domains need not be a prefix of the world's.
pub(crate) fn ground_world_ids(
    model: &Model,
    db: &Database,
    opts: &GroundOptions,
) -> Result<Grounding, GroundError> {
    let expanded;
    let model = if model
        .formulas
        .iter()
        .any(|f| f.has_per_constant_variables())
    {
        expanded = mln_syntax::expand_per_constant(model, &db.domains)
            .map_err(|e| GroundError::Syntax(e.to_string()))?;
        &expanded
    } else {
        model
    };
    let queries = parse_queries(model, db, &opts.queries)?;
    let np = model.predicates().len();
    let mut closed = vec![true; np];
    for (p, _) in &queries {
        closed[p.index()] = false;
    }
    for name in &opts.open_world {
        let p = model
            .predicate_id(name)
            .ok_or_else(|| GroundError::UnknownPredicate(name.clone()))?;
        closed[p.index()] = false;
    }
    for name in &opts.closed_world {
        let p = model
            .predicate_id(name)
            .ok_or_else(|| GroundError::UnknownPredicate(name.clone()))?;
        closed[p.index()] = true;
    }
    let sizes: Vec<usize> = db.domains.iter().map(|d| d.len()).collect();
    let mut g = Grounder {
        model,
        db,
        sizes,
        closed,
        evidence: FxMap::default(),
        block_true: FxMap::default(),
        index: FxMap::default(),
        templates: Vec::new(),
        occurrences: vec![Occurrences::default(); np],
        registry: FxMap::default(),
        atoms: Vec::new(),
        queue: Vec::new(),
        blocks: Vec::new(),
        block_seen: FxSet::default(),
        seen: Vec::new(),
        seen_wide: Vec::new(),
        factors: Vec::new(),
        stats: GroundStats::default(),
        limit: opts.max_ground_clauses,
        local: Vec::new(),
        trace: Vec::new(),
    };
    g.load_evidence();
    g.check_false_blocks()?;
    g.make_templates(opts.semantics)?;
    g.stats.estimate = g.estimate()?;
    if g.stats.estimate > g.limit {
        return Err(GroundError::TooLarge {
            estimate: g.stats.estimate,
            limit: g.limit,
        });
    }
    // The query atoms are made one by one below, whether or not a formula mentions them:
    // bound them by the same limit (after the formulas' estimate, whose message names more).
    let query_atoms = query_atom_count(model, db, &queries);
    if query_atoms > u128::from(g.limit) {
        return Err(GroundError::TooManyQueryAtoms {
            atoms: query_atoms,
            limit: g.limit,
        });
    }
    g.check_hard()?;
    g.check_closed_blocks()?;

    // Seed the closure with the unknown query atoms.
    let mut query = Vec::new();
    let mut query_evidence = Vec::new();
    for (p, pattern) in &queries {
        let mut args = vec![ConstantId(0); pattern.len()];
        g.each_match(*p, pattern, 0, &mut args, &mut |g, args| {
            let atom = GroundAtom {
                predicate: *p,
                args: args.to_vec(),
            };
            match g.truth(&atom) {
                Truth::Unknown => {
                    let id = g.register(&atom)?;
                    query.push(id);
                }
                Truth::True => query_evidence.push((atom, true)),
                Truth::False => query_evidence.push((atom, false)),
            }
            Ok(())
        })?;
    }
    let mut seen_q = FxSet::default();
    query.retain(|a| seen_q.insert(*a));

    let mut next = 0;
    while next < g.queue.len() {
        let a = g.queue[next];
        next += 1;
        g.expand(a)?;
    }

    let mut b = NetworkBuilder::new();
    b.add_atoms(g.atoms.len());
    for blk in &g.blocks {
        b.add_block(blk);
    }
    for (w, o, c) in std::mem::take(&mut g.factors) {
        b.add_factor(w, c, o);
    }
    let network = b.build()?;
    let names = g.atoms.iter().map(|a| format_atom(model, db, a)).collect();
    Ok(Grounding {
        network,
        atoms: g.atoms,
        query,
        query_evidence,
        stats: g.stats,
        names,
    })
}

/// A query pattern: per argument, a constant or a wildcard.
type Pattern = Vec<Option<ConstantId>>;

/// The ground atoms that `queries` name: per pattern, the product of its wildcards' domain
/// sizes (saturating; a predicate queried twice counts twice, an upper bound).
fn query_atom_count(model: &Model, db: &Database, queries: &[(PredicateId, Pattern)]) -> u128 {
    queries
        .iter()
        .map(|(p, pattern)| {
            pattern
                .iter()
                .zip(&model.predicate(*p).args)
                .filter(|(c, _)| c.is_none())
                .map(|(_, d)| db.domain(*d).len() as u128)
                .fold(1u128, u128::saturating_mul)
        })
        .fold(0u128, u128::saturating_add)
}

/// The query atoms, read by the language's own query parser (one `-q` string a line), with
/// their predicates and constants looked up in the model and the world.
fn parse_queries(
    model: &Model,
    db: &Database,
    queries: &[String],
) -> Result<Vec<(PredicateId, Pattern)>, GroundError> {
    let text = queries.join("\n");
    let parsed = mln_syntax::parse_queries(&text, "query", model.dialect).map_err(|e| {
        let d = &e.diagnostics[0];
        let line = text.lines().nth(d.line.saturating_sub(1) as usize);
        let why = format!("column {}: {}", d.column, d.message);
        GroundError::BadQuery(line.unwrap_or(&text).to_string(), why)
    })?;
    let mut out = Vec::new();
    for q in parsed {
        let bad = |why: String| GroundError::BadQuery(q.text.clone(), why);
        let p = model
            .predicate_id(&q.predicate)
            .ok_or_else(|| bad("no such predicate".into()))?;
        let pred = model.predicate(p);
        let Some(args) = q.args.as_ref() else {
            out.push((p, vec![None; pred.arity()]));
            continue;
        };
        if args.len() != pred.arity() {
            return Err(bad(format!(
                "`{}` takes {} arguments",
                q.predicate,
                pred.arity()
            )));
        }
        let mut pattern = Vec::with_capacity(args.len());
        for (arg, d) in args.iter().zip(&pred.args) {
            let domain = db.domain(*d);
            pattern.push(match arg {
                QueryArg::Var(_) => None,
                QueryArg::Const(c) => Some(domain.constant_id(c).ok_or_else(|| {
                    bad(format!(
                        "`{c}` is not a constant of domain `{}`",
                        domain.name()
                    ))
                })?),
            });
        }
        out.push((p, pattern));
    }
    Ok(out)
}

/// The literal as a formula (for uniform grounding).
fn literal_formula(l: &Literal) -> Formula {
    match l {
        Literal::Atom { positive, atom } => {
            let a = Formula::Atom(atom.clone());
            if *positive {
                a
            } else {
                Formula::Not(Box::new(a))
            }
        }
        Literal::Equal {
            positive,
            left,
            right,
        } => {
            let e = Formula::Equal(*left, *right);
            if *positive {
                e
            } else {
                Formula::Not(Box::new(e))
            }
        }
        Literal::Exists { vars, body } => Formula::Exists(vars.clone(), Box::new(body.clone())),
    }
}

impl<'a> Grounder<'a> {
    fn key(&self, p: PredicateId, args: &[ConstantId]) -> Key {
        let pred = self.model.predicate(p);
        let mut k: u128 = 0;
        for (c, d) in args.iter().zip(&pred.args) {
            k = k * (self.sizes[d.index()].max(1) as u128) + c.0 as u128;
        }
        (p.0, k)
    }

    fn block_key(&self, p: PredicateId, args: &[ConstantId], block: usize) -> Key {
        let pred = self.model.predicate(p);
        let mut k: u128 = 0;
        for (i, (c, d)) in args.iter().zip(&pred.args).enumerate() {
            let c = if i == block { 0 } else { c.0 };
            k = k * (self.sizes[d.index()].max(1) as u128) + c as u128;
        }
        (p.0, k)
    }

    /// The ground atom behind a key.
    fn decode(&self, (p, mut k): Key) -> GroundAtom {
        let pred = self.model.predicate(PredicateId(p));
        let mut args = vec![ConstantId(0); pred.arity()];
        for (slot, d) in args.iter_mut().zip(&pred.args).rev() {
            let s = self.sizes[d.index()].max(1) as u128;
            *slot = ConstantId((k % s) as u32);
            k /= s;
        }
        GroundAtom {
            predicate: PredicateId(p),
            args,
        }
    }

    fn load_evidence(&mut self) {
        let db = self.db;
        for (atoms, v) in [(&db.true_atoms, true), (&db.false_atoms, false)] {
            for a in atoms {
                let k = self.key(a.predicate, &a.args);
                self.evidence.insert(k, v);
                if v {
                    if let Some(b) = self.model.predicate(a.predicate).block {
                        let bk = self.block_key(a.predicate, &a.args, b);
                        self.block_true.insert(bk, a.args[b].0);
                    }
                }
            }
        }
    }

    fn truth(&self, a: &GroundAtom) -> Truth {
        self.truth_of(a.predicate, &a.args, self.key(a.predicate, &a.args))
    }

    /// The truth of `p(args)`, whose key is `k`.
    #[inline]
    fn truth_of(&self, p: PredicateId, args: &[ConstantId], k: Key) -> Truth {
        if let Some(&v) = self.evidence.get(&k) {
            return if v { Truth::True } else { Truth::False };
        }
        if let Some(b) = self.model.predicate(p).block {
            if self.block_true.contains_key(&self.block_key(p, args, b)) {
                return Truth::False;
            }
        }
        if self.closed[p.index()] {
            Truth::False
        } else {
            Truth::Unknown
        }
    }

    fn make_templates(&mut self, semantics: Semantics) -> Result<(), GroundError> {
        let model = self.model;
        let cf = match semantics {
            Semantics::PerFormula => None,
            Semantics::AlchemyClauses => Some(
                mln_syntax::clausal_form(model, semantics)
                    .map_err(|e| GroundError::Syntax(e.to_string()))?,
            ),
        };
        for (i, def) in model.formulas.iter().enumerate() {
            let bodies: Vec<(f64, Formula, Option<Vec<VarId>>)> = match &cf {
                None => vec![(def.weight.value(), def.formula.clone(), None)],
                Some(cf) => cf.formula_clauses[i]
                    .clone()
                    .map(|c| {
                        let clause = &cf.clauses[c];
                        let w = clause.weight.unwrap_or(def.weight).value();
                        let ls = &clause.literals;
                        let f = if ls.len() == 1 {
                            literal_formula(&ls[0])
                        } else {
                            Formula::Or(ls.iter().map(literal_formula).collect())
                        };
                        (w, f, Some(clause.variables.clone()))
                    })
                    .collect(),
            };
            for (weight, f, clause_vars) in bodies {
                if weight == 0.0 || weight.is_nan() {
                    continue;
                }
                let vars = clause_vars.unwrap_or_else(|| {
                    let mut vars: Vec<VarId> = visit::variables(&f, true)
                        .into_iter()
                        .filter(|v| !def.variables[v.index()].quantified)
                        .collect();
                    vars.sort();
                    vars
                });
                let mut free = vec![false; def.variables.len()];
                for v in &vars {
                    free[v.index()] = true;
                }
                let occ = visit::atoms(&f);
                let mut guards: Vec<Atom> = Vec::new();
                // A hard formula's groundings with the guard false are skipped only if they
                // satisfy it: a guard that makes it false (`F(x, y) ^ S(x).`) must not hide
                // contradictions from `check_hard`.
                let fixes = |value: Option<bool>| match value {
                    Some(v) if weight.is_infinite() => v == (weight > 0.0),
                    v => v.is_some(),
                };
                for a in &occ {
                    let only_free = a.args.iter().all(|t| match t {
                        Term::Var(v) => free[v.index()],
                        Term::Const { .. } => true,
                    });
                    if only_free
                        && self.closed[a.predicate.index()]
                        && model.predicate(a.predicate).block.is_none()
                        && !guards.contains(a)
                        && fixes(value_when_false(&f, a))
                    {
                        guards.push((*a).clone());
                    }
                }
                let t = self.templates.len();
                for a in occ {
                    if !self.closed[a.predicate.index()] {
                        self.occurrences[a.predicate.index()].push(t, a.clone());
                    }
                }
                for gd in &guards {
                    self.ensure_index(gd.predicate);
                }
                self.templates.push(Template {
                    formula: i,
                    weight,
                    body: Rc::new(f),
                    vars,
                    free,
                    guards,
                });
                self.seen.push(FxSet::default());
                self.seen_wide.push(FxSet::default());
            }
        }
        Ok(())
    }

    fn ensure_index(&mut self, p: PredicateId) {
        if self.index.contains_key(&p.0) {
            return;
        }
        let arity = self.model.predicate(p).arity();
        let mut idx = TrueIndex {
            atoms: Vec::new(),
            by_arg: vec![FxMap::default(); arity],
        };
        for a in self.db.true_atoms.iter().filter(|a| a.predicate == p) {
            let i = idx.atoms.len() as u32;
            for (pos, c) in a.args.iter().enumerate() {
                idx.by_arg[pos].entry(c.0).or_default().push(i);
            }
            idx.atoms.push(a.args.clone());
        }
        self.index.insert(p.0, idx);
    }

    fn def(&self, t: usize) -> &'a FormulaDef {
        &self.model.formulas[self.templates[t].formula]
    }

    /// Upper bound on what grounding builds: per template, its groundings times the ground
    /// atoms its quantifiers expand into (1 for a formula without quantifiers). A template
    /// whose expansion alone passes the limit is an error naming it.
    fn estimate(&self) -> Result<u64, GroundError> {
        let mut total: u128 = 0;
        for (t, tpl) in self.templates.iter().enumerate() {
            let def = self.def(t);
            let groundings = self.groundings(t);
            let mut qs = Vec::new();
            quantifiers(&tpl.body, def, &mut qs);
            if qs.is_empty() {
                total = total.saturating_add(groundings);
                continue;
            }
            let per = expansion_size(&tpl.body, def, &self.sizes);
            let all = per.saturating_mul(groundings);
            if all > self.limit as u128 {
                return Err(GroundError::ExpansionTooLarge {
                    formula: tpl.formula,
                    text: formula_text(self.model, tpl.formula),
                    quantifiers: shorten(&qs.join("; ")),
                    per_grounding: per,
                    groundings,
                    total: all,
                    limit: self.limit,
                });
            }
            total = total.saturating_add(all);
        }
        Ok(total.min(u64::MAX as u128) as u64)
    }

    /// Upper bound on the groundings of template `t` (through its best guard).
    fn groundings(&self, t: usize) -> u128 {
        let tpl = &self.templates[t];
        let def = self.def(t);
        let size = |v: &VarId| self.sizes[def.variables[v.index()].domain.index()] as u128;
        let product =
            |vs: &mut dyn Iterator<Item = &VarId>| vs.map(size).fold(1u128, u128::saturating_mul);
        let full = product(&mut tpl.vars.iter());
        let best = tpl
            .guards
            .iter()
            .map(|g| {
                let n = self.index[&g.predicate.0].atoms.len() as u128;
                let rest = product(
                    &mut tpl
                        .vars
                        .iter()
                        .filter(|v| !g.args.contains(&Term::Var(**v))),
                );
                n.saturating_mul(rest)
            })
            .min()
            .unwrap_or(full);
        best.min(full)
    }

    /// Checks that no `!` block has every value given false in the evidence: whatever the
    /// world assumption, `!` then has no value left to be true.
    fn check_false_blocks(&self) -> Result<(), GroundError> {
        let mut falses: FxMap<Key, usize> = FxMap::default();
        for a in &self.db.false_atoms {
            let pred = self.model.predicate(a.predicate);
            let Some(b) = pred.block else { continue };
            let bk = self.block_key(a.predicate, &a.args, b);
            if self.block_true.contains_key(&bk) {
                continue;
            }
            let n = falses.entry(bk).or_default();
            *n += 1;
            if *n >= self.sizes[pred.args[b].index()] {
                let shown: Vec<String> = a
                    .args
                    .iter()
                    .zip(&pred.args)
                    .enumerate()
                    .map(|(i, (&c, d))| match i == b {
                        true => "?".to_string(),
                        false => self.db.domain(*d).constant_name(c).to_string(),
                    })
                    .collect();
                return Err(GroundError::FalseBlock(format!(
                    "{}({})",
                    pred.name,
                    shown.join(", ")
                )));
            }
        }
        Ok(())
    }

    /// Checks that every block of a closed-world `!` predicate that a formula uses has its one
    /// true value in the evidence: otherwise every value would be false, which `!` forbids.
    /// (Predicates with more blocks than [`crate::odometer::MAX_CHECKED_BLOCKS`] are not checked.)
    fn check_closed_blocks(&self) -> Result<(), GroundError> {
        let mut used = vec![false; self.model.predicates().len()];
        for t in &self.templates {
            for a in visit::atoms(&t.body) {
                used[a.predicate.index()] = true;
            }
        }
        for (pi, pred) in self.model.predicates().iter().enumerate() {
            let Some(b) = pred.block else { continue };
            if !self.closed[pi] || !used[pi] {
                continue;
            }
            let sizes: Vec<usize> = pred.args.iter().map(|d| self.sizes[d.index()]).collect();
            let p = PredicateId(pi as u32);
            let mut args = vec![ConstantId(0); sizes.len()];
            let missing = closed_block_without_value(&sizes, b, |digits| {
                for (a, &d) in args.iter_mut().zip(digits) {
                    *a = ConstantId(d);
                }
                self.block_true.contains_key(&self.block_key(p, &args, b))
            });
            if let Some(digits) = missing {
                let shown: Vec<String> = digits
                    .iter()
                    .zip(&pred.args)
                    .enumerate()
                    .map(|(i, (&c, d))| {
                        if i == b {
                            "?".to_string()
                        } else {
                            self.db.domain(*d).constant_name(ConstantId(c)).to_string()
                        }
                    })
                    .collect();
                return Err(GroundError::ClosedBlockWithoutValue(
                    format!("{}({})", pred.name, shown.join(", ")),
                    pred.name.clone(),
                ));
            }
        }
        Ok(())
    }

    /// Checks every grounding of every hard template against the evidence.
    fn check_hard(&mut self) -> Result<(), GroundError> {
        for t in 0..self.templates.len() {
            if self.templates[t].weight.is_finite() {
                continue;
            }
            let n = self.def(t).variables.len();
            let mut binding = vec![None; n];
            self.enumerate(t, &mut binding, &mut |g, full| {
                let p = g.ground_template(t, full);
                let violated = matches!(
                    (&p, g.templates[t].weight > 0.0),
                    (Prop::F, true) | (Prop::T, false)
                );
                if violated {
                    return Err(g.contradiction(t));
                }
                Ok(())
            })?;
        }
        Ok(())
    }

    fn contradiction(&self, t: usize) -> GroundError {
        let tpl = &self.templates[t];
        let text = formula_text(self.model, tpl.formula);
        let atoms = self
            .trace
            .iter()
            .map(|(k, v)| {
                let s = format_atom(self.model, self.db, &self.decode(*k));
                if *v { s } else { format!("!{s}") }
            })
            .collect();
        GroundError::Contradiction {
            formula: tpl.formula,
            text,
            atoms,
        }
    }

    /// Calls `each(args)` for every ground atom of `p` matching `pattern`.
    fn each_match(
        &mut self,
        p: PredicateId,
        pattern: &[Option<ConstantId>],
        i: usize,
        args: &mut Vec<ConstantId>,
        each: Visit<'_, 'a>,
    ) -> Result<(), GroundError> {
        if i == pattern.len() {
            let a = args.clone();
            return each(self, &a);
        }
        if let Some(c) = pattern[i] {
            args[i] = c;
            return self.each_match(p, pattern, i + 1, args, each);
        }
        let d = self.model.predicate(p).args[i];
        for c in 0..self.sizes[d.index()] as u32 {
            args[i] = ConstantId(c);
            self.each_match(p, pattern, i + 1, args, each)?;
        }
        Ok(())
    }

    /// Registers an unknown atom (and the rest of its block); returns its id.
    fn register(&mut self, a: &GroundAtom) -> Result<AtomId, GroundError> {
        let k = self.key(a.predicate, &a.args);
        if let Some(&id) = self.registry.get(&k) {
            return Ok(id);
        }
        let id = self.new_atom(k, a.clone());
        if let Some(b) = self.model.predicate(a.predicate).block {
            let bk = self.block_key(a.predicate, &a.args, b);
            if self.block_seen.insert(bk) {
                let d = self.model.predicate(a.predicate).args[b];
                let mut members = Vec::new();
                for c in 0..self.sizes[d.index()] as u32 {
                    let mut other = a.clone();
                    other.args[b] = ConstantId(c);
                    if other.args == a.args {
                        members.push(id);
                    } else if self.truth(&other) == Truth::Unknown {
                        let ok = self.key(other.predicate, &other.args);
                        let oid = self.new_atom(ok, other);
                        members.push(oid);
                    }
                }
                if members.is_empty() {
                    let name = self.model.predicate(a.predicate).name.clone();
                    return Err(GroundError::EmptyBlock(name));
                }
                self.blocks.push(members);
            }
        }
        Ok(id)
    }

    fn new_atom(&mut self, k: Key, a: GroundAtom) -> AtomId {
        let id = self.atoms.len() as AtomId;
        self.registry.insert(k, id);
        self.atoms.push(a);
        self.queue.push(id);
        id
    }

    /// Builds every grounding that contains network atom `a`.
    fn expand(&mut self, a: AtomId) -> Result<(), GroundError> {
        let atom = self.atoms[a as usize].clone();
        let occs = std::mem::take(&mut self.occurrences[atom.predicate.index()]);
        let r = (|| {
            for i in occs.candidates(&atom.args) {
                let (t, occ) = &occs.all[i];
                let def = self.def(*t);
                let mut binding: Vec<Option<ConstantId>> = vec![None; def.variables.len()];
                let mut ok = true;
                for (term, &c) in occ.args.iter().zip(&atom.args) {
                    match *term {
                        Term::Const { id, .. } => ok &= id == c,
                        Term::Var(v) if !self.templates[*t].free[v.index()] => {}
                        Term::Var(v) => match binding[v.index()] {
                            Some(b) => ok &= b == c,
                            None => binding[v.index()] = Some(c),
                        },
                    }
                }
                if !ok {
                    continue;
                }
                let t = *t;
                self.enumerate(t, &mut binding, &mut |g, full| g.add_grounding(t, full))?;
            }
            Ok(())
        })();
        self.occurrences[atom.predicate.index()] = occs;
        r
    }

    /// Enumerates the completions of `binding` over the template's free variables, through
    /// a guard's true atoms when there is one.
    fn enumerate(
        &mut self,
        t: usize,
        binding: &mut [Option<ConstantId>],
        each: Visit<'_, 'a>,
    ) -> Result<(), GroundError> {
        // The index is read-only while grounding: take it out so that candidates can be
        // borrowed from it while `self` grounds.
        let index = std::mem::take(&mut self.index);
        let r = self.enumerate_with(&index, t, binding, each);
        self.index = index;
        r
    }

    fn enumerate_with(
        &mut self,
        index: &FxMap<u32, TrueIndex>,
        t: usize,
        binding: &mut [Option<ConstantId>],
        each: Visit<'_, 'a>,
    ) -> Result<(), GroundError> {
        // Pick the guard with the fewest candidates given what is bound.
        let mut best: Option<(usize, Option<&[u32]>)> = None;
        let mut best_n = usize::MAX;
        for (gi, g) in self.templates[t].guards.iter().enumerate() {
            let idx = &index[&g.predicate.0];
            let mut n = idx.atoms.len();
            let mut via: Option<&[u32]> = None;
            for (pos, term) in g.args.iter().enumerate() {
                let c = match *term {
                    Term::Const { id, .. } => Some(id),
                    Term::Var(v) => binding[v.index()],
                };
                if let Some(c) = c {
                    let list = idx.by_arg[pos].get(&c.0).map_or(&[][..], |l| l.as_slice());
                    if list.len() < n {
                        n = list.len();
                        via = Some(list);
                    }
                }
            }
            if n < best_n {
                best_n = n;
                best = Some((gi, via));
            }
        }
        let vars = self.templates[t].vars.clone();
        let mut full = vec![ConstantId(0); binding.len()];
        match best {
            None => self.product(t, &vars, binding, &mut full, each),
            Some((gi, via)) => {
                let g = self.templates[t].guards[gi].clone();
                let idx = &index[&g.predicate.0];
                let all: Vec<u32>;
                let cands = match via {
                    Some(list) => list,
                    None => {
                        all = (0..idx.atoms.len() as u32).collect();
                        &all
                    }
                };
                let mut b2 = binding.to_vec();
                for &ci in cands {
                    let args = &idx.atoms[ci as usize];
                    b2.copy_from_slice(binding);
                    let mut ok = true;
                    for (term, &c) in g.args.iter().zip(args) {
                        match *term {
                            Term::Const { id, .. } => ok &= id == c,
                            Term::Var(v) => match b2[v.index()] {
                                Some(x) => ok &= x == c,
                                None => b2[v.index()] = Some(c),
                            },
                        }
                    }
                    if ok {
                        self.product(t, &vars, &b2, &mut full, each)?;
                    }
                }
                Ok(())
            }
        }
    }

    /// Visits every completion of `binding` over `vars`: the bound variables keep their
    /// constants, the open ones count through their domains (the shared [`Odometer`], last
    /// variable fastest).
    fn product(
        &mut self,
        t: usize,
        vars: &[VarId],
        binding: &[Option<ConstantId>],
        full: &mut [ConstantId],
        each: Visit<'_, 'a>,
    ) -> Result<(), GroundError> {
        let mut open = Vec::new();
        let mut sizes = Vec::new();
        for &v in vars {
            match binding[v.index()] {
                Some(c) => full[v.index()] = c,
                None => {
                    open.push(v);
                    sizes.push(self.sizes[self.def(t).variables[v.index()].domain.index()]);
                }
            }
        }
        let mut odometer = Odometer::new(sizes);
        while let Some(digits) = odometer.next() {
            for (&v, &c) in open.iter().zip(digits) {
                full[v.index()] = ConstantId(c);
            }
            self.stats.visited += 1;
            each(self, full)?;
        }
        Ok(())
    }

    /// Grounds template `t` under `full`, evaluating evidence; atoms are local indices into
    /// `self.local`, evidence read is recorded in `self.trace`.
    fn ground_template(&mut self, t: usize, full: &[ConstantId]) -> Prop {
        self.local.clear();
        self.trace.clear();
        let def = self.def(t);
        let f = Rc::clone(&self.templates[t].body);
        let mut binding = full.to_vec();
        self.ground(def, &f, &mut binding, true)
    }

    fn ground(
        &mut self,
        def: &FormulaDef,
        f: &Formula,
        binding: &mut Vec<ConstantId>,
        positive: bool,
    ) -> Prop {
        match f {
            Formula::Atom(a) => {
                // Arities are small: resolve the arguments on the stack.
                const INLINE: usize = 8;
                let mut buf = [ConstantId(0); INLINE];
                let heap: Vec<ConstantId>;
                let args: &[ConstantId] = if a.args.len() <= INLINE {
                    for (slot, t) in buf.iter_mut().zip(&a.args) {
                        *slot = match *t {
                            Term::Var(v) => binding[v.index()],
                            Term::Const { id, .. } => id,
                        };
                    }
                    &buf[..a.args.len()]
                } else {
                    heap = a
                        .args
                        .iter()
                        .map(|t| match *t {
                            Term::Var(v) => binding[v.index()],
                            Term::Const { id, .. } => id,
                        })
                        .collect();
                    &heap
                };
                let k = self.key(a.predicate, args);
                match self.truth_of(a.predicate, args, k) {
                    Truth::True => {
                        self.trace.push((k, true));
                        if positive { Prop::T } else { Prop::F }
                    }
                    Truth::False => {
                        self.trace.push((k, false));
                        if positive { Prop::F } else { Prop::T }
                    }
                    Truth::Unknown => {
                        let i = match self.local.iter().position(|x| *x == k) {
                            Some(i) => i,
                            None => {
                                self.local.push(k);
                                self.local.len() - 1
                            }
                        };
                        Prop::L(i as u32, positive)
                    }
                }
            }
            Formula::Equal(a, b) => {
                let r = |t: &Term| match *t {
                    Term::Var(v) => binding[v.index()],
                    Term::Const { id, .. } => id,
                };
                if (r(a) == r(b)) == positive {
                    Prop::T
                } else {
                    Prop::F
                }
            }
            Formula::Not(x) => self.ground(def, x, binding, !positive),
            Formula::And(xs) | Formula::Or(xs) => {
                let conj = matches!(f, Formula::And(_)) == positive;
                let mut parts = Vec::with_capacity(xs.len());
                for x in xs {
                    let p = self.ground(def, x, binding, positive);
                    // Short-circuit on a deciding constant.
                    match (&p, conj) {
                        (Prop::F, true) => return Prop::F,
                        (Prop::T, false) => return Prop::T,
                        _ => parts.push(p),
                    }
                }
                if conj { and(parts) } else { or(parts) }
            }
            Formula::Implies(a, b) => {
                if positive {
                    let pa = self.ground(def, a, binding, false);
                    if matches!(pa, Prop::T) {
                        return Prop::T;
                    }
                    let pb = self.ground(def, b, binding, true);
                    or(vec![pa, pb])
                } else {
                    let pa = self.ground(def, a, binding, true);
                    if matches!(pa, Prop::F) {
                        return Prop::F;
                    }
                    let pb = self.ground(def, b, binding, false);
                    and(vec![pa, pb])
                }
            }
            Formula::Equiv(a, b) => {
                // a <=> b is (!a v b) ^ (a v !b); its negation (a v b) ^ (!a v !b).
                let pa = self.ground(def, a, binding, true);
                let pb = self.ground(def, b, binding, positive);
                let (na, nb) = (negate(&pa), negate(&pb));
                and(vec![or(vec![na, pb]), or(vec![pa, nb])])
            }
            Formula::Exists(vars, body) | Formula::Forall(vars, body) => {
                let exists = matches!(f, Formula::Exists(..));
                let conj = exists != positive;
                let mut parts = Vec::new();
                let decided = self.quantify(def, vars, body, binding, positive, conj, &mut parts);
                if let Some(p) = decided {
                    return p;
                }
                if conj { and(parts) } else { or(parts) }
            }
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn quantify(
        &mut self,
        def: &FormulaDef,
        vars: &[VarId],
        body: &Formula,
        binding: &mut Vec<ConstantId>,
        positive: bool,
        conj: bool,
        parts: &mut Vec<Prop>,
    ) -> Option<Prop> {
        let Some((&v, rest)) = vars.split_first() else {
            let p = self.ground(def, body, binding, positive);
            match (&p, conj) {
                (Prop::F, true) => return Some(Prop::F),
                (Prop::T, false) => return Some(Prop::T),
                _ => parts.push(p),
            }
            return None;
        };
        let size = self.sizes[def.variables[v.index()].domain.index()];
        for c in 0..size as u32 {
            binding[v.index()] = ConstantId(c);
            if let Some(p) = self.quantify(def, rest, body, binding, positive, conj, parts) {
                return Some(p);
            }
        }
        None
    }

    /// Grounds template `t` under `full` and keeps it as a factor if it is not fixed.
    fn add_grounding(&mut self, t: usize, full: &[ConstantId]) -> Result<(), GroundError> {
        let def = self.def(t);
        let mut packed: Option<u128> = Some(0);
        for v in &self.templates[t].vars {
            let size = self.sizes[def.variables[v.index()].domain.index()].max(1) as u128;
            packed = packed
                .and_then(|k| k.checked_mul(size))
                .and_then(|k| k.checked_add(full[v.index()].0 as u128));
        }
        let fresh = match packed {
            Some(k) => self.seen[t].insert(k),
            None => {
                let key: Box<[u32]> = self.templates[t]
                    .vars
                    .iter()
                    .map(|v| full[v.index()].0)
                    .collect();
                self.seen_wide[t].insert(key)
            }
        };
        if !fresh {
            return Ok(());
        }
        let p = self.ground_template(t, full);
        let w = self.templates[t].weight;
        match p {
            Prop::T | Prop::F => {
                let violated = matches!(p, Prop::F) == (w > 0.0);
                if w.is_infinite() && violated {
                    return Err(self.contradiction(t));
                }
                return Ok(());
            }
            _ => {}
        }
        let Some(clauses) = cnf(&p) else {
            return Err(GroundError::CnfTooLarge(self.templates[t].formula));
        };
        let local = std::mem::take(&mut self.local);
        let mut ids = Vec::with_capacity(local.len());
        for &k in &local {
            let id = match self.registry.get(&k) {
                Some(&id) => id,
                None => {
                    let a = self.decode(k);
                    self.register(&a)?
                }
            };
            ids.push(id);
        }
        self.local = local;
        let clauses = clauses
            .into_iter()
            .map(|c| {
                c.into_iter()
                    .map(|l| Lit::new(ids[l.atom() as usize], l.is_positive()))
                    .collect()
            })
            .collect();
        self.stats.kept += 1;
        if self.stats.kept > self.limit {
            return Err(GroundError::TooLarge {
                estimate: self.stats.estimate.max(self.stats.kept),
                limit: self.limit,
            });
        }
        self.factors
            .push((w, self.templates[t].formula as u32, clauses));
        Ok(())
    }
}
