//! Inbound datagrams waiting for the simulation thread: one queue per sender, served
//! round-robin under a work budget that refills with simulated time.
//!
//! Why: a flood (20 clients sending COMMAND_LONG as fast as they can) used to be handled
//! in full on the simulation thread, so the simulated clock stalled (3.8 s of sim time in
//! 20.6 s of wall time at `--speedup 1`) and heartbeats to a quiet ground station had
//! 13 s gaps. PX4's flight loop keeps its time whatever MAVLink receives; here inbound
//! work is bounded instead:
//!
//! - **Budget**: at most [`FRAMES_PER_SIM_S`] frames per simulated second are handled,
//!   with bursts up to [`BURST_FRAMES`]. A datagram is handled whole; its frames beyond
//!   the first are charged afterwards (the budget may go negative, the debt is repaid
//!   before the next datagram is handled).
//! - **Fairness**: each sender (link, address) has its own queue and the queues are
//!   served one datagram at a time in turn, so a quiet ground station waits behind at
//!   most one datagram of each flooder, not behind their whole backlog.
//! - **Caps** (nothing grows without bound): a sender's queue holds at most
//!   [`PEER_QUEUE_DATAGRAMS`] datagrams and [`PEER_QUEUE_BYTES`] bytes — beyond that its
//!   **oldest** datagram is dropped; at most [`MAX_SENDERS`] senders have a backlog at
//!   once — a new sender beyond that evicts the **longest** backlog (the heaviest
//!   flooder, never a quiet client with one datagram queued). Every drop is counted
//!   ([`InboxStats`]).
//!
//! Everything here runs on the simulation thread; the receive tasks' own cap (bytes in
//! flight to this thread) is in `transport`.

use std::collections::VecDeque;
use std::net::SocketAddr;

use super::transport::Datagram;

/// Frames handled per simulated second at most (sustained).
pub const FRAMES_PER_SIM_S: u64 = 5_000;
/// Frames that may be handled at once after a quiet spell.
pub const BURST_FRAMES: i64 = 500;
/// Datagrams queued per sender at most (the oldest is dropped beyond).
pub const PEER_QUEUE_DATAGRAMS: usize = 64;
/// Bytes queued per sender at most (the oldest datagrams are dropped beyond).
pub const PEER_QUEUE_BYTES: usize = 256 * 1024;
/// Senders with a backlog at most (a new one evicts the longest backlog).
pub const MAX_SENDERS: usize = 32;

/// Counters of the inbox.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct InboxStats {
    /// Datagrams dropped because their sender's queue was full (oldest first).
    pub dropped_queue_full: u64,
    /// Datagrams dropped with a sender's whole backlog to make room for a new sender.
    pub dropped_evicted: u64,
    /// Largest number of datagrams queued at once.
    pub max_queued: usize,
}

struct SenderQueue {
    chan: usize,
    from: SocketAddr,
    q: VecDeque<Datagram>,
    bytes: usize,
}

/// Per-sender queues and the work budget.
pub struct Inbox {
    senders: Vec<SenderQueue>,
    /// Round-robin position in `senders`.
    next: usize,
    queued: usize,
    /// Frames that may still be handled (negative: debt).
    tokens: i64,
    /// [µs sim] when `tokens` was last refilled; `None` before the first poll.
    refilled_us: Option<u64>,
    /// Sub-frame remainder of the refill [frames × µs], so no simulated time is lost.
    carry: u64,
    pub stats: InboxStats,
}

impl Default for Inbox {
    fn default() -> Self {
        Self {
            senders: Vec::new(),
            next: 0,
            queued: 0,
            tokens: BURST_FRAMES,
            refilled_us: None,
            carry: 0,
            stats: InboxStats::default(),
        }
    }
}

