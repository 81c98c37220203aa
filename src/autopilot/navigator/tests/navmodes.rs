//! Orbit, follow target, the mission's RTL handover and RTL's cone, on the point mass.

use super::*;
use crate::autopilot::command::FollowTargetSample;
use crate::autopilot::navigator::orbit::{OrbitSpec, OrbitYaw};

/// A run with the point mass in the air at `pos` [m NED about home].
fn airborne(items: Vec<MissionItem>, pos: Vec3) -> Run {
    let mut r = Run::new(items);
    r.pm.pos = pos;
    r.nav.set_landed(false);
    r
}

fn highest_m(r: &Run) -> f64 {
    r.samples.iter().map(|s| -s.pos.z).fold(f64::MIN, f64::max)
}

#[test]
fn mission_rtl_item_completes_the_mission_and_hands_over_to_rtl() {
    let f = frame();
    let items = vec![
        takeoff(10.0),
        wp(&f, 40.0, 0.0, 10.0),
        item(cmd::NAV_RETURN_TO_LAUNCH, [None; 4]),
    ];
    let mut r = Run::new(items);
    r.mode(NavMode::Mission);
    assert!(r.until(300.0, |r| r.nav.mode() == NavMode::ReturnToLaunch));
    // Handed over at the RTL item, 40 m from home: the item is reached, the mission done.
    assert_eq!(r.nav.mission_state(), MissionState::Complete);
    assert_eq!(r.reached(), vec![0, 1, 2]);
    assert!(r.pm.pos.xy().norm() > 35.0, "{}", r.pm.pos);
    assert!(r.until(300.0, |r| r.nav.finished_landing()));
    assert!(r.pm.pos.xy().norm() < 1.0, "landed at home: {}", r.pm.pos);
    // Complete once, and nothing reached after the handover.
    let completes = r
        .events
        .iter()
        .filter(|(_, e)| *e == Event::MissionStateChanged(MissionState::Complete))
        .count();
    assert_eq!(completes, 1);
    assert_eq!(r.reached(), vec![0, 1, 2]);
}

#[test]
fn rtl_inside_the_cone_does_not_climb_to_return_alt() {
    // 6 m from home at 3 m: the 45° cone asks for 6 m, not RTL_RETURN_ALT 60 m.
    let mut r = airborne(Vec::new(), Vec3::new(6.0, 0.0, -3.0));
    r.mode(NavMode::ReturnToLaunch);
    assert!(r.until(200.0, |r| r.nav.finished_landing()));
    let top = highest_m(&r);
    assert!((5.0..7.0).contains(&top), "highest {top:.2} m");
    // 30 m from home at 25 m: beyond RTL_MIN_DIST, PX4 climbs to 60 m.
    let mut r = airborne(Vec::new(), Vec3::new(30.0, 0.0, -25.0));
    r.mode(NavMode::ReturnToLaunch);
    assert!(r.until(200.0, |r| -r.pm.pos.z > 59.0));
    // With the cone off (0) at 6 m: climbs to RTL_RETURN_ALT as well.
    let mut p = ParamStore::default();
    p.set("RTL_CONE_ANG", 0.0).unwrap();
    let mut r = airborne(Vec::new(), Vec3::new(6.0, 0.0, -3.0));
    r.nav.apply_params(&p);
    r.mode(NavMode::ReturnToLaunch);
    assert!(r.until(200.0, |r| -r.pm.pos.z > 59.0));
}

fn orbit_at(f: &LocalFrame, center: Vec3, radius_m: f64, clockwise: bool) -> OrbitSpec {
    OrbitSpec {
        center: f.to_geo(&center),
        radius_m,
        clockwise,
        speed_m_s: 4.0,
        yaw: OrbitYaw::FrontToCenter,
        initial_yaw_rad: 0.0,
    }
}

