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

/// Most joint states of a group of linked units that a sampler resamples jointly (see
/// [`block_groups`]): generated samplers and the interpreted `GibbsChain` alike.
pub const MAX_GROUP_STATES: usize = 64;

/// The number of values of unit `u` of [`block_groups`]: a block's length, or 2.
fn unit_radix(block_sizes: &[usize], u: u32) -> usize {
    block_sizes.get(u as usize).copied().unwrap_or(2)
}

/// The joint state count of the units `g` of [`block_groups`].
pub fn group_states(block_sizes: &[usize], g: &[u32]) -> usize {
    g.iter()
        .map(|&u| unit_radix(block_sizes, u))
        .fold(1usize, |p, k| p.saturating_mul(k))
}

/// The sets of linked units that Gibbs resamples jointly, by enumerating their joint states.
///
/// Units are the `!` blocks `0..block_sizes.len()` (`block_sizes[b]` values each) and the free
/// atoms, unit `block_sizes.len() + a` for atom `a < n_atoms`; `links` are pairs of units of one
/// grounding, in the order their groundings are met (duplicates and self-pairs are harmless).
///
/// Single-block updates stall when two blocks are strongly coupled: with `object(?c1, A) ^
/// object(?c2, B)` heavily weighted and hard `!(object(?c1, A) ^ object(?c2, A))`, moving
/// from (A, B) to (B, A) passes through a state of tiny probability. Each connected component
/// of linked units that holds a block and has at most [`MAX_GROUP_STATES`] joint states is
/// one group; a larger one contributes each linked pair of at most that many states instead
/// (pairs may overlap: each update is a valid Gibbs step on its own). Components without a
/// block are left to single-site updates and hard clusters; units of one value are left out
/// (they have nothing to enumerate), so a group has at most 6 units.
pub fn block_groups(block_sizes: &[usize], n_atoms: usize, links: &[(u32, u32)]) -> Vec<Vec<u32>> {
    let nb = block_sizes.len();
    let nu = nb + n_atoms;
    let mut parent: Vec<usize> = (0..nu).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    // A component holding a linked pair has at least the pair's joint states: where every
    // pair has more than a group may, there is no group (the 20-value blocks of an object
    // model, whose every grounding links two of them).
    let small =
        |&(a, b): &(u32, u32)| a != b && group_states(block_sizes, &[a, b]) <= MAX_GROUP_STATES;
    if !links.iter().any(small) {
        return Vec::new();
    }
    // The distinct linked pairs, in order (a sorted vector: a set's insertions cost more than
    // the rest of a small scene's preparation, with one link per grounding).
    let mut pairs: Vec<(u32, u32)> = links
        .iter()
        .filter(|&&(a, b)| a != b)
        .map(|&(a, b)| (a.min(b), a.max(b)))
        .collect();
    pairs.sort_unstable();
    pairs.dedup();
    for &(a, b) in &pairs {
        let (x, y) = (find(&mut parent, a as usize), find(&mut parent, b as usize));
        if x != y {
            parent[x] = y;
        }
    }
    // Only linked units can share a component (the others are left alone): gathered in
    // increasing order, as a pass over every unit would.
    let mut linked: Vec<u32> = pairs.iter().flat_map(|&(a, b)| [a, b]).collect();
    linked.sort_unstable();
    linked.dedup();
    let mut comps: std::collections::BTreeMap<usize, Vec<u32>> = Default::default();
    for &u in &linked {
        let r = find(&mut parent, u as usize);
        comps.entry(r).or_default().push(u);
    }
    let many = |u: &u32| unit_radix(block_sizes, *u) > 1;
    let mut out = Vec::new();
    for (_, mut comp) in comps {
        if comp.len() < 2 || comp[0] as usize >= nb {
            continue;
        }
        if group_states(block_sizes, &comp) <= MAX_GROUP_STATES {
            comp.retain(many);
            if !comp.is_empty() {
                out.push(comp);
            }
        } else {
            let from = pairs.partition_point(|&p| p < (comp[0], 0));
            for &(x, y) in &pairs[from..] {
                if comp.binary_search(&x).is_ok()
                    && many(&x)
                    && many(&y)
                    && group_states(block_sizes, &[x, y]) <= MAX_GROUP_STATES
                {
                    out.push(vec![x, y]);
                }
            }
        }
    }
    out
}

