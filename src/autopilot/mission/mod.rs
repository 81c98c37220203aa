//! Missions: items and their validation, the mission store, and the mission files
//! (QGroundControl `.plan`, QGC WPL 110).

pub mod item;

pub use item::{ItemError, ItemErrorKind, MissionFrame, MissionItem};
