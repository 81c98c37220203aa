//! The navigator: mission executor and guidance (turns items into control setpoints).
//!
//! It turns the stored mission and the autopilot's navigation modes (hold, take-off,
//! land, return, reposition) into one [`FlightTask`] per tick for the controller, and
//! reports what happened as [`Event`]s (current item changed, item reached — every item,
//! DO items included —, mission state changed, home changed, payload log lines).
//!
//! * Legs are straight lines (`FlightTask::Line`) from the previous waypoint (or from where
//!   the vehicle was when a leg began off the plan) to the next; the controller tracks the
//!   line. A leg into a corner ends at the corner speed of [`guidance::corner_speed_m_s`].
//! * An item is reached inside its acceptance radius (param 2, or `NAV_ACC_RAD`) and
//!   `NAV_MC_ALT_RAD` vertically; then its hold time (param 1) runs on the simulated clock.
//! * Positions are kept as [`GeoPoint`]s and converted through the caller's
//!   [`LocalFrame`] every tick, so a home change (DO_SET_HOME → a new frame) is harmless.
//! * Legs are flown at the cruise speed, lowered so that the climb or descent rate stays
//!   at the auto vertical speeds ([`guidance::leg_speed_m_s`]); DO_CHANGE_SPEED overrides
//!   any of the three (`speed.rs`).
//! * NAV_DELAY holds position for param 1 seconds, or until a UTC time of day on the
//!   simulated UTC clock ([`Navigator::set_utc_start_us`]); CONDITION_DELAY does not
//!   hold the vehicle: it holds back the DO items after it (`deferred.rs`).
//!
//! The navigator knows nothing of arming: the commander decides when to call it.

mod deferred;
pub mod follow_target;
pub mod guidance;
mod items;
pub mod orbit;
pub mod params;
pub mod point_mass;
pub mod rtl_cone;
mod run;
mod speed;

pub use params::{NavConfig, PARAMS};

use crate::autopilot::command::GeoPoint;
use crate::autopilot::control::FlightTask;
use crate::autopilot::mission::sequence::JumpCounters;
use crate::autopilot::mission::{cmd, MissionItem};
use crate::autopilot::params::ParamStore;
use crate::autopilot::status::{Event, MissionState};
use crate::autopilot::StateEstimate;
use crate::geo::LocalFrame;
use crate::Vec3;

/// What the navigator is asked to do.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NavMode {
    /// Fly the stored mission from the current item (AUTO.MISSION). Starting it on the
    /// ground takes off into it (to `MIS_TAKEOFF_ALT` unless the first item is a take-off).
    Mission,
    /// Stop and hold where the vehicle comes to rest (AUTO.LOITER); pauses a mission.
    Loiter,
    /// Climb vertically to an altitude [m AMSL] (`None` = `MIS_TAKEOFF_ALT` above home),
    /// then hold (AUTO.TAKEOFF).
    Takeoff { alt_amsl_m: Option<f64> },
    /// Land at a latitude/longitude [deg] (flown to at the current altitude first), or in
    /// place (AUTO.LAND).
    Land { at: Option<(f64, f64)> },
    /// Climb to `RTL_RETURN_ALT` (no climb when already higher), fly home, descend to
    /// `RTL_DESCEND_ALT`, land (AUTO.RTL).
    ReturnToLaunch,
    /// Fly straight to a point and hold there (goto / DO_REPOSITION); `speed_m_s` `None` =
    /// cruise speed, `yaw_rad` `None` = face along the leg.
    Reposition {
        target: GeoPoint,
        speed_m_s: Option<f64>,
        yaw_rad: Option<f64>,
    },
    /// Orbit a circle (DO_ORBIT, PX4 POSCTL.ORBIT; `orbit.rs`).
    Orbit(orbit::OrbitSpec),
    /// Follow the target of FOLLOW_TARGET messages (AUTO.FOLLOW_TARGET; `follow_target.rs`).
    FollowTarget,
}

