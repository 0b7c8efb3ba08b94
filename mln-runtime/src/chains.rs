//! The chain schedule shared by every sampler, interpreted or generated: seeding, burn-in,
//! parallel chains in lockstep batches, the convergence test, tallies and progress.
//!
//! A sampler implements [`Chain`]; [`run_chains`] does the rest. Chain `k` draws from
//! [`Rng::stream`]`(seed, k)` whatever thread runs it, and chains synchronise only between
//! batches, so a seed gives the same result byte for byte on any number of threads.

use crate::rng::Rng;
use rayon::prelude::*;
use std::time::{Duration, Instant};

/// Sampling schedule and seed. `samples` and `burn_in` count sweeps per chain (Alchemy's
/// `-maxSteps` and `-burnMinSteps`), `chains` is Alchemy's `-numChains`.
#[derive(Clone, Debug, PartialEq)]
pub struct GibbsConfig {
    /// Sweeps per chain that are tallied.
    pub samples: usize,
    /// Sweeps per chain before tallying starts.
    pub burn_in: usize,
    /// Independent chains, run in parallel.
    pub chains: usize,
    /// Seed of the whole run.
    pub seed: u64,
    /// Stop early once the Gelman-Rubin statistic of every atom is below this (needs at least
    /// two chains); `None` runs all `samples`.
    pub convergence: Option<f64>,
    /// Sweeps per batch between convergence tests and progress reports.
    pub check_every: usize,
    /// Flips allowed to find each chain's initial state satisfying the hard formulas.
    pub init_max_flips: usize,
    /// Burn-in beyond `burn_in` sweeps, up to this many in all, until the chains agree
    /// (Alchemy's `-burnMaxSteps`): their Gelman-Rubin statistic over the burn-in sweeps past
    /// `burn_in` falls below `convergence` (1.05 if unset). Needs two or more chains.
    pub burn_in_max: Option<usize>,
    /// A wall-clock limit on burn-in and sampling together (Alchemy's `-maxSeconds`),
    /// checked between batches; at least one batch is always tallied. When the limit cuts a
    /// run short, how many sweeps were tallied, and so the result, depends on the machine's
    /// speed: runs are reproducible only without a limit or when it is not reached.
    pub max_seconds: Option<f64>,
}

impl Default for GibbsConfig {
    fn default() -> Self {
        GibbsConfig {
            samples: 1000,
            burn_in: 100,
            chains: 2,
            seed: 1,
            convergence: None,
            check_every: 100,
            init_max_flips: 1_000_000,
            burn_in_max: None,
            max_seconds: None,
        }
    }
}

/// One Markov chain over `n` binary variables.
pub trait Chain: Send {
    /// One sweep (or one MC-SAT step).
    fn step(&mut self, rng: &mut Rng);
    /// Adds 1 to `counts[i]` for every variable `i` true now.
    fn tally(&self, counts: &mut [u64]);
}

/// Estimated marginals: the probability of each variable, and how they were obtained.
#[derive(Clone, Debug, PartialEq)]
pub struct Marginals {
    /// `P(variable i is true)`, one per network atom.
    pub probs: Vec<f64>,
    /// Tallied sweeps per chain (0 for exact inference).
    pub samples: usize,
    /// Chains run.
    pub chains: usize,
    /// Largest Gelman-Rubin statistic over the variables at the end (with 2+ chains).
    pub rhat: Option<f64>,
}

impl Marginals {
    /// Probability of variable `i`.
    pub fn prob(&self, i: usize) -> f64 {
        self.probs[i]
    }
}

/// Progress callback: `(sweeps done, sweeps planned)`, per chain, called between batches.
pub type Progress<'a> = &'a (dyn Fn(u64, u64) + Sync);

