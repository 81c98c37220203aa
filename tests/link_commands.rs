//! Commands over real UDP: one COMMAND_ACK per command, from component 1, to the sender,
//! in the same poll; NaN = unset, NaN/inf where a number is needed = DENIED; unknown =
//! UNSUPPORTED; retransmissions re-acked without acting twice. Setpoints and events.
#![allow(deprecated)]

#[path = "link_fake.rs"]
mod fake;

use fake::*;
use mavlink::dialects::common::*;
use mavlink::{MAVLinkV2MessageRaw, MavHeader, MessageData};
use quadsitl::autopilot::command::{Command, GeoPoint, ManualInput, Setpoint};
use quadsitl::autopilot::status::{Event, FlightMode};
use quadsitl::world::failures::{FailureRequest, FailureType, FailureUnit};
use quadsitl::Vec3;

/// Send one command, check exactly one ACK (component 1, echoing the command, targeting
/// the sender) and return its result, the STATUSTEXTs and everything received.
fn run(h: &mut Harness, msg: &MavMessage, cmd: MavCmd) -> (MavResult, Vec<String>, Vec<Rx>) {
    let rx = h.exchange(0, msg);
    let a = acks(&rx);
    assert_eq!(a.len(), 1, "exactly one ack for {cmd:?}: {a:?}");
    let (hdr, ack) = &a[0];
    assert_eq!(hdr.component_id, 1);
    assert_eq!(ack.command, cmd);
    assert_eq!((ack.target_system, ack.target_component), (255, 190));
    (ack.result, texts(&rx), rx)
}

fn long(h: &mut Harness, cmd: MavCmd, p: [f32; 7]) -> (MavResult, Vec<String>) {
    let (r, t, _) = run(h, &cmd_long(1, cmd, p, 0), cmd);
    (r, t)
}

const N: f32 = f32::NAN;
use MavResult::*;

#[test]
fn arm_disarm_and_force() {
    let mut h = Harness::udpin(1);
    assert_eq!(
        long(
            &mut h,
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            [1.0, 0.0, N, N, N, N, N]
        )
        .0,
        MAV_RESULT_ACCEPTED
    );
    assert_eq!(h.veh.commands.last(), Some(&Command::Arm { force: false }));
    assert_eq!(
        long(
            &mut h,
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            [0.0, 21196.0, N, N, N, N, N]
        )
        .0,
        MAV_RESULT_ACCEPTED
    );
    assert_eq!(
        h.veh.commands.last(),
        Some(&Command::Disarm { force: true })
    );
    let (r, t) = long(&mut h, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [N; 7]);
    assert_eq!(r, MAV_RESULT_DENIED);
    assert_eq!(t.len(), 1, "reason published: {t:?}");
    let (r, _) = long(
        &mut h,
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        [f32::INFINITY, 0.0, N, N, N, N, N],
    );
    assert_eq!(r, MAV_RESULT_DENIED);
    assert_eq!(
        h.veh.commands.len(),
        2,
        "refused commands never reach the vehicle"
    );
}

#[test]
fn takeoff_land_rtl_hold() {
    let mut h = Harness::udpin(1);
    // Disarmed: the vehicle refuses and says why.
    let (r, t) = long(&mut h, MavCmd::MAV_CMD_NAV_TAKEOFF, [N; 7]);
    assert_eq!(r, MAV_RESULT_DENIED);
    assert_eq!(t, vec!["takeoff: vehicle disarmed".to_string()]);
    assert_eq!(
        h.veh.commands.last(),
        Some(&Command::Takeoff {
            alt_amsl_m: None,
            yaw_rad: None
        })
    );
    h.veh.status.armed = true;
    assert_eq!(
        long(
            &mut h,
            MavCmd::MAV_CMD_NAV_TAKEOFF,
            [N, N, N, N, N, N, 120.0]
        )
        .0,
        MAV_RESULT_ACCEPTED
    );
    assert_eq!(
        h.veh.commands.last(),
        Some(&Command::Takeoff {
            alt_amsl_m: Some(120.0),
            yaw_rad: None
        })
    );
    assert_eq!(
        long(
            &mut h,
            MavCmd::MAV_CMD_NAV_TAKEOFF,
            [N, N, N, N, N, N, f32::INFINITY]
        )
        .0,
        MAV_RESULT_DENIED
    );
    assert_eq!(
        long(&mut h, MavCmd::MAV_CMD_NAV_LAND, [N; 7]).0,
        MAV_RESULT_ACCEPTED
    );
    assert_eq!(
        h.veh.commands.last(),
        Some(&Command::Land {
            at: None,
            yaw_rad: None
        })
    );
    assert_eq!(
        long(&mut h, MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH, [N; 7]).0,
        MAV_RESULT_ACCEPTED
    );
    assert_eq!(h.veh.commands.last(), Some(&Command::ReturnToLaunch));
    assert_eq!(
        long(&mut h, MavCmd::MAV_CMD_NAV_LOITER_UNLIM, [N; 7]).0,
        MAV_RESULT_ACCEPTED
    );
    assert_eq!(h.veh.commands.last(), Some(&Command::Hold));
}

