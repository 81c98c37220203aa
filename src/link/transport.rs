//! UDP transport: one socket per `--link`, a tokio receive task per socket that queues
//! datagrams, and non-blocking sends from the simulation thread.
//!
//! Each socket is a non-blocking `std::net::UdpSocket` shared (`Arc`) between the link,
//! which calls `send_to` on it from the simulation thread (a full socket buffer drops
//! the datagram and counts it, it never blocks the sim), and a tokio task that waits for
//! it to become readable and queues what arrives.
//!
//! Limits (see also `inbox`): whole datagrams are read (up to [`MAX_DATAGRAM`] bytes);
//! at most [`MAX_IN_FLIGHT_BYTES`] received bytes wait for the simulation thread to take
//! them (newer datagrams are dropped and counted beyond that); at most [`MAX_PEERS`]
//! peers per socket receive telemetry (a new one replaces the longest-silent, counted).
//! A peer is never forgotten for being silent: like PX4, telemetry keeps going to the
//! last addresses heard from, so a listen-only client keeps receiving it.

use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{mpsc, Arc, OnceLock};
use std::time::Instant;

use mavlink::dialects::common::MavMessage;
use mavlink::Message;

use super::flight_log::LogStore;
use super::inbox::{Inbox, InboxStats};
use super::tcp::TcpChannel;
use super::LinkSpec;
use super::{frame, telemetry};

/// At most this many peers per socket; the longest-silent one is replaced.
pub const MAX_PEERS: usize = 8;
/// [bytes] the largest UDP payload over IPv4 (65,535 − 8 UDP − 20 IP header bytes).
pub const MAX_DATAGRAM: usize = 65_507;
/// [bytes] received but not yet taken by the simulation thread, at most.
pub const MAX_IN_FLIGHT_BYTES: usize = 4 * 1024 * 1024;

/// Queue `d` for the simulation thread unless [`MAX_IN_FLIGHT_BYTES`] are already
/// waiting (then it is dropped and counted). False when the link is gone.
/// Link id carried in our signatures: the channel index (as the C library's channel).
fn link_id(chan: usize) -> u8 {
    chan.min(usize::from(u8::MAX)) as u8
}

/// Sign an encoded frame when the link has a key (MAVLink 2 only).
fn sign(s: &mut super::signing::LinkSigning, raw: &mut mavlink::MAVLinkV2MessageRaw, chan: usize) {
    if !s.enabled() {
        return;
    }
    let len = raw.raw_bytes().len();
    let extra = MavMessage::extra_crc(raw.message_id());
    s.sign(raw.as_mut_slice(), len, link_id(chan), extra);
}

pub(super) fn enqueue(tx: &mpsc::Sender<Datagram>, waker: &Waker, d: Datagram) -> bool {
    let n = d.bytes.len();
    if waker.in_flight.load(Ordering::Acquire) + n > MAX_IN_FLIGHT_BYTES {
        waker.dropped.fetch_add(1, Ordering::Relaxed);
        return true;
    }
    waker.in_flight.fetch_add(n, Ordering::AcqRel);
    tx.send(d).is_ok()
}

/// Start the task that receives datagrams on `socket` and queues them for `poll`.
///
/// On Unix the task waits on the socket's own descriptor (`AsyncFd`), so one file
/// descriptor per link serves both directions (1000 vehicles × 2 links = 2000 fds).
#[cfg(unix)]
fn spawn_receiver(
    rt: &tokio::runtime::Handle,
    chan: usize,
    socket: Arc<UdpSocket>,
    tx: mpsc::Sender<Datagram>,
    waker: Waker,
) -> std::io::Result<tokio::task::JoinHandle<()>> {
    let fd = tokio::io::unix::AsyncFd::with_interest(socket, tokio::io::Interest::READABLE)?;
    Ok(rt.spawn(async move {
        let mut buf = vec![0u8; MAX_DATAGRAM];
        loop {
            let Ok(mut guard) = fd.readable().await else {
                return;
            };
            loop {
                match guard.try_io(|s| s.get_ref().recv_from(&mut buf)) {
                    Ok(Ok((n, from))) => {
                        let d = Datagram {
                            chan,
                            from,
                            at: Instant::now(),
                            bytes: buf[..n].to_vec(),
                        };
                        if !enqueue(&tx, &waker, d) {
                            return; // the link is gone
                        }
                    }
                    // ICMP errors and the like: keep listening.
                    Ok(Err(_)) => {}
                    // Drained: wake the simulation thread, wait for readiness again.
                    Err(_would_block) => break,
                }
            }
            wake(&waker);
        }
    }))
}

