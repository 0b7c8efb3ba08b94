//! Evidence of a generated model: the store behind the generated `Evidence`, interned
//! constants, and the dense evidence arrays and settled blocks that `__prepare` starts from.

use super::{Schema, dense_index};
use mln_syntax::{ConstantId, Database, EvidenceError, GroundAtom, Model};
use std::collections::HashMap;

/// Names of an open domain's constants, interned to dense indices in order of arrival.
#[derive(Clone, Debug, Default)]
pub struct Interner {
    names: Vec<String>,
    index: HashMap<String, u32>,
}

impl Interner {
    /// An interner holding `names` first (the model's own constants of the domain).
    pub fn with_names(names: &[&str]) -> Self {
        let mut i = Interner::default();
        for n in names {
            i.intern(n);
        }
        i
    }
    /// The index of `name`, added if new.
    pub fn intern(&mut self, name: &str) -> u32 {
        if let Some(&i) = self.index.get(name) {
            return i;
        }
        let i = self.names.len() as u32;
        self.names.push(name.to_string());
        self.index.insert(name.to_string(), i);
        i
    }
    /// The index of `name`, if known.
    pub fn get(&self, name: &str) -> Option<u32> {
        self.index.get(name).copied()
    }
    /// The name of index `i`.
    pub fn name(&self, i: u32) -> &str {
        &self.names[i as usize]
    }
    /// Number of constants.
    pub fn len(&self) -> usize {
        self.names.len()
    }
    /// True when no constant is known.
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }
}

/// Evidence of a generated model: constants of open domains, and the atoms given true or
/// false. The generated `Evidence` type wraps one.
#[derive(Clone, Debug)]
pub struct EvidenceStore {
    schema: &'static Schema,
    /// One interner per domain (unused for enum domains).
    pub domains: Vec<Interner>,
    /// Per predicate: the atoms given, argument indices -> truth.
    pub facts: Vec<HashMap<Vec<u32>, bool, FastHash>>,
    /// Per predicate with a `!` argument: the other arguments of a true atom -> its value.
    blocks: Vec<HashMap<Vec<u32>, u32, FastHash>>,
}

impl EvidenceStore {
    /// Empty evidence for `schema`.
    pub fn new(schema: &'static Schema) -> Self {
        EvidenceStore {
            schema,
            domains: schema
                .domains
                .iter()
                .map(|d| Interner::with_names(d.constants.unwrap_or(&[])))
                .collect(),
            facts: vec![HashMap::default(); schema.predicates.len()],
            blocks: vec![HashMap::default(); schema.predicates.len()],
        }
    }

