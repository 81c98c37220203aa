//! Navigator tests against a kinematic point mass that flies the tasks it is given
//! (line tracking with cross-track correction, acceleration-limited, ground at home level).

use super::*;
use crate::autopilot::mission::MissionFrame;

use super::point_mass::{PointMass, DT_S};

mod navmodes;

fn frame() -> LocalFrame {
    LocalFrame::new(GeoPoint {
        lat_deg: 44.289133,
        lon_deg: 20.440053,
        alt_amsl_m: 295.66,
    })
}

fn wp(f: &LocalFrame, n: f64, e: f64, alt_rel: f64) -> MissionItem {
    let g = f.to_geo(&Vec3::new(n, e, 0.0));
    MissionItem::waypoint(g.lat_deg, g.lon_deg, alt_rel)
}

fn item(command: u16, p: [Option<f64>; 4]) -> MissionItem {
    MissionItem {
        command,
        frame: MissionFrame::Mission,
        params: p,
        lat_deg: None,
        lon_deg: None,
        alt_m: None,
        autocontinue: true,
    }
}

fn takeoff(alt_rel: f64) -> MissionItem {
    MissionItem {
        frame: MissionFrame::GlobalRelativeAlt,
        alt_m: Some(alt_rel),
        ..item(cmd::NAV_TAKEOFF, [None; 4])
    }
}

fn land_here() -> MissionItem {
    item(cmd::NAV_LAND, [None; 4])
}

/// One tick of a [`Run`]: when the task was computed, the state after flying it.
#[derive(Clone, Copy, Debug)]
struct Sample {
    /// [µs] simulated time of the navigator update.
    t_us: u64,
    task: FlightTask,
    /// The current item after the update.
    current: u16,
    /// [m] NED after the step.
    pos: Vec3,
    /// [m/s] NED after the step.
    vel: Vec3,
}

struct Run {
    nav: Navigator,
    pm: PointMass,
    f: LocalFrame,
    events: Vec<(u64, Event)>,
    tasks: Vec<FlightTask>,
    samples: Vec<Sample>,
}

impl Run {
    fn new(items: Vec<MissionItem>) -> Self {
        let mut nav = Navigator::new(&ParamStore::default());
        nav.set_mission(items);
        Self {
            nav,
            pm: PointMass::new(),
            f: frame(),
            events: Vec::new(),
            tasks: Vec::new(),
            samples: Vec::new(),
        }
    }

    fn mode(&mut self, m: NavMode) {
        let est = self.pm.est();
        self.nav.set_mode(m, &est, &self.f);
    }

    fn tick(&mut self) -> FlightTask {
        let mut ev = Vec::new();
        let est = self.pm.est();
        let task = self.nav.update(&est, &self.f, self.pm.t_us, &mut ev);
        if self.nav.take_rtl_handover() {
            // What the autopilot does: the mission's RTL item hands over to AUTO.RTL.
            self.mode(NavMode::ReturnToLaunch);
        }
        for e in ev {
            self.events.push((self.pm.t_us, e));
        }
        let t_us = self.pm.t_us;
        self.pm.step(&task);
        self.tasks.push(task);
        self.samples.push(Sample {
            t_us,
            task,
            current: self.nav.current(),
            pos: self.pm.pos,
            vel: self.pm.vel,
        });
        task
    }

    /// Fly until `done` or `max_s` simulated seconds; true when done.
    fn until(&mut self, max_s: f64, done: impl Fn(&Run) -> bool) -> bool {
        let n = (max_s / DT_S) as usize;
        for _ in 0..n {
            self.tick();
            if done(self) {
                return true;
            }
        }
        false
    }

    fn reached(&self) -> Vec<u16> {
        self.events
            .iter()
            .filter_map(|(_, e)| match e {
                Event::MissionItemReached { seq } => Some(*seq),
                _ => None,
            })
            .collect()
    }

    fn time_of(&self, ev: &Event) -> Option<u64> {
        self.events.iter().find(|(_, e)| e == ev).map(|(t, _)| *t)
    }

    /// Position of the first `ev` in the event sequence.
    fn index_of(&self, ev: &Event) -> Option<usize> {
        self.events.iter().position(|(_, e)| e == ev)
    }

    fn currents(&self) -> Vec<u16> {
        self.events
            .iter()
            .filter_map(|(_, e)| match e {
                Event::MissionCurrentChanged { seq } => Some(*seq),
                _ => None,
            })
            .collect()
    }

    fn texts(&self) -> Vec<String> {
        self.events
            .iter()
            .filter_map(|(_, e)| match e {
                Event::Text { text, .. } => Some(text.clone()),
                _ => None,
            })
            .collect()
    }

    /// [m/s] mean NED velocity over the samples `pick` selects, and how many there were.
    fn mean_vel(&self, pick: impl Fn(&Sample) -> bool) -> (Vec3, usize) {
        let v: Vec<Vec3> = self
            .samples
            .iter()
            .filter(|s| pick(s))
            .map(|s| s.vel)
            .collect();
        let n = v.len();
        (v.iter().sum::<Vec3>() / n.max(1) as f64, n)
    }
}

/// [µs since the UNIX epoch] 2023-11-14 at `h:m:s` UTC (1 699 920 000 s is its midnight).
fn utc(h: u64, m: u64, s: u64) -> u64 {
    (1_699_920_000 + h * 3600 + m * 60 + s) * 1_000_000
}

fn assert_never_backwards(seqs: &[u16]) {
    assert!(seqs.windows(2).all(|w| w[0] <= w[1]), "{seqs:?}");
}

