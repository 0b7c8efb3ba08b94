//! MAP quality on the 20-value object model of the benches (300 clusters, one shape each,
//! random neighbours, as in `benches/compiled_gibbs.rs`): the log-weight of the state each MAP
//! method returns, and its time. `cargo run --release --example map_quality`.

use mln_runtime::ground::{GroundOptions, ground};
use mln_runtime::syntax::{ParseOptions, parse_model};
use mln_runtime::{MaxWalkSatConfig, Rng, max_walk_sat};
use std::time::Instant;

mln_runtime::mln!(mod objects = "benches/models/objects20.mln", query = [object]);

fn main() {
    let mut ev = objects::Evidence::new();
    let mut rng = Rng::new(9);
    let clusters: Vec<objects::Cluster> = (0..300).map(|i| ev.cluster(&format!("C{i}"))).collect();
    for &c in &clusters {
        ev.assert(objects::ShapeAtom(
            c,
            objects::Shape::ALL[rng.below(4) as usize],
        ));
        for _ in 0..3 {
            let d = clusters[rng.below(300) as usize];
            if d != c {
                ev.assert(objects::IsNextTo(c, d));
                ev.assert(objects::IsNextTo(d, c));
            }
        }
    }
    let model = parse_model(objects::SOURCE, "objects20.mln", &ParseOptions::default()).unwrap();
    let db = ev.to_database(&model).unwrap();
    let opts = GroundOptions {
        queries: vec!["object".into()],
        ..Default::default()
    };
    let g = ground(&model, &db, &opts).unwrap();
    let net = &g.network;
    let mut rng = Rng::new(1);
    let random = mln_runtime::state::random_values(net, &mut rng);
    println!("random state: log-weight {:.3}", net.log_weight(&random));
    for (noise, flips) in [(0.5, 100_000), (0.1, 1_000_000)] {
        let t = Instant::now();
        let cfg = MaxWalkSatConfig {
            noise,
            max_flips: flips,
            ..Default::default()
        };
        let m = max_walk_sat(net, &cfg);
        println!(
            "interpreted MaxWalkSAT (noise {noise}, {flips} flips) + descent: log-weight {:.3} in {:.1} ms",
            net.log_weight(&m.values),
            t.elapsed().as_secs_f64() * 1e3
        );
    }
    let t = Instant::now();
    let world = objects::Model::new().map(&ev);
    let ms = t.elapsed().as_secs_f64() * 1e3;
    let values: Vec<bool> = (0..net.n_atoms())
        .map(|a| {
            let name = g.atom_name(a as u32);
            let (pred, args) = name.split_once('(').unwrap();
            let args: Vec<&str> = args
                .trim_end_matches(')')
                .split(',')
                .map(str::trim)
                .collect();
            world.by_name(pred, &args).unwrap()
        })
        .collect();
    println!(
        "generated Model::map (Gibbs marginals + ICM): log-weight {:.3} in {ms:.1} ms",
        net.log_weight(&values)
    );
}
