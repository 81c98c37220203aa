//! Serving COMMAND_LONG / COMMAND_INT: retransmission check, translation
//! (`commands`), the vehicle's or the link's own answer, one COMMAND_ACK, then any
//! STATUSTEXT and requested message.

use mavlink::dialects::common::*;

use crate::autopilot::api::VehicleApi;

use super::commands::{self, Action, CmdIn};
use super::streams::STREAMS;
use super::telemetry;
use super::transport::Client;
use super::vehicle::VehicleLink;

impl VehicleLink {
    pub(super) fn on_command(
        &mut self,
        from: Client,
        cmd: MavCmd,
        c: &CmdIn,
        now_us: u64,
        v: &mut impl VehicleApi,
    ) {
        if let Some(result) = self
            .acks
            .retransmission(from.sysid, from.compid, c, self.rx_at)
        {
            self.ack(&from, cmd, result);
            return;
        }
        if self.ap_command(&from, cmd, c, v) {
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
                // PX4 refuses any change to HEARTBEAT (`set_message_interval` returns an
                // error for it): a ground station that stopped or slowed it would declare
                // the link lost. It stays at 1 Hz on the sim clock.
                Ok(Action::SetInterval(0, _)) => (
                    MavResult::MAV_RESULT_DENIED,
                    Some("HEARTBEAT interval is fixed at 1 Hz".into()),
                    None,
                ),
                Ok(Action::SetInterval(msgid, iv)) => {
                    match (self.served_stream(msgid), self.streams.get_mut(from.chan)) {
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
                    Some(self.version_message()),
                ),
                Ok(Action::HomePosition) => match telemetry::home_position(v.status(), now_us) {
                    Some(m) => (MavResult::MAV_RESULT_ACCEPTED, None, Some(m)),
                    // MAVProxy asks until it has one: refuse quietly.
                    None => (MavResult::MAV_RESULT_TEMPORARILY_REJECTED, None, None),
                },
                Ok(Action::RequestMessage(msgid)) => self.requested_message(msgid, now_us, v),
                Ok(Action::GetInterval(msgid)) => {
                    // MESSAGE_INTERVAL: −1 = not sent, 0 = not available (not a stream).
                    let interval_us = match self.served_stream(msgid) {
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
            };
        self.acks
            .store(from.sysid, from.compid, c, result, self.rx_at);
        self.ack(&from, cmd, result);
        if let Some(t) = text {
            self.net.send_text_to(&from, 4, &t);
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
                Some(self.version_message()),
            );
        }
        if msgid == 42 {
            let m = self.mission_current_msg(v.status(), None);
            return (MavResult::MAV_RESULT_ACCEPTED, None, Some(m));
        }
        let Some(i) = self.served_stream(msgid) else {
            return (MavResult::MAV_RESULT_UNSUPPORTED, None, None);
        };
        if let Some(m) = self.ap_stream(STREAMS[i].0, v, now_us) {
            return (MavResult::MAV_RESULT_ACCEPTED, None, Some(m));
        }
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