#[test]
fn takeoff_waypoints_land_reaches_every_item_in_order() {
    let f = frame();
    let items = vec![
        takeoff(10.0),
        wp(&f, 50.0, 0.0, 10.0),
        wp(&f, 50.0, 50.0, 10.0),
        wp(&f, 0.0, 50.0, 10.0),
        land_here(),
    ];
    let mut r = Run::new(items);
    assert_eq!(r.nav.mission_state(), MissionState::NotStarted);
    r.mode(NavMode::Mission);
    assert!(matches!(r.tick(), FlightTask::Takeoff { .. }));
    assert!(r.until(200.0, |r| r.nav.finished_landing()));
    assert_eq!(r.reached(), vec![0, 1, 2, 3, 4]);
    assert_eq!(r.nav.mission_state(), MissionState::Complete);
    // Landed in place at the last waypoint (0 N, 50 E), on the ground.
    assert!(
        (r.pm.pos - Vec3::new(0.0, 50.0, 0.0)).norm() < 0.3,
        "{}",
        r.pm.pos
    );
    assert_eq!(r.tick(), FlightTask::Idle);
    let states: Vec<_> = r
        .events
        .iter()
        .filter_map(|(_, e)| match e {
            Event::MissionStateChanged(s) => Some(*s),
            _ => None,
        })
        .collect();
    assert_eq!(
        states,
        vec![
            MissionState::NotStarted,
            MissionState::Active,
            MissionState::Complete
        ]
    );
    // Line tasks carry the planned legs exactly: from waypoint to waypoint.
    let w1 = f.to_ned(&GeoPoint {
        alt_amsl_m: 305.66,
        ..f.to_geo(&Vec3::new(50.0, 0.0, 0.0))
    });
    assert!(r.tasks.iter().any(
        |t| matches!(t, FlightTask::Line { from_ned_m, .. } if (from_ned_m - w1).norm() < 1e-6)
    ));
}

#[test]
fn corners_slow_down_straight_legs_do_not() {
    let f = frame();
    // 0 → 100 N → 200 N (straight) → 200 N 100 E (90°) → 100 N 100 E... (180° back).
    let items = vec![
        takeoff(10.0),
        wp(&f, 100.0, 0.0, 10.0),
        wp(&f, 200.0, 0.0, 10.0),
        wp(&f, 200.0, 100.0, 10.0),
        wp(&f, 200.0, 0.0, 10.0),
    ];
    let mut r = Run::new(items);
    r.mode(NavMode::Mission);
    assert!(r.until(200.0, |r| r.nav.mission_state() == MissionState::Complete));
    let ends: Vec<f64> = r
        .tasks
        .iter()
        .filter_map(|t| match t {
            FlightTask::Line { end_m_s, .. } => Some(*end_m_s),
            _ => None,
        })
        .collect();
    let mut distinct = ends.clone();
    distinct.dedup();
    // Into wp1: straight on → cruise (MPC_XY_CRUISE); into wp2: 90° → √(1.5·r) with r the
    // acceptance radius NAV_ACC_RAD (1.22 m/s at 1 m); into wp3: reversal → 0; last → 0.
    let cruise = r.nav.config().cruise_m_s;
    let corner = (1.5 * r.nav.config().acc_rad_m).sqrt();
    assert!(cruise > corner);
    assert_eq!(distinct.len(), 4, "{distinct:?}");
    assert!((distinct[0] - cruise).abs() < 1e-9);
    assert!((distinct[1] - corner).abs() < 1e-6, "{distinct:?}");
    assert!(distinct[2].abs() < 1e-6 && distinct[3] == 0.0);
    // Mission over without LAND/RTL: holds at the last waypoint.
    let last = r.tick();
    match last {
        FlightTask::Hold { pos_ned_m, .. } => {
            assert!((pos_ned_m.xy() - Vec3::new(200.0, 0.0, 0.0).xy()).norm() < 0.5)
        }
        t => panic!("{t:?}"),
    }
}

