"""`--autopilot ardupilot`: the status messages ArduPilot ground stations ask for with
REQUEST_DATA_STREAM / SET_MESSAGE_INTERVAL (NAV_CONTROLLER_OUTPUT, RC_CHANNELS, VIBRATION,
POWER_STATUS), off until asked and then carrying the vehicle's state: the pilot input of
RC_CHANNELS_OVERRIDE, and the distance and bearing to the waypoint flown in AUTO.
Over pymavlink `tcp:`, vehicle at --speedup 40, waits on the simulated clock."""

import pytest

import harness
from harness import mavlink
from test_ardupilot_pymavlink import SPEEDUP, TcpClient, free_tcp_port, ready_home, takeoff


def start(quadsitl):
    port = free_tcp_port()
    v = quadsitl(["tcpin:127.0.0.1:%d" % port], speedup=SPEEDUP, extra=["--autopilot", "ardupilot"])
    c = TcpClient(port, v)
    c.wait_heartbeat(c.wall(5))
    return c


@pytest.mark.timeout(120)
def test_ardupilot_status_messages_on_request(quadsitl):
    c = start(quadsitl)
    try:
        extra = ("NAV_CONTROLLER_OUTPUT", "RC_CHANNELS", "VIBRATION", "POWER_STATUS")
        with pytest.raises(AssertionError):
            c.recv(list(extra), c.wall(2))  # off until asked
        # The groups ArduCopter puts them in.
        for group in (mavlink.MAV_DATA_STREAM_EXTENDED_STATUS, mavlink.MAV_DATA_STREAM_RC_CHANNELS,
                      mavlink.MAV_DATA_STREAM_EXTRA3, mavlink.MAV_DATA_STREAM_POSITION):
            c.conn.mav.request_data_stream_send(c.target, 0, group, 4, 1)
        p = c.recv("POWER_STATUS", c.wall(3))
        assert p.Vcc == 5000 and p.flags & mavlink.MAV_POWER_STATUS_BRICK_VALID
        rc = c.recv("RC_CHANNELS", c.wall(3))
        assert (rc.chancount, rc.chan3_raw) == (4, 1000), rc
        vib = c.recv("VIBRATION", c.wall(3))
        assert 0.0 <= vib.vibration_z < 5.0, vib
        # SET_MESSAGE_INTERVAL works for them too; MESSAGE_INTERVAL reads it back.
        ack = c.command_long(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, p1=62, p2=100000)
        assert ack.result == mavlink.MAV_RESULT_ACCEPTED
        ack = c.command_long(mavlink.MAV_CMD_GET_MESSAGE_INTERVAL, p1=62)
        assert ack.result == mavlink.MAV_RESULT_ACCEPTED
        iv = c.recv("MESSAGE_INTERVAL", 5, cond=lambda m: m.message_id == 62)
        assert iv.interval_us == 100000
        # RC_CHANNELS reports the pilot input the vehicle holds (MAVProxy `rc 3 1500`).
        c.conn.mav.rc_channels_override_send(c.target, 1, 1600, 0, 1500, 0, 0, 0, 0, 0)
        rc = c.recv("RC_CHANNELS", c.wall(3), cond=lambda m: m.chan3_raw == 1500)
        assert (rc.chan1_raw, rc.chan2_raw, rc.chan4_raw) == (1600, 1500, 1500), rc
        c.conn.mav.rc_channels_override_send(c.target, 1, 1500, 0, 1000, 0, 0, 0, 0, 0)
        c.recv("RC_CHANNELS", c.wall(3), cond=lambda m: m.chan3_raw == 1000)
        # NAV_CONTROLLER_OUTPUT in AUTO: the distance and bearing to the current waypoint.
        _, hlat, hlon = ready_home(c)
        east = harness.offset_deg(hlat, hlon, 0.0, 60.0)
        rel = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
        items = [
            harness.mission_item_int(0, mavlink.MAV_CMD_NAV_WAYPOINT, hlat, hlon, 0.0,
                                     frame=mavlink.MAV_FRAME_GLOBAL_INT),
            harness.mission_item_int(1, mavlink.MAV_CMD_NAV_WAYPOINT, east[0], east[1], 10.0,
                                     frame=rel),
        ]
        assert c.upload(items).type == mavlink.MAV_MISSION_ACCEPTED, c.statustexts[-3:]
        nav = c.recv("NAV_CONTROLLER_OUTPUT", c.wall(3))
        assert nav.wp_dist == 0, "no waypoint outside AUTO"
        takeoff(c, 10.0)
        assert c.ap_set_mode("AUTO").result == mavlink.MAV_RESULT_ACCEPTED
        c.wait_ap_mode("AUTO")
        first = c.recv("NAV_CONTROLLER_OUTPUT", c.wall(3), cond=lambda m: m.wp_dist > 0)
        assert 45 <= first.wp_dist <= 65, first
        assert abs(first.target_bearing - 90) <= 3, first
        near = c.recv("NAV_CONTROLLER_OUTPUT", c.wall(60), cond=lambda m: m.wp_dist < 10,
                      what="closing on the waypoint")
        assert near.wp_dist < first.wp_dist
        assert abs(near.alt_error) < 2.0, near
    finally:
        c.close()


@pytest.mark.timeout(60)
def test_px4_personality_does_not_serve_them(mav):
    c = mav(speedup=SPEEDUP)
    c.wait_heartbeat(c.wall(5))
    for msgid in (62, 65, 241, 125):
        ack = c.command_long(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, p1=msgid, p2=100000)
        assert ack.result == mavlink.MAV_RESULT_UNSUPPORTED, msgid
        ack = c.command_long(mavlink.MAV_CMD_REQUEST_MESSAGE, p1=msgid)
        assert ack.result == mavlink.MAV_RESULT_UNSUPPORTED, msgid
