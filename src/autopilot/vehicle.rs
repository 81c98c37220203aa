//! [`Autopilot`]: the flight-controller board as one value — commander, parameters,
//! estimator, navigator, controller and mission store — implementing [`VehicleApi`] for
//! the link and `update(sensors, dt) -> motor commands` for the simulation runner.

use crate::autopilot::api::VehicleApi;
use crate::autopilot::calibration::{CalOutput, Calibration, SensorCorrection};
use crate::autopilot::command::{Command, CommandResult, GeoPoint, Setpoint};
use crate::autopilot::commander::{self, CommanderParams, CommanderState};
use crate::autopilot::control::{Controller, FlightTask, StickMode};
use crate::autopilot::estimator::Estimator;
use crate::autopilot::failsafe::geofence::Geofence;
use crate::autopilot::failsafe::{FailsafeParams, FailsafeState};
use crate::autopilot::mission::{self, ItemError, MissionItem, PlanKind};
use crate::autopilot::navigator::{NavMode, Navigator};
use crate::autopilot::params::{ParamError, ParamStore};
use crate::autopilot::power::{self, SystemRequest};
use crate::autopilot::status::{
    BatteryReport, Event, FlightMode, LandedState, MissionState, SystemState, VehicleStatus,
};
use crate::autopilot::StateEstimate;
use crate::geo::LocalFrame;
use crate::world::sensors::SensorSample;
use crate::world::Airframe;
use crate::{Quat, Vec3};

mod navmodes;

/// MAV_SEVERITY values used in STATUSTEXT events.
pub mod severity {
    pub const EMERGENCY: u8 = 0;
    pub const CRITICAL: u8 = 2;
    pub const WARNING: u8 = 4;
    pub const NOTICE: u8 = 5;
    pub const INFO: u8 = 6;
}

/// Height above home below which a vehicle that has stopped descending counts as
/// touched down [m]. The ground is flat at home altitude in this world.
const TOUCHDOWN_HEIGHT_M: f64 = 0.3;
/// Vertical speed below which the vehicle counts as not moving vertically [m/s].
const TOUCHDOWN_VZ_M_S: f64 = 0.25;
/// Time the touchdown conditions must hold [µs].
const TOUCHDOWN_HOLD_US: u64 = 500_000;
/// Navigator period [µs]: it runs at 50 Hz, as PX4's navigator does; the controller
/// tracks its latest task at every tick in between.
const NAV_PERIOD_US: u64 = 20_000;
/// Height above home at which a climbing vehicle counts as airborne [m].
const LIFTOFF_HEIGHT_M: f64 = 0.5;

/// The on-board autopilot of one vehicle.
pub struct Autopilot {
    params: ParamStore,
    params_generation: u64,
    estimator: Estimator,
    controller: Controller,
    navigator: Navigator,
    mission: Vec<MissionItem>,
    /// [µs since the UNIX epoch] simulated UTC at simulated time 0; `None` = not set.
    utc_start_us: Option<u64>,
    /// Local NED frame about the origin (where the vehicle booted); the estimate is in it.
    frame: LocalFrame,
    /// Local NED frame about home, in which the navigator works.
    nav_frame: LocalFrame,
    /// [m] home in `frame` (the navigator's positions are offset by this).
    home_offset_ned_m: Vec3,
    home: Option<GeoPoint>,
    armed: bool,
    mode: FlightMode,
    landed: LandedState,
    crashed: bool,
    /// Flight termination latched (until the autopilot restarts).
    terminated: bool,
    now_us: u64,
    armed_at_us: u64,
    touchdown_since_us: Option<u64>,
    landed_at_us: Option<u64>,
    /// Latest streamed setpoint and when it arrived [µs].
    offboard: Option<(Setpoint, u64)>,
    manual: Option<(Setpoint, u64)>,
    /// Where to hold when a stream is lost.
    events: Vec<Event>,
    status: VehicleStatus,
    battery: BatteryReport,
    motor_cmd: [f64; 4],
    last_task: FlightTask,
    /// The navigator's latest task and when it is due again [µs].
    nav_task: FlightTask,
    next_nav_us: u64,
    /// Worst battery level announced so far.
    battery_level: commander::BatteryLevel,
    /// The commander's parameters (re-read when the store changes).
    cp: CommanderParams,
    /// Fence, rally points and the geofence monitor.
    geofence: Geofence,
    /// Requests to the simulated world (failure injection), drained by the simulation.
    pub(crate) world_requests: Vec<crate::autopilot::request::WorldRequest>,
    /// Failure monitors' state (position loss, attitude failure, impact).
    pub(crate) monitors: crate::autopilot::failsafe::Monitors,
    /// Sensor calibration worker and the offsets applied to raw samples.
    calibration: Calibration,
    correction: SensorCorrection,
    /// Reboot/shutdown asked of the simulation (drained by `take_request`).
    request: Option<SystemRequest>,
    /// True when this vehicle is alone in its process (shutdown may end it).
    sole_vehicle: bool,
    /// The failsafe monitors (src/autopilot/failsafe/).
    fs: FailsafeState,
}

