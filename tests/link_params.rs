//! Parameter protocol over real UDP: list (paced, index/count), read by name and index,
//! set valid/invalid (unchanged value echoed with a STATUSTEXT), INT32 bytewise.

#[path = "link_fake.rs"]
mod fake;

use fake::*;
use mavlink::dialects::common::*;

fn values(rx: &[Rx]) -> Vec<PARAM_VALUE_DATA> {
    rx.iter()
        .filter_map(|r| match &r.msg {
            MavMessage::PARAM_VALUE(p) => Some(p.clone()),
            _ => None,
        })
        .collect()
}

fn name(p: &PARAM_VALUE_DATA) -> String {
    p.param_id.to_str().unwrap_or("").to_string()
}

fn read_by_name(n: &str) -> MavMessage {
    MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
        param_index: -1,
        target_system: 1,
        target_component: 1,
        param_id: n.into(),
    })
}

fn set(n: &str, value: f32, ty: MavParamType) -> MavMessage {
    MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: value,
        target_system: 1,
        target_component: 1,
        param_id: n.into(),
        param_type: ty,
    })
}

#[test]
fn list_streams_every_parameter_with_index_and_count() {
    let mut h = Harness::udpin(1);
    let rx = h.exchange(
        0,
        &MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 1,
        }),
    );
    let mut got = values(&rx);
    h.run_for(100_000);
    got.extend(values(&h.gcs[0].take()));
    assert_eq!(got.len(), TEST_PARAMS.len(), "each parameter once");
    for (i, p) in got.iter().enumerate() {
        assert_eq!(p.param_index as usize, i);
        assert_eq!(p.param_count as usize, TEST_PARAMS.len());
        assert_eq!(name(p), TEST_PARAMS[i].name);
    }
    assert_eq!(got[0].param_type, MavParamType::MAV_PARAM_TYPE_REAL32);
    assert_eq!(got[0].param_value, 2.5);
    assert_eq!(got[2].param_type, MavParamType::MAV_PARAM_TYPE_INT32);
    assert_eq!(got[2].param_value.to_bits(), 0, "INT32 bytewise");
}

#[test]
fn read_by_name_and_by_index() {
    let mut h = Harness::udpin(1);
    let v = values(&h.exchange(0, &read_by_name("RTL_RETURN_ALT")));
    assert_eq!(v.len(), 1);
    assert_eq!(
        (name(&v[0]), v[0].param_value, v[0].param_index),
        ("RTL_RETURN_ALT".to_string(), 30.0, 1)
    );
    let by_index = MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
        param_index: 2,
        target_system: 1,
        target_component: 1,
        param_id: "".into(),
    });
    let v = values(&h.exchange(0, &by_index));
    assert_eq!(name(&v[0]), "SYS_FAILURE_EN");
    assert!(values(&h.exchange(0, &read_by_name("NO_SUCH_PARAM"))).is_empty());
}

#[test]
fn set_valid_and_invalid_values() {
    let mut h = Harness::udpin(1);
    // MAVSDK set_takeoff_altitude(5).
    let rx = h.exchange(
        0,
        &set("MIS_TAKEOFF_ALT", 5.0, MavParamType::MAV_PARAM_TYPE_REAL32),
    );
    let v = values(&rx);
    assert_eq!(v.len(), 1, "one echo per peer");
    assert_eq!(
        (name(&v[0]), v[0].param_value, v[0].param_type),
        (
            "MIS_TAKEOFF_ALT".into(),
            5.0,
            MavParamType::MAV_PARAM_TYPE_REAL32
        )
    );
    assert_eq!(h.veh.params.get("MIS_TAKEOFF_ALT"), 5.0);
    assert!(texts(&rx).is_empty());
    // Out of range: not applied, the unchanged value echoed, with a reason.
    let rx = h.exchange(
        0,
        &set(
            "MIS_TAKEOFF_ALT",
            500.0,
            MavParamType::MAV_PARAM_TYPE_REAL32,
        ),
    );
    assert_eq!(values(&rx)[0].param_value, 5.0);
    assert_eq!(texts(&rx).len(), 1);
    assert_eq!(h.veh.params.get("MIS_TAKEOFF_ALT"), 5.0);
    // NaN.
    let rx = h.exchange(
        0,
        &set(
            "MIS_TAKEOFF_ALT",
            f32::NAN,
            MavParamType::MAV_PARAM_TYPE_REAL32,
        ),
    );
    assert_eq!(values(&rx)[0].param_value, 5.0);
    assert_eq!(texts(&rx).len(), 1);
    // INT32 bytewise: 1 travels as the float with bits 0x00000001.
    let rx = h.exchange(
        0,
        &set(
            "SYS_FAILURE_EN",
            f32::from_bits(1),
            MavParamType::MAV_PARAM_TYPE_INT32,
        ),
    );
    let v = values(&rx);
    assert_eq!(v[0].param_value.to_bits(), 1);
    assert_eq!(v[0].param_type, MavParamType::MAV_PARAM_TYPE_INT32);
    assert_eq!(h.veh.params.get("SYS_FAILURE_EN"), 1.0);
    // Bytewise 2 is out of range for this 0..1 parameter.
    let rx = h.exchange(
        0,
        &set(
            "SYS_FAILURE_EN",
            f32::from_bits(2),
            MavParamType::MAV_PARAM_TYPE_INT32,
        ),
    );
    assert_eq!(values(&rx)[0].param_value.to_bits(), 1);
    assert_eq!(texts(&rx).len(), 1);
    // Unknown name: only a STATUSTEXT.
    let rx = h.exchange(0, &set("NOPE", 1.0, MavParamType::MAV_PARAM_TYPE_REAL32));
    assert!(values(&rx).is_empty());
    assert_eq!(texts(&rx).len(), 1);
}

#[test]
fn set_is_echoed_to_every_client() {
    let mut h = Harness::udpin(1);
    let b = h.add_gcs(245, 190);
    h.gcs[b].take();
    h.exchange(
        0,
        &set("RTL_RETURN_ALT", 40.0, MavParamType::MAV_PARAM_TYPE_REAL32),
    );
    h.drain_all();
    let v = values(&h.gcs[b].take());
    assert_eq!(v.len(), 1);
    assert_eq!(v[0].param_value, 40.0);
}

#[test]
fn failure_injection_with_sys_failure_en_is_handed_to_the_vehicle() {
    let mut h = Harness::udpin(1);
    h.exchange(
        0,
        &set(
            "SYS_FAILURE_EN",
            f32::from_bits(1),
            MavParamType::MAV_PARAM_TYPE_INT32,
        ),
    );
    let rx = h.exchange(
        0,
        &cmd_long(
            1,
            MavCmd::MAV_CMD_INJECT_FAILURE,
            [4.0, 1.0, 0.0, NAN, NAN, NAN, NAN],
            0,
        ),
    );
    // The link translates; SYS_FAILURE_EN and the rest are the vehicle's to check (the
    // real autopilot's answers are tested in src/autopilot/request.rs and
    // tests/sim_failures.rs; this fake accepts).
    assert_eq!(acks(&rx)[0].1.result, MavResult::MAV_RESULT_ACCEPTED);
    assert!(matches!(
        h.veh.commands.last(),
        Some(quadsitl::autopilot::command::Command::InjectFailure(r))
            if r.unit == quadsitl::world::failures::FailureUnit::Gps
                && r.kind == quadsitl::world::failures::FailureType::Off
    ));
}
