//! How often each evidence predicate fires per class, simulated against real:
//! `cargo run --release -p models --example calibrate -- SIM_DIR:PREFIX REAL_DIR` (the
//! simulated scenes of `SIM_DIR` whose file names start with `PREFIX`, e.g.
//! `models/data/scenes:tabletop_`, against the real recordings of `REAL_DIR`, e.g.
//! `models/data/real`). Prints a Markdown table, one row per class and one column per
//! predicate, each cell `simulated / real` (the share of the class's segments); EVALUATION.md
//! holds its output.
//!
//! It reads the recorded scenes' text: the evidence atoms `pred(itemK)`, the truth
//! `object(itemK, Class)`, and for objects of no class (truth `Other`) the finer name the
//! comments give (`// itemK: object N` and `// object N: Tin ...`).

use std::collections::BTreeMap;
use std::path::Path;

/// Per class: segments, and per predicate the segments it fires on.
type Counts = BTreeMap<String, (usize, BTreeMap<String, usize>)>;

fn read(dir: &Path, prefix: &str, counts: &mut Counts) -> Result<usize, String> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .map_err(|e| format!("{}: {e}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension().is_some_and(|x| x == "db")
                && p.file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.starts_with(prefix))
        })
        .collect();
    files.sort();
    for f in &files {
        let text = std::fs::read_to_string(f).map_err(|e| format!("{}: {e}", f.display()))?;
        let mut preds: BTreeMap<String, Vec<String>> = BTreeMap::new();
        let mut truth: BTreeMap<String, String> = BTreeMap::new();
        let mut item_object: BTreeMap<String, String> = BTreeMap::new();
        let mut object_name: BTreeMap<String, String> = BTreeMap::new();
        for line in text.lines() {
            if let Some(c) = line.strip_prefix("// ") {
                // `itemK: object N, ...` and `object N: Name ...`.
                if let Some((item, rest)) = c.split_once(": object ") {
                    if item.starts_with("item") {
                        let n = rest.split(|ch: char| !ch.is_ascii_digit()).next();
                        item_object.insert(item.to_string(), n.unwrap_or("").to_string());
                    }
                } else if let Some(rest) = c.strip_prefix("object ") {
                    if let Some((n, name)) = rest.split_once(": ") {
                        let name = name.split([' ', ',']).next().unwrap_or("");
                        object_name.insert(n.to_string(), name.to_string());
                    }
                }
                continue;
            }
            let Some((pred, args)) = line.split_once('(') else {
                continue;
            };
            let args: Vec<&str> = args
                .trim_end_matches(')')
                .split(',')
                .map(str::trim)
                .collect();
            match (pred, &args[..]) {
                ("object", [item, class]) => {
                    truth.insert(item.to_string(), class.to_string());
                }
                (p, [item]) if item.starts_with("item") => {
                    preds
                        .entry(item.to_string())
                        .or_default()
                        .push(p.to_string());
                }
                _ => {}
            }
        }
        for (item, class) in &truth {
            let name = match class.as_str() {
                "Other" => item_object
                    .get(item)
                    .and_then(|o| object_name.get(o))
                    .map_or("Other (background)".to_string(), |n| format!("Other ({n})")),
                c => c.to_string(),
            };
            let e = counts.entry(name).or_default();
            e.0 += 1;
            for p in preds.get(item).into_iter().flatten() {
                *e.1.entry(p.clone()).or_default() += 1;
            }
        }
    }
    Ok(files.len())
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [sim, real] = &args[..] else {
        eprintln!("usage: calibrate SIM_DIR:PREFIX REAL_DIR");
        std::process::exit(2);
    };
    let (sim_dir, prefix) = sim.split_once(':').unwrap_or((sim, ""));
    let (mut s, mut r) = (Counts::new(), Counts::new());
    let ns = read(Path::new(sim_dir), prefix, &mut s).unwrap_or_else(|e| fail(&e));
    let nr = read(Path::new(real), "", &mut r).unwrap_or_else(|e| fail(&e));
    let preds: Vec<&str> = vision::shapes::ShapeParams::default()
        .rules()
        .iter()
        .map(|r| r.1)
        .chain(
            vision::size::SizeParams::default()
                .rules()
                .iter()
                .map(|r| r.0),
        )
        .collect();
    println!(
        "Share of each class's segments on which each predicate fires, simulated ({ns} scenes \
         `{sim}`) / real ({nr} scenes `{real}`).\n"
    );
    println!(
        "| class | segments | {} |\n|---|---|{}",
        preds.join(" | "),
        "---|".repeat(preds.len())
    );
    let classes: std::collections::BTreeSet<&String> = s.keys().chain(r.keys()).collect();
    for c in classes {
        let (a, b) = (s.get(c), r.get(c));
        let share = |x: Option<&(usize, BTreeMap<String, usize>)>, p: &str| match x {
            Some((n, f)) if *n > 0 => format!("{:.2}", *f.get(p).unwrap_or(&0) as f64 / *n as f64),
            _ => "-".into(),
        };
        let cells: Vec<String> = preds
            .iter()
            .map(|p| format!("{} / {}", share(a, p), share(b, p)))
            .collect();
        println!(
            "| {c} | {} / {} | {} |",
            a.map_or(0, |x| x.0),
            b.map_or(0, |x| x.0),
            cells.join(" | ")
        );
    }
}

fn fail(e: &str) -> ! {
    eprintln!("error: {e}");
    std::process::exit(1)
}
