//! Simulated time, pacing, the vehicles and their links.
pub mod openloop;
