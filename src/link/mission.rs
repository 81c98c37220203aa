//! Mission protocol (mission_type MISSION, FENCE and RALLY): upload with per-item
//! re-requests and timeout on the simulated clock, download, clear, set current. The
//! stored mission (fence, rally points) is replaced only through
//! `VehicleApi::replace_mission` (`replace_plan_items`) once a whole upload has arrived
//! and validated; a failed or abandoned upload leaves it untouched. One upload at a time,
//! of any type.

use crate::autopilot::api::VehicleApi;
use crate::autopilot::mission::{ItemError, ItemErrorKind, MissionFrame, MissionItem, PlanKind};
use mavlink::dialects::common::*;
use mavlink::Message;

use super::mission_download::Downloads;
use super::transport::{Client, Transport};

/// Largest mission accepted (MISSION_COUNT above → NO_SPACE).
pub const MAX_ITEMS: u16 = 2000;
/// Re-request a missing item after this long [µs sim].
pub const RETRY_US: u64 = 1_000_000;
/// Give up after this many re-requests of the same item.
pub const MAX_RETRIES: u8 = 5;
/// Out-of-order items tolerated before the upload fails with INVALID_SEQUENCE.
const MAX_SEQ_ERRORS: u8 = 5;

struct Upload {
    client: Client,
    mission_type: MavMissionType,
    count: u16,
    items: Vec<MissionItem>,
    last_request_us: u64,
    retries: u8,
    seq_errors: u8,
    /// Leading wire items received and dropped (ArduPilot's item 0, replaced by home).
    dropped: u16,
}

impl Upload {
    /// The wire seq expected next.
    fn next_seq(&self) -> u16 {
        self.items.len() as u16 + self.dropped
    }
}

/// Upload state of one vehicle, and its downloads in progress (each reads one
/// consistent mission, see `mission_download`).
#[derive(Default)]
pub struct MissionProtocol {
    upload: Option<Upload>,
    downloads: Downloads,
    /// The last completed upload: (client, last seq, final answer), so a client that
    /// missed the MISSION_ACK and resends its last item gets the answer again.
    done: Option<(Client, u16, MavMissionResult)>,
    /// Wire items before the stored ones of a MISSION transfer: 1 for ArduPilot (item 0 is
    /// home, written by the vehicle: an uploaded item 0 is dropped, downloads return
    /// home), 0 for PX4. Fence and rally transfers have none.
    pub home_items: u16,
}

fn ack(to: &Client, result: MavMissionResult, mission_type: MavMissionType) -> MavMessage {
    MavMessage::MISSION_ACK(MISSION_ACK_DATA {
        target_system: to.sysid,
        target_component: to.compid,
        mavtype: result,
        mission_type,
        opaque_id: 0,
    })
}

fn request(to: &Client, seq: u16, mission_type: MavMissionType) -> MavMessage {
    MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
        seq,
        target_system: to.sysid,
        target_component: to.compid,
        mission_type,
    })
}

/// The plan kind of a mission type: `Ok(None)` = the mission, `Err` = a type not served.
fn plan_kind(t: MavMissionType) -> Result<Option<PlanKind>, ()> {
    match t {
        MavMissionType::MAV_MISSION_TYPE_MISSION => Ok(None),
        MavMissionType::MAV_MISSION_TYPE_FENCE => Ok(Some(PlanKind::Fence)),
        MavMissionType::MAV_MISSION_TYPE_RALLY => Ok(Some(PlanKind::Rally)),
        _ => Err(()),
    }
}

/// What an upload of this type is called in STATUSTEXTs.
fn noun(t: MavMissionType) -> &'static str {
    match t {
        MavMissionType::MAV_MISSION_TYPE_FENCE => "fence",
        MavMissionType::MAV_MISSION_TYPE_RALLY => "rally",
        _ => "mission",
    }
}

/// The stored items of a type (empty for types not served).
fn stored(t: MavMissionType, v: &impl VehicleApi) -> &[MissionItem] {
    match plan_kind(t) {
        Ok(None) => v.mission(),
        Ok(Some(k)) => v.plan_items(k),
        Err(()) => &[],
    }
}

