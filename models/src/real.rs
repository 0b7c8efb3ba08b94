//! Labelled real captures as training scenes: a real RGB-D capture whose objects are labelled
//! goes through the same perception as the simulated scenes, and each segment takes the class
//! of the ground-truth object it overlaps most, so that a robot's own recordings train and test
//! the models exactly as the recorded simulated scenes do.
//!
//! Two ways to label a capture:
//!
//! - **Per pixel** (a folder with a `labels.tsv`): an object id per pixel, in a 16-bit
//!   `NAME.labels.png` beside `NAME.depth.png` (and `NAME.rgb.png`), or in the `label` field of
//!   `NAME.pcd` (the mOSD convention: object `label / 10` for labels of 20 and above), and a
//!   class per object id in `labels.tsv` (`scene`, `object_id`, `class`, `note`). This is the
//!   format of `../shared/data/real/mosd-learn/`.
//! - **Per segment** (`NAME.labels.txt` beside the capture), for users without per-pixel labels:
//!   `mlnc label CAPTURE` perceives the capture, draws the numbered segments and writes the file
//!   with one line per segment (`item3 ?  // 4187 points`) to fill in (`item3 Cup`). The point
//!   counts let the recorder refuse a file whose segmentation has changed since it was written.
//!
//! Classes are the model's classes (`Box`, `Cup`, ...). Objects that fit none of them (the
//! finer names `Can`, `Bottle`, `Jar`, `Tin`, `Tube`, and `unknown` or `not an object`) are
//! `Other`: what the models must learn not to call a known class. A segment that lies mostly
//! on no labelled object (a wall, the table's edge) is `Other` too.

use crate::objects::Kind;
use crate::record::perception;
use std::collections::BTreeMap;
use std::fmt::{self, Write};
use std::path::{Path, PathBuf};
use vision::depth::{Intrinsics, depth_to_cloud, read_png};
use vision::evidence::item_name;
use vision::{PerceiveParams, Perception, PointCloud, perceive};

/// The names that label an object of no model class; all of them train as `Other`.
pub const NO_CLASS: [&str; 7] = [
    "Can",
    "Bottle",
    "Jar",
    "Tin",
    "Tube",
    "unknown",
    "not an object",
];

/// A problem with a labelled capture, at its file (and line, when it has one).
#[derive(Debug, Clone, PartialEq)]
pub struct RealError {
    /// The file.
    pub file: PathBuf,
    /// The 1-based line, when the problem has one.
    pub line: Option<usize>,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for RealError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(l) => write!(f, "{}:{l}: {}", self.file.display(), self.message),
            None => write!(f, "{}: {}", self.file.display(), self.message),
        }
    }
}

impl std::error::Error for RealError {}

fn err(file: &Path, line: Option<usize>, message: impl Into<String>) -> RealError {
    RealError {
        file: file.to_path_buf(),
        line,
        message: message.into(),
    }
}

/// The class a label names: a model class by its name, or `Other` for the names of
/// [`NO_CLASS`] (and `other`); `None` for anything else (a typo must not train as `Other`).
pub fn class_of(label: &str) -> Option<Kind> {
    if let Some(k) = Kind::from_name(label) {
        return Some(k);
    }
    let other = NO_CLASS.iter().any(|n| n.eq_ignore_ascii_case(label))
        || label.eq_ignore_ascii_case("other");
    other.then_some(Kind::Other)
}

/// Whether a label names no object at all (`Other`, `not an object`): background.
pub fn is_background(label: &str) -> bool {
    label.eq_ignore_ascii_case("other") || label.eq_ignore_ascii_case("not an object")
}

fn parse_class(label: &str, file: &Path, line: usize) -> Result<Kind, RealError> {
    class_of(label).ok_or_else(|| {
        let classes: Vec<&str> = Kind::ALL.iter().map(|k| k.name()).collect();
        err(
            file,
            Some(line),
            format!(
                "`{label}` is no class (classes: {}; objects of no class: {})",
                classes.join(" "),
                NO_CLASS.join(", ")
            ),
        )
    })
}

