//! Mission protocol over real UDP: upload (int and legacy float items), download, every
//! failure leaves the stored mission untouched, retries and timeout on the sim clock,
//! two clients, FENCE/RALLY, clear, set current, MISSION_CURRENT on change.
#![allow(deprecated)]

#[path = "link_fake.rs"]
mod fake;

use fake::*;
use mavlink::dialects::common::*;
use quadsitl::autopilot::mission::{MissionFrame, MissionItem};

const MISSION: MavMissionType = MavMissionType::MAV_MISSION_TYPE_MISSION;

fn count_msg(n: u16, mission_type: MavMissionType) -> MavMessage {
    MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count: n,
        target_system: 1,
        target_component: 1,
        mission_type,
        opaque_id: 0,
    })
}

fn item_int(
    seq: u16,
    command: MavCmd,
    frame: MavFrame,
    lat: f64,
    lon: f64,
    alt: f32,
) -> MavMessage {
    MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
        param1: 0.0,
        param2: f32::NAN,
        param3: f32::NAN,
        param4: f32::NAN,
        x: (lat * 1e7).round() as i32,
        y: (lon * 1e7).round() as i32,
        z: alt,
        seq,
        command,
        target_system: 1,
        target_component: 1,
        frame,
        current: 0,
        autocontinue: 1,
        mission_type: MISSION,
    })
}

fn wp(seq: u16, lat: f64) -> MavMessage {
    item_int(
        seq,
        MavCmd::MAV_CMD_NAV_WAYPOINT,
        MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
        lat,
        15.0,
        10.0,
    )
}

fn requests(rx: &[Rx]) -> Vec<u16> {
    rx.iter()
        .filter_map(|r| match &r.msg {
            MavMessage::MISSION_REQUEST_INT(m) => {
                assert_eq!((m.target_system, m.target_component), (255, 190));
                Some(m.seq)
            }
            _ => None,
        })
        .collect()
}

/// Upload `items` from GCS `g` answering each request in turn; returns the final ack.
fn upload(h: &mut Harness, g: usize, items: &[MavMessage]) -> Vec<Rx> {
    let mut rx = h.exchange(g, &count_msg(items.len() as u16, MISSION));
    for it in items {
        if !mission_acks(&rx).is_empty() {
            break;
        }
        rx = h.exchange(g, it);
    }
    rx
}

fn three_items() -> Vec<MavMessage> {
    vec![
        item_int(
            0,
            MavCmd::MAV_CMD_NAV_TAKEOFF,
            MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
            45.0,
            15.0,
            10.0,
        ),
        wp(1, 45.001),
        item_int(
            2,
            MavCmd::MAV_CMD_NAV_LAND,
            MavFrame::MAV_FRAME_GLOBAL,
            45.002,
            15.0,
            100.0,
        ),
    ]
}

#[test]
fn upload_int_items_then_download_them() {
    let mut h = Harness::udpin(1);
    let rx = h.exchange(0, &count_msg(3, MISSION));
    assert_eq!(
        requests(&rx),
        vec![0],
        "the vehicle asks for item 0 with MISSION_REQUEST_INT"
    );
    let items = three_items();
    let rx = h.exchange(0, &items[0]);
    assert_eq!(requests(&rx), vec![1]);
    let rx = h.exchange(0, &items[1]);
    assert_eq!(requests(&rx), vec![2]);
    let rx = h.exchange(0, &items[2]);
    assert_eq!(
        mission_acks(&rx),
        vec![MavMissionResult::MAV_MISSION_ACCEPTED]
    );
    assert_eq!(h.veh.mission.len(), 3);
    assert_eq!(h.veh.mission[1], MissionItem::waypoint(45.001, 15.0, 10.0));
    assert_eq!(h.veh.mission[2].frame, MissionFrame::Global);
    assert_eq!(h.veh.mission[2].command, 21);

    // Download.
    let rx = h.exchange(
        0,
        &MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 1,
            mission_type: MISSION,
        }),
    );
    let n = rx.iter().find_map(|r| match &r.msg {
        MavMessage::MISSION_COUNT(c) => Some(c.count),
        _ => None,
    });
    assert_eq!(n, Some(3));
    let rx = h.exchange(
        0,
        &MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
            seq: 1,
            target_system: 1,
            target_component: 1,
            mission_type: MISSION,
        }),
    );
    let it = rx.iter().find_map(|r| match &r.msg {
        MavMessage::MISSION_ITEM_INT(m) => Some(m.clone()),
        _ => None,
    });
    let it = it.unwrap();
    assert_eq!(
        (it.seq, it.command, it.x, it.y, it.z),
        (
            1,
            MavCmd::MAV_CMD_NAV_WAYPOINT,
            450_010_000,
            150_000_000,
            10.0
        )
    );
    assert_eq!(
        it.frame,
        MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
        "frame 3 as MAVSDK expects"
    );
    assert!(it.param2.is_nan(), "unset params go back as NaN");
    // Legacy float download.
    let rx = h.exchange(
        0,
        &MavMessage::MISSION_REQUEST(MISSION_REQUEST_DATA {
            seq: 2,
            target_system: 1,
            target_component: 1,
            mission_type: MISSION,
        }),
    );
    let it = rx.iter().find_map(|r| match &r.msg {
        MavMessage::MISSION_ITEM(m) => Some(m.clone()),
        _ => None,
    });
    let it = it.unwrap();
    assert_eq!(it.frame, MavFrame::MAV_FRAME_GLOBAL);
    assert!((it.x - 45.002).abs() < 1e-5);
    // Out of range.
    let rx = h.exchange(
        0,
        &MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
            seq: 9,
            target_system: 1,
            target_component: 1,
            mission_type: MISSION,
        }),
    );
    assert_eq!(
        mission_acks(&rx),
        vec![MavMissionResult::MAV_MISSION_INVALID_SEQUENCE]
    );
}

