//! One simulated vehicle: the world it flies in (plant + sensors) and its autopilot,
//! joined the way a SITL joins them — motor commands down, sensor samples up, once per
//! physics step — and optionally its MAVLink link.

use crate::autopilot::api::VehicleApi;
use crate::autopilot::command::GeoPoint;
use crate::autopilot::power::SystemRequest;
use crate::autopilot::request::WorldRequest;
use crate::autopilot::status::BatteryReport;
use crate::autopilot::vehicle::Autopilot;
use crate::link::VehicleLink;
use crate::world::failures::{FailureUnit, WorldFailures};
use crate::world::sensors::{SensorConfig, Sensors};
use crate::world::{Airframe, Plant, PlantConfig};
use crate::Vec3;

/// How often the telemetry snapshot is rebuilt and the link polled without inbound
/// traffic [µs of sim time]: telemetry, events and protocol timers run on this 250 Hz
/// grid (streams faster than 250 Hz are capped at it).
const STATUS_PERIOD_US: u64 = 4_000;

/// One vehicle of the simulation.
pub struct SimVehicle {
    /// MAVLink system id.
    pub sysid: u8,
    pub plant: Plant,
    pub sensors: Sensors,
    pub autopilot: Autopilot,
    pub link: Option<VehicleLink>,
    next_status_us: u64,
    accel_frd_m_s2: Vec3,
    /// Share (0..1) of its simulation thread's wall time spent stepping, set by the runner
    /// every 0.25 s of wall time; reported as SYS_STATUS load.
    pub load: f64,
    /// Injected failures of the motors, power monitor and radios (sensor failures live
    /// in `sensors`).
    pub failures: WorldFailures,
    /// A motor or the power monitor is failed (the one branch of the healthy step).
    power_faults: bool,
    /// What a reboot rebuilds the autopilot from: the airframe and the boot origin.
    airframe: Airframe,
    origin: GeoPoint,
    sole_vehicle: bool,
    /// Set when the autopilot accepted MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN param1 = 2; the
    /// runner then ends the process.
    pub shutdown_requested: bool,
    /// Parameter-store generation last handed to the world (SIM_BAT_*).
    world_params_generation: Option<u64>,
}

impl SimVehicle {
    /// A vehicle at rest on the ground at `home`.
    pub fn new(airframe: &Airframe, home: GeoPoint, plant_cfg: PlantConfig, sysid: u8) -> Self {
        let seed = plant_cfg.seed;
        Self {
            sysid,
            plant: Plant::new(airframe, plant_cfg),
            sensors: Sensors::new(SensorConfig::default(), seed ^ 0x5e45_0a5e),
            autopilot: Autopilot::new(airframe, home),
            link: None,
            next_status_us: 0,
            accel_frd_m_s2: Vec3::zeros(),
            load: 0.0,
            failures: WorldFailures::default(),
            power_faults: false,
            world_params_generation: None,
            airframe: airframe.clone(),
            origin: home,
            sole_vehicle: false,
            shutdown_requested: false,
        }
    }

    /// Tell the autopilot whether it is alone in the process (shutdown ends the process
    /// only then); kept across reboots.
    pub fn set_sole_vehicle(&mut self, sole: bool) {
        self.sole_vehicle = sole;
        self.autopilot.set_sole_vehicle(sole);
    }

    /// Carry out a reboot or shutdown the autopilot accepted. A reboot replaces the
    /// autopilot with a fresh one (defaults, no mission, estimator restarting from the
    /// sensors) while the plant, the sensors and the link carry on: the vehicle stays
    /// where it is and ground stations keep their connection.
    fn serve_request(&mut self) {
        match self.autopilot.take_request() {
            None => {}
            Some(SystemRequest::Reboot) => {
                let utc = self.autopilot.status().utc_at_boot_us;
                let mut fresh = Autopilot::new(&self.airframe, self.origin);
                if let Some(u) = utc {
                    fresh.set_utc_start_us(u);
                }
                fresh.set_sole_vehicle(self.sole_vehicle);
                self.autopilot = fresh;
                // The fresh store's SIM_* values reach the world at the next step.
                self.world_params_generation = None;
                tracing::info!(sysid = self.sysid, "autopilot rebooted");
            }
            Some(SystemRequest::Shutdown) => {
                tracing::info!(sysid = self.sysid, "shutdown requested over MAVLink");
                self.shutdown_requested = true;
            }
        }
    }