/// MAV_MISSION_RESULT for an item error.
pub fn mission_result(e: &ItemError) -> MavMissionResult {
    use MavMissionResult::*;
    match e.kind {
        ItemErrorKind::UnsupportedCommand => MAV_MISSION_UNSUPPORTED,
        ItemErrorKind::UnsupportedFrame => MAV_MISSION_UNSUPPORTED_FRAME,
        ItemErrorKind::InvalidSequence => MAV_MISSION_INVALID_SEQUENCE,
        ItemErrorKind::Geofence => MAV_MISSION_ERROR,
        ItemErrorKind::InvalidParam(n) => match n {
            1 => MAV_MISSION_INVALID_PARAM1,
            2 => MAV_MISSION_INVALID_PARAM2,
            3 => MAV_MISSION_INVALID_PARAM3,
            4 => MAV_MISSION_INVALID_PARAM4,
            5 => MAV_MISSION_INVALID_PARAM5_X,
            6 => MAV_MISSION_INVALID_PARAM6_Y,
            7 => MAV_MISSION_INVALID_PARAM7,
            _ => MAV_MISSION_INVALID,
        },
    }
}

/// An item as received, in either message flavour.
pub struct WireItem {
    pub seq: u16,
    pub command: u16,
    pub frame: u8,
    pub params: [f32; 4],
    /// Latitude/longitude [deg] (already scaled from degE7 for MISSION_ITEM_INT).
    pub x_deg: f64,
    pub y_deg: f64,
    pub z: f32,
    pub autocontinue: bool,
    pub mission_type: MavMissionType,
}

impl WireItem {
    /// From MISSION_ITEM_INT (x/y degE7).
    pub fn from_int(m: &MISSION_ITEM_INT_DATA) -> Self {
        Self {
            seq: m.seq,
            command: m.command as u16,
            frame: m.frame as u8,
            params: [m.param1, m.param2, m.param3, m.param4],
            x_deg: f64::from(m.x) * 1e-7,
            y_deg: f64::from(m.y) * 1e-7,
            z: m.z,
            autocontinue: m.autocontinue != 0,
            mission_type: m.mission_type,
        }
    }

    /// From legacy MISSION_ITEM (x/y float degrees).
    pub fn from_float(m: &MISSION_ITEM_DATA) -> Self {
        Self {
            seq: m.seq,
            command: m.command as u16,
            frame: m.frame as u8,
            params: [m.param1, m.param2, m.param3, m.param4],
            x_deg: f64::from(m.x),
            y_deg: f64::from(m.y),
            z: m.z,
            autocontinue: m.autocontinue != 0,
            mission_type: m.mission_type,
        }
    }

    /// The stored item, or the error to answer with (frame, non-finite values).
    pub fn to_item(&self) -> Result<MissionItem, ItemError> {
        let frame = match self.frame {
            0 | 5 => MissionFrame::Global,
            3 | 6 => MissionFrame::GlobalRelativeAlt,
            2 => MissionFrame::Mission,
            f => {
                return Err(ItemError {
                    kind: ItemErrorKind::UnsupportedFrame,
                    reason: format!("item {}: frame {f} not supported", self.seq),
                })
            }
        };
        let bad = |n: u8| ItemError {
            kind: ItemErrorKind::InvalidParam(n),
            reason: format!("item {}: param {n} is not finite", self.seq),
        };
        let mut params = [None; 4];
        for (i, v) in self.params.iter().enumerate() {
            if v.is_infinite() {
                return Err(bad(i as u8 + 1));
            }
            params[i] = (!v.is_nan()).then(|| f64::from(*v));
        }
        if self.x_deg.is_infinite() {
            return Err(bad(5));
        }
        if self.y_deg.is_infinite() {
            return Err(bad(6));
        }
        if self.z.is_infinite() {
            return Err(bad(7));
        }
        Ok(MissionItem {
            command: self.command,
            frame,
            params,
            lat_deg: (!self.x_deg.is_nan()).then_some(self.x_deg),
            lon_deg: (!self.y_deg.is_nan()).then_some(self.y_deg),
            alt_m: (!self.z.is_nan()).then(|| f64::from(self.z)),
            autocontinue: self.autocontinue,
        })
    }
}

