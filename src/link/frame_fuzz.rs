//! Seeded random inputs for the frame splitter (issue 14, "no input breaks it"): random
//! bytes, valid frames with bit flips, truncations and junk between them. No panic, and
//! the invariants: every valid frame of a clean concatenation is found, in order; a
//! frame with a flipped bit (outside the signature) is never decoded as the original.
//! A deterministic xorshift stands in for a fuzzing engine (no extra dependency); the
//! seeds are fixed, so a failure reproduces.

use super::frame::{encode, for_each_frame, Decoded};
use mavlink::dialects::common::*;

struct XorShift(u64);

impl XorShift {
    fn next(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        x
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

fn sample_msg(r: &mut XorShift) -> MavMessage {
    let f = |r: &mut XorShift| f32::from_bits(r.next() as u32);
    match r.below(4) {
        0 => MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            param1: f(r),
            param2: f(r),
            param3: f(r),
            param4: f(r),
            param5: f(r),
            param6: f(r),
            param7: f(r),
            command: MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            target_system: r.next() as u8,
            target_component: r.next() as u8,
            confirmation: r.next() as u8,
        }),
        1 => MavMessage::PARAM_SET(PARAM_SET_DATA {
            param_value: f(r),
            target_system: 1,
            target_component: 1,
            param_id: [b'A'; 16].into(),
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        }),
        2 => MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count: r.next() as u16,
            target_system: 1,
            target_component: 1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
            opaque_id: r.next() as u32,
        }),
        _ => MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: r.next() as u32,
            mavtype: MavType::MAV_TYPE_GCS,
            autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
            base_mode: MavModeFlag::empty(),
            system_status: MavState::MAV_STATE_ACTIVE,
            mavlink_version: 3,
        }),
    }
}

fn frames(buf: &[u8]) -> Vec<(u32, Vec<u8>)> {
    let mut out = Vec::new();
    for_each_frame(buf, |d| match d {
        Decoded::Msg(f, _) | Decoded::Unparsed(f) => out.push((f.msgid, f.payload.to_vec())),
        Decoded::Bad => {}
    });
    out
}

#[test]
fn random_bytes_never_panic() {
    let mut r = XorShift(0x9E37_79B9_7F4A_7C15);
    for _ in 0..2_000 {
        let n = r.below(600);
        let mut b: Vec<u8> = (0..n).map(|_| r.next() as u8).collect();
        // Markers are common in real junk: sprinkle them.
        for _ in 0..r.below(8) {
            let i = r.below(b.len());
            if let Some(x) = b.get_mut(i) {
                *x = if r.below(2) == 0 { 0xFD } else { 0xFE };
            }
        }
        let _ = frames(&b);
    }
}

#[test]
fn every_frame_of_a_concatenation_is_found_and_flipped_bits_are_caught() {
    let mut r = XorShift(0xD1B5_4A32_D192_ED03);
    for round in 0..500 {
        let msgs: Vec<MavMessage> = (0..1 + r.below(6)).map(|_| sample_msg(&mut r)).collect();
        let encoded: Vec<Vec<u8>> = msgs
            .iter()
            .enumerate()
            .map(|(i, m)| encode(1, i as u8, m).raw_bytes().to_vec())
            .collect();
        let clean: Vec<u8> = encoded.concat();
        let want: Vec<(u32, Vec<u8>)> = encoded.iter().flat_map(|e| frames(e)).collect();
        assert_eq!(want.len(), msgs.len(), "round {round}: each alone decodes");
        assert_eq!(frames(&clean), want, "round {round}: concatenation");
        // Junk between frames: the frames are still all found, in order.
        let mut junky = Vec::new();
        for e in &encoded {
            junky.extend((0..r.below(20)).map(|_| r.next() as u8 & 0x7F));
            junky.extend_from_slice(e);
        }
        let got = frames(&junky);
        let mut it = got.iter();
        assert!(
            want.iter().all(|w| it.any(|g| g == w)),
            "round {round}: lost a frame among junk"
        );
        // One flipped bit in a single frame: never the original frame.
        let k = r.below(encoded.len());
        let mut flipped = encoded[k].clone();
        let i = r.below(flipped.len());
        flipped[i] ^= 1 << r.below(8);
        let orig = frames(&encoded[k]);
        assert!(
            frames(&flipped).iter().all(|g| !orig.contains(g)),
            "round {round}: bit {i} flipped and still decoded as the original"
        );
        // Truncated anywhere: no panic, never the whole frame.
        let cut = r.below(encoded[k].len());
        assert!(frames(&encoded[k][..cut]).iter().all(|g| !orig.contains(g)));
    }
}
