//! Mission downloads in progress, so each sees one consistent mission.
//!
//! A download starts with MISSION_REQUEST_LIST (the client learns the count) and reads
//! the items one MISSION_REQUEST_INT at a time. If another client's upload (or a clear)
//! replaces the mission half-way, the items read afterwards used to come from the new
//! mission, so the client held a mission that never existed. PX4 refuses the second
//! transfer as busy; here neither is refused: just before the link changes the stored
//! mission, every download in progress gets a copy of the mission it started on (one
//! shared copy, made only when a change actually meets a download), and reads the rest
//! of its items from it.
//!
//! A download ends with the client's MISSION_ACK, a new MISSION_REQUEST_LIST from it, or
//! [`DOWNLOAD_TIMEOUT_US`] of simulated time without a request from it. At most
//! [`MAX_DOWNLOADS`] are tracked; a new one replaces the least recently active.

use std::sync::Arc;

use crate::autopilot::mission::MissionItem;

use super::transport::Client;

/// [µs sim] a download with no request for this long is over.
pub const DOWNLOAD_TIMEOUT_US: u64 = 5_000_000;
/// Downloads tracked at once (the least recently active is forgotten beyond).
pub const MAX_DOWNLOADS: usize = 8;

struct Download {
    client: Client,
    /// [µs sim] the last request of this download.
    last_us: u64,
    /// The mission as it was when the download started, once the stored one changed.
    snapshot: Option<Arc<[MissionItem]>>,
}

/// The downloads of one vehicle's link.
#[derive(Default)]
pub struct Downloads {
    active: Vec<Download>,
}

impl Downloads {
    /// `client` starts (or restarts) a download at `now_us`.
    pub fn start(&mut self, client: Client, now_us: u64) {
        self.end(&client);
        if self.active.len() >= MAX_DOWNLOADS {
            if let Some((k, _)) = self
                .active
                .iter()
                .enumerate()
                .min_by_key(|(_, d)| d.last_us)
            {
                self.active.swap_remove(k);
            }
        }
        self.active.push(Download {
            client,
            last_us: now_us,
            snapshot: None,
        });
    }

    /// `client` acknowledged (or abandoned) its download.
    pub fn end(&mut self, client: &Client) {
        self.active.retain(|d| d.client != *client);
    }

    /// Call just before the stored mission changes: downloads in progress keep `current`.
    pub fn before_change(&mut self, current: &[MissionItem]) {
        if self.active.iter().all(|d| d.snapshot.is_some()) {
            return;
        }
        let copy: Arc<[MissionItem]> = current.into();
        for d in self.active.iter_mut().filter(|d| d.snapshot.is_none()) {
            d.snapshot = Some(Arc::clone(&copy));
        }
    }

    /// The mission `client` downloads at `now_us`: its snapshot if the stored mission
    /// changed since it started, else `live`.
    pub fn items<'a>(
        &'a mut self,
        client: &Client,
        now_us: u64,
        live: &'a [MissionItem],
    ) -> &'a [MissionItem] {
        match self.active.iter_mut().find(|d| d.client == *client) {
            Some(d) => {
                d.last_us = now_us;
                d.snapshot.as_deref().unwrap_or(live)
            }
            None => live,
        }
    }

    /// Forget downloads silent for [`DOWNLOAD_TIMEOUT_US`].
    pub fn expire(&mut self, now_us: u64) {
        if !self.active.is_empty() {
            self.active
                .retain(|d| now_us < d.last_us.saturating_add(DOWNLOAD_TIMEOUT_US));
        }
    }

    /// Downloads in progress.
    #[cfg(test)]
    pub fn len(&self) -> usize {
        self.active.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::autopilot::mission::MissionFrame;

    fn client(port: u16) -> Client {
        Client {
            chan: 0,
            addr: ([127, 0, 0, 1], port).into(),
            sysid: 255,
            compid: 190,
        }
    }

    fn mission(n: usize, alt_m: f64) -> Vec<MissionItem> {
        (0..n)
            .map(|_| MissionItem {
                command: 16,
                frame: MissionFrame::GlobalRelativeAlt,
                params: [None; 4],
                lat_deg: Some(45.0),
                lon_deg: Some(15.0),
                alt_m: Some(alt_m),
                autocontinue: true,
            })
            .collect()
    }

    #[test]
    fn a_download_keeps_the_mission_it_started_on() {
        let (a, b) = (client(1), client(2));
        let old = mission(6, 10.0);
        let new = mission(300, 20.0);
        let mut d = Downloads::default();
        d.start(a, 0);
        assert_eq!(d.items(&a, 1, &old).len(), 6, "live while nothing changed");
        d.before_change(&old);
        assert_eq!(d.items(&a, 2, &new).len(), 6, "the snapshot after a change");
        assert_eq!(d.items(&a, 2, &new)[5].alt_m, Some(10.0));
        assert_eq!(d.items(&b, 2, &new).len(), 300, "no download: live");
        d.start(a, 3);
        assert_eq!(
            d.items(&a, 3, &new).len(),
            300,
            "a new list sees the new mission"
        );
        d.end(&a);
        assert_eq!(d.len(), 0);
    }

    #[test]
    fn downloads_time_out_and_are_capped() {
        let mut d = Downloads::default();
        for p in 0..(MAX_DOWNLOADS as u16 + 3) {
            d.start(client(p), u64::from(p));
        }
        assert_eq!(d.len(), MAX_DOWNLOADS);
        d.expire(DOWNLOAD_TIMEOUT_US + 5);
        assert_eq!(d.len(), MAX_DOWNLOADS - 3, "silent for 5 s: over");
        d.expire(DOWNLOAD_TIMEOUT_US + 100);
        assert_eq!(d.len(), 0);
    }
}