fn wire_frame(f: MissionFrame) -> MavFrame {
    match f {
        // MAVSDK accepts only frame 3 for downloaded positional items.
        MissionFrame::GlobalRelativeAlt => MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
        MissionFrame::Global => MavFrame::MAV_FRAME_GLOBAL,
        MissionFrame::Mission => MavFrame::MAV_FRAME_MISSION,
    }
}

fn p32(v: Option<f64>) -> f32 {
    v.map_or(f32::NAN, |x| x as f32)
}

/// MavCmd of a stored command id (ids the dialect does not know cannot be stored: the
/// upload would have been refused).
fn mav_cmd(id: u16) -> MavCmd {
    num_cmd(id).unwrap_or(MavCmd::MAV_CMD_NAV_WAYPOINT)
}

/// MavCmd from its id, through the dialect's own decoder.
fn num_cmd(id: u16) -> Option<MavCmd> {
    // COMMAND_ACK's payload starts with the command id; decoding it is the dialect's
    // only public id → enum conversion.
    let mut payload = [0u8; 3];
    payload[..2].copy_from_slice(&id.to_le_bytes());
    match MavMessage::parse(mavlink::MavlinkVersion::V2, 77, &payload) {
        Ok(MavMessage::COMMAND_ACK(a)) => Some(a.command),
        _ => None,
    }
}

impl MissionProtocol {
    /// Wire items before the stored ones for a transfer of `t` (see `home_items`).
    fn home_slots(&self, t: MavMissionType) -> u16 {
        if kind_is_mission(t) {
            self.home_items
        } else {
            0
        }
    }

    /// MISSION_COUNT: start an upload (or refuse it).
    pub fn on_count(
        &mut self,
        from: Client,
        m: &MISSION_COUNT_DATA,
        now_us: u64,
        net: &mut Transport,
        v: &mut impl VehicleApi,
    ) {
        let Ok(kind) = plan_kind(m.mission_type) else {
            net.send_to(
                &from,
                &ack(
                    &from,
                    MavMissionResult::MAV_MISSION_UNSUPPORTED,
                    m.mission_type,
                ),
            );
            return;
        };
        if let Some(u) = &self.upload {
            if u.client != from {
                net.send_to(
                    &from,
                    &ack(&from, MavMissionResult::MAV_MISSION_DENIED, m.mission_type),
                );
                net.send_text_to(
                    &from,
                    4,
                    "mission upload already in progress from another client",
                );
                return;
            }
            // Same client again (MAVSDK resends MISSION_COUNT): restart.
        }
        self.upload = None;
        self.done = None;
        if m.count > MAX_ITEMS {
            net.send_to(
                &from,
                &ack(
                    &from,
                    MavMissionResult::MAV_MISSION_NO_SPACE,
                    m.mission_type,
                ),
            );
            net.send_text_to(
                &from,
                4,
                &format!("mission too long: {} > {MAX_ITEMS} items", m.count),
            );
            return;
        }
        if m.count <= self.home_slots(m.mission_type) {
            match kind {
                None => {
                    self.downloads.before_change(v.mission());
                    v.clear_mission();
                }
                Some(k) => {
                    // Clearing a fence or the rally points cannot fail.
                    let _ = v.replace_plan_items(k, Vec::new());
                }
            }
            net.send_to(
                &from,
                &ack(
                    &from,
                    MavMissionResult::MAV_MISSION_ACCEPTED,
                    m.mission_type,
                ),
            );
            return;
        }
        self.upload = Some(Upload {
            client: from,
            mission_type: m.mission_type,
            count: m.count,
            items: Vec::with_capacity(usize::from(m.count)),
            last_request_us: now_us,
            retries: 0,
            seq_errors: 0,
            dropped: 0,
        });
        net.send_to(&from, &request(&from, 0, m.mission_type));
    }

