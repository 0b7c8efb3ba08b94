//! The recorder: a scene's cloud through `vision`, each segment matched to the object most of
//! its points came from, and the evidence database written with the truth attached.

use crate::objects::Kind;
use crate::render::{render, truth_object};
use crate::scene::{Context, Scene};
use std::fmt::Write;
use vision::{PerceiveParams, Perception, PointCloud, perceive};

/// The perception settings the corpus is recorded with, and that `mlnc perceive --model`
/// and the main job use, so that a learned model meets the evidence it was learned from.
///
/// Vision's defaults with a thinner support-plane band (5 mm instead of 1 cm), object
/// candidates from 7 mm above it (instead of 1.5 cm) and segments from 60 points (instead of
/// 200): with the defaults cutlery and pens never reach the evidence (they lie within the
/// plane's band), and the conventions that tell a fork from a knife (left or right of the
/// plate) could not be learned. The price on real captures is small spurious segments where
/// noisy surfaces meet the table, which the defaults suppress: candidates therefore keep 2 cm
/// inside the table's outline, where a wall or a cabinet side rising at its edge cannot reach.
pub fn perception() -> PerceiveParams {
    PerceiveParams::recording()
}

/// How the truth is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    /// `object(item1, Fork)`: one mutually exclusive block per item.
    Object,
    /// The design's by-predicate form: `isFork(item1)`.
    ByPredicate,
}

/// The truth of one segment.
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentTruth {
    /// The object most of its points belong to, if more than half do.
    pub object: Option<usize>,
    /// That object's kind, or `Other`.
    pub kind: Kind,
    /// The share of the segment's points on that object (on the largest one when `Other`).
    pub share: f64,
    /// Points in the segment.
    pub points: usize,
}

/// One recorded scene.
#[derive(Debug, Clone)]
pub struct Recording {
    /// The scene.
    pub scene: Scene,
    /// The rendered cloud, ground truth in its `label` field.
    pub cloud: PointCloud,
    /// What vision made of it (`Err` with vision's reason when it found no support plane).
    pub perception: Result<Perception, String>,
    /// The truth per segment, in item order.
    pub segments: Vec<SegmentTruth>,
    /// Points measured per object.
    pub visible: Vec<usize>,
    /// The evidence database text.
    pub db: String,
}

/// Matches segments (point index lists) to truth labels by point overlap.
pub fn match_truth(
    scene: &Scene,
    labels: &[u32],
    segments: &[vision::segment::Segment],
) -> Vec<SegmentTruth> {
    segments
        .iter()
        .map(|s| {
            let mut count = vec![0usize; scene.objects.len()];
            for &i in &s.points {
                if let Some(k) = truth_object(labels[i as usize]) {
                    count[k] += 1;
                }
            }
            let best = (0..count.len()).max_by_key(|&k| (count[k], std::cmp::Reverse(k)));
            let n = s.points.len().max(1);
            match best {
                Some(k) if 2 * count[k] > s.points.len() => SegmentTruth {
                    object: Some(k),
                    kind: scene.objects[k].kind,
                    share: count[k] as f64 / n as f64,
                    points: s.points.len(),
                },
                _ => SegmentTruth {
                    object: None,
                    kind: Kind::Other,
                    share: best.map_or(0.0, |k| count[k] as f64 / n as f64),
                    points: s.points.len(),
                },
            }
        })
        .collect()
}

/// Renders `scene` through its setting's sensor (noise from `seed`), runs vision with `params` (the corpus uses
/// vision's defaults, as `mlnc perceive` does) and writes the database; `name` goes into its
/// header.
pub fn record(
    scene: &Scene,
    seed: u64,
    name: &str,
    encoding: Encoding,
    params: &PerceiveParams,
) -> Recording {
    let cloud = render(scene, &scene.setting.sensor(), seed);
    let labels = cloud.labels.clone().unwrap_or_default();
    let mut visible = vec![0usize; scene.objects.len()];
    for &l in &labels {
        if let Some(k) = truth_object(l) {
            visible[k] += 1;
        }
    }
    let perception = perceive(&cloud, params).map_err(|e| e.to_string());
    let segments = match &perception {
        Ok(p) => match_truth(scene, &labels, &p.segmentation.segments),
        Err(_) => Vec::new(),
    };
    let db = database(scene, &perception, &segments, &visible, name, encoding);
    Recording {
        scene: scene.clone(),
        cloud,
        perception,
        segments,
        visible,
        db,
    }
}

