//! What the learned models say of a perceived scene: `mlnc perceive capture --model table`,
//! and the main job (`mlnc` with no arguments), which does the same for a recorded table scene
//! bundled with mlnc.

use std::fmt::Write;
use std::process::ExitCode;

use super::report;
use models::classify::{Classified, Which};
use vision::evidence::{Evidence, item_name};

/// Where the main job writes its picture.
pub const MAIN_JOB_PNG: &str = "out/scene.png";

/// How many classes the report lists per item.
const TOP: usize = 3;

/// The class of what the model does not know (a wall, a table edge, a can when there is no
/// Can class): the report says so in words (text) and as `"known": false` (JSON).
pub const UNKNOWN: &str = "Other";

/// `mlnc` with no arguments: classify the bundled recorded table scene with the learned table
/// model, print what was found and write the annotated picture to [`MAIN_JOB_PNG`].
pub fn main_job() -> ExitCode {
    let args = super::perceive::PerceiveArgs::main_job();
    super::perceive::run(&args)
}

/// The `--model` choices, as `--help` lists them.
pub fn model_names() -> Vec<&'static str> {
    Which::ALL.iter().map(|w| w.name()).collect()
}

/// Parses `--model`.
pub fn parse_model(s: &str) -> Result<Which, String> {
    Which::from_name(s).ok_or_else(|| {
        let names = model_names();
        format!(
            "no model `{s}`{} (models: {})",
            report::did_you_mean(s, names.iter().copied()),
            names.join(", ")
        )
    })
}

/// One item's line of the report: its classes, shapes and relations.
pub struct ItemReport<'a> {
    /// The model's distribution.
    pub classified: &'a Classified,
    /// The shape predicates vision gave it.
    pub shapes: &'a [&'static str],
    /// The size predicates vision gave it.
    pub sizes: &'a [&'static str],
    /// `(relation, other item)` for every relation it is the subject of.
    pub relations: Vec<(&'static str, String)>,
    /// Its points and their centroid (metres, camera frame).
    pub segment: (usize, [f64; 3]),
}

/// Each item's report, in item order; `segments` gives each item's points and centroid.
pub fn item_reports<'a>(
    ev: &'a Evidence,
    classified: &'a [Classified],
    segments: &[(usize, [f64; 3])],
) -> Vec<ItemReport<'a>> {
    classified
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let mut relations = Vec::new();
            for (list, fwd, back) in [
                (&ev.left_of, "isLeftTo", "isRightTo"),
                (&ev.above, "isAbove", ""),
            ] {
                for &(a, b) in list.iter() {
                    if a == k {
                        relations.push((fwd, item_name(b)));
                    } else if b == k && !back.is_empty() {
                        relations.push((back, item_name(a)));
                    }
                }
            }
            // samePart is symmetric: listed from both sides.
            for &(a, b) in &ev.same_part {
                if a == k {
                    relations.push(("samePart", item_name(b)));
                } else if b == k {
                    relations.push(("samePart", item_name(a)));
                }
            }
            ItemReport {
                classified: c,
                shapes: ev.shapes.get(k).map_or(&[], |s| s.as_slice()),
                sizes: ev.sizes.get(k).map_or(&[], |s| s.as_slice()),
                relations,
                segment: segments.get(k).copied().unwrap_or((0, [f64::NAN; 3])),
            }
        })
        .collect()
}

/// The report as text: one line per item (the most probable class, the next ones, the
/// shapes, sizes and relations the model saw).
pub fn text(
    which: Which,
    capture: &str,
    samples: usize,
    seed: u64,
    items: &[ItemReport],
) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{capture}: {} items, classified by the learned {which} model ({samples} Gibbs samples, seed {seed})",
        items.len()
    );
    for it in items {
        let (best, p) = it.classified.best();
        let others: Vec<String> = it.classified.classes[1..]
            .iter()
            .take(TOP - 1)
            .map(|(k, p)| format!("{k} {p:.2}"))
            .collect();
        let list = |preds: &[&str]| {
            if preds.is_empty() {
                "-".to_string()
            } else {
                preds.join(" ")
            }
        };
        let (shapes, sizes) = (list(it.shapes), list(it.sizes));
        let rels = if it.relations.is_empty() {
            "-".to_string()
        } else {
            it.relations
                .iter()
                .map(|(r, o)| format!("{r}({}, {o})", it.classified.item))
                .collect::<Vec<_>>()
                .join(" ")
        };
        let unknown = if best == UNKNOWN {
            " (none of the model's classes)"
        } else {
            ""
        };
        let _ = writeln!(
            s,
            "  {:7} {best:8} {p:.2}   then {:28} shapes: {shapes}; sizes: {sizes}; relations: {rels}{unknown}",
            it.classified.item,
            others.join(", ")
        );
    }
    s
}

