//! The failure monitors on a whole simulated vehicle (no link): failures injected through
//! the autopilot's command and outbox, reactions observed on the autopilot's state.

use crate::autopilot::api::VehicleApi;
use crate::autopilot::command::{Command, CommandResult, GeoPoint, ManualInput, Setpoint};
use crate::autopilot::status::{Event, FlightMode, LandedState};
use crate::sim::vehicle::SimVehicle;
use crate::world::failures::{FailureRequest, FailureType, FailureUnit};
use crate::world::{Airframe, PlantConfig};

struct Sim {
    v: SimVehicle,
    now_us: u64,
    texts: Vec<String>,
}

impl Sim {
    fn hovering(alt_m: f64) -> Self {
        let mut s = Self::taking_off(alt_m);
        s.run(alt_m / 1.5 + 6.0);
        assert_eq!(s.v.autopilot.mode(), FlightMode::Hold);
        s
    }

    fn taking_off(alt_m: f64) -> Self {
        let home = GeoPoint {
            lat_deg: 45.0,
            lon_deg: 15.0,
            alt_amsl_m: 100.0,
        };
        let mut s = Self {
            v: SimVehicle::new(&Airframe::x650(), home, PlantConfig::default(), 1),
            now_us: 0,
            texts: Vec::new(),
        };
        let ap = &mut s.v.autopilot;
        ap.set_param("SYS_FAILURE_EN", 1.0).unwrap();
        ap.set_param("MIS_TAKEOFF_ALT", alt_m).unwrap();
        s.run(1.0);
        s.cmd(Command::Arm { force: false });
        s.cmd(Command::Takeoff {
            alt_amsl_m: None,
            yaw_rad: None,
        });
        s
    }

    fn cmd(&mut self, c: Command) {
        assert_eq!(self.v.autopilot.command(c), CommandResult::Accepted);
    }

    fn inject(&mut self, unit: FailureUnit, kind: FailureType, instance: u8) {
        self.cmd(Command::InjectFailure(FailureRequest {
            unit,
            kind,
            instance,
        }));
    }

    fn run_with(&mut self, sim_s: f64, mut each: impl FnMut(&mut SimVehicle, u64)) {
        for _ in 0..(sim_s * 1000.0) as u64 {
            each(&mut self.v, self.now_us);
            self.v.step(self.now_us, 0.001);
            self.now_us += 1000;
        }
        for e in self.v.autopilot.take_events() {
            if let Event::Text { text, .. } = e {
                self.texts.push(text);
            }
        }
    }

    fn run(&mut self, sim_s: f64) {
        self.run_with(sim_s, |_, _| {});
    }

    fn said(&self, part: &str) -> bool {
        self.texts.iter().any(|t| t.contains(part))
    }
}

#[test]
fn gps_loss_in_hold_descends_after_the_delay_and_lands() {
    let mut s = Sim::hovering(8.0);
    s.v.autopilot.set_param("COM_POS_FS_DELAY", 3.0).unwrap();
    s.inject(FailureUnit::Gps, FailureType::Off, 0);
    s.run(1.2);
    assert!(
        !s.v.autopilot.estimate().gps_fix,
        "position invalid after 1 s"
    );
    assert!(s.said("GPS lost"));
    s.run(2.5);
    assert_eq!(
        s.v.autopilot.mode(),
        FlightMode::Hold,
        "COM_POS_FS_DELAY 3 s"
    );
    s.run(1.0);
    assert_eq!(s.v.autopilot.mode(), FlightMode::Land);
    assert!(s.said("no global position: descending"));
    s.run(25.0);
    assert_eq!(s.v.autopilot.landed(), LandedState::OnGround);
    assert!(!s.v.autopilot.armed());
    assert!(!s.said("Crash"), "{:?}", s.texts);
}

