//! COMMAND_LONG / COMMAND_INT → the autopilot's [`Command`] (or a link-level action),
//! with MAVLink's NaN-means-unset rule applied once here, and the retransmission cache.

use std::time::{Duration, Instant};

use crate::autopilot::calibration::CalibrationRequest;
use crate::autopilot::command::{Command, CommandResult, GeoPoint};
use crate::autopilot::power::PowerAction;
use crate::autopilot::status::VehicleStatus;
use mavlink::dialects::common::MavResult;

use super::modes;

/// MAV_CMD ids served.
pub mod id {
    pub const DO_ORBIT: u16 = 34;
    pub const NAV_LOITER_UNLIM: u16 = 17;
    pub const NAV_RETURN_TO_LAUNCH: u16 = 20;
    pub const NAV_LAND: u16 = 21;
    pub const NAV_TAKEOFF: u16 = 22;
    pub const DO_SET_MODE: u16 = 176;
    pub const DO_CHANGE_SPEED: u16 = 178;
    pub const DO_SET_HOME: u16 = 179;
    pub const DO_FLIGHTTERMINATION: u16 = 185;
    pub const DO_REPOSITION: u16 = 192;
    pub const DO_PAUSE_CONTINUE: u16 = 193;
    pub const DO_SET_MISSION_CURRENT: u16 = 224;
    pub const PREFLIGHT_CALIBRATION: u16 = 241;
    pub const PREFLIGHT_REBOOT_SHUTDOWN: u16 = 246;
    pub const MISSION_START: u16 = 300;
    pub const COMPONENT_ARM_DISARM: u16 = 400;
    pub const GET_HOME_POSITION: u16 = 410;
    pub const INJECT_FAILURE: u16 = 420;
    pub const GET_MESSAGE_INTERVAL: u16 = 510;
    pub const SET_MESSAGE_INTERVAL: u16 = 511;
    pub const REQUEST_MESSAGE: u16 = 512;
    pub const REQUEST_AUTOPILOT_CAPABILITIES: u16 = 520;
}

/// The force magic of COMPONENT_ARM_DISARM param2.
pub const FORCE_MAGIC: f32 = 21196.0;

/// One inbound command, either flavour.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CmdIn {
    pub id: u16,
    /// params 1..7 (COMMAND_INT: 5 and 6 are unused, see `int`; 7 is z).
    pub p: [f32; 7],
    /// COMMAND_INT's x, y [degE7] and frame.
    pub int: Option<(i32, i32, u8)>,
    pub confirmation: u8,
}

/// What a command asks of the link.
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// Hand to the vehicle.
    Vehicle(Command),
    /// Change a stream interval on the sender's link: (message id, interval [µs]).
    SetInterval(u32, f64),
    /// Send one message now (REQUEST_MESSAGE).
    RequestMessage(u32),
    /// Report a stream interval on the sender's link (GET_MESSAGE_INTERVAL).
    GetInterval(u32),
    /// Send AUTOPILOT_VERSION.
    AutopilotVersion,
    /// Send HOME_POSITION.
    HomePosition,
}

/// A refusal decided by the link itself: result and optional STATUSTEXT.
pub type Refusal = (MavResult, Option<String>);

fn opt(v: f32) -> Option<f64> {
    if v.is_nan() {
        None
    } else {
        Some(f64::from(v))
    }
}

/// A param that may be unset (NaN) but must be finite when set.
pub(super) fn opt_finite(v: f32, what: &str) -> Result<Option<f64>, Refusal> {
    match opt(v) {
        Some(x) if !x.is_finite() => Err(denied(format!("{what} is not finite"))),
        o => Ok(o),
    }
}

/// A param that must be a finite number.
fn required(v: f32, what: &str) -> Result<f64, Refusal> {
    if v.is_finite() {
        Ok(f64::from(v))
    } else {
        Err(denied(format!("{what} must be a finite number")))
    }
}

pub(super) fn denied(text: String) -> Refusal {
    (MavResult::MAV_RESULT_DENIED, Some(text))
}

