//! Whether a requested home is plausible: the autopilot refuses a home it could not fly
//! back to or report.
//!
//! ArduPilot refuses a home more than 50 km from its EKF origin (`AP_AHRS::set_home`,
//! `far_from_EKF_origin`); PX4 accepts anything. A ground station that sends DO_SET_HOME
//! with every parameter 0 means "nothing" and would otherwise move home to 0°N 0°E.
//! HOME_POSITION carries altitude as int32 millimetres, so a home outside that range
//! could not be reported truthfully.

use crate::autopilot::command::GeoPoint;
use crate::geo::LocalFrame;

/// [m] largest distance (3-D, WGS84) of a new home from the vehicle's estimated position.
pub const MAX_HOME_DISTANCE_M: f64 = 50_000.0;

/// [m] altitude range representable in HOME_POSITION (int32 mm).
pub const ALT_RANGE_M: (f64, f64) = (i32::MIN as f64 * 1e-3, i32::MAX as f64 * 1e-3);

/// `Ok` if `home` may replace the current home of a vehicle at `vehicle`; else the reason.
pub fn check_home(home: &GeoPoint, vehicle: &GeoPoint) -> Result<(), String> {
    let finite = home.lat_deg.is_finite() && home.lon_deg.is_finite();
    if !finite || !(-90.0..=90.0).contains(&home.lat_deg) {
        return Err(format!("Home refused: latitude {} invalid", home.lat_deg));
    }
    if !(-180.0..=180.0).contains(&home.lon_deg) {
        return Err(format!("Home refused: longitude {} invalid", home.lon_deg));
    }
    if !(ALT_RANGE_M.0..=ALT_RANGE_M.1).contains(&home.alt_amsl_m) {
        return Err(format!(
            "Home refused: altitude {:.0} m out of range",
            home.alt_amsl_m
        ));
    }
    let d = LocalFrame::new(*vehicle).to_ned(home).norm();
    if d.is_nan() || d > MAX_HOME_DISTANCE_M {
        return Err(format!(
            "Home refused: {:.0} km away (max {:.0} km)",
            d * 1e-3,
            MAX_HOME_DISTANCE_M * 1e-3
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const HERE: GeoPoint = GeoPoint {
        lat_deg: 47.397742,
        lon_deg: 8.545594,
        alt_amsl_m: 488.0,
    };

    fn at(lat_deg: f64, lon_deg: f64, alt_amsl_m: f64) -> GeoPoint {
        GeoPoint {
            lat_deg,
            lon_deg,
            alt_amsl_m,
        }
    }

    #[test]
    fn a_near_home_is_accepted() {
        assert_eq!(check_home(&HERE, &HERE), Ok(()));
        assert_eq!(check_home(&at(47.7, 8.545594, 400.0), &HERE), Ok(()));
    }

    #[test]
    fn null_island_far_and_unrepresentable_homes_are_refused() {
        let e = check_home(&at(0.0, 0.0, 0.0), &HERE).unwrap_err();
        // The straight-line (chord) distance from Zurich to 0°N 0°E.
        assert_eq!(e, "Home refused: 5163 km away (max 50 km)");
        // 0.5° of latitude is ~55.6 km.
        assert!(check_home(&at(47.9, 8.545594, 488.0), &HERE).is_err());
        let e = check_home(&at(HERE.lat_deg, HERE.lon_deg, 3.0e6), &HERE).unwrap_err();
        assert_eq!(e, "Home refused: altitude 3000000 m out of range");
        assert!(check_home(&at(HERE.lat_deg, HERE.lon_deg, 60_000.0), &HERE).is_err());
        assert!(check_home(&at(91.0, 0.0, 0.0), &HERE).is_err());
        assert!(check_home(&at(f64::NAN, 0.0, 0.0), &HERE).is_err());
        assert!(check_home(&at(0.0, 181.0, 0.0), &HERE).is_err());
    }
}
