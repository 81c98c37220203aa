//! MAVLink over real TCP on 127.0.0.1: `tcpin` with several clients (each its own
//! stream, answers go to the asker only, a client that sends garbage or disconnects costs
//! the others nothing), frames split across writes and several per write, and `tcpout`
//! reconnecting to a server that closed it.
#![allow(deprecated)]

#[path = "link_fake.rs"]
mod fake;

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::time::{Duration, Instant};

use fake::*;
use mavlink::dialects::common::*;
use mavlink::{MavHeader, MavlinkReader};
use quadsitl::link::LinkSpec;

/// A ground station on one TCP stream, parsing what arrives as a byte stream.
struct TcpGcs {
    s: TcpStream,
    buf: Vec<u8>,
    seq: u8,
}

impl TcpGcs {
    fn new(s: TcpStream) -> Self {
        s.set_nonblocking(true).expect("nonblocking");
        s.set_nodelay(true).expect("nodelay");
        Self {
            s,
            buf: Vec::new(),
            seq: 0,
        }
    }

    fn connect(h: &Harness) -> Self {
        Self::new(TcpStream::connect(h.link.local_addrs()[0]).expect("connect"))
    }

    fn encode(&mut self, msg: &MavMessage) -> Vec<u8> {
        self.seq = self.seq.wrapping_add(1);
        let hdr = MavHeader {
            system_id: 255,
            component_id: 190,
            sequence: self.seq,
        };
        let mut b = Vec::new();
        mavlink::write_v2_msg(&mut b, hdr, msg).expect("encode");
        b
    }

    fn write(&mut self, bytes: &[u8]) {
        self.s.write_all(bytes).expect("write");
    }

    /// Read what is there; return every whole message (a trailing partial frame stays).
    fn read(&mut self) -> Vec<MavMessage> {
        let mut tmp = [0u8; 8192];
        loop {
            match self.s.read(&mut tmp) {
                Ok(0) => break,
                Ok(n) => self.buf.extend_from_slice(&tmp[..n]),
                Err(_) => break,
            }
        }
        // The vehicle sends unsigned MAVLink 2 only: 0xFD, len, then 10 + len bytes.
        let mut out = Vec::new();
        while let Some(&stx) = self.buf.first() {
            assert_eq!(stx, 0xFD, "the stream stays in frame");
            let Some(&len) = self.buf.get(1) else { break };
            let total = 12 + usize::from(len);
            if self.buf.len() < total {
                break;
            }
            let frame: Vec<u8> = self.buf.drain(..total).collect();
            let mut r = MavlinkReader::new(&frame[..]);
            if let Ok((_, m)) = r.read_any_message::<MavMessage>() {
                out.push(m);
            }
        }
        out
    }
}

fn heartbeats(msgs: &[MavMessage]) -> usize {
    msgs.iter()
        .filter(|m| matches!(m, MavMessage::HEARTBEAT(_)))
        .count()
}

fn acks_of(msgs: &[MavMessage]) -> Vec<COMMAND_ACK_DATA> {
    msgs.iter()
        .filter_map(|m| match m {
            MavMessage::COMMAND_ACK(a) => Some(a.clone()),
            _ => None,
        })
        .collect()
}

/// Poll the link on the sim clock until `done` holds for what `g` has read (5 s wall).
fn run_until(
    h: &mut Harness,
    g: &mut TcpGcs,
    mut done: impl FnMut(&[MavMessage]) -> bool,
) -> Vec<MavMessage> {
    let mut got = Vec::new();
    let end = Instant::now() + Duration::from_secs(5);
    while !done(&got) {
        assert!(
            Instant::now() < end,
            "timed out; got {} messages",
            got.len()
        );
        h.run_for(TICK_US * 5);
        std::thread::sleep(Duration::from_millis(1));
        got.extend(g.read());
    }
    got
}

