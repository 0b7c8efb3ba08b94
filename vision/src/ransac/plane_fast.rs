//! The support-plane RANSAC on whole captures: the generic driver's algorithm with the hot
//! loop made cheap. Candidates are copied once into column arrays so counting vectorises;
//! hypotheses are scored on an even subsample of at most `SCORE_POINTS` points; the winner is
//! counted on all points, then improved by local optimisation (least-squares refits on the
//! inliers at the threshold and at tighter ones, kept only while the full count grows).

use super::{Fit, Plane, RansacParams, adaptive_iterations, draw};
use crate::geom::{Moments, V3, normal_and_curvature};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;

/// Hypotheses are scored on this many points at most.
const SCORE_POINTS: usize = 40_000;

struct Columns {
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
}

impl Columns {
    fn count(&self, p: &Plane, t: f32) -> usize {
        self.counts_n::<1>(std::slice::from_ref(p), t, true)[0]
    }

    /// The inlier counts of several planes, in one pass over the points per six planes (the
    /// local optimisation and the climb count a few candidates of the same model at a time).
    fn counts(&self, ps: &[Plane], t: f32, par: bool) -> Vec<usize> {
        match ps.len() {
            0 => Vec::new(),
            1 => self.counts_n::<1>(ps, t, par),
            2 => self.counts_n::<2>(ps, t, par),
            3 => self.counts_n::<3>(ps, t, par),
            4 => self.counts_n::<4>(ps, t, par),
            5 => self.counts_n::<5>(ps, t, par),
            6 => self.counts_n::<6>(ps, t, par),
            _ => ps.chunks(6).flat_map(|c| self.counts(c, t, par)).collect(),
        }
    }

    /// The counts of the `N` planes `ps`; with `par`, chunks of the points in parallel on
    /// large clouds.
    fn counts_n<const N: usize>(&self, ps: &[Plane], t: f32, par: bool) -> Vec<usize> {
        let mut cf = [[0.0f32; 4]; N];
        for (c, p) in cf.iter_mut().zip(ps) {
            *c = [
                p.normal.x as f32,
                p.normal.y as f32,
                p.normal.z as f32,
                p.d as f32,
            ];
        }
        let chunk = 16_384;
        let count_range = |lo: usize, hi: usize| {
            // Zipped slices without bounds checks and u32 accumulators: this vectorises.
            let (xs, ys, zs) = (&self.x[lo..hi], &self.y[lo..hi], &self.z[lo..hi]);
            let mut n = [0u32; N];
            for ((x, y), z) in xs.iter().zip(ys).zip(zs) {
                for k in 0..N {
                    let [a, b, c, d] = cf[k];
                    n[k] += ((a * x + b * y + c * z + d).abs() <= t) as u32;
                }
            }
            n
        };
        let len = self.x.len();
        let add = |mut a: [u32; N], b: [u32; N]| {
            for k in 0..N {
                a[k] += b[k];
            }
            a
        };
        let n = if par && len > 4 * chunk {
            (0..len.div_ceil(chunk))
                .into_par_iter()
                .map(|k| count_range(k * chunk, ((k + 1) * chunk).min(len)))
                .reduce(|| [0; N], add)
        } else {
            count_range(0, len)
        };
        n.iter().map(|&c| c as usize).collect()
    }

    /// Least-squares planes of the points within each threshold of `ts` of `p`, in one pass
    /// (`None` for fewer than 3 points).
    fn refits(&self, p: &Plane, ts: &[f32]) -> Vec<Option<Plane>> {
        let (a, b, c, d) = (
            p.normal.x as f32,
            p.normal.y as f32,
            p.normal.z as f32,
            p.d as f32,
        );
        let mut ms = vec![Moments::default(); ts.len()];
        for k in 0..self.x.len() {
            let (x, y, z) = (self.x[k], self.y[k], self.z[k]);
            let r = (a * x + b * y + c * z + d).abs();
            for (m, &t) in ms.iter_mut().zip(ts) {
                if r <= t {
                    m.add([x as f64, y as f64, z as f64]);
                }
            }
        }
        ms.iter()
            .map(|m| {
                if m.n < 3.0 {
                    return None;
                }
                let (n, _) = normal_and_curvature(&m.covariance());
                Some(Plane {
                    normal: n,
                    d: -n.dot(&m.mean()),
                })
            })
            .collect()
    }

