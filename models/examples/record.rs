//! Records the scene corpus: `cargo run --release -p models --example record -- --out
//! models/data --seed 1 [--scenes 60] [--clouds 1] [--by-predicate] [--png]` (and, for
//! experiments, `--min-height`, `--plane-threshold`, `--min-segment`, `--touch-distance`).
//!
//! Writes `decls.mln`, `scenes/<context>_<nnn>.db` (`--scenes` per context), `index.tsv` (one
//! line per scene), `summary.md` (what vision made of the scenes) and, for the first
//! `--clouds` scenes of each context and of the tabletop scenes, `clouds/<name>.pcd` (binary_compressed, truth in
//! the `label` field; with `--png` also vision's picture of it). The same arguments give the
//! same bytes.

use models::record::{Recording, declarations};
use models::{Context, Encoding, Kind, Setting, generate, record};
use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::PathBuf;
use vision::pcd::{PcdFormat, write_pcd};

struct Args {
    out: PathBuf,
    seed: u64,
    scenes: usize,
    tabletop: usize,
    clouds: usize,
    encoding: Encoding,
    png: bool,
    params: vision::PerceiveParams,
}

fn parse_args() -> Result<Args, String> {
    let mut a = Args {
        out: PathBuf::from("models/data"),
        seed: 1,
        scenes: 60,
        tabletop: 120,
        clouds: 1,
        encoding: Encoding::Object,
        png: false,
        params: models::record::perception(),
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = |f: &str| it.next().ok_or(format!("{f} needs a value"));
        let number = |v: String, f: &str| {
            v.parse::<u64>()
                .map_err(|_| format!("{f} takes a number, not `{v}`"))
        };
        match flag.as_str() {
            "--out" => a.out = PathBuf::from(value("--out")?),
            "--seed" => a.seed = number(value("--seed")?, "--seed")?,
            "--scenes" => a.scenes = number(value("--scenes")?, "--scenes")? as usize,
            "--tabletop" => a.tabletop = number(value("--tabletop")?, "--tabletop")? as usize,
            "--clouds" => a.clouds = number(value("--clouds")?, "--clouds")? as usize,
            "--by-predicate" => a.encoding = Encoding::ByPredicate,
            "--png" => a.png = true,
            // Experiments only: the corpus is recorded with `models::record::perception()`.
            "--min-height" => {
                let v = value("--min-height")?;
                a.params.segment.min_height = v
                    .parse()
                    .map_err(|_| format!("--min-height takes metres, not `{v}`"))?;
            }
            "--plane-threshold" => {
                let v = value("--plane-threshold")?;
                a.params.segment.plane.threshold = v
                    .parse()
                    .map_err(|_| format!("--plane-threshold takes metres, not `{v}`"))?;
            }
            "--min-segment" => {
                a.params.segment.min_segment =
                    number(value("--min-segment")?, "--min-segment")? as usize;
            }
            "--touch-distance" => {
                let v = value("--touch-distance")?;
                a.params.parts.max_distance = v
                    .parse()
                    .ok()
                    .filter(|d: &f64| *d > 0.0 && *d <= 0.1)
                    .ok_or_else(|| {
                        format!("--touch-distance takes metres above 0 and at most 0.1, not `{v}`")
                    })?;
            }
            _ => return Err(format!("unknown argument `{flag}`")),
        }
    }
    Ok(a)
}

