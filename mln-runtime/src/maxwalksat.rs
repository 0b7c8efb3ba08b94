//! MaxWalkSAT (Kautz, Selman & Jiang 1997) for MAP/MPE: local search for the state of least
//! violated weight, with tries, flips, noise and a target cost.

use crate::error::InferenceError;
use crate::network::GroundNetwork;
use crate::rng::Rng;
use crate::search::Search;
use crate::state::{State, random_values};

/// MaxWalkSAT settings (Alchemy's `-tries`, `-mwsMaxSteps`, `-targetWt`; noise as WalkSAT's `p`).
#[derive(Clone, Debug, PartialEq)]
pub struct MaxWalkSatConfig {
    /// Independent restarts from random states.
    pub tries: usize,
    /// Flips per try.
    pub max_flips: usize,
    /// Probability of a random (instead of greedy) move.
    pub noise: f64,
    /// Stop as soon as the violated soft weight is at most this (and no hard factor is violated).
    pub target_cost: f64,
    /// Seed.
    pub seed: u64,
    /// A wall-clock limit on the search (all tries), checked every [`FLIPS_PER_CLOCK`] flips:
    /// the best state found by then is the answer ([`MapState::timed_out`] says so).
    pub max_seconds: Option<f64>,
}

impl Default for MaxWalkSatConfig {
    fn default() -> Self {
        MaxWalkSatConfig {
            tries: 1,
            max_flips: 100_000,
            noise: 0.5,
            target_cost: 0.0,
            seed: 1,
            max_seconds: None,
        }
    }
}

/// Flips between two looks at the clock under [`MaxWalkSatConfig::max_seconds`].
pub const FLIPS_PER_CLOCK: u64 = 1024;

/// A MAP state found by MaxWalkSAT (or by exact enumeration).
#[derive(Clone, Debug, PartialEq)]
pub struct MapState {
    /// One value per network atom.
    pub values: Vec<bool>,
    /// Soft weight of the violated factors and biases in that state.
    pub cost: f64,
    /// Number of hard factors violated (0 unless the hard part could not be satisfied).
    pub hard_violations: usize,
    /// Flips made over all tries.
    pub flips: u64,
    /// Whether the time limit stopped the search before its tries and flips were done.
    pub timed_out: bool,
}

/// Soft cost of `values`: the weight of violated soft factors and biases.
pub fn soft_cost(net: &GroundNetwork, values: &[bool]) -> (f64, usize) {
    let mut cost = 0.0;
    let mut hard = 0;
    for f in 0..net.n_factors() {
        if !net.factor_satisfied(f, values) {
            if net.is_hard(f) {
                hard += 1;
            } else {
                cost += net.weight(f);
            }
        }
    }
    for (a, &v) in values.iter().enumerate() {
        let b = net.bias(a as u32);
        if v != (b > 0.0) {
            cost += b.abs();
        }
    }
    (cost, hard)
}

/// A search from `values` whose cost is MaxWalkSAT's: the weight of violated soft factors and
/// biases, hard factors costing more than all of them together.
fn weighted_search(net: &GroundNetwork, values: Vec<bool>) -> Search<'_> {
    let hard_cost = net.soft_weight_sum() + 1.0;
    let mut s = Search::new(State::new(net, values));
    for f in 0..net.n_factors() {
        s.cost[f] = if net.is_hard(f) {
            hard_cost
        } else {
            net.weight(f)
        };
    }
    for a in 0..net.n_atoms() {
        s.atom_cost[a] = net.bias(a as u32).abs();
    }
    s.reset();
    s
}

