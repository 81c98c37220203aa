//! What the autopilot reports: one [`VehicleStatus`] snapshot per telemetry tick and a
//! queue of [`Event`]s. The link encodes these as MAVLink; nothing here knows MAVLink.

use crate::autopilot::command::GeoPoint;
use crate::{Quat, Vec3};

/// Flight modes, PX4 semantics (the link maps them onto PX4 custom_mode main/sub modes).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FlightMode {
    /// Sticks command attitude and throttle directly (PX4 MANUAL / STABILIZED).
    Manual,
    /// Sticks command attitude, throttle commands climb rate (PX4 ALTCTL).
    Altitude,
    /// Sticks command velocity, centred sticks hold position (PX4 POSCTL).
    Position,
    /// AUTO.TAKEOFF: climb to the takeoff altitude, then hold.
    Takeoff,
    /// AUTO.LOITER: hold position (MAVSDK "hold").
    Hold,
    /// AUTO.MISSION: fly the stored mission.
    Mission,
    /// AUTO.RTL: climb to `RTL_RETURN_ALT`, fly home, land.
    ReturnToLaunch,
    /// AUTO.LAND: descend and land.
    Land,
    /// OFFBOARD: follow streamed setpoints.
    Offboard,
    /// POSCTL.ORBIT: fly around a circle (MAV_CMD_DO_ORBIT).
    Orbit,
    /// AUTO.FOLLOW_TARGET: follow the target of FOLLOW_TARGET messages (MAVSDK FollowMe).
    FollowTarget,
}

/// The orbit being flown, for ORBIT_EXECUTION_STATUS.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitReport {
    /// [m] radius; positive = clockwise.
    pub radius_m: f64,
    /// Centre; its altitude [m AMSL] is the orbit's.
    pub center: GeoPoint,
}

/// Landed state (MAV_LANDED_STATE).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LandedState {
    OnGround,
    TakingOff,
    InAir,
    Landing,
}

/// Mission progress state (MISSION_STATE).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MissionState {
    NoMission,
    NotStarted,
    Active,
    Paused,
    Complete,
}

/// System status (MAV_STATE).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SystemState {
    Standby,
    Active,
    Critical,
    /// Emergency battery level in flight (MAV_STATE_EMERGENCY).
    Emergency,
    /// Flight termination is active (MAV_STATE_FLIGHT_TERMINATION).
    FlightTermination,
}

/// Battery as the autopilot's power monitor sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BatteryReport {
    /// [V] pack terminal voltage.
    pub voltage_v: f64,
    /// [A] pack current (positive = discharging).
    pub current_a: f64,
    /// [mAh] charge drawn since start.
    pub consumed_mah: f64,
    /// Remaining charge 0..1.
    pub remaining: f64,
    /// Number of cells in series.
    pub cells: u8,
}

/// A complete snapshot of what telemetry reports, taken once per telemetry tick.
#[derive(Clone, Debug, PartialEq)]
pub struct VehicleStatus {
    /// [µs] simulated time since start.
    pub time_us: u64,
    /// [µs since the UNIX epoch] simulated UTC at simulated time 0 (`--start-time`), so
    /// UTC = this + simulated time; `None` = unknown.
    pub utc_at_boot_us: Option<u64>,
    pub armed: bool,
    pub mode: FlightMode,
    pub landed: LandedState,
    pub system: SystemState,
    /// Pre-arm checks pass (GPS fix, home set, not crashed).
    pub armable: bool,
    /// GPS has a 3D fix.
    pub gps_fix: bool,
    /// Home, if set.
    pub home: Option<GeoPoint>,
    /// Geodetic position of the vehicle (from the estimate).
    pub position: GeoPoint,
    /// [m] position, local NED about home.
    pub pos_ned_m: Vec3,
    /// [m/s] velocity, world NED.
    pub vel_ned_m_s: Vec3,
    /// Attitude (body FRD → NED).
    pub att: Quat,
    /// [rad/s] body rates FRD.
    pub rate_frd_rad_s: Vec3,
    /// [m/s²] specific force measured by the IMU, body FRD.
    pub accel_frd_m_s2: Vec3,
    /// [m/s] airspeed magnitude.
    pub airspeed_m_s: f64,
    /// Normalised motor commands 0..1 as sent to the ESCs.
    pub motor_cmd: [f64; 4],
    pub battery: BatteryReport,
    /// The battery failsafe's level (BAT_LOW_THR / BAT_CRIT_THR / BAT_EMERGEN_THR):
    /// BATTERY_STATUS.charge_state.
    pub battery_level: crate::autopilot::commander::BatteryLevel,
    /// Current mission item (index in the stored mission) and the item count.
    pub mission_current: u16,
    pub mission_count: u16,
    pub mission_state: MissionState,
    /// The orbit flown in [`FlightMode::Orbit`], else `None`.
    pub orbit: Option<OrbitReport>,
    /// CPU load of this vehicle's share of the simulation, 0..1.
    pub load: f64,
    /// Each sensor's health as the estimator's checks judge it (SYS_STATUS health bits).
    pub health: crate::autopilot::sensor_checks::SensorHealth,
    /// Geofence state (SYS_STATUS MAV_SYS_STATUS_GEOFENCE bit).
    pub geofence: GeofenceHealth,
}

/// The geofence as SYS_STATUS reports it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GeofenceHealth {
    /// A fence is configured (uploaded areas or `GF_MAX_*` limits) and `GF_ACTION` ≠ 0.
    pub enabled: bool,
    /// The vehicle is outside it.
    pub breached: bool,
}

/// Something that happened, for the link to report once (STATUSTEXT, MISSION_ITEM_REACHED,
/// MISSION_CURRENT on change, ...).
#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    /// A human-readable message; `severity` uses MAV_SEVERITY numbering (0 emergency .. 7 debug).
    Text { severity: u8, text: String },
    /// The current mission item changed.
    MissionCurrentChanged { seq: u16 },
    /// A mission item was reached (every item, DO items included; one held back by a
    /// CONDITION_DELAY when it runs, or when it is skipped).
    MissionItemReached { seq: u16 },
    /// Mission state changed.
    MissionStateChanged(MissionState),
    /// Landed state changed.
    LandedChanged(LandedState),
    /// Home position changed.
    HomeChanged(GeoPoint),
    /// The stored mission was replaced or cleared.
    MissionReplaced { count: u16 },
}
