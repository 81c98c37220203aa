//! Shared by the link tests (included with `#[path]`): a fake vehicle that records what
//! the link asks of it, and a harness that drives a real `VehicleLink` over UDP on
//! 127.0.0.1 with a synthetic simulated clock, using the `mavlink` crate as the client.
#![allow(dead_code, deprecated)]

use std::net::{SocketAddr, UdpSocket};
use std::time::{Duration, Instant};

use mavlink::dialects::common::*;
use mavlink::{MavHeader, MavlinkReader};
use quadsitl::autopilot::api::VehicleApi;
use quadsitl::autopilot::command::{Command, CommandResult, GeoPoint, Setpoint};
use quadsitl::autopilot::mission::{ItemError, ItemErrorKind, MissionItem};
use quadsitl::autopilot::params::{ParamDef, ParamError, ParamKind, ParamStore};
use quadsitl::autopilot::status::{
    BatteryReport, Event, FlightMode, LandedState, MissionState, SystemState, VehicleStatus,
};
use quadsitl::link::{LinkConfig, LinkSpec, VehicleLink};
use quadsitl::{Quat, Vec3};

/// Parameters of the fake: one REAL32 and one INT32 like the real table.
pub static TEST_PARAMS: [ParamDef; 3] = [
    ParamDef {
        name: "MIS_TAKEOFF_ALT",
        kind: ParamKind::Float,
        default: 2.5,
        min: 0.0,
        max: 100.0,
        unit: "m",
        description: "takeoff altitude",
    },
    ParamDef {
        name: "RTL_RETURN_ALT",
        kind: ParamKind::Float,
        default: 30.0,
        min: 0.0,
        max: 500.0,
        unit: "m",
        description: "return altitude",
    },
    ParamDef {
        name: "SYS_FAILURE_EN",
        kind: ParamKind::Int,
        default: 0.0,
        min: 0.0,
        max: 1.0,
        unit: "",
        description: "failure injection",
    },
];

pub const HOME: GeoPoint = GeoPoint {
    lat_deg: 45.0,
    lon_deg: 15.0,
    alt_amsl_m: 100.0,
};

pub fn status() -> VehicleStatus {
    VehicleStatus {
        time_us: 0,
        utc_at_boot_us: None,
        armed: false,
        mode: FlightMode::Hold,
        landed: LandedState::OnGround,
        system: SystemState::Standby,
        armable: true,
        gps_fix: true,
        home: Some(HOME),
        position: HOME,
        pos_ned_m: Vec3::zeros(),
        vel_ned_m_s: Vec3::zeros(),
        att: Quat::identity(),
        rate_frd_rad_s: Vec3::zeros(),
        accel_frd_m_s2: Vec3::new(0.0, 0.0, -9.80665),
        airspeed_m_s: 0.0,
        motor_cmd: [0.0; 4],
        battery: BatteryReport {
            voltage_v: 16.8,
            current_a: 0.5,
            consumed_mah: 10.0,
            remaining: 0.9,
            cells: 4,
        },
        battery_level: quadsitl::autopilot::commander::BatteryLevel::Ok,
        mission_current: 0,
        mission_count: 0,
        mission_state: MissionState::NoMission,
        orbit: None,
        load: 0.1,
        geofence: Default::default(),
        health: quadsitl::autopilot::sensor_checks::SensorHealth {
            gps: true,
            ..Default::default()
        },
    }
}

/// A vehicle that records commands and setpoints and keeps a parameter table and mission.
pub struct FakeVehicle {
    pub status: VehicleStatus,
    pub commands: Vec<Command>,
    pub setpoints: Vec<Setpoint>,
    pub params: ParamStore,
    pub mission: Vec<MissionItem>,
    pub events: Vec<Event>,
    pub replace_calls: usize,
    /// Sim times [µs] of the GCS heartbeats the link reported.
    pub gcs_heartbeats: Vec<u64>,
}

impl Default for FakeVehicle {
    fn default() -> Self {
        Self {
            status: status(),
            commands: Vec::new(),
            setpoints: Vec::new(),
            params: ParamStore::new(TEST_PARAMS.iter().collect()),
            mission: Vec::new(),
            events: Vec::new(),
            replace_calls: 0,
            gcs_heartbeats: Vec::new(),
        }
    }
}

/// Commands a mission may hold (the MAVSDK set, see CLIENTS.md).
const ITEM_COMMANDS: &[u16] = &[
    16, 17, 19, 20, 21, 22, 93, 177, 178, 206, 1000, 1001, 2000, 2001, 2500, 2501,
];

