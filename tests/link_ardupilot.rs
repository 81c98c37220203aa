//! The ArduPilot personality over real sockets (UDP here; TCP in tests/link_tcp.rs and
//! the Python tests): identity, ArduCopter mode numbers and refusals, arming and
//! take-off rules, streams off until asked, missions with item 0 = home, parameters
//! under ArduCopter names sent C-cast.
#![allow(deprecated)]

#[path = "link_fake.rs"]
mod fake;

use fake::*;
use mavlink::dialects::common::*;
use mavlink::Message;
use quadsitl::autopilot::command::Command;
use quadsitl::autopilot::status::{FlightMode, LandedState};
use quadsitl::link::{Autopilot, LinkSpec};

fn ardu() -> Harness {
    let mut h = Harness::new(1, vec![LinkSpec::UdpIn("127.0.0.1:0".parse().unwrap())]);
    h.link.set_autopilot(Autopilot::ArduPilot, 0);
    assert_eq!(h.link.autopilot(), Autopilot::ArduPilot);
    h.add_gcs(255, 190);
    h
}

fn heartbeat(rx: &[Rx]) -> HEARTBEAT_DATA {
    rx.iter()
        .rev()
        .find_map(|r| match &r.msg {
            MavMessage::HEARTBEAT(h) => Some(h.clone()),
            _ => None,
        })
        .expect("a heartbeat")
}

fn set_mode(h: &mut Harness, num: f32) -> (MavResult, Vec<String>) {
    let rx = h.exchange(
        0,
        &cmd_long(
            1,
            MavCmd::MAV_CMD_DO_SET_MODE,
            [1.0, num, 0.0, 0.0, 0.0, 0.0, 0.0],
            0,
        ),
    );
    (acks(&rx)[0].1.result, texts(&rx))
}

#[test]
fn heartbeat_modes_and_refusals_as_arducopter() {
    let mut h = ardu();
    h.gcs[0].take();
    h.run_for(1_000_000);
    let rx = h.gcs[0].take();
    let hb = heartbeat(&rx);
    assert_eq!(hb.autopilot, MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA);
    assert_eq!(hb.mavtype, MavType::MAV_TYPE_QUADROTOR);
    assert_eq!(hb.custom_mode, 5, "hold without a selection reads LOITER");
    // ArduPilot sends little until asked: HEARTBEAT only.
    assert!(
        rx.iter().all(|r| matches!(
            r.msg,
            MavMessage::HEARTBEAT(_) | MavMessage::STATUSTEXT(_) | MavMessage::MISSION_CURRENT(_)
        )),
        "{:?}",
        rx.iter().map(|r| r.msg.message_id()).collect::<Vec<_>>()
    );
    assert_eq!(set_mode(&mut h, 4.0).0, MavResult::MAV_RESULT_ACCEPTED);
    assert_eq!(
        h.veh.commands.last(),
        Some(&Command::SetMode(FlightMode::Hold))
    );
    h.run_for(1_000_000);
    assert_eq!(heartbeat(&h.gcs[0].take()).custom_mode, 4, "GUIDED");
    let (r, t) = set_mode(&mut h, 1.0);
    assert_eq!(r, MavResult::MAV_RESULT_UNSUPPORTED);
    assert!(t.iter().any(|t| t.contains("ACRO")), "{t:?}");
    let (r, t) = set_mode(&mut h, 99.0);
    assert_eq!(r, MavResult::MAV_RESULT_UNSUPPORTED);
    assert!(t.iter().any(|t| t == "No such mode 99"), "{t:?}");
    let (r, _) = set_mode(&mut h, 2.5);
    assert_eq!(r, MavResult::MAV_RESULT_DENIED);

    // Arming in RTL is refused the ArduCopter way; in GUIDED it goes through.
    assert_eq!(set_mode(&mut h, 6.0).0, MavResult::MAV_RESULT_ACCEPTED);
    let arm = cmd_long(
        1,
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        0,
    );
    let rx = h.exchange(0, &arm);
    assert_eq!(acks(&rx)[0].1.result, MavResult::MAV_RESULT_FAILED);
    assert_eq!(texts(&rx), vec!["Arm: Mode not armable".to_string()]);
    assert!(!h.veh.status.armed);
    assert_eq!(set_mode(&mut h, 4.0).0, MavResult::MAV_RESULT_ACCEPTED);
    let rx = h.exchange(0, &arm);
    assert_eq!(acks(&rx)[0].1.result, MavResult::MAV_RESULT_ACCEPTED);
    assert!(h.veh.status.armed);

    // Take-off: param 7 is metres above home.
    let rx = h.exchange(
        0,
        &cmd_long(
            1,
            MavCmd::MAV_CMD_NAV_TAKEOFF,
            [0.0, 0.0, 0.0, f32::NAN, 0.0, 0.0, 12.0],
            0,
        ),
    );
    assert_eq!(acks(&rx)[0].1.result, MavResult::MAV_RESULT_ACCEPTED);
    match h.veh.commands.last() {
        Some(Command::Takeoff {
            alt_amsl_m: Some(a),
            ..
        }) => assert!((a - (HOME.alt_amsl_m + 12.0)).abs() < 1e-6, "{a}"),
        other => panic!("{other:?}"),
    }
    // In the air the take-off climbs (Takeoff) and the heartbeat still says GUIDED.
    h.veh.status.mode = FlightMode::Takeoff;
    h.veh.status.landed = LandedState::InAir;
    h.gcs[0].take();
    h.run_for(1_000_000);
    let hb = heartbeat(&h.gcs[0].take());
    assert_eq!(hb.custom_mode, 4);
    assert_ne!(hb.base_mode.bits() & 128, 0, "armed");
    // A failsafe RTL (the autopilot's own) is reported as RTL.
    h.veh.status.mode = FlightMode::ReturnToLaunch;
    h.run_for(1_000_000);
    assert_eq!(heartbeat(&h.gcs[0].take()).custom_mode, 6);
}

