//! The whole perception pipeline: cloud -> support plane -> segments -> shapes, sizes ->
//! relations, touching segments -> evidence, picture and labelled cloud.

use crate::cloud::{PointCloud, is_finite};
use crate::depth::Intrinsics;
use crate::evidence::{Evidence, item_name};
use crate::grid::{EMPTY, Grid};
use crate::parts::{PartParams, touching};
use crate::relations::{RelationParams, Relations, relations};
use crate::render::{Arrow, Canvas, Overlay, SegmentMark, draw_scene};
use crate::segment::{SegmentError, SegmentParams, Segmentation, segment};
use crate::shapes::{ShapeParams, Shapes, fit_shapes};
use crate::size::{Size, SizeParams, measure};
use rayon::prelude::*;
use std::time::Instant;

/// Settings of every stage.
#[derive(Debug, Clone, Default)]
pub struct PerceiveParams {
    /// Camera used to project unorganised clouds onto an image grid.
    pub intrinsics: Intrinsics,
    /// Plane and object segmentation.
    pub segment: SegmentParams,
    /// Shape predicates.
    pub shapes: ShapeParams,
    /// Spatial relations.
    pub relations: RelationParams,
    /// Size predicates.
    pub size: SizeParams,
    /// Touching segments (`samePart`).
    pub parts: PartParams,
}

impl PerceiveParams {
    /// The settings the models' scenes are recorded with (`models::record::perception()`,
    /// what `mlnc perceive --model` uses): the defaults with a thinner support-plane band
    /// (5 mm), candidates from 7 mm above it and segments from 60 points, so that cutlery and
    /// pens reach the evidence, and candidates 2 cm inside the table's outline, where a wall
    /// rising at its edge cannot reach.
    pub fn recording() -> Self {
        let mut p = PerceiveParams::default();
        p.segment.plane.threshold = 0.005;
        p.segment.min_height = 0.007;
        p.segment.min_segment = 60;
        p.segment.edge_margin = 0.02;
        p
    }
}

/// Seconds per stage.
#[derive(Debug, Clone, Copy, Default)]
pub struct Timings {
    /// Grid projection (unorganised clouds).
    pub grid: f64,
    /// Support plane RANSAC.
    pub plane: f64,
    /// Object segmentation (normals, growing, merging, labels).
    pub segments: f64,
    /// Shape fits and size measures.
    pub shapes: f64,
    /// Sequence listing, relations and touching segments.
    pub relations: f64,
}

impl Timings {
    /// Sum of the stages.
    pub fn total(&self) -> f64 {
        self.grid + self.plane + self.segments + self.shapes + self.relations
    }
}

/// Everything perceived in one capture.
#[derive(Debug, Clone)]
pub struct Perception {
    /// Plane, segments and labels.
    pub segmentation: Segmentation,
    /// Shapes per segment (item order).
    pub shapes: Vec<Shapes>,
    /// Sizes per segment (item order).
    pub sizes: Vec<Size>,
    /// Touching segments `(a, b)`, `a < b` (0-based, item order): `samePart`.
    pub same_part: Vec<(usize, usize)>,
    /// Relations between segments; `None` with a reason when there is no image grid.
    pub relations: Result<Relations, String>,
    /// Stage timings.
    pub timings: Timings,
    /// The thresholds the shape predicates were decided with (the picture's key shows them).
    pub shape_params: ShapeParams,
    /// The thresholds the size predicates were decided with.
    pub size_params: SizeParams,
}

