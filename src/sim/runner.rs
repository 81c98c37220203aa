//! `quadsitl run`: N vehicles on one simulation clock, each with its own links, stepped
//! on as many threads as the machine has cores, paced against the wall clock.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use crate::autopilot::vehicle::severity;
use crate::link::{LinkConfig, LinkSpec, VehicleLink};
use crate::sim::clock::{Pacer, SimClock};
use crate::sim::config::SimConfig;
use crate::sim::vehicle::SimVehicle;

/// The PX4 SITL default links: GCS on 14550, API (MAVSDK) on 14540.
pub fn default_links() -> Vec<LinkSpec> {
    vec![
        LinkSpec::UdpOut(([127, 0, 0, 1], 14550).into()),
        LinkSpec::UdpOut(([127, 0, 0, 1], 14540).into()),
    ]
}

/// ArduPilot SITL's default links: MAVProxy / Mission Planner connect to TCP 5760;
/// telemetry also goes to the GCS ports 14550 and 14551 (MAVProxy's usual `--out`s).
pub fn default_links_ardupilot() -> Vec<LinkSpec> {
    vec![
        LinkSpec::TcpIn(([0, 0, 0, 0], 5760).into()),
        LinkSpec::UdpOut(([127, 0, 0, 1], 14550).into()),
        LinkSpec::UdpOut(([127, 0, 0, 1], 14551).into()),
    ]
}

/// The links of vehicle `i` (CONTRACT.md): an `udpout` destination is shared except the
/// default API port, which is offset by `i` (PX4 multi-vehicle layout); an `udpin` port
/// is offset by `i`.
pub fn links_of(specs: &[LinkSpec], defaults: bool, i: u32) -> Vec<LinkSpec> {
    specs
        .iter()
        .map(|s| match s {
            LinkSpec::UdpOut(a) if defaults && a.port() == 14540 => {
                let mut a = *a;
                a.set_port(a.port().wrapping_add(i as u16));
                LinkSpec::UdpOut(a)
            }
            LinkSpec::UdpOut(a) => LinkSpec::UdpOut(*a),
            LinkSpec::UdpIn(a) => {
                let mut a = *a;
                a.set_port(a.port().wrapping_add(i as u16));
                LinkSpec::UdpIn(a)
            }
            LinkSpec::TcpIn(a) => {
                let mut a = *a;
                if a.port() != 0 {
                    a.set_port(a.port().wrapping_add(i as u16));
                }
                LinkSpec::TcpIn(a)
            }
            LinkSpec::TcpOut(a) => LinkSpec::TcpOut(*a),
        })
        .collect()
}

/// System id of vehicle `i`: `sysid + i`, wrapping within 1..=255 past 255 vehicles
/// (MAVLink has one byte for it; each vehicle still has its own API port, so a client
/// on that port talks to exactly one vehicle).
pub fn sysid_of(sysid: u8, i: u32) -> u8 {
    let first = u32::from(sysid.max(1)) - 1;
    ((first + i) % 255 + 1) as u8
}

/// How `n` vehicles are spread over the cores: the thread count (one per core, at most
/// one per vehicle, at least one) and the vehicles per thread.
pub fn thread_split(n: usize) -> (usize, usize) {
    let threads = std::thread::available_parallelism()
        .map(|c| c.get())
        .unwrap_or(1)
        .min(n)
        .max(1);
    (threads, n.div_ceil(threads).max(1))
}

/// Build the vehicles of `cfg` (without links).
pub fn build_vehicles(cfg: &SimConfig) -> Vec<SimVehicle> {
    (0..cfg.vehicles)
        .map(|i| {
            let mut v = SimVehicle::new(
                &cfg.airframe,
                cfg.home_of(i),
                cfg.plant_config(i),
                sysid_of(cfg.sysid, i),
            );
            v.autopilot.set_utc_start_us(cfg.utc_start_us);
            v.set_sole_vehicle(cfg.vehicles == 1);
            v
        })
        .collect()
}

/// Raise the soft limit on open files to the hard limit: every vehicle link is one UDP
/// socket, so 1,000 vehicles with two links need more than the usual 1,024.
fn raise_open_file_limit() {
    #[cfg(unix)]
    {
        let mut lim = libc::rlimit {
            rlim_cur: 0,
            rlim_max: 0,
        };
        // SAFETY: getrlimit/setrlimit only read and write the struct passed by pointer.
        unsafe {
            if libc::getrlimit(libc::RLIMIT_NOFILE, &mut lim) == 0 && lim.rlim_cur < lim.rlim_max {
                lim.rlim_cur = lim.rlim_max;
                if libc::setrlimit(libc::RLIMIT_NOFILE, &lim) != 0 {
                    tracing::warn!("could not raise the open-file limit");
                }
            }
        }
    }
}