#[test]
fn streams_start_on_request_data_stream() {
    let mut h = ardu();
    h.gcs[0].take();
    h.run_for(2_000_000);
    assert_eq!(
        count(&h.gcs[0].take(), 33),
        0,
        "no GLOBAL_POSITION_INT unasked"
    );
    h.gcs[0].send(&MavMessage::REQUEST_DATA_STREAM(REQUEST_DATA_STREAM_DATA {
        req_message_rate: 4,
        target_system: 1,
        target_component: 1,
        req_stream_id: MavDataStream::MAV_DATA_STREAM_POSITION,
        start_stop: 1,
    }));
    h.deliver(1);
    h.gcs[0].take();
    h.run_for(2_000_000);
    let rx = h.gcs[0].take();
    assert_eq!(count(&rx, 33), 8, "GLOBAL_POSITION_INT at 4 Hz");
    assert_eq!(count(&rx, 30), 0, "ATTITUDE is EXTRA1, not asked");
}

fn item(seq: u16, cmd: MavCmd, lat: f64, lon: f64, alt: f32) -> MavMessage {
    MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
        param1: 0.0,
        param2: 0.0,
        param3: 0.0,
        param4: 0.0,
        x: (lat * 1e7) as i32,
        y: (lon * 1e7) as i32,
        z: alt,
        seq,
        command: cmd,
        target_system: 1,
        target_component: 1,
        frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        current: 0,
        autocontinue: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    })
}

#[test]
fn mission_item_0_is_home() {
    let mut h = ardu();
    let count_msg = MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count: 3,
        target_system: 1,
        target_component: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        opaque_id: 0,
    });
    let rx = h.exchange(0, &count_msg);
    assert!(rx
        .iter()
        .any(|r| matches!(&r.msg, MavMessage::MISSION_REQUEST_INT(m) if m.seq == 0)));
    let items = [
        item(0, MavCmd::MAV_CMD_NAV_WAYPOINT, 1.0, 2.0, 3.0), // a client's "home"
        item(1, MavCmd::MAV_CMD_NAV_TAKEOFF, 0.0, 0.0, 10.0),
        item(2, MavCmd::MAV_CMD_NAV_WAYPOINT, 45.001, 15.0, 10.0),
    ];
    for (k, it) in items.iter().enumerate() {
        let rx = h.exchange(0, it);
        if k < 2 {
            assert!(rx.iter().any(
                |r| matches!(&r.msg, MavMessage::MISSION_REQUEST_INT(m) if m.seq == k as u16 + 1)
            ));
        } else {
            assert!(
                rx.iter().any(|r| matches!(&r.msg,
                MavMessage::MISSION_ACK(a) if a.mavtype == MavMissionResult::MAV_MISSION_ACCEPTED))
            );
        }
    }
    assert_eq!(h.veh.mission.len(), 2, "item 0 dropped");
    assert_eq!(h.veh.mission[0].command, 22);
    // Download: count 3, item 0 is the vehicle's home.
    let rx = h.exchange(
        0,
        &MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        }),
    );
    assert!(rx
        .iter()
        .any(|r| matches!(&r.msg, MavMessage::MISSION_COUNT(c) if c.count == 3)));
    let req = |seq| {
        MavMessage::MISSION_REQUEST(MISSION_REQUEST_DATA {
            seq,
            target_system: 1,
            target_component: 1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        })
    };
    let rx = h.exchange(0, &req(0));
    let home = rx
        .iter()
        .find_map(|r| match &r.msg {
            MavMessage::MISSION_ITEM(m) => Some(m.clone()),
            _ => None,
        })
        .expect("item 0");
    assert!((f64::from(home.x) - HOME.lat_deg).abs() < 1e-5);
    assert!((f64::from(home.z) - HOME.alt_amsl_m).abs() < 1e-3);
    let rx = h.exchange(0, &req(2));
    assert!(rx
        .iter()
        .any(|r| matches!(&r.msg, MavMessage::MISSION_ITEM(m) if m.seq == 2 && (m.x - 45.001).abs() < 1e-5)));
    // MISSION_CURRENT counts with home: stored item 0 is wire item 1, total 3.
    let rx = h.exchange(
        0,
        &cmd_long(
            1,
            MavCmd::MAV_CMD_REQUEST_MESSAGE,
            [42.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            0,
        ),
    );
    let mc = rx
        .into_iter()
        .find_map(|r| match r.msg {
            MavMessage::MISSION_CURRENT(m) => Some(m),
            _ => None,
        })
        .expect("MISSION_CURRENT");
    assert_eq!((mc.seq, mc.total), (1, 3));
}