impl Autopilot {
    /// A disarmed autopilot on the ground at `origin` (which becomes home once the GPS has a fix).
    pub fn new(airframe: &Airframe, origin: GeoPoint) -> Self {
        let params = ParamStore::default();
        let cp = CommanderParams::from_store(&params);
        let correction = SensorCorrection::from_store(&params);
        let fs = FailsafeState::new(&params);
        let controller = Controller::new(airframe, &params);
        let mut navigator = Navigator::new(&params);
        navigator.set_external_land_detector(true);
        let frame = LocalFrame::new(origin);
        let battery = BatteryReport {
            voltage_v: 0.0,
            current_a: 0.0,
            consumed_mah: 0.0,
            remaining: 1.0,
            cells: 0,
        };
        let status = VehicleStatus {
            time_us: 0,
            utc_at_boot_us: None,
            armed: false,
            mode: FlightMode::Hold,
            landed: LandedState::OnGround,
            system: SystemState::Standby,
            armable: false,
            gps_fix: false,
            home: None,
            position: origin,
            pos_ned_m: Vec3::zeros(),
            vel_ned_m_s: Vec3::zeros(),
            att: Quat::identity(),
            rate_frd_rad_s: Vec3::zeros(),
            accel_frd_m_s2: Vec3::zeros(),
            airspeed_m_s: 0.0,
            motor_cmd: [0.0; 4],
            battery,
            battery_level: commander::BatteryLevel::Ok,
            mission_current: 0,
            mission_count: 0,
            mission_state: MissionState::NoMission,
            orbit: None,
            load: 0.0,
            geofence: Default::default(),
            health: Default::default(),
        };
        Self {
            params_generation: params.generation(),
            params,
            estimator: Estimator::new(),
            controller,
            navigator,
            mission: Vec::new(),
            utc_start_us: None,
            frame,
            nav_frame: frame,
            home_offset_ned_m: Vec3::zeros(),
            home: None,
            armed: false,
            mode: FlightMode::Hold,
            landed: LandedState::OnGround,
            crashed: false,
            terminated: false,
            now_us: 0,
            armed_at_us: 0,
            touchdown_since_us: None,
            landed_at_us: None,
            offboard: None,
            manual: None,
            events: Vec::new(),
            status,
            battery,
            motor_cmd: [0.0; 4],
            last_task: FlightTask::Idle,
            nav_task: FlightTask::Idle,
            next_nav_us: 0,
            battery_level: commander::BatteryLevel::Ok,
            cp,
            geofence: Geofence::default(),
            world_requests: Vec::new(),
            monitors: crate::autopilot::failsafe::Monitors::for_airframe(airframe),
            calibration: Calibration::default(),
            correction,
            request: None,
            sole_vehicle: false,
            fs,
        }
    }

    /// One control tick: sensors in, motor commands (0..1) out. Called every physics step.
    #[inline]
    pub fn update(
        &mut self,
        sample: &SensorSample,
        battery: BatteryReport,
        now_us: u64,
        dt_s: f64,
    ) -> [f64; 4] {
        self.now_us = now_us;
        self.battery = battery;
        if self.calibration.active() {
            self.calibrate(sample, now_us);
        }
        match self.correction.apply(sample) {
            Some(corrected) => self.estimator.update(&corrected),
            None => self.estimator.update(sample),
        };
        if sample.accel_frd_m_s2.norm_squared()
            > crate::autopilot::failsafe::crash::IMPACT_SPECIFIC_FORCE_M_S2.powi(2)
        {
            self.impact_check(&sample.accel_frd_m_s2, dt_s);
        }
        if self.params.generation() != self.params_generation {
            self.params_generation = self.params.generation();
            self.correction = SensorCorrection::from_store(&self.params);
            self.controller.apply_params(&self.params);
            self.navigator.apply_params(&self.params);
            self.cp = CommanderParams::from_store(&self.params);
            self.fs.params = FailsafeParams::from_store(&self.params);
        }
        if self.home.is_none() && self.estimator.estimate().gps_fix {
            self.set_home(self.frame.to_geo(&self.estimator.estimate().pos_ned_m));
        }
        self.failsafe_checks();
        self.last_task = self.choose_task();
        self.update_landed();
        let out = self
            .controller
            .update(&self.last_task, self.estimator.estimate(), now_us, dt_s);
        self.motor_cmd = if self.armed { out.motor_cmd } else { [0.0; 4] };
        self.motor_cmd
    }

