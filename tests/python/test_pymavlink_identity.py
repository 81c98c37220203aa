"""pymavlink: who the vehicle says it is (HEARTBEAT, modes, AUTOPILOT_VERSION), process
lifecycle, and the harness's crash reporting."""

import pytest

import harness
from harness import mavlink, mavutil


@pytest.mark.timeout(60)
def test_heartbeat_identifies_a_px4_quadrotor(mav):
    c = mav(speedup=10, sysid=7)
    hb = c.wait_heartbeat(c.wall(5))
    # pymavlink's own wait_heartbeat locked onto the vehicle too.
    assert c.conn.wait_heartbeat(timeout=c.wall(2)) is not None
    assert c.conn.target_system == 7
    assert hb.get_srcSystem() == 7
    assert hb.get_srcComponent() == 1
    assert hb.type == mavlink.MAV_TYPE_QUADROTOR
    assert hb.autopilot == mavlink.MAV_AUTOPILOT_PX4
    assert hb.base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert not hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    # MAVLink 2 framing (magic 0xFD)
    assert hb.get_msgbuf()[0] == 0xFD
    # Heartbeats come at 1 Hz of simulated time: 5 in 5 s (±1 for the window edges).
    hbs = c.collect(5.0, "HEARTBEAT")
    hbs = [h for h in hbs if h.get_srcComponent() == 1]
    assert 4 <= len(hbs) <= 6, len(hbs)
    # Only component 1 sends HEARTBEAT.
    others = [h for h in hbs if h.get_srcComponent() != 1]
    assert not others


@pytest.mark.timeout(60)
def test_mode_mapping_is_px4s_table(mav):
    c = mav(speedup=10)
    c.wait_heartbeat(c.wall(5))
    mapping = c.conn.mode_mapping()
    assert mapping is mavutil.px4_map
    for name in ("MANUAL", "ALTCTL", "POSCTL", "LOITER", "MISSION", "RTL", "LAND", "OFFBOARD", "TAKEOFF"):
        assert name in mapping
    # The vehicle's custom_mode decodes to a PX4 mode pymavlink knows.
    assert c.conn.flightmode != "UNKNOWN"
    assert harness.px4_mode_name(c.last["HEARTBEAT"]) != "UNKNOWN"


@pytest.mark.timeout(60)
def test_autopilot_version_on_request(mav):
    c = mav(speedup=10)
    c.wait_heartbeat(c.wall(5))
    av = c.request_message(mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION, "AUTOPILOT_VERSION")
    assert av.get_srcComponent() == 1
    need = (mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2 | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT
            | mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
            | mavlink.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
            | mavlink.MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET)
    assert av.capabilities & need == need, hex(av.capabilities)
    assert av.flight_sw_version != 0
    # Same answer twice (stable version and UID).
    av2 = c.request_message(mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION, "AUTOPILOT_VERSION")
    assert (av2.uid, av2.flight_sw_version) == (av.uid, av.flight_sw_version)


@pytest.mark.timeout(60)
def test_sigterm_ends_the_process_cleanly(mav):
    c = mav(speedup=10)
    c.wait_heartbeat(c.wall(5))
    rc = c.vehicle.stop(timeout_s=10)
    assert rc == 0, "exit code %s after SIGTERM\n%s" % (rc, c.vehicle.stderr_tail())


@pytest.mark.timeout(30)
def test_bad_airframe_exits_nonzero_with_a_message(tmp_path):
    port = harness.free_udp_port()
    v = harness.Vehicle(["udpout:127.0.0.1:%d" % port], speedup=10,
                        extra=["--airframe", "no-such-airframe"], log_dir=tmp_path).start()
    try:
        v.proc.wait(20)
    finally:
        v.stop()
    assert v.proc.returncode not in (0, None)
    assert "no-such-airframe" in v.stderr_tail()
    # The harness reports such a death with the stderr.
    v.stopped = False
    with pytest.raises(harness.VehicleDied, match="no-such-airframe"):
        v.check_alive()


@pytest.mark.timeout(60)
def test_mavlink1_request_is_answered(mav):
    """A MAVLink 1 frame (PARAM_REQUEST_READ) is accepted and answered."""
    c = mav(speedup=10)
    c.wait_heartbeat(c.wall(5))
    c.conn.mav.param_request_read_send(c.target, 0, b"MIS_TAKEOFF_ALT", -1, force_mavlink1=True)
    pv = c.recv("PARAM_VALUE", 5.0, cond=lambda m: m.param_id == "MIS_TAKEOFF_ALT")
    assert pv.param_type == mavlink.MAV_PARAM_TYPE_REAL32
