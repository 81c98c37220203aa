//! Control allocation: torque + collective thrust → per-rotor thrust → ESC command.
//!
//! The allocation matrix is derived from the rotor geometry: a rotor at `r` (body FRD)
//! producing thrust `T` along −z gives the moment `r × (0, 0, −T)` = (−r_y·T, r_x·T, 0)
//! (seed 001 (4-20)) and the drag reaction `−spin·(k_q/k_t)·T` about z (seed 002 (18)).
//! The mixer is its Moore-Penrose pseudo-inverse. Desaturation keeps roll/pitch first,
//! then collective thrust, then yaw.

use crate::Vec3;
use nalgebra::Matrix4;

/// One rotor as the mixer needs it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotorLayout {
    /// [m] hub position, body FRD, about the centre of mass.
    pub position_frd_m: Vec3,
    /// +1 = clockwise seen from above, −1 = counter-clockwise.
    pub spin: f64,
    /// [N/(rad/s)²] thrust coefficient k_t (T = k_t ω²).
    pub thrust_coeff: f64,
    /// [N·m/(rad/s)²] drag-torque coefficient k_q (Q = k_q ω²).
    pub torque_coeff: f64,
}

/// Points of the ESC thrust curve (command 0, 1/(N−1), …, 1).
pub const THRUST_CURVE_N: usize = 33;

/// Thrust fraction (of full-command thrust) at each command `i/(N−1)`: the ideal
/// ω ∝ command law, T ∝ command² (seed 002 (15)).
pub fn quadratic_thrust_curve() -> [f64; THRUST_CURVE_N] {
    std::array::from_fn(|i| {
        let u = i as f64 / (THRUST_CURVE_N - 1) as f64;
        u * u
    })
}

/// The allocation and its limits, computed once per airframe.
#[derive(Clone, Debug)]
pub struct Mixer {
    /// Rotor thrust [N] per (τx, τy, τz [N·m], collective thrust [N]).
    mix: Matrix4<f64>,
    /// The same matrix by column (τx, τy, τz, T), each a per-rotor array.
    cols: [[f64; 4]; 4],
    /// [N] per rotor at full ESC command.
    thrust_max_n: [f64; 4],
    /// [1/N] reciprocal of `thrust_max_n` (0 for a dead rotor).
    inv_thrust_max_n: [f64; 4],
    /// [N] the smallest `thrust_max_n`: the room a roll/pitch spread must fit into.
    room_n: f64,
    /// ESC command at thrust fraction `j/(CMD_TABLE_N−1)` (the inverted thrust curve).
    cmd_at_thrust: Box<[f64; CMD_TABLE_N]>,
}

/// Result of one allocation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MixerOutput {
    /// ESC commands 0..1.
    pub motor_cmd: [f64; 4],
    /// [N] rotor thrusts actually allocated.
    pub rotor_thrust_n: [f64; 4],
    /// Roll/pitch torque could not be met in full.
    pub saturated_rp: bool,
    /// Yaw torque could not be met in full.
    pub saturated_yaw: bool,
    /// Collective thrust was moved to fit roll/pitch.
    pub thrust_changed: bool,
}

impl Mixer {
    /// Allocation for `rotors`, each reaching `max_rotor_speed_rad_s` at full command,
    /// with the ideal quadratic thrust curve.
    pub fn new(rotors: &[RotorLayout; 4], max_rotor_speed_rad_s: f64) -> Self {
        Self::with_thrust_curve(rotors, max_rotor_speed_rad_s, &quadratic_thrust_curve())
    }

