//! Support-plane and object segmentation.
//!
//! 1. [`find_support_plane`]: RANSAC the largest planes and take the first whose normal points
//!    up (towards `-y`, camera up) or, failing that, the largest; normal turned to face the
//!    sensor.
//! 2. Object candidates: points above the plane (between `min_height` and `max_height`) whose
//!    projection onto it falls inside the convex hull of its inliers.
//! 3. Objects: [`Method::RegionGrowing`] (default) grows smooth surface patches on the image grid
//!    (normal angle, seeds continue only where curvature is low, as PCL's region growing) and
//!    then merges patches whose connection is convex or flat (LCCP's criterion), so touching
//!    objects stay apart along concave seams; [`Method::Euclidean`] is PCL's Euclidean
//!    clustering (kd-tree radius search), the baseline and the fallback for clouds without a
//!    grid.

use crate::cloud::PointCloud;
use crate::geom::{V3, convex_hull, in_convex, in_convex_by, plane_frame, v3};
use crate::grid::{EMPTY, Grid};
use crate::normals::{NormalCurv, build_tree, grid_normals, has_normal};
use crate::ransac::{Plane, RansacParams, fit_plane};
use rayon::prelude::*;
use std::collections::HashMap;

/// Which object segmentation to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Smooth-patch region growing plus convexity merging (needs a grid; else Euclidean).
    RegionGrowing,
    /// PCL's Euclidean cluster extraction.
    Euclidean,
}

/// Segmentation settings (distances in metres).
#[derive(Debug, Clone)]
pub struct SegmentParams {
    /// RANSAC settings of the support plane (threshold = inlier distance).
    pub plane: RansacParams,
    /// Planes tried when looking for one that faces up.
    pub max_planes: usize,
    /// Minimum share of valid points a support plane must hold.
    pub min_plane_share: f64,
    /// Objects start this far above the plane.
    pub min_height: f64,
    /// And end this far above it.
    pub max_height: f64,
    /// Segments rising higher than this above the plane are walls, not objects.
    pub max_object_height: f64,
    /// Object candidates project at least this far inside the support plane's outline: a
    /// wall or cabinet side rising at the table's edge projects onto the edge itself, and the
    /// depth noise where it meets the table leaves small spurious segments there.
    pub edge_margin: f64,
    /// Objects farther from the sensor than this are not segmented: Kinect-class depth error
    /// grows with the square of the range (about 1.5 cm at 1.5 m), too coarse for the
    /// centimetre thresholds here.
    pub max_range: f64,
    /// The segmentation method.
    pub method: Method,
    /// Euclidean clustering tolerance.
    pub cluster_tolerance: f32,
    /// Segments with fewer points are dropped.
    pub min_segment: usize,
    /// Normal window radius in pixels.
    pub normal_radius: usize,
    /// Neighbouring pixels are connected when their distance is below this times depth.
    pub connect_jump: f32,
    /// Region growing: maximum angle between neighbouring normals (degrees).
    pub smooth_angle: f64,
    /// Region growing: points above this curvature join a region but do not grow it.
    pub curvature: f32,
    /// Patches smaller than this are absorbed by their largest neighbour.
    pub min_patch: usize,
    /// Convexity merging: patches whose normals differ by less than this are "flat" (degrees).
    pub flat_angle: f64,
    /// Convexity merging: tolerance of the convexity test (degrees).
    pub convex_tolerance: f64,
    /// Convexity merging: a connection needs at least this many neighbouring pixel pairs.
    pub min_boundary: usize,
    /// Convexity merging: tile size in pixels.
    pub tile: usize,
    /// Convexity merging: parallel tiles offset along their normal by more than this angle
    /// are a step, not one surface (degrees).
    pub step_angle: f64,
    /// Convexity merging: share of a seam's pixel pairs that must be convex.
    pub convex_share: f64,
    /// Groups under this many pixels that touch a group `1 / satellite_ratio` times their size
    /// join it (caps, handles, lids).
    pub satellite_max: usize,
    /// See `satellite_max`.
    pub satellite_ratio: f64,
    /// Stacks: a support face is a patch whose normal is within this angle of the support
    /// plane's (degrees). 15: the window normals of a box or book lying flat agree with the
    /// table's within a few degrees; a box lying on a slightly crooked one tilts a few more.
    pub stack_face_angle: f64,
    /// Stacks: a support face lies at least this high above the support plane (metres). 1.5
    /// cm: the thinnest books and lying boxes are 2 cm or more, while the inner bottom of a
    /// bowl, cup or tub, and a tub's flange, lie within about 1 cm of the table.
    pub stack_min_height: f64,
    /// Stacks: a support face covers at least this much of the plane (square metres, counted
    /// in 5 mm cells of its projection). 20 cm²: the strip of a lower book or box left visible
    /// around the one on it is a few cm wide and 10 cm or more long; a rim or a lid's edge
    /// covers less. `f64::INFINITY` turns the split off.
    pub stack_min_face: f64,
    /// Stacks: the height band of a support face (metres): what rises from it starts within
    /// this of its median height and has its own median more than this above it. 1 cm: Kinect
    /// depth noise at 1 m is a few millimetres, and a face tilted by a few degrees over 10 cm
    /// spans about as much.
    pub stack_tolerance: f64,
    /// Stacks: when more than this share of a face projects inside the footprint of what rises
    /// from it, that part encloses the face (the walls of a bowl, cup or tub around its bottom)
    /// and is not split off. 0.5: a box or book standing or lying on another leaves the
    /// visible part of the lower one's top outside its own footprint (about 0 here), while
    /// walls surround the bottom they rise from (about 1).
    pub stack_enclosed: f64,
}