/// Elsewhere: a cloned descriptor handed to tokio for receiving.
#[cfg(not(unix))]
fn spawn_receiver(
    rt: &tokio::runtime::Handle,
    chan: usize,
    socket: Arc<UdpSocket>,
    tx: mpsc::Sender<Datagram>,
    waker: Waker,
) -> std::io::Result<tokio::task::JoinHandle<()>> {
    let recv = tokio::net::UdpSocket::from_std(socket.try_clone()?)?;
    Ok(rt.spawn(async move {
        let mut buf = vec![0u8; MAX_DATAGRAM];
        loop {
            match recv.recv_from(&mut buf).await {
                Ok((n, from)) => {
                    let d = Datagram {
                        chan,
                        from,
                        at: Instant::now(),
                        bytes: buf[..n].to_vec(),
                    };
                    if !enqueue(&tx, &waker, d) {
                        return;
                    }
                    wake(&waker);
                }
                Err(_) => tokio::time::sleep(std::time::Duration::from_millis(10)).await,
            }
        }
    }))
}

/// Shared by a transport and its receive tasks: a "datagram queued" flag (so the
/// simulation thread can check for input with one atomic load per step) and the thread
/// to unpark (set once, by the simulation thread that owns the link, see
/// [`Transport::set_waker`]).
#[derive(Default)]
pub(super) struct WakerState {
    pending: AtomicBool,
    thread: OnceLock<std::thread::Thread>,
    /// [bytes] queued by the receive tasks and not yet taken by the simulation thread.
    in_flight: AtomicUsize,
    /// Datagrams dropped because [`MAX_IN_FLIGHT_BYTES`] were waiting.
    dropped: AtomicU64,
}

pub(super) type Waker = Arc<WakerState>;

/// Call after queuing datagrams: flag them, then unpark the simulation thread — once
/// per flag raise, so a flood does not wake it thousands of times a second (it drains
/// everything queued when it lowers the flag, see [`Transport::has_pending`]).
pub(super) fn wake(waker: &Waker) {
    if !waker.pending.swap(true, Ordering::AcqRel) {
        if let Some(t) = waker.thread.get() {
            t.unpark();
        }
    }
}

/// One datagram received on socket `chan`.
pub struct Datagram {
    pub chan: usize,
    pub from: SocketAddr,
    pub at: Instant,
    pub bytes: Vec<u8>,
}

/// Who sent a request, so the answer goes back to it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Client {
    /// Index of the socket it spoke on.
    pub chan: usize,
    pub addr: SocketAddr,
    pub sysid: u8,
    pub compid: u8,
}

struct Peer {
    addr: SocketAddr,
    last_heard: Instant,
}

/// What carries a channel's frames.
enum Io {
    /// Shared with the receive task; sends go straight through it (non-blocking).
    Udp(Arc<UdpSocket>),
    /// `tcpin`/`tcpout`: its connections are its peers (see `tcp`).
    Tcp(TcpChannel),
}

impl Io {
    /// Send one frame to `addr` (a UDP peer or a TCP connection); false if dropped.
    fn send(&self, bytes: &[u8], addr: SocketAddr) -> bool {
        match self {
            Io::Udp(s) => s.send_to(bytes, addr).is_ok(),
            Io::Tcp(t) => t.send(bytes, Some(addr)).1 == 0,
        }
    }
}

/// One socket and the peers it sends telemetry to.
pub struct Channel {
    io: Io,
    /// `udpout`: the fixed destination, always sent to.
    fixed: Option<SocketAddr>,
    /// Peers that have spoken (udpin; for udpout also any other replying address).
    peers: Vec<Peer>,
    /// MAVLink sequence number on this channel.
    seq: u8,
    /// MAVLink 2 signing of this link (key, timestamp, inbound streams).
    pub signing: super::signing::LinkSigning,
}

impl Channel {
    /// True when anyone would receive telemetry on this channel.
    pub fn has_peers(&self) -> bool {
        self.fixed.is_some() || !self.peers.is_empty() || self.tcp_peers() > 0
    }

    fn tcp_peers(&self) -> usize {
        match &self.io {
            Io::Tcp(t) => t.peer_count(),
            Io::Udp(_) => 0,
        }
    }
}