#[test]
fn set_mode_px4_custom_modes() {
    let mut h = Harness::udpin(1);
    // MAVSDK hold with a stale armed bit.
    assert_eq!(
        long(
            &mut h,
            MavCmd::MAV_CMD_DO_SET_MODE,
            [129.0, 4.0, 3.0, N, N, N, N]
        )
        .0,
        MAV_RESULT_ACCEPTED
    );
    assert_eq!(
        h.veh.commands.last(),
        Some(&Command::SetMode(FlightMode::Hold))
    );
    assert_eq!(
        long(
            &mut h,
            MavCmd::MAV_CMD_DO_SET_MODE,
            [1.0, 6.0, 0.0, N, N, N, N]
        )
        .0,
        MAV_RESULT_ACCEPTED
    );
    assert_eq!(
        h.veh.commands.last(),
        Some(&Command::SetMode(FlightMode::Offboard))
    );
    assert_eq!(
        long(
            &mut h,
            MavCmd::MAV_CMD_DO_SET_MODE,
            [1.0, 4.0, 5.0, N, N, N, N]
        )
        .0,
        MAV_RESULT_ACCEPTED
    );
    assert_eq!(
        h.veh.commands.last(),
        Some(&Command::SetMode(FlightMode::ReturnToLaunch))
    );
    let (r, t) = long(
        &mut h,
        MavCmd::MAV_CMD_DO_SET_MODE,
        [1.0, 5.0, 0.0, N, N, N, N],
    );
    assert_eq!(r, MAV_RESULT_UNSUPPORTED);
    assert_eq!(t.len(), 1);
    assert_eq!(
        long(&mut h, MavCmd::MAV_CMD_DO_SET_MODE, [1.0, N, N, N, N, N, N]).0,
        MAV_RESULT_DENIED
    );
    assert_eq!(h.veh.commands.len(), 3);
    // The heartbeat reports the new mode (custom_mode RTL = 4/5).
    h.gcs[0].take();
    h.run_for(1_000_000);
    let hb = h.gcs[0].take().into_iter().find_map(|r| match r.msg {
        MavMessage::HEARTBEAT(hb) => Some(hb.custom_mode),
        _ => None,
    });
    assert_eq!(hb, Some((4 << 16) | (5 << 24)));
}