    /// Feed the running calibration the raw sample; publish its texts, store its results.
    fn calibrate(&mut self, raw: &SensorSample, now_us: u64) {
        let mut out = CalOutput::default();
        let att = self.estimator.estimate().att;
        self.calibration.update(raw, &att, now_us, &mut out);
        self.apply_calibration(out);
    }

    fn apply_calibration(&mut self, out: CalOutput) {
        for (name, value) in out.params {
            if let Err(e) = self.params.set(name, value) {
                self.text(severity::CRITICAL, format!("[cal] {e}"));
            }
        }
        for (sev, text) in out.texts {
            self.text(sev, text);
        }
    }

    /// The reboot or shutdown the autopilot has accepted, for its owner to carry out.
    pub fn take_request(&mut self) -> Option<SystemRequest> {
        self.request.take()
    }

    /// True when a reboot or shutdown waits (cheap check for the simulation's hot step).
    #[inline]
    pub fn has_request(&self) -> bool {
        self.request.is_some()
    }

    /// Whether this vehicle is alone in its process (then shutdown ends the process).
    pub fn set_sole_vehicle(&mut self, sole: bool) {
        self.sole_vehicle = sole;
    }

    /// A crash (an impact the airframe does not survive, found by
    /// [`crate::autopilot::failsafe::crash`]): motors stopped, disarmed.
    pub fn notify_crash(&mut self, impact_m_s: f64) {
        if !self.crashed {
            self.crashed = true;
            self.armed = false;
            self.text(
                severity::CRITICAL,
                format!("Crash: touchdown at {impact_m_s:.1} m/s, motors stopped"),
            );
        }
    }

    /// Rebuild the telemetry snapshot (call before the link reads it).
    pub fn refresh_status(&mut self, accel_frd_m_s2: Vec3, load: f64) {
        let s = &mut self.status;
        s.time_us = self.now_us;
        s.utc_at_boot_us = self.utc_start_us;
        s.landed = self.landed;
        s.system = if self.terminated {
            SystemState::FlightTermination
        } else if self.crashed {
            SystemState::Critical
        } else if self.armed && self.battery_level == commander::BatteryLevel::Emergency {
            SystemState::Emergency
        } else if self.armed
            && (self.fs.active || self.battery_level == commander::BatteryLevel::Critical)
        {
            SystemState::Critical
        } else if self.armed {
            SystemState::Active
        } else {
            SystemState::Standby
        };
        s.gps_fix = self.estimator.estimate().gps_fix;
        s.armable = !self.crashed && self.estimator.estimate().gps_fix && self.home.is_some();
        s.position = self.frame.to_geo(&self.estimator.estimate().pos_ned_m);
        s.pos_ned_m = self.estimator.estimate().pos_ned_m - self.home_offset_ned_m;
        s.vel_ned_m_s = self.estimator.estimate().vel_ned_m_s;
        s.att = self.estimator.estimate().att;
        s.rate_frd_rad_s = self.estimator.estimate().rate_frd_rad_s;
        s.accel_frd_m_s2 = accel_frd_m_s2;
        s.airspeed_m_s = self.estimator.estimate().vel_ned_m_s.norm();
        s.motor_cmd = self.motor_cmd;
        s.battery = self.battery;
        s.battery_level = self.battery_level;
        s.load = load;
        s.geofence = self.geofence.health();
        s.health = self.estimator.health();
        self.sync_status();
    }

    /// Set the simulated UTC clock: UTC = `unix_us` [µs since the UNIX epoch] + simulated
    /// time. The navigator's NAV_DELAY by time of day and SYSTEM_TIME read it.
    pub fn set_utc_start_us(&mut self, unix_us: u64) {
        self.utc_start_us = Some(unix_us);
        self.navigator.set_utc_start_us(unix_us);
    }

    /// Queue a STATUSTEXT from outside the autopilot (e.g. the runner's lag report). Not
    /// logged here: the caller logs it once, not once per vehicle of a thousand.
    pub fn report(&mut self, severity: u8, text: String) {
        self.events.push(Event::Text { severity, text });
    }

    /// The current estimate.
    pub fn estimate(&self) -> &StateEstimate {
        self.estimator.estimate()
    }

    /// The local frame (origin where the vehicle started).
    pub fn frame(&self) -> &LocalFrame {
        &self.frame
    }

    /// Armed?
    pub fn armed(&self) -> bool {
        self.armed
    }

    /// Current mode.
    pub fn mode(&self) -> FlightMode {
        self.mode
    }

    /// Landed state.
    pub fn landed(&self) -> LandedState {
        self.landed
    }

    /// The controller (for diagnostics such as line progress).
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// The navigator.
    pub fn navigator(&self) -> &Navigator {
        &self.navigator
    }