    /// The schema.
    pub fn schema(&self) -> &'static Schema {
        self.schema
    }

    /// Number of constants of domain `d` in this evidence.
    pub fn domain_size(&self, d: usize) -> usize {
        self.domains[d].len()
    }

    /// Records `pred(args) = value`, checking contradictions and `!` blocks.
    pub fn set(&mut self, pred: usize, args: &[u32], value: bool) -> Result<(), EvidenceError> {
        match self.facts[pred].get(args) {
            Some(&v) if v == value => return Ok(()),
            Some(_) => return Err(EvidenceError::Contradiction),
            None => {}
        }
        if let (true, Some(b)) = (value, self.schema.predicates[pred].block) {
            let mut key = args.to_vec();
            key[b] = u32::MAX;
            match self.blocks[pred].get(&key) {
                Some(&other) if other != args[b] => return Err(EvidenceError::BlockViolation),
                _ => {
                    self.blocks[pred].insert(key, args[b]);
                }
            }
        }
        self.facts[pred].insert(args.to_vec(), value);
        Ok(())
    }

    /// Checks that no `!` block has every value given false: whatever the world assumption,
    /// `!` then has no value left to be true (the interpreted grounding refuses the same
    /// evidence with the same message, [`crate::ground::GroundError::FalseBlock`]).
    pub fn check_false_blocks(&self) -> Result<(), PrepareError> {
        for (pred, ps) in self.schema.predicates.iter().enumerate() {
            let Some(b) = ps.block else { continue };
            let mut falses: HashMap<Vec<u32>, usize, FastHash> = HashMap::default();
            for (args, &v) in &self.facts[pred] {
                let mut key = args.clone();
                key[b] = u32::MAX;
                if !v && !self.blocks[pred].contains_key(&key) {
                    *falses.entry(key).or_default() += 1;
                }
            }
            // The first such block in argument order, whatever the map's order.
            let values = self.domain_size(ps.args[b]);
            let Some(key) = falses
                .into_iter()
                .filter(|&(_, n)| n >= values)
                .map(|(k, _)| k)
                .min()
            else {
                continue;
            };
            return Err(PrepareError::FalseBlock(self.block_name(pred, &key)));
        }
        Ok(())
    }

    /// The block of `pred` whose other arguments are `key`, as the runtime names it:
    /// `object(I1, ?)`, the `!` argument shown as `?`.
    fn block_name(&self, pred: usize, key: &[u32]) -> String {
        let ps = &self.schema.predicates[pred];
        let shown: Vec<&str> = key
            .iter()
            .zip(ps.args)
            .enumerate()
            .map(|(i, (&c, &d))| {
                if Some(i) == ps.block {
                    "?"
                } else {
                    self.domains[d].name(c)
                }
            })
            .collect();
        format!("{}({})", ps.name, shown.join(", "))
    }

    /// Checks that every block of `!` predicate `pred`, closed world in the generated model,
    /// has its true value in the evidence (otherwise all its values would be false, which `!`
    /// forbids). Predicates with more than ten million blocks are not checked.
    pub fn check_closed_blocks(&self, pred: usize) -> Result<(), PrepareError> {
        let ps = &self.schema.predicates[pred];
        let Some(b) = ps.block else {
            return Ok(());
        };
        let sizes: Vec<usize> = ps.args.iter().map(|&d| self.domain_size(d)).collect();
        let mut key = vec![0u32; sizes.len()];
        let missing = crate::odometer::closed_block_without_value(&sizes, b, |args| {
            key.copy_from_slice(args);
            key[b] = u32::MAX;
            self.blocks[pred].contains_key(&key)
        });
        let Some(key) = missing else { return Ok(()) };
        Err(PrepareError::ClosedBlockWithoutValue(
            self.block_name(pred, &key),
            ps.name,
        ))
    }

    /// The evidence as a [`Database`] of `model` (the same `.mln` parsed at run time), for the
    /// interpreted engine: constants are matched by name, open-domain constants appended.
    pub fn to_database(&self, model: &Model) -> Result<Database, EvidenceError> {
        let mut db = Database::new(model);
        let mut maps: Vec<Vec<ConstantId>> = Vec::new();
        for (d, ds) in self.schema.domains.iter().enumerate() {
            let id = model.domain_id(ds.name).ok_or(EvidenceError::BadAtom)?;
            let dom = &mut db.domains[id.index()];
            maps.push(
                (0..self.domains[d].len() as u32)
                    .map(|i| dom.intern(self.domains[d].name(i)))
                    .collect(),
            );
        }
        let mut list: Vec<(GroundAtom, bool)> = Vec::new();
        for (p, ps) in self.schema.predicates.iter().enumerate() {
            let pid = model.predicate_id(ps.name).ok_or(EvidenceError::BadAtom)?;
            for (args, &v) in &self.facts[p] {
                let args = args
                    .iter()
                    .zip(ps.args)
                    .map(|(&a, &d)| maps[d][a as usize])
                    .collect();
                list.push((
                    GroundAtom {
                        predicate: pid,
                        args,
                    },
                    v,
                ));
            }
        }
        list.sort_by(|a, b| a.0.cmp(&b.0));
        for (atom, v) in list {
            db.add(model, atom, v)?;
        }
        Ok(db)
    }

    /// Evidence from a [`Database`] of `model` (e.g. a `.db` file read with
    /// [`mln_syntax::load_databases`]): constants matched by name. Fails on a constant that an
    /// enum domain does not have.
    pub fn from_database(
        schema: &'static Schema,
        model: &Model,
        db: &Database,
    ) -> Result<Self, EvidenceError> {
        let mut ev = EvidenceStore::new(schema);
        let mut pred_map = HashMap::new();
        for (p, ps) in schema.predicates.iter().enumerate() {
            if let Some(id) = model.predicate_id(ps.name) {
                pred_map.insert(id, p);
            }
        }
        let mut dom_of = Vec::new();
        for ds in schema.domains {
            dom_of.push(model.domain_id(ds.name).ok_or(EvidenceError::BadAtom)?);
        }
        // Domain constants the database declares come first, in its order.
        for (d, ds) in schema.domains.iter().enumerate() {
            let dom = db.domain(dom_of[d]);
            for name in dom.constants() {
                if ds.constants.is_some() {
                    if ev.domains[d].get(name).is_none() {
                        return Err(EvidenceError::BadAtom);
                    }
                } else {
                    ev.domains[d].intern(name);
                }
            }
        }
        for (atoms, value) in [(&db.true_atoms, true), (&db.false_atoms, false)] {
            for atom in atoms {
                let p = *pred_map
                    .get(&atom.predicate)
                    .ok_or(EvidenceError::BadAtom)?;
                let args: Vec<u32> = atom
                    .args
                    .iter()
                    .zip(schema.predicates[p].args)
                    .map(|(c, &d)| {
                        let name = db.domain(dom_of[d]).constant_name(*c);
                        ev.domains[d].get(name).ok_or(EvidenceError::BadAtom)
                    })
                    .collect::<Result<_, _>>()?;
                ev.set(p, &args, value)?;
            }
        }
        Ok(ev)
    }
}