#[test]
fn mission_commands_speed_home() {
    let mut h = Harness::udpin(1);
    let (r, t) = long(&mut h, MavCmd::MAV_CMD_MISSION_START, [N; 7]);
    assert_eq!(r, MAV_RESULT_DENIED);
    assert_eq!(t, vec!["no mission".to_string()]);
    assert_eq!(
        long(
            &mut h,
            MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT,
            [3.0, N, N, N, N, N, N]
        )
        .0,
        MAV_RESULT_DENIED
    );
    assert_eq!(
        long(&mut h, MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT, [N; 7]).0,
        MAV_RESULT_DENIED
    );
    assert_eq!(
        long(
            &mut h,
            MavCmd::MAV_CMD_DO_CHANGE_SPEED,
            [1.0, 5.0, N, N, N, N, N]
        )
        .0,
        MAV_RESULT_ACCEPTED
    );
    assert_eq!(
        h.veh.commands.last(),
        Some(&Command::ChangeSpeed {
            speed_type: 1,
            speed_m_s: Some(5.0)
        })
    );
    // The climb type reaches the vehicle as such; an unknown type is refused.
    assert_eq!(
        long(
            &mut h,
            MavCmd::MAV_CMD_DO_CHANGE_SPEED,
            [2.0, 1.5, N, N, N, N, N]
        )
        .0,
        MAV_RESULT_ACCEPTED
    );
    assert_eq!(
        h.veh.commands.last(),
        Some(&Command::ChangeSpeed {
            speed_type: 2,
            speed_m_s: Some(1.5)
        })
    );
    assert_eq!(
        long(
            &mut h,
            MavCmd::MAV_CMD_DO_CHANGE_SPEED,
            [4.0, 1.5, N, N, N, N, N]
        )
        .0,
        MAV_RESULT_DENIED
    );
    assert_eq!(
        long(
            &mut h,
            MavCmd::MAV_CMD_DO_CHANGE_SPEED,
            [1.0, f32::NEG_INFINITY, N, N, N, N, N]
        )
        .0,
        MAV_RESULT_DENIED
    );
    assert_eq!(
        long(&mut h, MavCmd::MAV_CMD_DO_SET_HOME, [1.0, N, N, N, N, N, N]).0,
        MAV_RESULT_ACCEPTED
    );
    assert_eq!(h.veh.commands.last(), Some(&Command::SetHome(None)));
    assert_eq!(
        long(
            &mut h,
            MavCmd::MAV_CMD_DO_SET_HOME,
            [0.0, N, N, N, 45.5, 15.5, 200.0]
        )
        .0,
        MAV_RESULT_ACCEPTED
    );
    assert_eq!(
        h.veh.commands.last(),
        Some(&Command::SetHome(Some(GeoPoint {
            lat_deg: 45.5,
            lon_deg: 15.5,
            alt_amsl_m: 200.0
        })))
    );
    assert_eq!(
        long(
            &mut h,
            MavCmd::MAV_CMD_DO_SET_HOME,
            [0.0, N, N, N, 95.0, 15.5, 200.0]
        )
        .0,
        MAV_RESULT_DENIED
    );
}

#[test]
fn reposition_as_mavsdk_goto_location() {
    let mut h = Harness::udpin(1);
    let goto = MavMessage::COMMAND_INT(COMMAND_INT_DATA {
        param1: -1.0,
        param2: 1.0,
        param3: 0.0,
        param4: 1.5,
        x: 450_010_000,
        y: 150_020_000,
        z: 130.0,
        command: MavCmd::MAV_CMD_DO_REPOSITION,
        target_system: 1,
        target_component: 1,
        frame: MavFrame::MAV_FRAME_GLOBAL,
        current: 0,
        autocontinue: 0,
    });
    let (r, _, _) = run(&mut h, &goto, MavCmd::MAV_CMD_DO_REPOSITION);
    assert_eq!(r, MAV_RESULT_ACCEPTED);
    match h.veh.commands.last() {
        Some(Command::Reposition {
            lat_deg,
            lon_deg,
            alt_amsl_m,
            speed_m_s,
            yaw_rad,
        }) => {
            assert!((lat_deg.unwrap() - 45.001).abs() < 1e-9);
            assert!((lon_deg.unwrap() - 15.002).abs() < 1e-9);
            assert_eq!(*alt_amsl_m, Some(130.0));
            assert_eq!(*speed_m_s, None, "-1 = keep speed");
            assert_eq!(*yaw_rad, Some(1.5));
        }
        other => panic!("{other:?}"),
    }
    // Relative-altitude frame adds home's altitude.
    let mut rel = goto.clone();
    if let MavMessage::COMMAND_INT(c) = &mut rel {
        c.frame = MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT;
        c.z = 20.0;
        c.param4 = f32::NAN;
    }
    run(&mut h, &rel, MavCmd::MAV_CMD_DO_REPOSITION);
    assert!(
        matches!(h.veh.commands.last(), Some(Command::Reposition { alt_amsl_m: Some(a), yaw_rad: None, .. }) if (*a - 120.0).abs() < 1e-9)
    );
    // A local frame is not a position we can go to.
    let mut local = goto;
    if let MavMessage::COMMAND_INT(c) = &mut local {
        c.frame = MavFrame::MAV_FRAME_LOCAL_NED;
    }
    assert_eq!(
        run(&mut h, &local, MavCmd::MAV_CMD_DO_REPOSITION).0,
        MAV_RESULT_UNSUPPORTED
    );
}