/// What happens when a climb is done.
#[derive(Clone, Copy, Debug, PartialEq)]
enum AfterClimb {
    /// A NAV_TAKEOFF item: reached; then fly to its position when it has one.
    TakeoffItem { then_to: Option<GeoPoint> },
    /// The implicit take-off of a mission started on the ground: begin the item again.
    Rebegin,
    /// RTL climb: fly home.
    Rtl,
    /// Take-off mode: hold.
    Hold,
}

/// What happens when a leg's end is reached.
#[derive(Clone, Copy, Debug, PartialEq)]
enum AfterFly {
    /// A mission item's position: reached; hold `hold_s`, or hold for ever.
    Item { hold_s: f64, forever: bool },
    /// Land here.
    Land,
    /// Hold here.
    Hold,
    /// RTL: above home at return altitude → descend.
    RtlHome,
    /// RTL: descended → land.
    RtlDescended,
}

/// The current activity.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Step {
    /// Mission: begin the current item.
    Start,
    /// Mission: the current item is done; go on.
    Next,
    /// Hold where the vehicle comes to rest (resolved at the next tick).
    HoldHere,
    /// Climb vertically from `from` to `to` (same horizontal point).
    Climb {
        from: GeoPoint,
        to: GeoPoint,
        yaw_rad: Option<f64>,
        from_ground: bool,
        then: AfterClimb,
    },
    /// Straight leg.
    Fly {
        from: GeoPoint,
        to: GeoPoint,
        cruise_m_s: f64,
        end_m_s: f64,
        acc_rad_m: f64,
        yaw_rad: Option<f64>,
        then: AfterFly,
        /// Index of the sub-leg being flown (see [`run`]'s `SEGMENT_M`).
        seg: u32,
    },
    /// Hold until a time [µs], then go on (`then_next`) or keep holding.
    Wait {
        until_us: u64,
        at: GeoPoint,
        yaw_rad: Option<f64>,
        then_next: bool,
    },
    /// Hold for ever.
    Hold { at: GeoPoint, yaw_rad: Option<f64> },
    /// Descend and land at `at`'s horizontal point.
    Landing { at: GeoPoint, start_alt_amsl_m: f64 },
    /// On the ground after a landing.
    Landed,
    /// Orbit: flying the approach line `(from, to)` while `Some`, then around the circle.
    Orbit {
        spec: orbit::OrbitSpec,
        approach: Option<(GeoPoint, GeoPoint)>,
    },
    /// Follow target; `hold` [m NED about home] while the target is lost.
    Follow { hold: Option<Vec3> },
}

/// Per-tick view of the vehicle.
struct Ctx<'a> {
    frame: &'a LocalFrame,
    /// [m] NED about home.
    pos: Vec3,
    /// [m/s] NED.
    vel: Vec3,
    /// Geodetic position.
    geo: GeoPoint,
    /// [µs] simulated time.
    now_us: u64,
    /// [µs since the UNIX epoch] simulated UTC.
    utc_us: u64,
}

impl<'a> Ctx<'a> {
    fn new(est: &StateEstimate, frame: &'a LocalFrame, now_us: u64, utc_start_us: u64) -> Self {
        Self {
            frame,
            pos: est.pos_ned_m,
            vel: est.vel_ned_m_s,
            geo: frame.to_geo(&est.pos_ned_m),
            now_us,
            utc_us: utc_start_us.saturating_add(now_us),
        }
    }

    /// [m] altitude above home.
    fn alt_rel_m(&self) -> f64 {
        self.frame.alt_rel_m(&self.geo)
    }
}

