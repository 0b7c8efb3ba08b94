//! Limited-memory BFGS (Nocedal & Wright, Algorithms 7.4 and 7.5) with a line search satisfying
//! the strong Wolfe conditions (Algorithms 3.5 and 3.6, cubic interpolation in the zoom).
//!
//! Written here rather than taken from a crate: the problems are small (tens to thousands of
//! weights), evaluations are cheap, and the learner wants to warm-start and observe every
//! iteration without adapting to a framework's state types.

/// L-BFGS settings.
#[derive(Debug, Clone, PartialEq)]
pub struct LbfgsConfig {
    /// Correction pairs kept.
    pub memory: usize,
    /// Most iterations.
    pub max_iterations: usize,
    /// Stop when `|g|_inf <= gradient_tolerance * max(1, |f|)`.
    pub gradient_tolerance: f64,
    /// Stop when an iteration lowers `f` by less than `f_tolerance * max(1, |f|)`.
    pub f_tolerance: f64,
    /// Most objective evaluations in one line search.
    pub max_line_search: usize,
}

impl Default for LbfgsConfig {
    fn default() -> Self {
        LbfgsConfig {
            memory: 10,
            max_iterations: 1000,
            gradient_tolerance: 1e-10,
            f_tolerance: 1e-15,
            max_line_search: 40,
        }
    }
}

/// Why the optimiser stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stop {
    /// The gradient is small.
    Gradient,
    /// The objective no longer decreases.
    NoProgress,
    /// The iteration limit was reached.
    MaxIterations,
    /// The line search found no acceptable step (at the limit of floating point, usually).
    LineSearch,
}

/// State reported after every iteration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Iteration {
    /// Iteration number (from 1).
    pub iteration: usize,
    /// The objective being minimised.
    pub f: f64,
    /// Euclidean norm of its gradient.
    pub gradient_norm: f64,
    /// Objective evaluations so far.
    pub evaluations: usize,
}

