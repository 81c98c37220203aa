//! Link basics over real UDP: identity, HEARTBEAT content and rate on the sim clock,
//! telemetry streams and SET_MESSAGE_INTERVAL, addressing, framing, udpout, two clients.
#![allow(deprecated)]

#[path = "link_fake.rs"]
mod fake;

use fake::*;
use mavlink::dialects::common::*;
use quadsitl::autopilot::status::{FlightMode, LandedState, SystemState};
use quadsitl::link::LinkSpec;

#[test]
fn heartbeat_identity_and_px4_modes() {
    let mut h = Harness::udpin(7);
    h.veh.status.armed = true;
    h.veh.status.mode = FlightMode::Mission;
    h.veh.status.system = SystemState::Active;
    h.gcs[0].take();
    h.run_for(1_000_000);
    let rx = h.gcs[0].take();
    let hb: Vec<_> = rx
        .iter()
        .filter_map(|r| match &r.msg {
            MavMessage::HEARTBEAT(hb) => Some((r, hb.clone())),
            _ => None,
        })
        .collect();
    assert_eq!(hb.len(), 1, "one heartbeat per simulated second");
    let (r, hb) = &hb[0];
    assert_eq!(r.header.system_id, 7);
    assert_eq!(r.header.component_id, 1);
    assert_eq!(r.stx, 0xFD, "MAVLink 2 out");
    assert_eq!(hb.mavtype, MavType::MAV_TYPE_QUADROTOR);
    assert_eq!(hb.autopilot, MavAutopilot::MAV_AUTOPILOT_PX4);
    assert_eq!(hb.custom_mode, (4 << 16) | (4 << 24), "AUTO.MISSION");
    assert_eq!(
        hb.base_mode.bits(),
        1 | 128 | 4 | 8 | 16,
        "custom|armed|auto|guided|stabilize"
    );
    assert_eq!(hb.system_status, MavState::MAV_STATE_ACTIVE);
    // Every frame from the vehicle comes from component 1 of system 7, as MAVLink 2.
    assert!(rx
        .iter()
        .all(|r| r.header.system_id == 7 && r.header.component_id == 1 && r.stx == 0xFD));
}

#[test]
fn default_rates_follow_the_sim_clock() {
    let mut h = Harness::udpin(1);
    h.gcs[0].take();
    h.run_for(10_000_000);
    let rx = h.gcs[0].take();
    // 10 s of simulated time (the wall time this took is irrelevant).
    assert_eq!(count(&rx, 0), 10, "HEARTBEAT 1 Hz");
    assert_eq!(count(&rx, 30), 100, "ATTITUDE 10 Hz");
    assert_eq!(count(&rx, 33), 50, "GLOBAL_POSITION_INT 5 Hz");
    assert_eq!(count(&rx, 1), 10, "SYS_STATUS 1 Hz");
    assert_eq!(count(&rx, 147), 5, "BATTERY_STATUS 0.5 Hz");
    assert_eq!(count(&rx, 245), 10, "EXTENDED_SYS_STATE 1 Hz");
    assert_eq!(count(&rx, 242), 5, "HOME_POSITION 0.5 Hz");
    assert_eq!(count(&rx, 42), 10, "MISSION_CURRENT 1 Hz");
    for id in [31, 32, 24, 74, 141, 105, 36, 2] {
        assert!(count(&rx, id) >= 10, "message {id} streams");
    }
    // Stamps come from the sim clock.
    let last_att = rx
        .iter()
        .rev()
        .find_map(|r| match &r.msg {
            MavMessage::ATTITUDE(a) => Some(a.time_boot_ms),
            _ => None,
        })
        .unwrap();
    assert!(
        (9_900..=10_000).contains(&last_att),
        "time_boot_ms {last_att}"
    );
}

