//! Perception and a classifier scored against labelled real captures ([`crate::real`]): what
//! `mlnc record` summarises and `mlnc eval --captures` reports, written here so that tests
//! call the same code as the command line.
//!
//! Scoring is per labelled **object**: an object is right when the segment with the highest
//! IoU with it (points in both over points in either) reaches [`MATCH_IOU`] and is classified
//! as its class. Objects of no model class (`Can`, `Tube`, ... see [`crate::real::NO_CLASS`])
//! are counted apart (called `Other`, called a known class, or missed) and left out of
//! accuracy, as the project's held-out scorer does. Segment-level accuracy (each segment's
//! class that of the object holding most of its points, background `Other`) is given beside.
//!
//! For cross validation ([`learn`], [`classify_interpreted`], [`scene_folds`]) each fold is
//! learned with the recipe of a shipped model ([`crate::recipe`]) from its simulated scenes
//! and the real scenes outside the fold, and classified with the interpreter's exact or Gibbs
//! marginals, as `mlnc eval` does.

use crate::objects::Kind;
use crate::real::{ObjectMatch, RealRecording};
use crate::recipe::{self, Recipe};
use mln_runtime::eval::{Fold, NaiveBayes, Query, Scene, Split};
use mln_runtime::structure::{Progress, learn_structure};
use mln_runtime::syntax::{Database, Model, ParseOptions};
use mln_runtime::{GibbsConfig, GroundOptions};
use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// The IoU at which a segment counts as seeing an object.
pub const MATCH_IOU: f64 = 0.5;

/// The query predicate of the models.
pub const QUERY: &str = "object";

/// How one labelled object came out.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectOutcome {
    /// The capture.
    pub scene: String,
    /// The object's id in the capture's labels.
    pub id: u32,
    /// Its label as written (`Box`, `Tube`).
    pub label: String,
    /// Its class (`Other` for the labels of no model class).
    pub truth: Kind,
    /// The segment with the highest IoU with it, and that IoU.
    pub best: Option<(usize, f64)>,
    /// The class given to that segment when its IoU reaches [`MATCH_IOU`]; `None`: missed.
    pub predicted: Option<Kind>,
}

impl ObjectOutcome {
    /// Whether it is an object of a model class, seen and classified as its class.
    pub fn right(&self) -> bool {
        self.truth != Kind::Other && self.predicted == Some(self.truth)
    }
}

/// Each labelled object of `rec` against the classes `predicted` gave its segments (in item
/// order).
pub fn score_objects(rec: &RealRecording, predicted: &[Kind]) -> Vec<ObjectOutcome> {
    score_matches(&rec.name, &rec.objects, predicted)
}

/// [`score_objects`] over a capture's object matches (`scene` names the capture).
pub fn score_matches(
    scene: &str,
    objects: &[ObjectMatch],
    predicted: &[Kind],
) -> Vec<ObjectOutcome> {
    objects
        .iter()
        .map(|m| ObjectOutcome {
            scene: scene.to_string(),
            id: m.object.id,
            label: m.object.label.clone(),
            truth: m.object.kind,
            best: m.best,
            predicted: m
                .best
                .filter(|&(_, iou)| iou >= MATCH_IOU)
                .and_then(|(k, _)| predicted.get(k).copied()),
        })
        .collect()
}

/// One class's row of a report.
#[derive(Debug, Clone, PartialEq)]
pub struct ClassRow {
    /// The class.
    pub class: Kind,
    /// Labelled objects of the class.
    pub objects: usize,
    /// Of them, seen and classified as the class.
    pub right: usize,
    /// `right / objects`.
    pub recall: Option<f64>,
    /// `right` over the objects (of any class, objects of no class included) whose best
    /// segment was classified as the class.
    pub precision: Option<f64>,
}

/// A system's score over labelled captures.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Score {
    /// Every object's outcome, in capture order.
    pub objects: Vec<ObjectOutcome>,
    /// Segments whose class is their truth's (per-segment truth: [`crate::real::RealSegmentTruth`]).
    pub segments_right: usize,
    /// Segments.
    pub segments: usize,
}

fn ratio(a: usize, b: usize) -> Option<f64> {
    (b > 0).then(|| a as f64 / b as f64)
}

