"""pymavlink: missions uploaded the MAVWPLoader way (MISSION_COUNT, then the vehicle
requests each item; float MISSION_ITEM and MISSION_ITEM_INT), downloaded back, flown
while watching MISSION_CURRENT and MISSION_ITEM_REACHED; a failed upload keeps the
previous mission."""

import struct

import pytest

import harness
from harness import NAN, mavlink, mission_item_float, mission_item_int

NAV_WAYPOINT = mavlink.MAV_CMD_NAV_WAYPOINT
NAV_TAKEOFF = mavlink.MAV_CMD_NAV_TAKEOFF
NAV_LAND = mavlink.MAV_CMD_NAV_LAND
NAV_RTL = mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH
DO_CHANGE_SPEED = mavlink.MAV_CMD_DO_CHANGE_SPEED
ACC_RAD_M = 2.0


def square_mission(home, make, alt=10.0, side=30.0, end=NAV_LAND):
    """TAKEOFF, three corners of a square, a DO_CHANGE_SPEED, back over home, LAND/RTL."""
    lat0, lon0 = home
    pts = [harness.offset_deg(lat0, lon0, side, 0.0), harness.offset_deg(lat0, lon0, side, side),
           harness.offset_deg(lat0, lon0, 0.0, side)]
    items = [make(0, NAV_TAKEOFF, lat0, lon0, alt, p4=NAN)]
    items.append(make(1, NAV_WAYPOINT, *pts[0], alt, p1=0, p2=ACC_RAD_M, p4=NAN))
    items.append(make(2, DO_CHANGE_SPEED, 0, 0, 0, p1=1, p2=4.0, p3=-1,
                      frame=mavlink.MAV_FRAME_MISSION))
    items.append(make(3, NAV_WAYPOINT, *pts[1], alt, p1=0, p2=ACC_RAD_M, p4=NAN))
    items.append(make(4, NAV_WAYPOINT, *pts[2], alt, p1=1.0, p2=ACC_RAD_M, p4=NAN))
    if end == NAV_LAND:
        items.append(make(5, NAV_LAND, lat0, lon0, 0.0, p4=NAN))
    else:
        items.append(make(5, NAV_RTL, 0, 0, 0, frame=mavlink.MAV_FRAME_MISSION))
    return items


def f32(x):
    return struct.unpack("<f", struct.pack("<f", x))[0]


def assert_same_mission(downloaded, uploaded):
    assert len(downloaded) == len(uploaded)
    for d, u in zip(downloaded, uploaded):
        assert d.seq == u.seq
        assert d.command == u.command, (d, u)
        if u.command in (NAV_WAYPOINT, NAV_TAKEOFF, NAV_LAND):
            # Float MISSION_ITEM carries float32 degrees (about 0.4 m resolution here).
            ux = u.x if isinstance(u.x, int) else int(round(f32(u.x) * 1e7))
            uy = u.y if isinstance(u.y, int) else int(round(f32(u.y) * 1e7))
            assert abs(d.x - ux) <= 2 and abs(d.y - uy) <= 2, (d, u)
            assert d.z == pytest.approx(u.z, abs=0.01), (d, u)
            # MAVSDK rejects downloaded waypoints not in frame 3 (GLOBAL_RELATIVE_ALT).
            assert d.frame in (mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                               mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT), d


def fly_and_watch(c, items, sim_s):
    """Until disarmed after the mission: MISSION_CURRENT seqs, MISSION_ITEM_REACHED seqs,
    the position at each reach, and the final MISSION_CURRENT."""
    current, reached, pos_at = [], [], {}
    last_pos = None
    done = {"landed": False}
    armed_flag = mavlink.MAV_MODE_FLAG_SAFETY_ARMED

    def watch(m):
        nonlocal last_pos
        t = m.get_type()
        if t == "GLOBAL_POSITION_INT":
            last_pos = m
        elif t == "MISSION_CURRENT":
            if not current or current[-1] != m.seq:
                current.append(m.seq)
        elif t == "MISSION_ITEM_REACHED":
            reached.append(m.seq)
            pos_at[m.seq] = last_pos
        elif t == "HEARTBEAT" and m.get_srcComponent() == 1 and reached:
            return not m.base_mode & armed_flag
        return False

    types = ["GLOBAL_POSITION_INT", "MISSION_CURRENT", "MISSION_ITEM_REACHED", "HEARTBEAT"]
    c.recv(types, c.wall(sim_s), cond=watch, what="mission flown and disarmed")
    # Anything still in flight right after the disarm.
    for m in c.collect(2.0, types):
        watch(m)
    return current, reached, pos_at, last_pos


def check_flight(items, current, reached, pos_at):
    n = len(items)
    # MISSION_ITEM_REACHED for every item, DO items included, each once, in order.
    assert reached == list(range(n)), reached
    # MISSION_CURRENT walks forward through the mission.
    assert current == sorted(current), current
    assert current[-1] >= n - 1, current
    # The vehicle was within the acceptance radius (+ 1 s of telemetry lag at <= 5 m/s)
    # of each waypoint when it reported it.
    for it in items:
        if it.command == NAV_WAYPOINT:
            p = pos_at[it.seq]
            lat = it.x / 1e7 if isinstance(it.x, int) else it.x
            lon = it.y / 1e7 if isinstance(it.y, int) else it.y
            d = harness.distance_m(p.lat / 1e7, p.lon / 1e7, lat, lon)
            assert d < ACC_RAD_M + 5.0, "item %d reached %.1f m away" % (it.seq, d)


