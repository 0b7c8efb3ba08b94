//! MC-SAT (Poon & Domingos 2006): slice sampling in which each step keeps every hard factor and
//! a random subset of the satisfied soft factors (each with probability `1 - exp(-w)`) and
//! moves to a near-uniform state satisfying them, found by SampleSAT (Wei, Erenrich & Selman
//! 2004: WalkSAT moves mixed with simulated annealing).
//!
//! SampleSAT starts from the current state, which satisfies the selected constraints; it makes
//! at least `min_flips` moves (so that it leaves the current state) and then stops at the first
//! state that satisfies them all. Soft unit factors (atom biases) that are selected freeze the
//! atom at its current value.

use crate::chains::{Chain, GibbsConfig, Marginals, Progress, run_chains};
use crate::error::InferenceError;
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
}

impl Default for SampleSatConfig {
    fn default() -> Self {
        SampleSatConfig {
            anneal_prob: 0.9,
            temperature: 0.4,
            noise: 0.5,
            min_flips_per_atom: 2.0,
            max_flips: 1_000_000,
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
    cfg: SampleSatConfig,
    /// Steps whose SampleSAT gave up (the chain then stays where it was).
    pub failures: u64,
    /// The state before the current step, restored if SampleSAT gives up.
    prev: Vec<bool>,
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
        let keep_bias = (0..net.n_atoms())
            .map(|a| -(-net.bias(a as u32).abs()).exp_m1())
            .collect();
        McSatChain {
            s: Search::new(State::new(net, values)),
            keep,
            keep_bias,
            cfg,
            failures: 0,
            prev: Vec::new(),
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
            let b = net.bias(a as u32);
            s.frozen[a] = b != 0.0 && s.st.value[a] == (b > 0.0) && rng.chance(self.keep_bias[a]);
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
    }

    fn tally(&self, counts: &mut [u64]) {
        for (c, &v) in counts.iter_mut().zip(self.s.st.values()) {
            *c += v as u64;
        }
    }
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
