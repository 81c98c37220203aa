//! Fence and rally points on the real vehicle over real UDP: upload, download and clear
//! of mission types FENCE and RALLY; a failed upload keeps the stored one; a mission
//! crossing the fence is refused with its item number (and a fence the stored mission
//! violates); arming outside the fence is denied; a breach in flight → `GF_ACTION`
//! (hold; return to the closest rally point and land there), with the SYS_STATUS
//! geofence bit. The test steps the simulation itself (unpaced, deterministic).
#![allow(deprecated)]

#[path = "link_fake.rs"]
mod fake;

use fake::{cmd_long, Gcs, Rx};
use mavlink::dialects::common::*;
use quadsitl::autopilot::status::{FlightMode, LandedState};
use quadsitl::link::{LinkConfig, LinkSpec, VehicleLink};
use quadsitl::sim::config::SimConfig;
use quadsitl::sim::runner::build_vehicles;
use quadsitl::sim::vehicle::SimVehicle;
use quadsitl::world::Airframe;

const FENCE: MavMissionType = MavMissionType::MAV_MISSION_TYPE_FENCE;
const RALLY: MavMissionType = MavMissionType::MAV_MISSION_TYPE_RALLY;
const MISSION: MavMissionType = MavMissionType::MAV_MISSION_TYPE_MISSION;
/// [degE7] per metre of latitude (≈).
const E7_PER_M: f64 = 1e7 / 111_195.0;

/// The vehicle, its link to one ground station, and the simulated clock.
struct Sim {
    _rt: tokio::runtime::Runtime,
    v: SimVehicle,
    gcs: Gcs,
    now_us: u64,
    rx: Vec<Rx>,
    home: (i32, i32),
}

impl Sim {
    fn start() -> Self {
        let rt = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .enable_all()
            .build()
            .unwrap();
        let gcs = Gcs::new(255, 190, None);
        let mut v = build_vehicles(&SimConfig::new(Airframe::x650())).remove(0);
        let links = vec![LinkSpec::UdpOut(gcs.addr())];
        v.link = Some(VehicleLink::open(&LinkConfig { sysid: 1, links }, rt.handle()).unwrap());
        let mut s = Self {
            _rt: rt,
            v,
            gcs,
            now_us: 0,
            rx: Vec::new(),
            home: (0, 0),
        };
        s.step(1.5);
        s.home =
            s.rx.iter()
                .rev()
                .find_map(|r| match &r.msg {
                    MavMessage::HOME_POSITION(h) => Some((h.latitude, h.longitude)),
                    _ => None,
                })
                .expect("HOME_POSITION");
        s
    }

    fn step(&mut self, sim_s: f64) {
        for _ in 0..(sim_s * 1000.0).round() as u64 {
            self.v.step(self.now_us, 0.001);
            self.now_us += 1000;
            self.gcs.drain(self.now_us);
        }
        self.rx.extend(self.gcs.take());
    }

    /// Send and step 50 ms; returns what came back in that time.
    /// Send, wait (wall clock, at most 2 s, stepping 1 ms of sim time per try) until the
    /// link has taken it in — a loaded host may deliver late —, then step 50 ms; returns
    /// what came back in that time.
    fn send(&mut self, msg: &MavMessage) -> Vec<Rx> {
        let from = self.rx.len();
        let msgs_in = |s: &Self| s.v.link.as_ref().map_or(0, |l| l.stats().msgs_in);
        let before = msgs_in(self);
        self.gcs.send(msg);
        for _ in 0..2000 {
            if msgs_in(self) > before {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(1));
            self.step(0.001);
        }
        self.step(0.05);
        self.rx[from..].to_vec()
    }

    fn step_until(&mut self, limit_s: f64, what: &str, done: impl Fn(&Self) -> bool) {
        let t0 = self.now_us;
        while !done(self) {
            let texts = fake::texts(&self.rx);
            assert!(
                ((self.now_us - t0) as f64) < limit_s * 1e6,
                "{what}: not within {limit_s} s (mode {:?}, texts {texts:?})",
                self.v.autopilot.mode()
            );
            self.step(0.02);
        }
    }

