//! The failsafes end to end: the real vehicle behind its real MAVLink link, a ground
//! station over UDP on 127.0.0.1 (the `mavlink` crate), the simulation stepped by the test
//! (unpaced, deterministic). Each failsafe is seen the way a ground station sees it: the
//! mode in HEARTBEAT, the reason as STATUSTEXT, and the outcome (returned, landed, fell).

#[path = "link_fake.rs"]
mod fake;

use fake::{cmd_long, gcs_heartbeat, texts, Gcs, Rx};
use mavlink::dialects::common::*;
use quadsitl::autopilot::api::VehicleApi;
use quadsitl::autopilot::status::LandedState;
use quadsitl::sim::config::SimConfig;
use quadsitl::sim::vehicle::SimVehicle;
use quadsitl::world::Airframe;

/// PX4 custom modes (main << 16 | sub << 24).
const AUTO_LOITER: u32 = 4 << 16 | 3 << 24;
const AUTO_RTL: u32 = 4 << 16 | 5 << 24;
const AUTO_LAND: u32 = 4 << 16 | 6 << 24;
const POSCTL: u32 = 3 << 16;

struct Sim {
    _rt: tokio::runtime::Runtime,
    v: SimVehicle,
    gcs: Gcs,
    now_us: u64,
    rx: Vec<Rx>,
    /// Send a GCS heartbeat every simulated second.
    heartbeats: bool,
    /// Stream MANUAL_CONTROL (centred sticks, mid throttle) every 50 ms.
    sticks: bool,
}

impl Sim {
    fn new(params: &[(&str, f64)]) -> Self {
        let (rt, mut v, gcs) = fake::real_vehicle(&SimConfig::new(Airframe::x650()));
        for (name, value) in params {
            v.autopilot.set_param(name, *value).unwrap();
        }
        let mut s = Self {
            _rt: rt,
            v,
            gcs,
            now_us: 0,
            rx: Vec::new(),
            heartbeats: true,
            sticks: false,
        };
        s.run_until(5.0, "first heartbeat", |s| s.gcs.target.is_some());
        s
    }

