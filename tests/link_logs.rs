//! Flight logs over real UDP: a log per armed flight (a .tlog of what link 0 sent),
//! listed by LOG_REQUEST_LIST, read back by LOG_REQUEST_DATA in 90-byte LOG_DATA, with
//! the protocol's edge cases (no logs, offset past the end, unknown id, erase); and the
//! calibration / reboot commands translated for the vehicle.
#![allow(deprecated)]

#[path = "link_fake.rs"]
mod fake;

use fake::*;
use mavlink::dialects::common::*;
use quadsitl::autopilot::calibration::CalibrationRequest;
use quadsitl::autopilot::command::Command;
use quadsitl::autopilot::power::PowerAction;

const UTC0_US: u64 = 1_765_000_000_000_000;

fn list(h: &mut Harness) -> Vec<LOG_ENTRY_DATA> {
    let rx = h.exchange(
        0,
        &MavMessage::LOG_REQUEST_LIST(LOG_REQUEST_LIST_DATA {
            start: 0,
            end: 0xffff,
            target_system: 1,
            target_component: 1,
        }),
    );
    rx.iter()
        .filter_map(|r| match &r.msg {
            MavMessage::LOG_ENTRY(e) => Some(e.clone()),
            _ => None,
        })
        .collect()
}

fn request(h: &mut Harness, id: u16, ofs: u32, count: u32) -> Vec<LOG_DATA_DATA> {
    h.gcs[0].take();
    h.gcs[0].send(&MavMessage::LOG_REQUEST_DATA(LOG_REQUEST_DATA_DATA {
        ofs,
        count,
        id,
        target_system: 1,
        target_component: 1,
    }));
    h.deliver(1);
    h.run_for(200_000);
    h.gcs[0]
        .take()
        .into_iter()
        .filter_map(|r| match r.msg {
            MavMessage::LOG_DATA(d) => Some(d),
            _ => None,
        })
        .collect()
}

fn fly(h: &mut Harness, dt_us: u64) {
    h.veh.status.armed = true;
    h.run_for(4_000);
    h.run_for(dt_us);
    h.veh.status.armed = false;
    h.run_for(4_000);
}

#[test]
fn a_flight_is_logged_listed_and_read_back_as_a_tlog() {
    let mut h = Harness::udpin(1);
    h.veh.status.utc_at_boot_us = Some(UTC0_US);
    let e = list(&mut h);
    assert_eq!(e.len(), 1);
    assert_eq!((e[0].num_logs, e[0].size), (0, 0), "no logs yet");
    h.run_for(1_000_000); // disarmed: nothing recorded
    fly(&mut h, 2_000_000);
    let e = list(&mut h);
    assert_eq!(e.len(), 1, "{e:?}");
    let (id, size) = (e[0].id, e[0].size);
    assert_eq!((id, e[0].num_logs, e[0].last_log_num), (0, 1, 0));
    assert_eq!(u64::from(e[0].time_utc), (UTC0_US + 1_000_000) / 1_000_000);
    assert!(size > 2_000, "two seconds of telemetry: {size} bytes");
    // The whole log in one request, as 90-byte pieces in order.
    let d = request(&mut h, id, 0, u32::MAX);
    let mut bytes = Vec::new();
    for (i, piece) in d.iter().enumerate() {
        assert_eq!(piece.ofs as usize, i * 90);
        assert!(piece.count == 90 || i == d.len() - 1);
        bytes.extend_from_slice(&piece.data[..usize::from(piece.count)]);
    }
    assert_eq!(bytes.len() as u32, size);
    // .tlog: 8-byte big-endian µs stamp, then a MAVLink 2 frame, again and again.
    let (mut at, mut frames, mut last_t) = (0usize, 0, 0u64);
    while at < bytes.len() {
        let t = u64::from_be_bytes(bytes[at..at + 8].try_into().unwrap());
        assert!(
            t >= last_t && (UTC0_US + 1_000_000..=UTC0_US + 3_100_000).contains(&t),
            "{t}"
        );
        last_t = t;
        assert_eq!(bytes[at + 8], 0xfd, "MAVLink 2 frame at {at}");
        let len = usize::from(bytes[at + 9]);
        let signed = bytes[at + 10] & 1 == 1;
        at += 8 + 12 + len + if signed { 13 } else { 0 };
        frames += 1;
    }
    assert_eq!(at, bytes.len(), "frames end exactly at the end");
    assert!(frames > 50, "{frames} frames");
    // A piece from the middle, and past the end: one LOG_DATA with count 0.
    let d = request(&mut h, id, 900, 180);
    assert_eq!(d.len(), 2);
    assert_eq!(&d[1].data[..90], &bytes[990..1080]);
    let d = request(&mut h, id, size, 90);
    assert_eq!(d.len(), 1);
    assert_eq!((d[0].ofs, d[0].count), (size, 0));
}

