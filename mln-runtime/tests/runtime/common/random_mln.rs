//! Random small MLNs of the shape the project's models have: `!` blocks (`object(cluster,
//! kind!)`) linked by soft conjunctions (`object(?c1, A) ^ object(?c2, B) ^ ?c1 =/= ?c2`) and
//! implications (`near(?a, ?b) ^ object(?a, A) => object(?b, B)`), per-cluster features, free
//! atoms, existentials, hard formulas and evidence, with weights of both signs. Each model is
//! `.mln` and `.db` text, parsed by mln-syntax, so that a failing test can print it.
//!
//! Every model is satisfiable: hard formulas only forbid values other than the last kind, or
//! force a free atom false, and `object` evidence is given for at most one cluster.
#![allow(dead_code)]

use mln_runtime::Rng;
use mln_runtime::ground::{GroundOptions, Grounding, ground};
use mln_runtime::syntax::{Database, Model, ParseOptions, Semantics, parse_databases, parse_model};
use std::fmt::Write;

/// One random model with its world and query.
#[derive(Clone, Debug)]
pub struct RandomMln {
    /// The seed it was made from.
    pub seed: u64,
    /// `.mln` text.
    pub mln: String,
    /// `.db` text (one world).
    pub db: String,
    /// Query atoms or predicates.
    pub queries: Vec<String>,
    /// Open-world predicates beyond the queried ones.
    pub open_world: Vec<String>,
    /// The semantics to ground with.
    pub semantics: Semantics,
    /// Standard deviation of the weights.
    pub stdev: f64,
}

impl std::fmt::Display for RandomMln {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "seed {} ({:?}, weight stdev {}), query {}",
            self.seed,
            self.semantics,
            self.stdev,
            self.queries.join(",")
        )?;
        writeln!(f, "--- model.mln\n{}--- world.db\n{}---", self.mln, self.db)
    }
}

impl RandomMln {
    /// Parses and grounds the model on its world.
    pub fn ground(&self) -> (Model, Database, Grounding) {
        let model = parse_model(&self.mln, "model.mln", &ParseOptions::default())
            .unwrap_or_else(|e| panic!("{self}{e:?}"));
        let db = parse_databases(&model, &self.db, "world.db")
            .unwrap_or_else(|e| panic!("{self}{e:?}"))
            .remove(0);
        let opts = GroundOptions {
            queries: self.queries.clone(),
            semantics: self.semantics,
            open_world: self.open_world.clone(),
            ..Default::default()
        };
        let g = ground(&model, &db, &opts).unwrap_or_else(|e| panic!("{self}{e:?}"));
        (model, db, g)
    }
}

