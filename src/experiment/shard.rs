//! `--shard I/M`: one task of a job array runs the items whose position `k` (in the run's own
//! order) has `k % M == I`. Parsed once, by clap, into a [`Shard`] that cannot be out of range.
use crate::error::{Error, Result};

use std::fmt;
use std::str::FromStr;

/// Shard `index` of `count` (`0 <= index < count`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Shard {
    index: usize,
    count: usize,
}

impl Shard {
    /// The whole run, as one process runs it.
    pub(crate) const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Shard `index` of `count`, or why not.
    pub(crate) fn new(index: usize, count: usize) -> Result<Self> {
        if count == 0 || index >= count {
            return Err(Error::config(format!(
                "--shard must be I/M with 0 <= I < M (got {index}/{count})"
            )));
        }
        Ok(Self { index, count })
    }

    pub(crate) fn index(self) -> usize {
        self.index
    }

    /// Whether this is the whole run (no `--shard`, or `0/1`).
    pub(crate) fn is_whole(self) -> bool {
        self.count == 1
    }

    /// Whether the item at position `k` is this shard's.
    pub(crate) fn owns(self, k: usize) -> bool {
        k % self.count == self.index
    }

    /// This shard's items of `all`, by position.
    pub(crate) fn pick<T>(self, all: impl IntoIterator<Item = T>) -> Vec<T> {
        all.into_iter()
            .enumerate()
            .filter(|(k, _)| self.owns(*k))
            .map(|(_, t)| t)
            .collect()
    }

    /// The shard that owns position `k`.
    pub(crate) fn owner_of(self, k: usize) -> Shard {
        Shard {
            index: k % self.count,
            count: self.count,
        }
    }
}

impl Default for Shard {
    fn default() -> Self {
        Self::WHOLE
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self> {
        let bad = || Error::config(format!("--shard must be I/M with 0 <= I < M (got `{s}`)"));
        let (i, m) = s.split_once('/').ok_or_else(bad)?;
        let i: usize = i.trim().parse().map_err(|_| bad())?;
        let m: usize = m.trim().parse().map_err(|_| bad())?;
        Shard::new(i, m).map_err(|_| bad())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_i_of_m_and_refuses_the_rest() {
        assert_eq!("1/4".parse::<Shard>().unwrap(), Shard::new(1, 4).unwrap());
        assert_eq!("0/1".parse::<Shard>().unwrap(), Shard::WHOLE);
        for bad in ["4/4", "1/0", "x/2", "1", "-1/2", "1/2/3"] {
            let e = bad.parse::<Shard>().unwrap_err();
            assert!(e.to_string().contains(bad), "{bad}: {e}");
        }
    }

    #[test]
    fn the_shards_of_a_run_split_it_without_overlap() {
        let all: Vec<usize> = (0..10).collect();
        let mut seen: Vec<usize> = (0..3)
            .flat_map(|i| Shard::new(i, 3).unwrap().pick(all.clone()))
            .collect();
        seen.sort_unstable();
        assert_eq!(seen, all);
        assert_eq!(Shard::new(1, 3).unwrap().pick(all), [1, 4, 7]);
        assert_eq!(Shard::new(0, 3).unwrap().owner_of(5).to_string(), "2/3");
    }
}