impl VehicleApi for FakeVehicle {
    fn command(&mut self, cmd: Command) -> CommandResult {
        self.commands.push(cmd.clone());
        match cmd {
            Command::Arm { .. } => {
                self.status.armed = true;
                CommandResult::Accepted
            }
            Command::Disarm { force } if !force && self.status.landed == LandedState::InAir => {
                CommandResult::Denied("in air".into())
            }
            Command::Disarm { .. } => {
                self.status.armed = false;
                CommandResult::Accepted
            }
            Command::Takeoff { .. } if !self.status.armed => {
                CommandResult::Denied("takeoff: vehicle disarmed".into())
            }
            Command::MissionStart { .. } if self.mission.is_empty() => {
                CommandResult::Denied("no mission".into())
            }
            Command::SetMissionCurrent(seq) => {
                if usize::from(seq) < self.mission.len() {
                    self.status.mission_current = seq;
                    CommandResult::Accepted
                } else {
                    CommandResult::Denied(format!("no item {seq}"))
                }
            }
            Command::SetMode(m) => {
                self.status.mode = m;
                CommandResult::Accepted
            }
            _ => CommandResult::Accepted,
        }
    }
    fn setpoint(&mut self, sp: Setpoint, _now_us: u64) {
        self.setpoints.push(sp);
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
        self.replace_calls += 1;
        for (i, it) in items.iter().enumerate() {
            self.validate_item(it).map_err(|e| (i as u16, e))?;
            if it.command == 177 {
                let target = it.params[0].unwrap_or(-1.0);
                if target < 0.0 || target >= items.len() as f64 {
                    return Err((
                        i as u16,
                        ItemError {
                            kind: ItemErrorKind::InvalidSequence,
                            reason: "jump target outside mission".into(),
                        },
                    ));
                }
            }
        }
        self.status.mission_count = items.len() as u16;
        self.status.mission_state = MissionState::NotStarted;
        self.mission = items;
        Ok(())
    }
    fn clear_mission(&mut self) {
        self.mission.clear();
        self.status.mission_count = 0;
        self.status.mission_state = MissionState::NoMission;
    }
    fn validate_item(&self, item: &MissionItem) -> Result<(), ItemError> {
        if !ITEM_COMMANDS.contains(&item.command) {
            return Err(ItemError {
                kind: ItemErrorKind::UnsupportedCommand,
                reason: format!("command {}", item.command),
            });
        }
        if item.lat_deg.is_some_and(|v| !(-90.0..=90.0).contains(&v)) {
            return Err(ItemError {
                kind: ItemErrorKind::InvalidParam(5),
                reason: "latitude out of range".into(),
            });
        }
        if item.lon_deg.is_some_and(|v| !(-180.0..=180.0).contains(&v)) {
            return Err(ItemError {
                kind: ItemErrorKind::InvalidParam(6),
                reason: "longitude out of range".into(),
            });
        }
        Ok(())
    }
    fn status(&self) -> &VehicleStatus {
        &self.status
    }
    fn take_events(&mut self) -> Vec<Event> {
        std::mem::take(&mut self.events)
    }

    fn gcs_heartbeat(&mut self, now_us: u64) {
        self.gcs_heartbeats.push(now_us);
    }
}

/// One received frame.
#[derive(Clone, Debug)]
pub struct Rx {
    pub header: MavHeader,
    pub msg: MavMessage,
    /// First byte of the datagram (0xFD = MAVLink 2).
    pub stx: u8,
    /// Sim time of the poll after which it was read [µs].
    pub at_us: u64,
}

/// A ground station: a std UDP socket speaking MAVLink through the `mavlink` crate.
pub struct Gcs {
    pub sock: UdpSocket,
    pub sysid: u8,
    pub compid: u8,
    seq: u8,
    /// Where it sends (the link's udpin address, or whoever sent to it for udpout).
    pub target: Option<SocketAddr>,
    pub inbox: Vec<Rx>,
    /// Every datagram received, undecoded (for frames the typed decoder cannot read).
    pub raw: Vec<Vec<u8>>,
}

impl Gcs {
    pub fn new(sysid: u8, compid: u8, target: Option<SocketAddr>) -> Self {
        let sock = UdpSocket::bind("127.0.0.1:0").expect("bind");
        sock.set_nonblocking(true).expect("nonblocking");
        Self {
            sock,
            sysid,
            compid,
            seq: 0,
            target,
            inbox: Vec::new(),
            raw: Vec::new(),
        }
    }

    pub fn addr(&self) -> SocketAddr {
        self.sock.local_addr().expect("addr")
    }

    fn header(&mut self) -> MavHeader {
        self.seq = self.seq.wrapping_add(1);
        MavHeader {
            system_id: u32::from(self.sysid),
            component_id: self.compid,
            sequence: self.seq,
        }
    }

    pub fn send(&mut self, msg: &MavMessage) {
        let mut buf = Vec::new();
        let h = self.header();
        mavlink::write_v2_msg(&mut buf, h, msg).expect("encode");
        self.send_raw(&buf);
    }

