//! Gibbs sampling on a ground network: single-site updates for free atoms, block updates for
//! `!` blocks, hard factors respected exactly, chains started from states satisfying the hard
//! factors (found by WalkSAT).

use crate::chains::{Chain, GibbsConfig, Marginals, Progress, run_chains};
use crate::compiled::{JointAtoms, JointUnits, resample_cluster, resample_group};
use crate::error::InferenceError;
use crate::maxwalksat::hard_satisfying_state;
use crate::network::{AtomId, GroundNetwork};
use crate::rng::Rng;
use crate::state::State;

/// One Gibbs chain: a state and a scratch buffer for block updates.
pub struct GibbsChain<'n> {
    pub(crate) st: State<'n>,
    scratch: Vec<f64>,
    /// Free atoms updated one at a time.
    singles: Vec<AtomId>,
    /// Small sets of free atoms tied by hard factors, updated jointly.
    clusters: Vec<Vec<AtomId>>,
    /// Sets of blocks linked by factors, updated jointly (see [`block_groups`]).
    groups: Vec<Vec<u32>>,
}

/// Largest set of atoms tied together by hard factors that is resampled jointly.
///
/// Single-site Gibbs cannot leave a state when every single flip violates a hard factor (e.g.
/// `a <=> b v c` with `a` and `b` true): such atoms are resampled together, by enumerating
/// the cluster's `2^k` states, when the cluster has at most this many atoms.
pub const MAX_HARD_CLUSTER: usize = 12;

/// Groups the free atoms into connected components of hard factors; components of at most
/// [`MAX_HARD_CLUSTER`] atoms without block atoms become clusters, the rest stay single.
///
/// The components are found by [`crate::compiled::hard_clusters`], the one implementation
/// that generated samplers use too: every atom of a hard factor is linked to its first atom.
fn hard_clusters(net: &GroundNetwork) -> (Vec<AtomId>, Vec<Vec<AtomId>>) {
    let n = net.n_atoms();
    let mut links = Vec::new();
    for f in 0..net.n_factors() {
        if !net.is_hard(f) {
            continue;
        }
        let mut first = None;
        for c in net.factor_clauses(f) {
            for l in net.clause(c) {
                let a = l.atom();
                let r = *first.get_or_insert(a);
                links.push((r, a));
            }
        }
    }
    let in_block: Vec<bool> = (0..n as AtomId)
        .map(|a| net.block_of(a).is_some())
        .collect();
    let (clusters, in_cluster) = crate::compiled::hard_clusters(n, &links, &in_block);
    let singles = net
        .free_atoms()
        .iter()
        .copied()
        .filter(|&a| !in_cluster[a as usize])
        .collect();
    (singles, clusters)
}

impl<'n> GibbsChain<'n> {
    /// A chain from `values` (must satisfy the hard factors and blocks).
    pub fn new(net: &'n GroundNetwork, values: Vec<bool>) -> Self {
        let max_block = (0..net.n_blocks())
            .map(|b| net.block(b).len())
            .max()
            .unwrap_or(0);
        let (singles, clusters) = hard_clusters(net);
        let max_cluster = clusters
            .iter()
            .map(|c| 1usize << c.len())
            .max()
            .unwrap_or(0);
        let groups = block_groups(net);
        let sizes = block_sizes(net);
        let max_group = groups
            .iter()
            .map(|g| crate::compiled::group_states(&sizes, g))
            .max()
            .unwrap_or(0);
        GibbsChain {
            st: State::new(net, values),
            scratch: vec![0.0; max_block.max(max_cluster).max(max_group)],
            singles,
            clusters,
            groups,
        }
    }

    /// The current state.
    pub fn values(&self) -> &[bool] {
        self.st.values()
    }

    /// Resamples free atom `a` from its conditional.
    #[inline(always)]
    pub fn update_atom(&mut self, a: AtomId, rng: &mut Rng) {
        let (d, hard_t, hard_f) = self.st.delta(a);
        let cur = self.st.value[a as usize];
        let new = match (hard_t, hard_f) {
            (false, false) => {
                // P(true) = 1 / (1 + exp(-d)).
                rng.next_f64() * (1.0 + (-d).exp()) < 1.0
            }
            (true, false) => false,
            (false, true) => true,
            (true, true) => cur,
        };
        if new != cur {
            self.st.flip(a);
        }
    }

