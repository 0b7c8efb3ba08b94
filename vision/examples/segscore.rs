//! Development aid: segmentation quality on the real captures with ground truth.
//!
//! Perceives every scene of `mosd-learn` (depth, colour and label PNGs) and the four mOSD test
//! PCDs with the settings of `mlnc perceive --model table` (vision's defaults with a 5 mm
//! support-plane band, candidates from 7 mm above the plane, segments from 60 points, 2 cm
//! edge margin: `models::record::perception()`, restated here because vision depends on no
//! MLN crate), and prints per scene and in total: objects, objects matched by one segment at
//! IoU >= 0.5, and the mean best IoU, with the stacked scenes (learn17..26, osd_test43,
//! osd_test55) apart. Then the segment counts of the captures without ground truth (the PCL
//! mug and the RoboSherlock breakfast counter).
//!
//! `cargo run --release -p vision --example segscore [-- FILTER...]`; `VERBOSE=1` prints each
//! object's best IoU; `OUT=DIR` writes each scene's picture to `DIR/NAME.png`; `DATA=DIR` is
//! the shared data folder (default `../../shared/data` from the crate).
use std::path::{Path, PathBuf};
use vision::PointCloud;
use vision::depth::{Intrinsics, depth_to_cloud, read_png};
use vision::eval::score;
use vision::pipeline::{PerceiveParams, perceive};

/// `models::record::perception()`.
fn model_params() -> PerceiveParams {
    PerceiveParams::recording()
}

/// A PNG triple as an organised cloud with mOSD labels (object id x 10).
fn read_triple(dir: &Path, name: &str, intr: &Intrinsics) -> PointCloud {
    let depth = read_png(dir.join(format!("{name}.depth.png"))).unwrap();
    let rgb = read_png(dir.join(format!("{name}.rgb.png"))).unwrap();
    let mut c = depth_to_cloud(&depth, Some(&rgb), intr, 1000.0).unwrap();
    if let Ok(lab) = read_png(dir.join(format!("{name}.labels.png"))) {
        c.labels = Some(lab.data.iter().map(|&k| k as u32 * 10).collect());
    }
    c
}

/// Point counts of the segments, in item order.
fn segment_sizes(p: &vision::Perception) -> Vec<usize> {
    p.segmentation
        .segments
        .iter()
        .map(|s| s.points.len())
        .collect()
}

/// The ground truth as a picture: colour where there is depth, objects tinted and numbered.
fn gt_picture(cloud: &PointCloud, g: &vision::grid::Grid, gt: &[u32]) -> vision::render::Canvas {
    let mut c = vision::render::Canvas::new(g.width, g.height, [0, 0, 0]);
    let mut centres: std::collections::BTreeMap<u32, [f64; 3]> = Default::default();
    for (px, &i) in g.index.iter().enumerate() {
        if i == vision::grid::EMPTY {
            continue;
        }
        let col = cloud.colors.as_ref().map_or([128; 3], |cs| cs[i as usize]);
        c.blend(px, col, 1.0);
        if let Some(o) = vision::eval::gt_object(gt[i as usize]) {
            c.blend(px, vision::render::segment_color(o as usize), 0.6);
            let e = centres.entry(o).or_default();
            e[0] += (px % g.width) as f64;
            e[1] += (px / g.width) as f64;
            e[2] += 1.0;
        }
    }
    for (o, e) in centres {
        let (x, y) = (e[0] / e[2], e[1] / e[2]);
        c.label(x as isize, y as isize, &o.to_string(), 2, [255, 255, 255]);
    }
    c
}

/// Per segment (label >= 2): its points and how they split over the ground-truth objects.
fn composition(gt: &[u32], ours: &[u32]) {
    let mut m: std::collections::BTreeMap<u32, std::collections::BTreeMap<u32, usize>> =
        Default::default();
    for (&g, &o) in gt.iter().zip(ours) {
        if o >= 2 {
            let g = vision::eval::gt_object(g).unwrap_or(0);
            *m.entry(o).or_default().entry(g).or_default() += 1;
        }
    }
    for (o, parts) in m {
        let n: usize = parts.values().sum();
        let p: Vec<String> = parts.iter().map(|(g, k)| format!("{g}:{k}")).collect();
        println!("    item{} {n} pts  gt {}", o - 1, p.join(" "));
    }
    // And per object: where its points went (0 none, 1 plane, itemK).
    let mut m: std::collections::BTreeMap<u32, std::collections::BTreeMap<u32, usize>> =
        Default::default();
    for (&g, &o) in gt.iter().zip(ours) {
        if let Some(g) = vision::eval::gt_object(g) {
            *m.entry(g).or_default().entry(o).or_default() += 1;
        }
    }
    for (g, parts) in m {
        let p: Vec<String> = parts.iter().map(|(o, k)| format!("{o}:{k}")).collect();
        println!("    object {g}  labels {}", p.join(" "));
    }
}

#[derive(Default, Clone, Copy)]
struct Tally {
    scenes: usize,
    objects: usize,
    matched: usize,
    iou_sum: f64,
}

