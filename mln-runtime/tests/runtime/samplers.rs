//! Every sampler against exact enumeration on hand-built and random networks.

use mln_runtime::{
    Chain, GibbsChain, GibbsConfig, GroundNetwork, Lit, MaxWalkSatConfig, McSatConfig,
    NetworkBuilder, Rng, exact, gibbs, max_walk_sat, mc_sat,
};

/// A random network: `n` atoms, `blocks` blocks of 3 among the first atoms, `m` soft factors
/// of 1-3 clauses of 1-3 literals with weights in [-2, 2], and `hard` hard clauses.
fn random_net(seed: u64, n: u32, blocks: u32, m: usize, hard: usize) -> GroundNetwork {
    let mut rng = Rng::new(seed);
    let mut b = NetworkBuilder::new();
    b.add_atoms(n as usize);
    for k in 0..blocks {
        b.add_block(&[3 * k, 3 * k + 1, 3 * k + 2]);
    }
    let lit = |rng: &mut Rng| Lit::new(rng.below(n), rng.below(2) == 0);
    for i in 0..m {
        let clauses = (0..1 + rng.below(2))
            .map(|_| (0..1 + rng.below(3)).map(|_| lit(&mut rng)).collect())
            .collect();
        let w = rng.next_f64() * 4.0 - 2.0;
        b.add_factor(w, clauses, i as u32);
    }
    for i in 0..hard {
        let c: Vec<Lit> = (0..2 + rng.below(2)).map(|_| lit(&mut rng)).collect();
        b.add_clause(f64::INFINITY, &c, (m + i) as u32);
    }
    b.build().unwrap()
}

fn assert_close(name: &str, want: &[f64], got: &[f64], tol: f64) {
    let worst = want
        .iter()
        .zip(got)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        worst < tol,
        "{name}: max error {worst}\n exact {want:?}\n got   {got:?}"
    );
}

fn schedule(seed: u64) -> GibbsConfig {
    GibbsConfig {
        samples: 25_000,
        burn_in: 500,
        chains: 4,
        seed,
        ..Default::default()
    }
}

#[test]
fn gibbs_matches_exact_on_random_soft_networks() {
    for seed in 0..6 {
        let net = random_net(seed, 10, 0, 14, 0);
        let want = exact(&net, 1 << 20).unwrap().marginals.probs;
        let got = gibbs(&net, &schedule(seed)).unwrap().probs;
        assert_close(&format!("seed {seed}"), &want, &got, 0.02);
    }
}

#[test]
fn gibbs_matches_exact_with_blocks() {
    for seed in 10..14 {
        let net = random_net(seed, 11, 3, 14, 0);
        let want = exact(&net, 1 << 20).unwrap().marginals.probs;
        let got = gibbs(&net, &schedule(seed)).unwrap().probs;
        assert_close(&format!("seed {seed}"), &want, &got, 0.02);
    }
}

#[test]
fn mcsat_matches_exact_on_random_networks() {
    for seed in 20..26 {
        let blocks = if seed % 2 == 0 { 0 } else { 2 };
        let net = random_net(seed, 10, blocks, 12, 3);
        let want = exact(&net, 1 << 20).unwrap().marginals.probs;
        let cfg = McSatConfig {
            schedule: schedule(seed),
            ..Default::default()
        };
        let got = mc_sat(&net, &cfg).unwrap().probs;
        assert_close(&format!("seed {seed}"), &want, &got, 0.02);
    }
}

#[test]
fn gibbs_respects_hard_clauses_and_matches_exact() {
    // Hard clauses that leave the satisfying states connected by single flips.
    let mut b = NetworkBuilder::new();
    let x = b.add_atoms(4);
    let (p, q, r, s) = (x, x + 1, x + 2, x + 3);
    b.add_clause(f64::INFINITY, &[Lit::neg(p), Lit::pos(q)], 0); // p => q
    b.add_clause(f64::INFINITY, &[Lit::pos(r), Lit::pos(s)], 1); // r v s
    b.add_clause(0.8, &[Lit::pos(p)], 2);
    b.add_clause(-1.1, &[Lit::pos(q), Lit::neg(r)], 3);
    b.add_factor(
        1.3,
        vec![
            vec![Lit::neg(s), Lit::pos(p)],
            vec![Lit::pos(s), Lit::neg(p)],
        ],
        4,
    );
    let net = b.build().unwrap();
    let want = exact(&net, 1 << 20).unwrap().marginals.probs;
    let got = gibbs(&net, &schedule(3)).unwrap().probs;
    assert_close("gibbs", &want, &got, 0.02);
}