    pub fn send_v1(&mut self, msg: &MavMessage) {
        let mut buf = Vec::new();
        let h = self.header();
        mavlink::write_v1_msg(&mut buf, h, msg).expect("encode");
        self.send_raw(&buf);
    }

    pub fn send_raw(&mut self, bytes: &[u8]) {
        let to = self.target.expect("gcs has no target yet");
        self.sock.send_to(bytes, to).expect("send");
    }

    /// Read every datagram already queued (loopback delivers within `send_to`).
    pub fn drain(&mut self, at_us: u64) {
        let mut buf = [0u8; 2048];
        while let Ok((n, from)) = self.sock.recv_from(&mut buf) {
            if self.target.is_none() {
                self.target = Some(from);
            }
            self.raw.push(buf[..n].to_vec());
            let mut r = MavlinkReader::new(&buf[..n]);
            while let Ok((header, msg)) = r.read_any_message::<MavMessage>() {
                self.inbox.push(Rx {
                    header,
                    msg,
                    stx: buf[0],
                    at_us,
                });
            }
        }
    }

    /// Take the inbox.
    pub fn take(&mut self) -> Vec<Rx> {
        self.raw.clear();
        std::mem::take(&mut self.inbox)
    }
}

/// A vehicle link with a fake vehicle and a synthetic clock.
pub struct Harness {
    pub rt: tokio::runtime::Runtime,
    pub link: VehicleLink,
    pub veh: FakeVehicle,
    pub now_us: u64,
    pub gcs: Vec<Gcs>,
}

/// Control tick used by the tests [µs].
pub const TICK_US: u64 = 4_000;

impl Harness {
    pub fn new(sysid: u8, links: Vec<LinkSpec>) -> Self {
        let rt = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .enable_all()
            .build()
            .expect("runtime");
        let link = VehicleLink::open(&LinkConfig { sysid, links }, rt.handle()).expect("open link");
        Self {
            rt,
            link,
            veh: FakeVehicle::default(),
            now_us: 0,
            gcs: Vec::new(),
        }
    }

    /// A vehicle listening on an ephemeral udpin port, with one GCS (sysid 255, comp 190)
    /// that has said HEARTBEAT so it receives telemetry.
    pub fn udpin(sysid: u8) -> Self {
        let mut h = Self::new(sysid, vec![LinkSpec::UdpIn("127.0.0.1:0".parse().unwrap())]);
        h.add_gcs(255, 190);
        h
    }

    /// Add a GCS on link 0 that sends one HEARTBEAT; returns its index.
    pub fn add_gcs(&mut self, sysid: u8, compid: u8) -> usize {
        let addr = self.link.local_addrs()[0];
        let mut g = Gcs::new(sysid, compid, Some(addr));
        g.send(&gcs_heartbeat());
        self.gcs.push(g);
        self.deliver(1);
        self.gcs.len() - 1
    }

    /// Poll at the current sim time until `n` more frames have been handled (the tokio
    /// receive task hands them over asynchronously). Panics after 5 s of wall time.
    pub fn deliver(&mut self, n: u64) {
        let target = self.link.stats().msgs_in + n;
        let deadline = Instant::now() + Duration::from_secs(5);
        loop {
            self.link.poll(self.now_us, &mut self.veh);
            if self.link.stats().msgs_in >= target {
                break;
            }
            assert!(Instant::now() < deadline, "link did not receive {n} frames");
            std::thread::sleep(Duration::from_micros(200));
        }
        self.drain_all();
    }

    /// Like [`Harness::deliver`] but waits for `n` more bad frames.
    pub fn deliver_bad(&mut self, n: u64) {
        let target = self.link.stats().bad_frames + n;
        let deadline = Instant::now() + Duration::from_secs(5);
        while self.link.stats().bad_frames < target {
            self.link.poll(self.now_us, &mut self.veh);
            assert!(Instant::now() < deadline, "link did not see {n} bad frames");
            std::thread::sleep(Duration::from_micros(200));
        }
        self.drain_all();
    }

    pub fn drain_all(&mut self) {
        let now = self.now_us;
        for g in &mut self.gcs {
            g.drain(now);
        }
    }

    /// Advance sim time by `dt_us` in control ticks, draining the clients as we go.
    pub fn run_for(&mut self, dt_us: u64) {
        let end = self.now_us + dt_us;
        let mut k = 0u32;
        while self.now_us < end {
            self.now_us += TICK_US;
            self.link.poll(self.now_us, &mut self.veh);
            k += 1;
            if k.is_multiple_of(10) {
                self.drain_all();
            }
        }
        self.drain_all();
    }

