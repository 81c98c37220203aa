//! Geofence failsafe (PX4 semantics, navigator `Geofence` + commander): the vehicle's
//! estimated position is checked at the navigator rate (50 Hz) against the uploaded
//! fence (inside one inclusion area if there is any, outside every exclusion area) and
//! the distance limits from home (`GF_MAX_HOR_DIST`, `GF_MAX_VER_DIST`, 0 = off). A
//! breach in flight is announced once (STATUSTEXT) and acted on with `GF_ACTION`
//! (0 none, 1 warning, 2 hold, 3 return, 4 terminate, 5 land); coming back inside is
//! announced and re-arms the monitor. Arming outside the fence is refused. The fence and
//! rally points are stored here too, with the checks a mission upload must pass.

use super::FailsafeAction;
use crate::autopilot::command::GeoPoint;
use crate::autopilot::mission::fence::{self, Fence};
use crate::autopilot::mission::{rally, ItemError, MissionItem, PlanKind};
use crate::autopilot::params::{ParamDef, ParamKind, ParamStore};
use crate::autopilot::status::{FlightMode, GeofenceHealth, LandedState};
use crate::autopilot::vehicle::{severity, Autopilot};

/// Geofence parameters (PX4 names, defaults and ranges).
pub const PARAMS: &[ParamDef] = &[
    ParamDef {
        name: "GF_ACTION",
        kind: ParamKind::Int,
        default: 2.0,
        min: 0.0,
        max: 5.0,
        unit: "",
        description: "Geofence violation action: 0 none, 1 warning, 2 hold, 3 return, \
                      4 terminate, 5 land",
    },
    ParamDef {
        name: "GF_MAX_HOR_DIST",
        kind: ParamKind::Float,
        default: 0.0,
        min: 0.0,
        max: 10_000.0,
        unit: "m",
        description: "Maximum horizontal distance from home (0 = no limit)",
    },
    ParamDef {
        name: "GF_MAX_VER_DIST",
        kind: ParamKind::Float,
        default: 0.0,
        min: 0.0,
        max: 10_000.0,
        unit: "m",
        description: "Maximum altitude above home (0 = no limit)",
    },
];

/// A breach ends after this long back inside [µs sim], so that a vehicle braking or
/// climbing along the boundary is not sent into its action again and again.
const BACK_INSIDE_US: u64 = 1_000_000;

/// The `GF_*` values in use (re-read when the parameter store changes).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct GfParams {
    generation: Option<u64>,
    action: f64,
    max_hor_m: f64,
    max_ver_m: f64,
}

impl GfParams {
    fn from_store(p: &ParamStore) -> Self {
        Self {
            generation: Some(p.generation()),
            action: p.get("GF_ACTION"),
            max_hor_m: p.get("GF_MAX_HOR_DIST"),
            max_ver_m: p.get("GF_MAX_VER_DIST"),
        }
    }
}

/// The stored fence and rally points and the breach monitor's state.
#[derive(Default)]
pub struct Geofence {
    fence_items: Vec<MissionItem>,
    fence: Fence,
    rally_items: Vec<MissionItem>,
    /// The breach announced and acted on (until back inside for `BACK_INSIDE_US`).
    breached: bool,
    /// [µs] since when the vehicle has been inside again during a breach.
    inside_since_us: Option<u64>,
    /// The latest check's result (for SYS_STATUS).
    health: GeofenceHealth,
    params: GfParams,
}

/// `GF_ACTION` → the failsafe action (`None` = 0, no reaction at all).
fn action(gf_action: f64) -> Option<FailsafeAction> {
    match gf_action as i64 {
        1 => Some(FailsafeAction::Warn),
        2 => Some(FailsafeAction::Hold),
        3 => Some(FailsafeAction::Return),
        4 => Some(FailsafeAction::Terminate),
        5 => Some(FailsafeAction::Land),
        _ => None,
    }
}

impl Geofence {
    /// The stored items of `kind`.
    pub fn items(&self, kind: PlanKind) -> &[MissionItem] {
        match kind {
            PlanKind::Fence => &self.fence_items,
            PlanKind::Rally => &self.rally_items,
        }
    }

    /// The stored fence.
    pub fn fence(&self) -> &Fence {
        &self.fence
    }

    /// The rally points (lat_deg, lon_deg).
    pub fn rally_points(&self) -> Vec<(f64, f64)> {
        rally::points(&self.rally_items)
    }