#[test]
fn no_sample_violates_a_hard_clause() {
    for seed in 30..34 {
        let net = random_net(seed, 12, 2, 12, 4);
        if exact(&net, 1 << 20).is_err() {
            continue;
        }
        let mut rng = Rng::new(seed);
        let init = mln_runtime::max_walk_sat(
            &net,
            &MaxWalkSatConfig {
                seed,
                ..Default::default()
            },
        );
        assert_eq!(init.hard_violations, 0);
        let mut g = GibbsChain::new(&net, init.values.clone());
        let mut m = mln_runtime::mcsat::McSatChain::new(&net, init.values, Default::default());
        let mut counts = vec![0; net.n_atoms()];
        for _ in 0..2000 {
            g.step(&mut rng);
            assert!(net.hard_satisfied(g.values()), "gibbs, seed {seed}");
            m.step(&mut rng);
            assert!(net.hard_satisfied(m.values()), "mc-sat, seed {seed}");
            m.tally(&mut counts);
        }
        assert_eq!(m.failures, 0);
    }
}

#[test]
fn maxwalksat_finds_the_brute_force_optimum() {
    for seed in 40..52 {
        let blocks = (seed % 3) as u32;
        let net = random_net(seed, 12, blocks, 20, 2);
        let Ok(oracle) = exact(&net, 1 << 20) else {
            continue;
        };
        let found = max_walk_sat(
            &net,
            &MaxWalkSatConfig {
                tries: 3,
                max_flips: 20_000,
                seed,
                target_cost: f64::NEG_INFINITY,
                ..Default::default()
            },
        );
        assert_eq!(found.hard_violations, 0);
        assert!(
            (found.cost - oracle.map.cost).abs() < 1e-9,
            "seed {seed}: mws {} exact {}",
            found.cost,
            oracle.map.cost
        );
        // The exact MAP state is the most probable one.
        assert!(net.log_weight(&oracle.map.values) >= net.log_weight(&found.values) - 1e-9);
    }
}

#[test]
fn same_seed_same_bits() {
    let net = random_net(7, 12, 2, 15, 2);
    let cfg = GibbsConfig {
        samples: 2000,
        chains: 3,
        seed: 99,
        ..Default::default()
    };
    let a = gibbs(&net, &cfg).unwrap();
    let b = gibbs(&net, &cfg).unwrap();
    assert_eq!(
        a.probs.iter().map(|p| p.to_bits()).collect::<Vec<_>>(),
        b.probs.iter().map(|p| p.to_bits()).collect::<Vec<_>>()
    );
    let m = McSatConfig {
        schedule: cfg.clone(),
        ..Default::default()
    };
    assert_eq!(mc_sat(&net, &m).unwrap(), mc_sat(&net, &m).unwrap());
    let other = gibbs(&net, &GibbsConfig { seed: 100, ..cfg }).unwrap();
    assert_ne!(a.probs, other.probs);
}

#[test]
fn exact_agrees_with_brute_force_log_weights() {
    let net = random_net(5, 9, 2, 12, 2);
    let r = exact(&net, 1 << 20).unwrap();
    // Recompute marginals from log_weight over all 2^n assignments.
    let n = net.n_atoms();
    let mut z = 0.0;
    let mut sums = vec![0.0; n];
    for bits in 0u32..1 << n {
        let v: Vec<bool> = (0..n).map(|i| bits >> i & 1 == 1).collect();
        let lw = net.log_weight(&v);
        if lw == f64::NEG_INFINITY {
            continue;
        }
        let p = (lw - r.log_z).exp();
        z += p;
        for i in 0..n {
            if v[i] {
                sums[i] += p;
            }
        }
    }
    assert!((z - 1.0).abs() < 1e-9, "z = {z}");
    assert_close("brute force", &sums, &r.marginals.probs, 1e-9);
}