/// One labelled object of a capture.
#[derive(Debug, Clone, PartialEq)]
pub struct TruthObject {
    /// Its id in the per-pixel labels (or the item number, for per-segment labels).
    pub id: u32,
    /// The label as written (`Box`, `Tube`, ...).
    pub label: String,
    /// The class it trains as.
    pub kind: Kind,
    /// What the labeller said of it.
    pub note: String,
}

/// How a capture's truth is given.
#[derive(Debug, Clone, PartialEq)]
pub enum Truth {
    /// An object id per point (0 = no object) and the objects.
    PerPoint {
        /// Object id per point of the cloud.
        ids: Vec<u32>,
        /// The labelled objects.
        objects: Vec<TruthObject>,
    },
    /// A class per segment of mlnc's own perception, with the point count each segment had
    /// when it was labelled (checked when given).
    PerSegment {
        /// The labels file.
        file: PathBuf,
        /// One per labelled line.
        items: Vec<LabelledItem>,
    },
}

/// One line of a per-segment labels file.
#[derive(Debug, Clone, PartialEq)]
pub struct LabelledItem {
    /// The item (0-based: `item3` is 2).
    pub item: usize,
    /// What it shows.
    pub object: TruthObject,
    /// The points it had when it was labelled, when the line says (`// 4187 points`).
    pub points: Option<usize>,
    /// The 1-based line.
    pub line: usize,
}

/// A real capture with its labels.
#[derive(Debug, Clone)]
pub struct LabelledCapture {
    /// Its name (the file stem), which names the recorded scene.
    pub name: String,
    /// The capture file (the PCD or the depth PNG).
    pub path: PathBuf,
    /// The cloud.
    pub cloud: PointCloud,
    /// The labels.
    pub truth: Truth,
}

/// Reads a capture: a PCD, or a 16-bit depth PNG in millimetres (with `NAME.rgb.png` beside
/// `NAME.depth.png` when there is one) back-projected with `intrinsics`.
pub fn read_capture(path: &Path, intrinsics: &Intrinsics) -> Result<PointCloud, RealError> {
    let is_png = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !is_png {
        return vision::pcd::read_pcd(path).map_err(|e| err(path, None, e.to_string()));
    }
    let depth = read_png(path).map_err(|e| err(path, None, e.to_string()))?;
    let rgb_path = sibling(path, ".depth.png", ".rgb.png");
    let rgb = match rgb_path.filter(|p| p.is_file()) {
        Some(p) => Some(read_png(&p).map_err(|e| err(&p, None, e.to_string()))?),
        None => None,
    };
    let mut intr = *intrinsics;
    intr.width = depth.width;
    intr.height = depth.height;
    depth_to_cloud(&depth, rgb.as_ref(), &intr, 1000.0).map_err(|e| err(path, None, e))
}

/// `dir/NAME<from>` as `dir/NAME<to>`, when the file name ends in `from`.
fn sibling(path: &Path, from: &str, to: &str) -> Option<PathBuf> {
    let name = path.file_name()?.to_str()?;
    let stem = name.strip_suffix(from)?;
    Some(path.with_file_name(format!("{stem}{to}")))
}

/// The per-pixel object ids of a 16-bit, one-channel labels PNG of `width x height`.
fn read_label_png(path: &Path, width: usize, height: usize) -> Result<Vec<u32>, RealError> {
    let img = read_png(path).map_err(|e| err(path, None, e.to_string()))?;
    if img.channels != 1 || (img.width, img.height) != (width, height) {
        return Err(err(
            path,
            None,
            format!(
                "a labels image is one channel of the capture's {width}x{height} pixels; this \
                 one is {}x{} with {} channel(s)",
                img.width, img.height, img.channels
            ),
        ));
    }
    Ok(img.data.iter().map(|&v| v as u32).collect())
}

