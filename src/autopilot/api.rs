//! The interface the link drives a vehicle through. The autopilot implements it; the
//! link's tests implement it with a fake. No MAVLink types cross it.

use crate::autopilot::command::{Command, CommandResult, Setpoint};
use crate::autopilot::mission::{ItemError, MissionItem};
use crate::autopilot::params::{ParamError, ParamStore};
use crate::autopilot::status::{Event, VehicleStatus};

/// What the link may ask of a vehicle. Every call is made at the simulated instant the
/// message is handled, from the simulation thread.
pub trait VehicleApi {
    /// Carry out (or refuse) a command. Exactly one result per call.
    fn command(&mut self, cmd: Command) -> CommandResult;
    /// Accept a streamed setpoint (offboard or manual), stamped `now_us` [µs sim time].
    fn setpoint(&mut self, sp: Setpoint, now_us: u64);
    /// The parameter table.
    fn params(&self) -> &ParamStore;
    /// Set a parameter (checked; not applied when invalid). Takes effect at once.
    fn set_param(&mut self, name: &str, value: f64) -> Result<usize, ParamError>;
    /// The stored mission.
    fn mission(&self) -> &[MissionItem];
    /// Replace the stored mission with a complete upload. Validates the whole mission
    /// (items and cross-references) first; on error the stored mission is untouched and
    /// the error names the item index.
    fn replace_mission(&mut self, items: Vec<MissionItem>) -> Result<(), (u16, ItemError)>;
    /// Clear the stored mission.
    fn clear_mission(&mut self);
    /// Validate one item on its own (used per item during an upload).
    fn validate_item(&self, item: &MissionItem) -> Result<(), ItemError>;
    /// The current status snapshot.
    fn status(&self) -> &VehicleStatus;
    /// Take the events raised since the last call, oldest first.
    fn take_events(&mut self) -> Vec<Event>;
    /// A HEARTBEAT from a ground station (MAV_TYPE_GCS, any link) arrived at `now_us`
    /// [µs sim time]; the datalink-loss failsafe times out on these.
    fn gcs_heartbeat(&mut self, _now_us: u64) {}
}
