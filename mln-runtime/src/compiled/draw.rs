//! The draws of a generated sampler: single atoms (logistic, precomputed thresholds) and
//! blocks (with memoised exponentials).

use crate::rng::Rng;

/// Resamples a single atom whose log-odds are `d` (energy with the atom true minus with it
/// false): the same draw as the interpreted [`crate::GibbsChain`].
#[inline(always)]
pub fn draw_logistic(rng: &mut Rng, d: f64) -> bool {
    rng.next_f64() * (1.0 + (-d).exp()) < 1.0
}

/// `P(true)` as a 64-bit threshold for [`draw_threshold`]: the precomputed form of
/// [`draw_logistic`] for log-odds known in advance.
pub fn threshold(d: f64) -> u64 {
    let p = 1.0 / (1.0 + (-d).exp());
    if p >= 1.0 {
        u64::MAX
    } else if p <= 0.0 || p.is_nan() {
        0
    } else {
        (p * 18_446_744_073_709_551_616.0) as u64
    }
}

/// True with the probability that `t` encodes (see [`threshold`]).
#[inline(always)]
pub fn draw_threshold(rng: &mut Rng, t: u64) -> bool {
    rng.next_u64() < t
}

/// `P(true)` as a 32-bit threshold for [`draw_threshold32`] (resolution 2^-32: half the table
/// memory of [`threshold`], which keeps the tables of large models in cache).
pub fn threshold32(d: f64) -> u32 {
    let p = 1.0 / (1.0 + (-d).exp());
    if p.is_nan() || p <= 0.0 {
        0
    } else {
        // Round to the nearest representable probability; 1 - 2^-32 stands for certainty.
        (p * 4_294_967_296.0).round().min(u32::MAX as f64) as u32
    }
}

/// True with the probability that `t` encodes (see [`threshold32`]): one 64-bit draw, whose
/// high half is compared.
#[inline(always)]
pub fn draw_threshold32(rng: &mut Rng, t: u32) -> bool {
    ((rng.next_u64() >> 32) as u32) < t
}

/// The generator of a sweep's single-atom fast paths: wyrand (Wang Yi's), a one-word state
/// that moves by an addition, and one 64x64->128-bit multiply per draw, against the four words
/// and eleven operations of the chain's [`Rng`] (xoshiro256++). A sweep seeds it with one draw
/// of the chain's generator, so the chain stays a function of its seed; streams of two sweeps
/// overlap only if their seeds lie within a sweep's draws of each other on wyrand's Weyl
/// sequence (probability about `draws / 2^63`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SweepRng(u64);

impl SweepRng {
    /// The generator of one sweep, seeded from the chain's generator.
    #[inline(always)]
    pub fn new(rng: &mut Rng) -> Self {
        SweepRng(rng.next_u64())
    }

    /// The next 64 random bits.
    #[inline(always)]
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0xa076_1d64_78bd_642f);
        let t = (self.0 as u128) * ((self.0 ^ 0xe703_7ed1_a0b4_28db) as u128);
        ((t >> 64) as u64) ^ (t as u64)
    }

    /// True with the probability that `t` encodes (see [`threshold32`]), like
    /// [`draw_threshold32`], against the draw's low half: the output is the two halves of
    /// the product xored, so the low half is the xor of the high and low words' low halves
    /// (one `xor` of 32-bit registers, no shifts).
    #[inline(always)]
    pub fn draw32(&mut self, t: u32) -> bool {
        (self.next_u64() as u32) < t
    }
}

/// Picks one value of a block from per-value log-weights `energy` (`-inf` = infeasible);
/// returns `None` when no value is feasible. Same scheme as the interpreted block update.
pub fn draw_block(rng: &mut Rng, energy: &mut [f64]) -> Option<usize> {
    let max = energy.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if max == f64::NEG_INFINITY {
        return None;
    }
    let mut z = 0.0;
    for e in energy.iter_mut() {
        *e = (*e - max).exp();
        z += *e;
    }
    pick_weighted(rng, energy, z)
}