impl Tally {
    fn line(&self, what: &str) -> String {
        format!(
            "{what:24} scenes {:2}  objects {:3}  matched {:3} ({:5.1}%)  mean best IoU {:.3}",
            self.scenes,
            self.objects,
            self.matched,
            100.0 * self.matched as f64 / self.objects.max(1) as f64,
            self.iou_sum / self.objects.max(1) as f64
        )
    }
}

fn main() {
    let data = std::env::var("DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|_| {
            PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/data"))
        });
    let filters: Vec<String> = std::env::args().skip(1).collect();
    let keep = |n: &str| filters.is_empty() || filters.iter().any(|f| n == f);
    let verbose = std::env::var("VERBOSE").is_ok();
    let out = std::env::var("OUT").ok().map(PathBuf::from);
    let mut params = model_params();
    if std::env::var("NOMERGE").is_ok() {
        // The smooth patches before the convexity merging (to see why a segment merged).
        params.segment.convex_share = 2.0;
        params.segment.satellite_max = 0;
    }
    let learn = data.join("real/mosd-learn");
    let pcds = data.join("pointclouds");
    let mut scenes: Vec<(String, bool)> = (0..33)
        .map(|k| (format!("learn{k}"), (17..=26).contains(&k)))
        .collect();
    for (n, stacked) in [
        ("osd_test0", false),
        ("osd_test36", false),
        ("osd_test43", true),
        ("osd_test55", true),
    ] {
        scenes.push((n.to_string(), stacked));
    }
    let (mut all, mut stacks, mut others) = (Tally::default(), Tally::default(), Tally::default());
    let kinect = Intrinsics::default();
    let run = |name: &str, cloud: &PointCloud, params: &PerceiveParams| {
        let p = perceive(cloud, params);
        if let (Some(dir), Ok(p)) = (&out, &p) {
            std::fs::create_dir_all(dir).unwrap();
            p.render(cloud)
                .save_png(dir.join(format!("{name}.png")))
                .unwrap();
        }
        p
    };
    for (name, stacked) in scenes {
        if !keep(&name) {
            continue;
        }
        let cloud = if name.starts_with("learn") {
            read_triple(&learn, &name, &kinect)
        } else {
            vision::read_pcd(pcds.join(format!("{name}.pcd"))).unwrap()
        };
        let gt = cloud.labels.clone().expect("ground truth labels");
        let Ok(p) = run(&name, &cloud, &params) else {
            println!("{name:12} no support plane");
            continue;
        };
        let labels = &p.segmentation.point_labels;
        let s = score(&gt, labels);
        if let (Some(dir), Some(g)) = (&out, &p.segmentation.grid) {
            gt_picture(&cloud, g, &gt)
                .save_png(dir.join(format!("{name}.gt.png")))
                .unwrap();
        }
        let iou: f64 = s.best_iou.iter().map(|x| x.1).sum();
        println!(
            "{name:12} {} objects {:2} matched {:2} mean best IoU {:.3} segments {:2}{}",
            if stacked { "S" } else { " " },
            s.objects,
            s.matched,
            iou / s.objects.max(1) as f64,
            p.segmentation.segments.len(),
            if verbose {
                let b: Vec<String> = s
                    .best_iou
                    .iter()
                    .map(|(o, x)| format!("{o}:{x:.2}"))
                    .collect();
                format!("  [{}]", b.join(" "))
            } else {
                String::new()
            }
        );
        if verbose {
            composition(&gt, labels);
        }
        for t in [&mut all, if stacked { &mut stacks } else { &mut others }] {
            t.scenes += 1;
            t.objects += s.objects;
            t.matched += s.matched;
            t.iou_sum += iou;
        }
    }
    println!("{}", all.line("all"));
    println!("{}", stacks.line("stacked"));
    println!("{}", others.line("others"));
    // Captures without ground truth: segment counts only.
    let mug = "table_scene_mug_stereo_textured";
    if keep(mug) || filters.is_empty() {
        let c = vision::read_pcd(pcds.join(format!("{mug}.pcd"))).unwrap();
        let p = run(mug, &c, &params);
        let sizes = p.as_ref().map_or(Vec::new(), segment_sizes);
        println!("{mug:32} segments {} {:?}", sizes.len(), sizes);
    }
    let rs = "robosherlock_1522249987296654516";
    if keep("robosherlock") || filters.is_empty() {
        let intr = Intrinsics {
            cx: 319.75,
            cy: 239.75,
            ..Intrinsics::default()
        };
        let depth = read_png(pcds.join("robosherlock_depth_1522249987296654516.png")).unwrap();
        let rgb = read_png(pcds.join("robosherlock_rgb_1522249987296654516.png")).unwrap();
        let c = depth_to_cloud(&depth, Some(&rgb), &intr, 1000.0).unwrap();
        let mut pr = params.clone();
        pr.intrinsics = intr;
        let p = run(rs, &c, &pr);
        let sizes = p.as_ref().map_or(Vec::new(), segment_sizes);
        println!("{rs:32} segments {} {:?}", sizes.len(), sizes);
    }
}
