//! The link's side of MAVLink 2 signing (see `signing`): the inbound filter every frame
//! passes before it is handled, SETUP_SIGNING, and the key set at start.

use mavlink::dialects::common::SETUP_SIGNING_DATA;

use super::frame::RawFrame;
use super::signing::Reject;
use super::vehicle::VehicleLink;

/// MAV_SEVERITY_WARNING.
const SEVERITY_WARNING: u8 = 4;

impl VehicleLink {
    /// Set the signing key of every link (`--signing-key`); `initial_unix_us` is the
    /// simulated UTC at start [µs since 1970] (0 when unknown). An all-zero key disables.
    pub fn set_signing_key(&mut self, key: [u8; 32], initial_unix_us: u64) {
        let ts = super::signing::timestamp_from_unix_us(initial_unix_us);
        self.net.set_signing_key(key, ts);
    }

    /// True when the frame may be handled: no key on its link, or a valid signature from
    /// a stream whose timestamp grew, or one of the messages allowed unsigned. A dropped
    /// frame is counted (`LinkStats::signing_dropped`); the first drop is reported in a
    /// STATUSTEXT to the ground stations already listening (signed, so they can read it).
    pub(super) fn signing_passes(&mut self, raw: &RawFrame<'_>, chan: usize) -> bool {
        let Some(c) = self.net.channels.get_mut(chan) else {
            return true;
        };
        match c.signing.check(raw.bytes, raw.msgid) {
            Ok(()) => true,
            Err(why) => {
                self.stats.signing_dropped += 1;
                if !self.warned_signing {
                    self.warned_signing = true;
                    let reason = match why {
                        Reject::Unsigned => "unsigned",
                        Reject::BadSignature => "bad signature",
                        Reject::Replay => "replayed or stale timestamp",
                    };
                    let text = format!(
                        "Signing: dropped message {} from {}/{} ({reason})",
                        raw.msgid, raw.sysid, raw.compid
                    );
                    self.net.broadcast_text(SEVERITY_WARNING, &text);
                }
                false
            }
        }
    }

    /// SETUP_SIGNING (256): set this link's key and raise its timestamp to
    /// `initial_timestamp` [10 µs since 2015]. Only reached when the frame passed the
    /// filter, so with a key set only a client holding the key can change it. There is
    /// no acknowledgement in the protocol (PX4 and ArduPilot send none).
    pub(super) fn setup_signing(&mut self, chan: usize, d: &SETUP_SIGNING_DATA) {
        if let Some(c) = self.net.channels.get_mut(chan) {
            c.signing.set_key(d.secret_key, d.initial_timestamp);
            self.warned_signing = false;
        }
    }
}
