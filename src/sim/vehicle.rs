//! One simulated vehicle: the world it flies in (plant + sensors) and its autopilot,
//! joined the way a SITL joins them — motor commands down, sensor samples up, once per
//! physics step — and optionally its MAVLink link.

use crate::autopilot::command::GeoPoint;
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
        true
    }

    /// Rebuild the status snapshot now (for callers without a link).
    pub fn refresh_status(&mut self) {
        self.autopilot
            .refresh_status(self.accel_frd_m_s2, self.load);
    }
}