impl Score {
    /// Adds a capture classified as `predicted` (a class per segment).
    pub fn add(&mut self, rec: &RealRecording, predicted: &[Kind]) {
        self.objects.extend(score_objects(rec, predicted));
        self.segments += rec.segments.len();
        self.segments_right += rec
            .segments
            .iter()
            .zip(predicted)
            .filter(|(t, p)| t.kind == **p)
            .count();
    }

    /// The objects of a model class.
    pub fn known(&self) -> impl Iterator<Item = &ObjectOutcome> {
        self.objects.iter().filter(|o| o.truth != Kind::Other)
    }

    /// The objects of no model class.
    pub fn no_class(&self) -> impl Iterator<Item = &ObjectOutcome> {
        self.objects.iter().filter(|o| o.truth == Kind::Other)
    }

    /// Per class with labelled objects, in the classes' order.
    pub fn rows(&self) -> Vec<ClassRow> {
        Kind::ALL
            .iter()
            .filter(|&&k| k != Kind::Other)
            .filter(|&&k| self.known().any(|o| o.truth == k))
            .map(|&k| {
                let objects = self.known().filter(|o| o.truth == k).count();
                let right = self.known().filter(|o| o.truth == k && o.right()).count();
                let called = self
                    .objects
                    .iter()
                    .filter(|o| o.predicted == Some(k))
                    .count();
                ClassRow {
                    class: k,
                    objects,
                    right,
                    recall: ratio(right, objects),
                    precision: ratio(right, called),
                }
            })
            .collect()
    }

    /// Right objects over the objects of a model class.
    pub fn accuracy(&self) -> Option<f64> {
        ratio(
            self.known().filter(|o| o.right()).count(),
            self.known().count(),
        )
    }

    /// The mean recall over the classes with objects.
    pub fn balanced_accuracy(&self) -> Option<f64> {
        let rows = self.rows();
        let r: Vec<f64> = rows.iter().filter_map(|r| r.recall).collect();
        (!r.is_empty()).then(|| r.iter().sum::<f64>() / r.len() as f64)
    }

    /// Right segments over segments.
    pub fn segment_accuracy(&self) -> Option<f64> {
        ratio(self.segments_right, self.segments)
    }

    /// `(truth, predicted or None when missed) -> objects`, objects of no class included
    /// (truth `Other`).
    pub fn confusion(&self) -> BTreeMap<(Kind, Option<Kind>), usize> {
        let mut m = BTreeMap::new();
        for o in &self.objects {
            *m.entry((o.truth, o.predicted)).or_insert(0) += 1;
        }
        m
    }

    /// The objects of no class: `(called Other, called a known class, missed)`.
    pub fn no_class_outcomes(&self) -> (usize, usize, usize) {
        let mut t = (0, 0, 0);
        for o in self.no_class() {
            match o.predicted {
                Some(Kind::Other) => t.0 += 1,
                Some(_) => t.1 += 1,
                None => t.2 += 1,
            }
        }
        t
    }
}

/// One system of a report.
#[derive(Debug, Clone)]
pub struct System {
    /// Its name (`MLN (table model)`, `Naive Bayes`, ...).
    pub name: String,
    /// Its score.
    pub score: Score,
}

/// An end-to-end evaluation over labelled captures.
#[derive(Debug, Clone)]
pub struct Report {
    /// How it was run (the protocol, named in the report).
    pub protocol: String,
    /// Notes for the reader (a training figure, ...).
    pub notes: Vec<String>,
    /// Captures.
    pub scenes: usize,
    /// The systems, the model first.
    pub systems: Vec<System>,
}

fn fmt_opt(x: Option<f64>) -> String {
    x.map_or("-".into(), |v| format!("{v:.3}"))
}

fn json_opt(x: Option<f64>) -> String {
    x.map_or("null".into(), |v| format!("{v:.6}"))
}

fn json_str(s: &str) -> String {
    let mut o = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => o.push_str("\\\""),
            '\\' => o.push_str("\\\\"),
            '\n' => o.push_str("\\n"),
            c if (c as u32) < 0x20 => {
                let _ = write!(o, "\\u{:04x}", c as u32);
            }
            c => o.push(c),
        }
    }
    o.push('"');
    o
}

fn column_name(p: Option<Kind>) -> &'static str {
    p.map_or("missed", |k| k.name())
}