impl Default for SegmentParams {
    fn default() -> Self {
        SegmentParams {
            plane: RansacParams {
                threshold: 0.01,
                max_iterations: 1000,
                min_iterations: 200,
                confidence: 0.9999,
                seed: 0x7ab1e,
                refits: 4,
            },
            max_planes: 3,
            min_plane_share: 0.1,
            min_height: 0.015,
            max_height: 1.0,
            max_object_height: 0.45,
            edge_margin: 0.0,
            max_range: 1.5,
            method: Method::RegionGrowing,
            cluster_tolerance: 0.02,
            min_segment: 200,
            normal_radius: 4,
            connect_jump: 0.02,
            smooth_angle: 10.0,
            curvature: 0.03,
            min_patch: 40,
            flat_angle: 10.0,
            convex_tolerance: 10.0,
            min_boundary: 8,
            tile: 8,
            step_angle: 20.0,
            convex_share: 0.5,
            satellite_max: 1500,
            satellite_ratio: 0.2,
            stack_face_angle: 15.0,
            stack_min_height: 0.015,
            stack_min_face: 0.002,
            stack_tolerance: 0.01,
            stack_enclosed: 0.5,
        }
    }
}

/// Why no segmentation could be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SegmentError {
    /// The cloud has no point.
    #[error("the cloud is empty")]
    Empty,
    /// Every point has a NaN or infinite coordinate.
    #[error("all {0} points are NaN or infinite")]
    AllInvalid(usize),
    /// No plane holds enough points to be a support.
    #[error(
        "no supporting plane: the largest plane holds {inliers} of {valid} valid points (needs {needed})"
    )]
    NoPlane {
        /// Inliers of the best plane.
        inliers: usize,
        /// Valid points.
        valid: usize,
        /// Inliers required.
        needed: usize,
    },
}

/// The support plane.
#[derive(Debug, Clone)]
pub struct SupportPlane {
    /// Plane with its normal towards the sensor.
    pub plane: Plane,
    /// Inlier point indices.
    pub inliers: Vec<u32>,
    /// Convex hull of the inliers in the plane frame (`u`, `v`).
    pub hull: Vec<[f64; 2]>,
    /// In-plane axis u.
    pub u: V3,
    /// In-plane axis v.
    pub v: V3,
    /// RANSAC hypotheses tried (all planes).
    pub iterations: usize,
}

impl SupportPlane {
    /// Whether point `p` projects inside the plane's hull.
    pub fn over(&self, p: &V3) -> bool {
        in_convex(&self.hull, [p.dot(&self.u), p.dot(&self.v)])
    }

    /// Whether point `p` projects inside the plane's hull by at least `margin`.
    pub fn over_by(&self, p: &V3, margin: f64) -> bool {
        in_convex_by(&self.hull, [p.dot(&self.u), p.dot(&self.v)], margin)
    }
}

/// One object segment.
#[derive(Debug, Clone)]
pub struct Segment {
    /// Point indices.
    pub points: Vec<u32>,
    /// Centroid.
    pub centroid: V3,
    /// Pixel position of the centroid on the grid (if any): column, row.
    pub pixel: Option<[f64; 2]>,
}

/// The result of segmentation.
#[derive(Debug, Clone)]
pub struct Segmentation {
    /// The support plane.
    pub plane: SupportPlane,
    /// Segments in item order (left to right on the image, then top to bottom).
    pub segments: Vec<Segment>,
    /// Per point: 0 = no segment, 1 = support plane, 2.. = segments in item order.
    pub point_labels: Vec<u32>,
    /// The grid, if the cloud has or projects to one.
    pub grid: Option<Grid>,
    /// Per grid pixel label (same convention), if there is a grid.
    pub label_image: Option<Vec<u32>>,
    /// Object candidate points (above the plane, within its hull).
    pub candidates: usize,
    /// Normals of the candidate points estimated during segmentation (NaN elsewhere), if any.
    pub point_normals: Option<Vec<[f32; 3]>>,
    /// Seconds spent: plane, objects.
    pub timings: [f64; 2],
}

/// Indices of the points with finite coordinates.
pub fn valid_indices(cloud: &PointCloud) -> Vec<u32> {
    (0..cloud.len() as u32)
        .filter(|&i| cloud.is_valid(i as usize))
        .collect()
}

/// Finds the support plane among the valid points `valid`.
pub fn find_support_plane(
    cloud: &PointCloud,
    valid: &[u32],
    params: &SegmentParams,
) -> Result<SupportPlane, SegmentError> {
    if cloud.is_empty() {
        return Err(SegmentError::Empty);
    }
    if valid.is_empty() {
        return Err(SegmentError::AllInvalid(cloud.len()));
    }
    let needed = ((params.min_plane_share * valid.len() as f64) as usize).max(3);
    let up = V3::new(0.0, -1.0, 0.0);
    let origin = V3::zeros();
    let mut rest: Vec<u32> = valid.to_vec();
    let mut found: Vec<(Plane, Vec<u32>)> = Vec::new();
    let mut iterations = 0;
    let mut best_seen = 0;
    for round in 0..params.max_planes.max(1) {
        let mut rp = params.plane;
        rp.seed = rp.seed.wrapping_add(round as u64);
        let Some(fit) = fit_plane(&cloud.points, &rest, &rp) else {
            break;
        };
        iterations += fit.iterations;
        best_seen = best_seen.max(fit.inliers.len());
        if fit.inliers.len() < needed {
            break;
        }
        let plane = fit.model.facing(&origin);
        let upward = plane.normal.dot(&up) > 0.5;
        found.push((plane, fit.inliers));
        if upward {
            break;
        }
        let last = &found.last().map(|f| &f.1).cloned().unwrap_or_default();
        let mut mark = vec![false; cloud.len()];
        for &i in last.iter() {
            mark[i as usize] = true;
        }
        rest.retain(|&i| !mark[i as usize]);
    }
    if found.is_empty() {
        return Err(SegmentError::NoPlane {
            inliers: best_seen,
            valid: valid.len(),
            needed,
        });
    }
    let pick = found
        .iter()
        .position(|(p, _)| p.normal.dot(&up) > 0.5)
        .unwrap_or(0);
    let (plane, inliers) = found.swap_remove(pick);
    let (u, v) = plane_frame(&plane.normal);
    let hull = plane_hull(cloud, &inliers, &u, &v);
    Ok(SupportPlane {
        plane,
        inliers,
        hull,
        u,
        v,
        iterations,
    })
}

