//! `quadsitl bench`: the simulation's own speed — vehicles flying (armed, taken off,
//! holding) stepped as fast as the machine allows on all cores, without links.

use std::time::Instant;

use serde::Serialize;

use crate::autopilot::api::VehicleApi;
use crate::autopilot::command::Command;
use crate::sim::clock::SimClock;
use crate::sim::config::SimConfig;
use crate::sim::runner::build_vehicles;
use crate::sim::vehicle::SimVehicle;

/// What `bench` measured.
#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    pub vehicles: u32,
    pub threads: usize,
    /// [s] simulated time per vehicle.
    pub sim_time_s: f64,
    /// [s] wall time of the measured part.
    pub wall_time_s: f64,
    /// Vehicle physics steps per wall second, all vehicles together.
    pub steps_per_s: f64,
    /// Simulated seconds per wall second (of every vehicle at once).
    pub realtime_factor: f64,
    /// [ns] wall time per vehicle step, per core (threads × wall / steps).
    pub ns_per_vehicle_step: f64,
}

/// Fly `cfg.vehicles` vehicles for `seconds` of simulated time, after a 20 s warm-up in
/// which they arm and take off.
pub fn bench(cfg: &SimConfig, seconds: f64) -> BenchReport {
    let mut vehicles = build_vehicles(cfg);
    let (threads, chunk) = crate::sim::runner::thread_split(vehicles.len());
    let hz = cfg.physics_hz;
    let warmup_steps = (20.0 * hz) as u64;
    let steps = (seconds.max(0.001) * hz).round() as u64;
    let wall = std::thread::scope(|scope| {
        let handles: Vec<_> = vehicles
            .chunks_mut(chunk)
            .map(|part| {
                scope.spawn(move || {
                    let mut clock = SimClock::from_rate_hz(hz);
                    let dt = clock.step_s();
                    run_steps(part, &mut clock, dt, warmup_steps, true);
                    let t0 = Instant::now();
                    run_steps(part, &mut clock, dt, steps, false);
                    t0.elapsed().as_secs_f64()
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or(f64::NAN))
            .fold(0.0, f64::max)
    });
    let total_steps = steps as f64 * cfg.vehicles as f64;
    let sim_time_s = steps as f64 / hz;
    BenchReport {
        vehicles: cfg.vehicles,
        threads,
        sim_time_s,
        wall_time_s: wall,
        steps_per_s: total_steps / wall,
        realtime_factor: sim_time_s / wall,
        ns_per_vehicle_step: wall * threads as f64 / total_steps * 1e9,
    }
}

fn run_steps(
    vehicles: &mut [SimVehicle],
    clock: &mut SimClock,
    dt: f64,
    steps: u64,
    takeoff: bool,
) {
    for _ in 0..steps {
        let now = clock.now_us();
        for v in vehicles.iter_mut() {
            v.step(now, dt);
            if takeoff && now.is_multiple_of(100_000) && !v.autopilot.armed() {
                v.refresh_status();
                if v.autopilot.status().armable {
                    let _ = v.autopilot.command(Command::Arm { force: false });
                    let _ = v.autopilot.command(Command::Takeoff {
                        alt_amsl_m: None,
                        yaw_rad: None,
                    });
                }
            }
        }
        clock.tick();
    }
}

/// What `bench --latency` measured: COMMAND_LONG → COMMAND_ACK round trips over UDP
/// loopback against a running simulation, in wall time.
#[derive(Clone, Debug, Serialize)]
pub struct LatencyReport {
    pub vehicles: u32,
    pub speedup: f64,
    /// Commands sent.
    pub samples: u32,
    /// Commands that got no ACK within 1 s.
    pub lost: u32,
    /// [µs] round-trip percentiles and extremes.
    pub p50_us: f64,
    pub p90_us: f64,
    pub p99_us: f64,
    pub max_us: f64,
    pub mean_us: f64,
}

/// Start `run` with `cfg.vehicles` vehicles at `cfg.speedup` whose only link is an
/// `udpout` to a probe socket, wait for vehicle 0's heartbeat, then send `samples`
/// REQUEST_MESSAGE commands to it one at a time, 0–2 ms apart (pseudo-random, so every
/// phase of the physics step is sampled), and time each ACK.
pub fn ack_latency(cfg: &SimConfig, samples: u32) -> Result<LatencyReport, String> {
    use crate::link::probe::Probe;
    use crate::link::LinkSpec;
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;
    use std::time::Duration;

    let mut probe =
        Probe::bind(([127, 0, 0, 1], 0).into()).map_err(|e| format!("probe socket: {e}"))?;
    let addr = probe
        .local_addr()
        .map_err(|e| format!("probe socket: {e}"))?;
    let mut cfg = cfg.clone();
    cfg.links = vec![LinkSpec::UdpOut(addr)];
    let vehicles = build_vehicles(&cfg);
    let shutdown = Arc::new(AtomicBool::new(false));
    let result = std::thread::scope(|scope| {
        let sim = {
            let (cfg, shutdown) = (&cfg, shutdown.clone());
            scope.spawn(move || crate::sim::runner::run(cfg, vehicles, shutdown))
        };
        let measured = (|| {
            let deadline = Instant::now() + Duration::from_secs(10);
            let target = loop {
                if Instant::now() > deadline {
                    return Err("no heartbeat from vehicle 0 within 10 s".to_string());
                }
                if let Some((sysid, from)) = probe.wait_heartbeat(Duration::from_secs(1)) {
                    if sysid == cfg.sysid {
                        break from;
                    }
                }
            };
            let mut rtts = Vec::with_capacity(samples as usize);
            let mut lost = 0u32;
            let mut lcg: u32 = 12_345;
            for _ in 0..samples {
                lcg = lcg.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                std::thread::sleep(Duration::from_micros(u64::from(lcg >> 21)));
                probe.drain();
                match probe.command_rtt(target, cfg.sysid, Duration::from_secs(1)) {
                    Some(d) => rtts.push(d.as_secs_f64() * 1e6),
                    None => lost += 1,
                }
            }
            Ok((rtts, lost))
        })();
        shutdown.store(true, Ordering::SeqCst);
        let ran = sim
            .join()
            .map_err(|_| "simulation thread panicked".to_string())?;
        ran?;
        measured
    });
    let (mut rtts, lost) = result?;
    if rtts.is_empty() {
        return Err(format!("no COMMAND_ACK received ({lost} commands lost)"));
    }
    rtts.sort_by(f64::total_cmp);
    let pct = |p: f64| rtts[((p * rtts.len() as f64).ceil() as usize).clamp(1, rtts.len()) - 1];
    Ok(LatencyReport {
        vehicles: cfg.vehicles,
        speedup: cfg.speedup,
        samples,
        lost,
        p50_us: pct(0.50),
        p90_us: pct(0.90),
        p99_us: pct(0.99),
        max_us: rtts[rtts.len() - 1],
        mean_us: rtts.iter().sum::<f64>() / rtts.len() as f64,
    })
}

/// What `bench --run` measured: the real `run` loop with its links, paced.
#[derive(Clone, Debug, Serialize)]
pub struct RunReport {
    pub vehicles: u32,
    pub threads: usize,
    pub speedup: f64,
    /// [s] simulated time reached (slowest thread) and wall time of the whole run.
    pub sim_time_s: f64,
    pub wall_time_s: f64,
    /// Simulated seconds per wall second over the whole run (1.0 = kept real time at 1×).
    pub achieved_ratio: f64,
    /// Simulation threads whose pacer reported lag (warning + STATUSTEXT).
    pub lagging_threads: usize,
    /// Process CPU (user + system) over the measured window, percent of one core.
    pub cpu_percent: f64,
    pub cpu_percent_per_vehicle: f64,
    /// [core·s per simulated s] process CPU over the whole run divided by the simulated
    /// time reached: the load-independent cost of the N vehicles with their links.
    pub cpu_s_per_sim_s: f64,
    /// Vehicles one free core could keep at 1× at this cost (N / `cpu_s_per_sim_s`).
    pub vehicles_per_core_at_1x: f64,
    /// [MiB] resident set at the end, and [KiB] per vehicle.
    pub rss_mib: f64,
    pub rss_kib_per_vehicle: f64,
}

/// [s] process CPU time (user + system) so far.
fn process_cpu_s() -> f64 {
    #[cfg(unix)]
    {
        // SAFETY: getrusage only writes the struct passed by pointer.
        let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
        if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut ru) } == 0 {
            let tv = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
            return tv(ru.ru_utime) + tv(ru.ru_stime);
        }
    }
    f64::NAN
}

/// [KiB] resident set size of this process (Linux), if known.
fn rss_kib() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmRSS:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// Run `cfg` (its links, or the default multi-vehicle layout when it has none) with the
/// real `run` loop at `cfg.speedup` for `warmup_s` + `seconds` of wall time, measuring CPU
/// over the last `seconds`. The vehicles stay disarmed on the ground, streaming the
/// default telemetry.
pub fn run_bench(cfg: &SimConfig, warmup_s: f64, seconds: f64) -> Result<RunReport, String> {
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;
    use std::time::Duration;

    let vehicles = build_vehicles(cfg);
    let shutdown = Arc::new(AtomicBool::new(false));
    let cpu_start = process_cpu_s();
    let (stats, cpu_s, window_s, rss) = std::thread::scope(|scope| {
        let sim = {
            let shutdown = shutdown.clone();
            scope.spawn(move || crate::sim::runner::run_with_stats(cfg, vehicles, shutdown))
        };
        std::thread::sleep(Duration::from_secs_f64(warmup_s.max(0.0)));
        let (c0, t0) = (process_cpu_s(), Instant::now());
        std::thread::sleep(Duration::from_secs_f64(seconds.max(0.1)));
        let (c1, window) = (process_cpu_s(), t0.elapsed().as_secs_f64());
        let rss = rss_kib();
        shutdown.store(true, Ordering::SeqCst);
        let stats = sim
            .join()
            .map_err(|_| "simulation thread panicked".to_string())?;
        Ok::<_, String>((stats?, c1 - c0, window, rss))
    })?;
    let cpu_total = process_cpu_s() - cpu_start;
    let n = f64::from(cfg.vehicles.max(1));
    let cpu_percent = 100.0 * cpu_s / window_s;
    let cpu_s_per_sim_s = cpu_total / stats.sim_time_s;
    let rss = rss.unwrap_or(f64::NAN);
    Ok(RunReport {
        vehicles: cfg.vehicles,
        threads: stats.threads,
        speedup: cfg.speedup,
        sim_time_s: stats.sim_time_s,
        wall_time_s: stats.wall_time_s,
        achieved_ratio: stats.sim_time_s / stats.wall_time_s,
        lagging_threads: stats.lagging_threads,
        cpu_percent,
        cpu_percent_per_vehicle: cpu_percent / n,
        cpu_s_per_sim_s,
        vehicles_per_core_at_1x: n / cpu_s_per_sim_s,
        rss_mib: rss / 1024.0,
        rss_kib_per_vehicle: rss / n,
    })
}