/// The rows of a labels table: per scene, its objects in file order. Two headers are read:
/// `scene, object_id, class, note` (a folder's `labels.tsv`), and `capture, settings, id,
/// class, note` (`../shared/data/real/shared-captures.tsv`), of which the rows with settings
/// `gt` (ids of the capture's own per-point labels) are taken and the scene is the capture's
/// file name without its extension.
fn read_labels_tsv(path: &Path) -> Result<BTreeMap<String, Vec<TruthObject>>, RealError> {
    let text = std::fs::read_to_string(path).map_err(|e| err(path, None, e.to_string()))?;
    let mut scenes: BTreeMap<String, Vec<TruthObject>> = BTreeMap::new();
    let mut lines = text.lines().enumerate();
    let header: Vec<String> = lines
        .next()
        .map(|(_, h)| h.split('\t').map(|c| c.trim().to_string()).collect())
        .unwrap_or_default();
    let shared = header
        .iter()
        .take(4)
        .eq(["capture", "settings", "id", "class"]);
    if !shared && !header.iter().take(3).eq(["scene", "object_id", "class"]) {
        return Err(err(
            path,
            Some(1),
            "expected the header `scene<TAB>object_id<TAB>class<TAB>note` (or `capture<TAB>settings<TAB>id<TAB>class<TAB>note`)",
        ));
    }
    for (i, line) in lines {
        let n = i + 1;
        if line.trim().is_empty() {
            continue;
        }
        let mut cols: Vec<&str> = line.split('\t').map(str::trim).collect();
        if shared {
            if cols.len() < 4 {
                return Err(err(
                    path,
                    Some(n),
                    "expected capture, settings, id, class (tab-separated)",
                ));
            }
            if cols[1] != "gt" {
                continue;
            }
            let stem = cols[0].rsplit_once('.').map_or(cols[0], |(s, _)| s);
            cols = [&[stem][..], &cols[2..]].concat();
        }
        if cols.len() < 3 {
            return Err(err(
                path,
                Some(n),
                "expected scene, object_id, class (tab-separated)",
            ));
        }
        let id: u32 = cols[1].parse().ok().filter(|&id| id > 0).ok_or_else(|| {
            err(
                path,
                Some(n),
                format!("object_id `{}` is not a positive whole number", cols[1]),
            )
        })?;
        let label = cols[2];
        let kind = parse_class(label, path, n)?;
        let objects = scenes.entry(cols[0].to_string()).or_default();
        if objects.iter().any(|o| o.id == id) {
            return Err(err(
                path,
                Some(n),
                format!("object {id} of `{}` is labelled twice", cols[0]),
            ));
        }
        objects.push(TruthObject {
            id,
            label: label.to_string(),
            kind,
            note: cols.get(3).copied().unwrap_or("").to_string(),
        });
    }
    Ok(scenes)
}

/// Reads a labels file written by `mlnc label` (and filled in): `itemK CLASS`, optionally
/// followed by `// N points`; `//` lines are comments.
pub fn read_item_labels(path: &Path) -> Result<Vec<LabelledItem>, RealError> {
    let text = std::fs::read_to_string(path).map_err(|e| err(path, None, e.to_string()))?;
    let mut items = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let n = i + 1;
        let (body, comment) = match raw.find("//") {
            Some(c) => (&raw[..c], &raw[c + 2..]),
            None => (raw, ""),
        };
        let mut words = body.split_whitespace();
        let Some(item) = words.next() else { continue };
        let label: Vec<&str> = words.collect();
        let label = label.join(" ");
        let k = item
            .strip_prefix("item")
            .and_then(|d| d.parse::<usize>().ok())
            .filter(|&k| k > 0)
            .ok_or_else(|| {
                err(
                    path,
                    Some(n),
                    format!("`{item}` is no item (item1, item2, ...)"),
                )
            })?;
        if label.is_empty() || label == "?" {
            return Err(err(
                path,
                Some(n),
                format!("{item} has no class yet: write one after it (e.g. `{item} Box`)"),
            ));
        }
        let kind = parse_class(&label, path, n)?;
        if items.iter().any(|it: &LabelledItem| it.item == k - 1) {
            return Err(err(path, Some(n), format!("{item} is labelled twice")));
        }
        let points = comment
            .split_whitespace()
            .zip(comment.split_whitespace().skip(1))
            .find(|(_, w)| w.starts_with("point"))
            .and_then(|(v, _)| v.parse::<usize>().ok());
        items.push(LabelledItem {
            item: k - 1,
            object: TruthObject {
                id: k as u32,
                label,
                kind,
                note: String::new(),
            },
            points,
            line: n,
        });
    }
    if items.is_empty() {
        return Err(err(path, None, "labels no item"));
    }
    Ok(items)
}