    fn command(&mut self, cmd: MavCmd, p: [f32; 7]) -> MavResult {
        let rx = self.send(&cmd_long(1, cmd, p, 0));
        fake::acks(&rx)
            .into_iter()
            .find(|(_, a)| a.command == cmd)
            .map(|(_, a)| a.result)
            .unwrap_or_else(|| panic!("no COMMAND_ACK for {cmd:?}"))
    }

    fn set_param(&mut self, name: &str, value: f32, int: bool) {
        let mut id = [0u8; 16];
        id[..name.len()].copy_from_slice(name.as_bytes());
        // INT32 params travel bytewise-encoded.
        let param_value = if int {
            f32::from_bits(value as i32 as u32)
        } else {
            value
        };
        self.send(&MavMessage::PARAM_SET(PARAM_SET_DATA {
            param_value,
            target_system: 1,
            target_component: 1,
            param_id: id.into(),
            param_type: if int {
                MavParamType::MAV_PARAM_TYPE_INT32
            } else {
                MavParamType::MAV_PARAM_TYPE_REAL32
            },
        }));
    }

    /// Upload `items` of `mission_type`; the final MISSION_ACK result.
    fn upload(
        &mut self,
        mission_type: MavMissionType,
        items: &[MISSION_ITEM_INT_DATA],
    ) -> MavMissionResult {
        let mut rx = self.send(&MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count: items.len() as u16,
            target_system: 1,
            target_component: 1,
            mission_type,
            opaque_id: 0,
        }));
        let mut waits = 0;
        loop {
            // A loaded host may deliver the answer a little later: step on a while.
            if waits < 40
                && !rx.iter().any(|r| {
                    matches!(
                        &r.msg,
                        MavMessage::MISSION_ACK(_) | MavMessage::MISSION_REQUEST_INT(_)
                    )
                })
            {
                waits += 1;
                let from = self.rx.len();
                std::thread::sleep(std::time::Duration::from_millis(2));
                self.step(0.01);
                rx = self.rx[from..].to_vec();
                continue;
            }
            waits = 0;
            if let Some(a) = rx.iter().find_map(|r| match &r.msg {
                MavMessage::MISSION_ACK(a) => Some(a.mavtype),
                _ => None,
            }) {
                return a;
            }
            let seq = rx
                .iter()
                .find_map(|r| match &r.msg {
                    MavMessage::MISSION_REQUEST_INT(q) => {
                        assert_eq!(q.mission_type, mission_type);
                        Some(q.seq)
                    }
                    _ => None,
                })
                .expect("a request or an ack");
            let mut it = items[usize::from(seq)].clone();
            it.seq = seq;
            it.mission_type = mission_type;
            rx = self.send(&MavMessage::MISSION_ITEM_INT(it));
        }
    }

    /// Download the stored items of `mission_type`.
    fn download(&mut self, mission_type: MavMissionType) -> Vec<MISSION_ITEM_INT_DATA> {
        let rx = self.send(&MavMessage::MISSION_REQUEST_LIST(
            MISSION_REQUEST_LIST_DATA {
                target_system: 1,
                target_component: 1,
                mission_type,
            },
        ));
        let n = rx
            .iter()
            .find_map(|r| match &r.msg {
                MavMessage::MISSION_COUNT(c) if c.mission_type == mission_type => Some(c.count),
                _ => None,
            })
            .expect("MISSION_COUNT");
        (0..n)
            .map(|seq| {
                let rx = self.send(&MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
                    seq,
                    target_system: 1,
                    target_component: 1,
                    mission_type,
                }));
                rx.iter()
                    .find_map(|r| match &r.msg {
                        MavMessage::MISSION_ITEM_INT(m) if m.seq == seq => Some(m.clone()),
                        _ => None,
                    })
                    .expect("MISSION_ITEM_INT")
            })
            .collect()
    }

    /// A point `n`, `e` metres from home [degE7].
    fn at(&self, n: f64, e: f64) -> (i32, i32) {
        let c = (f64::from(self.home.0) * 1e-7).to_radians().cos();
        (
            self.home.0 + (n * E7_PER_M).round() as i32,
            self.home.1 + (e * E7_PER_M / c).round() as i32,
        )
    }

    /// Metres north, east of home of the latest GLOBAL_POSITION_INT.
    fn ne(&self) -> (f64, f64) {
        let (lat, lon) = self
            .rx
            .iter()
            .rev()
            .find_map(|r| match &r.msg {
                MavMessage::GLOBAL_POSITION_INT(g) => Some((g.lat, g.lon)),
                _ => None,
            })
            .expect("GLOBAL_POSITION_INT");
        let c = (f64::from(self.home.0) * 1e-7).to_radians().cos();
        (
            f64::from(lat - self.home.0) / E7_PER_M,
            f64::from(lon - self.home.1) / E7_PER_M * c,
        )
    }

    /// The latest SYS_STATUS geofence bits (present, healthy).
    fn geofence_bits(&self) -> (bool, bool) {
        self.rx
            .iter()
            .rev()
            .find_map(|r| match &r.msg {
                MavMessage::SYS_STATUS(s) => Some((
                    s.onboard_control_sensors_present
                        .contains(MavSysStatusSensor::MAV_SYS_STATUS_GEOFENCE),
                    s.onboard_control_sensors_health
                        .contains(MavSysStatusSensor::MAV_SYS_STATUS_GEOFENCE),
                )),
                _ => None,
            })
            .expect("SYS_STATUS")
    }

    fn takeoff(&mut self, alt_m: f32) {
        assert_eq!(
            self.command(
                MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
                [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
            ),
            MavResult::MAV_RESULT_ACCEPTED
        );
        let n = f32::NAN;
        let home_alt = self.v.autopilot.home().unwrap().alt_amsl_m as f32;
        assert_eq!(
            self.command(
                MavCmd::MAV_CMD_NAV_TAKEOFF,
                [n, n, n, n, n, n, home_alt + alt_m]
            ),
            MavResult::MAV_RESULT_ACCEPTED
        );
        self.step_until(30.0, "take-off", |s| {
            s.v.autopilot.estimate().pos_ned_m.z < -(f64::from(alt_m) - 0.5)
        });
    }

    /// Fly to `n`, `e` metres from home (DO_REPOSITION as COMMAND_INT).
    fn goto(&mut self, n: f64, e: f64) {
        let (x, y) = self.at(n, e);
        let home_alt = self.v.autopilot.home().unwrap().alt_amsl_m as f32;
        let rx = self.send(&MavMessage::COMMAND_INT(COMMAND_INT_DATA {
            param1: -1.0,
            param2: 1.0,
            param3: 0.0,
            param4: f32::NAN,
            x,
            y,
            z: home_alt + 10.0,
            command: MavCmd::MAV_CMD_DO_REPOSITION,
            target_system: 1,
            target_component: 1,
            frame: MavFrame::MAV_FRAME_GLOBAL,
            current: 0,
            autocontinue: 0,
        }));
        let ok = fake::acks(&rx).iter().any(|(_, a)| {
            a.command == MavCmd::MAV_CMD_DO_REPOSITION && a.result == MavResult::MAV_RESULT_ACCEPTED
        });
        assert!(ok, "reposition accepted");
    }
}