/// The mission executor and mode guidance. Plain data; `update` once per control tick.
#[derive(Clone, Debug)]
pub struct Navigator {
    cfg: NavConfig,
    params_generation: u64,
    mode: NavMode,
    items: Vec<MissionItem>,
    current: usize,
    jumps: JumpCounters,
    state: MissionState,
    step: Step,
    /// Where the next leg starts (the last waypoint reached); `None` = from the vehicle.
    leg_from: Option<GeoPoint>,
    /// The current item's MISSION_ITEM_REACHED has been sent.
    reached_sent: bool,
    /// [m/s] DO_CHANGE_SPEED override of the cruise speed.
    cruise_override_m_s: Option<f64>,
    /// [m/s] DO_CHANGE_SPEED (speed type 2) override of the climb speed of legs.
    up_override_m_s: Option<f64>,
    /// [m/s] DO_CHANGE_SPEED (speed type 3) override of the descent speed of legs.
    down_override_m_s: Option<f64>,
    /// DO items held back by a CONDITION_DELAY.
    deferred: deferred::Deferred,
    /// [µs since the UNIX epoch] simulated UTC at simulated time 0.
    utc_start_us: u64,
    /// The caller reports touchdowns ([`Navigator::set_landed`]); the navigator's own
    /// stillness check is then off.
    land_detector_external: bool,
    /// Believed to be on the ground (caller's land detector via `set_landed`, and our own
    /// take-offs and landings).
    on_ground: bool,
    /// The caller reported touchdown since the current landing began.
    touchdown_reported: bool,
    /// [µs] since when the vehicle has been still during a landing.
    still_since_us: Option<u64>,
    finished_landing: bool,
    takeoff_done: bool,
    /// Events raised outside `update`, delivered at the next `update`.
    pending: Vec<Event>,
    /// The current sub-leg's ends in NED (see `run::NedEnds`), for sub-leg `sub_leg_k`.
    sub_leg_cache: Option<run::NedEnds>,
    sub_leg_k: u32,
    /// The current leg's ends in NED.
    leg_cache: Option<run::NedEnds>,
    /// The follow-target estimate (`follow_target.rs`).
    follow: follow_target::Follow,
    /// A mission reached its NAV_RETURN_TO_LAUNCH item: the caller is to switch to RTL.
    rtl_handover: bool,
}

impl Navigator {
    /// A navigator with no mission, in Loiter, on the ground.
    pub fn new(params: &ParamStore) -> Self {
        Self {
            cfg: NavConfig::from_params(params),
            params_generation: params.generation(),
            mode: NavMode::Loiter,
            items: Vec::new(),
            current: 0,
            jumps: JumpCounters::new(0),
            state: MissionState::NoMission,
            step: Step::HoldHere,
            leg_from: None,
            reached_sent: false,
            cruise_override_m_s: None,
            up_override_m_s: None,
            down_override_m_s: None,
            deferred: deferred::Deferred::default(),
            utc_start_us: 0,
            land_detector_external: false,
            on_ground: true,
            touchdown_reported: false,
            still_since_us: None,
            finished_landing: false,
            takeoff_done: false,
            pending: Vec::with_capacity(16),
            sub_leg_cache: None,
            sub_leg_k: 0,
            leg_cache: None,
            follow: follow_target::Follow::default(),
            rtl_handover: false,
        }
    }

    /// Re-read the parameters when they changed (cheap to call every tick).
    pub fn apply_params(&mut self, p: &ParamStore) {
        if p.generation() != self.params_generation {
            self.cfg = NavConfig::from_params(p);
            self.params_generation = p.generation();
        }
    }

    /// The values in use.
    pub fn config(&self) -> &NavConfig {
        &self.cfg
    }

    /// Replace the stored mission (already validated). Current item becomes 0; jump
    /// counters, speed overrides (cruise, climb, descent) and held-back DO items reset.
    /// In Mission mode in the air (active, or holding after the end) the new mission is
    /// flown from item 0, from where the vehicle is; a paused mission stays paused;
    /// otherwise the state becomes NotStarted.
    pub fn set_mission(&mut self, items: Vec<MissionItem>) {
        self.jumps = JumpCounters::new(items.len());
        self.items = items;
        self.current = 0;
        self.reached_sent = false;
        self.clear_speed_overrides();
        self.deferred.clear();
        self.leg_from = None;
        self.pending.push(Event::MissionCurrentChanged { seq: 0 });
        let flying = self.mode == NavMode::Mission;
        if self.items.is_empty() {
            self.set_state(MissionState::NoMission);
            if flying {
                self.step = Step::HoldHere;
            }
        } else if flying
            && (self.state == MissionState::Active
                || (self.state == MissionState::Complete && !self.finished_landing))
        {
            // Flying the mission (or holding after its end, in the air): fly the new one.
            self.set_state(MissionState::Active);
            self.step = Step::Start;
        } else if self.state != MissionState::Paused {
            self.set_state(MissionState::NotStarted);
        }
    }

