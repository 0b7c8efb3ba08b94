//! The precomputed tables of a generated sampler: threshold tables, linear neighbour groups
//! and pairwise energy tables between blocks.

use super::threshold32;
use std::collections::HashMap;

/// Most table entries one atom may have in a [`Thresholds`] table; atoms with more use
/// [`draw_logistic`](super::draw_logistic).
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
    /// the table would be too large (the atom then draws with [`draw_logistic`](super::draw_logistic)).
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
    /// The compact tables appended so far, by content: equal tables are stored once (atoms
    /// with the same evidence pattern have equal conditionals), which keeps the table of a
    /// large graph in the first-level cache.
    tables: HashMap<Vec<u32>, u32>,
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
        let own: Vec<u32> = (0..size)
            .map(|e| {
                let mut d = base;
                let mut r = e;
                for &(m, we) in &radix {
                    d += we * (r % m) as f64;
                    r /= m;
                }
                threshold32(d)
            })
            .collect();
        if let Some(&zero) = self.tables.get(&own) {
            return (lr, zero);
        }
        let zero = table.len() as u32;
        table.extend_from_slice(&own);
        self.tables.insert(own, zero);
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
    /// A fingerprint of each table's shape and bits -> the tables `(offset, rows, cols)` with
    /// it (compared in full before one is shared).
    index: HashMap<u64, Vec<(u32, u32, u32)>>,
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
            // Hashing the whole table with the map's hasher cost more than the rest of a
            // small scene's preparation: a sum of the entries' bits, each rotated by its
            // position (independent additions), mixed once; equal keys are compared in full.
            let sum = t.iter().enumerate().fold(0u64, |h, (i, x)| {
                h.wrapping_add(x.to_bits().rotate_left(i as u32 % 64) ^ i as u64)
            });
            let key =
                (sum ^ ((rows as u64) << 32 | cols as u64)).wrapping_mul(0x9e37_79b9_7f4a_7c15);
            let same = self.index.entry(key).or_default();
            let pool = &mut self.pool;
            let found = same.iter().find(|&&(at, r, c)| {
                (r, c) == (rows, cols)
                    && pool[at as usize..at as usize + t.len()]
                        .iter()
                        .zip(&t)
                        .all(|(a, b)| a.to_bits() == b.to_bits())
            });
            let tid = match found {
                Some(&(at, _, _)) => at,
                None => {
                    let at = pool.len() as u32;
                    pool.extend_from_slice(&t);
                    same.push((at, rows, cols));
                    at
                }
            };
            out[qk as usize].push([d, s0, tid]);
        }
    }
}

/// The largest absolute energy a block update in product form may meet: the products of
/// `exp` factors then stay within `f32`'s normal range (`e^±87`), whatever their order.
pub const PRODUCT_RANGE: f64 = 80.0;

/// The most values a block in product form may have (its weights sit in a buffer of this
/// many `f32` on the stack). With [`PRODUCT_RANGE`] it bounds the total `draw_product` sums
/// in `f32`: 64 e^80 is about 3.6e36, below `f32::MAX` (3.4e38); raising either must keep it
/// so (tested), or the total would overflow to infinity and every draw pick the last value.
pub const MAX_PRODUCT_VALUES: usize = 64;

/// One pair-table partner of a `!` predicate for [`BlockProducts::new`]: each block's range of
/// its pairs, the pairs (neighbour block, its first atom, table offset), and the partner's
/// blocks (first record, length).
pub type PairPartner<'a> = (&'a [u32], &'a [[u32; 3]], &'a [(u32, u32)]);

/// The product form of a `!` predicate's block updates: `exp` of the constant energies and of
/// the pair tables, so that an update multiplies one row of factors per neighbour block and
/// draws against their sum, with no `exp` at all (instead of adding energies and taking an
/// `exp` of each value whose energy changed).
///
/// Only blocks whose energies are their constants and pair tables alone take it (no log-odds
/// group, no generic grounding, no hard flag other than a value's constant of -inf, which
/// is a factor of 0), and only where the largest energy they can reach, `max |constant| +
/// sum over neighbours of max |table entry|`, lies within [`PRODUCT_RANGE`], and with at most [`MAX_PRODUCT_VALUES`] values; the others keep the
/// additive form. The factors are `f32` (half the multiplications of `f64` per vector, half
/// the table memory): each weight carries a relative rounding error of about `1e-7` per
/// factor, far below what any number of samples can resolve; the draw itself is in `f64`.
#[derive(Clone, Debug, Default)]
pub struct BlockProducts {
    /// `exp` of each block's constant energies, by chunks of four values from `boff[b]` (the
    /// last chunk padded with weight 0: never drawn).
    pub base: Vec<[f32; 4]>,
    /// Each block's first chunk in `base`.
    pub boff: Vec<u32>,
    /// `exp` of the pair tables, each row padded to whole chunks (with factor 1).
    pub pt: Vec<[f32; 4]>,
    /// Per pair-table partner, beside each of its pairs: the pair's table's first chunk in `pt`.
    pub poff: Vec<Vec<u32>>,
    /// Per block: 1 if its update takes the product form.
    pub ok: Vec<u8>,
}

