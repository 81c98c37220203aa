//! The world the vehicle flies in: the physical plant (seed papers 000-003).
//!
//! Everything here is SI, world NED (x north, y east, z down) and body FRD (x forward,
//! y right, z down). The seeds write ENU / Z-up; the conversion is made once, in
//! `docs/model.md`, and every formula here is already in NED/FRD.
//!
//! Nothing in this module knows about MAVLink or the autopilot.

pub mod airframe;
mod airframe_file;
mod airframe_json;
pub mod battery;
pub mod environment;
pub mod failures;
pub mod ground;
pub mod ground_effect;
pub mod inflow;
pub mod motor;
pub mod noise;
pub mod plant;
pub mod rigid_body;
pub mod rotor;
pub mod sensors;

pub use airframe::{Airframe, AirframeError, RotorGeometry};
pub use battery::BatteryStatus;
pub use environment::WindConfig;
pub use ground::GroundContact;
pub use plant::{Plant, PlantConfig};
pub use rigid_body::BodyState;
