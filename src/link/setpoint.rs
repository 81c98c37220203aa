//! Manual and offboard inbound messages → [`Setpoint`]. Non-finite fields are dropped
//! here; a setpoint with nothing usable left is `None` and never reaches the vehicle.

use crate::autopilot::command::{AttitudeSetpoint, ManualInput, Setpoint, TrajectorySetpoint};
use crate::autopilot::status::VehicleStatus;
use crate::{Quat, Vec3};
use mavlink::dialects::common::*;

/// [m] farthest offboard position setpoint accepted from home (the distance the
/// autopilot accepts a new home at, `home_check`): a setpoint at 1e6 m is a lie or a
/// units bug, and flying towards it would take the vehicle out of any test area.
pub const MAX_SETPOINT_DISTANCE_M: f64 = crate::autopilot::home_check::MAX_HOME_DISTANCE_M;

/// `Err(reason)` when a setpoint asks for a position farther than
/// [`MAX_SETPOINT_DISTANCE_M`] from home.
pub fn check_range(sp: &Setpoint) -> Result<(), String> {
    if let Setpoint::Trajectory(TrajectorySetpoint {
        pos_ned_m: Some(p), ..
    }) = sp
    {
        let d = p.norm();
        if d > MAX_SETPOINT_DISTANCE_M {
            return Err(format!(
                "Setpoint refused: {:.0} km from home (max {:.0} km)",
                d * 1e-3,
                MAX_SETPOINT_DISTANCE_M * 1e-3
            ));
        }
    }
    Ok(())
}

/// type_mask bits of SET_POSITION_TARGET_* (bit set = ignore).
const IGNORE_POS: u16 = 0x7;
const IGNORE_VEL: u16 = 0x38;
const IGNORE_ACC: u16 = 0x1C0;
const IGNORE_YAW: u16 = 0x400;
const IGNORE_YAW_RATE: u16 = 0x800;

/// A vector if none of its mask bits say "ignore" and all components are finite.
fn vec_if(mask: u16, bits: u16, x: f32, y: f32, z: f32) -> Option<Vec3> {
    (mask & bits == 0 && x.is_finite() && y.is_finite() && z.is_finite())
        .then(|| Vec3::new(f64::from(x), f64::from(y), f64::from(z)))
}

fn scalar_if(mask: u16, bits: u16, v: f32) -> Option<f64> {
    (mask & bits == 0 && v.is_finite()).then(|| f64::from(v))
}

fn any(t: &TrajectorySetpoint) -> bool {
    t.pos_ned_m.is_some()
        || t.vel_ned_m_s.is_some()
        || t.accel_ned_m_s2.is_some()
        || t.yaw_rad.is_some()
        || t.yaw_rate_rad_s.is_some()
}

/// Rotate a body-heading vector (x forward, y right) by the vehicle yaw into NED.
fn yaw_rotate(s: &VehicleStatus, v: Vec3) -> Vec3 {
    let yaw = s.att.euler_angles().2;
    let (sy, cy) = yaw.sin_cos();
    Vec3::new(cy * v.x - sy * v.y, sy * v.x + cy * v.y, v.z)
}

/// SET_POSITION_TARGET_LOCAL_NED. Frames: LOCAL_NED (1), LOCAL_OFFSET_NED (7, position
/// relative to the vehicle), BODY_NED (8, velocity/acceleration in the heading frame),
/// BODY_OFFSET_NED (9, position offset and velocity in the heading frame).
pub fn local_ned(m: &SET_POSITION_TARGET_LOCAL_NED_DATA, s: &VehicleStatus) -> Option<Setpoint> {
    let mask = m.type_mask.bits();
    let mut t = TrajectorySetpoint {
        pos_ned_m: vec_if(mask, IGNORE_POS, m.x, m.y, m.z),
        vel_ned_m_s: vec_if(mask, IGNORE_VEL, m.vx, m.vy, m.vz),
        accel_ned_m_s2: vec_if(mask, IGNORE_ACC, m.afx, m.afy, m.afz),
        yaw_rad: scalar_if(mask, IGNORE_YAW, m.yaw),
        yaw_rate_rad_s: scalar_if(mask, IGNORE_YAW_RATE, m.yaw_rate),
    };
    match m.coordinate_frame {
        MavFrame::MAV_FRAME_LOCAL_NED => {}
        MavFrame::MAV_FRAME_LOCAL_OFFSET_NED => t.pos_ned_m = t.pos_ned_m.map(|p| s.pos_ned_m + p),
        MavFrame::MAV_FRAME_BODY_NED => {
            t.vel_ned_m_s = t.vel_ned_m_s.map(|v| yaw_rotate(s, v));
            t.accel_ned_m_s2 = t.accel_ned_m_s2.map(|v| yaw_rotate(s, v));
        }
        MavFrame::MAV_FRAME_BODY_OFFSET_NED => {
            t.pos_ned_m = t.pos_ned_m.map(|p| s.pos_ned_m + yaw_rotate(s, p));
            t.vel_ned_m_s = t.vel_ned_m_s.map(|v| yaw_rotate(s, v));
            t.accel_ned_m_s2 = t.accel_ned_m_s2.map(|v| yaw_rotate(s, v));
        }
        _ => return None,
    }
    any(&t).then_some(Setpoint::Trajectory(t))
}

