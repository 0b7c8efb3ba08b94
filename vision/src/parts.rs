//! `samePart(a, b)`: segments that touch, i.e. some point of one lies within `max_distance` of
//! some point of the other (in 3D, whatever the camera).
//!
//! Segmentation splits one object where its surface bends sharply (a pot's inner and outer
//! wall, a cup's handle): the pieces meet along a seam, so their points come as close as the
//! sensor's sampling (a few millimetres at a metre). Separate objects standing apart leave a
//! gap; objects resting on each other (a bowl on a plate, a pen on a book) touch too, so the
//! relation says "touching", and a model learns how often touching segments share a class.
//! The relation is symmetric; pairs are listed once, `a < b`.

use std::collections::HashMap;

/// Settings of the touching test.
#[derive(Debug, Clone, PartialEq)]
pub struct PartParams {
    /// Two segments touch when a point of one lies within this distance of a point of the
    /// other (metres).
    pub max_distance: f64,
}

impl Default for PartParams {
    fn default() -> Self {
        // Twice the Kinect's depth step at vision's 1.5 m range (7 mm): the seam between two
        // pieces of one surface, not the centimetres between objects set side by side.
        PartParams {
            max_distance: 0.015,
        }
    }
}

/// The pairs `(a, b)`, `a < b`, of `segments` (point indices into `points`) that touch,
/// sorted. Non-finite points and out-of-range indices are skipped; a non-positive or
/// non-finite distance finds nothing.
pub fn touching(
    points: &[[f32; 3]],
    segments: &[&[u32]],
    params: &PartParams,
) -> Vec<(usize, usize)> {
    let d = params.max_distance;
    if !(d > 0.0 && d.is_finite()) || segments.len() < 2 {
        return Vec::new();
    }
    // Points hashed into cubes of side d: two points within d lie in the same or adjacent
    // cubes.
    let cell = |p: &[f32; 3]| -> Option<[i64; 3]> {
        let c = p.map(|x| (x as f64 / d).floor());
        c.iter()
            .all(|x| x.is_finite() && x.abs() < 1e15)
            .then(|| c.map(|x| x as i64))
    };
    let mut cells: HashMap<[i64; 3], Vec<(u32, [f32; 3])>> = HashMap::new();
    for (s, seg) in segments.iter().enumerate() {
        for &i in seg.iter() {
            let Some(p) = points.get(i as usize) else {
                continue;
            };
            if let Some(c) = cell(p) {
                cells.entry(c).or_default().push((s as u32, *p));
            }
        }
    }
    // The segments present in each cube, so that the cubes inside one segment are skipped
    // without comparing points.
    let present: HashMap<[i64; 3], Vec<u32>> = cells
        .iter()
        .map(|(c, v)| {
            let mut s: Vec<u32> = v.iter().map(|x| x.0).collect();
            s.sort_unstable();
            s.dedup();
            (*c, s)
        })
        .collect();
    let d2 = d * d;
    // found[a][b], a < b: whether segments a and b were found touching (a k x k table, so
    // that the inner loops look a pair up in constant time).
    let mut found = Found::new(segments.len());
    for (c, here) in &cells {
        let segs_here = &present[c];
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let n = [c[0] + dx, c[1] + dy, c[2] + dz];
                    let Some(segs_there) = present.get(&n) else {
                        continue;
                    };
                    // Only pairs (a, b) with a here, b there and a < b are looked for.
                    let new_pair = segs_here
                        .iter()
                        .any(|&a| segs_there.iter().any(|&b| a < b && !found.get(a, b)));
                    if !new_pair {
                        continue;
                    }
                    compare(here, &cells[&n], d2, &mut found);
                }
            }
        }
    }
    found.pairs()
}

/// Which pairs of `k` segments touch.
struct Found {
    k: usize,
    touch: Vec<bool>,
}

impl Found {
    fn new(k: usize) -> Found {
        Found {
            k,
            touch: vec![false; k * k],
        }
    }

    fn get(&self, a: u32, b: u32) -> bool {
        self.touch[a as usize * self.k + b as usize]
    }

    fn set(&mut self, a: u32, b: u32) {
        self.touch[a as usize * self.k + b as usize] = true;
    }

    /// The pairs found, `(a, b)` with `a < b`, sorted.
    fn pairs(&self) -> Vec<(usize, usize)> {
        (0..self.k)
            .flat_map(|a| (a + 1..self.k).map(move |b| (a, b)))
            .filter(|&(a, b)| self.touch[a * self.k + b])
            .collect()
    }
}

