//! GUIDED targets the ArduCopter way: SET_POSITION_TARGET_LOCAL_NED / _GLOBAL_INT (type
//! mask and frames translated by `link::setpoint`) and SET_ATTITUDE_TARGET, served only
//! while the reported mode is GUIDED (ArduCopter ignores them elsewhere).
//!
//! - A position-only target persists, as ArduCopter's does: it becomes a reposition (fly
//!   there, hold there) and needs no stream.
//! - Velocity, acceleration and attitude targets are streamed setpoints (the offboard
//!   path); when they stop the vehicle holds where it is and stays in GUIDED
//!   (ArduCopter stops after 3 s; here after COM_OF_LOSS_T, 0.5 s by default).

use crate::autopilot::api::VehicleApi;
use crate::autopilot::command::{Command, CommandResult, Setpoint};
use crate::autopilot::status::{FlightMode, LandedState};

use mavlink::dialects::common::MavMissionResult;

use super::super::mission::WireItem;
use super::modes;
use super::ArduState;

/// Why a target was not used (sent once as STATUSTEXT).
pub type Ignored = String;

impl ArduState {
    /// A "fly to here" item (MISSION_ITEM current = 2): in GUIDED while flying, go to
    /// x/y at z (frame GLOBAL 0/5 AMSL, GLOBAL_RELATIVE_ALT 3/6 above home) and hold.
    pub fn guided_item(
        &mut self,
        w: &WireItem,
        v: &mut impl VehicleApi,
    ) -> Result<(), (MavMissionResult, String)> {
        let s = v.status();
        let num = self.mode_number(s);
        let err = |r, t: &str| Err((r, t.to_string()));
        if num != modes::GUIDED {
            return err(
                MavMissionResult::MAV_MISSION_ERROR,
                "Guided item ignored: not in GUIDED",
            );
        }
        if !s.armed || s.landed == LandedState::OnGround {
            return err(
                MavMissionResult::MAV_MISSION_ERROR,
                "Guided item ignored: vehicle not flying",
            );
        }
        let Some(home) = s.home else {
            return err(
                MavMissionResult::MAV_MISSION_ERROR,
                "Guided item: no home yet",
            );
        };
        let alt = match w.frame {
            0 | 5 => f64::from(w.z),
            3 | 6 => home.alt_amsl_m + f64::from(w.z),
            _ => {
                return err(
                    MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME,
                    "Guided item: frame not supported",
                )
            }
        };
        let ok = |x: f64, r: f64| x.is_finite() && x.abs() <= r;
        if !(ok(w.x_deg, 90.0) && ok(w.y_deg, 180.0) && alt.is_finite()) {
            return err(
                MavMissionResult::MAV_MISSION_INVALID,
                "Guided item: position out of range",
            );
        }
        let cmd = Command::Reposition {
            lat_deg: Some(w.x_deg),
            lon_deg: Some(w.y_deg),
            alt_amsl_m: Some(alt),
            speed_m_s: None,
            yaw_rad: None,
        };
        match v.command(cmd) {
            CommandResult::Accepted => Ok(()),
            r => Err((
                MavMissionResult::MAV_MISSION_DENIED,
                format!("Guided item refused: {r:?}"),
            )),
        }
    }

    /// Use a GUIDED target.
    pub fn guided_target(
        &mut self,
        sp: Setpoint,
        now_us: u64,
        v: &mut impl VehicleApi,
    ) -> Result<(), Ignored> {
        let s = v.status();
        let num = self.mode_number(s);
        if num != modes::GUIDED {
            return Err(format!(
                "Target ignored: not in GUIDED (in {})",
                modes::name(num)
            ));
        }
        if !s.armed || s.landed == LandedState::OnGround {
            return Err("Target ignored: vehicle not flying (take off first)".into());
        }
        if let Setpoint::Trajectory(t) = &sp {
            if let (Some(pos), None, None, Some(home)) =
                (t.pos_ned_m, t.vel_ned_m_s, t.accel_ned_m_s2, s.home)
            {
                let target = crate::geo::LocalFrame::new(home).to_geo(&pos);
                let cmd = Command::Reposition {
                    lat_deg: Some(target.lat_deg),
                    lon_deg: Some(target.lon_deg),
                    alt_amsl_m: Some(target.alt_amsl_m),
                    speed_m_s: None,
                    yaw_rad: t.yaw_rad,
                };
                return match v.command(cmd) {
                    CommandResult::Accepted => Ok(()),
                    r => Err(format!("Target refused: {r:?}")),
                };
            }
        }
        v.setpoint(sp, now_us);
        if v.status().mode != FlightMode::Offboard {
            if let r @ (CommandResult::Denied(_)
            | CommandResult::TemporarilyRejected(_)
            | CommandResult::Failed(_)
            | CommandResult::Unsupported) = v.command(Command::SetMode(FlightMode::Offboard))
            {
                return Err(format!("Target refused: {r:?}"));
            }
        }
        Ok(())
    }
}
