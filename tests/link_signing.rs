//! MAVLink 2 signing over real UDP (the link with a fake vehicle): SETUP_SIGNING sets the
//! key; then unsigned, wrongly signed and replayed frames get no answer and are counted,
//! signed ones are answered with signed frames a client holding the key verifies; an
//! all-zero key turns signing off again.
#![allow(deprecated)]

#[path = "link_fake.rs"]
mod fake;

use fake::Harness;
use mavlink::dialects::common::*;
use mavlink::Message;
use quadsitl::link::signing::{LinkSigning, SIGNATURE_LEN};
use std::time::{Duration, Instant};

const KEY: [u8; 32] = [0x5a; 32];

fn param_read() -> MavMessage {
    let id = [0u8; 16];
    MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
        param_index: 0,
        target_system: 1,
        target_component: 1,
        param_id: id.into(),
    })
}

fn setup(key: [u8; 32], ts: u64) -> MavMessage {
    MavMessage::SETUP_SIGNING(SETUP_SIGNING_DATA {
        initial_timestamp: ts,
        target_system: 1,
        target_component: 1,
        secret_key: key,
    })
}

/// `msg` from (255, 190) as a MAVLink 2 frame, signed with `s` on link 7.
fn signed(s: &mut LinkSigning, seq: u8, msg: &MavMessage) -> Vec<u8> {
    let mut buf = Vec::new();
    let h = mavlink::MavHeader {
        system_id: 255,
        component_id: 190,
        sequence: seq,
    };
    mavlink::write_v2_msg(&mut buf, h, msg).unwrap();
    let len = buf.len();
    buf.resize(len + SIGNATURE_LEN, 0);
    let n = s.sign(&mut buf, len, 7, MavMessage::extra_crc(msg.message_id()));
    buf.truncate(n);
    buf
}

/// Send raw bytes and poll until the link dropped one more frame by signing.
fn expect_dropped(h: &mut Harness, bytes: &[u8]) -> Vec<fake::Rx> {
    let before = h.link.stats().signing_dropped;
    h.gcs[0].take();
    h.gcs[0].send_raw(bytes);
    let deadline = Instant::now() + Duration::from_secs(5);
    while h.link.stats().signing_dropped == before {
        h.link.poll(h.now_us, &mut h.veh);
        assert!(Instant::now() < deadline, "frame not dropped by signing");
        std::thread::sleep(Duration::from_micros(200));
    }
    h.run_for(50_000);
    h.gcs[0].take()
}

fn send_raw(h: &mut Harness, bytes: &[u8]) -> Vec<fake::Rx> {
    h.gcs[0].take();
    h.gcs[0].send_raw(bytes);
    h.deliver(1);
    h.run_for(20_000);
    h.gcs[0].take()
}

fn param_values(rx: &[fake::Rx]) -> usize {
    rx.iter()
        .filter(|r| matches!(r.msg, MavMessage::PARAM_VALUE(_)))
        .count()
}

#[test]
fn signing_gates_every_inbound_frame_and_signs_every_answer() {
    let mut h = Harness::udpin(1);
    // No key: unsigned answered, as today.
    assert_eq!(param_values(&h.exchange(0, &param_read())), 1);
    // SETUP_SIGNING (unsigned, accepted: no key yet).
    let ts0 = 400_000_000_000u64;
    h.exchange(0, &setup(KEY, ts0));
    let mut me = LinkSigning::default();
    me.set_key(KEY, ts0);
    // Unsigned: no answer, counted, one STATUSTEXT.
    let mut f = Vec::new();
    mavlink::write_v2_msg(
        &mut f,
        mavlink::MavHeader {
            system_id: 255,
            component_id: 190,
            sequence: 1,
        },
        &param_read(),
    )
    .unwrap();
    let rx = expect_dropped(&mut h, &f);
    assert_eq!(param_values(&rx), 0);
    assert!(
        fake::texts(&rx)
            .iter()
            .any(|t| t.contains("Signing: dropped")),
        "{:?}",
        fake::texts(&rx)
    );
    // Wrong key: no answer, no second STATUSTEXT.
    let mut wrong = LinkSigning::default();
    wrong.set_key([0x11; 32], ts0);
    let rx = expect_dropped(&mut h, &signed(&mut wrong, 2, &param_read()));
    assert_eq!(param_values(&rx), 0);
    assert!(!fake::texts(&rx).iter().any(|t| t.contains("Signing")));
    // Signed with the key: answered, and the answer is signed and verifies.
    let good = signed(&mut me, 3, &param_read());
    h.gcs[0].take();
    h.gcs[0].send_raw(&good);
    h.deliver(1);
    h.run_for(20_000);
    let raws = h.gcs[0].raw.clone();
    let rx = h.gcs[0].take();
    assert_eq!(param_values(&rx), 1);
    let mut verifier = LinkSigning::default();
    verifier.set_key(KEY, 0);
    assert!(!raws.is_empty());
    for d in &raws {
        assert_eq!(d[0], 0xFD);
        assert_eq!(d[2] & 1, 1, "unsigned frame from the vehicle");
        let msgid = u32::from_le_bytes([d[7], d[8], d[9], 0]);
        verifier
            .check(d, msgid)
            .expect("vehicle signature verifies");
    }
    // The very same bytes again: a replay, dropped.
    let rx = expect_dropped(&mut h, &good);
    assert_eq!(param_values(&rx), 0);
    // An all-zero key (signed with the current key) turns signing off.
    send_raw(&mut h, &signed(&mut me, 4, &setup([0; 32], 0)));
    assert_eq!(param_values(&h.exchange(0, &param_read())), 1);
    assert_eq!(h.link.stats().signing_dropped, 3);
    // SYS_STATUS.errors_comm counts the signing drops too.
    h.gcs[0].take();
    h.run_for(1_500_000);
    let errors = h.gcs[0]
        .take()
        .iter()
        .rev()
        .find_map(|r| match &r.msg {
            MavMessage::SYS_STATUS(s) => Some(s.errors_comm),
            _ => None,
        })
        .expect("SYS_STATUS");
    assert_eq!(errors, 3);
}
