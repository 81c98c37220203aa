//! Issue 14 over real UDP: the defects found from the outside (torn downloads, floods,
//! undefined incompat flags, heartbeat switched off, absurd homes, cut datagrams,
//! listen-only clients), the resource limits, and clients that lie. Each test here
//! failed before its fix.
#![allow(deprecated)]

#[path = "link_fake.rs"]
mod fake;

use std::net::UdpSocket;
use std::time::{Duration, Instant};

use fake::*;
use mavlink::dialects::common::*;
use mavlink::{calculate_crc, MavHeader, MessageData};
use quadsitl::autopilot::api::VehicleApi;
use quadsitl::autopilot::command::{Command, CommandResult, GeoPoint, Setpoint};
use quadsitl::link::LinkSpec;

const MISSION: MavMissionType = MavMissionType::MAV_MISSION_TYPE_MISSION;

fn count_msg(n: u16) -> MavMessage {
    MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count: n,
        target_system: 1,
        target_component: 1,
        mission_type: MISSION,
        opaque_id: 0,
    })
}

/// A waypoint whose latitude tells which mission and item it is.
fn wp(seq: u16, lat_deg: f64) -> MavMessage {
    MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
        param1: 0.0,
        param2: NAN,
        param3: NAN,
        param4: NAN,
        x: (lat_deg * 1e7).round() as i32,
        y: 150_000_000,
        z: 10.0,
        seq,
        command: MavCmd::MAV_CMD_NAV_WAYPOINT,
        target_system: 1,
        target_component: 1,
        frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
        current: 0,
        autocontinue: 1,
        mission_type: MISSION,
    })
}

/// Upload `lats.len()` waypoints from GCS `g`, 1 ms of sim time per exchange (the
/// inbound budget refills with simulated time). Returns the final answer.
fn upload(h: &mut Harness, g: usize, lats: &[f64]) -> Vec<MavMissionResult> {
    h.now_us += 1_000;
    h.exchange(g, &count_msg(lats.len() as u16));
    let mut rx = Vec::new();
    for (i, lat) in lats.iter().enumerate() {
        h.now_us += 1_000;
        rx = h.exchange(g, &wp(i as u16, *lat));
    }
    mission_acks(&rx)
}

fn request_item(seq: u16) -> MavMessage {
    MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
        seq,
        target_system: 1,
        target_component: 1,
        mission_type: MISSION,
    })
}

fn item_lat(rx: &[Rx]) -> Option<(u16, f64)> {
    rx.iter().find_map(|r| match &r.msg {
        MavMessage::MISSION_ITEM_INT(m) => Some((m.seq, f64::from(m.x) * 1e-7)),
        _ => None,
    })
}

#[test]
fn a_download_is_not_torn_by_another_clients_upload() {
    let mut h = Harness::udpin(1);
    let a = 0;
    let b = h.add_gcs(245, 190);
    let old: Vec<f64> = (0..6).map(|i| 45.0 + f64::from(i) * 1e-3).collect();
    assert_eq!(
        upload(&mut h, a, &old),
        vec![MavMissionResult::MAV_MISSION_ACCEPTED]
    );
    // B lists (6) and reads items 0-2.
    let rx = h.exchange(
        b,
        &MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 1,
            mission_type: MISSION,
        }),
    );
    assert!(rx
        .iter()
        .any(|r| matches!(&r.msg, MavMessage::MISSION_COUNT(m) if m.count == 6)));
    let mut got = Vec::new();
    for seq in 0..3 {
        got.push(item_lat(&h.exchange(b, &request_item(seq))).expect("item"));
    }
    // A uploads 300 items meanwhile: accepted, stored.
    let new: Vec<f64> = (0..300).map(|i| 46.0 + f64::from(i) * 1e-4).collect();
    assert_eq!(
        upload(&mut h, a, &new),
        vec![MavMissionResult::MAV_MISSION_ACCEPTED]
    );
    assert_eq!(h.veh.mission.len(), 300);
    // B's items 3-5 still come from the mission it listed.
    for seq in 3..6 {
        h.now_us += 1_000;
        got.push(item_lat(&h.exchange(b, &request_item(seq))).expect("item"));
    }
    for (k, (seq, lat)) in got.iter().enumerate() {
        assert_eq!(usize::from(*seq), k);
        assert!(
            (lat - old[k]).abs() < 1e-6,
            "item {k}: {lat} is not from the listed mission"
        );
    }
    // B acknowledges; a new list sees the new mission.
    h.exchange(
        b,
        &MavMessage::MISSION_ACK(MISSION_ACK_DATA {
            target_system: 1,
            target_component: 1,
            mavtype: MavMissionResult::MAV_MISSION_ACCEPTED,
            mission_type: MISSION,
            opaque_id: 0,
        }),
    );
    let (_, lat) = item_lat(&h.exchange(b, &request_item(5))).expect("item");
    assert!(
        (lat - new[5]).abs() < 1e-6,
        "after the ACK: the stored mission"
    );
}

