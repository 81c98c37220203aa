//! Failure injection end to end: a ground station over UDP sends MAV_CMD_INJECT_FAILURE
//! to the real vehicle (plant + sensors + autopilot behind its link), the simulated part
//! breaks, and the autopilot finds out and reacts the way PX4 does — seen only through
//! what the ground station receives (COMMAND_ACK, SYS_STATUS, HEARTBEAT, STATUSTEXT).
//! The simulation is stepped by the test (unpaced, deterministic).

#[path = "link_fake.rs"]
mod fake;

use fake::cmd_long;
use mavlink::dialects::common::*;
use quadsitl::autopilot::api::VehicleApi;
use quadsitl::sim::config::SimConfig;
use quadsitl::world::Airframe;

/// PX4 custom mode AUTO (4) / LAND (6) as HEARTBEAT carries it.
const AUTO_LAND: u32 = (4 << 16) | (6 << 24);

type Bench = fake::SimBench;

impl Bench {
    fn new() -> Self {
        let mut b = Self::open(&SimConfig::new(Airframe::x650()));
        b.run_until(5.0, "first heartbeat", |b| b.gcs.target.is_some());
        b
    }

    fn run(&mut self, sim_s: f64) {
        for _ in 0..(sim_s * 1000.0).round() as u64 {
            self.v.step(self.now_us, 0.001);
            self.now_us += 1000;
            self.gcs.drain(self.now_us);
        }
        self.rx.extend(self.gcs.take());
    }

    fn run_until(&mut self, limit_s: f64, what: &str, done: impl Fn(&Self) -> bool) {
        let start = self.now_us;
        while !done(self) {
            assert!(
                (self.now_us - start) as f64 * 1e-6 < limit_s,
                "{what}: not within {limit_s} s; texts {:?}",
                fake::texts(&self.rx)
            );
            self.run(0.02);
        }
    }

    /// Send a COMMAND_LONG and return its COMMAND_ACK result.
    fn command(&mut self, cmd: MavCmd, p: [f32; 7]) -> MavResult {
        let from = self.rx.len();
        self.gcs.send(&cmd_long(1, cmd, p, 0));
        // Loopback delivery is quick but not instant on a loaded host: step in small
        // slices until the answer is back.
        for _ in 0..500 {
            std::thread::sleep(std::time::Duration::from_millis(1));
            self.run(0.01);
            let ack = fake::acks(&self.rx[from..])
                .iter()
                .find(|(_, a)| a.command == cmd)
                .map(|(_, a)| a.result);
            if let Some(r) = ack {
                return r;
            }
        }
        panic!("no COMMAND_ACK for {cmd:?}")
    }

    fn inject(&mut self, unit: f32, kind: f32, instance: f32) -> MavResult {
        self.command(
            MavCmd::MAV_CMD_INJECT_FAILURE,
            [unit, kind, instance, 0.0, 0.0, 0.0, 0.0],
        )
    }

    fn texts(&self) -> Vec<String> {
        fake::texts(&self.rx)
    }

    fn has_text(&self, part: &str) -> bool {
        self.texts().iter().any(|t| t.contains(part))
    }

    fn health(&self) -> Option<u32> {
        self.rx.iter().rev().find_map(|r| match &r.msg {
            MavMessage::SYS_STATUS(s) => Some(s.onboard_control_sensors_health.bits()),
            _ => None,
        })
    }

