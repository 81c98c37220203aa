//! Simulation configuration shared by `run`, `fly` and `bench`, and the parsers for the
//! command-line spellings of its values (each error names the option and the reason).

use crate::autopilot::command::GeoPoint;
use crate::geo::LocalFrame;
use crate::link::LinkSpec;
use crate::sim::clock::host_utc_at_start_us;
use crate::world::{Airframe, PlantConfig, WindConfig};
use crate::Vec3;

/// The default home: Garaši lake shore, Serbia (seed 003's first waypoint), 296 m AMSL.
pub const DEFAULT_HOME: GeoPoint = GeoPoint {
    lat_deg: 44.289133,
    lon_deg: 20.440053,
    alt_amsl_m: 295.7,
};

/// Everything a simulation run needs.
#[derive(Clone, Debug)]
pub struct SimConfig {
    pub airframe: Airframe,
    /// Home of vehicle 0.
    pub home: GeoPoint,
    /// [Hz] physics (and rate-loop) frequency.
    pub physics_hz: f64,
    /// Seed for every random process.
    pub seed: u64,
    pub wind: WindConfig,
    /// Number of vehicles.
    pub vehicles: u32,
    /// System id of vehicle 0.
    pub sysid: u8,
    /// [m] spacing of the home grid.
    pub spacing_m: f64,
    pub links: Vec<LinkSpec>,
    /// Simulated seconds per wall second; 0 = unpaced.
    pub speedup: f64,
    /// [µs since the UNIX epoch] simulated UTC at simulated time 0, shared by every
    /// vehicle (`--start-time`; default the host's wall clock when the process started,
    /// [`host_utc_at_start_us`]). Simulated UTC = this + simulated time, so a given start
    /// and seed fly the same flight.
    pub utc_start_us: u64,
    /// Which autopilot the vehicles are on the wire (`--autopilot`; default PX4).
    pub autopilot: crate::link::Autopilot,
    /// MAVLink 2 signing key of every link at start (`--signing-key`; default none:
    /// unsigned, signed frames accepted unverified).
    pub signing_key: Option<[u8; 32]>,
}

impl SimConfig {
    /// Defaults for one vehicle with the built-in airframe.
    pub fn new(airframe: Airframe) -> Self {
        Self {
            airframe,
            home: DEFAULT_HOME,
            physics_hz: 1000.0,
            seed: 1,
            wind: WindConfig::default(),
            vehicles: 1,
            sysid: 1,
            spacing_m: 10.0,
            links: Vec::new(),
            speedup: 1.0,
            utc_start_us: host_utc_at_start_us(),
            autopilot: crate::link::Autopilot::Px4,
            signing_key: None,
        }
    }

    /// Home of vehicle `i`: a square grid `spacing_m` apart, north-east of vehicle 0.
    pub fn home_of(&self, i: u32) -> GeoPoint {
        if i == 0 {
            return self.home;
        }
        let cols = (self.vehicles as f64).sqrt().ceil().max(1.0) as u32;
        let (row, col) = (i / cols, i % cols);
        let frame = LocalFrame::new(self.home);
        let mut p = frame.to_geo(&Vec3::new(
            row as f64 * self.spacing_m,
            col as f64 * self.spacing_m,
            0.0,
        ));
        p.alt_amsl_m = self.home.alt_amsl_m;
        p
    }

    /// Plant configuration of vehicle `i` (its own seed, so vehicles are independent).
    pub fn plant_config(&self, i: u32) -> PlantConfig {
        PlantConfig {
            seed: self
                .seed
                .wrapping_add(u64::from(i).wrapping_mul(0x9E37_79B9_7F4A_7C15)),
            wind: self.wind,
            ground: true,
            home_alt_amsl_m: self.home.alt_amsl_m,
        }
    }
}

fn numbers(option: &str, s: &str, min: usize, max: usize) -> Result<Vec<f64>, String> {
    let v: Result<Vec<f64>, _> = s.split(',').map(|x| x.trim().parse::<f64>()).collect();
    let v = v.map_err(|e| format!("--{option} {s:?}: {e}"))?;
    if v.len() < min || v.len() > max {
        let want = if min == max {
            format!("{min}")
        } else {
            format!("{min} to {max}")
        };
        return Err(format!(
            "--{option} {s:?}: expected {want} comma-separated numbers, got {}",
            v.len()
        ));
    }
    if let Some(bad) = v.iter().find(|x| !x.is_finite()) {
        return Err(format!("--{option} {s:?}: {bad} is not a finite number"));
    }
    Ok(v)
}

