//! MAVLink over UDP: the only module where MAVLink types exist.
//!
//! One [`VehicleLink`] per vehicle owns that vehicle's sockets (one per `--link`), the
//! protocol state machines (commands, mission, parameters) and the telemetry scheduler.
//! The simulation thread calls [`VehicleLink::poll`] every control tick with the
//! simulated time; everything — answers, retries, timeouts, stream rates — happens on
//! that clock, inside that call, through the [`VehicleApi`] trait only.
//!
//! ```text
//!  tokio recv task per socket ──datagrams──▶ mpsc queue ──poll()──▶ frame::for_each_frame
//!      ──▶ dispatch: commands / mission / param / setpoint ──▶ VehicleApi
//!  poll(): VehicleApi::status()/take_events() ──▶ telemetry encoders ──▶ send_to (non-blocking)
//! ```
//!
//! Files: `frame` (byte framing), `transport` (sockets, peers), `modes` (PX4 custom
//! modes), `commands`, `mission`, `param`, `setpoint` (inbound translation), `streams`
//! (scheduler), `telemetry` (outbound encoders), `flat_earth` (temporary geodesy).

// MAVLink marks legacy messages (MISSION_ITEM, SET_MODE, REQUEST_DATA_STREAM, ...) as
// deprecated; serving them is the point, for the old clients that still send them.
#![allow(deprecated)]

mod commands;
mod flat_earth;
mod frame;
mod mission;
mod modes;
mod param;
mod setpoint;
mod streams;
mod telemetry;
mod transport;

use std::net::{SocketAddr, ToSocketAddrs};
use std::time::Instant;

use mavlink::dialects::common::*;
use mavlink::Message;

use crate::autopilot::api::VehicleApi;
use crate::autopilot::command::{Command, ManualInput};
use crate::autopilot::status::Event;

use commands::{AckCache, Action, CmdIn};
use frame::{Decoded, RawFrame};
use mission::{MissionProtocol, WireItem};
use param::ParamProtocol;
use streams::{StreamTable, STREAMS};
use transport::{Client, Transport};

/// One `--link`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LinkSpec {
    /// Send to a fixed peer from an ephemeral local port; accept its replies.
    UdpOut(SocketAddr),
    /// Listen on an address; answer every peer that has spoken.
    UdpIn(SocketAddr),
}

/// Parse a link URL: `udpout:HOST:PORT`, `udpin:ADDR:PORT`, also `udpout://HOST:PORT`,
/// `udpin://ADDR:PORT` and `udp://ADDR:PORT` (= udpin, MAVSDK's convention).
pub fn parse_link(url: &str) -> Result<LinkSpec, String> {
    let (kind, rest) = if let Some(r) = url
        .strip_prefix("udpout://")
        .or_else(|| url.strip_prefix("udpout:"))
    {
        ("out", r)
    } else if let Some(r) = url
        .strip_prefix("udpin://")
        .or_else(|| url.strip_prefix("udpin:"))
        .or_else(|| url.strip_prefix("udp://"))
    {
        ("in", r)
    } else {
        return Err(format!(
            "link {url:?}: expected udpout:HOST:PORT or udpin:ADDR:PORT"
        ));
    };
    let addr = rest
        .to_socket_addrs()
        .map_err(|e| format!("link {url:?}: {e}"))?
        .min_by_key(|a| !a.is_ipv4()) // prefer IPv4
        .ok_or_else(|| format!("link {url:?}: address does not resolve"))?;
    if kind == "out" && addr.port() == 0 {
        return Err(format!("link {url:?}: udpout needs a destination port"));
    }
    Ok(if kind == "out" {
        LinkSpec::UdpOut(addr)
    } else {
        LinkSpec::UdpIn(addr)
    })
}

/// Links of one vehicle.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LinkConfig {
    /// MAVLink system id of the vehicle (component is always 1).
    pub sysid: u8,
    pub links: Vec<LinkSpec>,
}

