//! MAVLink over TCP: `tcpin:ADDR:PORT` (a server; every connected client is its own
//! stream and receives telemetry while connected) and `tcpout:HOST:PORT` (a client that
//! reconnects every [`RECONNECT`] after a refusal or a closed connection).
//!
//! A byte stream has no datagram boundaries: [`StreamFramer`] reassembles frames split
//! across reads and splits reads holding several, and hands the transport whole frames
//! (plus any junk, which the frame splitter then counts as bad). Each connection runs in
//! one tokio task (read and write halves `select!`ed); the simulation thread queues
//! whole encoded frames on a bounded per-connection queue with `try_send`, so it never
//! blocks and a slow reader loses whole frames (counted as dropped), never half of one.
//! A client that disconnects or sends garbage only ends or dirties its own stream.

use std::net::SocketAddr;
use std::sync::{mpsc, Arc, Mutex};
use std::time::{Duration, Instant};

use tokio::sync::mpsc as tmpsc;

use super::frame;
use super::transport::{enqueue, wake, Datagram, Waker};

/// At most this many clients on one `tcpin`; further connections are closed at once.
pub const MAX_CLIENTS: usize = 16;
/// Encoded frames queued per connection before sends are dropped (a client that reads
/// nothing for a while).
const QUEUE_FRAMES: usize = 512;
/// `tcpout`: wait this long between connection attempts. Wall clock (sockets).
pub const RECONNECT: Duration = Duration::from_secs(1);
/// Longest MAVLink frame: MAVLink 2 header with 32-bit sysid (13), payload (255),
/// CRC (2), signature (13).
const MAX_FRAME: usize = 13 + 255 + 2 + 13;

/// Reassembles MAVLink frames from a byte stream.
#[derive(Default)]
pub struct StreamFramer {
    /// Bytes that may start a frame still arriving (at most one frame's worth).
    buf: Vec<u8>,
}

impl StreamFramer {
    /// Append `bytes` from the stream; return what is now complete, in order: whole
    /// CRC-valid frames and the junk between them. A start marker whose frame fails its
    /// CRC is junk, and scanning resumes at the next byte, so a false marker inside
    /// garbage delays the frames after it by at most one frame length, never loses them.
    pub fn push(&mut self, bytes: &[u8]) -> Vec<u8> {
        self.buf.extend_from_slice(bytes);
        let mut out = Vec::with_capacity(self.buf.len());
        let mut i = 0;
        while i < self.buf.len() {
            let b = &self.buf[i..];
            let Some(need) = frame_len_from_header(b) else {
                if b[0] == 0xFD || b[0] == 0xFE {
                    break; // a marker whose header is still arriving
                }
                out.push(b[0]);
                i += 1;
                continue;
            };
            if b.len() < need {
                break;
            }
            if frame::valid_frame_len(b) == Some(need) {
                out.extend_from_slice(&b[..need]);
                i += need;
            } else {
                out.push(b[0]);
                i += 1;
            }
        }
        self.buf.drain(..i);
        debug_assert!(self.buf.len() < MAX_FRAME);
        out
    }
}

/// Total length of the frame starting at `b[0]`, once enough of the header is there to
/// tell (`None`: not a start marker, or the header is incomplete).
fn frame_len_from_header(b: &[u8]) -> Option<usize> {
    match *b.first()? {
        0xFE => Some(6 + usize::from(*b.get(1)?) + 2),
        0xFD => {
            let len = usize::from(*b.get(1)?);
            let incompat = *b.get(2)?;
            let extra = if incompat & 0x02 != 0 { 3 } else { 0 };
            let sig = if incompat & 0x01 != 0 { 13 } else { 0 };
            Some(10 + extra + len + 2 + sig)
        }
        _ => None,
    }
}

/// One connected client: where its outbound frames go.
struct Conn {
    addr: SocketAddr,
    tx: tmpsc::Sender<Vec<u8>>,
}

/// The connections of one channel, shared by its tasks and the simulation thread.
#[derive(Clone, Default)]
struct Conns(Arc<Mutex<Vec<Conn>>>);

impl Conns {
    fn lock(&self) -> std::sync::MutexGuard<'_, Vec<Conn>> {
        // A task that panicked while holding the lock left a consistent Vec behind.
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }
    fn remove(&self, addr: SocketAddr) {
        self.lock().retain(|c| c.addr != addr);
    }
}

