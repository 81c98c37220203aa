//! WGS84 geodetic ↔ local NED about a home point: the one place for geodesy.
//!
//! The conversion is exact on the WGS84 ellipsoid (no spherical or flat-earth
//! approximation): geodetic → Earth-centred Earth-fixed (ECEF) in closed form, then a
//! rotation into the tangent frame at home (north, east, down along the ellipsoid normal).
//! The way back uses Heikkinen's closed-form ECEF → geodetic solution (Heikkinen 1982, as
//! given by Zhu 1994), exact to well below a micrometre for any altitude an aircraft flies.
//! The ellipsoid's semi-major axis and flattening come from `geographiclib-rs`
//! (`Geodesic::wgs84()`); the tests check the result against geographiclib's geodesic
//! distance and azimuth. (`geographiclib-rs` 0.2 ports only the geodesic routines, not
//! GeographicLib's `LocalCartesian`, so the two short formulas are written out here.)
//!
//! Altitudes: `alt_amsl_m` is used as the height above the WGS84 ellipsoid (no geoid
//! model is applied; the geoid offset is a constant over a flight area and cancels in the
//! local frame). Altitude relative to home is `alt_amsl_m - home.alt_amsl_m`.
//!
//! Cost: [`LocalFrame::to_ned`] is ~4 trig calls and a 3x3 product; [`LocalFrame::to_geo`]
//! one cube root, a few square roots, two `atan2`. Both are allocation-free; 50 Hz × 1000
//! vehicles is ~10⁵ calls per second, a few milliseconds of CPU.

pub use crate::autopilot::command::GeoPoint;
use crate::{Mat3, Vec3};
use geographiclib_rs::Geodesic;

/// The WGS84 ellipsoid constants used by every conversion.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Ellipsoid {
    /// [m] semi-major axis.
    a: f64,
    /// [m] semi-minor axis.
    b: f64,
    /// First eccentricity squared.
    e2: f64,
    /// Second eccentricity squared.
    ep2: f64,
}

impl Ellipsoid {
    fn wgs84() -> Self {
        let g = Geodesic::wgs84();
        let a = g.equatorial_radius();
        let f = g.flattening();
        let b = a * (1.0 - f);
        Self {
            a,
            b,
            e2: f * (2.0 - f),
            ep2: (a * a - b * b) / (b * b),
        }
    }

    /// Geodetic [deg, deg, m] → ECEF [m].
    fn ecef_of(&self, p: &GeoPoint) -> Vec3 {
        let (slat, clat) = p.lat_deg.to_radians().sin_cos();
        let (slon, clon) = p.lon_deg.to_radians().sin_cos();
        // Prime-vertical radius of curvature.
        let n = self.a / (1.0 - self.e2 * slat * slat).sqrt();
        let h = p.alt_amsl_m;
        Vec3::new(
            (n + h) * clat * clon,
            (n + h) * clat * slon,
            (n * (1.0 - self.e2) + h) * slat,
        )
    }

    /// ECEF [m] → geodetic [deg, deg, m] (Heikkinen's closed form).
    fn geodetic_of(&self, x: &Vec3) -> GeoPoint {
        let (a, b, e2) = (self.a, self.b, self.e2);
        let p2 = x.x * x.x + x.y * x.y;
        let p = p2.sqrt();
        let z = x.z;
        let lon_deg = x.y.atan2(x.x).to_degrees();
        if p < 1e-9 {
            // On the polar axis: latitude ±90, height above the pole.
            let lat_deg = if z >= 0.0 { 90.0 } else { -90.0 };
            return GeoPoint {
                lat_deg,
                lon_deg: 0.0,
                alt_amsl_m: z.abs() - b,
            };
        }
        let f54 = 54.0 * b * b * z * z;
        let g = p2 + (1.0 - e2) * z * z - e2 * (a * a - b * b);
        let c = e2 * e2 * f54 * p2 / (g * g * g);
        let s = (1.0 + c + (c * c + 2.0 * c).sqrt()).cbrt();
        let k = s + 1.0 + 1.0 / s;
        let pp = f54 / (3.0 * k * k * g * g);
        let q = (1.0 + 2.0 * e2 * e2 * pp).sqrt();
        let r0 = -pp * e2 * p / (1.0 + q)
            + (0.5 * a * a * (1.0 + 1.0 / q)
                - pp * (1.0 - e2) * z * z / (q * (1.0 + q))
                - 0.5 * pp * p2)
                .max(0.0)
                .sqrt();
        let t = p - e2 * r0;
        let u = (t * t + z * z).sqrt();
        let v = (t * t + (1.0 - e2) * z * z).sqrt();
        let z0 = b * b * z / (a * v);
        let alt_amsl_m = u * (1.0 - b * b / (a * v));
        let lat_deg = (z + self.ep2 * z0).atan2(p).to_degrees();
        GeoPoint {
            lat_deg,
            lon_deg,
            alt_amsl_m,
        }
    }
}