/// The first index of the largest value of `energy` that is not `-inf` (the most probable value of
/// a block, state of a cluster); `None` when every value is `-inf` (infeasible).
#[inline]
pub fn argmax_feasible(energy: &[f64]) -> Option<usize> {
    let mut best: Option<usize> = None;
    for (j, &e) in energy.iter().enumerate() {
        if e > f64::NEG_INFINITY && best.is_none_or(|b| e > energy[b]) {
            best = Some(j);
        }
    }
    best
}

/// [`draw_block`] with memoised exponentials: `memo` holds, per value, the last energy seen
/// (as bits) and its `exp`, so a value whose energy did not change since the block's last update
/// takes no `exp`. Unnormalised `exp`s are used while the largest energy lies within
/// `[-600, 600]`; outside that range (or if `memo` is too short) this is [`draw_block`].
#[inline]
pub fn draw_block_memo(rng: &mut Rng, energy: &mut [f64], memo: &mut [[f64; 2]]) -> Option<usize> {
    let max = energy.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !(-600.0..=600.0).contains(&max) || memo.len() < energy.len() {
        return draw_block(rng, energy);
    }
    let mut z = 0.0;
    for (e, m) in energy.iter_mut().zip(memo.iter_mut()) {
        if e.to_bits() != m[0].to_bits() {
            m[0] = *e;
            m[1] = e.exp();
        }
        *e = m[1];
        z += *e;
    }
    pick_weighted(rng, energy, z)
}