/// What a connection task needs to hand inbound frames to the link.
#[derive(Clone)]
struct Sink {
    chan: usize,
    tx: mpsc::Sender<Datagram>,
    waker: Waker,
    conns: Conns,
}

impl Sink {
    fn new(chan: usize, tx: mpsc::Sender<Datagram>, waker: Waker) -> Self {
        Self {
            chan,
            tx,
            waker,
            conns: Conns::default(),
        }
    }
}

/// One `tcpin` or `tcpout` link.
pub struct TcpChannel {
    conns: Conns,
    /// The listening address (`tcpin`; port 0 resolved).
    local: Option<SocketAddr>,
    task: tokio::task::JoinHandle<()>,
}

impl Drop for TcpChannel {
    fn drop(&mut self) {
        // Aborting the accept (or connect) task drops its JoinSet, which aborts every
        // connection task and closes the sockets.
        self.task.abort();
    }
}

impl TcpChannel {
    /// Listen on `addr` (bound now, so a busy port fails here) and accept clients.
    /// Must be called inside the runtime (`rt.enter()`).
    pub fn listen(
        addr: SocketAddr,
        rt: &tokio::runtime::Handle,
        chan: usize,
        tx: mpsc::Sender<Datagram>,
        waker: Waker,
    ) -> std::io::Result<Self> {
        let std_listener = std::net::TcpListener::bind(addr)?;
        std_listener.set_nonblocking(true)?;
        let local = std_listener.local_addr().ok();
        let listener = tokio::net::TcpListener::from_std(std_listener)?;
        let sink = Sink::new(chan, tx, waker);
        let conns = sink.conns.clone();
        let task = rt.spawn(async move {
            let mut set = tokio::task::JoinSet::new();
            loop {
                let Ok((stream, peer)) = listener.accept().await else {
                    // Out of descriptors and the like: back off, keep serving.
                    tokio::time::sleep(Duration::from_millis(100)).await;
                    continue;
                };
                while set.try_join_next().is_some() {}
                if sink.conns.lock().len() >= MAX_CLIENTS {
                    tracing::warn!(%peer, "TCP client refused: {MAX_CLIENTS} already connected");
                    continue; // dropping the stream closes it
                }
                tracing::info!(%peer, "TCP client connected");
                set.spawn(serve(stream, peer, sink.clone()));
            }
        });
        Ok(Self { conns, local, task })
    }

    /// Connect to `addr`, and again [`RECONNECT`] after every failure or close.
    pub fn connect(
        addr: SocketAddr,
        rt: &tokio::runtime::Handle,
        chan: usize,
        tx: mpsc::Sender<Datagram>,
        waker: Waker,
    ) -> Self {
        let sink = Sink::new(chan, tx, waker);
        let conns = sink.conns.clone();
        let task = rt.spawn(async move {
            loop {
                if let Ok(stream) = tokio::net::TcpStream::connect(addr).await {
                    tracing::info!(%addr, "TCP link connected");
                    serve(stream, addr, sink.clone()).await;
                    tracing::info!(%addr, "TCP link closed; reconnecting");
                }
                tokio::time::sleep(RECONNECT).await;
            }
        });
        Self {
            conns,
            local: None,
            task,
        }
    }

    /// The listening address (`tcpin`), `None` for `tcpout`.
    pub fn local_addr(&self) -> Option<SocketAddr> {
        self.local
    }

    /// Connected clients.
    pub fn peer_count(&self) -> usize {
        self.conns.lock().len()
    }

    /// Queue `bytes` (one encoded frame) to the client at `to`, or to every client when
    /// `to` is `None`. Returns (queued, dropped); never blocks.
    pub fn send(&self, bytes: &[u8], to: Option<SocketAddr>) -> (u64, u64) {
        let (mut sent, mut dropped) = (0, 0);
        for c in self.conns.lock().iter() {
            if to.is_some_and(|a| a != c.addr) {
                continue;
            }
            if c.tx.try_send(bytes.to_vec()).is_ok() {
                sent += 1;
            } else {
                dropped += 1;
            }
        }
        if sent + dropped == 0 && to.is_some() {
            dropped = 1; // the client has gone
        }
        (sent, dropped)
    }
}