    /// As [`Mixer::new`] with a measured thrust curve: `curve[i]` = thrust fraction at
    /// command `i/(N−1)` (must rise from 0 to 1; a curve that does not falls back to the
    /// quadratic one).
    pub fn with_thrust_curve(
        rotors: &[RotorLayout; 4],
        max_rotor_speed_rad_s: f64,
        curve: &[f64; THRUST_CURVE_N],
    ) -> Self {
        let mut b = Matrix4::zeros();
        let mut thrust_max_n = [0.0; 4];
        for (i, r) in rotors.iter().enumerate() {
            let ratio = if r.thrust_coeff > 0.0 {
                r.torque_coeff / r.thrust_coeff
            } else {
                0.0
            };
            b[(0, i)] = -r.position_frd_m.y;
            b[(1, i)] = r.position_frd_m.x;
            b[(2, i)] = -r.spin * ratio;
            b[(3, i)] = 1.0;
            thrust_max_n[i] = r.thrust_coeff * max_rotor_speed_rad_s * max_rotor_speed_rad_s;
        }
        let mix = b.pseudo_inverse(1e-12).unwrap_or_else(|_| Matrix4::zeros());
        let mut cols = [[0.0; 4]; 4];
        for (j, col) in cols.iter_mut().enumerate() {
            for (i, c) in col.iter_mut().enumerate() {
                *c = mix[(i, j)];
            }
        }
        let inv_thrust_max_n = thrust_max_n.map(|t| if t > 0.0 { 1.0 / t } else { 0.0 });
        let ok = curve.iter().all(|f| f.is_finite())
            && curve.windows(2).all(|w| w[1] > w[0])
            && curve[0].abs() < 1e-6
            && (curve[THRUST_CURVE_N - 1] - 1.0).abs() < 1e-6;
        let curve = if ok { *curve } else { quadratic_thrust_curve() };
        let cmd_at_thrust = invert_curve(&curve);
        Self {
            mix,
            cols,
            thrust_max_n,
            inv_thrust_max_n,
            room_n: min4(&thrust_max_n),
            cmd_at_thrust,
        }
    }

    /// [N] total thrust at full command.
    pub fn thrust_max_total_n(&self) -> f64 {
        self.thrust_max_n.iter().sum()
    }

    /// The mixing matrix (rotor thrust per torque/thrust component).
    pub fn matrix(&self) -> &Matrix4<f64> {
        &self.mix
    }

    /// Allocate `torque_frd_nm` and `thrust_n` (collective, upward along −z).
    #[inline]
    pub fn mix(&self, torque_frd_nm: &Vec3, thrust_n: f64) -> MixerOutput {
        let m = &self.cols;
        let tmax = &self.thrust_max_n;
        let (tx, ty, tz) = (torque_frd_nm.x, torque_frd_nm.y, torque_frd_nm.z);
        let mut rp = [0.0; 4];
        let mut out = [0.0; 4];
        for i in 0..4 {
            rp[i] = m[0][i] * tx + m[1][i] * ty;
            out[i] = rp[i] + m[3][i] * thrust_n;
        }
        let (mut saturated_rp, mut thrust_changed) = (false, false);
        // 1. roll/pitch: if the spread does not fit, scale it down around the middle.
        let spread = max4(&rp) - min4(&rp);
        let room = self.room_n;
        if spread > room {
            saturated_rp = true;
            let k = room / spread;
            for i in 0..4 {
                out[i] = rp[i] * k + m[3][i] * thrust_n;
            }
        }
        // 2. move collective thrust so that every rotor is within [0, max]. The range
        // checks here and below use `&` (no short circuit): four compares, no branches.
        let inside = (0..4).fold(true, |ok, i| ok & (out[i] >= 0.0) & (out[i] <= tmax[i]));
        let shift = if inside {
            0.0
        } else {
            fit_shift(&out, &m[3], tmax)
        };
        if shift != 0.0 {
            for i in 0..4 {
                out[i] += m[3][i] * shift;
            }
            thrust_changed = true;
        }
        // 3. yaw with what is left: largest k ≤ 1 keeping every rotor within limits.
        let yaw: [f64; 4] = std::array::from_fn(|i| m[2][i] * tz);
        let yaw_fits = (0..4).fold(true, |ok, i| {
            let o = out[i] + yaw[i];
            ok & (o >= 0.0) & (o <= tmax[i])
        });
        let mut motor_cmd = [0.0; 4];
        let mut rotor_thrust_n = [0.0; 4];
        let mut k: f64 = 1.0;
        if yaw_fits {
            // Every rotor is within [0, max] (just checked; NaN fails the check).
            for i in 0..4 {
                let t = out[i] + yaw[i];
                rotor_thrust_n[i] = t;
                motor_cmd[i] = self.command_for(t * self.inv_thrust_max_n[i]);
            }
        } else {
            for i in 0..4 {
                let y = yaw[i];
                if y > 0.0 {
                    k = k.min((tmax[i] - out[i]).max(0.0) / y);
                } else if y < 0.0 {
                    k = k.min(out[i].max(0.0) / -y);
                }
            }
            for i in 0..4 {
                let o = out[i] + yaw[i] * k;
                // Clamp to [0, max] with plain comparisons, the in-range case first; NaN
                // and ±inf give 0.
                let t = if o >= 0.0 && o <= tmax[i] {
                    o
                } else if o > tmax[i] && o < f64::INFINITY {
                    tmax[i]
                } else {
                    0.0
                };
                rotor_thrust_n[i] = t;
                motor_cmd[i] = self.command_for(t * self.inv_thrust_max_n[i]);
            }
        }
        let saturated_yaw = k < 1.0;
        MixerOutput {
            motor_cmd,
            rotor_thrust_n,
            saturated_rp,
            saturated_yaw,
            thrust_changed,
        }
    }
}