/// Adds every pair (a, b), a < b, not yet found with a point of `a` in `here` within
/// `sqrt(d2)` of a point of `b` in `there`.
fn compare(here: &[(u32, [f32; 3])], there: &[(u32, [f32; 3])], d2: f64, found: &mut Found) {
    for &(a, p) in here {
        for &(b, q) in there {
            if a >= b || found.get(a, b) {
                continue;
            }
            let dist2: f64 = (0..3).map(|k| (p[k] as f64 - q[k] as f64).powi(2)).sum();
            if dist2 <= d2 {
                found.set(a, b);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A grid of points on the rectangle x in [x0, x1], y in [0, 0.1] at height z, 2 mm apart.
    fn patch(x0: f32, x1: f32, z: f32, pts: &mut Vec<[f32; 3]>) -> Vec<u32> {
        let start = pts.len() as u32;
        let nx = ((x1 - x0) / 0.002).round() as usize;
        for i in 0..=nx {
            for j in 0..=50 {
                pts.push([x0 + 0.002 * i as f32, 0.002 * j as f32, z]);
            }
        }
        (start..pts.len() as u32).collect()
    }

    #[test]
    fn touching_segments_are_found_and_separate_ones_are_not() {
        let mut pts = Vec::new();
        // Two pieces of one surface meeting at a seam (4 mm apart), a third 3 cm away, and a
        // fourth lying on the third, 1 cm above it.
        let a = patch(0.0, 0.1, 0.7, &mut pts);
        let b = patch(0.104, 0.2, 0.7, &mut pts);
        let c = patch(0.23, 0.3, 0.7, &mut pts);
        let d = patch(0.24, 0.28, 0.71, &mut pts);
        let segs = [&a[..], &b[..], &c[..], &d[..]];
        let p = PartParams::default();
        assert_eq!(touching(&pts, &segs, &p), [(0, 1), (2, 3)]);
        // The order of the segments does not matter beyond their numbering.
        let rev = [&d[..], &c[..], &b[..], &a[..]];
        assert_eq!(touching(&pts, &rev, &p), [(0, 1), (2, 3)]);
        // Within 3.5 cm the gap of 3 cm is bridged too (not the 4.1 cm to the fourth); within
        // 3 mm the seam is not.
        let wide = PartParams {
            max_distance: 0.035,
        };
        assert_eq!(touching(&pts, &segs, &wide), [(0, 1), (1, 2), (2, 3)]);
        let tight = PartParams {
            max_distance: 0.003,
        };
        assert_eq!(touching(&pts, &segs, &tight), []);
    }

    #[test]
    fn touching_matches_the_brute_force_pairs() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(5);
        for case in 0..40 {
            let n = rng.random_range(2..6);
            let mut pts: Vec<[f32; 3]> = Vec::new();
            let mut segs: Vec<Vec<u32>> = vec![Vec::new(); n];
            for s in 0..n {
                let centre: [f32; 3] = [rng.random::<f32>() * 0.2, rng.random::<f32>() * 0.2, 0.7];
                for _ in 0..rng.random_range(0..40) {
                    segs[s].push(pts.len() as u32);
                    pts.push(centre.map(|c| c + (rng.random::<f32>() - 0.5) * 0.05));
                }
            }
            let d = rng.random_range(0.002..0.03);
            let mut want = Vec::new();
            for a in 0..n {
                for b in a + 1..n {
                    let close = segs[a].iter().any(|&i| {
                        segs[b].iter().any(|&j| {
                            let (p, q) = (pts[i as usize], pts[j as usize]);
                            (0..3)
                                .map(|k| (p[k] as f64 - q[k] as f64).powi(2))
                                .sum::<f64>()
                                <= d * d
                        })
                    });
                    if close {
                        want.push((a, b));
                    }
                }
            }
            let refs: Vec<&[u32]> = segs.iter().map(|s| s.as_slice()).collect();
            let got = touching(&pts, &refs, &PartParams { max_distance: d });
            assert_eq!(got, want, "case {case}");
        }
    }

    #[test]
    fn degenerate_input_finds_nothing_and_does_not_panic() {
        let pts = [
            [0.0f32, 0.0, 0.7],
            [f32::NAN, 0.0, 0.7],
            [0.001, 0.0, 0.7],
            [f32::INFINITY, 0.0, 0.0],
        ];
        let p = PartParams::default();
        assert_eq!(touching(&pts, &[], &p), []);
        assert_eq!(touching(&pts, &[&[0, 2]], &p), []);
        assert_eq!(touching(&pts, &[&[], &[0]], &p), []);
        // Non-finite points and indices past the cloud are skipped.
        assert_eq!(touching(&pts, &[&[1, 3, 99], &[0]], &p), []);
        assert_eq!(touching(&pts, &[&[0], &[2, 99]], &p), [(0, 1)]);
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let q = PartParams { max_distance: bad };
            assert_eq!(touching(&pts, &[&[0], &[2]], &q), []);
        }
    }
}