fn main() {
    if let Err(e) = run() {
        eprintln!("record: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), String> {
    let a = parse_args()?;
    let io = |p: &PathBuf, e: std::io::Error| format!("{}: {e}", p.display());
    let scenes_dir = a.out.join("scenes");
    let clouds_dir = a.out.join("clouds");
    for d in [&scenes_dir, &clouds_dir] {
        std::fs::create_dir_all(d).map_err(|e| io(d, e))?;
    }
    let decls = a.out.join("decls.mln");
    std::fs::write(&decls, declarations(a.encoding)).map_err(|e| io(&decls, e))?;
    let mut index =
        String::from("scene\tcontext\tdistance_m\tpitch_deg\tobjects\tsegments\tsegment_truth\n");
    let mut all: Vec<Recording> = Vec::new();
    // Each context's scenes, then the tabletop scenes: (group, name, setting, count).
    let mut jobs: Vec<(String, Option<Context>, usize)> = Context::ALL
        .iter()
        .map(|c| (c.name().to_lowercase(), Some(*c), a.scenes))
        .collect();
    jobs.push(("tabletop".into(), None, a.tabletop));
    for (group, context, count) in jobs {
        for i in 0..count {
            let name = format!("{group}_{i:03}");
            let (seed, scene) = match context {
                Some(c) => {
                    let seed = models::scene::scene_seed(a.seed, c, i);
                    (seed, generate(c, seed))
                }
                None => {
                    let seed = models::tabletop::scene_seed(a.seed, i);
                    (seed, models::tabletop::generate(seed))
                }
            };
            let rec = record(&scene, seed, &format!("{name}.pcd"), a.encoding, &a.params);
            let db = scenes_dir.join(format!("{name}.db"));
            std::fs::write(&db, &rec.db).map_err(|e| io(&db, e))?;
            if i < a.clouds {
                let pcd = clouds_dir.join(format!("{name}.pcd"));
                write_pcd(&pcd, &rec.cloud, PcdFormat::BinaryCompressed)
                    .map_err(|e| e.to_string())?;
                if let (true, Ok(p)) = (a.png, &rec.perception) {
                    p.render(&rec.cloud)
                        .save_png(clouds_dir.join(format!("{name}.png")))?;
                }
            }
            let names = |ks: Vec<&str>| ks.join(",");
            let _ = writeln!(
                index,
                "{name}\t{}\t{:.3}\t{:.1}\t{}\t{}\t{}",
                scene.context.name(),
                scene.view[0],
                scene.view[1],
                names(scene.objects.iter().map(|o| o.name()).collect()),
                rec.segments.len(),
                names(rec.segments.iter().map(|t| truth_name(&rec, t)).collect()),
            );
            eprint!("\r{group} {}/{count}", i + 1);
            all.push(rec);
        }
        eprintln!();
    }
    let idx = a.out.join("index.tsv");
    std::fs::write(&idx, index).map_err(|e| io(&idx, e))?;
    let sum = a.out.join("summary.md");
    std::fs::write(&sum, summary(&all)).map_err(|e| io(&sum, e))?;
    Ok(())
}

/// What a segment is: its object's name (`Cup`, `Can`), or `Other` when no object has most of
/// its points.
fn truth_name(r: &Recording, t: &models::record::SegmentTruth) -> &'static str {
    t.object
        .map_or(Kind::Other.name(), |o| r.scene.objects[o].name())
}

/// The group of a recording in the summary: its context, or `Tabletop`.
fn group(r: &Recording) -> &'static str {
    match r.scene.setting {
        Setting::Conventions => r.scene.context.name(),
        Setting::Tabletop => "Tabletop",
    }
}

