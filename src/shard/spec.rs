//! `--shard I/N`: which runs a shard holds.

use std::ops::Range;

/// Shard `index` of `count` (`--shard I/N`, 0 ≤ I < N).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ShardSpec {
    pub index: usize,
    pub count: usize,
}

impl ShardSpec {
    /// The whole study as one shard (a run without `--shard`).
    pub const WHOLE: ShardSpec = ShardSpec { index: 0, count: 1 };

    /// Parses `I/N`.
    pub fn parse(text: &str) -> Result<ShardSpec, String> {
        let bad = || format!("--shard {text}: expected I/N with 0 ≤ I < N (e.g. 0/4)");
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count || count > 1_000_000 {
            return Err(bad());
        }
        Ok(ShardSpec { index, count })
    }

    /// The shard's runs among `runs`: a fixed partition of 0..runs into `count` contiguous
    /// ranges whose sizes differ by at most one.
    pub fn range(self, runs: usize) -> Range<usize> {
        let at = |i: usize| ((i as u128 * runs as u128) / self.count as u128) as usize;
        at(self.index)..at(self.index + 1)
    }

    /// The shard's folder name, `shard-I-of-N`.
    pub fn dir_name(self) -> String {
        format!("shard-{}-of-{}", self.index, self.count)
    }

    pub(super) fn from_dir_name(name: &str) -> Option<ShardSpec> {
        let rest = name.strip_prefix("shard-")?;
        let (i, n) = rest.split_once("-of-")?;
        let spec = ShardSpec {
            index: i.parse().ok()?,
            count: n.parse().ok()?,
        };
        (spec.index < spec.count).then_some(spec)
    }
}

impl std::fmt::Display for ShardSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}
