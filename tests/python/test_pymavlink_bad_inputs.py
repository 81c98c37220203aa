"""pymavlink: bad inputs get the documented answers, and a flood of well-formed messages
full of NaN and infinity does not disturb a hovering vehicle; messages for another
system id are ignored."""

import math

import pytest

import harness
from harness import INF, NAN, mavlink

ACCEPTED = mavlink.MAV_RESULT_ACCEPTED
DENIED = mavlink.MAV_RESULT_DENIED


@pytest.mark.timeout(60)
def test_nan_or_inf_where_a_number_is_needed_is_denied(mav):
    c = mav(speedup=10)
    c.wait_ready()
    cases = [
        ("ARM_DISARM p1=NaN", mavlink.MAV_CMD_COMPONENT_ARM_DISARM, [NAN, 0, 0, 0, 0, 0, 0]),
        ("DO_CHANGE_SPEED speed=inf", mavlink.MAV_CMD_DO_CHANGE_SPEED, [1, INF, -1, 0, 0, 0, 0]),
        ("SET_MESSAGE_INTERVAL id=NaN", mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, [NAN, 100000, 0, 0, 0, 0, 0]),
        ("SET_MESSAGE_INTERVAL interval=inf", mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, [33, INF, 0, 0, 0, 0, 0]),
        ("DO_SET_MODE main=NaN", mavlink.MAV_CMD_DO_SET_MODE, [1, NAN, NAN, 0, 0, 0, 0]),
        ("DO_SET_HOME lat=inf", mavlink.MAV_CMD_DO_SET_HOME, [0, 0, 0, 0, INF, -INF, 300.0]),
        ("REQUEST_MESSAGE id=inf", mavlink.MAV_CMD_REQUEST_MESSAGE, [INF, 0, 0, 0, 0, 0, 0]),
    ]
    results = {}
    for name, cmd, p in cases:
        results[name] = c.command_long(cmd, *p).result
    assert results == {name: DENIED for name, _, _ in cases}
    # Nothing was applied: still disarmed, and the mode did not change.
    hb = c.wait_heartbeat(c.wall(3))
    assert not hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED


@pytest.mark.timeout(60)
def test_unknown_command_is_unsupported(mav):
    c = mav(speedup=10)
    c.wait_heartbeat(c.wall(5))
    unknown = 31999  # not a MAV_CMD in any dialect pymavlink ships
    assert unknown not in mavlink.enums["MAV_CMD"]
    ack = c.command_long(unknown, 1, 2, 3, 4, 5, 6, 7)
    assert ack.result == mavlink.MAV_RESULT_UNSUPPORTED
    # Also as COMMAND_INT.
    ack = c.command_int(unknown, mavlink.MAV_FRAME_GLOBAL, 1, 2, 3, 4, 5, 6, 7.0)
    assert ack.result == mavlink.MAV_RESULT_UNSUPPORTED
    # The ACK goes to the sender.
    assert ack.target_system == 255
    assert ack.get_srcComponent() == 1


def flood(c, rounds):
    """`rounds` x 6 well-formed messages carrying NaN / infinity."""
    ts = c.target
    local_ned = mavlink.MAV_FRAME_LOCAL_NED
    for i in range(rounds):
        v = NAN if i % 2 == 0 else (INF if i % 4 == 1 else -INF)
        # Commands whose numbers are required.
        c.conn.mav.command_long_send(ts, 0, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, v, v, 0, 0, 0, 0, 0)
        c.conn.mav.command_long_send(ts, 0, mavlink.MAV_CMD_DO_REPOSITION, 0, v, 1, 0, v, v, v, v)
        c.conn.mav.command_long_send(ts, 0, mavlink.MAV_CMD_DO_CHANGE_SPEED, 0, 1, v, v, 0, 0, 0, 0)
        c.conn.mav.command_long_send(ts, 0, mavlink.MAV_CMD_DO_SET_MODE, 0, v, v, v, v, v, v, v)
        # Setpoints (offboard is not active; they must not reach the controller either way).
        c.conn.mav.set_position_target_local_ned_send(0, ts, 0, local_ned, 0, v, v, v, v, v, v, v, v, v, v, v)
        c.conn.mav.set_attitude_target_send(0, ts, 0, 0, [v, v, v, v], v, v, v, v)
        # MANUAL_CONTROL has only int16 fields: neutral sticks, extremes in the extensions.
        c.conn.mav.manual_control_send(ts, 0, 0, 500, 0, 0, 0, 0xFF, 32767, -32768,
                                       -32768, 32767, -32768, 32767, -32768, 32767)
        # Unsolicited mission item (no upload in progress) and a parameter.
        c.conn.mav.mission_item_int_send(ts, 0, 0, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                                         mavlink.MAV_CMD_NAV_WAYPOINT, 0, 1, v, v, v, v, 0, 0, v)
        c.conn.mav.param_set_send(ts, 0, b"MIS_TAKEOFF_ALT", v, mavlink.MAV_PARAM_TYPE_REAL32)