    /// MISSION_ITEM_INT / MISSION_ITEM during an upload.
    pub fn on_item(
        &mut self,
        from: Client,
        w: &WireItem,
        now_us: u64,
        net: &mut Transport,
        v: &mut impl VehicleApi,
    ) {
        let Some(u) = self.upload.as_mut() else {
            match self.done {
                Some((c, seq, result)) if c == from && seq == w.seq => {
                    net.send_to(&from, &ack(&from, result, w.mission_type));
                }
                // An item for a transfer this client never started: PX4's answer.
                _ => refuse_item(&from, "IGN MISSION_ITEM: No transfer", w, net),
            }
            return;
        };
        if u.client != from {
            // Another client is uploading: its transfer is not touched.
            refuse_item(&from, "IGN MISSION_ITEM: Busy", w, net);
            return;
        }
        if w.mission_type != u.mission_type {
            return;
        }
        let expected = u.next_seq();
        if w.seq < expected {
            // A duplicate of an item already accepted (the client answered a re-request that
            // crossed its own reply): ignore it, as PX4 does.
            return;
        }
        if w.seq != expected {
            u.seq_errors += 1;
            if u.seq_errors > MAX_SEQ_ERRORS {
                let c = u.client;
                self.upload = None;
                net.send_to(
                    &c,
                    &ack(
                        &c,
                        MavMissionResult::MAV_MISSION_INVALID_SEQUENCE,
                        w.mission_type,
                    ),
                );
                let text = format!(
                    "{} upload failed: items out of sequence",
                    noun(w.mission_type)
                );
                net.send_text_to(&c, 4, &text);
            } else {
                u.last_request_us = now_us;
                net.send_to(&from, &request(&from, expected, w.mission_type));
            }
            return;
        }
        if kind_is_mission(u.mission_type) && w.seq < self.home_items {
            // ArduPilot's home slot: the vehicle's own home replaces it.
            u.dropped += 1;
            u.retries = 0;
            u.last_request_us = now_us;
            net.send_to(&from, &request(&from, u.next_seq(), w.mission_type));
            return;
        }
        let kind = plan_kind(u.mission_type).ok().flatten();
        let item = w.to_item().and_then(|it| {
            match kind {
                None => v.validate_item(&it),
                Some(k) => v.validate_plan_item(k, &it),
            }
            .map(|_| it)
            .map_err(|e| ItemError {
                reason: format!("item {}: {}", w.seq, e.reason),
                ..e
            })
        });
        match item {
            Err(e) => {
                self.upload = None;
                self.done = Some((from, w.seq, mission_result(&e)));
                net.send_to(&from, &ack(&from, mission_result(&e), w.mission_type));
                let text = format!("{} rejected: {e}", noun(w.mission_type));
                net.send_text_to(&from, 4, &text);
            }
            Ok(it) => {
                u.items.push(it);
                u.retries = 0;
                u.last_request_us = now_us;
                if u.next_seq() < u.count {
                    net.send_to(&from, &request(&from, u.next_seq(), w.mission_type));
                    return;
                }
                let Some(done) = self.upload.take() else {
                    return;
                };
                let replaced = match kind {
                    None => {
                        self.downloads.before_change(v.mission());
                        v.replace_mission(done.items)
                    }
                    Some(k) => v.replace_plan_items(k, done.items),
                };
                let result = match replaced {
                    Ok(()) => MavMissionResult::MAV_MISSION_ACCEPTED,
                    Err((seq, e)) => {
                        let text = format!("{} rejected at item {seq}: {e}", noun(w.mission_type));
                        net.send_text_to(&from, 4, &text);
                        mission_result(&e)
                    }
                };
                self.done = Some((from, w.seq, result));
                net.send_to(&from, &ack(&from, result, w.mission_type));
            }
        }
    }

    /// Per-poll timeout handling on the sim clock.
    pub fn tick(&mut self, now_us: u64, net: &mut Transport) {
        self.downloads.expire(now_us);
        let Some(u) = self.upload.as_mut() else {
            return;
        };
        if now_us < u.last_request_us + RETRY_US {
            return;
        }
        let mission_type = u.mission_type;
        if u.retries >= MAX_RETRIES {
            let c = u.client;
            let seq = u.next_seq();
            self.upload = None;
            net.send_to(
                &c,
                &ack(
                    &c,
                    MavMissionResult::MAV_MISSION_OPERATION_CANCELLED,
                    mission_type,
                ),
            );
            net.send_text_to(
                &c,
                4,
                &format!(
                    "{} upload timed out waiting for item {seq}",
                    noun(mission_type)
                ),
            );
            return;
        }
        u.retries += 1;
        u.last_request_us = now_us;
        let (c, seq) = (u.client, u.next_seq());
        net.send_to(&c, &request(&c, seq, mission_type));
    }