fn fence_item(command: MavCmd, p1: f32, (x, y): (i32, i32)) -> MISSION_ITEM_INT_DATA {
    MISSION_ITEM_INT_DATA {
        param1: p1,
        x,
        y,
        command,
        frame: MavFrame::MAV_FRAME_GLOBAL_INT,
        target_system: 1,
        target_component: 1,
        autocontinue: 1,
        ..Default::default()
    }
}

fn rally_item((x, y): (i32, i32)) -> MISSION_ITEM_INT_DATA {
    MISSION_ITEM_INT_DATA {
        z: 0.0,
        frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        ..fence_item(MavCmd::MAV_CMD_NAV_RALLY_POINT, 0.0, (x, y))
    }
}

fn waypoint((x, y): (i32, i32)) -> MISSION_ITEM_INT_DATA {
    MISSION_ITEM_INT_DATA {
        z: 10.0,
        param2: f32::NAN,
        param4: f32::NAN,
        frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        ..fence_item(MavCmd::MAV_CMD_NAV_WAYPOINT, 0.0, (x, y))
    }
}

/// A square inclusion polygon of half-side `d` m about home, and an exclusion circle.
fn square_and_hole(s: &Sim, d: f64) -> Vec<MISSION_ITEM_INT_DATA> {
    let v = MavCmd::MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION;
    vec![
        fence_item(v, 4.0, s.at(-d, -d)),
        fence_item(v, 4.0, s.at(-d, d)),
        fence_item(v, 4.0, s.at(d, d)),
        fence_item(v, 4.0, s.at(d, -d)),
        fence_item(
            MavCmd::MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION,
            20.0,
            s.at(60.0, 0.0),
        ),
    ]
}