#[test]
fn every_item_type_is_stepped_through_and_reported() {
    let f = frame();
    let s = Some;
    let home2 = f.to_geo(&Vec3::new(10.0, 10.0, 0.0));
    let mut set_home = item(cmd::DO_SET_HOME, [s(0.0), None, None, None]);
    set_home.frame = MissionFrame::Global;
    set_home.lat_deg = Some(home2.lat_deg);
    set_home.lon_deg = Some(home2.lon_deg);
    set_home.alt_m = Some(home2.alt_amsl_m);
    let mut loiter_t = wp(&f, 30.0, 30.0, 10.0);
    loiter_t.command = cmd::NAV_LOITER_TIME;
    loiter_t.params = [s(3.0), None, None, None];
    let items = vec![
        takeoff(10.0),                                                 // 0
        item(cmd::DO_CHANGE_SPEED, [s(1.0), s(4.0), None, None]),      // 1
        wp(&f, 30.0, 0.0, 10.0),                                       // 2
        item(cmd::DO_MOUNT_CONTROL, [s(-45.0), s(0.0), s(0.0), None]), // 3
        item(cmd::DO_SET_CAM_TRIGG_DIST, [s(20.0), None, None, None]), // 4
        item(
            cmd::DO_GIMBAL_MANAGER_PITCHYAW,
            [s(-90.0), s(0.0), None, None],
        ), // 5
        item(
            cmd::DO_GIMBAL_MANAGER_CONFIGURE,
            [s(-2.0), s(-2.0), None, None],
        ), // 6
        item(cmd::IMAGE_START_CAPTURE, [s(0.0), s(2.0), s(0.0), None]), // 7
        item(cmd::IMAGE_STOP_CAPTURE, [s(0.0), None, None, None]),     // 8
        item(cmd::VIDEO_START_CAPTURE, [s(0.0), None, None, None]),    // 9
        item(cmd::VIDEO_STOP_CAPTURE, [s(0.0), None, None, None]),     // 10
        loiter_t,                                                      // 11
        item(cmd::NAV_DELAY, [s(2.0), None, None, None]),              // 12
        item(cmd::CONDITION_DELAY, [s(1.5), None, None, None]),        // 13
        set_home,                                                      // 14
        item(cmd::DO_CHANGE_SPEED, [s(1.0), s(-2.0), None, None]),     // 15
        // A leg after the condition, so that it is met in flight: the RTL item ends the
        // mission at once (PX4 hands over to AUTO.RTL), skipping what is still held back.
        wp(&f, 0.0, 40.0, 10.0),                    // 16
        item(cmd::NAV_RETURN_TO_LAUNCH, [None; 4]), // 17
    ];
    crate::autopilot::mission::validate_mission(&items).unwrap();
    let mut r = Run::new(items);
    r.mode(NavMode::Mission);
    assert!(r.until(400.0, |r| r.nav.finished_landing()));
    assert_eq!(r.reached(), (0..=17).collect::<Vec<u16>>());
    // DO_CHANGE_SPEED 4 m/s applies to the leg that follows; -2 restores the default.
    let cruise_to_wp2 = r.tasks.iter().find_map(|t| match t {
        FlightTask::Line { cruise_m_s, .. } => Some(*cruise_m_s),
        _ => None,
    });
    assert_eq!(cruise_to_wp2, Some(4.0));
    // Payload items are logged.
    let texts = r.texts();
    assert!(
        texts
            .iter()
            .any(|t| t.contains("DO_MOUNT_CONTROL: gimbal to pitch -45°")),
        "{texts:?}"
    );
    assert!(
        texts
            .iter()
            .any(|t| t.contains("camera triggers every 20 m")),
        "{texts:?}"
    );
    assert_eq!(
        texts
            .iter()
            .filter(|t| t.contains("no payload fitted"))
            .count(),
        8
    );
    // DO_SET_HOME reports the new home.
    assert!(r
        .events
        .iter()
        .any(|(_, e)| *e == Event::HomeChanged(home2)));
    // Loiter 3 s and delay 2 s hold the vehicle on the simulated clock; the condition
    // delay of 1.5 s does not: it holds back the DO items after it (DO_SET_HOME,
    // DO_CHANGE_SPEED) while the RTL begins.
    let t11 = r.time_of(&Event::MissionItemReached { seq: 11 }).unwrap();
    let t12 = r
        .time_of(&Event::MissionCurrentChanged { seq: 12 })
        .unwrap();
    let t13 = r
        .time_of(&Event::MissionCurrentChanged { seq: 13 })
        .unwrap();
    let t14 = r
        .time_of(&Event::MissionCurrentChanged { seq: 14 })
        .unwrap();
    let t16 = r
        .time_of(&Event::MissionCurrentChanged { seq: 16 })
        .unwrap();
    assert!((t12 - t11) as f64 * 1e-6 >= 3.0 && (t12 - t11) as f64 * 1e-6 < 3.1);
    assert!(((t13 - t12) as f64 * 1e-6 - 2.0).abs() < 0.05);
    assert!(t14 == t13 && t16 == t13, "{t13} {t14} {t16}");
    let met = r.time_of(&Event::MissionItemReached { seq: 13 }).unwrap();
    assert!(
        ((met - t13) as f64 * 1e-6 - 1.5).abs() < 0.025,
        "{}",
        met - t13
    );
    let home_set = r.time_of(&Event::HomeChanged(home2)).unwrap();
    assert_eq!(home_set, met);
    assert_eq!(r.time_of(&Event::MissionItemReached { seq: 15 }), Some(met));
    // RTL (to the frame's home: the caller rebuilds the frame on HomeChanged) lands at home.
    assert!(r.pm.pos.norm() < 0.3, "{}", r.pm.pos);
}

#[test]
fn do_jump_repeats_the_stretch() {
    let f = frame();
    let items = vec![
        takeoff(10.0),
        wp(&f, 20.0, 0.0, 10.0),
        wp(&f, 20.0, 20.0, 10.0),
        item(cmd::DO_JUMP, [Some(1.0), Some(2.0), None, None]),
        wp(&f, 0.0, 20.0, 10.0),
        land_here(),
    ];
    let mut r = Run::new(items);
    r.mode(NavMode::Mission);
    assert!(r.until(300.0, |r| r.nav.finished_landing()));
    assert_eq!(r.reached(), vec![0, 1, 2, 3, 1, 2, 3, 1, 2, 3, 4, 5]);
}

#[test]
fn waypoint_hold_time_and_acceptance_radius() {
    let f = frame();
    let mut w = wp(&f, 30.0, 0.0, 10.0);
    w.params = [Some(4.0), Some(5.0), None, Some(90.0)];
    let items = vec![takeoff(10.0), w, wp(&f, 30.0, 30.0, 10.0)];
    let mut r = Run::new(items);
    r.mode(NavMode::Mission);
    assert!(r.until(100.0, |r| r.nav.current() == 2));
    let t_reach = r.time_of(&Event::MissionItemReached { seq: 1 }).unwrap();
    let t_next = r.time_of(&Event::MissionCurrentChanged { seq: 2 }).unwrap();
    assert!(((t_next - t_reach) as f64 * 1e-6 - 4.0).abs() < 0.05);
    // Yaw p4 = 90° is passed to the controller; the leg ends at rest (hold time).
    let line = r.tasks.iter().find_map(|t| match t {
        FlightTask::Line {
            yaw_rad, end_m_s, ..
        } => Some((*yaw_rad, *end_m_s)),
        _ => None,
    });
    let (yaw, end) = line.unwrap();
    assert!((yaw.unwrap() - std::f64::consts::FRAC_PI_2).abs() < 1e-12 && end == 0.0);
}

