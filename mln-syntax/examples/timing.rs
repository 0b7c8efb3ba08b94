//! Times reading a model: `cargo run --release -p mln-syntax --example timing -- FILE [N]`
//! parses and checks FILE N times (default 5) and prints the wall time of each run. Under
//! `perf stat -e task-clock`, the task clock divided by N is the CPU time per run, which a
//! loaded machine does not inflate.

use std::time::Instant;

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args.next().expect("usage: timing MODEL.mln [N]");
    let runs: usize = args.next().and_then(|n| n.parse().ok()).unwrap_or(5);
    let text = std::fs::read_to_string(&path).expect("readable");
    let options = mln_syntax::ParseOptions::default();
    for _ in 0..runs {
        let t = Instant::now();
        let model = mln_syntax::parse_model(&text, &path, &options).expect("checks");
        println!(
            "parse+check: {:?} ({} formulas)",
            t.elapsed(),
            model.formulas.len()
        );
    }
}
