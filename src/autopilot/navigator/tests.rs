//! Navigator tests against a kinematic point mass that flies the tasks it is given
//! (line tracking with cross-track correction, acceleration-limited, ground at home level).

use super::*;
use crate::autopilot::mission::MissionFrame;

use super::point_mass::{PointMass, DT_S};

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

struct Run {
    nav: Navigator,
    pm: PointMass,
    f: LocalFrame,
    events: Vec<(u64, Event)>,
    tasks: Vec<FlightTask>,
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
        for e in ev {
            self.events.push((self.pm.t_us, e));
        }
        self.pm.step(&task);
        self.tasks.push(task);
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
        item(cmd::NAV_RETURN_TO_LAUNCH, [None; 4]),                    // 16
    ];
    crate::autopilot::mission::validate_mission(&items).unwrap();
    let mut r = Run::new(items);
    r.mode(NavMode::Mission);
    assert!(r.until(400.0, |r| r.nav.finished_landing()));
    assert_eq!(r.reached(), (0..=16).collect::<Vec<u16>>());
    // DO_CHANGE_SPEED 4 m/s applies to the leg that follows; -2 restores the default.
    let cruise_to_wp2 = r.tasks.iter().find_map(|t| match t {
        FlightTask::Line { cruise_m_s, .. } => Some(*cruise_m_s),
        _ => None,
    });
    assert_eq!(cruise_to_wp2, Some(4.0));
    // Payload items are logged.
    let texts: Vec<&String> = r
        .events
        .iter()
        .filter_map(|(_, e)| match e {
            Event::Text { text, .. } => Some(text),
            _ => None,
        })
        .collect();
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
    // Loiter 3 s, delay 2 s, condition delay 1.5 s on the simulated clock.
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
    assert!((t12 - t11) as f64 * 1e-6 >= 3.0 && (t12 - t11) as f64 * 1e-6 < 3.1);
    assert!(((t13 - t12) as f64 * 1e-6 - 2.0).abs() < 0.05);
    assert!(((t14 - t13) as f64 * 1e-6 - 1.5).abs() < 0.05);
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
