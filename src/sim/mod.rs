//! Simulated time, pacing, the vehicles and their links.
//!
//! * [`clock`]: the one simulation clock (integer µs) and the pacer (`--speedup`).
//! * [`vehicle`]: one vehicle = plant + sensors + autopilot (+ link), stepped together.
//! * [`runner`]: `run` — N vehicles on all cores, serving MAVLink.
//! * [`fly`]: `fly` — a mission flown headless, with a report.
//! * [`bench`]: `bench` — the simulation's own speed.
//! * [`openloop`]: the seed papers' open-loop experiment.

pub mod bench;
pub mod clock;
pub mod config;
pub mod fly;
pub mod openloop;
pub mod runner;
pub mod sim_battery;
pub mod vehicle;