#[test]
fn telemetry_content_matches_status() {
    let mut h = Harness::udpin(1);
    h.veh.status.position.alt_amsl_m = 110.0;
    h.veh.status.pos_ned_m.z = -10.0;
    h.veh.status.vel_ned_m_s = quadsitl::Vec3::new(1.0, -2.0, 0.5);
    h.veh.status.landed = LandedState::InAir;
    h.veh.status.armed = true;
    h.veh.status.motor_cmd = [0.5; 4];
    h.gcs[0].take();
    h.run_for(2_000_000);
    let rx = h.gcs[0].take();
    let gpi = rx.iter().find_map(|r| match &r.msg {
        MavMessage::GLOBAL_POSITION_INT(m) => Some(m.clone()),
        _ => None,
    });
    let gpi = gpi.unwrap();
    assert_eq!(gpi.lat, 450_000_000);
    assert_eq!(gpi.lon, 150_000_000);
    assert_eq!(gpi.alt, 110_000);
    assert_eq!(gpi.relative_alt, 10_000);
    assert_eq!((gpi.vx, gpi.vy, gpi.vz), (100, -200, 50));
    let ess = rx.iter().find_map(|r| match &r.msg {
        MavMessage::EXTENDED_SYS_STATE(m) => Some(m.landed_state),
        _ => None,
    });
    assert_eq!(ess, Some(MavLandedState::MAV_LANDED_STATE_IN_AIR));
    let sys = rx.iter().find_map(|r| match &r.msg {
        MavMessage::SYS_STATUS(m) => Some(m.clone()),
        _ => None,
    });
    let sys = sys.unwrap();
    let health = sys.onboard_control_sensors_health.bits();
    for bit in [0x1, 0x2, 0x4, 0x8, 0x20, 0x1000_0000] {
        assert!(health & bit != 0, "health bit {bit:#x}");
        assert!(sys.onboard_control_sensors_present.bits() & bit != 0);
    }
    assert_eq!(sys.voltage_battery, 16_800);
    assert_eq!(sys.battery_remaining, 90);
    let bat = rx.iter().find_map(|r| match &r.msg {
        MavMessage::BATTERY_STATUS(m) => Some(m.clone()),
        _ => None,
    });
    let bat = bat.unwrap();
    let sum: u32 = bat
        .voltages
        .iter()
        .filter(|v| **v != u16::MAX)
        .map(|v| u32::from(*v))
        .sum();
    assert_eq!(sum, 16_800, "cells sum to the pack voltage");
    let servo = rx.iter().find_map(|r| match &r.msg {
        MavMessage::SERVO_OUTPUT_RAW(m) => Some(m.servo1_raw),
        _ => None,
    });
    assert_eq!(servo, Some(1500));
}

#[test]
fn gps_health_is_false_without_fix() {
    let mut h = Harness::udpin(1);
    h.veh.status.gps_fix = false;
    h.veh.status.armable = false;
    h.gcs[0].take();
    h.run_for(1_000_000);
    let rx = h.gcs[0].take();
    let sys = rx
        .iter()
        .find_map(|r| match &r.msg {
            MavMessage::SYS_STATUS(m) => Some(m.onboard_control_sensors_health.bits()),
            _ => None,
        })
        .unwrap();
    assert_eq!(sys & 0x20, 0);
    assert_eq!(sys & 0x1000_0000, 0);
}

#[test]
fn set_message_interval_changes_the_rate_and_stops_it() {
    let mut h = Harness::udpin(1);
    // EXTENDED_SYS_STATE to 5 Hz.
    let rx = h.exchange(
        0,
        &cmd_long(
            1,
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            [245.0, 200_000.0, NAN, NAN, NAN, NAN, NAN],
            0,
        ),
    );
    let a = acks(&rx);
    assert_eq!(a.len(), 1);
    assert_eq!(a[0].1.result, MavResult::MAV_RESULT_ACCEPTED);
    assert_eq!(a[0].1.command, MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL);
    h.run_for(10_000_000);
    let n = count(&h.gcs[0].take(), 245);
    assert!((50..=51).contains(&n), "5 Hz over 10 s: {n}");
    // −1 stops it.
    h.exchange(
        0,
        &cmd_long(
            1,
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            [245.0, -1.0, NAN, NAN, NAN, NAN, NAN],
            0,
        ),
    );
    h.run_for(5_000_000);
    assert_eq!(count(&h.gcs[0].take(), 245), 0);
    // 0 restores the default 1 Hz.
    h.exchange(
        0,
        &cmd_long(
            1,
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            [245.0, 0.0, NAN, NAN, NAN, NAN, NAN],
            0,
        ),
    );
    h.run_for(5_000_000);
    let n = count(&h.gcs[0].take(), 245);
    assert!((5..=6).contains(&n), "1 Hz over 5 s: {n}");
    // A message we do not stream.
    let rx = h.exchange(
        0,
        &cmd_long(
            1,
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            [9999.0, 1000.0, NAN, NAN, NAN, NAN, NAN],
            0,
        ),
    );
    assert_eq!(acks(&rx)[0].1.result, MavResult::MAV_RESULT_UNSUPPORTED);
}