/// Convex hull of the inliers in the plane frame. Only the extreme points of 5 mm strips are
/// hulled (linear time, same hull up to the strip width).
fn plane_hull(cloud: &PointCloud, inliers: &[u32], u: &V3, v: &V3) -> Vec<[f64; 2]> {
    let ab: Vec<(i64, f64)> = inliers
        .iter()
        .map(|&i| {
            let p = v3(&cloud.points[i as usize]);
            ((p.dot(u) / 0.005).floor() as i64, p.dot(v))
        })
        .collect();
    let (lo, hi) = ab.iter().fold((i64::MAX, i64::MIN), |(lo, hi), &(k, _)| {
        (lo.min(k), hi.max(k))
    });
    if ab.is_empty() {
        return Vec::new();
    }
    let mut extremes: Vec<(i64, (f64, f64))> = Vec::new();
    let span = hi as i128 - lo as i128;
    if span <= 4 * ab.len() as i128 + 4096 {
        // Strips indexed from the lowest (the plane's extent in 5 mm steps).
        let mut strips: Vec<Option<(f64, f64)>> = vec![None; span as usize + 1];
        for &(k, b) in &ab {
            let e = strips[(k - lo) as usize].get_or_insert((b, b));
            e.0 = e.0.min(b);
            e.1 = e.1.max(b);
        }
        for (k, s) in strips.into_iter().enumerate() {
            extremes.extend(s.map(|e| (k as i64 + lo, e)));
        }
    } else {
        // A plane far wider than it has points (sparse scans): hash the strips instead.
        let mut strips: HashMap<i64, (f64, f64)> = HashMap::new();
        for &(k, b) in &ab {
            let e = strips.entry(k).or_insert((b, b));
            e.0 = e.0.min(b);
            e.1 = e.1.max(b);
        }
        extremes.extend(strips);
    }
    // The hull sorts its points: the order they are listed in does not matter.
    let mut pts = Vec::with_capacity(extremes.len() * 2);
    for (k, (lo_b, hi_b)) in extremes {
        let a = (k as f64 + 0.5) * 0.005;
        pts.push([a, lo_b]);
        pts.push([a, hi_b]);
    }
    convex_hull(pts)
}

/// Segments a cloud: support plane, then objects.
pub fn segment(
    cloud: &PointCloud,
    grid: Option<Grid>,
    params: &SegmentParams,
) -> Result<Segmentation, SegmentError> {
    let t0 = std::time::Instant::now();
    let valid = valid_indices(cloud);
    let plane = find_support_plane(cloud, &valid, params)?;
    let t1 = std::time::Instant::now();
    let mut is_plane = vec![false; cloud.len()];
    for &i in &plane.inliers {
        is_plane[i as usize] = true;
    }
    // The range limit is about depth cameras; other scanners (no grid) keep everything.
    let max_range = if grid.is_some() {
        params.max_range
    } else {
        f64::INFINITY
    };
    // Independent per point; rayon's collect keeps the order of `valid`.
    let cand: Vec<u32> = valid
        .par_iter()
        .copied()
        .filter(|&i| {
            if is_plane[i as usize] {
                return false;
            }
            let p = v3(&cloud.points[i as usize]);
            let h = plane.plane.signed_distance(&p);
            h > params.min_height
                && h < params.max_height
                && p.norm() < max_range
                && plane.over_by(&p, params.edge_margin)
        })
        .collect();
    let mut point_normals = None;
    let clusters: Vec<Vec<u32>> = match (&grid, params.method) {
        _ if cand.is_empty() => Vec::new(),
        (Some(g), Method::RegionGrowing) => {
            let (c, nc) = region_growing(cloud, g, &cand, Some(&plane.plane), params);
            let mut pn = vec![[f32::NAN; 3]; cloud.len()];
            for (px, &i) in g.index.iter().enumerate() {
                if i != EMPTY {
                    pn[i as usize] = nc[px].0;
                }
            }
            point_normals = Some(pn);
            c
        }
        _ => euclidean_clusters(
            &cloud.points,
            &cand,
            params.cluster_tolerance,
            params.min_segment,
        ),
    };
    let tall = |c: &Vec<u32>| {
        // A segment whose top reaches past `max_object_height` is a wall or shelf at the
        // table's edge, not an object on it (95th percentile: robust to stray points).
        let mut hs: Vec<f64> = c
            .iter()
            .map(|&i| plane.plane.signed_distance(&v3(&cloud.points[i as usize])))
            .collect();
        let k = (hs.len() as f64 * 0.95) as usize;
        let k = k.min(hs.len().saturating_sub(1));
        hs.select_nth_unstable_by(k, |a, b| a.total_cmp(b));
        hs[k] > params.max_object_height
    };
    let mut segments: Vec<Segment> = clusters
        .into_iter()
        .filter(|c| c.len() >= params.min_segment && !tall(c))
        .map(|pts| make_segment(cloud, grid.as_ref(), pts))
        .collect();
    // Item order: left to right by centroid column (or x), ties by row (or y).
    segments.sort_by(|a, b| {
        let ka = a.pixel.unwrap_or([a.centroid.x, a.centroid.y]);
        let kb = b.pixel.unwrap_or([b.centroid.x, b.centroid.y]);
        ka[0].total_cmp(&kb[0]).then(ka[1].total_cmp(&kb[1]))
    });
    let mut point_labels = vec![0u32; cloud.len()];
    for &i in &plane.inliers {
        point_labels[i as usize] = 1;
    }
    for (k, s) in segments.iter().enumerate() {
        for &i in &s.points {
            point_labels[i as usize] = k as u32 + 2;
        }
    }
    let label_image = grid.as_ref().map(|g| {
        let mut img = vec![0u32; g.width * g.height];
        if g.projected {
            for (i, &px) in g.pixel_of.iter().enumerate() {
                if px != EMPTY && point_labels[i] > img[px as usize] {
                    img[px as usize] = point_labels[i];
                }
            }
        } else {
            img.copy_from_slice(&point_labels);
        }
        img
    });
    // Points hidden behind others in a projection take their pixel's label.
    if let (Some(g), Some(img)) = (&grid, &label_image) {
        if g.projected {
            for (i, &px) in g.pixel_of.iter().enumerate() {
                if px != EMPTY && point_labels[i] == 0 {
                    point_labels[i] = img[px as usize];
                }
            }
        }
    }
    let t2 = std::time::Instant::now();
    Ok(Segmentation {
        plane,
        segments,
        point_labels,
        grid,
        label_image,
        candidates: cand.len(),
        point_normals,
        timings: [(t1 - t0).as_secs_f64(), (t2 - t1).as_secs_f64()],
    })
}