#[test]
fn fence_and_rally_upload_download_clear_and_failed_uploads_keep_the_old_ones() {
    let mut s = Sim::start();
    assert_eq!(s.geofence_bits(), (false, false), "no fence: bit absent");
    let fence = square_and_hole(&s, 100.0);
    assert_eq!(
        s.upload(FENCE, &fence),
        MavMissionResult::MAV_MISSION_ACCEPTED
    );
    let got = s.download(FENCE);
    assert_eq!(got.len(), 5);
    for (a, b) in got.iter().zip(&fence) {
        assert_eq!(
            (a.command, a.param1, a.x, a.y),
            (b.command, b.param1, b.x, b.y)
        );
        assert_eq!(a.mission_type, FENCE);
    }
    s.step(1.1); // SYS_STATUS streams at 1 Hz
    assert_eq!(s.geofence_bits(), (true, true), "fence enabled and healthy");

    // A polygon whose vertex counts disagree: refused, the stored fence untouched.
    let mut bad = fence.clone();
    bad[2].param1 = 3.0;
    assert_eq!(
        s.upload(FENCE, &bad),
        MavMissionResult::MAV_MISSION_INVALID_PARAM1
    );
    assert!(
        fake::texts(&s.rx)
            .iter()
            .any(|t| t.starts_with("fence rejected")),
        "{:?}",
        fake::texts(&s.rx)
    );
    // Two vertices only; a NaN radius.
    assert_eq!(
        s.upload(
            FENCE,
            &[fence_item(
                MavCmd::MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
                2.0,
                s.at(0.0, 0.0)
            )]
        ),
        MavMissionResult::MAV_MISSION_INVALID_PARAM1
    );
    assert_eq!(
        s.upload(
            FENCE,
            &[fence_item(
                MavCmd::MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION,
                f32::NAN,
                s.at(0.0, 0.0)
            )]
        ),
        MavMissionResult::MAV_MISSION_INVALID_PARAM1
    );
    // A waypoint in a fence upload.
    assert_eq!(
        s.upload(FENCE, &[waypoint(s.at(0.0, 0.0))]),
        MavMissionResult::MAV_MISSION_UNSUPPORTED
    );
    assert_eq!(s.download(FENCE).len(), 5, "old fence kept");

    // Rally points: upload, download; a bad one (latitude out of range) keeps them.
    let rally = [rally_item(s.at(50.0, 50.0)), rally_item(s.at(-50.0, 0.0))];
    assert_eq!(
        s.upload(RALLY, &rally),
        MavMissionResult::MAV_MISSION_ACCEPTED
    );
    let got = s.download(RALLY);
    assert_eq!(got.len(), 2);
    assert_eq!(
        (got[1].x, got[1].y, got[1].command),
        (rally[1].x, rally[1].y, rally[1].command)
    );
    let mut far = rally_item(s.at(0.0, 0.0));
    far.x = 950_000_000;
    assert_eq!(
        s.upload(RALLY, &[far]),
        MavMissionResult::MAV_MISSION_INVALID_PARAM5_X
    );
    assert_eq!(s.download(RALLY).len(), 2);

    // Clear each type; the mission is not touched by a fence clear.
    assert_eq!(
        s.upload(MISSION, &[waypoint(s.at(10.0, 0.0))]),
        MavMissionResult::MAV_MISSION_ACCEPTED
    );
    let rx = s.send(&MavMessage::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA {
        target_system: 1,
        target_component: 1,
        mission_type: FENCE,
    }));
    assert!(rx.iter().any(|r| matches!(&r.msg, MavMessage::MISSION_ACK(a) if a.mission_type == FENCE && a.mavtype == MavMissionResult::MAV_MISSION_ACCEPTED)));
    assert_eq!(s.download(FENCE).len(), 0);
    assert_eq!(s.download(RALLY).len(), 2);
    assert_eq!(s.download(MISSION).len(), 1);
    // An empty upload clears too.
    assert_eq!(s.upload(RALLY, &[]), MavMissionResult::MAV_MISSION_ACCEPTED);
    assert_eq!(s.download(RALLY).len(), 0);
    s.step(1.1);
    assert_eq!(
        s.geofence_bits(),
        (false, false),
        "fence cleared: bit absent"
    );
}