/// Latitude/longitude [deg] of a command: COMMAND_INT x/y degE7 (INT32_MAX = unset), or
/// COMMAND_LONG params 5/6 (NaN = unset). Out-of-range values are refused.
pub(super) fn lat_lon(c: &CmdIn) -> Result<(Option<f64>, Option<f64>), Refusal> {
    let (lat, lon) = match c.int {
        Some((x, y, _)) => (
            (x != i32::MAX).then(|| f64::from(x) * 1e-7),
            (y != i32::MAX).then(|| f64::from(y) * 1e-7),
        ),
        None => (
            opt_finite(c.p[4], "latitude")?,
            opt_finite(c.p[5], "longitude")?,
        ),
    };
    if lat.is_some_and(|v| !(-90.0..=90.0).contains(&v)) {
        return Err(denied("latitude out of range".into()));
    }
    if lon.is_some_and(|v| !(-180.0..=180.0).contains(&v)) {
        return Err(denied("longitude out of range".into()));
    }
    Ok((lat, lon))
}

/// Altitude [m AMSL] from param 7 / z in the command's frame (COMMAND_INT frames 3/6 are
/// relative to home; COMMAND_LONG and frames 0/5 are AMSL).
fn alt_amsl(c: &CmdIn, s: &VehicleStatus) -> Result<Option<f64>, Refusal> {
    let Some(z) = opt_finite(c.p[6], "altitude")? else {
        return Ok(None);
    };
    match c.int.map(|(_, _, f)| f) {
        None | Some(0) | Some(5) => Ok(Some(z)),
        Some(3) | Some(6) => match s.home {
            Some(h) => Ok(Some(h.alt_amsl_m + z)),
            None => Err((
                MavResult::MAV_RESULT_TEMPORARILY_REJECTED,
                Some("no home position yet".into()),
            )),
        },
        Some(f) => Err((
            MavResult::MAV_RESULT_UNSUPPORTED,
            Some(format!("frame {f} not supported")),
        )),
    }
}

