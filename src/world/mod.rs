//! The world the vehicle flies in: the physical plant (seed papers 000-003).
//!
//! Everything here is SI, world NED (x north, y east, z down) and body FRD (x forward,
//! y right, z down). The seeds write ENU / Z-up; the conversion is made once, in
//! `docs/model.md`, and every formula here is already in NED/FRD.
//!
//! Nothing in this module knows about MAVLink or the autopilot.
