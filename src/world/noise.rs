//! Seeded white Gaussian noise for the sensors and the gusts: xoshiro256++ (the `rand`
//! crate's portable generator) feeding the Marsaglia–Tsang ziggurat (128 layers, 32-bit
//! resolution; G. Marsaglia, W. W. Tsang, "The Ziggurat Method for Generating Random
//! Variables", J. Stat. Softw. 5(8), 2000).
//!
//! Why not `rand_distr::StandardNormal`: its sampler is out of line (≈ 55 instructions a
//! sample with the call); this one inlines into the sensor step (≈ 20 instructions, one
//! 64-bit draw per sample in 98.8 % of the cases). The layer index and the sample value
//! come from disjoint bits of the draw (the index from bits 0..7, the value from bits
//! 32..64), avoiding the correlation of the original 32-bit version. The tables are built
//! once per process.

use std::sync::OnceLock;

use rand::rngs::Xoshiro256PlusPlus;
use rand::{Rng, SeedableRng};

/// Layers of the ziggurat.
const LAYERS: usize = 128;
/// Right edge of the base layer (Marsaglia–Tsang, 128 layers).
const R: f64 = 3.442_619_855_899;
/// Area of each layer (Marsaglia–Tsang, 128 layers).
const V: f64 = 9.912_563_035_262_17e-3;

/// The ziggurat tables: `k` acceptance thresholds on |hz|, `w` scale of hz to x, `f` the
/// density exp(−x²/2) at each layer edge.
struct Tables {
    k: [u32; LAYERS],
    w: [f64; LAYERS],
    f: [f64; LAYERS],
}

fn build_tables() -> Tables {
    let m1 = 2_147_483_648.0_f64; // 2^31
    let mut t = Tables {
        k: [0; LAYERS],
        w: [0.0; LAYERS],
        f: [0.0; LAYERS],
    };
    let mut dn = R;
    let mut tn = dn;
    let q = V / (-0.5 * dn * dn).exp();
    t.k[0] = ((dn / q) * m1) as u32;
    t.k[1] = 0;
    t.w[0] = q / m1;
    t.w[LAYERS - 1] = dn / m1;
    t.f[0] = 1.0;
    t.f[LAYERS - 1] = (-0.5 * dn * dn).exp();
    for i in (1..LAYERS - 1).rev() {
        dn = (-2.0 * (V / dn + (-0.5 * dn * dn).exp()).ln()).sqrt();
        t.k[i + 1] = ((dn / tn) * m1) as u32;
        tn = dn;
        t.f[i] = (-0.5 * dn * dn).exp();
        t.w[i] = dn / m1;
    }
    t
}

impl std::fmt::Debug for Tables {
    /// The 384 numbers are the same in every generator: not printed.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("ZigguratTables")
    }
}

fn tables() -> &'static Tables {
    static T: OnceLock<Tables> = OnceLock::new();
    T.get_or_init(build_tables)
}

/// A seeded source of N(0, 1) samples.
#[derive(Clone, Debug)]
pub struct Gaussian {
    rng: Xoshiro256PlusPlus,
    /// The process's tables, looked up once here rather than at every sample.
    t: &'static Tables,
}

impl Gaussian {
    /// A generator seeded from `seed` (SplitMix64 expansion, as `rand` does).
    pub fn new(seed: u64) -> Self {
        Self {
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            t: tables(),
        }
    }

    /// One standard-normal sample.
    #[inline(always)]
    pub fn sample(&mut self) -> f64 {
        let t = self.t;
        let bits = self.rng.next_u64();
        let iz = (bits & (LAYERS as u64 - 1)) as usize;
        let hz = (bits >> 32) as u32 as i32;
        if hz.unsigned_abs() < t.k[iz] {
            return f64::from(hz) * t.w[iz];
        }
        self.slow(t, hz, iz)
    }

    /// Uniform in (0, 1) (never 0, so its logarithm is finite).
    #[inline]
    fn open01(&mut self) -> f64 {
        ((self.rng.next_u64() >> 11) as f64 + 0.5) * (1.0 / 9_007_199_254_740_992.0)
    }

    /// The rejection part of the ziggurat: the tail beyond R and the wedges.
    #[cold]
    #[inline(never)]
    fn slow(&mut self, t: &Tables, mut hz: i32, mut iz: usize) -> f64 {
        loop {
            let x = f64::from(hz) * t.w[iz];
            if iz == 0 {
                // Marsaglia's tail method beyond R.
                loop {
                    let xt = -self.open01().ln() / R;
                    let y = -self.open01().ln();
                    if y + y >= xt * xt {
                        return if hz > 0 { R + xt } else { -R - xt };
                    }
                }
            }
            let u = self.open01();
            if t.f[iz] + u * (t.f[iz - 1] - t.f[iz]) < (-0.5 * x * x).exp() {
                return x;
            }
            let bits = self.rng.next_u64();
            iz = (bits & (LAYERS as u64 - 1)) as usize;
            hz = (bits >> 32) as u32 as i32;
            if hz.unsigned_abs() < t.k[iz] {
                return f64::from(hz) * t.w[iz];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moments_and_tails_are_standard_normal() {
        let mut g = Gaussian::new(42);
        let n = 2_000_000;
        let (mut s1, mut s2, mut s4) = (0.0, 0.0, 0.0);
        let (mut beyond1, mut beyond2, mut beyond3, mut beyond_r) = (0u32, 0u32, 0u32, 0u32);
        let mut neg = 0u32;
        for _ in 0..n {
            let x = g.sample();
            assert!(x.is_finite());
            s1 += x;
            s2 += x * x;
            s4 += x * x * x * x;
            let a = x.abs();
            beyond1 += (a > 1.0) as u32;
            beyond2 += (a > 2.0) as u32;
            beyond3 += (a > 3.0) as u32;
            beyond_r += (a > R) as u32;
            neg += (x < 0.0) as u32;
        }
        let nf = n as f64;
        let frac = |c: u32| c as f64 / nf;
        // mean 0 (σ/√n = 7e-4), variance 1, kurtosis 3
        assert!((s1 / nf).abs() < 4e-3, "mean {}", s1 / nf);
        assert!((s2 / nf - 1.0).abs() < 5e-3, "var {}", s2 / nf);
        assert!((s4 / nf - 3.0).abs() < 0.03, "4th moment {}", s4 / nf);
        // two-sided tail probabilities of N(0,1)
        assert!(
            (frac(beyond1) - 0.317_311).abs() < 2e-3,
            "{}",
            frac(beyond1)
        );
        assert!(
            (frac(beyond2) - 0.045_500).abs() < 8e-4,
            "{}",
            frac(beyond2)
        );
        assert!(
            (frac(beyond3) - 0.002_700).abs() < 2e-4,
            "{}",
            frac(beyond3)
        );
        assert!(
            (frac(beyond_r) - 0.000_576).abs() < 1e-4,
            "{}",
            frac(beyond_r)
        );
        assert!((frac(neg) - 0.5).abs() < 2e-3);
    }

    #[test]
    fn same_seed_same_sequence() {
        let mut a = Gaussian::new(7);
        let mut b = Gaussian::new(7);
        let mut c = Gaussian::new(8);
        let va: Vec<f64> = (0..1000).map(|_| a.sample()).collect();
        let vb: Vec<f64> = (0..1000).map(|_| b.sample()).collect();
        let vc: Vec<f64> = (0..1000).map(|_| c.sample()).collect();
        assert_eq!(va, vb);
        assert_ne!(va, vc);
    }
}
