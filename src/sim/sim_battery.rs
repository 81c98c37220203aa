//! PX4 SITL's battery-simulator parameters, `SIM_BAT_DRAIN` and `SIM_BAT_MIN_PCT`: a
//! property of the simulated world (PX4 declares them in its simulator module), handed
//! by [`super::vehicle::SimVehicle`] to the plant whenever the parameter store changes.
//! The autopilot stores them (so MAVLink can set them) but never reads them.
//!
//! PX4's default SIM_BAT_DRAIN is 60 s, i.e. every PX4 SITL flight drains its battery in a
//! minute down to SIM_BAT_MIN_PCT. Here the default is 0 = off: the physical pack model
//! (seed 002 §2.3, charge counted from the motors' current) keeps flying as before, and a
//! test opts in by setting SIM_BAT_DRAIN > 0, which gives PX4 SITL's behaviour.

use crate::autopilot::params::{ParamDef, ParamKind, ParamStore};
use crate::world::battery::SimDrain;

/// The simulator's battery parameters.
pub const PARAMS: &[ParamDef] = &[
    ParamDef {
        name: "SIM_BAT_DRAIN",
        kind: ParamKind::Float,
        default: 0.0,
        min: 0.0,
        max: 86_400.0,
        unit: "s",
        description: "Simulated battery: drain from full to empty in this time while armed (PX4 SITL; full again when disarmed); 0 = physical battery model (default; PX4's is 60)",
    },
    ParamDef {
        name: "SIM_BAT_MIN_PCT",
        kind: ParamKind::Float,
        default: 50.0,
        min: 0.0,
        max: 100.0,
        unit: "%",
        description: "Simulated battery: lowest charge SIM_BAT_DRAIN drains to",
    },
];

/// The drain `p` asks for (`None` = the physical pack).
pub fn sim_drain(p: &ParamStore) -> Option<SimDrain> {
    let drain_s = p.get("SIM_BAT_DRAIN");
    (drain_s > 0.0).then(|| SimDrain {
        drain_s,
        min_soc: (p.get("SIM_BAT_MIN_PCT") / 100.0).clamp(0.0, 1.0),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_the_physical_pack_and_a_drain_carries_the_floor() {
        let mut p = ParamStore::default();
        assert_eq!(sim_drain(&p), None);
        p.set("SIM_BAT_DRAIN", 60.0).unwrap();
        assert_eq!(
            sim_drain(&p),
            Some(SimDrain {
                drain_s: 60.0,
                min_soc: 0.5
            })
        );
        p.set("SIM_BAT_MIN_PCT", 0.0).unwrap();
        assert_eq!(sim_drain(&p).unwrap().min_soc, 0.0);
        assert!(p.set("SIM_BAT_DRAIN", -1.0).is_err());
    }
}