/// The evidence maps' hasher (the runtime's one [`FxHasher`]).
pub use crate::hash::{FastHash, FxHasher};

/// Marks "no evidence": the atom is unknown.
pub const UNKNOWN: u8 = 2;

/// Why a generated model could not prepare inference for some evidence.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PrepareError {
    /// The evidence makes every value of a `!` block false.
    #[error("the evidence makes every value of a `{0}` block false, but one must be true")]
    EmptyBlock(&'static str),
    /// The evidence gives every value of a `!` block false (query predicate or not).
    #[error(
        "the evidence gives every value of `{0}` false, but `!` requires exactly one to be true: give its true value, or remove a false one"
    )]
    FalseBlock(String),
    /// A predicate has too many ground atoms to hold densely.
    #[error("predicate `{0}` has too many ground atoms for this evidence")]
    TooLarge(&'static str),
    /// A closed-world `!` predicate has a block that the evidence gives no true value.
    #[error(
        "the evidence gives `{0}` no true value, but `!` requires exactly one and `{1}` is closed world (not in `query`): give its value, or add `{1}` to `query`"
    )]
    ClosedBlockWithoutValue(String, &'static str),
}

/// Most ground atoms of one predicate that a generated model holds (dense, one byte each).
pub const MAX_DENSE_ATOMS: usize = 1 << 31;

/// The dense evidence array of a predicate: 1 true, 0 false, [`UNKNOWN`] unknown. `open`
/// (a query predicate) makes atoms not given unknown; otherwise they are false.
pub fn evidence_array(
    name: &'static str,
    facts: &HashMap<Vec<u32>, bool, FastHash>,
    dims: &[usize],
    open: bool,
) -> Result<Vec<u8>, PrepareError> {
    let mut n = 1usize;
    for d in dims {
        n = n
            .checked_mul(*d)
            .filter(|&n| n <= MAX_DENSE_ATOMS)
            .ok_or(PrepareError::TooLarge(name))?;
    }
    let mut a = vec![if open { UNKNOWN } else { 0 }; n];
    for (args, &v) in facts {
        if args.iter().zip(dims).all(|(&x, &d)| (x as usize) < d) {
            a[dense_index(args, dims)] = v as u8;
        }
    }
    Ok(a)
}

/// Settles the `!` blocks of a query predicate with `!` argument `b`: a block with a true atom
/// is fully known, a block with one possible value has it true; the others are returned as
/// runs of candidate atoms (dense indices), in dense order.
pub fn resolve_blocks(
    name: &'static str,
    ev: &mut [u8],
    dims: &[usize],
    b: usize,
) -> Result<Vec<Vec<u32>>, PrepareError> {
    let stride: usize = dims[b + 1..].iter().product();
    let nb = dims[b];
    let mut out = Vec::new();
    if nb == 0 {
        return Ok(out);
    }
    for base in 0..ev.len() {
        if (base / stride) % nb != 0 {
            continue;
        }
        let atoms = (0..nb).map(|j| base + j * stride);
        if atoms.clone().any(|i| ev[i] == 1) {
            for i in atoms {
                if ev[i] == UNKNOWN {
                    ev[i] = 0;
                }
            }
            continue;
        }
        let cand: Vec<u32> = atoms
            .filter(|&i| ev[i] == UNKNOWN)
            .map(|i| i as u32)
            .collect();
        match cand.len() {
            0 => return Err(PrepareError::EmptyBlock(name)),
            1 => ev[cand[0] as usize] = 1,
            _ => out.push(cand),
        }
    }
    Ok(out)
}
