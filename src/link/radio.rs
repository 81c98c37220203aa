//! The vehicle's radios as the simulation may break them (failure injection): the RC
//! receiver (FAILURE_UNIT_SYSTEM_RC_SIGNAL) and the telemetry radio
//! (FAILURE_UNIT_SYSTEM_MAVLINK_SIGNAL). The simulation sets them
//! ([`super::VehicleLink::set_radio_failures`]); the link obeys them like a radio that has
//! lost its signal. The autopilot is not told.

use mavlink::dialects::common::{MavCmd, MavMessage};

/// Radio failures in effect.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Radio {
    /// No pilot input: MANUAL_CONTROL and RC_CHANNELS_OVERRIDE are not delivered.
    pub rc_off: bool,
    /// No telemetry link: nothing in, nothing out — except MAV_CMD_INJECT_FAILURE and its
    /// COMMAND_ACK, so that the client that broke the link can mend it.
    pub mavlink_off: bool,
}

impl Radio {
    /// Does inbound `msg` get through?
    pub fn passes(&self, msg: &MavMessage) -> bool {
        match msg {
            MavMessage::MANUAL_CONTROL(_) | MavMessage::RC_CHANNELS_OVERRIDE(_) => {
                !self.rc_off && !self.mavlink_off
            }
            MavMessage::COMMAND_LONG(c) if c.command == MavCmd::MAV_CMD_INJECT_FAILURE => true,
            MavMessage::COMMAND_INT(c) if c.command == MavCmd::MAV_CMD_INJECT_FAILURE => true,
            _ => !self.mavlink_off,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::common::*;

    #[test]
    fn rc_and_mavlink_signal_loss() {
        let manual = MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA::default());
        let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA::default());
        let inject = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            command: MavCmd::MAV_CMD_INJECT_FAILURE,
            ..Default::default()
        });
        let ok = Radio::default();
        assert!(ok.passes(&manual) && ok.passes(&hb));
        let rc = Radio {
            rc_off: true,
            ..Default::default()
        };
        assert!(!rc.passes(&manual) && rc.passes(&hb));
        let dl = Radio {
            mavlink_off: true,
            ..Default::default()
        };
        assert!(!dl.passes(&manual) && !dl.passes(&hb) && dl.passes(&inject));
    }
}
