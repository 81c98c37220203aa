//! Mission items: what each one does when it becomes current, and moving on.

use super::{guidance, AfterClimb, AfterFly, Ctx, Navigator, Step};
use crate::autopilot::command::GeoPoint;
use crate::autopilot::mission::delay::{utc_hms, NavDelay};
use crate::autopilot::mission::sequence::Jump;
use crate::autopilot::mission::{cmd, MissionItem};
use crate::autopilot::status::{Event, MissionState};

/// MAV_SEVERITY_INFO.
const INFO: u8 = 6;
/// MAV_SEVERITY_WARNING.
const WARNING: u8 = 4;

impl Navigator {
    /// Send MISSION_ITEM_REACHED for the current item (once per visit). A NAV item first
    /// ends the DO items a CONDITION_DELAY still holds back (run if due, else skipped).
    pub(super) fn reached(&mut self, c: &Ctx) {
        if !self.reached_sent {
            if self.current_is_nav() {
                self.finish_deferred(c);
            }
            self.reached_sent = true;
            self.pending.push(Event::MissionItemReached {
                seq: self.current as u16,
            });
        }
    }

    fn current_is_nav(&self) -> bool {
        self.items
            .get(self.current)
            .and_then(|it| cmd::kind(it.command))
            == Some(cmd::ItemKind::Nav)
    }

    /// The current item is done: reached, then the next (following DO_JUMP), or complete.
    pub(super) fn advance(&mut self, c: &Ctx) {
        self.reached(c);
        let next = match self.jumps.reach(&self.items, self.current) {
            Jump::To(t) => t,
            Jump::Done => self.current + 1,
        };
        self.reached_sent = false;
        if next >= self.items.len() {
            // Mission over without LAND/RTL: hold at the last place flown to.
            let at = self.leg_from.unwrap_or(c.geo);
            self.step = Step::Hold { at, yaw_rad: None };
            self.set_state(MissionState::Complete);
            self.reached_sent = true;
            return;
        }
        self.current = next;
        self.pending
            .push(Event::MissionCurrentChanged { seq: next as u16 });
        self.step = Step::Start;
    }

    /// The item's own position [deg, deg, m AMSL] (altitude unset = `alt_default`).
    fn item_point(c: &Ctx, it: &MissionItem, alt_default: f64) -> Option<GeoPoint> {
        let (lat_deg, lon_deg) = it.target_lat_lon_deg()?;
        let alt_amsl_m = it
            .alt_amsl_m(c.frame.home().alt_amsl_m)
            .unwrap_or(alt_default);
        Some(GeoPoint {
            lat_deg,
            lon_deg,
            alt_amsl_m,
        })
    }

    /// The place of the next item the vehicle will fly through without stopping, if the
    /// current item is passed at speed (look-ahead across DO and CONDITION items, which
    /// do not stop the vehicle, and taken jumps).
    fn next_through_point(&self, c: &Ctx) -> Option<GeoPoint> {
        let mut i = self.current + 1;
        for _ in 0..64 {
            let it = self.items.get(i)?;
            match cmd::kind(it.command)? {
                cmd::ItemKind::Do if it.command == cmd::DO_JUMP => {
                    let target = it.param(1).unwrap_or(0.0) as usize;
                    let repeat = it.param(2).unwrap_or(0.0);
                    let taken = f64::from(self.jumps.taken(i));
                    i = if repeat < 0.0 || taken < repeat {
                        target
                    } else {
                        i + 1
                    };
                }
                cmd::ItemKind::Do | cmd::ItemKind::Condition => i += 1,
                cmd::ItemKind::Nav if Self::is_waypoint_like(it) => {
                    return Self::item_point(c, it, c.geo.alt_amsl_m);
                }
                cmd::ItemKind::Nav => return None,
            }
        }
        None
    }