/// Counters kept by the transport.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TxStats {
    pub sent: u64,
    pub send_dropped: u64,
    /// Peers forgotten because a socket had [`MAX_PEERS`] already.
    pub peers_replaced: u64,
}

/// The sockets of one vehicle.
pub struct Transport {
    pub sysid: u8,
    pub channels: Vec<Channel>,
    rx: mpsc::Receiver<Datagram>,
    /// Datagrams taken off `rx`, waiting their turn (per-sender queues, work budget).
    inbox: Inbox,
    waker: Waker,
    tasks: Vec<tokio::task::JoinHandle<()>>,
    pub stats: TxStats,
    /// `id` of the last chunked STATUSTEXT (1.., wrapping past 0).
    text_id: u16,
    /// The flight logs: every frame sent on channel 0 is recorded while a flight is.
    pub logs: LogStore,
}

impl Drop for Transport {
    fn drop(&mut self) {
        for t in &self.tasks {
            t.abort();
        }
    }
}

impl Transport {
    /// Open every link's socket and start its receive task on `rt`.
    pub fn open(
        sysid: u8,
        links: &[LinkSpec],
        rt: &tokio::runtime::Handle,
    ) -> std::io::Result<Self> {
        let (tx, rx) = mpsc::channel();
        let waker: Waker = Arc::new(WakerState::default());
        let mut channels = Vec::with_capacity(links.len());
        let mut tasks = Vec::with_capacity(links.len());
        let _guard = rt.enter();
        for (chan, spec) in links.iter().enumerate() {
            let tcp = match *spec {
                LinkSpec::TcpIn(addr) => Some(TcpChannel::listen(
                    addr,
                    rt,
                    chan,
                    tx.clone(),
                    Arc::clone(&waker),
                )?),
                LinkSpec::TcpOut(addr) => Some(TcpChannel::connect(
                    addr,
                    rt,
                    chan,
                    tx.clone(),
                    Arc::clone(&waker),
                )),
                _ => None,
            };
            if let Some(t) = tcp {
                channels.push(Channel {
                    io: Io::Tcp(t),
                    fixed: None,
                    peers: Vec::new(),
                    seq: 0,
                    signing: Default::default(),
                });
                continue;
            }
            let (socket, fixed) = match *spec {
                LinkSpec::UdpOut(peer) => {
                    let local: SocketAddr = if peer.is_ipv4() {
                        if peer.ip().is_loopback() {
                            ([127, 0, 0, 1], 0).into()
                        } else {
                            ([0, 0, 0, 0], 0).into()
                        }
                    } else {
                        (std::net::Ipv6Addr::UNSPECIFIED, 0).into()
                    };
                    (UdpSocket::bind(local)?, Some(peer))
                }
                LinkSpec::UdpIn(addr) => (UdpSocket::bind(addr)?, None),
                LinkSpec::TcpIn(_) | LinkSpec::TcpOut(_) => unreachable!("opened above"),
            };
            socket.set_nonblocking(true)?;
            let socket = Arc::new(socket);
            tasks.push(spawn_receiver(
                rt,
                chan,
                Arc::clone(&socket),
                tx.clone(),
                Arc::clone(&waker),
            )?);
            channels.push(Channel {
                io: Io::Udp(socket),
                fixed,
                peers: Vec::new(),
                seq: 0,
                signing: Default::default(),
            });
        }
        Ok(Self {
            sysid,
            channels,
            rx,
            inbox: Inbox::default(),
            waker,
            tasks,
            stats: TxStats::default(),
            text_id: 0,
            logs: LogStore::default(),
        })
    }

    /// The local address of channel `chan` (tests and logs).
    pub fn local_addr(&self, chan: usize) -> Option<SocketAddr> {
        match &self.channels.get(chan)?.io {
            Io::Udp(s) => s.local_addr().ok(),
            Io::Tcp(t) => t.local_addr(),
        }
    }

    /// Move everything the receive tasks queued into the inbox.
    fn drain_rx(&mut self) {
        while let Ok(d) = self.rx.try_recv() {
            self.waker
                .in_flight
                .fetch_sub(d.bytes.len(), Ordering::AcqRel);
            self.inbox.push(d);
        }
    }

    /// The next datagram to handle at simulated time `now_us` [µs], if any and if the
    /// inbound work budget allows (see `inbox`); never blocks. After handling it, the
    /// caller charges its frames beyond the first with [`Transport::charge`].
    pub fn next_datagram(&mut self, now_us: u64) -> Option<Datagram> {
        if self.waker.pending.swap(false, Ordering::AcqRel) {
            self.drain_rx();
        }
        self.inbox.pop(now_us)
    }