/// A normal deviate (Box-Muller).
pub fn normal(rng: &mut Rng) -> f64 {
    let u = 1.0 - rng.next_f64();
    let v = rng.next_f64();
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

/// The weight stdevs the models cycle through (the range: up to 3).
pub const STDEVS: [f64; 4] = [0.5, 1.0, 2.0, 3.0];

/// The random model of `seed`, weights of standard deviation `stdev`.
pub fn random_mln_with(seed: u64, stdev: f64, semantics: Semantics) -> RandomMln {
    let mut rng = Rng::stream(0x6d6c_6e63, seed);
    let r = &mut rng;
    let n_clusters = 1 + r.below(4) as usize;
    let n_kinds = 2 + r.below(3) as usize;
    let flags = r.chance(0.6);
    let mut mln = String::new();
    let names = |p: &str, n: usize| (0..n).map(|i| format!("{p}{i}")).collect::<Vec<_>>();
    let clusters = names("C", n_clusters);
    let kinds = names("K", n_kinds);
    writeln!(mln, "cluster = {{{}}}", clusters.join(", ")).unwrap();
    writeln!(mln, "kind = {{{}}}", kinds.join(", ")).unwrap();
    mln.push_str("col = {Red, Blue}\n");
    mln.push_str("object(cluster, kind!)\ncolor(cluster, col)\nnear(cluster, cluster)\n");
    if flags {
        mln.push_str("flag(cluster)\n");
    }
    mln.push('\n');
    let w = |r: &mut Rng| format!("{:.3}", stdev * normal(r));
    let kind = |r: &mut Rng| kinds[r.below(n_kinds as u32) as usize].clone();
    // Values hard formulas may forbid: all but the last, which is always allowed.
    let forbid = |r: &mut Rng| kinds[r.below(n_kinds as u32 - 1) as usize].clone();
    for _ in 0..r.below(3) {
        writeln!(mln, "{} object(?c, {})", w(r), kind(r)).unwrap();
    }
    for _ in 0..r.below(3) {
        let c = ["Red", "Blue"][r.below(2) as usize];
        writeln!(mln, "{} color(?c, {c}) ^ object(?c, {})", w(r), kind(r)).unwrap();
    }
    for _ in 0..1 + r.below(3) {
        let (a, b) = (kind(r), kind(r));
        writeln!(
            mln,
            "{} object(?c1, {a}) ^ object(?c2, {b}) ^ ?c1 =/= ?c2",
            w(r)
        )
        .unwrap();
    }
    for _ in 0..1 + r.below(3) {
        let (a, b) = (kind(r), kind(r));
        writeln!(
            mln,
            "{} near(?a, ?b) ^ object(?a, {a}) => object(?b, {b})",
            w(r)
        )
        .unwrap();
    }
    if r.chance(0.3) {
        let (a, b) = (kind(r), kind(r));
        writeln!(
            mln,
            "{} object(?c, {a}) => EXIST ?d (near(?c, ?d) ^ object(?d, {b}))",
            w(r)
        )
        .unwrap();
    }
    if flags {
        for _ in 0..1 + r.below(3) {
            let f = match r.below(4) {
                0 => format!("flag(?c) => object(?c, {})", kind(r)),
                1 => "flag(?c) ^ near(?c, ?d) => flag(?d)".to_string(),
                2 => format!("flag(?c) ^ object(?c, {})", kind(r)),
                _ => "flag(?c)".to_string(),
            };
            writeln!(mln, "{} {f}", w(r)).unwrap();
        }
    }
    if r.chance(0.35) {
        let (a, b) = (forbid(r), forbid(r));
        writeln!(
            mln,
            "!(object(?c1, {a}) ^ object(?c2, {b}) ^ near(?c1, ?c2))."
        )
        .unwrap();
    }
    if flags && r.chance(0.3) {
        writeln!(mln, "flag(?c) => !object(?c, {}).", forbid(r)).unwrap();
    }

    let mut db = String::new();
    for c in &clusters {
        if r.chance(0.6) {
            let col = ["Red", "Blue"][r.below(2) as usize];
            writeln!(db, "color({c}, {col})").unwrap();
        }
    }
    for a in &clusters {
        for b in &clusters {
            if a != b && r.chance(0.5) {
                writeln!(db, "near({a}, {b})").unwrap();
            }
        }
    }
    // Evidence on one cluster's class, only when the hard pair formula cannot conflict.
    if n_clusters > 1 && !mln.contains("!(object") && r.chance(0.25) {
        writeln!(db, "object(C0, {})", kind(r)).unwrap();
    }
    if flags && n_clusters > 1 && r.chance(0.3) {
        let c = &clusters[r.below(n_clusters as u32) as usize];
        let neg = if mln.contains("flag(?c) => !object") {
            "!"
        } else {
            ""
        };
        writeln!(db, "{neg}flag({c})").unwrap();
    }
    let queries = match r.below(6) {
        // One query atom.
        0 if flags => vec![format!("flag({})", clusters[n_clusters - 1])],
        1 => vec![format!("object({}, K1)", clusters[n_clusters - 1])],
        _ if flags => vec!["object".to_string(), "flag".to_string()],
        _ => vec!["object".to_string()],
    };
    // `object` is unknown even when only a `flag` atom is asked for.
    let open_world = vec!["object".to_string()];
    RandomMln {
        seed,
        mln,
        db,
        queries,
        open_world,
        semantics,
        stdev,
    }
}

/// The random model of `seed`: weight stdev and semantics cycle with the seed.
pub fn random_mln(seed: u64) -> RandomMln {
    let stdev = STDEVS[(seed % STDEVS.len() as u64) as usize];
    let semantics = if (seed / STDEVS.len() as u64) % 2 == 0 {
        Semantics::PerFormula
    } else {
        Semantics::AlchemyClauses
    };
    random_mln_with(seed, stdev, semantics)
}
