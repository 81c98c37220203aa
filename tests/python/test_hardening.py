"""Issue 14 against the real binary with pymavlink: absurd homes refused, the heartbeat
cannot be switched off, a listen-only udpin client keeps its telemetry, frames with
undefined incompat flags are not executed, a lying client changes nothing, and a short
flood keeps the simulated clock and a quiet ground station served."""

import struct
import time

import pytest

import harness
from harness import mavlink
import load_flood


@pytest.mark.timeout(60)
def test_do_set_home_at_null_island_or_out_of_range_is_refused(mav):
    c = mav(speedup=20)
    home = c.wait_ready()
    for p, what in [((0, 0, 0, 0, 0, 0, 0), "km away"),
                    ((0, 0, 0, 0, harness.HOME[0], harness.HOME[1], 3.0e6), "out of range")]:
        since = len(c.statustexts)
        ack = c.command_long(mavlink.MAV_CMD_DO_SET_HOME, *p)
        assert ack.result == mavlink.MAV_RESULT_DENIED, ack
        text = c.wait_statustext(since, cond=lambda t: t.startswith("Home refused"))
        assert what in text, text
    now = c.request_message(mavlink.MAVLINK_MSG_ID_HOME_POSITION, "HOME_POSITION")
    assert (now.latitude, now.longitude, now.altitude) == (home.latitude, home.longitude, home.altitude)


@pytest.mark.timeout(60)
def test_heartbeat_interval_is_denied_and_heartbeats_continue(mav):
    c = mav(speedup=20)
    c.wait_heartbeat(c.wall(5))
    ack = c.command_long(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0, -1)
    assert ack.result == mavlink.MAV_RESULT_DENIED, ack
    hbs = [m for m in c.collect(5.0, "HEARTBEAT") if m.get_srcComponent() == 1]
    assert len(hbs) >= 4, len(hbs)


@pytest.mark.timeout(60)
def test_a_listen_only_udpin_client_keeps_its_telemetry(quadsitl):
    """One heartbeat, then only listening, for longer than the old 10 s peer timeout."""
    port = harness.free_udp_port()
    quadsitl(["udpin:127.0.0.1:%d" % port], speedup=2)
    conn = harness.mavutil.mavlink_connection("udpout:127.0.0.1:%d" % port, source_system=255)
    try:
        # Say hello until the vehicle (still starting) answers, then only listen.
        deadline = time.monotonic() + 10.0
        while conn.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5) is None:
            assert time.monotonic() < deadline, "no telemetry"
            conn.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        end = time.monotonic() + 11.0
        while time.monotonic() < end:
            conn.recv_match(blocking=True, timeout=0.5)
        got = [conn.recv_match(type="ATTITUDE", blocking=True, timeout=3) for _ in range(3)]
        assert all(got), "telemetry stopped after 11 s of listening"
    finally:
        conn.close()


@pytest.mark.timeout(60)
def test_undefined_incompat_flags_are_not_executed(mav):
    c = mav(speedup=20)
    c.wait_ready()
    m = mavlink.MAVLink_command_long_message(1, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0,
                                             1, 0, 0, 0, 0, 0, 0)
    raw = bytearray(m.pack(mavlink.MAVLink(None, srcSystem=255, srcComponent=190)))
    assert raw[0] == 0xFD
    raw[2] |= 0x04
    from pymavlink.generator.mavcrc import x25crc
    crc = x25crc(bytes(raw[1:-2]))
    crc.accumulate(struct.pack("B", m.crc_extra))
    raw[-2:] = struct.pack("<H", crc.crc)
    c.conn.write(bytes(raw))  # to the vehicle's address, as pymavlink learnt it
    assert c.try_recv("COMMAND_ACK", 2.0) is None, "a frame with incompat 0x04 was answered"
    hb = c.recv("HEARTBEAT", 5.0, cond=lambda m: m.get_srcComponent() == 1)
    assert not hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED


@pytest.mark.timeout(60)
def test_a_lying_client_changes_nothing(mav):
    c = mav(speedup=20)
    c.wait_ready()
    before = c.param_read("MIS_TAKEOFF_ALT").param_value
    since = len(c.statustexts)
    echo = c.param_set("MIS_TAKEOFF_ALT", 3.4e38)
    assert echo.param_value == before
    assert c.wait_statustext(since, cond=lambda t: t.startswith("param rejected"))
    # A mission item for a transfer never started.
    since = len(c.statustexts)
    c.conn.mav.send(harness.mission_item_int(0, mavlink.MAV_CMD_NAV_WAYPOINT, 44.29, 20.44, 10))
    ack = c.recv("MISSION_ACK", 5.0)
    assert ack.type == mavlink.MAV_MISSION_ERROR, ack
    assert c.wait_statustext(since, cond=lambda t: "No transfer" in t)
    assert c.download() == []
    # Offboard at 1e6 m: dropped with a reason.
    since = len(c.statustexts)
    c.conn.mav.set_position_target_local_ned_send(0, c.target, 1, mavlink.MAV_FRAME_LOCAL_NED,
                                                  0x0DF8, 1e6, 0, -10, 0, 0, 0, 0, 0, 0, 0, 0)
    text = c.wait_statustext(since, cond=lambda t: t.startswith("Setpoint refused"))
    assert text == "Setpoint refused: 1000 km from home (max 50 km)", text


@pytest.mark.timeout(90)
def test_a_short_flood_keeps_the_clock_and_the_quiet_ground_station(tmp_path):
    """The CI variant of load_flood.py: 4 flooders for 6 s at --speedup 1 (nice 19, so
    the 2-core CI host measures the vehicle, not its own scheduler). Loose bounds: the
    full figures are in docs/reliability.md."""
    r = load_flood.run(flooders=4, seconds=6.0, speedup=1.0, nice=19)
    assert r["vehicle_alive"], r
    assert r["flood_datagrams_sent"] > 10_000, r
    assert r["sim_wall_ratio"] >= 0.95, r
    assert r["max_heartbeat_gap_s"] <= 2.0, r
    assert r["gpi_rate_per_sim_s"] == pytest.approx(10.0, rel=0.1), r
    assert r["commands_lost"] == 0 and r["acks_for_others"] == 0, r
