//! Orbit, follow target, the mission's RTL handover and RTL's cone, flown by the real
//! vehicle over real UDP (the `mavlink` crate as ground station, unpaced simulation).
#![allow(deprecated)]

#[path = "common/bench.rs"]
mod bench;
#[path = "link_fake.rs"]
mod fake;

use bench::{item, Bench};
use fake::{cmd_long, texts};
use mavlink::dialects::common::*;
use quadsitl::autopilot::api::VehicleApi;
use quadsitl::autopilot::status::{FlightMode, LandedState};

const N: f32 = f32::NAN;

/// [m] north/east of `(lat, lon)` [degE7] from `(lat0, lon0)`.
fn ne_m(lat0: i32, lon0: i32, lat: i32, lon: i32) -> (f64, f64) {
    let n = f64::from(lat - lat0) * 1e-7 * 111_195.0;
    let e = f64::from(lon - lon0) * 1e-7 * 111_195.0 * (f64::from(lat0) * 1e-7).to_radians().cos();
    (n, e)
}

fn last_custom_mode(b: &Bench) -> u32 {
    b.last(|m| match m {
        MavMessage::HEARTBEAT(h) => Some(h.custom_mode),
        _ => None,
    })
    .expect("HEARTBEAT")
}

fn last_position(b: &Bench) -> GLOBAL_POSITION_INT_DATA {
    b.last(|m| match m {
        MavMessage::GLOBAL_POSITION_INT(g) => Some(g.clone()),
        _ => None,
    })
    .expect("GLOBAL_POSITION_INT")
}

/// What a ground station sees, for the docs: HEARTBEAT mode changes (main/sub), STATUSTEXTs,
/// MISSION_CURRENT state changes and items reached, with their simulated times.
fn transcript(b: &Bench) -> String {
    let mut out = Vec::new();
    let (mut mode, mut state) = (None, None);
    for r in &b.rx {
        let t = r.at_us as f64 * 1e-6;
        match &r.msg {
            MavMessage::HEARTBEAT(h) if mode != Some(h.custom_mode) => {
                mode = Some(h.custom_mode);
                out.push(format!(
                    "{t:7.2} s HEARTBEAT mode {}/{}",
                    (h.custom_mode >> 16) & 0xFF,
                    h.custom_mode >> 24
                ));
            }
            MavMessage::MISSION_CURRENT(m) if state != Some(m.mission_state) => {
                state = Some(m.mission_state);
                out.push(format!(
                    "{t:7.2} s MISSION_CURRENT seq {} {:?}",
                    m.seq, m.mission_state
                ));
            }
            MavMessage::MISSION_ITEM_REACHED(m) => {
                out.push(format!("{t:7.2} s MISSION_ITEM_REACHED {}", m.seq))
            }
            MavMessage::STATUSTEXT(_) => {
                for x in texts(std::slice::from_ref(r)) {
                    out.push(format!("{t:7.2} s STATUSTEXT \"{x}\""));
                }
            }
            _ => {}
        }
    }
    out.join("\n")
}