impl Report {
    /// The report as Markdown.
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let Some(first) = self.systems.first() else {
            return s;
        };
        let sc = &first.score;
        let _ = writeln!(
            s,
            "# End to end over labelled captures\n\n{} captures, {} segments, {} labelled objects ({} of a model class, {} of no class).\n",
            self.scenes,
            sc.segments,
            sc.objects.len(),
            sc.known().count(),
            sc.no_class().count()
        );
        let _ = writeln!(s, "Protocol: {}\n", self.protocol);
        for n in &self.notes {
            let _ = writeln!(s, "Note: {n}\n");
        }
        let _ = writeln!(
            s,
            "An object is right when the segment with the highest IoU with it has IoU >= {MATCH_IOU} and is classified as its class; objects of no class are left out of accuracy.\n"
        );
        let _ = writeln!(
            s,
            "| system | accuracy | class-balanced accuracy | segment accuracy | no class: called Other / a class / missed |\n|---|---|---|---|---|"
        );
        for sys in &self.systems {
            let (o, k, m) = sys.score.no_class_outcomes();
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {o} / {k} / {m} |",
                sys.name,
                fmt_opt(sys.score.accuracy()),
                fmt_opt(sys.score.balanced_accuracy()),
                fmt_opt(sys.score.segment_accuracy())
            );
        }
        for sys in &self.systems {
            let sc = &sys.score;
            let _ = writeln!(
                s,
                "\n## {}\n\n| class | objects | right | recall | precision |\n|---|---|---|---|---|",
                sys.name
            );
            for r in sc.rows() {
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {} | {} |",
                    r.class.name(),
                    r.objects,
                    r.right,
                    fmt_opt(r.recall),
                    fmt_opt(r.precision)
                );
            }
            let right = sc.known().filter(|o| o.right()).count();
            let _ = writeln!(
                s,
                "\nAccuracy {} ({right} of {} objects), class-balanced accuracy {}, segment accuracy {} ({} of {} segments).",
                fmt_opt(sc.accuracy()),
                sc.known().count(),
                fmt_opt(sc.balanced_accuracy()),
                fmt_opt(sc.segment_accuracy()),
                sc.segments_right,
                sc.segments
            );
            let (o, k, m) = sc.no_class_outcomes();
            if o + k + m > 0 {
                let mut called: BTreeMap<Kind, usize> = BTreeMap::new();
                for x in sc.no_class() {
                    if let Some(p) = x.predicted.filter(|p| *p != Kind::Other) {
                        *called.entry(p).or_insert(0) += 1;
                    }
                }
                let list: Vec<String> = called
                    .iter()
                    .map(|(c, n)| format!("{} {n}", c.name()))
                    .collect();
                let _ = writeln!(
                    s,
                    "Objects of no class: {} in all; called Other {o}, a known class {k}{}, missed {m}.",
                    o + k + m,
                    if list.is_empty() {
                        String::new()
                    } else {
                        format!(" ({})", list.join(", "))
                    }
                );
            }
            let conf = sc.confusion();
            let mut cols: Vec<Option<Kind>> = Vec::new();
            for k in Kind::ALL {
                if conf.keys().any(|(_, p)| *p == Some(k)) {
                    cols.push(Some(k));
                }
            }
            cols.push(None);
            let _ = writeln!(
                s,
                "\nConfusion (objects; rows: truth, `Other` the objects of no class; columns: the class of the best segment, `missed` when its IoU is below {MATCH_IOU}):\n"
            );
            let names: Vec<&str> = cols.iter().map(|c| column_name(*c)).collect();
            let _ = writeln!(
                s,
                "| truth | {} |\n|---|{}",
                names.join(" | "),
                "---|".repeat(cols.len())
            );
            for t in Kind::ALL {
                if !conf.keys().any(|(x, _)| *x == t) {
                    continue;
                }
                let cells: Vec<String> = cols
                    .iter()
                    .map(|c| conf.get(&(t, *c)).copied().unwrap_or(0).to_string())
                    .collect();
                let _ = writeln!(s, "| {} | {} |", t.name(), cells.join(" | "));
            }
        }
        s
    }

    /// The report as JSON.
    pub fn json(&self) -> String {
        let mut s = String::from("{\n");
        let _ = writeln!(s, "  \"protocol\": {},", json_str(&self.protocol));
        let notes: Vec<String> = self.notes.iter().map(|n| json_str(n)).collect();
        let _ = writeln!(s, "  \"notes\": [{}],", notes.join(", "));
        let _ = writeln!(s, "  \"scenes\": {},", self.scenes);
        let _ = writeln!(s, "  \"match_iou\": {MATCH_IOU},");
        s.push_str("  \"systems\": [\n");
        for (i, sys) in self.systems.iter().enumerate() {
            let sc = &sys.score;
            let (o, k, m) = sc.no_class_outcomes();
            let rows: Vec<String> = sc
                .rows()
                .iter()
                .map(|r| {
                    format!(
                        "{{\"class\": {}, \"objects\": {}, \"right\": {}, \"recall\": {}, \"precision\": {}}}",
                        json_str(r.class.name()),
                        r.objects,
                        r.right,
                        json_opt(r.recall),
                        json_opt(r.precision)
                    )
                })
                .collect();
            let conf: Vec<String> = sc
                .confusion()
                .iter()
                .map(|((t, p), n)| {
                    format!(
                        "{{\"truth\": {}, \"predicted\": {}, \"objects\": {n}}}",
                        json_str(t.name()),
                        json_str(column_name(*p))
                    )
                })
                .collect();
            let _ = write!(
                s,
                "    {{\"name\": {}, \"accuracy\": {}, \"balanced_accuracy\": {}, \"segment_accuracy\": {}, \"segments\": {}, \"segments_right\": {}, \"no_class\": {{\"other\": {o}, \"known\": {k}, \"missed\": {m}}}, \"classes\": [{}], \"confusion\": [{}]}}",
                json_str(&sys.name),
                json_opt(sc.accuracy()),
                json_opt(sc.balanced_accuracy()),
                json_opt(sc.segment_accuracy()),
                sc.segments,
                sc.segments_right,
                rows.join(", "),
                conf.join(", ")
            );
            s.push_str(if i + 1 < self.systems.len() {
                ",\n"
            } else {
                "\n"
            });
        }
        s.push_str("  ]\n}\n");
        s
    }
}