    /// Step `sim_s` simulated seconds in 10 ms slices, sending what is due.
    fn run(&mut self, sim_s: f64) {
        for _ in 0..(sim_s * 100.0).round() as u64 {
            if self.gcs.target.is_some() {
                if self.heartbeats && self.now_us.is_multiple_of(1_000_000) {
                    self.send_now(&gcs_heartbeat());
                }
                if self.sticks && self.now_us.is_multiple_of(50_000) {
                    self.send_now(&MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
                        z: 500,
                        target: 1,
                        ..Default::default()
                    }));
                }
            }
            for _ in 0..10 {
                self.v.step(self.now_us, 0.001);
                self.now_us += 1000;
            }
            self.gcs.drain(self.now_us);
        }
        self.rx.extend(self.gcs.take());
    }

    /// Send, and give the link's I/O task time to queue it (streams are paced by this:
    /// 5 ms of wall time per 50 ms of sim time while sticks stream, so a loaded host
    /// cannot open a 0.5 s simulated gap in them).
    fn send_now(&mut self, msg: &MavMessage) {
        self.gcs.send(msg);
        let us = if self.sticks { 5_000 } else { 500 };
        std::thread::sleep(std::time::Duration::from_micros(us));
    }

    fn run_until(&mut self, limit_s: f64, what: &str, done: impl Fn(&Self) -> bool) {
        let start = self.now_us;
        while !done(self) {
            let t = (self.now_us - start) as f64 * 1e-6;
            assert!(
                t < limit_s,
                "{what}: not within {limit_s} s; mode {:?} landed {:?} armed {} texts {:?}",
                self.v.autopilot.mode(),
                self.v.autopilot.landed(),
                self.v.autopilot.armed(),
                texts(&self.rx)
            );
            self.run(0.1);
        }
    }

    /// Send a command and step until its ACK is back, paced at real time meanwhile (a
    /// loaded host may be slow to schedule the link's I/O task): at most 3 s.
    fn command(&mut self, cmd: MavCmd, p: [f32; 7]) -> MavResult {
        self.send_now(&cmd_long(1, cmd, p, 0));
        for _ in 0..300 {
            std::thread::sleep(std::time::Duration::from_millis(10));
            self.run(0.01);
            let ack = self.rx.iter().rev().find_map(|r| match &r.msg {
                MavMessage::COMMAND_ACK(a) if a.command == cmd => Some(a.result),
                _ => None,
            });
            if let Some(result) = ack {
                self.rx
                    .retain(|r| !matches!(&r.msg, MavMessage::COMMAND_ACK(_)));
                return result;
            }
        }
        panic!("no ACK for {cmd:?}")
    }

    fn take_off(&mut self) {
        self.run(1.0);
        let n = f32::NAN;
        let arm = MavCmd::MAV_CMD_COMPONENT_ARM_DISARM;
        assert_eq!(
            self.command(arm, [1.0, 0., 0., 0., 0., 0., 0.]),
            MavResult::MAV_RESULT_ACCEPTED
        );
        let r = self.command(MavCmd::MAV_CMD_NAV_TAKEOFF, [n; 7]);
        assert_eq!(r, MavResult::MAV_RESULT_ACCEPTED);
        self.run_until(15.0, "take-off", |s| {
            s.v.autopilot.landed() == LandedState::InAir
                && s.v.autopilot.mode() == quadsitl::autopilot::status::FlightMode::Hold
        });
        self.run(1.0);
        assert_eq!(self.custom_mode(), Some(AUTO_LOITER));
    }

    fn heartbeat(&self) -> Option<&HEARTBEAT_DATA> {
        self.rx.iter().rev().find_map(|r| match &r.msg {
            MavMessage::HEARTBEAT(h) if r.header.component_id == 1 => Some(h),
            _ => None,
        })
    }

    fn custom_mode(&self) -> Option<u32> {
        self.heartbeat().map(|h| h.custom_mode)
    }

    /// The distinct HEARTBEAT custom modes received, in order.
    fn modes(&self) -> Vec<u32> {
        let mut out: Vec<u32> = Vec::new();
        for r in &self.rx {
            if let MavMessage::HEARTBEAT(h) = &r.msg {
                if out.last() != Some(&h.custom_mode) {
                    out.push(h.custom_mode);
                }
            }
        }
        out
    }

    fn has_text(&self, s: &str) -> bool {
        texts(&self.rx).iter().any(|t| t.contains(s))
    }

    fn landed_and_disarmed(&self) -> bool {
        self.v.autopilot.landed() == LandedState::OnGround && !self.v.autopilot.armed()
    }
}

#[test]
fn a_silent_ground_station_sends_the_vehicle_home_with_nav_dll_act_2() {
    let mut s = Sim::new(&[("NAV_DLL_ACT", 2.0)]);
    s.take_off();
    s.rx.clear();
    s.heartbeats = false;
    let quiet_at = s.now_us;
    s.run_until(30.0, "datalink failsafe", |s| {
        s.custom_mode() == Some(AUTO_RTL)
    });
    let after_s = (s.now_us - quiet_at) as f64 * 1e-6;
    assert!(
        after_s > 10.0,
        "acted after {after_s} s, COM_DL_LOSS_T is 10 s"
    );
    assert!(
        s.has_text("Connection to ground station lost: returning to launch"),
        "{:?}",
        texts(&s.rx)
    );
    assert_eq!(
        s.heartbeat().unwrap().system_status,
        MavState::MAV_STATE_CRITICAL,
        "a failsafe in force is CRITICAL, as PX4 shows it"
    );
    s.run_until(40.0, "landed at home", |s| s.landed_and_disarmed());
    s.heartbeats = true;
    s.run(1.5);
    assert!(s.has_text("GCS connection regained"), "{:?}", texts(&s.rx));
}