fn database(
    scene: &Scene,
    perception: &Result<Perception, String>,
    segments: &[SegmentTruth],
    visible: &[usize],
    name: &str,
    encoding: Encoding,
) -> String {
    let mut s = match perception {
        Ok(p) => p.evidence(Some(scene.context.name())).to_db(name),
        Err(e) => format!(
            "// evidence from {name}: 0 items (vision: {e})\nscene({})\n",
            scene.context.name()
        ),
    };
    let _ = writeln!(
        s,
        "// truth: the object most points of each segment came from"
    );
    for (k, t) in segments.iter().enumerate() {
        let item = vision::evidence::item_name(k);
        let _ = match encoding {
            Encoding::Object => writeln!(s, "object({item}, {})", t.kind.name()),
            Encoding::ByPredicate => writeln!(s, "is{}({item})", t.kind.name()),
        };
    }
    let [distance, pitch] = scene.view;
    let _ = writeln!(
        s,
        "// camera {distance:.2} m from the scene centre, {pitch:.0} degrees down"
    );
    for (k, t) in segments.iter().enumerate() {
        let what = match t.object {
            Some(o) => format!("object {o}"),
            None => "no object".into(),
        };
        let _ = writeln!(
            s,
            "// item{}: {what}, {:.2} of {} points",
            k + 1,
            t.share,
            t.points
        );
    }
    for (o, obj) in scene.objects.iter().enumerate() {
        let items: Vec<String> = segments
            .iter()
            .enumerate()
            .filter(|(_, t)| t.object == Some(o))
            .map(|(k, _)| vision::evidence::item_name(k))
            .collect();
        let seen = if items.is_empty() {
            "missed".to_string()
        } else {
            items.join(" ")
        };
        // Range from the camera to the footprint's centre at half height (vision segments
        // nothing beyond 1.5 m).
        let (c, _, _) = obj.footprint();
        let mid = vision::geom::V3::new(c[0], c[1], obj.pos.z + 0.5 * obj.shape.top());
        let _ = writeln!(
            s,
            "// object {o}: {} at ({:.2}, {:.2}), {:.2} m from the camera, {} points measured: {seen}",
            obj.name(),
            obj.pos.x,
            obj.pos.y,
            (mid - scene.camera.position).norm(),
            visible[o]
        );
    }
    s
}

/// The declarations of the recorded databases: the predicates vision writes, the context and
/// the truth in `encoding`.
pub fn declarations(encoding: Encoding) -> String {
    let mut s = String::from(
        "// Declarations of the recorded scenes (models/data/scenes/*.db), written by\n\
         // `cargo run --release -p models --example record`: what vision emits, the context,\n\
         // and the truth.\n",
    );
    let kinds: Vec<&str> = Kind::ALL.iter().map(|k| k.name()).collect();
    let contexts: Vec<&str> = Context::ALL.iter().map(|c| c.name()).collect();
    if encoding == Encoding::Object {
        let _ = writeln!(s, "kind = {{{}}}", kinds.join(", "));
    }
    let _ = writeln!(s, "context = {{{}}}", contexts.join(", "));
    s.push_str(
        "\n// shape predicates (vision::shapes)\nhasCylinder(item)\nhasCircle(item)\nhasSphere(item)\nhasPlane(item)\nhasRightAngle(item)\nisOpen(item)\n\
         \n// size predicates (vision::size): 3 times longer than wide, 10 cm wide, 8 cm tall, a\n\
         // fitted circle of 9 cm radius, 12 cm tall, under 3.8 cm thick, a fitted circle under\n\
         // 6 cm radius\n\
         isLong(item)\nisLarge(item)\nisTall(item)\nisWide(item)\nisVeryTall(item)\nisThin(item)\nisNarrow(item)\n\
         \n// spatial relations (vision::relations)\nisLeftTo(item, item)\nisRightTo(item, item)\nisAbove(item, item)\n\
         \n// touching segments, both ways (vision::parts)\nsamePart(item, item)\n\
         \n// the context (`perceive --scene`)\nscene(context)\n\n// the truth\n",
    );
    match encoding {
        Encoding::Object => s.push_str("object(item, kind!)\n"),
        Encoding::ByPredicate => {
            for k in kinds {
                let _ = writeln!(s, "is{k}(item)");
            }
        }
    }
    s
}
