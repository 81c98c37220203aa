//! The autopilot: everything that would run on the flight-controller board.
//!
//! It sees the world only through sensor samples (turned into a [`StateEstimate`] by the
//! estimator) and the airframe geometry, and it outputs normalised motor commands.
//! Inbound requests arrive as [`command::Command`] / [`command::Setpoint`] values, already
//! translated from MAVLink by the link; outbound state leaves as [`status::VehicleStatus`]
//! snapshots and [`status::Event`]s.

pub mod api;
pub mod calibration;
pub mod command;
pub mod commander;
pub mod control;
pub mod estimate;
pub mod estimator;
pub mod failsafe;
pub mod home_check;
pub mod mission;
pub mod navigator;
pub mod params;
pub mod power;
pub mod request;
pub mod sensor_checks;
pub mod status;
pub mod vehicle;

pub use estimate::StateEstimate;