    /// The flight task of the last tick.
    pub fn last_task(&self) -> &FlightTask {
        &self.last_task
    }

    /// Home, once set.
    pub fn home(&self) -> Option<GeoPoint> {
        self.home
    }

    /// Flight termination latched?
    pub fn terminated(&self) -> bool {
        self.terminated
    }

    /// [µs] simulated time of the current tick.
    pub(crate) fn now_us(&self) -> u64 {
        self.now_us
    }

    pub(crate) fn fs(&self) -> &FailsafeState {
        &self.fs
    }

    pub(crate) fn fs_mut(&mut self) -> &mut FailsafeState {
        &mut self.fs
    }

    pub(crate) fn geofence_ref(&self) -> &Geofence {
        &self.geofence
    }

    pub(crate) fn geofence_mut(&mut self) -> &mut Geofence {
        &mut self.geofence
    }

    /// The estimated position.
    pub(crate) fn position(&self) -> GeoPoint {
        self.frame.to_geo(&self.estimator.estimate().pos_ned_m)
    }

    /// The navigator's frame (about home).
    pub(crate) fn nav_frame_ref(&self) -> &LocalFrame {
        &self.nav_frame
    }

    pub(crate) fn set_terminated(&mut self) {
        self.terminated = true;
    }

    /// The power monitor's latest reading.
    pub(crate) fn battery_report(&self) -> BatteryReport {
        self.battery
    }

    pub(crate) fn commander_params(&self) -> CommanderParams {
        self.cp
    }

    pub(crate) fn battery_level(&self) -> commander::BatteryLevel {
        self.battery_level
    }

    pub(crate) fn set_battery_level(&mut self, level: commander::BatteryLevel) {
        self.battery_level = level;
    }

    /// Set the mode without telling the navigator (the caller already has).
    pub(crate) fn set_mode_unchecked(&mut self, mode: FlightMode) {
        self.mode = mode;
    }

    /// Home in the local frame [m NED].
    fn home_ned(&self) -> Vec3 {
        self.home_offset_ned_m
    }

    fn set_home(&mut self, home: GeoPoint) {
        self.home = Some(home);
        self.nav_frame = LocalFrame::new(home);
        self.home_offset_ned_m = self.frame.to_ned(&home);
        self.events.push(Event::HomeChanged(home));
    }

    /// The estimate as the navigator sees it: positions about home.
    fn nav_estimate(&self) -> StateEstimate {
        let mut e = *self.estimator.estimate();
        e.pos_ned_m -= self.home_offset_ned_m;
        e
    }

    /// Tell the navigator what to do.
    pub(crate) fn nav_set_mode(&mut self, mode: NavMode) {
        let est = self.nav_estimate();
        self.navigator.set_mode(mode, &est, &self.nav_frame);
        self.next_nav_us = self.now_us;
    }

    /// Run the navigator when it is due (50 Hz, and at once after a mode change); its
    /// task comes back in the estimate's frame.
    fn nav_update(&mut self) -> FlightTask {
        if self.now_us >= self.next_nav_us {
            self.next_nav_us = self.now_us + NAV_PERIOD_US;
            let est = self.nav_estimate();
            let task = self
                .navigator
                .update(&est, &self.nav_frame, self.now_us, &mut self.events);
            self.nav_task = translate(task, &self.home_offset_ned_m);
            if self.navigator.take_rtl_handover() {
                // The mission reached its RTL item: PX4 hands over to AUTO.RTL.
                self.enter_mode(FlightMode::ReturnToLaunch);
                return self.nav_update();
            }
        }
        self.nav_task
    }

    pub(crate) fn text(&mut self, severity: u8, text: String) {
        tracing::info!(target: "autopilot", "{text}");
        self.events.push(Event::Text { severity, text });
    }

    fn commander_state(&self) -> CommanderState {
        CommanderState {
            armed: self.armed,
            mode: self.mode,
            landed: self.landed,
            gps_fix: self.estimator.estimate().gps_fix,
            home_set: self.home.is_some(),
            crashed: self.crashed,
            mission_count: self.mission.len() as u16,
            offboard_fresh: self
                .fresh(self.offboard.as_ref(), self.cp.offboard_loss_us)
                .is_some(),
            manual_throttle: match self.manual {
                Some((Setpoint::Manual(m), _)) => Some(m.throttle),
                _ => None,
            },
            arm_without_gps: self.cp.arm_without_gps,
        }
    }

    /// The setpoint in `slot` if it is younger than the loss timeout `param`.
    fn fresh(&self, slot: Option<&(Setpoint, u64)>, timeout_us: u64) -> Option<Setpoint> {
        slot.filter(|(_, t)| self.now_us.saturating_sub(*t) <= timeout_us)
            .map(|(sp, _)| *sp)
    }

