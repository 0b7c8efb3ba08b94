//! Local search over a [`State`]: the engine under MaxWalkSAT and SampleSAT.
//!
//! Each factor has a cost paid while it is violated (0: inactive); each atom may have a cost
//! paid while it disagrees with its bias sign (MaxWalkSAT's unit clauses), and may be frozen
//! (MC-SAT's selected unit clauses). Violated items (factors, and atoms as `n_factors + atom`)
//! are kept in an indexed set so that WalkSAT picks one in O(1). Moves keep blocks valid: a
//! block atom changes only by a swap with its block's true atom.

use crate::network::{AtomId, NO_BLOCK};
use crate::rng::Rng;
use crate::state::State;

/// A move: flip a free atom, or move a block's truth from `off` to `on`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Move {
    Flip(AtomId),
    Swap { off: AtomId, on: AtomId },
}

const NOT_IN_SET: u32 = u32::MAX;

pub(crate) struct Search<'n> {
    pub st: State<'n>,
    pub cost: Vec<f64>,
    pub atom_cost: Vec<f64>,
    pub frozen: Vec<bool>,
    violated: Vec<u32>,
    pos: Vec<u32>,
    pub total: f64,
    moves: Vec<Move>,
}

impl<'n> Search<'n> {
    /// A search from `st` with every cost 0 (call [`Search::reset`] after setting costs).
    pub fn new(st: State<'n>) -> Self {
        let nf = st.net.n_factors();
        let na = st.net.n_atoms();
        Search {
            st,
            cost: vec![0.0; nf],
            atom_cost: vec![0.0; na],
            frozen: vec![false; na],
            violated: Vec::new(),
            pos: vec![NOT_IN_SET; nf + na],
            total: 0.0,
            moves: Vec::new(),
        }
    }

    /// Recomputes the violated set and the total cost from scratch.
    pub fn reset(&mut self) {
        for &i in &self.violated {
            self.pos[i as usize] = NOT_IN_SET;
        }
        self.violated.clear();
        self.total = 0.0;
        let nf = self.cost.len();
        for f in 0..nf {
            if self.cost[f] > 0.0 && self.st.unsat[f] > 0 {
                self.insert(f as u32);
                self.total += self.cost[f];
            }
        }
        for a in 0..self.atom_cost.len() {
            if self.atom_cost[a] > 0.0 && self.atom_violated(a as AtomId) {
                self.insert((nf + a) as u32);
                self.total += self.atom_cost[a];
            }
        }
    }

    /// Number of violated items.
    pub fn n_violated(&self) -> usize {
        self.violated.len()
    }

    #[inline]
    fn atom_violated(&self, a: AtomId) -> bool {
        self.st.value[a as usize] != (self.st.net.bias[a as usize] > 0.0)
    }

    #[inline]
    fn insert(&mut self, i: u32) {
        self.pos[i as usize] = self.violated.len() as u32;
        self.violated.push(i);
    }

    #[inline]
    fn remove(&mut self, i: u32) {
        let p = self.pos[i as usize] as usize;
        let last = *self.violated.last().unwrap();
        self.violated[p] = last;
        self.pos[last as usize] = p as u32;
        self.violated.pop();
        self.pos[i as usize] = NOT_IN_SET;
    }

    /// Flips `a`, keeping the violated set and total.
    #[inline]
    pub fn flip(&mut self, a: AtomId) {
        let nf = self.cost.len();
        // Split borrows: the callback updates the violated set while the state flips.
        let Search {
            st,
            cost,
            violated,
            pos,
            total,
            ..
        } = self;
        st.flip_with(a, |f, now_sat| {
            let c = cost[f as usize];
            if c > 0.0 {
                if now_sat {
                    let p = pos[f as usize] as usize;
                    let last = *violated.last().unwrap();
                    violated[p] = last;
                    pos[last as usize] = p as u32;
                    violated.pop();
                    pos[f as usize] = NOT_IN_SET;
                    *total -= c;
                } else {
                    pos[f as usize] = violated.len() as u32;
                    violated.push(f);
                    *total += c;
                }
            }
        });
        let ac = self.atom_cost[a as usize];
        if ac > 0.0 {
            let item = (nf + a as usize) as u32;
            if self.atom_violated(a) {
                self.insert(item);
                self.total += ac;
            } else {
                self.remove(item);
                self.total -= ac;
            }
        }
    }