/// A local tangent frame (world NED) about a home point. Origin = home (including its
/// altitude); x north, y east, z down along the ellipsoid normal at home.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalFrame {
    home: GeoPoint,
    ell: Ellipsoid,
    /// [m] home in ECEF.
    origin_ecef_m: Vec3,
    /// Rotation ECEF → NED at home (rows: north, east, down unit vectors in ECEF).
    r_ned_ecef: Mat3,
}

impl LocalFrame {
    /// The frame about `home` (latitude, longitude [deg], altitude [m AMSL]).
    pub fn new(home: GeoPoint) -> Self {
        let ell = Ellipsoid::wgs84();
        let (slat, clat) = home.lat_deg.to_radians().sin_cos();
        let (slon, clon) = home.lon_deg.to_radians().sin_cos();
        #[rustfmt::skip]
        let r_ned_ecef = Mat3::new(
            -slat * clon, -slat * slon,  clat,
            -slon,         clon,         0.0,
            -clat * clon, -clat * slon, -slat,
        );
        Self {
            home,
            ell,
            origin_ecef_m: ell.ecef_of(&home),
            r_ned_ecef,
        }
    }

    /// The home point (origin of the frame).
    pub fn home(&self) -> GeoPoint {
        self.home
    }

    /// [m] position of `p` in local NED about home.
    pub fn to_ned(&self, p: &GeoPoint) -> Vec3 {
        self.r_ned_ecef * (self.ell.ecef_of(p) - self.origin_ecef_m)
    }

    /// The geodetic point at local NED position `ned` [m].
    pub fn to_geo(&self, ned: &Vec3) -> GeoPoint {
        let ecef = self.origin_ecef_m + self.r_ned_ecef.transpose() * ned;
        self.ell.geodetic_of(&ecef)
    }

    /// [m] local NED of a point given by latitude, longitude [deg] and altitude above
    /// home [m] (MAVLink's GLOBAL_RELATIVE_ALT frame).
    pub fn rel_to_ned(&self, lat_deg: f64, lon_deg: f64, alt_rel_m: f64) -> Vec3 {
        self.to_ned(&GeoPoint {
            lat_deg,
            lon_deg,
            alt_amsl_m: alt_rel_m + self.home.alt_amsl_m,
        })
    }