/// `msg` as a MAVLink 2 frame with `flags` or-ed into incompat_flags (CRC fixed up, a
/// dummy signature appended when 0x01 is among them).
fn with_incompat(msg: &MavMessage, flags: u8) -> Vec<u8> {
    let mut b = Vec::new();
    let h = MavHeader {
        system_id: 255,
        component_id: 190,
        sequence: 1,
    };
    mavlink::write_v2_msg(&mut b, h, msg).expect("encode");
    b[2] |= flags;
    let n = b.len();
    let crc = calculate_crc(&b[1..n - 2], COMMAND_LONG_DATA::EXTRA_CRC);
    b[n - 2..].copy_from_slice(&crc.to_le_bytes());
    if flags & 0x01 != 0 {
        b.extend_from_slice(&[0u8; 13]);
    }
    b
}

#[test]
fn frames_with_undefined_incompat_flags_are_discarded() {
    let mut h = Harness::udpin(1);
    let arm = cmd_long(
        1,
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        [1.0, 0.0, NAN, NAN, NAN, NAN, NAN],
        0,
    );
    for flags in [0x02u8, 0x04, 0x80, 0x05] {
        h.gcs[0].take();
        h.gcs[0].send_raw(&with_incompat(&arm, flags));
        h.deliver_bad(1);
        assert!(
            acks(&h.gcs[0].take()).is_empty(),
            "flags {flags:#04x} answered"
        );
        assert!(h.veh.commands.is_empty(), "flags {flags:#04x} executed");
    }
    // Signed (0x01, not verified without a key) is still served.
    h.gcs[0].send_raw(&with_incompat(&arm, 0x01));
    h.deliver(1);
    let a = acks(&h.gcs[0].take());
    assert_eq!(a.len(), 1);
    assert_eq!(a[0].1.result, MavResult::MAV_RESULT_ACCEPTED);
}

#[test]
fn the_heartbeat_cannot_be_switched_off() {
    let mut h = Harness::udpin(1);
    for interval in [-1.0f32, 10_000_000.0, 100_000.0] {
        let rx = h.exchange(
            0,
            &cmd_long(
                1,
                MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
                [0.0, interval, NAN, NAN, NAN, NAN, NAN],
                0,
            ),
        );
        assert_eq!(
            acks(&rx)[0].1.result,
            MavResult::MAV_RESULT_DENIED,
            "{interval}"
        );
        assert_eq!(texts(&rx), vec!["HEARTBEAT interval is fixed at 1 Hz"]);
    }
    h.gcs[0].take();
    h.run_for(5_000_000);
    let n = count(&h.gcs[0].take(), 0);
    assert!((5..=6).contains(&n), "1 Hz over 5 s: {n}");
}

#[test]
fn absurd_homes_are_refused_with_a_reason() {
    use quadsitl::sim::config::SimConfig;
    use quadsitl::sim::runner::build_vehicles;
    use quadsitl::world::Airframe;
    let mut v = build_vehicles(&SimConfig::new(Airframe::x650())).remove(0);
    let mut t_us = 0;
    while v.autopilot.status().home.is_none() {
        assert!(t_us < 30_000_000, "no home after 30 s");
        v.step(t_us, 1e-3);
        t_us += 1_000;
        v.refresh_status();
    }
    let home = v.autopilot.status().home.expect("home");
    let refuse = |v: &mut quadsitl::sim::vehicle::SimVehicle, p: GeoPoint| match v
        .autopilot
        .command(Command::SetHome(Some(p)))
    {
        CommandResult::Denied(why) => why,
        other => panic!("{p:?} not refused: {other:?}"),
    };
    let null_island = GeoPoint {
        lat_deg: 0.0,
        lon_deg: 0.0,
        alt_amsl_m: 0.0,
    };
    assert!(refuse(&mut v, null_island).contains("km away"));
    let too_high = GeoPoint {
        alt_amsl_m: 3.0e6,
        ..home
    };
    assert!(refuse(&mut v, too_high).contains("out of range"));
    let far = GeoPoint {
        lat_deg: home.lat_deg + 0.6,
        ..home
    };
    refuse(&mut v, far);
    v.refresh_status();
    assert_eq!(v.autopilot.status().home, Some(home), "home unchanged");
    // A near one is accepted.
    let near = GeoPoint {
        lat_deg: home.lat_deg + 0.001,
        ..home
    };
    assert_eq!(
        v.autopilot.command(Command::SetHome(Some(near))),
        CommandResult::Accepted
    );
}