/// One segment of a labels file to fill in ([`write_item_labels`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ItemToLabel {
    /// The segment's points (written so that the recorder can tell a changed segmentation).
    pub points: usize,
    /// A model's most probable class and its probability, as a hint for the labeller.
    pub guess: Option<(String, f64)>,
}

/// The labels file `mlnc label` writes for a capture: a comment header (how to fill it in),
/// then one line per segment, `item3 ?  // 4187 points; the table model says Cup 0.83`, whose
/// `?` the labeller replaces by a class. [`read_item_labels`] reads it back; `model` names
/// the model of the guesses.
pub fn write_item_labels(capture: &str, model: &str, items: &[ItemToLabel]) -> String {
    let classes: Vec<&str> = Kind::ALL
        .iter()
        .filter(|k| **k != Kind::Other)
        .map(|k| k.name())
        .collect();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "// mlnc label: the {} segment(s) of {capture}, as `mlnc perceive --model` sees them.",
        items.len()
    );
    let _ = writeln!(
        s,
        "// Replace each `?` by the class of the object the segment shows: {};",
        classes.join(" ")
    );
    let _ = writeln!(
        s,
        "// an object of no class as {} (all train as Other); Other for the table, a wall or noise.",
        NO_CLASS.join(", ")
    );
    let _ = writeln!(
        s,
        "// A segment left out (its line deleted) is Other. Keep the point counts: they tell the"
    );
    let _ = writeln!(
        s,
        "// recorder when mlnc's segmentation has changed since the file was written."
    );
    for (k, it) in items.iter().enumerate() {
        let guess = match &it.guess {
            Some((class, p)) => format!("; the {model} model says {class} {p:.2}"),
            None => String::new(),
        };
        let _ = writeln!(s, "{} ?  // {} points{guess}", item_name(k), it.points);
    }
    s
}

/// Every labelled capture of a folder, in name order: the scenes of its `labels.tsv` (per
/// pixel) and every capture with a `NAME.labels.txt` (per segment). PNG captures are
/// back-projected with `intrinsics`.
pub fn read_folder(dir: &Path, intrinsics: &Intrinsics) -> Result<Vec<LabelledCapture>, RealError> {
    let entries = std::fs::read_dir(dir).map_err(|e| err(dir, None, e.to_string()))?;
    let mut names: Vec<PathBuf> = Vec::new();
    for e in entries {
        let e = e.map_err(|e| err(dir, None, e.to_string()))?;
        names.push(e.path());
    }
    names.sort();
    let tsv = dir.join("labels.tsv");
    let mut captures = if tsv.is_file() {
        read_table(&tsv, dir, intrinsics)?
    } else {
        Vec::new()
    };
    for labels in names.iter().filter(|p| {
        p.file_name()
            .and_then(|n| n.to_str())
            .is_some_and(|n| n.ends_with(".labels.txt"))
    }) {
        let stem = labels
            .file_name()
            .and_then(|n| n.to_str())
            .and_then(|n| n.strip_suffix(".labels.txt"))
            .unwrap_or_default()
            .to_string();
        let capture = [
            format!("{stem}.pcd"),
            format!("{stem}.depth.png"),
            format!("{stem}.png"),
        ]
        .into_iter()
        .map(|f| dir.join(f))
        .find(|p| p.is_file())
        .ok_or_else(|| {
            err(
                labels,
                None,
                format!("no capture `{stem}.pcd` or `{stem}.depth.png` beside it"),
            )
        })?;
        let cloud = read_capture(&capture, intrinsics)?;
        let items = read_item_labels(labels)?;
        captures.push(LabelledCapture {
            name: stem,
            path: capture,
            cloud,
            truth: Truth::PerSegment {
                file: labels.clone(),
                items,
            },
        });
    }
    if captures.is_empty() {
        return Err(err(
            dir,
            None,
            "holds no labelled capture (a labels.tsv with NAME.depth.png and NAME.labels.png \
             or NAME.pcd, or NAME.labels.txt beside a capture: see `mlnc label`)",
        ));
    }
    captures.sort_by_key(|c| natural(&c.name));
    Ok(captures)
}