/// The unary evidence predicates over items that vision writes (from
/// [`vision::evidence::DECLARATIONS`], so that a new predicate shows up by itself).
pub fn item_predicates() -> Vec<String> {
    vision::evidence::DECLARATIONS
        .lines()
        .map(str::trim)
        .filter(|l| !l.starts_with("//"))
        .filter_map(|l| l.strip_suffix("(item)"))
        .filter(|n| !n.is_empty() && n.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'))
        .map(str::to_string)
        .collect()
}

/// The first line of the summary `mlnc record` writes.
pub const SUMMARY_TITLE: &str = "# What vision makes of the labelled captures";

/// What vision made of labelled captures (`summary.md` of `mlnc record`): per class the
/// labelled objects, those a segment matches at IoU >= [`MATCH_IOU`], its segments and the
/// share of them on which each evidence predicate fires, in the shape of
/// `models/data/summary.md`'s per-class table so that real and simulated scenes compare.
pub fn summary(recs: &[RealRecording]) -> String {
    let preds = item_predicates();
    let mut s = String::new();
    let objects: usize = recs.iter().map(|r| r.objects.len()).sum();
    let segments: usize = recs.iter().map(|r| r.segments.len()).sum();
    let _ = writeln!(
        s,
        "{SUMMARY_TITLE}\n\nWritten by `mlnc record`; {} scenes, {segments} segments, {objects} labelled objects.\n",
        recs.len()
    );
    let _ = writeln!(
        s,
        "Per class: labelled objects (the labels of no model class count as Other), those matched by a segment at IoU >= {MATCH_IOU}, its segments (a segment's class is that of the object holding most of its points; Other: background or an object of no class), and the share of its segments on which each evidence predicate fires.\n"
    );
    let _ = writeln!(
        s,
        "| class | objects | matched | segments | {} | none |\n|---|---|---|---|{}---|",
        preds.join(" | "),
        "---|".repeat(preds.len())
    );
    // Per class: objects, matched, segments, fired per predicate, segments with none.
    let mut by: BTreeMap<Kind, (usize, usize, usize, Vec<usize>, usize)> = BTreeMap::new();
    let mut no_class: BTreeMap<String, usize> = BTreeMap::new();
    for r in recs {
        for m in &r.objects {
            let e = by
                .entry(m.object.kind)
                .or_insert_with(|| (0, 0, 0, vec![0; preds.len()], 0));
            e.0 += 1;
            e.1 += usize::from(m.best.is_some_and(|(_, iou)| iou >= MATCH_IOU));
            if m.object.kind == Kind::Other {
                *no_class.entry(m.object.label.clone()).or_insert(0) += 1;
            }
        }
        let fired = fired_predicates(&r.db, r.segments.len());
        for (t, f) in r.segments.iter().zip(&fired) {
            let e = by
                .entry(t.kind)
                .or_insert_with(|| (0, 0, 0, vec![0; preds.len()], 0));
            e.2 += 1;
            for (k, p) in preds.iter().enumerate() {
                e.3[k] += usize::from(f.contains(p));
            }
            e.4 += usize::from(f.is_empty());
        }
    }
    for k in Kind::ALL {
        let Some((n, matched, m, f, none)) = by.get(&k) else {
            continue;
        };
        let pct = |x: usize| {
            if *m == 0 {
                "-".to_string()
            } else {
                format!("{:.0}%", 100.0 * x as f64 / *m as f64)
            }
        };
        let cells: Vec<String> = f.iter().map(|&x| pct(x)).collect();
        let _ = writeln!(
            s,
            "| {} | {n} | {matched} | {m} | {} | {} |",
            k.name(),
            cells.join(" | "),
            pct(*none)
        );
    }
    if !no_class.is_empty() {
        let list: Vec<String> = no_class.iter().map(|(l, n)| format!("{l} {n}")).collect();
        let _ = writeln!(
            s,
            "\nObjects of no model class (Other): {}.",
            list.join(", ")
        );
    }
    s
}

/// The unary predicates true of each of the first `items` items in a scene's text.
fn fired_predicates(db: &str, items: usize) -> Vec<Vec<String>> {
    let mut out = vec![Vec::new(); items];
    for line in db.lines() {
        let Some((pred, rest)) = line.split_once('(') else {
            continue;
        };
        let Some(arg) = rest.strip_suffix(')') else {
            continue;
        };
        if pred == QUERY || arg.contains(',') {
            continue;
        }
        if let Some(k) = arg
            .strip_prefix("item")
            .and_then(|d| d.parse::<usize>().ok())
            .filter(|&k| k >= 1 && k <= items)
        {
            out[k - 1].push(pred.to_string());
        }
    }
    out
}

/// The recorded scenes' declarations (`models/data/decls.mln`), parsed.
pub fn declarations() -> Result<Model, String> {
    mln_runtime::syntax::parse_model(
        include_str!("../data/decls.mln"),
        "models/data/decls.mln",
        &ParseOptions::default(),
    )
    .map_err(|e| e.to_string())
}

/// The recorded simulated scenes (`data/scenes/` of the models crate) as this binary was
/// built from; `mlnc eval --scenes` names another folder.
pub const SIMULATED_SCENES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/scenes");

/// The recipe of a shipped model by name.
pub fn recipe(name: &str) -> Option<&'static Recipe> {
    recipe::MODELS.iter().find(|r| r.name == name)
}