    /// Charge `frames` more inbound frames to the work budget.
    pub fn charge(&mut self, frames: u64) {
        self.inbox.charge(frames);
    }

    /// True when a datagram is queued; never blocks. Cheap (one atomic load) while
    /// nothing has arrived. Lowering the flag moves every queued datagram into the inbox
    /// first, so a datagram that arrives later raises it (and wakes the owner) again.
    pub fn has_pending(&mut self) -> bool {
        if self.waker.pending.load(Ordering::Acquire) {
            self.waker.pending.store(false, Ordering::Release);
            self.drain_rx();
        }
        !self.inbox.is_empty()
    }

    /// Datagrams waiting in the inbox.
    pub fn rx_queued(&self) -> usize {
        self.inbox.len()
    }

    /// Inbound drops and queue depth: the inbox's counters, plus datagrams dropped
    /// before reaching it.
    pub fn rx_stats(&self) -> (InboxStats, u64) {
        (self.inbox.stats, self.waker.dropped.load(Ordering::Relaxed))
    }

    /// Unpark `thread` whenever a datagram is queued from now on (the first call wins).
    pub fn set_waker(&self, thread: std::thread::Thread) {
        let _ = self.waker.thread.set(thread);
    }

    /// Remember that `addr` spoke on `chan` (it will receive telemetry).
    pub fn heard(&mut self, chan: usize, addr: SocketAddr, at: Instant) {
        let Some(c) = self.channels.get_mut(chan) else {
            return;
        };
        if c.fixed == Some(addr) || matches!(c.io, Io::Tcp(_)) {
            return; // TCP: connected clients are the peers
        }
        if let Some(p) = c.peers.iter_mut().find(|p| p.addr == addr) {
            p.last_heard = at;
            return;
        }
        if c.peers.len() >= MAX_PEERS {
            if let Some((i, _)) = c.peers.iter().enumerate().min_by_key(|(_, p)| p.last_heard) {
                c.peers.swap_remove(i);
                self.stats.peers_replaced += 1;
            }
        }
        c.peers.push(Peer {
            addr,
            last_heard: at,
        });
    }

    /// Number of peers currently receiving telemetry, over all channels.
    pub fn peer_count(&self) -> usize {
        self.channels
            .iter()
            .map(|c| c.peers.len() + usize::from(c.fixed.is_some()) + c.tcp_peers())
            .sum()
    }

    /// Send `msg` to one client.
    pub fn send_to(&mut self, to: &Client, msg: &MavMessage) {
        let sysid = self.sysid;
        let Some(c) = self.channels.get_mut(to.chan) else {
            return;
        };
        let mut raw = frame::encode(sysid, c.seq, msg);
        c.seq = c.seq.wrapping_add(1);
        sign(&mut c.signing, &mut raw, to.chan);
        let ok = c.io.send(raw.raw_bytes(), to.addr);
        self.count(ok);
        if to.chan == 0 {
            self.logs.record(raw.raw_bytes());
        }
    }

    /// Send already-encoded bytes to one client (the sequence byte is the caller's).
    pub fn send_raw_to(&mut self, to: &Client, bytes: &[u8]) {
        let Some(c) = self.channels.get_mut(to.chan) else {
            return;
        };
        c.seq = c.seq.wrapping_add(1);
        // Frames encoded elsewhere (raw COMMAND_ACKs) are signed here when the link has a key.
        let mut buf = [0u8; 280];
        let bytes = if c.signing.enabled()
            && bytes.len() >= 12
            && bytes.len() + super::signing::SIGNATURE_LEN <= buf.len()
        {
            buf[..bytes.len()].copy_from_slice(bytes);
            let msgid = u32::from_le_bytes([bytes[7], bytes[8], bytes[9], 0]);
            let extra = MavMessage::extra_crc(msgid);
            let n = c
                .signing
                .sign(&mut buf, bytes.len(), link_id(to.chan), extra);
            &buf[..n]
        } else {
            bytes
        };
        let ok = c.io.send(bytes, to.addr);
        self.count(ok);
    }

    /// Next sequence number on `chan` (for [`Transport::send_raw_to`]).
    pub fn seq(&self, chan: usize) -> u8 {
        self.channels.get(chan).map_or(0, |c| c.seq)
    }