    /// Applies a move.
    #[inline]
    pub fn apply(&mut self, m: Move) {
        match m {
            Move::Flip(a) => self.flip(a),
            Move::Swap { off, on } => {
                self.flip(off);
                self.flip(on);
                let b = self.st.net.block_of[on as usize] as usize;
                self.st.block_true[b] = on;
            }
        }
    }

    /// The change of total cost if `a` were flipped.
    #[inline]
    pub fn flip_delta(&self, a: AtomId) -> f64 {
        let va = self.st.value[a as usize];
        let cost = &self.cost;
        let mut d = 0.0;
        self.st.visit(a, |f, st, sf| {
            let c = cost[f as usize];
            if c > 0.0 {
                let (now, after) = if va { (st, sf) } else { (sf, st) };
                if now != after {
                    d += if now { c } else { -c };
                }
            }
        });
        let ac = self.atom_cost[a as usize];
        if ac > 0.0 {
            d += if self.atom_violated(a) { -ac } else { ac };
        }
        d
    }

    /// The change of total cost if `m` were applied.
    pub fn move_delta(&mut self, m: Move) -> f64 {
        match m {
            Move::Flip(a) => self.flip_delta(a),
            Move::Swap { off, on } => {
                let d1 = self.flip_delta(off);
                self.flip(off);
                let d2 = self.flip_delta(on);
                self.flip(off);
                d1 + d2
            }
        }
    }

    /// The moves that change atom `a` (none if frozen).
    fn push_moves_of(&mut self, a: AtomId) {
        if self.frozen[a as usize] {
            return;
        }
        let b = self.st.net.block_of[a as usize];
        if b == NO_BLOCK {
            self.moves.push(Move::Flip(a));
            return;
        }
        let t = self.st.block_true[b as usize];
        if t != a {
            if !self.frozen[t as usize] {
                self.moves.push(Move::Swap { off: t, on: a });
            }
        } else {
            let net = self.st.net;
            for &j in net.block(b as usize) {
                if j != a && !self.frozen[j as usize] {
                    self.moves.push(Move::Swap { off: a, on: j });
                }
            }
        }
    }

    /// One WalkSAT step: pick a violated item, then with probability `noise` a random move that
    /// repairs part of it, else the one that lowers the cost most. Returns `false` when nothing
    /// is violated or no move is possible.
    pub fn walksat_step(&mut self, rng: &mut Rng, noise: f64) -> bool {
        if self.violated.is_empty() {
            return false;
        }
        let item = self.violated[rng.below(self.violated.len() as u32) as usize] as usize;
        self.moves.clear();
        let nf = self.cost.len();
        if item >= nf {
            self.push_moves_of((item - nf) as AtomId);
        } else {
            let net = self.st.net;
            let clauses = net.factor_clauses(item);
            let n_false = clauses
                .clone()
                .filter(|&c| self.st.true_count[c] == 0)
                .count();
            if n_false == 0 {
                return false;
            }
            let k = rng.below(n_false as u32) as usize;
            let c = clauses
                .filter(|&c| self.st.true_count[c] == 0)
                .nth(k)
                .unwrap();
            for l in net.clause(c) {
                self.push_moves_of(l.atom());
            }
        }
        if self.moves.is_empty() {
            return false;
        }
        let m = if rng.chance(noise) {
            self.moves[rng.below(self.moves.len() as u32) as usize]
        } else {
            let mut best = self.moves[0];
            let mut best_d = f64::INFINITY;
            for i in 0..self.moves.len() {
                let m = self.moves[i];
                let d = self.move_delta(m);
                if d < best_d {
                    best_d = d;
                    best = m;
                }
            }
            best
        };
        self.apply(m);
        true
    }