fn make_segment(cloud: &PointCloud, grid: Option<&Grid>, points: Vec<u32>) -> Segment {
    let mut c = V3::zeros();
    let mut pix = [0.0f64; 2];
    let mut npix = 0usize;
    for &i in &points {
        c += v3(&cloud.points[i as usize]);
        if let Some(g) = grid {
            let px = g.pixel_of[i as usize];
            if px != EMPTY {
                pix[0] += (px as usize % g.width) as f64;
                pix[1] += (px as usize / g.width) as f64;
                npix += 1;
            }
        }
    }
    c /= points.len().max(1) as f64;
    let pixel = (npix > 0).then(|| [pix[0] / npix as f64, pix[1] / npix as f64]);
    Segment {
        points,
        centroid: c,
        pixel,
    }
}

/// PCL's Euclidean cluster extraction: connected components of the points `indices` under
/// "closer than `tolerance`", clusters smaller than `min_size` dropped.
pub fn euclidean_clusters(
    points: &[[f32; 3]],
    indices: &[u32],
    tolerance: f32,
    min_size: usize,
) -> Vec<Vec<u32>> {
    if indices.is_empty() {
        return Vec::new();
    }
    let tree = build_tree(points, indices);
    let r2 = tolerance * tolerance;
    let mut seen: HashMap<u32, ()> = HashMap::with_capacity(indices.len());
    let mut out = Vec::new();
    let mut queue = Vec::new();
    for &s in indices {
        if seen.contains_key(&s) {
            continue;
        }
        seen.insert(s, ());
        queue.clear();
        queue.push(s);
        let mut k = 0;
        while k < queue.len() {
            let p = points[queue[k] as usize];
            k += 1;
            for j in tree.within(&p, r2) {
                if seen.insert(j, ()).is_none() {
                    queue.push(j);
                }
            }
        }
        if queue.len() >= min_size {
            out.push(queue.clone());
        }
    }
    out
}

/// Neighbouring, connected pixel pairs between different labels of `lab` (NONE = unlabelled),
/// except those `skip(a, b)` rules out, counted per unordered label pair, sorted.
fn patch_adjacency(
    lab: &[u32],
    w: usize,
    h: usize,
    connected: &(impl Fn(usize, usize) -> bool + Sync),
    skip: impl Fn(usize, usize) -> bool + Sync,
) -> Vec<((u32, u32), usize)> {
    // One key per pixel pair, rows in parallel, then sorted and counted in runs: cheaper
    // than hashing every pair, and the sort makes the row order irrelevant.
    let row = |y: usize| {
        let mut keys: Vec<u64> = Vec::new();
        for x in 0..w {
            let a = y * w + x;
            let la = lab[a];
            if la == u32::MAX {
                continue;
            }
            for (dx, dy) in [(1isize, 0isize), (0, 1), (1, 1), (-1, 1)] {
                let (xx, yy) = (x as isize + dx, y as isize + dy);
                if xx < 0 || yy < 0 || xx >= w as isize || yy >= h as isize {
                    continue;
                }
                let b = yy as usize * w + xx as usize;
                let lb = lab[b];
                if lb == u32::MAX || lb == la || skip(a, b) || !connected(a, b) {
                    continue;
                }
                keys.push((la.min(lb) as u64) << 32 | la.max(lb) as u64);
            }
        }
        keys
    };
    let mut keys: Vec<u64> = (0..h).into_par_iter().flat_map_iter(row).collect();
    keys.par_sort_unstable();
    let mut v: Vec<((u32, u32), usize)> = Vec::new();
    for k in keys {
        let pair = ((k >> 32) as u32, k as u32);
        match v.last_mut() {
            Some((p, c)) if *p == pair => *c += 1,
            _ => v.push((pair, 1)),
        }
    }
    v
}

