//! Bench-only: the hand-specialised C Gibbs sampler for the smokers model
//! (`../shared/data/bench/ceiling/gibbs.c`, its README says what it does), compiled by this
//! crate's build script and driven through FFI, so that the generated sampler's speed is a
//! ratio to it taken in the same run.
//!
//! The C file is read from the shared data folder at build time and is not part of this tree.
//! Where it or a C compiler is missing, [`unavailable`] says why and [`Gibbs::new`] fails; the
//! crate still builds.
//!
//! [`Gibbs::new`] builds the sampler's structures from a [`Graph`] the way `gibbs.c`'s `main`
//! does (`--variant gather --order degree`): query persons sorted by their number of query
//! neighbours, the evidence neighbours folded into a per-person table base, a CSR of query
//! neighbours, one 64-bit threshold per conditional, byte states, wyrand seeded with the seed,
//! the initial state drawn as `main` draws it. The sweep itself is the C's `sweep_gather`.

/// Why the C ceiling is not compiled in (`None` when it is).
pub fn unavailable() -> Option<&'static str> {
    option_env!("CEILING_C_UNAVAILABLE")
}

/// The path `gibbs.c` was compiled from, when it was.
pub fn source() -> Option<&'static str> {
    option_env!("CEILING_C_SOURCE")
}

/// The C compiler's flags, when the C ceiling is compiled in.
pub fn flags() -> Option<&'static str> {
    option_env!("CEILING_C_FLAGS")
}

/// A smokers workload in the C program's terms: people `0..n`, the ordered `Friends` pairs
/// (symmetric, no self loops, no duplicates) and the people observed to smoke.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Graph {
    /// People.
    pub n: usize,
    /// Ordered pairs `(x, y)` with `Friends(x, y)`.
    pub friends: Vec<(u32, u32)>,
    /// People with `Smokes` observed true.
    pub smokes: Vec<u32>,
}

impl Graph {
    /// The smokers workload of `db` (a database of the smokers model `model`): people by their
    /// index in the `person` domain, the true `Friends` pairs and `Smokes` atoms.
    ///
    /// # Panics
    /// When `model` has no `person` domain or no `Friends` or `Smokes` predicate.
    pub fn from_smokers(
        model: &mln_runtime::syntax::Model,
        db: &mln_runtime::syntax::Database,
    ) -> Graph {
        let person = model
            .domain_id("person")
            .expect("the smokers model has `person`");
        let friends = model
            .predicate_id("Friends")
            .expect("the smokers model has `Friends`");
        let smokes = model
            .predicate_id("Smokes")
            .expect("the smokers model has `Smokes`");
        let mut g = Graph {
            n: db.domain(person).len(),
            ..Default::default()
        };
        for a in &db.true_atoms {
            if a.predicate == friends {
                g.friends.push((a.args[0].0, a.args[1].0));
            } else if a.predicate == smokes {
                g.smokes.push(a.args[0].0);
            }
        }
        g
    }

    /// The C program's input format (what `gen.py` writes): `N n`, `FRIENDS E` and E pairs,
    /// `SMOKES K` and K people, the lists sorted.
    pub fn to_text(&self) -> String {
        let mut f = self.friends.clone();
        f.sort_unstable();
        let mut s = self.smokes.clone();
        s.sort_unstable();
        let mut out = format!("N {}\nFRIENDS {}\n", self.n, f.len());
        for (x, y) in f {
            out.push_str(&format!("{x} {y}\n"));
        }
        out.push_str(&format!("SMOKES {}\n", s.len()));
        for x in s {
            out.push_str(&format!("{x}\n"));
        }
        out
    }
}

/// The C side's view of the structures (`mlnc_view` in `src/shim.c`).
#[repr(C)]
struct View {
    n: i32,
    q: i32,
    rowptr: *mut u32,
    col: *mut u32,
    base: *mut i32,
    ts: *mut u64,
    tc0: u64,
    tc1: u64,
    s: *mut u8,
    c: *mut u8,
    cnt_s: *mut u32,
    cnt_c: *mut u32,
}

#[cfg(c_ceiling)]
unsafe extern "C" {
    fn mlnc_ceiling_sweep_count(v: *const View, rng: *mut u64, sweeps: i32);
    fn mlnc_ceiling_sweep_nocount(v: *const View, rng: *mut u64, sweeps: i32);
    fn mlnc_ceiling_main_count(argc: i32, argv: *const *const std::ffi::c_char) -> i32;
}

