//! The chain, the sweep-by-sweep [`Sampler`] and the inference entry points of a generated
//! model, once for every model: the generated code implements [`CompiledSampler`] on its
//! prepared evidence (`__Ground`) and keeps only what depends on the model (the sweep, ICM, the
//! MAP start, the tally, the typed `Model`, `Marginals` and `World`).

use crate::{Chain, ChainSource, GibbsConfig, Marginals, Rng, run_chains, run_chains_owned};

/// What a generated model's prepared evidence can do: the model-shaped part of a Gibbs chain.
///
/// Implemented by the code [`mln!`](crate::mln) generates, on its `__Ground`; the runtime's
/// [`Sampler`], chain, [`marginals`] and [`map_state`] drive it. Every method is the generated
/// function of the same name, so the behaviour (and the random stream) is the generated code's.
pub trait CompiledSampler: Sync {
    /// A chain's world: the values of the query predicates' unknown atoms.
    type State: Clone + Send;

    /// Unknown atoms: atom updates per sweep, and the length of a tally.
    fn unknown_atoms(&self) -> usize;
    /// The length of the scratch energies a sweep or ICM pass needs (the largest block, or
    /// `2^size` of the largest hard cluster).
    fn scratch_len(&self) -> usize;
    /// Whether the model has query `!` blocks, whose atoms keep a memo of their last energy
    /// (see [`draw_block_memo`](super::draw_block_memo)).
    fn has_blocks(&self) -> bool;
    /// A random world (evidence atoms at their values), drawn from `rng`.
    fn random_state(&self, rng: &mut Rng) -> Self::State;
    /// One sweep: every unknown atom (block, hard cluster) resampled once.
    fn sweep(
        &self,
        st: &mut Self::State,
        scratch: &mut [f64],
        memo: &mut [[f64; 2]],
        rng: &mut Rng,
    );
    /// One pass of iterated conditional modes (each atom, block or cluster to its most
    /// probable value given the rest); true if something changed.
    fn icm(&self, st: &mut Self::State, scratch: &mut [f64]) -> bool;
    /// Sets `st` to the most probable value of every atom (block) under marginals `probs`.
    fn set_from_marginals(&self, st: &mut Self::State, probs: &[f64]);
    /// Adds 1 to `counts[i]` for every unknown atom `i` true in `st`.
    fn tally(&self, st: &Self::State, counts: &mut [u64]);
}

/// A chain's buffers besides its state: the scratch energies and the block atoms' memo.
fn buffers<G: CompiledSampler>(g: &G) -> (Vec<f64>, Vec<[f64; 2]>) {
    let scratch = vec![0.0; g.scratch_len()];
    let memo = if g.has_blocks() {
        vec![[0.0, 1.0]; g.unknown_atoms()]
    } else {
        Vec::new()
    };
    (scratch, memo)
}

/// One Gibbs chain of a compiled model, for [`run_chains`] and [`run_chains_owned`].
pub struct CompiledChain<'g, G: CompiledSampler> {
    g: &'g G,
    st: G::State,
    scratch: Vec<f64>,
    memo: Vec<[f64; 2]>,
}

impl<'g, G: CompiledSampler> CompiledChain<'g, G> {
    /// A chain from a random world, after a few sweeps that let the hard formulas settle
    /// before burn-in counts.
    fn new(g: &'g G, rng: &mut Rng) -> Self {
        let (scratch, memo) = buffers(g);
        let mut c = CompiledChain {
            g,
            st: g.random_state(rng),
            scratch,
            memo,
        };
        for _ in 0..3 {
            c.step(rng);
        }
        c
    }
}

impl<G: CompiledSampler> Chain for CompiledChain<'_, G> {
    #[inline]
    fn step(&mut self, rng: &mut Rng) {
        self.g
            .sweep(&mut self.st, &mut self.scratch, &mut self.memo, rng);
    }

    fn tally(&self, counts: &mut [u64]) {
        self.g.tally(&self.st, counts);
    }
}

