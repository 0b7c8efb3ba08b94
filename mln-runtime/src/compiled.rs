//! Run-time support for the code that [`mln!`](crate::mln) generates: what is not specific to
//! one model lives here, once.
//!
//! The generated module of a model holds its types (domains, predicate structs), its weights as
//! constants and one specialised delta function per formula and predicate position. Everything
//! else it borrows from here and from the rest of the runtime: the evidence store
//! ([`EvidenceStore`]), the typed block distribution ([`Distribution`]), the join indexes
//! ([`Csr`]), the single-site and block draws ([`draw_logistic`], [`draw_block`]), and the
//! shared chain schedule ([`crate::run_chains`]) with its [`crate::Rng`].

use crate::rng::Rng;
use mln_syntax::{ConstantId, Database, EvidenceError, GroundAtom, Model};
use std::collections::HashMap;
use std::fmt;
use std::hash::{BuildHasherDefault, Hasher};

/// A typed ground atom of a generated model: `smoking::Friends(anna, bob)`.
///
/// Implemented by the generated predicate structs for their model's `Evidence` type `E`, so
/// that `ev.assert(..)` accepts exactly that model's atoms.
pub trait AtomOf<E> {
    /// Records the atom in `ev` with truth `value`.
    fn record(self, ev: &mut E, value: bool) -> Result<(), EvidenceError>;
}

/// A value of a domain of a generated model: an enum (closed domain) or a newtype over an
/// interned constant (open domain). Dense indices `0..size`.
pub trait DomainValue: Copy + 'static {
    /// The value with dense index `i`.
    fn from_index(i: usize) -> Self;
    /// The dense index.
    fn index(self) -> usize;
}

/// Constants of an enum domain as the model spells them.
pub trait EnumDomain: DomainValue + fmt::Display {
    /// Every value, in declaration order.
    const ALL: &'static [Self];
    /// The model's spelling of the constant.
    fn name(self) -> &'static str;
}

/// A `FromStr` failure: the text is not a constant of the domain.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{text}` is not a constant of domain `{domain}`")]
pub struct UnknownConstant {
    /// The domain's name in the model.
    pub domain: &'static str,
    /// The text that was looked up.
    pub text: String,
}

/// The marginal distribution of a `!` argument: one probability per value of its domain.
#[derive(Clone, Debug, PartialEq)]
pub struct Distribution<T> {
    probs: Vec<f64>,
    _t: std::marker::PhantomData<T>,
}

impl<T: DomainValue> Distribution<T> {
    /// A distribution from one probability per dense value index.
    pub fn from_probs(probs: Vec<f64>) -> Self {
        Distribution {
            probs,
            _t: std::marker::PhantomData,
        }
    }

    /// The probability of `value`.
    pub fn prob(&self, value: T) -> f64 {
        self.probs.get(value.index()).copied().unwrap_or(0.0)
    }

    /// The most probable value and its probability (the first on ties). Panics on an empty
    /// domain.
    pub fn argmax(&self) -> (T, f64) {
        let (i, p) =
            self.probs
                .iter()
                .copied()
                .enumerate()
                .fold(
                    (0, f64::NEG_INFINITY),
                    |b, (i, p)| if p > b.1 { (i, p) } else { b },
                );
        assert!(!self.probs.is_empty(), "argmax of an empty distribution");
        (T::from_index(i), p)
    }

    /// Every value with its probability, in domain order.
    pub fn iter(&self) -> impl Iterator<Item = (T, f64)> + '_ {
        self.probs
            .iter()
            .enumerate()
            .map(|(i, &p)| (T::from_index(i), p))
    }

    /// The probabilities by dense value index.
    pub fn probs(&self) -> &[f64] {
        &self.probs
    }
}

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

/// What the generated code tells the runtime about its model's names (metadata only; the
/// model's logic is compiled, not described here).
#[derive(Debug)]
pub struct Schema {
    /// Domains in the model's order.
    pub domains: &'static [DomainSchema],
    /// Predicates in the model's order.
    pub predicates: &'static [PredicateSchema],
}

/// A domain's name, and its constants if it is an enum.
#[derive(Debug)]
pub struct DomainSchema {
    /// Name in the model.
    pub name: &'static str,
    /// `Some` for an enum domain (constants fixed at compile time), `None` for an open one.
    pub constants: Option<&'static [&'static str]>,
}