#[test]
fn get_message_interval_reports_the_link_rate() {
    let mut h = Harness::udpin(1);
    let get = |id: f32| {
        cmd_long(
            1,
            MavCmd::MAV_CMD_GET_MESSAGE_INTERVAL,
            [id, NAN, NAN, NAN, NAN, NAN, NAN],
            0,
        )
    };
    let interval = |rx: &[Rx]| {
        rx.iter().find_map(|r| match &r.msg {
            MavMessage::MESSAGE_INTERVAL(m) => Some((m.message_id, m.interval_us)),
            _ => None,
        })
    };
    let rx = h.exchange(0, &get(30.0));
    assert_eq!(acks(&rx)[0].1.result, MavResult::MAV_RESULT_ACCEPTED);
    assert_eq!(interval(&rx), Some((30, 100_000)));
    h.exchange(
        0,
        &cmd_long(
            1,
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            [30.0, -1.0, NAN, NAN, NAN, NAN, NAN],
            0,
        ),
    );
    assert_eq!(interval(&h.exchange(0, &get(30.0))), Some((30, -1)));
    assert_eq!(interval(&h.exchange(0, &get(9999.0))), Some((9999, 0)));
}

#[test]
fn request_data_stream_sets_group_rates() {
    let mut h = Harness::udpin(1);
    h.gcs[0].take();
    h.gcs[0].send(&MavMessage::REQUEST_DATA_STREAM(REQUEST_DATA_STREAM_DATA {
        req_message_rate: 2,
        target_system: 1,
        target_component: 1,
        req_stream_id: MavDataStream::MAV_DATA_STREAM_EXTRA1,
        start_stop: 1,
    }));
    h.deliver(1);
    h.gcs[0].take();
    h.run_for(10_000_000);
    let rx = h.gcs[0].take();
    let n = count(&rx, 30);
    assert!((20..=21).contains(&n), "ATTITUDE at 2 Hz: {n}");
    assert_eq!(count(&rx, 0), 10, "HEARTBEAT untouched");
}

#[test]
fn messages_for_other_systems_or_components_are_ignored() {
    let mut h = Harness::udpin(3);
    // Another system.
    let rx = h.exchange(
        0,
        &cmd_long(
            4,
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            [1.0, 0.0, NAN, NAN, NAN, NAN, NAN],
            0,
        ),
    );
    assert!(acks(&rx).is_empty());
    // Another component of ours.
    let mut m = cmd_long(
        3,
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        [1.0, 0.0, NAN, NAN, NAN, NAN, NAN],
        0,
    );
    if let MavMessage::COMMAND_LONG(c) = &mut m {
        c.target_component = 100;
    }
    let rx = h.exchange(0, &m);
    assert!(acks(&rx).is_empty());
    assert!(h.veh.commands.is_empty());
    assert_eq!(h.link.stats().other_target, 2);
    // Component 0 (pymavlink's default) is us.
    if let MavMessage::COMMAND_LONG(c) = &mut m {
        c.target_component = 0;
    }
    let rx = h.exchange(0, &m);
    assert_eq!(acks(&rx).len(), 1);
    // System 0 too.
    let rx = h.exchange(
        0,
        &cmd_long(
            0,
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            [0.0, 0.0, NAN, NAN, NAN, NAN, NAN],
            0,
        ),
    );
    assert_eq!(acks(&rx).len(), 1);
    assert_eq!(h.veh.commands.len(), 2);
}