/// The simulated scene files of `recipe` in `dir`, in name order.
pub fn simulated_scene_files(recipe: &Recipe, dir: &Path) -> Result<Vec<PathBuf>, String> {
    let files = mln_runtime::data_files::db_files_in(dir).map_err(|e| e.to_string())?;
    Ok(files
        .into_iter()
        .filter(|f| {
            f.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| recipe::takes(recipe, n))
        })
        .collect())
}

/// Parses scene text (evidence and `object` truth) as one world of `decls`.
pub fn parse_scene(decls: &Model, text: &str, name: &str) -> Result<Database, String> {
    let mut dbs =
        mln_runtime::syntax::parse_databases(decls, text, name).map_err(|e| e.to_string())?;
    match dbs.len() {
        1 => Ok(dbs.remove(0)),
        n => Err(format!("{name}: {n} worlds; a scene is one")),
    }
}

/// Learns a model with `recipe`'s settings ([`recipe::configure`]) from `dbs`, as the build
/// does; `observe` hears of the search's progress.
pub fn learn(
    recipe: &Recipe,
    decls: &Model,
    dbs: &[Database],
    seed: u64,
    observe: &(dyn Fn(&Progress) + Sync),
) -> Result<Model, String> {
    let mut cfg = mln_runtime::structure::StructConfig {
        query: vec![QUERY.to_string()],
        seed,
        ..Default::default()
    };
    recipe::configure(recipe, &mut cfg);
    let r = learn_structure(decls, dbs, &cfg, observe)
        .map_err(|e| format!("structure learning: {e}"))?;
    Ok(r.model)
}