#[test]
fn pause_and_resume_at_the_current_item() {
    let f = frame();
    let items = vec![takeoff(10.0), wp(&f, 200.0, 0.0, 10.0), land_here()];
    let mut r = Run::new(items);
    r.mode(NavMode::Mission);
    assert!(r.until(100.0, |r| r.pm.pos.x > 60.0));
    r.mode(NavMode::Loiter);
    assert_eq!(r.nav.mission_state(), MissionState::Paused);
    let x_pause = r.pm.pos.x;
    r.until(20.0, |_| false);
    // Stopped within the braking distance (10²/(2·3) ≈ 17 m) and holding.
    assert!(
        r.pm.pos.x > x_pause && r.pm.pos.x < x_pause + 20.0,
        "{} {}",
        x_pause,
        r.pm.pos.x
    );
    assert!(r.pm.vel.norm() < 0.1);
    assert!(matches!(r.tasks.last(), Some(FlightTask::Hold { .. })));
    assert_eq!(r.nav.current(), 1);
    r.mode(NavMode::Mission);
    assert_eq!(r.nav.mission_state(), MissionState::Active);
    assert!(r.until(200.0, |r| r.nav.finished_landing()));
    assert_eq!(r.reached(), vec![0, 1, 2]);
    assert!((r.pm.pos - Vec3::new(200.0, 0.0, 0.0)).norm() < 0.3);
}

#[test]
fn set_current_mid_flight_and_out_of_range() {
    let f = frame();
    let items = vec![
        takeoff(10.0),
        wp(&f, 100.0, 0.0, 10.0),
        wp(&f, 100.0, 100.0, 10.0),
        wp(&f, 0.0, 100.0, 10.0),
    ];
    let mut r = Run::new(items);
    assert!(!r.nav.set_current(4));
    r.mode(NavMode::Mission);
    assert!(r.until(100.0, |r| r.pm.pos.x > 30.0));
    assert!(r.nav.set_current(3));
    assert_eq!(r.nav.current(), 3);
    assert!(r.until(200.0, |r| r.nav.mission_state() == MissionState::Complete));
    assert_eq!(r.reached(), vec![0, 3]);
    assert!(
        (r.pm.pos - Vec3::new(0.0, 100.0, -10.0)).norm() < 2.0,
        "{}",
        r.pm.pos
    );
}

#[test]
fn new_mission_in_flight_replaces_the_old_from_item_0() {
    let f = frame();
    let mut r = Run::new(vec![takeoff(10.0), wp(&f, 300.0, 0.0, 10.0), land_here()]);
    r.mode(NavMode::Mission);
    assert!(r.until(100.0, |r| r.pm.pos.x > 50.0));
    r.nav
        .set_mission(vec![takeoff(10.0), wp(&f, 0.0, -50.0, 15.0), land_here()]);
    assert_eq!(r.nav.current(), 0);
    assert!(r.until(200.0, |r| r.nav.finished_landing()));
    // Item 0 of the new mission (take-off, already above 10 m) at once, then the new legs.
    assert_eq!(r.reached(), vec![0, 0, 1, 2]);
    assert!(
        (r.pm.pos - Vec3::new(0.0, -50.0, 0.0)).norm() < 0.3,
        "{}",
        r.pm.pos
    );
}

#[test]
fn new_mission_after_the_end_in_the_air_is_flown_but_not_after_landing() {
    let f = frame();
    let mut r = Run::new(vec![takeoff(10.0), wp(&f, 30.0, 0.0, 10.0)]);
    r.mode(NavMode::Mission);
    assert!(r.until(100.0, |r| r.nav.mission_state() == MissionState::Complete));
    r.nav
        .set_mission(vec![wp(&f, 30.0, 30.0, 10.0), land_here()]);
    assert_eq!(r.nav.mission_state(), MissionState::Active);
    assert!(r.until(100.0, |r| r.nav.finished_landing()));
    assert!(
        (r.pm.pos - Vec3::new(30.0, 30.0, 0.0)).norm() < 0.3,
        "{}",
        r.pm.pos
    );
    r.nav.set_mission(vec![wp(&f, 0.0, 0.0, 10.0)]);
    assert_eq!(r.nav.mission_state(), MissionState::NotStarted);
    assert_eq!(r.tick(), FlightTask::Idle);
}

