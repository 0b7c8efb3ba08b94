//! What `mlnc infer` says beyond the result file: errors with the nearest predicate name,
//! warnings for evidence and queries that give inference nothing to do, and the closing line
//! (what was written, from how many samples, in how long) on standard error.

use super::report;
use mln_runtime::ground::{GroundError, GroundOptions, Grounding};
use mln_runtime::infer::{InferError, Method};
use mln_syntax::{Database, Model};

/// The error of one world's inference as the user reads it: a query or `-cw`/`-ow` name that
/// is not a predicate gets the nearest predicate suggested.
pub fn explain(model: &Model, e: &InferError) -> String {
    let names = || model.predicates().iter().map(|p| p.name.as_str());
    match e {
        InferError::Ground(GroundError::BadQuery(q, why)) if why == "no such predicate" => {
            let name = q.split('(').next().unwrap_or(q).trim();
            format!("{e}{}", report::did_you_mean(name, names()))
        }
        InferError::Ground(GroundError::UnknownPredicate(p)) => {
            format!("{e}{}", report::did_you_mean(p, names()))
        }
        _ => e.to_string(),
    }
}

/// Warns about an evidence file that gives no atom at all (an empty or all-comment file:
/// every atom is then unknown, or false by the closed world).
pub fn warn_if_empty(path: &std::path::Path, worlds: &[Database]) {
    if worlds
        .iter()
        .all(|db| db.true_atoms.is_empty() && db.false_atoms.is_empty())
    {
        report::warning(format_args!(
            "{}: the evidence file gives no atom (is it empty?)",
            path.display()
        ));
    }
}

/// The predicate names of the query patterns (`Smokes`, `Cancer(Anna)`, `Friends(Anna, y)`;
/// several per argument when comma-separated outside parentheses).
fn query_predicates(queries: &[String]) -> Vec<&str> {
    let mut out = Vec::new();
    for q in queries {
        let (mut depth, mut start) = (0i32, 0);
        for (i, c) in q.char_indices().chain([(q.len(), ',')]) {
            match c {
                '(' => depth += 1,
                ')' => depth -= 1,
                ',' if depth == 0 => {
                    let name = q[start..i].split('(').next().unwrap_or("").trim();
                    if !name.is_empty() && !out.contains(&name) {
                        out.push(name);
                    }
                    start = i + 1;
                }
                _ => {}
            }
        }
    }
    out
}

/// Refuses a query predicate named in `--cw` (query atoms are what is inferred, so they are
/// never closed world; refused rather than warned of, as Alchemy users expect a contradictory
/// command line to stop, and a dropped query is easily missed) and a predicate in both `--cw`
/// and `--ow`.
pub fn check_world_flags(queries: &[String], cw: &[String], ow: &[String]) -> report::Result<()> {
    if let Some(q) = query_predicates(queries)
        .into_iter()
        .find(|q| cw.iter().any(|c| c == q))
    {
        return Err(format!(
            "--cw names the query predicate `{q}`: query atoms are always open world, and a \
             closed-world query would be dropped from the result; remove `{q}` from --cw"
        )
        .into());
    }
    if let Some(p) = cw.iter().find(|p| ow.contains(p)) {
        return Err(format!("`{p}` is in both --cw and --ow; name it in one of them").into());
    }
    Ok(())
}

/// Warns, for one world, about each query predicate with no atom left to infer: every atom
/// the queries name is given by the evidence, or there is none (an empty domain).
pub fn warn_unmatched(model: &Model, opts: &GroundOptions, g: &Grounding, world: Option<usize>) {
    let at = world.map(|w| format!("world {w}: ")).unwrap_or_default();
    for name in query_predicates(&opts.queries) {
        let Some(p) = model.predicate_id(name) else {
            continue;
        };
        let inferred = g
            .query
            .iter()
            .filter(|&&a| g.atoms[a as usize].predicate == p)
            .count();
        if inferred > 0 {
            continue;
        }
        let given = g
            .query_evidence
            .iter()
            .filter(|(a, _)| a.predicate == p)
            .count();
        // (A query predicate in --cw was refused before grounding: check_world_flags.)
        let why = if given > 0 {
            format!("the evidence gives every one of its {given} queried atom(s)")
        } else {
            "no such atom exists (a domain without constants?)".to_string()
        };
        report::warning(format_args!(
            "{at}nothing to infer for `{name}`: {why}; the result has no `{name}` line"
        ));
    }
}

/// What a run did, for the closing line.
pub struct Summary {
    /// Lines written (query atoms; for `-m`, the true ones).
    pub lines: usize,
    /// Worlds inferred.
    pub worlds: usize,
    /// Fewest and most samples per chain tallied over the worlds (sampling methods).
    pub samples: Option<(usize, usize)>,
    /// Fewest chains run in a world, when a time limit stopped starting them.
    pub chains: Option<usize>,
}

impl Summary {
    /// Adds one world's samples per chain.
    pub fn add_samples(&mut self, n: Option<usize>) {
        if let Some(n) = n {
            let (lo, hi) = self.samples.unwrap_or((n, n));
            self.samples = Some((lo.min(n), hi.max(n)));
        }
    }

    /// Notes the chains one world ran.
    pub fn add_chains(&mut self, n: usize) {
        self.chains = Some(self.chains.map_or(n, |c| c.min(n)));
    }

    /// Prints `wrote N query atoms (W worlds) to DEST in T s: METHOD` on standard error; an
    /// error if standard error cannot take it ([`report::summary`]).
    pub fn print(&self, method: &Method, dest: &str, seconds: f64) -> report::Result<()> {
        let how = match method {
            Method::Exact { .. } => "exact enumeration".to_string(),
            Method::Map(c) => format!(
                "MAP by MaxWalkSAT, {} tr{} of up to {} flips",
                c.tries,
                if c.tries == 1 { "y" } else { "ies" },
                c.max_flips
            ),
            Method::Gibbs(c) => format!("Gibbs sampling, {}", self.samples(c.chains)),
            Method::McSat(c) => format!("MC-SAT, {}", self.samples(c.schedule.chains)),
        };
        let s = |n: usize| if n == 1 { "" } else { "s" };
        report::summary(format_args!(
            "wrote {} query atom{} ({} world{}) to {dest} in {seconds:.2} s: {how}",
            self.lines,
            s(self.lines),
            self.worlds,
            s(self.worlds),
        ))
    }

    fn samples(&self, chains: usize) -> String {
        let per_chain = match self.samples {
            Some((lo, hi)) if lo == hi => lo.to_string(),
            Some((lo, hi)) => format!("{lo}-{hi}"),
            None => "0".to_string(),
        };
        let chains = self.chains.map_or(chains, |c| c.min(chains));
        format!("{per_chain} samples per chain x {chains} chains")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn query_predicates_split_outside_parentheses() {
        let q = [
            "Smokes,Cancer(Anna),Friends(Anna, y)".to_string(),
            " Smokes ".to_string(),
        ];
        assert_eq!(query_predicates(&q), ["Smokes", "Cancer", "Friends"]);
    }
}
