//! Many vehicles in one process: 200 vehicle links with two links each open one file
//! descriptor per link (no duplicates), all serve at once, and closing them releases
//! every descriptor. Its own test binary, so no other test opens sockets meanwhile.
#![cfg(target_os = "linux")]

#[path = "link_fake.rs"]
mod fake;

use fake::*;
use mavlink::dialects::common::MavMessage;
use quadsitl::link::{LinkConfig, LinkSpec, VehicleLink};

fn open_fds() -> usize {
    std::fs::read_dir("/proc/self/fd")
        .map(|d| d.count())
        .unwrap_or(0)
}

#[test]
fn two_hundred_vehicles_use_one_descriptor_per_link() {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()
        .unwrap();
    let mut gcs = Gcs::new(255, 190, None);
    let before = open_fds();
    let mut links: Vec<VehicleLink> = (0..200u8)
        .map(|i| {
            let cfg = LinkConfig {
                sysid: i + 1,
                links: vec![
                    LinkSpec::UdpOut(gcs.addr()),
                    LinkSpec::UdpIn("127.0.0.1:0".parse().unwrap()),
                ],
            };
            VehicleLink::open(&cfg, rt.handle()).expect("open")
        })
        .collect();
    assert_eq!(open_fds() - before, 400, "one descriptor per link");
    let mut veh = FakeVehicle::default();
    // One simulated second: every vehicle's (staggered) heartbeat goes out once.
    let mut sysids: Vec<u32> = Vec::new();
    for k in 0..=250u64 {
        for l in &mut links {
            l.poll(k * TICK_US, &mut veh);
        }
        gcs.drain(k * TICK_US);
        let rx = gcs.take();
        sysids.extend(
            rx.iter()
                .filter(|r| matches!(r.msg, MavMessage::HEARTBEAT(_)))
                .map(|r| r.header.system_id),
        );
    }
    let n_hb = sysids.len();
    sysids.sort_unstable();
    sysids.dedup();
    assert_eq!(
        sysids.len(),
        200,
        "every vehicle's heartbeat reached the shared GCS port"
    );
    assert!(
        n_hb <= 400,
        "at most two heartbeats each in [0, 1] s: {n_hb}"
    );
    drop(links);
    // Aborted receive tasks release their descriptors on the runtime thread.
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(5);
    while open_fds() > before && std::time::Instant::now() < deadline {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    assert_eq!(open_fds(), before);
}
