//! The hand-specialised sampler for exactly the 20-value object model of
//! `benches/models/objects20.mln`: the ceiling of the `!`-block workload.
//!
//! Evidence is folded into one vector per cluster, `exp` of its constant energies (the class
//! prior and its shape's formulas); each pair of neighbours contributes a factor that depends
//! only on the neighbour's value, so every factor is `exp` of one row of a 20 x 20 table,
//! computed once. A block update multiplies its constant vector by one precomputed row per
//! neighbour, then draws one value against the running sum: one random draw and no `exp` per
//! update, `f32` arithmetic over 20 lanes.
use mln_runtime::Rng;

/// Values of the block.
pub const K: usize = 20;

pub struct Objects20 {
    /// Per cluster: `exp` of its constant energies.
    e0: Vec<[f32; K]>,
    /// CSR adjacency: the distinct neighbours of each cluster.
    start: Vec<u32>,
    adj: Vec<u32>,
    /// `m[u][v]`: the factor of a neighbour of value `u` on value `v`.
    m: [[f32; K]; K],
    /// The value of each cluster's block.
    obj: Vec<u8>,
}

/// The weights of the model file, read by the shape of its lines.
struct Weights {
    objects: Vec<String>,
    shapes: Vec<String>,
    prior: [f64; K],
    /// `(shape, object)`.
    shape: Vec<(usize, usize, f64)>,
    /// `isNextTo(c, d) ^ object(c, x) ^ object(d, y)`: `(x, y)`.
    pair: Vec<(usize, usize, f64)>,
    /// `isNextTo(c, d) ^ object(c, o) ^ object(d, o)`.
    same: f64,
}

fn names(line: &str) -> Vec<String> {
    let inner = line.split('{').nth(1).unwrap().trim_end_matches('}');
    inner.split(',').map(|s| s.trim().to_string()).collect()
}

/// The constant in argument position 2 of every `pred(c, X)` atom of `f`, in order.
fn seconds<'a>(f: &'a str, pred: &str) -> Vec<&'a str> {
    f.split('^')
        .filter_map(|a| {
            let a = a.trim().strip_prefix(pred)?.strip_prefix('(')?;
            Some(a.trim_end_matches(')').split(',').nth(1)?.trim())
        })
        .collect()
}

fn weights(text: &str) -> Weights {
    let mut w = Weights {
        objects: Vec::new(),
        shapes: Vec::new(),
        prior: [0.0; K],
        shape: Vec::new(),
        pair: Vec::new(),
        same: 0.0,
    };
    for line in text.lines().map(str::trim) {
        if line.starts_with("object =") {
            w.objects = names(line);
        } else if line.starts_with("shape =") {
            w.shapes = names(line);
        }
        let Some((wt, f)) = line.split_once(' ') else {
            continue;
        };
        let Ok(wt) = wt.parse::<f64>() else { continue };
        let obj = |x: &str| w.objects.iter().position(|o| o == x);
        let o = seconds(f, "object");
        let s = seconds(f, "shape");
        if f.starts_with("isNextTo") {
            match (obj(o[0]), obj(o[1])) {
                (Some(x), Some(y)) => w.pair.push((x, y, wt)),
                _ => w.same = wt,
            }
        } else if let [sh] = s[..] {
            let sh = w.shapes.iter().position(|x| x == sh).unwrap();
            w.shape.push((sh, obj(o[0]).unwrap(), wt));
        } else {
            w.prior[obj(o[0]).unwrap()] += wt;
        }
    }
    assert_eq!(w.objects.len(), K);
    w
}

impl Objects20 {
    /// The sampler for the model text `mln` and the evidence: each cluster's shape by name,
    /// and the `isNextTo` pairs (both directions given, as the benchmark's evidence does).
    pub fn new(mln: &str, shapes: &[String], next: &[(u32, u32)], seed: u64) -> Self {
        let w = weights(mln);
        let n = shapes.len();
        let shape_of: Vec<usize> = shapes
            .iter()
            .map(|s| w.shapes.iter().position(|x| x == s).unwrap())
            .collect();
        let e0 = (0..n)
            .map(|c| {
                let mut e = w.prior;
                for &(sh, o, wt) in &w.shape {
                    if sh == shape_of[c] {
                        e[o] += wt;
                    }
                }
                e.map(|x| x.exp() as f32)
            })
            .collect();
        // A neighbour d of c with value u: the groundings isNextTo(c, d) and isNextTo(d, c)
        // of every pair formula, and of the same-object formula.
        let mut m = [[0.0f64; K]; K];
        for (u, row) in m.iter_mut().enumerate() {
            row[u] += 2.0 * w.same;
            for &(x, y, wt) in &w.pair {
                if y == u {
                    row[x] += wt; // object(c, x) ^ object(d, u)
                }
                if x == u {
                    row[y] += wt; // object(d, u) ^ object(c, y)
                }
            }
        }
        let m = m.map(|row| row.map(|x| x.exp() as f32));
        let mut nb = vec![Vec::new(); n];
        for &(c, d) in next {
            nb[c as usize].push(d);
        }
        let (mut start, mut adj) = (vec![0u32], Vec::new());
        for l in &mut nb {
            l.sort_unstable();
            l.dedup();
            adj.extend_from_slice(l);
            start.push(adj.len() as u32);
        }
        let mut rng = Rng::new(seed);
        let obj = (0..n).map(|_| rng.below(K as u32) as u8).collect();
        Objects20 {
            e0,
            start,
            adj,
            m,
            obj,
        }
    }

    /// Atom updates per sweep (20 per block), as the engines count them.
    pub fn unknown_atoms(&self) -> usize {
        K * self.obj.len()
    }

    /// The value of every block now.
    pub fn values(&self) -> &[u8] {
        &self.obj
    }

    #[inline(never)]
    pub fn sweep(&mut self, rng: &mut Rng) {
        for (c, e0) in self.e0.iter().enumerate() {
            let mut p = *e0;
            let (lo, hi) = (self.start[c] as usize, self.start[c + 1] as usize);
            for &d in &self.adj[lo..hi] {
                let row = &self.m[self.obj[d as usize] as usize];
                for (x, y) in p.iter_mut().zip(row) {
                    *x *= *y;
                }
            }
            let z: f32 = p.iter().sum();
            let mut u = (rng.next_u64() >> 40) as f32 * (1.0 / (1u32 << 24) as f32) * z;
            let mut pick = K - 1;
            for (v, &x) in p.iter().enumerate() {
                if u < x {
                    pick = v;
                    break;
                }
                u -= x;
            }
            self.obj[c] = pick as u8;
        }
    }
}