/// The captures a labels table (see [`read_folder`]; both of its headers) labels per pixel,
/// found in `captures` as `NAME.depth.png` with `NAME.labels.png`, or `NAME.pcd` with a
/// `label` field.
pub fn read_table(
    table: &Path,
    captures: &Path,
    intrinsics: &Intrinsics,
) -> Result<Vec<LabelledCapture>, RealError> {
    let mut out = Vec::new();
    for (scene, objects) in read_labels_tsv(table)? {
        out.push(per_pixel(captures, table, &scene, objects, intrinsics)?);
    }
    out.sort_by_key(|c| natural(&c.name));
    Ok(out)
}

/// A sort key that puts `learn2` before `learn10`.
fn natural(name: &str) -> (String, u64, String) {
    let digits = name
        .find(|c: char| c.is_ascii_digit())
        .unwrap_or(name.len());
    let rest = &name[digits..];
    let end = rest
        .find(|c: char| !c.is_ascii_digit())
        .unwrap_or(rest.len());
    (
        name[..digits].to_string(),
        rest[..end].parse().unwrap_or(0),
        rest[end..].to_string(),
    )
}

fn per_pixel(
    dir: &Path,
    tsv: &Path,
    scene: &str,
    objects: Vec<TruthObject>,
    intrinsics: &Intrinsics,
) -> Result<LabelledCapture, RealError> {
    let png = dir.join(format!("{scene}.depth.png"));
    let pcd = dir.join(format!("{scene}.pcd"));
    let (path, cloud, ids) = if png.is_file() {
        let cloud = read_capture(&png, intrinsics)?;
        let ids = read_label_png(
            &dir.join(format!("{scene}.labels.png")),
            cloud.width,
            cloud.height,
        )?;
        (png, cloud, ids)
    } else if pcd.is_file() {
        let cloud = read_capture(&pcd, intrinsics)?;
        let ids = cloud
            .labels
            .as_ref()
            .ok_or_else(|| err(&pcd, None, "has no `label` field to take the objects from"))?
            .iter()
            .map(|&l| vision::eval::gt_object(l).unwrap_or(0))
            .collect();
        (pcd, cloud, ids)
    } else {
        return Err(err(
            tsv,
            None,
            format!(
                "scene `{scene}`: neither {} nor {} exists",
                png.display(),
                pcd.display()
            ),
        ));
    };
    // Labels on points without depth carry nothing.
    let ids = ids
        .iter()
        .zip(&cloud.points)
        .map(|(&id, p)| if vision::cloud::is_finite(p) { id } else { 0 })
        .collect::<Vec<u32>>();
    if let Some(&unlabelled) = ids
        .iter()
        .find(|&&id| id != 0 && !objects.iter().any(|o| o.id == id))
    {
        return Err(err(
            tsv,
            None,
            format!(
                "scene `{scene}`: its labels image has object {unlabelled}, which the file does not label"
            ),
        ));
    }
    Ok(LabelledCapture {
        name: scene.to_string(),
        path,
        cloud,
        truth: Truth::PerPoint { ids, objects },
    })
}

/// How one labelled object was seen: the segment that covers it best.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectMatch {
    /// The object.
    pub object: TruthObject,
    /// Its points with depth.
    pub points: usize,
    /// The segment (0-based item) with the highest IoU with it, and that IoU; `None` when no
    /// segment touches it.
    pub best: Option<(usize, f64)>,
}

/// The truth of one segment of a real capture.
#[derive(Debug, Clone, PartialEq)]
pub struct RealSegmentTruth {
    /// The object it overlaps most, when that object holds more than half of its points (else
    /// it is background or several objects: `Other`), as for the simulated scenes.
    pub object: Option<u32>,
    /// The class it trains as.
    pub kind: Kind,
    /// The share of its points on that object.
    pub share: f64,
    /// Its points.
    pub points: usize,
}

/// A labelled capture, perceived: the evidence with the truth attached.
#[derive(Debug, Clone)]
pub struct RealRecording {
    /// The capture's name.
    pub name: String,
    /// What vision made of it.
    pub perception: Perception,
    /// The truth per segment, in item order.
    pub segments: Vec<RealSegmentTruth>,
    /// Per labelled object, the segment that covers it best (per-pixel labels; per-segment
    /// labels have one object per labelled item).
    pub objects: Vec<ObjectMatch>,
    /// The training scene: the evidence, `object(itemK, Class)` per item, and comments.
    pub db: String,
}

