//! One call from a model and a world to query results: grounding, then the chosen method.
//! What `mlnc infer` runs for each database, and what other front ends can call.

use crate::chains::{GibbsConfig, Progress};
use crate::error::InferenceError;
use crate::exact::{DEFAULT_EXACT_LIMIT, exact};
use crate::gibbs::gibbs_with_progress;
use crate::ground::{GroundError, GroundOptions, Grounding, ground};
use crate::maxwalksat::{MaxWalkSatConfig, max_walk_sat};
use crate::mcsat::{McSatConfig, mc_sat_with_progress};
use mln_syntax::{Database, Model};
use std::cmp::Ordering;

/// The inference method and its settings.
#[derive(Clone, Debug, PartialEq)]
pub enum Method {
    /// Exact enumeration (at most `limit` states).
    Exact {
        /// Most states enumerated.
        limit: u64,
    },
    /// Gibbs sampling.
    Gibbs(GibbsConfig),
    /// MC-SAT.
    McSat(McSatConfig),
    /// MAP/MPE by MaxWalkSAT.
    Map(MaxWalkSatConfig),
}

impl Default for Method {
    /// MC-SAT, as Alchemy.
    fn default() -> Self {
        Method::McSat(McSatConfig::default())
    }
}

impl Method {
    /// Exact enumeration with the default limit.
    pub fn exact() -> Self {
        Method::Exact {
            limit: DEFAULT_EXACT_LIMIT,
        }
    }
}

/// Why inference on a world failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InferError {
    /// Grounding failed.
    #[error(transparent)]
    Ground(#[from] GroundError),
    /// The method failed.
    #[error(transparent)]
    Inference(#[from] InferenceError),
    /// Local search found no state satisfying the hard formulas: those still violated.
    #[error(
        "found no state satisfying the hard formulas ({violated} ground formula(s) still violated after {flips} flips): {}",
        formulas.join("; ")
    )]
    HardUnsatisfiable {
        /// Flips made.
        flips: u64,
        /// Hard ground formulas still violated.
        violated: usize,
        /// Per violated formula: its text and place, how many of its groundings, and the
        /// atoms of one of them.
        formulas: Vec<String>,
    },
}

/// `e`, with the hard formulas a [`InferenceError::HardUnsatisfiable`] leaves violated named
/// (text, place, and the atoms of one violated grounding); other errors as they are.
fn unsatisfiable(model: &Model, grounding: &Grounding, e: InferenceError) -> InferError {
    let InferenceError::HardUnsatisfiable {
        flips,
        violated,
        factors,
    } = e
    else {
        return e.into();
    };
    let net = &grounding.network;
    // (origin formula, violated groundings, the first one's factor), in formula order.
    let mut per: Vec<(u32, usize, usize)> = Vec::new();
    for &f in &factors {
        let o = net.origin(f);
        match per.iter_mut().find(|p| p.0 == o) {
            Some(p) => p.1 += 1,
            None => per.push((o, 1, f)),
        }
    }
    per.sort_by_key(|p| p.0);
    let formulas = per
        .iter()
        .take(5)
        .map(|&(o, n, f)| {
            let mut atoms: Vec<&str> = net
                .factor_clauses(f)
                .flat_map(|c| net.clause(c).iter().map(|l| grounding.atom_name(l.atom())))
                .collect();
            atoms.dedup();
            let text = match (o as usize) < model.formulas.len() {
                true => crate::ground::formula_text(model, o as usize),
                false => format!("formula {o}"),
            };
            format!(
                "`{text}`: {n} grounding(s), e.g. over {}",
                atoms.iter().take(8).copied().collect::<Vec<_>>().join(", ")
            )
        })
        .chain((per.len() > 5).then(|| format!("and {} more formula(s)", per.len() - 5)))
        .collect();
    InferError::HardUnsatisfiable {
        flips,
        violated,
        formulas,
    }
}

/// The result for one world: each inferred query atom with its probability (1 or 0 for MAP),
/// sorted by name (natural order: `P2` before `P10`).
#[derive(Clone, Debug)]
pub struct WorldResult {
    /// `(atom, probability)`.
    pub atoms: Vec<(String, f64)>,
    /// The grounding (network, atom names, figures).
    pub grounding: Grounding,
    /// Tallied sweeps (or MC-SAT steps) per chain, for the sampling methods: fewer than
    /// planned when a convergence test or a time limit stopped the run.
    pub samples: Option<usize>,
    /// The largest Gelman-Rubin statistic over the atoms at the end, for the sampling
    /// methods run with two or more chains.
    pub rhat: Option<f64>,
    /// Chains run and burn-in sweeps per chain, for the sampling methods: fewer than planned
    /// when a time limit passed while the chains were made or burning in.
    pub chains_and_burn_in: Option<(usize, usize)>,
    /// For MAP: the flips made, and whether the time limit stopped the search.
    pub map_flips: Option<(u64, bool)>,
}