#[test]
fn legacy_float_items_are_accepted() {
    let mut h = Harness::udpin(1);
    let items: Vec<MavMessage> = (0..2u16)
        .map(|seq| {
            MavMessage::MISSION_ITEM(MISSION_ITEM_DATA {
                param1: 0.0,
                x: 45.0 + f32::from(seq) * 0.001,
                y: 15.0,
                z: 10.0,
                seq,
                command: MavCmd::MAV_CMD_NAV_WAYPOINT,
                target_system: 1,
                target_component: 0,
                frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
                autocontinue: 1,
                mission_type: MISSION,
                ..Default::default()
            })
        })
        .collect();
    let rx = upload(&mut h, 0, &items);
    assert_eq!(
        mission_acks(&rx),
        vec![MavMissionResult::MAV_MISSION_ACCEPTED]
    );
    assert_eq!(h.veh.mission.len(), 2);
    assert!((h.veh.mission[1].lat_deg.unwrap() - 45.001).abs() < 1e-5);
}

/// Store a 3-item mission, then try to replace it with `bad`; returns the final answer.
fn failing_upload(bad: Vec<MavMessage>) -> (Vec<MavMissionResult>, Vec<String>, Harness) {
    let mut h = Harness::udpin(1);
    upload(&mut h, 0, &three_items());
    assert_eq!(h.veh.mission.len(), 3);
    let rx = upload(&mut h, 0, &bad);
    let t = texts(&rx);
    (mission_acks(&rx), t, h)
}

#[test]
fn failed_uploads_leave_the_stored_mission_untouched() {
    let stored = {
        let mut h = Harness::udpin(1);
        upload(&mut h, 0, &three_items());
        h.veh.mission.clone()
    };
    let cases: Vec<(Vec<MavMessage>, MavMissionResult)> = vec![
        (
            vec![wp(0, 45.0), wp(1, 95.0)],
            MavMissionResult::MAV_MISSION_INVALID_PARAM5_X,
        ),
        (
            vec![
                wp(0, 45.0),
                item_int(
                    1,
                    MavCmd::MAV_CMD_NAV_WAYPOINT,
                    MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
                    45.0,
                    200.0,
                    10.0,
                ),
            ],
            MavMissionResult::MAV_MISSION_INVALID_PARAM6_Y,
        ),
        (
            vec![item_int(
                0,
                MavCmd::MAV_CMD_DO_SET_SERVO,
                MavFrame::MAV_FRAME_MISSION,
                0.0,
                0.0,
                0.0,
            )],
            MavMissionResult::MAV_MISSION_UNSUPPORTED,
        ),
        (
            vec![item_int(
                0,
                MavCmd::MAV_CMD_NAV_WAYPOINT,
                MavFrame::MAV_FRAME_LOCAL_NED,
                0.0,
                0.0,
                0.0,
            )],
            MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME,
        ),
        (
            vec![
                wp(0, 45.0),
                item_int(
                    1,
                    MavCmd::MAV_CMD_NAV_WAYPOINT,
                    MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
                    45.0,
                    15.0,
                    f32::INFINITY,
                ),
            ],
            MavMissionResult::MAV_MISSION_INVALID_PARAM7,
        ),
        (
            // DO_JUMP to item 99 of a 2-item mission: caught by the whole-mission check.
            vec![wp(0, 45.0), {
                let mut j = item_int(
                    1,
                    MavCmd::MAV_CMD_DO_JUMP,
                    MavFrame::MAV_FRAME_MISSION,
                    0.0,
                    0.0,
                    0.0,
                );
                if let MavMessage::MISSION_ITEM_INT(m) = &mut j {
                    m.param1 = 99.0;
                }
                j
            }],
            MavMissionResult::MAV_MISSION_INVALID_SEQUENCE,
        ),
    ];
    let mut all_texts = Vec::new();
    for (bad, expect) in cases {
        let (acks, texts, h) = failing_upload(bad);
        all_texts.extend(texts.clone());
        assert_eq!(acks, vec![expect]);
        assert_eq!(texts.len(), 1, "a STATUSTEXT says why: {texts:?}");
        // ... naming the item: "mission rejected: item 1: latitude out of range".
        assert!(texts[0].contains("item "), "{texts:?}");
        assert_eq!(
            h.veh.mission, stored,
            "stored mission untouched after {expect:?}"
        );
    }
    // A reason longer than one STATUSTEXT (50 bytes) arrives whole, in MAVLink 2 chunks.
    assert!(
        all_texts
            .iter()
            .any(|t| t == "mission rejected at item 1: jump target outside mission"),
        "{all_texts:?}"
    );
}