/// The report as JSON (for machines): the capture, the model, and per item its classes (most
/// probable first, all of them), shapes, sizes and relations.
pub fn json(
    which: Which,
    capture: &str,
    samples: usize,
    seed: u64,
    items: &[ItemReport],
) -> String {
    let mut s = String::new();
    let _ = write!(
        s,
        "{{\"capture\":{},\"model\":\"{which}\",\"samples\":{samples},\"seed\":{seed},\"items\":[",
        string(capture)
    );
    for (n, it) in items.iter().enumerate() {
        let (best, p) = it.classified.best();
        let classes: Vec<String> = it
            .classified
            .classes
            .iter()
            .map(|(k, p)| format!("{{\"class\":\"{k}\",\"probability\":{p:.4}}}"))
            .collect();
        let shapes: Vec<String> = it.shapes.iter().map(|p| format!("\"{p}\"")).collect();
        let sizes: Vec<String> = it.sizes.iter().map(|p| format!("\"{p}\"")).collect();
        let rels: Vec<String> = it
            .relations
            .iter()
            .map(|(r, o)| format!("{{\"relation\":\"{r}\",\"object\":\"{o}\"}}"))
            .collect();
        let (points, c) = it.segment;
        let _ = write!(
            s,
            "{}{{\"item\":\"{}\",\"points\":{points},\"centroid\":[{:.4},{:.4},{:.4}],\"class\":\"{best}\",\"probability\":{p:.4},\"known\":{},\"classes\":[{}],\"shapes\":[{}],\"sizes\":[{}],\"relations\":[{}]}}",
            if n == 0 { "" } else { "," },
            it.classified.item,
            c[0],
            c[1],
            c[2],
            best != UNKNOWN,
            classes.join(","),
            shapes.join(","),
            sizes.join(","),
            rels.join(",")
        );
    }
    s.push_str("]}\n");
    s
}

/// A JSON string literal.
fn string(text: &str) -> String {
    let mut s = String::from("\"");
    for c in text.chars() {
        match c {
            '"' => s.push_str("\\\""),
            '\\' => s.push_str("\\\\"),
            c if (c as u32) < 0x20 => {
                let _ = write!(s, "\\u{:04x}", c as u32);
            }
            c => s.push(c),
        }
    }
    s.push('"');
    s
}

/// The picture's caption of each item: its class and probability.
pub fn captions(classified: &[Classified]) -> Vec<String> {
    classified
        .iter()
        .map(|c| {
            let (k, p) = c.best();
            format!("{k} {p:.2}")
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_strings_are_escaped() {
        assert_eq!(string("a\"b\\c\n"), "\"a\\\"b\\\\c\\u000a\"");
    }

    #[test]
    fn relations_are_listed_from_each_side() {
        let ev = Evidence {
            items: 3,
            shapes: vec![vec!["hasPlane"], vec![], vec!["hasCircle"]],
            sizes: vec![vec!["isLarge"]],
            same_part: vec![(1, 2)],
            left_of: vec![(0, 1)],
            above: vec![(2, 1)],
            scene: None,
        };
        let cls: Vec<Classified> = (0..3)
            .map(|k| Classified {
                item: item_name(k),
                classes: vec![("Plate", 0.9), ("Cup", 0.1)],
            })
            .collect();
        let r = item_reports(&ev, &cls, &[]);
        assert_eq!(r[0].relations, vec![("isLeftTo", "item2".to_string())]);
        assert_eq!(
            r[1].relations,
            vec![
                ("isRightTo", "item1".to_string()),
                ("samePart", "item3".to_string())
            ]
        );
        assert_eq!(
            r[2].relations,
            vec![
                ("isAbove", "item2".to_string()),
                ("samePart", "item2".to_string())
            ]
        );
        assert!(r[1].shapes.is_empty());
        // Items past the sizes listed have none.
        assert_eq!((r[0].sizes, r[2].sizes), (&["isLarge"][..], &[][..]));
    }
}