@pytest.mark.timeout(150)
def test_nan_inf_flood_does_not_disturb_a_hover(mav):
    c = mav(speedup=10)
    c.wait_ready()
    assert c.param_set("MIS_TAKEOFF_ALT", 10.0).param_value == pytest.approx(10.0)
    c.arm()
    ack = c.command_long(mavlink.MAV_CMD_NAV_TAKEOFF, NAN, NAN, NAN, NAN, NAN, NAN, NAN)
    assert ack.result == ACCEPTED
    c.wait_mode("LOITER", sim_s=60)
    c.wait_sim(5.0)  # settle
    before = [m for m in c.collect(1.0, "LOCAL_POSITION_NED")]
    assert before
    ref = [sum(getattr(m, k) for m in before) / len(before) for k in ("x", "y", "z")]
    hb_before = c.heartbeat_count

    flood(c, rounds=40)  # 40 x 9 = 360 messages, as fast as Python sends them

    # For the next 10 s of simulated time: still heartbeating, still armed and in LOITER,
    # never more than 1 m from where it hovered.
    worst = 0.0
    msgs = c.collect(10.0, ["LOCAL_POSITION_NED", "HEARTBEAT"])
    for m in msgs:
        if m.get_type() == "LOCAL_POSITION_NED":
            for val in (m.x, m.y, m.z):
                assert math.isfinite(val), m
            worst = max(worst, math.dist((m.x, m.y, m.z), ref))
        elif m.get_srcComponent() == 1:
            assert m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
            assert harness.px4_mode_name(m) == "LOITER", harness.px4_mode_name(m)
    assert c.heartbeat_count - hb_before >= 9, "heartbeats stopped"
    assert worst < 1.0, "moved %.2f m during the flood" % worst
    assert c.param_read("MIS_TAKEOFF_ALT").param_value == pytest.approx(10.0)
    # Still controllable: it lands and disarms.
    ack = c.command_long(mavlink.MAV_CMD_NAV_LAND, 0, 0, 0, NAN, NAN, NAN, NAN)
    assert ack.result == ACCEPTED
    c.wait_landed_state(mavlink.MAV_LANDED_STATE_ON_GROUND, sim_s=60)
    c.wait_armed(False, sim_s=30)


@pytest.mark.timeout(60)
def test_messages_for_another_system_are_ignored(mav):
    c = mav(speedup=10, sysid=3)
    c.wait_ready()
    before = c.param_read("MIS_TAKEOFF_ALT").param_value
    new = before + 1.0
    # Addressed to system 4: no ACK, no echo, nothing changes.
    c.conn.mav.command_long_send(4, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    c.conn.mav.param_set_send(4, 1, b"MIS_TAKEOFF_ALT", new, mavlink.MAV_PARAM_TYPE_REAL32)
    c.conn.mav.command_long_send(4, 1, mavlink.MAV_CMD_NAV_TAKEOFF, 0, NAN, NAN, NAN, NAN, NAN, NAN, NAN)
    # Addressed to system 3, component 99 (not the autopilot): ignored as well.
    c.conn.mav.command_long_send(3, 99, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    seen = c.collect(3.0, ["COMMAND_ACK", "PARAM_VALUE", "HEARTBEAT"])
    assert not [m for m in seen if m.get_type() == "COMMAND_ACK"], seen
    assert not [m for m in seen if m.get_type() == "PARAM_VALUE"], seen
    for m in seen:
        if m.get_type() == "HEARTBEAT":
            assert not m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    assert c.param_read("MIS_TAKEOFF_ALT").param_value == pytest.approx(before)
    # The same command addressed to us (system 3, component 0) is acted on.
    ack = c.command_long(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1, target_system=3)
    assert ack.result == ACCEPTED
    c.wait_armed(True)
    ack = c.command_long(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, target_system=3)
    assert ack.result == ACCEPTED
