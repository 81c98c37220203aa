//! ArduCopter's extra status messages, sent only when a ground station asks for them
//! (REQUEST_DATA_STREAM groups, SRn_* or SET_MESSAGE_INTERVAL): NAV_CONTROLLER_OUTPUT,
//! RC_CHANNELS, VIBRATION and POWER_STATUS, each from the vehicle's state
//! (ArduCopter 4.5 GCS_Mavlink.cpp decides what each field means). AHRS2 and
//! EKF_STATUS_REPORT are ardupilotmega-dialect messages this build's dialect lacks.

use mavlink::dialects::common::*;

use crate::autopilot::command::ManualInput;
use crate::autopilot::mission::{MissionFrame, MissionItem};
use crate::autopilot::status::{FlightMode, VehicleStatus};

use super::super::streams::Stream;

/// The streams only the ArduPilot personality serves.
pub fn ap_only(kind: Stream) -> bool {
    matches!(
        kind,
        Stream::NavControllerOutput | Stream::RcChannels | Stream::Vibration | Stream::PowerStatus
    )
}

/// [m/s²] an IMU axis beyond this counts as clipped (ArduPilot's 15.5 g limit on a
/// 16 g accelerometer, AP_InertialSensor).
const CLIP_M_S2: f64 = 15.5 * 9.80665;
/// [s] time constant of the vibration filters (ArduPilot: 5 Hz low pass of the
/// accel, then 2 Hz low pass of the squared deviation).
const VIBE_MEAN_TAU_S: f64 = 1.0 / (2.0 * std::f64::consts::PI * 5.0);
const VIBE_SQ_TAU_S: f64 = 1.0 / (2.0 * std::f64::consts::PI * 2.0);

/// ArduPilot's vibration estimate: the IMU's specific force low-passed, and the
/// low-passed square of its deviation from that mean, per body axis; plus clip counts.
#[derive(Debug, Default, Clone)]
pub struct Vibration {
    mean_m_s2: [f64; 3],
    sq_m2_s4: [f64; 3],
    clips: [u32; 3],
    last_us: Option<u64>,
}

impl Vibration {
    /// Feed one IMU sample [m/s², body FRD] taken at `now_us` [µs sim time].
    pub fn update(&mut self, accel_frd_m_s2: [f64; 3], now_us: u64) {
        let Some(last) = self.last_us.replace(now_us) else {
            self.mean_m_s2 = accel_frd_m_s2;
            return;
        };
        let dt = now_us.saturating_sub(last) as f64 * 1e-6;
        if dt <= 0.0 {
            return;
        }
        let a_mean = dt / (dt + VIBE_MEAN_TAU_S);
        let a_sq = dt / (dt + VIBE_SQ_TAU_S);
        for (i, &a) in accel_frd_m_s2.iter().enumerate() {
            if !a.is_finite() {
                continue;
            }
            if a.abs() > CLIP_M_S2 {
                self.clips[i] = self.clips[i].saturating_add(1);
            }
            self.mean_m_s2[i] += a_mean * (a - self.mean_m_s2[i]);
            let d = a - self.mean_m_s2[i];
            self.sq_m2_s4[i] += a_sq * (d * d - self.sq_m2_s4[i]);
        }
    }

    /// VIBRATION [m/s²] (square root of the filtered squared deviation).
    pub fn message(&self, now_us: u64) -> MavMessage {
        let v = |i: usize| self.sq_m2_s4[i].max(0.0).sqrt() as f32;
        MavMessage::VIBRATION(VIBRATION_DATA {
            time_usec: now_us,
            vibration_x: v(0),
            vibration_y: v(1),
            vibration_z: v(2),
            clipping_0: self.clips[0],
            clipping_1: self.clips[1],
            clipping_2: self.clips[2],
        })
    }
}

/// [deg] heading from the vehicle to a point, and [m] the distance (flat earth about
/// the vehicle, fine for waypoint distances).
fn bearing_dist(s: &VehicleStatus, lat_deg: f64, lon_deg: f64) -> (f64, f64) {
    const R_M: f64 = 6_378_137.0;
    let dn = (lat_deg - s.position.lat_deg).to_radians() * R_M;
    let de =
        (lon_deg - s.position.lon_deg).to_radians() * R_M * s.position.lat_deg.to_radians().cos();
    (de.atan2(dn).to_degrees(), dn.hypot(de))
}

/// The item the vehicle flies to in AUTO: the current mission item when it has a
/// position.
fn target_item<'a>(s: &VehicleStatus, mission: &'a [MissionItem]) -> Option<&'a MissionItem> {
    if s.mode != FlightMode::Mission {
        return None;
    }
    mission
        .get(usize::from(s.mission_current))
        .filter(|it| it.lat_deg.is_some() && it.lon_deg.is_some())
}