    /// [m] altitude of `p` above home.
    pub fn alt_rel_m(&self, p: &GeoPoint) -> f64 {
        p.alt_amsl_m - self.home.alt_amsl_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geographiclib_rs::{DirectGeodesic, InverseGeodesic};

    fn home() -> GeoPoint {
        GeoPoint {
            lat_deg: 44.289133,
            lon_deg: 20.440053,
            alt_amsl_m: 295.7,
        }
    }

    #[test]
    fn home_is_origin_and_axes_point_right() {
        let f = LocalFrame::new(home());
        assert!(f.to_ned(&home()).norm() < 1e-9);
        let north = GeoPoint {
            lat_deg: home().lat_deg + 0.001,
            ..home()
        };
        let east = GeoPoint {
            lon_deg: home().lon_deg + 0.001,
            ..home()
        };
        let up = GeoPoint {
            alt_amsl_m: home().alt_amsl_m + 10.0,
            ..home()
        };
        let n = f.to_ned(&north);
        let e = f.to_ned(&east);
        let u = f.to_ned(&up);
        // 0.001° of latitude ≈ 111.13 m; of longitude ≈ N·cos(lat)·0.001° = 79.82 m at 44.29°.
        assert!((n.x - 111.13).abs() < 0.05 && n.y.abs() < 1e-6, "{n}");
        assert!((e.y - 79.82).abs() < 0.01 && e.x.abs() < 0.01, "{e}");
        assert!((u.z + 10.0).abs() < 1e-9 && u.xy().norm() < 1e-9, "{u}");
    }

    #[test]
    fn round_trip_is_sub_micrometre() {
        for h in [
            home(),
            GeoPoint {
                lat_deg: -33.9,
                lon_deg: 151.2,
                alt_amsl_m: 40.0,
            },
        ] {
            let f = LocalFrame::new(h);
            let mut worst: f64 = 0.0;
            for i in 0..200 {
                let k = i as f64;
                let ned = Vec3::new(
                    (k * 0.37).sin() * 10_000.0,
                    (k * 0.73).cos() * 10_000.0,
                    -(k * 1.1).sin().abs() * 500.0,
                );
                let back = f.to_ned(&f.to_geo(&ned));
                worst = worst.max((back - ned).norm());
            }
            eprintln!("geo: worst round trip {worst:e} m");
            assert!(worst < 1e-6, "round trip error {worst} m");
        }
    }

    /// Against geographiclib's geodesic: a point at geodesic distance s and azimuth α on the
    /// ellipsoid (same height as home) lies in the tangent frame at azimuth α and at chord
    /// length 2R·sin(s/2R), R the normal-section radius of curvature in direction α
    /// (Euler: 1/R = cos²α/M + sin²α/N). Checked to < 1 mm out to 10 km.
    #[test]
    fn matches_geodesic_distance_and_azimuth_to_1mm_over_10km() {
        let g = Geodesic::wgs84();
        let h = GeoPoint {
            alt_amsl_m: 0.0,
            ..home()
        };
        let f = LocalFrame::new(h);
        let ell = Ellipsoid::wgs84();
        let slat = h.lat_deg.to_radians().sin();
        let w = 1.0 - ell.e2 * slat * slat;
        let n_rad = ell.a / w.sqrt();
        let m_rad = ell.a * (1.0 - ell.e2) / (w * w.sqrt());
        let mut worst_len: f64 = 0.0;
        let mut worst_side: f64 = 0.0;
        for az_deg in (0..360).step_by(15) {
            let az = az_deg as f64;
            for s in [100.0, 1_000.0, 5_000.0, 10_000.0] {
                let (lat, lon) = g.direct(h.lat_deg, h.lon_deg, az, s);
                let ned = f.to_ned(&GeoPoint {
                    lat_deg: lat,
                    lon_deg: lon,
                    alt_amsl_m: 0.0,
                });
                let a = az.to_radians();
                let r = 1.0 / (a.cos().powi(2) / m_rad + a.sin().powi(2) / n_rad);
                let chord = 2.0 * r * (s / (2.0 * r)).sin();
                worst_len = worst_len.max((ned.norm() - chord).abs());
                // Horizontal offset perpendicular to the azimuth: the along-track direction.
                let side = -ned.x * a.sin() + ned.y * a.cos();
                worst_side = worst_side.max(side.abs());
                // And back: the geodesic from home to to_geo(ned) has length s.
                let p = f.to_geo(&ned);
                let s_back: f64 = g.inverse(h.lat_deg, h.lon_deg, p.lat_deg, p.lon_deg);
                assert!((s_back - s).abs() < 1e-3, "s {s} back {s_back}");
                assert!(p.alt_amsl_m.abs() < 1e-6, "alt {}", p.alt_amsl_m);
            }
        }
        eprintln!("geo: worst chord error {worst_len:e} m, cross-azimuth {worst_side:e} m");
        assert!(worst_len < 1e-3, "chord error {worst_len} m");
        assert!(worst_side < 1e-3, "cross-azimuth error {worst_side} m");
    }

    #[test]
    fn poles_and_antimeridian_do_not_break() {
        let f = LocalFrame::new(GeoPoint {
            lat_deg: 89.9999,
            lon_deg: 179.9999,
            alt_amsl_m: 10.0,
        });
        let ned = Vec3::new(30.0, 40.0, -5.0);
        let back = f.to_ned(&f.to_geo(&ned));
        assert!((back - ned).norm() < 1e-6);
        let pole = Ellipsoid::wgs84().geodetic_of(&Vec3::new(0.0, 0.0, 6_356_852.314_2));
        assert!((pole.lat_deg - 90.0).abs() < 1e-12 && (pole.alt_amsl_m - 100.0).abs() < 1e-3);
    }
}
