//! `quadsitl campaign SPEC.toml --out FILE.parquet`: many seeded `fly` runs described by
//! a spec (fixed values, a grid, random draws), flown in parallel in this process, one
//! Parquet row each, and a summary at the end. `--shard K/N` flies a deterministic slice
//! (runs with `run % N == K - 1`) for a distributed driver (tools/campaign_dask.py);
//! `--resume` skips the runs already in the output.

pub mod results;
pub mod runner;
pub mod spec;
pub mod summary;

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// A shard `K/N` (1 <= K <= N).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub k: u64,
    pub n: u64,
}

impl Shard {
    pub const ALL: Shard = Shard { k: 1, n: 1 };

    /// Parse `K/N`.
    pub fn parse(s: &str) -> Result<Shard, String> {
        let bad = || format!("--shard {s:?}: expected K/N with 1 <= K <= N, e.g. 1/4");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (k, n): (u64, u64) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if n == 0 || k == 0 || k > n {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }

    pub fn contains(&self, run: u64) -> bool {
        run % self.n == self.k - 1
    }
}

/// What `quadsitl campaign` was asked.
pub struct CampaignArgs {
    pub spec: PathBuf,
    pub out: PathBuf,
    pub shard: Shard,
    /// Worker threads; 0 = one per core.
    pub jobs: usize,
    pub resume: bool,
    pub summary_json: Option<PathBuf>,
}

/// How a campaign ended.
#[derive(Debug, PartialEq, Eq)]
pub enum CampaignEnd {
    /// Every run of the shard is in the output.
    Done,
    /// Stopped (Ctrl-C) with the finished runs written.
    Interrupted,
    /// The spec (or `--resume` against another spec's output) was refused: exit 2.
    BadSpec(String),
    /// I/O or another error: exit 1.
    Error(String),
}

/// Run a campaign; the summary goes to stdout, progress to stderr.
pub fn run(a: &CampaignArgs, stop: Arc<AtomicBool>) -> CampaignEnd {
    let spec = match spec::load(&a.spec) {
        Ok(s) => s,
        Err(e) => return CampaignEnd::BadSpec(e.0),
    };
    let mut rows = Vec::new();
    if a.resume && a.out.exists() {
        match results::read(&a.out, &spec.param_names) {
            Ok((r, fp)) if fp == Some(spec.fingerprint) => rows = r,
            Ok(_) => {
                return CampaignEnd::BadSpec(format!(
                    "--resume: {} was written for another spec (or another version of {})",
                    a.out.display(),
                    a.spec.display()
                ))
            }
            Err(e) => return CampaignEnd::Error(format!("--resume: {e}")),
        }
    } else if a.out.exists() && !a.resume {
        tracing::info!(
            "{} exists: overwriting (use --resume to continue it)",
            a.out.display()
        );
    }
    let done: std::collections::HashSet<u64> = rows.iter().map(|r| r.inputs.run).collect();
    let todo: Vec<u64> = (0..spec.runs())
        .filter(|r| a.shard.contains(*r) && !done.contains(r))
        .collect();
    let expected = (0..spec.runs()).filter(|r| a.shard.contains(*r)).count() as u64;
    if !done.is_empty() {
        eprintln!(
            "campaign: resuming, {} runs already in {}",
            done.len(),
            a.out.display()
        );
    }
    let write = |rows: &[results::RunRow]| -> Result<(), String> {
        let mut sorted = rows.to_vec();
        sorted.sort_by_key(|r| r.inputs.run);
        results::write(&a.out, &sorted, &spec.param_names, spec.fingerprint)
    };
    let mut checkpoint = |rows: &[results::RunRow]| write(rows);
    let complete = match runner::fly_all(&spec, &todo, a.jobs, &stop, &mut rows, &mut checkpoint) {
        Ok(c) => c,
        Err(e) => return CampaignEnd::Error(e),
    };
    if let Err(e) = write(&rows) {
        return CampaignEnd::Error(e);
    }
    rows.sort_by_key(|r| r.inputs.run);
    let s = summary::summarize(&rows, expected);
    print!("{s}");
    println!("results: {}", a.out.display());
    if let Some(p) = &a.summary_json {
        let json = serde_json::to_string_pretty(&s).map_err(|e| e.to_string());
        if let Err(e) = json
            .and_then(|j| std::fs::write(p, j + "\n").map_err(|e| format!("{}: {e}", p.display())))
        {
            return CampaignEnd::Error(e);
        }
    }
    if complete {
        CampaignEnd::Done
    } else {
        eprintln!(
            "campaign: stopped; {} of {expected} runs written; continue with --resume",
            rows.len()
        );
        CampaignEnd::Interrupted
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_runs() {
        assert_eq!(Shard::parse("2/3"), Ok(Shard { k: 2, n: 3 }));
        for bad in ["0/3", "4/3", "1/0", "1", "a/b", ""] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
        let shards: Vec<Shard> = (1..=3).map(|k| Shard { k, n: 3 }).collect();
        for run in 0..30 {
            assert_eq!(shards.iter().filter(|s| s.contains(run)).count(), 1);
        }
        assert!((0..30).all(|r| Shard::ALL.contains(r)));
    }
}