/// What vision made of the scenes: segments against objects, per-class detection and how often
/// each shape predicate fires.
fn summary(all: &[Recording]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# What vision makes of the recorded scenes\n\nGenerated by the record example; {} scenes.\n",
        all.len()
    );
    let _ = writeln!(
        s,
        "| context | scenes | objects | segmented objects | segments | Other segments | objects split in several segments |\n|---|---|---|---|---|---|---|"
    );
    let groups = Context::ALL.iter().map(|c| c.name()).chain(["Tabletop"]);
    for g in groups {
        let rs: Vec<&Recording> = all.iter().filter(|r| group(r) == g).collect();
        if rs.is_empty() {
            continue;
        }
        let objects: usize = rs.iter().map(|r| r.scene.objects.len()).sum();
        let mut found = 0;
        let mut split = 0;
        for r in &rs {
            for o in 0..r.scene.objects.len() {
                let n = r.segments.iter().filter(|t| t.object == Some(o)).count();
                found += usize::from(n > 0);
                split += usize::from(n > 1);
            }
        }
        let segs: usize = rs.iter().map(|r| r.segments.len()).sum();
        let other: usize = rs
            .iter()
            .flat_map(|r| &r.segments)
            .filter(|t| t.kind == Kind::Other)
            .count();
        let _ = writeln!(
            s,
            "| {g} | {} | {objects} | {found} | {segs} | {other} | {split} |",
            rs.len()
        );
    }
    let (conventions, tabletop): (Vec<&Recording>, Vec<&Recording>) = all
        .iter()
        .partition(|r| r.scene.setting == Setting::Conventions);
    if !conventions.is_empty() {
        shapes_summary(&conventions, &mut s);
        sizes_summary(&conventions, &mut s);
    }
    if !tabletop.is_empty() {
        let _ = writeln!(
            s,
            "\n## The tabletop scenes\n\nThe same tables for the {} tabletop scenes alone (objects without a class by what they are: Can, Bottle, Jar, Tin, Tube; their truth is `Other`).",
            tabletop.len()
        );
        shapes_summary(&tabletop, &mut s);
        sizes_summary(&tabletop, &mut s);
    }
    relations_summary(all, &mut s);
    s
}

/// A class row's key: the kind (the order of the rows), and the object's name.
type ClassKey = (Kind, &'static str);

/// Per class: objects placed, segmented, and how often each shape predicate fires.
fn shapes_summary(all: &[&Recording], s: &mut String) {
    let preds = vision::shapes::ShapeParams::default()
        .rules()
        .map(|(_, name, _)| name);
    let _ = writeln!(
        s,
        "\nPer class: objects placed, segmented (some segment has a majority of its points), and the share of its segments on which each shape predicate fires.\n"
    );
    let _ = writeln!(
        s,
        "| class | objects | segmented | segments | {} | none |\n|---|---|---|---|{}---|",
        preds.join(" | "),
        "---|".repeat(preds.len())
    );
    let mut placed: BTreeMap<ClassKey, (usize, usize)> = BTreeMap::new();
    let mut fired: BTreeMap<ClassKey, (usize, Vec<usize>)> = BTreeMap::new();
    for r in all {
        for (o, obj) in r.scene.objects.iter().enumerate() {
            let e = placed.entry((obj.kind, obj.name())).or_default();
            e.0 += 1;
            e.1 += usize::from(r.segments.iter().any(|t| t.object == Some(o)));
        }
        let Ok(p) = &r.perception else { continue };
        for (t, sh) in r.segments.iter().zip(&p.shapes) {
            let e = fired
                .entry((t.kind, truth_name(r, t)))
                .or_insert_with(|| (0, vec![0; preds.len() + 1]));
            e.0 += 1;
            for (k, name) in preds.iter().enumerate() {
                e.1[k] += usize::from(sh.predicates.contains(name));
            }
            e.1[preds.len()] += usize::from(sh.predicates.is_empty());
        }
    }
    let keys: std::collections::BTreeSet<ClassKey> =
        placed.keys().chain(fired.keys()).copied().collect();
    for key in keys {
        let (n, seg) = placed.get(&key).copied().unwrap_or_default();
        let (m, f) = fired
            .get(&key)
            .cloned()
            .unwrap_or_else(|| (0, vec![0; preds.len() + 1]));
        let pct = |x: usize| {
            if m == 0 {
                "-".to_string()
            } else {
                format!("{:.0}%", 100.0 * x as f64 / m as f64)
            }
        };
        let shares: Vec<String> = f.iter().map(|&x| pct(x)).collect();
        let _ = writeln!(
            s,
            "| {} | {n} | {seg} | {m} | {} |",
            key.1,
            shares.join(" | ")
        );
    }
}

/// Per class the median measured size and how often each size predicate fires, and how often
/// `samePart` joins two segments of one object.
fn sizes_summary(all: &[&Recording], s: &mut String) {
    let preds = vision::size::SizeParams::default()
        .rules()
        .map(|(name, _)| name);
    // Per class: each segment's size and the radius of its circle (when hasCircle holds).
    let mut by: BTreeMap<ClassKey, Vec<(&vision::size::Size, Option<f64>)>> = BTreeMap::new();
    let (mut same, mut other, mut pairs) = (0usize, 0usize, 0usize);
    for r in all {
        let Ok(p) = &r.perception else { continue };
        for o in 0..r.scene.objects.len() {
            let n = r.segments.iter().filter(|t| t.object == Some(o)).count();
            pairs += n * n.saturating_sub(1) / 2;
        }
        for ((t, z), fit) in r.segments.iter().zip(&p.sizes).zip(&p.shapes) {
            by.entry((t.kind, truth_name(r, t)))
                .or_default()
                .push((z, fit.circle_radius()));
        }
        for &(a, b) in &p.same_part {
            let (ta, tb) = (&r.segments[a], &r.segments[b]);
            if ta.object.is_some() && ta.object == tb.object {
                same += 1;
            } else {
                other += 1;
            }
        }
    }
    let _ = writeln!(
        s,
        "\nPer class: the median length, width and height (cm) of its segments in the support plane's frame, the median radius (cm) of the circle fitted to those with hasCircle, and the share of them on which each size predicate fires.\n"
    );
    let _ = writeln!(
        s,
        "| class | segments | length | width | height | circle radius | {} |\n|---|---|---|---|---|---|{}",
        preds.join(" | "),
        "---|".repeat(preds.len())
    );
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).map_or(f64::NAN, |x| 100.0 * x)
    };
    for (k, zs) in &by {
        let m = zs.len();
        let pct = |name: &str| {
            let n = zs
                .iter()
                .filter(|(z, _)| z.predicates.contains(&name))
                .count();
            format!("{:.0}%", 100.0 * n as f64 / m as f64)
        };
        let _ = writeln!(
            s,
            "| {} | {m} | {:.1} | {:.1} | {:.1} | {:.1} | {} |",
            k.1,
            median(zs.iter().map(|(z, _)| z.length).collect()),
            median(zs.iter().map(|(z, _)| z.width).collect()),
            median(zs.iter().map(|(z, _)| z.height).collect()),
            median(zs.iter().filter_map(|&(_, r)| r).collect()),
            preds.map(pct).join(" | ")
        );
    }
    let _ = writeln!(
        s,
        "\nsamePart (touching segments): {} pairs, {same} of them two segments of one object (of {pairs} such pairs), {other} of different objects.",
        same + other
    );
}

