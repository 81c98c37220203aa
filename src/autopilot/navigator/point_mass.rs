//! A kinematic stand-in for vehicle + controller, for navigator tests and the docs' ground
//! track plot: the velocity command of each [`FlightTask`] (line following with
//! cross-track correction and a braking profile toward `end_m_s`, position hold, vertical
//! take-off and landing) is reached under a 3 m/s² acceleration limit; the ground is at
//! home's level (z = 0). Not the physics model: the real closed loop is `world` + `control`.

use crate::autopilot::control::FlightTask;
use crate::autopilot::StateEstimate;
use crate::Vec3;

/// [s] step of [`PointMass::step`].
pub const DT_S: f64 = 0.02;
/// [m/s²] acceleration limit of the point mass.
pub const ACC_M_S2: f64 = 3.0;

/// Point-mass "vehicle + controller": enough to close the loop around the navigator.
#[derive(Clone, Debug, PartialEq)]
pub struct PointMass {
    /// [m] position, NED about home.
    pub pos: Vec3,
    /// [m/s] velocity, NED.
    pub vel: Vec3,
    /// [µs] simulated time.
    pub t_us: u64,
}

fn clamp_norm(v: Vec3, max: f64) -> Vec3 {
    let n = v.norm();
    if n > max {
        v * (max / n)
    } else {
        v
    }
}

impl PointMass {
    /// At rest on the ground at home, time 0.
    pub fn new() -> Self {
        Self {
            pos: Vec3::zeros(),
            vel: Vec3::zeros(),
            t_us: 0,
        }
    }

    /// The state as a (perfect) estimate.
    pub fn est(&self) -> StateEstimate {
        StateEstimate {
            time_us: self.t_us,
            pos_ned_m: self.pos,
            vel_ned_m_s: self.vel,
            gps_fix: true,
            ..Default::default()
        }
    }

    /// Fly `task` for [`DT_S`].
    pub fn step(&mut self, task: &FlightTask) {
        let k = 1.0;
        let v_des = match *task {
            FlightTask::Idle => Vec3::zeros(),
            FlightTask::Hold { pos_ned_m, .. } => clamp_norm((pos_ned_m - self.pos) * k, 10.0),
            FlightTask::Line {
                from_ned_m,
                to_ned_m,
                cruise_m_s,
                end_m_s,
                ..
            } => {
                let d = to_ned_m - from_ned_m;
                let len = d.norm();
                if len < 1e-6 {
                    clamp_norm((to_ned_m - self.pos) * k, cruise_m_s)
                } else {
                    let u = d / len;
                    let along = (self.pos - from_ned_m).dot(&u);
                    let closest = from_ned_m + u * along.clamp(0.0, len);
                    let remaining = (len - along).max(0.0);
                    let v = cruise_m_s
                        .min((end_m_s * end_m_s + 2.0 * 0.8 * ACC_M_S2 * remaining).sqrt());
                    if remaining <= 0.0 {
                        clamp_norm((to_ned_m - self.pos) * k, cruise_m_s.max(end_m_s))
                    } else {
                        u * v + (closest - self.pos) * 2.0
                    }
                }
            }
            FlightTask::Takeoff {
                xy_ned_m,
                alt_ned_z_m,
                ..
            } => {
                let e = Vec3::new(xy_ned_m[0], xy_ned_m[1], alt_ned_z_m) - self.pos;
                Vec3::new(e.x * k, e.y * k, (e.z * k).clamp(-1.5, 1.5))
            }
            FlightTask::Land {
                xy_ned_m,
                descent_m_s,
                ..
            } => {
                let xy = xy_ned_m.unwrap_or([self.pos.x, self.pos.y]);
                Vec3::new(
                    (xy[0] - self.pos.x) * k,
                    (xy[1] - self.pos.y) * k,
                    descent_m_s,
                )
            }
            FlightTask::Trajectory {
                pos_ned_m,
                vel_ned_m_s,
                ..
            } => {
                let ff = vel_ned_m_s.unwrap_or_else(Vec3::zeros);
                let fb = pos_ned_m.map_or_else(Vec3::zeros, |p| (p - self.pos) * k);
                clamp_norm(ff + fb, 15.0)
            }
            _ => Vec3::zeros(),
        };
        let dv = clamp_norm(v_des - self.vel, ACC_M_S2 * DT_S);
        self.vel += dv;
        self.pos += self.vel * DT_S;
        if self.pos.z > 0.0 {
            self.pos.z = 0.0;
            self.vel.z = self.vel.z.min(0.0);
            if matches!(task, FlightTask::Land { .. } | FlightTask::Idle) {
                self.vel = Vec3::zeros();
            }
        }
        self.t_us += (DT_S * 1e6) as u64;
    }
}

impl Default for PointMass {
    fn default() -> Self {
        Self::new()
    }
}

/// What [`fly_mission`] recorded.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Track {
    /// ([s], [m] NED about home) every tick.
    pub samples: Vec<(f64, Vec3)>,
    /// Items reached, in order (repeats included).
    pub reached: Vec<u16>,
    /// Every event, with its time [s].
    pub events: Vec<(f64, crate::autopilot::status::Event)>,
    /// The mission ended on the ground.
    pub landed: bool,
}

/// Fly `items` from the ground at `home` in Mission mode with the point mass (default
/// parameters) until the landing completes or `max_s` simulated seconds pass.
pub fn fly_mission(
    home: crate::geo::GeoPoint,
    items: Vec<crate::autopilot::mission::MissionItem>,
    max_s: f64,
) -> Track {
    use super::{NavMode, Navigator};
    use crate::autopilot::params::ParamStore;
    use crate::autopilot::status::Event;
    let frame = crate::geo::LocalFrame::new(home);
    let mut nav = Navigator::new(&ParamStore::default());
    nav.set_mission(items);
    let mut pm = PointMass::new();
    nav.set_mode(NavMode::Mission, &pm.est(), &frame);
    let mut track = Track::default();
    let mut events = Vec::new();
    let n = (max_s / DT_S) as usize;
    for _ in 0..n {
        let est = pm.est();
        let task = nav.update(&est, &frame, pm.t_us, &mut events);
        if nav.take_rtl_handover() {
            // As the autopilot does: the mission's RTL item hands over to AUTO.RTL.
            nav.set_mode(NavMode::ReturnToLaunch, &pm.est(), &frame);
        }
        let t_s = pm.t_us as f64 * 1e-6;
        for e in events.drain(..) {
            if let Event::MissionItemReached { seq } = e {
                track.reached.push(seq);
            }
            track.events.push((t_s, e));
        }
        pm.step(&task);
        track.samples.push((pm.t_us as f64 * 1e-6, pm.pos));
        if nav.finished_landing() {
            track.landed = true;
            break;
        }
    }
    track
}
