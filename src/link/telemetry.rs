//! Status → MAVLink telemetry messages, one encoder per message. Pure functions of the
//! [`VehicleStatus`] snapshot and the simulated time; no allocation.

use crate::autopilot::commander::BatteryLevel;
use crate::autopilot::status::{FlightMode, LandedState, MissionState, SystemState, VehicleStatus};
use mavlink::dialects::common::*;

use super::modes;
use super::streams::Stream;

/// Sensors this vehicle has (SYS_STATUS present/enabled).
const SENSORS_PRESENT: u32 = 0x1 // gyro
    | 0x2 // accel
    | 0x4 // mag
    | 0x8 // absolute pressure
    | 0x20 // GPS
    | 0x400 // angular rate control
    | 0x800 // attitude stabilisation
    | 0x1000 // yaw position
    | 0x2000 // altitude control
    | 0x4000 // xy position control
    | 0x8000 // motor outputs
    | 0x0200_0000 // battery
    | 0x1000_0000; // pre-arm check

/// MAV_SYS_STATUS_GEOFENCE.
const GEOFENCE: u32 = 0x10_0000;

/// MAVLink time_boot_ms from sim µs (wraps after 49 days, as on the wire).
#[inline]
fn boot_ms(now_us: u64) -> u32 {
    (now_us / 1000) as u32
}

#[inline]
fn e7(deg: f64) -> i32 {
    (deg * 1e7).round().clamp(i32::MIN as f64, i32::MAX as f64) as i32
}

#[inline]
fn mm(m: f64) -> i32 {
    (m * 1000.0).round().clamp(i32::MIN as f64, i32::MAX as f64) as i32
}

#[inline]
fn cm_s_i16(v: f64) -> i16 {
    (v * 100.0).round().clamp(-32767.0, 32767.0) as i16
}

/// Yaw [rad] → heading [cdeg] 0..35999.
#[inline]
fn heading_cdeg(yaw_rad: f64) -> u16 {
    let d = yaw_rad.to_degrees().rem_euclid(360.0);
    ((d * 100.0).round() as u32 % 36000) as u16
}

/// Altitude above home [m]: from the geodetic altitudes when home is known, otherwise
/// the local NED down coordinate.
fn rel_alt_m(s: &VehicleStatus) -> f64 {
    match s.home {
        Some(h) => s.position.alt_amsl_m - h.alt_amsl_m,
        None => -s.pos_ned_m.z,
    }
}

/// HEARTBEAT (component 1 only).
pub fn heartbeat(s: &VehicleStatus) -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: modes::custom_mode(s.mode),
        mavtype: MavType::MAV_TYPE_QUADROTOR,
        autopilot: MavAutopilot::MAV_AUTOPILOT_PX4,
        base_mode: modes::base_mode(s.mode, s.armed),
        system_status: mav_state(s.system),
        mavlink_version: 3,
    })
}

/// HEARTBEAT system_status for a system state (both personalities).
pub fn mav_state(state: SystemState) -> MavState {
    match state {
        SystemState::Standby => MavState::MAV_STATE_STANDBY,
        SystemState::Active => MavState::MAV_STATE_ACTIVE,
        SystemState::Critical => MavState::MAV_STATE_CRITICAL,
        SystemState::Emergency => MavState::MAV_STATE_EMERGENCY,
        SystemState::FlightTermination => MavState::MAV_STATE_FLIGHT_TERMINATION,
    }
}

