//! MAVLink framing on byte buffers: split a UDP datagram into frames (MAVLink 1 and 2,
//! CRC checked, signatures kept for `signing` to verify; MAVLink 2 frames with an undefined
//! incompatibility flag discarded, as the spec and the C library do) and encode outgoing MAVLink 2 frames
//! into a stack buffer. No allocation on either path.

use mavlink::dialects::common::{MavMessage, COMMAND_ACK_DATA};
use mavlink::{
    calculate_crc, MAVLinkV2MessageRaw, MavHeader, MavlinkVersion, Message, MessageData,
};

/// MAVLink 1 start-of-frame marker.
const STX_V1: u8 = 0xFE;
/// MAVLink 2 start-of-frame marker.
const STX_V2: u8 = 0xFD;
/// MAVLink 2 incompatibility flag: the frame carries a 13-byte signature.
const IFLAG_SIGNED: u8 = 0x01;

/// One frame whose CRC checked out.
#[derive(Debug)]
pub struct RawFrame<'a> {
    pub version: MavlinkVersion,
    /// Sender system id.
    pub sysid: u8,
    /// Sender component id.
    pub compid: u8,
    pub msgid: u32,
    /// Payload bytes as sent (MAVLink 2 may have trimmed trailing zeros).
    pub payload: &'a [u8],
    /// The whole frame, signature included (checked by `signing`).
    pub bytes: &'a [u8],
}

