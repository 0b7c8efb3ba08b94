//! Inference figures for BENCHMARKS.md on the smokers workloads: grounding time, network size,
//! Gibbs atom updates per second on one core, MC-SAT samples per second, peak memory.
//!
//! `cargo run --release --example inference_figures -- 1000` (one N per process, so that the
//! peak memory (VmHWM) is that of one workload).

use mln_runtime::ground::{GroundOptions, ground};
use mln_runtime::{Chain, GibbsChain, McSatConfig, Rng, mcsat::McSatChain};
use std::time::Instant;

fn vm_hwm_kib() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
        })
        .unwrap_or(0)
}

/// CPU time of this process (user + system) in seconds, from /proc/self/stat: with other
/// work on the machine, rates per CPU second are steadier than per wall-clock second.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let rest = stat.rsplit_once(')').map_or("", |r| r.1);
    let f: Vec<u64> = rest
        .split_whitespace()
        .skip(11)
        .take(2)
        .filter_map(|x| x.parse().ok())
        .collect();
    f.iter().sum::<u64>() as f64 / 100.0
}

fn main() {
    let n: usize = std::env::args().nth(1).map_or(1000, |s| s.parse().unwrap());
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data/bench/smokers");
    let model = mln_syntax::load_model(format!("{dir}/smokers.mln"), &Default::default()).unwrap();
    let t = Instant::now();
    let dbs = mln_syntax::load_databases(&model, format!("{dir}/smokers_{n}.db")).unwrap();
    let parse = t.elapsed();
    let opts = GroundOptions {
        queries: vec!["Smokes,Cancer".into()],
        ..Default::default()
    };
    let mut best = f64::INFINITY;
    let mut g = None;
    for _ in 0..5 {
        let t = Instant::now();
        let r = ground(&model, &dbs[0], &opts).unwrap();
        best = best.min(t.elapsed().as_secs_f64());
        g = Some(r);
    }
    let g = g.unwrap();
    let net = &g.network;
    println!(
        "N={n} parse_db={:.1}ms ground={:.2}ms atoms={} factors={} clauses={} literals={} groundings_kept={}",
        parse.as_secs_f64() * 1e3,
        best * 1e3,
        net.n_atoms(),
        net.n_factors(),
        net.n_clauses(),
        net.n_literals(),
        g.stats.kept
    );

    // Gibbs, one chain on this thread.
    let mut rng = Rng::new(1);
    let mut chain = GibbsChain::new(net, vec![false; net.n_atoms()]);
    let mut counts = vec![0u64; net.n_atoms()];
    for _ in 0..50 {
        chain.step(&mut rng);
    }
    let sweeps = (20_000_000 / net.n_atoms().max(1)).max(20);
    let t = Instant::now();
    let c = cpu_seconds();
    for _ in 0..sweeps {
        chain.step(&mut rng);
        chain.tally(&mut counts);
    }
    let dt = t.elapsed().as_secs_f64();
    let dc = cpu_seconds() - c;
    let updates = (sweeps * net.n_atoms()) as f64;
    println!(
        "gibbs: {sweeps} sweeps in {dt:.3}s = {:.2} M atom updates/s wall, {:.2} M per CPU second (with tallying)",
        updates / dt / 1e6,
        updates / dc / 1e6
    );

    // MC-SAT, one chain.
    let cfg = McSatConfig::default();
    let mut mc = McSatChain::new(net, vec![false; net.n_atoms()], cfg.sample_sat.clone());
    // Burn in first: from the all-false start SampleSAT has less to do than at equilibrium.
    for _ in 0..200 {
        mc.step(&mut rng);
    }
    let steps = (4_000_000 / net.n_atoms().max(1)).max(20);
    let t = Instant::now();
    let c = cpu_seconds();
    for _ in 0..steps {
        mc.step(&mut rng);
        mc.tally(&mut counts);
    }
    let dt = t.elapsed().as_secs_f64();
    let dc = cpu_seconds() - c;
    println!(
        "mc-sat: {steps} samples in {dt:.3}s = {:.1} samples/s wall, {:.1} per CPU second = {:.2} M atom samples per CPU second (failures {})",
        steps as f64 / dt,
        steps as f64 / dc,
        (steps * net.n_atoms()) as f64 / dc / 1e6,
        mc.failures
    );
    println!(
        "peak memory (VmHWM): {:.1} MiB",
        vm_hwm_kib() as f64 / 1024.0
    );
}
