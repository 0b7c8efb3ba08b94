//! RANSAC (Fischler & Bolles 1981) with least-squares refits of the winning model.
//!
//! One driver ([`ransac`]) for every model: hypotheses from minimal samples drawn by a seeded
//! PCG generator (same seed, same result on every platform), scored by inlier count in
//! parallel batches, an adaptive iteration count from the best inlier ratio so far
//! (`N = ln(1 - confidence) / ln(1 - w^s)`), then alternate least-squares refit and inlier
//! recount on the winner.

mod models;
mod plane_fast;

pub use models::{Circle, Cylinder, Line, Plane, Sphere, fit_circle_2d};
pub use plane_fast::fit_plane;

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;

/// The data a model is fitted to: points, optional normals, and the indices to use.
#[derive(Clone, Copy)]
pub struct Data<'a> {
    /// All points of the cloud.
    pub points: &'a [[f32; 3]],
    /// Unit normals, parallel to `points` (needed by the cylinder model).
    pub normals: Option<&'a [[f32; 3]]>,
    /// The candidate points (indices into `points`); all must be finite.
    pub indices: &'a [u32],
}

/// A geometric model that RANSAC can fit.
pub trait Model: Sized + Clone + Send + Sync {
    /// Size of a minimal sample.
    const SAMPLE: usize;
    /// A model through a minimal sample, if the sample is not degenerate.
    fn from_sample(data: &Data, sample: &[u32]) -> Option<Self>;
    /// Distance of point `i` from the model (infinity when its normal disagrees).
    fn residual(&self, data: &Data, i: u32) -> f64;
    /// Whether point `i` is an inlier: `residual <= threshold`, which models may answer with
    /// less work (the cheap test first).
    #[inline]
    fn inlier(&self, data: &Data, i: u32, threshold: f64) -> bool {
        self.residual(data, i) <= threshold
    }
    /// Least-squares model of the given inliers.
    fn refit(data: &Data, inliers: &[u32]) -> Option<Self>;
}

/// RANSAC settings.
#[derive(Debug, Clone, Copy)]
pub struct RansacParams {
    /// Inlier distance threshold (metres).
    pub threshold: f64,
    /// Hard cap on hypotheses.
    pub max_iterations: usize,
    /// Hypotheses always tried, however good the first ones look.
    pub min_iterations: usize,
    /// Wanted probability of drawing one all-inlier sample (adaptive stop).
    pub confidence: f64,
    /// Seed of the sample generator.
    pub seed: u64,
    /// Least-squares refit rounds on the winner.
    pub refits: usize,
}

impl Default for RansacParams {
    fn default() -> Self {
        RansacParams {
            threshold: 0.01,
            max_iterations: 1000,
            min_iterations: 32,
            confidence: 0.999,
            seed: 0x5eed,
            refits: 3,
        }
    }
}

/// A fitted model, its inliers and the number of hypotheses tried.
#[derive(Debug, Clone)]
pub struct Fit<M> {
    /// The refitted model.
    pub model: M,
    /// Indices (into `Data::points`) within the threshold.
    pub inliers: Vec<u32>,
    /// Hypotheses evaluated.
    pub iterations: usize,
}

/// Hypotheses evaluated per parallel batch.
const BATCH: usize = 16;

/// The inlier count of `m` if it exceeds `beat`; otherwise some count `<= beat` (scoring stops
/// once more than `n - beat` points have missed, as the hypothesis can no longer win).
fn count_beating<M: Model>(m: &M, data: &Data, thr: f64, beat: usize) -> usize {
    let n = data.indices.len();
    let max_misses = n.saturating_sub(beat);
    let mut misses = 0;
    for &i in data.indices {
        if !m.inlier(data, i, thr) {
            misses += 1;
            if misses >= max_misses {
                return n - misses;
            }
        }
    }
    n - misses
}

fn inliers_of<M: Model>(m: &M, data: &Data, thr: f64) -> Vec<u32> {
    data.indices
        .iter()
        .copied()
        .filter(|&i| m.inlier(data, i, thr))
        .collect()
}

