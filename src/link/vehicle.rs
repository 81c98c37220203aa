//! [`VehicleLink`]: the state of one vehicle's MAVLink side and its per-tick `poll`:
//! inbound frames first (see `dispatch`), then protocol timeouts, events and telemetry.

use std::net::SocketAddr;
use std::time::Instant;

use mavlink::dialects::common::*;

use crate::autopilot::api::VehicleApi;
use crate::autopilot::command::ManualInput;
use crate::autopilot::status::Event;

use super::commands::AckCache;
use super::frame::{self, Decoded};
use super::log_transfer::LogTransfer;
use super::mission::MissionProtocol;
use super::param::ParamProtocol;
use super::streams::{Stream, StreamTable, STREAMS};
use super::telemetry;
use super::transport::Transport;
use super::{LinkConfig, LinkStats};

/// The MAVLink side of one vehicle.
pub struct VehicleLink {
    pub(super) net: Transport,
    pub(super) streams: Vec<StreamTable>,
    pub(super) acks: AckCache,
    pub(super) mission: MissionProtocol,
    pub(super) params: ParamProtocol,
    pub(super) log_transfer: LogTransfer,
    pub(super) rc: ManualInput,
    pub(super) stats: LinkStats,
    /// (seq, total, state) of the last MISSION_CURRENT sent on change.
    pub(super) last_mission_current: Option<(u16, u16, u8)>,
    pub(super) warned_setpoint: bool,
    /// A too-far setpoint was refused and reported; reset by the next accepted one.
    pub(super) warned_far_setpoint: bool,
    /// Wall-clock arrival time of the datagram being handled (retransmission window).
    pub(super) rx_at: Instant,
    /// The ArduPilot personality's state; `None` = PX4 (see `ardupilot`).
    pub(super) ap: Option<super::ardupilot::ArduState>,
    /// Injected radio failures (RC receiver, telemetry radio).
    pub(super) radio: super::radio::Radio,
    /// The first frame dropped by signing was reported (STATUSTEXT once).
    pub(super) warned_signing: bool,
}

impl VehicleLink {
    /// Open every link (binding its socket) and start the receive tasks on `rt`.
    pub fn open(cfg: &LinkConfig, rt: &tokio::runtime::Handle) -> std::io::Result<VehicleLink> {
        let net = Transport::open(cfg.sysid, &cfg.links, rt)?;
        let streams = (0..cfg.links.len())
            .map(|chan| StreamTable::staggered(u32::from(cfg.sysid) << 8 | chan as u32))
            .collect();
        for (spec, local) in cfg
            .links
            .iter()
            .zip((0..cfg.links.len()).filter_map(|i| net.local_addr(i)))
        {
            tracing::info!(sysid = cfg.sysid, ?spec, %local, "MAVLink link open");
        }
        Ok(VehicleLink {
            net,
            streams,
            acks: AckCache::default(),
            mission: MissionProtocol::default(),
            params: ParamProtocol::default(),
            log_transfer: LogTransfer::default(),
            rc: ManualInput {
                pitch: 0.0,
                roll: 0.0,
                yaw: 0.0,
                throttle: 0.0,
            },
            stats: LinkStats::default(),
            last_mission_current: None,
            warned_setpoint: false,
            warned_far_setpoint: false,
            rx_at: Instant::now(),
            ap: None,
            radio: Default::default(),
            warned_signing: false,
        })
    }

    /// The bound local address of each link, in `LinkConfig::links` order (an `udpin`
    /// on port 0 learns its port here).
    pub fn local_addrs(&self) -> Vec<SocketAddr> {
        (0..self.net.channels.len())
            .filter_map(|i| self.net.local_addr(i))
            .collect()
    }

    /// Unpark `thread` whenever an inbound datagram is queued, so a thread that sleeps
    /// with `std::thread::park_timeout` between physics steps can answer at once (the
    /// first call wins; without one nothing is woken).
    pub fn set_waker(&self, thread: std::thread::Thread) {
        self.net.set_waker(thread);
    }

    /// True when an inbound datagram waits for [`VehicleLink::poll`]; never blocks.
    pub fn has_pending(&mut self) -> bool {
        self.net.has_pending()
    }

    /// Break or mend the radios (failure injection by the simulation): `rc_off` stops
    /// pilot input (MANUAL_CONTROL, RC override), `mavlink_off` the whole telemetry link.
    pub fn set_radio_failures(&mut self, rc_off: bool, mavlink_off: bool) {
        self.radio = super::radio::Radio {
            rc_off,
            mavlink_off,
        };
    }

