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
    if in_one_piece(cfg, progress) {
        return run_whole(cfg, n, &make);
    }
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
    Ok(Marginals {
        probs: pooled(n, chains.iter().map(|c| c.2.as_slice()), sampled),
        samples: sampled,
        chains: k,
        burn_in: done,
        rhat,
    })
}

/// Whether a run has nothing to do between its batches of sweeps (no progress to report, no
/// clock to read, no convergence test that could stop it or extend its burn-in), so that each
/// chain can run from start to end in one task: one hand-over between threads for the whole
/// run instead of one per batch (each costs a thread's wake-up, which on a loaded machine is
/// longer than a small model's batch).
fn in_one_piece(cfg: &GibbsConfig, progress: Option<Progress<'_>>) -> bool {
    let tests = cfg.chains >= 2 && (cfg.convergence.is_some() || cfg.burn_in_max.is_some());
    progress.is_none() && cfg.max_seconds.is_none() && !tests
}

/// Chain `i` of a run in one piece: made by `make` from its own stream
/// ([`Rng::stream`]`(cfg.seed, i)`), `cfg.burn_in` sweeps, then `cfg.samples` tallied ones;
/// its counts of the `n` variables, or `None` if `stop()` said so between two sweeps.
fn run_one<C, E>(
    cfg: &GibbsConfig,
    n: usize,
    i: usize,
    make: impl FnOnce(usize, &mut Rng) -> Result<C, E>,
    stop: impl Fn() -> bool,
) -> Ran<E>
where
    C: Chain,
{
    let mut rng = Rng::stream(cfg.seed, i as u64);
    let mut c = match make(i, &mut rng) {
        Ok(c) => c,
        Err(e) => return Some(Err(e)),
    };
    let mut counts = vec![0u64; n];
    for s in 0..cfg.burn_in + cfg.samples {
        if stop() {
            return None;
        }
        c.step(&mut rng);
        if s >= cfg.burn_in {
            c.tally(&mut counts);
        }
    }
    Some(Ok(counts))
}

/// The marginals of a run in one piece from its chains' counts (in chain order, as the batched
/// schedule adds them).
fn whole_marginals(cfg: &GibbsConfig, n: usize, all: &[Vec<u64>]) -> Marginals {
    let k = all.len();
    let rhat = (k >= 2 && cfg.samples > 0)
        .then(|| gelman_rubin(all.iter().map(|c| c.as_slice()), cfg.samples));
    Marginals {
        probs: pooled(n, all.iter().map(|c| c.as_slice()), cfg.samples),
        samples: cfg.samples,
        chains: k,
        burn_in: cfg.burn_in,
        rhat,
    }
}

/// The marginals of `n` variables from each chain's counts over `samples` tallied sweeps:
/// the counts added in chain order (so every schedule gives the same bytes), over all chains'
/// samples.
fn pooled<'a>(n: usize, chains: impl Iterator<Item = &'a [u64]>, samples: usize) -> Vec<f64> {
    let mut probs = vec![0.0; n];
    let mut k = 0;
    for counts in chains {
        for (p, &c) in probs.iter_mut().zip(counts) {
            *p += c as f64;
        }
        k += 1;
    }
    let denom = (samples * k).max(1) as f64;
    for p in &mut probs {
        *p /= denom;
    }
    probs
}

/// Pool threads that help a run of `k` chains besides the calling thread.
fn helpers(k: usize) -> usize {
    k.min(rayon::current_num_threads()).saturating_sub(1)
}