/// One chain of the C ceiling on one graph.
pub struct Gibbs {
    n: usize,
    q: usize,
    rowptr: Vec<u32>,
    col: Vec<u32>,
    base: Vec<i32>,
    ts: Vec<u64>,
    tc: [u64; 2],
    s: Vec<u8>,
    c: Vec<u8>,
    cnt_s: Vec<u32>,
    cnt_c: Vec<u32>,
    /// The wyrand state.
    rng: u64,
    /// Counted sweeps since the last [`Gibbs::reset_counts`].
    counted: u64,
}

/// gibbs.c's `rnext` (wyrand).
fn wyrand(s: &mut u64) -> u64 {
    *s = s.wrapping_add(0xa076_1d64_78bd_642f);
    let t = (*s as u128) * ((*s ^ 0xe703_7ed1_a0b4_28db) as u128);
    ((t >> 64) as u64) ^ (t as u64)
}

/// gibbs.c's `thresh`: `P(r < t) = p` for `r` uniform on 64 bits.
fn thresh(p: f64) -> u64 {
    if p <= 0.0 {
        0
    } else if p >= 1.0 {
        u64::MAX
    } else {
        let t = p * 18_446_744_073_709_551_616.0;
        if t >= 18_446_744_073_709_551_615.0 {
            u64::MAX
        } else {
            t as u64
        }
    }
}

