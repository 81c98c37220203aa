//! The summary printed at the end of a campaign: outcomes, pass rate, and the worst runs
//! by cross-track error, altitude error and battery used, each with its seed and the one
//! command that re-flies it.

use serde::Serialize;

use super::results::{Outcome, RunRow};

/// One of the worst runs by some figure.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Worst {
    pub run: u64,
    pub seed: u64,
    pub value: f64,
    pub outcome: &'static str,
    pub command: String,
}

/// The campaign summary (also written as JSON with `--summary-json`).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Summary {
    pub runs: u64,
    pub expected_runs: u64,
    pub completed: u64,
    pub failsafe: u64,
    pub crashed: u64,
    pub timed_out: u64,
    pub failed: u64,
    /// [%] completed runs of those flown.
    pub pass_rate_pct: f64,
    pub worst_cross_track_m: Vec<Worst>,
    pub worst_alt_error_m: Vec<Worst>,
    pub worst_battery_used_pct: Vec<Worst>,
}

/// How many worst runs each list shows.
pub const WORST: usize = 3;

fn worst(rows: &[RunRow], key: fn(&RunRow) -> f64) -> Vec<Worst> {
    let mut v: Vec<&RunRow> = rows.iter().collect();
    // Largest first; ties by run index, so the summary is deterministic.
    v.sort_by(|a, b| {
        key(b)
            .total_cmp(&key(a))
            .then(a.inputs.run.cmp(&b.inputs.run))
    });
    v.into_iter()
        .take(WORST)
        .map(|r| Worst {
            run: r.inputs.run,
            seed: r.inputs.seed,
            value: key(r),
            outcome: r.outcome.as_str(),
            command: r.command.clone(),
        })
        .collect()
}

pub fn summarize(rows: &[RunRow], expected_runs: u64) -> Summary {
    let count = |o: Outcome| rows.iter().filter(|r| r.outcome == o).count() as u64;
    let completed = count(Outcome::Completed);
    Summary {
        runs: rows.len() as u64,
        expected_runs,
        completed,
        failsafe: count(Outcome::Failsafe),
        crashed: count(Outcome::Crashed),
        timed_out: count(Outcome::TimedOut),
        failed: count(Outcome::Failed),
        pass_rate_pct: if rows.is_empty() {
            0.0
        } else {
            100.0 * completed as f64 / rows.len() as f64
        },
        worst_cross_track_m: worst(rows, |r| r.report.max_cross_track_m),
        worst_alt_error_m: worst(rows, |r| r.report.max_alt_error_m),
        worst_battery_used_pct: worst(rows, |r| r.report.battery_used_pct),
    }
}

impl std::fmt::Display for Summary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "runs: {} of {} ({} completed, {} failsafe, {} crashed, {} timed out, {} failed)",
            self.runs,
            self.expected_runs,
            self.completed,
            self.failsafe,
            self.crashed,
            self.timed_out,
            self.failed
        )?;
        writeln!(f, "pass rate: {:.1} %", self.pass_rate_pct)?;
        for (title, unit, list) in [
            ("max cross-track", "m", &self.worst_cross_track_m),
            ("max altitude error", "m", &self.worst_alt_error_m),
            ("battery used", "%", &self.worst_battery_used_pct),
        ] {
            writeln!(f, "worst by {title}:")?;
            for w in list {
                writeln!(
                    f,
                    "  {:9.3} {unit}  run {}  seed {}  {}",
                    w.value, w.run, w.seed, w.outcome
                )?;
                writeln!(f, "      {}", w.command)?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::results::tests::row;

    #[test]
    fn counts_and_orders_the_worst() {
        let mut rows: Vec<RunRow> = (0..5).map(|i| row(i, vec![1], None)).collect();
        rows[3].report.max_cross_track_m = 9.0;
        rows[1].report.max_cross_track_m = 7.0;
        rows[4] = row(4, vec![], Some("vehicle crashed"));
        let s = summarize(&rows, 10);
        assert_eq!(
            (s.runs, s.expected_runs, s.completed, s.crashed),
            (5, 10, 4, 1)
        );
        assert_eq!(s.pass_rate_pct, 80.0);
        let order: Vec<u64> = s.worst_cross_track_m.iter().map(|w| w.run).collect();
        assert_eq!(order, vec![3, 1, 0]);
        assert_eq!(s.worst_cross_track_m[0].seed, 21);
        let text = s.to_string();
        assert!(
            text.contains("pass rate: 80.0 %") && text.contains("quadsitl fly m.plan"),
            "{text}"
        );
    }
}