    /// Advance one physics step of `dt_s` starting at simulated time `now_us`: handle the
    /// link at this instant, then sensors → autopilot → plant.
    pub fn step(&mut self, now_us: u64, dt_s: f64) {
        if let Some(link) = self.link.as_mut() {
            // The whole link (protocol timers, events, telemetry) runs at the status
            // cadence; in between, only when a datagram waits, so inbound messages are
            // still handled at the first step after they arrive.
            if now_us >= self.next_status_us {
                self.next_status_us = now_us + STATUS_PERIOD_US;
                self.autopilot
                    .refresh_status(self.accel_frd_m_s2, self.load);
                link.poll(now_us, &mut self.autopilot);
            } else if link.has_pending() {
                link.poll(now_us, &mut self.autopilot);
            }
        }
        if self.autopilot.has_world_requests() {
            self.apply_world_requests();
        }
        if self.autopilot.has_request() {
            self.serve_request();
        }
        let sample = self.sensors.sample(&self.plant, now_us);
        self.accel_frd_m_s2 = sample.accel_frd_m_s2;
        let b = self.plant.battery();
        let mut battery = BatteryReport {
            voltage_v: b.voltage_v,
            current_a: b.current_a,
            consumed_mah: b.consumed_mah,
            remaining: b.remaining,
            cells: b.cells,
        };
        if self.power_faults && self.failures.battery_off {
            // The power monitor has failed: it reports no battery at all.
            battery = BatteryReport {
                voltage_v: 0.0,
                current_a: 0.0,
                consumed_mah: 0.0,
                remaining: 0.0,
                cells: 0,
            };
        }
        let mut cmd = self.autopilot.update(&sample, battery, now_us, dt_s);
        self.hand_world_params();
        self.plant.set_esc_armed(self.autopilot.armed());
        if self.power_faults {
            cmd = self.failures.esc_commands(&cmd);
        }
        self.plant.step(&cmd, dt_s);
    }

    /// Carry out what the autopilot asked of the world (failure injection): break or
    /// mend the part.
    fn apply_world_requests(&mut self) {
        for WorldRequest::Failure(r) in self.autopilot.take_world_requests() {
            match r.unit {
                FailureUnit::Gyro
                | FailureUnit::Accel
                | FailureUnit::Mag
                | FailureUnit::Baro
                | FailureUnit::Gps => self.sensors.inject(r.unit, r.kind),
                _ => self.failures.set(&r),
            }
        }
        self.power_faults = self.failures.any_motor() || self.failures.battery_off;
        if let Some(link) = self.link.as_mut() {
            link.set_radio_failures(self.failures.rc_off, self.failures.mavlink_off);
        }
    }

    /// Between physics steps: if an inbound datagram waits on the link, handle it (and
    /// send what falls due) at simulated time `now_us` [µs], the instant of the next step.
    /// Returns true if the link was polled. Nothing changes when nothing has arrived, so
    /// a run without a client stays bit-identical.
    pub fn poll_if_pending(&mut self, now_us: u64) -> bool {
        let Some(link) = self.link.as_mut() else {
            return false;
        };
        if !link.has_pending() {
            return false;
        }
        link.poll(now_us, &mut self.autopilot);
        self.serve_request();
        true
    }

    /// The simulator's parameters (SIM_BAT_DRAIN, SIM_BAT_MIN_PCT) live in the autopilot's
    /// store so MAVLink can set them; hand them to the world when the store changed.
    #[inline]
    fn hand_world_params(&mut self) {
        let g = self.autopilot.params().generation();
        if self.world_params_generation != Some(g) {
            self.world_params_generation = Some(g);
            self.plant
                .set_sim_drain(crate::sim::sim_battery::sim_drain(self.autopilot.params()));
        }
    }

    /// Rebuild the status snapshot now (for callers without a link).
    pub fn refresh_status(&mut self) {
        self.autopilot
            .refresh_status(self.accel_frd_m_s2, self.load);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::autopilot::command::Command;
    use crate::autopilot::power::PowerAction;

    #[test]
    fn reboot_replaces_the_autopilot_and_keeps_the_plant() {
        let airframe = Airframe::x650();
        let home = GeoPoint {
            lat_deg: 47.0,
            lon_deg: 8.0,
            alt_amsl_m: 400.0,
        };
        let mut v = SimVehicle::new(&airframe, home, PlantConfig::default(), 1);
        v.set_sole_vehicle(true);
        let dt = 0.001;
        for i in 0..100 {
            v.step(i * 1000, dt);
        }
        v.autopilot.set_param("RTL_RETURN_ALT", 42.0).unwrap();
        let r = v
            .autopilot
            .command(Command::RebootShutdown(PowerAction::Reboot));
        assert_eq!(r, crate::autopilot::command::CommandResult::Accepted);
        v.step(100_000, dt);
        assert_eq!(
            v.autopilot.params().get("RTL_RETURN_ALT"),
            60.0,
            "defaults again"
        );
        assert!(!v.shutdown_requested);
        let r = v
            .autopilot
            .command(Command::RebootShutdown(PowerAction::Shutdown));
        assert_eq!(r, crate::autopilot::command::CommandResult::Accepted);
        v.step(101_000, dt);
        assert!(
            v.shutdown_requested,
            "sole vehicle: the runner ends the process"
        );
    }
}