#[test]
fn home_position_failure_injection_and_unknown_commands() {
    let mut h = Harness::udpin(1);
    let (r, _, rx) = run(
        &mut h,
        &cmd_long(1, MavCmd::MAV_CMD_GET_HOME_POSITION, [N; 7], 0),
        MavCmd::MAV_CMD_GET_HOME_POSITION,
    );
    assert_eq!(r, MAV_RESULT_ACCEPTED);
    assert_eq!(count(&rx, 242), 1);
    h.veh.status.home = None;
    assert_eq!(
        long(&mut h, MavCmd::MAV_CMD_GET_HOME_POSITION, [N; 7]).0,
        MAV_RESULT_TEMPORARILY_REJECTED
    );
    // INJECT_FAILURE: the link translates (SYS_FAILURE_EN is the autopilot's to check)…
    long(
        &mut h,
        MavCmd::MAV_CMD_INJECT_FAILURE,
        [101.0, 1.0, 2.0, N, N, N, N],
    );
    assert_eq!(
        h.veh.commands.last(),
        Some(&Command::InjectFailure(FailureRequest {
            unit: FailureUnit::Motor,
            kind: FailureType::Off,
            instance: 2
        }))
    );
    // …and refuses what is not a failure unit / type, with a reason.
    let (r, t) = long(
        &mut h,
        MavCmd::MAV_CMD_INJECT_FAILURE,
        [4.0, 42.0, 0.0, N, N, N, N],
    );
    assert_eq!(r, MAV_RESULT_DENIED);
    assert_eq!(t.len(), 1);
    assert_eq!(
        long(
            &mut h,
            MavCmd::MAV_CMD_DO_SET_SERVO,
            [1.0, 1500.0, N, N, N, N, N]
        )
        .0,
        MAV_RESULT_UNSUPPORTED
    );
    // An id the dialect does not know at all: answered UNSUPPORTED with that id.
    let mut raw = MAVLinkV2MessageRaw::new();
    let hdr = MavHeader {
        system_id: 255,
        component_id: 190,
        sequence: 0,
    };
    raw.serialize_message(hdr, &cmd_long(1, MavCmd::MAV_CMD_DO_SET_SERVO, [1.0; 7], 1));
    let len = usize::from(raw.payload_length());
    let b = raw.as_mut_slice();
    b[10 + 28..10 + 30].copy_from_slice(&31_999u16.to_le_bytes());
    let crc = mavlink::calculate_crc(&b[1..10 + len], COMMAND_LONG_DATA::EXTRA_CRC);
    b[10 + len..12 + len].copy_from_slice(&crc.to_le_bytes());
    h.gcs[0].take();
    h.gcs[0].send_raw(raw.raw_bytes());
    h.deliver(1);
    // The typed decoder cannot read an ack for an unknown id either; check the raw bytes:
    // MAVLink 2 COMMAND_ACK (id 77), command 31999, result UNSUPPORTED (3), to 255/190.
    let acked = h.gcs[0].raw.iter().any(|b| {
        b.len() > 20
            && b[0] == 0xFD
            && b[7] == 77
            && u16::from_le_bytes([b[10], b[11]]) == 31_999
            && b[12] == 3
            && b[18] == 255
            && b[19] == 190
    });
    assert!(acked, "raw UNSUPPORTED ack for an unknown command id");
    assert_eq!(h.link.stats().unparsed, 1);
}