/// SYS_STATUS with sensor bits, battery, load and the link's comm error count.
pub fn sys_status(s: &VehicleStatus, errors_comm: u16) -> MavMessage {
    let mut health = 0x400 | 0x800 | 0x1000 | 0x2000 | 0x8000;
    // MAV_SYS_STATUS_SENSOR_BATTERY healthy while the power monitor reports (PX4's
    // battery check: no reading → unhealthy).
    if s.battery.cells > 0 {
        health |= 0x0200_0000;
    }
    let h = &s.health;
    for (ok, bit) in [(h.gyro, 0x1), (h.accel, 0x2), (h.mag, 0x4), (h.baro, 0x8)] {
        if ok {
            health |= bit;
        }
    }
    if s.gps_fix && h.gps {
        health |= 0x20 | 0x4000;
    }
    if s.armable || s.armed {
        health |= 0x1000_0000;
    }
    // MAV_SYS_STATUS_GEOFENCE: present and enabled while a fence is armed (GF_ACTION ≠ 0
    // and something to check), healthy unless breached (PX4 reports it so).
    let mut present = SENSORS_PRESENT;
    if s.geofence.enabled {
        present |= GEOFENCE;
        if !s.geofence.breached {
            health |= GEOFENCE;
        }
    }
    let b = &s.battery;
    MavMessage::SYS_STATUS(SYS_STATUS_DATA {
        onboard_control_sensors_present: MavSysStatusSensor::from_bits_retain(present),
        onboard_control_sensors_enabled: MavSysStatusSensor::from_bits_retain(present),
        onboard_control_sensors_health: MavSysStatusSensor::from_bits_retain(health),
        load: (s.load.clamp(0.0, 1.0) * 1000.0) as u16,
        // No reading: MAVLink's "not sent" values (UINT16_MAX, -1, -1), as PX4 sends
        // for a battery that is not connected.
        voltage_battery: match b.cells {
            0 => u16::MAX,
            _ => (b.voltage_v * 1000.0).clamp(0.0, 65534.0) as u16,
        },
        current_battery: match b.cells {
            0 => -1,
            _ => (b.current_a * 100.0).clamp(-32767.0, 32767.0) as i16,
        },
        battery_remaining: match b.cells {
            0 => -1,
            _ => (b.remaining * 100.0).round().clamp(0.0, 100.0) as i8,
        },
        drop_rate_comm: 0,
        errors_comm,
        ..Default::default()
    })
}

/// ATTITUDE: Euler angles (ZYX, roll-pitch-yaw) and body rates.
pub fn attitude(s: &VehicleStatus, now_us: u64) -> MavMessage {
    let (roll, pitch, yaw) = s.att.euler_angles();
    MavMessage::ATTITUDE(ATTITUDE_DATA {
        time_boot_ms: boot_ms(now_us),
        roll: roll as f32,
        pitch: pitch as f32,
        yaw: yaw as f32,
        rollspeed: s.rate_frd_rad_s.x as f32,
        pitchspeed: s.rate_frd_rad_s.y as f32,
        yawspeed: s.rate_frd_rad_s.z as f32,
    })
}

/// ATTITUDE_QUATERNION (w, x, y, z; body FRD → NED).
pub fn attitude_quaternion(s: &VehicleStatus, now_us: u64) -> MavMessage {
    let q = s.att.quaternion();
    MavMessage::ATTITUDE_QUATERNION(ATTITUDE_QUATERNION_DATA {
        time_boot_ms: boot_ms(now_us),
        q1: q.w as f32,
        q2: q.i as f32,
        q3: q.j as f32,
        q4: q.k as f32,
        rollspeed: s.rate_frd_rad_s.x as f32,
        pitchspeed: s.rate_frd_rad_s.y as f32,
        yawspeed: s.rate_frd_rad_s.z as f32,
        repr_offset_q: [0.0; 4],
    })
}

/// GLOBAL_POSITION_INT.
pub fn global_position_int(s: &VehicleStatus, now_us: u64) -> MavMessage {
    MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
        time_boot_ms: boot_ms(now_us),
        lat: e7(s.position.lat_deg),
        lon: e7(s.position.lon_deg),
        alt: mm(s.position.alt_amsl_m),
        relative_alt: mm(rel_alt_m(s)),
        vx: cm_s_i16(s.vel_ned_m_s.x),
        vy: cm_s_i16(s.vel_ned_m_s.y),
        vz: cm_s_i16(s.vel_ned_m_s.z),
        hdg: heading_cdeg(s.att.euler_angles().2),
    })
}

/// LOCAL_POSITION_NED (origin = home).
pub fn local_position_ned(s: &VehicleStatus, now_us: u64) -> MavMessage {
    MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
        time_boot_ms: boot_ms(now_us),
        x: s.pos_ned_m.x as f32,
        y: s.pos_ned_m.y as f32,
        z: s.pos_ned_m.z as f32,
        vx: s.vel_ned_m_s.x as f32,
        vy: s.vel_ned_m_s.y as f32,
        vz: s.vel_ned_m_s.z as f32,
    })
}

