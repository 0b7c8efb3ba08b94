//! Measures MC-SAT and Gibbs against exact enumeration on the random models of the oracle
//! test (`tests/runtime/common/random_mln.rs`): the figures of BENCHMARKS.md's "MC-SAT correctness".
//!
//! `cargo run --release -p mln-runtime --example oracle_report -- METHOD SAMPLES MODELS [STDEV]`
//! with METHOD `mcsat` or `gibbs`; prints the largest and mean per-model max error over the
//! query atoms, and the time per step.

#[path = "../tests/runtime/common/random_mln.rs"]
mod random_mln;

use mln_runtime::{GibbsConfig, McSatConfig, exact, gibbs, mc_sat};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let method = args.get(1).map_or("mcsat", |s| s.as_str()).to_string();
    let samples: usize = args.get(2).map_or(1000, |s| s.parse().unwrap());
    let models: u64 = args.get(3).map_or(100, |s| s.parse().unwrap());
    let stdev: Option<f64> = args.get(4).map(|s| s.parse().unwrap());
    let mut worst = (0.0f64, 0u64);
    let mut sum = 0.0;
    let mut steps = 0u64;
    let mut time = 0.0;
    let mut over = 0;
    let only: Option<u64> = std::env::var("SEED").ok().map(|v| v.parse().unwrap());
    for seed in 0..models {
        if only.is_some_and(|o| o != seed) {
            continue;
        }
        let mut m = random_mln::random_mln(seed);
        if let Some(s) = stdev {
            m = random_mln::random_mln_with(seed, s, m.semantics);
        }
        let (_, _, g) = m.ground();
        let net = &g.network;
        let want = exact(net, 1 << 22).unwrap().marginals.probs;
        let schedule = GibbsConfig {
            samples,
            seed: std::env::var("CSEED").map_or(1, |v| v.parse().unwrap()),
            ..Default::default()
        };
        let t = Instant::now();
        let got = if method == "gibbs" {
            gibbs(net, &schedule).unwrap().probs
        } else {
            let mut cfg = McSatConfig {
                schedule: schedule.clone(),
                ..Default::default()
            };
            // Overrides, for measuring SampleSAT's settings.
            let env = |k: &str| std::env::var(k).ok().map(|v| v.parse::<f64>().unwrap());
            if let Some(v) = env("RESTART") {
                cfg.sample_sat.restart = v != 0.0;
            }
            if let Some(v) = env("SWEEPS") {
                cfg.sample_sat.slice_sweeps = v as usize;
            }
            if let Some(v) = env("MINFLIPS") {
                cfg.sample_sat.min_flips_per_atom = v;
            }
            if let Some(v) = env("GIBBS") {
                cfg.sample_sat.gibbs_sweeps = v as usize;
            }
            if let Some(v) = env("ANNEAL") {
                cfg.sample_sat.anneal_prob = v;
            }
            mc_sat(net, &cfg).unwrap().probs
        };
        time += t.elapsed().as_secs_f64();
        steps += ((samples + schedule.burn_in) * schedule.chains) as u64;
        let err = g
            .query
            .iter()
            .map(|&a| (want[a as usize] - got[a as usize]).abs())
            .fold(0.0, f64::max);
        if err > 0.03 {
            over += 1;
            if std::env::var_os("SEEDS").is_some() {
                print!("{seed}:{err:.3} ");
            }
            if std::env::var_os("SHOW").is_some() {
                println!("{m}error {err:.4}");
                for &a in &g.query {
                    println!(
                        "  {} exact {:.4} got {:.4}",
                        g.atom_name(a),
                        want[a as usize],
                        got[a as usize]
                    );
                }
            }
        }
        sum += err;
        if err > worst.0 {
            worst = (err, seed);
        }
    }
    println!(
        "{method} samples {samples} models {models}: max error {:.4} (seed {}), mean max error {:.4}, {over} models over 0.03, {:.2} us/step",
        worst.0,
        worst.1,
        sum / models as f64,
        1e6 * time / steps as f64
    );
}
