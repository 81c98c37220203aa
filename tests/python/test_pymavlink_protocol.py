"""pymavlink: the protocol corners of issue 4 — two clients at once (telemetry to both,
either commands, a second concurrent mission upload DENIED), a silent uploader
(re-requests about once a simulated second, then OPERATION_CANCELLED), FENCE / RALLY
unsupported, MAVLink FTP NAK, TIMESYNC, GET_HOME_POSITION / DO_SET_HOME,
MISSION_SET_CURRENT, a retransmitted command acknowledged again."""

import struct

import pytest

import harness
from harness import mavlink, mission_item_int

NAV_WAYPOINT = mavlink.MAV_CMD_NAV_WAYPOINT


def small_mission(home_ll, n=4):
    items = [mission_item_int(0, mavlink.MAV_CMD_NAV_TAKEOFF, *home_ll, 10.0, p4=float("nan"))]
    for i in range(1, n):
        lat, lon = harness.offset_deg(*home_ll, 10.0 * i, 0.0)
        items.append(mission_item_int(i, NAV_WAYPOINT, lat, lon, 10.0, p2=2.0, p4=float("nan")))
    return items


@pytest.mark.timeout(90)
def test_two_clients_share_the_vehicle_and_a_second_upload_is_denied(quadsitl):
    pa, pb = harness.free_udp_port(), harness.free_udp_port()
    a = harness.MavClient(pa, source_system=255)
    b = harness.MavClient(pb, source_system=254)
    try:
        v = quadsitl(["udpout:127.0.0.1:%d" % pa, "udpout:127.0.0.1:%d" % pb], speedup=10)
        a.vehicle = b.vehicle = v
        a.sysid = b.sysid = v.sysid
        home = a.wait_ready()
        b.wait_ready()
        home_ll = (home.latitude / 1e7, home.longitude / 1e7)
        # B arms; A sees it; A disarms; B sees it.
        b.arm()
        a.wait_armed(True)
        ack = a.command_long(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0)
        assert ack.result == mavlink.MAV_RESULT_ACCEPTED
        b.wait_armed(False)
        # A starts an upload and stalls after the first request; B's upload is DENIED.
        items = small_mission(home_ll)
        a.conn.mav.mission_count_send(a.target, 0, len(items), mavlink.MAV_MISSION_TYPE_MISSION)
        req = a.recv(["MISSION_REQUEST_INT", "MISSION_REQUEST"], 5.0)
        assert req.seq == 0 and req.target_system == 255, req
        b.conn.mav.mission_count_send(b.target, 0, 2, mavlink.MAV_MISSION_TYPE_MISSION)
        ack_b = b.recv("MISSION_ACK", 5.0)
        assert ack_b.type == mavlink.MAV_MISSION_DENIED, ack_b
        assert ack_b.target_system == 254
        # A finishes its upload normally.
        a.conn.mav.send(items[0])
        m = a.recv(["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], 5.0)
        while m.get_type() != "MISSION_ACK":
            a.conn.mav.send(items[m.seq])
            m = a.recv(["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], 5.0)
        assert m.type == mavlink.MAV_MISSION_ACCEPTED, m
        assert len(b.download()) == len(items)
    finally:
        a.close()
        b.close()


@pytest.mark.timeout(90)
def test_silent_uploader_is_re_requested_then_cancelled(mav):
    c = mav(speedup=20)
    home = c.wait_ready()
    home_ll = (home.latitude / 1e7, home.longitude / 1e7)
    old = small_mission(home_ll, 3)
    assert c.upload(old).type == mavlink.MAV_MISSION_ACCEPTED
    n_text = len(c.statustexts)
    c.conn.mav.mission_count_send(c.target, 0, 5, mavlink.MAV_MISSION_TYPE_MISSION)
    asked = []  # simulated time of each request for seq 0
    ack = None
    while ack is None:
        m = c.recv(["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], c.wall(60),
                   what="re-requests and a final MISSION_ACK")
        if m.get_type() == "MISSION_ACK":
            ack = m
        else:
            assert m.seq == 0, m
            asked.append(c.sim_ms / 1000.0)
    assert ack.type == mavlink.MAV_MISSION_OPERATION_CANCELLED, ack
    assert len(asked) >= 3, asked
    gaps = [b - a for a, b in zip(asked, asked[1:])]
    assert 0.5 <= sum(gaps) / len(gaps) <= 2.0, gaps  # "about once a second"
    c.wait_statustext(n_text, what="about the cancelled upload")
    assert len(c.download()) == len(old)


@pytest.mark.timeout(60)
def test_fence_and_rally_uploads_are_their_own_and_refuse_mission_items(mav):
    # FENCE and RALLY are served (tests/python/test_fence_rally.py); here: an upload of
    # either type asks for items of that type, refuses a waypoint with UNSUPPORTED, and
    # leaves the stored mission alone; an empty store downloads as count 0.
    c = mav(speedup=10)
    home = c.wait_ready()
    home_ll = (home.latitude / 1e7, home.longitude / 1e7)
    assert c.upload(small_mission(home_ll, 2)).type == mavlink.MAV_MISSION_ACCEPTED
    for mtype in (mavlink.MAV_MISSION_TYPE_FENCE, mavlink.MAV_MISSION_TYPE_RALLY):
        c.conn.mav.mission_count_send(c.target, 0, 1, mtype)
        req = c.recv(["MISSION_REQUEST_INT", "MISSION_ACK"], 5.0)
        assert req.get_type() == "MISSION_REQUEST_INT" and req.seq == 0 and req.mission_type == mtype, req
        c.conn.mav.mission_item_int_send(c.target, 0, 0, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                                         mavlink.MAV_CMD_NAV_WAYPOINT, 0, 1, 0, 0, 0, 0,
                                         int(home_ll[0] * 1e7), int(home_ll[1] * 1e7), 10.0, mtype)
        ack = c.recv("MISSION_ACK", 5.0)
        assert ack.type == mavlink.MAV_MISSION_UNSUPPORTED, ack
        assert ack.mission_type == mtype, ack
        c.conn.mav.mission_request_list_send(c.target, 0, mtype)
        m = c.recv("MISSION_COUNT", 5.0)
        assert m.count == 0 and m.mission_type == mtype, m
    assert len(c.download()) == 2


@pytest.mark.timeout(60)
def test_mavlink_ftp_gets_a_nak(mav):
    c = mav(speedup=10)
    c.wait_heartbeat(c.wall(5))
    seq, opcode_open_ro = 7, 4
    path = b"@PARAM/param.pck"
    header = struct.pack("<HBBBBBBI", seq, 0, opcode_open_ro, len(path), 0, 0, 0, 0)
    payload = list(header + path) + [0] * (251 - len(header) - len(path))
    c.conn.mav.file_transfer_protocol_send(0, c.target, 0, payload)
    r = c.recv("FILE_TRANSFER_PROTOCOL", 5.0)
    rseq, _session, opcode, _size, req_opcode = struct.unpack("<HBBBB", bytes(r.payload[:6]))
    assert opcode == 129, "expected NAK (129), got opcode %d" % opcode
    assert req_opcode == opcode_open_ro
    assert rseq == seq + 1


@pytest.mark.timeout(60)
def test_timesync_is_answered(mav):
    c = mav(speedup=10)
    c.wait_heartbeat(c.wall(5))
    ts1 = 1234567890123
    c.conn.mav.timesync_send(0, ts1)
    r = c.recv("TIMESYNC", 5.0, cond=lambda m: m.ts1 == ts1)
    assert r.tc1 != 0


@pytest.mark.timeout(60)
def test_home_position_on_request_and_do_set_home(mav):
    c = mav(speedup=10, home=(47.3977, 8.5456, 488.0))
    c.wait_ready()
    ack = c.command_long(mavlink.MAV_CMD_GET_HOME_POSITION)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED
    h = c.recv("HOME_POSITION", 5.0)
    assert h.latitude == pytest.approx(473977000, abs=20)  # 20e-7 deg ~ 0.2 m
    assert h.longitude == pytest.approx(85456000, abs=20)
    assert h.altitude / 1000.0 == pytest.approx(488.0, abs=0.5)
    lat, lon = harness.offset_deg(47.3977, 8.5456, 5.0, 5.0)
    # COMMAND_INT: degE7 integers (a COMMAND_LONG float32 latitude is only good to ~0.4 m).
    ack = c.command_int(mavlink.MAV_CMD_DO_SET_HOME, mavlink.MAV_FRAME_GLOBAL, 0, 0, 0, 0,
                        int(round(lat * 1e7)), int(round(lon * 1e7)), 489.0)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED
    h = c.request_message(mavlink.MAVLINK_MSG_ID_HOME_POSITION, "HOME_POSITION")
    assert h.latitude == pytest.approx(round(lat * 1e7), abs=2)
    assert h.longitude == pytest.approx(round(lon * 1e7), abs=2)
    assert h.altitude / 1000.0 == pytest.approx(489.0, abs=0.01)


@pytest.mark.timeout(60)
def test_mission_set_current_is_answered_with_mission_current(mav):
    c = mav(speedup=10)
    home = c.wait_ready()
    items = small_mission((home.latitude / 1e7, home.longitude / 1e7), 4)
    assert c.upload(items).type == mavlink.MAV_MISSION_ACCEPTED
    c.conn.mav.mission_set_current_send(c.target, 0, 2)
    mc = c.recv("MISSION_CURRENT", c.wall(2), cond=lambda m: m.seq == 2)
    assert mc.total == 4


@pytest.mark.timeout(60)
def test_retransmitted_command_is_acknowledged_again(mav):
    c = mav(speedup=10)
    c.wait_ready()
    first = c.command_long(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1, confirmation=0)
    again = c.command_long(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1, confirmation=1)
    assert first.result == again.result == mavlink.MAV_RESULT_ACCEPTED
    c.wait_armed(True)
    ack = c.command_long(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED
    c.wait_armed(False)
