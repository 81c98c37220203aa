//! 6-DOF rigid body: quaternion attitude, world-frame translation, body-frame rotation,
//! integrated with classical RK4 and renormalised.
//!
//! * `ṗ = v` (world NED)
//! * `m v̇ = m g + R(q) (F_rotor + F_drag)` (seed 000 Newton's second law; seed 001 (4-9))
//! * `q̇ = ½ q ∘ (0, Ω)` (seed 000)
//! * `I Ω̇ = M_rotor + M_drag − Ω × (I Ω) − Ω × Σh` (seed 001 (4-14), (4-18) gyroscopic
//!   term, seed 000's angular momentum with rotor terms)
//! * body drag on air-relative velocity `v_a = Rᵀ(v − wind)`: `−γ_t v_a` (seed 000) and
//!   `−½ ρ C A v_a|v_a|` per axis (seed 002 §3.2.1); rotational `−γ_r Ω` (seed 000).

use nalgebra::Quaternion;

use crate::{Mat3, Quat, Vec3, GRAVITY_M_S2};

/// The rigid body's state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyState {
    /// [m] position of the centre of mass, world NED, from the origin (home).
    pub pos_ned_m: Vec3,
    /// [m/s] velocity, world NED.
    pub vel_ned_m_s: Vec3,
    /// Attitude: rotates body FRD vectors into world NED.
    pub att: Quat,
    /// [rad/s] angular velocity of the body relative to the world, body FRD.
    pub rate_frd_rad_s: Vec3,
}

impl Default for BodyState {
    fn default() -> Self {
        BodyState {
            pos_ned_m: Vec3::zeros(),
            vel_ned_m_s: Vec3::zeros(),
            att: Quat::identity(),
            rate_frd_rad_s: Vec3::zeros(),
        }
    }
}

/// Constant parameters of the body (precomputed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyConst {
    /// [kg] mass.
    pub mass_kg: f64,
    /// [1/kg].
    pub inv_mass: f64,
    /// [kg m²] inertia, FRD.
    pub inertia: Mat3,
    /// [1/(kg m²)] inverse inertia.
    pub inv_inertia: Mat3,
    /// [N s/m] linear drag per body axis.
    pub lin_drag: Vec3,
    /// [kg/m] ½ ρ C A per body axis.
    pub quad_drag: Vec3,
    /// [N m s/rad] rotational drag per body axis.
    pub rot_drag: Vec3,
    /// [m/s²] gravity, world NED (0, 0, g).
    pub gravity_ned: Vec3,
    /// True if the inertia tensor is diagonal (fast path).
    pub diagonal: bool,
    /// Diagonal of the inertia [kg m²].
    pub inertia_diag: Vec3,
    /// Reciprocal of the diagonal [1/(kg m²)].
    pub inv_inertia_diag: Vec3,
}

/// Loads held constant over one step (zero-order hold).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BodyLoad {
    /// [N] rotor force, body FRD.
    pub force_frd_n: Vec3,
    /// [N m] rotor moment about the CG, body FRD.
    pub moment_frd_n_m: Vec3,
    /// [kg m²/s] rotor angular momentum relative to the body, FRD.
    pub rotor_momentum_frd: Vec3,
    /// [m/s] wind, world NED.
    pub wind_ned_m_s: Vec3,
}

impl BodyConst {
    /// Build; `rho` [kg/m³] air density for the quadratic drag.
    pub fn new(
        mass_kg: f64,
        inertia: Mat3,
        lin: Vec3,
        cda: Vec3,
        rot: Vec3,
        rho: f64,
    ) -> BodyConst {
        BodyConst {
            mass_kg,
            inv_mass: 1.0 / mass_kg,
            inertia,
            inv_inertia: inertia.try_inverse().unwrap_or_else(Mat3::identity),
            lin_drag: lin,
            quad_drag: cda * (0.5 * rho),
            rot_drag: rot,
            gravity_ned: Vec3::new(0.0, 0.0, GRAVITY_M_S2),
            diagonal: inertia[(0, 1)] == 0.0
                && inertia[(0, 2)] == 0.0
                && inertia[(1, 2)] == 0.0
                && inertia[(1, 0)] == 0.0
                && inertia[(2, 0)] == 0.0
                && inertia[(2, 1)] == 0.0,
            inertia_diag: inertia.diagonal(),
            inv_inertia_diag: inertia.diagonal().map(|x| 1.0 / x),
        }
    }
}

#[derive(Clone, Copy)]
struct S {
    p: Vec3,
    v: Vec3,
    q: Quaternion<f64>,
    w: Vec3,
}

/// Rotation matrix body→world of a (possibly not unit) quaternion, normalised on the fly.
#[inline(always)]
pub fn rot_matrix(q: &Quaternion<f64>) -> Mat3 {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    let s = 2.0 / (w * w + x * x + y * y + z * z);
    let (xx, yy, zz) = (x * x * s, y * y * s, z * z * s);
    let (xy, xz, yz) = (x * y * s, x * z * s, y * z * s);
    let (wx, wy, wz) = (w * x * s, w * y * s, w * z * s);
    Mat3::new(
        1.0 - yy - zz,
        xy - wz,
        xz + wy,
        xy + wz,
        1.0 - xx - zz,
        yz - wx,
        xz - wy,
        yz + wx,
        1.0 - xx - yy,
    )
}