/// [`run_chains`] when [`in_one_piece`]: every chain made, burnt in and tallied in one task. The
/// calling thread runs chains itself and pool threads help, taking chains by index as they
/// come. Chain `k` draws from its own stream whoever runs it, and the marginals add the
/// chains' counts in index order: the same bytes as the batched schedule.
fn run_whole<C, E, F>(cfg: &GibbsConfig, n: usize, make: &F) -> Result<Marginals, E>
where
    C: Chain,
    E: Send,
    F: Fn(usize, &mut Rng) -> Result<C, E> + Sync,
{
    use std::sync::Mutex;
    use std::sync::atomic::{AtomicUsize, Ordering};
    let k = cfg.chains.max(1);
    let slots: Vec<Mutex<Ran<E>>> = (0..k).map(|_| Mutex::new(None)).collect();
    let next = AtomicUsize::new(0);
    let work = || {
        loop {
            let i = next.fetch_add(1, Ordering::Relaxed);
            if i >= k {
                break;
            }
            let r = run_one(cfg, n, i, make, || false);
            *slots[i].lock().unwrap_or_else(|p| p.into_inner()) = r;
        }
    };
    // The scope waits for its helpers, even one that has not started yet (on a loaded
    // machine, a thread's wake-up): `run_chains_owned` does not.
    rayon::in_place_scope(|s| {
        for _ in 0..helpers(k) {
            s.spawn(|_| work());
        }
        work();
    });
    let mut all = Vec::with_capacity(k);
    for slot in slots {
        let r = slot.into_inner().unwrap_or_else(|p| p.into_inner());
        all.push(r.expect("every chain index is taken and run")?);
    }
    Ok(whole_marginals(cfg, n, &all))
}

/// What the threads of [`run_chains_owned`] share: the source (weakly: a helper holds it only
/// while it runs a chain), the next chain index, and each chain's result, stored by whoever
/// runs the chain to its end first (a panic kept to be raised on the calling thread).
struct Detached<T, E> {
    source: std::sync::Weak<T>,
    next: std::sync::atomic::AtomicUsize,
    /// Per chain: its result is stored (another thread running it stops at its next sweep).
    stored: Vec<std::sync::atomic::AtomicBool>,
    slots: std::sync::Mutex<Vec<Option<ChainResult<E>>>>,
}

/// A chain's counts or its refusal; `None` if it stopped before its end (or has not run).
type Ran<E> = Option<Result<Vec<u64>, E>>;

/// A chain's counts, its refusal, or its panic.
type ChainResult<E> = std::thread::Result<Result<Vec<u64>, E>>;

impl<T, E> Detached<T, E> {
    /// Runs chain `i` with the source `s` (stopping if its result is stored meanwhile) and
    /// stores the result unless one is stored already.
    fn run(&self, s: &T, i: usize, run: &impl Fn(&T, usize, &dyn Fn() -> bool) -> Ran<E>) {
        use std::sync::atomic::Ordering;
        let stop = || self.stored[i].load(Ordering::Acquire);
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run(s, i, &stop)));
        let r = match r {
            Ok(None) => return,
            Ok(Some(r)) => Ok(r),
            Err(p) => Err(p),
        };
        let mut slots = self.slots.lock().unwrap_or_else(|p| p.into_inner());
        if slots[i].is_none() {
            slots[i] = Some(r);
            self.stored[i].store(true, Ordering::Release);
        }
    }

    /// Takes chains by index and runs them until none is left (or, on a helper thread, until
    /// the run is over and the source dropped).
    fn help(&self, k: usize, run: impl Fn(&T, usize, &dyn Fn() -> bool) -> Ran<E>) {
        use std::sync::atomic::Ordering;
        loop {
            let i = self.next.fetch_add(1, Ordering::Relaxed);
            if i >= k {
                return;
            }
            let Some(s) = self.source.upgrade() else {
                return;
            };
            self.run(&s, i, &run);
        }
    }
}

/// What [`run_chains_owned`] makes its chains from: data that a run can own and share with
/// threads that outlive the call (a prepared model and its evidence).
pub trait ChainSource: Send + Sync + 'static {
    /// A chain, which may borrow the source.
    type Chain<'a>: Chain
    where
        Self: 'a;
    /// Why a chain could not be made.
    type Error: Send + 'static;
    /// Chain `k`, drawing from `rng` (its stream) to start.
    fn make(&self, k: usize, rng: &mut Rng) -> Result<Self::Chain<'_>, Self::Error>;
}

