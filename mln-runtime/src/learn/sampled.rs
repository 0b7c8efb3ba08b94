//! Discriminative learning when query atoms are linked by formulas (the conditional likelihood
//! does not factorise): Alchemy's approach. The gradient `n_f(data) - E[n_f | evidence]` takes
//! the expectation from MC-SAT samples of the query atoms given the evidence, and weights move
//! by diagonal Newton steps, the curvature being the sampled variance of each count.
//!
//! Only groundings whose evaluation in the data reads a query atom can change with the query
//! atoms (the others evaluate along the same path whatever the query atoms are), so each
//! sample is scored on those groundings alone; they are listed once per (formula, world).

use super::world::{Probe, TrainingWorld};
use crate::chains::Chain;
use crate::ground::{GroundOptions, ground_world_ids};
use crate::mcsat::{McSatChain, SampleSatConfig};
use crate::rng::Rng;
use mln_syntax::eval::{self, Context};
use mln_syntax::{ConstantId, Database, FormulaDef, GroundAtom, Model};

/// MC-SAT settings of sampled discriminative learning.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledConfig {
    /// Weight updates.
    pub iterations: usize,
    /// MC-SAT samples per world and update.
    pub samples: usize,
    /// MC-SAT steps discarded before the samples of every update.
    pub burn_in: usize,
    /// Seed.
    pub seed: u64,
    /// Largest change of one weight in one update.
    pub max_step: f64,
}

impl Default for SampledConfig {
    fn default() -> Self {
        SampledConfig {
            iterations: 100,
            samples: 50,
            burn_in: 10,
            seed: 1,
            max_step: 1.0,
        }
    }
}

/// The groundings of one formula in one world that read a query atom: their free-variable
/// bindings, flattened.
#[derive(Debug, Clone, Default)]
pub(crate) struct QueryGroundings {
    pub bindings: Vec<ConstantId>,
    pub width: usize,
    /// Number of groundings listed.
    pub n: usize,
    /// How many of them are true in the data.
    pub true_in_data: u64,
}

/// Lists the groundings of `def` (world ids) that read an atom of a `query` predicate.
pub(crate) fn query_groundings(
    world: &TrainingWorld,
    def: &FormulaDef,
    query: &[bool],
) -> QueryGroundings {
    let mut groundings = super::counts::Groundings::new(world, def);
    let mut out = QueryGroundings {
        width: groundings.free.len(),
        ..Default::default()
    };
    let ctx = Context {
        def,
        domain_sizes: &world.sizes,
    };
    let mut binding = vec![ConstantId(0); def.variables.len()];
    let mut rec = Vec::new();
    while groundings.next(&mut binding) {
        rec.clear();
        let mut probe = Probe {
            world,
            over: None,
            scored: query,
            record: Some(&mut rec),
            state: None,
            atoms: None,
        };
        let t = eval::formula(&ctx, &def.formula, &mut binding, &mut probe);
        if !rec.is_empty() {
            out.bindings
                .extend(groundings.free.iter().map(|v| binding[v.index()]));
            out.true_in_data += t as u64;
            out.n += 1;
        }
    }
    out
}

/// True groundings among `q` with the query atoms as in `state`.
fn count(
    world: &TrainingWorld,
    def: &FormulaDef,
    q: &QueryGroundings,
    query: &[bool],
    state: &[Vec<u32>],
) -> f64 {
    let ctx = Context {
        def,
        domain_sizes: &world.sizes,
    };
    let free = def.free_variables();
    let mut binding = vec![ConstantId(0); def.variables.len()];
    let mut n = 0.0;
    for g in 0..q.n {
        for (i, v) in free.iter().enumerate() {
            binding[v.index()] = q.bindings[g * q.width + i];
        }
        let mut probe = Probe {
            world,
            over: None,
            scored: query,
            record: None,
            state: Some(state),
            atoms: None,
        };
        n += eval::formula(&ctx, &def.formula, &mut binding, &mut probe) as u32 as f64;
    }
    n
}

/// Per formula: the sampled mean and variance of its count over the query groundings.
pub(crate) struct Moments {
    pub mean: Vec<f64>,
    pub var: Vec<f64>,
}

/// MC-SAT moments of every formula's count in one world. `formulas`: world-space formulas with
/// their current weights (`f64::INFINITY` for hard), and their query groundings.
#[allow(clippy::too_many_arguments)]
pub(crate) fn world_moments(
    base: &Model,
    world: &TrainingWorld,
    db: &Database,
    formulas: &[(FormulaDef, &QueryGroundings)],
    query: &[bool],
    query_names: &[String],
    cfg: &SampledConfig,
    stream: u64,
) -> Result<Moments, String> {
    // The evidence: every true atom of a non-query predicate (closed world), in the world's ids.
    let mut model = base.clone();
    model.formulas = formulas.iter().map(|(d, _)| d.clone()).collect();
    let mut ev = Database::default();
    ev.domains = world.domains.clone();
    for a in &db.true_atoms {
        if !query[a.predicate.index()] {
            ev.add(&model, a.clone(), true).map_err(|e| e.to_string())?;
        }
    }
    let opts = GroundOptions {
        queries: query_names.to_vec(),
        ..GroundOptions::default()
    };
    let g = ground_world_ids(&model, &ev, &opts).map_err(|e| e.to_string())?;
    let net = &g.network;
    // Start from the data (it satisfies the hard formulas and the blocks).
    let values: Vec<bool> = g
        .atoms
        .iter()
        .map(|a| {
            let l = &world.preds[a.predicate.index()];
            l.holds_index(l.atom_index(&a.args))
        })
        .collect();
    let mut chain = McSatChain::new(net, values, SampleSatConfig::default());
    let mut rng = Rng::stream(cfg.seed, stream);
    // The query state, initialised to the data, then overwritten from each sample.
    let mut state: Vec<Vec<u32>> = world
        .preds
        .iter()
        .enumerate()
        .map(|(p, l)| {
            if query[p] {
                (0..l.n_vars).map(|v| l.actual(v)).collect()
            } else {
                Vec::new()
            }
        })
        .collect();
    let nf = formulas.len();
    let (mut sum, mut sq) = (vec![0.0; nf], vec![0.0; nf]);
    for _ in 0..cfg.burn_in {
        chain.step(&mut rng);
    }
    for _ in 0..cfg.samples {
        chain.step(&mut rng);
        set_state(world, &g.atoms, chain.values(), &mut state);
        for (i, (def, q)) in formulas.iter().enumerate() {
            let c = count(world, def, q, query, &state);
            sum[i] += c;
            sq[i] += c * c;
        }
    }
    let n = cfg.samples.max(1) as f64;
    let mean: Vec<f64> = sum.iter().map(|s| s / n).collect();
    let var = sq
        .iter()
        .zip(&mean)
        .map(|(s, m)| (s / n - m * m).max(0.0))
        .collect();
    Ok(Moments { mean, var })
}

fn set_state(world: &TrainingWorld, atoms: &[GroundAtom], values: &[bool], state: &mut [Vec<u32>]) {
    for (a, &v) in atoms.iter().zip(values) {
        let p = a.predicate.index();
        if state[p].is_empty() {
            continue;
        }
        let l = &world.preds[p];
        let (var, val) = l.var_of(&a.args);
        match l.block {
            Some(_) => {
                if v {
                    state[p][var] = val;
                }
            }
            None => state[p][var] = v as u32,
        }
    }
}
