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
        let (a, b, c, d) = (
            p.normal.x as f32,
            p.normal.y as f32,
            p.normal.z as f32,
            p.d as f32,
        );
        let chunk = 16_384;
        let count_range = |lo: usize, hi: usize| {
            // Zipped slices without bounds checks and a u32 accumulator: this vectorises.
            let (xs, ys, zs) = (&self.x[lo..hi], &self.y[lo..hi], &self.z[lo..hi]);
            let mut n = 0u32;
            for ((x, y), z) in xs.iter().zip(ys).zip(zs) {
                n += ((a * x + b * y + c * z + d).abs() <= t) as u32;
            }
            n as usize
        };
        let len = self.x.len();
        if len > 4 * chunk {
            (0..len.div_ceil(chunk))
                .into_par_iter()
                .map(|k| count_range(k * chunk, ((k + 1) * chunk).min(len)))
                .sum()
        } else {
            count_range(0, len)
        }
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

    fn refit(&self, p: &Plane, t: f32) -> Option<Plane> {
        let (a, b, c, d) = (
            p.normal.x as f32,
            p.normal.y as f32,
            p.normal.z as f32,
            p.d as f32,
        );
        let mut m = Moments::default();
        for k in 0..self.x.len() {
            let (x, y, z) = (self.x[k], self.y[k], self.z[k]);
            if (a * x + b * y + c * z + d).abs() <= t {
                m.add([x as f64, y as f64, z as f64]);
            }
        }
        if m.n < 3.0 {
            return None;
        }
        let (n, _) = normal_and_curvature(&m.covariance());
        Some(Plane {
            normal: n,
            d: -n.dot(&m.mean()),
        })
    }
}

/// Greedy coordinate ascent of the inlier count from `model`, steps halving when stuck.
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
        for (dir, dd) in moves {
            let nn = (model.normal + dir * step_a.tan()).normalize();
            let cand = Plane {
                normal: nn,
                d: -nn.dot(centre) + offset + dd * step_d,
            };
            evals += 1;
            let c2 = all.count(&cand, t);
            if c2 > count {
                model = cand;
                count = c2;
                improved = true;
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
        let cands: Vec<Plane> = [1.0f32, 0.7, 0.5]
            .iter()
            .filter_map(|&f| all.refit(&model, t * f))
            .collect();
        let scored: Vec<(Plane, usize)> =
            cands.into_iter().map(|c| (c, all.count(&c, t))).collect();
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
        let coarse = climb(&all, model, count, t, 1.0, params.threshold * 0.3, &centre);
        let fine = climb(&all, model, count, t, 0.2, params.threshold * 0.1, &centre);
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
