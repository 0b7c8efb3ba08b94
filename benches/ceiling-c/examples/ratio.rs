//! The generated smokers sampler against the C ceiling, interleaved (thread CPU time), without
//! the root package's build (a quick loop while working on the code generator):
//! `cargo run --profile bench -p ceiling-c --example ratio [ROUNDS]`; `.. -- SWEEPS gen|c`
//! runs a fixed number of sweeps of one engine at N = 1,000 (for instruction counts).
use mln_runtime::syntax::{ParseOptions, load_databases, parse_model};

mln_runtime::mln!(mod smokers = "../../../shared/data/bench/smokers/smokers.mln", query = [Smokes, Cancer]);

const DIR: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../../shared/data/bench/smokers/"
);

#[path = "../../ceiling/clock.rs"]
mod clock;
use clock::{interleaved, versus};

fn main() {
    let only = std::env::args().nth(2);
    if let Some(which) = only.as_deref() {
        // A fixed amount of work for instruction counts (valgrind): `ratio SWEEPS gen|c`.
        let sweeps: usize = std::env::args().nth(1).unwrap().parse().unwrap();
        return fixed(sweeps, which);
    }
    let rounds: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(20)
        .max(1);
    for n in [1000, 10000] {
        let text = std::fs::read_to_string(format!("{DIR}smokers.mln")).unwrap();
        let model = parse_model(&text, "smokers.mln", &ParseOptions::default()).unwrap();
        let db = load_databases(&model, format!("{DIR}smokers_{n}.db"))
            .unwrap()
            .remove(0);
        let ev = smokers::Evidence::from_database(&model, &db).unwrap();
        let mut generated = smokers::Model::new().sampler(&ev, 1);
        let atoms = generated.unknown_atoms();
        let g = ceiling_c::Graph::from_smokers(&model, &db);
        let pad: usize = std::env::var("PAD")
            .ok()
            .and_then(|p| p.parse().ok())
            .unwrap_or(0);
        let _pad = vec![1u8; pad];
        let mut c = match ceiling_c::Gibbs::new(&g, 0.646696, 1.519900, 12345) {
            Ok(c) => c,
            Err(e) => {
                println!("{e}");
                return;
            }
        };
        assert_eq!(c.updates_per_sweep(), atoms);
        let sweeps = 2_000_000 / atoms;
        let (mut gen_sweep, mut c_sweep) = (|| generated.sweep(), || c.sweep_nocount(1));
        let r = interleaved(
            rounds,
            atoms,
            &mut [
                ("generated", sweeps, &mut gen_sweep),
                ("c", sweeps, &mut c_sweep),
            ],
        );
        println!("{}", versus(&format!("N={n}"), "generated", "C", &r));
    }
}

/// `sweeps` sweeps of one engine at N = 1,000.
fn fixed(sweeps: usize, which: &str) {
    let text = std::fs::read_to_string(format!("{DIR}smokers.mln")).unwrap();
    let model = parse_model(&text, "smokers.mln", &ParseOptions::default()).unwrap();
    let db = load_databases(&model, format!("{DIR}smokers_1000.db"))
        .unwrap()
        .remove(0);
    let ev = smokers::Evidence::from_database(&model, &db).unwrap();
    let mut generated = smokers::Model::new().sampler(&ev, 1);
    let g = ceiling_c::Graph::from_smokers(&model, &db);
    let mut c = ceiling_c::Gibbs::new(&g, 0.646696, 1.519900, 12345).unwrap();
    for _ in 0..sweeps {
        if which == "gen" {
            generated.sweep();
        } else {
            c.sweep_nocount(1);
        }
    }
    let mut counts = vec![0; generated.unknown_atoms()];
    generated.tally(&mut counts);
    println!(
        "{}",
        counts.iter().sum::<u64>() + c.mean_marginals().0 as u64
    );
}