    /// The stored mission.
    pub fn mission(&self) -> &[MissionItem] {
        &self.items
    }

    /// Switch mode. Leaving an active mission pauses it; `Mission` resumes a paused mission
    /// at its current item (flying from where the vehicle is), starts a new one, and
    /// restarts a completed one from item 0 (speed overrides and held-back DO items
    /// cleared, as for a new mission).
    pub fn set_mode(&mut self, mode: NavMode, est: &StateEstimate, frame: &LocalFrame) {
        let c = Ctx::new(est, frame, est.time_us, self.utc_start_us);
        if self.mode == NavMode::Mission
            && mode != NavMode::Mission
            && self.state == MissionState::Active
        {
            self.set_state(MissionState::Paused);
        }
        self.mode = mode;
        self.rtl_handover = false;
        self.takeoff_done = false;
        self.finished_landing = false;
        let home = frame.home();
        match mode {
            NavMode::Mission => {
                if self.items.is_empty() {
                    self.step = Step::HoldHere;
                    return;
                }
                if self.state == MissionState::Complete || self.current >= self.items.len() {
                    self.current = 0;
                    self.jumps.reset();
                    self.clear_speed_overrides();
                    self.deferred.clear();
                    self.pending.push(Event::MissionCurrentChanged { seq: 0 });
                }
                self.set_state(MissionState::Active);
                self.leg_from = None;
                self.reached_sent = false;
                self.step = Step::Start;
            }
            NavMode::Loiter => self.step = Step::HoldHere,
            NavMode::Takeoff { alt_amsl_m } => {
                let alt = alt_amsl_m.unwrap_or(home.alt_amsl_m + self.cfg.takeoff_alt_m);
                self.step = self.climb_to(&c, alt, None, AfterClimb::Hold);
            }
            NavMode::Land { at } => self.start_land(&c, at),
            NavMode::ReturnToLaunch => self.start_rtl(&c),
            NavMode::Orbit(spec) => self.start_orbit(spec, est, frame),
            NavMode::FollowTarget => self.start_follow(),
            NavMode::Reposition {
                target,
                speed_m_s,
                yaw_rad,
            } => {
                let to_ned = frame.to_ned(&target);
                self.step = Step::Fly {
                    from: c.geo,
                    to: target,
                    cruise_m_s: speed_m_s
                        .filter(|s| *s > 0.0)
                        .unwrap_or_else(|| self.cruise()),
                    end_m_s: 0.0,
                    acc_rad_m: self.cfg.acc_rad_m,
                    yaw_rad: yaw_rad.or_else(|| guidance::leg_yaw_rad(&c.pos, &to_ned)),
                    seg: 0,
                    then: AfterFly::Hold,
                };
            }
        }
    }

    /// The mode last set.
    pub fn mode(&self) -> NavMode {
        self.mode
    }

    /// True once after the mission reached a NAV_RETURN_TO_LAUNCH item: the mission is
    /// complete and, as PX4 does, the caller hands over to AUTO.RTL.
    pub fn take_rtl_handover(&mut self) -> bool {
        std::mem::take(&mut self.rtl_handover)
    }

    /// Make item `seq` current (MISSION_SET_CURRENT); false when out of range. In a running
    /// mission the vehicle flies from where it is to that item. DO items held back by a
    /// CONDITION_DELAY are dropped.
    pub fn set_current(&mut self, seq: u16) -> bool {
        let i = usize::from(seq);
        if i >= self.items.len() {
            return false;
        }
        self.current = i;
        self.reached_sent = false;
        self.leg_from = None;
        self.deferred.clear();
        self.pending.push(Event::MissionCurrentChanged { seq });
        if self.mode == NavMode::Mission && self.state != MissionState::Paused {
            self.set_state(MissionState::Active);
            self.step = Step::Start;
        } else if self.state == MissionState::Complete {
            self.set_state(MissionState::NotStarted);
        }
        true
    }

    /// The current mission item (0-based).
    pub fn current(&self) -> u16 {
        self.current as u16
    }