    /// Greedy descent: every free atom and every block in turn takes its move of least cost
    /// change when that lowers the cost by more than `eps`; passes repeat until one changes
    /// nothing or `max_passes` are done. Returns the moves applied. A hard factor costs more
    /// than all soft weight together, so descent never breaks one it could keep.
    pub fn descend(&mut self, max_passes: usize, eps: f64) -> usize {
        let net = self.st.net;
        let mut applied = 0;
        for _ in 0..max_passes {
            let mut changed = false;
            for a in 0..net.n_atoms() as AtomId {
                let b = net.block_of[a as usize];
                // A block is visited once, at its true atom, whose moves are every swap.
                if b != NO_BLOCK && self.st.block_true[b as usize] != a {
                    continue;
                }
                self.moves.clear();
                self.push_moves_of(a);
                let mut best: Option<(f64, Move)> = None;
                for i in 0..self.moves.len() {
                    let m = self.moves[i];
                    let d = self.move_delta(m);
                    if d < -eps && best.is_none_or(|(bd, _)| d < bd) {
                        best = Some((d, m));
                    }
                }
                if let Some((_, m)) = best {
                    self.apply(m);
                    applied += 1;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        applied
    }

    /// One simulated-annealing step at `temperature`: a uniformly random atom's move, accepted
    /// with the Metropolis rule on the cost.
    pub fn anneal_step(&mut self, rng: &mut Rng, temperature: f64) {
        let n = self.st.net.n_atoms() as u32;
        if n == 0 {
            return;
        }
        let a = rng.below(n);
        self.moves.clear();
        self.push_moves_of(a);
        if self.moves.is_empty() {
            return;
        }
        let m = self.moves[rng.below(self.moves.len() as u32) as usize];
        let d = self.move_delta(m);
        if d <= 0.0 || rng.chance((-d / temperature).exp()) {
            self.apply(m);
        }
    }

    /// A random state that keeps the frozen atoms: free atoms fair coins, each block a
    /// uniform atom among those not frozen (unchanged if its true atom is frozen).
    pub fn randomise(&mut self, rng: &mut Rng) {
        let net = self.st.net;
        for &a in net.free_atoms() {
            if !self.frozen[a as usize] && (rng.next_u64() >> 63 == 1) != self.st.value[a as usize]
            {
                self.flip(a);
            }
        }
        for b in 0..net.n_blocks() {
            let t = self.st.block_true[b];
            if self.frozen[t as usize] {
                continue;
            }
            let atoms = net.block(b);
            let free = atoms.iter().filter(|&&j| !self.frozen[j as usize]).count();
            let k = rng.below(free as u32) as usize;
            let on = *atoms
                .iter()
                .filter(|&&j| !self.frozen[j as usize])
                .nth(k)
                .unwrap();
            if on != t {
                self.apply(Move::Swap { off: t, on });
            }
        }
    }

    /// One sweep of Gibbs sampling from the uniform distribution over the states that satisfy
    /// every item with a cost (MC-SAT's slice): each free atom, then each block, takes a value
    /// drawn uniformly from those that keep the cost at zero. Leaves that distribution
    /// invariant, so it removes what bias SampleSAT left within the slice. Does nothing
    /// unless the current state satisfies every item.
    pub fn slice_sweep(&mut self, rng: &mut Rng) {
        if !self.violated.is_empty() {
            return;
        }
        let net = self.st.net;
        for &a in net.free_atoms() {
            if !self.frozen[a as usize] && self.flip_delta(a) <= 0.0 && rng.next_u64() >> 63 == 1 {
                self.flip(a);
            }
        }
        for b in 0..net.n_blocks() {
            let t = self.st.block_true[b];
            if self.frozen[t as usize] {
                continue;
            }
            // Reservoir sampling over the allowed atoms (the true one always is).
            let mut pick = t;
            let mut seen = 1u32;
            for &j in net.block(b) {
                if j == t || self.frozen[j as usize] {
                    continue;
                }
                if self.move_delta(Move::Swap { off: t, on: j }) <= 0.0 {
                    seen += 1;
                    if rng.below(seen) == 0 {
                        pick = j;
                    }
                }
            }
            if pick != t {
                self.apply(Move::Swap { off: t, on: pick });
            }
        }
    }
}