    /// Enter `mode`, telling the navigator what to do.
    pub(crate) fn enter_mode(&mut self, mode: FlightMode) {
        let nav = match mode {
            FlightMode::Mission => Some(NavMode::Mission),
            FlightMode::Hold => Some(NavMode::Loiter),
            FlightMode::ReturnToLaunch => Some(NavMode::ReturnToLaunch),
            FlightMode::Land => Some(NavMode::Land { at: None }),
            FlightMode::FollowTarget => Some(NavMode::FollowTarget),
            _ => None,
        };
        if let Some(nav) = nav {
            self.nav_set_mode(nav);
        }
        self.monitors.descend = false;
        if mode != self.mode {
            tracing::debug!(target: "autopilot", "mode {:?} -> {:?}", self.mode, mode);
        }
        self.mode = mode;
    }

    fn arm(&mut self) {
        self.armed = true;
        self.armed_at_us = self.now_us;
        self.landed_at_us = None;
        self.controller.reset();
        self.text(severity::INFO, "Armed".into());
    }

    pub(crate) fn disarm(&mut self, why: &str) {
        self.monitors.descend = false;
        if self.armed {
            self.armed = false;
            self.text(severity::INFO, format!("Disarmed ({why})"));
        }
    }

    /// Pick this tick's flight task from mode, streams and navigator.
    fn choose_task(&mut self) -> FlightTask {
        if !self.armed || self.crashed || self.terminated {
            return FlightTask::Idle;
        }
        // Auto-disarm on the ground.
        if self.landed == LandedState::OnGround {
            let prflt = self.cp.disarm_preflight_s;
            let idle_on_ground = matches!(self.mode, FlightMode::Hold | FlightMode::Land)
                || (self.mode == FlightMode::Mission
                    && self.navigator.mission_state() == MissionState::Complete);
            if let Some(landed_at) = self.landed_at_us {
                let t = self.cp.disarm_land_s;
                if t >= 0.0 && self.now_us.saturating_sub(landed_at) as f64 * 1e-6 >= t {
                    self.disarm("landed");
                    self.enter_mode(FlightMode::Hold);
                    return FlightTask::Idle;
                }
            } else if prflt >= 0.0
                && idle_on_ground
                && self.now_us.saturating_sub(self.armed_at_us) as f64 * 1e-6 >= prflt
            {
                self.disarm("not taken off in time");
                return FlightTask::Idle;
            }
        }
        if let Some(task) = self.descend_task() {
            return task;
        }
        match self.mode {
            FlightMode::Offboard => {
                match self.fresh(self.offboard.as_ref(), self.cp.offboard_loss_us) {
                    Some(Setpoint::Trajectory(t)) => FlightTask::Trajectory {
                        pos_ned_m: t.pos_ned_m.map(|p| p + self.home_ned()),
                        vel_ned_m_s: t.vel_ned_m_s,
                        accel_ned_m_s2: t.accel_ned_m_s2,
                        yaw_rad: t.yaw_rad,
                        yaw_rate_rad_s: t.yaw_rate_rad_s,
                    },
                    Some(Setpoint::Attitude(a)) => FlightTask::Attitude {
                        att: a.att,
                        rate_frd_rad_s: a.rate_frd_rad_s,
                        thrust: a.thrust,
                    },
                    _ => {
                        self.text(
                            severity::WARNING,
                            "Offboard setpoints lost: holding position".into(),
                        );
                        self.enter_mode(FlightMode::Hold);
                        self.nav_update()
                    }
                }
            }
            FlightMode::Manual | FlightMode::Altitude | FlightMode::Position => {
                let stick = match self.mode {
                    FlightMode::Manual => StickMode::Stabilized,
                    FlightMode::Altitude => StickMode::Altitude,
                    _ => StickMode::Position,
                };
                match self.fresh(self.manual.as_ref(), self.cp.manual_loss_us) {
                    Some(Setpoint::Manual(m)) => FlightTask::Manual {
                        roll: m.roll,
                        pitch: m.pitch,
                        yaw: m.yaw,
                        throttle: m.throttle,
                        mode: stick,
                    },
                    _ if self.landed == LandedState::OnGround => FlightTask::Idle,
                    _ => {
                        self.manual_control_lost(); // failsafe/manual.rs: NAV_RCL_ACT
                        if self.terminated {
                            return FlightTask::Idle;
                        }
                        self.nav_update()
                    }
                }
            }
            FlightMode::Takeoff => {
                let task = self.nav_update();
                if self.navigator.takeoff_done() {
                    // The navigator already holds at the take-off altitude (AUTO.LOITER);
                    // re-entering loiter would hold where the climb comes to rest instead.
                    self.mode = FlightMode::Hold;
                }
                task
            }
            _ => {
                let task = self.nav_update();
                if self.mode == FlightMode::Hold && self.landed == LandedState::OnGround {
                    // Armed on the ground in hold: spin at idle, do not lift off.
                    return FlightTask::Idle;
                }
                task
            }
        }
    }

