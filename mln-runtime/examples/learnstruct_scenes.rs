//! Times structure learning on the synthetic scenes of `learn::synthetic`: 50 scene worlds,
//! ten evidence predicates, a 20-value `object!` block. `cargo run -p mln-runtime --profile
//! test --example learnstruct_scenes [scenes] [seconds]`.

use mln_runtime::learn::synthetic;
use mln_runtime::structure::{StructConfig, learn_structure};
use std::time::{Duration, Instant};

fn main() {
    let mut args = std::env::args().skip(1);
    let scenes: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(50);
    let limit: f64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(600.0);
    // The declarations of the synthetic model, without its formulas.
    let decls: String = synthetic::scene_model()
        .lines()
        .filter(|l| !l.starts_with(|c: char| c.is_ascii_digit()))
        .map(|l| format!("{l}\n"))
        .collect();
    let model = mln_syntax::parse_model(&decls, "scenes.mln", &Default::default()).unwrap();
    let dbs = mln_syntax::parse_databases(&model, &synthetic::scene_databases(scenes, 3), "s.db")
        .unwrap();
    let cfg = StructConfig {
        query: vec!["object".into()],
        time_limit: Some(Duration::from_secs_f64(limit)),
        ..StructConfig::default()
    };
    let t = Instant::now();
    let r = learn_structure(&model, &dbs, &cfg, &|_| {}).unwrap();
    println!(
        "{} worlds: {:.1} s, {} candidates scored, timed out: {}",
        dbs.len(),
        t.elapsed().as_secs_f64(),
        r.candidates_scored,
        r.timed_out
    );
    for c in &r.clauses {
        println!("  {c}");
    }
}