/// Perceives a labelled capture with the recorded scenes' settings ([`perception`]) and attaches
/// the truth; `context` is the `scene(..)` evidence (the real scenes so far are tabletops:
/// `Table`).
pub fn record_capture(
    capture: &LabelledCapture,
    context: &str,
) -> Result<RealRecording, RealError> {
    record_capture_with(capture, context, &perception())
}

/// [`record_capture`] with other perception settings.
pub fn record_capture_with(
    capture: &LabelledCapture,
    context: &str,
    params: &PerceiveParams,
) -> Result<RealRecording, RealError> {
    let p =
        perceive(&capture.cloud, params).map_err(|e| err(&capture.path, None, e.to_string()))?;
    let segs = &p.segmentation.segments;
    let (segments, objects) = match &capture.truth {
        Truth::PerPoint { ids, objects } => per_point_truth(ids, objects, segs),
        Truth::PerSegment { file, items } => {
            for it in items {
                let Some(s) = segs.get(it.item) else {
                    return Err(err(
                        file,
                        Some(it.line),
                        format!(
                            "labels {} but mlnc now finds {} segment(s) in {}: label the capture again (`mlnc label`)",
                            item_name(it.item),
                            segs.len(),
                            capture.path.display()
                        ),
                    ));
                };
                if let Some(n) = it.points.filter(|&n| n != s.points.len()) {
                    return Err(err(
                        file,
                        Some(it.line),
                        format!(
                            "{} had {n} points when it was labelled and has {} now: the segmentation changed, label the capture again (`mlnc label`)",
                            item_name(it.item),
                            s.points.len()
                        ),
                    ));
                }
            }
            let segments = segs
                .iter()
                .enumerate()
                .map(|(k, s)| {
                    let labelled = items.iter().find(|it| it.item == k);
                    RealSegmentTruth {
                        object: labelled.map(|it| it.object.id),
                        kind: labelled.map_or(Kind::Other, |it| it.object.kind),
                        share: if labelled.is_some() { 1.0 } else { 0.0 },
                        points: s.points.len(),
                    }
                })
                .collect();
            // A segment labelled as no object at all (the table, a wall) is no object to
            // score; an object of no class (a can) is one.
            let objects = items
                .iter()
                .filter(|it| !is_background(&it.object.label))
                .map(|it| ObjectMatch {
                    object: it.object.clone(),
                    points: segs[it.item].points.len(),
                    best: Some((it.item, 1.0)),
                })
                .collect();
            (segments, objects)
        }
    };
    let db = database(capture, &p, context, &segments, &objects);
    Ok(RealRecording {
        name: capture.name.clone(),
        perception: p,
        segments,
        objects,
        db,
    })
}

/// Per-point truth against a segmentation: each segment's truth (the object holding most of
/// its points when objects hold at least half of them, else background), and per object the
/// segment with the highest IoU (points in both over points in either; ties go to the first
/// segment). `ids` is the object id per point (0: none).
pub fn per_point_truth(
    ids: &[u32],
    objects: &[TruthObject],
    segs: &[vision::segment::Segment],
) -> (Vec<RealSegmentTruth>, Vec<ObjectMatch>) {
    let index = |id: u32| objects.iter().position(|o| o.id == id);
    let mut sizes = vec![0usize; objects.len()];
    for &id in ids {
        if let Some(o) = index(id) {
            sizes[o] += 1;
        }
    }
    // overlap[k][o]: points of segment k on object o.
    let overlap: Vec<Vec<usize>> = segs
        .iter()
        .map(|s| {
            let mut c = vec![0usize; objects.len()];
            for &i in &s.points {
                if let Some(o) = ids.get(i as usize).and_then(|&id| index(id)) {
                    c[o] += 1;
                }
            }
            c
        })
        .collect();
    let segments = segs
        .iter()
        .zip(&overlap)
        .map(|(s, c)| {
            let n = s.points.len();
            let on_objects: usize = c.iter().sum();
            let best = (0..c.len()).max_by_key(|&o| (c[o], std::cmp::Reverse(o)));
            match best {
                // The simulated recorder's rule (`record::match_truth`): the object holding
                // more than half of the segment's points, else `Other`.
                Some(o) if 2 * c[o] > n => RealSegmentTruth {
                    object: Some(objects[o].id),
                    kind: objects[o].kind,
                    share: c[o] as f64 / n.max(1) as f64,
                    points: n,
                },
                _ => RealSegmentTruth {
                    object: None,
                    kind: Kind::Other,
                    share: (n - on_objects) as f64 / n.max(1) as f64,
                    points: n,
                },
            }
        })
        .collect();
    let matches = objects
        .iter()
        .enumerate()
        .map(|(o, obj)| {
            let best = segs
                .iter()
                .enumerate()
                .filter(|(k, _)| overlap[*k][o] > 0)
                .map(|(k, s)| {
                    let inter = overlap[k][o];
                    (k, inter as f64 / (sizes[o] + s.points.len() - inter) as f64)
                })
                .fold(None, |acc: Option<(usize, f64)>, (k, iou)| match acc {
                    Some((_, b)) if b >= iou => acc,
                    _ => Some((k, iou)),
                });
            ObjectMatch {
                object: obj.clone(),
                points: sizes[o],
                best,
            }
        })
        .collect();
    (segments, matches)
}

