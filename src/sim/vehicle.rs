//! One simulated vehicle: the world it flies in (plant + sensors) and its autopilot,
//! joined the way a SITL joins them — motor commands down, sensor samples up, once per
//! physics step — and optionally its MAVLink link.

use crate::autopilot::api::VehicleApi;
use crate::autopilot::command::GeoPoint;
use crate::autopilot::status::BatteryReport;
use crate::autopilot::vehicle::Autopilot;
use crate::link::VehicleLink;
use crate::world::sensors::{SensorConfig, Sensors};
use crate::world::{Airframe, GroundContact, Plant, PlantConfig};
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
            world_params_generation: None,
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
        let sample = self.sensors.sample(&self.plant, now_us);
        self.accel_frd_m_s2 = sample.accel_frd_m_s2;
        let b = self.plant.battery();
        let battery = BatteryReport {
            voltage_v: b.voltage_v,
            current_a: b.current_a,
            consumed_mah: b.consumed_mah,
            remaining: b.remaining,
            cells: b.cells,
        };
        let cmd = self.autopilot.update(&sample, battery, now_us, dt_s);
        self.hand_world_params();
        self.plant.set_esc_armed(self.autopilot.armed());
        self.plant.step(&cmd, dt_s);
        if let GroundContact::Crashed { impact_m_s } = self.plant.contact() {
            self.autopilot.notify_crash(impact_m_s);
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
