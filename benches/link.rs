//! Cost of one `VehicleLink::poll` with the default telemetry streams, the number that
//! decides how many vehicles fit in one process (the goal: 1000 vehicles on 2 cores).
//!
//! Each iteration is one control tick (4 ms of simulated time) of one vehicle with the
//! default PX4 SITL layout: two `udpout` links, each to a live UDP peer on 127.0.0.1, so
//! every due message is really encoded and sent. The mean over many ticks is the mean
//! cost per tick, sends included (about 45 messages per simulated second per link).
#![allow(dead_code, deprecated)]

#[path = "../tests/link_fake.rs"]
mod fake;

use std::net::UdpSocket;

use criterion::{criterion_group, criterion_main, Criterion};
use quadsitl::link::LinkSpec;

fn poll_default_streams(c: &mut Criterion) {
    let sink_gcs = UdpSocket::bind("127.0.0.1:0").expect("bind");
    let sink_api = UdpSocket::bind("127.0.0.1:0").expect("bind");
    let mut h = fake::Harness::new(
        1,
        vec![
            LinkSpec::UdpOut(sink_gcs.local_addr().expect("addr")),
            LinkSpec::UdpOut(sink_api.local_addr().expect("addr")),
        ],
    );
    let mut now_us = 0u64;
    c.bench_function("link_poll_2_links_default_streams", |b| {
        b.iter(|| {
            now_us += fake::TICK_US;
            h.link.poll(now_us, &mut h.veh);
        })
    });
    // Keep the sinks alive (and drained a little) for the whole run.
    let mut buf = [0u8; 512];
    sink_gcs.set_nonblocking(true).ok();
    while sink_gcs.recv_from(&mut buf).is_ok() {}
    drop(sink_api);
}

fn poll_no_peers(c: &mut Criterion) {
    // An udpin link nobody has spoken to: the floor cost of a tick.
    let mut h = fake::Harness::new(
        1,
        vec![LinkSpec::UdpIn("127.0.0.1:0".parse().expect("addr"))],
    );
    let mut now_us = 0u64;
    c.bench_function("link_poll_no_peers", |b| {
        b.iter(|| {
            now_us += fake::TICK_US;
            h.link.poll(now_us, &mut h.veh);
        })
    });
}

criterion_group!(benches, poll_default_streams, poll_no_peers);
criterion_main!(benches);
