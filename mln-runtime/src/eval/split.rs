//! Splitting scenes into training and test parts: k-fold and Monte Carlo cross validation,
//! reproducible from a seed.

use crate::rng::Rng;

/// How to split the scenes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Split {
    /// `k` folds: every scene is tested exactly once.
    KFold(usize),
    /// `runs` independent random splits, each testing `1 - train_fraction` of the scenes.
    MonteCarlo {
        /// Number of splits.
        runs: usize,
        /// Share of the scenes used for training in each split, in `(0, 1)`.
        train_fraction: f64,
    },
}

/// One split: indices of training and test scenes, each sorted.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Fold {
    /// Training scenes.
    pub train: Vec<usize>,
    /// Held-out scenes.
    pub test: Vec<usize>,
}

/// Why a split is impossible.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SplitError {
    /// Fewer than two scenes, or more folds than scenes.
    #[error("cannot make {folds} folds of {scenes} scene(s): need 2 <= folds <= scenes")]
    Folds {
        /// Folds asked for.
        folds: usize,
        /// Scenes available.
        scenes: usize,
    },
    /// A training fraction that leaves no training or no test scene.
    #[error(
        "a training fraction of {fraction} of {scenes} scene(s) leaves no training or no test scene"
    )]
    Fraction {
        /// The fraction.
        fraction: f64,
        /// Scenes available.
        scenes: usize,
    },
    /// Zero Monte Carlo runs.
    #[error("Monte Carlo cross validation needs at least one run")]
    NoRuns,
    /// More Monte Carlo runs than [`MAX_RUNS`].
    #[error(
        "{0} Monte Carlo runs is more than {MAX_RUNS}: each is a split held in memory and a \
         model learned (more runs only narrow the spread of the mean)"
    )]
    TooManyRuns(usize),
}

/// Most Monte Carlo runs: each split is held (two index lists over the scenes) before any is
/// learned, so a run count must not grow memory without bound.
pub const MAX_RUNS: usize = 10_000;

/// A seeded Fisher-Yates shuffle of `0..n`.
pub fn shuffled(n: usize, rng: &mut Rng) -> Vec<usize> {
    let mut v: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = rng.below((i + 1) as u32) as usize;
        v.swap(i, j);
    }
    v
}

/// The folds of `split` over `n` scenes; the same seed gives the same folds.
pub fn folds(n: usize, split: Split, seed: u64) -> Result<Vec<Fold>, SplitError> {
    let mut rng = Rng::stream(seed, 0x5917);
    match split {
        Split::KFold(k) => {
            if k < 2 || k > n {
                return Err(SplitError::Folds {
                    folds: k,
                    scenes: n,
                });
            }
            let order = shuffled(n, &mut rng);
            // Fold f tests the scenes at shuffled positions f, f + k, f + 2k, ...: sizes
            // differ by at most one.
            Ok((0..k)
                .map(|f| {
                    let mut test: Vec<usize> = order.iter().copied().skip(f).step_by(k).collect();
                    test.sort_unstable();
                    let train = (0..n).filter(|i| test.binary_search(i).is_err()).collect();
                    Fold { train, test }
                })
                .collect())
        }
        Split::MonteCarlo {
            runs,
            train_fraction,
        } => {
            if runs == 0 {
                return Err(SplitError::NoRuns);
            }
            if runs > MAX_RUNS {
                return Err(SplitError::TooManyRuns(runs));
            }
            let n_train = (train_fraction * n as f64).round() as usize;
            if !(train_fraction > 0.0 && train_fraction < 1.0) || n_train == 0 || n_train >= n {
                return Err(SplitError::Fraction {
                    fraction: train_fraction,
                    scenes: n,
                });
            }
            Ok((0..runs)
                .map(|_| {
                    let order = shuffled(n, &mut rng);
                    let mut train = order[..n_train].to_vec();
                    let mut test = order[n_train..].to_vec();
                    train.sort_unstable();
                    test.sort_unstable();
                    Fold { train, test }
                })
                .collect())
        }
    }
}

/// The first `ceil(fraction * len)` (at least one) of `train` in a seeded order: the training
/// subset of one learning-curve point. Smaller fractions give prefixes of larger ones.
pub fn subset(train: &[usize], fraction: f64, seed: u64) -> Vec<usize> {
    let mut rng = Rng::stream(seed, 0xC0A7);
    let order = shuffled(train.len(), &mut rng);
    let keep = ((fraction * train.len() as f64).ceil() as usize).clamp(1, train.len().max(1));
    let mut v: Vec<usize> = order[..keep.min(train.len())]
        .iter()
        .map(|&i| train[i])
        .collect();
    v.sort_unstable();
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn k_folds_cover_every_scene_exactly_once() {
        for (n, k) in [(10, 10), (11, 3), (180, 10), (7, 2)] {
            let fs = folds(n, Split::KFold(k), 3).unwrap();
            assert_eq!(fs.len(), k);
            let mut seen = vec![0; n];
            for f in &fs {
                for &t in &f.test {
                    seen[t] += 1;
                }
                let mut all: Vec<usize> = f.train.iter().chain(&f.test).copied().collect();
                all.sort_unstable();
                assert_eq!(all, (0..n).collect::<Vec<_>>(), "train and test partition");
                assert!(f.test.len() == n / k || f.test.len() == n / k + 1);
            }
            assert!(seen.iter().all(|&s| s == 1), "{seen:?}");
        }
    }

    #[test]
    fn splits_are_reproducible_from_the_seed() {
        let a = folds(50, Split::KFold(5), 7).unwrap();
        assert_eq!(a, folds(50, Split::KFold(5), 7).unwrap());
        assert_ne!(a, folds(50, Split::KFold(5), 8).unwrap());
        let mc = Split::MonteCarlo {
            runs: 4,
            train_fraction: 0.8,
        };
        let m = folds(50, mc, 7).unwrap();
        assert_eq!(m, folds(50, mc, 7).unwrap());
        for f in &m {
            assert_eq!((f.train.len(), f.test.len()), (40, 10));
        }
        assert_ne!(m[0], m[1]);
    }

    #[test]
    fn impossible_splits_are_errors() {
        assert!(folds(3, Split::KFold(4), 1).is_err());
        assert!(folds(3, Split::KFold(1), 1).is_err());
        let bad = |f| Split::MonteCarlo {
            runs: 2,
            train_fraction: f,
        };
        assert!(folds(10, bad(1.0), 1).is_err());
        assert!(folds(10, bad(0.01), 1).is_err());
        assert!(folds(10, bad(f64::NAN), 1).is_err());
        // A run count is refused before any split is made (10^12 runs used to be allocated).
        let runs = |runs| Split::MonteCarlo {
            runs,
            train_fraction: 0.5,
        };
        assert_eq!(folds(10, runs(MAX_RUNS), 1).map(|f| f.len()), Ok(MAX_RUNS));
        assert_eq!(
            folds(10, runs(1 << 40), 1),
            Err(SplitError::TooManyRuns(1 << 40))
        );
    }

    #[test]
    fn learning_curve_subsets_are_nested() {
        let train: Vec<usize> = (0..20).map(|i| 2 * i).collect();
        let small = subset(&train, 0.25, 5);
        let large = subset(&train, 0.5, 5);
        assert_eq!((small.len(), large.len()), (5, 10));
        assert!(small.iter().all(|s| large.contains(s)));
        assert_eq!(subset(&train, 1.0, 5), train);
    }
}
