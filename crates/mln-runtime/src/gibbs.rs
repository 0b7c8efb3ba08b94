//! Gibbs sampling on a ground network: single-site updates for free atoms, block updates for
//! `!` blocks, hard factors respected exactly, chains started from states satisfying the hard
//! factors (found by WalkSAT).

use crate::chains::{Chain, GibbsConfig, Marginals, Progress, run_chains};
use crate::error::InferenceError;
use crate::maxwalksat::hard_satisfying_state;
use crate::network::{AtomId, GroundNetwork};
use crate::rng::Rng;
use crate::state::State;

/// One Gibbs chain: a state and a scratch buffer for block updates.
pub struct GibbsChain<'n> {
    st: State<'n>,
    scratch: Vec<f64>,
}

impl<'n> GibbsChain<'n> {
    /// A chain from `values` (must satisfy the hard factors and blocks).
    pub fn new(net: &'n GroundNetwork, values: Vec<bool>) -> Self {
        let max_block = (0..net.n_blocks())
            .map(|b| net.block(b).len())
            .max()
            .unwrap_or(0);
        GibbsChain {
            st: State::new(net, values),
            scratch: vec![0.0; max_block],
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

impl Chain for GibbsChain<'_> {
    #[inline]
    fn step(&mut self, rng: &mut Rng) {
        let net = self.st.net;
        for &a in net.free_atoms() {
            self.update_atom(a, rng);
        }
        for b in 0..net.n_blocks() {
            self.update_block(b, rng);
        }
    }

    fn tally(&self, counts: &mut [u64]) {
        for (c, &v) in counts.iter_mut().zip(&self.st.value) {
            *c += v as u64;
        }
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