/// Runs `cfg.chains` chains made by `make(k, rng_k)`, `cfg.burn_in` sweeps of burn-in then up to
/// `cfg.samples` tallied sweeps, and returns the marginals of the `n` variables.
pub fn run_chains<C, E, F>(
    cfg: &GibbsConfig,
    n: usize,
    make: F,
    progress: Option<Progress<'_>>,
) -> Result<Marginals, E>
where
    C: Chain,
    E: Send,
    F: Fn(usize, &mut Rng) -> Result<C, E> + Sync,
{
    let k = cfg.chains.max(1);
    let mut chains: Vec<(C, Rng, Vec<u64>)> = (0..k)
        .into_par_iter()
        .map(|i| {
            let mut rng = Rng::stream(cfg.seed, i as u64);
            make(i, &mut rng).map(|c| (c, rng, vec![0u64; n]))
        })
        .collect::<Result<_, E>>()?;
    let total = (cfg.burn_in + cfg.samples) as u64;
    let batch = cfg.check_every.max(1);
    let deadline = cfg
        .max_seconds
        .and_then(|s| Instant::now().checked_add(Duration::try_from_secs_f64(s.max(0.0)).ok()?));
    let out_of_time = || deadline.is_some_and(|d| Instant::now() >= d);
    let mut done = 0usize;
    while done < cfg.burn_in && !out_of_time() {
        let m = batch.min(cfg.burn_in - done);
        chains.par_iter_mut().for_each(|(c, rng, _)| {
            for _ in 0..m {
                c.step(rng);
            }
        });
        done += m;
        if let Some(p) = progress {
            p(done as u64, total);
        }
    }
    // Adaptive burn-in: tallied only to test agreement, then forgotten.
    if let Some(max) = cfg.burn_in_max.filter(|_| k >= 2) {
        let threshold = cfg.convergence.unwrap_or(1.05);
        let mut extra = 0usize;
        while done < max && !out_of_time() {
            let m = batch.min(max - done);
            chains.par_iter_mut().for_each(|(c, rng, counts)| {
                for _ in 0..m {
                    c.step(rng);
                    c.tally(counts);
                }
            });
            done += m;
            extra += m;
            if let Some(p) = progress {
                p(done as u64, total);
            }
            if gelman_rubin(chains.iter().map(|c| c.2.as_slice()), extra) < threshold {
                break;
            }
        }
        for (_, _, counts) in &mut chains {
            counts.iter_mut().for_each(|c| *c = 0);
        }
    }
    let mut sampled = 0usize;
    let mut rhat = None;
    while sampled < cfg.samples {
        let m = batch.min(cfg.samples - sampled);
        chains.par_iter_mut().for_each(|(c, rng, counts)| {
            for _ in 0..m {
                c.step(rng);
                c.tally(counts);
            }
        });
        sampled += m;
        if let Some(p) = progress {
            p((done + sampled) as u64, total.max((done + sampled) as u64));
        }
        if k >= 2 {
            let r = gelman_rubin(chains.iter().map(|c| c.2.as_slice()), sampled);
            rhat = Some(r);
            if cfg.convergence.is_some_and(|t| r < t) && sampled >= batch.max(2) {
                break;
            }
        }
        if out_of_time() {
            break;
        }
    }
    let denom = (sampled * k).max(1) as f64;
    let mut probs = vec![0.0; n];
    for (_, _, counts) in &chains {
        for (p, &c) in probs.iter_mut().zip(counts) {
            *p += c as f64;
        }
    }
    for p in &mut probs {
        *p /= denom;
    }
    Ok(Marginals {
        probs,
        samples: sampled,
        chains: k,
        rhat,
    })
}

