//! `quadsitl run --vehicles 3` end to end over real UDP: every system id heartbeats from
//! its own port (no clash), a command reaches only the vehicle it addresses (no
//! cross-talk), and SIGTERM ends the process cleanly.
#![allow(deprecated)]

use std::net::{SocketAddr, UdpSocket};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use mavlink::dialects::common::*;
use mavlink::{MavHeader, MavlinkReader};

const N: u16 = 3;
/// Wall-clock guard for each wait (a failure bound, not a timing assertion).
const GUARD: Duration = Duration::from_secs(60);

/// A base port with `N` free consecutive UDP ports after it.
fn free_ports() -> u16 {
    for k in 0..200u32 {
        let base = 20_000 + ((std::process::id() * 7 + k * 13) % 20_000) as u16;
        let ok = (0..N).all(|i| UdpSocket::bind(("127.0.0.1", base + i)).is_ok());
        if ok {
            return base;
        }
    }
    panic!("no free UDP port range");
}

struct Sim(Child);

impl Drop for Sim {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

struct Gcs {
    sock: UdpSocket,
    seq: u8,
    buf: Vec<u8>,
}

impl Gcs {
    fn send(&mut self, to: SocketAddr, msg: &MavMessage) {
        self.seq = self.seq.wrapping_add(1);
        let h = MavHeader {
            system_id: 255,
            component_id: 190,
            sequence: self.seq,
        };
        let mut b = Vec::new();
        mavlink::write_v2_msg(&mut b, h, msg).expect("encode");
        self.sock.send_to(&b, to).expect("send");
    }

    /// Every (source, header, message) received within `dt`.
    fn recv_for(&mut self, dt: Duration) -> Vec<(SocketAddr, MavHeader, MavMessage)> {
        let end = Instant::now() + dt;
        let mut out = Vec::new();
        while let Some(left) = end.checked_duration_since(Instant::now()) {
            self.sock
                .set_read_timeout(Some(left.max(Duration::from_millis(1))))
                .expect("timeout");
            let Ok((n, from)) = self.sock.recv_from(&mut self.buf) else {
                continue;
            };
            let mut r = MavlinkReader::new(&self.buf[..n]);
            while let Ok((h, m)) = r.read_any_message::<MavMessage>() {
                out.push((from, h, m));
            }
        }
        out
    }
}

fn gcs_heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: MavType::MAV_TYPE_GCS,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        base_mode: MavModeFlag::empty(),
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    })
}

fn arm(target: u8) -> MavMessage {
    MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        param1: 1.0,
        param2: 0.0,
        param3: 0.0,
        param4: 0.0,
        param5: 0.0,
        param6: 0.0,
        param7: 0.0,
        command: MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        target_system: target,
        target_component: 1,
        confirmation: 0,
    })
}

/// Armed bit of the latest HEARTBEAT of each system id 1..=N in `rx`.
fn armed_by_sysid(rx: &[(SocketAddr, MavHeader, MavMessage)]) -> [Option<bool>; N as usize] {
    let mut a = [None; N as usize];
    for (_, h, m) in rx {
        if let MavMessage::HEARTBEAT(hb) = m {
            let i = h.system_id as usize;
            if (1..=N as usize).contains(&i) {
                a[i - 1] = Some(
                    hb.base_mode
                        .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED),
                );
            }
        }
    }
    a
}

#[test]
fn three_vehicles_own_ports_and_commands_reach_only_their_target() {
    let base = free_ports();
    let child = Command::new(env!("CARGO_BIN_EXE_quadsitl"))
        .args([
            "run",
            "--vehicles",
            "3",
            "--speedup",
            "5",
            "--link",
            &format!("udpin:127.0.0.1:{base}"),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("start quadsitl");
    let mut sim = Sim(child);
    let mut gcs = Gcs {
        sock: UdpSocket::bind("127.0.0.1:0").expect("bind"),
        seq: 0,
        buf: vec![0; 4096],
    };
    let port = |i: u16| -> SocketAddr { ([127, 0, 0, 1], base + i).into() };

    // Speak to every vehicle's udpin port until each answers with heartbeats.
    let t0 = Instant::now();
    let mut src_of = [None; N as usize];
    while src_of.iter().any(Option::is_none) {
        assert!(t0.elapsed() < GUARD, "heartbeats seen from {src_of:?}");
        for i in 0..N {
            gcs.send(port(i), &gcs_heartbeat());
        }
        for (from, h, m) in gcs.recv_for(Duration::from_millis(300)) {
            if let MavMessage::HEARTBEAT(hb) = m {
                assert_eq!(hb.autopilot, MavAutopilot::MAV_AUTOPILOT_PX4);
                let i = h.system_id as usize;
                assert!((1..=N as usize).contains(&i), "unexpected sysid {i}");
                // Vehicle sysid 1+i answers from its own port base+i, and only from it.
                assert_eq!(from, port(i as u16 - 1), "sysid {i} from {from}");
                src_of[i - 1] = Some(from);
            }
        }
    }

    // ARM addressed to system 2 but sent to vehicle 1's port: ignored (not its sysid).
    gcs.send(port(0), &arm(2));
    let rx = gcs.recv_for(Duration::from_millis(1500));
    assert!(
        !rx.iter()
            .any(|(_, _, m)| matches!(m, MavMessage::COMMAND_ACK(_))),
        "vehicle 1 answered a command for system 2"
    );
    assert_eq!(
        armed_by_sysid(&rx),
        [Some(false); N as usize],
        "nobody armed"
    );

    // ARM to system 2 on its own port: retried until the vehicle is armable.
    let t0 = Instant::now();
    loop {
        assert!(t0.elapsed() < GUARD, "vehicle 2 never accepted ARM");
        for i in 0..N {
            gcs.send(port(i), &gcs_heartbeat()); // stay a peer of every vehicle
        }
        gcs.send(port(1), &arm(2));
        let rx = gcs.recv_for(Duration::from_millis(500));
        let ack = rx.iter().find_map(|(from, h, m)| match m {
            MavMessage::COMMAND_ACK(a) if a.command == MavCmd::MAV_CMD_COMPONENT_ARM_DISARM => {
                Some((*from, h.system_id, a.result))
            }
            _ => None,
        });
        if let Some((from, sysid, result)) = ack {
            assert_eq!((from, sysid), (port(1), 2), "the ACK comes from vehicle 2");
            if result == MavResult::MAV_RESULT_ACCEPTED {
                break;
            }
        }
    }
    // Heartbeats: vehicle 2 armed, 1 and 3 not (≥ 2 simulated seconds at 5x).
    for i in 0..N {
        gcs.send(port(i), &gcs_heartbeat());
    }
    let rx = gcs.recv_for(Duration::from_millis(1200));
    assert_eq!(
        armed_by_sysid(&rx),
        [Some(false), Some(true), Some(false)],
        "only vehicle 2 is armed"
    );

    // SIGTERM ends the run cleanly.
    // SAFETY: kill(2) on our own child's pid.
    unsafe {
        libc::kill(sim.0.id() as i32, libc::SIGTERM);
    }
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = sim.0.try_wait().expect("wait") {
            break s;
        }
        assert!(t0.elapsed() < GUARD, "run did not end on SIGTERM");
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(status.success(), "exit status {status}");
}