/// One Gibbs chain of a compiled model, driven sweep by sweep (benchmarks, custom
/// schedules): what a generated model's `Model::sampler` returns.
pub struct Sampler<G: CompiledSampler> {
    g: G,
    st: G::State,
    scratch: Vec<f64>,
    memo: Vec<[f64; 2]>,
    rng: Rng,
}

impl<G: CompiledSampler> Sampler<G> {
    /// A chain on the prepared evidence `g`, seeded with `seed`, after the settling sweeps of
    /// every chain.
    pub fn new(g: G, seed: u64) -> Self {
        let mut rng = Rng::new(seed);
        let (st, scratch, memo) = {
            let c = CompiledChain::new(&g, &mut rng);
            (c.st, c.scratch, c.memo)
        };
        Sampler {
            g,
            st,
            scratch,
            memo,
            rng,
        }
    }

    /// One sweep: every unknown atom (block, hard cluster) resampled once.
    #[inline]
    pub fn sweep(&mut self) {
        self.g.sweep(
            &mut self.st,
            &mut self.scratch,
            &mut self.memo,
            &mut self.rng,
        );
    }

    /// Unknown atoms, i.e. atom updates per sweep.
    pub fn unknown_atoms(&self) -> usize {
        self.g.unknown_atoms()
    }

    /// Adds the current state of every unknown atom to `counts` (length
    /// [`Sampler::unknown_atoms`]).
    pub fn tally(&self, counts: &mut [u64]) {
        self.g.tally(&self.st, counts);
    }
}

/// Gibbs marginals of every unknown atom of `g` on the shared chain schedule
/// ([`run_chains`]: `cfg.chains` chains seeded by `cfg.seed`).
pub fn marginals<G: CompiledSampler>(g: &G, cfg: &GibbsConfig) -> Marginals {
    let r: Result<_, std::convert::Infallible> = run_chains(
        cfg,
        g.unknown_atoms(),
        |_, rng| Ok(CompiledChain::new(g, rng)),
        None,
    );
    match r {
        Ok(m) => m,
        Err(e) => match e {},
    }
}

/// A generated model's prepared evidence is what a run can own and make its chains from.
impl<G: CompiledSampler + Send + 'static> ChainSource for G {
    type Chain<'a> = CompiledChain<'a, G>;
    type Error = std::convert::Infallible;
    fn make(&self, _: usize, rng: &mut Rng) -> Result<CompiledChain<'_, G>, Self::Error> {
        Ok(CompiledChain::new(self, rng))
    }
}

/// [`marginals`] of prepared evidence that the run takes into shared ownership, given back
/// with them: the same bytes, but the calling thread never waits for a pool thread
/// ([`run_chains_owned`]), so a small model's run costs at most its chains one after the other
/// on a busy machine (what a generated model's `Model::gibbs` runs).
pub fn marginals_owned<G: CompiledSampler + Send + 'static>(
    g: G,
    cfg: &GibbsConfig,
) -> (std::sync::Arc<G>, Marginals) {
    let n = g.unknown_atoms();
    match run_chains_owned(cfg, n, g) {
        (g, Ok(m)) => (g, m),
        (_, Err(e)) => match e {},
    }
}

/// The schedule of a generated model's `Model::map`: a short marginal run, one chain.
pub fn map_schedule() -> GibbsConfig {
    GibbsConfig {
        samples: 500,
        burn_in: 100,
        chains: 1,
        ..GibbsConfig::default()
    }
}