/// SET_POSITION_TARGET_GLOBAL_INT: latitude/longitude converted to local NED about home
/// (frames GLOBAL_INT 5 / GLOBAL 0 with AMSL altitude, GLOBAL_RELATIVE_ALT(_INT) 3/6).
/// Without a home the position part is dropped.
pub fn global_int(m: &SET_POSITION_TARGET_GLOBAL_INT_DATA, s: &VehicleStatus) -> Option<Setpoint> {
    let mask = m.type_mask.bits();
    let relative = match m.coordinate_frame {
        MavFrame::MAV_FRAME_GLOBAL_INT | MavFrame::MAV_FRAME_GLOBAL => false,
        MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT | MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT => {
            true
        }
        _ => return None,
    };
    let pos = match (s.home, mask & IGNORE_POS == 0 && m.alt.is_finite()) {
        (Some(h), true) => {
            let lat = f64::from(m.lat_int) * 1e-7;
            let lon = f64::from(m.lon_int) * 1e-7;
            let alt_amsl_m = if relative {
                h.alt_amsl_m + f64::from(m.alt)
            } else {
                f64::from(m.alt)
            };
            // The one place for geodesy: WGS84 → local NED about home.
            let frame = crate::geo::LocalFrame::new(h);
            Some(frame.to_ned(&crate::geo::GeoPoint {
                lat_deg: lat,
                lon_deg: lon,
                alt_amsl_m,
            }))
        }
        _ => None,
    };
    let t = TrajectorySetpoint {
        pos_ned_m: pos,
        vel_ned_m_s: vec_if(mask, IGNORE_VEL, m.vx, m.vy, m.vz),
        accel_ned_m_s2: vec_if(mask, IGNORE_ACC, m.afx, m.afy, m.afz),
        yaw_rad: scalar_if(mask, IGNORE_YAW, m.yaw),
        yaw_rate_rad_s: scalar_if(mask, IGNORE_YAW_RATE, m.yaw_rate),
    };
    any(&t).then_some(Setpoint::Trajectory(t))
}

/// SET_ATTITUDE_TARGET: quaternion (w, x, y, z; body FRD → NED), body rates, thrust
/// 0..1. Thrust is required; attitude or rates (or both) must be usable.
pub fn attitude(m: &SET_ATTITUDE_TARGET_DATA) -> Option<Setpoint> {
    let mask = m.type_mask.bits();
    const IGNORE_RATES: u8 = 0x7;
    const IGNORE_THROTTLE: u8 = 0x40;
    const IGNORE_ATT: u8 = 0x80;
    let att = if mask & IGNORE_ATT == 0 && m.q.iter().all(|v| v.is_finite()) {
        let q = nalgebra::Quaternion::new(
            f64::from(m.q[0]),
            f64::from(m.q[1]),
            f64::from(m.q[2]),
            f64::from(m.q[3]),
        );
        (q.norm() > 1e-6).then(|| Quat::from_quaternion(q))
    } else {
        None
    };
    let rates = (mask & IGNORE_RATES == 0
        && m.body_roll_rate.is_finite()
        && m.body_pitch_rate.is_finite()
        && m.body_yaw_rate.is_finite())
    .then(|| {
        Vec3::new(
            f64::from(m.body_roll_rate),
            f64::from(m.body_pitch_rate),
            f64::from(m.body_yaw_rate),
        )
    });
    if mask & IGNORE_THROTTLE != 0 || !m.thrust.is_finite() || (att.is_none() && rates.is_none()) {
        return None;
    }
    Some(Setpoint::Attitude(AttitudeSetpoint {
        att,
        rate_frd_rad_s: rates,
        thrust: f64::from(m.thrust).clamp(0.0, 1.0),
    }))
}