/// GPS_RAW_INT: 3D fix with 10 satellites once the simulated GPS has a fix.
pub fn gps_raw_int(s: &VehicleStatus, now_us: u64) -> MavMessage {
    let v = s.vel_ned_m_s;
    let ground = v.x.hypot(v.y);
    let cog = if ground > 0.1 {
        heading_cdeg(v.y.atan2(v.x))
    } else {
        u16::MAX
    };
    MavMessage::GPS_RAW_INT(GPS_RAW_INT_DATA {
        time_usec: now_us,
        lat: e7(s.position.lat_deg),
        lon: e7(s.position.lon_deg),
        alt: mm(s.position.alt_amsl_m),
        eph: if s.gps_fix { 80 } else { u16::MAX },
        epv: if s.gps_fix { 120 } else { u16::MAX },
        vel: (ground * 100.0).round().min(65534.0) as u16,
        cog,
        fix_type: if s.gps_fix {
            GpsFixType::GPS_FIX_TYPE_3D_FIX
        } else {
            GpsFixType::GPS_FIX_TYPE_NO_FIX
        },
        satellites_visible: if s.gps_fix { 10 } else { 0 },
        alt_ellipsoid: mm(s.position.alt_amsl_m),
        h_acc: if s.gps_fix { 500 } else { 0 },
        v_acc: if s.gps_fix { 800 } else { 0 },
        vel_acc: if s.gps_fix { 200 } else { 0 },
        hdg_acc: 0,
        yaw: 0,
    })
}

/// VFR_HUD.
pub fn vfr_hud(s: &VehicleStatus) -> MavMessage {
    let v = s.vel_ned_m_s;
    let thr = s.motor_cmd.iter().sum::<f64>() / 4.0;
    MavMessage::VFR_HUD(VFR_HUD_DATA {
        airspeed: s.airspeed_m_s as f32,
        groundspeed: v.x.hypot(v.y) as f32,
        alt: s.position.alt_amsl_m as f32,
        climb: (-v.z) as f32,
        heading: (heading_cdeg(s.att.euler_angles().2) / 100) as i16,
        throttle: (thr.clamp(0.0, 1.0) * 100.0).round() as u16,
    })
}

/// BATTERY_STATUS: per-cell voltages that sum to the pack voltage (MAVSDK sums them).
pub fn battery_status(s: &VehicleStatus) -> MavMessage {
    let b = &s.battery;
    let cells = usize::from(b.cells.clamp(1, 10));
    let mut voltages = [u16::MAX; 10];
    let total_mv = (b.voltage_v * 1000.0)
        .clamp(0.0, 65534.0 * cells as f64)
        .round() as u32;
    let per = total_mv / cells as u32;
    for (i, v) in voltages.iter_mut().take(cells).enumerate() {
        // Last cell takes the rounding remainder so the sum is exact.
        let mv = if i + 1 == cells {
            total_mv - per * (cells as u32 - 1)
        } else {
            per
        };
        *v = mv.min(65534) as u16;
    }
    // The battery failsafe's level (BAT_LOW_THR / BAT_CRIT_THR / BAT_EMERGEN_THR), as PX4
    // maps its battery warning.
    let charge_state = match s.battery_level {
        BatteryLevel::Ok => MavBatteryChargeState::MAV_BATTERY_CHARGE_STATE_OK,
        BatteryLevel::Low => MavBatteryChargeState::MAV_BATTERY_CHARGE_STATE_LOW,
        BatteryLevel::Critical => MavBatteryChargeState::MAV_BATTERY_CHARGE_STATE_CRITICAL,
        BatteryLevel::Emergency => MavBatteryChargeState::MAV_BATTERY_CHARGE_STATE_EMERGENCY,
    };
    MavMessage::BATTERY_STATUS(BATTERY_STATUS_DATA {
        current_consumed: b.consumed_mah.round() as i32,
        energy_consumed: -1,
        temperature: i16::MAX,
        voltages,
        current_battery: (b.current_a * 100.0).clamp(-32767.0, 32767.0) as i16,
        id: 0,
        battery_function: MavBatteryFunction::MAV_BATTERY_FUNCTION_ALL,
        mavtype: MavBatteryType::MAV_BATTERY_TYPE_LIPO,
        battery_remaining: (b.remaining * 100.0).round().clamp(0.0, 100.0) as i8,
        time_remaining: 0,
        charge_state,
        ..Default::default()
    })
}