/// Runs the pipeline on a cloud.
pub fn perceive(cloud: &PointCloud, params: &PerceiveParams) -> Result<Perception, SegmentError> {
    let t0 = Instant::now();
    let grid = Grid::of_cloud(cloud, &params.intrinsics);
    let tg = t0.elapsed().as_secs_f64();
    let seg = segment(cloud, grid, &params.segment)?;
    let t1 = Instant::now();
    let support = seg.plane.plane;
    let shapes: Vec<Shapes> = seg
        .segments
        .par_iter()
        .map(|s| {
            fit_shapes(
                &cloud.points,
                seg.point_normals.as_deref(),
                &s.points,
                &support,
                &params.shapes,
            )
        })
        .collect();
    let sizes: Vec<Size> = seg
        .segments
        .iter()
        .zip(&shapes)
        .map(|(s, fit)| {
            let (u, v) = (&seg.plane.u, &seg.plane.v);
            let r = fit.circle_radius();
            measure(&cloud.points, &s.points, &support, u, v, r, &params.size)
        })
        .collect();
    let t2 = Instant::now();
    let rel = match (&seg.grid, &seg.label_image) {
        (Some(g), Some(img)) => {
            let lab: Vec<u32> = img.iter().map(|&l| l.saturating_sub(1)).collect();
            let has: Vec<bool> = shapes.iter().map(|s| s.any()).collect();
            Ok(relations(&lab, g.width, g.height, &has, &params.relations))
        }
        _ => Err("the cloud has no image grid (unorganised and not in a camera frame)".into()),
    };
    let parts: Vec<&[u32]> = seg.segments.iter().map(|s| s.points.as_slice()).collect();
    let same_part = touching(&cloud.points, &parts, &params.parts);
    let t3 = Instant::now();
    let timings = Timings {
        grid: tg,
        plane: seg.timings[0],
        segments: seg.timings[1],
        shapes: (t2 - t1).as_secs_f64(),
        relations: (t3 - t2).as_secs_f64(),
    };
    Ok(Perception {
        segmentation: seg,
        shapes,
        sizes,
        same_part,
        relations: rel,
        timings,
        shape_params: params.shapes.clone(),
        size_params: params.size.clone(),
    })
}

impl Perception {
    /// The evidence database contents.
    pub fn evidence(&self, scene: Option<&str>) -> Evidence {
        let rel = self.relations.as_ref().ok();
        Evidence {
            items: self.shapes.len(),
            shapes: self.shapes.iter().map(|s| s.predicates.clone()).collect(),
            sizes: self.sizes.iter().map(|s| s.predicates.clone()).collect(),
            same_part: self.same_part.clone(),
            left_of: rel.map_or(Vec::new(), |r| {
                r.left_of.iter().map(|x| (x.0, x.1)).collect()
            }),
            above: rel.map_or(Vec::new(), |r| r.above.iter().map(|x| (x.0, x.1)).collect()),
            scene: scene.map(str::to_string),
        }
    }

    /// The input cloud with a `label` field: 0 none, 1 support plane, 2.. segments in item
    /// order (same points, same order).
    pub fn labelled_cloud(&self, cloud: &PointCloud) -> PointCloud {
        let mut c = cloud.clone();
        c.labels = Some(self.segmentation.point_labels.clone());
        c
    }

    /// The picture: the capture from the camera (or, without a grid, a top view along z),
    /// plane shaded, segments tinted and named, relations as arrows.
    pub fn render(&self, cloud: &PointCloud) -> Canvas {
        self.render_with(cloud, |_| {})
    }