#[test]
fn every_frame_of_a_maximal_datagram_is_handled() {
    let mut h = Harness::udpin(1);
    let mut one = Vec::new();
    let hdr = MavHeader {
        system_id: 255,
        component_id: 190,
        sequence: 0,
    };
    mavlink::write_v2_msg(&mut one, hdr, &gcs_heartbeat()).expect("encode");
    let n = 65_507 / one.len();
    let big: Vec<u8> = one.iter().copied().cycle().take(n * one.len()).collect();
    assert!(big.len() > 65_000 && big.len() <= 65_507, "{}", big.len());
    let before = h.link.stats();
    h.gcs[0].send_raw(&big);
    h.deliver(n as u64);
    let after = h.link.stats();
    assert_eq!(after.msgs_in - before.msgs_in, n as u64, "all {n} frames");
    assert_eq!(after.bad_frames, before.bad_frames);
}

#[test]
fn a_listen_only_client_keeps_getting_telemetry() {
    // The old peer timeout was 10 s of wall time: wait past it.
    let mut h = Harness::udpin(1);
    let end = Instant::now() + Duration::from_millis(11_500);
    while Instant::now() < end {
        h.run_for(40_000);
        std::thread::sleep(Duration::from_millis(40));
    }
    h.gcs[0].take();
    h.run_for(2_000_000);
    assert!(count(&h.gcs[0].take(), 0) >= 2, "heartbeats stopped");
    assert_eq!(h.link.stats().peers, 1);
}

#[test]
fn peers_are_capped_and_the_longest_silent_is_replaced() {
    let mut h = Harness::udpin(1);
    for k in 1..9u8 {
        h.now_us += 1_000;
        h.add_gcs(200 + k, 190);
        std::thread::sleep(Duration::from_millis(2)); // distinct last-heard instants
    }
    let s = h.link.stats();
    assert_eq!((s.peers, s.peers_replaced), (8, 1), "{s:?}");
    for g in &mut h.gcs {
        g.take();
    }
    h.run_for(2_000_000);
    assert_eq!(
        count(&h.gcs[0].take(), 0),
        0,
        "the first, longest silent, was replaced"
    );
    for g in 1..9 {
        assert!(count(&h.gcs[g].take(), 0) >= 2, "gcs {g}");
    }
}

#[test]
fn a_flood_is_bounded_per_tick_and_a_quiet_client_is_still_served() {
    let mut h = Harness::udpin(1);
    let to = h.link.local_addrs()[0];
    let flooders: Vec<UdpSocket> = (0..10)
        .map(|_| UdpSocket::bind("127.0.0.1:0").expect("bind"))
        .collect();
    let mut frame = Vec::new();
    let hdr = MavHeader {
        system_id: 7,
        component_id: 1,
        sequence: 0,
    };
    let ping = cmd_long(
        1,
        MavCmd::MAV_CMD_REQUEST_MESSAGE,
        [148.0, NAN, NAN, NAN, NAN, NAN, NAN],
        0,
    );
    mavlink::write_v2_msg(&mut frame, hdr, &ping).expect("encode");
    for _ in 0..100 {
        for f in &flooders {
            let _ = f.send_to(&frame, to);
        }
        std::thread::sleep(Duration::from_micros(50)); // let the receive task keep up
    }
    h.gcs[0].take();
    h.gcs[0].send(&cmd_long(1, MavCmd::MAV_CMD_GET_HOME_POSITION, [NAN; 7], 0));
    std::thread::sleep(Duration::from_millis(300)); // all of it queued
    let before = h.link.stats().msgs_in;
    h.now_us += 1_000;
    h.link.poll(h.now_us, &mut h.veh);
    let s = h.link.stats();
    let handled = s.msgs_in - before;
    assert!(
        handled <= 500,
        "one poll handled {handled} frames (budget 500)"
    );
    assert!(
        s.rx_queued + s.rx_dropped as usize > 0,
        "nothing deferred: {s:?}"
    );
    h.drain_all();
    let quiet = acks(&h.gcs[0].take());
    assert!(
        quiet
            .iter()
            .any(|(_, a)| a.command == MavCmd::MAV_CMD_GET_HOME_POSITION),
        "the quiet client waited behind the flood"
    );
    // Sustained: 5,000 frames per simulated second, 50 in 10 ms.
    let before = h.link.stats().msgs_in;
    for _ in 0..10 {
        h.now_us += 1_000;
        h.link.poll(h.now_us, &mut h.veh);
    }
    let handled = h.link.stats().msgs_in - before;
    assert!(handled <= 50, "10 ms handled {handled} frames");
}

