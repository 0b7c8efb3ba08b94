//! Prints what the build learned: `cargo run -p models --example show [-- table|kitchen|study|all]
//! [--top N | --all]`. For each model, its formulas with the strongest weights first (20 unless
//! `--top` says otherwise), or with `--all` the whole learned `.mln` text.

use models::classify::Which;

fn main() {
    let mut which: Vec<Which> = Vec::new();
    let mut top = Some(20);
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--all" => top = None,
            "--top" => {
                top = args.next().and_then(|n| n.parse().ok());
                if top.is_none() {
                    fail("--top takes a number");
                }
            }
            name => match Which::from_name(name) {
                Some(w) => which.push(w),
                None => fail(&format!(
                    "unknown argument `{name}` (models: table, kitchen, study, all; --top N, --all)"
                )),
            },
        }
    }
    if which.is_empty() {
        which = Which::ALL.to_vec();
    }
    for w in which {
        let Some(n) = top else {
            println!("// ===== the {w} model =====\n{}", w.source());
            continue;
        };
        // The learned text is `print_model`'s: one `weight formula` per line.
        let mut formulas: Vec<(f64, &str)> = w
            .source()
            .lines()
            .filter_map(|l| {
                let (weight, text) = l.split_once(' ')?;
                Some((weight.parse::<f64>().ok()?, text))
            })
            .collect();
        formulas.sort_by(|a, b| b.0.abs().total_cmp(&a.0.abs()).then(a.1.cmp(b.1)));
        println!(
            "the {w} model: {} weighted formulas; the {} strongest:",
            formulas.len(),
            n.min(formulas.len())
        );
        for (weight, text) in formulas.iter().take(n) {
            println!("  {weight:8.3}  {text}");
        }
        println!();
    }
}

fn fail(message: &str) -> ! {
    eprintln!("show: {message}");
    std::process::exit(2);
}
