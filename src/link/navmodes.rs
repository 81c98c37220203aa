//! The wire side of orbit and follow target: MAV_CMD_DO_ORBIT → [`Command::Orbit`],
//! FOLLOW_TARGET → [`Setpoint::FollowTarget`], and ORBIT_EXECUTION_STATUS.

use mavlink::dialects::common::*;

use crate::autopilot::command::{Command, FollowTargetSample, GeoPoint, Setpoint};
use crate::autopilot::navigator::orbit::{OrbitRequest, OrbitYaw};
use crate::autopilot::status::VehicleStatus;
use crate::Vec3;

use super::commands::{denied, lat_lon, opt_finite, CmdIn, Refusal};

/// ORBIT_YAW_BEHAVIOUR_UNCHANGED.
const YAW_UNCHANGED: f64 = 5.0;

/// MAV_CMD_DO_ORBIT: param 1 signed radius [m], 2 tangential velocity [m/s], 3
/// ORBIT_YAW_BEHAVIOUR, 4 orbits (ignored, as PX4 does), 5/6 (x/y) centre, 7 (z) centre
/// altitude [m AMSL]; NaN / INT32_MAX = unset. As PX4 does, z is AMSL whatever the
/// COMMAND_INT frame says (MAVSDK's `do_orbit` sends the absolute altitude in a
/// GLOBAL_RELATIVE_ALT frame). Non-finite values and unknown yaw behaviours are refused
/// here; the radius and speed limits are the autopilot's.
pub fn orbit_command(c: &CmdIn) -> Result<Command, Refusal> {
    let radius_m = opt_finite(c.p[0], "orbit radius")?;
    let speed_m_s = opt_finite(c.p[1], "orbit velocity")?;
    let yaw = match opt_finite(c.p[2], "orbit yaw behaviour")? {
        None => None,
        Some(y) if y == YAW_UNCHANGED => None,
        Some(y) => match (y.fract() == 0.0 && (0.0..=4.0).contains(&y))
            .then(|| OrbitYaw::from_index(y as u8))
            .flatten()
        {
            Some(b) => Some(b),
            None => return Err(denied(format!("orbit yaw behaviour {y} unknown (0..5)"))),
        },
    };
    let (lat_deg, lon_deg) = lat_lon(c)?;
    Ok(Command::Orbit(OrbitRequest {
        radius_m,
        speed_m_s,
        yaw,
        lat_deg,
        lon_deg,
        alt_amsl_m: opt_finite(c.p[6], "orbit altitude")?,
    }))
}

/// est_capabilities bits of FOLLOW_TARGET.
const CAP_POS: u8 = 1;
const CAP_VEL: u8 = 2;

/// FOLLOW_TARGET → the target's position (and velocity when the VEL capability bit is
/// set and the values are finite). `None` without the POS bit or with an impossible
/// position.
pub fn follow_target(m: &FOLLOW_TARGET_DATA) -> Option<Setpoint> {
    let (lat_deg, lon_deg) = (f64::from(m.lat) * 1e-7, f64::from(m.lon) * 1e-7);
    let ok = m.est_capabilities & CAP_POS != 0
        && (-90.0..=90.0).contains(&lat_deg)
        && (-180.0..=180.0).contains(&lon_deg)
        && m.alt.is_finite()
        && m.alt.abs() < 100_000.0;
    if !ok {
        return None;
    }
    let vel =
        (m.est_capabilities & CAP_VEL != 0 && m.vel.iter().all(|v| v.is_finite())).then(|| {
            Vec3::new(
                f64::from(m.vel[0]),
                f64::from(m.vel[1]),
                f64::from(m.vel[2]),
            )
        });
    Some(Setpoint::FollowTarget(FollowTargetSample {
        at: GeoPoint {
            lat_deg,
            lon_deg,
            alt_amsl_m: f64::from(m.alt),
        },
        vel_ned_m_s: vel,
    }))
}