    /// Mean of the points within `t` of `p`.
    fn centre(&self, p: &Plane, t: f32) -> Option<V3> {
        let (a, b, c, d) = (
            p.normal.x as f32,
            p.normal.y as f32,
            p.normal.z as f32,
            p.d as f32,
        );
        let mut s = V3::zeros();
        let mut n = 0usize;
        for k in 0..self.x.len() {
            let (x, y, z) = (self.x[k], self.y[k], self.z[k]);
            if (a * x + b * y + c * z + d).abs() <= t {
                s += V3::new(x as f64, y as f64, z as f64);
                n += 1;
            }
        }
        (n > 0).then(|| s / n as f64)
    }
}

/// Greedy coordinate ascent of the inlier count from `model`, steps halving when stuck (on
/// one thread).
fn climb(
    all: &Columns,
    mut model: Plane,
    mut count: usize,
    t: f32,
    step_deg: f64,
    step_d: f64,
    centre: &V3,
) -> (Plane, usize) {
    let (u, v) = crate::geom::plane_frame(&model.normal);
    let mut step_a = step_deg.to_radians();
    let mut step_d = step_d;
    let mut evals = 0;
    while evals < 60 && step_a > 0.005f64.to_radians() {
        let mut improved = false;
        let moves: [(V3, f64); 6] = [
            (u, 0.0),
            (-u, 0.0),
            (v, 0.0),
            (-v, 0.0),
            (V3::zeros(), 1.0),
            (V3::zeros(), -1.0),
        ];
        let offset = model.signed_distance(centre);
        // The moves are tried in order, each from the model as the earlier ones left it. All
        // the remaining ones are counted in one pass from the current model; after the first
        // that improves, the rest are counted again from the new model.
        let mut next = 0;
        while next < moves.len() {
            let cands: Vec<Plane> = moves[next..]
                .iter()
                .map(|&(dir, dd)| {
                    let nn = (model.normal + dir * step_a.tan()).normalize();
                    Plane {
                        normal: nn,
                        d: -nn.dot(centre) + offset + dd * step_d,
                    }
                })
                .collect();
            // Sequential: the two climbs run side by side.
            let counts = all.counts(&cands, t, false);
            let first = counts.iter().position(|&c2| c2 > count);
            evals += first.map_or(cands.len(), |j| j + 1);
            match first {
                Some(j) => {
                    model = cands[j];
                    count = counts[j];
                    improved = true;
                    next += j + 1;
                }
                None => next = moves.len(),
            }
        }
        if !improved {
            step_a *= 0.5;
            step_d *= 0.5;
        }
    }
    (model, count)
}