#[test]
fn rtl_from_anywhere_climbs_returns_descends_and_lands_at_home() {
    // (start NED, RTL climb expected): low and far, high and far, right above home, on a slant.
    let cases = [
        (Vec3::new(300.0, -200.0, -20.0), true),
        (Vec3::new(-150.0, 400.0, -90.0), false),
        (Vec3::new(0.5, 0.5, -45.0), false),
        (Vec3::new(40.0, 40.0, -5.0), true),
    ];
    for (start, climbs) in cases {
        let mut r = Run::new(vec![]);
        r.nav.set_landed(false);
        r.pm.pos = start;
        r.mode(NavMode::ReturnToLaunch);
        assert!(r.until(400.0, |r| r.nav.finished_landing()), "{start}");
        assert!(r.pm.pos.norm() < 0.3, "{start}: landed at {}", r.pm.pos);
        let max_alt = r
            .tasks
            .iter()
            .filter_map(|t| match t {
                FlightTask::Line { to_ned_m, .. } => Some(-to_ned_m.z),
                _ => None,
            })
            .fold(0.0, f64::max);
        if climbs {
            assert!((max_alt - 60.0).abs() < 1e-6, "{start}: {max_alt}");
        } else {
            // (The return leg keeps the altitude AMSL: in the tangent frame home at that altitude
            // is a few cm higher — earth curvature, 427 m away: 1.4 cm.)
            assert!(max_alt <= -start.z + 0.05, "{start}: climbed to {max_alt}");
        }
        // Descends to RTL_DESCEND_ALT (30 m) above home before the landing when higher.
        let first_land = r
            .tasks
            .iter()
            .position(|t| matches!(t, FlightTask::Land { .. }))
            .unwrap();
        let descend = r.tasks[..first_land].iter().rev().find_map(|t| match t {
            FlightTask::Line { to_ned_m, .. } => Some(*to_ned_m),
            _ => None,
        });
        let descend = descend.unwrap();
        let highest = max_alt.max(-start.z);
        if highest > 30.8 {
            assert!(
                (descend - Vec3::new(0.0, 0.0, -30.0)).norm() < 1e-6,
                "{start}: {descend}"
            );
        }
        // The landing starts above home.
        assert!(r.tasks[first_land..].iter().all(|t| matches!(t, FlightTask::Land { xy_ned_m: Some(xy), .. } if xy[0].hypot(xy[1]) < 1e-6) || *t == FlightTask::Idle));
    }
}

#[test]
fn modes_takeoff_land_reposition_loiter() {
    let f = frame();
    let mut r = Run::new(vec![]);
    r.mode(NavMode::Takeoff { alt_amsl_m: None });
    assert!(r.until(30.0, |r| r.nav.takeoff_done()));
    assert!((-r.pm.pos.z - 2.5).abs() < 0.81);
    let target = f.to_geo(&Vec3::new(60.0, 80.0, -20.0));
    r.mode(NavMode::Reposition {
        target,
        speed_m_s: Some(5.0),
        yaw_rad: None,
    });
    r.until(60.0, |_| false);
    assert!(
        (r.pm.pos - Vec3::new(60.0, 80.0, -20.0)).norm() < 0.2,
        "{}",
        r.pm.pos
    );
    let spot = f.to_geo(&Vec3::new(70.0, 80.0, 0.0));
    r.mode(NavMode::Land {
        at: Some((spot.lat_deg, spot.lon_deg)),
    });
    assert!(r.until(120.0, |r| r.nav.finished_landing()));
    assert!(
        (r.pm.pos - Vec3::new(70.0, 80.0, 0.0)).norm() < 0.3,
        "{}",
        r.pm.pos
    );
    assert_eq!(r.nav.mission_state(), MissionState::NoMission);
}

#[test]
fn mission_started_on_the_ground_takes_off_into_it() {
    let f = frame();
    let mut r = Run::new(vec![wp(&f, 40.0, 0.0, 15.0), land_here()]);
    r.mode(NavMode::Mission);
    assert!(
        matches!(r.tick(), FlightTask::Takeoff { alt_ned_z_m, .. } if (alt_ned_z_m + 2.5).abs() < 0.01)
    );
    assert!(r.until(100.0, |r| r.nav.finished_landing()));
    assert_eq!(r.reached(), vec![0, 1]);
}

#[test]
fn loiter_unlimited_holds_until_set_current() {
    let f = frame();
    let mut l = wp(&f, 20.0, 0.0, 10.0);
    l.command = cmd::NAV_LOITER_UNLIM;
    let mut r = Run::new(vec![takeoff(10.0), l, land_here()]);
    r.mode(NavMode::Mission);
    r.until(120.0, |_| false);
    assert_eq!(r.nav.current(), 1);
    assert_eq!(r.reached(), vec![0, 1]);
    assert!((r.pm.pos - Vec3::new(20.0, 0.0, -10.0)).norm() < 0.2);
    assert!(r.nav.set_current(2));
    assert!(r.until(60.0, |r| r.nav.finished_landing()));
}

#[test]
fn params_are_registered_and_applied() {
    let mut p = ParamStore::default();
    for name in [
        "NAV_ACC_RAD",
        "NAV_MC_ALT_RAD",
        "MIS_TAKEOFF_ALT",
        "MIS_DIST_1WP",
        "RTL_RETURN_ALT",
        "RTL_DESCEND_ALT",
    ] {
        assert!(p.index_of(name).is_some(), "{name}");
    }
    let mut nav = Navigator::new(&p);
    assert_eq!(nav.config().acc_rad_m, 1.0);
    p.set("NAV_ACC_RAD", 5.0).unwrap();
    p.set("MIS_DIST_1WP", 100.0).unwrap();
    nav.apply_params(&p);
    assert_eq!(nav.config().acc_rad_m, 5.0);
    let f = frame();
    nav.set_mission(vec![wp(&f, 150.0, 0.0, 10.0)]);
    let est = StateEstimate::default();
    let e = nav.check_first_waypoint(&est, &f).unwrap_err();
    assert_eq!(
        e,
        "first waypoint is 150 m away, farther than MIS_DIST_1WP 100 m"
    );
    nav.set_mission(vec![wp(&f, 50.0, 0.0, 10.0)]);
    assert_eq!(nav.check_first_waypoint(&est, &f), Ok(()));
}

