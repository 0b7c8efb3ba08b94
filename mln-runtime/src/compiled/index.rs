//! Dense atom indices and the join indexes over evidence (`Csr`).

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csr_runs() {
        let c = Csr::build(3, 1, &[(2, vec![7]), (0, vec![1]), (2, vec![8])]);
        assert_eq!(c.run(0), &[1]);
        assert_eq!(c.run(1), &[] as &[u32]);
        assert_eq!(c.run(2), &[7, 8]);
    }
}
