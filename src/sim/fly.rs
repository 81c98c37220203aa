//! `quadsitl fly`: a mission flown headless on the on-board autopilot, with a JSON report.
//!
//! The sequence is what a ground-station script does: wait until armable, arm, start the
//! mission (which takes off into it), follow it, and — if the mission ends without
//! landing — return and land. The flight is measured against the plan from ground truth.

use std::io::Write;
use std::time::Instant;

use serde::Serialize;

use crate::autopilot::api::VehicleApi;
use crate::autopilot::command::{Command, CommandResult};
use crate::autopilot::control::FlightTask;
use crate::autopilot::mission::{MissionFrame, MissionItem};
use crate::autopilot::status::{Event, FlightMode, LandedState, MissionState};
use crate::sim::clock::{Pacer, SimClock};
use crate::sim::config::SimConfig;
use crate::sim::vehicle::SimVehicle;
use crate::Vec3;

/// What `fly` prints (CONTRACT.md "Reports", plus accuracy figures).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FlyReport {
    pub completed: bool,
    pub landed: bool,
    pub crashed: bool,
    pub sim_time_s: f64,
    pub wall_time_s: f64,
    pub realtime_factor: f64,
    /// [m] flown path length (ground truth).
    pub distance_m: f64,
    /// [m] largest distance from the leg being flown (3-D, straight-line legs).
    pub max_cross_track_m: f64,
    /// [m] RMS of that distance.
    pub rms_cross_track_m: f64,
    /// [m] largest deviation of the altitude AMSL from the plan's (linear between the
    /// items' altitudes) while cruising, more than 10 m from either end of a leg.
    pub max_alt_error_m: f64,
    /// Items reached, numbered as the file numbers them, in order, repeats included.
    pub items_reached: Vec<u32>,
    /// [m] closest approach to each positional item reached, in the same order.
    pub waypoint_miss_m: Vec<f64>,
    pub battery_used_pct: f64,
    /// [lat_deg, lon_deg, alt_amsl_m] ground truth at the end.
    pub final_position: [f64; 3],
    /// [m] horizontal distance from home at the end.
    pub landing_error_m: f64,
    /// Why the flight ended, when it did not complete.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
}

/// Options of one headless flight.
pub struct FlyOptions {
    /// Give up after this much simulated time [s].
    pub timeout_s: f64,
    /// Write the ground-truth state every 10 ms of sim time here (for determinism checks).
    pub state_log: Option<Box<dyn Write>>,
    /// Fence and rally items to load before the mission (a `.plan`'s `geoFence`,
    /// `rallyPoints`): the geofence monitor and returns use them.
    pub fence: Vec<MissionItem>,
    pub rally: Vec<MissionItem>,
    /// Parameters set (NAME, value) before arming, as a ground station would.
    pub params: Vec<(String, f64)>,
}

/// A polyline segment `a → b` with what the per-step distance needs precomputed.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Segment {
    a: Vec3,
    b: Vec3,
    ab: Vec3,
    /// 1 / |ab|² (0 for a degenerate segment).
    inv_len2: f64,
}

impl Segment {
    fn new(a: Vec3, b: Vec3) -> Self {
        let ab = b - a;
        let len2 = ab.norm_squared();
        Segment {
            a,
            b,
            ab,
            inv_len2: if len2 > 0.0 { 1.0 / len2 } else { 0.0 },
        }
    }

    /// Squared distance [m²] from `p` to the segment (the square root is taken once, for
    /// the report: this runs every physics step).
    fn distance2(&self, p: &Vec3) -> f64 {
        (self.a + self.ab * self.along(p) - p).norm_squared()
    }

    /// Where `p` projects onto the segment, 0 at `a` .. 1 at `b`.
    fn along(&self, p: &Vec3) -> f64 {
        ((p - self.a).dot(&self.ab) * self.inv_len2).clamp(0.0, 1.0)
    }
}