/// Parse `LAT,LON,ALT` (degrees, degrees, metres AMSL).
pub fn parse_home(s: &str) -> Result<GeoPoint, String> {
    let v = numbers("home", s, 3, 3)?;
    if !(-90.0..=90.0).contains(&v[0]) {
        return Err(format!("--home {s:?}: latitude {} outside -90..90", v[0]));
    }
    if !(-180.0..=180.0).contains(&v[1]) {
        return Err(format!(
            "--home {s:?}: longitude {} outside -180..180",
            v[1]
        ));
    }
    if !(-500.0..=9000.0).contains(&v[2]) {
        return Err(format!(
            "--home {s:?}: altitude {} m outside -500..9000",
            v[2]
        ));
    }
    Ok(GeoPoint {
        lat_deg: v[0],
        lon_deg: v[1],
        alt_amsl_m: v[2],
    })
}

/// Parse `SPEED,FROM_DEG[,GUST]`: mean wind [m/s], compass direction it blows from [deg],
/// gust strength [m/s].
pub fn parse_wind(s: &str) -> Result<WindConfig, String> {
    let v = numbers("wind", s, 2, 3)?;
    let (speed, from_deg, gust) = (v[0], v[1], v.get(2).copied().unwrap_or(0.0));
    if !(0.0..=40.0).contains(&speed) {
        return Err(format!("--wind {s:?}: speed {speed} m/s outside 0..40"));
    }
    if !(0.0..=40.0).contains(&gust) {
        return Err(format!("--wind {s:?}: gust {gust} m/s outside 0..40"));
    }
    // Wind from `from_deg` blows toward from_deg + 180.
    let to = (from_deg + 180.0).to_radians();
    Ok(WindConfig {
        mean_ned_m_s: Vec3::new(speed * to.cos(), speed * to.sin(), 0.0),
        gust_m_s: gust,
    })
}

/// [s] latest `--start-time`: 9999-12-31T23:59:59Z.
const START_TIME_MAX_S: u64 = 253_402_300_799;

/// Parse `--start-time UNIX_SECONDS` (whole seconds since 1970-01-01T00:00:00Z, as
/// ArduPilot SITL's option of the same name) into [µs since the UNIX epoch].
pub fn parse_start_time(s: &str) -> Result<u64, String> {
    let secs: u64 = s.trim().parse().map_err(|e| {
        format!("--start-time {s:?}: expected whole UNIX seconds (e.g. 1700000000): {e}")
    })?;
    if secs > START_TIME_MAX_S {
        return Err(format!(
            "--start-time {s:?}: after 9999-12-31T23:59:59Z ({START_TIME_MAX_S})"
        ));
    }
    Ok(secs * 1_000_000)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn home_parses_and_checks_ranges() {
        let h = parse_home("47.1,8.5,400").unwrap();
        assert_eq!((h.lat_deg, h.lon_deg, h.alt_amsl_m), (47.1, 8.5, 400.0));
        assert!(parse_home("95,8,0").unwrap_err().contains("latitude 95"));
        assert!(parse_home("1,2").unwrap_err().contains("expected 3"));
        assert!(parse_home("1,x,2").is_err());
        assert!(parse_home("nan,1,2").unwrap_err().contains("not a finite"));
    }

    #[test]
    fn start_time_is_whole_unix_seconds() {
        assert_eq!(parse_start_time("1700000000"), Ok(1_700_000_000_000_000));
        assert_eq!(parse_start_time("0"), Ok(0));
        assert_eq!(
            parse_start_time("253402300799"),
            Ok(253_402_300_799_000_000)
        );
        assert!(parse_start_time("253402300800")
            .unwrap_err()
            .contains("after 9999-12-31"));
        for bad in ["-1", "1.5", "", "noon"] {
            let e = parse_start_time(bad).unwrap_err();
            assert!(
                e.starts_with("--start-time") && e.contains("whole UNIX seconds"),
                "{e}"
            );
        }
        // The default is the host clock at process start, the same for every config.
        assert_eq!(
            SimConfig::new(crate::world::Airframe::x650()).utc_start_us,
            host_utc_at_start_us()
        );
    }

    #[test]
    fn wind_from_north_blows_south() {
        let w = parse_wind("5,0").unwrap();
        assert!((w.mean_ned_m_s.x + 5.0).abs() < 1e-12 && w.mean_ned_m_s.y.abs() < 1e-12);
        let w = parse_wind("5,270,2").unwrap(); // from west → toward east
        assert!((w.mean_ned_m_s.y - 5.0).abs() < 1e-9);
        assert_eq!(w.gust_m_s, 2.0);
        assert!(parse_wind("50,0").is_err());
    }
}