/// [`run_chains`] for chains made from `source`, which the run takes into shared ownership
/// and gives back with the marginals.
///
/// Where the run goes in one piece (no progress, no convergence test, no time limit), the
/// calling thread runs chains itself while pool threads help, each taking the next chain as
/// it comes free; once no chain is left to take, the calling thread also runs every chain a
/// helper is still running (chain `k` is a function of the source, the seed and `k`, so
/// whoever ends it first gives the same bytes; the other stops at its next sweep). The caller
/// never waits for another thread: on a busy machine a pool thread may wake, or get a core
/// back, milliseconds later, past a small model's whole run; the run costs at most its chains
/// one after the other. Otherwise this is [`run_chains`]. The same seed gives the same bytes
/// as [`run_chains`], on any number of threads.
pub fn run_chains_owned<S: ChainSource>(
    cfg: &GibbsConfig,
    n: usize,
    source: S,
) -> (std::sync::Arc<S>, Result<Marginals, S::Error>) {
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::{Arc, Mutex};
    let source = Arc::new(source);
    if !in_one_piece(cfg, None) {
        let r = run_chains(cfg, n, |k, rng| source.make(k, rng), None);
        return (source, r);
    }
    let k = cfg.chains.max(1);
    let shared = Arc::new(Detached {
        source: Arc::downgrade(&source),
        next: 0.into(),
        stored: (0..k).map(|_| AtomicBool::new(false)).collect(),
        slots: Mutex::new((0..k).map(|_| None).collect()),
    });
    for _ in 0..helpers(k) {
        let shared = Arc::clone(&shared);
        let cfg = cfg.clone();
        rayon::spawn(move || {
            shared.help(k, |s: &S, i, stop: &dyn Fn() -> bool| {
                run_one(&cfg, n, i, |i, rng| s.make(i, rng), stop)
            })
        });
    }
    let run = |s: &S, i, stop: &dyn Fn() -> bool| run_one(cfg, n, i, |i, rng| s.make(i, rng), stop);
    // The calling thread takes chains as a helper does (it holds the source, so the weak
    // reference always upgrades here).
    shared.help(k, run);
    // The chains helpers took and have not ended: run them here too.
    for i in 0..k {
        if !shared.stored[i].load(Ordering::Acquire) {
            shared.run(&source, i, &run);
        }
    }
    let results: Vec<_> = {
        let mut slots = shared.slots.lock().unwrap_or_else(|p| p.into_inner());
        slots
            .iter_mut()
            .map(|r| r.take().expect("every chain's result is stored"))
            .collect()
    };
    // A panic (a bug) is raised before any chain's refusal is returned.
    let mut made = Vec::with_capacity(k);
    for r in results {
        made.push(r.unwrap_or_else(|panic| std::panic::resume_unwind(panic)));
    }
    match made.into_iter().collect::<Result<Vec<_>, _>>() {
        Ok(all) => {
            let m = whole_marginals(cfg, n, &all);
            (source, Ok(m))
        }
        Err(e) => (source, Err(e)),
    }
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

    /// A chain of `n` coins with different biases and memory: each step redraws every coin
    /// that shows heads, so every count depends on the whole random stream of the chain.
    struct Coins(Vec<bool>);

    impl Chain for Coins {
        fn step(&mut self, rng: &mut Rng) {
            for (i, c) in self.0.iter_mut().enumerate() {
                if *c || rng.below(3) == 0 {
                    *c = rng.below(i as u32 + 2) == 0;
                }
            }
        }
        fn tally(&self, counts: &mut [u64]) {
            for (n, &c) in counts.iter_mut().zip(&self.0) {
                *n += c as u64;
            }
        }
    }

    /// [`Coins`] chains of `self.0` coins, made as the tests' `make` makes them; chain 14
    /// cannot be made, and chain 16 panics.
    struct CoinSource(usize);

    impl ChainSource for CoinSource {
        type Chain<'a> = Coins;
        type Error = usize;
        fn make(&self, i: usize, rng: &mut Rng) -> Result<Coins, usize> {
            match i {
                14 => Err(i),
                16 => panic!("chain 16"),
                _ => Ok(Coins(
                    (0..self.0)
                        .map(|j| (rng.below(2) as usize + i + j) % 2 == 0)
                        .collect(),
                )),
            }
        }
    }

    #[test]
    fn owned_runs_refuse_and_panic_on_the_calling_thread() {
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let cfg = GibbsConfig {
                chains: 16,
                ..Default::default()
            };
            let (back, r) = pool.install(|| run_chains_owned(&cfg, 5, CoinSource(5)));
            assert_eq!((back.0, r.unwrap_err()), (5, 14));
            let cfg = GibbsConfig { chains: 17, ..cfg };
            let p = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                pool.install(|| run_chains_owned(&cfg, 5, CoinSource(5)))
            }));
            assert!(p.is_err());
        }
    }

    #[test]
    fn one_piece_runs_give_the_batched_bytes_on_any_number_of_threads() {
        let make = |i: usize, rng: &mut Rng| -> Result<Coins, ()> {
            Ok(Coins(
                (0..5)
                    .map(|j| (rng.below(2) as usize + i + j) % 2 == 0)
                    .collect(),
            ))
        };
        for chains in [1, 2, 3, 5] {
            let cfg = GibbsConfig {
                samples: 250,
                burn_in: 30,
                check_every: 7,
                chains,
                seed: 11,
                ..Default::default()
            };
            assert!(in_one_piece(&cfg, None));
            let whole = run_chains(&cfg, 5, make, None).unwrap();
            // A progress callback makes the run batched (one hand-over per 7 sweeps).
            let quiet = |_: u64, _: u64| {};
            assert!(!in_one_piece(&cfg, Some(&quiet)));
            let batched = run_chains(&cfg, 5, make, Some(&quiet)).unwrap();
            let bits = |m: &Marginals| {
                let p: Vec<u64> = m.probs.iter().map(|p| p.to_bits()).collect();
                (p, m.rhat.map(f64::to_bits), m.samples, m.chains, m.burn_in)
            };
            assert_eq!(bits(&whole), bits(&batched), "{chains} chains");
            let (back, owned) = run_chains_owned(&cfg, 5, CoinSource(5));
            assert_eq!((back.0, bits(&owned.unwrap())), (5, bits(&whole)));
            assert_eq!(whole.rhat.is_some(), chains >= 2);
            for threads in [1, 3] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let m = pool.install(|| run_chains(&cfg, 5, make, None).unwrap());
                assert_eq!(bits(&m), bits(&whole), "{chains} chains, {threads} threads");
                let (_, m) = pool.install(|| run_chains_owned(&cfg, 5, CoinSource(5)));
                assert_eq!(bits(&m.unwrap()), bits(&whole), "owned, {threads} threads");
            }
            // The chains differ (each its own stream), so the counts are not one chain's
            // repeated.
            assert!(whole.probs.iter().any(|&p| p > 0.0 && p < 1.0));
        }
        // A chain that cannot be made is the run's error, in one piece as batched.
        let fail = |i: usize, _: &mut Rng| if i == 1 { Err(i) } else { Ok(Flip(false)) };
        let cfg = GibbsConfig::default();
        assert_eq!(run_chains(&cfg, 1, fail, None).unwrap_err(), 1);
        let quiet = |_: u64, _: u64| {};
        assert_eq!(run_chains(&cfg, 1, fail, Some(&quiet)).unwrap_err(), 1);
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