#[test]
fn nav_delay_until_a_time_of_day_with_the_hour_ignored() {
    let f = frame();
    let s = Some;
    // Minute 14, second 0 of whatever hour comes first.
    let delay = item(cmd::NAV_DELAY, [s(-1.0), s(-1.0), s(14.0), s(0.0)]);
    let items = vec![takeoff(10.0), delay, wp(&f, 20.0, 0.0, 10.0)];
    crate::autopilot::mission::validate_mission(&items).unwrap();
    let mut r = Run::new(items);
    // Simulated time 0 is 22:13:20 UTC: the hold ends at 22:14:00, 40 s in.
    r.nav.set_utc_start_us(utc(22, 13, 20));
    r.mode(NavMode::Mission);
    assert!(r.until(100.0, |r| r.nav.current() == 2));
    let begin = r.time_of(&Event::MissionCurrentChanged { seq: 1 }).unwrap();
    let end = r.time_of(&Event::MissionCurrentChanged { seq: 2 }).unwrap();
    assert!(begin < 15_000_000, "take-off took {begin} µs");
    assert_eq!(end, 40_000_000);
    // It holds position meanwhile.
    let (v, n) = r.mean_vel(|s| s.t_us > begin + 2_000_000 && s.t_us < end);
    assert!(n > 100 && v.norm() < 0.05, "{v} over {n}");
    let said = format!(
        "NAV_DELAY: holding until 22:14:00 UTC ({:.0} s)",
        (end - begin) as f64 * 1e-6
    );
    assert!(r.texts().contains(&said), "{said}: {:?}", r.texts());
}

#[test]
fn nav_delay_until_a_time_of_day_with_the_hour_set_wraps_past_midnight() {
    let f = frame();
    let s = Some;
    let delay = item(cmd::NAV_DELAY, [s(-1.0), s(0.0), s(0.0), s(5.0)]);
    let items = vec![takeoff(10.0), delay, wp(&f, 20.0, 0.0, 10.0)];
    let mut r = Run::new(items);
    // Simulated time 0 is 23:59:40 UTC; 00:00:05 of the next day is 25 s in.
    r.nav.set_utc_start_us(utc(23, 59, 40));
    r.mode(NavMode::Mission);
    assert!(r.until(100.0, |r| r.nav.current() == 2));
    let end = r.time_of(&Event::MissionCurrentChanged { seq: 2 }).unwrap();
    assert_eq!(end, 25_000_000);
    // The same item started at 00:00:06 waits almost a day: the next 00:00:05.
    let mut late = Run::new(vec![
        takeoff(10.0),
        item(cmd::NAV_DELAY, [s(-1.0), s(0.0), s(0.0), s(5.0)]),
    ]);
    late.nav.set_utc_start_us(utc(24, 0, 6));
    late.mode(NavMode::Mission);
    late.until(120.0, |_| false);
    assert_eq!(late.nav.current(), 1);
    assert_eq!(late.nav.mission_state(), MissionState::Active);
    let t = late.texts();
    assert!(
        t.iter()
            .any(|t| t.starts_with("NAV_DELAY: holding until 00:00:05 UTC")),
        "{t:?}"
    );
}

#[test]
fn condition_delay_holds_back_the_do_items_not_the_vehicle() {
    let f = frame();
    let s = Some;
    let items = vec![
        takeoff(10.0),                                            // 0
        wp(&f, 100.0, 0.0, 10.0),                                 // 1: passed at cruise
        item(cmd::CONDITION_DELAY, [s(5.0), None, None, None]),   // 2
        item(cmd::DO_CHANGE_SPEED, [s(1.0), s(4.0), None, None]), // 3: 5 s after item 1
        wp(&f, 300.0, 0.0, 10.0),                                 // 4
        land_here(),                                              // 5
    ];
    crate::autopilot::mission::validate_mission(&items).unwrap();
    let mut r = Run::new(items);
    r.mode(NavMode::Mission);
    assert!(r.until(300.0, |r| r.nav.finished_landing()));
    let t1 = r.time_of(&Event::MissionItemReached { seq: 1 }).unwrap();
    let cruise = r.nav.config().cruise_m_s;
    // The vehicle does not stop at the condition: it keeps (nearly) the cruise speed for
    // the whole delay, flying on to item 4, which is current at once.
    let slowest = r
        .samples
        .iter()
        .filter(|s| s.t_us > t1 && s.t_us < t1 + 5_000_000)
        .map(|s| s.vel.xy().norm())
        .fold(f64::INFINITY, f64::min);
    assert!(slowest > 0.9 * cruise, "slowed to {slowest} m/s");
    assert_eq!(
        r.time_of(&Event::MissionCurrentChanged { seq: 4 }),
        Some(t1)
    );
    // DO_CHANGE_SPEED takes effect 5 s after item 1 (to the navigator tick, 20 ms), on the
    // leg being flown: the first Line at 4 m/s.
    let t_change = r
        .samples
        .iter()
        .find(|s| matches!(s.task, FlightTask::Line { cruise_m_s, .. } if cruise_m_s == 4.0))
        .map(|s| s.t_us)
        .unwrap();
    let late = t_change as f64 * 1e-6 - (t1 as f64 * 1e-6 + 5.0);
    assert!((0.0..=0.02).contains(&late), "{late} s after the delay");
    assert!(r.samples.iter().all(|s| s.t_us >= t_change
        || !matches!(s.task, FlightTask::Line { cruise_m_s, .. } if cruise_m_s < cruise)));
    // ... and the vehicle slows to it.
    let (v, _) = r.mean_vel(|s| s.t_us > t_change + 3_000_000 && s.t_us < t_change + 4_000_000);
    assert!((v.xy().norm() - 4.0).abs() < 0.05, "{v}");
    // Every item reached, in order; the held-back ones when they ran; current never back.
    assert_eq!(r.reached(), vec![0, 1, 2, 3, 4, 5]);
    assert_eq!(
        r.time_of(&Event::MissionItemReached { seq: 2 }),
        Some(t_change)
    );
    assert_eq!(
        r.time_of(&Event::MissionItemReached { seq: 3 }),
        Some(t_change)
    );
    assert_eq!(r.currents(), vec![0, 1, 2, 3, 4, 5]);
}

