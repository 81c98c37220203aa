//! Flying a campaign's runs: each run is the `fly` machinery in-process, unpaced; the runs
//! are spread over a rayon pool (work stealing). The calling thread collects the rows,
//! draws the progress and writes a checkpoint of the results every 30 s of wall time.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use rayon::prelude::*;

use super::results::{Outcome, RunRow};
use super::spec::{RunInputs, Spec};
use crate::sim::config::{parse_wind, SimConfig};
use crate::sim::fly::{fly, FlyOptions, FlyReport};

/// The `quadsitl fly …` command that flies `r` alone (the same flight, bit for bit).
pub fn fly_command(spec: &Spec, r: &RunInputs) -> String {
    let path = spec
        .missions
        .get(&r.mission)
        .map_or_else(|| r.mission.clone(), |m| m.path.display().to_string());
    let mut c = format!(
        "quadsitl fly {path} --airframe {} --seed {} --wind {},{},{} --start-time {} --physics-hz {} --timeout {}",
        r.airframe, r.seed, r.wind_speed_m_s, r.wind_from_deg, r.gust_m_s, spec.start_time_s, spec.physics_hz, spec.timeout_s
    );
    for (n, v) in spec.param_names.iter().zip(&r.params) {
        c.push_str(&format!(" --param {n}={v}"));
    }
    c
}

/// The configuration `fly` gets for run `r` (what `fly_command`'s options make).
fn sim_config(spec: &Spec, r: &RunInputs) -> Result<SimConfig, String> {
    let airframe = spec
        .airframes
        .get(&r.airframe)
        .ok_or_else(|| format!("airframe {} not loaded", r.airframe))?;
    let mut cfg = SimConfig::new(airframe.clone());
    if let Some(h) = spec.missions.get(&r.mission).and_then(|m| m.home) {
        cfg.home = h;
    }
    // The same parser as `--wind`, so the re-fly command gives the same wind bit for bit.
    cfg.wind = parse_wind(&format!(
        "{},{},{}",
        r.wind_speed_m_s, r.wind_from_deg, r.gust_m_s
    ))?;
    cfg.seed = r.seed;
    cfg.speedup = 0.0;
    cfg.physics_hz = spec.physics_hz;
    cfg.utc_start_us = spec.start_time_s * 1_000_000;
    Ok(cfg)
}

/// Fly run `r` of `spec`.
pub fn fly_one(spec: &Spec, r: RunInputs) -> RunRow {
    let command = fly_command(spec, &r);
    let result = sim_config(spec, &r).and_then(|cfg| {
        let m = spec
            .missions
            .get(&r.mission)
            .ok_or_else(|| format!("mission {} not loaded", r.mission))?;
        let opts = FlyOptions {
            timeout_s: spec.timeout_s,
            state_log: None,
            fence: m.fence.clone(),
            rally: m.rally.clone(),
            params: spec
                .param_names
                .iter()
                .cloned()
                .zip(r.params.iter().copied())
                .collect(),
        };
        fly(&cfg, m.items.clone(), m.numbers.clone(), opts)
    });
    match result {
        Ok(report) => {
            let outcome = if report.completed && report.landed {
                Outcome::Completed
            } else if report.crashed {
                Outcome::Crashed
            } else {
                match report.failure.as_deref() {
                    Some(f) if f.starts_with("timeout") => Outcome::TimedOut,
                    Some(f) if f.starts_with("disarmed before") => Outcome::Failsafe,
                    _ => Outcome::Failed,
                }
            };
            RunRow {
                inputs: r,
                outcome,
                report,
                command,
            }
        }
        // Not flown (e.g. a parameter refused): every figure 0, the reason in `failure`.
        Err(e) => RunRow {
            inputs: r,
            outcome: Outcome::Failed,
            report: FlyReport {
                completed: false,
                landed: false,
                crashed: false,
                sim_time_s: 0.0,
                wall_time_s: 0.0,
                realtime_factor: 0.0,
                distance_m: 0.0,
                max_cross_track_m: 0.0,
                rms_cross_track_m: 0.0,
                max_alt_error_m: 0.0,
                items_reached: Vec::new(),
                waypoint_miss_m: Vec::new(),
                battery_used_pct: 0.0,
                final_position: [0.0; 3],
                landing_error_m: 0.0,
                failure: Some(e),
            },
            command,
        },
    }
}

/// Progress display: an indicatif bar on a terminal, plain lines every 5 s otherwise.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    total: u64,
    done: u64,
    failures: u64,
    start: Instant,
    last_line: Instant,
}

impl Progress {
    fn new(total: u64) -> Self {
        use std::io::IsTerminal;
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = indicatif::ProgressBar::new(total);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{bar:40} {pos}/{len} runs, {msg}, {per_sec}, ETA {eta}",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            b.set_message("0 failures");
            b
        });
        let now = Instant::now();
        Progress {
            bar,
            total,
            done: 0,
            failures: 0,
            start: now,
            last_line: now,
        }
    }

    fn line(&self) -> String {
        let t = self.start.elapsed().as_secs_f64();
        let rate = if t > 0.0 { self.done as f64 / t } else { 0.0 };
        let eta = if rate > 0.0 {
            (self.total - self.done) as f64 / rate
        } else {
            f64::INFINITY
        };
        format!(
            "campaign: {}/{} runs, {} failures, {:.1} runs/s, ETA {:.0} s",
            self.done, self.total, self.failures, rate, eta
        )
    }

    fn tick(&mut self, failed: bool) {
        self.done += 1;
        self.failures += u64::from(failed);
        if let Some(b) = &self.bar {
            b.inc(1);
            if failed {
                b.set_message(format!("{} failures", self.failures));
            }
        } else if self.last_line.elapsed() >= Duration::from_secs(5) {
            self.last_line = Instant::now();
            eprintln!("{}", self.line());
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
        eprintln!("{}", self.line());
    }
}

/// Fly `todo` on `jobs` threads (0 = every core). Each finished row goes to `rows`;
/// `checkpoint(rows)` runs every 30 s. `stop` ends the campaign early: the runs in flight
/// finish, no new ones start. Returns whether every run of `todo` was flown.
pub fn fly_all(
    spec: &Spec,
    todo: &[u64],
    jobs: usize,
    stop: &AtomicBool,
    rows: &mut Vec<RunRow>,
    checkpoint: &mut dyn FnMut(&[RunRow]) -> Result<(), String>,
) -> Result<bool, String> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| format!("thread pool: {e}"))?;
    let (tx, rx) = mpsc::channel::<RunRow>();
    let mut progress = Progress::new(todo.len() as u64);
    let mut flown = 0usize;
    let mut last_checkpoint = Instant::now();
    std::thread::scope(|s| -> Result<(), String> {
        s.spawn(move || {
            pool.install(|| {
                todo.par_iter()
                    .with_max_len(1)
                    .for_each_with(tx, |tx, &run| {
                        if stop.load(Ordering::Relaxed) {
                            return;
                        }
                        let _ = tx.send(fly_one(spec, spec.inputs(run)));
                    });
            });
        });
        for row in rx {
            progress.tick(row.outcome != Outcome::Completed);
            rows.push(row);
            flown += 1;
            if last_checkpoint.elapsed() >= Duration::from_secs(30) {
                last_checkpoint = Instant::now();
                if let Err(e) = checkpoint(rows) {
                    stop.store(true, Ordering::Relaxed);
                    return Err(e);
                }
            }
        }
        Ok(())
    })?;
    progress.finish();
    Ok(flown == todo.len())
}
