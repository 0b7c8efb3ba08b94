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
    /// A wall-clock limit on making the chains, burn-in and sampling together (Alchemy's
    /// `-maxSeconds`), checked between sub-batches of sweeps short enough to keep to it with
    /// many chains; at least one chain is made and one sweep tallied. When the limit cuts a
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
    /// Chains run (fewer than planned only when a wall-clock limit passed while they were
    /// being made).
    pub chains: usize,
    /// Burn-in sweeps per chain, adaptive burn-in included (fewer than planned only when a
    /// wall-clock limit passed during burn-in; 0 for exact inference).
    pub burn_in: usize,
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

/// How often a run with a wall-clock limit looks at the clock: sweeps are run in sub-batches
/// that grow while they take less than this, so that one batch of many chains on a large
/// network cannot overrun the limit by much.
const CLOCK_CHECK: Duration = Duration::from_millis(20);

/// The wall-clock limit of a run and the size of its sub-batches.
struct Pace {
    deadline: Option<Instant>,
    sub: usize,
}

impl Pace {
    fn out_of_time(&self) -> bool {
        self.deadline.is_some_and(|d| Instant::now() >= d)
    }

    /// Runs `m` sweeps of every chain in lockstep (tallying them if `tally`) and returns the
    /// sweeps done: `m`, or fewer (at least one) when the deadline passed. Without a deadline
    /// the `m` sweeps are one parallel task per chain; with one, sub-batches between which the
    /// clock is read. Either way each chain makes the same moves, so a run that the limit
    /// does not cut gives the same result as without a limit.
    fn sweep<C: Chain>(
        &mut self,
        chains: &mut [(C, Rng, Vec<u64>)],
        m: usize,
        tally: bool,
    ) -> usize {
        let run = |chains: &mut [(C, Rng, Vec<u64>)], n: usize| {
            chains.par_iter_mut().for_each(|(c, rng, counts)| {
                for _ in 0..n {
                    c.step(rng);
                    if tally {
                        c.tally(counts);
                    }
                }
            })
        };
        if self.deadline.is_none() {
            run(chains, m);
            return m;
        }
        let mut done = 0;
        while done < m {
            let n = self.sub.min(m - done);
            let start = Instant::now();
            run(chains, n);
            done += n;
            if self.out_of_time() {
                break;
            }
            if start.elapsed() < CLOCK_CHECK {
                self.sub = self.sub.saturating_mul(2);
            } else if start.elapsed() > 2 * CLOCK_CHECK {
                self.sub = (self.sub / 2).max(1);
            }
        }
        done
    }
}

/// Makes the chains, all in parallel; with a wall-clock limit a thread-count at a time,
/// stopping early (with at least one chain) once the limit has passed.
fn make_chains<C, E, F>(
    cfg: &GibbsConfig,
    n: usize,
    make: &F,
    pace: &Pace,
) -> Result<Vec<(C, Rng, Vec<u64>)>, E>
where
    C: Chain,
    E: Send,
    F: Fn(usize, &mut Rng) -> Result<C, E> + Sync,
{
    let k = cfg.chains.max(1);
    let build = |range: std::ops::Range<usize>| {
        range
            .into_par_iter()
            .map(|i| {
                let mut rng = Rng::stream(cfg.seed, i as u64);
                make(i, &mut rng).map(|c| (c, rng, vec![0u64; n]))
            })
            .collect::<Result<Vec<_>, E>>()
    };
    if pace.deadline.is_none() {
        return build(0..k);
    }
    let group = rayon::current_num_threads().max(1);
    let mut chains = Vec::with_capacity(k);
    while chains.len() < k {
        let from = chains.len();
        chains.extend(build(from..(from + group).min(k))?);
        if pace.out_of_time() {
            break;
        }
    }
    Ok(chains)
}

/// Runs `cfg.chains` chains made by `make(k, rng_k)`, `cfg.burn_in` sweeps of burn-in then up to
/// `cfg.samples` tallied sweeps, and returns the marginals of the `n` variables. A wall-clock
/// limit (`cfg.max_seconds`) covers making the chains, burn-in and sampling: fewer chains,
/// less burn-in or fewer samples than planned ([`Marginals`] says how many) when it passes.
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
    let mut pace = Pace {
        deadline: cfg.max_seconds.and_then(|s| {
            Instant::now().checked_add(Duration::try_from_secs_f64(s.max(0.0)).ok()?)
        }),
        sub: 1,
    };
    let mut chains = make_chains(cfg, n, &make, &pace)?;
    let k = chains.len();
    let total = (cfg.burn_in + cfg.samples) as u64;
    let batch = cfg.check_every.max(1);
    let mut done = 0usize;
    while done < cfg.burn_in && !pace.out_of_time() {
        let m = batch.min(cfg.burn_in - done);
        done += pace.sweep(&mut chains, m, false);
        if let Some(p) = progress {
            p(done as u64, total);
        }
    }
    // Adaptive burn-in: tallied only to test agreement, then forgotten.
    if let Some(max) = cfg.burn_in_max.filter(|_| k >= 2) {
        let threshold = cfg.convergence.unwrap_or(1.05);
        let mut extra = 0usize;
        while done < max && !pace.out_of_time() {
            let m = batch.min(max - done);
            let swept = pace.sweep(&mut chains, m, true);
            done += swept;
            extra += swept;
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
        sampled += pace.sweep(&mut chains, m, true);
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
        if pace.out_of_time() {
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
        burn_in: done,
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
        assert!(m.samples >= 1 && m.samples < cfg.samples);
        assert!(m.burn_in < cfg.burn_in);
        // Every chain flips from false each sweep: true after an odd number of sweeps, burn-in
        // included, so the marginal also checks the burn-in count.
        let odd = (1..=m.samples).filter(|s| (m.burn_in + s) % 2 == 1).count();
        let expected = odd as f64 / m.samples as f64;
        assert!(
            (m.probs[0] - expected).abs() < 1e-9,
            "{} {}",
            m.probs[0],
            m.samples
        );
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