#[test]
fn condition_delay_not_met_by_the_next_waypoint_skips_its_do_items() {
    let f = frame();
    let s = Some;
    let items = vec![
        takeoff(10.0),                                                 // 0
        wp(&f, 30.0, 0.0, 10.0),                                       // 1
        item(cmd::CONDITION_DELAY, [s(30.0), None, None, None]),       // 2
        item(cmd::DO_CHANGE_SPEED, [s(1.0), s(4.0), None, None]),      // 3
        item(cmd::DO_MOUNT_CONTROL, [s(-45.0), s(0.0), s(0.0), None]), // 4
        wp(&f, 80.0, 0.0, 10.0),                                       // 5: ~6 s later
        land_here(),                                                   // 6
    ];
    let mut r = Run::new(items);
    r.mode(NavMode::Mission);
    assert!(r.until(200.0, |r| r.nav.finished_landing()));
    // ArduPilot semantics: the do stream of a NAV item ends when the next one is reached.
    assert!(!r
        .tasks
        .iter()
        .any(|t| matches!(t, FlightTask::Line { cruise_m_s, .. } if *cruise_m_s == 4.0)));
    let texts = r.texts();
    assert!(
        texts
            .iter()
            .any(|t| t == "DO_CHANGE_SPEED (item 3) skipped: CONDITION_DELAY 2 unmet at item 5"),
        "{texts:?}"
    );
    assert!(
        texts
            .iter()
            .any(|t| t.starts_with("DO_MOUNT_CONTROL (item 4) skipped")),
        "{texts:?}"
    );
    assert!(
        !texts.iter().any(|t| t.contains("gimbal to pitch")),
        "{texts:?}"
    );
    // Still reported reached, before item 5, all at item 5's arrival.
    assert_eq!(r.reached(), vec![0, 1, 2, 3, 4, 5, 6]);
    let t5 = r.time_of(&Event::MissionItemReached { seq: 5 }).unwrap();
    for seq in 2..=4 {
        assert_eq!(r.time_of(&Event::MissionItemReached { seq }), Some(t5));
        assert!(
            r.index_of(&Event::MissionItemReached { seq })
                < r.index_of(&Event::MissionItemReached { seq: 5 })
        );
    }
    let t1 = r.time_of(&Event::MissionItemReached { seq: 1 }).unwrap();
    assert!(t5 - t1 < 30_000_000);
    assert_never_backwards(&r.currents());
}

#[test]
fn condition_delays_in_a_row_and_at_the_mission_end_run_while_holding() {
    let f = frame();
    let s = Some;
    let items = vec![
        takeoff(10.0),                                                 // 0
        wp(&f, 20.0, 0.0, 10.0),                                       // 1: last NAV item
        item(cmd::CONDITION_DELAY, [s(2.0), None, None, None]),        // 2
        item(cmd::DO_MOUNT_CONTROL, [s(-45.0), s(0.0), s(0.0), None]), // 3: +2 s
        item(cmd::CONDITION_DELAY, [s(3.0), None, None, None]),        // 4: its own 3 s
        item(cmd::DO_SET_CAM_TRIGG_DIST, [s(10.0), None, None, None]), // 5: +5 s
    ];
    let mut r = Run::new(items);
    r.mode(NavMode::Mission);
    assert!(r.until(100.0, |r| r.reached().len() == 6));
    assert_eq!(r.nav.mission_state(), MissionState::Complete);
    assert_eq!(r.reached(), vec![0, 1, 2, 3, 4, 5]);
    let t1 = r.time_of(&Event::MissionItemReached { seq: 1 }).unwrap();
    let t3 = r.time_of(&Event::MissionItemReached { seq: 3 }).unwrap();
    let t5 = r.time_of(&Event::MissionItemReached { seq: 5 }).unwrap();
    assert!((t3 - t1).abs_diff(2_000_000) <= 20_000, "{}", t3 - t1);
    assert!((t5 - t1).abs_diff(5_000_000) <= 40_000, "{}", t5 - t1);
    // Complete (holding at item 1) before the held-back items ran.
    assert!(
        r.index_of(&Event::MissionStateChanged(MissionState::Complete))
            < r.index_of(&Event::MissionItemReached { seq: 3 })
    );
    assert!(matches!(r.tasks.last(), Some(FlightTask::Hold { .. })));
    assert_never_backwards(&r.currents());
}

