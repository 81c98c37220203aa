//! # quadsitl — a MAVLink software-in-the-loop quadrotor
//!
//! The crate has two halves joined by the simulation runner, as a real SITL does:
//!
//! ```text
//!  link (UDP, MAVLink)  ──commands/setpoints──▶  autopilot (commander, params, mission,
//!        ▲                                        navigator, control, estimator)
//!        │ status/events                                    │ motor commands [0..1]
//!        │                                                  ▼
//!  sim (clock, runner) ◀──sensor samples──  world (airframe, rotors, motors, battery,
//!                                                  aero, environment, rigid body, sensors)
//! ```
//!
//! * [`world`] is the plant: seed-paper physics, SI units, world NED / body FRD. It knows
//!   nothing of MAVLink or of the autopilot.
//! * [`autopilot`] is everything that would run on the flight-controller board. It sees
//!   the world only through sensor samples and the airframe geometry.
//! * [`link`] is the only place MAVLink types exist; it translates them into the
//!   autopilot's own command, setpoint and status types.
//! * [`sim`] owns simulated time, pacing (`--speedup`), the vehicles and their links.
//! * [`geo`] is the one place for WGS84 ↔ local NED conversion.
//!
//! Dependencies point down only: `cli → sim → link → autopilot → world`.

pub mod autopilot;
pub mod campaign;
pub mod geo;
pub mod link;
pub mod sim;
pub mod world;

/// Standard gravity [m/s²].
pub const GRAVITY_M_S2: f64 = 9.80665;

/// 3-vector of `f64` (nalgebra), the one vector type used across the crate.
pub type Vec3 = nalgebra::Vector3<f64>;
/// Unit quaternion. Attitude quaternions rotate body FRD vectors into world NED.
pub type Quat = nalgebra::UnitQuaternion<f64>;
/// 3x3 matrix of `f64`.
pub type Mat3 = nalgebra::Matrix3<f64>;
