//! Simulated time and its pacing against the wall clock.
//!
//! The simulation clock is an integer count of microseconds, advanced in fixed physics
//! steps, so the same inputs give the same times bit for bit. Everything else (control
//! stages, telemetry, protocol timeouts) reads it. Only [`Pacer`] looks at the wall clock,
//! to decide how long to sleep, and [`host_utc_at_start_us`], once, for the default of
//! the simulated UTC clock (`--start-time`): simulated UTC = that start + simulated time.

use std::sync::OnceLock;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// [µs since the UNIX epoch] the host's wall clock when this was first called — the
/// process start, as the CLI calls it first thing — and the same value every call after,
/// so every vehicle of the process shares one UTC start. 0 if the host clock is before
/// 1970.
pub fn host_utc_at_start_us() -> u64 {
    static START: OnceLock<u64> = OnceLock::new();
    *START.get_or_init(|| {
        SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| u64::try_from(d.as_micros()).unwrap_or(u64::MAX))
    })
}

/// The process's one simulation clock.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SimClock {
    now_us: u64,
    step_us: u64,
}

impl SimClock {
    /// A clock at t = 0 advancing `step_us` [µs] per physics step (≥ 1).
    pub fn new(step_us: u64) -> Self {
        Self {
            now_us: 0,
            step_us: step_us.max(1),
        }
    }

    /// A clock for a physics rate [Hz]; the step is rounded to whole microseconds.
    pub fn from_rate_hz(rate_hz: f64) -> Self {
        let step = if rate_hz.is_finite() && rate_hz > 0.0 {
            (1e6 / rate_hz).round()
        } else {
            1000.0
        };
        Self::new(step.clamp(1.0, 1e6) as u64)
    }

    /// [µs] current simulated time.
    pub fn now_us(&self) -> u64 {
        self.now_us
    }

    /// [s] current simulated time.
    pub fn now_s(&self) -> f64 {
        self.now_us as f64 * 1e-6
    }

    /// [µs] the fixed physics step.
    pub fn step_us(&self) -> u64 {
        self.step_us
    }

    /// [s] the fixed physics step.
    pub fn step_s(&self) -> f64 {
        self.step_us as f64 * 1e-6
    }

    /// Advance one physics step.
    pub fn tick(&mut self) {
        self.now_us += self.step_us;
    }
}

/// Paces simulated time against the wall clock at a fixed ratio (`--speedup`).
///
/// The simulation never takes bigger steps to catch up: when the machine cannot keep
/// the ratio, simulated time simply runs slower, and [`Pacer::lagging`] reports the
/// achieved ratio once.
#[derive(Debug)]
pub struct Pacer {
    /// Simulated seconds per wall second; `None` = as fast as possible.
    speedup: Option<f64>,
    wall_start: Instant,
    sim_start_us: u64,
    lag_reported: bool,
    /// Wall time measured over the last check window, for the achieved-ratio report.
    window_wall: Instant,
    window_sim_us: u64,
}

/// How far behind the wall clock (scaled) the simulation may fall before the pacer
/// re-anchors and reports lag [s of wall time].
const LAG_REANCHOR_S: f64 = 0.25;

impl Pacer {
    /// `speedup` ≤ 0 or non-finite means "as fast as possible".
    pub fn new(speedup: f64, sim_now_us: u64) -> Self {
        let now = Instant::now();
        Self {
            speedup: (speedup.is_finite() && speedup > 0.0).then_some(speedup),
            wall_start: now,
            sim_start_us: sim_now_us,
            lag_reported: false,
            window_wall: now,
            window_sim_us: sim_now_us,
        }
    }

    /// The configured ratio, `None` when unpaced.
    pub fn speedup(&self) -> Option<f64> {
        self.speedup
    }

    /// Wall instant at which simulated time `sim_us` is due.
    fn due(&self, sim_us: u64, speedup: f64) -> Instant {
        let sim_s = sim_us.saturating_sub(self.sim_start_us) as f64 * 1e-6;
        self.wall_start + Duration::from_secs_f64(sim_s / speedup)
    }

    /// How long the caller may run before simulated time `sim_us` is due: `None` when it
    /// is due already (or unpaced), else the wait.
    pub fn wait_for(&self, sim_us: u64) -> Option<Duration> {
        let speedup = self.speedup?;
        let due = self.due(sim_us, speedup);
        let now = Instant::now();
        (due > now).then(|| due - now)
    }

    /// Call after simulating up to `sim_us`. If the simulation has fallen more than
    /// a quarter second (wall) behind, re-anchor (the simulation slows down instead of
    /// stepping faster) and return the achieved ratio the first time this happens.
    pub fn lagging(&mut self, sim_us: u64) -> Option<f64> {
        let speedup = self.speedup?;
        let now = Instant::now();
        let due = self.due(sim_us, speedup);
        if now <= due || (now - due).as_secs_f64() < LAG_REANCHOR_S {
            return None;
        }
        let wall = (now - self.window_wall).as_secs_f64();
        let achieved = if wall > 0.0 {
            sim_us.saturating_sub(self.window_sim_us) as f64 * 1e-6 / wall
        } else {
            speedup
        };
        self.wall_start = now;
        self.sim_start_us = sim_us;
        self.window_wall = now;
        self.window_sim_us = sim_us;
        if self.lag_reported {
            None
        } else {
            self.lag_reported = true;
            Some(achieved)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clock_counts_whole_steps() {
        let mut c = SimClock::from_rate_hz(1000.0);
        assert_eq!(c.step_us(), 1000);
        for _ in 0..2500 {
            c.tick();
        }
        assert_eq!(c.now_us(), 2_500_000);
        assert_eq!(c.now_s(), 2.5);
        assert_eq!(SimClock::from_rate_hz(f64::NAN).step_us(), 1000);
        assert_eq!(SimClock::from_rate_hz(400.0).step_us(), 2500);
    }

    #[test]
    fn host_utc_start_is_read_once() {
        let a = host_utc_at_start_us();
        // After 2020-01-01 and the same on every call.
        assert!(a > 1_577_836_800_000_000, "{a}");
        assert_eq!(host_utc_at_start_us(), a);
    }

    #[test]
    fn unpaced_never_waits() {
        let p = Pacer::new(0.0, 0);
        assert_eq!(p.speedup(), None);
        assert_eq!(p.wait_for(u64::MAX / 2), None);
    }

    #[test]
    fn paced_waits_in_proportion_to_speedup() {
        let p = Pacer::new(2.0, 0);
        // 10 simulated seconds at 2x are due 5 wall seconds from start.
        let w = p.wait_for(10_000_000).expect("should wait");
        assert!(w > Duration::from_secs_f64(4.9) && w <= Duration::from_secs(5));
        // the start instant itself is already due
        assert_eq!(p.wait_for(0), None);
    }
}