#[test]
fn change_speed_climb_and_descent_types_set_the_vertical_speed_of_legs() {
    let f = frame();
    let s = Some;
    let speed = |kind: f64, v: f64| item(cmd::DO_CHANGE_SPEED, [s(kind), s(v), None, None]);
    let items = vec![
        takeoff(5.0),            // 0
        speed(2.0, 1.0),         // 1: climb 1 m/s
        wp(&f, 0.0, 0.0, 25.0),  // 2: 20 m straight up
        speed(3.0, 0.5),         // 3: descent 0.5 m/s
        wp(&f, 40.0, 0.0, 15.0), // 4: 10 m down over 40 m
        speed(2.0, 20.0),        // 5: climb 20 m/s: clamped to MPC_Z_VEL_MAX_UP 3 m/s
        wp(&f, 40.0, 0.0, 45.0), // 6: 30 m straight up
        speed(3.0, -2.0),        // 7: descent back to MPC_Z_V_AUTO_DN (1.5 m/s)
        speed(3.0, -1.0),        // 8: no change
        wp(&f, 40.0, 0.0, 30.0), // 9: 15 m straight down
    ];
    crate::autopilot::mission::validate_mission(&items).unwrap();
    let mut r = Run::new(items);
    r.mode(NavMode::Mission);
    assert!(r.until(300.0, |r| r.nav.mission_state() == MissionState::Complete));
    let alt = |s: &Sample| -s.pos.z;
    // Mid-leg vertical speeds of the point mass (the accelerating and braking ends left
    // out): within 0.02 m/s of the override.
    let (v, n) = r.mean_vel(|s| s.current == 2 && alt(s) > 8.0 && alt(s) < 22.0);
    assert!(n > 500 && (v.z + 1.0).abs() < 0.02, "climb {v} over {n}");
    let (v, n) = r.mean_vel(|s| s.current == 4 && s.pos.x > 10.0 && s.pos.x < 30.0);
    assert!(n > 400 && (v.z - 0.5).abs() < 0.02, "descent {v} over {n}");
    // On the slope the vehicle stays on the line: 4 m forward per metre down.
    assert!((v.x - 2.0).abs() < 0.05, "{v}");
    let (v, n) = r.mean_vel(|s| s.current == 6 && alt(s) > 20.0 && alt(s) < 40.0);
    assert!(
        n > 200 && (v.z + 3.0).abs() < 0.02,
        "clamped climb {v} over {n}"
    );
    let (v, n) = r.mean_vel(|s| s.current == 9 && alt(s) < 42.0 && alt(s) > 33.0);
    assert!(
        n > 200 && (v.z - 1.5).abs() < 0.02,
        "default descent {v} over {n}"
    );
    let texts = r.texts();
    for t in [
        "DO_CHANGE_SPEED: climb 1 m/s",
        "DO_CHANGE_SPEED: descent 0.5 m/s",
        "DO_CHANGE_SPEED: climb 20 m/s clamped to 3 m/s (MPC_Z_VEL_MAX_UP)",
        "DO_CHANGE_SPEED: descent back to default 1.5 m/s",
    ] {
        assert!(texts.iter().any(|x| x == t), "{t}: {texts:?}");
    }
    assert!(
        !texts.iter().any(|t| t.contains("not applied")),
        "{texts:?}"
    );
}

#[test]
fn a_new_mission_clears_the_speed_overrides() {
    let f = frame();
    let s = Some;
    let mut r = Run::new(vec![
        takeoff(5.0),
        item(cmd::DO_CHANGE_SPEED, [s(2.0), s(0.5), None, None]),
        item(cmd::DO_CHANGE_SPEED, [s(1.0), s(3.0), None, None]),
        wp(&f, 0.0, 0.0, 30.0),
    ]);
    r.mode(NavMode::Mission);
    assert!(r.until(60.0, |r| -r.pm.pos.z > 10.0));
    assert!(
        matches!(r.tasks.last(), Some(FlightTask::Line { cruise_m_s, .. }) if (*cruise_m_s - 0.5).abs() < 1e-9)
    );
    // The command form of DO_CHANGE_SPEED reaches the leg being flown too.
    r.nav.set_cruise_speed(Some(2.0));
    r.tick();
    assert!(
        matches!(r.tasks.last(), Some(FlightTask::Line { cruise_m_s, .. }) if (*cruise_m_s - 0.5).abs() < 1e-9),
        "a vertical leg stays at the climb speed"
    );
    r.nav
        .set_mission(vec![wp(&f, 30.0, 0.0, 15.0), wp(&f, 30.0, 0.0, 40.0)]);
    assert!(r.until(60.0, |r| r.nav.current() == 1 && -r.pm.pos.z > 20.0));
    // Cruise back to MPC_XY_CRUISE and climb to MPC_Z_V_AUTO_UP (3 m/s).
    let cruise = r.nav.config().cruise_m_s;
    assert!(r.samples.iter().any(|s| s.current == 0
        && matches!(s.task, FlightTask::Line { cruise_m_s, .. } if cruise_m_s == cruise)));
    assert!(
        matches!(r.tasks.last(), Some(FlightTask::Line { cruise_m_s, .. }) if (*cruise_m_s - 3.0).abs() < 1e-9),
        "{:?}",
        r.tasks.last()
    );
}

#[test]
fn change_speed_as_a_command_sets_each_speed_type() {
    let f = frame();
    let mut r = Run::new(vec![takeoff(5.0), wp(&f, 0.0, 0.0, 30.0)]);
    r.mode(NavMode::Mission);
    assert!(r.until(60.0, |r| -r.pm.pos.z > 10.0));
    // Climb type 2 at 0.8 m/s: the vertical leg being flown takes it at once.
    r.nav.change_speed_now(2, Some(0.8)).unwrap();
    r.tick();
    assert!(
        matches!(r.tasks.last(), Some(FlightTask::Line { cruise_m_s, .. }) if (*cruise_m_s - 0.8).abs() < 1e-9),
        "{:?}",
        r.tasks.last()
    );
    assert_eq!(r.nav.up_speed(), 0.8);
    // Descent type 3, cruise type 1, then back to the defaults; 0 changes nothing.
    r.nav.change_speed_now(3, Some(0.6)).unwrap();
    r.nav.change_speed_now(1, Some(4.0)).unwrap();
    assert_eq!((r.nav.down_speed(), r.nav.cruise()), (0.6, 4.0));
    r.nav.change_speed_now(1, Some(0.0)).unwrap();
    assert_eq!(r.nav.cruise(), 4.0);
    r.nav.change_speed_now(2, None).unwrap();
    r.nav.change_speed_now(0, None).unwrap();
    assert_eq!(r.nav.up_speed(), r.nav.config().up_m_s);
    assert_eq!(r.nav.cruise(), r.nav.config().cruise_m_s);
    assert_eq!(r.nav.down_speed(), 0.6);
    assert!(r.nav.change_speed_now(4, Some(1.0)).is_err());
}