/// `xs` as chunks of four, the last padded with `pad`.
fn chunks4(xs: &[f64], pad: f32, out: &mut Vec<[f32; 4]>) {
    for c in xs.chunks(4) {
        let mut v = [pad; 4];
        for (v, &x) in v.iter_mut().zip(c) {
            *v = x.exp() as f32;
        }
        out.push(v);
    }
}

impl BlockProducts {
    /// The product form of a `!` predicate's blocks: `blk` (each block's first record and
    /// length), the records' constant energies `lbase`, per block whether it has log-odds
    /// groups (`lany`) or generic groundings (`bgen`); per pair-table partner, each block's
    /// range of its pairs, the pairs (neighbour block, its first atom, table offset in `pt`)
    /// and the partner's blocks (whose lengths are the tables' rows).
    pub fn new(
        blk: &[(u32, u32)],
        lbase: &[f64],
        lany: &[u8],
        bgen: &[u8],
        pairs: &[PairPartner<'_>],
        pt: &[f64],
    ) -> Self {
        let mut x = BlockProducts {
            poff: pairs.iter().map(|p| vec![0; p.1.len()]).collect(),
            ..Default::default()
        };
        // Each table (shared: by offset and shape) padded once: its first chunk and its
        // largest |entry|.
        let mut tables: HashMap<(u32, u32, u32), (u32, f64)> = HashMap::new();
        for (b, &(s0, l)) in blk.iter().enumerate() {
            let (s0, l) = (s0 as usize, l as usize);
            x.boff.push(x.base.len() as u32);
            chunks4(&lbase[s0..s0 + l], 0.0, &mut x.base);
            let plain = lany.get(b) == Some(&0) && bgen.get(b) == Some(&0);
            let mut bound = 0.0f64;
            for &e in &lbase[s0..s0 + l] {
                if e.is_nan() || e == f64::INFINITY {
                    bound = f64::INFINITY;
                } else if e.is_finite() {
                    bound = bound.max(e.abs());
                }
            }
            for (qk, &(pr, prs, rows)) in pairs.iter().enumerate() {
                let range = pr[b] as usize..pr[b + 1] as usize;
                for (p, off) in prs[range.clone()].iter().zip(&mut x.poff[qk][range]) {
                    let r = rows[p[0] as usize].1;
                    let (at, m) = *tables.entry((p[2], r, l as u32)).or_insert_with(|| {
                        let t = &pt[p[2] as usize..p[2] as usize + r as usize * l];
                        let at = x.pt.len() as u32;
                        for row in t.chunks(l.max(1)) {
                            chunks4(row, 1.0, &mut x.pt);
                        }
                        let m = t.iter().fold(0.0f64, |m, &e| {
                            if e.is_finite() {
                                m.max(e.abs())
                            } else {
                                f64::INFINITY
                            }
                        });
                        (at, m)
                    });
                    *off = at;
                    bound += m;
                }
            }
            let fits = plain && l <= MAX_PRODUCT_VALUES && bound <= PRODUCT_RANGE;
            x.ok.push(fits as u8);
        }
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_largest_product_total_stays_finite_in_f32() {
        // Every weight of a block in product form is at most e^PRODUCT_RANGE.
        let total = MAX_PRODUCT_VALUES as f64 * PRODUCT_RANGE.exp();
        assert!(total < f32::MAX as f64, "{total:e}");
    }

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
    fn equal_compact_tables_are_stored_once() {
        let mut p = LinearPacker::default();
        let (mut groups, mut entries, mut table) = (Vec::new(), Vec::new(), Vec::new());
        let mut zeros = Vec::new();
        // Atoms 0 and 2 have equal conditionals (two neighbours of effect 0.7 and base 0.1,
        // whoever the neighbours are); atom 1 another base.
        for (base, nb) in [(0.1, [3, 4]), (0.2, [3, 4]), (0.1, [8, 9])] {
            for n in nb {
                p.push(0, n, 0, 0.7);
            }
            zeros.push(
                p.pack_table::<2>(base, &mut groups, &mut entries, &mut table)
                    .1,
            );
        }
        assert_eq!(zeros, [0, 3, 0]);
        assert_eq!(table.len(), 6);
        assert_eq!(table[4], threshold32(0.2 + 0.7));
        // The neighbours stay each atom's own.
        assert_eq!(entries, [3, 4, 3, 4, 8, 9]);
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
        // The same six entries as the second table, in another shape (3 x 2): a table of its
        // own; one entry apart: another.
        let mut again = Vec::new();
        t.add(0, 1, 0, 3, 2, 0, 0, -1.0);
        t.flush(2, std::slice::from_mut(&mut again));
        t.add(0, 1, 0, 2, 3, 0, 0, -1.0);
        t.add(0, 1, 0, 2, 3, 1, 1, 1e-300);
        t.flush(3, std::slice::from_mut(&mut again));
        t.add(0, 1, 0, 2, 3, 0, 0, -1.0);
        t.flush(3, std::slice::from_mut(&mut again));
        assert_eq!(again, [[1, 0, 12], [1, 0, 18], [1, 0, 6]]);
        assert_eq!(t.pool.len(), 24);
    }

    #[test]
    fn blocks_take_the_product_form_within_its_range() {
        // Four blocks of two values, each with one neighbour block (of block 0, two rows).
        let blk = [(0, 2), (2, 2), (4, 2), (6, 2)];
        let lbase = [0.5, -1.0, f64::NEG_INFINITY, 2.0, 1.0, 0.0, 3.0, -3.0];
        // Block 1 has a log-odds group; block 3's table reaches 78 + 3 > 80.
        let lany = [0, 1, 0, 0];
        let bgen = [0, 0, 0, 0];
        let pt = [1.0, -2.0, 0.0, 0.5, 78.0, 0.0, 0.0, 0.0];
        let pr = [0, 1, 2, 3, 4];
        let pairs = [[0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 4]];
        let p = BlockProducts::new(&blk, &lbase, &lany, &bgen, &[(&pr, &pairs, &blk)], &pt);
        assert_eq!(p.ok, [1, 0, 1, 0]);
        // Each block's two values, padded with weight 0; the table's rows with factor 1.
        assert_eq!(p.boff, [0, 1, 2, 3]);
        assert_eq!(p.base[1], [0.0, (2.0f64).exp() as f32, 0.0, 0.0]);
        assert_eq!(
            p.base[0],
            [0.5f64.exp() as f32, (-1f64).exp() as f32, 0.0, 0.0]
        );
        assert_eq!(p.pt[0], [1f64.exp() as f32, (-2f64).exp() as f32, 1.0, 1.0]);
        assert_eq!(p.poff[0], [0, 0, 0, 2]);
        // Generic groundings, or a table entry that is not finite, keep the additive form.
        let p = BlockProducts::new(
            &blk,
            &lbase,
            &[0; 4],
            &[0, 0, 1, 0],
            &[(&pr, &pairs, &blk)],
            &pt,
        );
        assert_eq!(p.ok, [1, 1, 0, 0]);
        let mut inf = pt;
        inf[3] = f64::NEG_INFINITY;
        let p = BlockProducts::new(&blk, &lbase, &[0; 4], &[0; 4], &[(&pr, &pairs, &blk)], &inf);
        assert_eq!(p.ok, [0, 0, 0, 0]);
        // A block of more values than the buffer holds keeps the additive form.
        let big: Vec<f64> = vec![0.0; MAX_PRODUCT_VALUES + 1];
        let one = [(0, big.len() as u32)];
        let p = BlockProducts::new(&one, &big, &[0], &[0], &[], &[]);
        assert_eq!(p.ok, [0]);
        let fits = [(0, MAX_PRODUCT_VALUES as u32)];
        let p = BlockProducts::new(&fits, &big, &[0], &[0], &[], &[]);
        assert_eq!(p.ok, [1]);
    }
}