    /// Counters.
    pub fn stats(&self) -> LinkStats {
        let (inbox, dropped_in_flight) = self.net.rx_stats();
        LinkStats {
            msgs_out: self.net.stats.sent,
            send_dropped: self.net.stats.send_dropped,
            peers: self.net.peer_count(),
            peers_replaced: self.net.stats.peers_replaced,
            rx_dropped: inbox.dropped_queue_full + inbox.dropped_evicted + dropped_in_flight,
            rx_queued: self.net.rx_queued(),
            ..self.stats
        }
    }

    /// One control tick at simulated time `now_us` [µs]: handle every queued inbound
    /// message (answers go out in this call), run protocol timeouts, then send the
    /// events and the telemetry due now.
    pub fn poll(&mut self, now_us: u64, vehicle: &mut impl VehicleApi) {
        self.follow_flight(now_us, vehicle);
        self.ap_banner(None);
        // Bounded: the inbox hands out datagrams only while the inbound work budget
        // lasts (fair per sender); the rest wait for the next poll.
        while let Some(d) = self.net.next_datagram(now_us) {
            let mut frames = 0u64;
            for_each(&d.bytes, |dec| {
                frames += 1;
                self.on_frame(dec, d.chan, d.from, d.at, now_us, vehicle)
            });
            self.net.charge(frames.saturating_sub(1));
        }
        self.follow_flight(now_us, vehicle);
        self.log_transfer.tick(&mut self.net);
        if self.radio.mavlink_off {
            // The telemetry radio is down: nothing leaves (events are lost, as on air).
            vehicle.take_events();
            return;
        }
        self.mission.tick(now_us, &mut self.net);
        self.params_tick(vehicle);
        for e in vehicle.take_events() {
            self.on_event(e, vehicle, now_us);
        }
        self.mission_current_on_change(vehicle);
        self.send_streams(now_us, vehicle);
    }

    /// Keep the flight log in step with the vehicle: a log per armed flight, frames
    /// stamped with simulated UTC (time since boot when UTC is unknown).
    fn follow_flight(&mut self, now_us: u64, vehicle: &impl VehicleApi) {
        let s = vehicle.status();
        if let Some(utc) = s.utc_at_boot_us {
            self.net.observe_clock(utc.saturating_add(now_us));
        }
        let logs = &mut self.net.logs;
        logs.set_time(s.utc_at_boot_us.unwrap_or(0).saturating_add(now_us));

        match (s.armed, logs.recording()) {
            (true, false) => logs.start(),
            (false, true) => logs.finish(),
            _ => {}
        }
    }

    fn send_streams(&mut self, now_us: u64, vehicle: &impl VehicleApi) {
        let s = vehicle.status();
        self.ap_tick(s);
        // errors_comm: frames that failed framing or signing.
        let errors =
            (self.stats.bad_frames + self.stats.signing_dropped).min(u64::from(u16::MAX)) as u16;
        for chan in 0..self.streams.len() {
            if !self.net.channels[chan].has_peers() {
                continue;
            }
            for (i, (kind, _, _)) in STREAMS.iter().enumerate() {
                if self.streams[chan].take_due(i, now_us) {
                    let own = match kind {
                        Stream::Heartbeat => self.ap_heartbeat(s),
                        Stream::MissionCurrent => Some(self.mission_current_msg(s, None)),
                        _ => self.ap_stream(*kind, vehicle, now_us),
                    };
                    if let Some(msg) =
                        own.or_else(|| telemetry::encode_stream(*kind, s, now_us, errors))
                    {
                        self.net.send_chan(chan, &msg);
                    }
                }
            }
        }
    }

    fn mission_current_on_change(&mut self, vehicle: &impl VehicleApi) {
        let msg = self.mission_current_msg(vehicle.status(), None);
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
            Event::Text { severity, text } => self.net.broadcast_text(severity, &text),
            Event::MissionItemReached { seq } => self.net.broadcast(
                &MavMessage::MISSION_ITEM_REACHED(MISSION_ITEM_REACHED_DATA {
                    seq: seq + self.mission.home_items,
                }),
            ),
            Event::MissionCurrentChanged { seq } => {
                let msg = self.mission_current_msg(vehicle.status(), Some(seq));
                self.net.broadcast(&msg);
            }
            Event::MissionStateChanged(_) | Event::MissionReplaced { .. } => {
                let msg = self.mission_current_msg(vehicle.status(), None);
                self.net.broadcast(&msg);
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
}

/// Split a datagram and feed each frame to `f` (a named helper so `poll` reads simply).
fn for_each(bytes: &[u8], f: impl FnMut(Decoded<'_>)) {
    frame::for_each_frame(bytes, f)
}
