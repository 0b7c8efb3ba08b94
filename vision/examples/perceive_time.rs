//! Wall and CPU time of read + perceive + evidence per capture (CPU time from /proc, so that
//! figures on a shared, loaded machine can be told apart from contention).
fn cpu_ms() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let f: Vec<&str> = s
        .rsplit(')')
        .next()
        .unwrap_or("")
        .split_whitespace()
        .collect();
    let t = |k: usize| f.get(k).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    (t(11) + t(12)) * 10.0
}

fn main() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/data/pointclouds");
    let reps: usize = std::env::var("REPS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10);
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "pcd"))
        .collect();
    files.sort();
    let params = vision::PerceiveParams::default();
    println!("| capture | wall ms (mean of {reps}) | CPU ms (all threads) | min wall ms |");
    println!("|---|---|---|---|");
    for f in files {
        let (c0, t0) = (cpu_ms(), std::time::Instant::now());
        let mut min = f64::MAX;
        for _ in 0..reps {
            let t = std::time::Instant::now();
            let c = vision::read_pcd(&f).unwrap();
            if let Ok(p) = vision::perceive(&c, &params) {
                std::hint::black_box(p.evidence(None).to_db("x"));
            }
            min = min.min(t.elapsed().as_secs_f64() * 1e3);
        }
        let wall = t0.elapsed().as_secs_f64() * 1e3 / reps as f64;
        let cpu = (cpu_ms() - c0) / reps as f64;
        println!(
            "| {} | {wall:.1} | {cpu:.1} | {min:.1} |",
            f.file_name().unwrap().to_string_lossy()
        );
    }
}
