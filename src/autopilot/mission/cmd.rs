//! The MAV_CMD ids this vehicle accepts in a mission, and what kind of item each is.

/// MAV_CMD_NAV_WAYPOINT: p1 hold [s], p2 acceptance radius [m], p4 yaw [deg].
pub const NAV_WAYPOINT: u16 = 16;
/// MAV_CMD_NAV_LOITER_UNLIM: hold at the position until the current item is changed.
pub const NAV_LOITER_UNLIM: u16 = 17;
/// MAV_CMD_NAV_LOITER_TIME: p1 loiter time [s].
pub const NAV_LOITER_TIME: u16 = 19;
/// MAV_CMD_NAV_RETURN_TO_LAUNCH.
pub const NAV_RETURN_TO_LAUNCH: u16 = 20;
/// MAV_CMD_NAV_LAND: position optional (lat/lon not set or 0/0 = land in place), p4 yaw [deg].
pub const NAV_LAND: u16 = 21;
/// MAV_CMD_NAV_TAKEOFF: z = takeoff altitude (not set = `MIS_TAKEOFF_ALT`), p4 yaw [deg].
pub const NAV_TAKEOFF: u16 = 22;
/// MAV_CMD_NAV_DELAY: hold position for p1 [s]; or, with p1 = -1, until the next UTC
/// instant matching p2 hour (0..23, -1 = any), p3 minute (0..59, -1 = any), p4 second
/// (0..59) on the simulated UTC clock ([`super::delay`]).
pub const NAV_DELAY: u16 = 93;
/// MAV_CMD_CONDITION_DELAY: p1 delay [s]. Does not hold the vehicle: the DO items after
/// it, up to the next NAV item, run p1 seconds after it begins while the vehicle flies
/// on; those not run when that NAV item is reached are skipped (still reported reached),
/// as ArduPilot's AP_Mission drops the rest of a do stream when the next nav command
/// starts. See `navigator::deferred`.
pub const CONDITION_DELAY: u16 = 112;
/// MAV_CMD_DO_JUMP: p1 target item (0-based index in the stored mission), p2 repeat count.
pub const DO_JUMP: u16 = 177;
/// MAV_CMD_DO_CHANGE_SPEED: p1 speed type (0 airspeed, 1 ground speed: cruise; 2 climb,
/// 3 descent: vertical speeds of legs), p2 speed [m/s] (-1 no change, -2 default).
pub const DO_CHANGE_SPEED: u16 = 178;
/// MAV_CMD_DO_SET_HOME: p1 1 = current position, 0 = the item's position.
pub const DO_SET_HOME: u16 = 179;
/// MAV_CMD_DO_MOUNT_CONTROL (payload; logged only).
pub const DO_MOUNT_CONTROL: u16 = 205;
/// MAV_CMD_DO_SET_CAM_TRIGG_DIST: p1 distance [m] (payload; logged only).
pub const DO_SET_CAM_TRIGG_DIST: u16 = 206;
/// MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW (payload; logged only).
pub const DO_GIMBAL_MANAGER_PITCHYAW: u16 = 1000;
/// MAV_CMD_DO_GIMBAL_MANAGER_CONFIGURE (payload; logged only).
pub const DO_GIMBAL_MANAGER_CONFIGURE: u16 = 1001;
/// MAV_CMD_IMAGE_START_CAPTURE (payload; logged only).
pub const IMAGE_START_CAPTURE: u16 = 2000;
/// MAV_CMD_IMAGE_STOP_CAPTURE (payload; logged only).
pub const IMAGE_STOP_CAPTURE: u16 = 2001;
/// MAV_CMD_VIDEO_START_CAPTURE (payload; logged only).
pub const VIDEO_START_CAPTURE: u16 = 2500;
/// MAV_CMD_VIDEO_STOP_CAPTURE (payload; logged only).
pub const VIDEO_STOP_CAPTURE: u16 = 2501;

/// What kind of item a command is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ItemKind {
    /// Moves the vehicle (waypoint, loiter, takeoff, land, RTL, delay).
    Nav,
    /// Acts at once when it becomes current (DO_*, payload).
    Do,
    /// Holds back the DO items after it until met (CONDITION_*); the vehicle flies on.
    Condition,
}

/// The MAVLink name of a command this vehicle accepts, `None` for any other.
pub fn name(command: u16) -> Option<&'static str> {
    Some(match command {
        NAV_WAYPOINT => "NAV_WAYPOINT",
        NAV_LOITER_UNLIM => "NAV_LOITER_UNLIM",
        NAV_LOITER_TIME => "NAV_LOITER_TIME",
        NAV_RETURN_TO_LAUNCH => "NAV_RETURN_TO_LAUNCH",
        NAV_LAND => "NAV_LAND",
        NAV_TAKEOFF => "NAV_TAKEOFF",
        NAV_DELAY => "NAV_DELAY",
        CONDITION_DELAY => "CONDITION_DELAY",
        DO_JUMP => "DO_JUMP",
        DO_CHANGE_SPEED => "DO_CHANGE_SPEED",
        DO_SET_HOME => "DO_SET_HOME",
        DO_MOUNT_CONTROL => "DO_MOUNT_CONTROL",
        DO_SET_CAM_TRIGG_DIST => "DO_SET_CAM_TRIGG_DIST",
        DO_GIMBAL_MANAGER_PITCHYAW => "DO_GIMBAL_MANAGER_PITCHYAW",
        DO_GIMBAL_MANAGER_CONFIGURE => "DO_GIMBAL_MANAGER_CONFIGURE",
        IMAGE_START_CAPTURE => "IMAGE_START_CAPTURE",
        IMAGE_STOP_CAPTURE => "IMAGE_STOP_CAPTURE",
        VIDEO_START_CAPTURE => "VIDEO_START_CAPTURE",
        VIDEO_STOP_CAPTURE => "VIDEO_STOP_CAPTURE",
        _ => return None,
    })
}

/// The kind of an accepted command, `None` for any other.
pub fn kind(command: u16) -> Option<ItemKind> {
    name(command)?;
    Some(match command {
        NAV_WAYPOINT | NAV_LOITER_UNLIM | NAV_LOITER_TIME | NAV_RETURN_TO_LAUNCH | NAV_LAND
        | NAV_TAKEOFF | NAV_DELAY => ItemKind::Nav,
        CONDITION_DELAY => ItemKind::Condition,
        _ => ItemKind::Do,
    })
}

/// True for the items whose latitude/longitude/altitude give a place to fly to
/// (waypoint, loiters; takeoff and land when their position is set).
pub fn has_position(command: u16) -> bool {
    matches!(
        command,
        NAV_WAYPOINT | NAV_LOITER_UNLIM | NAV_LOITER_TIME | NAV_LAND | NAV_TAKEOFF
    )
}