#[inline(always)]
fn deriv(c: &BodyConst, l: &BodyLoad, s: &S) -> S {
    deriv_at(c, l, s, &rot_matrix(&s.q))
}

/// The derivative at `s`, given its rotation matrix `r = rot_matrix(&s.q)`.
#[inline(always)]
fn deriv_at(c: &BodyConst, l: &BodyLoad, s: &S, r: &Mat3) -> S {
    let v_air = r.tr_mul(&(s.v - l.wind_ned_m_s));
    let drag = -c.lin_drag.component_mul(&v_air)
        - c.quad_drag
            .component_mul(&v_air.component_mul(&v_air.abs()));
    let acc = c.gravity_ned + r * (l.force_frd_n + drag) * c.inv_mass;
    // seed 000: q' = 1/2 q o (0, Omega), written out
    let (qw, qx, qy, qz) = (s.q.w, s.q.i, s.q.j, s.q.k);
    let (p, q, rr) = (0.5 * s.w.x, 0.5 * s.w.y, 0.5 * s.w.z);
    let qd = Quaternion::new(
        -qx * p - qy * q - qz * rr,
        qw * p + qy * rr - qz * q,
        qw * q + qz * p - qx * rr,
        qw * rr + qx * q - qy * p,
    );
    // seed 001 (4-14) with the rotor momentum (4-18): I W' = M - W x (I W + h)
    let wd = if c.diagonal {
        let iw = c.inertia_diag.component_mul(&s.w) + l.rotor_momentum_frd;
        let m = l.moment_frd_n_m - c.rot_drag.component_mul(&s.w) - s.w.cross(&iw);
        m.component_mul(&c.inv_inertia_diag)
    } else {
        let iw = c.inertia * s.w + l.rotor_momentum_frd;
        let m = l.moment_frd_n_m - c.rot_drag.component_mul(&s.w) - s.w.cross(&iw);
        c.inv_inertia * m
    };
    S {
        p: s.v,
        v: acc,
        q: qd,
        w: wd,
    }
}

#[inline(always)]
fn add(s: &S, k: &S, h: f64) -> S {
    S {
        p: s.p + k.p * h,
        v: s.v + k.v * h,
        q: s.q + k.q * h,
        w: s.w + k.w * h,
    }
}

/// Air-relative velocity [m/s] in body FRD for a state and a wind.
#[inline(always)]
pub fn air_velocity_frd(b: &BodyState, wind_ned: &Vec3) -> Vec3 {
    rot_matrix(b.att.quaternion()).tr_mul(&(b.vel_ned_m_s - wind_ned))
}

/// One classical RK4 step of `dt` [s]; the quaternion is renormalised at the end.
#[inline(always)]
pub fn rk4_step(c: &BodyConst, l: &BodyLoad, b: &BodyState, dt: f64) -> BodyState {
    rk4_step_at(c, l, b, &rot_matrix(b.att.quaternion()), dt)
}

/// [`rk4_step`] given the start attitude's rotation matrix `r0 = rot_matrix(q0)` (the
/// caller has it already for the rotor inflow; bit-identical to `rk4_step`).
#[inline(always)]
pub fn rk4_step_at(c: &BodyConst, l: &BodyLoad, b: &BodyState, r0: &Mat3, dt: f64) -> BodyState {
    let s0 = S {
        p: b.pos_ned_m,
        v: b.vel_ned_m_s,
        q: *b.att.quaternion(),
        w: b.rate_frd_rad_s,
    };
    let k1 = deriv_at(c, l, &s0, r0);
    let k2 = deriv(c, l, &add(&s0, &k1, 0.5 * dt));
    let k3 = deriv(c, l, &add(&s0, &k2, 0.5 * dt));
    let k4 = deriv(c, l, &add(&s0, &k3, dt));
    let h6 = dt / 6.0;
    let q = s0.q + (k1.q + (k2.q + k3.q) * 2.0 + k4.q) * h6;
    BodyState {
        pos_ned_m: s0.p + (k1.p + (k2.p + k3.p) * 2.0 + k4.p) * h6,
        vel_ned_m_s: s0.v + (k1.v + (k2.v + k3.v) * 2.0 + k4.v) * h6,
        att: Quat::new_unchecked(q * (1.0 / q.norm())),
        rate_frd_rad_s: s0.w + (k1.w + (k2.w + k3.w) * 2.0 + k4.w) * h6,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rot_matrix_matches_nalgebra() {
        let q = Quat::from_euler_angles(0.3, -0.2, 1.1);
        let m = rot_matrix(q.quaternion());
        assert!((m - q.to_rotation_matrix().into_inner()).amax() < 1e-15);
        let q2 = *q.quaternion() * 1.7; // not unit
        assert!((rot_matrix(&q2) - m).amax() < 1e-15);
    }
}