#[test]
fn missions_crossing_the_fence_are_refused_with_the_item_and_arming_outside_is_denied() {
    let mut s = Sim::start();
    assert_eq!(
        s.upload(FENCE, &square_and_hole(&s, 100.0)),
        MavMissionResult::MAV_MISSION_ACCEPTED
    );
    // Item 1 lies outside the square.
    let out = [waypoint(s.at(20.0, 0.0)), waypoint(s.at(150.0, 0.0))];
    assert_eq!(s.upload(MISSION, &out), MavMissionResult::MAV_MISSION_ERROR);
    let texts = fake::texts(&s.rx);
    assert!(
        texts.iter().any(|t| t.contains("rejected at item 1")),
        "{texts:?}"
    );
    // Both ends inside, the leg from item 0 to item 1 crosses the exclusion circle.
    let across = [waypoint(s.at(30.0, 0.0)), waypoint(s.at(90.0, 0.0))];
    assert_eq!(
        s.upload(MISSION, &across),
        MavMissionResult::MAV_MISSION_ERROR
    );
    let texts = fake::texts(&s.rx);
    assert!(
        texts
            .iter()
            .any(|t| t.contains("leg from item 0 to item 1")),
        "{texts:?}"
    );
    assert_eq!(s.download(MISSION).len(), 0, "nothing stored");
    // A mission around the hole is fine; then a smaller fence it would leave is refused.
    let ok = [waypoint(s.at(30.0, 40.0)), waypoint(s.at(90.0, 40.0))];
    assert_eq!(
        s.upload(MISSION, &ok),
        MavMissionResult::MAV_MISSION_ACCEPTED
    );
    assert_eq!(
        s.upload(FENCE, &square_and_hole(&s, 50.0)),
        MavMissionResult::MAV_MISSION_ERROR
    );
    let texts = fake::texts(&s.rx);
    assert!(
        texts.iter().any(|t| t.contains("stored mission item 1")),
        "{texts:?}"
    );
    assert_eq!(s.download(FENCE).len(), 5, "the old fence kept");

    // An exclusion circle around home: arming is denied while GF_ACTION ≠ 0.
    let hole = [fence_item(
        MavCmd::MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION,
        10.0,
        s.at(0.0, 0.0),
    )];
    assert_eq!(
        s.upload(MISSION, &[]),
        MavMissionResult::MAV_MISSION_ACCEPTED
    );
    assert_eq!(
        s.upload(FENCE, &hole),
        MavMissionResult::MAV_MISSION_ACCEPTED
    );
    s.step(1.1);
    assert_eq!(s.geofence_bits(), (true, false), "breached on the ground");
    assert_eq!(
        s.command(
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        ),
        MavResult::MAV_RESULT_DENIED
    );
    assert!(fake::texts(&s.rx)
        .iter()
        .any(|t| t.starts_with("Arming denied: vehicle outside geofence")));
    s.set_param("GF_ACTION", 0.0, true);
    assert_eq!(
        s.command(
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        ),
        MavResult::MAV_RESULT_ACCEPTED
    );
}

