//! Naming: the Rust names of domains, constants and predicates, clashes reported (no tokens
//! here).

use super::*;

pub struct DomInfo {
    pub name: String,
    pub ty: Ident,
    pub ctor: Ident,
    pub is_enum: bool,
    pub consts: Vec<String>,
    pub variants: Vec<Ident>,
}

pub struct PredInfo {
    pub name: String,
    pub ty: Ident,
    pub acc: Ident,
    pub args: Vec<usize>,
    pub block: Option<usize>,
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