/// A predicate's name, argument domains and `!` argument.
#[derive(Debug)]
pub struct PredicateSchema {
    /// Name in the model.
    pub name: &'static str,
    /// Domain index of each argument.
    pub args: &'static [usize],
    /// The `!` argument.
    pub block: Option<usize>,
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

    /// Checks that every block of `!` predicate `pred`, closed world in the generated model,
    /// has its true value in the evidence (otherwise all its values would be false, which `!`
    /// forbids). Predicates with more than ten million blocks are not checked.
    pub fn check_closed_blocks(&self, pred: usize) -> Result<(), PrepareError> {
        let ps = &self.schema.predicates[pred];
        let Some(b) = ps.block else {
            return Ok(());
        };
        let sizes: Vec<usize> = ps
            .args
            .iter()
            .enumerate()
            .map(|(i, &d)| if i == b { 1 } else { self.domain_size(d) })
            .collect();
        let total = sizes.iter().try_fold(1usize, |t, &n| t.checked_mul(n));
        if total.is_none_or(|t| t == 0 || t > 10_000_000) {
            return Ok(());
        }
        let mut key = vec![0u32; sizes.len()];
        loop {
            key[b] = u32::MAX;
            if !self.blocks[pred].contains_key(&key) {
                let shown: Vec<&str> = key
                    .iter()
                    .zip(ps.args)
                    .enumerate()
                    .map(|(i, (&c, &d))| if i == b { "?" } else { self.domains[d].name(c) })
                    .collect();
                return Err(PrepareError::ClosedBlockWithoutValue(
                    format!("{}({})", ps.name, shown.join(", ")),
                    ps.name,
                ));
            }
            key[b] = 0;
            // Next combination of the other arguments, last fastest.
            let mut pos = key.len();
            loop {
                if pos == 0 {
                    return Ok(());
                }
                pos -= 1;
                key[pos] += 1;
                if (key[pos] as usize) < sizes[pos] {
                    break;
                }
                key[pos] = 0;
            }
        }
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

/// FxHash-style hasher for small integer keys (evidence lookups while preparing a chain).
#[derive(Default, Clone, Copy, Debug)]
pub struct FxHasher(u64);

impl Hasher for FxHasher {
    #[inline]
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(b as u64);
        }
    }
    #[inline]
    fn write_u32(&mut self, i: u32) {
        self.write_u64(i as u64);
    }
    #[inline]
    fn write_usize(&mut self, i: usize) {
        self.write_u64(i as u64);
    }
    #[inline]
    fn write_u64(&mut self, i: u64) {
        self.0 = (self.0.rotate_left(5) ^ i).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    #[inline]
    fn finish(&self) -> u64 {
        self.0
    }
}

/// The hasher builder of the evidence maps.
pub type FastHash = BuildHasherDefault<FxHasher>;

/// A compressed sparse row table: for each key `0..n`, a run of `u32` items, each item being
/// `width` consecutive words. Used for the join indexes over evidence (true atoms of a
/// closed-world predicate by some of their arguments) and for the per-atom grounding caches.
#[derive(Clone, Debug, Default)]
pub struct Csr {
    /// `start[k]..start[k + 1]` is key `k`'s run, in items.
    pub start: Vec<u32>,
    /// The items, `width` words each.
    pub items: Vec<u32>,
    /// Words per item.
    pub width: usize,
}

impl Csr {
    /// Builds the table from `(key, item)` pairs (`item.len() == width`), keys `< n`; items of
    /// one key keep their order.
    pub fn build(n: usize, width: usize, pairs: &[(u32, Vec<u32>)]) -> Self {
        let mut count = vec![0u32; n + 1];
        for (k, _) in pairs {
            count[*k as usize + 1] += 1;
        }
        for i in 0..n {
            count[i + 1] += count[i];
        }
        let mut fill = count.clone();
        let mut items = vec![0u32; pairs.len() * width];
        for (k, item) in pairs {
            let at = fill[*k as usize] as usize * width;
            items[at..at + width].copy_from_slice(item);
            fill[*k as usize] += 1;
        }
        Csr {
            start: count,
            items,
            width,
        }
    }

