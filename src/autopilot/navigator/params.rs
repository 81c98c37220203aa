//! The navigator's parameters (PX4 names) and the values it reads once per change.

use crate::autopilot::params::{ParamDef, ParamKind, ParamStore};

/// Parameters owned by the navigator.
pub const PARAMS: &[ParamDef] = &[
    ParamDef {
        name: "NAV_ACC_RAD",
        kind: ParamKind::Float,
        default: 1.0,
        min: 0.05,
        max: 200.0,
        unit: "m",
        description:
            "Horizontal acceptance radius of a mission item (when the item's param 2 is not set)",
    },
    ParamDef {
        name: "NAV_MC_ALT_RAD",
        kind: ParamKind::Float,
        default: 0.8,
        min: 0.05,
        max: 10.0,
        unit: "m",
        description: "Vertical acceptance radius of a mission item",
    },
    ParamDef {
        name: "MIS_TAKEOFF_ALT",
        kind: ParamKind::Float,
        default: 2.5,
        min: 0.0,
        max: 500.0,
        unit: "m",
        description: "Take-off altitude above home when a take-off gives none",
    },
    ParamDef {
        name: "MIS_DIST_1WP",
        kind: ParamKind::Float,
        default: 900.0,
        min: 0.0,
        max: 100_000.0,
        unit: "m",
        description:
            "Refuse to start a mission whose first waypoint is farther than this (0 = no check)",
    },
    ParamDef {
        name: "RTL_RETURN_ALT",
        kind: ParamKind::Float,
        default: 60.0,
        min: 0.0,
        max: 1000.0,
        unit: "m",
        description: "Return altitude above home for RTL (no climb when already higher)",
    },
    ParamDef {
        name: "RTL_DESCEND_ALT",
        kind: ParamKind::Float,
        default: 30.0,
        min: 2.0,
        max: 500.0,
        unit: "m",
        description: "RTL: descend to this altitude above home before landing",
    },
];

/// The values the navigator uses, read from a [`ParamStore`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NavConfig {
    /// [m] `NAV_ACC_RAD`.
    pub acc_rad_m: f64,
    /// [m] `NAV_MC_ALT_RAD`.
    pub alt_rad_m: f64,
    /// [m] `MIS_TAKEOFF_ALT`, above home.
    pub takeoff_alt_m: f64,
    /// [m] `MIS_DIST_1WP`, 0 = off.
    pub dist_1wp_m: f64,
    /// [m] `RTL_RETURN_ALT`, above home.
    pub rtl_return_alt_m: f64,
    /// [m] `RTL_DESCEND_ALT`, above home.
    pub rtl_descend_alt_m: f64,
    /// [deg] `RTL_CONE_ANG` (45 when not declared), 0 = no cone (`rtl_cone.rs`).
    pub rtl_cone_ang_deg: f64,
    /// [m] `RTL_MIN_DIST` (10 when not declared).
    pub rtl_min_dist_m: f64,
    /// [m/s] `MPC_XY_CRUISE` (controller's; 10 when not declared).
    pub cruise_m_s: f64,
    /// [m/s] `MPC_Z_V_AUTO_UP`, else `MPC_Z_VEL_MAX_UP` (3 when neither is declared):
    /// speed of vertical climb legs.
    pub up_m_s: f64,
    /// [m/s] `MPC_Z_V_AUTO_DN`, else `MPC_Z_VEL_MAX_DN` (1.5 when neither is declared):
    /// speed of vertical descent legs.
    pub down_m_s: f64,
    /// [m/s] `MPC_Z_VEL_MAX_UP` (3 when not declared): the highest climb speed a
    /// DO_CHANGE_SPEED may set (the controller's own limit).
    pub up_max_m_s: f64,
    /// [m/s] `MPC_Z_VEL_MAX_DN` (1.5 when not declared): the highest descent speed a
    /// DO_CHANGE_SPEED may set.
    pub down_max_m_s: f64,
    /// [m/s] `MPC_XY_VEL_MAX` (12 when not declared): the highest cruise speed a
    /// DO_CHANGE_SPEED may set.
    pub xy_max_m_s: f64,
    /// [m/s] `MPC_LAND_SPEED` (0.7 when not declared).
    pub land_m_s: f64,
    /// [m/s²] `MPC_ACC_HOR` (3 when not declared): used for corner speeds and braking.
    pub acc_hor_m_s2: f64,
    /// `FLW_TGT_*` (follow target).
    pub follow: super::follow_target::FollowConfig,
}

/// The first declared of `names`, or `default`.
fn first_of(p: &ParamStore, names: &[&str], default: f64) -> f64 {
    names
        .iter()
        .find_map(|n| p.index_of(n).and_then(|i| p.at(i)).map(|(_, v)| v))
        .unwrap_or(default)
}

/// A parameter's value, or `default` when no module declares it.
pub(super) fn or(p: &ParamStore, name: &str, default: f64) -> f64 {
    p.index_of(name)
        .and_then(|i| p.at(i))
        .map_or(default, |(_, v)| v)
}

impl NavConfig {
    /// Read every value (declared or not; undeclared ones take their PX4 defaults).
    pub fn from_params(p: &ParamStore) -> Self {
        Self {
            acc_rad_m: or(p, "NAV_ACC_RAD", 2.0),
            alt_rad_m: or(p, "NAV_MC_ALT_RAD", 0.8),
            takeoff_alt_m: or(p, "MIS_TAKEOFF_ALT", 2.5),
            dist_1wp_m: or(p, "MIS_DIST_1WP", 900.0),
            rtl_return_alt_m: or(p, "RTL_RETURN_ALT", 60.0),
            rtl_descend_alt_m: or(p, "RTL_DESCEND_ALT", 30.0),
            rtl_cone_ang_deg: or(p, "RTL_CONE_ANG", 45.0),
            rtl_min_dist_m: or(p, "RTL_MIN_DIST", 10.0),
            cruise_m_s: or(p, "MPC_XY_CRUISE", 10.0).max(0.1),
            up_m_s: first_of(p, &["MPC_Z_V_AUTO_UP", "MPC_Z_VEL_MAX_UP"], 3.0).max(0.1),
            down_m_s: first_of(p, &["MPC_Z_V_AUTO_DN", "MPC_Z_VEL_MAX_DN"], 1.5).max(0.1),
            up_max_m_s: or(p, "MPC_Z_VEL_MAX_UP", 3.0).max(0.1),
            down_max_m_s: or(p, "MPC_Z_VEL_MAX_DN", 1.5).max(0.1),
            xy_max_m_s: or(p, "MPC_XY_VEL_MAX", 12.0).max(0.1),
            land_m_s: or(p, "MPC_LAND_SPEED", 0.7).max(0.05),
            acc_hor_m_s2: or(p, "MPC_ACC_HOR", 3.0).max(0.1),
            follow: super::follow_target::FollowConfig::from_params(p),
        }
    }
}
