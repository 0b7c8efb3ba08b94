//! Writes a generated data set in the shape of pracmln's object-recognition sets:
//! `cargo run --release -p mln-runtime --example field_data -- OUT_DIR [SCENES] [SEED] [hidden|observed] [KIND_FOCUS]`
//! writes `OUT_DIR/decls.mln` (no domain declared), `OUT_DIR/declared.mln` (every value
//! domain declared), `OUT_DIR/scenes.db`, and prints the Bayes-optimal accuracy, with the context and with each item alone.

use mln_runtime::learn::field_data::{FieldData, FieldSpec};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let out = std::path::PathBuf::from(
        args.first()
            .expect("usage: field_data OUT_DIR [SCENES] [SEED] [hidden|observed] [KIND_FOCUS]"),
    );
    let spec = FieldSpec {
        scenes: args.get(1).map_or(50, |s| s.parse().expect("SCENES")),
        seed: args.get(2).map_or(1, |s| s.parse().expect("SEED")),
        observe_scene: args.get(3).map(String::as_str) != Some("hidden"),
        kind_focus: args.get(4).map_or(0.5, |s| s.parse().expect("KIND_FOCUS")),
        ..FieldSpec::default()
    };
    let data = FieldData::generate(&spec);
    std::fs::create_dir_all(&out).expect("create OUT_DIR");
    std::fs::write(out.join("decls.mln"), data.declarations(&[])).expect("write");
    let all = [
        "shape", "color", "size", "text", "linemod", "scene", "object",
    ];
    std::fs::write(out.join("declared.mln"), data.declarations(&all)).expect("write");
    std::fs::write(out.join("scenes.db"), data.databases()).expect("write");
    let every: Vec<usize> = (0..spec.scenes).collect();
    println!(
        "Bayes-optimal accuracy: {:.3} (each item alone: {:.3})",
        data.optimal_accuracy(&every),
        data.optimal_alone_accuracy(&every)
    );
}
