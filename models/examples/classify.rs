//! Classifies a capture from Rust with the compiled table model (the README's `mln!` example):
//! `cargo run --release -p models --example classify [-- capture.pcd]` (default: the bundled
//! recorded table scene).

use mln_runtime::syntax::{ParseOptions, parse_databases, parse_model};
use models::table;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "models/data/clouds/table_000.pcd".into());
    let cloud = vision::pcd::read_pcd(&path)?;
    // Perceive with the settings the scenes were recorded with; the context is evidence.
    let perception = vision::perceive(&cloud, &models::record::perception())?;
    let text = perception.evidence(Some("Table")).to_db(&path);
    let model = parse_model(table::SOURCE, "table.mln", &ParseOptions::default())?;
    let db = &parse_databases(&model, &text, &path)?[0];
    let mut ev = table::Evidence::from_database(&model, db)?;
    let items: Vec<table::Item> = (1..=perception.shapes.len())
        .map(|k| ev.item(&format!("item{k}")))
        .collect();
    let config = mln_runtime::GibbsConfig {
        samples: 1000,
        seed: 1,
        ..Default::default()
    };
    let marginals = table::Model::new().gibbs(&ev, &config);
    for (k, &item) in items.iter().enumerate() {
        let (class, p) = marginals.object(item).argmax();
        let fork = marginals.object(item).prob(table::Kind::Fork);
        println!("item{}: {class} ({p:.2}); P(Fork) = {fork:.2}", k + 1);
    }
    Ok(())
}