/// Joins groups, smallest first, to the neighbour group they share the longest border with,
/// when `join(own size, neighbour size, border)` says so. `sizes` is indexed by root.
fn absorb(
    dsu: &mut Dsu,
    sizes: &mut [usize],
    adj: &[((u32, u32), usize)],
    join: impl Fn(usize, usize, usize) -> bool,
) {
    let n = sizes.len();
    let mut nbrs: Vec<Vec<(u32, usize)>> = vec![Vec::new(); n];
    for &((a, b), c) in adj {
        nbrs[a as usize].push((b, c));
        nbrs[b as usize].push((a, c));
    }
    let mut members: Vec<Vec<u32>> = vec![Vec::new(); n];
    for r in 0..n as u32 {
        members[dsu.find(r) as usize].push(r);
    }
    let mut roots: Vec<u32> = (0..n as u32).filter(|&r| dsu.find(r) == r).collect();
    roots.sort_by_key(|&r| (sizes[r as usize], r));
    for r in roots {
        let root = dsu.find(r);
        let mut border: HashMap<u32, usize> = HashMap::new();
        for &m in &members[root as usize] {
            for &(b, c) in &nbrs[m as usize] {
                let rb = dsu.find(b);
                if rb != root {
                    *border.entry(rb).or_default() += c;
                }
            }
        }
        let best = border
            .into_iter()
            .max_by_key(|&(b, c)| (c, std::cmp::Reverse(b)));
        if let Some((b, c)) = best {
            if join(sizes[root as usize], sizes[b as usize], c) {
                let total = sizes[root as usize] + sizes[b as usize];
                let new = dsu.union(b, root);
                let old = if new == b { root } else { b };
                let moved = std::mem::take(&mut members[old as usize]);
                members[new as usize].extend(moved);
                sizes[new as usize] = total;
            }
        }
    }
}

struct Dsu(Vec<u32>);

impl Dsu {
    fn find(&mut self, mut a: u32) -> u32 {
        while self.0[a as usize] != a {
            let p = self.0[a as usize];
            self.0[a as usize] = self.0[p as usize];
            a = p;
        }
        a
    }
    fn union(&mut self, a: u32, b: u32) -> u32 {
        let (a, b) = (self.find(a), self.find(b));
        if a != b {
            self.0[b as usize] = a;
        }
        a
    }
}

#[derive(Clone, Copy, Default)]
struct PatchStats {
    n: usize,
    sum: V3,
    nsum: V3,
}

/// The masked pixels in seed order: curvature ascending (by `total_cmp`, NaN last), then pixel
/// index. Sorted as packed integer keys, which needs no lookups into `nc` while sorting.
fn seed_order(mask: &[bool], nc: &[NormalCurv]) -> Vec<u32> {
    // Unsigned keys in the order of `f32::total_cmp`.
    let key = |c: f32| {
        let b = c.to_bits();
        if b >> 31 == 1 { !b } else { b | 1 << 31 }
    };
    let (mut num, mut nan): (Vec<u64>, Vec<u64>) = (Vec::new(), Vec::new());
    for (px, _) in mask.iter().enumerate().filter(|(_, m)| **m) {
        let c = nc[px].1;
        let k = (key(c) as u64) << 32 | px as u64;
        if c.is_nan() { nan.push(k) } else { num.push(k) }
    }
    // The keys are distinct (they hold the pixel), so an unstable sort gives the one order.
    num.par_sort_unstable();
    nan.par_sort_unstable();
    num.iter().chain(&nan).map(|&k| k as u32).collect()
}

/// No patch or tile (a pixel outside the candidates).
const NONE: u32 = u32::MAX;

/// Region growing on the grid followed by convexity merging; returns point index lists.
///
/// Seven stages: the candidate mask and its normals; smooth patches grown from the flattest
/// seeds; tiny patches joined to a neighbour; tiles (a patch's pixels in one grid cell);
/// the convexity of every tile seam between two patches; patches merged across convex seams;
/// satellites joined to the group they touch; with a `support` plane, stacks split at the
/// support faces inside a group ([`SegmentParams::stack_min_face`]); the groups as point lists.
pub fn region_growing(
    cloud: &PointCloud,
    grid: &Grid,
    cand: &[u32],
    support: Option<&Plane>,
    params: &SegmentParams,
) -> (Vec<Vec<u32>>, Vec<NormalCurv>) {
    let (w, h) = (grid.width, grid.height);
    let mask = candidate_mask(grid, cand);
    let nc: Vec<NormalCurv> = grid_normals(
        &cloud.points,
        grid,
        &mask,
        params.normal_radius,
        params.connect_jump * 2.0,
    );
    let pt = |px: usize| &cloud.points[grid.index[px] as usize];
    let connected = |a: usize, b: usize| {
        let (p, q) = (pt(a), pt(b));
        let d2 = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2);
        let tol = params.connect_jump * p[2].min(q[2]);
        d2 < tol * tol
    };
    let (mut region, patches) = grow_patches(w, h, &mask, &nc, &connected, params);
    // Tiny patches (edge and rim pixels that fitted no smooth neighbour) first join the
    // neighbour they share the longest border with, so that the convexity test below sees the
    // surfaces on both sides of an edge as neighbours.
    let mut sizes = vec![0usize; patches];
    for &r in &region {
        if r != NONE {
            sizes[r as usize] += 1;
        }
    }
    let adj = patch_adjacency(&region, w, h, &connected, |_, _| false);
    let mut dsu = Dsu((0..patches as u32).collect());
    absorb(&mut dsu, &mut sizes, &adj, |own, _other, _border| {
        own < params.min_patch
    });
    for r in region.iter_mut() {
        if *r != NONE {
            *r = dsu.find(*r);
        }
    }
    let tiles = Tiles::of(&region, w, h, params.tile, &nc, pt);
    // Only seams between patches count: pixel pairs inside one patch are skipped.
    let tadj = patch_adjacency(&tiles.of_pixel, w, h, &connected, |a, b| {
        region[a] == region[b]
    });
    let pairs = seam_convexity(&tiles, &tadj, params);
    merge_convex(&pairs, &mut dsu, &mut sizes, params);
    // Satellites (caps, handles, lids: much smaller than a group they touch along a real
    // border) join it.
    absorb(&mut dsu, &mut sizes, &adj, |own, other, border| {
        own < params.satellite_max
            && border >= params.min_boundary
            && (own as f64) < params.satellite_ratio * other as f64
    });
    let mut pix_group: Vec<u32> = region
        .iter()
        .map(|&r| if r == NONE { NONE } else { dsu.find(r) })
        .collect();
    if let Some(support) = support {
        let stacks = Stacks {
            points: &cloud.points,
            grid,
            region: &region,
            nc: &nc,
            support,
            params,
        };
        stacks.split(&mut pix_group, patches as u32, &connected);
    }
    (groups(&pix_group, grid), nc)
}