#[test]
fn gps_loss_in_altitude_mode_is_reported_but_not_acted_on() {
    let mut s = Sim::hovering(8.0);
    let sticks = |v: &mut SimVehicle, now: u64| {
        let m = ManualInput {
            pitch: 0.0,
            roll: 0.0,
            yaw: 0.0,
            throttle: 0.5,
        };
        v.autopilot.setpoint(Setpoint::Manual(m), now);
    };
    s.run_with(0.1, sticks);
    s.cmd(Command::SetMode(FlightMode::Altitude));
    s.inject(FailureUnit::Gps, FailureType::Off, 0);
    s.run_with(5.0, sticks);
    assert!(s.said("GPS lost"));
    assert!(!s.said("no global position"), "{:?}", s.texts);
    assert_eq!(s.v.autopilot.mode(), FlightMode::Altitude);
}

#[test]
fn attitude_failure_terminates_when_the_circuit_breaker_is_open() {
    let mut s = Sim::hovering(20.0);
    s.v.autopilot.set_param("CBRK_FLIGHTTERM", 0.0).unwrap();
    s.inject(FailureUnit::Motor, FailureType::Off, 1);
    s.inject(FailureUnit::Motor, FailureType::Off, 3);
    s.run(2.0);
    assert!(
        s.said("Failure detector: attitude failure"),
        "{:?}",
        s.texts
    );
    assert!(s.said("flight termination"), "{:?}", s.texts);
    assert!(s.v.autopilot.terminated());
}

#[test]
fn attitude_failure_right_after_takeoff_disarms_lockdown() {
    let mut s = Sim::taking_off(10.0);
    s.run(1.0);
    assert_ne!(s.v.autopilot.landed(), LandedState::OnGround, "lifted off");
    s.inject(FailureUnit::Motor, FailureType::Off, 1);
    s.inject(FailureUnit::Motor, FailureType::Off, 3);
    s.run(1.5);
    assert!(
        s.said("Failure detector: attitude failure"),
        "{:?}",
        s.texts
    );
    assert!(s.said("disarming"), "within COM_LKDOWN_TKO: {:?}", s.texts);
    assert!(!s.v.autopilot.armed());
}

#[test]
fn attitude_failure_later_in_flight_only_reports_by_default() {
    let mut s = Sim::hovering(20.0);
    s.inject(FailureUnit::Motor, FailureType::Off, 1);
    s.inject(FailureUnit::Motor, FailureType::Off, 3);
    s.run(1.0);
    assert!(
        s.said("Failure detector: attitude failure"),
        "{:?}",
        s.texts
    );
    assert!(
        !s.said("disarming") && !s.said("termination"),
        "{:?}",
        s.texts
    );
    assert!(s.v.autopilot.armed(), "CBRK_FLIGHTTERM 121212: report only");
}

#[test]
fn the_imu_finds_the_crash_the_plant_had_at_the_speed_it_had() {
    let mut s = Sim::hovering(20.0);
    s.inject(FailureUnit::Motor, FailureType::Off, 1);
    s.run(8.0);
    let crate::world::GroundContact::Crashed { impact_m_s } = s.v.plant.contact() else {
        panic!("no crash: {:?}", s.v.plant.contact());
    };
    let text = s
        .texts
        .iter()
        .find(|t| t.starts_with("Crash"))
        .expect("crash detected");
    let felt: f64 = text["Crash: touchdown at ".len()..]
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        (felt - impact_m_s).abs() < 0.1 * impact_m_s,
        "{text} vs {impact_m_s}"
    );
    assert!(!s.v.autopilot.armed());
}

#[test]
fn power_monitor_off_is_reported_once_and_restore_is_announced() {
    let mut s = Sim::hovering(5.0);
    s.inject(FailureUnit::Battery, FailureType::Off, 0);
    s.run(10.0);
    let lost = "Battery unhealthy: no power monitor reading";
    assert_eq!(
        s.texts.iter().filter(|t| t.contains(lost)).count(),
        1,
        "{:?}",
        s.texts
    );
    // PX4's action for an unhealthy battery is a warning: the vehicle keeps hovering.
    assert_eq!(s.v.autopilot.mode(), FlightMode::Hold);
    assert_eq!(s.v.autopilot.battery_report().cells, 0);
    s.inject(FailureUnit::Battery, FailureType::Ok, 0);
    s.run(0.5);
    assert!(s.said("Battery reading regained"), "{:?}", s.texts);
    assert!(s.v.autopilot.battery_report().cells > 0);
}