    fn heartbeat(&self) -> Option<(u32, bool)> {
        self.rx.iter().rev().find_map(|r| match &r.msg {
            MavMessage::HEARTBEAT(h) => Some((
                h.custom_mode,
                h.base_mode
                    .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED),
            )),
            _ => None,
        })
    }

    /// Enable failure injection, arm and take off to `alt_m` above home, and hover.
    fn airborne(alt_m: f64) -> Self {
        let mut b = Self::new();
        b.v.autopilot.set_param("MIS_TAKEOFF_ALT", alt_m).unwrap();
        b.v.autopilot.set_param("SYS_FAILURE_EN", 1.0).unwrap();
        b.run(1.0);
        let arm = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        assert_eq!(
            b.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, arm),
            MavResult::MAV_RESULT_ACCEPTED
        );
        let nan = f32::NAN;
        assert_eq!(
            b.command(MavCmd::MAV_CMD_NAV_TAKEOFF, [nan; 7]),
            MavResult::MAV_RESULT_ACCEPTED
        );
        b.run(alt_m / 1.5 + 6.0);
        b
    }
}

#[test]
fn injection_is_refused_when_disabled_and_checked_when_enabled() {
    let mut b = Bench::new();
    b.run(1.0);
    assert_eq!(b.inject(4.0, 1.0, 0.0), MavResult::MAV_RESULT_DENIED);
    assert!(b.has_text("SYS_FAILURE_EN"), "{:?}", b.texts());
    b.v.autopilot.set_param("SYS_FAILURE_EN", 1.0).unwrap();
    assert_eq!(b.inject(101.0, 3.0, 1.0), MavResult::MAV_RESULT_UNSUPPORTED);
    b.run(0.05);
    assert!(b.has_text("motor garbage not supported"), "{:?}", b.texts());
    assert_eq!(b.inject(8.0, 1.0, 0.0), MavResult::MAV_RESULT_UNSUPPORTED);
    assert!(b.has_text("airspeed"), "{:?}", b.texts());
    assert_eq!(b.inject(50.0, 1.0, 0.0), MavResult::MAV_RESULT_DENIED);
    assert_eq!(b.inject(101.0, 1.0, 5.0), MavResult::MAV_RESULT_DENIED);
    assert_eq!(b.inject(4.0, f32::NAN, 0.0), MavResult::MAV_RESULT_DENIED);
    assert_eq!(b.inject(4.0, 9.0, 0.0), MavResult::MAV_RESULT_DENIED);
    // Every refusal harmed nothing: the GPS still has its fix.
    b.run(0.5);
    assert_eq!(b.health().unwrap() & 0x20, 0x20);
}

#[test]
fn gps_off_in_hover_descends_lands_and_recovers_on_restore() {
    let mut b = Bench::airborne(10.0);
    assert_eq!(b.health().unwrap() & 0x20, 0x20);
    let t0 = b.now_us;
    assert_eq!(b.inject(4.0, 1.0, 0.0), MavResult::MAV_RESULT_ACCEPTED);
    b.run_until(3.0, "GPS health bit false", |b| {
        b.health().unwrap() & 0x20 == 0
    });
    b.run_until(5.0, "position-loss failsafe", |b| {
        b.has_text("no global position: descending")
    });
    let dt = (b.now_us - t0) as f64 * 1e-6;
    // 1 s without a fix (estimator timeout) + COM_POS_FS_DELAY (1 s), 10 Hz fixes.
    assert!(dt >= 1.85, "COM_POS_FS_DELAY respected: {dt} s");
    assert!(b.has_text("GPS lost"), "{:?}", b.texts());
    b.run_until(1.5, "HEARTBEAT in AUTO.LAND", |b| {
        b.heartbeat().is_some_and(|(mode, _)| mode == AUTO_LAND)
    });
    b.run_until(40.0, "landed and disarmed", |b| {
        b.heartbeat().is_some_and(|(_, armed)| !armed)
    });
    let crashed = b.has_text("Crash");
    assert!(
        !crashed,
        "a controlled descent, not a crash: {:?}",
        b.texts()
    );
    let drift = b.v.plant.body().pos_ned_m.xy().norm();
    assert!(drift < 5.0, "descended without position, drift {drift} m");
    assert_eq!(b.inject(4.0, 0.0, 0.0), MavResult::MAV_RESULT_ACCEPTED);
    b.run_until(3.0, "GPS health back", |b| {
        b.health().unwrap() & 0x20 == 0x20
    });
    assert!(b.has_text("GPS regained"), "{:?}", b.texts());
}