#[test]
fn retransmission_is_acked_again_without_acting_twice() {
    let mut h = Harness::udpin(1);
    let (r, _, _) = run(
        &mut h,
        &cmd_long(
            1,
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            [1.0, 0.0, N, N, N, N, N],
            0,
        ),
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
    );
    assert_eq!(r, MAV_RESULT_ACCEPTED);
    for conf in 1..=3 {
        let (r, _, _) = run(
            &mut h,
            &cmd_long(
                1,
                MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
                [1.0, 0.0, N, N, N, N, N],
                conf,
            ),
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        );
        assert_eq!(r, MAV_RESULT_ACCEPTED);
    }
    assert_eq!(h.veh.commands.len(), 1, "acted once");
    // A takeoff retransmitted: same answer, no second call.
    let (r, _, _) = run(
        &mut h,
        &cmd_long(1, MavCmd::MAV_CMD_NAV_TAKEOFF, [N; 7], 0),
        MavCmd::MAV_CMD_NAV_TAKEOFF,
    );
    assert_eq!(r, MAV_RESULT_ACCEPTED, "armed by now");
    let (r, _, _) = run(
        &mut h,
        &cmd_long(1, MavCmd::MAV_CMD_NAV_TAKEOFF, [N; 7], 1),
        MavCmd::MAV_CMD_NAV_TAKEOFF,
    );
    assert_eq!(r, MAV_RESULT_ACCEPTED);
    assert_eq!(h.veh.commands.len(), 2);
    // The same command again with confirmation 0 is a new command.
    run(
        &mut h,
        &cmd_long(1, MavCmd::MAV_CMD_NAV_TAKEOFF, [N; 7], 0),
        MavCmd::MAV_CMD_NAV_TAKEOFF,
    );
    assert_eq!(h.veh.commands.len(), 3);
}

#[test]
fn offboard_and_manual_setpoints() {
    let mut h = Harness::udpin(1);
    // MAVSDK velocity setpoint (type_mask 0x9C7).
    h.exchange(
        0,
        &MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
            type_mask: PositionTargetTypemask::from_bits_retain(0x9C7),
            coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
            target_system: 1,
            target_component: 1,
            vx: 1.0,
            vy: 0.0,
            vz: -0.5,
            yaw: 0.25,
            ..Default::default()
        }),
    );
    match h.veh.setpoints.last() {
        Some(Setpoint::Trajectory(t)) => {
            assert_eq!(t.pos_ned_m, None);
            assert_eq!(t.vel_ned_m_s, Some(Vec3::new(1.0, 0.0, -0.5)));
            assert_eq!(t.yaw_rad, Some(0.25));
        }
        other => panic!("{other:?}"),
    }
    // All-NaN position setpoint: dropped, counted, one STATUSTEXT.
    let nan_sp = MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
        type_mask: PositionTargetTypemask::from_bits_retain(0x9F8),
        coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
        target_system: 1,
        target_component: 1,
        x: f32::NAN,
        y: f32::INFINITY,
        z: -5.0,
        yaw: f32::NAN,
        ..Default::default()
    });
    let rx = h.exchange(0, &nan_sp);
    assert_eq!(texts(&rx).len(), 1);
    let rx = h.exchange(0, &nan_sp);
    assert!(texts(&rx).is_empty(), "warned once");
    assert_eq!(h.veh.setpoints.len(), 1);
    assert_eq!(h.link.stats().setpoints_dropped, 2);
    // Global position 0.001° north of home at 10 m relative.
    h.exchange(
        0,
        &MavMessage::SET_POSITION_TARGET_GLOBAL_INT(SET_POSITION_TARGET_GLOBAL_INT_DATA {
            type_mask: PositionTargetTypemask::from_bits_retain(0xDF8),
            coordinate_frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            target_system: 1,
            target_component: 1,
            lat_int: 450_010_000,
            lon_int: 150_000_000,
            alt: 10.0,
            ..Default::default()
        }),
    );
    match h.veh.setpoints.last() {
        Some(Setpoint::Trajectory(t)) => {
            let p = t.pos_ned_m.unwrap();
            // WGS84: 0.001° of latitude at 45° is 111.13 m of meridian arc; the local
            // NED z of a point 10 m above home there lies 1 mm lower (Earth's curvature).
            assert!(
                (p.x - 111.13).abs() < 0.01 && p.y.abs() < 1e-6 && (p.z + 10.0).abs() < 2e-3,
                "{p:?}"
            );
        }
        other => panic!("{other:?}"),
    }
    // Attitude target: level, half thrust.
    h.exchange(
        0,
        &MavMessage::SET_ATTITUDE_TARGET(SET_ATTITUDE_TARGET_DATA {
            q: [1.0, 0.0, 0.0, 0.0],
            thrust: 0.5,
            type_mask: AttitudeTargetTypemask::from_bits_retain(0x7),
            target_system: 1,
            target_component: 1,
            ..Default::default()
        }),
    );
    assert!(
        matches!(h.veh.setpoints.last(), Some(Setpoint::Attitude(a)) if a.thrust == 0.5 && a.att.is_some() && a.rate_frd_rad_s.is_none())
    );
    // Sticks.
    h.exchange(
        0,
        &MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
            x: 0,
            y: 0,
            z: 0,
            r: 0,
            target: 1,
            ..Default::default()
        }),
    );
    assert_eq!(
        h.veh.setpoints.last(),
        Some(&Setpoint::Manual(ManualInput {
            pitch: 0.0,
            roll: 0.0,
            yaw: 0.0,
            throttle: 0.0
        }))
    );
    h.exchange(
        0,
        &MavMessage::RC_CHANNELS_OVERRIDE(RC_CHANNELS_OVERRIDE_DATA {
            chan1_raw: 1500,
            chan2_raw: 1500,
            chan3_raw: 1750,
            chan4_raw: 1500,
            target_system: 1,
            target_component: 1,
            ..Default::default()
        }),
    );
    assert_eq!(
        h.veh.setpoints.last(),
        Some(&Setpoint::Manual(ManualInput {
            pitch: 0.0,
            roll: 0.0,
            yaw: 0.0,
            throttle: 0.75
        }))
    );
    // MANUAL_CONTROL for another system is ignored.
    let n = h.veh.setpoints.len();
    h.exchange(
        0,
        &MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
            z: 500,
            target: 9,
            ..Default::default()
        }),
    );
    assert_eq!(h.veh.setpoints.len(), n);
}

