//! The `!`-block workloads without the root package's build (a quick loop while working on the
//! code generator or the chain schedule): objects20 (300 clusters, 3 random neighbours each),
//! the generated sampler against the hand-written ceiling `benches/ceiling/objects20.rs`,
//! interleaved in thread CPU time; and the robot's latency (15 clusters, typed evidence to
//! marginals with 1,000 samples, wall clock). `cargo run --profile bench -p ceiling-c
//! --example objects [ROUNDS]`; `.. -- latency` runs the latency part alone, `.. -- prepare`
//! and `.. -- sweep` loop over the robot scene's preparation or its sweeps (for profiles).
use mln_runtime::{GibbsConfig, Rng};
use std::hint::black_box;
use std::time::Instant;

mln_runtime::mln!(mod objects = "../models/objects20.mln", query = [object]);

#[path = "../../ceiling/objects20.rs"]
mod ceiling_objects;

#[path = "../../ceiling/scene.rs"]
mod scene;

const OBJECTS20: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/objects20.mln");

#[path = "../../ceiling/clock.rs"]
mod clock;
use clock::{cpu, interleaved, versus};

/// Median and best of `n` wall-clock timings of `f`, in ms.
fn wall(n: usize, mut f: impl FnMut()) -> (f64, f64) {
    let mut t: Vec<f64> = (0..n)
        .map(|_| {
            let t0 = Instant::now();
            f();
            t0.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    t.sort_by(f64::total_cmp);
    (t[n / 2], t[0])
}

fn ratio(rounds: usize) {
    let sc = scene::scene(300, 3, 9);
    let text = std::fs::read_to_string(OBJECTS20).unwrap();
    let mut generated = objects::Model::new().sampler(&sc.ev, 1);
    let mut ceiling = ceiling_objects::Objects20::new(&text, &sc.shapes, &sc.next, 3);
    assert_eq!(generated.unknown_atoms(), ceiling.unknown_atoms());
    let atoms = ceiling.unknown_atoms();
    let mut rng = Rng::new(3);
    let sweeps = 50;
    let (mut gen_sweep, mut ceiling_sweep) = (|| generated.sweep(), || ceiling.sweep(&mut rng));
    let r = interleaved(
        rounds,
        atoms,
        &mut [
            ("generated", sweeps, &mut gen_sweep),
            ("ceiling", sweeps, &mut ceiling_sweep),
        ],
    );
    println!("{}", versus("objects20_300", "generated", "ceiling", &r));
    let worst = scene::worst_marginal_gap(&text, 40_000);
    println!(
        "  4-cluster scene, 40,000 sweeps each: largest difference of a marginal, generated vs ceiling {worst:.4}"
    );
}

fn latency() {
    let sc = scene::scene(15, 2, 21);
    let (m, b) = wall(50, || {
        black_box(objects::Model::new().sampler(black_box(&sc.ev), 1));
    });
    println!(
        "robot_scene_15: prepare + 3 sweeps (Model::sampler) median {m:.3} ms, best {b:.3} ms"
    );
    // Of one chain's run: its 1,100 sweeps, and its 1,000 tallies.
    let mut s = objects::Model::new().sampler(&sc.ev, 1);
    let mut counts = vec![0u64; s.unknown_atoms()];
    let (m, b) = wall(50, || {
        for _ in 0..1100 {
            s.sweep();
        }
    });
    println!("robot_scene_15: 1,100 sweeps median {m:.3} ms, best {b:.3} ms");
    let (m, b) = wall(50, || {
        for _ in 0..1000 {
            s.tally(&mut counts);
        }
    });
    println!("robot_scene_15: 1,000 tallies median {m:.3} ms, best {b:.3} ms");
    if let Some(samples) = std::env::var("SAMPLES")
        .ok()
        .and_then(|s| s.parse::<usize>().ok())
    {
        // How the chains share the cores on a longer run.
        let cfg = GibbsConfig {
            samples,
            ..Default::default()
        };
        let (t, w) = (cpu(), Instant::now());
        black_box(objects::Model::new().gibbs(&sc.ev, &cfg));
        println!(
            "{samples} samples, 2 chains: wall {:.3} ms, this thread's CPU {:.3} ms",
            w.elapsed().as_secs_f64() * 1e3,
            (cpu() - t) * 1e3
        );
    }
    for chains in [1, 2] {
        let cfg = GibbsConfig {
            samples: 1000,
            chains,
            ..Default::default()
        };
        let mut cpu_ms = Vec::new();
        let (m, b) = wall(50, || {
            let t = cpu();
            black_box(objects::Model::new().gibbs(black_box(&sc.ev), &cfg));
            cpu_ms.push((cpu() - t) * 1e3);
        });
        cpu_ms.sort_by(f64::total_cmp);
        println!(
            "robot_scene_15: evidence -> marginals, 1,000 samples, {chains} chain(s): median {m:.3} ms, best {b:.3} ms (wall, 50 calls); this thread's CPU median {:.3} ms",
            cpu_ms[25]
        );
    }
}

fn main() {
    if std::env::args().nth(1).as_deref() == Some("prepare") {
        // A loop for profiles: the robot scene's evidence prepared (and 3 sweeps) 5,000 times.
        let sc = scene::scene(15, 2, 21);
        for _ in 0..5000 {
            black_box(objects::Model::new().sampler(black_box(&sc.ev), 1));
        }
        return;
    }
    if std::env::args().nth(1).as_deref() == Some("sweep") {
        // Another: 200,000 sweeps of the robot scene.
        let sc = scene::scene(15, 2, 21);
        let mut s = objects::Model::new().sampler(&sc.ev, 1);
        for _ in 0..200_000 {
            s.sweep();
        }
        let mut counts = vec![0; s.unknown_atoms()];
        s.tally(&mut counts);
        println!("{}", counts.iter().sum::<u64>());
        return;
    }
    if std::env::args().nth(1).as_deref() == Some("latency") {
        return latency();
    }
    let rounds: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(20)
        .max(1);
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!("load {}", load.trim());
    ratio(rounds);
    latency();
}
