//! A world over a network's atoms with incremental counts: the one evaluator every sampler
//! and search uses.
//!
//! Per clause it keeps the number of true literals, per factor the number of false clauses, so
//! that flipping an atom costs one pass over its occurrence list and evaluating a flip costs the
//! same, with no allocation.

use crate::network::{AtomId, GroundNetwork, NO_BLOCK};

/// A complete assignment to a network's atoms, with incremental clause and factor counts.
#[derive(Clone, Debug)]
pub struct State<'n> {
    pub(crate) net: &'n GroundNetwork,
    pub(crate) value: Vec<bool>,
    pub(crate) true_count: Vec<u32>,
    pub(crate) unsat: Vec<u32>,
    pub(crate) block_true: Vec<u32>,
}

impl<'n> State<'n> {
    /// The state `values` (one per atom; every block must have exactly one true atom).
    pub fn new(net: &'n GroundNetwork, values: Vec<bool>) -> Self {
        assert_eq!(values.len(), net.n_atoms());
        debug_assert!(net.blocks_valid(&values));
        let mut true_count = vec![0u32; net.n_clauses()];
        for (c, tc) in true_count.iter_mut().enumerate() {
            *tc = net
                .clause(c)
                .iter()
                .filter(|l| l.eval(values[l.atom() as usize]))
                .count() as u32;
        }
        let mut unsat = vec![0u32; net.n_factors()];
        for (f, u) in unsat.iter_mut().enumerate() {
            *u = net
                .factor_clauses(f)
                .filter(|&c| true_count[c] == 0)
                .count() as u32;
        }
        let block_true = (0..net.n_blocks())
            .map(|b| {
                *net.block(b)
                    .iter()
                    .find(|&&a| values[a as usize])
                    .unwrap_or(&net.block(b)[0])
            })
            .collect();
        State {
            net,
            value: values,
            true_count,
            unsat,
            block_true,
        }
    }

    /// The atoms' values.
    pub fn values(&self) -> &[bool] {
        &self.value
    }

    /// The network.
    pub fn network(&self) -> &'n GroundNetwork {
        self.net
    }

    /// Whether factor `f` is satisfied now.
    #[inline]
    pub fn factor_satisfied(&self, f: usize) -> bool {
        self.unsat[f] == 0
    }

    /// Flips atom `a`, updating the counts (blocks are the caller's business).
    #[inline(always)]
    pub fn flip(&mut self, a: AtomId) {
        self.flip_with(a, |_, _| {});
    }

    /// Flips atom `a`; `changed(f, now_satisfied)` is called for each factor whose
    /// satisfaction changes.
    #[inline(always)]
    pub fn flip_with(&mut self, a: AtomId, mut changed: impl FnMut(u32, bool)) {
        let v = !self.value[a as usize];
        self.value[a as usize] = v;
        let tc = &mut self.true_count;
        let unsat = &mut self.unsat;
        for o in self.net.occurrences(a) {
            let c = o.clause();
            let f = o.factor as usize;
            if v == o.positive() {
                tc[c] += 1;
                if tc[c] == 1 {
                    unsat[f] -= 1;
                    if unsat[f] == 0 {
                        changed(o.factor, true);
                    }
                }
            } else {
                tc[c] -= 1;
                if tc[c] == 0 {
                    unsat[f] += 1;
                    if unsat[f] == 1 {
                        changed(o.factor, false);
                    }
                }
            }
        }
    }

    /// Calls `visit(f, satisfied_if_a_true, satisfied_if_a_false)` for every factor in which
    /// atom `a` occurs, all other atoms as they are now.
    #[inline(always)]
    pub fn visit(&self, a: AtomId, mut visit: impl FnMut(u32, bool, bool)) {
        let occs = self.net.occurrences(a);
        let va = self.value[a as usize];
        let mut i = 0;
        while i < occs.len() {
            let f = occs[i].factor;
            let mut in_unsat = 0u32;
            let mut sat_t = true;
            let mut sat_f = true;
            while i < occs.len() && occs[i].factor == f {
                let o = occs[i];
                let tc = self.true_count[o.clause()];
                let pos = o.positive();
                let lit_now = (va == pos) as u32;
                in_unsat += (tc == 0) as u32;
                if tc == lit_now {
                    // Only `a` can make this clause true.
                    if pos {
                        sat_f = false;
                    } else {
                        sat_t = false;
                    }
                }
                i += 1;
            }
            if self.unsat[f as usize] == in_unsat {
                visit(f, sat_t, sat_f);
            } else {
                visit(f, false, false);
            }
        }
    }

    /// `(E(a true) - E(a false), hard violated if true, hard violated if false)` where `E` is
    /// the soft log-weight, all other atoms as they are now.
    #[inline(always)]
    pub fn delta(&self, a: AtomId) -> (f64, bool, bool) {
        let mut d = self.net.bias[a as usize];
        let mut hard_t = false;
        let mut hard_f = false;
        let w = &self.net.weight;
        self.visit(a, |f, st, sf| {
            if st != sf {
                let wf = w[f as usize];
                if wf == f64::INFINITY {
                    if st {
                        hard_f = true;
                    } else {
                        hard_t = true;
                    }
                } else if st {
                    d += wf;
                } else {
                    d -= wf;
                }
            } else if !st && w[f as usize] == f64::INFINITY {
                hard_t = true;
                hard_f = true;
            }
        });
        (d, hard_t, hard_f)
    }

    /// The true atom of block `b`.
    #[inline]
    pub fn block_true(&self, b: usize) -> AtomId {
        self.block_true[b]
    }

    /// Makes `on` the true atom of its block (flipping the previous one off).
    #[inline]
    pub fn set_block(&mut self, b: usize, on: AtomId) {
        let off = self.block_true[b];
        if off != on {
            self.flip(off);
            self.flip(on);
            self.block_true[b] = on;
        }
    }

    /// Whether atom `a` is in a block.
    #[inline]
    pub fn in_block(&self, a: AtomId) -> bool {
        self.net.block_of[a as usize] != NO_BLOCK
    }
}

/// A random state: free atoms fair coins, one uniform atom per block.
pub fn random_values(net: &GroundNetwork, rng: &mut crate::rng::Rng) -> Vec<bool> {
    let mut v = vec![false; net.n_atoms()];
    for &a in net.free_atoms() {
        v[a as usize] = rng.next_u64() >> 63 == 1;
    }
    for b in 0..net.n_blocks() {
        let atoms = net.block(b);
        v[atoms[rng.below(atoms.len() as u32) as usize] as usize] = true;
    }
    v
}
