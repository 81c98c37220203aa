//! Missions: items and their validation, the mission store, and the mission files
//! (QGroundControl `.plan`, QGC WPL 110).

pub mod cmd;
pub mod delay;
pub mod fence;
pub mod file;
pub mod item;
pub mod rally;
pub mod sequence;
pub mod summary;
pub mod validate;

pub use file::{load, save, MissionFile, MissionFileError};
pub use item::{ItemError, ItemErrorKind, MissionFrame, MissionItem};
pub use validate::{validate_item, validate_mission};

/// The two mission types beside the mission itself (MAVLink FENCE 1 and RALLY 2).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlanKind {
    Fence,
    Rally,
}
