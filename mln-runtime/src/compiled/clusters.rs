//! Hard clusters: small sets of unknown atoms tied by hard formulas, found once and resampled
//! jointly, the same way by the generated samplers and by the interpreted `GibbsChain`.

use super::{argmax_feasible, draw_block};
use crate::rng::Rng;

/// Largest set of unknown atoms tied by hard formulas that a generated sampler resamples
/// jointly (the interpreted engine's limit, [`crate::gibbs::MAX_HARD_CLUSTER`]).
pub const MAX_HARD_CLUSTER: usize = crate::gibbs::MAX_HARD_CLUSTER;

/// Groups unknown atoms `0..n` tied by hard groundings (`links`, pairs of atoms of one hard
/// grounding) into connected components; those of 2 to [`MAX_HARD_CLUSTER`] atoms with no block
/// atom (`in_block`) are returned as clusters, with a per-atom membership flag.
pub fn hard_clusters(
    n: usize,
    links: &[(u32, u32)],
    in_block: &[bool],
) -> (Vec<Vec<u32>>, Vec<bool>) {
    let mut parent: Vec<u32> = (0..n as u32).collect();
    fn find(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            p[x as usize] = p[p[x as usize] as usize];
            x = p[x as usize];
        }
        x
    }
    let mut tied = vec![false; n];
    for &(a, b) in links {
        tied[a as usize] = true;
        tied[b as usize] = true;
        let (x, y) = (find(&mut parent, a), find(&mut parent, b));
        if x != y {
            parent[x as usize] = y;
        }
    }
    let mut groups: std::collections::BTreeMap<u32, Vec<u32>> = Default::default();
    for a in 0..n as u32 {
        if tied[a as usize] {
            let r = find(&mut parent, a);
            groups.entry(r).or_default().push(a);
        }
    }
    let mut member = vec![false; n];
    let mut out = Vec::new();
    for (_, g) in groups {
        if g.len() >= 2 && g.len() <= MAX_HARD_CLUSTER && g.iter().all(|&a| !in_block[a as usize]) {
            for &a in &g {
                member[a as usize] = true;
            }
            out.push(g);
        }
    }
    (out, member)
}

/// The atoms of hard clusters as a joint update sees them, by id: implemented by a generated
/// sampler's state (ids as in its tallies) and by the interpreted `GibbsChain` (atom ids).
pub trait JointAtoms {
    /// The log-odds of atom `a` (log-weight with it true minus false) in the current state.
    fn log_odds(&mut self, a: u32) -> f64;
    /// The current value of atom `a`.
    fn value(&self, a: u32) -> bool;
    /// Flips atom `a`.
    fn flip(&mut self, a: u32);
    /// Whether the current state satisfies the hard formulas around the cluster `atoms`.
    fn feasible(&self, atoms: &[u32]) -> bool;
}

/// Resamples (with `greedy`, maximises) the atoms of one hard cluster jointly: visits their
/// `2^k` states in Gray-code order, keeping the log-weight incrementally (`-inf` for an
/// infeasible state), then moves to a state drawn from the exact conditional (the best one).
/// `scratch` holds at least `2^k` values. True if the state changed.
#[inline]
pub fn resample_cluster<A: JointAtoms + ?Sized>(
    s: &mut A,
    atoms: &[u32],
    scratch: &mut [f64],
    rng: &mut Rng,
    greedy: bool,
) -> bool {
    let k = atoms.len();
    let mut energy = 0.0;
    let mut mask = 0usize;
    // scratch[mask]: log-weight of the state that flips the atoms in `mask`.
    scratch[0] = if s.feasible(atoms) {
        0.0
    } else {
        f64::NEG_INFINITY
    };
    for i in 1..1usize << k {
        let j = i.trailing_zeros() as usize;
        let a = atoms[j];
        let d = s.log_odds(a);
        energy += if s.value(a) { -d } else { d };
        s.flip(a);
        mask ^= 1 << j;
        scratch[mask] = if s.feasible(atoms) {
            energy
        } else {
            f64::NEG_INFINITY
        };
    }
    let e = &mut scratch[..1usize << k];
    let pick = if greedy {
        argmax_feasible(e).unwrap_or(0)
    } else {
        draw_block(rng, e).unwrap_or(0)
    };
    let mut diff = mask ^ pick;
    while diff != 0 {
        s.flip(atoms[diff.trailing_zeros() as usize]);
        diff &= diff - 1;
    }
    pick != 0
}

/// [`resample_cluster`] for each of `clusters` in turn; true if any changed.
#[inline]
pub fn resample_clusters<A: JointAtoms + ?Sized>(
    s: &mut A,
    clusters: &[Vec<u32>],
    scratch: &mut [f64],
    rng: &mut Rng,
    greedy: bool,
) -> bool {
    let mut changed = false;
    for atoms in clusters {
        changed |= resample_cluster(s, atoms, scratch, rng, greedy);
    }
    changed
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three atoms with biases and the hard formula `a0 => a1` (violated when a0 ∧ ¬a1).
    struct Toy {
        v: [bool; 3],
        bias: [f64; 3],
    }

    impl JointAtoms for Toy {
        fn log_odds(&mut self, a: u32) -> f64 {
            self.bias[a as usize]
        }
        fn value(&self, a: u32) -> bool {
            self.v[a as usize]
        }
        fn flip(&mut self, a: u32) {
            self.v[a as usize] = !self.v[a as usize];
        }
        fn feasible(&self, _: &[u32]) -> bool {
            !self.v[0] || self.v[1]
        }
    }

    #[test]
    fn joint_draws_follow_the_exact_conditional_and_greedy_finds_the_best_state() {
        let bias = [1.0, -0.5, 0.3];
        let mut s = Toy {
            v: [false; 3],
            bias,
        };
        let mut scratch = vec![0.0; 8];
        let mut rng = Rng::new(3);
        let mut hits = [0u32; 8];
        let n = 60_000;
        for _ in 0..n {
            resample_cluster(&mut s, &[0, 1, 2], &mut scratch, &mut rng, false);
            hits[s
                .v
                .iter()
                .enumerate()
                .map(|(i, &b)| (b as usize) << i)
                .sum::<usize>()] += 1;
        }
        // Exact: weight exp(sum of biases of true atoms), zero for a0 ∧ ¬a1.
        let w = |m: usize| {
            if m & 1 != 0 && m & 2 == 0 {
                0.0
            } else {
                (0..3)
                    .filter(|&i| m >> i & 1 != 0)
                    .map(|i| bias[i])
                    .sum::<f64>()
                    .exp()
            }
        };
        let z: f64 = (0..8).map(w).sum();
        for (m, &h) in hits.iter().enumerate() {
            let p = h as f64 / n as f64;
            assert!(
                (p - w(m) / z).abs() < 0.01,
                "state {m}: {p} vs {}",
                w(m) / z
            );
        }
        // Greedy from an infeasible start: the most probable state, a0 ∧ a1 ∧ a2.
        let mut s = Toy {
            v: [true, false, false],
            bias,
        };
        assert!(resample_cluster(
            &mut s,
            &[0, 1, 2],
            &mut scratch,
            &mut rng,
            true
        ));
        assert_eq!(s.v, [true, true, true]);
        assert!(!resample_clusters(
            &mut s,
            &[vec![0, 1, 2]],
            &mut scratch,
            &mut rng,
            true
        ));
    }
}