/// What the stack split reads: the patches of the grid and the support plane.
struct Stacks<'a> {
    points: &'a [[f32; 3]],
    grid: &'a Grid,
    /// The patch of every pixel (after the tiny ones joined a neighbour), `NONE` elsewhere.
    region: &'a [u32],
    nc: &'a [NormalCurv],
    support: &'a Plane,
    params: &'a SegmentParams,
}

/// One patch (or the part of it in a group), as the stack split sees it.
struct PatchShape {
    /// 10th percentile, median and 90th percentile of the heights above the support plane.
    low: f64,
    median: f64,
    high: f64,
    /// Cosine between its mean normal and the support plane's.
    tilt: f64,
    /// Whether it is a support face: level, high enough and large enough.
    face: bool,
}

/// The 8 neighbours of a pixel.
const NB8: [(isize, isize); 8] = [
    (-1, -1),
    (0, -1),
    (1, -1),
    (-1, 0),
    (1, 0),
    (-1, 1),
    (0, 1),
    (1, 1),
];

impl Stacks<'_> {
    /// Splits the groups (`pix_group`: the group of every pixel, updated in place) where an
    /// object stands or lies on another. A support face is a level patch at least
    /// `stack_min_height` above the table and `stack_min_face` large. What rises from it is
    /// the group's patches that start within `stack_tolerance` of the face's height and end
    /// above it, and the parts above the face's height of the vertical patches that cross it
    /// (a side of the upper object flush with the lower one's, which region growing makes one
    /// patch). It splits off when it holds a whole patch, borders the face, does not enclose
    /// it (`stack_enclosed`: the walls of a container around its bottom) and is not what the
    /// satellite rule joins (a cap on a carton). The faces of a group are tried from the
    /// lowest; both parts are tried again.
    fn split(
        &self,
        pix_group: &mut [u32],
        next_id: u32,
        connected: &(impl Fn(usize, usize) -> bool + Sync),
    ) {
        let p = self.params;
        if !p.stack_min_face.is_finite() {
            return;
        }
        let (w, h) = (self.grid.width, self.grid.height);
        let n = self.support.normal;
        let (u, v) = plane_frame(&n);
        let pt = |px: u32| v3(&self.points[self.grid.index[px as usize] as usize]);
        let uv = |px: u32| {
            let q = pt(px);
            [q.dot(&u), q.dot(&v)]
        };
        let height: Vec<f64> = (0..w * h)
            .map(|px| {
                if self.region[px] == NONE {
                    f64::NAN
                } else {
                    self.support.signed_distance(&pt(px as u32))
                }
            })
            .collect();
        let cos_face = p.stack_face_angle.to_radians().cos();
        let sin_face = p.stack_face_angle.to_radians().sin();
        let mut items: HashMap<u32, Vec<u32>> = HashMap::new();
        for (px, &g) in pix_group.iter().enumerate() {
            if g != NONE {
                items.entry(g).or_default().push(px as u32);
            }
        }
        let mut work: Vec<Vec<u32>> = items.into_values().collect();
        work.sort();
        let mut next_id = next_id;
        let mut mark = vec![false; w * h];
        while let Some(item) = work.pop() {
            let mut by_patch: std::collections::BTreeMap<u32, Vec<u32>> = Default::default();
            for &px in &item {
                by_patch
                    .entry(self.region[px as usize])
                    .or_default()
                    .push(px);
            }
            let shape: HashMap<u32, PatchShape> = by_patch
                .iter()
                .map(|(&r, px)| (r, self.shape(px, &height, &uv, &n, cos_face)))
                .collect();
            let mut faces: Vec<u32> = by_patch.keys().copied().filter(|r| shape[r].face).collect();
            faces.sort_by(|a, b| shape[a].median.total_cmp(&shape[b].median).then(a.cmp(b)));
            for f in faces {
                let fh = shape[&f].median;
                let mut upper: Vec<u32> = Vec::new();
                let mut whole = false;
                for (&r, px) in &by_patch {
                    let s = &shape[&r];
                    if r == f {
                        continue;
                    }
                    if s.low >= fh - p.stack_tolerance && s.median > fh + p.stack_tolerance {
                        upper.extend(px);
                        whole = true;
                    } else if s.low < fh - p.stack_tolerance
                        && s.high > fh + p.stack_tolerance
                        && s.tilt.abs() < sin_face
                    {
                        upper.extend(px.iter().filter(|&&q| height[q as usize] > fh));
                    }
                }
                if !whole || upper.len() < p.min_segment.max(1) {
                    continue;
                }
                let size = upper.len();
                // A part the satellite rule would join back (a cap or lid on a carton or
                // bottle, small beside what it sits on) stays.
                if size < p.satellite_max
                    && (size as f64) < p.satellite_ratio * (item.len() - size) as f64
                {
                    continue;
                }
                for &q in &upper {
                    mark[q as usize] = true;
                }
                let fp = &by_patch[&f];
                let touch = fp
                    .iter()
                    .filter(|&&a| {
                        let (x, y) = ((a as usize % w) as isize, (a as usize / w) as isize);
                        NB8.iter().any(|&(dx, dy)| {
                            let (xx, yy) = (x + dx, y + dy);
                            if xx < 0 || yy < 0 || xx >= w as isize || yy >= h as isize {
                                return false;
                            }
                            let b = yy as usize * w + xx as usize;
                            mark[b] && connected(a as usize, b)
                        })
                    })
                    .count();
                let hull = convex_hull(upper.iter().map(|&q| uv(q)).collect());
                let inside = fp.iter().filter(|&&q| in_convex(&hull, uv(q))).count();
                let split =
                    touch >= p.min_boundary && inside as f64 <= p.stack_enclosed * fp.len() as f64;
                for &q in &upper {
                    mark[q as usize] = false;
                    if split {
                        pix_group[q as usize] = next_id;
                    }
                }
                if !split {
                    continue;
                }
                next_id += 1;
                let lower: Vec<u32> = item
                    .iter()
                    .copied()
                    .filter(|&q| pix_group[q as usize] != next_id - 1)
                    .collect();
                work.push(upper);
                work.push(lower);
                break;
            }
        }
    }

    /// The heights, tilt and face test of a patch's pixels `px`.
    fn shape(
        &self,
        px: &[u32],
        height: &[f64],
        uv: &impl Fn(u32) -> [f64; 2],
        n: &V3,
        cos_face: f64,
    ) -> PatchShape {
        let p = self.params;
        let mut hs: Vec<f64> = px.iter().map(|&q| height[q as usize]).collect();
        hs.sort_by(f64::total_cmp);
        let k = hs.len();
        let mut nsum = V3::zeros();
        for &q in px {
            let m = self.nc[q as usize].0;
            if has_normal(&m) {
                nsum += v3(&m);
            }
        }
        let tilt = if nsum.norm() > 0.0 {
            nsum.normalize().dot(n)
        } else {
            f64::NAN
        };
        let mut s = PatchShape {
            low: hs[k / 10],
            median: hs[k / 2],
            high: hs[(k * 9) / 10],
            tilt,
            face: false,
        };
        if s.median >= p.stack_min_height && tilt >= cos_face {
            let cell = 0.005;
            let cells: std::collections::HashSet<(i64, i64)> = px
                .iter()
                .map(|&q| {
                    let [a, b] = uv(q);
                    ((a / cell).floor() as i64, (b / cell).floor() as i64)
                })
                .collect();
            s.face = cells.len() as f64 * cell * cell >= p.stack_min_face;
        }
        s
    }
}