/// Fits the dominant plane of `points[indices]` (all finite).
pub fn fit_plane(
    points: &[[f32; 3]],
    indices: &[u32],
    params: &RansacParams,
) -> Option<Fit<Plane>> {
    let n = indices.len();
    if n < 3 {
        return None;
    }
    let col = |k: usize| -> Vec<f32> { indices.iter().map(|&i| points[i as usize][k]).collect() };
    let all = Columns {
        x: col(0),
        y: col(1),
        z: col(2),
    };
    let stride = n.div_ceil(SCORE_POINTS).max(1);
    let sub = if stride > 1 {
        Columns {
            x: all.x.iter().step_by(stride).copied().collect(),
            y: all.y.iter().step_by(stride).copied().collect(),
            z: all.z.iter().step_by(stride).copied().collect(),
        }
    } else {
        Columns {
            x: all.x.clone(),
            y: all.y.clone(),
            z: all.z.clone(),
        }
    };

    let t = params.threshold as f32;
    let local: Vec<u32> = (0..n as u32).collect();
    let mut rng = Pcg64Mcg::seed_from_u64(params.seed);
    let mut sample = [0u32; 3];
    let mut best: Option<(Plane, usize)> = None;
    let mut needed = params.max_iterations.max(1);
    let mut it = 0;
    let pt = |i: u32| {
        let i = i as usize;
        nalgebra::Vector3::new(all.x[i] as f64, all.y[i] as f64, all.z[i] as f64)
    };
    while it < needed.min(params.max_iterations) {
        let batch = 16.min(params.max_iterations - it);
        let mut hyps = Vec::with_capacity(batch);
        for _ in 0..batch {
            draw(&mut rng, &local, &mut sample);
            let (a, b, c) = (pt(sample[0]), pt(sample[1]), pt(sample[2]));
            let nn = (b - a).cross(&(c - a));
            let len = nn.norm();
            if len > 1e-12 {
                let nn = nn / len;
                hyps.push(Plane {
                    normal: nn,
                    d: -nn.dot(&a),
                });
            }
        }
        it += batch;
        // Small clouds: threads cost more than they save.
        let scores: Vec<usize> = if sub.x.len() >= 8_192 {
            hyps.par_iter().map(|h| sub.count(h, t)).collect()
        } else {
            hyps.iter().map(|h| sub.count(h, t)).collect()
        };
        for (h, s) in hyps.into_iter().zip(scores) {
            if best.as_ref().is_none_or(|(_, b)| s > *b) {
                best = Some((h, s));
            }
        }
        if let Some((_, b)) = &best {
            let w = *b as f64 / sub.x.len() as f64;
            // Nearly every point on one plane: nothing left to find.
            let floor = if w >= 0.98 { 1 } else { params.min_iterations };
            needed =
                adaptive_iterations(w, 3, params.confidence).clamp(floor, params.max_iterations);
        }
    }
    let (mut model, _) = best?;
    let mut count = all.count(&model, t);
    // Local optimisation: least squares on the inliers at the threshold and tighter ones.
    for _ in 0..params.refits.max(1) * 2 {
        let cands: Vec<Plane> = all
            .refits(&model, &[t, t * 0.7, t * 0.5])
            .into_iter()
            .flatten()
            .collect();
        let scored: Vec<(Plane, usize)> = cands
            .iter()
            .copied()
            .zip(all.counts(&cands, t, true))
            .collect();
        let Some((m2, c2)) = scored.into_iter().max_by_key(|x| x.1) else {
            break;
        };
        if c2 <= count {
            break;
        }
        model = m2;
        count = c2;
    }
    // Hill-climb the full inlier count over small tilts (about the inliers' centre) and shifts
    // of the plane: the least-squares plane is not the plane holding the most points within
    // the threshold. Two climbs, a coarse and a fine start; the better one wins.
    if count < n {
        let centre = all.centre(&model, t).unwrap_or(-model.normal * model.d);
        // The climbs are independent: one per thread, each counting on its own (two long
        // tasks instead of a fork and join per count).
        let (coarse, fine) = rayon::join(
            || climb(&all, model, count, t, 1.0, params.threshold * 0.3, &centre),
            || climb(&all, model, count, t, 0.2, params.threshold * 0.1, &centre),
        );
        (model, _) = if fine.1 > coarse.1 { fine } else { coarse };
    }
    let (a, b, c, d) = (
        model.normal.x as f32,
        model.normal.y as f32,
        model.normal.z as f32,
        model.d as f32,
    );
    let inliers: Vec<u32> = (0..n)
        .filter(|&k| (a * all.x[k] + b * all.y[k] + c * all.z[k] + d).abs() <= t)
        .map(|k| indices[k])
        .collect();
    Some(Fit {
        model,
        inliers,
        iterations: it,
    })
}