@pytest.mark.timeout(180)
def test_float_mission_items_upload_download_and_fly(mav):
    c = mav(speedup=20)
    home = c.wait_ready()
    home_ll = (home.latitude / 1e7, home.longitude / 1e7)
    items = square_mission(home_ll, mission_item_float, end=NAV_LAND)
    ack = c.upload(items)
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED, ack
    assert_same_mission(c.download(), items)
    c.arm()
    # pymavlink's set_mode_auto(): MISSION_START. Armed on the ground: takes off into it.
    ack = c.command_long(mavlink.MAV_CMD_MISSION_START, 0, 0)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED, (ack, c.statustexts[-3:])
    c.wait_mode("MISSION", sim_s=5)
    current, reached, pos_at, last = fly_and_watch(c, items, sim_s=240)
    check_flight(items, current, reached, pos_at)
    # Landed at the LAND item (home), and the mission is COMPLETE.
    d = harness.distance_m(last.lat / 1e7, last.lon / 1e7, *home_ll)
    assert d < 1.5, "landed %.2f m from the LAND item" % d
    mc = c.recv("MISSION_CURRENT", c.wall(3))
    assert mc.mission_state == mavlink.MISSION_STATE_COMPLETE, mc
    assert mc.total == len(items), mc


@pytest.mark.timeout(180)
def test_int_mission_items_set_mode_mission_and_rtl_item(mav):
    c = mav(speedup=20)
    home = c.wait_ready()
    home_ll = (home.latitude / 1e7, home.longitude / 1e7)
    assert c.param_set("RTL_RETURN_ALT", 12.0).param_value == pytest.approx(12.0)
    items = square_mission(home_ll, mission_item_int, side=25.0, end=NAV_RTL)
    ack = c.upload(items)
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED, ack
    mc = c.recv("MISSION_CURRENT", c.wall(3), cond=lambda m: m.total == len(items))
    assert mc.mission_state == mavlink.MISSION_STATE_NOT_STARTED, mc
    c.arm()
    c.set_mode("MISSION")
    current, reached, pos_at, last = fly_and_watch(c, items, sim_s=240)
    check_flight(items, current, reached, pos_at)
    d = harness.distance_m(last.lat / 1e7, last.lon / 1e7, *home_ll)
    assert d < 1.5, "returned to %.2f m from home" % d


@pytest.mark.timeout(90)
def test_failed_upload_keeps_the_previous_mission(mav):
    c = mav(speedup=10)
    home = c.wait_ready()
    home_ll = (home.latitude / 1e7, home.longitude / 1e7)
    good = square_mission(home_ll, mission_item_int)[:4]
    assert c.upload(good).type == mavlink.MAV_MISSION_ACCEPTED
    bad = square_mission(home_ll, mission_item_int, side=50.0)
    bad[3].x = 950000000  # latitude 95°
    ack = c.upload(bad)
    assert ack.type == mavlink.MAV_MISSION_INVALID_PARAM5_X, ack
    assert_same_mission(c.download(), good)
    # A float item with latitude 95° is refused the same way.
    badf = square_mission(home_ll, mission_item_float)
    badf[1].x = 95.0
    ack = c.upload(badf)
    assert ack.type == mavlink.MAV_MISSION_INVALID_PARAM5_X, ack
    assert_same_mission(c.download(), good)
    mc = c.recv("MISSION_CURRENT", c.wall(3))
    assert mc.total == len(good), mc


@pytest.mark.timeout(60)
def test_a_long_refusal_reason_arrives_whole_in_statustext_chunks(mav):
    """A reason over 50 bytes comes as MAVLink 2 chunks (shared id, chunk_seq 0.., every
    chunk but the last 50 bytes) that join into the whole text, as MAVProxy joins them."""
    c = mav(speedup=10)
    home = c.wait_ready()
    lat0, lon0 = home.latitude / 1e7, home.longitude / 1e7
    items = [mission_item_int(0, NAV_TAKEOFF, lat0, lon0, 10.0, p4=NAN),
             mission_item_int(1, mavlink.MAV_CMD_DO_JUMP, p1=99, p2=1, frame=mavlink.MAV_FRAME_MISSION)]
    n = len(c.statustext_chunks)
    ack = c.upload(items)
    assert ack.type == mavlink.MAV_MISSION_INVALID_SEQUENCE, ack
    want = "mission rejected at item 1: DO_JUMP target 99 is outside the mission (2 items)"
    timeout = c.wall(3)
    while True:
        chunks = [ch for ch in c.statustext_chunks[n:] if ch[0] != 0]
        if chunks and len(chunks[-1][2]) < 50:
            break
        c.recv("STATUSTEXT", timeout, what="the last chunk of the refusal")
    ids = {ch[0] for ch in chunks}
    assert len(ids) == 1, chunks
    assert [ch[1] for ch in chunks] == list(range(len(chunks))), chunks
    assert all(len(ch[2]) == 50 for ch in chunks[:-1]), chunks
    assert "".join(ch[2] for ch in chunks) == want, chunks