/// The grid pixels that hold a candidate point (the point the pixel keeps).
fn candidate_mask(grid: &Grid, cand: &[u32]) -> Vec<bool> {
    let mut mask = vec![false; grid.width * grid.height];
    for &i in cand {
        let px = grid.pixel_of[i as usize];
        if px != EMPTY && grid.index[px as usize] == i {
            mask[px as usize] = true;
        }
    }
    mask
}

/// Smooth patches: from each unlabelled seed in [`seed_order`], the 8-neighbours that are
/// connected, have a normal within `smooth_angle` of the growing pixel's, and are masked
/// join; only those flatter than `curvature` grow further. Returns the patch of every pixel
/// (`NONE` outside the mask) and the number of patches.
fn grow_patches(
    w: usize,
    h: usize,
    mask: &[bool],
    nc: &[NormalCurv],
    connected: &impl Fn(usize, usize) -> bool,
    params: &SegmentParams,
) -> (Vec<u32>, usize) {
    let cos_smooth = params.smooth_angle.to_radians().cos() as f32;
    let mut region = vec![NONE; w * h];
    let mut patches = 0usize;
    let mut stack = Vec::new();
    for &seed in &seed_order(mask, nc) {
        let seed = seed as usize;
        if region[seed] != NONE {
            continue;
        }
        let r = patches as u32;
        patches += 1;
        region[seed] = r;
        stack.clear();
        stack.push(seed);
        while let Some(s) = stack.pop() {
            let (sx, sy) = ((s % w) as isize, (s / w) as isize);
            let ns = nc[s].0;
            if !has_normal(&ns) {
                continue;
            }
            for (dx, dy) in NB8 {
                let (x, y) = (sx + dx, sy + dy);
                if x < 0 || y < 0 || x >= w as isize || y >= h as isize {
                    continue;
                }
                let q = y as usize * w + x as usize;
                if region[q] != NONE || !mask[q] || !connected(s, q) {
                    continue;
                }
                let nq = nc[q].0;
                if !has_normal(&nq) {
                    continue;
                }
                let dot = ns[0] * nq[0] + ns[1] * nq[1] + ns[2] * nq[2];
                if dot < cos_smooth {
                    continue;
                }
                region[q] = r;
                if nc[q].1 < params.curvature {
                    stack.push(q);
                }
            }
        }
    }
    (region, patches)
}

/// Tiles: the pixels of one patch inside one `tile x tile` cell. Their centroids and mean
/// normals are local, so the convexity of a seam is judged where it is, not from far-away
/// patch centres.
struct Tiles {
    /// The tile of every pixel (`NONE` outside the patches).
    of_pixel: Vec<u32>,
    /// Point count, coordinate sum and normal sum per tile.
    stats: Vec<PatchStats>,
    /// The patch of every tile.
    patch: Vec<u32>,
}

