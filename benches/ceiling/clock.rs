//! The benches' clock and their interleaved comparison, shared by `benches/compiled_gibbs.rs`
//! and the `ceiling-c` examples (each includes this file with `#[path]`).

/// This thread's CPU time in seconds: on a shared machine the other processes take turns on
/// the cores, and the time they run is not counted (wall time would be).
pub fn cpu() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec through a valid pointer.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 + 1e-9 * ts.tv_nsec as f64
}

/// One engine of an interleaved comparison: its name, the sweeps it runs per round, and one
/// sweep.
pub type Engine<'a> = (&'static str, usize, &'a mut dyn FnMut());

/// `rounds` timings (thread CPU time) of each engine, the engines interleaved within every
/// round so that the load of a shared machine hits all of them alike: atom updates per second
/// of each, from the best round and from the median round.
pub fn interleaved(rounds: usize, updates: usize, engines: &mut [Engine]) -> Vec<(f64, f64)> {
    let mut times = vec![Vec::with_capacity(rounds); engines.len()];
    for _ in 0..rounds {
        for (i, (_, sweeps, f)) in engines.iter_mut().enumerate() {
            let t = cpu();
            for _ in 0..*sweeps {
                f();
            }
            times[i].push((cpu() - t) / *sweeps as f64);
        }
    }
    times
        .iter_mut()
        .map(|t| {
            t.sort_by(f64::total_cmp);
            (updates as f64 / t[0], updates as f64 / t[t.len() / 2])
        })
        .collect()
}

/// Two engines' rates from [`interleaved`] on one line: each one's best / median round in M
/// atom updates/s and their ratios, e.g. `N=1000: generated 200.0 / 190.0 M/s, C 210.0 /
/// 200.0 M/s (best / median); generated/C 0.952 / 0.950`.
#[allow(dead_code)] // The ceiling-c examples' line; the bench prints its own table.
pub fn versus(label: &str, a: &str, b: &str, r: &[(f64, f64)]) -> String {
    let ((ab, am), (bb, bm)) = (r[0], r[1]);
    format!(
        "{label}: {a} {:.1} / {:.1} M/s, {b} {:.1} / {:.1} M/s (best / median); {a}/{b} {:.3} / {:.3}",
        ab / 1e6,
        am / 1e6,
        bb / 1e6,
        bm / 1e6,
        ab / bb,
        am / bm
    )
}
