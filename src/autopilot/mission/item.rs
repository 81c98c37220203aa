//! One mission item, in MAVLink's own terms (command id, frame, seven params) so that a
//! round trip wire → store → wire or file → store → file is lossless. Semantics (what a
//! command means, which params are required) live in validation and the navigator.

/// Coordinate frame of a mission item (the MAV_FRAME values we accept).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MissionFrame {
    /// MAV_FRAME_GLOBAL (0) and GLOBAL_INT (5): altitude AMSL.
    Global,
    /// MAV_FRAME_GLOBAL_RELATIVE_ALT (3) and _INT (6): altitude above home.
    GlobalRelativeAlt,
    /// MAV_FRAME_MISSION (2): no position (DO / CONDITION items).
    Mission,
}

/// One mission item. `None` params mean "not set" (NaN on the wire, `null` in a `.plan`).
#[derive(Clone, Debug, PartialEq)]
pub struct MissionItem {
    /// MAV_CMD id (16 NAV_WAYPOINT, 22 NAV_TAKEOFF, ...).
    pub command: u16,
    pub frame: MissionFrame,
    /// params 1-4 of the command.
    pub params: [Option<f64>; 4],
    /// [deg] latitude (param 5 / x), `None` = not set.
    pub lat_deg: Option<f64>,
    /// [deg] longitude (param 6 / y), `None` = not set.
    pub lon_deg: Option<f64>,
    /// [m] altitude (param 7 / z) in `frame`'s altitude reference, `None` = not set.
    pub alt_m: Option<f64>,
    /// Continue to the next item automatically.
    pub autocontinue: bool,
}

impl MissionItem {
    /// An item from MAVLink's seven params in order (p1-p4, then x/latitude,
    /// y/longitude, z/altitude), as the files and the wire carry them.
    pub fn from_params(
        command: u16,
        frame: MissionFrame,
        p: [Option<f64>; 7],
        autocontinue: bool,
    ) -> Self {
        Self {
            command,
            frame,
            params: [p[0], p[1], p[2], p[3]],
            lat_deg: p[4],
            lon_deg: p[5],
            alt_m: p[6],
            autocontinue,
        }
    }

    /// A NAV_WAYPOINT at a position, altitude relative to home, no hold, default radius.
    pub fn waypoint(lat_deg: f64, lon_deg: f64, alt_rel_m: f64) -> Self {
        Self {
            command: 16,
            frame: MissionFrame::GlobalRelativeAlt,
            params: [Some(0.0), None, None, None],
            lat_deg: Some(lat_deg),
            lon_deg: Some(lon_deg),
            alt_m: Some(alt_rel_m),
            autocontinue: true,
        }
    }
}

/// Why one mission item was refused (mapped by the link onto MAV_MISSION_RESULT, and by
/// the file readers onto a file/line/field message).
#[derive(Clone, Debug, PartialEq)]
pub struct ItemError {
    pub kind: ItemErrorKind,
    /// Human-readable reason, e.g. "latitude 95 outside -90..90".
    pub reason: String,
}

/// The class of an [`ItemError`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ItemErrorKind {
    /// The MAV_CMD is not one this vehicle flies (MAV_MISSION_UNSUPPORTED).
    UnsupportedCommand,
    /// The frame is not accepted for this command (MAV_MISSION_UNSUPPORTED_FRAME).
    UnsupportedFrame,
    /// Param n (1..=7; 5 = x/latitude, 6 = y/longitude, 7 = z/altitude) is missing,
    /// not finite or out of range (MAV_MISSION_INVALID_PARAMn / INVALID_PARAM5_X ...).
    InvalidParam(u8),
    /// A reference to another item (DO_JUMP target) is out of the mission
    /// (MAV_MISSION_INVALID_SEQUENCE).
    InvalidSequence,
    /// A position or leg violates the stored geofence (MAV_MISSION_ERROR, as PX4 refuses
    /// an infeasible mission with a generic error).
    Geofence,
}

impl std::fmt::Display for ItemError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.reason)
    }
}