impl Tiles {
    fn of<'a>(
        region: &[u32],
        w: usize,
        h: usize,
        tile: usize,
        nc: &[NormalCurv],
        pt: impl Fn(usize) -> &'a [f32; 3],
    ) -> Tiles {
        let t = tile.max(1);
        let mut tiles = Tiles {
            of_pixel: vec![NONE; w * h],
            stats: Vec::new(),
            patch: Vec::new(),
        };
        let cells_x = w.div_ceil(t);
        // The tiles of a cell as a linked list (a cell holds a few): newest first, then `next`.
        let mut cell_head = vec![NONE; cells_x * h.div_ceil(t)];
        let mut next: Vec<u32> = Vec::new();
        for (px, &r) in region.iter().enumerate() {
            if r == NONE {
                continue;
            }
            let cell = (px / w) / t * cells_x + (px % w) / t;
            let mut id = cell_head[cell];
            while id != NONE && tiles.patch[id as usize] != r {
                id = next[id as usize];
            }
            if id == NONE {
                id = tiles.stats.len() as u32;
                tiles.stats.push(PatchStats::default());
                tiles.patch.push(r);
                next.push(cell_head[cell]);
                cell_head[cell] = id;
            }
            tiles.of_pixel[px] = id;
            let s = &mut tiles.stats[id as usize];
            s.n += 1;
            s.sum += v3(pt(px));
            let n = nc[px].0;
            if has_normal(&n) {
                s.nsum += v3(&n);
            }
        }
        tiles
    }
}

/// A patch pair (smaller id first) and its (convex, concave) border pixel pairs.
type SeamTally = ((u32, u32), (usize, usize));

/// Convexity (LCCP) of every tile seam between two patches, tallied per patch pair, sorted
/// by pair.
fn seam_convexity(
    tiles: &Tiles,
    tadj: &[((u32, u32), usize)],
    params: &SegmentParams,
) -> Vec<SeamTally> {
    let cos_flat = params.flat_angle.to_radians().cos();
    let sin_tol = params.convex_tolerance.to_radians().sin();
    let sin_step = params.step_angle.to_radians().sin();
    let mut tally: HashMap<(u32, u32), (usize, usize)> = HashMap::new();
    for &((a, b), c) in tadj {
        let (pa, pb) = (tiles.patch[a as usize], tiles.patch[b as usize]);
        if pa == pb {
            continue;
        }
        let (sa, sb) = (&tiles.stats[a as usize], &tiles.stats[b as usize]);
        let (ca, cb) = (sa.sum / sa.n as f64, sb.sum / sb.n as f64);
        let (na, nb) = (sa.nsum.normalize(), sb.nsum.normalize());
        let d = ca - cb;
        let dl = d.norm();
        if !na.x.is_finite() || !nb.x.is_finite() || dl <= 0.0 {
            continue;
        }
        let d = d / dl;
        let convex = if na.dot(&nb) > cos_flat {
            // Parallel normals: the same surface unless the seam is a step along them.
            let nm = (na + nb).normalize();
            d.dot(&nm).abs() < sin_step
        } else {
            (na - nb).dot(&d) > -sin_tol
        };
        let e = tally.entry((pa.min(pb), pa.max(pb))).or_insert((0, 0));
        if convex {
            e.0 += c;
        } else {
            e.1 += c;
        }
    }
    let mut pairs: Vec<SeamTally> = tally.into_iter().collect();
    pairs.sort();
    pairs
}

/// Merges the patch pairs whose seam is long enough and convex enough, in pair order.
fn merge_convex(pairs: &[SeamTally], dsu: &mut Dsu, sizes: &mut [usize], params: &SegmentParams) {
    for &((a, b), (cv, cc)) in pairs {
        if cv >= params.min_boundary && cv as f64 >= params.convex_share * (cv + cc) as f64 {
            let (ra, rb) = (dsu.find(a), dsu.find(b));
            if ra != rb {
                let total = sizes[ra as usize] + sizes[rb as usize];
                let new = dsu.union(ra, rb);
                sizes[new as usize] = total;
            }
        }
    }
}

/// The point lists of the groups (`pix_group`: the group id of every pixel, `NONE` outside),
/// ordered by their first point.
fn groups(pix_group: &[u32], grid: &Grid) -> Vec<Vec<u32>> {
    let mut by_id: HashMap<u32, Vec<u32>> = HashMap::new();
    for (px, &g) in pix_group.iter().enumerate() {
        if g != NONE {
            by_id.entry(g).or_default().push(grid.index[px]);
        }
    }
    let mut out: Vec<Vec<u32>> = by_id.into_values().collect();
    // Projected grids: points that lost the z-buffer follow their pixel later (in `segment`).
    out.sort_by_key(|g| g[0]);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_order_is_curvature_then_pixel_nan_last() {
        let c = [
            0.5,
            f32::NAN,
            -0.0,
            0.0,
            0.01,
            f32::INFINITY,
            0.01,
            -1.0,
            f32::NAN,
            0.2,
        ];
        let nc: Vec<NormalCurv> = c.iter().map(|&k| ([0.0; 3], k)).collect();
        let mask: Vec<bool> = (0..c.len()).map(|k| k != 9).collect();
        let mut want: Vec<u32> = (0..9).collect();
        want.sort_by(|&a, &b| {
            let (ca, cb) = (c[a as usize], c[b as usize]);
            ca.is_nan()
                .cmp(&cb.is_nan())
                .then(ca.total_cmp(&cb))
                .then(a.cmp(&b))
        });
        assert_eq!(seed_order(&mask, &nc), want);
        assert_eq!(want, [7, 2, 3, 4, 6, 0, 5, 1, 8]);
    }
}
