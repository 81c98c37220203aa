//! Missions: items and their validation, the mission store, and the mission files
//! (QGroundControl `.plan`, QGC WPL 110).

pub mod cmd;
pub mod delay;
pub mod file;
pub mod item;
pub mod sequence;
pub mod summary;
pub mod validate;

pub use file::{load, save, MissionFile, MissionFileError};
pub use item::{ItemError, ItemErrorKind, MissionFrame, MissionItem};
pub use validate::{validate_item, validate_mission};