/// Runs MaxWalkSAT on `net`, then a greedy descent from the best state found.
///
/// The descent matters when most soft factors stay violated at the optimum (a `!` block
/// satisfies one of its values' formulas at a time): WalkSAT must flip an atom of the violated
/// clause it picks, even when that costs more than it gains, so it wanders; the best state it
/// met is then polished to a local optimum of single moves (flips and block swaps).
pub fn max_walk_sat(net: &GroundNetwork, cfg: &MaxWalkSatConfig) -> MapState {
    let mut rng = Rng::new(cfg.seed);
    let mut best: Option<(f64, Vec<bool>)> = None;
    let mut flips = 0u64;
    let eps = 1e-9 * (1.0 + net.soft_weight_sum());
    let deadline = cfg.max_seconds.and_then(|s| {
        std::time::Instant::now().checked_add(std::time::Duration::try_from_secs_f64(s).ok()?)
    });
    let mut timed_out = false;
    'tries: for _ in 0..cfg.tries.max(1) {
        let mut s = weighted_search(net, random_values(net, &mut rng));
        let consider = |s: &Search, best: &mut Option<(f64, Vec<bool>)>| {
            if best.as_ref().is_none_or(|(c, _)| s.total < *c - eps) {
                *best = Some((s.total, s.st.values().to_vec()));
            }
        };
        consider(&s, &mut best);
        for _ in 0..cfg.max_flips {
            if s.total <= cfg.target_cost + eps {
                break 'tries;
            }
            if !s.walksat_step(&mut rng, cfg.noise) {
                break;
            }
            flips += 1;
            consider(&s, &mut best);
            if flips % FLIPS_PER_CLOCK == 0
                && deadline.is_some_and(|d| std::time::Instant::now() >= d)
            {
                timed_out = true;
                break 'tries;
            }
        }
        if best
            .as_ref()
            .is_some_and(|(c, _)| *c <= cfg.target_cost + eps)
        {
            break;
        }
    }
    let mut values = best.map(|b| b.1).unwrap_or_default();
    if !values.is_empty() {
        let mut s = weighted_search(net, values);
        s.descend(1000, eps);
        values = s.st.values().to_vec();
    }
    let (cost, hard_violations) = soft_cost(net, &values);
    MapState {
        values,
        cost,
        hard_violations,
        flips,
        timed_out,
    }
}

/// The hard factors that `values` violates.
pub(crate) fn violated_hard(net: &GroundNetwork, values: &[bool]) -> Vec<usize> {
    (0..net.n_factors())
        .filter(|&f| net.is_hard(f) && !net.factor_satisfied(f, values))
        .collect()
}

/// A random state that satisfies every hard factor (WalkSAT on the hard factors only), for
/// starting a chain.
pub(crate) fn hard_satisfying_state(
    net: &GroundNetwork,
    rng: &mut Rng,
    max_flips: usize,
) -> Result<Vec<bool>, InferenceError> {
    let st = State::new(net, random_values(net, rng));
    let mut s = Search::new(st);
    let mut any = false;
    for f in 0..net.n_factors() {
        if net.is_hard(f) {
            s.cost[f] = 1.0;
            any = true;
        }
    }
    if !any {
        return Ok(s.st.value);
    }
    s.reset();
    let mut flips = 0;
    while s.n_violated() > 0 {
        if flips >= max_flips || !s.walksat_step(rng, 0.5) {
            return Err(InferenceError::HardUnsatisfiable {
                flips: flips as u64,
                violated: s.n_violated(),
                factors: violated_hard(net, &s.st.value),
            });
        }
        flips += 1;
    }
    Ok(s.st.value)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::network::{Lit, NetworkBuilder};

    /// Ten pairs of atoms, each with the four clauses over the pair: every state violates
    /// exactly one per pair, so no state reaches the target cost and only the tries, the
    /// flips or the clock end the search.
    fn unreachable_target() -> GroundNetwork {
        let mut b = NetworkBuilder::new();
        let first = b.add_atoms(20);
        for a in (first..first + 20).step_by(2) {
            for (sa, sb) in [(true, true), (true, false), (false, true), (false, false)] {
                b.add_clause(1.0, &[Lit::new(a, sa), Lit::new(a + 1, sb)], 0);
            }
        }
        b.build().unwrap()
    }

    #[test]
    fn the_time_limit_ends_a_search_of_endless_tries() {
        let net = unreachable_target();
        let cfg = MaxWalkSatConfig {
            tries: usize::MAX,
            max_flips: usize::MAX,
            max_seconds: Some(0.05),
            ..Default::default()
        };
        let m = max_walk_sat(&net, &cfg);
        assert!(m.timed_out && m.flips > 0 && m.flips % FLIPS_PER_CLOCK == 0);
        assert_eq!((m.cost, m.hard_violations), (10.0, 0));
        // Without a limit, the flips end it, and it says it was not cut short.
        let m = max_walk_sat(
            &net,
            &MaxWalkSatConfig {
                max_flips: 5000,
                ..Default::default()
            },
        );
        assert!(!m.timed_out && m.flips == 5000);
    }
}