#[test]
fn orbit_approaches_then_circles_in_the_commanded_direction() {
    let f = frame();
    for clockwise in [true, false] {
        let mut r = airborne(Vec::new(), Vec3::new(0.0, 0.0, -10.0));
        let c = Vec3::new(0.0, 0.0, -15.0);
        r.mode(NavMode::Orbit(orbit_at(&f, c, 20.0, clockwise)));
        // Approach: a straight line north... from the centre (radial north by default).
        assert!(matches!(r.tick(), FlightTask::Line { .. }));
        assert!(r.until(60.0, |r| matches!(
            r.nav.step,
            Step::Orbit { approach: None, .. }
        )));
        r.until(20.0, |_| false);
        let start = r.samples.len();
        r.until(60.0, |_| false);
        let mut worst = 0.0f64;
        let mut turn = 0.0;
        for w in r.samples[start..].windows(2) {
            let (a, b) = (w[0].pos - c, w[1].pos - c);
            worst = worst
                .max((b.xy().norm() - 20.0).abs())
                .max((w[1].pos.z - c.z).abs());
            // Clockwise seen from above (north → east) is a positive NED heading change.
            turn += (a.x * b.y - a.y * b.x).atan2(a.x * b.x + a.y * b.y);
        }
        assert!(worst < 0.5, "radius error {worst:.2} m");
        // 60 s at 4 m/s on 20 m: 12 rad.
        let want = if clockwise { 12.0 } else { -12.0 };
        assert!((turn - want).abs() < 1.0, "turned {turn:.2} rad");
        match r.tick() {
            FlightTask::Trajectory {
                yaw_rad: Some(y), ..
            } => {
                let d = r.pm.pos - c;
                let to_center = (-d.y).atan2(-d.x);
                assert!((y - to_center).abs() < 0.05);
            }
            t => panic!("{t:?}"),
        }
    }
}

fn sample(f: &LocalFrame, ned: Vec3) -> FollowTargetSample {
    FollowTargetSample {
        at: f.to_geo(&ned),
        vel_ned_m_s: None,
    }
}

#[test]
fn follow_target_keeps_behind_the_moving_target_and_holds_when_lost() {
    let f = frame();
    let mut r = airborne(Vec::new(), Vec3::new(-8.0, 0.0, -8.0));
    r.mode(NavMode::FollowTarget);
    // No target yet: hold, and say so.
    assert!(matches!(r.tick(), FlightTask::Hold { .. }));
    // The target walks north at 2 m/s; one FOLLOW_TARGET per second (MAVSDK's rate).
    let mut target = Vec3::zeros();
    for s in 0..40 {
        target = Vec3::new(2.0 * f64::from(s), 0.0, 0.0);
        let t_us = r.pm.t_us;
        r.nav.follow_target_sample(&sample(&f, target), &f, t_us);
        r.until(1.0, |_| false);
    }
    // FLW_TGT_DST 8 m behind (FA 180) at FLW_TGT_HT 8 m, give or take the estimate's lag.
    let behind = target.x - r.pm.pos.x;
    assert!((6.0..12.0).contains(&behind), "behind by {behind:.1} m");
    assert!(
        r.pm.pos.y.abs() < 1.0 && (-r.pm.pos.z - 8.0).abs() < 0.5,
        "{}",
        r.pm.pos
    );
    // Lost after 3 s without messages: holds.
    r.until(3.5, |_| false);
    assert!(matches!(r.tick(), FlightTask::Hold { .. }));
    let texts = r.texts();
    assert!(
        texts.iter().any(|t| t.contains("Follow target lost")),
        "{texts:?}"
    );
    let held = r.pm.pos;
    r.until(5.0, |_| false);
    assert!((r.pm.pos - held).norm() < 2.0);
}

#[test]
fn follow_angle_is_flown_around_the_target() {
    let f = frame();
    let mut p = ParamStore::default();
    p.set("FLW_TGT_FA", 90.0).unwrap();
    let mut r = airborne(Vec::new(), Vec3::new(-8.0, 0.0, -8.0));
    r.nav.apply_params(&p);
    r.mode(NavMode::FollowTarget);
    for s in 0..30 {
        let target = Vec3::new(2.0 * f64::from(s), 0.0, 0.0);
        let t_us = r.pm.t_us;
        r.nav.follow_target_sample(&sample(&f, target), &f, t_us);
        r.until(1.0, |_| false);
    }
    // 90° = to the target's right: east of a target walking north.
    assert!(r.pm.pos.y > 6.0, "{}", r.pm.pos);
}