    /// Set the simulated UTC clock: UTC = `unix_us` [µs since the UNIX epoch] + simulated
    /// time. Until it is set, simulated time 0 is the epoch itself. NAV_DELAY's
    /// time-of-day form waits on this clock.
    pub fn set_utc_start_us(&mut self, unix_us: u64) {
        self.utc_start_us = unix_us;
    }

    /// Mission progress.
    pub fn mission_state(&self) -> MissionState {
        self.state
    }

    /// Report the land detector's verdict (the commander calls this on every change).
    pub fn set_landed(&mut self, landed: bool) {
        self.on_ground = landed;
        self.touchdown_reported = landed;
    }

    /// Touchdowns come only from [`Navigator::set_landed`] (the commander's thrust-based
    /// land detector) when `on`; otherwise the navigator also counts a still vehicle that
    /// has descended as landed (enough for a kinematic stand-in, fooled by gust lulls).
    pub fn set_external_land_detector(&mut self, on: bool) {
        self.land_detector_external = on;
    }

    /// True once a landing (Land, RTL, a mission's LAND/RTL item) has touched down.
    pub fn finished_landing(&self) -> bool {
        self.finished_landing
    }

    /// True once Takeoff mode has reached its altitude.
    pub fn takeoff_done(&self) -> bool {
        self.takeoff_done
    }

    /// `MIS_DIST_1WP`: refuse a mission whose first item with a position is farther than
    /// the parameter from the vehicle (0 disables the check).
    pub fn check_first_waypoint(
        &self,
        est: &StateEstimate,
        frame: &LocalFrame,
    ) -> Result<(), String> {
        if self.cfg.dist_1wp_m <= 0.0 {
            return Ok(());
        }
        let Some((lat, lon)) = self.items.iter().find_map(MissionItem::target_lat_lon_deg) else {
            return Ok(());
        };
        let p = frame.to_ned(&GeoPoint {
            lat_deg: lat,
            lon_deg: lon,
            alt_amsl_m: frame.home().alt_amsl_m,
        });
        let d = (p - est.pos_ned_m).xy().norm();
        if d > self.cfg.dist_1wp_m {
            return Err(format!(
                "first waypoint is {d:.0} m away, farther than MIS_DIST_1WP {:.0} m",
                self.cfg.dist_1wp_m
            ));
        }
        Ok(())
    }

    /// One navigation tick: the task for the controller; events are appended to `events`.
    pub fn update(
        &mut self,
        est: &StateEstimate,
        frame: &LocalFrame,
        now_us: u64,
        events: &mut Vec<Event>,
    ) -> FlightTask {
        let c = Ctx::new(est, frame, now_us, self.utc_start_us);
        let task = self.run(&c);
        events.append(&mut self.pending);
        task
    }

    fn set_state(&mut self, s: MissionState) {
        if self.state != s {
            self.state = s;
            self.pending.push(Event::MissionStateChanged(s));
        }
    }

    fn text(&mut self, severity: u8, text: String) {
        self.pending.push(Event::Text { severity, text });
    }

    /// A climb from where the vehicle is to `alt_amsl_m`.
    fn climb_to(&self, c: &Ctx, alt_amsl_m: f64, yaw_rad: Option<f64>, then: AfterClimb) -> Step {
        let to = GeoPoint {
            alt_amsl_m,
            ..c.geo
        };
        let from_ground = self.on_ground || c.alt_rel_m() < 1.0;
        Step::Climb {
            from: c.geo,
            to,
            yaw_rad,
            from_ground,
            then,
        }
    }

    fn start_land(&mut self, c: &Ctx, at: Option<(f64, f64)>) {
        self.touchdown_reported = false;
        self.still_since_us = None;
        match at {
            Some((lat_deg, lon_deg)) => {
                let to = GeoPoint {
                    lat_deg,
                    lon_deg,
                    alt_amsl_m: c.geo.alt_amsl_m,
                };
                let to_ned = c.frame.to_ned(&to);
                self.step = Step::Fly {
                    from: c.geo,
                    to,
                    cruise_m_s: self.cruise(),
                    end_m_s: 0.0,
                    acc_rad_m: self.cfg.acc_rad_m,
                    yaw_rad: guidance::leg_yaw_rad(&c.pos, &to_ned),
                    seg: 0,
                    then: AfterFly::Land,
                };
            }
            None => {
                self.step = Step::Landing {
                    at: c.geo,
                    start_alt_amsl_m: c.geo.alt_amsl_m,
                }
            }
        }
    }

