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

use super::modes;
use super::ArduState;

/// Why a target was not used (sent once as STATUSTEXT).
pub type Ignored = String;

impl ArduState {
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
