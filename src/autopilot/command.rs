//! Requests the autopilot accepts, already translated from the wire by the link.
//!
//! "Not set" is `None`, never NaN: the link turns MAVLink's NaN params into `None` and
//! refuses non-finite values where a number is required before they get here.

use crate::autopilot::calibration::CalibrationRequest;
use crate::autopilot::mission::MissionItem;
use crate::autopilot::power::PowerAction;
use crate::autopilot::status::FlightMode;
use crate::{Quat, Vec3};

/// A geodetic position [deg, deg, m AMSL] (WGS84).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeoPoint {
    /// [deg] latitude, −90..90.
    pub lat_deg: f64,
    /// [deg] longitude, −180..180.
    pub lon_deg: f64,
    /// [m] altitude above mean sea level.
    pub alt_amsl_m: f64,
}

/// A command (MAVLink COMMAND_LONG / COMMAND_INT and mode changes), answered by exactly
/// one [`CommandResult`].
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// Arm the motors. `force` skips the pre-arm checks (MAVLink magic 21196).
    Arm { force: bool },
    /// Disarm. `force` disarms even in the air (kill).
    Disarm { force: bool },
    /// Take off to an altitude [m AMSL]; `None` = `MIS_TAKEOFF_ALT` above home.
    Takeoff {
        alt_amsl_m: Option<f64>,
        yaw_rad: Option<f64>,
    },
    /// Land at a position, or in place when `None`.
    Land {
        at: Option<(f64, f64)>,
        yaw_rad: Option<f64>,
    },
    /// Return to launch (AUTO.RTL).
    ReturnToLaunch,
    /// Switch flight mode (PX4 semantics).
    SetMode(FlightMode),
    /// Start (or resume) the stored mission, optionally from a given item.
    MissionStart { first_item: Option<u16> },
    /// Go to a position and hold there (MAVSDK `goto_location`, DO_REPOSITION).
    /// Fields that are `None` keep their current value.
    Reposition {
        lat_deg: Option<f64>,
        lon_deg: Option<f64>,
        alt_amsl_m: Option<f64>,
        speed_m_s: Option<f64>,
        yaw_rad: Option<f64>,
    },
    /// DO_CHANGE_SPEED: `speed_type` is MAVLink's SPEED_TYPE (0 airspeed and 1 ground
    /// speed set the horizontal cruise speed, 2 the climb and 3 the descent speed of auto
    /// legs); `speed_m_s` [m/s] `None` = back to the parameter's default.
    ChangeSpeed {
        speed_type: u8,
        speed_m_s: Option<f64>,
    },
    /// Set home to the current position (`None`) or to a given point.
    SetHome(Option<GeoPoint>),
    /// Hold position (AUTO.LOITER).
    Hold,
    /// Make mission item `seq` the current one.
    SetMissionCurrent(u16),
    /// MAV_CMD_INJECT_FAILURE: fail (or restore) a simulated part; served only with
    /// `SYS_FAILURE_EN` = 1, and handed to the simulation through the world-request outbox.
    InjectFailure(crate::world::failures::FailureRequest),
    /// MAV_CMD_PREFLIGHT_CALIBRATION: start or cancel a sensor calibration.
    Calibrate(CalibrationRequest),
    /// MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN param 1 for the autopilot.
    RebootShutdown(PowerAction),
    /// MAV_CMD_DO_FLIGHTTERMINATION: `on` = terminate now (motors off, latched until
    /// reboot); `!on` cannot undo a termination.
    FlightTermination { on: bool },
    /// Orbit a circle (MAV_CMD_DO_ORBIT, PX4 POSCTL.ORBIT).
    Orbit(crate::autopilot::navigator::orbit::OrbitRequest),
}

/// The answer to one [`Command`] (maps onto MAV_RESULT).
#[derive(Clone, Debug, PartialEq)]
pub enum CommandResult {
    /// Done or started.
    Accepted,
    /// Refused in this state; the reason goes out as STATUSTEXT.
    Denied(String),
    /// Refused for now (try again later); the reason goes out as STATUSTEXT.
    TemporarilyRejected(String),
    /// Not a command this vehicle knows.
    Unsupported,
    /// Tried and failed.
    Failed(String),
}

/// A continuously streamed setpoint (offboard or manual input). Non-finite fields have been
/// dropped by the link (they become `None`), and a setpoint that names nothing usable never
/// arrives here.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Setpoint {
    /// Offboard trajectory setpoint, world NED about home (SET_POSITION_TARGET_*).
    Trajectory(TrajectorySetpoint),
    /// Offboard attitude setpoint (SET_ATTITUDE_TARGET).
    Attitude(AttitudeSetpoint),
    /// Pilot sticks (MANUAL_CONTROL / RC_CHANNELS_OVERRIDE).
    Manual(ManualInput),
    /// Where the follow-me target is (FOLLOW_TARGET).
    FollowTarget(FollowTargetSample),
}

/// One FOLLOW_TARGET report of the target's position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FollowTargetSample {
    /// Target position (altitude AMSL).
    pub at: GeoPoint,
    /// [m/s] target velocity, world NED; `None` when the message gives none.
    pub vel_ned_m_s: Option<Vec3>,
}

/// Offboard trajectory setpoint; every field optional, as MAVLink's type_mask allows.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrajectorySetpoint {
    /// [m] position, local NED about home.
    pub pos_ned_m: Option<Vec3>,
    /// [m/s] velocity, world NED.
    pub vel_ned_m_s: Option<Vec3>,
    /// [m/s²] acceleration feed-forward, world NED.
    pub accel_ned_m_s2: Option<Vec3>,
    /// [rad] yaw, 0 = north.
    pub yaw_rad: Option<f64>,
    /// [rad/s] yaw rate.
    pub yaw_rate_rad_s: Option<f64>,
}

/// Offboard attitude setpoint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttitudeSetpoint {
    /// Attitude (body FRD → NED); `None` when only rates are given.
    pub att: Option<Quat>,
    /// [rad/s] body rates, body FRD; `None` when ignored.
    pub rate_frd_rad_s: Option<Vec3>,
    /// Collective thrust, normalised 0..1.
    pub thrust: f64,
}

/// Pilot stick input, each normalised: `pitch`, `roll`, `yaw` −1..1, `throttle` 0..1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ManualInput {
    /// Forward stick (MANUAL_CONTROL x / 1000): +1 = nose down / fly forward.
    pub pitch: f64,
    /// Right stick (MANUAL_CONTROL y / 1000): +1 = roll right.
    pub roll: f64,
    /// Yaw stick (MANUAL_CONTROL r / 1000): +1 = yaw clockwise.
    pub yaw: f64,
    /// Throttle (MANUAL_CONTROL z / 1000): 0..1.
    pub throttle: f64,
}

/// Mission-store requests (from the mission protocol or a file).
#[derive(Clone, Debug, PartialEq)]
pub enum MissionRequest {
    /// Replace the stored mission with a complete, validated upload.
    Replace(Vec<MissionItem>),
    /// Clear the stored mission.
    Clear,
}