    /// The words of key `k`'s items (`width` words per item).
    #[inline(always)]
    pub fn run(&self, k: usize) -> &[u32] {
        let (lo, hi) = (self.start[k] as usize, self.start[k + 1] as usize);
        &self.items[lo * self.width..hi * self.width]
    }
}

/// A [`Csr`] filled key by key, in key order (the per-atom grounding caches).
#[derive(Clone, Debug)]
pub struct CsrBuilder {
    csr: Csr,
    n: u32,
}

impl CsrBuilder {
    /// An empty table of items of `width` words (0 is allowed: items are then only counted).
    pub fn new(width: usize) -> Self {
        CsrBuilder {
            csr: Csr {
                start: vec![0],
                items: Vec::new(),
                width,
            },
            n: 0,
        }
    }
    /// Appends an item (`width` words) to the current key.
    #[inline]
    pub fn push(&mut self, item: &[u32]) {
        debug_assert_eq!(item.len(), self.csr.width);
        self.csr.items.extend_from_slice(item);
        self.n += 1;
    }
    /// Closes the current key.
    #[inline]
    pub fn end_key(&mut self) {
        self.csr.start.push(self.n);
    }
    /// The table.
    pub fn finish(self) -> Csr {
        self.csr
    }
}

impl Csr {
    /// Number of items of key `k`.
    #[inline(always)]
    pub fn count(&self, k: usize) -> usize {
        (self.start[k + 1] - self.start[k]) as usize
    }
}

/// Marks "no evidence": the atom is unknown.
pub const UNKNOWN: u8 = 2;

/// Resamples a single atom whose log-odds are `d` (energy with the atom true minus with it
/// false): the same draw as the interpreted [`crate::GibbsChain`].
#[inline(always)]
pub fn draw_logistic(rng: &mut Rng, d: f64) -> bool {
    rng.next_f64() * (1.0 + (-d).exp()) < 1.0
}

/// `P(true)` as a 64-bit threshold for [`draw_threshold`]: the precomputed form of
/// [`draw_logistic`] for log-odds known in advance.
pub fn threshold(d: f64) -> u64 {
    let p = 1.0 / (1.0 + (-d).exp());
    if p >= 1.0 {
        u64::MAX
    } else if p <= 0.0 || p.is_nan() {
        0
    } else {
        (p * 18_446_744_073_709_551_616.0) as u64
    }
}

/// True with the probability that `t` encodes (see [`threshold`]).
#[inline(always)]
pub fn draw_threshold(rng: &mut Rng, t: u64) -> bool {
    rng.next_u64() < t
}

/// `P(true)` as a 32-bit threshold for [`draw_threshold32`] (resolution 2^-32: half the table
/// memory of [`threshold`], which keeps the tables of large models in cache).
pub fn threshold32(d: f64) -> u32 {
    let p = 1.0 / (1.0 + (-d).exp());
    if p.is_nan() || p <= 0.0 {
        0
    } else {
        // Round to the nearest representable probability; 1 - 2^-32 stands for certainty.
        (p * 4_294_967_296.0).round().min(u32::MAX as f64) as u32
    }
}

/// True with the probability that `t` encodes (see [`threshold32`]): one 64-bit draw, whose
/// high half is compared.
#[inline(always)]
pub fn draw_threshold32(rng: &mut Rng, t: u32) -> bool {
    ((rng.next_u64() >> 32) as u32) < t
}

/// Picks one value of a block from per-value log-weights `energy` (`-inf` = infeasible);
/// returns `None` when no value is feasible. Same scheme as the interpreted block update.
pub fn draw_block(rng: &mut Rng, energy: &mut [f64]) -> Option<usize> {
    let max = energy.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if max == f64::NEG_INFINITY {
        return None;
    }
    let mut z = 0.0;
    for e in energy.iter_mut() {
        *e = (*e - max).exp();
        z += *e;
    }
    pick_weighted(rng, energy, z)
}

/// [`draw_block`] with memoised exponentials: `memo` holds, per value, the last energy seen
/// (as bits) and its `exp`, so a value whose energy did not change since the block's last update
/// takes no `exp`. Unnormalised `exp`s are used while the largest energy lies within
/// `[-600, 600]`; outside that range (or if `memo` is too short) this is [`draw_block`].
#[inline]
pub fn draw_block_memo(rng: &mut Rng, energy: &mut [f64], memo: &mut [[f64; 2]]) -> Option<usize> {
    let max = energy.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !(-600.0..=600.0).contains(&max) || memo.len() < energy.len() {
        return draw_block(rng, energy);
    }
    let mut z = 0.0;
    for (e, m) in energy.iter_mut().zip(memo.iter_mut()) {
        if e.to_bits() != m[0].to_bits() {
            m[0] = *e;
            m[1] = e.exp();
        }
        *e = m[1];
        z += *e;
    }
    pick_weighted(rng, energy, z)
}

/// Draws index `i` with probability `weights[i] / z` (`z` the sum of the weights); `None` if
/// every weight is 0.
#[inline]
fn pick_weighted(rng: &mut Rng, weights: &[f64], z: f64) -> Option<usize> {
    let mut u = rng.next_f64() * z;
    let mut pick = None;
    for (i, &p) in weights.iter().enumerate() {
        if p > 0.0 {
            pick = Some(i);
            if u < p {
                break;
            }
            u -= p;
        }
    }
    pick
}

/// Mixed-radix index of `args` with per-argument sizes `dims` (row-major).
#[inline(always)]
pub fn dense_index(args: &[u32], dims: &[usize]) -> usize {
    let mut i = 0usize;
    for (a, d) in args.iter().zip(dims) {
        i = i * d + *a as usize;
    }
    i
}

/// Total number of atoms of a predicate with argument sizes `dims`; panics past `limit`.
pub fn dense_size(name: &str, dims: &[usize], limit: usize) -> usize {
    let mut n = 1usize;
    for d in dims {
        n = n
            .checked_mul(*d)
            .filter(|&n| n <= limit)
            .unwrap_or_else(|| {
                panic!("predicate `{name}` has more than {limit} ground atoms for this evidence")
            });
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_terms_merge_and_group_by_effect() {
        let mut p = LinearPacker::default();
        // Slot 0: neighbour 7 twice (merged to effect 2), 3 and 9 with effect 1 (one group);
        // a term cancelled to zero is dropped. Slot 1: neighbour 4.
        p.push(0, 7, 1, 0.5);
        p.push(0, 9, 1, 0.5);
        p.push(0, 7, 1, 0.5);
        p.push(0, 3, 1, 0.5);
        p.push(1, 4, -2, -1.0);
        p.push(0, 5, 1, 0.5);
        p.push(0, 5, -1, -0.5);
        let (mut groups, mut entries) = (Vec::new(), Vec::new());
        let lr = p.pack::<3>(&mut groups, &mut entries);
        assert_eq!(lr, [0, 2, 3]);
        assert_eq!(entries, [3, 9, 7, 4]);
        let g: Vec<(u32, i32, f64)> = groups.iter().map(|g| (g.end, g.ie, g.we)).collect();
        assert_eq!(g, [(2, 1, 0.5), (3, 2, 1.0), (4, -2, -1.0)]);
        // The packer is empty again for the next atom.
        let lr = p.pack::<3>(&mut groups, &mut entries);
        assert_eq!(lr, [3, 3, 3]);
    }

    #[test]
    fn compact_table_holds_every_combination() {
        let mut p = LinearPacker::default();
        p.push(0, 1, 0, 0.7);
        p.push(0, 2, 0, 0.7);
        p.push(1, 0, 0, -1.3);
        let (mut groups, mut entries, mut table) = (Vec::new(), Vec::new(), vec![9u32]);
        let (lr, zero) = p.pack_table::<3>(0.25, &mut groups, &mut entries, &mut table);
        assert_eq!((lr, zero), ([0, 1, 2], 1));
        assert_eq!(table.len(), 1 + 3 * 2);
        // Every state of the neighbours: the table entry the update computes is the
        // threshold of the log-odds summed directly.
        for bits in 0..8u32 {
            let v = [0, bits & 1, (bits >> 1) & 1, bits >> 2];
            let (n0, n1) = (v[1] + v[2], v[3]);
            let idx = zero as i32 + groups[0].ie * n0 as i32 + groups[1].ie * n1 as i32;
            let d = 0.25 + 0.7 * n0 as f64 - 1.3 * n1 as f64;
            assert_eq!(table[idx as usize], threshold32(d));
        }
        // Too many combinations: no table, and the log-odds effects stay.
        let mut p = LinearPacker::default();
        for i in 1..14 {
            p.push(0, i, 0, i as f64);
        }
        let (_, zero) = p.pack_table::<2>(0.0, &mut groups, &mut entries, &mut table);
        assert_eq!(zero, u32::MAX);
    }

    #[test]
    fn pair_tables_are_stored_once() {
        let mut t = PairTables::default();
        let mut out = vec![Vec::new(), Vec::new()];
        for block in 0..2 {
            t.add(0, 5 + block, 10, 2, 3, 1, 2, 0.5);
            t.add(1, 1, 0, 2, 3, 0, 0, -1.0);
            t.add(1, 2, 2, 2, 3, 0, 0, 0.0);
            t.flush(3, &mut out);
        }
        // Equal tables share an offset; an all-zero table is left out.
        assert_eq!(out[0], [[5, 10, 0], [6, 10, 0]]);
        assert_eq!(out[1], [[1, 0, 6], [1, 0, 6]]);
        assert_eq!(t.pool.len(), 12);
        assert_eq!(t.pool[5], 0.5);
        assert_eq!(t.pool[6], -1.0);
    }

    #[test]
    fn block_memo_draws_like_block() {
        // Frequencies of the memoised draw (the memo reused across calls, values changing
        // between them) match the block's probabilities; -inf values are never drawn.
        let mut rng = Rng::new(5);
        let mut memo = vec![[0.0, 1.0]; 3];
        let mut hits = [[0u32; 3]; 2];
        for k in 0..40_000 {
            let e = if k % 2 == 0 {
                [0.0, 1.0, f64::NEG_INFINITY]
            } else {
                [2.0, 0.0, 0.5]
            };
            let mut s = e;
            let j = draw_block_memo(&mut rng, &mut s, &mut memo).unwrap();
            hits[k % 2][j] += 1;
        }
        let p1 = 1.0 / (1.0 + 1f64.exp());
        assert!((hits[0][0] as f64 / 20_000.0 - p1).abs() < 0.02);
        assert_eq!(hits[0][2], 0);
        let z = 2f64.exp() + 1.0 + 0.5f64.exp();
        assert!((hits[1][0] as f64 / 20_000.0 - 2f64.exp() / z).abs() < 0.02);
        // Out of the memo's range: the plain draw.
        let mut s = [1000.0, f64::NEG_INFINITY];
        assert_eq!(draw_block_memo(&mut rng, &mut s, &mut memo), Some(0));
        let mut s = [f64::NEG_INFINITY; 2];
        assert_eq!(draw_block_memo(&mut rng, &mut s, &mut memo), None);
    }

    #[test]
    fn csr_runs() {
        let c = Csr::build(3, 1, &[(2, vec![7]), (0, vec![1]), (2, vec![8])]);
        assert_eq!(c.run(0), &[1]);
        assert_eq!(c.run(1), &[] as &[u32]);
        assert_eq!(c.run(2), &[7, 8]);
    }

    #[test]
    fn thresholds() {
        assert_eq!(threshold(f64::INFINITY), u64::MAX);
        assert_eq!(threshold(f64::NEG_INFINITY), 0);
        let t = threshold(0.0);
        assert!((t as f64 / 2f64.powi(64) - 0.5).abs() < 1e-12);
    }
}

/// Why a generated model could not prepare inference for some evidence.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PrepareError {
    /// The evidence makes every value of a `!` block false.
    #[error("the evidence makes every value of a `{0}` block false, but one must be true")]
    EmptyBlock(&'static str),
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

/// The arguments of dense index `i` (inverse of [`dense_index`]).
#[inline]
pub fn decode<const A: usize>(mut i: usize, dims: &[usize; A]) -> [u32; A] {
    let mut out = [0u32; A];
    for k in (0..A).rev() {
        let d = dims[k].max(1);
        out[k] = (i % d) as u32;
        i /= d;
    }
    out
}

/// The join index of a closed-world predicate over its true atoms: keyed by the arguments at
/// `bound` positions (mixed radix, in position order), listing the other arguments.
pub fn build_index(ev: &[u8], dims: &[usize], bound: &[usize]) -> Csr {
    let arity = dims.len();
    let free: Vec<usize> = (0..arity).filter(|i| !bound.contains(i)).collect();
    let keys: usize = bound.iter().map(|&i| dims[i]).product();
    let mut pairs = Vec::new();
    let mut args = vec![0u32; arity];
    for (i, &v) in ev.iter().enumerate() {
        if v != 1 {
            continue;
        }
        let mut r = i;
        for k in (0..arity).rev() {
            args[k] = (r % dims[k]) as u32;
            r /= dims[k];
        }
        let mut key = 0usize;
        for &b in bound {
            key = key * dims[b] + args[b] as usize;
        }
        pairs.push((key as u32, free.iter().map(|&f| args[f]).collect()));
    }
    Csr::build(keys, free.len(), &pairs)
}

/// Largest set of unknown atoms tied by hard formulas that a generated sampler resamples
/// jointly (the interpreted engine's limit, [`crate::gibbs::MAX_HARD_CLUSTER`]).
pub const MAX_HARD_CLUSTER: usize = crate::gibbs::MAX_HARD_CLUSTER;

/// Groups unknown atoms `0..n` tied by hard groundings (`links`, pairs of atoms of one hard
/// grounding) into connected components; those of 2 to [`MAX_HARD_CLUSTER`] atoms with no block
/// atom (`in_block`) are returned as clusters, with a per-atom membership flag.
pub fn hard_clusters(
    n: usize,
    links: &[(u32, u32)],
    in_block: &[bool],
) -> (Vec<Vec<u32>>, Vec<bool>) {
    let mut parent: Vec<u32> = (0..n as u32).collect();
    fn find(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            p[x as usize] = p[p[x as usize] as usize];
            x = p[x as usize];
        }
        x
    }
    let mut tied = vec![false; n];
    for &(a, b) in links {
        tied[a as usize] = true;
        tied[b as usize] = true;
        let (x, y) = (find(&mut parent, a), find(&mut parent, b));
        if x != y {
            parent[x as usize] = y;
        }
    }
    let mut groups: std::collections::BTreeMap<u32, Vec<u32>> = Default::default();
    for a in 0..n as u32 {
        if tied[a as usize] {
            let r = find(&mut parent, a);
            groups.entry(r).or_default().push(a);
        }
    }
    let mut member = vec![false; n];
    let mut out = Vec::new();
    for (_, g) in groups {
        if g.len() >= 2 && g.len() <= MAX_HARD_CLUSTER && g.iter().all(|&a| !in_block[a as usize]) {
            for &a in &g {
                member[a as usize] = true;
            }
            out.push(g);
        }
    }
    (out, member)
}

/// Most table entries one atom may have in a [`Thresholds`] table; atoms with more use
/// [`draw_logistic`].
pub const MAX_THRESHOLDS_PER_ATOM: usize = 4096;

/// Most table entries in all (4 bytes each).
pub const MAX_THRESHOLDS: usize = 1 << 24;

/// Precomputed draws: a compiled model knows every log-odds an atom can have.
///
/// A *full* table serves an atom with generic groundings: its log-odds are
/// `base + sum_f w_f * n_f`, where `n_f`, the net count of formula `f`'s groundings made true by
/// the atom, lies in `-cnt_f..=cnt_f` (`cnt_f` = its cached dynamic groundings of `f`), and the
/// table holds [`threshold32`] of each combination. An atom whose groundings are all linear
/// gets a *compact* table over its neighbour groups instead ([`LinearPacker::pack_table`]).
/// Either way an update is one lookup against one random draw.
#[derive(Clone, Debug, Default)]
pub struct Thresholds<const K: usize> {
    /// The thresholds of every atom, atom after atom.
    pub table: Vec<u32>,
}

impl<const K: usize> Thresholds<K> {
    /// The strides of a full table for dynamic grounding counts `cnt`, or all zero when the
    /// table would exceed [`MAX_THRESHOLDS_PER_ATOM`].
    pub fn strides(cnt: &[u32; K]) -> [u32; K] {
        let mut stride = [0u32; K];
        let mut size = 1usize;
        for f in 0..K {
            stride[f] = size as u32;
            size = size.saturating_mul(2 * cnt[f] as usize + 1);
            if size > MAX_THRESHOLDS_PER_ATOM {
                return [0; K];
            }
        }
        stride
    }

    /// Appends the full table of an atom with constant log-odds `base`, dynamic grounding
    /// counts `cnt` and formula weights `w`; returns the entry of `n = 0`, or `u32::MAX` when
    /// the table would be too large (the atom then draws with [`draw_logistic`]).
    pub fn push_full(&mut self, base: f64, cnt: &[u32; K], w: &[f64; K]) -> u32 {
        let mut size = 1usize;
        for c in cnt {
            size = size.saturating_mul(2 * *c as usize + 1);
        }
        if size > MAX_THRESHOLDS_PER_ATOM || self.table.len() + size > MAX_THRESHOLDS {
            return u32::MAX;
        }
        let stride = Self::strides(cnt);
        let start = self.table.len();
        let mut zero = start;
        for f in 0..K {
            zero += cnt[f] as usize * stride[f] as usize;
        }
        for e in 0..size {
            let mut d = base;
            let mut r = e;
            for f in 0..K {
                let m = 2 * cnt[f] as usize + 1;
                let n = (r % m) as f64 - cnt[f] as f64;
                r /= m;
                d += w[f] * n;
            }
            self.table.push(threshold32(d));
        }
        zero as u32
    }
}

/// A run of an atom's *linear* neighbours that move its conditional by the same amount.
///
/// A cached grounding whose only other unknown atom is `u` contributes `a + b * u` to the net
/// count of its formula (`a`, `b` found by evaluating it with `u` false and true), so the
/// atom's log-odds are a constant plus a sum of neighbour bits times effects. Neighbours with
/// equal effects share a group: an update sums their bytes, then multiplies once.
#[derive(Clone, Copy, Debug, Default)]
pub struct LinearGroup {
    /// End of the group's neighbours in the entry list (it starts where the previous ends).
    pub end: u32,
    /// Effect of one true neighbour on the threshold-table index.
    pub ie: i32,
    /// Effect of one true neighbour on the log-odds.
    pub we: f64,
}

/// Collects one atom's linear terms while `__prepare` walks its groundings, then packs them
/// into [`LinearGroup`]s: terms on the same neighbour merged, neighbours grouped by effect.
#[derive(Clone, Debug, Default)]
pub struct LinearPacker {
    /// `(partner predicate slot, neighbour's dense index, index effect, log-odds effect)`.
    terms: Vec<(u32, u32, i64, f64)>,
}

impl LinearPacker {
    /// A term: neighbour `idx` of partner slot `qk` moves the table index by `ie` and the
    /// log-odds by `we` when true.
    #[inline]
    pub fn push(&mut self, qk: usize, idx: usize, ie: i64, we: f64) {
        self.terms.push((qk as u32, idx as u32, ie, we));
    }

    /// Appends the atom's groups and entries; returns, per partner slot, where its groups
    /// start in `groups`, and where they end (`NQ1` = slots + 1). Index effects are bounded
    /// by the atom's table size ([`MAX_THRESHOLDS_PER_ATOM`]), so they fit an `i32`.
    pub fn pack<const NQ1: usize>(
        &mut self,
        groups: &mut Vec<LinearGroup>,
        entries: &mut Vec<u32>,
    ) -> [u32; NQ1] {
        self.terms.sort_unstable_by_key(|t| (t.0, t.1));
        let mut merged: Vec<(u32, u32, i64, f64)> = Vec::with_capacity(self.terms.len());
        for &t in &self.terms {
            match merged.last_mut() {
                Some(m) if m.0 == t.0 && m.1 == t.1 => {
                    m.2 += t.2;
                    m.3 += t.3;
                }
                _ => merged.push(t),
            }
        }
        self.terms.clear();
        merged.retain(|t| t.2 != 0 || t.3 != 0.0);
        // Equal effects next to each other, neighbours in memory order within a group.
        merged.sort_unstable_by_key(|t| (t.0, t.2, t.3.to_bits(), t.1));
        let mut lr = [0u32; NQ1];
        let mut slot = 0usize;
        lr[0] = groups.len() as u32;
        for (k, t) in merged.iter().enumerate() {
            while slot < t.0 as usize {
                slot += 1;
                lr[slot] = groups.len() as u32;
            }
            entries.push(t.1);
            let last = merged.get(k + 1);
            if last.is_none_or(|n| (n.0, n.2, n.3.to_bits()) != (t.0, t.2, t.3.to_bits())) {
                groups.push(LinearGroup {
                    end: entries.len() as u32,
                    ie: i32::try_from(t.2).expect("threshold index effects fit in i32"),
                    we: t.3,
                });
            }
        }
        while slot + 1 < NQ1 {
            slot += 1;
            lr[slot] = groups.len() as u32;
        }
        lr
    }
}

impl LinearPacker {
    /// Like [`LinearPacker::pack`] for an atom whose groundings are all linear, with
    /// constant log-odds `base`: neighbours grouped by log-odds effect, and a compact table
    /// appended to `table` with one entry per combination of true neighbours per group (the
    /// groups' `ie` become its strides). Returns the group ranges and the table start, or
    /// `u32::MAX` when the table would be too large (then the draw uses the `we` sums).
    pub fn pack_table<const NQ1: usize>(
        &mut self,
        base: f64,
        groups: &mut Vec<LinearGroup>,
        entries: &mut Vec<u32>,
        table: &mut Vec<u32>,
    ) -> ([u32; NQ1], u32) {
        for t in &mut self.terms {
            t.2 = 0;
        }
        let first = groups.len();
        let first_entry = entries.len() as u32;
        let lr = self.pack::<NQ1>(groups, entries);
        let mut size = 1usize;
        let mut start = first_entry;
        for g in &groups[first..] {
            size = size.saturating_mul((g.end - start) as usize + 1);
            start = g.end;
        }
        if size > MAX_THRESHOLDS_PER_ATOM || table.len() + size > MAX_THRESHOLDS {
            return (lr, u32::MAX);
        }
        let mut stride = 1usize;
        let mut radix = Vec::with_capacity(groups.len() - first);
        let mut start = first_entry;
        for g in &mut groups[first..] {
            g.ie = stride as i32;
            let m = (g.end - start) as usize + 1;
            radix.push((m, g.we));
            stride *= m;
            start = g.end;
        }
        let zero = table.len() as u32;
        for e in 0..size {
            let mut d = base;
            let mut r = e;
            for &(m, we) in &radix {
                d += we * (r % m) as f64;
                r /= m;
            }
            table.push(threshold32(d));
        }
        (lr, zero)
    }
}

/// Pairwise energy tables between `!` blocks, shared when equal.
///
/// For a block atom whose grounding's only other unknown atom lies in another block `d`, the
/// contribution depends only on which value of `d` is true: a table `rows(d) x cols(own)` of
/// log-odds, added column-wise in one pass per neighbour block. Blocks with the same evidence
/// pattern get equal tables, stored once in `pool`.
#[derive(Clone, Debug, Default)]
pub struct PairTables {
    /// The tables, row-major (`row` = the neighbour block's true value).
    pub pool: Vec<f64>,
    index: HashMap<Vec<u64>, u32>,
    /// The current block's tables being filled: `(slot, neighbour block) -> (neighbour's
    /// first unknown atom, rows, table)`.
    pending: std::collections::BTreeMap<(u32, u32), (u32, u32, Vec<f64>)>,
}

impl PairTables {
    /// Adds `w` at (`row`, `col`) of the current block's table with neighbour block `d` of
    /// partner slot `qk` (`d` starts at unknown atom `s0`, has `rows` values; the current
    /// block has `cols`).
    #[allow(clippy::too_many_arguments)]
    pub fn add(
        &mut self,
        qk: usize,
        d: u32,
        s0: u32,
        rows: u32,
        cols: u32,
        row: u32,
        col: u32,
        w: f64,
    ) {
        let e = self
            .pending
            .entry((qk as u32, d))
            .or_insert_with(|| (s0, rows, vec![0.0; (rows * cols) as usize]));
        e.2[(row * cols + col) as usize] += w;
    }

    /// Closes the current block: appends `(neighbour block, its first unknown atom, table
    /// offset)` to `out[slot]`, in neighbour order.
    pub fn flush(&mut self, cols: u32, out: &mut [Vec<[u32; 3]>]) {
        for ((qk, d), (s0, rows, t)) in std::mem::take(&mut self.pending) {
            if t.iter().all(|&x| x == 0.0) {
                continue;
            }
            let mut key: Vec<u64> = vec![rows as u64, cols as u64];
            key.extend(t.iter().map(|x| x.to_bits()));
            let pool = &mut self.pool;
            let tid = *self.index.entry(key).or_insert_with(|| {
                let at = pool.len() as u32;
                pool.extend_from_slice(&t);
                at
            });
            out[qk as usize].push([d, s0, tid]);
        }
    }
}