#[test]
fn with_the_default_nav_dll_act_a_silent_ground_station_is_only_reported() {
    let mut s = Sim::new(&[]);
    s.take_off();
    s.rx.clear();
    s.heartbeats = false;
    s.run(12.0);
    let t = texts(&s.rx);
    assert!(
        t.iter().any(|t| t == "Connection to ground station lost"),
        "{t:?}"
    );
    assert_eq!(
        s.modes().last(),
        Some(&AUTO_LOITER),
        "NAV_DLL_ACT 0: no mode change"
    );
    assert!(!s.modes().contains(&AUTO_RTL));
}

#[test]
fn sticks_that_stop_in_position_mode_send_the_vehicle_home() {
    let mut s = Sim::new(&[]);
    s.take_off();
    s.sticks = true;
    s.run(0.5);
    let r = s.command(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 3.0, 0., 0., 0., 0., 0.]);
    assert_eq!(r, MavResult::MAV_RESULT_ACCEPTED, "{:?}", texts(&s.rx));
    s.run_until(2.0, "POSCTL", |s| s.custom_mode() == Some(POSCTL));
    s.run(3.0);
    assert_eq!(s.custom_mode(), Some(POSCTL), "{:?}", texts(&s.rx));
    s.rx.clear();
    s.sticks = false;
    let stop = s.now_us;
    s.run_until(2.0, "manual-control failsafe", |s| {
        s.custom_mode() == Some(AUTO_RTL)
    });
    assert!(
        (s.now_us - stop) as f64 * 1e-6 > 0.5,
        "COM_RC_LOSS_T is 0.5 s"
    );
    assert!(
        s.has_text("Manual control lost: returning to launch"),
        "{:?}",
        texts(&s.rx)
    );
    s.sticks = true;
    s.run(0.5);
    assert!(
        s.has_text("Manual control regained after"),
        "{:?}",
        texts(&s.rx)
    );
    assert_eq!(s.custom_mode(), Some(AUTO_RTL), "the return goes on");
    s.run_until(40.0, "landed at home", |s| s.landed_and_disarmed());
}

#[test]
fn a_draining_battery_returns_then_lands_and_telemetry_follows() {
    // SIM_BAT_DRAIN 100 s to empty, no floor: low at 85 %, critical at 93 %, emergency
    // at 95 % of the drain — seconds apart, so the return is cut short by the landing.
    let mut s = Sim::new(&[("SIM_BAT_DRAIN", 100.0), ("SIM_BAT_MIN_PCT", 0.0)]);
    s.take_off();
    s.run_until(100.0, "emergency", |s| s.custom_mode() == Some(AUTO_LAND));
    let t = texts(&s.rx);
    let pos = |p: &str| {
        t.iter()
            .position(|x| x.contains(p))
            .unwrap_or_else(|| panic!("{p}: {t:?}"))
    };
    assert!(pos("Low battery level, return advised") < pos("Critical battery level"));
    assert!(
        t[pos("Critical battery level")].ends_with(": returning to launch"),
        "{t:?}"
    );
    assert!(
        t[pos("Emergency battery level")].ends_with(": landing"),
        "{t:?}"
    );
    let modes = s.modes();
    let i_rtl = modes.iter().position(|m| *m == AUTO_RTL).expect("RTL");
    assert!(modes[i_rtl..].contains(&AUTO_LAND), "{modes:x?}");
    s.run_until(30.0, "landed", |s| s.landed_and_disarmed());
    let mut charge = Vec::new();
    let mut system = Vec::new();
    for r in &s.rx {
        match &r.msg {
            MavMessage::BATTERY_STATUS(b) if charge.last() != Some(&b.charge_state) => {
                charge.push(b.charge_state)
            }
            MavMessage::HEARTBEAT(h) if system.last() != Some(&h.system_status) => {
                system.push(h.system_status)
            }
            _ => {}
        }
    }
    use MavBatteryChargeState::*;
    assert_eq!(
        charge,
        vec![
            MAV_BATTERY_CHARGE_STATE_OK,
            MAV_BATTERY_CHARGE_STATE_LOW,
            MAV_BATTERY_CHARGE_STATE_CRITICAL,
            MAV_BATTERY_CHARGE_STATE_EMERGENCY
        ]
    );
    let crit = system
        .iter()
        .position(|x| *x == MavState::MAV_STATE_CRITICAL);
    let emer = system
        .iter()
        .position(|x| *x == MavState::MAV_STATE_EMERGENCY);
    assert!(crit.is_some() && emer > crit, "{system:?}");
    // Disarmed, PX4's simulator gives a full pack again; the level follows.
    s.rx.clear();
    s.run(1.0);
    let last = s.rx.iter().rev().find_map(|r| match &r.msg {
        MavMessage::BATTERY_STATUS(b) => Some((b.charge_state, b.battery_remaining)),
        _ => None,
    });
    assert_eq!(last, Some((MAV_BATTERY_CHARGE_STATE_OK, 100)));
}

