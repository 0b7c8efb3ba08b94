//! The hand-specialised sampler for exactly the smokers model: the ceiling.
//!
//! Evidence is folded into per-atom constants; each unknown `Smokes` atom keeps the adjacency
//! of its *unknown* friends only (atoms renumbered by degree); every log-odds an atom can have
//! is known in advance, so an update is one table lookup of a precomputed threshold against one
//! random draw.
use mln_runtime::Rng;

pub struct Smokers {
    /// Unknown `Smokes` values, by degree order.
    s: Vec<u8>,
    /// `Cancer` of the person behind each unknown `Smokes` atom (same order).
    c_unknown_smoker: Vec<u8>,
    /// `Cancer` of the people whose `Smokes` is observed true / false.
    c_known: Vec<u8>,
    known_true: usize,
    /// CSR adjacency over unknown `Smokes` atoms: a friend appears twice, once per grounding
    /// (`Friends(x, y)` and `Friends(y, x)` both hold).
    start: Vec<u32>,
    adj: Vec<u32>,
    /// Per unknown `Smokes` atom: where its thresholds start; entry `2k + cancer` for `k`
    /// true unknown friends.
    tbase: Vec<u32>,
    table: Vec<u64>,
    /// `P(Cancer | Smokes)` thresholds for Smokes false / true.
    cancer: [u64; 2],
}

fn thr(d: f64) -> u64 {
    mln_runtime::compiled::threshold(d)
}

impl Smokers {
    /// `friends[i]`: friend list of person `i` (symmetric); `smokes[i]`: `Some(v)` if observed.
    pub fn new(friends: &[Vec<u32>], smokes: &[Option<bool>], w1: f64, w2: f64) -> Self {
        let n = friends.len();
        let mut unknown: Vec<u32> = (0..n as u32)
            .filter(|&i| smokes[i as usize].is_none())
            .collect();
        let deg = |i: u32| {
            friends[i as usize]
                .iter()
                .filter(|&&j| smokes[j as usize].is_none())
                .count()
        };
        unknown.sort_by_key(|&i| std::cmp::Reverse(deg(i)));
        let mut slot = vec![u32::MAX; n];
        for (k, &i) in unknown.iter().enumerate() {
            slot[i as usize] = k as u32;
        }
        let (mut start, mut adj, mut tbase, mut table) =
            (vec![0u32], Vec::new(), Vec::new(), Vec::new());
        for &i in &unknown {
            // Both groundings Friends(i, j) and Friends(j, i) hold for a symmetric pair.
            let mut constant = -w1; // Cancer false; the table adds w1 back when true
            let mut d_unknown = 0u32;
            for &j in &friends[i as usize] {
                match smokes[j as usize] {
                    Some(v) => constant += 2.0 * if v { w2 } else { -w2 },
                    None => {
                        adj.push(slot[j as usize]);
                        adj.push(slot[j as usize]);
                        d_unknown += 2;
                    }
                }
            }
            start.push(adj.len() as u32);
            tbase.push(table.len() as u32);
            for k in 0..=d_unknown {
                let d = constant + w2 * (2.0 * k as f64 - d_unknown as f64);
                table.push(thr(d)); // Cancer false
                table.push(thr(d + w1)); // Cancer true
            }
        }
        let known_true = smokes.iter().filter(|s| **s == Some(true)).count();
        let known = smokes.iter().filter(|s| s.is_some()).count();
        Smokers {
            s: vec![0; unknown.len()],
            c_unknown_smoker: vec![0; unknown.len()],
            c_known: vec![0; known],
            known_true,
            start,
            adj,
            tbase,
            table,
            cancer: [thr(0.0), thr(w1)],
        }
    }

    /// Unknown atoms: atom updates per sweep.
    pub fn unknown_atoms(&self) -> usize {
        2 * self.s.len() + self.c_known.len()
    }

    #[inline(never)]
    pub fn sweep(&mut self, rng: &mut Rng) {
        for u in 0..self.s.len() {
            let (lo, hi) = (self.start[u] as usize, self.start[u + 1] as usize);
            let mut k = 0u32;
            for &j in &self.adj[lo..hi] {
                k += self.s[j as usize] as u32;
            }
            let t = self.table
                [self.tbase[u] as usize + 2 * k as usize + self.c_unknown_smoker[u] as usize];
            self.s[u] = (rng.next_u64() < t) as u8;
        }
        for u in 0..self.s.len() {
            let t = self.cancer[self.s[u] as usize];
            self.c_unknown_smoker[u] = (rng.next_u64() < t) as u8;
        }
        let kt = self.known_true;
        for (i, c) in self.c_known.iter_mut().enumerate() {
            *c = (rng.next_u64() < self.cancer[(i < kt) as usize]) as u8;
        }
    }
}

/// The ceiling's inputs from the smokers database: the friend lists and the observed `Smokes`.
pub fn from_database(
    model: &mln_runtime::syntax::Model,
    db: &mln_runtime::syntax::Database,
) -> Smokers {
    let person = model.domain_id("person").unwrap();
    let n = db.domain(person).len();
    let friends_p = model.predicate_id("Friends").unwrap();
    let smokes_p = model.predicate_id("Smokes").unwrap();
    let mut friends = vec![Vec::new(); n];
    let mut smokes = vec![None; n];
    for a in &db.true_atoms {
        if a.predicate == friends_p {
            friends[a.args[0].index()].push(a.args[1].0);
        } else if a.predicate == smokes_p {
            smokes[a.args[0].index()] = Some(true);
        }
    }
    Smokers::new(&friends, &smokes, 0.646696, 1.519900)
}