/// Result of a minimisation.
#[derive(Debug, Clone, PartialEq)]
pub struct Minimum {
    /// The minimiser found.
    pub x: Vec<f64>,
    /// The objective there.
    pub f: f64,
    /// Its gradient norm.
    pub gradient_norm: f64,
    /// Iterations made.
    pub iterations: usize,
    /// Objective evaluations made.
    pub evaluations: usize,
    /// Why it stopped.
    pub stop: Stop,
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

fn inf_norm(a: &[f64]) -> f64 {
    a.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// Minimises `f` from `x0`. `f(x, g)` returns the objective and writes its gradient into `g`.
/// `observe` sees every iteration.
pub fn minimize(
    mut f: impl FnMut(&[f64], &mut [f64]) -> f64,
    x0: &[f64],
    cfg: &LbfgsConfig,
    mut observe: impl FnMut(&Iteration),
) -> Minimum {
    let n = x0.len();
    let mut x = x0.to_vec();
    let mut g = vec![0.0; n];
    let mut fx = f(&x, &mut g);
    let mut evaluations = 1;
    let mut s_hist: Vec<Vec<f64>> = Vec::new();
    let mut y_hist: Vec<Vec<f64>> = Vec::new();
    let mut rho: Vec<f64> = Vec::new();
    let mut d = vec![0.0; n];
    let mut alpha_hist = vec![0.0; cfg.memory];
    let mut x_new = vec![0.0; n];
    let mut g_new = vec![0.0; n];
    let done =
        |fx: f64, g: &[f64]| n == 0 || inf_norm(g) <= cfg.gradient_tolerance * fx.abs().max(1.0);
    let mut stop = Stop::MaxIterations;
    let mut iterations = 0;
    if done(fx, &g) || !fx.is_finite() {
        stop = Stop::Gradient;
    } else {
        for it in 1..=cfg.max_iterations {
            iterations = it;
            // Two-loop recursion: d = -H g.
            d.copy_from_slice(&g);
            let m = s_hist.len();
            for i in (0..m).rev() {
                let a = rho[i] * dot(&s_hist[i], &d);
                alpha_hist[i] = a;
                for (dj, yj) in d.iter_mut().zip(&y_hist[i]) {
                    *dj -= a * yj;
                }
            }
            let gamma = if m > 0 {
                dot(&s_hist[m - 1], &y_hist[m - 1]) / dot(&y_hist[m - 1], &y_hist[m - 1])
            } else {
                1.0 / norm(&g).max(f64::MIN_POSITIVE)
            };
            for dj in d.iter_mut() {
                *dj *= gamma;
            }
            for i in 0..m {
                let b = rho[i] * dot(&y_hist[i], &d);
                for (dj, sj) in d.iter_mut().zip(&s_hist[i]) {
                    *dj += (alpha_hist[i] - b) * sj;
                }
            }
            for dj in d.iter_mut() {
                *dj = -*dj;
            }
            let mut slope = dot(&g, &d);
            if slope >= 0.0 {
                // Not a descent direction (curvature information went bad): restart.
                s_hist.clear();
                y_hist.clear();
                rho.clear();
                let gn = norm(&g).max(f64::MIN_POSITIVE);
                for (dj, gj) in d.iter_mut().zip(&g) {
                    *dj = -gj / gn;
                }
                slope = dot(&g, &d);
            }
            let found = line_search(
                &mut f,
                &x,
                fx,
                slope,
                &d,
                &mut x_new,
                &mut g_new,
                cfg.max_line_search,
                &mut evaluations,
            );
            let Some(f_new) = found else {
                stop = Stop::LineSearch;
                break;
            };
            let s: Vec<f64> = x_new.iter().zip(&x).map(|(a, b)| a - b).collect();
            let y: Vec<f64> = g_new.iter().zip(&g).map(|(a, b)| a - b).collect();
            let sy = dot(&s, &y);
            let decrease = fx - f_new;
            x.copy_from_slice(&x_new);
            g.copy_from_slice(&g_new);
            fx = f_new;
            if sy > 1e-12 * dot(&y, &y).max(f64::MIN_POSITIVE).sqrt() * norm(&s) {
                if s_hist.len() == cfg.memory {
                    s_hist.remove(0);
                    y_hist.remove(0);
                    rho.remove(0);
                }
                s_hist.push(s);
                y_hist.push(y);
                rho.push(1.0 / sy);
            }
            observe(&Iteration {
                iteration: it,
                f: fx,
                gradient_norm: norm(&g),
                evaluations,
            });
            if done(fx, &g) {
                stop = Stop::Gradient;
                break;
            }
            if decrease <= cfg.f_tolerance * fx.abs().max(1.0) {
                stop = Stop::NoProgress;
                break;
            }
        }
    }
    Minimum {
        gradient_norm: norm(&g),
        x,
        f: fx,
        iterations,
        evaluations,
        stop,
    }
}

/// Strong Wolfe line search along `d` from `x`; on success `x_new`, `g_new` hold the point
/// and its gradient, and the objective is returned.
#[allow(clippy::too_many_arguments)]
fn line_search(
    f: &mut impl FnMut(&[f64], &mut [f64]) -> f64,
    x: &[f64],
    f0: f64,
    slope0: f64,
    d: &[f64],
    x_new: &mut [f64],
    g_new: &mut [f64],
    max_evals: usize,
    evaluations: &mut usize,
) -> Option<f64> {
    const C1: f64 = 1e-4;
    const C2: f64 = 0.9;
    let mut eval = |alpha: f64, x_new: &mut [f64], g_new: &mut [f64]| -> (f64, f64) {
        for ((xn, &xi), &di) in x_new.iter_mut().zip(x).zip(d) {
            *xn = xi + alpha * di;
        }
        *evaluations += 1;
        let fa = f(x_new, g_new);
        (fa, dot(g_new, d))
    };
    let (mut a_prev, mut f_prev, mut s_prev) = (0.0, f0, slope0);
    let mut alpha = 1.0;
    let mut evals = 0;
    // Bracketing phase.
    let (mut lo, mut hi);
    loop {
        let (fa, sa) = eval(alpha, x_new, g_new);
        evals += 1;
        if !fa.is_finite() || fa > f0 + C1 * alpha * slope0 || (evals > 1 && fa >= f_prev) {
            lo = (a_prev, f_prev, s_prev);
            hi = (alpha, fa, sa);
            break;
        }
        if sa.abs() <= -C2 * slope0 {
            return Some(fa);
        }
        if sa >= 0.0 {
            lo = (alpha, fa, sa);
            hi = (a_prev, f_prev, s_prev);
            break;
        }
        if evals >= max_evals {
            return if fa < f0 { Some(fa) } else { None };
        }
        a_prev = alpha;
        f_prev = fa;
        s_prev = sa;
        alpha *= 2.0;
    }
    // Zoom phase.
    let mut best: Option<(f64, f64)> = None;
    while evals < max_evals {
        let (a_lo, f_lo, s_lo) = lo;
        let (a_hi, f_hi, s_hi) = hi;
        let mut a = cubic_min(a_lo, f_lo, s_lo, a_hi, f_hi, s_hi);
        let (left, right) = (a_lo.min(a_hi), a_lo.max(a_hi));
        let margin = 0.1 * (right - left);
        if !a.is_finite() || a < left + margin || a > right - margin {
            a = 0.5 * (a_lo + a_hi);
        }
        if (right - left) <= f64::EPSILON * right.abs().max(1e-300) {
            break;
        }
        let (fa, sa) = eval(a, x_new, g_new);
        evals += 1;
        if fa.is_finite() && fa < f0 && best.is_none_or(|(_, fb)| fa < fb) {
            best = Some((a, fa));
        }
        if !fa.is_finite() || fa > f0 + C1 * a * slope0 || fa >= f_lo {
            hi = (a, fa, sa);
        } else {
            if sa.abs() <= -C2 * slope0 {
                return Some(fa);
            }
            if sa * (a_hi - a_lo) >= 0.0 {
                hi = lo;
            }
            lo = (a, fa, sa);
        }
    }
    // No Wolfe point: accept the best decrease seen (recomputing its gradient).
    let (a, _) = best?;
    Some(eval(a, x_new, g_new).0)
}

/// Minimiser of the cubic through two points with their values and slopes.
fn cubic_min(a: f64, fa: f64, sa: f64, b: f64, fb: f64, sb: f64) -> f64 {
    let d1 = sa + sb - 3.0 * (fa - fb) / (a - b);
    let disc = d1 * d1 - sa * sb;
    if disc < 0.0 {
        return f64::NAN;
    }
    let d2 = (b - a).signum() * disc.sqrt();
    b - (b - a) * (sb + d2 - d1) / (sb - sa + 2.0 * d2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rosenbrock() {
        let f = |x: &[f64], g: &mut [f64]| {
            let (a, b) = (x[0], x[1]);
            g[0] = -2.0 * (1.0 - a) - 400.0 * a * (b - a * a);
            g[1] = 200.0 * (b - a * a);
            (1.0 - a).powi(2) + 100.0 * (b - a * a).powi(2)
        };
        let m = minimize(f, &[-1.2, 1.0], &LbfgsConfig::default(), |_| {});
        assert!(
            (m.x[0] - 1.0).abs() < 1e-6 && (m.x[1] - 1.0).abs() < 1e-6,
            "{m:?}"
        );
    }

    #[test]
    fn quadratic_in_many_dimensions() {
        let n = 50;
        let f = |x: &[f64], g: &mut [f64]| {
            let mut v = 0.0;
            for i in 0..n {
                let c = (i + 1) as f64;
                v += 0.5 * c * (x[i] - 1.0).powi(2);
                g[i] = c * (x[i] - 1.0);
            }
            v
        };
        let m = minimize(f, &vec![0.0; n], &LbfgsConfig::default(), |_| {});
        assert!(m.x.iter().all(|x| (x - 1.0).abs() < 1e-6), "{m:?}");
    }
}
