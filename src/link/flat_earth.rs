//! TEMPORARY: a local flat-earth (equirectangular) geodetic → north/east conversion for
//! SET_POSITION_TARGET_GLOBAL_INT. Replace with `crate::geo` (the one place for geodesy)
//! once it provides WGS84 → local NED; error is below 0.1 % within a few km of home.

/// WGS84 equatorial radius [m].
const R_EARTH_M: f64 = 6_378_137.0;

/// North/east offset [m] of (lat, lon) from the reference (lat0, lon0), all [deg].
pub fn north_east_m(lat0_deg: f64, lon0_deg: f64, lat_deg: f64, lon_deg: f64) -> (f64, f64) {
    let dlat = (lat_deg - lat0_deg).to_radians();
    let mut dlon_deg = lon_deg - lon0_deg;
    if dlon_deg > 180.0 {
        dlon_deg -= 360.0;
    } else if dlon_deg < -180.0 {
        dlon_deg += 360.0;
    }
    let n = dlat * R_EARTH_M;
    let e = dlon_deg.to_radians() * R_EARTH_M * lat0_deg.to_radians().cos();
    (n, e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_millidegree_north_is_about_111_m() {
        let (n, e) = north_east_m(45.0, 15.0, 45.001, 15.0);
        assert!((n - 111.32).abs() < 0.05, "{n}");
        assert!(e.abs() < 1e-9);
        let (_, e) = north_east_m(45.0, 15.0, 45.0, 15.001);
        assert!((e - 78.71).abs() < 0.05, "{e}");
    }
}
