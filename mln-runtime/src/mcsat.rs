//! MC-SAT (Poon & Domingos 2006): slice sampling in which each step keeps every hard factor and
//! a random subset of the satisfied soft factors (each with probability `1 - exp(-w)`) and
//! moves to a near-uniform state satisfying them, found by SampleSAT (Wei, Erenrich & Selman
//! 2004: WalkSAT moves mixed with simulated annealing).
//!
//! SampleSAT starts from the current state, which satisfies the selected constraints; it makes
//! at least `min_flips` moves and then stops at the first state that satisfies them all. Soft
//! unit factors (atom biases) that are selected freeze the atom at its current value.
//!
//! SampleSAT alone does not sample the slice uniformly, and the chain inherits its bias. With
//! exactly `2 * atoms` moves from the current state and no selected constraint, it comes back
//! to a state of the same flip parity: on one free atom it never moves (`Cancer(Ivan) 0.0000`
//! where the truth is 0.66), and two linked blocks of two values only ever swap together.
//! So each step ends with two kernels that leave the right distribution invariant: a sweep
//! that resamples every free atom and block uniformly among the values keeping the selected
//! constraints (the slice's own uniform distribution, given the selection), and one Gibbs
//! sweep ([`mod@crate::gibbs`], linked blocks jointly), which mixes where the slice is slow (atoms
//! held by several strong opposing factors). Measured in BENCHMARKS.md ("MC-SAT correctness").

use crate::chains::{Chain, GibbsConfig, Marginals, Progress, run_chains};
use crate::error::InferenceError;
use crate::gibbs::GibbsChain;
use crate::maxwalksat::hard_satisfying_state;
use crate::network::GroundNetwork;
use crate::rng::Rng;
use crate::search::Search;
use crate::state::State;

/// SampleSAT settings.
#[derive(Clone, Debug, PartialEq)]
pub struct SampleSatConfig {
    /// Probability that a move is a simulated-annealing move (else WalkSAT).
    pub anneal_prob: f64,
    /// Annealing temperature, in units of violated constraints.
    pub temperature: f64,
    /// WalkSAT noise.
    pub noise: f64,
    /// Moves before accepting a solution, as a multiple of the number of atoms.
    pub min_flips_per_atom: f64,
    /// Moves after which the step gives up and keeps the current (partly violating) state.
    pub max_flips: usize,
    /// Start SampleSAT from a random state (selected unit constraints kept) rather than from
    /// the current state.
    pub restart: bool,
    /// Sweeps, after SampleSAT, that resample each free atom and block uniformly among the
    /// values keeping every selected constraint satisfied.
    pub slice_sweeps: usize,
    /// Gibbs sweeps after each step (each atom, block and group of linked blocks resampled
    /// from its conditional, as [`mod@crate::gibbs`] does). They leave the distribution invariant
    /// and mix where the slice is slow: atoms held by several strong factors that oppose
    /// each other, which a slice step can only release when none of them is selected.
    pub gibbs_sweeps: usize,
}

impl Default for SampleSatConfig {
    fn default() -> Self {
        SampleSatConfig {
            anneal_prob: 0.9,
            temperature: 0.4,
            noise: 0.5,
            min_flips_per_atom: 2.0,
            max_flips: 1_000_000,
            restart: false,
            slice_sweeps: 1,
            gibbs_sweeps: 1,
        }
    }
}

/// MC-SAT settings: the chain schedule and SampleSAT.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct McSatConfig {
    /// Samples, burn-in, chains, seed (one MC-SAT step counts as one sweep).
    pub schedule: GibbsConfig,
    /// SampleSAT.
    pub sample_sat: SampleSatConfig,
}

/// One MC-SAT chain.
pub struct McSatChain<'n> {
    s: Search<'n>,
    keep: Vec<f64>,
    keep_bias: Vec<f64>,
    /// The atom biases as the slice uses them (see [`slice_biases`]).
    bias: Vec<f64>,
    cfg: SampleSatConfig,
    /// Steps whose SampleSAT gave up (the chain then stays where it was).
    pub failures: u64,
    /// The state before the current step, restored if SampleSAT gives up.
    prev: Vec<bool>,
    /// Gibbs sweeps after each slice step run on this chain's updates.
    gibbs: GibbsChain<'n>,
}

impl<'n> McSatChain<'n> {
    /// A chain from `values` (must satisfy the hard factors and blocks).
    pub fn new(net: &'n GroundNetwork, values: Vec<bool>, cfg: SampleSatConfig) -> Self {
        let keep = (0..net.n_factors())
            .map(|f| {
                let w = net.weight(f);
                if w.is_infinite() { 1.0 } else { -(-w).exp_m1() }
            })
            .collect();
        let bias = slice_biases(net);
        let gibbs = GibbsChain::new(net, values.clone());
        let keep_bias = bias.iter().map(|b| -(-b.abs()).exp_m1()).collect();
        McSatChain {
            s: Search::new(State::new(net, values)),
            keep,
            keep_bias,
            bias,
            cfg,
            failures: 0,
            prev: Vec::new(),
            gibbs,
        }
    }

