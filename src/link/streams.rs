//! Telemetry stream scheduler: one table per channel of (message, interval, next due
//! time), all on the simulated clock. Changed by SET_MESSAGE_INTERVAL and
//! REQUEST_DATA_STREAM.

/// The periodically streamed messages.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stream {
    Heartbeat,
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
    /// Only while orbiting (PX4 streams it at 2 Hz on a normal link when an orbit runs).
    OrbitExecutionStatus,
    /// ArduPilot personality only, off until asked (src/link/ardupilot/messages.rs).
    NavControllerOutput,
    RcChannels,
    Vibration,
    PowerStatus,
}

/// Every stream with its MAVLink message id and default rate [Hz] (PX4 SITL "normal"
/// link profile, slightly trimmed).
/// The ArduPilot-only streams at the end have rate 0 (off until asked).
pub const STREAMS: [(Stream, u32, f64); 21] = [
    (Stream::Heartbeat, 0, 1.0),
    (Stream::SysStatus, 1, 1.0),
    (Stream::Attitude, 30, 10.0),
    (Stream::AttitudeQuaternion, 31, 5.0),
    (Stream::GlobalPositionInt, 33, 5.0),
    (Stream::LocalPositionNed, 32, 5.0),
    (Stream::GpsRawInt, 24, 1.0),
    (Stream::VfrHud, 74, 4.0),
    (Stream::BatteryStatus, 147, 0.5),
    (Stream::ExtendedSysState, 245, 1.0),
    (Stream::HomePosition, 242, 0.5),
    (Stream::Altitude, 141, 1.0),
    (Stream::HighresImu, 105, 1.0),
    (Stream::ServoOutputRaw, 36, 1.0),
    (Stream::SystemTime, 2, 1.0),
    (Stream::MissionCurrent, 42, 1.0),
    (Stream::OrbitExecutionStatus, 360, 2.0),
    (Stream::NavControllerOutput, 62, 0.0),
    (Stream::RcChannels, 65, 0.0),
    (Stream::Vibration, 241, 0.0),
    (Stream::PowerStatus, 125, 0.0),
];

/// Every stream of [`STREAMS`] but HEARTBEAT and the ArduPilot-only ones
/// (REQUEST_DATA_STREAM's "all").
pub const ALL_DATA_STREAMS: [Stream; 16] = {
    let mut out = [Stream::SysStatus; 16];
    let mut i = 1;
    while i < 17 {
        out[i - 1] = STREAMS[i].0;
        i += 1;
    }
    out
};

/// The stream that carries MAVLink message `msgid`.
pub fn stream_of(msgid: u32) -> Option<usize> {
    STREAMS.iter().position(|s| s.1 == msgid)
}

fn default_interval_us(i: usize) -> Option<u64> {
    let hz = STREAMS[i].2;
    (hz > 0.0).then(|| (1e6 / hz).round() as u64)
}

/// Interval [µs] and next due time [µs sim] of every stream on one channel.
#[derive(Clone, Debug)]
pub struct StreamTable {
    interval_us: [Option<u64>; STREAMS.len()],
    next_us: [u64; STREAMS.len()],
}

impl Default for StreamTable {
    fn default() -> Self {
        let mut interval_us = [None; STREAMS.len()];
        for (i, v) in interval_us.iter_mut().enumerate() {
            *v = default_interval_us(i);
        }
        Self {
            interval_us,
            next_us: [0; STREAMS.len()],
        }
    }
}

impl StreamTable {
    /// Default rates with each stream's first send staggered within its interval by a
    /// fixed phase derived from `seed` (the system id and link): many vehicles, and the
    /// streams of one vehicle, do not all fire in the same tick. Deterministic.
    pub fn staggered(seed: u32) -> Self {
        let mut t = Self::default();
        for i in 0..STREAMS.len() {
            if let Some(iv) = t.interval_us[i] {
                // Knuth multiplicative hash of (seed, stream) → fraction of the interval.
                let h = (seed.wrapping_mul(2_654_435_761) ^ (i as u32).wrapping_mul(40_503))
                    .wrapping_mul(2_654_435_761);
                t.next_us[i] = u64::from(h >> 22) * iv / 1024;
            }
        }
        t
    }