/// `db` without its `object` atoms: the evidence to classify (its items stay in the domain).
fn evidence_of(model: &Model, db: &Database) -> Result<(Query, Database), String> {
    let q = Query::new(model, QUERY).map_err(|e| e.to_string())?;
    let ev = mln_runtime::eval::scenes::without(model, db, &[q.predicate]);
    Ok((q, ev))
}

/// The item constants `item1 .. itemN` of `db`, as the query's item arguments.
fn items(model: &Model, q: &Query, db: &Database, n: usize) -> Vec<Option<Vec<u32>>> {
    let p = model.predicate(q.predicate);
    let dom = p.args[1 - q.block];
    (0..n)
        .map(|k| {
            db.domain(dom)
                .constant_id(&vision::evidence::item_name(k))
                .map(|c| vec![c.0])
        })
        .collect()
}

/// The most probable class of each of the `n` items of `db` (a recorded scene; its `object`
/// atoms are dropped) under `model`: exact marginals when the network has at most 4096
/// states, else Gibbs (500 samples after 100 burn-in, seeded from `seed`), as `mlnc eval`
/// classifies a held-out scene.
pub fn classify_interpreted(
    model: &Model,
    db: &Database,
    n: usize,
    seed: u64,
) -> Result<Vec<Kind>, String> {
    let (q, ev) = evidence_of(model, db)?;
    let opts = GroundOptions {
        queries: vec![QUERY.to_string()],
        ..GroundOptions::default()
    };
    let g = mln_runtime::ground(model, &ev, &opts).map_err(|e| e.to_string())?;
    let net = &g.network;
    let limit = 1 << 12;
    let probs = if mln_runtime::exact::state_count(net) > limit {
        let gc = GibbsConfig {
            samples: 500,
            burn_in: 100,
            chains: 1,
            seed,
            ..GibbsConfig::default()
        };
        mln_runtime::gibbs(net, &gc)
            .map_err(|e| e.to_string())?
            .probs
    } else {
        mln_runtime::exact(net, limit)
            .map_err(|e| e.to_string())?
            .marginals
            .probs
    };
    let classes = model.domain(q.classes);
    let mut best: BTreeMap<Vec<u32>, (f64, Kind)> = BTreeMap::new();
    for &a in &g.query {
        let atom = &g.atoms[a as usize];
        let item: Vec<u32> = q.item(atom).iter().map(|c| c.0).collect();
        let p = probs[a as usize];
        let kind = Kind::from_name(classes.constant_name(q.class(atom))).unwrap_or(Kind::Other);
        let e = best.entry(item).or_insert((f64::NEG_INFINITY, kind));
        if p > e.0 {
            *e = (p, kind);
        }
    }
    Ok(items(model, &q, &ev, n)
        .into_iter()
        .map(|it| {
            it.and_then(|i| best.get(&i).map(|b| b.1))
                .unwrap_or(Kind::Other)
        })
        .collect())
}

/// The baselines trained on the same scenes as the model: naive Bayes over the same evidence
/// atoms, and the most frequent class.
pub struct Baselines {
    nb: NaiveBayes,
    most_frequent: Kind,
}

impl Baselines {
    /// Trains both on `train` (recorded scenes with their truth).
    pub fn train(decls: &Model, train: &[Database]) -> Result<Baselines, String> {
        let q = Query::new(decls, QUERY).map_err(|e| e.to_string())?;
        let scenes: Vec<Scene> = train
            .iter()
            .enumerate()
            .map(|(i, db)| Scene {
                name: format!("scene{i}"),
                db: db.clone(),
            })
            .collect();
        let refs: Vec<&Scene> = scenes.iter().collect();
        let nb = NaiveBayes::train(decls, &q, &[], &refs)?;
        let mut counts: BTreeMap<Kind, usize> = BTreeMap::new();
        for db in train {
            for (_, class) in q.truth(db) {
                let k = Kind::from_name(decls.domain(q.classes).constant_name(class))
                    .unwrap_or(Kind::Other);
                *counts.entry(k).or_insert(0) += 1;
            }
        }
        let most_frequent = counts
            .iter()
            .max_by_key(|(k, n)| (**n, std::cmp::Reverse(**k)))
            .map_or(Kind::Other, |(k, _)| *k);
        Ok(Baselines { nb, most_frequent })
    }