/// MANUAL_CONTROL: x (pitch), y (roll), r (yaw) in ±1000, z (throttle) 0..1000.
/// INT16_MAX marks an axis as invalid (taken as centred / zero throttle).
pub fn manual(m: &MANUAL_CONTROL_DATA) -> Setpoint {
    let axis = |v: i16| {
        if v == i16::MAX {
            0.0
        } else {
            (f64::from(v) / 1000.0).clamp(-1.0, 1.0)
        }
    };
    let thr = if m.z == i16::MAX {
        0.0
    } else {
        (f64::from(m.z) / 1000.0).clamp(0.0, 1.0)
    };
    Setpoint::Manual(ManualInput {
        pitch: axis(m.x),
        roll: axis(m.y),
        yaw: axis(m.r),
        throttle: thr,
    })
}

/// RC_CHANNELS_OVERRIDE onto the last stick state: ch1 roll, ch2 pitch (low PWM = stick
/// forward = nose down, as on a transmitter), ch3 throttle, ch4 yaw, in 1000..2000 µs;
/// 0 and 65535 leave a channel unchanged.
pub fn rc_override(m: &RC_CHANNELS_OVERRIDE_DATA, last: &mut ManualInput) -> Setpoint {
    let used = |v: u16| v != 0 && v != u16::MAX;
    let centred = |v: u16| ((f64::from(v) - 1500.0) / 500.0).clamp(-1.0, 1.0);
    if used(m.chan1_raw) {
        last.roll = centred(m.chan1_raw);
    }
    if used(m.chan2_raw) {
        last.pitch = -centred(m.chan2_raw);
    }
    if used(m.chan3_raw) {
        last.throttle = ((f64::from(m.chan3_raw) - 1000.0) / 1000.0).clamp(0.0, 1.0);
    }
    if used(m.chan4_raw) {
        last.yaw = centred(m.chan4_raw);
    }
    Setpoint::Manual(*last)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn status() -> VehicleStatus {
        super::super::test_status()
    }

    #[test]
    fn mavsdk_velocity_mask_keeps_velocity_and_yaw_only() {
        let m = SET_POSITION_TARGET_LOCAL_NED_DATA {
            type_mask: PositionTargetTypemask::from_bits_retain(0x9C7),
            coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
            x: f32::NAN,
            vx: 1.0,
            vy: 2.0,
            vz: -0.5,
            yaw: 0.3,
            ..Default::default()
        };
        let Some(Setpoint::Trajectory(t)) = local_ned(&m, &status()) else {
            panic!()
        };
        assert_eq!(t.pos_ned_m, None);
        assert_eq!(t.vel_ned_m_s, Some(Vec3::new(1.0, 2.0, -0.5)));
        assert!((t.yaw_rad.unwrap() - 0.3).abs() < 1e-6);
        assert_eq!(t.yaw_rate_rad_s, None);
    }

    #[test]
    fn non_finite_fields_are_dropped_and_empty_setpoints_vanish() {
        let m = SET_POSITION_TARGET_LOCAL_NED_DATA {
            type_mask: PositionTargetTypemask::from_bits_retain(0x9F8),
            coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
            x: f32::NAN,
            y: 1.0,
            z: f32::INFINITY,
            yaw: f32::NAN,
            ..Default::default()
        };
        assert_eq!(local_ned(&m, &status()), None);
        let a = SET_ATTITUDE_TARGET_DATA {
            q: [f32::NAN; 4],
            thrust: 0.5,
            type_mask: AttitudeTargetTypemask::from_bits_retain(0x7),
            ..Default::default()
        };
        assert_eq!(attitude(&a), None);
    }

    #[test]
    fn manual_scales_and_rc_keeps_ignored_channels() {
        let m = MANUAL_CONTROL_DATA {
            x: 500,
            y: -1000,
            z: 250,
            r: 2000,
            ..Default::default()
        };
        assert_eq!(
            manual(&m),
            Setpoint::Manual(ManualInput {
                pitch: 0.5,
                roll: -1.0,
                yaw: 1.0,
                throttle: 0.25
            })
        );
        let mut last = ManualInput {
            pitch: 0.0,
            roll: 0.0,
            yaw: 0.0,
            throttle: 0.0,
        };
        let rc = RC_CHANNELS_OVERRIDE_DATA {
            chan1_raw: 2000,
            chan2_raw: 0,
            chan3_raw: 1500,
            chan4_raw: 65535,
            ..Default::default()
        };
        assert_eq!(
            rc_override(&rc, &mut last),
            Setpoint::Manual(ManualInput {
                pitch: 0.0,
                roll: 1.0,
                yaw: 0.0,
                throttle: 0.5
            })
        );
    }
}
