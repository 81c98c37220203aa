//! The hooks the shared link files call when the vehicle is an ArduCopter, kept here so
//! those files change by a line each: personality selection, the banner, commands,
//! SET_MODE, GUIDED targets.

use mavlink::dialects::common::*;

use crate::autopilot::api::VehicleApi;
use crate::autopilot::command::Setpoint;

use super::super::commands::CmdIn;
use super::super::streams::STREAMS;
use super::super::transport::Client;
use super::super::vehicle::VehicleLink;
use super::params::Links;
use super::{ArduState, Autopilot};

/// STATUSTEXT severities ArduPilot uses for these texts.
const INFO: u8 = 6;
const WARNING: u8 = 4;

impl VehicleLink {
    /// Choose how the vehicle presents itself on the wire (once, right after
    /// [`VehicleLink::open`]; PX4 is the default). ArduPilot sends little until asked
    /// (REQUEST_DATA_STREAM, SET_MESSAGE_INTERVAL): only HEARTBEAT streams at first.
    pub fn set_autopilot(&mut self, a: Autopilot, now_us: u64) {
        match a {
            Autopilot::Px4 => {
                self.ap = None;
                self.mission.home_items = 0;
            }
            Autopilot::ArduPilot => {
                self.ap = Some(ArduState::default());
                self.mission.home_items = 1;
                // HEARTBEAT is stream 0; every other stream starts off.
                for t in &mut self.streams {
                    for i in 1..STREAMS.len() {
                        t.set_rate_hz(i, 0.0, now_us);
                    }
                }
            }
        }
    }

    /// The personality in use.
    pub fn autopilot(&self) -> Autopilot {
        if self.ap.is_some() {
            Autopilot::ArduPilot
        } else {
            Autopilot::Px4
        }
    }

    /// Broadcast the boot banner once (first poll), and to `to` on PARAM_REQUEST_LIST.
    pub(in crate::link) fn ap_banner(&mut self, to: Option<&Client>) {
        let Some(ap) = self.ap.as_mut() else {
            return;
        };
        if to.is_none() {
            if ap.banner_sent {
                return;
            }
            ap.banner_sent = true;
        }
        for line in super::banner() {
            match to {
                Some(c) => self.net.send_text_to(c, INFO, &line),
                None => self.net.broadcast_text(INFO, &line),
            }
        }
    }

    /// A command ArduCopter serves its own way: answered here (ACK and text);
    /// false = take the common path.
    pub(in crate::link) fn ap_command(
        &mut self,
        from: &Client,
        cmd: MavCmd,
        c: &CmdIn,
        v: &mut impl VehicleApi,
    ) -> bool {
        let Some(ap) = self.ap.as_mut() else {
            return false;
        };
        let Some((result, text)) = ap.serve_command(c, v) else {
            return false;
        };
        self.acks
            .store(from.sysid, from.compid, c, result, self.rx_at);
        self.answer(from, cmd, result, text);
        true
    }

    /// COMMAND_ACK `result` for `cmd` to `from`, then the STATUSTEXT if any.
    fn answer(&mut self, from: &Client, cmd: MavCmd, result: MavResult, text: Option<String>) {
        let ack = COMMAND_ACK_DATA {
            command: cmd,
            result,
            progress: 0,
            result_param2: 0,
            target_system: from.sysid,
            target_component: from.compid,
        };
        self.net.send_to(from, &MavMessage::COMMAND_ACK(ack));
        if let Some(t) = text {
            self.net.send_text_to(from, WARNING, &t);
        }
    }

    /// Legacy SET_MODE with an ArduCopter mode number; ArduPilot acknowledges it with a
    /// COMMAND_ACK for DO_SET_MODE. False when the vehicle is PX4.
    pub(in crate::link) fn ap_set_mode(
        &mut self,
        from: &Client,
        custom_mode: u32,
        v: &mut impl VehicleApi,
    ) -> bool {
        let Some(ap) = self.ap.as_mut() else {
            return false;
        };
        let (result, text) = ap.set_mode(custom_mode, v);
        self.answer(from, MavCmd::MAV_CMD_DO_SET_MODE, result, text);
        true
    }

    /// A GUIDED target (SET_POSITION_TARGET_*, SET_ATTITUDE_TARGET). False when PX4.
    pub(in crate::link) fn ap_target(
        &mut self,
        from: &Client,
        sp: Option<Setpoint>,
        now_us: u64,
        v: &mut impl VehicleApi,
    ) -> bool {
        let Some(ap) = self.ap.as_mut() else {
            return false;
        };
        let Some(sp) = sp else {
            self.stats.setpoints_dropped += 1;
            return true;
        };
        if let Err(why) = ap.guided_target(sp, now_us, v) {
            self.stats.setpoints_dropped += 1;
            if !self.warned_setpoint {
                self.warned_setpoint = true;
                self.net.send_text_to(from, WARNING, &why);
            }
        } else {
            self.warned_setpoint = false;
        }
        true
    }

