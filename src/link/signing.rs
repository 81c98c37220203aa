//! MAVLink 2 message signing (MAVLink signing spec, "Message Signing"): a 32-byte secret
//! key and a 48-bit timestamp per link. With a key, every outgoing frame carries
//! `link_id(1) timestamp(6) sha256(key ‖ header ‖ payload ‖ crc ‖ link_id ‖ timestamp)[..6]`
//! and inbound frames must carry a valid signature from a stream (system, component,
//! link id) whose timestamp only grows; without a key, signed frames are accepted
//! unverified (as the C library does when signing is not set up).
//!
//! Timestamp: 10 µs units since 2015-01-01 00:00:00 UTC, from the simulated UTC clock,
//! never going back and raised to any newer timestamp seen on a valid inbound frame (as
//! the C library's `mavlink_signature_check` does), so the sim clock and the ground
//! station's stay in step.

use sha2::{Digest, Sha256};

/// Seconds from the UNIX epoch to 2015-01-01 00:00:00 UTC (the signing epoch).
pub const SIGNING_EPOCH_UNIX_S: u64 = 1_420_070_400;
/// A new stream is accepted when its timestamp is at most this far behind ours
/// [10 µs units] — one minute, as the spec says.
const NEW_STREAM_MAX_BEHIND: u64 = 6_000_000;
/// Streams remembered per link (the C library keeps 16; oldest forgotten first).
const MAX_STREAMS: usize = 32;
/// Message ids the spec allows unsigned when signing is on: RADIO_STATUS (109).
const ALLOWED_UNSIGNED: &[u32] = &[109];

/// Signed MAVLink 2 frame: 10-byte header, payload, CRC(2), then the 13-byte signature.
pub const SIGNATURE_LEN: usize = 13;

/// Signing timestamp [10 µs since 2015-01-01] for simulated UTC `unix_us` [µs since 1970].
pub fn timestamp_from_unix_us(unix_us: u64) -> u64 {
    unix_us.saturating_sub(SIGNING_EPOCH_UNIX_S * 1_000_000) / 10
}

/// The 6-byte signature of a frame whose bytes up to and including the CRC are
/// `frame` (header with the signed flag set), for `link_id` and `timestamp`.
pub fn signature(key: &[u8; 32], frame: &[u8], link_id: u8, timestamp: u64) -> [u8; 6] {
    let mut h = Sha256::new();
    h.update(key);
    h.update(frame);
    h.update([link_id]);
    h.update(&timestamp.to_le_bytes()[..6]);
    let d = h.finalize();
    let mut out = [0u8; 6];
    out.copy_from_slice(&d[..6]);
    out
}

/// Why an inbound frame was dropped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reject {
    /// No signature while signing is on.
    Unsigned,
    /// Signature does not match the key.
    BadSignature,
    /// Timestamp not newer than the stream's last one, or a new stream too far behind.
    Replay,
}

/// Signing state of one link.
#[derive(Debug, Clone, Default)]
pub struct LinkSigning {
    key: Option<[u8; 32]>,
    /// Our timestamp [10 µs since 2015]: last used or the newest seen.
    timestamp: u64,
    /// Reference of the one-minute rule for new streams [10 µs since 2015]: the initial
    /// timestamp and the newest accepted inbound one — not the simulated clock, which at
    /// `--speedup` > 1 runs ahead of the wall clock a ground station signs with.
    seen: u64,
    /// (sysid, compid, link id) → last accepted timestamp.
    streams: Vec<((u8, u8, u8), u64)>,
}

impl LinkSigning {
    /// True when a key is set (outgoing frames signed, inbound checked).
    pub fn enabled(&self) -> bool {
        self.key.is_some()
    }

    /// Set the key and raise the timestamp to `initial_timestamp` (SETUP_SIGNING, or
    /// `--signing-key` with the start time). An all-zero key turns signing off, as the
    /// spec's "disable signing" message does. Streams seen so far are forgotten.
    pub fn set_key(&mut self, key: [u8; 32], initial_timestamp: u64) {
        self.key = (key != [0u8; 32]).then_some(key);
        self.timestamp = self.timestamp.max(initial_timestamp);
        self.seen = self.seen.max(initial_timestamp);
        self.streams.clear();
    }

    /// Keep our timestamp at least the simulated UTC clock's `ts` [10 µs since 2015].
    pub fn observe_clock(&mut self, ts: u64) {
        self.timestamp = self.timestamp.max(ts);
    }