    /// MISSION_REQUEST_LIST: answer with the count of the stored items of that type; a
    /// MISSION download starts (fence and rally downloads are not snapshotted).
    pub fn on_request_list(
        &mut self,
        from: Client,
        mission_type: MavMissionType,
        now_us: u64,
        net: &mut Transport,
        v: &impl VehicleApi,
    ) {
        if mission_type == MavMissionType::MAV_MISSION_TYPE_MISSION {
            self.downloads.start(from, now_us);
        }
        let count = stored(mission_type, v).len() as u16 + self.home_slots(mission_type);
        net.send_to(
            &from,
            &MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
                count,
                target_system: from.sysid,
                target_component: from.compid,
                mission_type,
                opaque_id: 0,
            }),
        );
    }

    /// MISSION_ACK from a client: its download (if any) is over.
    pub fn on_ack(&mut self, from: &Client) {
        self.downloads.end(from);
    }

    /// MISSION_REQUEST_INT (`int`) or MISSION_REQUEST: send the item of the mission the
    /// client's download started on.
    #[allow(clippy::too_many_arguments)]
    pub fn on_request(
        &mut self,
        from: Client,
        seq: u16,
        int: bool,
        mission_type: MavMissionType,
        now_us: u64,
        net: &mut Transport,
        v: &impl VehicleApi,
    ) {
        let offset = self.home_slots(mission_type);
        let items = if kind_is_mission(mission_type) {
            self.downloads.items(&from, now_us, v.mission())
        } else {
            stored(mission_type, v)
        };
        let home = (seq < offset).then(|| home_item(v.status().home));
        let it = match &home {
            Some(h) => Some(h),
            None => items.get(usize::from(seq - offset)),
        };
        let Some(it) = it else {
            net.send_to(
                &from,
                &ack(
                    &from,
                    MavMissionResult::MAV_MISSION_INVALID_SEQUENCE,
                    mission_type,
                ),
            );
            return;
        };
        let current =
            u8::from(kind_is_mission(mission_type) && v.status().mission_current + offset == seq);
        let (p1, p2, p3, p4) = (
            p32(it.params[0]),
            p32(it.params[1]),
            p32(it.params[2]),
            p32(it.params[3]),
        );
        let msg = if int {
            let e7 =
                |d: Option<f64>| d.map_or(0, |x| (x * 1e7).round().clamp(-2.0e9, 2.0e9) as i32);
            MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
                param1: p1,
                param2: p2,
                param3: p3,
                param4: p4,
                x: e7(it.lat_deg),
                y: e7(it.lon_deg),
                z: p32(it.alt_m),
                seq,
                command: mav_cmd(it.command),
                target_system: from.sysid,
                target_component: from.compid,
                frame: wire_frame(it.frame),
                current,
                autocontinue: u8::from(it.autocontinue),
                mission_type,
            })
        } else {
            MavMessage::MISSION_ITEM(MISSION_ITEM_DATA {
                param1: p1,
                param2: p2,
                param3: p3,
                param4: p4,
                x: p32(it.lat_deg),
                y: p32(it.lon_deg),
                z: p32(it.alt_m),
                seq,
                command: mav_cmd(it.command),
                target_system: from.sysid,
                target_component: from.compid,
                frame: wire_frame(it.frame),
                current,
                autocontinue: u8::from(it.autocontinue),
                mission_type,
            })
        };
        net.send_to(&from, &msg);
    }

    /// MISSION_CLEAR_ALL.
    pub fn on_clear(
        &mut self,
        from: Client,
        mission_type: MavMissionType,
        net: &mut Transport,
        v: &mut impl VehicleApi,
    ) {
        let all = mission_type == MavMissionType::MAV_MISSION_TYPE_ALL;
        if all || mission_type == MavMissionType::MAV_MISSION_TYPE_MISSION {
            self.downloads.before_change(v.mission());
            v.clear_mission();
        }
        for (t, k) in [
            (MavMissionType::MAV_MISSION_TYPE_FENCE, PlanKind::Fence),
            (MavMissionType::MAV_MISSION_TYPE_RALLY, PlanKind::Rally),
        ] {
            if all || mission_type == t {
                // Clearing cannot fail; a vehicle without fences has nothing to clear.
                let _ = v.replace_plan_items(k, Vec::new());
            }
        }
        net.send_to(
            &from,
            &ack(&from, MavMissionResult::MAV_MISSION_ACCEPTED, mission_type),
        );
    }
}

