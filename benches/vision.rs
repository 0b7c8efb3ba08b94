//! Vision benchmarks per shared capture: read, support plane, segmentation (plane + objects),
//! shape fits, relations, and the whole `perceive` (read + pipeline + evidence).
//!
//! `cargo bench --bench vision` runs the criterion groups, then prints a table comparing our
//! plane + segmentation with Open3D's `segment_plane(0.01, 3, 1000)` + `cluster_dbscan(0.02,
//! 10)` on the same files, timed in the same run by `benches/open3d_bench.sh` (set
//! `VISION_BENCH_OPEN3D=0` to skip it). Figures: BENCHMARKS.md, section vision.

use criterion::{Criterion, criterion_group};
use std::hint::black_box;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use vision::grid::Grid;
use vision::relations::relations;
use vision::segment::{find_support_plane, segment, valid_indices};
use vision::shapes::fit_shapes;
use vision::{PerceiveParams, perceive, read_pcd};

fn data_dir() -> PathBuf {
    let here = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    std::env::var("MLNC_POINTCLOUDS")
        .map(PathBuf::from)
        .unwrap_or_else(|_| here.join("../shared/data/pointclouds"))
}

fn captures() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(data_dir())
        .map(|d| {
            d.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|e| e == "pcd"))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

fn short(p: &std::path::Path) -> String {
    p.file_stem().unwrap().to_string_lossy().to_string()
}

fn stages(c: &mut Criterion) {
    let params = PerceiveParams::default();
    for path in captures() {
        let name = short(&path);
        let cloud = read_pcd(&path).unwrap();
        let mut g = c.benchmark_group(format!("vision/{name}"));
        g.sample_size(10)
            .warm_up_time(Duration::from_millis(300))
            .measurement_time(Duration::from_millis(1500));
        g.bench_function("read", |b| b.iter(|| read_pcd(black_box(&path)).unwrap()));
        let valid = valid_indices(&cloud);
        g.bench_function("plane", |b| {
            b.iter(|| find_support_plane(&cloud, black_box(&valid), &params.segment))
        });
        let grid = Grid::of_cloud(&cloud, &params.intrinsics);
        g.bench_function("segmentation", |b| {
            b.iter(|| segment(&cloud, grid.clone(), &params.segment))
        });
        if let Ok(p) = perceive(&cloud, &params) {
            let seg = &p.segmentation;
            let support = seg.plane.plane;
            g.bench_function("shapes", |b| {
                b.iter(|| {
                    seg.segments
                        .iter()
                        .map(|s| {
                            fit_shapes(
                                &cloud.points,
                                seg.point_normals.as_deref(),
                                &s.points,
                                &support,
                                &params.shapes,
                            )
                        })
                        .collect::<Vec<_>>()
                })
            });
            if let (Some(gr), Some(img)) = (&seg.grid, &seg.label_image) {
                let lab: Vec<u32> = img.iter().map(|&l| l.saturating_sub(1)).collect();
                let has: Vec<bool> = p.shapes.iter().map(|s| s.any()).collect();
                g.bench_function("relations", |b| {
                    b.iter(|| relations(&lab, gr.width, gr.height, &has, &params.relations))
                });
            }
        }
        g.bench_function("total", |b| {
            b.iter(|| {
                let c = read_pcd(&path).unwrap();
                perceive(&c, &params).map(|p| p.evidence(None).to_db("bench").len())
            })
        });
        g.finish();
    }
}

/// Median of `reps` runs of plane and of segmentation (ms) and the plane inliers.
fn ours(path: &std::path::Path, reps: usize) -> Option<(f64, f64, usize, usize)> {
    let params = PerceiveParams::default();
    let cloud = read_pcd(path).ok()?;
    let grid = Grid::of_cloud(&cloud, &params.intrinsics);
    let (mut pl, mut sg) = (Vec::new(), Vec::new());
    let mut inl = 0;
    let mut segs = 0;
    for _ in 0..reps {
        let t = Instant::now();
        let s = segment(&cloud, grid.clone(), &params.segment).ok()?;
        let total = t.elapsed().as_secs_f64() * 1e3;
        pl.push(s.timings[0] * 1e3);
        sg.push(total - s.timings[0] * 1e3);
        inl = s.plane.inliers.len();
        segs = s.segments.len();
    }
    let med = |v: &mut Vec<f64>| {
        v.sort_by(|a, b| a.total_cmp(b));
        v[v.len() / 2]
    };
    Some((med(&mut pl), med(&mut sg), inl, segs))
}

fn compare_with_open3d() {
    if std::env::var("VISION_BENCH_OPEN3D").is_ok_and(|v| v == "0") {
        return;
    }
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("benches/open3d_bench.sh");
    let out = std::process::Command::new("bash")
        .arg(&script)
        .arg(data_dir())
        .env("OPEN3D_REPS", "5")
        .output();
    let text = match out {
        Ok(o) if o.status.success() => String::from_utf8_lossy(&o.stdout).to_string(),
        Ok(o) => {
            eprintln!(
                "open3d bench failed: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            return;
        }
        Err(e) => {
            eprintln!("open3d bench not run: {e}");
            return;
        }
    };
    let version = text.lines().next().unwrap_or("").to_string();
    println!("\nplane + segmentation, median of 5 runs, ms ({version})");
    println!(
        "| capture | points | ours plane | ours segments | ours total | ours inliers | ours segs | open3d plane | open3d dbscan | open3d total | open3d inliers | open3d clusters | speed-up |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for line in text.lines().skip(2) {
        let f: Vec<&str> = line.split('\t').collect();
        if f.len() < 7 {
            continue;
        }
        let path = data_dir().join(f[0]);
        let Some((pl, sg, inl, segs)) = ours(&path, 5) else {
            println!("| {} | {} | (no plane) |", f[0], f[1]);
            continue;
        };
        let o_total: f64 = f[6].parse().unwrap_or(f64::NAN);
        println!(
            "| {} | {} | {pl:.1} | {sg:.1} | {:.1} | {inl} | {segs} | {} | {} | {} | {} | {} | {:.1}x |",
            f[0],
            f[1],
            pl + sg,
            f[4],
            f[5],
            f[6],
            f[2],
            f[3],
            o_total / (pl + sg)
        );
    }
}

criterion_group!(benches, stages);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    compare_with_open3d();
}
