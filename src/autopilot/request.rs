//! The autopilot's outbox to the simulated world. PX4's failure injection publishes a
//! command the simulator modules act on; here the autopilot checks and answers
//! MAV_CMD_INJECT_FAILURE and queues the request, and the simulation
//! (`sim::vehicle::SimVehicle::step`) drains the queue and breaks the part. Nothing
//! comes back: the autopilot learns of the failure only through its sensors.

use crate::autopilot::command::CommandResult;
use crate::autopilot::vehicle::{severity, Autopilot};
use crate::world::failures::{self, FailureRequest, FailureType, FailureUnit};

/// Motors on this airframe (the mixer drives four).
const MOTORS: usize = 4;

/// A request to the simulated world.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WorldRequest {
    /// Fail or restore a part.
    Failure(FailureRequest),
}

/// Human name of a unit (STATUSTEXT).
pub fn unit_name(u: FailureUnit) -> &'static str {
    match u {
        FailureUnit::Gyro => "gyro",
        FailureUnit::Accel => "accel",
        FailureUnit::Mag => "mag",
        FailureUnit::Baro => "baro",
        FailureUnit::Gps => "GPS",
        FailureUnit::Battery => "battery",
        FailureUnit::Motor => "motor",
        FailureUnit::RcSignal => "RC signal",
        FailureUnit::MavlinkSignal => "MAVLink signal",
    }
}

/// Human name of a failure type (STATUSTEXT).
pub fn type_name(t: FailureType) -> &'static str {
    match t {
        FailureType::Ok => "ok",
        FailureType::Off => "off",
        FailureType::Stuck => "stuck",
        FailureType::Garbage => "garbage",
        FailureType::Wrong => "wrong",
        FailureType::Slow => "slow",
        FailureType::Delayed => "delayed",
        FailureType::Intermittent => "intermittent",
    }
}

impl Autopilot {
    /// Everything queued for the world since the last call.
    pub fn take_world_requests(&mut self) -> Vec<WorldRequest> {
        std::mem::take(&mut self.world_requests)
    }

    /// True when a world request waits (cheap check for the simulation's hot step).
    #[inline]
    pub fn has_world_requests(&self) -> bool {
        !self.world_requests.is_empty()
    }

    /// Serve MAV_CMD_INJECT_FAILURE: `SYS_FAILURE_EN` 0 → DENIED; an instance the vehicle
    /// does not have → DENIED; a type that means nothing for the unit → UNSUPPORTED with a
    /// STATUSTEXT; else ACCEPTED and queued (with a STATUSTEXT naming the failure).
    pub(crate) fn inject_failure(&mut self, r: FailureRequest) -> CommandResult {
        if crate::autopilot::api::VehicleApi::params(self).get("SYS_FAILURE_EN") == 0.0 {
            return CommandResult::Denied("Failure injection disabled (SYS_FAILURE_EN = 0)".into());
        }
        let (unit, kind) = (unit_name(r.unit), type_name(r.kind));
        let n = failures::instances(r.unit, MOTORS);
        if usize::from(r.instance) > n {
            return CommandResult::Denied(format!(
                "Failure injection: no {unit} {} (this vehicle has {n})",
                r.instance
            ));
        }
        if !failures::supported(r.unit, r.kind) {
            self.text(
                severity::WARNING,
                format!("Failure injection: {unit} {kind} not supported"),
            );
            return CommandResult::Unsupported;
        }
        let which = match (r.unit, r.instance) {
            (FailureUnit::Motor, 0) => "motors (all)".to_string(),
            (FailureUnit::Motor, i) => format!("motor {i}"),
            _ => unit.to_string(),
        };
        self.text(
            severity::WARNING,
            format!("Failure injection: {which} {kind}"),
        );
        self.world_requests.push(WorldRequest::Failure(r));
        CommandResult::Accepted
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::autopilot::api::VehicleApi;
    use crate::autopilot::command::{Command, GeoPoint};
    use crate::world::Airframe;

    fn ap() -> Autopilot {
        Autopilot::new(
            &Airframe::x650(),
            GeoPoint {
                lat_deg: 45.0,
                lon_deg: 15.0,
                alt_amsl_m: 100.0,
            },
        )
    }

    fn req(unit: FailureUnit, kind: FailureType, instance: u8) -> Command {
        Command::InjectFailure(FailureRequest {
            unit,
            kind,
            instance,
        })
    }

    #[test]
    fn disabled_unknown_instance_unsupported_and_queued() {
        let mut a = ap();
        let r = a.command(req(FailureUnit::Gps, FailureType::Off, 0));
        assert!(matches!(r, CommandResult::Denied(ref t) if t.contains("SYS_FAILURE_EN")));
        assert!(!a.has_world_requests());
        a.set_param("SYS_FAILURE_EN", 1.0).unwrap();
        let r = a.command(req(FailureUnit::Motor, FailureType::Off, 5));
        assert!(matches!(r, CommandResult::Denied(ref t) if t.contains("motor 5")));
        a.take_events();
        let r = a.command(req(FailureUnit::Motor, FailureType::Garbage, 1));
        assert_eq!(r, CommandResult::Unsupported);
        assert_eq!(a.take_events().len(), 1, "unsupported is explained");
        assert!(!a.has_world_requests());
        let r = a.command(req(FailureUnit::Motor, FailureType::Off, 1));
        assert_eq!(r, CommandResult::Accepted);
        assert_eq!(
            a.take_world_requests(),
            vec![WorldRequest::Failure(FailureRequest {
                unit: FailureUnit::Motor,
                kind: FailureType::Off,
                instance: 1
            })]
        );
        assert!(a.take_world_requests().is_empty());
    }
}