/// Serve one connection until either side ends it; then forget it.
async fn serve(stream: tokio::net::TcpStream, peer: SocketAddr, sink: Sink) {
    let _ = stream.set_nodelay(true);
    let (out_tx, mut out_rx) = tmpsc::channel::<Vec<u8>>(QUEUE_FRAMES);
    sink.conns.lock().push(Conn {
        addr: peer,
        tx: out_tx,
    });
    let read = async {
        let mut buf = vec![0u8; 4096];
        let mut framer = StreamFramer::default();
        loop {
            if stream.readable().await.is_err() {
                return;
            }
            match stream.try_read(&mut buf) {
                Ok(0) => return, // closed by the client
                Ok(n) => {
                    let bytes = framer.push(&buf[..n]);
                    if bytes.is_empty() {
                        continue;
                    }
                    let d = Datagram {
                        chan: sink.chan,
                        from: peer,
                        at: Instant::now(),
                        bytes,
                    };
                    // Through the transport's byte cap, as UDP datagrams are.
                    if !enqueue(&sink.tx, &sink.waker, d) {
                        return; // the link is gone
                    }
                    wake(&sink.waker);
                }
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {}
                Err(_) => return,
            }
        }
    };
    let write = async {
        while let Some(b) = out_rx.recv().await {
            let mut off = 0;
            while off < b.len() {
                if stream.writable().await.is_err() {
                    return;
                }
                match stream.try_write(&b[off..]) {
                    Ok(0) => return,
                    Ok(n) => off += n,
                    Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {}
                    Err(_) => return,
                }
            }
        }
    };
    tokio::select! {
        _ = read => {}
        _ = write => {}
    }
    sink.conns.remove(peer);
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::common::{
        MavAutopilot, MavMessage, MavModeFlag, MavState, MavType, HEARTBEAT_DATA,
    };

    fn hb(seq: u8) -> Vec<u8> {
        let m = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: u32::from(seq),
            mavtype: MavType::MAV_TYPE_GCS,
            autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
            base_mode: MavModeFlag::empty(),
            system_status: MavState::MAV_STATE_ACTIVE,
            mavlink_version: 3,
        });
        frame::encode(255, seq, &m).raw_bytes().to_vec()
    }

    fn frames_in(bytes: &[u8]) -> (Vec<u32>, usize) {
        let (mut ok, mut bad) = (Vec::new(), 0);
        frame::for_each_frame(bytes, |d| match d {
            frame::Decoded::Msg(_, MavMessage::HEARTBEAT(h)) => ok.push(h.custom_mode),
            _ => bad += 1,
        });
        (ok, bad)
    }

    #[test]
    fn frames_split_across_reads_and_several_per_read_come_out_whole() {
        let mut stream = Vec::new();
        for s in 0..5 {
            stream.extend(hb(s));
        }
        // Every split point, in chunks of 1..=7 bytes.
        for chunk in 1..=7 {
            let mut f = StreamFramer::default();
            let mut got = Vec::new();
            for part in stream.chunks(chunk) {
                let out = f.push(part);
                let (ok, bad) = frames_in(&out);
                assert_eq!(bad, 0, "chunk {chunk}: no partial frame handed out");
                got.extend(ok);
            }
            assert_eq!(got, vec![0, 1, 2, 3, 4], "chunk {chunk}");
        }
        // All at once.
        let mut f = StreamFramer::default();
        assert_eq!(frames_in(&f.push(&stream)), (vec![0, 1, 2, 3, 4], 0));
    }

    #[test]
    fn garbage_and_false_markers_cost_only_themselves() {
        let mut stream = vec![1, 2, 3, 0xFD, 200, 0, 0, 9];
        stream.extend(hb(1));
        stream.extend([0xFE, 4, 0xAA]);
        stream.extend(hb(2));
        let mut corrupt = hb(3);
        let n = corrupt.len();
        corrupt[n - 1] ^= 0xFF;
        stream.extend(corrupt);
        stream.extend(hb(4));
        // The false 0xFD announces 200 bytes: pad so the scan can reject it.
        stream.extend(std::iter::repeat_n(0u8, 250));
        let mut f = StreamFramer::default();
        let mut got = Vec::new();
        for part in stream.chunks(13) {
            got.extend(frames_in(&f.push(part)).0);
        }
        assert_eq!(got, vec![1, 2, 4]);
    }
}