    /// The current state.
    pub fn values(&self) -> &[bool] {
        self.s.st.values()
    }
}

impl Chain for McSatChain<'_> {
    fn step(&mut self, rng: &mut Rng) {
        let net = self.s.st.net;
        self.prev.clear();
        self.prev.extend_from_slice(self.s.st.values());
        let s = &mut self.s;
        for f in 0..net.n_factors() {
            let sel = net.is_hard(f) || (s.st.factor_satisfied(f) && rng.chance(self.keep[f]));
            s.cost[f] = if sel { 1.0 } else { 0.0 };
        }
        for a in 0..net.n_atoms() {
            let b = self.bias[a];
            s.frozen[a] = b != 0.0 && s.st.value[a] == (b > 0.0) && rng.chance(self.keep_bias[a]);
        }
        // Group updates moved the state without the search's bookkeeping.
        s.reset();
        if self.cfg.restart {
            s.randomise(rng);
        }
        s.reset();
        let min_flips = (self.cfg.min_flips_per_atom * net.n_atoms() as f64).ceil() as usize;
        let mut flips = 0usize;
        loop {
            if flips >= min_flips && s.n_violated() == 0 {
                break;
            }
            if flips >= self.cfg.max_flips {
                // Give up: stay at the previous state, which satisfies every hard factor.
                self.failures += 1;
                for a in 0..net.n_atoms() {
                    if s.st.value[a] != self.prev[a] {
                        s.flip(a as u32);
                    }
                }
                for b in 0..net.n_blocks() {
                    if let Some(&t) = net.block(b).iter().find(|&&a| s.st.value[a as usize]) {
                        s.st.block_true[b] = t;
                    }
                }
                break;
            }
            // An annealing move when satisfied, by chance, or when WalkSAT has no move.
            if s.n_violated() == 0
                || rng.chance(self.cfg.anneal_prob)
                || !s.walksat_step(rng, self.cfg.noise)
            {
                s.anneal_step(rng, self.cfg.temperature);
            }
            flips += 1;
        }
        for _ in 0..self.cfg.slice_sweeps {
            s.slice_sweep(rng);
        }
        if self.cfg.gibbs_sweeps > 0 {
            // The Gibbs chain borrows the state (a swap of buffers, not a copy).
            std::mem::swap(&mut self.gibbs.st, &mut s.st);
            for _ in 0..self.cfg.gibbs_sweeps {
                self.gibbs.step(rng);
            }
            std::mem::swap(&mut self.gibbs.st, &mut s.st);
        }
    }

    fn tally(&self, counts: &mut [u64]) {
        for (c, &v) in counts.iter_mut().zip(self.s.st.values()) {
            *c += v as u64;
        }
    }
}

/// The atom biases that MC-SAT selects from. A block's biases are shifted so that the least
/// is 0: the distribution is the same (one atom of the block is always true), but a block
/// with biases `(1.3, 3.7)` then has one unit factor of weight 2.4 instead of two, and the
/// slice freezes the block less often (a frozen atom can only be released by not selecting
/// its factor), so the chain mixes faster.
fn slice_biases(net: &GroundNetwork) -> Vec<f64> {
    let mut bias: Vec<f64> = (0..net.n_atoms()).map(|a| net.bias(a as u32)).collect();
    for b in 0..net.n_blocks() {
        let atoms = net.block(b);
        let min = atoms
            .iter()
            .map(|&a| bias[a as usize])
            .fold(f64::INFINITY, f64::min);
        for &a in atoms {
            bias[a as usize] -= min;
        }
    }
    bias
}

/// MC-SAT marginals of every atom of `net`.
pub fn mc_sat(net: &GroundNetwork, cfg: &McSatConfig) -> Result<Marginals, InferenceError> {
    mc_sat_with_progress(net, cfg, None)
}

/// [`mc_sat`] reporting progress.
pub fn mc_sat_with_progress(
    net: &GroundNetwork,
    cfg: &McSatConfig,
    progress: Option<Progress<'_>>,
) -> Result<Marginals, InferenceError> {
    run_chains(
        &cfg.schedule,
        net.n_atoms(),
        |_, rng| {
            let v = hard_satisfying_state(net, rng, cfg.schedule.init_max_flips)?;
            Ok(McSatChain::new(net, v, cfg.sample_sat.clone()))
        },
        progress,
    )
}
