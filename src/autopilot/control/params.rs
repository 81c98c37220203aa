//! The controller's parameters (PX4 names) and the gain set read from them.
//!
//! Gains are in physical units, not PX4's normalised ones: the rate loop outputs an
//! angular acceleration [rad/s²] that is multiplied by the airframe inertia, and the
//! velocity loop outputs an acceleration [m/s²] multiplied by the mass. The defaults are
//! tuned for the `x650` and derived in `docs/control.md`.

use crate::autopilot::params::{ParamDef, ParamKind, ParamStore};

const fn f(
    name: &'static str,
    default: f64,
    min: f64,
    max: f64,
    unit: &'static str,
    description: &'static str,
) -> ParamDef {
    ParamDef {
        name,
        kind: ParamKind::Float,
        default,
        min,
        max,
        unit,
        description,
    }
}

/// Every controller parameter, in MAVLink index order.
#[rustfmt::skip]
pub const PARAMS: &[ParamDef] = &[
    f("MC_ROLLRATE_P", 24.0, 0.0, 200.0, "1/s", "Roll rate P gain: angular acceleration per rate error"),
    f("MC_ROLLRATE_I", 20.0, 0.0, 500.0, "1/s^2", "Roll rate I gain"),
    f("MC_ROLLRATE_D", 0.25, 0.0, 5.0, "s", "Roll rate D gain on the measured rate"),
    f("MC_ROLLRATE_FF", 0.0, 0.0, 50.0, "1/s", "Roll rate feed-forward"),
    f("MC_PITCHRATE_P", 24.0, 0.0, 200.0, "1/s", "Pitch rate P gain: angular acceleration per rate error"),
    f("MC_PITCHRATE_I", 20.0, 0.0, 500.0, "1/s^2", "Pitch rate I gain"),
    f("MC_PITCHRATE_D", 0.25, 0.0, 5.0, "s", "Pitch rate D gain on the measured rate"),
    f("MC_PITCHRATE_FF", 0.0, 0.0, 50.0, "1/s", "Pitch rate feed-forward"),
    f("MC_YAWRATE_P", 8.0, 0.0, 200.0, "1/s", "Yaw rate P gain: angular acceleration per rate error"),
    f("MC_YAWRATE_I", 4.0, 0.0, 500.0, "1/s^2", "Yaw rate I gain"),
    f("MC_YAWRATE_D", 0.0, 0.0, 5.0, "s", "Yaw rate D gain on the measured rate"),
    f("MC_YAWRATE_FF", 0.0, 0.0, 50.0, "1/s", "Yaw rate feed-forward"),
    f("MC_RR_INT_LIM", 5.0, 0.0, 100.0, "rad/s^2", "Roll/pitch rate integrator limit (angular acceleration)"),
    f("MC_YR_INT_LIM", 2.0, 0.0, 100.0, "rad/s^2", "Yaw rate integrator limit (angular acceleration)"),
    f("MC_DTERM_CUTOFF", 40.0, 1.0, 500.0, "Hz", "Low-pass cut-off of the rate derivative"),
    f("MC_ROLLRATE_MAX", 220.0, 0.0, 1800.0, "deg/s", "Maximum roll rate setpoint"),
    f("MC_PITCHRATE_MAX", 220.0, 0.0, 1800.0, "deg/s", "Maximum pitch rate setpoint"),
    f("MC_YAWRATE_MAX", 200.0, 0.0, 1800.0, "deg/s", "Maximum yaw rate setpoint"),
    f("MC_ROLL_P", 9.0, 0.0, 50.0, "1/s", "Roll attitude P gain: rate per angle error"),
    f("MC_PITCH_P", 9.0, 0.0, 50.0, "1/s", "Pitch attitude P gain: rate per angle error"),
    f("MC_YAW_P", 3.0, 0.0, 50.0, "1/s", "Yaw attitude P gain: rate per angle error"),
    f("MC_YAW_WEIGHT", 0.4, 0.0, 1.0, "", "Yaw weight in the attitude error (roll/pitch first)"),
    f("MPC_XY_P", 1.0, 0.0, 10.0, "1/s", "Horizontal position P gain: velocity per position error"),
    f("MPC_Z_P", 4.0, 0.0, 10.0, "1/s", "Vertical position P gain: velocity per position error"),
    f("MPC_XY_VEL_P_ACC", 2.8, 0.0, 20.0, "1/s", "Horizontal velocity P gain: acceleration per velocity error"),
    f("MPC_XY_VEL_I_ACC", 0.6, 0.0, 20.0, "1/s^2", "Horizontal velocity I gain"),
    f("MPC_XY_VEL_D_ACC", 0.15, 0.0, 5.0, "", "Horizontal velocity D gain on the measured acceleration"),
    f("MPC_Z_VEL_P_ACC", 10.0, 0.0, 30.0, "1/s", "Vertical velocity P gain: acceleration per velocity error"),
    f("MPC_Z_VEL_I_ACC", 4.0, 0.0, 30.0, "1/s^2", "Vertical velocity I gain"),
    f("MPC_Z_VEL_D_ACC", 0.0, 0.0, 5.0, "", "Vertical velocity D gain on the measured acceleration"),
    f("MPC_Z_ACC_P", 2.0, 0.0, 5.0, "", "Vertical acceleration P gain: lift correction per acceleration error (0 = loop off)"),
    f("MPC_Z_ACC_I", 20.0, 0.0, 100.0, "1/s", "Vertical acceleration I gain"),
    f("MPC_Z_ACC_LIM", 8.0, 0.0, 20.0, "m/s^2", "Largest lift correction of the vertical acceleration loop"),
    f("MPC_XY_INT_LIM", 3.0, 0.0, 20.0, "m/s^2", "Horizontal velocity integrator limit"),
    f("MPC_Z_INT_LIM", 4.0, 0.0, 20.0, "m/s^2", "Vertical velocity integrator limit"),
    f("MPC_XY_VEL_MAX", 12.0, 0.0, 30.0, "m/s", "Maximum horizontal velocity"),
    f("MPC_XY_CRUISE", 10.0, 0.0, 30.0, "m/s", "Default horizontal cruise speed of a mission leg"),
    f("MPC_VEL_MANUAL", 10.0, 0.0, 30.0, "m/s", "Maximum horizontal velocity from the sticks (position mode)"),
    f("MPC_Z_VEL_MAX_UP", 3.0, 0.1, 10.0, "m/s", "Maximum climb rate"),
    f("MPC_Z_VEL_MAX_DN", 1.5, 0.1, 10.0, "m/s", "Maximum descent rate"),
    f("MPC_ACC_HOR", 3.0, 0.5, 15.0, "m/s^2", "Horizontal acceleration of the along-track speed profile"),
    f("MPC_ACC_HOR_MAX", 5.0, 0.5, 15.0, "m/s^2", "Horizontal acceleration limit of the position loop"),
    f("MPC_TILTMAX_AIR", 45.0, 10.0, 70.0, "deg", "Maximum tilt of the thrust vector in flight"),
    f("MPC_MAN_TILT_MAX", 35.0, 0.0, 70.0, "deg", "Maximum tilt from the sticks (stabilized mode)"),
    f("MPC_MAN_Y_MAX", 150.0, 0.0, 400.0, "deg/s", "Maximum yaw rate from the yaw stick"),
    f("MPC_THR_HOVER", 0.0, 0.0, 0.8, "", "Hover collective thrust, fraction of maximum; 0 = derive from airframe mass"),
    f("MPC_THR_MIN", 0.08, 0.0, 0.5, "", "Minimum collective thrust in flight, fraction of maximum"),
    f("MPC_THR_MAX", 1.0, 0.5, 1.0, "", "Maximum collective thrust, fraction of maximum"),
    f("MPC_TKO_SPEED", 1.5, 0.1, 5.0, "m/s", "Take-off climb rate"),
    f("MPC_LAND_SPEED", 0.7, 0.1, 1.0, "m/s", "Landing descent rate (upper bound, ≤ 1 m/s)"),
    f("MPC_LAND_CRWL", 0.3, 0.05, 1.0, "m/s", "Descent rate in the last MPC_LAND_ALT2 metres"),
    f("MPC_LAND_ALT2", 2.0, 0.0, 20.0, "m", "Height above home below which landing slows to MPC_LAND_CRWL"),
    f("MPC_YAWRAUTO_MAX", 45.0, 1.0, 360.0, "deg/s", "Maximum yaw rate in automatic modes"),
    f("MC_ATT_RATE_HZ", 250.0, 50.0, 1000.0, "Hz", "Attitude loop rate (simulated time)"),
    f("MPC_RATE_HZ", 100.0, 20.0, 1000.0, "Hz", "Position/velocity loop rate (simulated time)"),
];