    /// RTL from anywhere: climb to the return altitude of PX4's cone rule (`rtl_cone.rs`;
    /// no climb when higher already or above home), fly home, descend to
    /// `RTL_DESCEND_ALT`, land.
    fn start_rtl(&mut self, c: &Ctx) {
        self.touchdown_reported = false;
        self.still_since_us = None;
        let home = c.frame.home();
        let dist_h = c.pos.xy().norm();
        let rule = rtl_cone::ConeRule {
            return_alt_m: self.cfg.rtl_return_alt_m,
            cone_half_angle_deg: self.cfg.rtl_cone_ang_deg,
            min_dist_m: self.cfg.rtl_min_dist_m,
            acc_rad_m: self.cfg.acc_rad_m,
        };
        let ret_h = rule.return_height_m(dist_h, c.alt_rel_m());
        let ret_alt = home.alt_amsl_m + ret_h;
        if dist_h > self.cfg.acc_rad_m {
            self.text(
                6,
                format!("RTL: start return at {ret_h:.0} m above home ({dist_h:.0} m away)"),
            );
        }
        if dist_h <= self.cfg.acc_rad_m {
            let above = GeoPoint {
                alt_amsl_m: c.geo.alt_amsl_m,
                ..home
            };
            self.step = self.rtl_descend(c, above);
        } else if c.geo.alt_amsl_m < ret_alt - self.cfg.alt_rad_m {
            self.step = self.climb_to(c, ret_alt, None, AfterClimb::Rtl);
        } else {
            self.step = self.rtl_return(c, c.geo);
        }
    }

    /// RTL leg home at `from`'s altitude.
    fn rtl_return(&self, c: &Ctx, from: GeoPoint) -> Step {
        let home = c.frame.home();
        let to = GeoPoint {
            alt_amsl_m: from.alt_amsl_m,
            ..home
        };
        let (f, t) = (c.frame.to_ned(&from), c.frame.to_ned(&to));
        Step::Fly {
            from,
            to,
            cruise_m_s: self.cruise(),
            end_m_s: 0.0,
            acc_rad_m: self.cfg.acc_rad_m,
            yaw_rad: guidance::leg_yaw_rad(&f, &t),
            seg: 0,
            then: AfterFly::RtlHome,
        }
    }

    /// RTL above home at `at`: descend to `RTL_DESCEND_ALT` when higher, else land.
    fn rtl_descend(&self, c: &Ctx, at: GeoPoint) -> Step {
        let home = c.frame.home();
        let descend_alt = home.alt_amsl_m + self.cfg.rtl_descend_alt_m;
        if at.alt_amsl_m > descend_alt + self.cfg.alt_rad_m {
            Step::Fly {
                from: at,
                to: GeoPoint {
                    alt_amsl_m: descend_alt,
                    ..home
                },
                // A vertical leg: flown at the descent speed (`leg_speed_m_s`).
                cruise_m_s: self.cruise(),
                end_m_s: 0.0,
                acc_rad_m: self.cfg.acc_rad_m,
                yaw_rad: None,
                seg: 0,
                then: AfterFly::RtlDescended,
            }
        } else {
            Step::Landing {
                at: GeoPoint {
                    alt_amsl_m: at.alt_amsl_m,
                    ..home
                },
                start_alt_amsl_m: c.geo.alt_amsl_m,
            }
        }
    }

    /// True for items this navigator treats as a place to fly through.
    fn is_waypoint_like(it: &MissionItem) -> bool {
        matches!(
            it.command,
            cmd::NAV_WAYPOINT | cmd::NAV_LOITER_TIME | cmd::NAV_LOITER_UNLIM
        )
    }
}

#[cfg(test)]
mod tests;
