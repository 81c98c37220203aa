//! Commands whose ArduCopter meaning differs from PX4's, answered as ArduCopter does:
//! DO_SET_MODE / SET_MODE with ArduCopter mode numbers, arming in the modes that allow
//! it with `PreArm:` / `Arm:` texts, NAV_TAKEOFF in GUIDED with param 7 above home,
//! CONDITION_YAW, and DO_REPOSITION / MISSION_START switching to GUIDED / AUTO.
//! Every other command takes the common path (`link::commands`).
//!
//! Results: ArduPilot answers a failed arm or take-off with MAV_RESULT_FAILED; a mode it
//! does not have is UNSUPPORTED here, a mode refused in this state DENIED, each with a
//! STATUSTEXT.

use mavlink::dialects::common::MavResult;

use crate::autopilot::api::VehicleApi;
use crate::autopilot::command::{Command, CommandResult};
use crate::autopilot::status::LandedState;

use super::super::commands::{self as common, id, Action, CmdIn, FORCE_MAGIC};
use super::modes::{self, Lookup};
use super::ArduState;

/// MAV_CMD_CONDITION_YAW.
pub const CONDITION_YAW: u16 = 115;

/// An answer: result and the STATUSTEXT to send with it.
pub type Answer = (MavResult, Option<String>);

fn failed(text: impl Into<String>) -> Answer {
    (MavResult::MAV_RESULT_FAILED, Some(text.into()))
}

/// "Arming denied: no GPS fix yet" → "no GPS fix yet": the reason without PX4's prefix.
fn reason(text: &str) -> &str {
    text.split_once(": ").map_or(text, |(_, r)| r)
}

fn capitalised(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().chain(c).collect())
        .unwrap_or_default()
}

impl ArduState {
    /// Serve `c` if ArduCopter gives it its own meaning; `None` = the common path.
    pub fn serve_command(&mut self, c: &CmdIn, v: &mut impl VehicleApi) -> Option<Answer> {
        Some(match c.id {
            id::DO_SET_MODE => {
                let base = c.p[0];
                if !base.is_finite() || (base as u32) & 1 == 0 {
                    return Some((
                        MavResult::MAV_RESULT_UNSUPPORTED,
                        Some("Only custom (ArduCopter) modes are supported".into()),
                    ));
                }
                let num = c.p[1];
                if !(num.is_finite() && num >= 0.0 && num.fract() == 0.0 && num < 256.0) {
                    return Some((
                        MavResult::MAV_RESULT_DENIED,
                        Some("Mode number must be an integer 0..255".into()),
                    ));
                }
                self.set_mode(num as u32, v)
            }
            id::COMPONENT_ARM_DISARM if c.p[0] == 1.0 => self.arm(c.p[1] == FORCE_MAGIC, v),
            id::NAV_TAKEOFF => self.takeoff(c.p[6], v),
            // ArduCopter's COMMAND_LONG NAV_LAND only selects LAND (here, below the
            // vehicle): it reads no location, so MAVSDK's zero-filled params 5/6
            // (MAVSDK sends 0 for unused params to ArduPilot) mean nothing.
            id::NAV_LAND if c.int.is_none() => self.set_mode(modes::LAND, v),
            CONDITION_YAW => self.condition_yaw(c, v),
            id::DO_REPOSITION => self.then_select(c, modes::GUIDED, v),
            id::MISSION_START | id::DO_SET_MISSION_CURRENT => {
                // Item numbers count ArduPilot's home as item 0.
                let mut c = *c;
                if c.p[0].is_finite() && c.p[0] >= 1.0 {
                    c.p[0] -= 1.0;
                }
                let select = if c.id == id::MISSION_START {
                    modes::AUTO
                } else {
                    self.mode_number(v.status())
                };
                self.then_select(&c, select, v)
            }
            _ => return None,
        })
    }

    /// Select ArduCopter mode `num` (DO_SET_MODE param 2, SET_MODE custom_mode).
    pub fn set_mode(&mut self, num: u32, v: &mut impl VehicleApi) -> Answer {
        let name = modes::name(num);
        let mode = match modes::lookup(num) {
            Lookup::Served(m) => m,
            Lookup::NotServed => {
                return (
                    MavResult::MAV_RESULT_UNSUPPORTED,
                    Some(format!("Mode change to {name} failed: not available here")),
                )
            }
            Lookup::Unknown => {
                return (
                    MavResult::MAV_RESULT_UNSUPPORTED,
                    Some(format!("No such mode {num}")),
                )
            }
        };
        match v.command(Command::SetMode(mode)) {
            CommandResult::Accepted => {
                self.modes.select(num);
                (MavResult::MAV_RESULT_ACCEPTED, None)
            }
            r => {
                let (res, t) = common::map_result(&r);
                let why = t.map_or_else(|| "not possible now".to_string(), |t| reason(t).into());
                (res, Some(format!("Mode change to {name} failed: {why}")))
            }
        }
    }