/// How often the relations the conventions imply come out of vision.
fn relations_summary(all: &[Recording], s: &mut String) {
    let mut pairs: BTreeMap<(&str, &str, &str), usize> = BTreeMap::new();
    for r in all {
        for line in r.db.lines() {
            for rel in ["isLeftTo", "isAbove"] {
                let Some(args) = line
                    .strip_prefix(rel)
                    .and_then(|x| x.strip_prefix('('))
                    .and_then(|x| x.strip_suffix(')'))
                else {
                    continue;
                };
                let idx: Vec<usize> = args
                    .split(", ")
                    .filter_map(|a| a.strip_prefix("item")?.parse::<usize>().ok())
                    .collect();
                if let [a, b] = idx[..] {
                    let ka = r.segments[a - 1].kind.name();
                    let kb = r.segments[b - 1].kind.name();
                    *pairs.entry((rel, ka, kb)).or_default() += 1;
                }
            }
        }
    }
    let mut v: Vec<_> = pairs.into_iter().collect();
    v.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    let _ = writeln!(
        s,
        "\nThe most frequent relations between true classes (relation(a, b): count over all scenes):\n"
    );
    for ((rel, a, b), n) in v.iter().take(20) {
        let _ = writeln!(s, "- {rel}({a}, {b}): {n}");
    }
}
