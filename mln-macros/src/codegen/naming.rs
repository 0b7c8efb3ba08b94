//! Naming: the Rust names of domains, constants and predicates, clashes reported (no tokens
//! here).

use super::*;

/// A domain as the generated code names it.
pub struct DomInfo {
    /// The model's name of the domain.
    pub name: String,
    /// Its type (CamelCase).
    pub ty: Ident,
    /// Its constructor, `Evidence::<ctor>(name)` (snake case; open domains only).
    pub ctor: Ident,
    /// `Evidence::<ctor>_name(c)`, the name of a constant (open domains only).
    pub name_of: Ident,
    /// Whether it has constants in the model (then it is an enum).
    pub is_enum: bool,
    /// Its constants as the model spells them (enums).
    pub consts: Vec<String>,
    /// The enum's variants, one per constant.
    pub variants: Vec<Ident>,
}

/// A predicate as the generated code names it.
pub struct PredInfo {
    /// The model's name of the predicate.
    pub name: String,
    /// Its atom type (CamelCase, `Atom` appended when a domain has the name).
    pub ty: Ident,
    /// Its accessor on `Marginals` and `World` (snake case).
    pub acc: Ident,
    /// The domain of each argument.
    pub args: Vec<usize>,
    /// Its `!` argument, if any.
    pub block: Option<usize>,
    /// Whether it is a query (open-world) predicate.
    pub query: bool,
}

/// Names the generated module itself uses.
pub(super) const RESERVED_TYPES: &[(&str, &str)] = &[
    ("Evidence", "the generated `Evidence` type"),
    ("Model", "the generated `Model` type"),
    ("Marginals", "the generated `Marginals` type"),
    ("World", "the generated `World` type"),
    ("Sampler", "the generated `Sampler` type"),
    ("Distribution", "the re-exported `Distribution` type"),
    ("GibbsConfig", "the re-exported `GibbsConfig` type"),
    ("SOURCE", "the generated `SOURCE` constant"),
    ("SCHEMA", "the generated `SCHEMA` constant"),
];
pub(super) const RESERVED_EVIDENCE: &[(&str, &str)] = &[
    ("new", "`Evidence::new`"),
    ("assert", "`Evidence::assert`"),
    ("deny", "`Evidence::deny`"),
    ("try_assert", "`Evidence::try_assert`"),
    ("try_deny", "`Evidence::try_deny`"),
    ("from_database", "`Evidence::from_database`"),
    ("to_database", "`Evidence::to_database`"),
    ("store", "`Evidence::store`"),
];
pub(super) const RESERVED_RESULT: &[(&str, &str)] = &[
    ("by_name", "`Marginals::by_name`"),
    ("raw", "`Marginals::raw`"),
];

/// The names of the model's domains and predicates; `Err` lists every clash.
pub(super) fn resolve(
    model: &Model,
    query: &[String],
) -> Result<(Vec<DomInfo>, Vec<PredInfo>), Vec<String>> {
    let mut errors = Vec::new();
    let mut types = Namespace::with_reserved(RESERVED_TYPES);
    let mut ev_methods = Namespace::with_reserved(RESERVED_EVIDENCE);
    let mut accessors = Namespace::with_reserved(RESERVED_RESULT);
    let pred_camels: Vec<String> = model
        .predicates()
        .iter()
        .map(|p| names::camel(&p.name))
        .collect();
    let mut doms = Vec::new();
    for d in model.domains() {
        let camel = names::camel(d.name());
        types.claim(&camel, &format!("domain `{}`", d.name()));
        let is_enum = !d.is_empty();
        let ctor = names::snake(d.name());
        let mut variants = Vec::new();
        if is_enum {
            let mut vs = Namespace::default();
            for c in d.constants() {
                let v = names::variant(c);
                vs.claim(&v, &format!("constant `{c}` of domain `{}`", d.name()));
                variants.push(ident(&v));
            }
            errors.extend(vs.errors);
        } else {
            ev_methods.claim(&ctor, &format!("the constructor of domain `{}`", d.name()));
        }
        doms.push(DomInfo {
            name: d.name().to_string(),
            ty: ident(&camel),
            name_of: ident(&format!("{ctor}_name")),
            ctor: ident(&ctor),
            is_enum,
            consts: d.constants().to_vec(),
            variants,
        });
    }
    let mut preds = Vec::new();
    for (i, p) in model.predicates().iter().enumerate() {
        let mut camel = pred_camels[i].clone();
        if doms.iter().any(|d| d.ty == camel.as_str()) {
            camel.push_str("Atom");
        }
        types.claim(&camel, &format!("predicate `{}`", p.name));
        let acc = names::snake(&p.name);
        accessors.claim(&acc, &format!("the accessor of predicate `{}`", p.name));
        preds.push(PredInfo {
            name: p.name.clone(),
            ty: ident(&camel),
            acc: ident(&acc),
            args: p.args.iter().map(|d| d.index()).collect(),
            block: p.block,
            query: query.iter().any(|q| q == &p.name),
        });
    }
    errors.extend(types.errors);
    errors.extend(ev_methods.errors);
    errors.extend(accessors.errors);
    if !errors.is_empty() {
        return Err(errors);
    }
    Ok((doms, preds))
}