    /// The most frequent class of the training scenes.
    pub fn most_frequent(&self) -> Kind {
        self.most_frequent
    }

    /// Naive Bayes's class of each of the `n` items of `db`.
    pub fn bayes(&self, decls: &Model, db: &Database, n: usize) -> Result<Vec<Kind>, String> {
        let (q, ev) = evidence_of(decls, db)?;
        Ok(items(decls, &q, &ev, n)
            .into_iter()
            .map(|it| match it {
                Some(i) => {
                    let item: Vec<_> = i.into_iter().map(mln_runtime::syntax::ConstantId).collect();
                    Kind::from_name(self.nb.classify(decls, &ev, &item)).unwrap_or(Kind::Other)
                }
                None => Kind::Other,
            })
            .collect())
    }
}

/// `k` folds over `n` scenes from `seed` (each capture is one scene: it is never split).
pub fn scene_folds(n: usize, k: usize, seed: u64) -> Result<Vec<Fold>, String> {
    mln_runtime::eval::folds(n, Split::KFold(k), seed).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::real::{TruthObject, per_point_truth};
    use crate::rng::Rng;
    use vision::geom::V3;
    use vision::segment::Segment;

    /// A randomised oracle: random per-point object ids against random segmentations; the
    /// best segment and its IoU by brute force over point sets, and the outcome of each object
    /// against random classes, must be what the scorer says.
    #[test]
    fn the_object_scorer_agrees_with_brute_force_iou() {
        let mut rng = Rng::new(7);
        let kinds = [Kind::Box, Kind::Cup, Kind::Other];
        let mut seen_right = 0;
        let mut seen_missed = 0;
        for _ in 0..300 {
            let n = 20 + rng.below(200);
            let n_obj = 1 + rng.below(4);
            let n_seg = rng.below(5);
            // Objects in blobs (so that high IoUs happen), with noise.
            let ids: Vec<u32> = (0..n)
                .map(|i| {
                    if rng.uniform() < 0.2 {
                        rng.below(n_obj + 1) as u32
                    } else {
                        ((i * (n_obj + 1)) / n) as u32
                    }
                })
                .collect();
            let seg_of: Vec<Option<usize>> = (0..n)
                .map(|i| {
                    if n_seg == 0 || rng.uniform() < 0.15 {
                        None
                    } else if rng.uniform() < 0.7 {
                        // Mostly along the objects, so that matches at IoU >= 0.5 happen.
                        Some(ids[i] as usize % n_seg)
                    } else {
                        Some(rng.below(n_seg))
                    }
                })
                .collect();
            let segs: Vec<Segment> = (0..n_seg)
                .map(|k| Segment {
                    points: (0..n as u32)
                        .filter(|&i| seg_of[i as usize] == Some(k))
                        .collect(),
                    centroid: V3::new(0.0, 0.0, 0.0),
                    pixel: None,
                })
                .collect();
            let objects: Vec<TruthObject> = (1..=n_obj as u32)
                .map(|id| {
                    let kind = kinds[rng.below(kinds.len())];
                    TruthObject {
                        id,
                        label: kind.name().to_string(),
                        kind,
                        note: String::new(),
                    }
                })
                .collect();
            let (seg_truth, matches) = per_point_truth(&ids, &objects, &segs);
            // Each segment: the object holding more than half of its points, else Other (the
            // simulated recorder's rule).
            for (s, t) in segs.iter().zip(&seg_truth) {
                let count = |id: u32| s.points.iter().filter(|&&i| ids[i as usize] == id).count();
                let major = objects.iter().find(|o| 2 * count(o.id) > s.points.len());
                assert_eq!(t.kind, major.map_or(Kind::Other, |o| o.kind), "{t:?}");
                assert_eq!(t.object, major.map(|o| o.id), "{t:?}");
            }
            let predicted: Vec<Kind> = (0..n_seg).map(|_| kinds[rng.below(3)]).collect();
            let outcomes = score_matches("s", &matches, &predicted);
            for (o, out) in objects.iter().zip(&outcomes) {
                let on: std::collections::BTreeSet<usize> =
                    (0..n).filter(|&i| ids[i] == o.id).collect();
                // (inter, union) of the first segment with the highest IoU.
                let mut best: Option<(usize, usize, usize)> = None;
                for (k, s) in segs.iter().enumerate() {
                    let set: std::collections::BTreeSet<usize> =
                        s.points.iter().map(|&i| i as usize).collect();
                    let inter = on.intersection(&set).count();
                    let union = on.union(&set).count();
                    if inter == 0 {
                        continue;
                    }
                    if best.is_none_or(|(_, bi, bu)| inter * bu > bi * union) {
                        best = Some((k, inter, union));
                    }
                }
                match (best, out.best) {
                    (None, None) => {}
                    (Some((k, i, u)), Some((k2, iou))) => {
                        assert_eq!(k, k2);
                        assert!((iou - i as f64 / u as f64).abs() < 1e-12);
                    }
                    other => panic!("brute force and scorer differ: {other:?}"),
                }
                let matched = best.filter(|&(_, i, u)| 2 * i >= u);
                let right = o.kind != Kind::Other
                    && matched.is_some_and(|(k, _, _)| predicted[k] == o.kind);
                assert_eq!(out.right(), right, "{out:?}");
                assert_eq!(out.predicted, matched.map(|(k, _, _)| predicted[k]));
                seen_right += usize::from(right);
                seen_missed += usize::from(matched.is_none());
            }
        }
        // The cases the oracle is about all occurred.
        assert!(
            seen_right > 20 && seen_missed > 20,
            "{seen_right} {seen_missed}"
        );
    }

    #[test]
    fn accuracy_leaves_objects_of_no_class_out_and_precision_counts_them() {
        let o = |truth, predicted| ObjectOutcome {
            scene: "s".into(),
            id: 1,
            label: String::new(),
            truth,
            best: None,
            predicted,
        };
        let score = Score {
            objects: vec![
                o(Kind::Box, Some(Kind::Box)),
                o(Kind::Box, None),
                o(Kind::Cup, Some(Kind::Box)),
                o(Kind::Other, Some(Kind::Box)),
                o(Kind::Other, Some(Kind::Other)),
            ],
            segments_right: 3,
            segments: 4,
        };
        assert_eq!(score.accuracy(), Some(1.0 / 3.0));
        // Box recall 1/2, Cup 0/1.
        assert_eq!(score.balanced_accuracy(), Some(0.25));
        let rows = score.rows();
        let boxes = rows.iter().find(|r| r.class == Kind::Box).unwrap();
        assert_eq!(boxes.precision, Some(1.0 / 3.0));
        assert_eq!(score.no_class_outcomes(), (1, 1, 0));
        let md = Report {
            protocol: "p".into(),
            notes: vec![],
            scenes: 1,
            systems: vec![System {
                name: "MLN".into(),
                score,
            }],
        }
        .markdown();
        assert!(md.contains("| Box | 2 | 1 | 0.500 | 0.333 |"), "{md}");
        assert!(md.contains("| Cup | 1 | 0 | 0.000 | - |"), "{md}");
    }

    #[test]
    fn folds_partition_the_scenes_and_follow_the_seed() {
        let a = scene_folds(7, 3, 1).unwrap();
        assert_eq!(a, scene_folds(7, 3, 1).unwrap());
        let mut tested: Vec<usize> = a.iter().flat_map(|f| f.test.clone()).collect();
        tested.sort();
        assert_eq!(tested, (0..7).collect::<Vec<_>>());
        for f in &a {
            assert!(f.test.iter().all(|t| !f.train.contains(t)));
            assert_eq!(f.train.len() + f.test.len(), 7);
        }
        assert!((2..20).any(|s| scene_folds(7, 3, s).unwrap() != a));
        assert!(scene_folds(2, 3, 1).is_err());
    }

    #[test]
    fn item_predicates_come_from_vision() {
        let p = item_predicates();
        assert!(p.contains(&"hasCylinder".to_string()) && p.contains(&"isTall".to_string()));
        assert!(!p.iter().any(|n| n == "scene" || n == "samePart"));
    }
}
