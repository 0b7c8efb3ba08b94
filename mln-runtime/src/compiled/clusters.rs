//! Hard clusters: small sets of unknown atoms tied by hard formulas, resampled jointly.

/// Largest set of unknown atoms tied by hard formulas that a generated sampler resamples
/// jointly (the interpreted engine's limit, [`crate::gibbs::MAX_HARD_CLUSTER`]).
pub const MAX_HARD_CLUSTER: usize = crate::gibbs::MAX_HARD_CLUSTER;

/// Groups unknown atoms `0..n` tied by hard groundings (`links`, pairs of atoms of one hard
/// grounding) into connected components; those of 2 to [`MAX_HARD_CLUSTER`] atoms with no block
/// atom (`in_block`) are returned as clusters, with a per-atom membership flag.
pub fn hard_clusters(
    n: usize,
    links: &[(u32, u32)],
    in_block: &[bool],
) -> (Vec<Vec<u32>>, Vec<bool>) {
    let mut parent: Vec<u32> = (0..n as u32).collect();
    fn find(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            p[x as usize] = p[p[x as usize] as usize];
            x = p[x as usize];
        }
        x
    }
    let mut tied = vec![false; n];
    for &(a, b) in links {
        tied[a as usize] = true;
        tied[b as usize] = true;
        let (x, y) = (find(&mut parent, a), find(&mut parent, b));
        if x != y {
            parent[x as usize] = y;
        }
    }
    let mut groups: std::collections::BTreeMap<u32, Vec<u32>> = Default::default();
    for a in 0..n as u32 {
        if tied[a as usize] {
            let r = find(&mut parent, a);
            groups.entry(r).or_default().push(a);
        }
    }
    let mut member = vec![false; n];
    let mut out = Vec::new();
    for (_, g) in groups {
        if g.len() >= 2 && g.len() <= MAX_HARD_CLUSTER && g.iter().all(|&a| !in_block[a as usize]) {
            for &a in &g {
                member[a as usize] = true;
            }
            out.push(g);
        }
    }
    (out, member)
}
