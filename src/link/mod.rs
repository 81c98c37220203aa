//! MAVLink over UDP and TCP: the only module where MAVLink types exist.
//!
//! One [`VehicleLink`] per vehicle owns that vehicle's sockets (one per `--link`), the
//! protocol state machines (commands, mission, parameters) and the telemetry scheduler.
//! The simulation thread calls [`VehicleLink::poll`] (every 4 ms of simulated time, and
//! at the first step after a datagram is queued) with the
//! simulated time; everything — answers, retries, timeouts, stream rates — happens on
//! that clock, inside that call, through the
//! [`VehicleApi`](crate::autopilot::api::VehicleApi) trait only.
//!
//! ```text
//!  tokio recv task per socket ──datagrams──▶ mpsc queue ──poll()──▶ frame::for_each_frame
//!      ──▶ dispatch: commands / mission / param / setpoint ──▶ VehicleApi
//!  poll(): VehicleApi::status()/take_events() ──▶ telemetry encoders ──▶ send_to (non-blocking)
//! ```
//!
//! Files: `vehicle` (the [`VehicleLink`] state and `poll`), `dispatch` (inbound
//! messages), `serve_command` (COMMAND_* answers), `frame` (byte framing), `transport`
//! (sockets, peers), `modes` (PX4 custom modes), `commands`, `mission`, `param`,
//! `setpoint` (inbound translation), `streams` (scheduler), `telemetry` (outbound
//! encoders).

// MAVLink marks legacy messages (MISSION_ITEM, SET_MODE, REQUEST_DATA_STREAM, ...) as
// deprecated; serving them is the point, for the old clients that still send them.
#![allow(deprecated)]

pub mod ardupilot;
mod commands;
mod dispatch;
mod failure;
pub mod flight_log;
mod frame;
#[cfg(test)]
mod frame_fuzz;
mod inbox;
mod log_transfer;
mod mission;
mod mission_download;
mod modes;
mod navmodes;
mod param;
pub mod probe;
mod radio;
mod serve_command;
mod setpoint;
pub mod signing;
mod signing_link;
mod streams;
mod tcp;
mod telemetry;
mod transport;
mod vehicle;

pub use ardupilot::Autopilot;
pub use vehicle::VehicleLink;

use std::net::{SocketAddr, ToSocketAddrs};

/// One `--link`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LinkSpec {
    /// Send to a fixed peer from an ephemeral local port; accept its replies.
    UdpOut(SocketAddr),
    /// Listen on an address; answer every peer that has spoken.
    UdpIn(SocketAddr),
    /// TCP server: every connected client is its own stream and receives telemetry.
    TcpIn(SocketAddr),
    /// TCP client to a fixed server; reconnects after a refusal or a close.
    TcpOut(SocketAddr),
}

/// Parse a link URL: `udpout:HOST:PORT`, `udpin:ADDR:PORT`, `tcpin:ADDR:PORT`,
/// `tcpout:HOST:PORT`, also with `://` after the scheme, `udp://ADDR:PORT` (= udpin,
/// MAVSDK's convention) and `tcp://HOST:PORT` (= tcpout, a client as in MAVSDK).
pub fn parse_link(url: &str) -> Result<LinkSpec, String> {
    /// (scheme, constructor, needs a destination port)
    type Kind = (&'static str, fn(SocketAddr) -> LinkSpec, bool);
    const KINDS: [Kind; 6] = [
        ("udpout", LinkSpec::UdpOut, true),
        ("udpin", LinkSpec::UdpIn, false),
        ("udp", LinkSpec::UdpIn, false),
        ("tcpin", LinkSpec::TcpIn, false),
        ("tcpout", LinkSpec::TcpOut, true),
        ("tcp", LinkSpec::TcpOut, true),
    ];
    let found = KINDS.iter().find_map(|(name, make, out)| {
        let rest = url.strip_prefix(name)?;
        let rest = rest
            .strip_prefix("://")
            // `udp:`/`tcp:` alone are ambiguous (pymavlink reads `udp:` as udpin and
            // `tcp:` as a client); only the `://` forms of those two are accepted.
            .or_else(|| {
                rest.strip_prefix(':')
                    .filter(|_| !matches!(*name, "udp" | "tcp"))
            })?;
        Some((rest, *make, *out, *name))
    });
    let Some((rest, make, out, name)) = found else {
        return Err(format!(
            "link {url:?}: expected udpout:HOST:PORT, udpin:ADDR:PORT, tcpin:ADDR:PORT or tcpout:HOST:PORT"
        ));
    };
    let addr = rest
        .to_socket_addrs()
        .map_err(|e| format!("link {url:?}: {e}"))?
        .min_by_key(|a| !a.is_ipv4()) // prefer IPv4
        .ok_or_else(|| format!("link {url:?}: address does not resolve"))?;
    if out && addr.port() == 0 {
        return Err(format!("link {url:?}: {name} needs a destination port"));
    }
    Ok(make(addr))
}

/// Links of one vehicle.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LinkConfig {
    /// MAVLink system id of the vehicle (component is always 1).
    pub sysid: u8,
    pub links: Vec<LinkSpec>,
}

