//! The ArduPilot personality (`--autopilot ardupilot`): what the link says and accepts
//! so that ArduPilot ground-control scripts (pymavlink's `set_mode('GUIDED')`, MAVProxy,
//! Mission Planner) fly this vehicle unchanged. The autopilot underneath is the same;
//! only identity, mode numbers, arming and take-off rules, and texts differ.
//!
//! Files: `modes` (ArduCopter mode numbers ↔ flight modes), `commands` (the commands
//! whose ArduCopter meaning differs from PX4's). The PX4 paths never reach this module.

pub mod commands;
mod guided;
mod link;
pub mod messages;
pub mod modes;
pub mod params;
pub mod streams;

use mavlink::dialects::common::*;

use crate::autopilot::status::VehicleStatus;

/// Which autopilot the vehicle is on the wire.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Autopilot {
    /// PX4 (the default): MAV_AUTOPILOT_PX4, PX4 custom modes.
    #[default]
    Px4,
    /// ArduCopter: MAV_AUTOPILOT_ARDUPILOTMEGA, ArduCopter mode numbers and rules.
    ArduPilot,
}

impl std::str::FromStr for Autopilot {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "px4" => Ok(Autopilot::Px4),
            "ardupilot" | "arducopter" => Ok(Autopilot::ArduPilot),
            _ => Err(format!("{s:?}: expected px4 or ardupilot")),
        }
    }
}

/// The ArduCopter release this personality follows (version, banner, AUTOPILOT_VERSION).
pub const VERSION: (u8, u8, u8) = (4, 5, 7);

/// Boot / PARAM_REQUEST_LIST banner, as ArduCopter's `send_banner` (severity INFO): the
/// firmware line (the parenthesised part is ArduPilot's git hash; here it names this
/// simulator) and the frame line.
pub fn banner() -> [String; 2] {
    let (a, b, c) = VERSION;
    [
        format!("ArduCopter V{a}.{b}.{c} (quadsitl)"),
        "Frame: QUAD/X".to_string(),
    ]
}

/// The ArduPilot side of one vehicle's link.
#[derive(Debug, Default)]
pub struct ArduState {
    /// The mode number reported in HEARTBEAT.
    pub modes: modes::ModeReport,
    /// The boot banner has been broadcast.
    pub banner_sent: bool,
    /// The parameter protocol on ArduCopter's names.
    pub params: params::ApParamProtocol,
    /// The IMU vibration filters behind VIBRATION.
    pub vibration: messages::Vibration,
}

impl ArduState {
    /// HEARTBEAT as ArduCopter sends it.
    pub fn heartbeat(&mut self, s: &VehicleStatus) -> MavMessage {
        let num = self.modes.number(s.mode, s.armed);
        MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: num,
            mavtype: MavType::MAV_TYPE_QUADROTOR,
            autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
            base_mode: base_mode(num, s.armed),
            system_status: super::telemetry::mav_state(s.system),
            mavlink_version: 3,
        })
    }

    /// The ArduCopter mode number reported now.
    pub fn mode_number(&mut self, s: &VehicleStatus) -> u32 {
        self.modes.number(s.mode, s.armed)
    }
}

/// HEARTBEAT base_mode: custom mode and stabilise always (every ArduCopter mode
/// self-levels here), armed, and the mode class flags.
fn base_mode(num: u32, armed: bool) -> MavModeFlag {
    use modes::*;
    let mut f = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        | MavModeFlag::MAV_MODE_FLAG_STABILIZE_ENABLED;
    if armed {
        f |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
    }
    f |= match num {
        STABILIZE | ALT_HOLD | LOITER | POSHOLD => MavModeFlag::MAV_MODE_FLAG_MANUAL_INPUT_ENABLED,
        AUTO => MavModeFlag::MAV_MODE_FLAG_AUTO_ENABLED | MavModeFlag::MAV_MODE_FLAG_GUIDED_ENABLED,
        _ => MavModeFlag::MAV_MODE_FLAG_GUIDED_ENABLED,
    };
    f
}

/// AUTOPILOT_VERSION as ArduCopter 4.5 advertises what this vehicle serves: MAVLink 2,
/// mission and command INT, position targets, attitude target, and PARAM_ENCODE_C_CAST
/// (parameter values are the C cast of the value, not its bytes).
pub fn autopilot_version(sysid: u8) -> MavMessage {
    // By value: the dialect marks some of these deprecated or lacks the newer names.
    const MISSION_FLOAT: u64 = 0x1;
    const MISSION_INT: u64 = 0x4;
    const COMMAND_INT: u64 = 0x8;
    const SET_ATTITUDE_TARGET: u64 = 0x40;
    const SET_POSITION_TARGET_LOCAL_NED: u64 = 0x80;
    const SET_POSITION_TARGET_GLOBAL_INT: u64 = 0x100;
    const MAVLINK2: u64 = 0x2000;
    const PARAM_ENCODE_C_CAST: u64 = 0x2_0000;
    let caps = MISSION_FLOAT
        | MISSION_INT
        | COMMAND_INT
        | SET_ATTITUDE_TARGET
        | SET_POSITION_TARGET_LOCAL_NED
        | SET_POSITION_TARGET_GLOBAL_INT
        | MAVLINK2
        | PARAM_ENCODE_C_CAST;
    let (a, b, c) = VERSION;
    // ArduPilot packs major, minor, patch, FIRMWARE_VERSION_TYPE_OFFICIAL (255).
    let version = (u32::from(a) << 24) | (u32::from(b) << 16) | (u32::from(c) << 8) | 0xFF;
    // The rest (UID from the system id, custom version "quadsitl") as under PX4.
    let mut msg = super::telemetry::autopilot_version(sysid);
    if let MavMessage::AUTOPILOT_VERSION(v) = &mut msg {
        v.capabilities = MavProtocolCapability::from_bits_retain(caps);
        v.flight_sw_version = version;
        v.middleware_sw_version = 0;
    }
    msg
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::autopilot::status::FlightMode;

    #[test]
    fn heartbeat_says_arducopter_with_the_selected_mode() {
        let mut st = ArduState::default();
        let mut s = crate::link::test_status();
        let MavMessage::HEARTBEAT(h) = st.heartbeat(&s) else {
            panic!()
        };
        assert_eq!(h.autopilot, MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA);
        assert_eq!(h.mavtype, MavType::MAV_TYPE_QUADROTOR);
        assert_eq!(h.custom_mode, modes::LOITER, "hold without a selection");
        st.modes.select(modes::GUIDED);
        s.armed = true;
        s.mode = FlightMode::Takeoff;
        let MavMessage::HEARTBEAT(h) = st.heartbeat(&s) else {
            panic!()
        };
        assert_eq!(h.custom_mode, modes::GUIDED);
        assert!(h
            .base_mode
            .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED));
        assert!(h
            .base_mode
            .contains(MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED));
    }

    #[test]
    fn version_is_4x_with_c_cast_params() {
        let MavMessage::AUTOPILOT_VERSION(v) = autopilot_version(1) else {
            panic!()
        };
        assert_eq!(v.flight_sw_version >> 24, 4);
        assert_ne!(v.capabilities.bits() & 0x2_0000, 0, "PARAM_ENCODE_C_CAST");
        assert_eq!(v.capabilities.bits() & 0x10, 0, "not bytewise");
        assert!("arducopter".parse::<Autopilot>() == Ok(Autopilot::ArduPilot));
        assert!("px5".parse::<Autopilot>().is_err());
    }
}