/// The largest Gelman-Rubin potential scale reduction over the variables, from per-chain counts
/// of true samples out of `n` (the within-chain variance is that of a Bernoulli variable).
pub fn gelman_rubin<'a>(chains: impl Iterator<Item = &'a [u64]> + Clone, n: usize) -> f64 {
    let m = chains.clone().count();
    if m < 2 || n < 2 {
        return f64::INFINITY;
    }
    let nv = chains.clone().next().map_or(0, |c| c.len());
    let nf = n as f64;
    let mut worst: f64 = 1.0;
    for v in 0..nv {
        let means: Vec<f64> = chains.clone().map(|c| c[v] as f64 / nf).collect();
        let grand = means.iter().sum::<f64>() / m as f64;
        let w = means
            .iter()
            .map(|p| p * (1.0 - p) * nf / (nf - 1.0))
            .sum::<f64>()
            / m as f64;
        let b = nf * means.iter().map(|p| (p - grand).powi(2)).sum::<f64>() / (m as f64 - 1.0);
        let r = if w <= 1e-12 {
            if b <= 1e-12 { 1.0 } else { f64::INFINITY }
        } else {
            (((nf - 1.0) / nf * w + b / nf) / w).sqrt()
        };
        worst = worst.max(r);
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A chain over one variable that flips every step.
    struct Flip(bool);

    impl Chain for Flip {
        fn step(&mut self, _: &mut Rng) {
            self.0 = !self.0;
        }
        fn tally(&self, counts: &mut [u64]) {
            counts[0] += self.0 as u64;
        }
    }

    #[test]
    fn a_time_limit_ends_a_run_that_would_not_end() {
        // Burn-in and sampling planned far beyond any test's patience: the limit ends both,
        // and one batch is still tallied, so the marginal is defined.
        let cfg = GibbsConfig {
            samples: usize::MAX / 4,
            burn_in: usize::MAX / 4,
            check_every: 10,
            chains: 2,
            max_seconds: Some(0.05),
            ..Default::default()
        };
        let r: Result<_, ()> = run_chains(&cfg, 1, |_, _| Ok(Flip(false)), None);
        let m = r.unwrap();
        assert!(m.samples >= 10 && m.samples % 10 == 0 && m.samples < cfg.samples);
        assert!((m.probs[0] - 0.5).abs() < 1e-9, "{}", m.probs[0]);
        // Without a limit, the plan is followed exactly.
        let cfg = GibbsConfig {
            samples: 30,
            burn_in: 5,
            check_every: 10,
            max_seconds: None,
            ..cfg
        };
        let r: Result<_, ()> = run_chains(&cfg, 1, |_, _| Ok(Flip(false)), None);
        assert_eq!(r.unwrap().samples, 30);
    }

    #[test]
    fn adaptive_burn_in_stops_when_chains_agree() {
        // Chains that agree at once (every chain flips in step): the extra burn-in stops
        // after its first batch. Sweeps are counted through the progress callback.
        let swept = std::sync::atomic::AtomicU64::new(0);
        let seen = |done: u64, _: u64| {
            swept.fetch_max(done, std::sync::atomic::Ordering::Relaxed);
        };
        let cfg = GibbsConfig {
            samples: 20,
            burn_in: 10,
            burn_in_max: Some(1_000_000),
            check_every: 10,
            chains: 3,
            ..Default::default()
        };
        let r: Result<_, ()> = run_chains(&cfg, 1, |_, _| Ok(Flip(false)), Some(&seen));
        assert_eq!(r.unwrap().samples, 20);
        assert_eq!(
            swept.load(std::sync::atomic::Ordering::Relaxed),
            10 + 10 + 20
        );
        // Chains that never agree (one stuck true, the others stuck false): burn-in runs to
        // its maximum.
        struct Stuck(bool);
        impl Chain for Stuck {
            fn step(&mut self, _: &mut Rng) {}
            fn tally(&self, counts: &mut [u64]) {
                counts[0] += self.0 as u64;
            }
        }
        let swept = std::sync::atomic::AtomicU64::new(0);
        let seen = |done: u64, _: u64| {
            swept.fetch_max(done, std::sync::atomic::Ordering::Relaxed);
        };
        let cfg = GibbsConfig {
            burn_in_max: Some(200),
            ..cfg
        };
        let r: Result<_, ()> = run_chains(&cfg, 1, |i, _| Ok(Stuck(i == 0)), Some(&seen));
        let m = r.unwrap();
        assert_eq!(swept.load(std::sync::atomic::Ordering::Relaxed), 200 + 20);
        // The burn-in tallies are forgotten: chain 0 alone is true in the samples.
        assert!((m.probs[0] - 1.0 / 3.0).abs() < 1e-12, "{}", m.probs[0]);
    }
}
