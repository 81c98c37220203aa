//! The real vehicle (plant + sensors + autopilot) behind its real MAVLink link, driven over
//! UDP on 127.0.0.1 by the `mavlink` crate as a ground station: arm, take off, upload and
//! fly a mission watching MISSION_CURRENT / MISSION_ITEM_REACHED, return and land. The
//! simulation is stepped by the test itself (unpaced), so it runs far faster than real time
//! and is the same on every run.

// MISSION_ITEM_INT with GLOBAL_RELATIVE_ALT_INT is what pymavlink and MAVSDK still send.
#![allow(deprecated)]

#[path = "common/bench.rs"]
mod bench;
#[path = "link_fake.rs"]
mod fake;

use bench::{item, Bench};
use fake::cmd_long;
use mavlink::dialects::common::*;
use quadsitl::autopilot::status::LandedState;
use quadsitl::sim::config::SimConfig;
use quadsitl::world::Airframe;

#[test]
fn a_ground_station_flies_a_mission_over_udp() {
    let mut b = Bench::new();
    b.run(1.0);
    let (lat, lon) = b.home();

    // Arm and take off to MIS_TAKEOFF_ALT (NaN altitude = the parameter).
    b.send(&cmd_long(
        1,
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        0,
    ));
    assert_eq!(
        b.ack(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM),
        MavResult::MAV_RESULT_ACCEPTED
    );
    let nan = f32::NAN;
    b.send(&cmd_long(
        1,
        MavCmd::MAV_CMD_NAV_TAKEOFF,
        [nan, nan, nan, nan, nan, nan, nan],
        0,
    ));
    assert_eq!(
        b.ack(MavCmd::MAV_CMD_NAV_TAKEOFF),
        MavResult::MAV_RESULT_ACCEPTED
    );
    b.run(8.0);
    let alt = b.relative_alt_m().unwrap();
    assert!(
        (alt - 2.5).abs() < 0.3,
        "takeoff altitude {alt} m, MIS_TAKEOFF_ALT is 2.5 m"
    );

    // Upload three waypoints 40 m apart (1e-7 deg ≈ 1.1 cm) and an RTL.
    let d = 3_600; // ≈ 40 m of latitude
    let items = [
        item(0, MavCmd::MAV_CMD_NAV_WAYPOINT, lat + d, lon, 15.0),
        item(1, MavCmd::MAV_CMD_NAV_WAYPOINT, lat + d, lon + 2 * d, 15.0),
        item(2, MavCmd::MAV_CMD_NAV_WAYPOINT, lat, lon + 2 * d, 15.0),
        item(3, MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH, 0, 0, 0.0),
    ];
    b.send(&MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        target_system: 1,
        target_component: 1,
        count: items.len() as u16,
        ..Default::default()
    }));
    for expect in 0..items.len() as u16 {
        let asked =
            b.rx.iter()
                .any(|r| matches!(&r.msg, MavMessage::MISSION_REQUEST_INT(q) if q.seq == expect));
        assert!(asked, "vehicle did not request item {expect}");
        b.rx.clear();
        b.send(&items[usize::from(expect)]);
    }
    let acked = b.rx.iter().any(|r| {
        matches!(&r.msg, MavMessage::MISSION_ACK(a) if a.mavtype == MavMissionResult::MAV_MISSION_ACCEPTED)
    });
    assert!(acked, "upload not acknowledged");

    // Start: MISSION_START; watch every item reached, in order, and MISSION_CURRENT move on.
    b.rx.clear();
    b.send(&cmd_long(1, MavCmd::MAV_CMD_MISSION_START, [0.0; 7], 0));
    assert_eq!(
        b.ack(MavCmd::MAV_CMD_MISSION_START),
        MavResult::MAV_RESULT_ACCEPTED
    );
    b.run_until(300.0, |b| {
        b.v.autopilot.landed() == LandedState::OnGround && !b.v.autopilot.armed()
    });
    let reached: Vec<u16> =
        b.rx.iter()
            .filter_map(|r| match &r.msg {
                MavMessage::MISSION_ITEM_REACHED(m) => Some(m.seq),
                _ => None,
            })
            .collect();
    assert_eq!(reached, vec![0, 1, 2, 3]);
    let currents: Vec<u16> =
        b.rx.iter()
            .filter_map(|r| match &r.msg {
                MavMessage::MISSION_CURRENT(m) => Some(m.seq),
                _ => None,
            })
            .collect();
    assert!(
        currents.windows(2).all(|w| w[0] <= w[1]),
        "MISSION_CURRENT went backwards: {currents:?}"
    );
    // Landed at home: the last GLOBAL_POSITION_INT is within 0.5 m of home.
    let last =
        b.rx.iter()
            .rev()
            .find_map(|r| match &r.msg {
                MavMessage::GLOBAL_POSITION_INT(g) => Some((g.lat, g.lon, g.relative_alt)),
                _ => None,
            })
            .unwrap();
    let dn = f64::from(last.0 - lat) * 0.0111;
    let de = f64::from(last.1 - lon) * 0.0111 * 44.29f64.to_radians().cos();
    assert!(dn.hypot(de) < 0.5, "landed {:.2} m from home", dn.hypot(de));
    assert!(
        last.2.abs() < 300,
        "relative altitude {} mm on the ground",
        last.2
    );
    // The armed bit of the next heartbeat is clear (auto-disarm after landing).
    b.run(1.5);
    let hb = b.rx.iter().rev().find_map(|r| match &r.msg {
        MavMessage::HEARTBEAT(h) => Some(h.base_mode),
        _ => None,
    });
    assert!(!hb
        .unwrap()
        .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED));
}

