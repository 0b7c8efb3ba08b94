//! Classification metrics: confusion matrices, per-class precision, recall and F1, and their
//! means and standard deviations over folds.

/// A confusion matrix over a fixed list of classes: `counts[truth][predicted]`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Confusion {
    /// Class names, in a fixed order.
    pub classes: Vec<String>,
    /// `counts[t][p]`: items of true class `t` classified as `p`.
    pub counts: Vec<Vec<u64>>,
}

/// Precision, recall and F1 of one class; `None` where the ratio is 0/0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClassScores {
    /// Items of this class (true).
    pub support: u64,
    /// Correct among those predicted as this class.
    pub precision: Option<f64>,
    /// Correct among those of this class.
    pub recall: Option<f64>,
    /// Harmonic mean of precision and recall (0 when both are 0).
    pub f1: Option<f64>,
}

impl Confusion {
    /// An empty matrix over `classes`.
    pub fn new(classes: Vec<String>) -> Self {
        let n = classes.len();
        Confusion {
            classes,
            counts: vec![vec![0; n]; n],
        }
    }

    /// Records one item.
    pub fn add(&mut self, truth: usize, predicted: usize) {
        self.counts[truth][predicted] += 1;
    }

    /// Adds another matrix over the same classes.
    pub fn merge(&mut self, other: &Confusion) {
        for (row, o) in self.counts.iter_mut().zip(&other.counts) {
            for (c, x) in row.iter_mut().zip(o) {
                *c += x;
            }
        }
    }

    /// Items recorded.
    pub fn total(&self) -> u64 {
        self.counts.iter().flatten().sum()
    }

    /// Share classified correctly; `None` when empty.
    pub fn accuracy(&self) -> Option<f64> {
        let total = self.total();
        let right: u64 = (0..self.classes.len()).map(|i| self.counts[i][i]).sum();
        ratio(right, total)
    }

    /// The scores of class `c`.
    pub fn scores(&self, c: usize) -> ClassScores {
        let tp = self.counts[c][c];
        let support: u64 = self.counts[c].iter().sum();
        let predicted: u64 = self.counts.iter().map(|r| r[c]).sum();
        let precision = ratio(tp, predicted);
        let recall = ratio(tp, support);
        let f1 = match (precision, recall) {
            (Some(p), Some(r)) if p + r > 0.0 => Some(2.0 * p * r / (p + r)),
            (Some(_), Some(_)) => Some(0.0),
            // One side undefined: the class never occurs or is never predicted; then F1 is
            // 0 if the other side had items (all of them wrong), undefined otherwise.
            (None, Some(_)) | (Some(_), None) => Some(0.0),
            (None, None) => None,
        };
        ClassScores {
            support,
            precision,
            recall,
            f1,
        }
    }

    /// Classes that occur as truth or as prediction.
    pub fn used(&self) -> Vec<usize> {
        (0..self.classes.len())
            .filter(|&c| {
                self.counts[c].iter().sum::<u64>() > 0 || self.counts.iter().any(|r| r[c] > 0)
            })
            .collect()
    }

    /// Macro averages over the classes with items (support > 0): precision (classes never
    /// predicted count as 0), recall and F1.
    pub fn macro_scores(&self) -> (Option<f64>, Option<f64>, Option<f64>) {
        let present: Vec<ClassScores> = (0..self.classes.len())
            .map(|c| self.scores(c))
            .filter(|s| s.support > 0)
            .collect();
        let avg = |f: &dyn Fn(&ClassScores) -> f64| {
            (!present.is_empty()).then(|| present.iter().map(f).sum::<f64>() / present.len() as f64)
        };
        (
            avg(&|s| s.precision.unwrap_or(0.0)),
            avg(&|s| s.recall.unwrap_or(0.0)),
            avg(&|s| s.f1.unwrap_or(0.0)),
        )
    }
}

fn ratio(a: u64, b: u64) -> Option<f64> {
    (b > 0).then(|| a as f64 / b as f64)
}

/// Mean and sample standard deviation (n - 1; 0 for a single value) of the defined values.
pub fn mean_std(values: impl IntoIterator<Item = Option<f64>>) -> Option<(f64, f64)> {
    let v: Vec<f64> = values.into_iter().flatten().collect();
    if v.is_empty() {
        return None;
    }
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    Some((mean, var.sqrt()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn matrix(counts: Vec<Vec<u64>>) -> Confusion {
        let classes = (0..counts.len()).map(|i| format!("C{i}")).collect();
        Confusion { classes, counts }
    }

    #[test]
    fn scores_match_a_hand_computed_matrix() {
        // truth rows, predicted columns:
        //        A  B  C
        //   A    5  1  0
        //   B    2  3  1
        //   C    0  0  0     (C never occurs but is predicted once)
        let m = matrix(vec![vec![5, 1, 0], vec![2, 3, 1], vec![0, 0, 0]]);
        assert_eq!(m.total(), 12);
        assert_eq!(m.accuracy(), Some(8.0 / 12.0));
        let a = m.scores(0);
        assert_eq!(a.support, 6);
        assert_eq!(a.precision, Some(5.0 / 7.0));
        assert_eq!(a.recall, Some(5.0 / 6.0));
        let f1 = 2.0 * (5.0 / 7.0) * (5.0 / 6.0) / (5.0 / 7.0 + 5.0 / 6.0);
        assert!((a.f1.unwrap() - f1).abs() < 1e-12);
        assert!(
            (f1 - 10.0 / 13.0).abs() < 1e-12,
            "F1 = 2TP / (2TP + FP + FN)"
        );
        let b = m.scores(1);
        assert_eq!((b.precision, b.recall), (Some(0.75), Some(0.5)));
        assert!((b.f1.unwrap() - 0.6).abs() < 1e-12);
        let c = m.scores(2);
        assert_eq!(
            (c.support, c.precision, c.recall, c.f1),
            (0, Some(0.0), None, Some(0.0))
        );
        assert_eq!(m.used(), vec![0, 1, 2]);
        // Macro averages over A and B (C has no items).
        let (p, r, f) = m.macro_scores();
        assert!((p.unwrap() - (5.0 / 7.0 + 0.75) / 2.0).abs() < 1e-12);
        assert!((r.unwrap() - (5.0 / 6.0 + 0.5) / 2.0).abs() < 1e-12);
        assert!((f.unwrap() - (10.0 / 13.0 + 0.6) / 2.0).abs() < 1e-12);
    }

    #[test]
    fn empty_and_unused_classes_are_undefined_not_nan() {
        let m = matrix(vec![vec![0, 0], vec![0, 4]]);
        assert_eq!(m.accuracy(), Some(1.0));
        let s = m.scores(0);
        assert_eq!((s.precision, s.recall, s.f1), (None, None, None));
        assert_eq!(m.used(), vec![1]);
        assert_eq!(matrix(vec![vec![0]]).accuracy(), None);
    }

    #[test]
    fn merged_matrices_add_and_folds_average() {
        let mut a = matrix(vec![vec![1, 0], vec![1, 2]]);
        a.merge(&matrix(vec![vec![2, 1], vec![0, 0]]));
        assert_eq!(a.counts, vec![vec![3, 1], vec![1, 2]]);
        let (m, s) = mean_std([Some(0.5), Some(0.7), None, Some(0.9)]).unwrap();
        assert!((m - 0.7).abs() < 1e-12);
        assert!((s - 0.2).abs() < 1e-12);
        assert_eq!(mean_std([Some(0.3)]), Some((0.3, 0.0)));
        assert_eq!(mean_std([None]), None);
    }
}