#[test]
fn mavlink1_in_and_bad_frames_counted() {
    let mut h = Harness::udpin(1);
    h.gcs[0].take();
    h.gcs[0].send_v1(&cmd_long(
        1,
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        0,
    ));
    h.deliver(1);
    let rx = h.gcs[0].take();
    assert_eq!(acks(&rx).len(), 1, "MAVLink 1 command answered");
    assert!(h.veh.status.armed);
    // Junk and a corrupted frame.
    let mut buf = Vec::new();
    mavlink::write_v2_msg(&mut buf, mavlink::MavHeader::default(), &gcs_heartbeat()).unwrap();
    let n = buf.len();
    buf[n - 1] ^= 0x55;
    h.gcs[0].send_raw(&buf);
    h.deliver_bad(1);
    h.gcs[0].send_raw(&[0x00, 0x11, 0x22]);
    h.deliver_bad(1);
    assert_eq!(h.link.stats().bad_frames, 2);
}

#[test]
fn timesync_answers_with_sim_time() {
    let mut h = Harness::udpin(1);
    h.run_for(1_000_000);
    let rx = h.exchange(
        0,
        &MavMessage::TIMESYNC(TIMESYNC_DATA {
            tc1: 0,
            ts1: 123_456,
            target_system: 0,
            target_component: 0,
        }),
    );
    let ts = rx.iter().find_map(|r| match &r.msg {
        MavMessage::TIMESYNC(t) => Some(t.clone()),
        _ => None,
    });
    let ts = ts.unwrap();
    assert_eq!(ts.ts1, 123_456);
    assert_eq!(ts.tc1, h.now_us as i64 * 1000);
}

#[test]
fn autopilot_version_on_request_is_stable_and_has_capabilities() {
    let mut h = Harness::udpin(5);
    let rx = h.exchange(
        0,
        &cmd_long(
            5,
            MavCmd::MAV_CMD_REQUEST_MESSAGE,
            [148.0, NAN, NAN, NAN, NAN, NAN, NAN],
            0,
        ),
    );
    assert_eq!(acks(&rx)[0].1.result, MavResult::MAV_RESULT_ACCEPTED);
    let av = rx.iter().find_map(|r| match &r.msg {
        MavMessage::AUTOPILOT_VERSION(a) => Some((r.header.component_id, a.clone())),
        _ => None,
    });
    let (comp, av) = av.unwrap();
    assert_eq!(comp, 1);
    let caps = av.capabilities.bits();
    for bit in [1, 2, 4, 8, 16, 64, 128, 256, 8192] {
        assert!(caps & bit != 0, "capability {bit}");
    }
    let rx = h.exchange(
        0,
        &cmd_long(
            5,
            MavCmd::MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES,
            [1.0, NAN, NAN, NAN, NAN, NAN, NAN],
            0,
        ),
    );
    let av2 = rx.iter().find_map(|r| match &r.msg {
        MavMessage::AUTOPILOT_VERSION(a) => Some(a.clone()),
        _ => None,
    });
    let av2 = av2.unwrap();
    assert_eq!(av2.uid, av.uid);
    assert_eq!(av2.flight_sw_version, av.flight_sw_version);
    // Another vehicle gets another UID; the same sysid in a new process the same one.
    let mut other = Harness::udpin(6);
    let rx = other.exchange(
        0,
        &cmd_long(
            6,
            MavCmd::MAV_CMD_REQUEST_MESSAGE,
            [148.0, NAN, NAN, NAN, NAN, NAN, NAN],
            0,
        ),
    );
    let uid6 = rx.iter().find_map(|r| match &r.msg {
        MavMessage::AUTOPILOT_VERSION(a) => Some(a.uid),
        _ => None,
    });
    assert_ne!(uid6, Some(av.uid));
    let mut again = Harness::udpin(5);
    let rx = again.exchange(
        0,
        &cmd_long(
            5,
            MavCmd::MAV_CMD_REQUEST_MESSAGE,
            [148.0, NAN, NAN, NAN, NAN, NAN, NAN],
            0,
        ),
    );
    let uid5 = rx.iter().find_map(|r| match &r.msg {
        MavMessage::AUTOPILOT_VERSION(a) => Some(a.uid),
        _ => None,
    });
    assert_eq!(uid5, Some(av.uid));
}