/// Fits model `M` to `data`; `None` when there are fewer points than a sample or no sample
/// gave a model.
pub fn ransac<M: Model>(data: &Data, params: &RansacParams) -> Option<Fit<M>> {
    ransac_with(data, params, |_: &M| true)
}

/// [`ransac`] keeping only hypotheses (and refits) that `accept` admits, such as radii in a
/// plausible range.
pub fn ransac_with<M: Model>(
    data: &Data,
    params: &RansacParams,
    accept: impl Fn(&M) -> bool + Sync,
) -> Option<Fit<M>> {
    let n = data.indices.len();
    if n < M::SAMPLE || n == 0 {
        return None;
    }
    let mut rng = Pcg64Mcg::seed_from_u64(params.seed);
    let mut best: Option<(M, usize)> = None;
    let mut needed = params.max_iterations.max(1);
    let mut it = 0usize;
    let parallel = n >= 20_000;
    let mut sample = vec![0u32; M::SAMPLE];
    while it < needed.min(params.max_iterations) {
        let batch = BATCH.min(params.max_iterations - it);
        let mut hyps = Vec::with_capacity(batch);
        for _ in 0..batch {
            draw(&mut rng, data.indices, &mut sample);
            if let Some(m) = M::from_sample(data, &sample).filter(|m| accept(m)) {
                hyps.push(m);
            }
        }
        it += batch;
        // Only a count above the best so far can matter (the best only grows).
        let beat = best.as_ref().map_or(0, |b| b.1);
        let score = |m: &M| count_beating(m, data, params.threshold, beat);
        let scores: Vec<usize> = if parallel {
            hyps.par_iter().map(score).collect()
        } else {
            hyps.iter().map(score).collect()
        };
        for (m, s) in hyps.into_iter().zip(scores) {
            if best.as_ref().is_none_or(|(_, b)| s > *b) {
                best = Some((m, s));
            }
        }
        if let Some((_, b)) = &best {
            let w = *b as f64 / n as f64;
            needed = adaptive_iterations(w, M::SAMPLE, params.confidence)
                .clamp(params.min_iterations, params.max_iterations);
        }
    }
    let (mut model, _) = best?;
    let mut inl = inliers_of(&model, data, params.threshold);
    for _ in 0..params.refits {
        if inl.len() < M::SAMPLE {
            break;
        }
        let Some(m2) = M::refit(data, &inl) else {
            break;
        };
        let inl2 = inliers_of(&m2, data, params.threshold);
        if inl2.len() < inl.len() {
            break;
        }
        let same = inl2.len() == inl.len();
        model = m2;
        inl = inl2;
        if same {
            break;
        }
    }
    Some(Fit {
        model,
        inliers: inl,
        iterations: it,
    })
}

/// Hypotheses needed to draw an all-inlier sample of size `s` with probability `confidence`
/// when a share `w` of the points are inliers.
pub fn adaptive_iterations(w: f64, s: usize, confidence: f64) -> usize {
    let ws = w.clamp(0.0, 1.0).powi(s as i32);
    if ws >= 1.0 - 1e-12 {
        return 1;
    }
    if ws <= 1e-12 {
        return usize::MAX;
    }
    let k = (1.0 - confidence).ln() / (1.0 - ws).ln();
    if k.is_finite() {
        k.ceil().max(1.0) as usize
    } else {
        usize::MAX
    }
}

fn draw(rng: &mut Pcg64Mcg, from: &[u32], out: &mut [u32]) {
    let n = from.len();
    for k in 0..out.len() {
        // Rejection keeps the sample free of repeats; samples are tiny, so this is cheap.
        let mut tries = 0;
        loop {
            let c = from[rng.random_range(0..n)];
            tries += 1;
            if !out[..k].contains(&c) || tries > 16 {
                out[k] = c;
                break;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn adaptive_count() {
        assert_eq!(adaptive_iterations(1.0, 3, 0.99), 1);
        let k = adaptive_iterations(0.5, 3, 0.99);
        assert!((30..40).contains(&k), "{k}");
        assert_eq!(adaptive_iterations(0.0, 3, 0.99), usize::MAX);
    }
}