    /// Begin the current item.
    pub(super) fn begin_item(&mut self, c: &Ctx) {
        let Some(it) = self.items.get(self.current).cloned() else {
            self.advance(c);
            return;
        };
        let kind = cmd::kind(it.command);
        let held_back = it.command == cmd::CONDITION_DELAY
            || (kind == Some(cmd::ItemKind::Do)
                && it.command != cmd::DO_JUMP
                && self.deferred.pending());
        if held_back {
            self.defer_current(c);
            return;
        }
        let home = c.frame.home();
        let yaw_rad = it.param(4).map(f64::to_radians);
        let from = self.leg_from.unwrap_or(c.geo);
        match it.command {
            cmd::NAV_WAYPOINT | cmd::NAV_LOITER_TIME | cmd::NAV_LOITER_UNLIM => {
                if self.on_ground && c.alt_rel_m() < self.cfg.takeoff_alt_m - self.cfg.alt_rad_m {
                    // Started on the ground: take off into the mission.
                    let alt = home.alt_amsl_m + self.cfg.takeoff_alt_m;
                    self.step = self.climb_to(c, alt, None, AfterClimb::Rebegin);
                    return;
                }
                let Some(to) = Self::item_point(c, &it, from.alt_amsl_m) else {
                    self.step = Step::Next;
                    return;
                };
                let hold_s = if it.command == cmd::NAV_LOITER_UNLIM {
                    0.0
                } else {
                    it.param(1).unwrap_or(0.0)
                };
                let acc_rad_m = match it.param(2) {
                    Some(r) if r > 0.0 && it.command == cmd::NAV_WAYPOINT => r,
                    _ => self.cfg.acc_rad_m,
                };
                let (f, t) = (c.frame.to_ned(&from), c.frame.to_ned(&to));
                let cruise = self.cruise();
                let mut end_m_s = 0.0;
                if it.command == cmd::NAV_WAYPOINT && hold_s <= 0.0 && it.autocontinue {
                    if let Some(next) = self.next_through_point(c) {
                        let n = c.frame.to_ned(&next);
                        end_m_s = guidance::corner_speed_m_s(
                            &(t - f),
                            &(n - t),
                            acc_rad_m,
                            0.5 * self.cfg.acc_hor_m_s2,
                            cruise,
                        );
                    }
                }
                self.step = Step::Fly {
                    from,
                    to,
                    cruise_m_s: cruise,
                    end_m_s,
                    acc_rad_m,
                    yaw_rad: yaw_rad.or_else(|| guidance::leg_yaw_rad(&f, &t)),
                    seg: 0,
                    then: AfterFly::Item {
                        hold_s,
                        forever: it.command == cmd::NAV_LOITER_UNLIM,
                    },
                };
            }
            cmd::NAV_TAKEOFF => {
                let alt = it
                    .alt_amsl_m(home.alt_amsl_m)
                    .unwrap_or(home.alt_amsl_m + self.cfg.takeoff_alt_m);
                let then_to = Self::item_point(c, &it, alt).map(|p| GeoPoint {
                    alt_amsl_m: alt,
                    ..p
                });
                self.step = self.climb_to(c, alt, yaw_rad, AfterClimb::TakeoffItem { then_to });
            }
            cmd::NAV_LAND => {
                let at = it.target_lat_lon_deg();
                self.start_land(c, at);
                if at.is_none() {
                    if let Some(p) = self.leg_from {
                        // Land in place: at the last waypoint when there is one.
                        self.step = Step::Landing {
                            at: p,
                            start_alt_amsl_m: c.geo.alt_amsl_m,
                        };
                    }
                }
            }
            cmd::NAV_RETURN_TO_LAUNCH => {
                // PX4: the mission ends here (item reached, mission finished) and the
                // vehicle hands over to AUTO.RTL; hold until the caller switches.
                self.reached(c);
                self.set_state(MissionState::Complete);
                self.rtl_handover = true;
                self.step = Step::HoldHere;
            }
            cmd::NAV_DELAY => {
                let at = self.leg_from.unwrap_or_else(|| {
                    c.frame.to_geo(&guidance::braking_point(
                        &c.pos,
                        &c.vel,
                        self.cfg.acc_hor_m_s2,
                    ))
                });
                let wait_us = self.nav_delay_us(c, &it);
                self.step = Step::Wait {
                    until_us: c.now_us.saturating_add(wait_us),
                    at,
                    yaw_rad: None,
                    then_next: true,
                };
            }
            cmd::DO_JUMP => self.step = Step::Next,
            _ => {
                self.do_item(c, &it);
                self.step = Step::Next;
            }
        }
    }