fn database(
    capture: &LabelledCapture,
    p: &Perception,
    context: &str,
    segments: &[RealSegmentTruth],
    objects: &[ObjectMatch],
) -> String {
    let mut s = p
        .evidence(Some(context))
        .to_db(&format!("{}", capture.path.display()));
    let _ = writeln!(
        s,
        "// truth: the labelled object each segment overlaps most (Other: background or an object of no class)"
    );
    for (k, t) in segments.iter().enumerate() {
        let _ = writeln!(s, "object({}, {})", item_name(k), t.kind.name());
    }
    for (k, t) in segments.iter().enumerate() {
        let what = match t.object {
            Some(o) => format!("object {o}"),
            None => "background".into(),
        };
        let _ = writeln!(
            s,
            "// {}: {what}, {:.2} of {} points",
            item_name(k),
            t.share,
            t.points
        );
    }
    for m in objects {
        let seen = match m.best {
            Some((k, iou)) => format!("best {} at IoU {iou:.2}", item_name(k)),
            None => "missed".into(),
        };
        let note = if m.object.note.is_empty() {
            String::new()
        } else {
            format!(" ({})", m.object.note.replace('\n', " "))
        };
        let _ = writeln!(
            s,
            "// object {}: {}{note}, {} points: {seen}",
            m.object.id, m.object.label, m.points
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("models-real-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn a_written_labels_file_reads_back_once_filled_in() {
        let items = [
            ItemToLabel {
                points: 4187,
                guess: Some(("Cup".into(), 0.834)),
            },
            ItemToLabel {
                points: 60,
                guess: None,
            },
            ItemToLabel {
                points: 912,
                guess: Some(("Box".into(), 0.5)),
            },
        ];
        let text = write_item_labels("a/learn0.depth.png", "table", &items);
        assert!(
            text.contains("item1 ?  // 4187 points; the table model says Cup 0.83\n"),
            "{text}"
        );
        let dir = scratch("roundtrip");
        let f = dir.join("x.labels.txt");
        // As written, every item still lacks its class.
        std::fs::write(&f, &text).unwrap();
        let e = read_item_labels(&f).unwrap_err();
        assert_eq!(e.line, Some(6), "{e}");
        let filled = text
            .replacen("item1 ?", "item1 Cup", 1)
            .replacen("item2 ?", "item2 Tube", 1)
            .replacen("item3 ?", "item3 Box", 1);
        std::fs::write(&f, filled).unwrap();
        let back = read_item_labels(&f).unwrap();
        let got: Vec<(usize, Kind, &str, Option<usize>)> = back
            .iter()
            .map(|it| (it.item, it.object.kind, it.object.label.as_str(), it.points))
            .collect();
        assert_eq!(
            got,
            [
                (0, Kind::Cup, "Cup", Some(4187)),
                (1, Kind::Other, "Tube", Some(60)),
                (2, Kind::Box, "Box", Some(912)),
            ]
        );
        // Each item keeps its line, for the errors that find it out of date.
        let lines: Vec<usize> = back.iter().map(|it| it.line).collect();
        assert!(
            lines.windows(2).all(|w| w[0] < w[1]) && lines[0] == 6,
            "{lines:?}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}