    /// Landed-state machine: liftoff, airborne, landing, touchdown; for the task just
    /// chosen (`last_task`).
    fn update_landed(&mut self) {
        let task = &self.last_task;
        let (is_takeoff, is_land) = (
            matches!(task, FlightTask::Takeoff { .. }),
            matches!(task, FlightTask::Land { .. }),
        );
        let height = -(self.estimator.estimate().pos_ned_m.z - self.home_ned().z);
        let vz = self.estimator.estimate().vel_ned_m_s.z;
        let before = self.landed;
        match self.landed {
            LandedState::OnGround => {
                if self.armed && height > 0.1 && vz < -0.1 {
                    self.landed = LandedState::TakingOff;
                }
            }
            LandedState::TakingOff => {
                // Airborne once clear of the ground outside a take-off, when the take-off
                // is done, or once well clear and no longer climbing out.
                let in_takeoff = self.mode == FlightMode::Takeoff;
                if (height > LIFTOFF_HEIGHT_M && !in_takeoff)
                    || (in_takeoff && self.navigator.takeoff_done())
                    || (height > 2.0 * LIFTOFF_HEIGHT_M && !is_takeoff)
                {
                    self.landed = LandedState::InAir;
                }
            }
            LandedState::InAir => {
                if is_land {
                    self.landed = LandedState::Landing;
                }
            }
            LandedState::Landing => {
                if !is_land {
                    self.landed = LandedState::InAir;
                }
            }
        }
        // Touchdown: the controller's land detector (descent commanded, no vertical motion,
        // thrust well below hover for 0.5 s); or, disarmed, low and still.
        let airborne = matches!(
            self.landed,
            LandedState::InAir | LandedState::Landing | LandedState::TakingOff
        );
        // (A terminated vehicle's idle controller is no land detector: it falls.)
        if airborne && self.armed && !self.terminated && self.controller.landed_detected() {
            self.landed = LandedState::OnGround;
            self.landed_at_us = Some(self.now_us);
            self.touchdown_since_us = None;
        } else if airborne && !self.armed {
            if height < TOUCHDOWN_HEIGHT_M && vz.abs() < TOUCHDOWN_VZ_M_S {
                let since = *self.touchdown_since_us.get_or_insert(self.now_us);
                if self.now_us - since >= TOUCHDOWN_HOLD_US {
                    self.landed = LandedState::OnGround;
                    self.touchdown_since_us = None;
                }
            } else {
                self.touchdown_since_us = None;
            }
        }
        if self.landed != before {
            self.navigator
                .set_landed(self.landed == LandedState::OnGround);
            self.events.push(Event::LandedChanged(self.landed));
            if self.landed == LandedState::OnGround {
                self.text(severity::INFO, "Landing detected".into());
            }
        }
    }
}

