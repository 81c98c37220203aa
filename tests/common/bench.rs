//! A real vehicle (plant + sensors + autopilot) behind its real MAVLink link, stepped by
//! the test itself (unpaced, deterministic), with a `mavlink`-crate ground station on
//! 127.0.0.1. Shared by the vehicle tests (included with `#[path]`).
#![allow(dead_code, deprecated)]

use crate::fake::{self, Gcs, Rx};
use mavlink::dialects::common::*;
use quadsitl::sim::config::SimConfig;
use quadsitl::sim::vehicle::SimVehicle;
use quadsitl::world::Airframe;

pub struct Bench {
    _rt: tokio::runtime::Runtime,
    pub v: SimVehicle,
    pub gcs: Gcs,
    pub now_us: u64,
    pub rx: Vec<Rx>,
}

impl Bench {
    pub fn new() -> Self {
        Self::with_config(SimConfig::new(Airframe::x650()))
    }

    pub fn with_config(cfg: SimConfig) -> Self {
        let (rt, v, gcs) = fake::real_vehicle(&cfg);
        let mut b = Self {
            _rt: rt,
            v,
            gcs,
            now_us: 0,
            rx: Vec::new(),
        };
        // The vehicle speaks first (udpout); its first heartbeat teaches the GCS its address.
        b.run_until(5.0, |b| b.gcs.target.is_some());
        b
    }

    /// Step `sim_s` simulated seconds, collecting what the GCS receives.
    pub fn run(&mut self, sim_s: f64) {
        let steps = (sim_s * 1000.0).round() as u64;
        for _ in 0..steps {
            self.v.step(self.now_us, 0.001);
            self.now_us += 1000;
            self.gcs.drain(self.now_us);
        }
        self.rx.extend(self.gcs.take());
    }

    /// Step until `done` holds, at most `limit_s` simulated seconds; panics on timeout.
    pub fn run_until(&mut self, limit_s: f64, done: impl Fn(&Self) -> bool) {
        let start = self.now_us;
        while !done(self) {
            assert!((self.now_us - start) as f64 * 1e-6 < limit_s, "condition not met within {limit_s} s: {:?} mode {:?} landed {:?} armed {} nav {:?} cur {} texts {:?}", self.v.link.as_ref().map(|l| l.stats()), self.v.autopilot.mode(), self.v.autopilot.landed(), self.v.autopilot.armed(), self.v.autopilot.navigator().mission_state(), self.v.autopilot.navigator().current(), fake::texts(&self.rx));
            self.run(0.01);
        }
    }

    /// Send, give the I/O task a moment to queue it, then step 50 ms.
    pub fn send(&mut self, msg: &MavMessage) {
        self.gcs.send(msg);
        std::thread::sleep(std::time::Duration::from_millis(3));
        self.run(0.05);
    }

    pub fn ack(&mut self, cmd: MavCmd) -> MavResult {
        let pos = self
            .rx
            .iter()
            .rposition(|r| matches!(&r.msg, MavMessage::COMMAND_ACK(a) if a.command == cmd));
        match pos.map(|i| self.rx.remove(i).msg) {
            Some(MavMessage::COMMAND_ACK(a)) => a.result,
            _ => panic!("no COMMAND_ACK for {cmd:?}"),
        }
    }

    /// Upload `items` (MISSION_ITEM_INT) without waiting for the requests (the vehicle
    /// takes them in order) and return the MISSION_ACK's result.
    pub fn upload(&mut self, items: &[MavMessage]) -> Option<MavMissionResult> {
        self.rx.clear();
        self.send(&MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            target_system: 1,
            target_component: 1,
            count: items.len() as u16,
            ..Default::default()
        }));
        for it in items {
            self.send(it);
        }
        self.run(0.1);
        self.last(|m| match m {
            MavMessage::MISSION_ACK(a) => Some(a.mavtype),
            _ => None,
        })
    }

    /// The newest received message `pick` accepts, as `pick` maps it.
    pub fn last<T>(&self, pick: impl Fn(&MavMessage) -> Option<T>) -> Option<T> {
        self.rx.iter().rev().find_map(|r| pick(&r.msg))
    }

    pub fn relative_alt_m(&self) -> Option<f64> {
        self.rx.iter().rev().find_map(|r| match &r.msg {
            MavMessage::GLOBAL_POSITION_INT(g) => Some(f64::from(g.relative_alt) / 1000.0),
            _ => None,
        })
    }

    pub fn home(&self) -> (i32, i32) {
        self.rx
            .iter()
            .rev()
            .find_map(|r| match &r.msg {
                MavMessage::HOME_POSITION(h) => Some((h.latitude, h.longitude)),
                _ => None,
            })
            .expect("HOME_POSITION streamed")
    }
}

pub fn item(seq: u16, command: MavCmd, lat_e7: i32, lon_e7: i32, alt_m: f32) -> MavMessage {
    MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
        target_system: 1,
        target_component: 1,
        seq,
        frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        command,
        autocontinue: 1,
        x: lat_e7,
        y: lon_e7,
        z: alt_m,
        param1: 0.0,
        param2: f32::NAN,
        param3: 0.0,
        param4: f32::NAN,
        ..Default::default()
    })
}