    /// Apply SET_MESSAGE_INTERVAL semantics to stream `i`: `interval_us` 0 = default,
    /// −1 = stop, > 0 = that interval. The next message goes out at once.
    pub fn set_interval(&mut self, i: usize, interval_us: f64, now_us: u64) -> bool {
        if i >= STREAMS.len() || !interval_us.is_finite() {
            return false;
        }
        self.interval_us[i] = if interval_us == 0.0 {
            default_interval_us(i)
        } else if interval_us < 0.0 {
            None
        } else {
            Some((interval_us as u64).max(1_000))
        };
        self.next_us[i] = now_us;
        true
    }

    /// Set stream `i` to `hz` (≤ 0 stops it).
    pub fn set_rate_hz(&mut self, i: usize, hz: f64, now_us: u64) {
        if i < STREAMS.len() {
            self.interval_us[i] = (hz > 0.0).then(|| (1e6 / hz).max(1_000.0) as u64);
            self.next_us[i] = now_us;
        }
    }

    /// Current interval of stream `i` [µs], `None` = off.
    pub fn interval_us(&self, i: usize) -> Option<u64> {
        self.interval_us.get(i).copied().flatten()
    }

    /// Whether stream `i` is due at `now_us`; if so, schedules its next send.
    #[inline]
    pub fn take_due(&mut self, i: usize, now_us: u64) -> bool {
        let Some(iv) = self.interval_us[i] else {
            return false;
        };
        if now_us < self.next_us[i] {
            return false;
        }
        let next = self.next_us[i] + iv;
        // Fell behind by more than one interval (e.g. a clock jump): restart from now.
        self.next_us[i] = if next <= now_us { now_us + iv } else { next };
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates_hold_on_the_sim_clock() {
        let mut t = StreamTable::default();
        let hb = stream_of(0).unwrap();
        let att = stream_of(30).unwrap();
        let (mut n_hb, mut n_att) = (0, 0);
        // 10 s of sim time in 4 ms ticks.
        for k in 0..2500u64 {
            let now = k * 4_000;
            n_hb += usize::from(t.take_due(hb, now));
            n_att += usize::from(t.take_due(att, now));
        }
        assert_eq!(n_hb, 10);
        assert_eq!(n_att, 100);
    }

    #[test]
    fn staggered_phases_keep_rates_and_spread_first_sends() {
        let mut t = StreamTable::staggered(7);
        let mut first = Vec::new();
        let mut n = [0usize; STREAMS.len()];
        for k in 1..=2500u64 {
            let now = k * 4_000;
            for (i, c) in n.iter_mut().enumerate() {
                if t.take_due(i, now) {
                    if *c == 0 {
                        first.push(now);
                    }
                    *c += 1;
                }
            }
        }
        assert_eq!(n[0], 10, "heartbeat still 1 Hz over 10 s");
        assert_eq!(n[stream_of(30).unwrap()], 100);
        first.sort_unstable();
        first.dedup();
        assert!(
            first.len() >= 12,
            "first sends spread over {} ticks",
            first.len()
        );
        // Another vehicle gets other phases.
        let o = StreamTable::staggered(8);
        assert_ne!(o.next_us, StreamTable::staggered(7).next_us);
    }

    #[test]
    fn set_interval_default_stop_and_value() {
        let mut t = StreamTable::default();
        let i = stream_of(245).unwrap();
        assert!(t.set_interval(i, 200_000.0, 0));
        assert_eq!(t.interval_us(i), Some(200_000));
        assert!(t.set_interval(i, -1.0, 0));
        assert_eq!(t.interval_us(i), None);
        assert!(t.set_interval(i, 0.0, 0));
        assert_eq!(t.interval_us(i), Some(1_000_000));
        assert!(!t.set_interval(i, f64::NAN, 0));
    }
}