impl VehicleApi for Autopilot {
    fn command(&mut self, cmd: Command) -> CommandResult {
        let s = self.commander_state();
        let mode_before = self.mode;
        let result = match cmd {
            Command::Arm { .. } if self.terminated => {
                CommandResult::Denied("Arming denied: flight termination active".into())
            }
            Command::Arm { force } => {
                let mut r = commander::check_arm(&s, force);
                if let (CommandResult::Accepted, false, Some(why)) =
                    (&r, force, self.geofence_arm_check())
                {
                    r = CommandResult::Denied(why);
                }
                if r == CommandResult::Accepted && !self.armed {
                    self.arm();
                }
                r
            }
            Command::Disarm { force } => {
                let r = commander::check_disarm(&s, force);
                if r == CommandResult::Accepted {
                    self.disarm(if force { "forced" } else { "commanded" });
                }
                r
            }
            Command::Takeoff { alt_amsl_m, .. } => {
                let home_alt = self.home.map(|h| h.alt_amsl_m).unwrap_or(0.0);
                let rel = match alt_amsl_m {
                    Some(a) => a - home_alt,
                    None => self.params.get("MIS_TAKEOFF_ALT"),
                };
                let r = commander::check_takeoff(&s, rel);
                if r == CommandResult::Accepted {
                    self.nav_set_mode(NavMode::Takeoff {
                        alt_amsl_m: Some(home_alt + rel),
                    });
                    self.mode = FlightMode::Takeoff;
                }
                r
            }
            Command::Land { at, .. } => {
                if !self.armed || self.landed == LandedState::OnGround {
                    CommandResult::Denied("Land denied: vehicle not flying".into())
                } else {
                    self.nav_set_mode(NavMode::Land { at });
                    self.mode = FlightMode::Land;
                    CommandResult::Accepted
                }
            }
            Command::ReturnToLaunch => self.switch_mode(&s, FlightMode::ReturnToLaunch),
            Command::SetMode(mode) => self.switch_mode(&s, mode),
            Command::Hold => self.switch_mode(&s, FlightMode::Hold),
            Command::MissionStart { first_item } => {
                if let Some(first) = first_item {
                    if usize::from(first) >= self.mission.len() {
                        return self.refuse(CommandResult::Denied(format!(
                            "Mission start denied: item {first} outside mission of {}",
                            self.mission.len()
                        )));
                    }
                    self.navigator.set_current(first);
                }
                self.switch_mode(&s, FlightMode::Mission)
            }
            Command::Reposition {
                lat_deg,
                lon_deg,
                alt_amsl_m,
                speed_m_s,
                yaw_rad,
            } => {
                if !self.armed || self.landed == LandedState::OnGround {
                    CommandResult::Denied("Reposition denied: vehicle not flying".into())
                } else {
                    let here = self.frame.to_geo(&self.estimator.estimate().pos_ned_m);
                    let target = GeoPoint {
                        lat_deg: lat_deg.unwrap_or(here.lat_deg),
                        lon_deg: lon_deg.unwrap_or(here.lon_deg),
                        alt_amsl_m: alt_amsl_m.unwrap_or(here.alt_amsl_m),
                    };
                    self.nav_set_mode(NavMode::Reposition {
                        target,
                        speed_m_s,
                        yaw_rad,
                    });
                    self.mode = FlightMode::Hold;
                    CommandResult::Accepted
                }
            }
            Command::ChangeSpeed {
                speed_type,
                speed_m_s,
            } => match speed_m_s {
                Some(v) if !(0.0..=30.0).contains(&v) => {
                    CommandResult::Denied(format!("Speed {v:.1} m/s outside 0..30 m/s"))
                }
                v => match self.navigator.change_speed_now(speed_type, v) {
                    Ok(()) => CommandResult::Accepted,
                    Err(why) => CommandResult::Denied(why),
                },
            },
            Command::SetHome(p) => {
                let here = self.frame.to_geo(&self.estimator.estimate().pos_ned_m);
                let home = p.unwrap_or(here);
                match super::home_check::check_home(&home, &here) {
                    Ok(()) => {
                        self.set_home(home);
                        CommandResult::Accepted
                    }
                    Err(why) => CommandResult::Denied(why),
                }
            }
            Command::InjectFailure(r) => self.inject_failure(r),
            Command::FlightTermination { on } => self.termination_command(on),
            Command::SetMissionCurrent(seq) => {
                if usize::from(seq) < self.mission.len() && self.navigator.set_current(seq) {
                    CommandResult::Accepted
                } else {
                    CommandResult::Denied(format!(
                        "Set current denied: item {seq} outside mission of {}",
                        self.mission.len()
                    ))
                }
            }
            Command::Calibrate(req) => {
                let mut out = CalOutput::default();
                let r =
                    self.calibration
                        .start(req, self.armed, &self.params, self.now_us, &mut out);
                self.apply_calibration(out);
                r
            }
            Command::RebootShutdown(action) => {
                let (r, req) = power::decide(action, self.armed, self.sole_vehicle);
                if let Some(q) = req {
                    let what = match q {
                        SystemRequest::Reboot => "Rebooting autopilot",
                        SystemRequest::Shutdown => "Shutting down",
                    };
                    self.text(severity::CRITICAL, what.into());
                    self.request = Some(q);
                }
                r
            }
            Command::Orbit(req) => self.orbit_command(&req),
        };
        if result == CommandResult::Accepted && self.mode != mode_before {
            self.fs.user_took_over(); // PX4: a failsafe clears on a mode change
        }
        self.sync_status();
        self.refuse(result)
    }

    fn setpoint(&mut self, sp: Setpoint, now_us: u64) {
        match sp {
            Setpoint::Manual(_) => {
                self.manual = Some((sp, now_us));
                self.on_manual_input(now_us);
            }
            Setpoint::FollowTarget(t) => {
                self.navigator
                    .follow_target_sample(&t, &self.nav_frame, now_us)
            }
            _ => self.offboard = Some((sp, now_us)),
        }
    }

    fn params(&self) -> &ParamStore {
        &self.params
    }

    fn set_param(&mut self, name: &str, value: f64) -> Result<usize, ParamError> {
        self.params.set(name, value)
    }

    fn mission(&self) -> &[MissionItem] {
        &self.mission
    }