#[test]
fn one_motor_off_in_hover_brings_the_quad_down_and_crash_detection_disarms() {
    let mut b = Bench::airborne(20.0);
    assert_eq!(b.inject(101.0, 1.0, 1.0), MavResult::MAV_RESULT_ACCEPTED);
    assert!(
        b.has_text("Failure injection: motor 1 off"),
        "{:?}",
        b.texts()
    );
    b.run_until(10.0, "crash and disarm", |b| {
        b.has_text("Crash") && b.heartbeat().is_some_and(|(_, armed)| !armed)
    });
    assert!(b.v.plant.contact().on_ground());
}

#[test]
fn two_front_motors_off_flip_the_quad_and_the_failure_detector_reports_it() {
    let mut b = Bench::airborne(20.0);
    // PX4 quad-x numbering: 1 front right, 3 front left.
    assert_eq!(b.inject(101.0, 1.0, 1.0), MavResult::MAV_RESULT_ACCEPTED);
    assert_eq!(b.inject(101.0, 1.0, 3.0), MavResult::MAV_RESULT_ACCEPTED);
    b.run_until(3.0, "attitude failure", |b| {
        b.has_text("Failure detector: attitude failure")
    });
    // CBRK_FLIGHTTERM at PX4's default 121212 (termination disabled): report only.
    assert!(!b.has_text("flight termination"), "{:?}", b.texts());
    b.run_until(10.0, "crash and disarm", |b| {
        b.has_text("Crash") && b.heartbeat().is_some_and(|(_, armed)| !armed)
    });
}

#[test]
fn stuck_baro_is_unhealthy_and_gps_keeps_the_height() {
    let mut b = Bench::airborne(5.0);
    assert_eq!(b.inject(3.0, 2.0, 0.0), MavResult::MAV_RESULT_ACCEPTED);
    b.run_until(2.0, "baro health false", |b| b.health().unwrap() & 0x8 == 0);
    // Climb 10 m on the stuck baro: the height estimate follows the GPS.
    let nan = f32::NAN;
    let home_alt = b.v.autopilot.home().unwrap().alt_amsl_m as f32;
    assert_eq!(
        b.command(
            MavCmd::MAV_CMD_DO_REPOSITION,
            [-1.0, 1.0, 0.0, nan, nan, nan, home_alt + 15.0]
        ),
        MavResult::MAV_RESULT_ACCEPTED
    );
    b.run(15.0);
    let truth = -b.v.plant.body().pos_ned_m.z;
    assert!(
        (truth - 15.0).abs() < 1.0,
        "flew to {truth} m on a stuck baro"
    );
    assert_eq!(b.health().unwrap() & 0x8, 0, "still unhealthy");
    assert_eq!(b.inject(3.0, 0.0, 0.0), MavResult::MAV_RESULT_ACCEPTED);
    b.run_until(2.0, "baro health back", |b| {
        b.health().unwrap() & 0x8 == 0x8
    });
}

#[test]
fn mavlink_signal_off_silences_the_radio_until_restored() {
    let mut b = Bench::new();
    b.v.autopilot.set_param("SYS_FAILURE_EN", 1.0).unwrap();
    b.run(1.0);
    assert_eq!(b.inject(105.0, 1.0, 0.0), MavResult::MAV_RESULT_ACCEPTED);
    b.run(0.1);
    b.rx.clear();
    b.run(2.0);
    assert!(b.rx.is_empty(), "radio silent: {} messages", b.rx.len());
    // The restore command still gets through (and is answered).
    assert_eq!(b.inject(105.0, 0.0, 0.0), MavResult::MAV_RESULT_ACCEPTED);
    b.run(1.5);
    assert!(b.heartbeat().is_some(), "telemetry back");
}