/// An R-hat above this at the end of sampling means the chains still disagree.
pub const RHAT_WARNING: f64 = 1.1;

/// Grounds `model` on `db` and runs `method`.
pub fn infer_world(
    model: &Model,
    db: &Database,
    opts: &GroundOptions,
    method: &Method,
    progress: Option<Progress<'_>>,
) -> Result<WorldResult, InferError> {
    let grounding = ground(model, db, opts)?;
    let net = &grounding.network;
    let mut samples = None;
    let mut rhat = None;
    let mut chains_and_burn_in = None;
    let mut map_flips = None;
    let named = |e| unsatisfiable(model, &grounding, e);
    let probs: Vec<f64> = match method {
        Method::Exact { limit } => exact(net, *limit)?.marginals.probs,
        Method::Gibbs(cfg) => {
            let m = gibbs_with_progress(net, cfg, progress).map_err(named)?;
            samples = Some(m.samples);
            rhat = m.rhat;
            chains_and_burn_in = Some((m.chains, m.burn_in));
            m.probs
        }
        Method::McSat(cfg) => {
            let m = mc_sat_with_progress(net, cfg, progress).map_err(named)?;
            samples = Some(m.samples);
            rhat = m.rhat;
            chains_and_burn_in = Some((m.chains, m.burn_in));
            m.probs
        }
        Method::Map(cfg) => {
            let m = max_walk_sat(net, cfg);
            if m.hard_violations > 0 {
                let e = InferenceError::HardUnsatisfiable {
                    flips: m.flips,
                    violated: m.hard_violations,
                    factors: crate::maxwalksat::violated_hard(net, &m.values),
                };
                return Err(unsatisfiable(model, &grounding, e));
            }
            map_flips = Some((m.flips, m.timed_out));
            m.values.iter().map(|&v| v as u8 as f64).collect()
        }
    };
    let mut atoms: Vec<(String, f64)> = grounding
        .query
        .iter()
        .map(|&a| (grounding.atom_name(a).to_string(), probs[a as usize]))
        .collect();
    atoms.sort_by(|a, b| natural_cmp(&a.0, &b.0));
    Ok(WorldResult {
        atoms,
        grounding,
        samples,
        rhat,
        chains_and_burn_in,
        map_flips,
    })
}

/// Compares strings with runs of digits compared as numbers (`P2` < `P10`).
pub fn natural_cmp(a: &str, b: &str) -> Ordering {
    let (mut x, mut y) = (a.as_bytes(), b.as_bytes());
    loop {
        match (x.first(), y.first()) {
            (None, None) => return a.cmp(b),
            (None, Some(_)) => return Ordering::Less,
            (Some(_), None) => return Ordering::Greater,
            (Some(c), Some(d)) if c.is_ascii_digit() && d.is_ascii_digit() => {
                let nx = x.iter().take_while(|c| c.is_ascii_digit()).count();
                let ny = y.iter().take_while(|c| c.is_ascii_digit()).count();
                let (dx, dy) = (&x[..nx], &y[..ny]);
                let tx = trim_zeros(dx);
                let ty = trim_zeros(dy);
                let o = tx.len().cmp(&ty.len()).then_with(|| tx.cmp(ty));
                if o != Ordering::Equal {
                    return o;
                }
                x = &x[nx..];
                y = &y[ny..];
            }
            (Some(c), Some(d)) => {
                if c != d {
                    return c.cmp(d);
                }
                x = &x[1..];
                y = &y[1..];
            }
        }
    }
}

fn trim_zeros(d: &[u8]) -> &[u8] {
    let k = d.iter().take_while(|&&c| c == b'0').count();
    &d[k.min(d.len().saturating_sub(1))..]
}

#[cfg(test)]
mod tests {
    use super::natural_cmp;

    #[test]
    fn natural_order() {
        let mut v = vec!["P10", "P2", "Cancer(P1)", "P02", "A"];
        v.sort_by(|a, b| natural_cmp(a, b));
        assert_eq!(v, vec!["A", "Cancer(P1)", "P02", "P2", "P10"]);
    }
}
