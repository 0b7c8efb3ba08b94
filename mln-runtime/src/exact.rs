//! Exact inference by enumerating every state that respects the blocks: the oracle of the
//! tests, and `--exact` for small networks.

use crate::chains::Marginals;
use crate::error::InferenceError;
use crate::maxwalksat::{MapState, soft_cost};
use crate::network::GroundNetwork;
use crate::state::State;

/// Default limit on the number of enumerated states (about 25 free atoms).
pub const DEFAULT_EXACT_LIMIT: u64 = 1 << 25;

/// Number of states that respect the blocks (saturating).
pub fn state_count(net: &GroundNetwork) -> u64 {
    let mut n: u64 = 1;
    for _ in net.free_atoms() {
        n = n.saturating_mul(2);
    }
    for b in 0..net.n_blocks() {
        n = n.saturating_mul(net.block(b).len() as u64);
    }
    n
}

/// Result of enumeration: marginals and a most probable state.
#[derive(Clone, Debug, PartialEq)]
pub struct ExactResult {
    /// Exact marginals of every atom.
    pub marginals: Marginals,
    /// A most probable state (the first found in enumeration order).
    pub map: MapState,
    /// `ln Z` up to the constants dropped while building the network.
    pub log_z: f64,
}

/// Enumerates every state (at most `limit`).
pub fn exact(net: &GroundNetwork, limit: u64) -> Result<ExactResult, InferenceError> {
    let states = state_count(net);
    if states > limit {
        let blocks = (0..net.n_blocks()).map(|b| net.block(b).len());
        let log2_states = net.free_atoms().len() as f64
            + blocks
                .clone()
                .map(|n| (n.max(1) as f64).log2())
                .sum::<f64>();
        return Err(InferenceError::TooLargeForExact {
            states,
            log2_states,
            atoms: net.free_atoms().len() + blocks.sum::<usize>(),
            limit,
        });
    }
    // Mixed-radix counter: digit i is a free atom (radix 2) or a block (radix = its size).
    let free = net.free_atoms();
    let nb = net.n_blocks();
    let radix: Vec<usize> = free
        .iter()
        .map(|_| 2)
        .chain((0..nb).map(|b| net.block(b).len()))
        .collect();
    let mut digit = vec![0usize; radix.len()];
    let mut values = vec![false; net.n_atoms()];
    for b in 0..nb {
        values[net.block(b)[0] as usize] = true;
    }
    let mut st = State::new(net, values);
    let mut hard_violated = (0..net.n_factors())
        .filter(|&f| net.is_hard(f) && !st.factor_satisfied(f))
        .count() as i64;
    let mut energy = {
        let v = st.values();
        let mut e: f64 = (0..net.n_atoms())
            .filter(|&a| v[a])
            .map(|a| net.bias(a as u32))
            .sum();
        for f in 0..net.n_factors() {
            if !net.is_hard(f) && st.factor_satisfied(f) {
                e += net.weight(f);
            }
        }
        e
    };
    let n = net.n_atoms();
    let mut max = f64::NEG_INFINITY;
    let mut z = 0.0;
    let mut sums = vec![0.0; n];
    let mut best: Option<(f64, Vec<bool>)> = None;

    // Flips atom `a`, keeping energy and the hard violation count.
    let flip = |st: &mut State, a: u32, energy: &mut f64, hard: &mut i64| {
        let (d, _, _) = st.delta(a);
        *energy += if st.value[a as usize] { -d } else { d };
        st.flip_with(a, |f, sat| {
            if net.is_hard(f as usize) {
                *hard += if sat { -1 } else { 1 };
            }
        });
    };

    loop {
        if hard_violated == 0 {
            if energy > max {
                let scale = (max - energy).exp();
                z *= scale;
                for s in &mut sums {
                    *s *= scale;
                }
                max = energy;
            }
            let p = (energy - max).exp();
            z += p;
            for (s, &v) in sums.iter_mut().zip(st.values()) {
                if v {
                    *s += p;
                }
            }
            if best.as_ref().is_none_or(|(e, _)| energy > *e) {
                best = Some((energy, st.values().to_vec()));
            }
        }
        // Advance the counter.
        let mut i = 0;
        loop {
            if i == radix.len() {
                let Some((_, values)) = best else {
                    return Err(InferenceError::NoModel);
                };
                let probs = sums.iter().map(|s| s / z).collect();
                let (cost, hard_violations) = soft_cost(net, &values);
                return Ok(ExactResult {
                    marginals: Marginals {
                        probs,
                        samples: 0,
                        chains: 0,
                        burn_in: 0,
                        rhat: None,
                    },
                    map: MapState {
                        values,
                        cost,
                        hard_violations,
                        flips: 0,
                        timed_out: false,
                    },
                    log_z: max + z.ln(),
                });
            }
            let old = digit[i];
            let new = (old + 1) % radix[i];
            digit[i] = new;
            if i < free.len() {
                flip(&mut st, free[i], &mut energy, &mut hard_violated);
            } else {
                let b = i - free.len();
                let atoms = net.block(b);
                flip(&mut st, atoms[old], &mut energy, &mut hard_violated);
                flip(&mut st, atoms[new], &mut energy, &mut hard_violated);
                st.block_true[b] = atoms[new];
            }
            if new != 0 {
                break;
            }
            i += 1;
        }
    }
}