/// Translate one command. `Err` is answered directly by the link.
pub fn translate(c: &CmdIn, s: &VehicleStatus) -> Result<Action, Refusal> {
    use id::*;
    let p = &c.p;
    let cmd = match c.id {
        COMPONENT_ARM_DISARM => {
            let force = p[1] == FORCE_MAGIC;
            match required(p[0], "arm param1")? {
                1.0 => Command::Arm { force },
                0.0 => Command::Disarm { force },
                _ => return Err(denied("arm param1 must be 0 or 1".into())),
            }
        }
        NAV_TAKEOFF => Command::Takeoff {
            alt_amsl_m: opt_finite(p[6], "takeoff altitude")?,
            yaw_rad: opt_finite(p[3], "yaw")?.map(f64::to_radians),
        },
        NAV_LAND => {
            let (lat, lon) = lat_lon(c)?;
            Command::Land {
                at: lat.zip(lon),
                yaw_rad: opt_finite(p[3], "yaw")?.map(f64::to_radians),
            }
        }
        NAV_RETURN_TO_LAUNCH => Command::ReturnToLaunch,
        // PX4: param1 > 0.5 terminates (> 1.5 is PX4's lockdown test, terminated here too).
        DO_FLIGHTTERMINATION => Command::FlightTermination {
            on: required(p[0], "termination param1")? > 0.5,
        },
        NAV_LOITER_UNLIM => Command::Hold,
        DO_PAUSE_CONTINUE => match required(p[0], "pause param1")? {
            0.0 => Command::Hold,
            1.0 => Command::MissionStart { first_item: None },
            _ => return Err(denied("pause/continue param1 must be 0 or 1".into())),
        },
        DO_SET_MODE => {
            let base = required(p[0], "base mode")? as u32 & !0x80; // ignore a stale armed bit
            if base & 1 == 0 {
                return Err((
                    MavResult::MAV_RESULT_UNSUPPORTED,
                    Some("only PX4 custom modes are supported".into()),
                ));
            }
            let main = required(p[1], "custom main mode")?;
            let sub = opt_finite(p[2], "custom sub mode")?.unwrap_or(0.0);
            let ok = |v: f64| (0.0..=255.0).contains(&v) && v.fract() == 0.0;
            if !ok(main) || !ok(sub) {
                return Err(denied("mode out of range".into()));
            }
            match modes::from_px4(main as u8, sub as u8) {
                Some(m) => Command::SetMode(m),
                None => {
                    return Err((
                        MavResult::MAV_RESULT_UNSUPPORTED,
                        Some(format!("mode {main}/{sub} not supported")),
                    ))
                }
            }
        }
        MISSION_START => Command::MissionStart {
            first_item: seq_param(p[0])?,
        },
        DO_SET_MISSION_CURRENT => match seq_param(p[0])? {
            Some(seq) => Command::SetMissionCurrent(seq),
            None => return Err(denied("mission item number missing".into())),
        },
        DO_REPOSITION => {
            let (lat, lon) = lat_lon(c)?;
            let speed = opt_finite(p[0], "speed")?.filter(|v| *v > 0.0);
            Command::Reposition {
                lat_deg: lat,
                lon_deg: lon,
                alt_amsl_m: alt_amsl(c, s)?,
                speed_m_s: speed,
                yaw_rad: opt_finite(p[3], "yaw")?,
            }
        }
        DO_CHANGE_SPEED => {
            // Param 1 SPEED_TYPE (unset = 1, ground speed), param 2 the speed.
            let speed_type = match opt_finite(p[0], "speed type")? {
                None => 1,
                Some(t) if t.fract() == 0.0 && (0.0..=3.0).contains(&t) => t as u8,
                Some(t) => {
                    return Err(denied(format!(
                        "speed type {t}: 0 air, 1 ground, 2 climb, 3 descent"
                    )))
                }
            };
            match opt_finite(p[1], "speed")? {
                // −1 = no change; −2 (and unset) = back to default.
                Some(-1.0) => return Err((MavResult::MAV_RESULT_ACCEPTED, None)),
                Some(v) if v >= 0.0 => Command::ChangeSpeed {
                    speed_type,
                    speed_m_s: Some(v),
                },
                Some(-2.0) | None => Command::ChangeSpeed {
                    speed_type,
                    speed_m_s: None,
                },
                Some(_) => return Err(denied("speed must be >= 0".into())),
            }
        }
        DO_SET_HOME => {
            if p[0] == 1.0 {
                Command::SetHome(None)
            } else {
                let (lat, lon) = lat_lon(c)?;
                let alt = alt_amsl(c, s)?;
                match (lat, lon, alt) {
                    (Some(lat_deg), Some(lon_deg), Some(alt_amsl_m)) => {
                        Command::SetHome(Some(GeoPoint {
                            lat_deg,
                            lon_deg,
                            alt_amsl_m,
                        }))
                    }
                    _ => return Err(denied("home needs latitude, longitude and altitude".into())),
                }
            }
        }
        SET_MESSAGE_INTERVAL => {
            let msg = required(p[0], "message id")?;
            let iv = required(p[1], "interval")?;
            if !(0.0..=16_777_215.0).contains(&msg) || msg.fract() != 0.0 {
                return Err(denied("bad message id".into()));
            }
            return Ok(Action::SetInterval(msg as u32, iv));
        }
        REQUEST_MESSAGE => {
            let msg = required(p[0], "message id")?;
            if !(0.0..=16_777_215.0).contains(&msg) || msg.fract() != 0.0 {
                return Err(denied("bad message id".into()));
            }
            return Ok(Action::RequestMessage(msg as u32));
        }
        GET_MESSAGE_INTERVAL => {
            let msg = required(p[0], "message id")?;
            if !(0.0..=65_535.0).contains(&msg) || msg.fract() != 0.0 {
                return Err(denied("bad message id".into()));
            }
            return Ok(Action::GetInterval(msg as u32));
        }
        REQUEST_AUTOPILOT_CAPABILITIES => return Ok(Action::AutopilotVersion),
        GET_HOME_POSITION => return Ok(Action::HomePosition),
        INJECT_FAILURE => Command::InjectFailure(super::failure::request(&c.p)?),
        PREFLIGHT_CALIBRATION => Command::Calibrate(calibration(p)?),
        PREFLIGHT_REBOOT_SHUTDOWN => {
            let v = required(p[0], "reboot/shutdown param1")?;
            Command::RebootShutdown(match v {
                0.0 => PowerAction::Nothing,
                1.0 => PowerAction::Reboot,
                2.0 => PowerAction::Shutdown,
                3.0 => PowerAction::Bootloader,
                v if (0.0..=255.0).contains(&v) && v.fract() == 0.0 => PowerAction::Other(v as u8),
                _ => return Err(denied("reboot/shutdown param1 must be 0..3".into())),
            })
        }
        DO_ORBIT => super::navmodes::orbit_command(c)?,
        _ => return Err((MavResult::MAV_RESULT_UNSUPPORTED, None)),
    };
    Ok(Action::Vehicle(cmd))
}