#[test]
fn mcsat_stays_put_when_samplesat_gives_up() {
    // With no flips allowed, every step gives up and the chain must keep its valid state.
    let net = random_net(61, 10, 2, 10, 4);
    if exact(&net, 1 << 20).is_err() {
        return;
    }
    let init = max_walk_sat(&net, &MaxWalkSatConfig::default());
    assert_eq!(init.hard_violations, 0);
    let cfg = mln_runtime::SampleSatConfig {
        max_flips: 0,
        min_flips_per_atom: 1.0,
        // The sweeps after SampleSAT would move the chain on their own.
        slice_sweeps: 0,
        gibbs_sweeps: 0,
        ..Default::default()
    };
    let mut m = mln_runtime::mcsat::McSatChain::new(&net, init.values.clone(), cfg);
    let mut rng = Rng::new(1);
    for _ in 0..100 {
        m.step(&mut rng);
        assert_eq!(m.values(), &init.values[..]);
    }
    assert_eq!(m.failures, 100);
}

#[test]
fn same_bits_on_any_number_of_threads() {
    let net = random_net(8, 12, 2, 15, 2);
    let cfg = GibbsConfig {
        samples: 1000,
        chains: 4,
        seed: 3,
        ..Default::default()
    };
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| gibbs(&net, &cfg).unwrap())
    };
    assert_eq!(run(1), run(3));
    let m = McSatConfig {
        schedule: cfg.clone(),
        ..Default::default()
    };
    let run_m = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| mc_sat(&net, &m).unwrap())
    };
    assert_eq!(run_m(1), run_m(2));
}

#[test]
fn convergence_test_stops_early_and_stays_accurate() {
    let net = random_net(2, 10, 0, 12, 0);
    let want = exact(&net, 1 << 20).unwrap().marginals.probs;
    let cfg = GibbsConfig {
        samples: 1_000_000,
        burn_in: 200,
        chains: 4,
        seed: 9,
        convergence: Some(1.001),
        check_every: 1000,
        ..Default::default()
    };
    let m = gibbs(&net, &cfg).unwrap();
    assert!(m.samples < cfg.samples, "ran all {} samples", m.samples);
    assert!(m.rhat.unwrap() < 1.001);
    assert_close("converged", &want, &m.probs, 0.03);
}

/// One network where every block satisfies one of its values' formulas at a time, so most
/// soft factors stay violated at the optimum: 40 clusters of the 20-value object model of the
/// benches, each with one shape and random neighbours.
fn object_scene_net() -> GroundNetwork {
    use mln_runtime::ground::{GroundOptions, ground};
    use mln_runtime::syntax::{ParseOptions, parse_databases, parse_model};
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../benches/models/objects20.mln"
    );
    let model = parse_model(
        &std::fs::read_to_string(path).unwrap(),
        path,
        &ParseOptions::default(),
    )
    .unwrap();
    let mut rng = Rng::new(3);
    let shapes = ["Flat", "Cylinder", "Long", "Round"];
    let mut db = String::new();
    for c in 0..40 {
        db.push_str(&format!("shape(C{c}, {})\n", shapes[rng.below(4) as usize]));
        for _ in 0..2 {
            let d = rng.below(40);
            if d != c {
                db.push_str(&format!("isNextTo(C{c}, C{d})\nisNextTo(C{d}, C{c})\n"));
            }
        }
    }
    let db = parse_databases(&model, &db, "scene.db").unwrap().remove(0);
    let opts = GroundOptions {
        queries: vec!["object".into()],
        ..Default::default()
    };
    ground(&model, &db, &opts).unwrap().network
}

#[test]
fn maxwalksat_ends_in_a_local_optimum_of_block_moves() {
    let net = object_scene_net();
    let found = max_walk_sat(&net, &MaxWalkSatConfig::default());
    assert_eq!(found.hard_violations, 0);
    assert!(net.blocks_valid(&found.values));
    // No single block move (one cluster taking another object) is more probable.
    let lw = net.log_weight(&found.values);
    let mut values = found.values.clone();
    for b in 0..net.n_blocks() {
        let atoms = net.block(b).to_vec();
        let on = *atoms.iter().find(|&&a| values[a as usize]).unwrap();
        for &other in &atoms {
            values[on as usize] = false;
            values[other as usize] = true;
            assert!(
                net.log_weight(&values) <= lw + 1e-9,
                "block {b}: moving to atom {other} improves {lw} to {}",
                net.log_weight(&values)
            );
            values[other as usize] = false;
            values[on as usize] = true;
        }
    }
    // And much better than a random assignment of objects.
    let mut rng = Rng::new(5);
    let random = mln_runtime::state::random_values(&net, &mut rng);
    assert!(lw > net.log_weight(&random) + 10.0);
}