#[test]
fn too_many_items_is_no_space() {
    let mut h = Harness::udpin(1);
    let rx = h.exchange(0, &count_msg(5000, MISSION));
    assert_eq!(
        mission_acks(&rx),
        vec![MavMissionResult::MAV_MISSION_NO_SPACE]
    );
    assert!(requests(&rx).is_empty());
}

#[test]
fn silent_client_is_rerequested_then_cancelled_on_the_sim_clock() {
    let mut h = Harness::udpin(1);
    upload(&mut h, 0, &three_items());
    let stored = h.veh.mission.clone();
    h.exchange(0, &count_msg(2, MISSION));
    let rx = h.exchange(0, &wp(0, 45.0));
    assert_eq!(requests(&rx), vec![1]);
    // 0.9 s of silence: nothing yet.
    h.run_for(900_000);
    assert!(requests(&h.gcs[0].take()).is_empty());
    // Re-requested about once a second, five times, then cancelled.
    h.run_for(4_600_000);
    let rx = h.gcs[0].take();
    let rr: Vec<(u16, u64)> = rx
        .iter()
        .filter_map(|r| match &r.msg {
            MavMessage::MISSION_REQUEST_INT(m) => Some((m.seq, r.at_us)),
            _ => None,
        })
        .collect();
    assert_eq!(rr.len(), 5, "{rr:?}");
    assert!(rr.iter().all(|(s, _)| *s == 1));
    for w in rr.windows(2) {
        let dt = w[1].1 - w[0].1;
        assert!(
            (960_000..=1_050_000).contains(&dt),
            "re-request period {dt} µs"
        );
    }
    assert!(mission_acks(&rx).is_empty());
    h.run_for(1_000_000);
    let rx = h.gcs[0].take();
    assert_eq!(
        mission_acks(&rx),
        vec![MavMissionResult::MAV_MISSION_OPERATION_CANCELLED]
    );
    assert_eq!(texts(&rx).len(), 1);
    assert_eq!(h.veh.mission, stored);
    // A late item changes nothing and is answered as PX4 does (issue 14: a clear answer).
    let rx = h.exchange(0, &wp(1, 45.0));
    assert_eq!(mission_acks(&rx), vec![MavMissionResult::MAV_MISSION_ERROR]);
    assert_eq!(texts(&rx), vec!["IGN MISSION_ITEM: No transfer"]);
    assert_eq!(h.veh.mission, stored);
}

#[test]
fn wrong_sequence_is_rerequested() {
    let mut h = Harness::udpin(1);
    h.exchange(0, &count_msg(2, MISSION));
    let rx = h.exchange(0, &wp(1, 45.0));
    assert_eq!(requests(&rx), vec![0]);
    let rx = h.exchange(0, &wp(0, 45.0));
    assert_eq!(requests(&rx), vec![1]);
    let rx = h.exchange(0, &wp(1, 45.0));
    assert_eq!(
        mission_acks(&rx),
        vec![MavMissionResult::MAV_MISSION_ACCEPTED]
    );
}