/// MAV_CMD_PREFLIGHT_CALIBRATION params (PX4): p1 = 1 gyro, p2 = 1 mag, p5 = 1 accel /
/// 2 level horizon; all zero = cancel. Baro (p3), RC (p4), p5 = 4 (quick accel),
/// airspeed / ESC (p6, p7) are not simulated: UNSUPPORTED with a reason. NaN = 0.
fn calibration(p: &[f32; 7]) -> Result<CalibrationRequest, Refusal> {
    // MAVSDK leaves params 6 and 7 unset (NaN): unset means 0.
    let mut v = [0.0f64; 7];
    for (i, x) in p.iter().enumerate() {
        v[i] = opt_finite(*x, "calibration param")?.unwrap_or(0.0);
    }
    let unsupported = |what: &str| {
        Err((
            MavResult::MAV_RESULT_UNSUPPORTED,
            Some(format!("[cal] {what} calibration not supported")),
        ))
    };
    match v {
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0] => Ok(CalibrationRequest::Cancel),
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0] => Ok(CalibrationRequest::Gyro),
        [0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0] => Ok(CalibrationRequest::Mag),
        [0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0] => Ok(CalibrationRequest::Accel),
        [0.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0] => Ok(CalibrationRequest::Level),
        [_, _, x, _, _, _, _] if x != 0.0 => unsupported("baro"),
        [_, _, _, x, _, _, _] if x != 0.0 => unsupported("RC"),
        [_, _, _, _, _, x, _] if x != 0.0 => unsupported("airspeed"),
        [_, _, _, _, _, _, x] if x != 0.0 => unsupported("ESC"),
        _ => Err(denied(
            "[cal] one calibration at a time: gyro (p1), mag (p2), accel / level (p5)".into(),
        )),
    }
}

/// A mission sequence number param: NaN = unset, else an integer 0..65535.
fn seq_param(v: f32) -> Result<Option<u16>, Refusal> {
    match opt_finite(v, "mission item")? {
        None => Ok(None),
        Some(x) if (0.0..=65535.0).contains(&x) && x.fract() == 0.0 => Ok(Some(x as u16)),
        Some(_) => Err(denied("mission item number out of range".into())),
    }
}

/// The MAV_RESULT of a vehicle answer and the reason to publish, if any.
pub fn map_result(r: &CommandResult) -> (MavResult, Option<&str>) {
    match r {
        CommandResult::Accepted => (MavResult::MAV_RESULT_ACCEPTED, None),
        CommandResult::Denied(t) => (MavResult::MAV_RESULT_DENIED, Some(t)),
        CommandResult::TemporarilyRejected(t) => {
            (MavResult::MAV_RESULT_TEMPORARILY_REJECTED, Some(t))
        }
        CommandResult::Unsupported => (MavResult::MAV_RESULT_UNSUPPORTED, None),
        CommandResult::Failed(t) => (MavResult::MAV_RESULT_FAILED, Some(t)),
    }
}

/// Last answer per (sender, command id), to re-acknowledge retransmissions
/// (confirmation > 0 with identical params, within [`RETRANSMIT_WINDOW`] of the first)
/// without acting twice.
#[derive(Default)]
pub struct AckCache {
    entries: Vec<CacheEntry>,
}

struct CacheEntry {
    at: Instant,
    sysid: u8,
    compid: u8,
    id: u16,
    key: [u32; 10],
    result: MavResult,
}

/// A repeat later than this after the first is a new command. Wall time: client retries
/// are paced in wall time (MAVSDK: 0.5 s, 3 times) whatever the speedup.
pub const RETRANSMIT_WINDOW: Duration = Duration::from_secs(5);

/// At most this many cached answers (oldest dropped).
const CACHE_LEN: usize = 16;

fn key(c: &CmdIn) -> [u32; 10] {
    let mut k = [0u32; 10];
    for (i, v) in c.p.iter().enumerate() {
        k[i] = v.to_bits();
    }
    if let Some((x, y, f)) = c.int {
        k[7] = x as u32;
        k[8] = y as u32;
        k[9] = u32::from(f) | 0x100;
    }
    k
}

impl AckCache {
    /// The cached result if `c` is a retransmission of the last command `id` from this sender.
    pub fn retransmission(
        &self,
        sysid: u8,
        compid: u8,
        c: &CmdIn,
        at: Instant,
    ) -> Option<MavResult> {
        if c.confirmation == 0 {
            return None;
        }
        let k = key(c);
        self.entries
            .iter()
            .find(|e| e.sysid == sysid && e.compid == compid && e.id == c.id)
            .filter(|e| e.key == k && at.saturating_duration_since(e.at) <= RETRANSMIT_WINDOW)
            .map(|e| e.result)
    }