/// ORBIT_EXECUTION_STATUS while orbiting (PX4: frame GLOBAL, centre latitude/longitude
/// degE7, z = orbit altitude AMSL); `None` when not orbiting.
pub fn orbit_execution_status(s: &VehicleStatus, now_us: u64) -> Option<MavMessage> {
    let o = s.orbit?;
    Some(MavMessage::ORBIT_EXECUTION_STATUS(
        ORBIT_EXECUTION_STATUS_DATA {
            time_usec: now_us,
            radius: o.radius_m as f32,
            frame: MavFrame::MAV_FRAME_GLOBAL,
            x: (o.center.lat_deg * 1e7).round() as i32,
            y: (o.center.lon_deg * 1e7).round() as i32,
            z: o.center.alt_amsl_m as f32,
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    const N: f32 = f32::NAN;

    fn long(p: [f32; 7]) -> CmdIn {
        CmdIn {
            id: super::super::commands::id::DO_ORBIT,
            p,
            int: None,
            confirmation: 0,
        }
    }

    #[test]
    fn orbit_nan_is_unset_and_bad_values_are_refused() {
        match orbit_command(&long([-15.0, 3.0, 3.0, 0.0, N, N, N])).unwrap() {
            Command::Orbit(r) => {
                assert_eq!(r.radius_m, Some(-15.0));
                assert_eq!(r.speed_m_s, Some(3.0));
                assert_eq!(r.yaw, Some(OrbitYaw::FrontTangent));
                assert_eq!((r.lat_deg, r.lon_deg, r.alt_amsl_m), (None, None, None));
            }
            other => panic!("{other:?}"),
        }
        match orbit_command(&long([N, N, 5.0, N, N, N, N])).unwrap() {
            Command::Orbit(r) => assert_eq!((r.radius_m, r.speed_m_s, r.yaw), (None, None, None)),
            other => panic!("{other:?}"),
        }
        // COMMAND_INT: degE7 centre; z is AMSL even in a relative frame (PX4, MAVSDK).
        let c = CmdIn {
            int: Some((473_977_420, 85_455_940, 6)),
            ..long([12.0, 3.0, 0.0, N, N, N, 302.0])
        };
        match orbit_command(&c).unwrap() {
            Command::Orbit(r) => {
                assert!((r.lat_deg.unwrap() - 47.397742).abs() < 1e-9);
                assert_eq!(r.alt_amsl_m, Some(302.0));
            }
            other => panic!("{other:?}"),
        }
        let inf = f32::INFINITY;
        for p in [
            [inf, N, N, N, N, N, N],
            [10.0, inf, N, N, N, N, N],
            [10.0, 1.0, 7.0, N, N, N, N],
            [10.0, 1.0, 1.5, N, N, N, N],
            [10.0, 1.0, 0.0, N, 91.0, 8.0, N],
        ] {
            let e = orbit_command(&long(p)).unwrap_err();
            assert_eq!(e.0, MavResult::MAV_RESULT_DENIED, "{p:?}");
            assert!(e.1.is_some());
        }
    }

    #[test]
    fn follow_target_needs_the_pos_bit_and_a_real_position() {
        let mut m = FOLLOW_TARGET_DATA {
            est_capabilities: CAP_POS,
            lat: 473_977_420,
            lon: 85_455_940,
            alt: 488.0,
            vel: [1.0, 2.0, 0.0],
            ..Default::default()
        };
        match follow_target(&m) {
            Some(Setpoint::FollowTarget(t)) => {
                assert!((t.at.lat_deg - 47.397742).abs() < 1e-9);
                assert_eq!(t.vel_ned_m_s, None, "no VEL bit: velocity ignored");
            }
            other => panic!("{other:?}"),
        }
        m.est_capabilities = CAP_POS | CAP_VEL;
        match follow_target(&m) {
            Some(Setpoint::FollowTarget(t)) => {
                assert_eq!(t.vel_ned_m_s, Some(Vec3::new(1.0, 2.0, 0.0)))
            }
            other => panic!("{other:?}"),
        }
        m.alt = f32::NAN;
        assert_eq!(follow_target(&m), None);
        m.alt = 488.0;
        m.est_capabilities = CAP_VEL;
        assert_eq!(follow_target(&m), None);
        m.est_capabilities = CAP_POS;
        m.lat = 950_000_000;
        assert_eq!(follow_target(&m), None);
    }
}