    /// Send `msg` to every peer of channel `chan`.
    pub fn send_chan(&mut self, chan: usize, msg: &MavMessage) {
        let sysid = self.sysid;
        let Some(c) = self.channels.get_mut(chan) else {
            return;
        };
        if !c.has_peers() {
            return;
        }
        let mut raw = frame::encode(sysid, c.seq, msg);
        c.seq = c.seq.wrapping_add(1);
        sign(&mut c.signing, &mut raw, chan);
        let bytes = raw.raw_bytes();
        let (mut sent, mut dropped) = match &c.io {
            Io::Tcp(t) => t.send(bytes, None),
            Io::Udp(_) => (0, 0),
        };
        for addr in c
            .fixed
            .iter()
            .copied()
            .chain(c.peers.iter().map(|p| p.addr))
        {
            if c.io.send(bytes, addr) {
                sent += 1;
            } else {
                dropped += 1;
            }
        }
        self.stats.sent += sent;
        self.stats.send_dropped += dropped;
        if chan == 0 {
            self.logs.record(bytes);
        }
    }

    /// Set or clear (all-zero key) the signing key of every link (`--signing-key`).
    pub fn set_signing_key(&mut self, key: [u8; 32], initial_timestamp: u64) {
        for c in &mut self.channels {
            c.signing.set_key(key, initial_timestamp);
        }
    }

    /// Keep every link's signing timestamp at least simulated UTC `unix_us` [µs].
    pub fn observe_clock(&mut self, unix_us: u64) {
        let ts = super::signing::timestamp_from_unix_us(unix_us);
        for c in &mut self.channels {
            c.signing.observe_clock(ts);
        }
    }

    /// Send `msg` to every peer of every channel.
    /// STATUSTEXT `text` to one client, in MAVLink 2 chunks when longer than 50 bytes
    /// ([`telemetry::statustext_chunks`]).
    pub fn send_text_to(&mut self, to: &Client, severity: u8, text: &str) {
        for m in self.text_chunks(severity, text) {
            self.send_to(to, &m);
        }
    }

    /// STATUSTEXT `text` to every peer of every channel, chunked as [`Self::send_text_to`].
    pub fn broadcast_text(&mut self, severity: u8, text: &str) {
        for m in self.text_chunks(severity, text) {
            self.broadcast(&m);
        }
    }

    fn text_chunks(&mut self, severity: u8, text: &str) -> Vec<MavMessage> {
        if text.len() > telemetry::STATUSTEXT_LEN {
            self.text_id = self.text_id.wrapping_add(1).max(1);
        }
        telemetry::statustext_chunks(severity, text, self.text_id)
    }

    pub fn broadcast(&mut self, msg: &MavMessage) {
        for chan in 0..self.channels.len() {
            self.send_chan(chan, msg);
        }
    }

    fn count(&mut self, ok: bool) {
        if ok {
            self.stats.sent += 1;
        } else {
            self.stats.send_dropped += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn a_queued_datagram_flags_pending_and_unparks_the_owner() {
        let rt = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .enable_all()
            .build()
            .expect("runtime");
        let mut t = Transport::open(
            1,
            &[LinkSpec::UdpIn(([127, 0, 0, 1], 0).into())],
            rt.handle(),
        )
        .expect("open");
        t.set_waker(std::thread::current());
        assert!(!t.has_pending(), "nothing sent yet");
        let to = t.local_addr(0).expect("bound");
        let client = UdpSocket::bind("127.0.0.1:0").expect("bind");
        client.send_to(b"one", to).expect("send");
        client.send_to(b"two", to).expect("send");
        // Park until the receive task wakes us (a failure bound, not a timing check).
        let end = Instant::now() + Duration::from_secs(10);
        while !t.has_pending() {
            assert!(Instant::now() < end, "never flagged");
            std::thread::park_timeout(Duration::from_millis(100));
        }
        let mut got = Vec::new();
        let end = Instant::now() + Duration::from_secs(10);
        while got.len() < 2 {
            assert!(Instant::now() < end, "datagrams lost: {got:?}");
            match t.next_datagram(0) {
                Some(d) => got.push(d.bytes),
                None => std::thread::park_timeout(Duration::from_millis(10)),
            }
        }
        assert_eq!(
            got,
            vec![b"one".to_vec(), b"two".to_vec()],
            "in order, none lost"
        );
        assert!(t.next_datagram(0).is_none());
    }
}