    /// Send `msg` from GCS `g`, have the link handle it, return what came back.
    pub fn exchange(&mut self, g: usize, msg: &MavMessage) -> Vec<Rx> {
        self.gcs[g].take();
        self.gcs[g].send(msg);
        self.deliver(1);
        self.gcs[g].take()
    }
}

pub fn gcs_heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: MavType::MAV_TYPE_GCS,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        base_mode: MavModeFlag::empty(),
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    })
}

/// COMMAND_LONG to system `target` component 1.
pub fn cmd_long(target: u8, command: MavCmd, p: [f32; 7], confirmation: u8) -> MavMessage {
    MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        param1: p[0],
        param2: p[1],
        param3: p[2],
        param4: p[3],
        param5: p[4],
        param6: p[5],
        param7: p[6],
        command,
        target_system: target,
        target_component: 1,
        confirmation,
    })
}

/// The COMMAND_ACKs in `rx`.
pub fn acks(rx: &[Rx]) -> Vec<(MavHeader, COMMAND_ACK_DATA)> {
    rx.iter()
        .filter_map(|r| match &r.msg {
            MavMessage::COMMAND_ACK(a) => Some((r.header, a.clone())),
            _ => None,
        })
        .collect()
}

/// The STATUSTEXTs as a ground station shows them: a chunked one (MAVLink 2 `id` ≠ 0) is
/// reassembled from its chunks, which must come in `chunk_seq` order, every chunk but
/// the last exactly 50 bytes and the last shorter (the protocol's end marker).
pub fn texts(rx: &[Rx]) -> Vec<String> {
    let mut out = Vec::new();
    let mut pending: Vec<(u16, u8, Vec<u8>)> = Vec::new();
    for r in rx {
        let MavMessage::STATUSTEXT(t) = &r.msg else {
            continue;
        };
        let data = &t.text[..];
        let n = data.iter().position(|b| *b == 0).unwrap_or(data.len());
        if t.id == 0 {
            out.push(String::from_utf8(data[..n].to_vec()).expect("UTF-8 text"));
            continue;
        }
        let k = match pending.iter().position(|p| p.0 == t.id) {
            Some(k) => k,
            None => {
                assert_eq!(t.chunk_seq, 0, "chunked text {} starts at chunk 0", t.id);
                pending.push((t.id, 0, Vec::new()));
                pending.len() - 1
            }
        };
        assert_eq!(
            t.chunk_seq, pending[k].1,
            "chunks of text {} in order",
            t.id
        );
        pending[k].1 += 1;
        pending[k].2.extend_from_slice(&data[..n]);
        if n < data.len() {
            let (_, _, bytes) = pending.remove(k);
            out.push(String::from_utf8(bytes).expect("UTF-8 text"));
        }
    }
    assert!(
        pending.is_empty(),
        "unterminated chunked STATUSTEXT: {pending:?}"
    );
    out
}

/// The MISSION_ACK results in `rx`.
pub fn mission_acks(rx: &[Rx]) -> Vec<MavMissionResult> {
    rx.iter()
        .filter_map(|r| match &r.msg {
            MavMessage::MISSION_ACK(m) => Some(m.mavtype),
            _ => None,
        })
        .collect()
}

pub fn count(rx: &[Rx], msgid: u32) -> usize {
    use mavlink::Message;
    rx.iter().filter(|r| r.msg.message_id() == msgid).count()
}

pub const NAN: f32 = f32::NAN;

/// The real vehicle of `cfg` behind a real link sending (udpout) to a new ground station
/// (sysid 255, compid 190); the runtime runs the link's I/O and must outlive it.
pub fn real_vehicle(
    cfg: &quadsitl::sim::config::SimConfig,
) -> (
    tokio::runtime::Runtime,
    quadsitl::sim::vehicle::SimVehicle,
    Gcs,
) {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()
        .unwrap();
    let gcs = Gcs::new(255, 190, None);
    let mut v = quadsitl::sim::runner::build_vehicles(cfg).remove(0);
    let lc = LinkConfig {
        sysid: 1,
        links: vec![LinkSpec::UdpOut(gcs.addr())],
    };
    v.link = Some(VehicleLink::open(&lc, rt.handle()).unwrap());
    (rt, v, gcs)
}

/// [`real_vehicle`] with the simulated clock and the received frames, stepped by the
/// test; each test file adds its own methods.
pub struct SimBench {
    /// Carries the link's receive task.
    pub _rt: tokio::runtime::Runtime,
    pub v: quadsitl::sim::vehicle::SimVehicle,
    pub gcs: Gcs,
    pub now_us: u64,
    pub rx: Vec<Rx>,
}

impl SimBench {
    pub fn open(cfg: &quadsitl::sim::config::SimConfig) -> Self {
        let (rt, v, gcs) = real_vehicle(cfg);
        Self {
            _rt: rt,
            v,
            gcs,
            now_us: 0,
            rx: Vec::new(),
        }
    }
}
