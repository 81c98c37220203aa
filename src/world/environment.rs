//! Environment: gravity, air density, wind (mean + seeded gusts).

use super::noise::Gaussian;

use crate::Vec3;

/// [kg/m³] ISA air density at geometric altitude `alt_m` AMSL (troposphere):
/// `ρ = 1.225 (1 − 2.25577e-5 h)^4.2559`.
pub fn air_density_kg_m3(alt_m: f64) -> f64 {
    let x = (1.0 - 2.25577e-5 * alt_m.clamp(-500.0, 11_000.0)).max(0.1);
    1.225 * x.powf(4.2559)
}

/// Wind settings.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WindConfig {
    /// [m/s] mean wind velocity (the air's motion), world NED.
    pub mean_ned_m_s: Vec3,
    /// [m/s] gust strength: standard deviation of each horizontal gust component
    /// (half of it vertically). 0 = steady wind.
    pub gust_m_s: f64,
}

impl WindConfig {
    /// Wind of `speed_m_s` blowing FROM compass direction `from_deg` (0 = from north,
    /// 90 = from east), with gust strength `gust_m_s` (CLI `--wind SPEED,FROM_DEG[,GUST]`).
    pub fn from_speed_direction(speed_m_s: f64, from_deg: f64, gust_m_s: f64) -> WindConfig {
        let a = from_deg.to_radians();
        WindConfig {
            mean_ned_m_s: Vec3::new(-speed_m_s * a.cos(), -speed_m_s * a.sin(), 0.0),
            gust_m_s: gust_m_s.max(0.0),
        }
    }
}

impl std::str::FromStr for WindConfig {
    type Err = String;
    /// Parse the CLI form `SPEED,FROM_DEG[,GUST]` (m/s, compass degrees, m/s).
    fn from_str(s: &str) -> Result<WindConfig, String> {
        let parts: Vec<&str> = s.split(',').map(str::trim).collect();
        if parts.len() < 2 || parts.len() > 3 {
            return Err(format!("wind `{s}`: expected SPEED,FROM_DEG[,GUST]"));
        }
        let num = |x: &str, what: &str| -> Result<f64, String> {
            match x.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(format!("wind `{s}`: {what} `{x}` is not a finite number")),
            }
        };
        let speed = num(parts[0], "SPEED")?;
        let from = num(parts[1], "FROM_DEG")?;
        let gust = if parts.len() == 3 {
            num(parts[2], "GUST")?
        } else {
            0.0
        };
        if speed < 0.0 || gust < 0.0 {
            return Err(format!("wind `{s}`: SPEED and GUST must be >= 0"));
        }
        Ok(WindConfig::from_speed_direction(speed, from, gust))
    }
}

/// [s] correlation time of the gust process (a Dryden-like first-order Gauss-Markov
/// filter; ≈ L/V for a 20 m turbulence scale at 10 m/s).
pub const GUST_TIME_CONSTANT_S: f64 = 2.0;

/// Seeded wind: mean + first-order Gauss-Markov gusts `ġ = −g/τ + σ sqrt(2/τ) n(t)`,
/// discretised exactly: `g ← a g + σ sqrt(1 − a²) N(0,1)`, `a = exp(−dt/τ)`.
#[derive(Clone, Debug)]
pub struct Wind {
    cfg: WindConfig,
    gust_ned_m_s: Vec3,
    rng: Gaussian,
    last_dt: f64,
    a: f64,
    b: f64,
}

impl Wind {
    /// New wind process; `seed` makes the gusts reproducible.
    pub fn new(cfg: WindConfig, seed: u64) -> Wind {
        Wind {
            cfg,
            gust_ned_m_s: Vec3::zeros(),
            rng: Gaussian::new(seed ^ 0x5749_4e44),
            last_dt: -1.0,
            a: 0.0,
            b: 0.0,
        }
    }

    /// Advance the gusts by `dt` [s] and return the wind velocity [m/s], world NED.
    #[inline(always)]
    pub fn step(&mut self, dt: f64) -> Vec3 {
        if self.cfg.gust_m_s > 0.0 {
            if dt != self.last_dt {
                self.last_dt = dt;
                self.a = (-dt / GUST_TIME_CONSTANT_S).exp();
                self.b = self.cfg.gust_m_s * (1.0 - self.a * self.a).sqrt();
            }
            let n: [f64; 3] = [self.rng.sample(), self.rng.sample(), self.rng.sample()];
            let g = &mut self.gust_ned_m_s;
            g.x = self.a * g.x + self.b * n[0];
            g.y = self.a * g.y + self.b * n[1];
            g.z = self.a * g.z + 0.5 * self.b * n[2];
        }
        self.current()
    }

    /// [m/s] wind velocity now, world NED.
    #[inline]
    pub fn current(&self) -> Vec3 {
        self.cfg.mean_ned_m_s + self.gust_ned_m_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn density_sea_level_and_1000m() {
        assert!((air_density_kg_m3(0.0) - 1.225).abs() < 1e-12);
        assert!((air_density_kg_m3(1000.0) - 1.1117).abs() < 1e-3);
    }

    #[test]
    fn parses_cli_wind() {
        let w: WindConfig = "4,0,1.5".parse().unwrap();
        assert!((w.mean_ned_m_s - Vec3::new(-4.0, 0.0, 0.0)).norm() < 1e-12); // from north
        assert_eq!(w.gust_m_s, 1.5);
        assert!("4".parse::<WindConfig>().is_err());
        assert!("-1,0".parse::<WindConfig>().is_err());
        assert!("nan,0".parse::<WindConfig>().is_err());
    }

    #[test]
    fn gusts_are_seeded_and_have_the_stated_spread() {
        let cfg = WindConfig::from_speed_direction(5.0, 90.0, 2.0);
        assert!((cfg.mean_ned_m_s.y + 5.0).abs() < 1e-12); // from the east blows west
        let mut a = Wind::new(cfg, 7);
        let mut b = Wind::new(cfg, 7);
        let mut sum2 = 0.0;
        let n = 200_000;
        for _ in 0..n {
            let wa = a.step(0.01);
            assert_eq!(wa, b.step(0.01));
            sum2 += (wa.x - cfg.mean_ned_m_s.x).powi(2);
        }
        let sd = (sum2 / n as f64).sqrt();
        assert!((sd - 2.0).abs() < 0.3, "gust sd {sd}");
    }
}