/// Fly `items` (numbered `numbers` in the file) on vehicle 0 of `cfg`.
pub fn fly(
    cfg: &SimConfig,
    items: Vec<MissionItem>,
    numbers: Vec<u32>,
    mut opts: FlyOptions,
) -> Result<FlyReport, String> {
    let wall_start = Instant::now();
    let mut v = SimVehicle::new(&cfg.airframe, cfg.home, cfg.plant_config(0), cfg.sysid);
    v.autopilot.set_utc_start_us(cfg.utc_start_us);
    v.autopilot.load_fence_and_rally(&opts.fence, &opts.rally)?;
    for (name, value) in &opts.params {
        v.autopilot
            .set_param(name, *value)
            .map_err(|e| format!("--param {name}={value}: {e}"))?;
    }
    if let Err((seq, e)) = v.autopilot.replace_mission(items.clone()) {
        let n = numbers
            .get(usize::from(seq))
            .copied()
            .unwrap_or(u32::from(seq));
        return Err(format!("mission item {n}: {e}"));
    }
    let mut clock = SimClock::from_rate_hz(cfg.physics_hz);
    let pacer = Pacer::new(cfg.speedup, 0);
    let dt = clock.step_s();
    let timeout_us = (opts.timeout_s.max(0.0) * 1e6) as u64;
    let home_frame = crate::geo::LocalFrame::new(cfg.home);

    let mut phase = Phase::WaitArmable;
    let mut failure = None;
    let mut items_reached = Vec::new();
    let mut waypoint_miss_m = Vec::new();
    let mut closest: Option<f64> = None;
    let mut distance_m = 0.0;
    // [m²] largest squared distance from the polyline.
    let mut max_xt2: f64 = 0.0;
    let (mut sum_xt2, mut n_xt) = (0.0, 0u64);
    let mut max_alt_err: f64 = 0.0;
    let mut last_pos = v.plant.body().pos_ned_m;
    let mut current_seq: Option<u16> = None;
    let mut mission_done = false;
    let mut next_log_us = 0;
    let mut targets: Vec<Option<Vec3>> = Vec::new();
    // Critical STATUSTEXTs (failsafes), for the failure reason.
    let mut critical: Vec<String> = Vec::new();
    // Planned polyline bookkeeping: the target of the item being flown to, of the last
    // positional item reached, and the leg between the two before.
    let mut current_target: Option<Vec3> = None;
    let mut last_target: Option<Vec3> = None;
    let mut prev_leg: Option<Segment> = None;
    // The leg being flown (last positional item reached → current one), rebuilt when
    // either end changes (`leg_stale`).
    let mut cur_leg: Option<Segment> = None;
    let mut leg_stale = true;
    // Altitude AMSL of `cur_leg`'s ends, converted once per leg when first needed.
    let mut leg_alts: Option<(f64, f64)> = None;

    loop {
        let now = clock.now_us();
        v.step(now, dt);
        clock.tick();
        if let Some(wait) = pacer.wait_for(clock.now_us()) {
            std::thread::sleep(wait);
        }
        let pos = v.plant.body().pos_ned_m;
        distance_m += (pos - last_pos).norm();
        last_pos = pos;
        if let Some(log) = opts.state_log.as_mut() {
            if now >= next_log_us {
                next_log_us = now + 10_000;
                let b = v.plant.body();
                let q = b.att.quaternion();
                writeln!(
                    log,
                    "{now},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}",
                    b.pos_ned_m.x,
                    b.pos_ned_m.y,
                    b.pos_ned_m.z,
                    b.vel_ned_m_s.x,
                    b.vel_ned_m_s.y,
                    b.vel_ned_m_s.z,
                    q.w,
                    q.i,
                    q.j,
                    q.k
                )
                .map_err(|e| format!("state log: {e}"))?;
            }
        }
        // Distance to the planned polyline (the mission's positional items in the order
        // they are flown): the leg into the current item, or the one just completed (the
        // turn onto a new leg begins inside the previous item's acceptance radius).
        let on_line = matches!(v.autopilot.last_task(), FlightTask::Line { .. });
        if let (Some(to), true) = (current_target, on_line) {
            if leg_stale {
                // An end moved (an item was reached or the current item changed).
                leg_stale = false;
                leg_alts = None;
                cur_leg = last_target.map(|from| Segment::new(from, to));
            }
            let mut d2 = f64::INFINITY;
            if let Some(l) = &prev_leg {
                d2 = l.distance2(&pos);
            }
            if let Some(l) = &cur_leg {
                d2 = d2.min(l.distance2(&pos));
            }
            if d2.is_finite() {
                max_xt2 = max_xt2.max(d2);
                sum_xt2 += d2;
                n_xt += 1;
                // Altitude AMSL against the plan's, while cruising (10 m clear of either end),
                // every 20 ms.
                if let (Some(l), true) = (cur_leg, now.is_multiple_of(20_000)) {
                    let (from, along) = (l.a, l.ab.norm());
                    if along > 20.0 && (pos - from).norm() > 10.0 && (pos - to).norm() > 10.0 {
                        let t = l.along(&pos);
                        let (a0, a1) = *leg_alts.get_or_insert_with(|| {
                            (
                                home_frame.to_geo(&from).alt_amsl_m,
                                home_frame.to_geo(&to).alt_amsl_m,
                            )
                        });
                        let alt = home_frame.to_geo(&pos).alt_amsl_m;
                        max_alt_err = max_alt_err.max((alt - (a0 + t * (a1 - a0))).abs());
                    }
                }
            }
        }
        if let Some(seq) = current_seq {
            if let Some(p) = targets.get(usize::from(seq)).copied().flatten() {
                // Squared here; the square root when the item is reached.
                let d2 = (pos - p).norm_squared();
                closest = Some(closest.map_or(d2, |c: f64| c.min(d2)));
            }
        }
        for ev in v.autopilot.take_events() {
            match ev {
                Event::MissionItemReached { seq } => {
                    let n = numbers.get(usize::from(seq)).copied();
                    items_reached.push(n.unwrap_or(u32::from(seq)));
                    if let Some(t) = targets.get(usize::from(seq)).copied().flatten() {
                        waypoint_miss_m.push(closest.map_or(f64::NAN, f64::sqrt));
                        prev_leg = last_target.map(|from| Segment::new(from, t));
                        last_target = Some(t);
                        leg_stale = true;
                    } else if let Some(it) = items.get(usize::from(seq)).filter(|i| i.command == 22)
                    {
                        // Take-off: the polyline starts at the take-off altitude above the
                        // point where the vehicle climbed.
                        let z = match (it.alt_m, v.autopilot.status().home) {
                            (Some(a), Some(h)) if it.frame == MissionFrame::Global => {
                                home_frame.to_ned(&h).z - (a - h.alt_amsl_m)
                            }
                            (Some(a), Some(h)) => home_frame.to_ned(&h).z - a,
                            _ => pos.z,
                        };
                        last_target = Some(Vec3::new(pos.x, pos.y, z));
                        leg_stale = true;
                    }
                }
                Event::MissionCurrentChanged { seq } => {
                    current_seq = Some(seq);
                    closest = None;
                    // Items without a position (RTL, LAND in place, DO items) are not
                    // part of the polyline.
                    current_target = targets.get(usize::from(seq)).copied().flatten();
                    leg_stale = true;
                }
                Event::MissionStateChanged(MissionState::Complete) => mission_done = true,
                Event::Text { severity, text } => {
                    tracing::debug!(target: "fly", "{text}");
                    if severity <= crate::autopilot::vehicle::severity::CRITICAL {
                        critical.push(text);
                    }
                }
                _ => {}
            }
        }
        if phase == Phase::WaitArmable && now.is_multiple_of(20_000) {
            v.refresh_status();
            if v.autopilot.status().armable {
                // Home is known now: the items' local positions can be fixed.
                targets = (0..items.len())
                    .map(|i| item_target(&items, i as u16, &home_frame, &v))
                    .collect();
            }
        }
        if matches!(
            v.plant.contact(),
            crate::world::GroundContact::Crashed { .. }
        ) {
            failure = Some("vehicle crashed".to_string());
            break;
        }
        match phase {
            Phase::WaitArmable => {
                if !targets.is_empty() || (items.is_empty() && v.autopilot.status().armable) {
                    match v.autopilot.command(Command::Arm { force: false }) {
                        CommandResult::Accepted => {}
                        r => {
                            failure = Some(format!("arming refused: {r:?}"));
                            break;
                        }
                    }
                    match v
                        .autopilot
                        .command(Command::MissionStart { first_item: None })
                    {
                        CommandResult::Accepted => phase = Phase::Mission,
                        r => {
                            failure = Some(format!("mission start refused: {r:?}"));
                            break;
                        }
                    }
                }
            }
            Phase::Mission => {
                if !v.autopilot.armed() && !mission_done {
                    // Disarmed before the end: a failsafe landed it (or it never lifted off).
                    failure = Some(if critical.is_empty() {
                        "disarmed before the mission completed".to_string()
                    } else {
                        format!(
                            "disarmed before the mission completed: {}",
                            critical.join("; ")
                        )
                    });
                    break;
                }
                if mission_done || v.autopilot.navigator().mission_state() == MissionState::Complete
                {
                    mission_done = true;
                    if v.autopilot.landed() == LandedState::OnGround {
                        phase = Phase::Landed;
                    } else if !matches!(
                        v.autopilot.mode(),
                        FlightMode::ReturnToLaunch | FlightMode::Land
                    ) && !matches!(v.autopilot.last_task(), FlightTask::Land { .. })
                    {
                        // Mission ended in the air: come home and land.
                        let _ = v.autopilot.command(Command::ReturnToLaunch);
                        phase = Phase::Returning;
                    }
                }
            }
            Phase::Returning => {
                if v.autopilot.landed() == LandedState::OnGround {
                    phase = Phase::Landed;
                }
            }
            Phase::Landed => {
                if !v.autopilot.armed() {
                    break;
                }
            }
        }
        if now >= timeout_us {
            failure = Some(format!(
                "timeout after {:.0} s of simulated time in phase {phase:?}",
                opts.timeout_s
            ));
            break;
        }
    }
    let sim_time_s = clock.now_s();
    let wall_time_s = wall_start.elapsed().as_secs_f64();
    let truth = v.plant.body().pos_ned_m;
    let geo = v.autopilot.frame().to_geo(&truth);
    let crashed = failure.as_deref() == Some("vehicle crashed");
    let landed = v.autopilot.landed() == LandedState::OnGround && !crashed;
    let home_ned = home_frame.to_ned(&v.autopilot.status().home.unwrap_or(cfg.home));
    let b = v.plant.battery();
    Ok(FlyReport {
        completed: mission_done && failure.is_none(),
        landed,
        crashed,
        sim_time_s,
        wall_time_s,
        realtime_factor: if wall_time_s > 0.0 {
            sim_time_s / wall_time_s
        } else {
            f64::INFINITY
        },
        distance_m,
        max_cross_track_m: max_xt2.sqrt(),
        rms_cross_track_m: if n_xt > 0 {
            (sum_xt2 / n_xt as f64).sqrt()
        } else {
            0.0
        },
        max_alt_error_m: max_alt_err,
        items_reached,
        waypoint_miss_m,
        battery_used_pct: (1.0 - b.remaining) * 100.0,
        final_position: [geo.lat_deg, geo.lon_deg, geo.alt_amsl_m],
        landing_error_m: ((truth - home_ned).xy()).norm(),
        failure,
    })
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    WaitArmable,
    Mission,
    Returning,
    Landed,
}

/// Local NED target of a positional mission item, if it has one.
fn item_target(
    items: &[MissionItem],
    seq: u16,
    frame: &crate::geo::LocalFrame,
    v: &SimVehicle,
) -> Option<Vec3> {
    let it = items.get(usize::from(seq))?;
    if !matches!(it.command, 16 | 17 | 19) {
        return None;
    }
    let (lat, lon) = (it.lat_deg?, it.lon_deg?);
    if lat == 0.0 && lon == 0.0 {
        return None;
    }
    let home = v.autopilot.status().home?;
    let alt = match it.frame {
        MissionFrame::Global => it.alt_m?,
        MissionFrame::GlobalRelativeAlt => home.alt_amsl_m + it.alt_m?,
        MissionFrame::Mission => return None,
    };
    Some(frame.to_ned(&crate::autopilot::command::GeoPoint {
        lat_deg: lat,
        lon_deg: lon,
        alt_amsl_m: alt,
    }))
}
