//! Segmentation quality against ground truth (the mOSD `label` convention).

use std::collections::HashMap;

/// Score of a segmentation: ground-truth objects matched with IoU >= 0.5, and the best IoU of
/// each object (in ground-truth id order).
#[derive(Debug, Clone, PartialEq)]
pub struct Score {
    /// Objects some segment matches with IoU >= 0.5.
    pub matched: usize,
    /// Ground-truth objects.
    pub objects: usize,
    /// (object id, best IoU) per object.
    pub best_iou: Vec<(u32, f64)>,
}

/// Ground-truth object id of an mOSD label: `label / 10` for labels >= 20 (so 81 is part of
/// object 8), none for NaN (0) and table parts (1-9).
pub fn gt_object(label: u32) -> Option<u32> {
    (label >= 20).then_some(label / 10)
}

/// Scores per-point segment labels (>= 2 = a segment, as `--labels` writes them) against mOSD
/// ground truth.
pub fn score(gt: &[u32], ours: &[u32]) -> Score {
    let mut gt_n: HashMap<u32, usize> = HashMap::new();
    let mut our_n: HashMap<u32, usize> = HashMap::new();
    let mut both: HashMap<(u32, u32), usize> = HashMap::new();
    for (&g, &o) in gt.iter().zip(ours) {
        let g = gt_object(g);
        let o = (o >= 2).then_some(o);
        if let Some(g) = g {
            *gt_n.entry(g).or_default() += 1;
        }
        if let Some(o) = o {
            *our_n.entry(o).or_default() += 1;
        }
        if let (Some(g), Some(o)) = (g, o) {
            *both.entry((g, o)).or_default() += 1;
        }
    }
    let mut ids: Vec<u32> = gt_n.keys().copied().collect();
    ids.sort();
    let mut best_iou = Vec::new();
    for &g in &ids {
        let mut best = 0.0f64;
        for (&(gg, o), &inter) in &both {
            if gg == g {
                let uni = gt_n[&g] + our_n[&o] - inter;
                best = best.max(inter as f64 / uni as f64);
            }
        }
        best_iou.push((g, best));
    }
    Score {
        matched: best_iou.iter().filter(|(_, x)| *x >= 0.5).count(),
        objects: ids.len(),
        best_iou,
    }
}