#[test]
fn unknown_ids_erase_and_more_flights() {
    let mut h = Harness::udpin(1);
    fly(&mut h, 500_000);
    fly(&mut h, 500_000);
    let e = list(&mut h);
    assert_eq!(e.iter().map(|e| e.id).collect::<Vec<_>>(), vec![0, 1]);
    assert!(e.iter().all(|e| e.num_logs == 2 && e.last_log_num == 1));
    let d = request(&mut h, 7, 0, 90);
    assert!(d.is_empty(), "no data for an unknown id");
    h.gcs[0].send(&MavMessage::LOG_REQUEST_DATA(LOG_REQUEST_DATA_DATA {
        ofs: 0,
        count: 90,
        id: 9,
        target_system: 1,
        target_component: 1,
    }));
    h.deliver(1);
    let t = texts(&h.gcs[0].take());
    assert!(t.iter().any(|t| t.contains("Log 9 not found")), "{t:?}");
    h.gcs[0].send(&MavMessage::LOG_ERASE(LOG_ERASE_DATA {
        target_system: 1,
        target_component: 1,
    }));
    h.deliver(1);
    let e = list(&mut h);
    assert_eq!((e.len(), e[0].num_logs), (1, 0), "erased");
}

#[test]
fn calibration_and_reboot_commands_reach_the_vehicle() {
    let mut h = Harness::udpin(1);
    const N: f32 = f32::NAN;
    let cases = [
        (
            [1.0, 0.0, 0.0, 0.0, 0.0, N, N],
            Command::Calibrate(CalibrationRequest::Gyro),
        ),
        (
            [0.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0],
            Command::Calibrate(CalibrationRequest::Level),
        ),
        ([0.0; 7], Command::Calibrate(CalibrationRequest::Cancel)),
    ];
    for (p, want) in cases {
        let rx = h.exchange(0, &cmd_long(1, MavCmd::MAV_CMD_PREFLIGHT_CALIBRATION, p, 0));
        assert_eq!(acks(&rx).len(), 1);
        assert_eq!(h.veh.commands.last(), Some(&want));
    }
    let rx = h.exchange(
        0,
        &cmd_long(
            1,
            MavCmd::MAV_CMD_PREFLIGHT_CALIBRATION,
            [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0],
            0,
        ),
    );
    assert_eq!(acks(&rx)[0].1.result, MavResult::MAV_RESULT_UNSUPPORTED);
    let rx = h.exchange(
        0,
        &cmd_long(
            1,
            MavCmd::MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN,
            [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            0,
        ),
    );
    assert_eq!(acks(&rx).len(), 1);
    assert_eq!(
        h.veh.commands.last(),
        Some(&Command::RebootShutdown(PowerAction::Reboot))
    );
    let rx = h.exchange(
        0,
        &cmd_long(
            1,
            MavCmd::MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN,
            [N, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            0,
        ),
    );
    assert_eq!(acks(&rx)[0].1.result, MavResult::MAV_RESULT_DENIED);
}