/// EXTENDED_SYS_STATE (landed state).
pub fn extended_sys_state(s: &VehicleStatus) -> MavMessage {
    MavMessage::EXTENDED_SYS_STATE(EXTENDED_SYS_STATE_DATA {
        vtol_state: MavVtolState::MAV_VTOL_STATE_UNDEFINED,
        landed_state: match s.landed {
            LandedState::OnGround => MavLandedState::MAV_LANDED_STATE_ON_GROUND,
            LandedState::TakingOff => MavLandedState::MAV_LANDED_STATE_TAKEOFF,
            LandedState::InAir => MavLandedState::MAV_LANDED_STATE_IN_AIR,
            LandedState::Landing => MavLandedState::MAV_LANDED_STATE_LANDING,
        },
    })
}

/// HOME_POSITION, `None` while home is not set. Home is the local NED origin.
pub fn home_position(s: &VehicleStatus, now_us: u64) -> Option<MavMessage> {
    let h = s.home?;
    Some(MavMessage::HOME_POSITION(HOME_POSITION_DATA {
        latitude: e7(h.lat_deg),
        longitude: e7(h.lon_deg),
        altitude: mm(h.alt_amsl_m),
        x: 0.0,
        y: 0.0,
        z: 0.0,
        q: [1.0, 0.0, 0.0, 0.0],
        approach_x: 0.0,
        approach_y: 0.0,
        approach_z: 0.0,
        time_usec: now_us,
    }))
}

/// ALTITUDE.
pub fn altitude(s: &VehicleStatus, now_us: u64) -> MavMessage {
    MavMessage::ALTITUDE(ALTITUDE_DATA {
        time_usec: now_us,
        altitude_monotonic: s.position.alt_amsl_m as f32,
        altitude_amsl: s.position.alt_amsl_m as f32,
        altitude_local: (-s.pos_ned_m.z) as f32,
        altitude_relative: rel_alt_m(s) as f32,
        altitude_terrain: f32::NAN,
        bottom_clearance: f32::NAN,
    })
}

/// HIGHRES_IMU: IMU specific force and rates; magnetometer from a fixed earth field
/// (0.21 G north, 0.42 G down) rotated into the body; ISA pressure at the altitude.
pub fn highres_imu(s: &VehicleStatus, now_us: u64) -> MavMessage {
    let mag_b = s
        .att
        .inverse_transform_vector(&crate::Vec3::new(0.21, 0.0, 0.42));
    let h = s.position.alt_amsl_m;
    // ISA troposphere: p = p0 (1 − L h / T0)^(g M / (R L)).
    let p_hpa = 1013.25 * (1.0 - 2.255_77e-5 * h).max(0.0).powf(5.255_88);
    MavMessage::HIGHRES_IMU(HIGHRES_IMU_DATA {
        time_usec: now_us,
        xacc: s.accel_frd_m_s2.x as f32,
        yacc: s.accel_frd_m_s2.y as f32,
        zacc: s.accel_frd_m_s2.z as f32,
        xgyro: s.rate_frd_rad_s.x as f32,
        ygyro: s.rate_frd_rad_s.y as f32,
        zgyro: s.rate_frd_rad_s.z as f32,
        xmag: mag_b.x as f32,
        ymag: mag_b.y as f32,
        zmag: mag_b.z as f32,
        abs_pressure: p_hpa as f32,
        diff_pressure: 0.0,
        pressure_alt: h as f32,
        temperature: (15.0 - 0.0065 * h) as f32,
        fields_updated: HighresImuUpdatedFlags::from_bits_retain(0x1FFF),
        id: 0,
    })
}

/// SERVO_OUTPUT_RAW: motor commands 0..1 as 1000..2000 µs (1000 while disarmed).
pub fn servo_output_raw(s: &VehicleStatus, now_us: u64) -> MavMessage {
    let pwm = |c: f64| {
        if s.armed {
            (1000.0 + 1000.0 * c.clamp(0.0, 1.0)).round() as u16
        } else {
            1000
        }
    };
    MavMessage::SERVO_OUTPUT_RAW(SERVO_OUTPUT_RAW_DATA {
        time_usec: now_us as u32,
        servo1_raw: pwm(s.motor_cmd[0]),
        servo2_raw: pwm(s.motor_cmd[1]),
        servo3_raw: pwm(s.motor_cmd[2]),
        servo4_raw: pwm(s.motor_cmd[3]),
        port: 0,
        ..Default::default()
    })
}

