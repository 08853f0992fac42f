//! Shards: `--shard K/N` runs the units whose index is `K-1` modulo `N`;
//! `--shard slurm` reads K and N from a SLURM array task's environment.

use anyhow::{bail, Context, Result};

/// `K/N`: run units whose index is `K-1` modulo `N`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 1-based shard number.
    pub k: u64,
    /// Number of shards.
    pub n: u64,
}

impl Shard {
    /// Parses `K/N` with `1 <= K <= N`, or `slurm`: the shard of this task
    /// of a SLURM array job ([`Shard::from_slurm`]).
    pub fn parse_arg(text: &str) -> Result<Self> {
        if text.trim() == "slurm" {
            return Shard::from_slurm(|k| std::env::var(k).ok());
        }
        Shard::parse(text)
    }

    /// The shard of a SLURM array task: `K = SLURM_ARRAY_TASK_ID -
    /// SLURM_ARRAY_TASK_MIN + 1` of `N = SLURM_ARRAY_TASK_COUNT` (an array
    /// `--array=1-N` gives shard `ID/N`); the array must be contiguous.
    /// `var` reads the environment.
    pub fn from_slurm(var: impl Fn(&str) -> Option<String>) -> Result<Self> {
        let get = |name: &str| -> Result<u64> {
            let v = var(name).with_context(|| {
                format!("--shard slurm: {name} is not set (not a task of a SLURM array job); give --shard K/N instead")
            })?;
            v.trim().parse().map_err(|_| anyhow::anyhow!("--shard slurm: {name} = {v:?} is not a task number"))
        };
        let (id, count) = (get("SLURM_ARRAY_TASK_ID")?, get("SLURM_ARRAY_TASK_COUNT")?);
        let min = if var("SLURM_ARRAY_TASK_MIN").is_some() { get("SLURM_ARRAY_TASK_MIN")? } else { 1 };
        if min > 1 {
            bail!(
                "--shard slurm: the array starts at task {min} (a part of an array, or a task resubmitted alone): it cannot tell its shard; give --shard {id}/N"
            );
        }
        if let Some(max) = var("SLURM_ARRAY_TASK_MAX") {
            let max: u64 = max
                .trim()
                .parse()
                .map_err(|_| anyhow::anyhow!("--shard slurm: SLURM_ARRAY_TASK_MAX = {max:?} is not a task number"))?;
            if max.checked_sub(min).and_then(|d| d.checked_add(1)) != Some(count) {
                bail!("--shard slurm: the array {min}-{max} has {count} tasks, not one per id: use a contiguous --array=1-N");
            }
        }
        if count == 0 || id < min || id - min >= count {
            bail!("--shard slurm: task {id} is not in the array's {count} tasks from {min}");
        }
        Ok(Shard { k: id - min + 1, n: count })
    }

    /// Parses `K/N` with `1 <= K <= N`.
    pub fn parse(text: &str) -> Result<Self> {
        let bad = || anyhow::anyhow!("--shard `{text}`: must be K/N with 1 <= K <= N, e.g. 1/2");
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let (k, n): (u64, u64) = (k.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
        if k == 0 || n == 0 || k > n {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }

    /// `K/N`.
    pub fn text(&self) -> String {
        format!("{}/{}", self.k, self.n)
    }

    /// Whether unit `index` belongs to this shard.
    pub fn owns(&self, index: u64) -> bool {
        index % self.n == self.k - 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env<'a>(pairs: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |k| pairs.iter().find(|(n, _)| *n == k).map(|(_, v)| v.to_string())
    }

    #[test]
    fn slurm_array_tasks_are_shards() {
        let full = |id: &str| {
            Shard::from_slurm(env(&[
                ("SLURM_ARRAY_TASK_ID", id),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
                ("SLURM_ARRAY_TASK_MIN", "1"),
                ("SLURM_ARRAY_TASK_MAX", "4"),
            ]))
        };
        assert_eq!(full("3").unwrap(), Shard { k: 3, n: 4 });
        assert!(full("5").is_err());
        let zero_based = Shard::from_slurm(env(&[
            ("SLURM_ARRAY_TASK_ID", "0"),
            ("SLURM_ARRAY_TASK_COUNT", "2"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_MAX", "1"),
        ]));
        assert_eq!(zero_based.unwrap(), Shard { k: 1, n: 2 });
        // A task resubmitted alone (--array=3) cannot tell N.
        let alone = Shard::from_slurm(env(&[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "1"),
            ("SLURM_ARRAY_TASK_MIN", "3"),
            ("SLURM_ARRAY_TASK_MAX", "3"),
        ]));
        assert!(alone.unwrap_err().to_string().contains("--shard 3/N"));
        let stepped = Shard::from_slurm(env(&[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "2"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "3"),
        ]));
        assert!(stepped.unwrap_err().to_string().contains("contiguous"));
        assert!(Shard::from_slurm(env(&[])).unwrap_err().to_string().contains("SLURM_ARRAY_TASK_ID is not set"));
    }
}
