//! One vehicle in closed loop at a fixed step: plant → sensors → estimator → controller →
//! plant. Used by the closed-loop tests (`tests/control_*.rs`), the step-response plots
//! (`examples/plot_steps.rs`) and the benchmarks; the simulation runner may use it too.
//! Also the step-response measurements those share.

use super::{Controller, ControllerOutput, FlightTask};
use crate::autopilot::estimator::Estimator;
use crate::autopilot::params::ParamStore;
use crate::autopilot::StateEstimate;
use crate::world::rigid_body::BodyState;
use crate::world::sensors::{SensorConfig, Sensors};
use crate::world::{Airframe, Plant, PlantConfig};
use crate::Vec3;

/// Plant, sensors, estimator and controller of one vehicle, stepped together.
#[derive(Clone, Debug)]
pub struct ClosedLoop {
    /// The physics.
    pub plant: Plant,
    /// The sensor suite.
    pub sensors: Sensors,
    /// The estimator.
    pub estimator: Estimator,
    /// The flight controller.
    pub controller: Controller,
    /// Latest estimate.
    pub est: StateEstimate,
    /// Latest controller output.
    pub out: ControllerOutput,
    time_us: u64,
    dt_us: u64,
}

impl ClosedLoop {
    /// A vehicle standing on the ground at the origin (if `plant_cfg.ground`), stepped
    /// every `dt_us` [µs] (1000 = 1 kHz).
    pub fn new(
        airframe: &Airframe,
        plant_cfg: PlantConfig,
        sensor_cfg: SensorConfig,
        dt_us: u64,
    ) -> Self {
        let plant = Plant::new(airframe, plant_cfg);
        Self::assemble(airframe, plant, plant_cfg.seed, sensor_cfg, dt_us, false)
    }

    /// Plant, sensors (seeded from the plant's seed), estimator and a reset controller;
    /// `airborne` tells the controller it is already flying.
    fn assemble(
        airframe: &Airframe,
        plant: Plant,
        seed: u64,
        sensor_cfg: SensorConfig,
        dt_us: u64,
        airborne: bool,
    ) -> Self {
        let params = ParamStore::default();
        let mut controller = Controller::new(airframe, &params);
        controller.reset();
        if airborne {
            controller.set_airborne();
        }
        let sensors = Sensors::new(sensor_cfg, seed.wrapping_add(17));
        let mut s = Self {
            out: controller.update(&FlightTask::Idle, &StateEstimate::default(), 0, 0.0),
            plant,
            sensors,
            estimator: Estimator::new(),
            controller,
            est: StateEstimate::default(),
            time_us: 0,
            dt_us: dt_us.max(1),
        };
        if airborne {
            s.controller.set_airborne();
        }
        s.sense();
        s
    }

    /// A vehicle hovering level at `pos_ned_m` (rotors at hover speed, GPS fixed from the
    /// first sample, controller airborne), stepped every `dt_us`.
    pub fn hovering(
        airframe: &Airframe,
        plant_cfg: PlantConfig,
        mut sensor_cfg: SensorConfig,
        dt_us: u64,
        pos_ned_m: Vec3,
    ) -> Self {
        sensor_cfg.gps_fix_delay_s = 0.0;
        let mut plant = Plant::new(airframe, plant_cfg);
        plant.set_body(BodyState {
            pos_ned_m,
            ..Default::default()
        });
        let w = airframe.hover_rotor_speed_rad_s();
        plant.set_rotor_speeds(&[w; 4]);
        Self::assemble(airframe, plant, plant_cfg.seed, sensor_cfg, dt_us, true)
    }

    fn sense(&mut self) {
        let sample = self.sensors.sample(&self.plant, self.time_us);
        self.est = *self.estimator.update(&sample);
    }

    /// [s] simulated time.
    pub fn time_s(&self) -> f64 {
        self.time_us as f64 * 1e-6
    }

    /// Ground truth.
    pub fn body(&self) -> &BodyState {
        self.plant.body()
    }

    /// One step: controller on the current estimate, plant, then the sensors.
    pub fn step(&mut self, task: &FlightTask) -> &ControllerOutput {
        let dt_s = self.dt_us as f64 * 1e-6;
        self.out = self.controller.update(task, &self.est, self.time_us, dt_s);
        self.plant.step(&self.out.motor_cmd, dt_s);
        self.time_us += self.dt_us;
        self.sense();
        &self.out
    }

    /// Step for `duration_s`, calling `each` after every step.
    pub fn run(&mut self, task: &FlightTask, duration_s: f64, mut each: impl FnMut(&ClosedLoop)) {
        let n = (duration_s * 1e6 / self.dt_us as f64).round() as u64;
        for _ in 0..n {
            self.step(task);
            each(self);
        }
    }
}

/// Step-response figures of one signal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepMetrics {
    /// Overshoot beyond the target, fraction of the step (0.05 = 5 %).
    pub overshoot: f64,
    /// [s] from the step to the last entry into ±2 % of the step about the target.
    pub settle_2pct_s: f64,
    /// [s] rise time 10 % → 90 % of the step.
    pub rise_10_90_s: f64,
}

/// Measure a step from `y0` to `y1` starting at `t[0]`; samples `(t [s], y)`.
pub fn step_metrics(samples: &[(f64, f64)], y0: f64, y1: f64) -> StepMetrics {
    let step = y1 - y0;
    let t0 = samples.first().map_or(0.0, |s| s.0);
    let frac = |y: f64| if step != 0.0 { (y - y0) / step } else { 1.0 };
    let overshoot = samples.iter().map(|s| frac(s.1) - 1.0).fold(0.0, f64::max);
    let mut settle = t0;
    for w in samples.windows(2) {
        if (frac(w[0].1) - 1.0).abs() > 0.02 {
            settle = w[1].0;
        }
    }
    let t10 = samples
        .iter()
        .find(|s| frac(s.1) >= 0.1)
        .map_or(f64::INFINITY, |s| s.0);
    let t90 = samples
        .iter()
        .find(|s| frac(s.1) >= 0.9)
        .map_or(f64::INFINITY, |s| s.0);
    StepMetrics {
        overshoot,
        settle_2pct_s: settle - t0,
        rise_10_90_s: t90 - t10,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metrics_of_a_known_response() {
        // First-order y = 1 − e^(−t/τ), τ = 1 s: 10-90 % rise = τ ln 9, 2 % settle = τ ln 50.
        let s: Vec<(f64, f64)> = (0..20_000)
            .map(|k| k as f64 * 1e-3)
            .map(|t| (t, 1.0 - (-t).exp()))
            .collect();
        let m = step_metrics(&s, 0.0, 1.0);
        assert!(m.overshoot.abs() < 1e-12);
        assert!((m.rise_10_90_s - 9f64.ln()).abs() < 2e-3, "{m:?}");
        assert!((m.settle_2pct_s - 50f64.ln()).abs() < 2e-3, "{m:?}");
    }
}
