//! MAV_CMD_INJECT_FAILURE (420) params → a [`FailureRequest`]: param1 FAILURE_UNIT,
//! param2 FAILURE_TYPE, param3 instance (0 = all). Non-numbers and values outside
//! MAVLink's enums are DENIED; units MAVLink knows that this vehicle does not carry
//! (optical flow, VIO, distance sensor, airspeed, servo, avoidance) are UNSUPPORTED, each
//! with a STATUSTEXT. SYS_FAILURE_EN, the instance and the unit × type combination are
//! the autopilot's to check.

use mavlink::dialects::common::MavResult;

use super::commands::Refusal;
use crate::world::failures::{FailureRequest, FailureType, FailureUnit};

/// An integer param in `0..=max`.
fn int(v: f32, max: u16, what: &str) -> Result<u16, Refusal> {
    if v.is_finite() && v.fract() == 0.0 && (0.0..=f32::from(max)).contains(&v) {
        Ok(v as u16)
    } else {
        Err((
            MavResult::MAV_RESULT_DENIED,
            Some(format!("Failure injection: bad {what} {v}")),
        ))
    }
}

/// Translate params 1..3 of the command.
pub fn request(p: &[f32; 7]) -> Result<FailureRequest, Refusal> {
    let unit = match int(p[0], 255, "failure unit")? {
        0 => FailureUnit::Gyro,
        1 => FailureUnit::Accel,
        2 => FailureUnit::Mag,
        3 => FailureUnit::Baro,
        4 => FailureUnit::Gps,
        100 => FailureUnit::Battery,
        101 => FailureUnit::Motor,
        104 => FailureUnit::RcSignal,
        105 => FailureUnit::MavlinkSignal,
        u @ (5..=8 | 102 | 103) => {
            let name = match u {
                5 => "optical flow sensor",
                6 => "visual odometry",
                7 => "distance sensor",
                8 => "airspeed sensor",
                102 => "servo",
                _ => "obstacle avoidance",
            };
            return Err((
                MavResult::MAV_RESULT_UNSUPPORTED,
                Some(format!("Failure injection: no {name} on this vehicle")),
            ));
        }
        u => {
            return Err((
                MavResult::MAV_RESULT_DENIED,
                Some(format!("Failure injection: unknown failure unit {u}")),
            ))
        }
    };
    let kind = match int(p[1], 7, "failure type")? {
        0 => FailureType::Ok,
        1 => FailureType::Off,
        2 => FailureType::Stuck,
        3 => FailureType::Garbage,
        4 => FailureType::Wrong,
        5 => FailureType::Slow,
        6 => FailureType::Delayed,
        _ => FailureType::Intermittent,
    };
    let instance = int(p[2], 255, "instance")? as u8;
    Ok(FailureRequest {
        unit,
        kind,
        instance,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(u: f32, t: f32, i: f32) -> [f32; 7] {
        [u, t, i, 0.0, 0.0, 0.0, 0.0]
    }

    #[test]
    fn translates_and_refuses() {
        let r = request(&p(101.0, 1.0, 2.0)).unwrap();
        assert_eq!(r.unit, FailureUnit::Motor);
        assert_eq!(r.kind, FailureType::Off);
        assert_eq!(r.instance, 2);
        assert_eq!(request(&p(4.0, 0.0, 0.0)).unwrap().kind, FailureType::Ok);
        for bad in [
            p(f32::NAN, 1.0, 0.0),
            p(4.0, 8.0, 0.0),
            p(4.0, 1.5, 0.0),
            p(50.0, 1.0, 0.0),
            p(4.0, 1.0, -1.0),
        ] {
            assert_eq!(
                request(&bad).unwrap_err().0,
                MavResult::MAV_RESULT_DENIED,
                "{bad:?}"
            );
        }
        let (r, t) = request(&p(8.0, 1.0, 0.0)).unwrap_err();
        assert_eq!(r, MavResult::MAV_RESULT_UNSUPPORTED);
        assert!(t.unwrap().contains("airspeed"));
    }
}