#[test]
fn events_become_statustext_and_item_reached() {
    let mut h = Harness::udpin(1);
    h.gcs[0].take();
    h.veh.events.push(Event::Text {
        severity: 6,
        text: "Takeoff detected".into(),
    });
    h.veh.events.push(Event::MissionItemReached { seq: 2 });
    h.run_for(TICK_US);
    let rx = h.gcs[0].take();
    assert_eq!(texts(&rx), vec!["Takeoff detected".to_string()]);
    let reached: Vec<u16> = rx
        .iter()
        .filter_map(|r| match &r.msg {
            MavMessage::MISSION_ITEM_REACHED(m) => Some(m.seq),
            _ => None,
        })
        .collect();
    assert_eq!(reached, vec![2]);
}

#[test]
fn only_ground_station_heartbeats_reach_the_datalink_monitor() {
    let mut h = Harness::udpin(1);
    let n = h.veh.gcs_heartbeats.len();
    assert!(n >= 1, "the harness GCS said HEARTBEAT (MAV_TYPE_GCS)");
    h.exchange(0, &gcs_heartbeat());
    assert_eq!(h.veh.gcs_heartbeats.len(), n + 1);
    assert_eq!(h.veh.gcs_heartbeats.last(), Some(&h.now_us));
    // An onboard computer's (or another vehicle's) heartbeat is not a ground station.
    let MavMessage::HEARTBEAT(mut hb) = gcs_heartbeat() else {
        unreachable!()
    };
    hb.mavtype = MavType::MAV_TYPE_ONBOARD_CONTROLLER;
    h.exchange(0, &MavMessage::HEARTBEAT(hb.clone()));
    hb.mavtype = MavType::MAV_TYPE_QUADROTOR;
    h.exchange(0, &MavMessage::HEARTBEAT(hb));
    assert_eq!(h.veh.gcs_heartbeats.len(), n + 1);
}

#[test]
fn flight_termination_is_translated_and_nan_refused() {
    let mut h = Harness::udpin(1);
    let cmd = MavCmd::MAV_CMD_DO_FLIGHTTERMINATION;
    let rx = h.exchange(0, &cmd_long(1, cmd, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0));
    assert_eq!(acks(&rx)[0].1.result, MavResult::MAV_RESULT_ACCEPTED);
    assert_eq!(
        h.veh.commands.last(),
        Some(&Command::FlightTermination { on: true })
    );
    let n = h.veh.commands.len();
    let rx = h.exchange(0, &cmd_long(1, cmd, [NAN; 7], 0));
    assert_eq!(acks(&rx)[0].1.result, MavResult::MAV_RESULT_DENIED);
    assert_eq!(h.veh.commands.len(), n, "refused by the link");
}