    /// Check one item of `kind` on its own.
    pub fn validate_item(kind: PlanKind, it: &MissionItem) -> Result<(), ItemError> {
        match kind {
            PlanKind::Fence => fence::validate_item(it),
            PlanKind::Rally => rally::validate_item(it),
        }
    }

    /// Replace the fence (refused, nothing changed, if `mission` — the stored mission —
    /// would violate it) or the rally points.
    pub fn replace(
        &mut self,
        kind: PlanKind,
        items: Vec<MissionItem>,
        mission: &[MissionItem],
    ) -> Result<(), (u16, ItemError)> {
        match kind {
            PlanKind::Fence => {
                let f = Fence::from_items(&items)?;
                fence::check_mission(&f, mission).map_err(|(seq, e)| {
                    (
                        seq,
                        ItemError {
                            reason: format!("stored mission item {seq}: {}", e.reason),
                            ..e
                        },
                    )
                })?;
                self.fence = f;
                self.fence_items = items;
                self.breached = false;
            }
            PlanKind::Rally => {
                rally::validate(&items)?;
                self.rally_items = items;
            }
        }
        Ok(())
    }

    /// Check a mission about to be stored against the fence.
    pub fn check_mission(&self, mission: &[MissionItem]) -> Result<(), (u16, ItemError)> {
        fence::check_mission(&self.fence, mission)
    }

    /// SYS_STATUS's view.
    pub fn health(&self) -> GeofenceHealth {
        self.health
    }
}

/// Why `pos` is outside the fence or the limits about `home`, or `None`.
fn breach(
    fence: &Fence,
    params: &GfParams,
    pos: &GeoPoint,
    home_ned_m: (f64, f64),
    home: &GeoPoint,
) -> Option<String> {
    if let Err(v) = fence.check_point(pos.lat_deg, pos.lon_deg) {
        return Some(format!("Geofence breached: {v}"));
    }
    let max_h = params.max_hor_m;
    let dist_h = home_ned_m.0.hypot(home_ned_m.1);
    if max_h > 0.0 && dist_h > max_h {
        return Some(format!(
            "Geofence breached: {dist_h:.0} m from home, GF_MAX_HOR_DIST {max_h:.0} m"
        ));
    }
    let max_v = params.max_ver_m;
    let alt = pos.alt_amsl_m - home.alt_amsl_m;
    if max_v > 0.0 && alt > max_v {
        return Some(format!(
            "Geofence breached: {alt:.0} m above home, GF_MAX_VER_DIST {max_v:.0} m"
        ));
    }
    None
}

impl Autopilot {
    /// Whether the estimated position is outside the fence or limits now (with why).
    fn geofence_breach(&self) -> Option<String> {
        let home = self.home()?;
        let pos = self.position();
        let ned = self.nav_frame_ref().to_ned(&pos);
        breach(
            self.geofence_ref().fence(),
            &self.geofence_ref().params,
            &pos,
            (ned.x, ned.y),
            &home,
        )
    }

    fn refresh_gf_params(&mut self) {
        let p = crate::autopilot::api::VehicleApi::params(self);
        if self.geofence_ref().params.generation != Some(p.generation()) {
            let fresh = GfParams::from_store(p);
            self.geofence_mut().params = fresh;
        }
    }

    /// The geofence monitor, at the navigator rate: health for SYS_STATUS; in flight, a
    /// new breach → STATUSTEXT and `GF_ACTION`; back inside → STATUSTEXT.
    pub(crate) fn geofence_failsafe(&mut self) {
        let now = self.now_us();
        self.refresh_gf_params();
        let params = self.geofence_ref().params;
        let act = action(params.action);
        let configured = !self.geofence_ref().fence.is_empty()
            || params.max_hor_m > 0.0
            || params.max_ver_m > 0.0;
        let why = if configured {
            self.geofence_breach()
        } else {
            None
        };
        self.geofence_mut().health = GeofenceHealth {
            enabled: configured && act.is_some(),
            breached: why.is_some(),
        };
        let Some(act) = act else {
            self.geofence_mut().breached = false;
            return;
        };
        let flying = self.armed() && self.landed() != LandedState::OnGround;
        match why {
            Some(why) if flying && !self.geofence_ref().breached => {
                self.geofence_mut().breached = true;
                self.geofence_mut().inside_since_us = None;
                // A return already under way is not restarted (PX4 keeps its RTL).
                let act =
                    if act == FailsafeAction::Return && self.mode() == FlightMode::ReturnToLaunch {
                        FailsafeAction::Warn
                    } else {
                        act
                    };
                self.failsafe(act, severity::CRITICAL, &why);
            }
            Some(_) => self.geofence_mut().inside_since_us = None,
            None if self.geofence_ref().breached => {
                let since = *self.geofence_mut().inside_since_us.get_or_insert(now);
                if now >= since + BACK_INSIDE_US {
                    self.geofence_mut().breached = false;
                    self.text(severity::INFO, "Geofence: back inside".into());
                }
            }
            None => {}
        }
    }