#[test]
fn a_full_sender_queue_drops_its_oldest_and_counts_them() {
    let mut h = Harness::udpin(1);
    // 300 datagrams from one sender before the link looks: its queue (64) keeps the
    // newest, the rest are dropped and counted.
    let burst: Vec<u8> = {
        let mut one = Vec::new();
        let hdr = MavHeader {
            system_id: 255,
            component_id: 190,
            sequence: 0,
        };
        mavlink::write_v2_msg(&mut one, hdr, &gcs_heartbeat()).expect("encode");
        one
    };
    for _ in 0..300 {
        h.gcs[0].send_raw(&burst);
        std::thread::sleep(Duration::from_micros(20));
    }
    std::thread::sleep(Duration::from_millis(300));
    h.now_us += 1_000;
    h.link.poll(h.now_us, &mut h.veh);
    let s = h.link.stats();
    // The sender's queue keeps its newest 64; the older ones are dropped and counted
    // (the kernel may drop a few more before they reach us: at most 300 in all).
    assert!(s.rx_dropped > 0, "{s:?}");
    assert!(s.msgs_in - 1 <= 64, "{s:?}");
    assert!(
        s.msgs_in - 1 + s.rx_dropped + s.rx_queued as u64 <= 300,
        "{s:?}"
    );
}

fn param_set(name: &str, value: f32, ty: MavParamType) -> MavMessage {
    let mut id = [0u8; 16];
    id[..name.len()].copy_from_slice(name.as_bytes());
    MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: value,
        target_system: 1,
        target_component: 1,
        param_id: id.into(),
        param_type: ty,
    })
}

#[test]
fn a_lying_client_param_set_to_type_extremes_changes_nothing() {
    let mut h = Harness::udpin(1);
    let real = MavParamType::MAV_PARAM_TYPE_REAL32;
    let int = MavParamType::MAV_PARAM_TYPE_INT32;
    let cases = [
        ("MIS_TAKEOFF_ALT", f32::MAX, real),
        ("MIS_TAKEOFF_ALT", f32::MIN, real),
        ("MIS_TAKEOFF_ALT", f32::INFINITY, real),
        ("MIS_TAKEOFF_ALT", f32::NAN, real),
        ("MIS_TAKEOFF_ALT", -f32::MIN_POSITIVE, real),
        ("SYS_FAILURE_EN", f32::from_bits(i32::MAX as u32), int),
        ("SYS_FAILURE_EN", f32::from_bits(i32::MIN as u32), int),
        ("SYS_FAILURE_EN", f32::from_bits(u32::MAX), int),
    ];
    for (name, value, ty) in cases {
        let before = h.veh.params.get(name);
        let rx = h.exchange(0, &param_set(name, value, ty));
        assert_eq!(h.veh.params.get(name), before, "{name} = {value:?}");
        let echoed = rx.iter().find_map(|r| match &r.msg {
            MavMessage::PARAM_VALUE(p) => Some(p.param_value),
            _ => None,
        });
        let expect = if ty == int {
            f32::from_bits(before as i32 as u32)
        } else {
            before as f32
        };
        assert_eq!(echoed.map(f32::to_bits), Some(expect.to_bits()), "{name}");
        let t = texts(&rx);
        assert!(t.len() == 1 && t[0].starts_with("param rejected"), "{t:?}");
    }
}

#[test]
fn a_lying_client_mission_items_without_a_transfer_are_refused() {
    let mut h = Harness::udpin(1);
    let rx = h.exchange(0, &wp(0, 45.0));
    assert_eq!(mission_acks(&rx), vec![MavMissionResult::MAV_MISSION_ERROR]);
    assert_eq!(texts(&rx), vec!["IGN MISSION_ITEM: No transfer"]);
    assert!(h.veh.mission.is_empty());
    assert_eq!(h.veh.replace_calls, 0);
}

