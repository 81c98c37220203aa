//! Rally points (mission_type RALLY, `MAV_CMD_NAV_RALLY_POINT` 5100): safe places a
//! return may land at instead of home, and the choice of the return destination with
//! PX4's `RTL_TYPE` 0 rule (navigator `RTL::findRtlDestination`): the closest of home
//! and the rally points, by horizontal distance from where the return starts.

use super::fence::check_lat_lon;
use super::item::{ItemError, ItemErrorKind, MissionFrame, MissionItem};
use crate::autopilot::command::GeoPoint;

/// MAV_CMD_NAV_RALLY_POINT.
pub const RALLY_POINT: u16 = 5100;
/// Most rally points stored (PX4's dataman safe-point area holds a few dozen).
pub const MAX_POINTS: usize = 64;

/// Check one rally item on its own.
pub fn validate_item(it: &MissionItem) -> Result<(), ItemError> {
    if it.command != RALLY_POINT {
        return Err(ItemError {
            kind: ItemErrorKind::UnsupportedCommand,
            reason: format!("command {} is not a rally point (5100)", it.command),
        });
    }
    if it.frame == MissionFrame::Mission {
        return Err(ItemError {
            kind: ItemErrorKind::UnsupportedFrame,
            reason: "rally point needs a global frame".into(),
        });
    }
    check_lat_lon(it)?;
    match it.alt_m {
        Some(a) if (-1000.0..=10_000.0).contains(&a) => Ok(()),
        Some(a) => Err(ItemError {
            kind: ItemErrorKind::InvalidParam(7),
            reason: format!("rally altitude {a} m outside -1000..10000"),
        }),
        None => Err(ItemError {
            kind: ItemErrorKind::InvalidParam(7),
            reason: "rally altitude missing".into(),
        }),
    }
}

/// Check a whole rally upload; the error names the item index.
pub fn validate(items: &[MissionItem]) -> Result<(), (u16, ItemError)> {
    if items.len() > MAX_POINTS {
        return Err((
            MAX_POINTS as u16,
            ItemError {
                kind: ItemErrorKind::InvalidSequence,
                reason: format!("more than {MAX_POINTS} rally points"),
            },
        ));
    }
    for (i, it) in items.iter().enumerate() {
        validate_item(it).map_err(|e| (i as u16, e))?;
    }
    Ok(())
}

/// The rally points of validated items, as (lat_deg, lon_deg).
pub fn points(items: &[MissionItem]) -> Vec<(f64, f64)> {
    items
        .iter()
        .filter_map(|it| Some((it.lat_deg?, it.lon_deg?)))
        .collect()
}

/// Horizontal distance between two points [m] (equirectangular; fine for the few
/// kilometres a return spans).
pub fn horizontal_m(a: (f64, f64), b: (f64, f64)) -> f64 {
    let k = 6_371_000.0 * std::f64::consts::PI / 180.0;
    let c = ((a.0 + b.0) * 0.5).to_radians().cos();
    let dn = (b.0 - a.0) * k;
    let de = ((b.1 - a.1 + 540.0).rem_euclid(360.0) - 180.0) * k * c;
    (dn * dn + de * de).sqrt()
}

/// The return destination from `here` (`RTL_TYPE` 0): home, or a rally point strictly
/// closer than home (the first of equally close ones). The destination's ground is
/// home's altitude: this world's ground is flat at home altitude.
pub fn destination(here: (f64, f64), home: GeoPoint, rally: &[(f64, f64)]) -> GeoPoint {
    let mut best = home;
    let mut best_m = horizontal_m(here, (home.lat_deg, home.lon_deg));
    for p in rally {
        let d = horizontal_m(here, *p);
        if d < best_m {
            best_m = d;
            best = GeoPoint {
                lat_deg: p.0,
                lon_deg: p.1,
                alt_amsl_m: home.alt_amsl_m,
            };
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rally(lat: f64, lon: f64) -> MissionItem {
        MissionItem::from_params(
            RALLY_POINT,
            MissionFrame::GlobalRelativeAlt,
            [None, None, None, None, Some(lat), Some(lon), Some(20.0)],
            true,
        )
    }

    #[test]
    fn the_closest_safe_point_wins() {
        let home = GeoPoint {
            lat_deg: 47.0,
            lon_deg: 8.0,
            alt_amsl_m: 400.0,
        };
        let r = [(47.001, 8.0), (47.0, 8.003)];
        // Near the first rally point.
        let d = destination((47.0012, 8.0), home, &r);
        assert_eq!((d.lat_deg, d.lon_deg, d.alt_amsl_m), (47.001, 8.0, 400.0));
        // Near the second one.
        let d = destination((47.0, 8.0025), home, &r);
        assert_eq!((d.lat_deg, d.lon_deg), (47.0, 8.003));
        // Home is closest.
        let d = destination((47.0001, 8.0001), home, &r);
        assert_eq!(d, home);
        // No rally points: home.
        assert_eq!(destination((47.01, 8.01), home, &[]), home);
    }

    #[test]
    fn distances_are_metres() {
        let d = horizontal_m((47.0, 8.0), (47.001, 8.0));
        assert!((d - 111.19).abs() < 0.1, "{d}");
        let d = horizontal_m((0.0, 179.9995), (0.0, -179.9995));
        assert!((d - 111.19).abs() < 0.1, "across the antimeridian: {d}");
    }

    #[test]
    fn rally_items_are_validated() {
        assert!(validate(&[rally(47.0, 8.0)]).is_ok());
        let mut it = rally(95.0, 8.0);
        assert_eq!(validate(&[rally(47.0, 8.0), it.clone()]).unwrap_err().0, 1);
        it.lat_deg = Some(47.0);
        it.alt_m = None;
        assert_eq!(
            validate_item(&it).unwrap_err().kind,
            ItemErrorKind::InvalidParam(7)
        );
        it.command = 16;
        assert_eq!(
            validate_item(&it).unwrap_err().kind,
            ItemErrorKind::UnsupportedCommand
        );
        let many = vec![rally(47.0, 8.0); MAX_POINTS + 1];
        assert!(validate(&many).is_err());
    }
}