/// What one frame in a datagram turned out to be.
// Built and consumed once per frame; boxing the message would cost an allocation.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
pub enum Decoded<'a> {
    /// A well-formed message of the common dialect.
    Msg(RawFrame<'a>, MavMessage),
    /// CRC valid but the payload did not parse (unknown message id or an enum value the
    /// dialect does not know). The raw frame lets callers answer anyway.
    Unparsed(RawFrame<'a>),
    /// Bytes that did not form a valid frame (bad CRC, truncated, junk).
    Bad,
}

/// Split `buf` into frames and hand each to `f`, in order. Junk between frames is skipped
/// byte by byte (each skipped run reports one [`Decoded::Bad`]).
pub fn for_each_frame(buf: &[u8], mut f: impl FnMut(Decoded<'_>)) {
    let mut i = 0usize;
    let mut in_junk = false;
    while i < buf.len() {
        match try_frame(&buf[i..]) {
            Some((len, frame)) => {
                in_junk = false;
                i += len;
                match MavMessage::parse(frame.version, frame.msgid, frame.payload) {
                    Ok(msg) => f(Decoded::Msg(frame, msg)),
                    Err(_) => f(Decoded::Unparsed(frame)),
                }
            }
            None => {
                if !in_junk {
                    f(Decoded::Bad);
                    in_junk = true;
                }
                i += 1;
            }
        }
    }
}

/// Length of the CRC-valid frame at the start of `b`, if there is one (byte streams,
/// see `tcp`).
pub fn valid_frame_len(b: &[u8]) -> Option<usize> {
    try_frame(b).map(|(n, _)| n)
}

/// Try to read one frame at the start of `b`; returns its total length and contents.
fn try_frame(b: &[u8]) -> Option<(usize, RawFrame<'_>)> {
    match *b.first()? {
        STX_V1 => {
            // STX len seq sys comp msgid payload crc(2)
            let len = usize::from(*b.get(1)?);
            let total = 6 + len + 2;
            if b.len() < total {
                return None;
            }
            let msgid = u32::from(b[5]);
            let crc = u16::from_le_bytes([b[6 + len], b[7 + len]]);
            if calculate_crc(&b[1..6 + len], MavMessage::extra_crc(msgid)) != crc {
                return None;
            }
            let frame = RawFrame {
                version: MavlinkVersion::V1,
                sysid: b[3],
                compid: b[4],
                msgid,
                payload: &b[6..6 + len],
                bytes: &b[..total],
            };
            Some((total, frame))
        }
        STX_V2 => {
            // STX len incompat compat seq sys [sys32 x3] comp msgid(3) payload crc(2) [sig 13]
            let len = usize::from(*b.get(1)?);
            let incompat = *b.get(2)?;
            // The MAVLink 2 spec: a frame with an incompatibility flag the receiver does
            // not understand must be discarded. Only 0x01 (signed) is defined; the frame
            // is bad (its bytes are skipped like junk), never executed.
            if incompat & !IFLAG_SIGNED != 0 {
                return None;
            }
            let hdr = 10;
            let sig = if incompat & IFLAG_SIGNED != 0 { 13 } else { 0 };
            let total = hdr + len + 2 + sig;
            if b.len() < total {
                return None;
            }
            let msgid = u32::from_le_bytes([b[7], b[8], b[9], 0]);
            let crc = u16::from_le_bytes([b[hdr + len], b[hdr + len + 1]]);
            if calculate_crc(&b[1..hdr + len], MavMessage::extra_crc(msgid)) != crc {
                return None;
            }
            let frame = RawFrame {
                version: MavlinkVersion::V2,
                sysid: b[5],
                compid: b[6],
                msgid,
                payload: &b[hdr..hdr + len],
                bytes: &b[..total],
            };
            Some((total, frame))
        }
        _ => None,
    }
}

/// Encode `msg` as a MAVLink 2 frame from `sysid`/component 1 with sequence `seq`.
pub fn encode(sysid: u8, seq: u8, msg: &MavMessage) -> MAVLinkV2MessageRaw {
    let mut raw = MAVLinkV2MessageRaw::new();
    let header = MavHeader {
        system_id: u32::from(sysid),
        component_id: 1,
        sequence: seq,
    };
    raw.serialize_message(header, msg);
    raw
}

/// Encode a COMMAND_ACK for a command id the dialect may not know (the typed
/// `MavCmd` enum cannot hold it): encode with a placeholder id, then patch the id bytes
/// and recompute the CRC.
pub fn encode_ack_raw(
    sysid: u8,
    seq: u8,
    command_id: u16,
    result: mavlink::dialects::common::MavResult,
    target_system: u8,
    target_component: u8,
) -> MAVLinkV2MessageRaw {
    let ack = COMMAND_ACK_DATA {
        command: mavlink::dialects::common::MavCmd::MAV_CMD_NAV_WAYPOINT,
        result,
        progress: 0,
        result_param2: 0,
        target_system,
        target_component,
    };
    let mut raw = encode(sysid, seq, &MavMessage::COMMAND_ACK(ack));
    let len = usize::from(raw.payload_length());
    let bytes = raw.as_mut_slice();
    // Payload starts after the 10-byte header; the command id is its first field (u16).
    // The payload is at least 3 bytes long (result follows and targets are non-zero or
    // the id itself is non-zero), so patching stays within the encoded length.
    if len >= 2 {
        bytes[10..12].copy_from_slice(&command_id.to_le_bytes());
        let crc = calculate_crc(&bytes[1..10 + len], COMMAND_ACK_DATA::EXTRA_CRC);
        bytes[10 + len..12 + len].copy_from_slice(&crc.to_le_bytes());
    }
    raw
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::common::{MavAutopilot, MavModeFlag, MavState, MavType, HEARTBEAT_DATA};

    fn hb() -> MavMessage {
        MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: 5,
            mavtype: MavType::MAV_TYPE_GCS,
            autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
            base_mode: MavModeFlag::empty(),
            system_status: MavState::MAV_STATE_ACTIVE,
            mavlink_version: 3,
        })
    }

    #[test]
    fn v1_and_v2_frames_round_trip_with_junk_between() {
        let mut buf = Vec::new();
        buf.extend_from_slice(&[1, 2, 3]);
        let hdr = MavHeader {
            system_id: 255,
            component_id: 190,
            sequence: 7,
        };
        mavlink::write_v1_msg(&mut buf, hdr, &hb()).unwrap();
        buf.push(0xFD); // a lone marker
        buf.extend_from_slice(encode(3, 9, &hb()).raw_bytes());
        let mut got = Vec::new();
        for_each_frame(&buf, |d| match d {
            Decoded::Msg(f, m) => got.push((f.version, f.sysid, f.compid, m.message_id())),
            Decoded::Unparsed(_) => got.push((MavlinkVersion::V1, 0, 0, 9999)),
            Decoded::Bad => got.push((MavlinkVersion::V1, 0, 0, 8888)),
        });
        assert_eq!(
            got,
            vec![
                (MavlinkVersion::V1, 0, 0, 8888),
                (MavlinkVersion::V1, 255, 190, 0),
                (MavlinkVersion::V1, 0, 0, 8888),
                (MavlinkVersion::V2, 3, 1, 0)
            ]
        );
    }

    #[test]
    fn signed_v2_frames_are_accepted_without_verification() {
        let raw = encode(4, 0, &hb());
        let mut b = raw.raw_bytes().to_vec();
        b[2] |= IFLAG_SIGNED;
        let n = b.len();
        let crc = calculate_crc(&b[1..n - 2], HEARTBEAT_DATA::EXTRA_CRC);
        b[n - 2..].copy_from_slice(&crc.to_le_bytes());
        b.extend_from_slice(&[0xAA; 13]); // link id, timestamp, signature
        b.extend_from_slice(encode(4, 1, &hb()).raw_bytes());
        let mut got = 0;
        for_each_frame(&b, |d| {
            assert!(matches!(d, Decoded::Msg(ref f, _) if f.sysid == 4));
            got += 1;
        });
        assert_eq!(got, 2);
    }

    #[test]
    fn undefined_incompat_flags_are_discarded() {
        for flag in [0x02u8, 0x04, 0x80, 0x81] {
            let raw = encode(4, 0, &hb());
            let mut b = raw.raw_bytes().to_vec();
            b[2] |= flag;
            let n = b.len();
            let crc = calculate_crc(&b[1..n - 2], HEARTBEAT_DATA::EXTRA_CRC);
            b[n - 2..].copy_from_slice(&crc.to_le_bytes());
            if flag & IFLAG_SIGNED != 0 {
                b.extend_from_slice(&[0xAA; 13]);
            }
            let (mut msgs, mut bad) = (0, 0);
            for_each_frame(&b, |d| match d {
                Decoded::Bad => bad += 1,
                _ => msgs += 1,
            });
            assert_eq!((msgs, bad), (0, 1), "incompat_flags {flag:#04x}");
        }
    }

    #[test]
    fn corrupted_crc_is_bad() {
        let raw = encode(1, 0, &hb());
        let mut b = raw.raw_bytes().to_vec();
        let n = b.len();
        b[n - 1] ^= 0xFF;
        let mut bad = 0;
        let mut ok = 0;
        for_each_frame(&b, |d| match d {
            Decoded::Bad => bad += 1,
            _ => ok += 1,
        });
        assert_eq!((bad, ok), (1, 0));
    }

    #[test]
    fn raw_ack_carries_an_unknown_command_id() {
        let raw = encode_ack_raw(
            1,
            0,
            31_999,
            mavlink::dialects::common::MavResult::MAV_RESULT_UNSUPPORTED,
            255,
            190,
        );
        let mut seen = None;
        for_each_frame(raw.raw_bytes(), |d| {
            if let Decoded::Unparsed(f) | Decoded::Msg(f, _) = d {
                seen = Some((
                    f.msgid,
                    u16::from_le_bytes([f.payload[0], f.payload[1]]),
                    f.payload[2],
                ));
            }
        });
        assert_eq!(seen, Some((77, 31_999, 3)));
    }
}