/// Counters of one vehicle's link.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LinkStats {
    /// Valid inbound frames (any target).
    pub msgs_in: u64,
    /// Datagrams sent (one per message per peer).
    pub msgs_out: u64,
    /// Sends dropped because a socket buffer was full or the peer unreachable.
    pub send_dropped: u64,
    /// Runs of bytes that did not form a valid frame (bad CRC, truncated, junk).
    pub bad_frames: u64,
    /// Valid frames whose payload the common dialect does not parse.
    pub unparsed: u64,
    /// Frames addressed to another system or component (ignored).
    pub other_target: u64,
    /// Offboard setpoints dropped because nothing usable was left.
    pub setpoints_dropped: u64,
    /// Peers currently receiving telemetry.
    pub peers: usize,
    /// Peers forgotten because their socket already had the most it keeps (8).
    pub peers_replaced: u64,
    /// Inbound datagrams dropped at a cap (see `inbox`/`transport`): a sender's full
    /// queue (its oldest), a sender evicted for a new one (its backlog), or too many
    /// bytes waiting for the simulation thread (the newest).
    pub rx_dropped: u64,
    /// Inbound datagrams waiting their turn now (the work budget defers them).
    pub rx_queued: usize,
    /// Inbound frames dropped by MAVLink 2 signing (unsigned, bad signature, replayed).
    pub signing_dropped: u64,
}

/// A status snapshot at a fixed home, for unit tests of the translators.
#[cfg(test)]
pub(crate) fn test_status() -> crate::autopilot::status::VehicleStatus {
    use crate::autopilot::command::GeoPoint;
    use crate::autopilot::status::*;
    use crate::{Quat, Vec3};
    let home = GeoPoint {
        lat_deg: 45.0,
        lon_deg: 15.0,
        alt_amsl_m: 100.0,
    };
    VehicleStatus {
        time_us: 0,
        utc_at_boot_us: None,
        armed: false,
        mode: FlightMode::Hold,
        landed: LandedState::OnGround,
        system: SystemState::Standby,
        armable: true,
        gps_fix: true,
        home: Some(home),
        position: home,
        pos_ned_m: Vec3::zeros(),
        vel_ned_m_s: Vec3::zeros(),
        att: Quat::identity(),
        rate_frd_rad_s: Vec3::zeros(),
        accel_frd_m_s2: Vec3::new(0.0, 0.0, -crate::GRAVITY_M_S2),
        airspeed_m_s: 0.0,
        motor_cmd: [0.0; 4],
        battery: BatteryReport {
            voltage_v: 16.8,
            current_a: 0.5,
            consumed_mah: 0.0,
            remaining: 1.0,
            cells: 4,
        },
        battery_level: crate::autopilot::commander::BatteryLevel::Ok,
        mission_current: 0,
        mission_count: 0,
        mission_state: MissionState::NoMission,
        orbit: None,
        load: 0.1,
        geofence: Default::default(),
        health: crate::autopilot::sensor_checks::SensorHealth {
            gps: true,
            ..Default::default()
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vehicle_link_can_move_to_the_sim_thread() {
        fn assert_send<T: Send>() {}
        assert_send::<VehicleLink>();
    }

    #[test]
    fn parse_link_forms() {
        assert_eq!(
            parse_link("udpout:127.0.0.1:14550"),
            Ok(LinkSpec::UdpOut("127.0.0.1:14550".parse().unwrap()))
        );
        assert_eq!(
            parse_link("udpin:0.0.0.0:14540"),
            Ok(LinkSpec::UdpIn("0.0.0.0:14540".parse().unwrap()))
        );
        assert_eq!(
            parse_link("udp://0.0.0.0:14540"),
            Ok(LinkSpec::UdpIn("0.0.0.0:14540".parse().unwrap()))
        );
        assert_eq!(
            parse_link("udpout://localhost:14550"),
            Ok(LinkSpec::UdpOut("127.0.0.1:14550".parse().unwrap()))
        );
        assert_eq!(
            parse_link("tcpin:0.0.0.0:5760"),
            Ok(LinkSpec::TcpIn("0.0.0.0:5760".parse().unwrap()))
        );
        assert_eq!(
            parse_link("tcpin://127.0.0.1:0"),
            Ok(LinkSpec::TcpIn("127.0.0.1:0".parse().unwrap()))
        );
        assert_eq!(
            parse_link("tcpout:localhost:5762"),
            Ok(LinkSpec::TcpOut("127.0.0.1:5762".parse().unwrap()))
        );
        assert_eq!(
            parse_link("tcp://127.0.0.1:5762"),
            Ok(LinkSpec::TcpOut("127.0.0.1:5762".parse().unwrap()))
        );
        assert!(parse_link("tcpout:127.0.0.1:0").is_err());
        assert!(parse_link("tcp:1.2.3.4:5").is_err());
        assert!(parse_link("serial:/dev/ttyS0").is_err());
        assert!(parse_link("udpout:127.0.0.1").is_err());
        assert!(parse_link("udpout:127.0.0.1:0").is_err());
    }
}
