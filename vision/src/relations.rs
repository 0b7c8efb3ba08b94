//! Spatial relations by segment sequence listing: which segments follow which along the rows
//! and the columns of the label image.
//!
//! Every row of the label image is read left to right, every column top to bottom, as the
//! sequence of segments it crosses (runs collapsed, background ignored). A background gap
//! longer than `max_gap` pixels (the distance threshold) ends a sequence, so only objects that
//! are near each other relate. The list `L` counts how often each distinct sequence occurs.
//! For every sequence `S` and every pair `(a, b)` adjacent in it, the counter `C(a, b)` grows by
//! `L(S)`; when `a` occurs again after `b` (b lies between two pieces of a), `b` overlaps `a`
//! instead and no order is counted. The normalised counter is
//! `N(a, b) = C(a, b) / min(|a|, |b|)` with `|x|` the pixel count of segment `x`; a relation
//! holds when `N(a, b) >= min_ratio` (and beats the opposite order). Rows give
//! `isLeftTo(a, b)` and `isRightTo(b, a)`; columns give `isAbove(a, b)` (a higher in the image,
//! i.e. farther across the table). Finally, with the shape filter on, a relation is kept only
//! when its target `b` has a shape predicate, so shapeless items (cutlery) take their context
//! from shaped ones (the plate) and not the other way round.

use std::collections::{BTreeMap, HashMap};

/// Thresholds of the relation extraction.
#[derive(Debug, Clone)]
pub struct RelationParams {
    /// Background gaps up to this many pixels are bridged (the distance threshold).
    pub max_gap: usize,
    /// Minimum normalised counter `N(a, b) = C(a, b) / min(|a|, |b|)` (see the module doc).
    pub min_ratio: f64,
    /// Keep relations only towards segments with a shape predicate.
    pub shape_filter: bool,
}

impl Default for RelationParams {
    fn default() -> Self {
        RelationParams {
            max_gap: 120,
            min_ratio: 0.002,
            shape_filter: true,
        }
    }
}

/// Sequences and how often each occurs (the list L), for rows or columns.
pub type SequenceList = BTreeMap<Vec<u32>, usize>;

/// The relations found, as pairs of segment indices (0-based, item order).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Relations {
    /// `isLeftTo(a, b)` with its normalised counter.
    pub left_of: Vec<(usize, usize, f64)>,
    /// `isAbove(a, b)` with its normalised counter.
    pub above: Vec<(usize, usize, f64)>,
    /// `(a, b)`: b lies between two pieces of a in some row or column.
    pub overlaps: Vec<(usize, usize)>,
}

/// Lists the segment sequences of every row (`by_rows`) or column of a label image whose
/// labels are segment ids + 1 (0 = background).
pub fn sequence_list(
    labels: &[u32],
    w: usize,
    h: usize,
    by_rows: bool,
    max_gap: usize,
) -> SequenceList {
    let mut list = SequenceList::new();
    let (lines, len) = if by_rows { (h, w) } else { (w, h) };
    let mut seq: Vec<u32> = Vec::new();
    for line in 0..lines {
        seq.clear();
        let mut gap = 0usize;
        for k in 0..len {
            let px = if by_rows { line * w + k } else { k * w + line };
            let l = labels[px];
            if l == 0 {
                gap += 1;
                continue;
            }
            if gap > max_gap && !seq.is_empty() {
                if seq.len() >= 2 {
                    *list.entry(seq.clone()).or_default() += 1;
                }
                seq.clear();
            }
            gap = 0;
            if seq.last() != Some(&l) {
                seq.push(l);
            }
        }
        if seq.len() >= 2 {
            *list.entry(seq.clone()).or_default() += 1;
        }
    }
    list
}

/// Counters `C(a, b)` per ordered pair of segment ids.
pub type Counters = HashMap<(u32, u32), usize>;

/// Counters `C(a, b)` of a sequence list, and the overlap pairs.
pub fn count_pairs(list: &SequenceList) -> (Counters, Vec<(u32, u32)>) {
    let mut c: HashMap<(u32, u32), usize> = HashMap::new();
    let mut overlaps = Vec::new();
    for (s, &n) in list {
        for k in 0..s.len() - 1 {
            let (a, b) = (s[k], s[k + 1]);
            if s[k + 2..].contains(&a) {
                overlaps.push((a, b));
            } else if s[..k].contains(&b) {
                overlaps.push((b, a));
            } else {
                *c.entry((a, b)).or_default() += n;
            }
        }
    }
    overlaps.sort();
    overlaps.dedup();
    (c, overlaps)
}

fn decide(
    c: &HashMap<(u32, u32), usize>,
    size: &[usize],
    params: &RelationParams,
) -> Vec<(usize, usize, f64)> {
    let norm = |a: u32, b: u32, v: usize| {
        let m = size[a as usize - 1].min(size[b as usize - 1]).max(1);
        v as f64 / m as f64
    };
    let mut out = Vec::new();
    for (&(a, b), &v) in c {
        let r = norm(a, b, v);
        let back = c.get(&(b, a)).map_or(0.0, |&x| norm(b, a, x));
        if r >= params.min_ratio && r > back {
            out.push((a as usize - 1, b as usize - 1, r));
        }
    }
    out.sort_by_key(|x| (x.0, x.1));
    out
}

/// Relations between the segments of a label image (segment ids + 1, 0 = background);
/// `has_shape[s]` tells whether segment `s` has a shape predicate.
pub fn relations(
    labels: &[u32],
    w: usize,
    h: usize,
    has_shape: &[bool],
    params: &RelationParams,
) -> Relations {
    let nseg = has_shape.len();
    let mut size = vec![0usize; nseg];
    for &l in labels {
        if l > 0 && (l as usize) <= nseg {
            size[l as usize - 1] += 1;
        }
    }
    let rows = sequence_list(labels, w, h, true, params.max_gap);
    let cols = sequence_list(labels, w, h, false, params.max_gap);
    let (cr, mut ov) = count_pairs(&rows);
    let (cc, ov2) = count_pairs(&cols);
    ov.extend(ov2);
    ov.sort();
    ov.dedup();
    let keep = |&(_, b, _): &(usize, usize, f64)| !params.shape_filter || has_shape[b];
    Relations {
        left_of: decide(&cr, &size, params)
            .into_iter()
            .filter(keep)
            .collect(),
        above: decide(&cc, &size, params)
            .into_iter()
            .filter(keep)
            .collect(),
        overlaps: ov
            .into_iter()
            .map(|(a, b)| (a as usize - 1, b as usize - 1))
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gap_bridging() {
        // 1 . . 2 with gap 2: bridged at max_gap 2, split at 1.
        let img = [1, 0, 0, 2];
        assert_eq!(sequence_list(&img, 4, 1, true, 2).len(), 1);
        assert!(sequence_list(&img, 4, 1, true, 1).is_empty());
    }
}