    /// Arm, if the reported mode allows it (ArduCopter's `Mode::allows_arming`), else
    /// "Arm: Mode not armable"; the autopilot's own checks answer as "PreArm: …".
    fn arm(&mut self, force: bool, v: &mut impl VehicleApi) -> Answer {
        if v.status().armed {
            return (MavResult::MAV_RESULT_ACCEPTED, None);
        }
        let num = self.mode_number(v.status());
        if !force && !modes::allows_arming(num) {
            return failed("Arm: Mode not armable");
        }
        match v.command(Command::Arm { force }) {
            CommandResult::Accepted => (MavResult::MAV_RESULT_ACCEPTED, None),
            r => {
                let t = common::map_result(&r).1.unwrap_or("check failed");
                let why = reason(t);
                if why.starts_with("throttle") {
                    failed("Arm: Throttle too high")
                } else {
                    failed(format!("PreArm: {}", capitalised(why)))
                }
            }
        }
    }

    /// NAV_TAKEOFF the ArduCopter way: in GUIDED, armed and landed; param 7 is the
    /// altitude above home [m] (a COMMAND_LONG has no frame; ArduCopter reads it as
    /// relative). The vehicle climbs, then holds, and stays in GUIDED.
    fn takeoff(&mut self, alt_rel_m: f32, v: &mut impl VehicleApi) -> Answer {
        let s = v.status();
        let num = self.mode_number(s);
        if num != modes::GUIDED {
            return failed(format!("Takeoff: not in GUIDED (in {})", modes::name(num)));
        }
        if !s.armed {
            return failed("Takeoff: vehicle not armed");
        }
        if s.landed != LandedState::OnGround {
            return failed("Takeoff: already flying");
        }
        let Some(home) = s.home else {
            return failed("Takeoff: home not set");
        };
        if !alt_rel_m.is_finite() {
            return failed("Takeoff: altitude must be a finite number");
        }
        let cmd = Command::Takeoff {
            alt_amsl_m: Some(home.alt_amsl_m + f64::from(alt_rel_m)),
            yaw_rad: None,
        };
        match v.command(cmd) {
            CommandResult::Accepted => {
                self.modes.select(modes::GUIDED);
                (MavResult::MAV_RESULT_ACCEPTED, None)
            }
            r => {
                let t = common::map_result(&r).1.unwrap_or("refused");
                failed(format!("Takeoff: {}", reason(t)))
            }
        }
    }

    /// CONDITION_YAW: param 1 angle [deg], 3 direction (−1 ccw, 1 cw, 0 shortest),
    /// 4 relative (1) or absolute (0). Served in GUIDED while flying, by holding the
    /// present position with the new heading.
    fn condition_yaw(&mut self, c: &CmdIn, v: &mut impl VehicleApi) -> Answer {
        let s = v.status();
        if self.mode_number(s) != modes::GUIDED {
            return (
                MavResult::MAV_RESULT_DENIED,
                Some("CONDITION_YAW: only served in GUIDED".into()),
            );
        }
        let (angle, dir, rel) = (c.p[0], c.p[2], c.p[3]);
        if !(angle.is_finite() && (0.0..=360.0).contains(&angle)) {
            return (
                MavResult::MAV_RESULT_DENIED,
                Some("CONDITION_YAW: angle must be 0..360 deg".into()),
            );
        }
        let yaw_now = s.att.euler_angles().2;
        let target = if rel == 1.0 {
            let sign = if dir < 0.0 { -1.0 } else { 1.0 };
            yaw_now + sign * f64::from(angle).to_radians()
        } else {
            f64::from(angle).to_radians()
        };
        let target = target.rem_euclid(std::f64::consts::TAU);
        let cmd = Command::Reposition {
            lat_deg: None,
            lon_deg: None,
            alt_amsl_m: None,
            speed_m_s: None,
            yaw_rad: Some(target),
        };
        match v.command(cmd) {
            CommandResult::Accepted => (MavResult::MAV_RESULT_ACCEPTED, None),
            r => {
                let (res, t) = common::map_result(&r);
                (res, t.map(str::to_owned))
            }
        }
    }

    /// The common translation of `c`; on success the reported mode becomes `num`
    /// (ArduCopter's DO_REPOSITION flies in GUIDED, MISSION_START in AUTO).
    fn then_select(&mut self, c: &CmdIn, num: u32, v: &mut impl VehicleApi) -> Answer {
        let cmd = match common::translate(c, v.status()) {
            Ok(Action::Vehicle(cmd)) => cmd,
            Ok(_) => return (MavResult::MAV_RESULT_UNSUPPORTED, None),
            Err(refusal) => return refusal,
        };
        match v.command(cmd) {
            CommandResult::Accepted => {
                self.modes.select(num);
                (MavResult::MAV_RESULT_ACCEPTED, None)
            }
            r => {
                let (res, t) = common::map_result(&r);
                (res, t.map(str::to_owned))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texts_lose_the_px4_prefix() {
        assert_eq!(reason("Arming denied: no GPS fix yet"), "no GPS fix yet");
        assert_eq!(capitalised("no GPS fix yet"), "No GPS fix yet");
        assert_eq!(reason("plain"), "plain");
    }
}