/// SYSTEM_TIME: boot time from the sim clock; UNIX time from the simulated UTC clock
/// (`--start-time` + simulated time; 0 = unknown when it is not set).
pub fn system_time(s: &VehicleStatus, now_us: u64) -> MavMessage {
    MavMessage::SYSTEM_TIME(SYSTEM_TIME_DATA {
        time_unix_usec: s.utc_at_boot_us.map_or(0, |t| t.saturating_add(now_us)),
        time_boot_ms: boot_ms(now_us),
    })
}

/// MISSION_CURRENT (seq, total, mission_state).
pub fn mission_current(s: &VehicleStatus) -> MavMessage {
    MavMessage::MISSION_CURRENT(MISSION_CURRENT_DATA {
        seq: s.mission_current,
        total: if s.mission_count == 0 {
            u16::MAX
        } else {
            s.mission_count
        },
        mission_state: match s.mission_state {
            MissionState::NoMission => {
                mavlink::dialects::common::MissionState::MISSION_STATE_NO_MISSION
            }
            MissionState::NotStarted => {
                mavlink::dialects::common::MissionState::MISSION_STATE_NOT_STARTED
            }
            MissionState::Active => mavlink::dialects::common::MissionState::MISSION_STATE_ACTIVE,
            MissionState::Paused => mavlink::dialects::common::MissionState::MISSION_STATE_PAUSED,
            MissionState::Complete => {
                mavlink::dialects::common::MissionState::MISSION_STATE_COMPLETE
            }
        },
        mission_mode: u8::from(s.mode == FlightMode::Mission),
        ..Default::default()
    })
}

/// The message for a stream at `now_us`, `None` when there is nothing to say
/// (HOME_POSITION before home is set).
pub fn encode_stream(
    st: Stream,
    s: &VehicleStatus,
    now_us: u64,
    errors_comm: u16,
) -> Option<MavMessage> {
    Some(match st {
        Stream::Heartbeat => heartbeat(s),
        Stream::SysStatus => sys_status(s, errors_comm),
        Stream::Attitude => attitude(s, now_us),
        Stream::AttitudeQuaternion => attitude_quaternion(s, now_us),
        Stream::GlobalPositionInt => global_position_int(s, now_us),
        Stream::LocalPositionNed => local_position_ned(s, now_us),
        Stream::GpsRawInt => gps_raw_int(s, now_us),
        Stream::VfrHud => vfr_hud(s),
        Stream::BatteryStatus => battery_status(s),
        Stream::ExtendedSysState => extended_sys_state(s),
        Stream::HomePosition => return home_position(s, now_us),
        Stream::Altitude => altitude(s, now_us),
        Stream::HighresImu => highres_imu(s, now_us),
        Stream::ServoOutputRaw => servo_output_raw(s, now_us),
        Stream::SystemTime => system_time(s, now_us),
        Stream::MissionCurrent => mission_current(s),
        Stream::OrbitExecutionStatus => return super::navmodes::orbit_execution_status(s, now_us),
        // ArduPilot personality only (link/ardupilot/messages.rs).
        Stream::NavControllerOutput
        | Stream::RcChannels
        | Stream::Vibration
        | Stream::PowerStatus => return None,
    })
}

/// Bytes of text in one STATUSTEXT.
pub const STATUSTEXT_LEN: usize = 50;
/// Most chunks one text is sent in (longer texts are cut, at a character boundary).
pub const STATUSTEXT_MAX_CHUNKS: usize = 20;