    /// Check an inbound frame: `bytes` is the whole frame (signature included if any),
    /// `msgid` its message id. Ok when it may be handled.
    pub fn check(&mut self, bytes: &[u8], msgid: u32) -> Result<(), Reject> {
        let Some(key) = self.key else {
            return Ok(());
        };
        let signed = bytes.first() == Some(&0xFD)
            && bytes.get(2).is_some_and(|f| f & 0x01 != 0)
            && bytes.len() >= 12 + SIGNATURE_LEN;
        if !signed {
            return if ALLOWED_UNSIGNED.contains(&msgid) {
                Ok(())
            } else {
                Err(Reject::Unsigned)
            };
        }
        let (body, sig) = bytes.split_at(bytes.len() - SIGNATURE_LEN);
        let link_id = sig[0];
        let mut ts8 = [0u8; 8];
        ts8[..6].copy_from_slice(&sig[1..7]);
        let ts = u64::from_le_bytes(ts8);
        if signature(&key, body, link_id, ts) != sig[7..13] {
            return Err(Reject::BadSignature);
        }
        let stream = (bytes[5], bytes[6], link_id);
        match self.streams.iter_mut().find(|(k, _)| *k == stream) {
            Some((_, last)) => {
                if ts <= *last {
                    return Err(Reject::Replay);
                }
                *last = ts;
            }
            None => {
                if ts.saturating_add(NEW_STREAM_MAX_BEHIND) < self.seen {
                    return Err(Reject::Replay);
                }
                if self.streams.len() >= MAX_STREAMS {
                    // Forget the stream heard from longest ago.
                    if let Some(i) = (0..self.streams.len()).min_by_key(|&i| self.streams[i].1) {
                        self.streams.swap_remove(i);
                    }
                }
                self.streams.push((stream, ts));
            }
        }
        self.timestamp = self.timestamp.max(ts);
        self.seen = self.seen.max(ts);
        Ok(())
    }

    /// Sign an encoded MAVLink 2 frame in place: `buf` holds the unsigned frame in its
    /// first `len` bytes and has room for the signature. Sets the signed flag, redoes the
    /// CRC with `extra_crc`, appends the signature; returns the new length. Frames that
    /// are not MAVLink 2, or when no key is set, are left as they are.
    pub fn sign(&mut self, buf: &mut [u8], len: usize, link_id: u8, extra_crc: u8) -> usize {
        let Some(key) = self.key else {
            return len;
        };
        if buf.first() != Some(&0xFD) || len < 12 || buf.len() < len + SIGNATURE_LEN {
            return len;
        }
        buf[2] |= 0x01;
        let crc = mavlink::calculate_crc(&buf[1..len - 2], extra_crc);
        buf[len - 2..len].copy_from_slice(&crc.to_le_bytes());
        // Monotonic: every frame a fresh timestamp.
        self.timestamp += 1;
        let ts = self.timestamp;
        let sig = signature(&key, &buf[..len], link_id, ts);
        buf[len] = link_id;
        buf[len + 1..len + 7].copy_from_slice(&ts.to_le_bytes()[..6]);
        buf[len + 7..len + 13].copy_from_slice(&sig);
        len + SIGNATURE_LEN
    }
}