/// Counters of one vehicle's link.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LinkStats {
    /// Valid inbound frames (any target).
    pub msgs_in: u64,
    /// Datagrams sent (one per message per peer).
    pub msgs_out: u64,
    /// Sends dropped because a socket buffer was full or the peer unreachable.
    pub send_dropped: u64,
    /// Runs of bytes that did not form a valid frame (bad CRC, truncated, junk).
    pub bad_frames: u64,
    /// Valid frames whose payload the common dialect does not parse.
    pub unparsed: u64,
    /// Frames addressed to another system or component (ignored).
    pub other_target: u64,
    /// Offboard setpoints dropped because nothing usable was left.
    pub setpoints_dropped: u64,
    /// Peers currently receiving telemetry.
    pub peers: usize,
}

/// The MAVLink side of one vehicle.
pub struct VehicleLink {
    net: Transport,
    streams: Vec<StreamTable>,
    acks: AckCache,
    mission: MissionProtocol,
    params: ParamProtocol,
    rc: ManualInput,
    stats: LinkStats,
    /// (seq, total, state) of the last MISSION_CURRENT sent on change.
    last_mission_current: Option<(u16, u16, u8)>,
    last_expire_us: u64,
    warned_setpoint: bool,
}

fn is_for_us(sysid: u8, msg: &MavMessage) -> bool {
    msg.target_system_id().is_none_or(|t| t == 0 || t == sysid)
        && msg.target_component_id().is_none_or(|c| c == 0 || c == 1)
}

impl VehicleLink {
    /// Open every link (binding its socket) and start the receive tasks on `rt`.
    pub fn open(cfg: &LinkConfig, rt: &tokio::runtime::Handle) -> std::io::Result<VehicleLink> {
        let net = Transport::open(cfg.sysid, &cfg.links, rt)?;
        let streams = vec![StreamTable::default(); cfg.links.len()];
        Ok(VehicleLink {
            net,
            streams,
            acks: AckCache::default(),
            mission: MissionProtocol::default(),
            params: ParamProtocol::default(),
            rc: ManualInput {
                pitch: 0.0,
                roll: 0.0,
                yaw: 0.0,
                throttle: 0.0,
            },
            stats: LinkStats::default(),
            last_mission_current: None,
            last_expire_us: 0,
            warned_setpoint: false,
        })
    }

    /// The bound local address of each link, in `LinkConfig::links` order (an `udpin`
    /// on port 0 learns its port here).
    pub fn local_addrs(&self) -> Vec<SocketAddr> {
        (0..self.net.channels.len())
            .filter_map(|i| self.net.local_addr(i))
            .collect()
    }

    /// Counters.
    pub fn stats(&self) -> LinkStats {
        LinkStats {
            msgs_out: self.net.stats.sent,
            send_dropped: self.net.stats.send_dropped,
            peers: self.net.peer_count(),
            ..self.stats
        }
    }

    /// One control tick at simulated time `now_us` [µs]: handle every queued inbound
    /// message (answers go out in this call), run protocol timeouts, then send the
    /// events and the telemetry due now.
    pub fn poll(&mut self, now_us: u64, vehicle: &mut impl VehicleApi) {
        while let Some(d) = self.net.try_recv() {
            for_each(&d.bytes, |dec| {
                self.on_frame(dec, d.chan, d.from, d.at, now_us, vehicle)
            });
        }
        self.mission.tick(now_us, &mut self.net);
        self.params.tick(&mut self.net, vehicle.params());
        for e in vehicle.take_events() {
            self.on_event(e, vehicle, now_us);
        }
        self.mission_current_on_change(vehicle);
        if now_us >= self.last_expire_us + 1_000_000 {
            self.last_expire_us = now_us;
            self.net.expire_peers(Instant::now());
        }
        self.send_streams(now_us, vehicle);
    }

    fn send_streams(&mut self, now_us: u64, vehicle: &impl VehicleApi) {
        let s = vehicle.status();
        let errors = self.stats.bad_frames.min(u64::from(u16::MAX)) as u16;
        for chan in 0..self.streams.len() {
            if !self.net.channels[chan].has_peers() {
                continue;
            }
            for (i, (kind, _, _)) in STREAMS.iter().enumerate() {
                if self.streams[chan].take_due(i, now_us) {
                    if let Some(msg) = telemetry::encode_stream(*kind, s, now_us, errors) {
                        self.net.send_chan(chan, &msg);
                    }
                }
            }
        }
    }