/// STATUSTEXT for `text`, chunked as MAVLink 2 defines it: a text of up to 50 bytes is one
/// message with `id` 0; a longer one is sent as 50-byte chunks that share the non-zero
/// `id` (the caller's, unique per sender) with `chunk_seq` 0, 1, …, the last chunk shorter
/// than 50 bytes (an empty one follows when the text is a multiple of 50 bytes), so that
/// receivers (MAVProxy, QGroundControl) know where it ends. Chunks split bytes, not
/// characters: every chunk but the last is exactly 50 bytes, as the protocol requires.
/// Texts longer than [`STATUSTEXT_MAX_CHUNKS`] chunks are cut at a character boundary.
pub fn statustext_chunks(severity: u8, text: &str, id: u16) -> Vec<MavMessage> {
    let severity = match severity {
        0 => MavSeverity::MAV_SEVERITY_EMERGENCY,
        1 => MavSeverity::MAV_SEVERITY_ALERT,
        2 => MavSeverity::MAV_SEVERITY_CRITICAL,
        3 => MavSeverity::MAV_SEVERITY_ERROR,
        4 => MavSeverity::MAV_SEVERITY_WARNING,
        5 => MavSeverity::MAV_SEVERITY_NOTICE,
        6 => MavSeverity::MAV_SEVERITY_INFO,
        _ => MavSeverity::MAV_SEVERITY_DEBUG,
    };
    let msg = |bytes: &[u8], id: u16, chunk_seq: u8| {
        let mut data = [0u8; STATUSTEXT_LEN];
        data[..bytes.len()].copy_from_slice(bytes);
        MavMessage::STATUSTEXT(STATUSTEXT_DATA {
            severity,
            text: data.into(),
            id,
            chunk_seq,
        })
    };
    let mut end = text.len().min(STATUSTEXT_LEN * STATUSTEXT_MAX_CHUNKS - 1);
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    let bytes = &text.as_bytes()[..end];
    if bytes.len() <= STATUSTEXT_LEN {
        return vec![msg(bytes, 0, 0)];
    }
    let id = id.max(1);
    let mut out: Vec<MavMessage> = bytes
        .chunks(STATUSTEXT_LEN)
        .enumerate()
        .map(|(k, c)| msg(c, id, k as u8))
        .collect();
    if bytes.len().is_multiple_of(STATUSTEXT_LEN) {
        out.push(msg(&[], id, out.len() as u8));
    }
    out
}

