//! MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN for the autopilot (PX4 commander semantics) and the
//! [`SystemRequest`] the autopilot leaves for the simulation to carry out: the autopilot
//! cannot restart itself, so it asks the owner of its value (`sim::vehicle`) to replace it
//! with a fresh one, or to end the process.

use crate::autopilot::command::CommandResult;

/// What param 1 of MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN asks of the autopilot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PowerAction {
    /// 0: do nothing (PX4: ACCEPTED).
    Nothing,
    /// 1: reboot the autopilot.
    Reboot,
    /// 2: shut the autopilot down.
    Shutdown,
    /// 3: reboot into the bootloader.
    Bootloader,
    /// Any other value (PX4: DENIED).
    Other(u8),
}

/// A request to the simulation, drained once per step by `SimVehicle`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SystemRequest {
    /// Replace the autopilot with a fresh one (parameters at their defaults, no mission),
    /// keeping the physical vehicle and the links.
    Reboot,
    /// End the process (exit status 0).
    Shutdown,
}

/// PX4's answer to `action`, and the request to leave for the simulation.
///
/// Refused (DENIED) while armed, as PX4's commander does (`!isArmed()`). Shutdown is
/// served only when the process simulates this vehicle alone (`sole_vehicle`): ending a
/// multi-vehicle process for one vehicle would take the others down too. A PX4 SITL has
/// no bootloader to stay in, so 3 is DENIED.
pub fn decide(
    action: PowerAction,
    armed: bool,
    sole_vehicle: bool,
) -> (CommandResult, Option<SystemRequest>) {
    let denied = |t: &str| (CommandResult::Denied(t.to_owned()), None);
    match action {
        PowerAction::Nothing => (CommandResult::Accepted, None),
        _ if armed => denied("Reboot/shutdown denied: vehicle armed"),
        PowerAction::Reboot => (CommandResult::Accepted, Some(SystemRequest::Reboot)),
        PowerAction::Shutdown if sole_vehicle => {
            (CommandResult::Accepted, Some(SystemRequest::Shutdown))
        }
        PowerAction::Shutdown => {
            denied("Shutdown denied: other vehicles run in this process (reboot works)")
        }
        PowerAction::Bootloader => denied("Reboot to bootloader denied: SITL has no bootloader"),
        PowerAction::Other(v) => denied(&format!("Reboot/shutdown: param1 {v} not supported")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn px4_answers() {
        let ok = CommandResult::Accepted;
        assert_eq!(decide(PowerAction::Nothing, true, true), (ok.clone(), None));
        assert_eq!(
            decide(PowerAction::Reboot, false, false),
            (ok.clone(), Some(SystemRequest::Reboot))
        );
        assert_eq!(
            decide(PowerAction::Shutdown, false, true),
            (ok, Some(SystemRequest::Shutdown))
        );
        for a in [
            PowerAction::Reboot,
            PowerAction::Shutdown,
            PowerAction::Bootloader,
        ] {
            let (r, req) = decide(a, true, true);
            assert!(matches!(r, CommandResult::Denied(_)), "{a:?} armed");
            assert_eq!(req, None);
        }
        assert!(matches!(
            decide(PowerAction::Shutdown, false, false).0,
            CommandResult::Denied(_)
        ));
        assert!(matches!(
            decide(PowerAction::Other(7), false, true).0,
            CommandResult::Denied(_)
        ));
    }
}