/// NAV_CONTROLLER_OUTPUT: nav_roll / nav_pitch = the attitude [deg] (this vehicle's
/// attitude setpoint is not in its status, so the flown attitude stands in);
/// target_bearing / wp_dist / alt_error toward the current mission item in AUTO, else
/// the heading, 0 m, 0 m (ArduCopter reports 0 when it has no waypoint).
pub fn nav_controller_output(s: &VehicleStatus, mission: &[MissionItem]) -> MavMessage {
    let (roll, pitch, yaw) = s.att.euler_angles();
    let heading = yaw.to_degrees().rem_euclid(360.0);
    let (bearing, dist, alt_err) = match target_item(s, mission) {
        Some(it) => {
            let (b, d) = bearing_dist(s, it.lat_deg.unwrap_or(0.0), it.lon_deg.unwrap_or(0.0));
            let alt_amsl = match (it.frame, it.alt_m, s.home) {
                (MissionFrame::Global, Some(a), _) => Some(a),
                (MissionFrame::GlobalRelativeAlt, Some(a), Some(h)) => Some(h.alt_amsl_m + a),
                _ => None,
            };
            let err = alt_amsl.map_or(0.0, |a| a - s.position.alt_amsl_m);
            (b.rem_euclid(360.0), d, err)
        }
        None => (heading, 0.0, 0.0),
    };
    let deg_i16 = |d: f64| (d.round() as i64).clamp(-180, 359) as i16;
    let wrap180 = |d: f64| if d > 180.0 { d - 360.0 } else { d };
    MavMessage::NAV_CONTROLLER_OUTPUT(NAV_CONTROLLER_OUTPUT_DATA {
        nav_roll: roll.to_degrees() as f32,
        nav_pitch: pitch.to_degrees() as f32,
        alt_error: alt_err as f32,
        aspd_error: 0.0,
        xtrack_error: 0.0,
        nav_bearing: deg_i16(wrap180(bearing)),
        target_bearing: deg_i16(wrap180(bearing)),
        wp_dist: dist.round().clamp(0.0, f64::from(u16::MAX)) as u16,
    })
}

/// RC_CHANNELS: the pilot input the link holds (RC_CHANNELS_OVERRIDE's last values, as
/// ArduPilot reports overrides in RC_CHANNELS): ch1 roll, ch2 pitch (low = forward),
/// ch3 throttle, ch4 yaw in 1000..2000 µs; 4 channels; rssi 255 = unknown.
pub fn rc_channels(rc: &ManualInput, now_us: u64) -> MavMessage {
    let pwm = |x: f64| (1500.0 + 500.0 * x.clamp(-1.0, 1.0)).round() as u16;
    MavMessage::RC_CHANNELS(RC_CHANNELS_DATA {
        time_boot_ms: (now_us / 1000) as u32,
        chan1_raw: pwm(rc.roll),
        chan2_raw: pwm(-rc.pitch),
        chan3_raw: (1000.0 + 1000.0 * rc.throttle.clamp(0.0, 1.0)).round() as u16,
        chan4_raw: pwm(rc.yaw),
        chancount: 4,
        rssi: 255,
        ..Default::default()
    })
}

/// POWER_STATUS: the simulated board's 5 V rail and brick (ArduPilot SITL reports
/// Vcc 5000 mV with the brick valid); no servo rail is simulated.
pub fn power_status() -> MavMessage {
    MavMessage::POWER_STATUS(POWER_STATUS_DATA {
        Vcc: 5000,
        Vservo: 0,
        flags: MavPowerStatus::MAV_POWER_STATUS_BRICK_VALID,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vibration_is_zero_when_steady_and_grows_with_shaking() {
        let mut v = Vibration::default();
        for k in 0..500u64 {
            v.update([0.0, 0.0, -9.8], k * 4000);
        }
        let MavMessage::VIBRATION(m) = v.message(2_000_000) else {
            panic!()
        };
        assert!(m.vibration_z < 1e-6);
        for k in 500..1500u64 {
            let s = if k % 2 == 0 { 3.0 } else { -3.0 };
            v.update([0.0, 0.0, -9.8 + s], k * 4000);
        }
        let MavMessage::VIBRATION(m) = v.message(6_000_000) else {
            panic!()
        };
        assert!(
            m.vibration_z > 1.5 && m.vibration_z < 4.0,
            "{}",
            m.vibration_z
        );
        assert!(m.vibration_x < 1e-6);
        assert_eq!(m.clipping_2, 0);
        v.update([0.0, 0.0, -200.0], 6_004_000);
        let MavMessage::VIBRATION(m) = v.message(6_004_000) else {
            panic!()
        };
        assert_eq!(m.clipping_2, 1);
    }

    #[test]
    fn rc_channels_from_sticks() {
        let rc = ManualInput {
            pitch: 1.0,
            roll: 0.5,
            yaw: 0.0,
            throttle: 0.5,
        };
        let MavMessage::RC_CHANNELS(m) = rc_channels(&rc, 0) else {
            panic!()
        };
        assert_eq!(
            (m.chan1_raw, m.chan2_raw, m.chan3_raw, m.chan4_raw),
            (1750, 1000, 1500, 1500)
        );
    }
}
