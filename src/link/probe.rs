//! A minimal ground-station side for measurements (`quadsitl bench --latency`): one
//! blocking UDP socket that waits for a vehicle's HEARTBEAT and times COMMAND_LONG →
//! COMMAND_ACK round trips in wall time.

use std::net::{SocketAddr, UdpSocket};
use std::time::{Duration, Instant};

use mavlink::dialects::common::*;
use mavlink::{MavHeader, MavlinkReader};

/// System id the probe speaks as (a GCS id that no vehicle uses).
const PROBE_SYSID: u8 = 254;
/// REQUEST_MESSAGE asks for SYS_STATUS (id 1): harmless, answered with an ACK.
const REQUESTED_MSG_ID: f32 = 1.0;

/// A blocking MAVLink client on one UDP socket.
pub struct Probe {
    sock: UdpSocket,
    seq: u8,
    buf: Vec<u8>,
}

impl Probe {
    /// Bind the probe's socket (port 0 = any free port).
    pub fn bind(addr: SocketAddr) -> std::io::Result<Self> {
        Ok(Self {
            sock: UdpSocket::bind(addr)?,
            seq: 0,
            buf: vec![0; 2048],
        })
    }

    /// The bound address (give it to the vehicle as an `udpout` destination).
    pub fn local_addr(&self) -> std::io::Result<SocketAddr> {
        self.sock.local_addr()
    }

    /// Wait up to `timeout` (wall) for a HEARTBEAT; returns its system id and the address
    /// it came from.
    pub fn wait_heartbeat(&mut self, timeout: Duration) -> Option<(u8, SocketAddr)> {
        let end = Instant::now() + timeout;
        loop {
            let (from, msgs) = self.recv_until(end)?;
            for (h, m) in msgs {
                if let MavMessage::HEARTBEAT(_) = m {
                    return Some((h.system_id as u8, from));
                }
            }
        }
    }

    /// Send one COMMAND_LONG REQUEST_MESSAGE(SYS_STATUS) to `target` (system id
    /// `target_sysid`) and return the wall time until its COMMAND_ACK arrives, or `None`
    /// after `timeout`. Other traffic (telemetry) is read and dropped meanwhile.
    pub fn command_rtt(
        &mut self,
        target: SocketAddr,
        target_sysid: u8,
        timeout: Duration,
    ) -> Option<Duration> {
        let msg = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            param1: REQUESTED_MSG_ID,
            param2: 0.0,
            param3: 0.0,
            param4: 0.0,
            param5: 0.0,
            param6: 0.0,
            param7: 0.0,
            command: MavCmd::MAV_CMD_REQUEST_MESSAGE,
            target_system: target_sysid,
            target_component: 1,
            confirmation: 0,
        });
        let mut bytes = Vec::with_capacity(64);
        self.seq = self.seq.wrapping_add(1);
        let header = MavHeader {
            system_id: u32::from(PROBE_SYSID),
            component_id: 190, // MAV_COMP_ID_MISSIONPLANNER
            sequence: self.seq,
        };
        mavlink::write_v2_msg(&mut bytes, header, &msg).ok()?;
        let t0 = Instant::now();
        self.sock.send_to(&bytes, target).ok()?;
        let end = t0 + timeout;
        loop {
            let (_, msgs) = self.recv_until(end)?;
            let acked = msgs.iter().any(|(h, m)| {
                matches!(m, MavMessage::COMMAND_ACK(a)
                    if a.command == MavCmd::MAV_CMD_REQUEST_MESSAGE
                        && h.system_id as u8 == target_sysid)
            });
            if acked {
                return Some(t0.elapsed());
            }
        }
    }

    /// Drain whatever is queued on the socket without waiting.
    pub fn drain(&mut self) {
        let _ = self.sock.set_nonblocking(true);
        while self.sock.recv_from(&mut self.buf).is_ok() {}
        let _ = self.sock.set_nonblocking(false);
    }

    /// Receive one datagram before `end` and decode its frames.
    fn recv_until(&mut self, end: Instant) -> Option<(SocketAddr, Vec<(MavHeader, MavMessage)>)> {
        let left = end.checked_duration_since(Instant::now())?;
        self.sock
            .set_read_timeout(Some(left.max(Duration::from_micros(1))))
            .ok()?;
        let (n, from) = self.sock.recv_from(&mut self.buf).ok()?;
        let mut r = MavlinkReader::new(&self.buf[..n]);
        let mut out = Vec::new();
        while let Ok(hm) = r.read_any_message::<MavMessage>() {
            out.push(hm);
        }
        Some((from, out))
    }
}
