//! Mixed-radix counting: every combination of values `0..sizes[i]`, last position fastest.
//! The one enumeration behind the closed-world block check of the grounder and of the
//! generated samplers, and the learner's groundings.

/// Counts through every combination of `0..sizes[0]` × … × `0..sizes[n-1]`, last position
/// fastest. With no positions there is one (empty) combination; with an empty range, none.
///
/// ```
/// use mln_runtime::odometer::Odometer;
/// let mut o = Odometer::new(vec![2, 3]);
/// let mut seen = Vec::new();
/// while let Some(digits) = o.next() {
///     seen.push(digits.to_vec());
/// }
/// assert_eq!(seen.len(), 6);
/// assert_eq!((seen[1].clone(), seen[3].clone()), (vec![0, 1], vec![1, 0]));
/// ```
#[derive(Clone, Debug)]
pub struct Odometer {
    sizes: Vec<usize>,
    digits: Vec<u32>,
    started: bool,
    done: bool,
}

impl Odometer {
    /// An odometer over `sizes`, before its first combination.
    pub fn new(sizes: Vec<usize>) -> Self {
        Odometer {
            digits: vec![0; sizes.len()],
            sizes,
            started: false,
            done: false,
        }
    }

    /// The number of combinations (`None` if it overflows `usize`).
    pub fn total(&self) -> Option<usize> {
        self.sizes.iter().try_fold(1usize, |t, &n| t.checked_mul(n))
    }

    /// The next combination, or `None` once every one has been visited (at once if a range is
    /// empty). Not an `Iterator`: the digits are lent, not copied.
    #[allow(clippy::should_implement_trait)]
    pub fn next(&mut self) -> Option<&[u32]> {
        if self.done {
            return None;
        }
        if !self.started {
            self.started = true;
            self.done = self.sizes.contains(&0);
            return (!self.done).then_some(&self.digits[..]);
        }
        for pos in (0..self.digits.len()).rev() {
            self.digits[pos] += 1;
            if (self.digits[pos] as usize) < self.sizes[pos] {
                return Some(&self.digits);
            }
            self.digits[pos] = 0;
        }
        self.done = true;
        None
    }
}

/// Predicates with more blocks than this are not checked by [`closed_block_without_value`]
/// (the check would cost more than the inference it protects).
pub const MAX_CHECKED_BLOCKS: usize = 10_000_000;

/// The closed-world block check: for a `!` predicate with argument domain sizes `sizes` and
/// block argument `block`, the first block (the other arguments, in odometer order) for which
/// `has_value(args)` is false, as its arguments with `args[block] == 0`. `None` if every block
/// has its value, or if there are more than [`MAX_CHECKED_BLOCKS`] blocks (unchecked).
pub fn closed_block_without_value(
    sizes: &[usize],
    block: usize,
    mut has_value: impl FnMut(&[u32]) -> bool,
) -> Option<Vec<u32>> {
    let mut sizes = sizes.to_vec();
    sizes[block] = 1;
    let mut odometer = Odometer::new(sizes);
    if odometer.total().is_none_or(|t| t > MAX_CHECKED_BLOCKS) {
        return None;
    }
    while let Some(args) = odometer.next() {
        if !has_value(args) {
            return Some(args.to_vec());
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn all(sizes: Vec<usize>) -> Vec<Vec<u32>> {
        let mut o = Odometer::new(sizes);
        let mut out = Vec::new();
        while let Some(d) = o.next() {
            out.push(d.to_vec());
        }
        assert!(o.next().is_none(), "stays exhausted");
        out
    }

    #[test]
    fn counts_last_position_fastest() {
        let got = all(vec![2, 1, 3]);
        let want: Vec<Vec<u32>> = (0..2)
            .flat_map(|a| (0..3).map(move |c| vec![a, 0, c]))
            .collect();
        assert_eq!(got, want);
        assert_eq!(all(vec![]), vec![Vec::<u32>::new()]);
        assert!(all(vec![3, 0, 2]).is_empty());
    }

    #[test]
    fn block_check_finds_the_first_missing_block() {
        // sizes (2, 3, 4), block argument 1: blocks are (a, c) pairs.
        let missing = closed_block_without_value(&[2, 3, 4], 1, |k| k != [1, 0, 2]);
        assert_eq!(missing, Some(vec![1, 0, 2]));
        let mut visited = 0;
        assert_eq!(
            closed_block_without_value(&[2, 3, 4], 1, |_| {
                visited += 1;
                true
            }),
            None
        );
        assert_eq!(visited, 8);
        // An empty domain has no blocks; too many blocks are not checked.
        assert_eq!(closed_block_without_value(&[0, 3], 1, |_| false), None);
        assert_eq!(
            closed_block_without_value(&[5000, 5000, 2], 2, |_| false),
            None
        );
    }
}