/// Read a signing key file: 32 raw bytes, or 64 hex digits (surrounding whitespace
/// allowed). Errors name the file and the reason.
pub fn read_key_file(path: &std::path::Path) -> Result<[u8; 32], String> {
    let data = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    if data.len() == 32 {
        let mut k = [0u8; 32];
        k.copy_from_slice(&data);
        return Ok(k);
    }
    let text = std::str::from_utf8(&data)
        .map(str::trim)
        .map_err(|_| format!("{}: not 32 raw bytes or 64 hex digits", path.display()))?;
    if text.len() != 64 || !text.bytes().all(|c| c.is_ascii_hexdigit()) {
        return Err(format!(
            "{}: a signing key is 32 raw bytes or 64 hex digits (found {} bytes)",
            path.display(),
            data.len()
        ));
    }
    let mut k = [0u8; 32];
    for (i, b) in k.iter_mut().enumerate() {
        *b = u8::from_str_radix(&text[2 * i..2 * i + 2], 16).map_err(|e| e.to_string())?;
    }
    Ok(k)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::link::frame::encode;
    use mavlink::dialects::common::{MavMessage, PARAM_REQUEST_LIST_DATA};
    use mavlink::Message;

    fn frame(sysid: u8) -> (Vec<u8>, u32) {
        let m = MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 1,
        });
        let raw = encode(sysid, 0, &m);
        (raw.raw_bytes().to_vec(), m.message_id())
    }

    fn signed(s: &mut LinkSigning, sysid: u8, link: u8) -> Vec<u8> {
        let (mut f, id) = frame(sysid);
        let len = f.len();
        f.resize(len + SIGNATURE_LEN, 0);
        let extra = MavMessage::extra_crc(id);
        let n = s.sign(&mut f, len, link, extra);
        f.truncate(n);
        f
    }

    #[test]
    fn epoch_is_2015() {
        assert_eq!(timestamp_from_unix_us(1_420_070_400_000_000), 0);
        assert_eq!(timestamp_from_unix_us(1_420_070_401_000_000), 100_000);
    }

    #[test]
    fn signed_frames_pass_and_parse_replays_and_tampering_fail() {
        let key = [7u8; 32];
        let mut tx = LinkSigning::default();
        tx.set_key(key, 1000);
        let mut rx = LinkSigning::default();
        rx.set_key(key, 1000);
        let f = signed(&mut tx, 255, 3);
        assert_eq!(f[2] & 1, 1);
        // The frame still splits and its CRC checks.
        let mut n = 0;
        crate::link::frame::for_each_frame(&f, |d| {
            assert!(matches!(d, crate::link::frame::Decoded::Msg(..)));
            n += 1;
        });
        assert_eq!(n, 1);
        assert_eq!(rx.check(&f, 21), Ok(()));
        assert_eq!(rx.check(&f, 21), Err(Reject::Replay));
        let f2 = signed(&mut tx, 255, 3);
        let mut bad = f2.clone();
        let last = bad.len() - 1;
        bad[last] ^= 1;
        assert_eq!(rx.check(&bad, 21), Err(Reject::BadSignature));
        assert_eq!(rx.check(&f2, 21), Ok(()));
        let mut other = LinkSigning::default();
        other.set_key([8u8; 32], 1000);
        let f3 = signed(&mut other, 255, 3);
        assert_eq!(rx.check(&f3, 21), Err(Reject::BadSignature));
    }

    #[test]
    fn unsigned_dropped_except_radio_status_and_accepted_without_key() {
        let (f, id) = frame(255);
        let mut rx = LinkSigning::default();
        assert_eq!(rx.check(&f, id), Ok(()));
        rx.set_key([1u8; 32], 0);
        assert_eq!(rx.check(&f, id), Err(Reject::Unsigned));
        assert_eq!(rx.check(&f, 109), Ok(()));
        rx.set_key([0u8; 32], 0);
        assert!(!rx.enabled());
        assert_eq!(rx.check(&f, id), Ok(()));
    }

    #[test]
    fn new_stream_more_than_a_minute_behind_is_stale() {
        let key = [2u8; 32];
        let mut tx = LinkSigning::default();
        tx.set_key(key, 0);
        let old = signed(&mut tx, 200, 0);
        // A simulated clock far ahead (high speedup) does not make a new stream stale.
        let mut ahead = LinkSigning::default();
        ahead.set_key(key, 0);
        ahead.observe_clock(100 * NEW_STREAM_MAX_BEHIND);
        assert_eq!(ahead.check(&old, 21), Ok(()));
        let mut rx = LinkSigning::default();
        rx.set_key(key, NEW_STREAM_MAX_BEHIND + 10);
        assert_eq!(rx.check(&old, 21), Err(Reject::Replay));
    }

    #[test]
    fn key_files_raw_or_hex_and_errors_name_the_file() {
        let dir = std::env::temp_dir().join(format!("qs-sign-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let raw = dir.join("raw.key");
        std::fs::write(&raw, [9u8; 32]).unwrap();
        assert_eq!(read_key_file(&raw).unwrap(), [9u8; 32]);
        let hex = dir.join("hex.key");
        std::fs::write(&hex, format!("{}\n", "0a".repeat(32))).unwrap();
        assert_eq!(read_key_file(&hex).unwrap(), [10u8; 32]);
        let bad = dir.join("bad.key");
        std::fs::write(&bad, "xyz").unwrap();
        assert!(read_key_file(&bad).unwrap_err().contains("bad.key"));
        assert!(read_key_file(&dir.join("none.key"))
            .unwrap_err()
            .contains("none.key"));
        std::fs::remove_dir_all(&dir).ok();
    }
}
