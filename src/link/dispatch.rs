//! Inbound messages: addressing, then each message to its protocol handler or
//! translator, at the simulated instant of the poll that drains it.

use std::net::SocketAddr;
use std::time::Instant;

use mavlink::dialects::common::*;
use mavlink::Message;

use crate::autopilot::api::VehicleApi;
use crate::autopilot::command::{Command, Setpoint};

use super::commands::{self, CmdIn};
use super::frame::{self, Decoded, RawFrame};
use super::mission::{self, WireItem};
use super::streams::{self, STREAMS};
use super::transport::Client;
use super::vehicle::VehicleLink;
use super::{modes, setpoint};

fn is_for_us(sysid: u8, msg: &MavMessage) -> bool {
    msg.target_system_id().is_none_or(|t| t == 0 || t == sysid)
        && msg.target_component_id().is_none_or(|c| c == 0 || c == 1)
}

impl VehicleLink {
    #[allow(clippy::too_many_arguments)]
    pub(super) fn on_frame(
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
                if !self.signing_passes(&raw, chan) {
                    return;
                }
                self.stats.msgs_in += 1;
                self.stats.unparsed += 1;
                self.net.heard(chan, addr, at);
                self.on_unparsed(&raw, chan, addr);
                return;
            }
            Decoded::Msg(raw, msg) => (raw, msg),
        };
        if !self.signing_passes(&raw, chan) {
            return;
        }
        self.stats.msgs_in += 1;
        self.net.heard(chan, addr, at);
        if !is_for_us(self.net.sysid, &msg) {
            self.stats.other_target += 1;
            return;
        }
        if !self.radio.passes(&msg) {
            return;
        }
        if let MavMessage::SETUP_SIGNING(d) = &msg {
            self.setup_signing(chan, d);
            return;
        }
        let from = Client {
            chan,
            addr,
            sysid: raw.sysid,
            compid: raw.compid,
        };
        self.rx_at = at;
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
        if self.ap_param(&from, &msg, now_us, v) {
            return;
        }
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
            MavMessage::SET_MODE(m) if self.ap_set_mode(&from, m.custom_mode, v) => {}
            MavMessage::SET_MODE(m) => {
                let (main, sub) = modes::split_custom_mode(m.custom_mode);
                let text = match modes::from_px4(main, sub) {
                    Some(mode) => commands::map_result(&v.command(Command::SetMode(mode)))
                        .1
                        .map(str::to_owned),
                    None => Some(format!("mode {main}/{sub} not supported")),
                };
                if let Some(t) = text {
                    self.net.send_text_to(&from, 4, &t);
                }
            }
            MavMessage::MISSION_COUNT(m) => {
                self.mission.on_count(from, &m, now_us, &mut self.net, v)
            }
            MavMessage::MISSION_ITEM_INT(m) => {
                let w = WireItem::from_int(&m);
                if !self.ap_guided_item(&from, m.current, &w, v) {
                    self.mission.on_item(from, &w, now_us, &mut self.net, v)
                }
            }
            MavMessage::MISSION_ITEM(m) => {
                let w = WireItem::from_float(&m);
                if !self.ap_guided_item(&from, m.current, &w, v) {
                    self.mission.on_item(from, &w, now_us, &mut self.net, v)
                }
            }
            MavMessage::MISSION_REQUEST_LIST(m) => {
                self.mission
                    .on_request_list(from, m.mission_type, now_us, &mut self.net, v)
            }
            MavMessage::MISSION_REQUEST_INT(m) => {
                self.mission
                    .on_request(from, m.seq, true, m.mission_type, now_us, &mut self.net, v)
            }
            MavMessage::MISSION_REQUEST(m) => self.mission.on_request(
                from,
                m.seq,
                false,
                m.mission_type,
                now_us,
                &mut self.net,
                v,
            ),
            MavMessage::MISSION_ACK(_) => self.mission.on_ack(&from),
            MavMessage::MISSION_CLEAR_ALL(m) => {
                self.mission
                    .on_clear(from, m.mission_type, &mut self.net, v)
            }
            MavMessage::MISSION_SET_CURRENT(m) => {
                let stored = m.seq.saturating_sub(self.mission.home_items);
                let r = v.command(Command::SetMissionCurrent(stored));
                let (_, text) = commands::map_result(&r);
                if let Some(t) = text {
                    self.net.send_text_to(&from, 4, t);
                }
                let mut msg = self.mission_current_msg(v.status(), None);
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
            MavMessage::HEARTBEAT(m) if m.mavtype == MavType::MAV_TYPE_GCS => {
                v.gcs_heartbeat(now_us)
            }
            MavMessage::MANUAL_CONTROL(m) => v.setpoint(setpoint::manual(&m), now_us),
            MavMessage::RC_CHANNELS_OVERRIDE(m) => {
                v.setpoint(setpoint::rc_override(&m, &mut self.rc), now_us)
            }
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(m) => {
                let sp = setpoint::local_ned(&m, v.status());
                if !self.ap_target(&from, sp, now_us, v) {
                    self.offer_setpoint(from, sp, now_us, v);
                }
            }
            MavMessage::SET_POSITION_TARGET_GLOBAL_INT(m) => {
                let sp = setpoint::global_int(&m, v.status());
                if !self.ap_target(&from, sp, now_us, v) {
                    self.offer_setpoint(from, sp, now_us, v);
                }
            }
            MavMessage::FOLLOW_TARGET(m) => {
                let sp = super::navmodes::follow_target(&m);
                self.offer_setpoint(from, sp, now_us, v);
            }
            MavMessage::SET_ATTITUDE_TARGET(m) => {
                let sp = setpoint::attitude(&m);
                if !self.ap_target(&from, sp, now_us, v) {
                    self.offer_setpoint(from, sp, now_us, v);
                }
            }
            MavMessage::LOG_REQUEST_LIST(m) => {
                self.log_transfer.on_request_list(&from, &m, &mut self.net)
            }
            MavMessage::LOG_REQUEST_DATA(m) => {
                self.log_transfer.on_request_data(&from, &m, &mut self.net)
            }
            MavMessage::LOG_REQUEST_END(_) => self.log_transfer.on_request_end(),
            MavMessage::LOG_ERASE(_) => self.log_transfer.on_erase(&mut self.net),
            MavMessage::REQUEST_DATA_STREAM(m) => {
                self.on_request_data_stream(from.chan, &m, now_us)
            }
            _ => {}
        }
    }

    fn offer_setpoint(
        &mut self,
        from: Client,
        sp: Option<Setpoint>,
        now_us: u64,
        v: &mut impl VehicleApi,
    ) {
        match sp {
            Some(sp) => match setpoint::check_range(&sp) {
                Ok(()) => {
                    self.warned_far_setpoint = false;
                    v.setpoint(sp, now_us)
                }
                Err(why) => {
                    // Once per run of refused setpoints (they stream at 10-50 Hz).
                    self.stats.setpoints_dropped += 1;
                    if !self.warned_far_setpoint {
                        self.warned_far_setpoint = true;
                        self.net.send_text_to(&from, 4, &why);
                    }
                }
            },
            None => {
                self.stats.setpoints_dropped += 1;
                if !self.warned_setpoint {
                    self.warned_setpoint = true;
                    self.net
                        .send_text_to(&from, 4, "setpoint dropped: no usable field");
                }
            }
        }
    }

    fn on_request_data_stream(&mut self, chan: usize, m: &REQUEST_DATA_STREAM_DATA, now_us: u64) {
        use streams::Stream::*;
        let ap_group = self
            .ap
            .as_ref()
            .map(|_| super::ardupilot::streams::group(m.req_stream_id));
        let group: &[streams::Stream] = if let Some(g) = ap_group {
            g
        } else {
            match m.req_stream_id {
                // Every stream but HEARTBEAT, which is not a data stream.
                MavDataStream::MAV_DATA_STREAM_ALL => &streams::ALL_DATA_STREAMS,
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
            }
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