/// Picks one value of a block from per-value weights by chunks of four (products of `exp`
/// factors, see [`BlockProducts`](super::BlockProducts); 0 = infeasible, as the padding of the
/// last chunk), drawing from the sweep's generator; `None` when every weight is 0. The total
/// and a chunk's sum are taken in `f32` (the total lane by lane, in two accumulators: whole
/// vector additions, two short chains instead of one scalar chain through every chunk), the
/// walk in `f64`.
#[inline]
pub fn draw_product(w: &mut SweepRng, weights: &[[f32; 4]]) -> Option<usize> {
    let sum4 = |c: &[f32; 4]| ((c[0] + c[1]) + (c[2] + c[3])) as f64;
    let (mut a, mut b) = ([0f32; 4], [0f32; 4]);
    let pairs = weights.chunks_exact(2);
    let last = pairs.remainder();
    for p in pairs {
        for k in 0..4 {
            a[k] += p[0][k];
            b[k] += p[1][k];
        }
    }
    if let [x] = last {
        for k in 0..4 {
            a[k] += x[k];
        }
    }
    let z = (((a[0] + b[0]) + (a[1] + b[1])) + ((a[2] + b[2]) + (a[3] + b[3]))) as f64;
    if z.is_nan() || z <= 0.0 {
        return None;
    }
    let u = (w.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
    let mut u = u * z;
    // Chunk by chunk, then within the chunk: a quarter of the dependent subtractions of a
    // value-by-value walk (each chunk's sum does not wait for `u`).
    for (ci, c) in weights.iter().enumerate() {
        let s = sum4(c);
        if u < s {
            let mut pick = None;
            for (k, &p) in c.iter().enumerate() {
                if p > 0.0 {
                    pick = Some(4 * ci + k);
                    if u < p as f64 {
                        break;
                    }
                    u -= p as f64;
                }
            }
            return pick;
        }
        u -= s;
    }
    // Rounding carried `u` past the end: the last value that can be drawn.
    weights.as_flattened().iter().rposition(|&p| p > 0.0)
}

/// Draws index `i` with probability `weights[i] / z` (`z` the sum of the weights); `None` if
/// every weight is 0.
#[inline]
fn pick_weighted(rng: &mut Rng, weights: &[f64], z: f64) -> Option<usize> {
    let mut u = rng.next_f64() * z;
    let mut pick = None;
    for (i, &p) in weights.iter().enumerate() {
        if p > 0.0 {
            pick = Some(i);
            if u < p {
                break;
            }
            u -= p;
        }
    }
    pick
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn block_memo_draws_like_block() {
        // Frequencies of the memoised draw (the memo reused across calls, values changing
        // between them) match the block's probabilities; -inf values are never drawn.
        let mut rng = Rng::new(5);
        let mut memo = vec![[0.0, 1.0]; 3];
        let mut hits = [[0u32; 3]; 2];
        for k in 0..40_000 {
            let e = if k % 2 == 0 {
                [0.0, 1.0, f64::NEG_INFINITY]
            } else {
                [2.0, 0.0, 0.5]
            };
            let mut s = e;
            let j = draw_block_memo(&mut rng, &mut s, &mut memo).unwrap();
            hits[k % 2][j] += 1;
        }
        let p1 = 1.0 / (1.0 + 1f64.exp());
        assert!((hits[0][0] as f64 / 20_000.0 - p1).abs() < 0.02);
        assert_eq!(hits[0][2], 0);
        let z = 2f64.exp() + 1.0 + 0.5f64.exp();
        assert!((hits[1][0] as f64 / 20_000.0 - 2f64.exp() / z).abs() < 0.02);
        // Out of the memo's range: the plain draw.
        let mut s = [1000.0, f64::NEG_INFINITY];
        assert_eq!(draw_block_memo(&mut rng, &mut s, &mut memo), Some(0));
        let mut s = [f64::NEG_INFINITY; 2];
        assert_eq!(draw_block_memo(&mut rng, &mut s, &mut memo), None);
    }

    #[test]
    fn product_draws_follow_the_weights() {
        let mut w = SweepRng::new(&mut Rng::new(8));
        // Odd lengths (the running sums' remainder), a zero weight never drawn.
        for weights in [
            vec![1.0f32, 3.0, 0.0, 0.5, 2.0],
            vec![0.25, 0.0, 0.0, 0.25, 0.5, 1.0, 1e-3, 2.0, 4.0],
        ] {
            let z: f32 = weights.iter().sum();
            let mut hits = vec![0u32; weights.len()];
            for _ in 0..100_000 {
                let mut chunks = vec![[0f32; 4]; weights.len().div_ceil(4)];
                chunks.as_flattened_mut()[..weights.len()].copy_from_slice(&weights);
                hits[draw_product(&mut w, &chunks).unwrap()] += 1;
            }
            for (h, p) in hits.iter().zip(&weights) {
                let f = *h as f64 / 100_000.0;
                assert!((f - (p / z) as f64).abs() < 0.006, "{hits:?} {weights:?}");
                assert_eq!(*p == 0.0, *h == 0);
            }
        }
        assert_eq!(draw_product(&mut w, &[[0.0; 4]]), None);
        assert_eq!(draw_product(&mut w, &[]), None);
        assert_eq!(
            draw_product(&mut w, &[[0.0; 4], [0.0, 7.0, 0.0, 0.0]]),
            Some(5)
        );
    }

    #[test]
    fn sweep_rng_draws_at_the_threshold_and_repeats_for_a_seed() {
        let mut w = SweepRng::new(&mut Rng::new(3));
        let mut again = SweepRng::new(&mut Rng::new(3));
        for p in [0.0f64, 0.02, 0.5, 0.9, 1.0] {
            let t = threshold32((p / (1.0 - p)).ln());
            let hits = (0..100_000).filter(|_| w.draw32(t)).count();
            assert!((hits as f64 / 100_000.0 - p).abs() < 0.006, "{p}: {hits}");
            (0..100_000).for_each(|_| {
                again.draw32(t);
            });
        }
        assert_eq!(w, again);
        // Bits: each of the 64 is set about half the time.
        let mut ones = [0u32; 64];
        for _ in 0..20_000 {
            let x = w.next_u64();
            for (b, o) in ones.iter_mut().enumerate() {
                *o += ((x >> b) & 1) as u32;
            }
        }
        assert!(
            ones.iter().all(|&o| (9_600..10_400).contains(&o)),
            "{ones:?}"
        );
        assert_ne!(
            SweepRng::new(&mut Rng::new(4)),
            SweepRng::new(&mut Rng::new(3))
        );
    }

    #[test]
    fn thresholds() {
        assert_eq!(threshold(f64::INFINITY), u64::MAX);
        assert_eq!(threshold(f64::NEG_INFINITY), 0);
        let t = threshold(0.0);
        assert!((t as f64 / 2f64.powi(64) - 0.5).abs() < 1e-12);
    }
}