fn kind_is_mission(t: MavMissionType) -> bool {
    t == MavMissionType::MAV_MISSION_TYPE_MISSION
}

/// ArduPilot's item 0: a NAV_WAYPOINT at home, absolute altitude (a zero item while no
/// home is known, as ArduPilot sends before its first fix).
fn home_item(home: Option<crate::autopilot::command::GeoPoint>) -> MissionItem {
    MissionItem {
        command: 16,
        frame: MissionFrame::Global,
        params: [Some(0.0); 4],
        lat_deg: Some(home.map_or(0.0, |h| h.lat_deg)),
        lon_deg: Some(home.map_or(0.0, |h| h.lon_deg)),
        alt_m: Some(home.map_or(0.0, |h| h.alt_amsl_m)),
        autocontinue: true,
    }
}

/// An item outside any transfer of its sender: MISSION_ACK ERROR and a STATUSTEXT, as
/// PX4 answers (PX4 sends the ACK to its transfer partner; here it goes to the sender,
/// so an upload in progress from someone else is not disturbed).
fn refuse_item(from: &Client, text: &str, w: &WireItem, net: &mut Transport) {
    net.send_to(
        from,
        &ack(from, MavMissionResult::MAV_MISSION_ERROR, w.mission_type),
    );
    net.send_text_to(from, 4, text);
}

/// Upload an item whose payload did not parse (a command or frame id the dialect does
/// not know): answer the uploading client UNSUPPORTED / UNSUPPORTED_FRAME and end it.
pub fn on_unparsed_item(
    p: &mut MissionProtocol,
    from: Client,
    payload: &[u8],
    net: &mut Transport,
) {
    let Some(u) = &p.upload else { return };
    if u.client != from {
        return;
    }
    // MISSION_ITEM(_INT) payload: command u16 at 30, frame u8 at 34.
    let cmd = payload
        .get(30..32)
        .map_or(0, |b| u16::from_le_bytes([b[0], b[1]]));
    let result = if num_cmd(cmd).is_some() {
        MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME
    } else {
        MavMissionResult::MAV_MISSION_UNSUPPORTED
    };
    let mission_type = u.mission_type;
    p.upload = None;
    net.send_to(&from, &ack(&from, result, mission_type));
    net.send_text_to(
        &from,
        4,
        &format!(
            "{} rejected: command {cmd} or its frame unknown",
            noun(mission_type)
        ),
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn command_ids_map_through_the_dialect() {
        assert_eq!(num_cmd(16), Some(MavCmd::MAV_CMD_NAV_WAYPOINT));
        assert_eq!(num_cmd(2000), Some(MavCmd::MAV_CMD_IMAGE_START_CAPTURE));
        assert_eq!(num_cmd(31_999), None);
    }

    #[test]
    fn wire_item_frames_and_nan() {
        let mut w = WireItem {
            seq: 0,
            command: 16,
            frame: 6,
            params: [0.0, f32::NAN, f32::NAN, f32::NAN],
            x_deg: 47.0,
            y_deg: 8.0,
            z: 10.0,
            autocontinue: true,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        };
        let it = w.to_item().unwrap();
        assert_eq!(it.frame, MissionFrame::GlobalRelativeAlt);
        assert_eq!(it.params, [Some(0.0), None, None, None]);
        w.frame = 1;
        assert_eq!(
            w.to_item().unwrap_err().kind,
            ItemErrorKind::UnsupportedFrame
        );
        w.frame = 0;
        w.z = f32::INFINITY;
        assert_eq!(
            w.to_item().unwrap_err().kind,
            ItemErrorKind::InvalidParam(7)
        );
    }
}
