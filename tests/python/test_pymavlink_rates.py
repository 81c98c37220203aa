"""pymavlink: SET_MESSAGE_INTERVAL changes a message's rate, measured on the messages'
own time_boot_ms (simulated time), not on the wall clock."""

import pytest

from harness import mavlink

GPI = mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT


def measured_rate_hz(c, sim_s):
    """Rate of GLOBAL_POSITION_INT over the next `sim_s` simulated seconds, from the
    messages' time_boot_ms: (n - 1) / (t_last - t_first)."""
    msgs = c.collect(sim_s, "GLOBAL_POSITION_INT")
    stamps = sorted(m.time_boot_ms for m in msgs)
    if len(stamps) < 2:
        return float(len(stamps)) / sim_s
    return (len(stamps) - 1) / ((stamps[-1] - stamps[0]) / 1000.0)


def set_interval(c, msg_id, interval_us):
    ack = c.command_long(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, interval_us)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED, ack
    c.wait_sim(0.5)  # let the old schedule drain


@pytest.mark.timeout(90)
def test_set_message_interval_changes_the_measured_rate(mav):
    c = mav(speedup=5)
    c.wait_heartbeat(c.wall(5))
    c.wait_sim(1.0)
    default_hz = measured_rate_hz(c, 4.0)
    assert default_hz > 0.5, default_hz

    set_interval(c, GPI, 200000)  # 5 Hz
    assert measured_rate_hz(c, 10.0) == pytest.approx(5.0, rel=0.1)

    set_interval(c, GPI, 40000)  # 25 Hz
    assert measured_rate_hz(c, 4.0) == pytest.approx(25.0, rel=0.1)

    set_interval(c, GPI, -1)  # stop
    msgs = c.collect(4.0, ["GLOBAL_POSITION_INT", "ATTITUDE"])
    assert not [m for m in msgs if m.get_type() == "GLOBAL_POSITION_INT"]
    assert [m for m in msgs if m.get_type() == "ATTITUDE"], "other streams must continue"

    set_interval(c, GPI, 0)  # back to the default
    assert measured_rate_hz(c, 4.0) == pytest.approx(default_hz, rel=0.15)


@pytest.mark.timeout(60)
def test_heartbeat_and_attitude_are_stamped_with_simulated_time(mav):
    """time_boot_ms advances at 1 s per simulated second: heartbeats (1 Hz sim) arrive
    about once per second of time_boot_ms."""
    c = mav(speedup=10)
    c.wait_heartbeat(c.wall(5))
    c.wait_sim(0.5)
    stamps = []
    now_ms = c.sim_ms
    for m in c.collect(6.0, ["HEARTBEAT", "ATTITUDE"]):
        if m.get_type() == "ATTITUDE":
            now_ms = max(now_ms, m.time_boot_ms)
        elif m.get_srcComponent() == 1:
            stamps.append(now_ms)
    assert len(stamps) >= 5
    gaps = [(b - a) / 1000.0 for a, b in zip(stamps, stamps[1:])]
    mean = sum(gaps) / len(gaps)
    assert mean == pytest.approx(1.0, abs=0.15), gaps