/// The units of a group (see [`block_groups`]) as a joint update sees them: implemented by a
/// generated sampler's state and by the interpreted `GibbsChain`.
pub trait JointUnits {
    /// The number of values of unit `u`.
    fn radix(&self, u: u32) -> usize;
    /// The current value of unit `u` (`0..radix`: a block's position of its true atom, an
    /// atom's truth).
    fn digit(&self, u: u32) -> usize;
    /// Moves unit `u` to value `v`, adding the change in soft log-weight to `energy`.
    fn step(&mut self, u: u32, v: usize, energy: &mut f64);
    /// Moves unit `u` to value `v`, without accounting.
    fn put(&mut self, u: u32, v: usize);
    /// Whether the current state is allowed by the hard formulas around the units `g`.
    fn feasible(&mut self, g: &[u32]) -> bool;
}

/// Resamples (with `greedy`, maximises) the units `g` jointly from their exact conditional:
/// visits every joint state (an odometer over the units counted from their current values,
/// each step one unit move), keeping the soft log-weight incrementally (`-inf` for a state
/// that is not feasible), then moves to a state drawn in proportion to its weight (the best
/// one). `g` has at most 8 units and [`MAX_GROUP_STATES`] states; `scratch` holds at least as
/// many values. True if the state changed.
pub fn resample_group<U: JointUnits + ?Sized>(
    s: &mut U,
    g: &[u32],
    scratch: &mut [f64],
    rng: &mut Rng,
    greedy: bool,
) -> bool {
    let mut start = [0usize; 8];
    let mut radix = [0usize; 8];
    let mut n = 1usize;
    for (i, &u) in g.iter().enumerate() {
        start[i] = s.digit(u);
        radix[i] = s.radix(u);
        n *= radix[i];
    }
    let mut digit = start;
    let mut energy = 0.0f64;
    // scratch[t]: state t, whose digits are the start's plus t's mixed-radix digits.
    scratch[0] = if s.feasible(g) {
        0.0
    } else {
        f64::NEG_INFINITY
    };
    let mut advance = |s: &mut U, energy: &mut f64| {
        for (i, &u) in g.iter().enumerate() {
            digit[i] = (digit[i] + 1) % radix[i];
            s.step(u, digit[i], energy);
            if digit[i] != start[i] {
                break;
            }
        }
    };
    for e in &mut scratch[1..n] {
        advance(s, &mut energy);
        *e = if s.feasible(g) {
            energy
        } else {
            f64::NEG_INFINITY
        };
    }
    // The last step wraps every digit: back at the current state.
    advance(s, &mut energy);
    let e = &mut scratch[..n];
    let pick = if greedy {
        argmax_feasible(e).unwrap_or(0)
    } else {
        draw_block(rng, e).unwrap_or(0)
    };
    let mut rest = pick;
    for (i, &u) in g.iter().enumerate() {
        let k = radix[i];
        let d = (start[i] + rest % k) % k;
        rest /= k;
        if d != start[i] {
            s.put(u, d);
        }
    }
    pick != 0
}

/// [`resample_group`] for each of `groups` in turn; true if any changed.
#[inline]
pub fn resample_groups<U: JointUnits + ?Sized>(
    s: &mut U,
    groups: &[Vec<u32>],
    scratch: &mut [f64],
    rng: &mut Rng,
    greedy: bool,
) -> bool {
    let mut changed = false;
    for g in groups {
        changed |= resample_group(s, g, scratch, rng, greedy);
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
    fn groups_are_small_components_or_their_small_pairs() {
        // Blocks 0..4 of 2, 2, 40 and 2 values; atoms 0..3 are units 4..7.
        let sizes = [2, 2, 40, 2];
        let groups = |links: &[(u32, u32)]| block_groups(&sizes, 3, links);
        // A component of 8 states is one group (self-links and repeats are harmless).
        assert_eq!(groups(&[(0, 1), (1, 0), (1, 1), (4, 0)]), [vec![0, 1, 4]]);
        // One of 160: its pairs of at most 64 states.
        assert_eq!(groups(&[(0, 1), (1, 2), (3, 3)]), [vec![0, 1]]);
        assert_eq!(
            groups(&[(1, 2), (0, 1), (2, 3), (5, 3)]),
            [vec![0, 1], vec![3, 5]]
        );
        // Only pairs of more than 64 states, or no block: no group.
        assert!(groups(&[(2, 0), (3, 2)]).is_empty());
        assert!(groups(&[(5, 6)]).is_empty());
        assert!(groups(&[]).is_empty());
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