impl Mixer {
    /// ESC command 0..1 for a thrust fraction 0..1: linear interpolation in the inverted
    /// thrust curve (no square root per rotor).
    #[inline]
    pub fn command_for(&self, thrust_fraction: f64) -> f64 {
        // Clamp with comparisons; NaN falls to 0 (no `f64::clamp` NaN/assert paths).
        let u = if thrust_fraction > 0.0 {
            thrust_fraction
        } else {
            0.0
        };
        let x = (if u < 1.0 { u } else { 1.0 }) * (CMD_TABLE_N - 1) as f64;
        // x is in 0..=CMD_TABLE_N-1 here: the 32-bit conversion is exact and cheaper than
        // the saturating f64 -> usize one.
        let j = (x as i32 as usize).min(CMD_TABLE_N - 2);
        let f = x - j as f64;
        self.cmd_at_thrust[j] + (self.cmd_at_thrust[j + 1] - self.cmd_at_thrust[j]) * f
    }
}

/// Points of the inverted curve (command at evenly spaced thrust fractions).
const CMD_TABLE_N: usize = 257;

/// Invert a rising thrust curve (thrust fraction at evenly spaced commands) into the
/// commands at evenly spaced thrust fractions, interpolating the curve in √thrust (exact
/// for the ideal quadratic law at the nodes).
fn invert_curve(curve: &[f64; THRUST_CURVE_N]) -> Box<[f64; CMD_TABLE_N]> {
    let n1 = (THRUST_CURVE_N - 1) as f64;
    let m1 = (CMD_TABLE_N - 1) as f64;
    Box::new(std::array::from_fn(|j| {
        let target = (j as f64 / m1).sqrt();
        let i = curve
            .iter()
            .rposition(|f| f.max(0.0).sqrt() <= target)
            .unwrap_or(0)
            .min(THRUST_CURVE_N - 2);
        let (a, b) = (curve[i].max(0.0).sqrt(), curve[i + 1].max(0.0).sqrt());
        let frac = if b > a {
            ((target - a) / (b - a)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (i as f64 + frac) / n1
    }))
}

/// Smallest-magnitude `s` such that `out + thr·s` lies in [0, tmax] where possible.
fn fit_shift(out: &[f64; 4], thr: &[f64; 4], tmax: &[f64; 4]) -> f64 {
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for i in 0..4 {
        if thr[i] > 0.0 {
            lo = lo.max(-out[i] / thr[i]);
            hi = hi.min((tmax[i] - out[i]) / thr[i]);
        }
    }
    if lo > hi {
        // Cannot fit: centre it.
        return 0.5 * (lo + hi);
    }
    if lo > 0.0 {
        lo
    } else if hi < 0.0 {
        hi
    } else {
        0.0
    }
}

/// Larger of two finite numbers (one `maxsd`; `f64::max` adds NaN handling).
#[inline(always)]
fn fmax(a: f64, b: f64) -> f64 {
    if a > b {
        a
    } else {
        b
    }
}

/// Smaller of two finite numbers.
#[inline(always)]
fn fmin(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
    }
}

fn max4(v: &[f64; 4]) -> f64 {
    fmax(fmax(v[0], v[1]), fmax(v[2], v[3]))
}

fn min4(v: &[f64; 4]) -> f64 {
    fmin(fmin(v[0], v[1]), fmin(v[2], v[3]))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// PX4 quad X: 1 front-right CCW, 2 rear-left CCW, 3 front-left CW, 4 rear-right CW.
    pub(crate) fn quad_x() -> [RotorLayout; 4] {
        let a = 0.3;
        let mk = |x: f64, y: f64, spin: f64| RotorLayout {
            position_frd_m: Vec3::new(x, y, 0.0),
            spin,
            thrust_coeff: 1e-5,
            torque_coeff: 1e-7,
        };
        [
            mk(a, a, -1.0),
            mk(-a, -a, -1.0),
            mk(a, -a, 1.0),
            mk(-a, a, 1.0),
        ]
    }

    fn mixer() -> Mixer {
        Mixer::new(&quad_x(), 1000.0) // 10 N per rotor
    }

    #[test]
    fn thrust_curve_inversion() {
        let m = mixer();
        // Quadratic curve: command = √fraction (exact at the nodes, close between them).
        for k in 0..=100 {
            let f = k as f64 / 100.0;
            // Linear between 257 nodes: exact at the nodes, < 0.02 only in the lowest 0.4 %.
            let tol = if f < 0.004 { 0.02 } else { 2e-3 };
            assert!((m.command_for(f) - f.sqrt()).abs() < tol, "{f}");
        }
        // A measured, non-quadratic curve is inverted through its own points.
        let curve: [f64; THRUST_CURVE_N] = std::array::from_fn(|i| {
            let u = i as f64 / (THRUST_CURVE_N - 1) as f64;
            0.3 * u + 0.7 * u * u
        });
        let m = Mixer::with_thrust_curve(&quad_x(), 1000.0, &curve);
        for k in 0..=20 {
            let u = k as f64 / 20.0;
            let f = 0.3 * u + 0.7 * u * u;
            assert!((m.command_for(f) - u).abs() < 0.005, "{u}");
        }
    }

    #[test]
    fn pure_thrust_is_shared_equally() {
        let o = mixer().mix(&Vec3::zeros(), 20.0);
        for t in o.rotor_thrust_n {
            assert!((t - 5.0).abs() < 1e-9);
        }
        assert!((o.motor_cmd[0] - 0.5f64.sqrt()).abs() < 1e-3);
        assert!(!o.saturated_rp && !o.saturated_yaw);
    }

    #[test]
    fn torques_have_the_right_signs() {
        let m = mixer();
        // Positive roll (right side down): left rotors (y < 0: 2, 3) push more.
        let o = m.mix(&Vec3::new(0.5, 0.0, 0.0), 20.0);
        assert!(
            o.rotor_thrust_n[1] > o.rotor_thrust_n[0] && o.rotor_thrust_n[2] > o.rotor_thrust_n[3]
        );
        // Positive pitch (nose up): front rotors (1, 3) push more.
        let o = m.mix(&Vec3::new(0.0, 0.5, 0.0), 20.0);
        assert!(
            o.rotor_thrust_n[0] > o.rotor_thrust_n[1] && o.rotor_thrust_n[2] > o.rotor_thrust_n[3]
        );
        // Positive yaw (clockwise from above): CCW rotors (1, 2) react clockwise.
        let o = m.mix(&Vec3::new(0.0, 0.0, 0.01), 20.0);
        assert!(o.rotor_thrust_n[0] > o.rotor_thrust_n[2]);
        // The allocation reproduces the torque exactly when unsaturated.
        let tau = Vec3::new(0.3, -0.2, 0.005);
        let o = m.mix(&tau, 20.0);
        let r = quad_x();
        let mut back = Vec3::zeros();
        for (ri, t) in r.iter().zip(o.rotor_thrust_n) {
            back += Vec3::new(
                -ri.position_frd_m.y * t,
                ri.position_frd_m.x * t,
                -ri.spin * 0.01 * t,
            );
        }
        assert!((back - tau).norm() < 1e-9, "{back:?}");
    }

    #[test]
    fn desaturation_keeps_roll_and_drops_yaw_first() {
        let m = mixer();
        // Near full thrust a roll demand lowers the collective instead of being clipped.
        let o = m.mix(&Vec3::new(1.0, 0.0, 0.0), 39.0);
        let sum: f64 = o.rotor_thrust_n.iter().sum();
        assert!(sum < 39.0 && o.thrust_changed && !o.saturated_rp);
        let roll: f64 = (0..4)
            .map(|i| -quad_x()[i].position_frd_m.y * o.rotor_thrust_n[i])
            .sum();
        assert!((roll - 1.0).abs() < 1e-9);
        // A huge yaw demand is scaled, roll stays.
        let o = m.mix(&Vec3::new(1.0, 0.0, 10.0), 20.0);
        assert!(o.saturated_yaw);
        let roll: f64 = (0..4)
            .map(|i| -quad_x()[i].position_frd_m.y * o.rotor_thrust_n[i])
            .sum();
        assert!((roll - 1.0).abs() < 1e-9);
        // An impossible roll demand is scaled and flagged; outputs stay in range.
        let o = m.mix(&Vec3::new(100.0, 0.0, 0.0), 20.0);
        assert!(o.saturated_rp);
        assert!(o.motor_cmd.iter().all(|c| (0.0..=1.0).contains(c)));
    }

    #[test]
    fn non_finite_demand_gives_finite_commands() {
        let o = mixer().mix(&Vec3::new(f64::NAN, f64::INFINITY, 0.0), f64::NAN);
        assert!(o
            .motor_cmd
            .iter()
            .all(|c| c.is_finite() && (0.0..=1.0).contains(c)));
    }
}