#[test]
fn a_breach_holds_with_the_default_gf_action() {
    let mut s = Sim::start();
    s.set_param("GF_MAX_HOR_DIST", 30.0, false);
    s.takeoff(10.0);
    s.goto(0.0, 60.0);
    s.step_until(30.0, "breach", |s| {
        s.v.autopilot.mode() == FlightMode::Hold
            && fake::texts(&s.rx)
                .iter()
                .any(|t| t.starts_with("Geofence breached"))
    });
    let texts = fake::texts(&s.rx);
    let t = texts
        .iter()
        .find(|t| t.starts_with("Geofence breached"))
        .unwrap();
    assert!(
        t.contains("GF_MAX_HOR_DIST 30 m") && t.ends_with("holding position"),
        "{t}"
    );
    s.step(5.0);
    assert_eq!(s.geofence_bits(), (true, false));
    let (n, e) = s.ne();
    assert!(
        n.abs() < 5.0 && e > 30.0 && e < 55.0,
        "held just past the limit: {n:.1} N {e:.1} E"
    );
    assert_eq!(s.v.autopilot.mode(), FlightMode::Hold);
}

#[test]
fn a_breach_returns_to_the_closest_rally_point_and_lands_there() {
    let mut s = Sim::start();
    let fence = [fence_item(
        MavCmd::MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION,
        80.0,
        s.at(0.0, 0.0),
    )];
    assert_eq!(
        s.upload(FENCE, &fence),
        MavMissionResult::MAV_MISSION_ACCEPTED
    );
    let rally = [rally_item(s.at(0.0, 60.0)), rally_item(s.at(-60.0, 0.0))];
    assert_eq!(
        s.upload(RALLY, &rally),
        MavMissionResult::MAV_MISSION_ACCEPTED
    );
    s.set_param("GF_ACTION", 3.0, true);
    s.set_param("RTL_RETURN_ALT", 15.0, false);
    s.set_param("RTL_DESCEND_ALT", 10.0, false);
    s.takeoff(10.0);
    s.goto(0.0, 150.0);
    s.step_until(40.0, "return", |s| {
        s.v.autopilot.mode() == FlightMode::ReturnToLaunch
    });
    s.step(0.2); // the STATUSTEXT goes out at the link's next poll
    let texts = fake::texts(&s.rx);
    assert!(
        texts
            .iter()
            .any(|t| t == "Geofence breached: outside the inclusion fence: returning to launch"),
        "{texts:?}"
    );
    s.step(1.1);
    assert_eq!(
        s.geofence_bits(),
        (true, false),
        "breach shows in SYS_STATUS"
    );
    s.step_until(120.0, "landed", |s| {
        s.v.autopilot.landed() == LandedState::OnGround && !s.v.autopilot.armed()
    });
    let (n, e) = s.ne();
    assert!(
        n.abs() < 1.5 && (e - 60.0).abs() < 1.5,
        "landed at the east rally point: {n:.1} N {e:.1} E"
    );
    assert!(fake::texts(&s.rx)
        .iter()
        .any(|t| t == "Geofence: back inside"));
    s.step(1.1);
    assert_eq!(s.geofence_bits(), (true, true));
}
