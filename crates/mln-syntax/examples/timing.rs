//! Times the phases of reading a model: `cargo run --release -p mln-syntax --example timing -- FILE`.

use std::time::Instant;

fn main() {
    let path = std::env::args().nth(1).expect("usage: timing MODEL.mln");
    let text = std::fs::read_to_string(&path).expect("readable");
    let options = mln_syntax::ParseOptions::default();
    for _ in 0..3 {
        let t = Instant::now();
        let ast = mln_syntax::parse_ast(&text, &path, &options).expect("parses");
        let parsed = t.elapsed();
        let t = Instant::now();
        let model = mln_syntax::parse_model(&text, &path, &options).expect("checks");
        let full = t.elapsed();
        let t = Instant::now();
        let printed = mln_syntax::print_model(&model);
        let print = t.elapsed();
        println!(
            "{} items: parse {parsed:?}, parse+check {full:?}, print {print:?} ({} bytes)",
            ast.items.len(),
            printed.len()
        );
    }
}
