//! A deterministic part of a list of jobs (trials, world files, bench rows),
//! so that one large campaign can run as N separate processes on a cluster
//! engine (a Kubernetes Indexed Job, a Slurm array) and be merged after.
//!
//! Shard `I/N` takes the items whose position `p` (0-based, in the list's own
//! deterministic order) has `p mod N == I − 1`, as cargo-nextest's
//! `--partition count:I/N` does: the shards are disjoint, together they are
//! the whole list, and they differ in size by at most one item. Round robin
//! rather than contiguous blocks, because lists are often sorted by size
//! (Table I by k, a sweep by N) and blocks would give one shard all the
//! large items.

use std::fmt;
use std::str::FromStr;

/// Shard `index` of `count` (1-based, as the command line writes it).
/// Invariant: `1 ≤ index ≤ count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    index: usize,
    count: usize,
}

impl Shard {
    /// The whole list as one shard.
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// Shard `index` of `count`, or why not.
    pub fn new(index: usize, count: usize) -> Result<Shard, String> {
        if count == 0 {
            return Err("the shard count N in I/N must be at least 1".into());
        }
        if index == 0 || index > count {
            return Err(format!(
                "shard {index}/{count}: I must be between 1 and {count} (shards count from 1)"
            ));
        }
        Ok(Shard { index, count })
    }

    /// The shard's number, from 1.
    pub fn index(self) -> usize {
        self.index
    }

    /// How many shards there are.
    pub fn count(self) -> usize {
        self.count
    }

    /// Whether the item at `position` (0-based) belongs to this shard.
    pub fn holds(self, position: usize) -> bool {
        position % self.count == self.index - 1
    }

    /// This shard's items of `items`, in their order.
    pub fn select<T>(self, items: impl IntoIterator<Item = T>) -> Vec<T> {
        items
            .into_iter()
            .enumerate()
            .filter(|&(p, _)| self.holds(p))
            .map(|(_, item)| item)
            .collect()
    }
}

impl FromStr for Shard {
    type Err = String;

    /// `I/N`, e.g. `2/3`. A cluster engine's 0-based task index `i` is
    /// shard `i+1/N`; the deploy scripts add the one.
    fn from_str(text: &str) -> Result<Shard, String> {
        let usage =
            || format!("`{text}` is not a shard: write I/N, e.g. 1/3 (shards count from 1)");
        let (i, n) = text.trim().split_once('/').ok_or_else(usage)?;
        let i: usize = i.trim().parse().map_err(|_| usage())?;
        let n: usize = n.trim().parse().map_err(|_| usage())?;
        Shard::new(i, n)
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::Shard;
    use proptest::prelude::*;

    #[test]
    fn parses_and_refuses() {
        assert_eq!("2/3".parse::<Shard>(), Ok(Shard::new(2, 3).unwrap()));
        assert_eq!(" 1 / 1 ".parse::<Shard>(), Ok(Shard::WHOLE));
        for bad in ["0/3", "4/3", "1/0", "3", "a/b", "1/2/3", "-1/2", ""] {
            assert!(bad.parse::<Shard>().is_err(), "{bad} accepted");
        }
        assert_eq!(Shard::new(2, 5).unwrap().to_string(), "2/5");
    }

    proptest! {
        /// The shards of a list are disjoint, cover it, keep its order and
        /// differ in size by at most one.
        #[test]
        fn shards_partition_the_list(len in 0usize..200, count in 1usize..12) {
            let items: Vec<usize> = (0..len).collect();
            let parts: Vec<Vec<usize>> = (1..=count)
                .map(|i| Shard::new(i, count).unwrap().select(items.iter().copied()))
                .collect();
            let mut all: Vec<usize> = parts.concat();
            all.sort_unstable();
            prop_assert_eq!(&all, &items);
            for p in &parts {
                prop_assert!(p.windows(2).all(|w| w[0] < w[1]));
            }
            let sizes: Vec<usize> = parts.iter().map(Vec::len).collect();
            prop_assert!(sizes.iter().max().unwrap() - sizes.iter().min().unwrap() <= 1);
        }
    }
}