    /// PARAM_REQUEST_LIST / _READ / PARAM_SET on ArduCopter's table (banner first on a
    /// list request, as ArduPilot). False when PX4 or another message.
    pub(in crate::link) fn ap_param(
        &mut self,
        from: &Client,
        msg: &MavMessage,
        now_us: u64,
        v: &mut impl VehicleApi,
    ) -> bool {
        if self.ap.is_none() {
            return false;
        }
        if matches!(msg, MavMessage::PARAM_REQUEST_LIST(_)) {
            self.ap_banner(Some(from));
        }
        let Some(ap) = self.ap.as_mut() else {
            return false;
        };
        let mut links = Links {
            streams: &mut self.streams,
            now_us,
        };
        match msg {
            MavMessage::PARAM_REQUEST_LIST(_) => ap.params.on_request_list(*from),
            MavMessage::PARAM_REQUEST_READ(m) => {
                ap.params.on_request_read(from, m, &links, &mut self.net, v)
            }
            MavMessage::PARAM_SET(m) => ap.params.on_set(from, m, &mut links, &mut self.net, v),
            _ => return false,
        }
        true
    }

    /// Parameter list pacing of the personality in use.
    pub(in crate::link) fn params_tick(&mut self, v: &impl VehicleApi) {
        match self.ap.as_mut() {
            Some(ap) => {
                let links = Links {
                    streams: &mut self.streams,
                    now_us: 0, // listing only reads
                };
                ap.params.tick(&links, &mut self.net, v)
            }
            None => self.params.tick(&mut self.net, v.params()),
        }
    }

    /// MISSION_CURRENT (with `seq` instead of the status's when given), counted on the
    /// wire: ArduPilot's item 0 is home, so seq and total are one more than stored.
    pub(in crate::link) fn mission_current_msg(
        &self,
        s: &crate::autopilot::status::VehicleStatus,
        seq: Option<u16>,
    ) -> MavMessage {
        let mut msg = super::super::telemetry::mission_current(s);
        if let MavMessage::MISSION_CURRENT(m) = &mut msg {
            if let Some(q) = seq {
                m.seq = q;
            }
            let k = self.mission.home_items;
            if k > 0 {
                m.seq = m.seq.saturating_add(k);
                m.total = s.mission_count.saturating_add(k);
            }
        }
        msg
    }

    /// MISSION_ITEM(_INT) with current = 2 outside an upload: ArduPilot's "fly to here"
    /// in GUIDED (x/y/z in the item's frame), answered with MISSION_ACK. False when PX4
    /// or an ordinary item.
    pub(in crate::link) fn ap_guided_item(
        &mut self,
        from: &Client,
        current: u8,
        w: &super::super::mission::WireItem,
        v: &mut impl VehicleApi,
    ) -> bool {
        if current != 2 {
            return false;
        }
        let Some(ap) = self.ap.as_mut() else {
            return false;
        };
        let result = match ap.guided_item(w, v) {
            Ok(()) => MavMissionResult::MAV_MISSION_ACCEPTED,
            Err((r, why)) => {
                self.net.send_text_to(from, WARNING, &why);
                r
            }
        };
        let ack = MISSION_ACK_DATA {
            target_system: from.sysid,
            target_component: from.compid,
            mavtype: result,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
            opaque_id: 0,
        };
        self.net.send_to(from, &MavMessage::MISSION_ACK(ack));
        true
    }

    /// HEARTBEAT for the streams: ArduCopter's when the vehicle is one.
    pub(in crate::link) fn ap_heartbeat(
        &mut self,
        s: &crate::autopilot::status::VehicleStatus,
    ) -> Option<MavMessage> {
        self.ap.as_mut().map(|ap| ap.heartbeat(s))
    }

    /// AUTOPILOT_VERSION of the personality.
    pub(in crate::link) fn version_message(&self) -> MavMessage {
        if self.ap.is_some() {
            super::autopilot_version(self.net.sysid)
        } else {
            super::super::telemetry::autopilot_version(self.net.sysid)
        }
    }

    /// The stream index of MAVLink message `msgid` as this personality serves it: the
    /// ArduPilot-only streams do not exist under PX4.
    pub(in crate::link) fn served_stream(&self, msgid: u32) -> Option<usize> {
        let i = super::super::streams::stream_of(msgid)?;
        (self.ap.is_some() || !super::messages::ap_only(STREAMS[i].0)).then_some(i)
    }

    /// Feed the ArduPilot-side filters (vibration) once per link tick.
    pub(in crate::link) fn ap_tick(&mut self, s: &crate::autopilot::status::VehicleStatus) {
        if let Some(ap) = self.ap.as_mut() {
            let a = s.accel_frd_m_s2;
            ap.vibration.update([a.x, a.y, a.z], s.time_us);
        }
    }

    /// One of the ArduPilot-only streams, `None` for every other (and under PX4).
    pub(in crate::link) fn ap_stream(
        &self,
        kind: super::super::streams::Stream,
        v: &impl VehicleApi,
        now_us: u64,
    ) -> Option<MavMessage> {
        use super::super::streams::Stream;
        let ap = self.ap.as_ref()?;
        Some(match kind {
            Stream::NavControllerOutput => {
                super::messages::nav_controller_output(v.status(), v.mission())
            }
            Stream::RcChannels => super::messages::rc_channels(&self.rc, now_us),
            Stream::Vibration => ap.vibration.message(now_us),
            Stream::PowerStatus => super::messages::power_status(),
            _ => return None,
        })
    }
}