/// Serve MAVLink until `shutdown` is set. Returns an error message if a link cannot open.
pub fn run(
    cfg: &SimConfig,
    vehicles: Vec<SimVehicle>,
    shutdown: Arc<AtomicBool>,
) -> Result<(), String> {
    run_with_stats(cfg, vehicles, shutdown).map(|_| ())
}

/// What a [`run_with_stats`] achieved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunStats {
    /// Simulation threads used.
    pub threads: usize,
    /// [s] simulated time reached by the slowest thread.
    pub sim_time_s: f64,
    /// [s] wall time the threads ran.
    pub wall_time_s: f64,
    /// Threads whose pacer reported that it could not keep the speedup.
    pub lagging_threads: usize,
}

/// [`run`], returning how far the simulation got.
pub fn run_with_stats(
    cfg: &SimConfig,
    mut vehicles: Vec<SimVehicle>,
    shutdown: Arc<AtomicBool>,
) -> Result<RunStats, String> {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .thread_name("quadsitl-io")
        .enable_all()
        .build()
        .map_err(|e| format!("cannot start the I/O runtime: {e}"))?;
    raise_open_file_limit();
    let defaults = cfg.links.is_empty();
    let specs = if defaults {
        match cfg.autopilot {
            crate::link::Autopilot::Px4 => default_links(),
            crate::link::Autopilot::ArduPilot => default_links_ardupilot(),
        }
    } else {
        cfg.links.clone()
    };
    for (i, v) in vehicles.iter_mut().enumerate() {
        let lc = LinkConfig {
            sysid: v.sysid,
            links: links_of(&specs, defaults, i as u32),
        };
        let mut link = VehicleLink::open(&lc, rt.handle()).map_err(|e| {
            format!(
                "vehicle {} (sysid {}): cannot open links {:?}: {e}",
                i, v.sysid, lc.links
            )
        })?;
        link.set_autopilot(cfg.autopilot, 0);
        if let Some(key) = cfg.signing_key {
            link.set_signing_key(key, cfg.utc_start_us);
        }
        v.link = Some(link);
    }
    {
        let shutdown = shutdown.clone();
        rt.spawn(async move {
            wait_for_signal().await;
            shutdown.store(true, Ordering::SeqCst);
        });
    }
    tracing::info!(
        "{} vehicle(s), sysid {}.., {:?}, speedup {}",
        vehicles.len(),
        cfg.sysid,
        specs,
        if cfg.speedup > 0.0 {
            cfg.speedup.to_string()
        } else {
            "max".into()
        }
    );
    let (_, chunk) = thread_split(vehicles.len());
    let wall0 = std::time::Instant::now();
    let ends: Vec<(u64, bool)> = std::thread::scope(|scope| {
        let handles: Vec<_> = vehicles
            .chunks_mut(chunk)
            .enumerate()
            .map(|(t, part)| {
                let shutdown = shutdown.clone();
                let (hz, speedup) = (cfg.physics_hz, cfg.speedup);
                std::thread::Builder::new()
                    .name(format!("quadsitl-sim-{t}"))
                    .spawn_scoped(scope, move || step_loop(part, hz, speedup, &shutdown))
                    .expect("spawning a simulation thread")
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or((0, true)))
            .collect()
    });
    let wall_time_s = wall0.elapsed().as_secs_f64();
    rt.shutdown_timeout(Duration::from_millis(200));
    Ok(RunStats {
        threads: ends.len(),
        sim_time_s: ends.iter().map(|e| e.0).min().unwrap_or(0) as f64 * 1e-6,
        wall_time_s,
        lagging_threads: ends.iter().filter(|e| e.1).count(),
    })
}

/// Below this wait the pacer does not park the thread: the park would overshoot it.
const MIN_PARK: Duration = Duration::from_micros(50);

/// Step `vehicles` on one thread until shutdown, paced at `speedup`. Returns the
/// simulated time reached [µs] and whether the pacer reported lag.
///
/// Between steps the thread parks until the next step is due; an inbound datagram
/// unparks it (the links' receive tasks hold this thread's handle) and is handled at
/// once at the simulated instant of the next step, so a command is answered within
/// microseconds instead of waiting for the next step's wall-clock slot. Simulated time
/// never runs ahead of that instant, and without a client nothing wakes the thread early.
fn step_loop(
    vehicles: &mut [SimVehicle],
    physics_hz: f64,
    speedup: f64,
    shutdown: &AtomicBool,
) -> (u64, bool) {
    let mut lagged = false;
    let mut clock = SimClock::from_rate_hz(physics_hz);
    let mut pacer = Pacer::new(speedup, 0);
    let dt = clock.step_s();
    let me = std::thread::current();
    // QUADSITL_NO_WAKE=1 keeps the old behaviour (answer at the next step's wall-clock
    // slot), for the A/B figure in docs/performance.md.
    let wake = std::env::var_os("QUADSITL_NO_WAKE").is_none();
    for v in vehicles.iter().filter(|_| wake) {
        if let Some(link) = v.link.as_ref() {
            link.set_waker(me.clone());
        }
    }
    // Load: the share of wall time this thread spends stepping, over 0.25 s windows.
    let mut window = std::time::Instant::now();
    let mut busy = Duration::ZERO;
    while !shutdown.load(Ordering::Relaxed) {
        let now = clock.now_us();
        let t0 = std::time::Instant::now();
        for v in vehicles.iter_mut() {
            v.step(now, dt);
        }
        busy += t0.elapsed();
        if vehicles.iter().any(|v| v.shutdown_requested) {
            // MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN param1 = 2 (single vehicle): end the run
            // as PX4 SITL does ("Exiting NOW.", exit status 0).
            shutdown.store(true, Ordering::SeqCst);
        }
        let span = window.elapsed();
        if span >= Duration::from_millis(250) {
            let load = (busy.as_secs_f64() / span.as_secs_f64()).clamp(0.0, 1.0);
            for v in vehicles.iter_mut() {
                v.load = load;
            }
            window = std::time::Instant::now();
            busy = Duration::ZERO;
        }
        clock.tick();
        let mut waited = false;
        while let Some(wait) = pacer.wait_for(clock.now_us()) {
            waited = true;
            if wait <= MIN_PARK || shutdown.load(Ordering::Relaxed) {
                break;
            }
            std::thread::park_timeout(wait);
            let next = clock.now_us();
            for v in vehicles.iter_mut() {
                v.poll_if_pending(next);
            }
        }
        if waited {
            continue;
        }
        if let Some(achieved) = pacer.lagging(clock.now_us()) {
            lagged = true;
            let text = format!(
                "Simulation cannot keep --speedup {speedup}: running at {achieved:.1}x real time"
            );
            tracing::warn!("{text}");
            for v in vehicles.iter_mut() {
                v.autopilot.report(severity::WARNING, text.clone());
            }
        }
    }
    (clock.now_us(), lagged)
}

async fn wait_for_signal() {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{signal, SignalKind};
        let mut term = match signal(SignalKind::terminate()) {
            Ok(s) => s,
            Err(_) => {
                let _ = tokio::signal::ctrl_c().await;
                return;
            }
        };
        tokio::select! {
            _ = tokio::signal::ctrl_c() => {}
            _ = term.recv() => {}
        }
    }
    #[cfg(not(unix))]
    {
        let _ = tokio::signal::ctrl_c().await;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sysids_count_up_and_wrap_within_1_to_255() {
        assert_eq!(sysid_of(1, 0), 1);
        assert_eq!(sysid_of(1, 2), 3);
        assert_eq!(sysid_of(1, 254), 255);
        assert_eq!(sysid_of(1, 255), 1);
        assert_eq!(sysid_of(250, 10), 5);
        assert_eq!(sysid_of(0, 0), 1, "0 is broadcast, never a vehicle");
    }

    #[test]
    fn multi_vehicle_ports_follow_the_px4_layout() {
        let l = links_of(&default_links(), true, 3);
        assert_eq!(
            l,
            vec![
                LinkSpec::UdpOut(([127, 0, 0, 1], 14550).into()),
                LinkSpec::UdpOut(([127, 0, 0, 1], 14543).into()),
            ]
        );
        let user = [LinkSpec::UdpIn(([0, 0, 0, 0], 15000).into())];
        assert_eq!(
            links_of(&user, false, 2),
            vec![LinkSpec::UdpIn(([0, 0, 0, 0], 15002).into())]
        );
    }
}