fn request_version() -> MavMessage {
    cmd_long(
        1,
        MavCmd::MAV_CMD_REQUEST_MESSAGE,
        [148.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        0,
    )
}

fn wait_peers(h: &mut Harness, n: usize) {
    let end = Instant::now() + Duration::from_secs(5);
    while h.link.stats().peers != n {
        assert!(
            Instant::now() < end,
            "peers {} != {n}",
            h.link.stats().peers
        );
        h.link.poll(h.now_us, &mut h.veh);
        std::thread::sleep(Duration::from_millis(2));
    }
}

#[test]
fn tcpin_serves_several_clients_each_on_its_own_stream() {
    let mut h = Harness::new(1, vec![LinkSpec::TcpIn("127.0.0.1:0".parse().unwrap())]);
    let port = h.link.local_addrs()[0].port();
    assert_ne!(port, 0, "the listening port is known");
    let mut a = TcpGcs::connect(&h);
    let mut b = TcpGcs::connect(&h);
    wait_peers(&mut h, 2);
    // Both receive telemetry without having said anything (a TCP client is a peer).
    let got_a = run_until(&mut h, &mut a, |m| heartbeats(m) >= 2);
    let got_b = run_until(&mut h, &mut b, |m| heartbeats(m) >= 1);
    assert!(heartbeats(&got_a) >= 2 && heartbeats(&got_b) >= 1);

    // A request split into single-byte writes, then two requests in one write.
    let req = a.encode(&request_version());
    for byte in &req {
        a.write(std::slice::from_ref(byte));
        std::thread::sleep(Duration::from_micros(300));
    }
    let got = run_until(&mut h, &mut a, |m| !acks_of(m).is_empty());
    assert_eq!(acks_of(&got)[0].result, MavResult::MAV_RESULT_ACCEPTED);
    assert!(got
        .iter()
        .any(|m| matches!(m, MavMessage::AUTOPILOT_VERSION(_))));
    let mut two = a.encode(&gcs_heartbeat());
    two.extend(a.encode(&request_version()));
    two.extend(a.encode(&request_version()));
    a.write(&two);
    let got = run_until(&mut h, &mut a, |m| acks_of(m).len() >= 2);
    assert_eq!(acks_of(&got).len(), 2);
    // The answers went to A only: B saw telemetry but no ACK.
    let got_b = run_until(&mut h, &mut b, |m| heartbeats(m) >= 1);
    assert!(acks_of(&got_b).is_empty(), "B got A's answers");

    // B sends garbage (and a frame with a broken CRC), then hangs up.
    let bad_before = h.link.stats().bad_frames;
    let mut junk = vec![0x55u8; 40];
    let mut broken = b.encode(&request_version());
    let n = broken.len();
    broken[n - 1] ^= 0xFF;
    junk.extend(broken);
    junk.extend(std::iter::repeat_n(0u8, 300));
    b.write(&junk);
    let end = Instant::now() + Duration::from_secs(5);
    while h.link.stats().bad_frames == bad_before {
        assert!(Instant::now() < end, "garbage never counted");
        h.run_for(TICK_US);
        std::thread::sleep(Duration::from_millis(1));
    }
    drop(b);
    wait_peers(&mut h, 1);
    // A is unaffected: it still gets telemetry and answers.
    let req = a.encode(&request_version());
    a.write(&req);
    let got = run_until(&mut h, &mut a, |m| {
        !acks_of(m).is_empty() && heartbeats(m) >= 1
    });
    assert_eq!(acks_of(&got)[0].result, MavResult::MAV_RESULT_ACCEPTED);
    // A new client is served as well.
    let mut c = TcpGcs::connect(&h);
    wait_peers(&mut h, 2);
    let got = run_until(&mut h, &mut c, |m| heartbeats(m) >= 1);
    assert!(heartbeats(&got) >= 1);
}

#[test]
fn tcpout_connects_and_reconnects_after_the_server_closes() {
    let server = TcpListener::bind("127.0.0.1:0").expect("bind");
    let addr = server.local_addr().unwrap();
    let mut h = Harness::new(3, vec![LinkSpec::TcpOut(addr)]);
    let accept = |server: &TcpListener| {
        server.set_nonblocking(false).unwrap();
        let (s, _) = server.accept().expect("accept");
        TcpGcs::new(s)
    };
    let mut g = accept(&server);
    wait_peers(&mut h, 1);
    let got = run_until(&mut h, &mut g, |m| heartbeats(m) >= 1);
    assert!(heartbeats(&got) >= 1);
    // Commands over the client connection are answered on it.
    let req = g.encode(&cmd_long(
        3,
        MavCmd::MAV_CMD_REQUEST_MESSAGE,
        [148.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        0,
    ));
    g.write(&req);
    let got = run_until(&mut h, &mut g, |m| !acks_of(m).is_empty());
    assert_eq!(acks_of(&got)[0].result, MavResult::MAV_RESULT_ACCEPTED);
    // The server hangs up; the link connects again (within its 1 s retry).
    drop(g);
    wait_peers(&mut h, 0);
    let t0 = Instant::now();
    let mut g = accept(&server);
    assert!(t0.elapsed() < Duration::from_secs(5));
    wait_peers(&mut h, 1);
    let got = run_until(&mut h, &mut g, |m| heartbeats(m) >= 1);
    assert!(heartbeats(&got) >= 1);
}