/// Every gain and limit the stages use, read once from a [`ParamStore`] (SI: rad, not deg).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gains {
    /// [1/s] rate P per axis (roll, pitch, yaw).
    pub rate_p: [f64; 3],
    /// [1/s²] rate I per axis.
    pub rate_i: [f64; 3],
    /// [s] rate D per axis (on the measurement).
    pub rate_d: [f64; 3],
    /// [1/s] rate feed-forward per axis.
    pub rate_ff: [f64; 3],
    /// [rad/s²] integrator limit per axis.
    pub rate_int_lim: [f64; 3],
    /// [Hz] derivative low-pass cut-off.
    pub dterm_cutoff_hz: f64,
    /// [rad/s] rate setpoint limit per axis.
    pub rate_max_rad_s: [f64; 3],
    /// [1/s] attitude P per axis.
    pub att_p: [f64; 3],
    /// Yaw weight 0..1 in the attitude error.
    pub yaw_weight: f64,
    /// [1/s] position P (xy, z).
    pub pos_p: [f64; 2],
    /// [1/s] velocity P (xy, z).
    pub vel_p: [f64; 2],
    /// [1/s²] velocity I (xy, z).
    pub vel_i: [f64; 2],
    /// Velocity D (xy, z) on the measured acceleration [s·(m/s²)/(m/s²)], dimensionless.
    pub vel_d: [f64; 2],
    /// Vertical acceleration loop P gain (dimensionless) and I gain [1/s].
    pub acc_z_pi: [f64; 2],
    /// [m/s²] largest correction of the vertical acceleration loop.
    pub acc_z_lim_m_s2: f64,
    /// [m/s²] velocity integrator limit (xy, z).
    pub vel_int_lim: [f64; 2],
    /// [m/s] max horizontal speed.
    pub xy_vel_max_m_s: f64,
    /// [m/s] default cruise speed.
    pub xy_cruise_m_s: f64,
    /// [m/s] max stick horizontal speed.
    pub vel_manual_m_s: f64,
    /// [m/s] max climb rate.
    pub z_vel_max_up_m_s: f64,
    /// [m/s] max descent rate.
    pub z_vel_max_dn_m_s: f64,
    /// [m/s²] along-track profile acceleration.
    pub acc_hor_m_s2: f64,
    /// [m/s²] position-loop acceleration limit (square-root law).
    pub acc_hor_max_m_s2: f64,
    /// [rad] thrust-vector tilt limit.
    pub tilt_max_rad: f64,
    /// [rad] stick tilt limit.
    pub man_tilt_max_rad: f64,
    /// [rad/s] stick yaw rate limit.
    pub man_yaw_max_rad_s: f64,
    /// Hover thrust fraction override; `None` = derive from mass.
    pub thr_hover: Option<f64>,
    /// Minimum collective thrust in flight, fraction of maximum.
    pub thr_min: f64,
    /// Maximum collective thrust, fraction of maximum.
    pub thr_max: f64,
    /// [m/s] take-off climb rate.
    pub tko_speed_m_s: f64,
    /// [m/s] landing descent rate.
    pub land_speed_m_s: f64,
    /// [m/s] final landing descent rate.
    pub land_crawl_m_s: f64,
    /// [m] height below which landing slows.
    pub land_alt2_m: f64,
    /// [rad/s] automatic yaw rate limit.
    pub yaw_rate_auto_rad_s: f64,
    /// [Hz] attitude loop rate.
    pub att_rate_hz: f64,
    /// [Hz] position/velocity loop rate.
    pub pos_rate_hz: f64,
}