#[test]
fn parameters_use_arducopter_names_and_c_cast() {
    let mut h = ardu();
    let read = |name: &str| {
        MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
            param_index: -1,
            target_system: 1,
            target_component: 1,
            param_id: name.into(),
        })
    };
    let value = |rx: &[Rx]| {
        rx.iter().find_map(|r| match &r.msg {
            MavMessage::PARAM_VALUE(p) => Some(p.clone()),
            _ => None,
        })
    };
    // RTL_ALT [cm, INT32] is RTL_RETURN_ALT [m] × 100, sent as the plain number.
    let p = value(&h.exchange(0, &read("RTL_ALT"))).expect("RTL_ALT");
    assert_eq!(p.param_type, MavParamType::MAV_PARAM_TYPE_INT32);
    assert_eq!(p.param_value, 3000.0);
    let set = MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: 4500.0,
        target_system: 1,
        target_component: 1,
        param_id: "RTL_ALT".into(),
        param_type: MavParamType::MAV_PARAM_TYPE_INT32,
    });
    let p = value(&h.exchange(0, &set)).expect("echo");
    assert_eq!(p.param_value, 4500.0);
    assert_eq!(h.veh.params.get("RTL_RETURN_ALT"), 45.0);
    // Our own names are not served under this personality.
    assert!(value(&h.exchange(0, &read("RTL_RETURN_ALT"))).is_none());
    // The banner precedes a parameter list.
    let rx = h.exchange(
        0,
        &MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 1,
        }),
    );
    let t = texts(&rx);
    assert!(t[0].starts_with("ArduCopter V4."), "{t:?}");
    assert_eq!(t[1], "Frame: QUAD/X");
}

#[test]
fn sr_parameters_set_stream_rates_per_link() {
    let mut h = ardu();
    let value = |rx: &[Rx], name: &str| {
        rx.iter().find_map(|r| match &r.msg {
            MavMessage::PARAM_VALUE(p) if p.param_id.to_str().ok() == Some(name) => Some(p.clone()),
            _ => None,
        })
    };
    let read = MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
        param_index: -1,
        target_system: 1,
        target_component: 1,
        param_id: "SR0_POSITION".into(),
    });
    let p = value(&h.exchange(0, &read), "SR0_POSITION").expect("SR0_POSITION");
    assert_eq!(p.param_type, MavParamType::MAV_PARAM_TYPE_INT16);
    assert_eq!(p.param_value, 0.0, "off until asked");
    let set = MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: 4.0,
        target_system: 1,
        target_component: 1,
        param_id: "SR0_POSITION".into(),
        param_type: MavParamType::MAV_PARAM_TYPE_INT16,
    });
    let p = value(&h.exchange(0, &set), "SR0_POSITION").expect("echo");
    assert_eq!(p.param_value, 4.0);
    h.gcs[0].take();
    h.run_for(2_000_000);
    assert_eq!(
        count(&h.gcs[0].take(), 33),
        8,
        "GLOBAL_POSITION_INT at 4 Hz"
    );
    // Only links that exist: this vehicle has one.
    let read1 = MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
        param_index: -1,
        target_system: 1,
        target_component: 1,
        param_id: "SR1_POSITION".into(),
    });
    assert!(value(&h.exchange(0, &read1), "SR1_POSITION").is_none());
}