    /// [µs] how long a NAV_DELAY holds: param 1 seconds, or until the next UTC instant
    /// matching its time of day (said in a STATUSTEXT).
    fn nav_delay_us(&mut self, c: &Ctx, it: &MissionItem) -> u64 {
        match it.nav_delay() {
            Ok(NavDelay::For { delay_s }) => (delay_s.max(0.0) * 1e6) as u64,
            Ok(NavDelay::Until(t)) => {
                let wait_us = t.wait_us(c.utc_us);
                let (h, m, s) = utc_hms(c.utc_us.saturating_add(wait_us));
                self.text(
                    INFO,
                    format!(
                        "NAV_DELAY: holding until {h:02}:{m:02}:{s:02} UTC ({:.0} s)",
                        wait_us as f64 * 1e-6
                    ),
                );
                wait_us
            }
            // Refused by validation; nothing to wait for.
            Err(_) => 0,
        }
    }

    /// Carry out a DO item (at once, or when a CONDITION_DELAY lets it through).
    pub(super) fn do_item(&mut self, c: &Ctx, it: &MissionItem) {
        let home = c.frame.home();
        match it.command {
            cmd::DO_CHANGE_SPEED => self.change_speed(it),
            cmd::DO_SET_HOME => {
                let p = if it.param(1) == Some(1.0) {
                    Some(c.geo)
                } else {
                    match (it.param(5), it.param(6), it.alt_amsl_m(home.alt_amsl_m)) {
                        (Some(lat_deg), Some(lon_deg), Some(alt_amsl_m)) => Some(GeoPoint {
                            lat_deg,
                            lon_deg,
                            alt_amsl_m,
                        }),
                        _ => None,
                    }
                };
                let p = match p.map(|p| (p, crate::autopilot::home_check::check_home(&p, &c.geo))) {
                    Some((_, Err(why))) => {
                        self.text(WARNING, format!("DO_SET_HOME: {why}"));
                        None
                    }
                    Some((p, Ok(()))) => Some(p),
                    None => None,
                };
                if let Some(p) = p {
                    self.pending.push(Event::HomeChanged(p));
                    self.text(
                        INFO,
                        format!(
                            "DO_SET_HOME: home {:.7}, {:.7}, {:.1} m AMSL",
                            p.lat_deg, p.lon_deg, p.alt_amsl_m
                        ),
                    );
                }
            }
            cmd::DO_JUMP => {}
            _ => {
                let t = payload_text(it);
                self.text(INFO, t);
            }
        }
    }
}

/// What a payload item would have made a payload do (this vehicle carries none).
fn payload_text(it: &MissionItem) -> String {
    let p = |n| it.param(n).unwrap_or(0.0);
    let what = match it.command {
        cmd::DO_MOUNT_CONTROL => {
            format!("gimbal to pitch {}°, roll {}°, yaw {}°", p(1), p(2), p(3))
        }
        cmd::DO_SET_CAM_TRIGG_DIST if p(1) > 0.0 => format!("camera triggers every {} m", p(1)),
        cmd::DO_SET_CAM_TRIGG_DIST => "camera distance triggering off".to_string(),
        cmd::DO_GIMBAL_MANAGER_PITCHYAW => format!("gimbal to pitch {}°, yaw {}°", p(1), p(2)),
        cmd::DO_GIMBAL_MANAGER_CONFIGURE => "gimbal manager configured".to_string(),
        cmd::IMAGE_START_CAPTURE => format!("camera takes {} images every {} s", p(3), p(2)),
        cmd::IMAGE_STOP_CAPTURE => "camera stops capturing".to_string(),
        cmd::VIDEO_START_CAPTURE => "video recording starts".to_string(),
        cmd::VIDEO_STOP_CAPTURE => "video recording stops".to_string(),
        _ => "nothing".to_string(),
    };
    format!("{}: {what} (no payload fitted)", it.command_name())
}