/// AUTOPILOT_VERSION: fixed version, capabilities as PX4 advertises the ones we serve,
/// UID derived from the system id (stable between runs).
pub fn autopilot_version(sysid: u8) -> MavMessage {
    let caps = MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT
        | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_MISSION_INT
        | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_COMMAND_INT
        | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
        | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET
        | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
        | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT
        | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_MAVLINK2
        | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
        | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_MISSION_RALLY;
    // PARAM_FLOAT (bit 1) is deprecated in the dialect; set it by value.
    let caps = MavProtocolCapability::from_bits_retain(caps.bits() | 0x2);
    // Version 1.15.0, release type "official" (0xFF), as PX4 packs it.
    let version = ((1u32 << 24) | (15 << 16)) | 0xFF;
    MavMessage::AUTOPILOT_VERSION(AUTOPILOT_VERSION_DATA {
        capabilities: caps,
        uid: 0x5153_4954_4C00_0000 | u64::from(sysid), // "QSITL" + sysid
        flight_sw_version: version,
        middleware_sw_version: version,
        os_sw_version: 0,
        board_version: 0,
        vendor_id: 0,
        product_id: 0,
        flight_custom_version: *b"quadsitl",
        middleware_custom_version: [0; 8],
        os_custom_version: [0; 8],
        ..Default::default()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heading_wraps_into_0_to_35999_cdeg() {
        assert_eq!(heading_cdeg(0.0), 0);
        assert_eq!(heading_cdeg(-std::f64::consts::FRAC_PI_2), 27_000);
        assert_eq!(heading_cdeg(std::f64::consts::PI), 18_000);
        assert_eq!(heading_cdeg(2.0 * std::f64::consts::PI - 1e-9), 0);
    }

    fn chunk(m: &MavMessage) -> (u16, u8, Vec<u8>, MavSeverity) {
        let MavMessage::STATUSTEXT(t) = m else {
            panic!("{m:?}")
        };
        let data: &[u8] = &t.text[..];
        let n = data.iter().position(|b| *b == 0).unwrap_or(data.len());
        (t.id, t.chunk_seq, data[..n].to_vec(), t.severity)
    }

    #[test]
    fn a_short_statustext_is_one_message_with_id_0() {
        let m = statustext_chunks(4, &"x".repeat(50), 7);
        assert_eq!(m.len(), 1);
        let (id, seq, text, sev) = chunk(&m[0]);
        assert_eq!((id, seq, text.len()), (0, 0, 50));
        assert_eq!(sev, MavSeverity::MAV_SEVERITY_WARNING);
    }

    #[test]
    fn a_long_statustext_is_chunked_and_reassembles() {
        let long: String = (0..137)
            .map(|i| char::from(b'a' + (i % 26) as u8))
            .collect();
        let m = statustext_chunks(6, &long, 9);
        let parts: Vec<_> = m.iter().map(chunk).collect();
        assert_eq!(parts.len(), 3);
        for (k, (id, seq, text, _)) in parts.iter().enumerate() {
            assert_eq!((*id, usize::from(*seq)), (9, k));
            assert_eq!(text.len(), if k < 2 { 50 } else { 37 });
        }
        let joined: Vec<u8> = parts.iter().flat_map(|p| p.2.clone()).collect();
        assert_eq!(String::from_utf8(joined).unwrap(), long);
        // A multiple of 50 bytes ends with an empty chunk; id 0 is never used for chunks.
        let m = statustext_chunks(6, &"y".repeat(100), 0);
        let parts: Vec<_> = m.iter().map(chunk).collect();
        assert_eq!(parts.len(), 3);
        assert!(parts.iter().all(|p| p.0 == 1));
        assert_eq!(parts[2].2.len(), 0);
        // Multi-byte characters are split across chunks byte-exactly.
        let accents = "é".repeat(40); // 80 bytes
        let joined: Vec<u8> = statustext_chunks(4, &accents, 3)
            .iter()
            .flat_map(|m| chunk(m).2)
            .collect();
        assert_eq!(String::from_utf8(joined).unwrap(), accents);
        // Very long texts are cut at a character boundary below the chunk limit.
        let huge = "é".repeat(1000);
        let m = statustext_chunks(4, &huge, 3);
        assert_eq!(m.len(), STATUSTEXT_MAX_CHUNKS);
        let joined: Vec<u8> = m.iter().flat_map(|m| chunk(m).2).collect();
        assert!(String::from_utf8(joined).unwrap().chars().all(|c| c == 'é'));
    }

    #[test]
    fn battery_cells_sum_to_pack_voltage_with_odd_rounding() {
        let mut s = super::super::test_status();
        s.battery.voltage_v = 11.101;
        s.battery.cells = 3;
        let MavMessage::BATTERY_STATUS(b) = battery_status(&s) else {
            panic!()
        };
        let cells: Vec<u16> = b
            .voltages
            .iter()
            .copied()
            .filter(|v| *v != u16::MAX)
            .collect();
        assert_eq!(cells.len(), 3);
        assert_eq!(cells.iter().map(|v| u32::from(*v)).sum::<u32>(), 11_101);
    }

    #[test]
    fn attitude_euler_matches_the_quaternion() {
        let mut s = super::super::test_status();
        s.att = crate::Quat::from_euler_angles(0.1, -0.2, 1.0);
        let MavMessage::ATTITUDE(a) = attitude(&s, 5_000) else {
            panic!()
        };
        assert!(
            (a.roll - 0.1).abs() < 1e-6
                && (a.pitch + 0.2).abs() < 1e-6
                && (a.yaw - 1.0).abs() < 1e-6
        );
        assert_eq!(a.time_boot_ms, 5);
        let MavMessage::GLOBAL_POSITION_INT(g) = global_position_int(&s, 0) else {
            panic!()
        };
        assert_eq!(g.hdg, 5730); // 1 rad = 57.30°
    }

    #[test]
    fn system_time_is_the_simulated_utc() {
        let mut s = super::super::test_status();
        let MavMessage::SYSTEM_TIME(t) = system_time(&s, 2_500_000) else {
            panic!()
        };
        assert_eq!((t.time_unix_usec, t.time_boot_ms), (0, 2500));
        s.utc_at_boot_us = Some(1_700_000_000_000_000);
        let MavMessage::SYSTEM_TIME(t) = system_time(&s, 2_500_000) else {
            panic!()
        };
        assert_eq!(t.time_unix_usec, 1_700_000_002_500_000);
    }

    #[test]
    fn autopilot_version_capabilities() {
        let MavMessage::AUTOPILOT_VERSION(v) = autopilot_version(1) else {
            panic!()
        };
        assert_eq!(v.capabilities.bits(), 0xE1DF);
        assert_eq!(v.flight_sw_version, 0x010F_00FF);
    }
}