#[test]
fn a_lying_client_interleaved_mission_counts_do_not_mix() {
    let mut h = Harness::udpin(1);
    let b = h.add_gcs(245, 190);
    h.exchange(0, &count_msg(3));
    let rx = h.exchange(b, &count_msg(5));
    assert_eq!(
        mission_acks(&rx),
        vec![MavMissionResult::MAV_MISSION_DENIED]
    );
    // Items interleaved: B's are refused as busy and do not enter A's upload.
    for seq in 0..3u16 {
        let rx = h.exchange(b, &wp(seq, 50.0));
        assert_eq!(mission_acks(&rx), vec![MavMissionResult::MAV_MISSION_ERROR]);
        assert_eq!(texts(&rx), vec!["IGN MISSION_ITEM: Busy"]);
        let rx = h.exchange(0, &wp(seq, 45.0 + f64::from(seq) * 1e-3));
        if seq == 2 {
            assert_eq!(
                mission_acks(&rx),
                vec![MavMissionResult::MAV_MISSION_ACCEPTED]
            );
        }
    }
    let lats: Vec<f64> = h.veh.mission.iter().map(|i| i.lat_deg.unwrap()).collect();
    assert_eq!(lats.len(), 3);
    assert!(lats.iter().all(|l| (45.0..45.01).contains(l)), "{lats:?}");
}

#[test]
fn a_lying_client_setpoints_at_1e6_m_are_dropped_with_a_reason() {
    let mut h = Harness::udpin(1);
    let local = |x: f32| {
        MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
            time_boot_ms: 0,
            x,
            y: 0.0,
            z: -10.0,
            vx: 0.0,
            vy: 0.0,
            vz: 0.0,
            afx: 0.0,
            afy: 0.0,
            afz: 0.0,
            yaw: 0.0,
            yaw_rate: 0.0,
            type_mask: PositionTargetTypemask::from_bits_truncate(0x0DF8),
            target_system: 1,
            target_component: 1,
            coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
        })
    };
    let rx = h.exchange(0, &local(1.0e6));
    assert_eq!(
        texts(&rx),
        vec!["Setpoint refused: 1000 km from home (max 50 km)"]
    );
    let rx = h.exchange(0, &local(1.0e6));
    assert!(texts(&rx).is_empty(), "reported once per run of refusals");
    let global = MavMessage::SET_POSITION_TARGET_GLOBAL_INT(SET_POSITION_TARGET_GLOBAL_INT_DATA {
        time_boot_ms: 0,
        lat_int: 0,
        lon_int: 0,
        alt: 10.0,
        vx: 0.0,
        vy: 0.0,
        vz: 0.0,
        afx: 0.0,
        afy: 0.0,
        afz: 0.0,
        yaw: 0.0,
        yaw_rate: 0.0,
        type_mask: PositionTargetTypemask::from_bits_truncate(0x0DF8),
        target_system: 1,
        target_component: 1,
        coordinate_frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    });
    h.exchange(0, &global);
    assert!(h.veh.setpoints.is_empty(), "{:?}", h.veh.setpoints);
    assert_eq!(h.link.stats().setpoints_dropped, 3);
    h.exchange(0, &local(20.0));
    assert!(matches!(
        h.veh.setpoints.as_slice(),
        [Setpoint::Trajectory(t)] if t.pos_ned_m.is_some_and(|p| p.x == 20.0)
    ));
    // After an accepted one, the next refusal is reported again.
    let rx = h.exchange(0, &local(-1.0e6));
    assert_eq!(texts(&rx).len(), 1);
}

#[test]
fn udpout_links_still_work_with_the_inbox() {
    // A udpout link: the vehicle sends first, the GCS replies through the same queues.
    let mut g = Gcs::new(255, 190, None);
    let mut h = Harness::new(1, vec![LinkSpec::UdpOut(g.addr())]);
    h.run_for(1_100_000);
    g.drain(h.now_us);
    assert!(g.target.is_some(), "no heartbeat from the vehicle");
    h.gcs.push(g);
    let rx = h.exchange(
        0,
        &cmd_long(1, MavCmd::MAV_CMD_GET_HOME_POSITION, [NAN; 7], 0),
    );
    assert_eq!(acks(&rx).len(), 1);
}
