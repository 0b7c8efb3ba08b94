//! Development aid: segments the shared captures and prints plane and score figures.
use vision::depth::Intrinsics;
use vision::grid::Grid;
use vision::segment::{SegmentParams, segment};

fn main() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/data/pointclouds");
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "pcd"))
        .filter(|p| {
            args.is_empty()
                || args
                    .iter()
                    .any(|a| p.to_string_lossy().contains(a.as_str()))
        })
        .collect();
    files.sort();
    let mut params = SegmentParams::default();
    if std::env::var("NOMERGE").is_ok() {
        params.convex_share = 2.0;
        params.min_patch = 0;
        params.min_segment = 1;
    }
    if let Ok(v) = std::env::var("P") {
        for kv in v.split(',') {
            let (k, x) = kv.split_once('=').unwrap();
            let f: f64 = x.parse().unwrap();
            match k {
                "smooth" => params.smooth_angle = f,
                "curv" => params.curvature = f as f32,
                "flat" => params.flat_angle = f,
                "tol" => params.convex_tolerance = f,
                "step" => params.step_angle = f,
                "share" => params.convex_share = f,
                "tile" => params.tile = f as usize,
                "jump" => params.connect_jump = f as f32,
                "nr" => params.normal_radius = f as usize,
                "patch" => params.min_patch = f as usize,
                "minh" => params.min_height = f,
                "bound" => params.min_boundary = f as usize,
                "satmax" => params.satellite_max = f as usize,
                "satratio" => params.satellite_ratio = f,
                "range" => params.max_range = f,
                "minseg" => params.min_segment = f as usize,
                _ => panic!("unknown {k}"),
            }
        }
    }
    let (mut m, mut t) = (0, 0);
    for f in files {
        let t0 = std::time::Instant::now();
        let c = vision::pcd::read_pcd(&f).unwrap();
        let tr = t0.elapsed().as_secs_f64();
        let grid = Grid::of_cloud(&c, &Intrinsics::default());
        let name = f.file_name().unwrap().to_string_lossy().to_string();
        match segment(&c, grid, &params) {
            Ok(s) => {
                let n = s.plane.plane.normal;
                print!(
                    "{name:48} read {:.1}ms plane {:.1}ms ({} it) objs {:.1}ms inl {} n=({:.2},{:.2},{:.2}) cand {} segs {}",
                    tr * 1e3,
                    s.timings[0] * 1e3,
                    s.plane.iterations,
                    s.timings[1] * 1e3,
                    s.plane.inliers.len(),
                    n.x,
                    n.y,
                    n.z,
                    s.candidates,
                    s.segments.len()
                );
                if let Some(gt) = &c.labels {
                    let sc = vision::eval::score(gt, &s.point_labels);
                    m += sc.matched;
                    t += sc.objects;
                    print!(
                        " score {}/{} {:?}",
                        sc.matched,
                        sc.objects,
                        sc.best_iou
                            .iter()
                            .map(|x| (x.1 * 100.0).round() as i32)
                            .collect::<Vec<_>>()
                    );
                }
                println!();
                if let (Some(g), Some(img)) = (&s.grid, &s.label_image) {
                    let base: Vec<Option<[u8; 3]>> = g
                        .index
                        .iter()
                        .map(|&i| {
                            if i == u32::MAX {
                                None
                            } else {
                                Some(c.colors.as_ref().map_or([128; 3], |cc| cc[i as usize]))
                            }
                        })
                        .collect();
                    let marks: Vec<_> = s
                        .segments
                        .iter()
                        .take(if s.segments.len() > 40 { 0 } else { 99 })
                        .enumerate()
                        .filter_map(|(k, sg)| {
                            sg.pixel.map(|p| vision::render::SegmentMark {
                                label: k as u32 + 2,
                                text: format!("{}", k + 1),
                                center: p,
                                caption: None,
                            })
                        })
                        .collect();
                    let overlay = vision::render::Overlay {
                        marks,
                        ..Default::default()
                    };
                    let cv = vision::render::draw_scene(g.width, g.height, &base, img, &overlay);
                    cv.save_png(format!("/tmp/seg_{name}.png")).unwrap();
                    if let Some(gt) = &c.labels {
                        let mut gimg = vec![0u32; g.width * g.height];
                        for (px, &i) in g.index.iter().enumerate() {
                            if i != u32::MAX {
                                let l = gt[i as usize];
                                gimg[px] = if l >= 20 {
                                    l / 10
                                } else if l >= 1 {
                                    1
                                } else {
                                    0
                                };
                            }
                        }
                        let cv = vision::render::draw_scene(
                            g.width,
                            g.height,
                            &base,
                            &gimg,
                            &vision::render::Overlay::default(),
                        );
                        cv.save_png(format!("/tmp/gt_{name}.png")).unwrap();
                    }
                }
            }
            Err(e) => println!("{name}: {e}"),
        }
    }
    println!("total {m}/{t}");
}