#[test]
fn flight_termination_stops_the_motors_and_the_vehicle_falls() {
    let mut s = Sim::new(&[]);
    s.take_off();
    let r = s.command(
        MavCmd::MAV_CMD_DO_FLIGHTTERMINATION,
        [1.0, 0., 0., 0., 0., 0., 0.],
    );
    assert_eq!(r, MavResult::MAV_RESULT_ACCEPTED);
    s.run(1.1);
    let hb = s.heartbeat().unwrap();
    assert_eq!(hb.system_status, MavState::MAV_STATE_FLIGHT_TERMINATION);
    assert!(
        s.has_text("Flight termination active"),
        "{:?}",
        texts(&s.rx)
    );
    assert_eq!(s.v.autopilot.status().motor_cmd, [0.0; 4]);
    s.run_until(5.0, "on the ground", |s| {
        s.v.plant.contact() != quadsitl::world::GroundContact::Airborne
    });
    let r = s.command(MavCmd::MAV_CMD_DO_FLIGHTTERMINATION, [0.0; 7]);
    assert_eq!(r, MavResult::MAV_RESULT_DENIED, "latched until reboot");
    let arm = MavCmd::MAV_CMD_COMPONENT_ARM_DISARM;
    assert_eq!(
        s.command(arm, [1.0, 0., 0., 0., 0., 0., 0.]),
        MavResult::MAV_RESULT_DENIED
    );
}

#[test]
fn com_fail_act_t_holds_before_the_return_and_a_mode_change_cancels_it() {
    use quadsitl::autopilot::status::FlightMode;
    let params = [("NAV_DLL_ACT", 2.0), ("COM_FAIL_ACT_T", 5.0)];
    let lost = "Connection to ground station lost: holding position, returning to launch in 5 s";
    // PX4: hold for COM_FAIL_ACT_T, then the action.
    let mut s = Sim::new(&params);
    s.take_off();
    s.rx.clear();
    s.heartbeats = false;
    s.run_until(30.0, "datalink loss", |s| s.has_text(lost));
    assert_eq!(s.v.autopilot.mode(), FlightMode::Hold);
    let held_from = s.now_us;
    s.run_until(6.0, "the return", |s| {
        s.v.autopilot.mode() == FlightMode::ReturnToLaunch
    });
    let held_s = (s.now_us - held_from) as f64 * 1e-6;
    assert!((4.8..=5.2).contains(&held_s), "held {held_s} s");
    s.run(1.0);
    assert!(s.has_text("Connection to ground station lost: returning to launch"));
    assert_eq!(s.custom_mode(), Some(AUTO_RTL));
    // The user takes over during the hold: the return never comes.
    let mut s = Sim::new(&params);
    s.take_off();
    s.heartbeats = false;
    s.run_until(30.0, "datalink loss", |s| s.has_text(lost));
    let n = f32::NAN;
    let r = s.command(MavCmd::MAV_CMD_NAV_LAND, [n, n, n, n, n, n, n]);
    assert_eq!(r, MavResult::MAV_RESULT_ACCEPTED);
    s.run(7.0);
    assert!(!s.modes().contains(&AUTO_RTL), "{:x?}", s.modes());
    assert_eq!(s.v.autopilot.mode(), FlightMode::Land);
}