    /// Resamples the atoms of cluster `c` jointly (the one implementation generated samplers
    /// use too, [`crate::compiled::resample_cluster`]): visits its `2^k` states in Gray-code
    /// order, counting violated hard factors incrementally, then moves to a state drawn from
    /// the exact conditional.
    pub fn update_cluster(&mut self, c: usize, rng: &mut Rng) {
        let mut joint = Joint {
            st: &mut self.st,
            hard: 0,
        };
        resample_cluster(&mut joint, &self.clusters[c], &mut self.scratch, rng, false);
    }

    /// Resamples which atom of block `b` is true.
    pub fn update_block(&mut self, b: usize, rng: &mut Rng) {
        let net = self.st.net;
        let atoms = net.block(b);
        if atoms.len() == 1 {
            return;
        }
        let t = self.st.block_true[b];
        // With the block all false, some hard factors may be violated (those `t` satisfied
        // alone); a candidate is feasible only if it repairs all of them and breaks none.
        let w = &net.weight;
        let mut broken_by_off = 0i32;
        self.st.flip_with(t, |f, sat| {
            if !sat && w[f as usize] == f64::INFINITY {
                broken_by_off += 1;
            }
        });
        let mut max = f64::NEG_INFINITY;
        for (i, &j) in atoms.iter().enumerate() {
            let mut d = net.bias[j as usize];
            let mut hard = broken_by_off;
            self.st.visit(j, |f, st, sf| {
                let wf = w[f as usize];
                if st != sf {
                    if wf == f64::INFINITY {
                        hard += if st { -1 } else { 1 };
                    } else if st {
                        d += wf;
                    } else {
                        d -= wf;
                    }
                }
            });
            let e = if hard == 0 { d } else { f64::NEG_INFINITY };
            self.scratch[i] = e;
            max = max.max(e);
        }
        let on = if max == f64::NEG_INFINITY {
            t
        } else {
            let mut z = 0.0;
            for e in &mut self.scratch[..atoms.len()] {
                *e = (*e - max).exp();
                z += *e;
            }
            let mut u = rng.next_f64() * z;
            let mut pick = t;
            for (i, &j) in atoms.iter().enumerate() {
                let p = self.scratch[i];
                if p > 0.0 {
                    // The last feasible atom absorbs rounding.
                    pick = j;
                    if u < p {
                        break;
                    }
                    u -= p;
                }
            }
            pick
        };
        self.st.flip(on);
        self.st.block_true[b] = on;
    }
}

/// A chain's state as [`crate::compiled::resample_cluster`] sees it: `hard` counts the hard
/// factors broken since the (feasible) start of the cluster's update.
struct Joint<'s, 'n> {
    st: &'s mut State<'n>,
    hard: i32,
}

impl JointAtoms for Joint<'_, '_> {
    fn log_odds(&mut self, a: u32) -> f64 {
        self.st.delta(a).0
    }
    fn value(&self, a: u32) -> bool {
        self.st.value[a as usize]
    }
    fn flip(&mut self, a: u32) {
        let w = &self.st.net.weight;
        let hard = &mut self.hard;
        self.st.flip_with(a, |f, sat| {
            if w[f as usize] == f64::INFINITY {
                *hard += if sat { -1 } else { 1 };
            }
        });
    }
    fn feasible(&self, _: &[u32]) -> bool {
        self.hard == 0
    }
}

impl Chain for GibbsChain<'_> {
    #[inline]
    fn step(&mut self, rng: &mut Rng) {
        let net = self.st.net;
        for i in 0..self.singles.len() {
            let a = self.singles[i];
            self.update_atom(a, rng);
        }
        for c in 0..self.clusters.len() {
            self.update_cluster(c, rng);
        }
        for b in 0..net.n_blocks() {
            self.update_block(b, rng);
        }
        // After the single-block updates, so that a network without linked blocks draws the
        // same numbers as before groups existed.
        let mut units = Units {
            st: &mut self.st,
            hard: 0,
        };
        for g in &self.groups {
            units.hard = 0;
            resample_group(&mut units, g, &mut self.scratch, rng, false);
        }
    }

    fn tally(&self, counts: &mut [u64]) {
        for (c, &v) in counts.iter_mut().zip(&self.st.value) {
            *c += v as u64;
        }
    }
}

/// Most joint states of a group of blocks resampled together (see [`block_groups`]).
pub const MAX_GROUP_STATES: usize = crate::compiled::MAX_GROUP_STATES;