/// Exact marginals by enumerating each connected component of the network on its own (atoms
/// joined by a factor or a block): a scene whose items are independent given the evidence
/// (no formula links two of them) costs the sum of its items' states, not their product.
/// Fails like [`exact`] when one component has more than `limit` states.
pub fn exact_by_component(net: &GroundNetwork, limit: u64) -> Result<Marginals, InferenceError> {
    use crate::network::{Lit, NetworkBuilder};
    let n = net.n_atoms();
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(parent: &mut [usize], mut a: usize) -> usize {
        while parent[a] != a {
            parent[a] = parent[parent[a]];
            a = parent[a];
        }
        a
    }
    fn join(parent: &mut [usize], a: usize, b: usize) {
        let (ra, rb) = (root(parent, a), root(parent, b));
        if ra != rb {
            parent[ra.max(rb)] = ra.min(rb);
        }
    }
    for b in 0..net.n_blocks() {
        let atoms = net.block(b);
        for w in atoms.windows(2) {
            join(&mut parent, w[0] as usize, w[1] as usize);
        }
    }
    for f in 0..net.n_factors() {
        if let Some(first) = first_atom_of(net, f) {
            for l in net.factor_clauses(f).flat_map(|c| net.clause(c)) {
                join(&mut parent, first, l.atom() as usize);
            }
        }
    }
    // Components in order of their least atom; each atom's place in its component.
    let mut component = vec![usize::MAX; n];
    let mut members: Vec<Vec<usize>> = Vec::new();
    for a in 0..n {
        let r = root(&mut parent, a);
        if component[r] == usize::MAX {
            component[r] = members.len();
            members.push(Vec::new());
        }
        component[a] = component[r];
        members[component[a]].push(a);
    }
    let mut local = vec![0u32; n];
    for m in &members {
        for (i, &a) in m.iter().enumerate() {
            local[a] = i as u32;
        }
    }
    let mut builders: Vec<NetworkBuilder> = members
        .iter()
        .map(|m| {
            let mut b = NetworkBuilder::new();
            b.add_atoms(m.len());
            b
        })
        .collect();
    for a in 0..n {
        let bias = net.bias(a as u32);
        if bias != 0.0 {
            builders[component[a]].add_clause(bias, &[Lit::pos(local[a])], 0);
        }
    }
    for f in 0..net.n_factors() {
        // A factor's atoms are all in one component (they were joined): its first atom's.
        let Some(owner) = first_atom_of(net, f) else {
            continue;
        };
        let clauses: Vec<Vec<Lit>> = net
            .factor_clauses(f)
            .map(|c| {
                net.clause(c)
                    .iter()
                    .map(|l| Lit::new(local[l.atom() as usize], l.is_positive()))
                    .collect()
            })
            .collect();
        builders[component[owner]].add_factor(net.weight(f), clauses, net.origin(f));
    }
    for b in 0..net.n_blocks() {
        let atoms = net.block(b);
        let c = component[atoms[0] as usize];
        let ids: Vec<u32> = atoms.iter().map(|&a| local[a as usize]).collect();
        builders[c].add_block(&ids);
    }
    let mut probs = vec![0.0; n];
    for (m, b) in members.iter().zip(builders) {
        let sub = b.build()?;
        let r = exact(&sub, limit)?;
        for (i, &a) in m.iter().enumerate() {
            probs[a] = r.marginals.probs[i];
        }
    }
    Ok(Marginals {
        probs,
        samples: 0,
        chains: 0,
        burn_in: 0,
        rhat: None,
    })
}

/// The first atom of factor `f`, if it has one.
fn first_atom_of(net: &GroundNetwork, f: usize) -> Option<usize> {
    net.factor_clauses(f)
        .flat_map(|c| net.clause(c))
        .next()
        .map(|l| l.atom() as usize)
}