/// A most probable world of `g`: Gibbs marginals under `cfg`, rounded from a random world
/// seeded by `cfg.seed`, then iterated conditional modes to a local optimum (at most 100
/// passes).
pub fn map_state<G: CompiledSampler>(g: &G, cfg: &GibbsConfig) -> G::State {
    let raw = marginals(g, cfg);
    let mut rng = Rng::new(cfg.seed);
    let mut st = g.random_state(&mut rng);
    let mut scratch = vec![0.0; g.scratch_len()];
    g.set_from_marginals(&mut st, &raw.probs);
    for _ in 0..100 {
        if !g.icm(&mut st, &mut scratch) {
            break;
        }
    }
    st
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A toy compiled model: independent atoms, atom `i` true with probability
    /// `1 / (1 + e^-w_i)`; a sweep draws each once, ICM sets each to its likelier value.
    struct Independent {
        w: Vec<f64>,
    }

    impl CompiledSampler for Independent {
        type State = Vec<u8>;
        fn unknown_atoms(&self) -> usize {
            self.w.len()
        }
        fn scratch_len(&self) -> usize {
            1
        }
        fn has_blocks(&self) -> bool {
            false
        }
        fn random_state(&self, rng: &mut Rng) -> Vec<u8> {
            self.w.iter().map(|_| rng.below(2) as u8).collect()
        }
        fn sweep(
            &self,
            st: &mut Vec<u8>,
            scratch: &mut [f64],
            memo: &mut [[f64; 2]],
            rng: &mut Rng,
        ) {
            assert_eq!((scratch.len(), memo.len()), (1, 0));
            for (s, &w) in st.iter_mut().zip(&self.w) {
                *s = super::super::draw_logistic(rng, w) as u8;
            }
        }
        fn icm(&self, st: &mut Vec<u8>, _: &mut [f64]) -> bool {
            let mut changed = false;
            for (s, &w) in st.iter_mut().zip(&self.w) {
                let v = (w > 0.0) as u8;
                changed |= *s != v;
                *s = v;
            }
            changed
        }
        fn set_from_marginals(&self, st: &mut Vec<u8>, probs: &[f64]) {
            for (s, &p) in st.iter_mut().zip(probs) {
                *s = (p >= 0.5) as u8;
            }
        }
        fn tally(&self, st: &Vec<u8>, counts: &mut [u64]) {
            for (c, &s) in counts.iter_mut().zip(st) {
                *c += s as u64;
            }
        }
    }

    fn toy() -> Independent {
        Independent {
            w: vec![-2.0, -0.5, 0.0, 0.7, 3.0],
        }
    }

    #[test]
    fn marginals_match_the_exact_probabilities() {
        let g = toy();
        let cfg = GibbsConfig {
            samples: 20_000,
            burn_in: 10,
            chains: 2,
            seed: 5,
            ..GibbsConfig::default()
        };
        let m = marginals(&g, &cfg);
        assert_eq!(m.probs.len(), 5);
        for (&p, &w) in m.probs.iter().zip(&g.w) {
            let exact = 1.0 / (1.0 + (-w).exp());
            assert!((p - exact).abs() < 0.015, "{p} vs {exact}");
        }
        // The same seed gives the same bits, owned or borrowed, batched or in one piece.
        assert_eq!(marginals(&g, &cfg), m);
        let (_, owned) = marginals_owned(toy(), &cfg);
        assert_eq!(owned, m);
        let batched = GibbsConfig {
            max_seconds: Some(1e9),
            ..cfg.clone()
        };
        assert_eq!(marginals_owned(toy(), &batched).1, m);
    }

    #[test]
    fn the_sampler_is_a_chain_after_its_settling_sweeps() {
        let g = toy();
        let mut s = Sampler::new(toy(), 3);
        // The chain the sampler starts from: a random world, then three sweeps.
        let mut rng = Rng::new(3);
        let mut st = g.random_state(&mut rng);
        for _ in 0..4 {
            g.sweep(&mut st, &mut [0.0], &mut [], &mut rng);
        }
        s.sweep();
        let mut counts = vec![0; s.unknown_atoms()];
        s.tally(&mut counts);
        let expected: Vec<u64> = st.iter().map(|&v| v as u64).collect();
        assert_eq!(counts, expected);
    }

    #[test]
    fn map_state_is_the_likelier_value_of_every_atom() {
        let st = map_state(&toy(), &map_schedule());
        assert_eq!(st, vec![0, 0, 0, 1, 1]);
    }
}