    /// Load a fence and rally points from a file (before its mission): the errors name
    /// the fence or rally item.
    pub fn load_fence_and_rally(
        &mut self,
        fence: &[MissionItem],
        rally: &[MissionItem],
    ) -> Result<(), String> {
        use crate::autopilot::api::VehicleApi;
        self.replace_plan_items(PlanKind::Fence, fence.to_vec())
            .map_err(|(seq, e)| format!("fence item {seq}: {e}"))?;
        self.replace_plan_items(PlanKind::Rally, rally.to_vec())
            .map_err(|(seq, e)| format!("rally point {seq}: {e}"))
    }

    /// PX4's pre-arm geofence check: refused outside the fence unless `GF_ACTION` is 0.
    pub(crate) fn geofence_arm_check(&mut self) -> Option<String> {
        self.refresh_gf_params();
        action(self.geofence_ref().params.action)?;
        self.geofence_breach()
            .map(|why| format!("Arming denied: vehicle outside geofence ({why})"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gf_action_values_are_px4s() {
        assert_eq!(action(0.0), None);
        assert_eq!(action(1.0), Some(FailsafeAction::Warn));
        assert_eq!(action(2.0), Some(FailsafeAction::Hold));
        assert_eq!(action(3.0), Some(FailsafeAction::Return));
        assert_eq!(action(4.0), Some(FailsafeAction::Terminate));
        assert_eq!(action(5.0), Some(FailsafeAction::Land));
    }

    #[test]
    fn distance_limits_from_home() {
        let mut p = ParamStore::default();
        let home = GeoPoint {
            lat_deg: 47.0,
            lon_deg: 8.0,
            alt_amsl_m: 400.0,
        };
        let pos = GeoPoint {
            alt_amsl_m: 450.0,
            ..home
        };
        let f = Fence::default();
        let gf = |p: &ParamStore| GfParams::from_store(p);
        assert_eq!(breach(&f, &gf(&p), &pos, (80.0, 0.0), &home), None);
        p.set("GF_MAX_HOR_DIST", 100.0).unwrap();
        assert_eq!(breach(&f, &gf(&p), &pos, (80.0, 0.0), &home), None);
        let why = breach(&f, &gf(&p), &pos, (80.0, 70.0), &home).unwrap();
        assert!(why.contains("106 m from home"), "{why}");
        p.set("GF_MAX_VER_DIST", 40.0).unwrap();
        let why = breach(&f, &gf(&p), &pos, (0.0, 0.0), &home).unwrap();
        assert!(why.contains("50 m above home"), "{why}");
    }

    #[test]
    fn a_fence_the_stored_mission_violates_is_refused() {
        use crate::autopilot::mission::MissionFrame;
        let circle = MissionItem::from_params(
            fence::CIRCLE_INCLUSION,
            MissionFrame::Global,
            [
                Some(100.0),
                None,
                None,
                None,
                Some(47.0),
                Some(8.0),
                Some(0.0),
            ],
            true,
        );
        let mission = vec![
            MissionItem::waypoint(47.0, 8.0, 10.0),
            MissionItem::waypoint(47.01, 8.0, 10.0),
        ];
        let mut g = Geofence::default();
        let e = g
            .replace(PlanKind::Fence, vec![circle.clone()], &mission)
            .unwrap_err();
        assert_eq!(e.0, 1);
        assert!(e.1.reason.contains("stored mission item 1"), "{}", e.1);
        assert!(g.items(PlanKind::Fence).is_empty(), "nothing stored");
        g.replace(PlanKind::Fence, vec![circle], &mission[..1])
            .unwrap();
        assert_eq!(g.items(PlanKind::Fence).len(), 1);
        assert!(g.check_mission(&mission).is_err());
    }
}