    /// Remember the answer to `c`.
    pub fn store(&mut self, sysid: u8, compid: u8, c: &CmdIn, result: MavResult, at: Instant) {
        self.entries
            .retain(|e| !(e.sysid == sysid && e.compid == compid && e.id == c.id));
        if self.entries.len() >= CACHE_LEN {
            self.entries.remove(0);
        }
        self.entries.push(CacheEntry {
            at,
            sysid,
            compid,
            id: c.id,
            key: key(c),
            result,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::autopilot::status::FlightMode;

    fn long(id: u16, p: [f32; 7]) -> CmdIn {
        CmdIn {
            id,
            p,
            int: None,
            confirmation: 0,
        }
    }

    fn status() -> VehicleStatus {
        super::super::test_status()
    }

    const N: f32 = f32::NAN;

    #[test]
    fn nan_is_unset_and_inf_is_denied() {
        let s = status();
        let a = translate(&long(id::NAV_TAKEOFF, [N; 7]), &s).unwrap();
        assert_eq!(
            a,
            Action::Vehicle(Command::Takeoff {
                alt_amsl_m: None,
                yaw_rad: None
            })
        );
        let e = translate(
            &long(id::NAV_TAKEOFF, [N, N, N, N, N, N, f32::INFINITY]),
            &s,
        )
        .unwrap_err();
        assert_eq!(e.0, MavResult::MAV_RESULT_DENIED);
        let e = translate(&long(id::COMPONENT_ARM_DISARM, [N; 7]), &s).unwrap_err();
        assert_eq!(e.0, MavResult::MAV_RESULT_DENIED);
    }

    #[test]
    fn set_mode_ignores_armed_bit_and_maps_px4_modes() {
        let s = status();
        let a = translate(&long(id::DO_SET_MODE, [129.0, 4.0, 4.0, N, N, N, N]), &s).unwrap();
        assert_eq!(a, Action::Vehicle(Command::SetMode(FlightMode::Mission)));
        let e = translate(&long(id::DO_SET_MODE, [1.0, 5.0, 0.0, N, N, N, N]), &s).unwrap_err();
        assert_eq!(e.0, MavResult::MAV_RESULT_UNSUPPORTED);
        assert!(e.1.is_some());
    }

    #[test]
    fn reposition_int_relative_frame_adds_home_altitude() {
        let s = status();
        let c = CmdIn {
            id: id::DO_REPOSITION,
            p: [N, 1.0, N, 0.5, 0.0, 0.0, 10.0],
            int: Some((473_977_420, 85_455_940, 6)),
            confirmation: 0,
        };
        let home = s.home.unwrap();
        match translate(&c, &s).unwrap() {
            Action::Vehicle(Command::Reposition {
                lat_deg,
                lon_deg,
                alt_amsl_m,
                speed_m_s,
                yaw_rad,
            }) => {
                assert!((lat_deg.unwrap() - 47.397742).abs() < 1e-9);
                assert!((lon_deg.unwrap() - 8.545594).abs() < 1e-9);
                assert!((alt_amsl_m.unwrap() - (home.alt_amsl_m + 10.0)).abs() < 1e-6);
                assert_eq!(speed_m_s, None);
                assert_eq!(yaw_rad, Some(0.5));
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn retransmission_needs_confirmation_same_params_and_a_short_gap() {
        let mut cache = AckCache::default();
        let t0 = Instant::now();
        let mut c = long(id::COMPONENT_ARM_DISARM, [1.0, 0.0, N, N, N, N, N]);
        cache.store(255, 190, &c, MavResult::MAV_RESULT_ACCEPTED, t0);
        assert_eq!(cache.retransmission(255, 190, &c, t0), None);
        c.confirmation = 1;
        let ok = Some(MavResult::MAV_RESULT_ACCEPTED);
        assert_eq!(
            cache.retransmission(255, 190, &c, t0 + Duration::from_millis(500)),
            ok
        );
        assert_eq!(
            cache.retransmission(255, 190, &c, t0 + Duration::from_secs(6)),
            None
        );
        assert_eq!(cache.retransmission(245, 190, &c, t0), None);
        c.p[0] = 0.0;
        assert_eq!(cache.retransmission(255, 190, &c, t0), None);
    }
}