#[test]
fn system_time_is_the_start_time_and_time_of_day_delays_are_checked_on_upload() {
    let mut cfg = SimConfig::new(Airframe::x650());
    cfg.utc_start_us = 1_700_000_000_000_000; // 2023-11-14 22:13:20 UTC
    let mut b = Bench::with_config(cfg);
    b.run(2.0);
    // SYSTEM_TIME: UTC = --start-time + simulated time, in step with time_boot_ms.
    let t =
        b.rx.iter()
            .rev()
            .find_map(|r| match &r.msg {
                MavMessage::SYSTEM_TIME(t) => Some(t.clone()),
                _ => None,
            })
            .expect("SYSTEM_TIME streamed");
    assert!(t.time_boot_ms > 0);
    assert_eq!(
        t.time_unix_usec,
        1_700_000_000_000_000 + u64::from(t.time_boot_ms) * 1000
    );
    // A NAV_DELAY by time of day with hour 24 is refused: MAV_MISSION_INVALID_PARAM2,
    // and a STATUSTEXT naming the item and the reason.
    let (lat, lon) = b.home();
    let mut delay = item(1, MavCmd::MAV_CMD_NAV_DELAY, 0, 0, 0.0);
    if let MavMessage::MISSION_ITEM_INT(m) = &mut delay {
        m.frame = MavFrame::MAV_FRAME_MISSION;
        (m.param1, m.param2, m.param3, m.param4) = (-1.0, 24.0, 0.0, 0.0);
    }
    let items = [item(0, MavCmd::MAV_CMD_NAV_WAYPOINT, lat, lon, 15.0), delay];
    b.rx.clear();
    b.send(&MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        target_system: 1,
        target_component: 1,
        count: items.len() as u16,
        ..Default::default()
    }));
    for m in &items {
        b.send(m);
    }
    let acks: Vec<MavMissionResult> =
        b.rx.iter()
            .filter_map(|r| match &r.msg {
                MavMessage::MISSION_ACK(a) => Some(a.mavtype),
                _ => None,
            })
            .collect();
    assert_eq!(acks, vec![MavMissionResult::MAV_MISSION_INVALID_PARAM2]);
    let texts = fake::texts(&b.rx);
    assert!(
        texts
            .iter()
            .any(|t| t.starts_with("mission rejected: item 1: NAV_DELAY hour 24")),
        "{texts:?}"
    );
}
