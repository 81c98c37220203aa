//! The vehicle's onboard flight logs: one per armed flight (arm to disarm), kept in
//! memory and served over MAVLink's log protocol (`log_transfer`).
//!
//! The store is format-agnostic: an entry is bytes plus metadata. Today the bytes are a
//! MAVLink telemetry log (`.tlog`): before each frame the vehicle sent on its first link,
//! the simulated UTC time in µs as an 8-byte big-endian integer — what pymavlink's
//! `mavutil.mavlink_connection("x.tlog")` reads.
//!
//! Memory is bounded: at most [`MAX_ENTRIES`] logs and [`MAX_TOTAL_BYTES`] over all of
//! them; the oldest logs are dropped to make room, and a flight that alone outgrows the
//! budget stops recording there (the log keeps its first [`MAX_TOTAL_BYTES`]).

use std::collections::VecDeque;

/// At most this many logs are kept (oldest dropped).
pub const MAX_ENTRIES: usize = 32;
/// At most this many bytes over all kept logs and the one being recorded (oldest dropped).
pub const MAX_TOTAL_BYTES: usize = 16 * 1024 * 1024;

/// One finished log.
#[derive(Clone, Debug, PartialEq)]
pub struct LogEntry {
    /// [s since the UNIX epoch] simulated UTC when recording started (0 = unknown).
    pub time_utc_s: u32,
    pub bytes: Vec<u8>,
}

/// The logs of one vehicle and the recording in progress.
#[derive(Debug, Default)]
pub struct LogStore {
    entries: VecDeque<LogEntry>,
    /// The flight being recorded.
    recording: Option<LogEntry>,
    /// [µs since the UNIX epoch] simulated UTC stamped on the next frames.
    utc_us: u64,
    full: bool,
    /// Bytes held by `entries`.
    kept: usize,
}

impl LogStore {
    /// Finished logs, oldest first (MAVLink log id = index).
    pub fn entries(&self) -> &VecDeque<LogEntry> {
        &self.entries
    }

    /// True while a flight is being recorded.
    #[inline]
    pub fn recording(&self) -> bool {
        self.recording.is_some()
    }

    /// Set the time stamped on frames recorded from now on [µs since the UNIX epoch].
    #[inline]
    pub fn set_time(&mut self, utc_us: u64) {
        self.utc_us = utc_us;
    }

    /// Start recording a flight (no-op if one is being recorded).
    pub fn start(&mut self) {
        if self.recording.is_none() {
            self.full = false;
            self.recording = Some(LogEntry {
                time_utc_s: (self.utc_us / 1_000_000).min(u64::from(u32::MAX)) as u32,
                bytes: Vec::with_capacity(64 * 1024),
            });
        }
    }

    /// End the flight: the recording becomes the newest entry.
    pub fn finish(&mut self) {
        if let Some(mut e) = self.recording.take() {
            e.bytes.shrink_to_fit();
            self.kept += e.bytes.len();
            self.entries.push_back(e);
            while self.entries.len() > MAX_ENTRIES {
                self.drop_oldest();
            }
        }
    }

    /// Remove every finished log (LOG_ERASE); a recording in progress carries on.
    pub fn erase(&mut self) {
        self.entries.clear();
        self.kept = 0;
    }

    fn drop_oldest(&mut self) -> bool {
        match self.entries.pop_front() {
            Some(old) => {
                self.kept -= old.bytes.len();
                true
            }
            None => false,
        }
    }

    /// Record one frame sent (stamped with the current time). Returns false once the
    /// recording has hit the memory budget (the frame is not recorded).
    #[inline]
    pub fn record(&mut self, frame: &[u8]) -> bool {
        let Some(rec) = self.recording.as_mut() else {
            return true;
        };
        if self.full {
            return false;
        }
        let need = rec.bytes.len() + 8 + frame.len();
        while need + self.kept > MAX_TOTAL_BYTES {
            if !self.drop_oldest() {
                self.full = true;
                return false;
            }
        }
        let Some(rec) = self.recording.as_mut() else {
            return true;
        };
        rec.bytes.extend_from_slice(&self.utc_us.to_be_bytes());
        rec.bytes.extend_from_slice(frame);
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_only_while_a_flight_runs_with_big_endian_stamps() {
        let mut s = LogStore::default();
        s.set_time(1_700_000_000_000_000);
        s.record(b"before");
        s.start();
        s.record(&[0xfd, 1, 2]);
        s.set_time(1_700_000_000_000_001);
        s.record(&[0xfd, 3]);
        s.finish();
        s.record(b"after");
        assert_eq!(s.entries().len(), 1);
        let e = &s.entries()[0];
        assert_eq!(e.time_utc_s, 1_700_000_000);
        assert_eq!(e.bytes.len(), 8 + 3 + 8 + 2);
        assert_eq!(&e.bytes[0..8], &1_700_000_000_000_000u64.to_be_bytes());
        assert_eq!(&e.bytes[8..11], &[0xfd, 1, 2]);
        assert_eq!(&e.bytes[11..19], &1_700_000_000_000_001u64.to_be_bytes());
    }

    #[test]
    fn entry_count_and_bytes_are_bounded_oldest_first() {
        let mut s = LogStore::default();
        for i in 0..(MAX_ENTRIES + 3) {
            s.set_time(i as u64 * 1_000_000);
            s.start();
            s.record(&[i as u8]);
            s.finish();
        }
        assert_eq!(s.entries().len(), MAX_ENTRIES);
        assert_eq!(s.entries()[0].time_utc_s, 3, "the oldest three dropped");
        // One huge flight: older logs go first, then the recording stops growing.
        let chunk = vec![0u8; 1 << 20];
        s.start();
        let mut n = 0;
        while s.record(&chunk) {
            n += 1;
            assert!(n < 100, "never full");
        }
        s.finish();
        let total: usize = s.entries().iter().map(|e| e.bytes.len()).sum();
        assert!(total <= MAX_TOTAL_BYTES);
        assert_eq!(s.entries().len(), 1, "older logs made room");
    }
}