#[test]
fn ftp_is_nakked() {
    let mut h = Harness::udpin(1);
    let mut payload = [0u8; 251];
    payload[0] = 9; // seq
    payload[3] = 4; // OpenFileRO
    let rx = h.exchange(
        0,
        &MavMessage::FILE_TRANSFER_PROTOCOL(FILE_TRANSFER_PROTOCOL_DATA {
            target_network: 0,
            target_system: 1,
            target_component: 1,
            payload,
        }),
    );
    let nak = rx.iter().find_map(|r| match &r.msg {
        MavMessage::FILE_TRANSFER_PROTOCOL(f) => Some(f.clone()),
        _ => None,
    });
    let nak = nak.unwrap();
    assert_eq!(nak.target_system, 255);
    assert_eq!(nak.payload[0], 10, "seq + 1");
    assert_eq!(nak.payload[3], 129, "NAK");
    assert_eq!(nak.payload[5], 4, "request opcode echoed");
}

#[test]
fn udpout_sends_first_and_answers_the_peer() {
    let mut gcs = Gcs::new(255, 190, None);
    let mut h = Harness::new(2, vec![LinkSpec::UdpOut(gcs.addr())]);
    h.run_for(1_000_000);
    gcs.drain(h.now_us);
    let rx = gcs.take();
    assert!(
        count(&rx, 0) >= 1,
        "heartbeat sent to the fixed peer without it speaking"
    );
    // The GCS replies to the address it heard from.
    gcs.send(&cmd_long(
        2,
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        [1.0, 0.0, NAN, NAN, NAN, NAN, NAN],
        0,
    ));
    h.gcs.push(gcs);
    h.deliver(1);
    let rx = h.gcs[0].take();
    assert_eq!(acks(&rx).len(), 1);
    assert!(h.veh.status.armed);
}

#[test]
fn two_clients_both_see_telemetry_and_both_can_command() {
    let mut h = Harness::udpin(1);
    let b = h.add_gcs(245, 190);
    h.gcs[0].take();
    h.gcs[b].take();
    h.run_for(2_000_000);
    assert_eq!(count(&h.gcs[0].take(), 0), 2);
    assert_eq!(count(&h.gcs[b].take(), 0), 2);
    let rx = h.exchange(
        b,
        &cmd_long(
            1,
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            [1.0, 0.0, NAN, NAN, NAN, NAN, NAN],
            0,
        ),
    );
    let a = acks(&rx);
    assert_eq!(a.len(), 1);
    assert_eq!(
        (a[0].1.target_system, a[0].1.target_component),
        (245, 190),
        "ack targets the sender"
    );
    assert!(
        acks(&h.gcs[0].take()).is_empty(),
        "the other client gets no ack"
    );
}

#[test]
fn stream_rates_are_per_link() {
    let any = "127.0.0.1:0".parse().unwrap();
    let mut h = Harness::new(1, vec![LinkSpec::UdpIn(any), LinkSpec::UdpIn(any)]);
    let addrs = h.link.local_addrs();
    assert_eq!(addrs.len(), 2);
    assert_ne!(addrs[0].port(), addrs[1].port());
    for (sysid, addr) in [(255u8, addrs[0]), (245, addrs[1])] {
        let mut g = Gcs::new(sysid, 190, Some(addr));
        g.send(&gcs_heartbeat());
        h.gcs.push(g);
    }
    h.deliver(2);
    // Stop ATTITUDE on link 0 only.
    h.exchange(
        0,
        &cmd_long(
            1,
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            [30.0, -1.0, NAN, NAN, NAN, NAN, NAN],
            0,
        ),
    );
    h.gcs[1].take();
    h.run_for(2_000_000);
    assert_eq!(count(&h.gcs[0].take(), 30), 0);
    assert_eq!(count(&h.gcs[1].take(), 30), 20);
}