/// Send a COMMAND_LONG and wait (a loaded host may take a few ms to deliver) for its ACK.
fn command(b: &mut Bench, cmd: MavCmd, p: [f32; 7]) -> MavResult {
    b.send(&cmd_long(1, cmd, p, 0));
    for _ in 0..200 {
        let acked =
            b.rx.iter()
                .any(|r| matches!(&r.msg, MavMessage::COMMAND_ACK(a) if a.command == cmd));
        if acked {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
        b.run(0.01);
    }
    b.ack(cmd)
}

/// Arm and climb to `alt_m` above home.
fn take_off(b: &mut Bench, alt_m: f32) {
    b.run(1.0);
    let home_alt = b.v.autopilot.status().home.unwrap().alt_amsl_m as f32;
    let arm = MavCmd::MAV_CMD_COMPONENT_ARM_DISARM;
    assert_eq!(
        command(b, arm, [1.0, 0.0, N, N, N, N, N]),
        MavResult::MAV_RESULT_ACCEPTED
    );
    let tko = MavCmd::MAV_CMD_NAV_TAKEOFF;
    assert_eq!(
        command(b, tko, [N, N, N, N, N, N, home_alt + alt_m]),
        MavResult::MAV_RESULT_ACCEPTED
    );
    b.run_until(60.0, |b| b.v.autopilot.mode() == FlightMode::Hold);
    b.run(2.0);
}

#[test]
fn orbit_over_udp_reports_its_mode_and_status_and_holds_its_radius() {
    let mut b = Bench::new();
    b.run(1.0);
    let orbit = MavCmd::MAV_CMD_DO_ORBIT;
    // On the ground: DENIED, with the reason.
    b.rx.clear();
    assert_eq!(
        command(&mut b, orbit, [15.0, 3.0, 0.0, 0.0, N, N, N]),
        MavResult::MAV_RESULT_DENIED
    );
    assert!(
        texts(&b.rx).iter().any(|t| t.contains("not flying")),
        "{:?}",
        texts(&b.rx)
    );
    take_off(&mut b, 10.0);
    // Out of range, infinite, unknown yaw behaviour: DENIED with a reason, nothing flown.
    for p in [
        [0.5, 3.0, 0.0, 0.0, N, N, N],
        [1500.0, 3.0, 0.0, 0.0, N, N, N],
        [f32::INFINITY, 3.0, 0.0, 0.0, N, N, N],
        [15.0, 3.0, 9.0, 0.0, N, N, N],
    ] {
        b.rx.clear();
        assert_eq!(
            command(&mut b, orbit, p),
            MavResult::MAV_RESULT_DENIED,
            "{p:?}"
        );
        assert_eq!(texts(&b.rx).len(), 1, "{p:?}: {:?}", texts(&b.rx));
        assert_eq!(b.v.autopilot.mode(), FlightMode::Hold);
    }
    // Counter-clockwise, 15 m, 3 m/s, centre = where the vehicle is (NaN).
    assert_eq!(
        command(&mut b, orbit, [-15.0, 3.0, 0.0, 0.0, N, N, N]),
        MavResult::MAV_RESULT_ACCEPTED
    );
    b.run(1.5);
    assert_eq!(
        last_custom_mode(&b),
        0x0103_0000,
        "POSCTL main mode, ORBIT sub mode"
    );
    let status = b.last(|m| match m {
        MavMessage::ORBIT_EXECUTION_STATUS(o) => Some(o.clone()),
        _ => None,
    });
    let o = status.expect("ORBIT_EXECUTION_STATUS while orbiting");
    assert_eq!(o.radius, -15.0);
    assert_eq!(o.frame, MavFrame::MAV_FRAME_GLOBAL);
    // Approach (15 m) and settle, then measure over 60 s (≈ 2 orbits).
    b.run(20.0);
    b.rx.clear();
    b.run(60.0);
    let n_status =
        b.rx.iter()
            .filter(|r| matches!(r.msg, MavMessage::ORBIT_EXECUTION_STATUS(_)))
            .count();
    assert!(
        (100..=140).contains(&n_status),
        "ORBIT_EXECUTION_STATUS at 2 Hz: {n_status} in 60 s"
    );
    let (mut worst, mut sq, mut n, mut turn) = (0.0f64, 0.0, 0.0, 0.0);
    let mut prev: Option<(f64, f64)> = None;
    for r in &b.rx {
        if let MavMessage::GLOBAL_POSITION_INT(g) = &r.msg {
            let (dn, de) = ne_m(o.x, o.y, g.lat, g.lon);
            let err = dn.hypot(de) - 15.0;
            worst = worst.max(err.abs());
            sq += err * err;
            n += 1.0;
            if let Some((pn, pe)) = prev {
                turn += (pn * de - pe * dn).atan2(pn * dn + pe * de);
            }
            prev = Some((dn, de));
        }
    }
    let rms = (sq / n).sqrt();
    eprintln!(
        "orbit r = 15 m at 3 m/s: radius error rms {rms:.3} m, max {worst:.3} m over {n} samples"
    );
    assert!(
        worst < 0.5 && rms < 0.25,
        "radius error rms {rms:.3} m max {worst:.3} m"
    );
    // 60 s at 3 m/s on 15 m = 12 rad, counter-clockwise (negative NED heading change).
    assert!((turn + 12.0).abs() < 1.2, "turned {turn:.2} rad");
    // Leaving the orbit stops the status messages.
    assert_eq!(
        command(&mut b, MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH, [N; 7]),
        MavResult::MAV_RESULT_ACCEPTED
    );
    b.run(2.0);
    b.rx.clear();
    b.run(3.0);
    assert!(!b
        .rx
        .iter()
        .any(|r| matches!(r.msg, MavMessage::ORBIT_EXECUTION_STATUS(_))));
}

fn follow_target(lat: i32, lon: i32, alt: f32, t_ms: u64) -> MavMessage {
    MavMessage::FOLLOW_TARGET(FOLLOW_TARGET_DATA {
        timestamp: t_ms,
        est_capabilities: 1,
        lat,
        lon,
        alt,
        attitude_q: [1.0, N, N, N],
        ..Default::default()
    })
}

#[test]
fn follow_target_over_udp_follows_then_holds_when_the_target_goes_quiet() {
    let mut b = Bench::new();
    b.run(1.0);
    // On the ground: DENIED with the reason.
    let set_mode = MavCmd::MAV_CMD_DO_SET_MODE;
    b.rx.clear();
    assert_eq!(
        command(&mut b, set_mode, [1.0, 4.0, 8.0, N, N, N, N]),
        MavResult::MAV_RESULT_DENIED
    );
    assert!(
        texts(&b.rx).iter().any(|t| t.contains("not flying")),
        "{:?}",
        texts(&b.rx)
    );
    take_off(&mut b, 5.0);
    let (lat0, lon0) = b.home();
    let home_alt = b.v.autopilot.status().home.unwrap().alt_amsl_m as f32;
    assert_eq!(
        command(&mut b, set_mode, [1.0, 4.0, 8.0, N, N, N, N]),
        MavResult::MAV_RESULT_ACCEPTED
    );
    b.run(1.0);
    assert_eq!(
        last_custom_mode(&b),
        0x0804_0000,
        "AUTO main mode, FOLLOW_TARGET sub mode"
    );
    // The target walks east at 1.5 m/s from 10 m north of home; 1 message a second.
    let de7 = (1.5 / (111_195.0 * (f64::from(lat0) * 1e-7).to_radians().cos()) * 1e7) as i32;
    let lat_t = lat0 + 900; // ≈ 10 m north
    let mut lon_t = lon0;
    for s in 0..40u64 {
        lon_t = lon0 + de7 * s as i32;
        b.send(&follow_target(lat_t, lon_t, home_alt, s * 1000));
        b.run(0.95);
    }
    let g = last_position(&b);
    let (tn, te) = ne_m(lat0, lon0, lat_t, lon_t);
    let (vn, ve) = ne_m(lat0, lon0, g.lat, g.lon);
    let (dn, de) = (vn - tn, ve - te);
    let alt = f64::from(g.relative_alt) / 1000.0;
    eprintln!("follow: vehicle {dn:.2} m N, {de:.2} m E of the target, {alt:.2} m up");
    // FLW_TGT_DST 8 m behind (FA 180: west of a target walking east), FLW_TGT_HT 8 m.
    assert!(
        dn.abs() < 1.5 && (-11.0..-6.0).contains(&de),
        "{dn:.2} {de:.2}"
    );
    assert!((alt - 8.0).abs() < 0.6, "height {alt:.2} m");
    // Quiet for 3 s: lost, hold (mode stays FOLLOW_TARGET, as PX4's).
    b.rx.clear();
    b.run(4.0);
    assert!(
        texts(&b.rx)
            .iter()
            .any(|t| t.contains("Follow target lost")),
        "{:?}",
        texts(&b.rx)
    );
    assert_eq!(b.v.autopilot.mode(), FlightMode::FollowTarget);
    let held = b.v.autopilot.status().pos_ned_m;
    b.run(5.0);
    let moved = (b.v.autopilot.status().pos_ned_m - held).norm();
    assert!(moved < 1.0, "moved {moved:.2} m while holding");
    // Messages again: following again.
    b.send(&follow_target(lat_t, lon_t, home_alt, 60_000));
    b.run(1.0);
    assert!(
        texts(&b.rx).iter().any(|t| t.contains("target found")),
        "{:?}",
        texts(&b.rx)
    );
    eprintln!("follow target lost and found:\n{}", transcript(&b));
}

#[test]
fn mission_rtl_item_finishes_the_mission_and_hands_over_to_return_mode() {
    let mut b = Bench::new();
    take_off(&mut b, 5.0);
    let (lat, lon) = b.home();
    let d = 4_500; // ≈ 50 m north
    let items = [
        item(0, MavCmd::MAV_CMD_NAV_WAYPOINT, lat + d, lon, 15.0),
        item(1, MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH, 0, 0, 0.0),
    ];
    assert_eq!(
        b.upload(&items),
        Some(MavMissionResult::MAV_MISSION_ACCEPTED)
    );
    b.rx.clear();
    assert_eq!(
        command(&mut b, MavCmd::MAV_CMD_MISSION_START, [0.0; 7]),
        MavResult::MAV_RESULT_ACCEPTED
    );
    b.run_until(120.0, |b| {
        b.v.autopilot.mode() == FlightMode::ReturnToLaunch
    });
    b.run(1.5);
    // Handed over far from home: HEARTBEAT AUTO.RTL, MISSION_CURRENT complete, item 1 reached.
    let here = b.v.autopilot.status().pos_ned_m;
    assert!(here.xy().norm() > 40.0, "{here}");
    assert_eq!(last_custom_mode(&b), 0x0504_0000);
    let mc = b
        .last(|m| match m {
            MavMessage::MISSION_CURRENT(m) => Some(m.clone()),
            _ => None,
        })
        .unwrap();
    assert_eq!(mc.mission_state, MissionState::MISSION_STATE_COMPLETE);
    let reached: Vec<u16> =
        b.rx.iter()
            .filter_map(|r| match &r.msg {
                MavMessage::MISSION_ITEM_REACHED(m) => Some(m.seq),
                _ => None,
            })
            .collect();
    assert_eq!(reached, vec![0, 1]);
    b.run_until(200.0, |b| b.v.autopilot.landed() == LandedState::OnGround);
    assert!(b.v.autopilot.status().pos_ned_m.xy().norm() < 1.0);
    b.run(3.0);
    eprintln!("mission with RTL item:\n{}", transcript(&b));
}

/// Highest relative altitude [m] seen in GLOBAL_POSITION_INT.
fn highest_m(b: &Bench) -> f64 {
    b.rx.iter()
        .filter_map(|r| match &r.msg {
            MavMessage::GLOBAL_POSITION_INT(g) => Some(f64::from(g.relative_alt) / 1000.0),
            _ => None,
        })
        .fold(f64::MIN, f64::max)
}

#[test]
fn rtl_climbs_per_the_cone_rule() {
    // 6 m from home at 3 m: inside RTL_MIN_DIST, the 45° cone asks for 6 m — not 60 m.
    let mut b = Bench::new();
    take_off(&mut b, 3.0);
    let (lat, lon) = b.home();
    let home_alt = b.v.autopilot.status().home.unwrap().alt_amsl_m as f32;
    let goto = |b: &mut Bench, n_e7: i32, alt: f32| {
        b.send(&MavMessage::COMMAND_INT(COMMAND_INT_DATA {
            target_system: 1,
            target_component: 1,
            frame: MavFrame::MAV_FRAME_GLOBAL,
            command: MavCmd::MAV_CMD_DO_REPOSITION,
            param1: -1.0,
            param2: 1.0,
            param4: N,
            x: lat + n_e7,
            y: lon,
            z: home_alt + alt,
            ..Default::default()
        }));
    };
    goto(&mut b, 540, 3.0); // ≈ 6 m north
    b.run(15.0);
    b.rx.clear();
    assert_eq!(
        command(&mut b, MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH, [N; 7]),
        MavResult::MAV_RESULT_ACCEPTED
    );
    b.run_until(120.0, |b| b.v.autopilot.landed() == LandedState::OnGround);
    let top = highest_m(&b);
    eprintln!(
        "RTL from 6 m at 3 m: highest {top:.2} m; texts {:?}",
        texts(&b.rx)
    );
    assert!((5.3..7.0).contains(&top), "highest {top:.2} m");
    assert!(
        texts(&b.rx)
            .iter()
            .any(|t| t.contains("RTL: start return at 6 m")),
        "{:?}",
        texts(&b.rx)
    );

    // 30 m from home at 25 m: beyond RTL_MIN_DIST (10 m) PX4 climbs to RTL_RETURN_ALT.
    let mut b = Bench::new();
    take_off(&mut b, 25.0);
    goto(&mut b, 2_700, 25.0); // ≈ 30 m north
    b.run(20.0);
    b.rx.clear();
    assert_eq!(
        command(&mut b, MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH, [N; 7]),
        MavResult::MAV_RESULT_ACCEPTED
    );
    b.run(25.0);
    let top = highest_m(&b);
    eprintln!("RTL from 30 m at 25 m: highest {top:.2} m");
    assert!(top > 59.0, "highest {top:.2} m");
}
