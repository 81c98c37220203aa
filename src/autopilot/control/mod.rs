//! The on-board flight controller: a cascade position → velocity → attitude → rate →
//! mixer, fed by one [`FlightTask`] per tick.
//!
//! The navigator and commander only ever say *what* to fly (a [`FlightTask`]); the
//! controller decides *how*. Every value in a task is finite: the link and commander
//! refuse NaN/inf before a task is built.

pub mod task;

pub use task::FlightTask;