/// The length of every block of `net`.
fn block_sizes(net: &GroundNetwork) -> Vec<usize> {
    (0..net.n_blocks()).map(|b| net.block(b).len()).collect()
}

/// Sets of blocks (and free atoms linked to them) that Gibbs resamples jointly, by
/// enumerating their joint states: [`crate::compiled::block_groups`], the one implementation
/// that generated samplers use too, over the units that share a factor. Unit `u <
/// n_blocks` is block `u`, unit `n_blocks + a` is free atom `a`.
pub fn block_groups(net: &GroundNetwork) -> Vec<Vec<u32>> {
    let nb = net.n_blocks();
    let mut links = Vec::new();
    let mut seen: Vec<u32> = Vec::new();
    for f in 0..net.n_factors() {
        seen.clear();
        for c in net.factor_clauses(f) {
            for l in net.clause(c) {
                seen.push(net.block_of(l.atom()).unwrap_or(nb + l.atom() as usize) as u32);
            }
        }
        seen.sort_unstable();
        seen.dedup();
        for i in 0..seen.len() {
            for j in i + 1..seen.len() {
                links.push((seen[i], seen[j]));
            }
        }
    }
    crate::compiled::block_groups(&block_sizes(net), net.n_atoms(), &links)
}

/// A chain's state as [`crate::compiled::resample_group`] sees it: `hard` counts the hard
/// factors broken since the start of the group's update; a state is feasible when it breaks
/// no more than the start did.
struct Units<'s, 'n> {
    st: &'s mut State<'n>,
    hard: i32,
}

impl Units<'_, '_> {
    /// Flips `a`, adding the soft log-weight change to `energy` and the change in violated
    /// hard factors to `hard`.
    #[inline]
    fn tracked_flip(&mut self, a: AtomId, energy: &mut f64) {
        let (d, _, _) = self.st.delta(a);
        *energy += if self.st.value[a as usize] { -d } else { d };
        let w = &self.st.net.weight;
        let hard = &mut self.hard;
        self.st.flip_with(a, |f, sat| {
            if w[f as usize] == f64::INFINITY {
                *hard += if sat { -1 } else { 1 };
            }
        });
    }
}

impl JointUnits for Units<'_, '_> {
    fn radix(&self, u: u32) -> usize {
        let net = self.st.net;
        if (u as usize) < net.n_blocks() {
            net.block(u as usize).len()
        } else {
            2
        }
    }
    fn digit(&self, u: u32) -> usize {
        let net = self.st.net;
        match u as usize {
            b if b < net.n_blocks() => {
                let t = self.st.block_true[b];
                net.block(b).iter().position(|&a| a == t).unwrap_or(0)
            }
            a => self.st.value[a - net.n_blocks()] as usize,
        }
    }
    fn step(&mut self, u: u32, v: usize, energy: &mut f64) {
        let net = self.st.net;
        let nb = net.n_blocks();
        if (u as usize) < nb {
            let b = u as usize;
            let (off, on) = (self.st.block_true[b], net.block(b)[v]);
            self.tracked_flip(off, energy);
            self.tracked_flip(on, energy);
            self.st.block_true[b] = on;
        } else {
            self.tracked_flip(u - nb as u32, energy);
        }
    }
    fn put(&mut self, u: u32, v: usize) {
        let net = self.st.net;
        let nb = net.n_blocks();
        if (u as usize) < nb {
            self.st.set_block(u as usize, net.block(u as usize)[v]);
        } else if self.st.value[u as usize - nb] != (v == 1) {
            self.st.flip(u - nb as u32);
        }
    }
    fn feasible(&mut self, _: &[u32]) -> bool {
        self.hard <= 0
    }
}

/// Gibbs marginals of every atom of `net`.
pub fn gibbs(net: &GroundNetwork, cfg: &GibbsConfig) -> Result<Marginals, InferenceError> {
    gibbs_with_progress(net, cfg, None)
}

/// [`gibbs`] reporting progress.
pub fn gibbs_with_progress(
    net: &GroundNetwork,
    cfg: &GibbsConfig,
    progress: Option<Progress<'_>>,
) -> Result<Marginals, InferenceError> {
    run_chains(
        cfg,
        net.n_atoms(),
        |_, rng| {
            let v = hard_satisfying_state(net, rng, cfg.init_max_flips)?;
            Ok(GibbsChain::new(net, v))
        },
        progress,
    )
}
