//! MAVLink's log protocol over the vehicle's [`LogStore`] (PX4 `mavlink_log_handler`):
//! LOG_REQUEST_LIST → one LOG_ENTRY per log (ids 0.., or one with `num_logs` 0 when
//! there are none); LOG_REQUEST_DATA → LOG_DATA of 90 bytes each from `ofs`, paced at
//! [`BURST`] per poll, the last one shorter (or `count` 0 at and past the end);
//! LOG_REQUEST_END stops a transfer; LOG_ERASE removes every finished log. Unknown ids
//! get a STATUSTEXT and no data.

use mavlink::dialects::common::*;

use super::transport::{Client, Transport};

/// LOG_DATA payload [bytes].
pub const CHUNK: usize = 90;
/// LOG_DATA messages sent per poll (250 Hz of sim time: 1.4 MB/s at 1x).
pub const BURST: usize = 64;

/// A LOG_REQUEST_DATA being served.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Transfer {
    to: Client,
    id: u16,
    next: u32,
    end: u32,
}

/// The log protocol state of one vehicle link.
#[derive(Debug, Default)]
pub struct LogTransfer {
    transfer: Option<Transfer>,
}

impl LogTransfer {
    /// LOG_REQUEST_LIST: entries `start..=end` (clamped to what exists).
    pub fn on_request_list(&mut self, to: &Client, m: &LOG_REQUEST_LIST_DATA, net: &mut Transport) {
        let n = net.logs.entries().len().min(usize::from(u16::MAX)) as u16;
        if n == 0 {
            net.send_to(to, &entry(0, 0, 0, 0));
            return;
        }
        let last = m.end.min(n - 1);
        for id in m.start..=last {
            let e = &net.logs.entries()[usize::from(id)];
            let msg = entry(id, n, e.time_utc_s, e.bytes.len() as u32);
            net.send_to(to, &msg);
        }
        if m.start > last {
            net.send_text_to(
                to,
                4,
                &format!(
                    "Log list: no log {}..{} (have 0..{})",
                    m.start,
                    m.end,
                    n - 1
                ),
            );
        }
    }

    /// LOG_REQUEST_DATA: start (or replace) a transfer.
    pub fn on_request_data(&mut self, to: &Client, m: &LOG_REQUEST_DATA_DATA, net: &mut Transport) {
        let n = net.logs.entries().len();
        let Some(size) = net
            .logs
            .entries()
            .get(usize::from(m.id))
            .map(|e| e.bytes.len() as u32)
        else {
            self.transfer = None;
            net.send_text_to(to, 4, &format!("Log {} not found ({n} logs)", m.id));
            return;
        };
        if m.ofs >= size {
            net.send_to(to, &data(m.id, m.ofs, &[]));
            self.transfer = None;
            return;
        }
        self.transfer = Some(Transfer {
            to: *to,
            id: m.id,
            next: m.ofs,
            end: m.ofs.saturating_add(m.count).min(size),
        });
    }

    /// LOG_REQUEST_END.
    pub fn on_request_end(&mut self) {
        self.transfer = None;
    }

    /// LOG_ERASE: drop every finished log (and any transfer of one).
    pub fn on_erase(&mut self, net: &mut Transport) {
        self.transfer = None;
        net.logs.erase();
    }

    /// Send the next burst of the running transfer.
    pub fn tick(&mut self, net: &mut Transport) {
        let Some(t) = self.transfer.as_mut() else {
            return;
        };
        for _ in 0..BURST {
            if t.next >= t.end {
                break;
            }
            let Some(e) = net.logs.entries().get(usize::from(t.id)) else {
                self.transfer = None;
                return;
            };
            let a = t.next as usize;
            let b = (a + CHUNK).min(t.end as usize).min(e.bytes.len());
            let msg = data(t.id, t.next, &e.bytes[a..b]);
            net.send_to(&t.to, &msg);
            t.next = b as u32;
            if b == a {
                t.next = t.end;
            }
        }
        if t.next >= t.end {
            self.transfer = None;
        }
    }
}

fn entry(id: u16, num_logs: u16, time_utc: u32, size: u32) -> MavMessage {
    MavMessage::LOG_ENTRY(LOG_ENTRY_DATA {
        time_utc,
        size,
        id,
        num_logs,
        last_log_num: num_logs.saturating_sub(1),
    })
}

/// One LOG_DATA: `bytes` (at most [`CHUNK`]) of log `id` at offset `ofs`.
pub fn data(id: u16, ofs: u32, bytes: &[u8]) -> MavMessage {
    let mut d = [0u8; CHUNK];
    d[..bytes.len()].copy_from_slice(bytes);
    MavMessage::LOG_DATA(LOG_DATA_DATA {
        ofs,
        id,
        count: bytes.len() as u8,
        data: d,
    })
}