    fn replace_mission(&mut self, items: Vec<MissionItem>) -> Result<(), (u16, ItemError)> {
        mission::validate_mission(&items)?;
        self.geofence.check_mission(&items)?;
        let count = items.len() as u16;
        self.mission = items.clone();
        self.navigator.set_mission(items);
        self.events.push(Event::MissionReplaced { count });
        self.sync_status();
        Ok(())
    }

    fn clear_mission(&mut self) {
        self.mission.clear();
        self.navigator.set_mission(Vec::new());
        if self.mode == FlightMode::Mission {
            self.enter_mode(FlightMode::Hold);
        }
        self.events.push(Event::MissionReplaced { count: 0 });
        self.sync_status();
    }

    fn validate_item(&self, item: &MissionItem) -> Result<(), ItemError> {
        mission::validate_item(item)
    }

    fn plan_items(&self, kind: PlanKind) -> &[MissionItem] {
        self.geofence.items(kind)
    }

    fn replace_plan_items(
        &mut self,
        kind: PlanKind,
        items: Vec<MissionItem>,
    ) -> Result<(), (u16, ItemError)> {
        self.geofence.replace(kind, items, &self.mission)?;
        self.navigator
            .set_rally_points(self.geofence.rally_points());
        Ok(())
    }

    fn validate_plan_item(&self, kind: PlanKind, item: &MissionItem) -> Result<(), ItemError> {
        Geofence::validate_item(kind, item)
    }

    fn status(&self) -> &VehicleStatus {
        &self.status
    }

    fn take_events(&mut self) -> Vec<Event> {
        std::mem::take(&mut self.events)
    }

    fn gcs_heartbeat(&mut self, now_us: u64) {
        self.on_gcs_heartbeat(now_us);
    }
}

impl Autopilot {
    /// Bring the snapshot's command-driven fields up to date at once, so a reply built
    /// right after a command or upload (MISSION_CURRENT, HEARTBEAT) tells the new truth.
    fn sync_status(&mut self) {
        let orbit = self.orbit_report();
        let s = &mut self.status;
        s.armed = self.armed;
        s.mode = self.mode;
        s.home = self.home;
        s.mission_count = self.mission.len() as u16;
        s.mission_current = self.navigator.current();
        s.mission_state = if self.mission.is_empty() {
            MissionState::NoMission
        } else {
            self.navigator.mission_state()
        };
        s.orbit = orbit;
    }

    /// Switch mode after the commander's checks.
    fn switch_mode(&mut self, s: &CommanderState, mode: FlightMode) -> CommandResult {
        let r = commander::check_mode(s, mode);
        if r == CommandResult::Accepted {
            self.enter_mode(mode);
        }
        r
    }

    /// Log a refusal's reason (the link sends it to the client as STATUSTEXT) and pass the
    /// result on.
    fn refuse(&mut self, r: CommandResult) -> CommandResult {
        if let CommandResult::Denied(why)
        | CommandResult::TemporarilyRejected(why)
        | CommandResult::Failed(why) = &r
        {
            tracing::warn!(target: "autopilot", "{why}");
        }
        r
    }
}

/// `task` with every position moved by `offset` [m NED] (home-centred → origin-centred).
fn translate(task: FlightTask, offset: &Vec3) -> FlightTask {
    if *offset == Vec3::zeros() {
        return task;
    }
    let xy = |p: [f64; 2]| [p[0] + offset.x, p[1] + offset.y];
    match task {
        FlightTask::Hold { pos_ned_m, yaw_rad } => FlightTask::Hold {
            pos_ned_m: pos_ned_m + offset,
            yaw_rad,
        },
        FlightTask::Line {
            from_ned_m,
            to_ned_m,
            cruise_m_s,
            end_m_s,
            yaw_rad,
        } => FlightTask::Line {
            from_ned_m: from_ned_m + offset,
            to_ned_m: to_ned_m + offset,
            cruise_m_s,
            end_m_s,
            yaw_rad,
        },
        FlightTask::Takeoff {
            xy_ned_m,
            alt_ned_z_m,
            yaw_rad,
        } => FlightTask::Takeoff {
            xy_ned_m: xy(xy_ned_m),
            alt_ned_z_m: alt_ned_z_m + offset.z,
            yaw_rad,
        },
        FlightTask::Land {
            xy_ned_m,
            descent_m_s,
            yaw_rad,
        } => FlightTask::Land {
            xy_ned_m: xy_ned_m.map(xy),
            descent_m_s,
            yaw_rad,
        },
        FlightTask::Trajectory {
            pos_ned_m,
            vel_ned_m_s,
            accel_ned_m_s2,
            yaw_rad,
            yaw_rate_rad_s,
        } => FlightTask::Trajectory {
            pos_ned_m: pos_ned_m.map(|p| p + offset),
            vel_ned_m_s,
            accel_ned_m_s2,
            yaw_rad,
            yaw_rate_rad_s,
        },
        other => other,
    }
}
