//! Splitting a sweep across machines: shard `K/N` (1-based) owns the points whose index
//! `i` has `i mod N = K − 1`, so every point has exactly one owner and the shards' costs
//! stay even when cost varies along an axis.

use serde::{Deserialize, Serialize};

/// One shard of a sweep.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Which shard, 1..=count.
    pub index: usize,
    /// How many shards.
    pub count: usize,
}

/// The most shards a sweep may be split into.
pub const MAX_SHARDS: usize = 100_000;

impl Shard {
    /// The whole sweep, unsharded.
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// Parses `K/N` with 1 ≤ K ≤ N; errors name `what` (the argument or variable).
    pub fn parse(text: &str, what: &str) -> Result<Self, String> {
        let bad = || format!("{what} {text}: expected K/N with 1 <= K <= N <= {MAX_SHARDS}");
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let (index, count): (usize, usize) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if index == 0 || index > count || count > MAX_SHARDS {
            return Err(bad());
        }
        Ok(Self { index, count })
    }

    /// The shard a scheduler gives this process, from its environment: a SLURM job array
    /// (`SLURM_ARRAY_TASK_ID` with `SLURM_ARRAY_TASK_COUNT`, counting from
    /// `SLURM_ARRAY_TASK_MIN`), or a Kubernetes Indexed Job (`JOB_COMPLETION_INDEX`, from
    /// 0, with the count in `TWINLAB_SHARDS`); `None` outside both.
    pub fn from_env(var: impl Fn(&str) -> Option<String>) -> Result<Option<Self>, String> {
        let number = |name: &str| -> Result<Option<usize>, String> {
            var(name)
                .map(|v| {
                    v.trim()
                        .parse::<usize>()
                        .map_err(|_| format!("{name}={v}: not a whole number"))
                })
                .transpose()
        };
        if let Some(id) = number("SLURM_ARRAY_TASK_ID")? {
            let count = match number("SLURM_ARRAY_TASK_COUNT")? {
                Some(c) => c,
                None => {
                    let (min, max) = (
                        number("SLURM_ARRAY_TASK_MIN")?,
                        number("SLURM_ARRAY_TASK_MAX")?,
                    );
                    match (min, max) {
                        (Some(a), Some(b)) if b >= a => b - a + 1,
                        _ => return Err(
                            "SLURM_ARRAY_TASK_ID is set without SLURM_ARRAY_TASK_COUNT or MIN/MAX"
                                .into(),
                        ),
                    }
                }
            };
            let min = number("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let index = id.checked_sub(min).map(|k| k + 1).ok_or_else(|| {
                format!("SLURM_ARRAY_TASK_ID={id} is below SLURM_ARRAY_TASK_MIN={min}")
            })?;
            return Self::parse(&format!("{index}/{count}"), "SLURM array task").map(Some);
        }
        if let Some(i) = number("JOB_COMPLETION_INDEX")? {
            let count = number("TWINLAB_SHARDS")?.ok_or_else(|| {
                "JOB_COMPLETION_INDEX is set: give the shard count in TWINLAB_SHARDS (the Job's completions)".to_string()
            })?;
            return Self::parse(&format!("{}/{count}", i + 1), "Indexed Job").map(Some);
        }
        Ok(None)
    }

    /// Whether the point of index `point` is this shard's.
    pub fn owns(&self, point: usize) -> bool {
        point % self.count == self.index - 1
    }

    /// Whether this is the whole sweep.
    pub fn is_whole(&self) -> bool {
        self.count == 1
    }

    /// The file-name tag of this shard: `shard-K-of-N`.
    pub fn tag(&self) -> String {
        format!("shard-{}-of-{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn env(pairs: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let m: HashMap<String, String> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        move |k| m.get(k).cloned()
    }

    #[test]
    fn every_point_has_exactly_one_shard() {
        for n in 1..6 {
            for point in 0..50 {
                let owners = (1..=n)
                    .filter(|&k| Shard { index: k, count: n }.owns(point))
                    .count();
                assert_eq!(owners, 1);
            }
        }
    }

    #[test]
    fn shards_come_from_the_argument_or_the_scheduler() {
        assert_eq!(
            Shard::parse("2/3", "--shard").unwrap(),
            Shard { index: 2, count: 3 }
        );
        for bad in ["0/3", "4/3", "3", "a/b", "1/0"] {
            assert!(Shard::parse(bad, "--shard").unwrap_err().contains(bad));
        }
        // SLURM's 0-based task id against its array's minimum (count or max), then the
        // 0-based completion index of a Kubernetes indexed job with the shard count.
        let cases: [(&[(&str, &str)], Shard); 3] = [
            (
                &[
                    ("SLURM_ARRAY_TASK_ID", "5"),
                    ("SLURM_ARRAY_TASK_COUNT", "4"),
                    ("SLURM_ARRAY_TASK_MIN", "2"),
                ],
                Shard { index: 4, count: 4 },
            ),
            (
                &[
                    ("SLURM_ARRAY_TASK_ID", "0"),
                    ("SLURM_ARRAY_TASK_MIN", "0"),
                    ("SLURM_ARRAY_TASK_MAX", "2"),
                ],
                Shard { index: 1, count: 3 },
            ),
            (
                &[("JOB_COMPLETION_INDEX", "2"), ("TWINLAB_SHARDS", "3")],
                Shard { index: 3, count: 3 },
            ),
        ];
        for (vars, shard) in cases {
            assert_eq!(Shard::from_env(env(vars)).unwrap(), Some(shard), "{vars:?}");
        }
        assert!(Shard::from_env(env(&[("JOB_COMPLETION_INDEX", "2")]))
            .unwrap_err()
            .contains("TWINLAB_SHARDS"));
        assert_eq!(Shard::from_env(env(&[])).unwrap(), None);
    }
}