impl Gains {
    /// Read every controller parameter from `p`; a store lacking them uses the defaults.
    pub fn from_params(p: &ParamStore) -> Self {
        let g = |name: &str| -> f64 {
            match p.index_of(name).and_then(|i| p.at(i)) {
                Some((_, v)) => v,
                None => PARAMS
                    .iter()
                    .find(|d| d.name == name)
                    .map_or(0.0, |d| d.default),
            }
        };
        let deg = |name: &str| g(name).to_radians();
        let hover = g("MPC_THR_HOVER");
        Self {
            rate_p: [g("MC_ROLLRATE_P"), g("MC_PITCHRATE_P"), g("MC_YAWRATE_P")],
            rate_i: [g("MC_ROLLRATE_I"), g("MC_PITCHRATE_I"), g("MC_YAWRATE_I")],
            rate_d: [g("MC_ROLLRATE_D"), g("MC_PITCHRATE_D"), g("MC_YAWRATE_D")],
            rate_ff: [
                g("MC_ROLLRATE_FF"),
                g("MC_PITCHRATE_FF"),
                g("MC_YAWRATE_FF"),
            ],
            rate_int_lim: [g("MC_RR_INT_LIM"), g("MC_RR_INT_LIM"), g("MC_YR_INT_LIM")],
            dterm_cutoff_hz: g("MC_DTERM_CUTOFF"),
            rate_max_rad_s: [
                deg("MC_ROLLRATE_MAX"),
                deg("MC_PITCHRATE_MAX"),
                deg("MC_YAWRATE_MAX"),
            ],
            att_p: [g("MC_ROLL_P"), g("MC_PITCH_P"), g("MC_YAW_P")],
            yaw_weight: g("MC_YAW_WEIGHT"),
            pos_p: [g("MPC_XY_P"), g("MPC_Z_P")],
            vel_p: [g("MPC_XY_VEL_P_ACC"), g("MPC_Z_VEL_P_ACC")],
            vel_i: [g("MPC_XY_VEL_I_ACC"), g("MPC_Z_VEL_I_ACC")],
            vel_d: [g("MPC_XY_VEL_D_ACC"), g("MPC_Z_VEL_D_ACC")],
            acc_z_pi: [g("MPC_Z_ACC_P"), g("MPC_Z_ACC_I")],
            acc_z_lim_m_s2: g("MPC_Z_ACC_LIM"),
            vel_int_lim: [g("MPC_XY_INT_LIM"), g("MPC_Z_INT_LIM")],
            xy_vel_max_m_s: g("MPC_XY_VEL_MAX"),
            xy_cruise_m_s: g("MPC_XY_CRUISE"),
            vel_manual_m_s: g("MPC_VEL_MANUAL"),
            z_vel_max_up_m_s: g("MPC_Z_VEL_MAX_UP"),
            z_vel_max_dn_m_s: g("MPC_Z_VEL_MAX_DN"),
            acc_hor_m_s2: g("MPC_ACC_HOR"),
            acc_hor_max_m_s2: g("MPC_ACC_HOR_MAX"),
            tilt_max_rad: deg("MPC_TILTMAX_AIR"),
            man_tilt_max_rad: deg("MPC_MAN_TILT_MAX"),
            man_yaw_max_rad_s: deg("MPC_MAN_Y_MAX"),
            thr_hover: (hover > 0.0).then_some(hover),
            thr_min: g("MPC_THR_MIN"),
            thr_max: g("MPC_THR_MAX"),
            tko_speed_m_s: g("MPC_TKO_SPEED"),
            land_speed_m_s: g("MPC_LAND_SPEED"),
            land_crawl_m_s: g("MPC_LAND_CRWL"),
            land_alt2_m: g("MPC_LAND_ALT2"),
            yaw_rate_auto_rad_s: deg("MPC_YAWRAUTO_MAX"),
            att_rate_hz: g("MC_ATT_RATE_HZ"),
            pos_rate_hz: g("MPC_RATE_HZ"),
        }
    }
}

impl Default for Gains {
    fn default() -> Self {
        Self::from_params(&ParamStore::new(PARAMS.iter().collect()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_in_range_and_names_fit() {
        for d in PARAMS {
            assert!(d.name.len() <= 16, "{}", d.name);
            assert!(d.min <= d.default && d.default <= d.max, "{}", d.name);
        }
        let g = Gains::default();
        assert!((g.tilt_max_rad - 45f64.to_radians()).abs() < 1e-12);
        assert_eq!(g.thr_hover, None);
    }
}