    fn mission_current_on_change(&mut self, vehicle: &impl VehicleApi) {
        let msg = telemetry::mission_current(vehicle.status());
        if let MavMessage::MISSION_CURRENT(m) = &msg {
            let key = (m.seq, m.total, m.mission_state as u8);
            if self.last_mission_current != Some(key) {
                self.last_mission_current = Some(key);
                self.net.broadcast(&msg);
            }
        }
    }

    fn on_event(&mut self, e: Event, vehicle: &impl VehicleApi, now_us: u64) {
        match e {
            Event::Text { severity, text } => {
                self.net.broadcast(&telemetry::statustext(severity, &text))
            }
            Event::MissionItemReached { seq } => self.net.broadcast(
                &MavMessage::MISSION_ITEM_REACHED(MISSION_ITEM_REACHED_DATA { seq }),
            ),
            Event::MissionCurrentChanged { seq } => {
                let mut msg = telemetry::mission_current(vehicle.status());
                if let MavMessage::MISSION_CURRENT(m) = &mut msg {
                    m.seq = seq;
                }
                self.net.broadcast(&msg);
            }
            Event::MissionStateChanged(_) | Event::MissionReplaced { .. } => {
                self.net
                    .broadcast(&telemetry::mission_current(vehicle.status()));
            }
            Event::LandedChanged(_) => self
                .net
                .broadcast(&telemetry::extended_sys_state(vehicle.status())),
            Event::HomeChanged(_) => {
                if let Some(m) = telemetry::home_position(vehicle.status(), now_us) {
                    self.net.broadcast(&m);
                }
            }
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn on_frame(
        &mut self,
        dec: Decoded<'_>,
        chan: usize,
        addr: SocketAddr,
        at: Instant,
        now_us: u64,
        v: &mut impl VehicleApi,
    ) {
        let (raw, msg) = match dec {
            Decoded::Bad => {
                self.stats.bad_frames += 1;
                return;
            }
            Decoded::Unparsed(raw) => {
                self.stats.msgs_in += 1;
                self.stats.unparsed += 1;
                self.net.heard(chan, addr, at);
                self.on_unparsed(&raw, chan, addr);
                return;
            }
            Decoded::Msg(raw, msg) => (raw, msg),
        };
        self.stats.msgs_in += 1;
        self.net.heard(chan, addr, at);
        if !is_for_us(self.net.sysid, &msg) {
            self.stats.other_target += 1;
            return;
        }
        let from = Client {
            chan,
            addr,
            sysid: raw.sysid,
            compid: raw.compid,
        };
        self.dispatch(from, msg, now_us, v);
    }

    /// A frame the dialect could not parse: answer commands UNSUPPORTED and end an upload
    /// whose item we cannot read; ignore the rest.
    fn on_unparsed(&mut self, raw: &RawFrame<'_>, chan: usize, addr: SocketAddr) {
        let from = Client {
            chan,
            addr,
            sysid: raw.sysid,
            compid: raw.compid,
        };
        let p = raw.payload;
        let byte = |i: usize| p.get(i).copied().unwrap_or(0);
        let (cmd_at, target_at) = match raw.msgid {
            76 => (28, 30), // COMMAND_LONG
            75 => (28, 30), // COMMAND_INT
            73 | 39 => {
                // MISSION_ITEM_INT / MISSION_ITEM: target at 32/33.
                let (ts, tc) = (byte(32), byte(33));
                if (ts == 0 || ts == self.net.sysid) && (tc == 0 || tc == 1) {
                    mission::on_unparsed_item(&mut self.mission, from, p, &mut self.net);
                }
                return;
            }
            _ => return,
        };
        let (ts, tc) = (byte(target_at), byte(target_at + 1));
        if !((ts == 0 || ts == self.net.sysid) && (tc == 0 || tc == 1)) {
            self.stats.other_target += 1;
            return;
        }
        let id = u16::from_le_bytes([byte(cmd_at), byte(cmd_at + 1)]);
        let seq = self.net.seq(chan);
        let raw_ack = frame::encode_ack_raw(
            self.net.sysid,
            seq,
            id,
            MavResult::MAV_RESULT_UNSUPPORTED,
            from.sysid,
            from.compid,
        );
        self.net.send_raw_to(&from, raw_ack.raw_bytes());
    }

    fn dispatch(&mut self, from: Client, msg: MavMessage, now_us: u64, v: &mut impl VehicleApi) {
        match msg {
            MavMessage::COMMAND_LONG(m) => {
                let c = CmdIn {
                    id: m.command as u16,
                    p: [
                        m.param1, m.param2, m.param3, m.param4, m.param5, m.param6, m.param7,
                    ],
                    int: None,
                    confirmation: m.confirmation,
                };
                self.on_command(from, m.command, &c, now_us, v);
            }
            MavMessage::COMMAND_INT(m) => {
                let c = CmdIn {
                    id: m.command as u16,
                    p: [
                        m.param1,
                        m.param2,
                        m.param3,
                        m.param4,
                        f32::NAN,
                        f32::NAN,
                        m.z,
                    ],
                    int: Some((m.x, m.y, m.frame as u8)),
                    confirmation: 0,
                };
                self.on_command(from, m.command, &c, now_us, v);
            }
            MavMessage::SET_MODE(m) => {
                let (main, sub) = modes::split_custom_mode(m.custom_mode);
                let text = match modes::from_px4(main, sub) {
                    Some(mode) => commands::map_result(&v.command(Command::SetMode(mode)))
                        .1
                        .map(str::to_owned),
                    None => Some(format!("mode {main}/{sub} not supported")),
                };
                if let Some(t) = text {
                    self.net.send_to(&from, &telemetry::statustext(4, &t));
                }
            }
            MavMessage::MISSION_COUNT(m) => {
                self.mission.on_count(from, &m, now_us, &mut self.net, v)
            }
            MavMessage::MISSION_ITEM_INT(m) => {
                self.mission
                    .on_item(from, &WireItem::from_int(&m), now_us, &mut self.net, v)
            }
            MavMessage::MISSION_ITEM(m) => {
                self.mission
                    .on_item(from, &WireItem::from_float(&m), now_us, &mut self.net, v)
            }
            MavMessage::MISSION_REQUEST_LIST(m) => {
                self.mission
                    .on_request_list(from, m.mission_type, &mut self.net, v)
            }
            MavMessage::MISSION_REQUEST_INT(m) => {
                self.mission
                    .on_request(from, m.seq, true, m.mission_type, &mut self.net, v)
            }
            MavMessage::MISSION_REQUEST(m) => {
                self.mission
                    .on_request(from, m.seq, false, m.mission_type, &mut self.net, v)
            }
            MavMessage::MISSION_CLEAR_ALL(m) => {
                self.mission
                    .on_clear(from, m.mission_type, &mut self.net, v)
            }
            MavMessage::MISSION_SET_CURRENT(m) => {
                let r = v.command(Command::SetMissionCurrent(m.seq));
                let (_, text) = commands::map_result(&r);
                if let Some(t) = text {
                    self.net.send_to(&from, &telemetry::statustext(4, t));
                }
                let mut msg = telemetry::mission_current(v.status());
                if let (MavMessage::MISSION_CURRENT(mc), true) = (&mut msg, text.is_none()) {
                    mc.seq = m.seq;
                }
                self.net.send_to(&from, &msg);
            }
            MavMessage::PARAM_REQUEST_LIST(_) => self.params.on_request_list(from),
            MavMessage::PARAM_REQUEST_READ(m) => {
                self.params.on_request_read(from, &m, &mut self.net, v)
            }
            MavMessage::PARAM_SET(m) => self.params.on_set(from, &m, &mut self.net, v),
            MavMessage::TIMESYNC(m) if m.tc1 == 0 => {
                let reply = TIMESYNC_DATA {
                    tc1: (now_us as i64).saturating_mul(1000),
                    ts1: m.ts1,
                    target_system: from.sysid,
                    target_component: from.compid,
                };
                self.net.send_to(&from, &MavMessage::TIMESYNC(reply));
            }
            MavMessage::FILE_TRANSFER_PROTOCOL(m) => self.net.send_to(&from, &ftp_nak(&from, &m)),
            MavMessage::MANUAL_CONTROL(m) => v.setpoint(setpoint::manual(&m), now_us),
            MavMessage::RC_CHANNELS_OVERRIDE(m) => {
                v.setpoint(setpoint::rc_override(&m, &mut self.rc), now_us)
            }
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(m) => {
                let sp = setpoint::local_ned(&m, v.status());
                self.offer_setpoint(from, sp, now_us, v);
            }
            MavMessage::SET_POSITION_TARGET_GLOBAL_INT(m) => {
                let sp = setpoint::global_int(&m, v.status());
                self.offer_setpoint(from, sp, now_us, v);
            }
            MavMessage::SET_ATTITUDE_TARGET(m) => {
                let sp = setpoint::attitude(&m);
                self.offer_setpoint(from, sp, now_us, v);
            }
            MavMessage::REQUEST_DATA_STREAM(m) => {
                self.on_request_data_stream(from.chan, &m, now_us)
            }
            _ => {}
        }
    }

    fn offer_setpoint(
        &mut self,
        from: Client,
        sp: Option<crate::autopilot::command::Setpoint>,
        now_us: u64,
        v: &mut impl VehicleApi,
    ) {
        match sp {
            Some(sp) => v.setpoint(sp, now_us),
            None => {
                self.stats.setpoints_dropped += 1;
                if !self.warned_setpoint {
                    self.warned_setpoint = true;
                    self.net.send_to(
                        &from,
                        &telemetry::statustext(4, "setpoint dropped: no usable field"),
                    );
                }
            }
        }
    }

    fn on_request_data_stream(&mut self, chan: usize, m: &REQUEST_DATA_STREAM_DATA, now_us: u64) {
        use streams::Stream::*;
        let group: &[streams::Stream] = match m.req_stream_id {
            MavDataStream::MAV_DATA_STREAM_ALL => &[
                SysStatus,
                Attitude,
                AttitudeQuaternion,
                GlobalPositionInt,
                LocalPositionNed,
                GpsRawInt,
                VfrHud,
                BatteryStatus,
                ExtendedSysState,
                HomePosition,
                Altitude,
                HighresImu,
                ServoOutputRaw,
                SystemTime,
                MissionCurrent,
            ],
            MavDataStream::MAV_DATA_STREAM_RAW_SENSORS => &[HighresImu, GpsRawInt],
            MavDataStream::MAV_DATA_STREAM_EXTENDED_STATUS => {
                &[SysStatus, BatteryStatus, ExtendedSysState, MissionCurrent]
            }
            MavDataStream::MAV_DATA_STREAM_RC_CHANNELS
            | MavDataStream::MAV_DATA_STREAM_RAW_CONTROLLER => &[ServoOutputRaw],
            MavDataStream::MAV_DATA_STREAM_POSITION => &[GlobalPositionInt, LocalPositionNed],
            MavDataStream::MAV_DATA_STREAM_EXTRA1 => &[Attitude, AttitudeQuaternion],
            MavDataStream::MAV_DATA_STREAM_EXTRA2 => &[VfrHud],
            MavDataStream::MAV_DATA_STREAM_EXTRA3 => &[Altitude, SystemTime, HomePosition],
        };
        let Some(table) = self.streams.get_mut(chan) else {
            return;
        };
        for st in group {
            if let Some(i) = STREAMS.iter().position(|s| s.0 == *st) {
                if m.start_stop == 0 {
                    table.set_rate_hz(i, 0.0, now_us);
                } else if m.req_message_rate == 0 {
                    table.set_interval(i, 0.0, now_us);
                } else {
                    table.set_rate_hz(i, f64::from(m.req_message_rate), now_us);
                }
            }
        }
    }

    fn on_command(
        &mut self,
        from: Client,
        cmd: MavCmd,
        c: &CmdIn,
        now_us: u64,
        v: &mut impl VehicleApi,
    ) {
        if let Some(result) = self.acks.retransmission(from.sysid, from.compid, c) {
            self.ack(&from, cmd, result);
            return;
        }
        let (result, text, then): (MavResult, Option<String>, Option<MavMessage>) =
            match commands::translate(c, v.status()) {
                Err((r, t)) => (r, t, None),
                Ok(Action::Vehicle(command)) => {
                    let r = v.command(command);
                    let (res, t) = commands::map_result(&r);
                    (res, t.map(str::to_owned), None)
                }
                Ok(Action::SetInterval(msgid, iv)) => {
                    match (streams::stream_of(msgid), self.streams.get_mut(from.chan)) {
                        (Some(i), Some(t)) => {
                            if t.set_interval(i, iv, now_us) {
                                (MavResult::MAV_RESULT_ACCEPTED, None, None)
                            } else {
                                (
                                    MavResult::MAV_RESULT_DENIED,
                                    Some("bad interval".into()),
                                    None,
                                )
                            }
                        }
                        _ => (MavResult::MAV_RESULT_UNSUPPORTED, None, None),
                    }
                }
                Ok(Action::AutopilotVersion) => (
                    MavResult::MAV_RESULT_ACCEPTED,
                    None,
                    Some(telemetry::autopilot_version(self.net.sysid)),
                ),
                Ok(Action::HomePosition) => match telemetry::home_position(v.status(), now_us) {
                    Some(m) => (MavResult::MAV_RESULT_ACCEPTED, None, Some(m)),
                    // MAVProxy asks until it has one: refuse quietly.
                    None => (MavResult::MAV_RESULT_TEMPORARILY_REJECTED, None, None),
                },
                Ok(Action::RequestMessage(msgid)) => self.requested_message(msgid, now_us, v),
                Ok(Action::GetInterval(msgid)) => {
                    // MESSAGE_INTERVAL: −1 = not sent, 0 = not available (not a stream).
                    let interval_us = match streams::stream_of(msgid) {
                        Some(i) => self
                            .streams
                            .get(from.chan)
                            .and_then(|t| t.interval_us(i))
                            .map_or(-1, |iv| iv.min(i32::MAX as u64) as i32),
                        None => 0,
                    };
                    let msg = MavMessage::MESSAGE_INTERVAL(MESSAGE_INTERVAL_DATA {
                        interval_us,
                        message_id: msgid as u16,
                    });
                    (MavResult::MAV_RESULT_ACCEPTED, None, Some(msg))
                }
                Ok(Action::InjectFailure) => {
                    let enabled = v
                        .params()
                        .index_of("SYS_FAILURE_EN")
                        .and_then(|i| v.params().at(i))
                        .is_some_and(|(_, x)| x != 0.0);
                    if enabled {
                        (
                            MavResult::MAV_RESULT_UNSUPPORTED,
                            Some("failure injection not implemented".into()),
                            None,
                        )
                    } else {
                        (
                            MavResult::MAV_RESULT_DENIED,
                            Some("failure injection disabled (SYS_FAILURE_EN = 0)".into()),
                            None,
                        )
                    }
                }
            };
        self.acks.store(from.sysid, from.compid, c, result);
        self.ack(&from, cmd, result);
        if let Some(t) = text {
            self.net.send_to(&from, &telemetry::statustext(4, &t));
        }
        if let Some(m) = then {
            self.net.send_to(&from, &m);
        }
    }

    fn requested_message(
        &self,
        msgid: u32,
        now_us: u64,
        v: &impl VehicleApi,
    ) -> (MavResult, Option<String>, Option<MavMessage>) {
        if msgid == 148 {
            return (
                MavResult::MAV_RESULT_ACCEPTED,
                None,
                Some(telemetry::autopilot_version(self.net.sysid)),
            );
        }
        let Some(i) = streams::stream_of(msgid) else {
            return (MavResult::MAV_RESULT_UNSUPPORTED, None, None);
        };
        let errors = self.stats.bad_frames.min(u64::from(u16::MAX)) as u16;
        match telemetry::encode_stream(STREAMS[i].0, v.status(), now_us, errors) {
            Some(m) => (MavResult::MAV_RESULT_ACCEPTED, None, Some(m)),
            None => (MavResult::MAV_RESULT_TEMPORARILY_REJECTED, None, None),
        }
    }

    fn ack(&mut self, to: &Client, command: MavCmd, result: MavResult) {
        let ack = COMMAND_ACK_DATA {
            command,
            result,
            progress: 0,
            result_param2: 0,
            target_system: to.sysid,
            target_component: to.compid,
        };
        self.net.send_to(to, &MavMessage::COMMAND_ACK(ack));
    }
}

/// Split a datagram and feed each frame to `f` (a named helper so `poll` reads simply).
fn for_each(bytes: &[u8], f: impl FnMut(Decoded<'_>)) {
    frame::for_each_frame(bytes, f)
}

/// MAVLink FTP: NAK every request (opcode 129) so clients fall back to the parameter
/// protocol at once. Error FileNotFound (10) for opens, UnknownCommand (7) otherwise.
fn ftp_nak(to: &Client, m: &FILE_TRANSFER_PROTOCOL_DATA) -> MavMessage {
    let req = &m.payload;
    let seq = u16::from_le_bytes([req[0], req[1]]).wrapping_add(1);
    let opcode = req[3];
    let mut p = [0u8; 251];
    p[0..2].copy_from_slice(&seq.to_le_bytes());
    p[2] = req[2]; // session
    p[3] = 129; // NAK
    p[4] = 1; // size
    p[5] = opcode; // req_opcode
    p[12] = if matches!(opcode, 4 | 6 | 11) { 10 } else { 7 };
    MavMessage::FILE_TRANSFER_PROTOCOL(FILE_TRANSFER_PROTOCOL_DATA {
        target_network: 0,
        target_system: to.sysid,
        target_component: to.compid,
        payload: p,
    })
}

/// A status snapshot at a fixed home, for unit tests of the translators.
#[cfg(test)]
pub(crate) fn test_status() -> crate::autopilot::status::VehicleStatus {
    use crate::autopilot::command::GeoPoint;
    use crate::autopilot::status::*;
    use crate::{Quat, Vec3};
    let home = GeoPoint {
        lat_deg: 45.0,
        lon_deg: 15.0,
        alt_amsl_m: 100.0,
    };
    VehicleStatus {
        time_us: 0,
        armed: false,
        mode: FlightMode::Hold,
        landed: LandedState::OnGround,
        system: SystemState::Standby,
        armable: true,
        gps_fix: true,
        home: Some(home),
        position: home,
        pos_ned_m: Vec3::zeros(),
        vel_ned_m_s: Vec3::zeros(),
        att: Quat::identity(),
        rate_frd_rad_s: Vec3::zeros(),
        accel_frd_m_s2: Vec3::new(0.0, 0.0, -crate::GRAVITY_M_S2),
        airspeed_m_s: 0.0,
        motor_cmd: [0.0; 4],
        battery: BatteryReport {
            voltage_v: 16.8,
            current_a: 0.5,
            consumed_mah: 0.0,
            remaining: 1.0,
            cells: 4,
        },
        mission_current: 0,
        mission_count: 0,
        mission_state: MissionState::NoMission,
        load: 0.1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vehicle_link_can_move_to_the_sim_thread() {
        fn assert_send<T: Send>() {}
        assert_send::<VehicleLink>();
    }

    #[test]
    fn parse_link_forms() {
        assert_eq!(
            parse_link("udpout:127.0.0.1:14550"),
            Ok(LinkSpec::UdpOut("127.0.0.1:14550".parse().unwrap()))
        );
        assert_eq!(
            parse_link("udpin:0.0.0.0:14540"),
            Ok(LinkSpec::UdpIn("0.0.0.0:14540".parse().unwrap()))
        );
        assert_eq!(
            parse_link("udp://0.0.0.0:14540"),
            Ok(LinkSpec::UdpIn("0.0.0.0:14540".parse().unwrap()))
        );
        assert_eq!(
            parse_link("udpout://localhost:14550"),
            Ok(LinkSpec::UdpOut("127.0.0.1:14550".parse().unwrap()))
        );
        assert!(parse_link("tcp:1.2.3.4:5").is_err());
        assert!(parse_link("udpout:127.0.0.1").is_err());
        assert!(parse_link("udpout:127.0.0.1:0").is_err());
    }
}