impl Inbox {
    /// True when no datagram waits.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.queued == 0
    }

    /// Datagrams waiting.
    pub fn len(&self) -> usize {
        self.queued
    }

    /// Queue `d` behind its sender's earlier datagrams, applying the caps.
    pub fn push(&mut self, d: Datagram) {
        let k = match self
            .senders
            .iter()
            .position(|s| s.chan == d.chan && s.from == d.from)
        {
            Some(k) => k,
            None => {
                if self.senders.len() >= MAX_SENDERS {
                    self.evict_longest();
                }
                self.senders.push(SenderQueue {
                    chan: d.chan,
                    from: d.from,
                    q: VecDeque::new(),
                    bytes: 0,
                });
                self.senders.len() - 1
            }
        };
        let s = &mut self.senders[k];
        s.bytes += d.bytes.len();
        s.q.push_back(d);
        self.queued += 1;
        while s.q.len() > PEER_QUEUE_DATAGRAMS || (s.bytes > PEER_QUEUE_BYTES && s.q.len() > 1) {
            if let Some(old) = s.q.pop_front() {
                s.bytes -= old.bytes.len();
                self.queued -= 1;
                self.stats.dropped_queue_full += 1;
            }
        }
        self.stats.max_queued = self.stats.max_queued.max(self.queued);
    }

    fn evict_longest(&mut self) {
        let Some((k, _)) = self
            .senders
            .iter()
            .enumerate()
            .max_by_key(|(_, s)| s.q.len())
        else {
            return;
        };
        let s = self.senders.remove(k);
        self.queued -= s.q.len();
        self.stats.dropped_evicted += s.q.len() as u64;
        if self.next > k {
            self.next -= 1;
        }
    }

    /// Refill the budget for simulated time `now_us` [µs].
    fn refill(&mut self, now_us: u64) {
        let last = *self.refilled_us.get_or_insert(now_us);
        if now_us <= last {
            return;
        }
        self.refilled_us = Some(now_us);
        let total = (now_us - last)
            .saturating_mul(FRAMES_PER_SIM_S)
            .saturating_add(self.carry);
        let add = total / 1_000_000;
        self.carry = total % 1_000_000;
        self.tokens = self
            .tokens
            .saturating_add(i64::try_from(add).unwrap_or(i64::MAX))
            .min(BURST_FRAMES);
        if self.tokens == BURST_FRAMES {
            self.carry = 0;
        }
    }

    /// The next datagram to handle at simulated time `now_us`, if the budget allows:
    /// the next sender in turn gives its oldest datagram. Charges one frame.
    pub fn pop(&mut self, now_us: u64) -> Option<Datagram> {
        self.refill(now_us);
        if self.tokens <= 0 || self.senders.is_empty() {
            return None;
        }
        if self.next >= self.senders.len() {
            self.next = 0;
        }
        let k = self.next;
        let s = &mut self.senders[k];
        let d = s.q.pop_front()?;
        s.bytes -= d.bytes.len();
        self.queued -= 1;
        if s.q.is_empty() {
            self.senders.remove(k);
        } else {
            self.next = k + 1;
        }
        self.tokens -= 1;
        Some(d)
    }

    /// Charge `frames` more frames (those of a datagram beyond its first).
    pub fn charge(&mut self, frames: u64) {
        self.tokens = self
            .tokens
            .saturating_sub(i64::try_from(frames).unwrap_or(i64::MAX));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Instant;

    fn dg(port: u16, tag: u8, len: usize) -> Datagram {
        let mut bytes = vec![0u8; len.max(1)];
        bytes[0] = tag;
        Datagram {
            chan: 0,
            from: ([127, 0, 0, 1], port).into(),
            at: Instant::now(),
            bytes,
        }
    }

    #[test]
    fn senders_are_served_in_turn_not_in_arrival_order() {
        let mut ib = Inbox::default();
        for i in 0..10 {
            ib.push(dg(1000, i, 10)); // a flooder's backlog
        }
        ib.push(dg(2000, 99, 10)); // the quiet ground station, last to arrive
        let first: Vec<(u16, u8)> = (0..3)
            .map(|_| {
                let d = ib.pop(0).expect("budget");
                (d.from.port(), d.bytes[0])
            })
            .collect();
        assert_eq!(first, vec![(1000, 0), (2000, 99), (1000, 1)]);
        assert_eq!(ib.len(), 8);
    }

    #[test]
    fn a_full_sender_queue_drops_its_oldest_and_counts() {
        let mut ib = Inbox::default();
        for i in 0..(PEER_QUEUE_DATAGRAMS + 6) {
            ib.push(dg(1000, i as u8, 10));
        }
        assert_eq!(ib.len(), PEER_QUEUE_DATAGRAMS);
        assert_eq!(ib.stats.dropped_queue_full, 6);
        assert_eq!(ib.pop(0).expect("budget").bytes[0], 6, "oldest six dropped");
        // Bytes: four 100 KiB datagrams keep the newest two (≤ 256 KiB).
        let mut ib = Inbox::default();
        for i in 0..4 {
            ib.push(dg(1000, i, 100 * 1024));
        }
        assert_eq!(ib.len(), 2);
        assert_eq!(ib.pop(0).expect("budget").bytes[0], 2);
    }

    #[test]
    fn too_many_senders_evict_the_longest_backlog() {
        let mut ib = Inbox::default();
        for i in 0..5 {
            ib.push(dg(1000, i, 10)); // the heaviest
        }
        for p in 1..MAX_SENDERS as u16 {
            ib.push(dg(2000 + p, 0, 10));
        }
        ib.push(dg(9000, 7, 10)); // one sender too many
        assert_eq!(ib.stats.dropped_evicted, 5);
        assert_eq!(ib.len(), MAX_SENDERS);
        let mut ports: Vec<u16> = std::iter::from_fn(|| ib.pop(0).map(|d| d.from.port())).collect();
        ports.sort_unstable();
        assert!(!ports.contains(&1000) && ports.contains(&9000), "{ports:?}");
    }

    #[test]
    fn the_budget_refills_with_simulated_time_only() {
        let mut ib = Inbox::default();
        for i in 0..2_000u32 {
            ib.push(dg(1000 + (i % 20) as u16, 0, 10));
        }
        let mut handled = 0;
        while ib.pop(0).is_some() {
            handled += 1;
        }
        assert_eq!(
            handled, BURST_FRAMES,
            "a burst, then nothing at the same instant"
        );
        // 10 ms of simulated time: 1 % of the per-second budget.
        let r = (FRAMES_PER_SIM_S / 100) as i64;
        let mut more = 0;
        while ib.pop(10_000).is_some() {
            more += 1;
        }
        assert_eq!(more, r);
        // A datagram of many frames is charged for all of them: debt first.
        ib.charge(2 * r as u64);
        assert!(ib.pop(20_000).is_none(), "r earned, 2r owed");
        assert!(ib.pop(30_000).is_none(), "debt repaid, nothing earned yet");
        assert!(ib.pop(40_000).is_some());
    }

    #[test]
    fn random_traffic_keeps_every_cap_and_the_counts_add_up() {
        // Seeded xorshift: up to 40 senders, random sizes, pushes and pops at advancing times.
        let mut x = 0x2545_F491_4F6C_DD1Du64;
        let mut rnd = |n: u64| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x % n
        };
        let mut ib = Inbox::default();
        let (mut pushed, mut popped, mut now) = (0u64, 0u64, 0u64);
        for step in 0..50_000 {
            // First 20 senders (queues fill up), then 40 (more than MAX_SENDERS).
            let senders = if step < 25_000 { 20 } else { 40 };
            if rnd(3) > 0 {
                let len = if rnd(50) == 0 {
                    60_000
                } else {
                    1 + rnd(300) as usize
                };
                ib.push(dg(1000 + rnd(senders) as u16, 0, len));
                pushed += 1;
            } else {
                now += rnd(400);
                while ib.pop(now).is_some() {
                    popped += 1;
                    if rnd(10) == 0 {
                        ib.charge(rnd(30));
                    }
                }
            }
            assert!(ib.senders.len() <= MAX_SENDERS);
            for s in &ib.senders {
                assert!(!s.q.is_empty() && s.q.len() <= PEER_QUEUE_DATAGRAMS);
                assert!(s.bytes <= PEER_QUEUE_BYTES || s.q.len() == 1);
                assert_eq!(s.bytes, s.q.iter().map(|d| d.bytes.len()).sum::<usize>());
            }
            assert_eq!(
                ib.queued,
                ib.senders.iter().map(|s| s.q.len()).sum::<usize>()
            );
            assert!(ib.tokens <= BURST_FRAMES);
            let dropped = ib.stats.dropped_queue_full + ib.stats.dropped_evicted;
            assert_eq!(pushed, popped + dropped + ib.queued as u64);
        }
        let s = ib.stats;
        assert!(
            popped > 0 && s.dropped_evicted > 0 && s.dropped_queue_full > 0,
            "{popped} {s:?}"
        );
    }
}