fn sigmoid(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

impl Gibbs {
    /// The sampler for `g` with weights `w1` (`Smokes(x) => Cancer(x)`) and `w2`
    /// (`Friends(x,y) => (Smokes(x) <=> Smokes(y))`), seeded with `seed`; an error where the
    /// C ceiling is not compiled in, or the graph breaks the C program's checks (self loop,
    /// asymmetric or duplicate pair, a degree over 250).
    pub fn new(g: &Graph, w1: f64, w2: f64, seed: u64) -> Result<Self, String> {
        if let Some(why) = unavailable() {
            return Err(format!("C ceiling not compiled in: {why}"));
        }
        let n = g.n;
        let mut ev = vec![false; n];
        for &x in &g.smokes {
            *ev.get_mut(x as usize).ok_or("smoker out of range")? = true;
        }
        let mut adj = vec![Vec::new(); n];
        for &(x, y) in &g.friends {
            if x == y {
                return Err("self loop".into());
            }
            if x as usize >= n || y as usize >= n {
                return Err("friend out of range".into());
            }
            adj[x as usize].push(y);
        }
        let mut fw = g.friends.clone();
        let mut bw: Vec<(u32, u32)> = g.friends.iter().map(|&(x, y)| (y, x)).collect();
        fw.sort_unstable();
        bw.sort_unstable();
        if fw != bw {
            return Err("Friends not symmetric".into());
        }
        if fw.windows(2).any(|w| w[0] == w[1]) {
            return Err("duplicate pair".into());
        }
        let deg: Vec<usize> = adj.iter().map(Vec::len).collect();
        let qdeg: Vec<usize> = adj
            .iter()
            .map(|a| a.iter().filter(|&&y| !ev[y as usize]).count())
            .collect();
        // --order degree: query persons by number of query neighbours, then by id.
        let mut qlist: Vec<usize> = (0..n).filter(|&x| !ev[x]).collect();
        qlist.sort_by_key(|&x| (qdeg[x], x));
        let q = qlist.len();
        let mut newid = vec![0u32; n];
        let mut orig = qlist.clone();
        orig.extend((0..n).filter(|&x| ev[x]));
        for (i, &x) in orig.iter().enumerate() {
            newid[x] = i as u32;
        }
        let dmax = deg.iter().copied().max().unwrap_or(0);
        if dmax > 250 {
            return Err("degree too large for uint8 counts".into());
        }
        let (mut rowptr, mut col, mut base) = (Vec::with_capacity(q + 1), Vec::new(), Vec::new());
        for &x in &qlist {
            rowptr.push(col.len() as u32);
            let mut kev = 0i64;
            for &y in &adj[x] {
                if ev[y as usize] {
                    kev += 1;
                } else {
                    col.push(newid[y as usize]);
                }
            }
            base.push((2 * (2 * kev - deg[x] as i64 + dmax as i64)) as i32);
        }
        rowptr.push(col.len() as u32);
        let dm = dmax as i64;
        let mut ts = Vec::with_capacity(2 * (2 * dmax + 1));
        for m in -dm..=dm {
            for cv in 0..2 {
                let l = 2.0 * w2 * m as f64 + w1 * (cv as f64 - 1.0);
                ts.push(thresh(sigmoid(l)));
            }
        }
        let tc = [thresh(0.5), thresh(sigmoid(w1))];
        let mut rng = seed;
        let s = (0..q).map(|_| (wyrand(&mut rng) >> 63) as u8).collect();
        let c = (0..n).map(|_| (wyrand(&mut rng) >> 63) as u8).collect();
        Ok(Gibbs {
            n,
            q,
            rowptr,
            col,
            base,
            ts,
            tc,
            s,
            c,
            cnt_s: vec![0; q],
            cnt_c: vec![0; n],
            rng,
            counted: 0,
        })
    }

    /// Atom updates per sweep: the unknown `Smokes` and every `Cancer`.
    pub fn updates_per_sweep(&self) -> usize {
        self.q + self.n
    }

    fn view(&mut self) -> View {
        View {
            n: self.n as i32,
            q: self.q as i32,
            rowptr: self.rowptr.as_mut_ptr(),
            col: self.col.as_mut_ptr(),
            base: self.base.as_mut_ptr(),
            ts: self.ts.as_mut_ptr(),
            tc0: self.tc[0],
            tc1: self.tc[1],
            s: self.s.as_mut_ptr(),
            c: self.c.as_mut_ptr(),
            cnt_s: self.cnt_s.as_mut_ptr(),
            cnt_c: self.cnt_c.as_mut_ptr(),
        }
    }

    /// `sweeps` sweeps with marginal counting in the loop (gibbs.c built without `NOCOUNT`).
    pub fn sweep(&mut self, sweeps: u32) {
        self.run(sweeps, true);
        self.counted += sweeps as u64;
    }

    /// `sweeps` sweeps without counting (gibbs.c built with `-DNOCOUNT`).
    pub fn sweep_nocount(&mut self, sweeps: u32) {
        self.run(sweeps, false);
    }

    #[cfg(c_ceiling)]
    fn run(&mut self, sweeps: u32, count: bool) {
        let v = self.view();
        let sweeps = sweeps.min(i32::MAX as u32) as i32;
        // SAFETY: `new` built every array as gibbs.c's `main` does, and they outlive the call:
        // `rowptr` has q + 1 nondecreasing entries ending at `col.len()`, every `col` entry is a
        // query id < q, a table index `base[i] + 4 * sum + c[i]` is at most `4 * dmax + 1 <
        // ts.len()` (the sum counts at most the query neighbours, base folds the rest), `c`
        // and `cnt_c` have n entries, `s` and `cnt_s` q; counters wrap as unsigned ints.
        unsafe {
            if count {
                mlnc_ceiling_sweep_count(&v, &mut self.rng, sweeps);
            } else {
                mlnc_ceiling_sweep_nocount(&v, &mut self.rng, sweeps);
            }
        }
    }

    #[cfg(not(c_ceiling))]
    fn run(&mut self, _: u32, _: bool) {
        let _ = (self.view(), self.rng);
        unreachable!("Gibbs::new fails without the C ceiling");
    }

    /// Forgets the marginal counts (e.g. after burn-in).
    pub fn reset_counts(&mut self) {
        self.cnt_s.iter_mut().for_each(|c| *c = 0);
        self.cnt_c.iter_mut().for_each(|c| *c = 0);
        self.counted = 0;
    }

    /// Mean marginal of the query `Smokes` atoms and of the `Cancer` atoms over the counted
    /// sweeps (what the C program prints as `mean marginal`).
    pub fn mean_marginals(&self) -> (f64, f64) {
        let t = self.counted.max(1) as f64;
        let ms: f64 = self.cnt_s.iter().map(|&c| c as f64).sum();
        let mc: f64 = self.cnt_c.iter().map(|&c| c as f64).sum();
        (ms / t / self.q.max(1) as f64, mc / t / self.n.max(1) as f64)
    }
}

/// Runs the C program itself (its `main`, built with counting) with `args` after the program
/// name, e.g. `["data.txt", "20000", "--order", "degree"]`: it prints its own timings. The exit
/// code, or an error where the C ceiling is not compiled in.
pub fn run_main(args: &[&str]) -> Result<i32, String> {
    if let Some(why) = unavailable() {
        return Err(format!("C ceiling not compiled in: {why}"));
    }
    run_main_inner(args)
}

#[cfg(c_ceiling)]
fn run_main_inner(args: &[&str]) -> Result<i32, String> {
    use std::ffi::CString;
    let owned: Vec<CString> = std::iter::once("gibbs")
        .chain(args.iter().copied())
        .map(|a| CString::new(a).map_err(|e| e.to_string()))
        .collect::<Result<_, _>>()?;
    let mut argv: Vec<*const std::ffi::c_char> = owned.iter().map(|a| a.as_ptr()).collect();
    argv.push(std::ptr::null());
    // SAFETY: argv is a null-terminated array of `owned.len()` NUL-terminated strings that
    // outlive the call, as C's `main` expects; the program only reads them. Its stdout is C's
    // own buffer: flushed here so that its lines come out before later Rust output.
    let rc = unsafe {
        let rc = mlnc_ceiling_main_count(owned.len() as i32, argv.as_ptr());
        libc_fflush_all();
        rc
    };
    Ok(rc)
}

#[cfg(c_ceiling)]
unsafe fn libc_fflush_all() {
    unsafe extern "C" {
        fn fflush(f: *mut std::ffi::c_void) -> i32;
    }
    // SAFETY: fflush(NULL) flushes every open output stream.
    unsafe {
        fflush(std::ptr::null_mut());
    }
}

#[cfg(not(c_ceiling))]
fn run_main_inner(_: &[&str]) -> Result<i32, String> {
    unreachable!("run_main checks availability")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A ring of 6 people (both directions), person 0 a smoker.
    fn ring() -> Graph {
        let mut friends = Vec::new();
        for x in 0..6u32 {
            friends.push((x, (x + 1) % 6));
            friends.push(((x + 1) % 6, x));
        }
        Graph {
            n: 6,
            friends,
            smokes: vec![0],
        }
    }

    #[test]
    fn the_input_format_is_gen_py_s() {
        let g = Graph {
            n: 3,
            friends: vec![(1, 0), (0, 1)],
            smokes: vec![2],
        };
        assert_eq!(g.to_text(), "N 3\nFRIENDS 2\n0 1\n1 0\nSMOKES 1\n2\n");
    }

    #[test]
    fn bad_graphs_are_refused() {
        let mut g = ring();
        g.friends.pop();
        assert!(Gibbs::new(&g, 0.6, 1.5, 1).is_err());
        let mut g = ring();
        g.friends.push((2, 2));
        assert!(Gibbs::new(&g, 0.6, 1.5, 1).is_err());
    }

    #[test]
    fn the_structures_fold_the_evidence() {
        let Ok(m) = Gibbs::new(&ring(), 0.6, 1.5, 1) else {
            assert!(unavailable().is_some());
            return;
        };
        // 5 query persons; persons 1 and 5 have one query neighbour each, the others two.
        assert_eq!(m.q, 5);
        assert_eq!(m.rowptr, vec![0, 1, 2, 4, 6, 8]);
        assert_eq!(m.updates_per_sweep(), 11);
        // dmax 2; person 1 (first): kev 1, deg 2 -> base 2 * (2 - 2 + 2).
        assert_eq!(m.base[0], 4);
        assert_eq!(m.ts.len(), 10);
        assert!(m.col.iter().all(|&j| (j as usize) < m.q));
    }

    #[test]
    fn the_c_chain_matches_the_exact_marginal_of_an_isolated_cancer() {
        // With no friends, Cancer of a smoker is true with sigmoid(w1).
        let g = Graph {
            n: 2,
            friends: vec![],
            smokes: vec![0],
        };
        let Ok(mut m) = Gibbs::new(&g, 0.6, 1.5, 7) else {
            assert!(unavailable().is_some());
            return;
        };
        m.sweep(100);
        m.reset_counts();
        m.sweep(40_000);
        // Mean of Cancer over both people: (sigmoid(w1) + P(C | S unknown)) / 2, where the
        // unknown smoker is true w.p. sigmoid-mixture: exact by enumerating S, C of person 1.
        let w1: f64 = 0.6;
        // Person 1: weight exp(w1 * [S => C]) over 4 worlds.
        let z = 3.0 * w1.exp() + 1.0;
        let pc1 = 2.0 * w1.exp() / z;
        let ps1 = (w1.exp() + 1.0) / z;
        let (ms, mc) = m.mean_marginals();
        assert!((ms - ps1).abs() < 0.01, "{ms} vs {ps1}");
        assert!((mc - (sigmoid(w1) + pc1) / 2.0).abs() < 0.01, "{mc}");
    }
}