    /// [`Perception::render`], with `edit` changing the overlay before it is drawn (a
    /// classifier captions each segment with its class: `overlay.marks[k]` is item `k + 1`'s
    /// mark when every segment is visible, else look it up by `label == k + 2`).
    pub fn render_with(&self, cloud: &PointCloud, edit: impl FnOnce(&mut Overlay)) -> Canvas {
        let seg = &self.segmentation;
        let (w, h, index, labels) = match (&seg.grid, &seg.label_image) {
            (Some(g), Some(img)) => (g.width, g.height, g.index.clone(), img.clone()),
            _ => {
                let (w, h, index) = ortho_index(cloud, 640, 480);
                let labels = index
                    .iter()
                    .map(|&i| {
                        if i == EMPTY {
                            0
                        } else {
                            seg.point_labels[i as usize]
                        }
                    })
                    .collect();
                (w, h, index, labels)
            }
        };
        let zs: Vec<f32> = index
            .iter()
            .filter(|&&i| i != EMPTY)
            .map(|&i| cloud.points[i as usize][2])
            .collect();
        let (zmin, zmax) = zs
            .iter()
            .fold((f32::MAX, f32::MIN), |(a, b), &z| (a.min(z), b.max(z)));
        let base: Vec<Option<[u8; 3]>> = index
            .iter()
            .map(|&i| {
                if i == EMPTY {
                    return None;
                }
                Some(match &cloud.colors {
                    Some(c) => c[i as usize],
                    None => {
                        // No colour: grey by depth, near is bright.
                        let z = cloud.points[i as usize][2];
                        let t = if zmax > zmin {
                            (z - zmin) / (zmax - zmin)
                        } else {
                            0.5
                        };
                        let g = (220.0 - 150.0 * t) as u8;
                        [g, g, g]
                    }
                })
            })
            .collect();
        let mut centers = vec![[0.0f64; 3]; self.shapes.len()];
        for (px, &l) in labels.iter().enumerate() {
            if l >= 2 {
                let c = &mut centers[l as usize - 2];
                c[0] += (px % w) as f64;
                c[1] += (px / w) as f64;
                c[2] += 1.0;
            }
        }
        let marks: Vec<SegmentMark> = centers
            .iter()
            .enumerate()
            .filter(|(_, c)| c[2] > 0.0)
            .map(|(k, c)| {
                let mut text = item_name(k);
                for p in &self.shapes[k].predicates {
                    text.push(' ');
                    text.push_str(match *p {
                        "hasCylinder" => "cyl",
                        "hasCircle" => "circ",
                        "hasSphere" => "sph",
                        _ => "pln",
                    });
                }
                SegmentMark {
                    label: k as u32 + 2,
                    text,
                    center: [c[0] / c[2], c[1] / c[2]],
                    caption: None,
                }
            })
            .collect();
        let mut overlay = Overlay {
            marks,
            shape_rules: self
                .shape_params
                .rules()
                .into_iter()
                .map(|(a, p, c)| (a.to_string(), p.to_string(), c))
                .collect(),
            share_meaning: self.shape_params.share_meaning(),
            ..Overlay::default()
        };
        match &self.relations {
            Ok(r) => {
                for (list, name, above) in
                    [(&r.left_of, "isleftto", false), (&r.above, "isabove", true)]
                {
                    for &(a, b, _) in list {
                        overlay.arrows.push(Arrow {
                            from: a as u32 + 2,
                            to: b as u32 + 2,
                            above,
                        });
                        overlay.relations.push((a + 1, name, b + 1));
                    }
                }
            }
            Err(_) => overlay.notes.push("no relations: no image grid".into()),
        }
        edit(&mut overlay);
        draw_scene(w, h, &base, &labels, &overlay)
    }
}

/// A top view (x right, y down) of a cloud without a grid: nearest point per pixel.
fn ortho_index(cloud: &PointCloud, w: usize, h: usize) -> (usize, usize, Vec<u32>) {
    let mut lo = [f32::MAX; 2];
    let mut hi = [f32::MIN; 2];
    for p in cloud.points.iter().filter(|p| is_finite(p)) {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let mut index = vec![EMPTY; w * h];
    if lo[0] > hi[0] {
        return (w, h, index);
    }
    let scale = ((w - 20) as f32 / (hi[0] - lo[0]).max(1e-6))
        .min((h - 20) as f32 / (hi[1] - lo[1]).max(1e-6));
    for (i, p) in cloud.points.iter().enumerate() {
        if !is_finite(p) {
            continue;
        }
        let x = (10.0 + (p[0] - lo[0]) * scale) as usize;
        let y = (10.0 + (p[1] - lo[1]) * scale) as usize;
        if x < w && y < h {
            let px = y * w + x;
            let cur = index[px];
            if cur == EMPTY || cloud.points[cur as usize][2] > p[2] {
                index[px] = i as u32;
            }
        }
    }
    (w, h, index)
}