#[test]
fn second_client_is_denied_while_an_upload_runs() {
    let mut h = Harness::udpin(1);
    let b = h.add_gcs(245, 190);
    let rx = h.exchange(0, &count_msg(2, MISSION));
    assert_eq!(requests(&rx), vec![0]);
    let rx = h.exchange(b, &count_msg(1, MISSION));
    assert_eq!(
        mission_acks(&rx),
        vec![MavMissionResult::MAV_MISSION_DENIED]
    );
    // An item from B is not mixed in.
    h.exchange(b, &wp(0, 44.0));
    h.exchange(0, &wp(0, 45.0));
    let rx = h.exchange(0, &wp(1, 45.001));
    assert_eq!(
        mission_acks(&rx),
        vec![MavMissionResult::MAV_MISSION_ACCEPTED]
    );
    assert_eq!(h.veh.mission.len(), 2);
    assert_eq!(h.veh.mission[0].lat_deg, Some(45.0));
    // Now B may upload.
    let rx = upload(&mut h, b, &[wp(0, 44.0)]);
    assert_eq!(
        mission_acks(&rx),
        vec![MavMissionResult::MAV_MISSION_ACCEPTED]
    );
}

#[test]
fn fence_rally_clear_and_empty_upload() {
    let mut h = Harness::udpin(1);
    let rx = h.exchange(0, &count_msg(3, MavMissionType::MAV_MISSION_TYPE_FENCE));
    assert_eq!(
        mission_acks(&rx),
        vec![MavMissionResult::MAV_MISSION_UNSUPPORTED]
    );
    let rx = h.exchange(
        0,
        &MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_RALLY,
        }),
    );
    let n = rx.iter().find_map(|r| match &r.msg {
        MavMessage::MISSION_COUNT(c) => Some((c.count, c.mission_type)),
        _ => None,
    });
    assert_eq!(n, Some((0, MavMissionType::MAV_MISSION_TYPE_RALLY)));
    upload(&mut h, 0, &three_items());
    let rx = h.exchange(
        0,
        &MavMessage::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA {
            target_system: 1,
            target_component: 1,
            mission_type: MISSION,
        }),
    );
    assert_eq!(
        mission_acks(&rx),
        vec![MavMissionResult::MAV_MISSION_ACCEPTED]
    );
    assert!(h.veh.mission.is_empty());
    upload(&mut h, 0, &three_items());
    let rx = h.exchange(0, &count_msg(0, MISSION));
    assert_eq!(
        mission_acks(&rx),
        vec![MavMissionResult::MAV_MISSION_ACCEPTED]
    );
    assert!(h.veh.mission.is_empty());
}

#[test]
fn set_current_and_mission_current_on_change() {
    let mut h = Harness::udpin(1);
    let rx = upload(&mut h, 0, &three_items());
    // The upload changed (total, state): MISSION_CURRENT goes out in the same poll.
    let mc = rx.iter().find_map(|r| match &r.msg {
        MavMessage::MISSION_CURRENT(m) => Some((m.seq, m.total, m.mission_state)),
        _ => None,
    });
    assert_eq!(mc, Some((0, 3, MissionState::MISSION_STATE_NOT_STARTED)));
    let rx = h.exchange(
        0,
        &MavMessage::MISSION_SET_CURRENT(MISSION_SET_CURRENT_DATA {
            seq: 2,
            target_system: 1,
            target_component: 1,
        }),
    );
    let mc: Vec<u16> = rx
        .iter()
        .filter_map(|r| match &r.msg {
            MavMessage::MISSION_CURRENT(m) => Some(m.seq),
            _ => None,
        })
        .collect();
    assert!(!mc.is_empty() && mc.iter().all(|s| *s == 2), "{mc:?}");
    // At least 1 Hz while nothing changes.
    h.gcs[0].take();
    h.run_for(3_000_000);
    assert_eq!(count(&h.gcs[0].take(), 42), 3);
}

#[test]
fn a_resent_last_item_gets_the_final_ack_again() {
    let mut h = Harness::udpin(1);
    let items = three_items();
    let rx = upload(&mut h, 0, &items);
    assert_eq!(
        mission_acks(&rx),
        vec![MavMissionResult::MAV_MISSION_ACCEPTED]
    );
    let rx = h.exchange(0, &items[2]);
    assert_eq!(
        mission_acks(&rx),
        vec![MavMissionResult::MAV_MISSION_ACCEPTED]
    );
    assert_eq!(h.veh.replace_calls, 1, "not stored twice");
    // Another client resending the same seq is not given the first client's answer: it
    // never started a transfer (issue 14: answered ERROR, nothing stored).
    let b = h.add_gcs(245, 190);
    let rx = h.exchange(b, &items[2]);
    assert_eq!(mission_acks(&rx), vec![MavMissionResult::MAV_MISSION_ERROR]);
    assert_eq!(h.veh.replace_calls, 1);
}
