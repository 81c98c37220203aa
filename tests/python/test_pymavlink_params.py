"""pymavlink: the parameter protocol (list, read by name and index, set with echo, range
check with an unchanged echo and a STATUSTEXT, INT32 bytewise encoding)."""

import math
import time

import pytest

import harness
from harness import mavlink

REAL32 = mavlink.MAV_PARAM_TYPE_REAL32
INT32 = mavlink.MAV_PARAM_TYPE_INT32


@pytest.mark.timeout(60)
def test_param_request_list_gives_every_index_once(mav):
    c = mav(speedup=10)
    c.wait_heartbeat(c.wall(5))
    c.conn.mav.param_request_list_send(c.target, 0)
    first = c.recv("PARAM_VALUE", 5.0)
    count = first.param_count
    assert count >= 3
    got = {first.param_index: first}
    # Collect until every index arrived; re-request missing ones by index like MAVSDK.
    deadline = time.monotonic() + 20.0
    while len(got) < count and time.monotonic() < deadline:
        m = c.try_recv("PARAM_VALUE", 1.0)
        if m is None:
            for i in range(count):
                if i not in got:
                    c.conn.mav.param_request_read_send(c.target, 0, b"", i)
            continue
        assert m.param_count == count, m
        assert 0 <= m.param_index < count, m
        got.setdefault(m.param_index, m)
    assert sorted(got) == list(range(count))
    names = [m.param_id for m in got.values()]
    assert len(set(names)) == count, "duplicate names"
    for n in names:
        assert 0 < len(n) <= 16
    for need in ("MIS_TAKEOFF_ALT", "RTL_RETURN_ALT", "SYS_FAILURE_EN"):
        assert need in names
    for m in got.values():
        assert m.param_type in (REAL32, INT32), m
        if m.param_type == REAL32:
            assert math.isfinite(m.param_value), m


@pytest.mark.timeout(60)
def test_param_read_by_name_and_by_index(mav):
    c = mav(speedup=10)
    c.wait_heartbeat(c.wall(5))
    by_name = c.param_read("MIS_TAKEOFF_ALT")
    assert by_name.param_type == REAL32
    assert 0 <= by_name.param_index < by_name.param_count
    c.conn.mav.param_request_read_send(c.target, 0, b"", by_name.param_index)
    by_index = c.recv("PARAM_VALUE", 5.0, cond=lambda m: m.param_index == by_name.param_index)
    assert by_index.param_id == "MIS_TAKEOFF_ALT"
    assert by_index.param_value == by_name.param_value
    # Unknown name: no PARAM_VALUE for it.
    c.conn.mav.param_request_read_send(c.target, 0, b"NO_SUCH_PARAM", -1)
    assert c.try_recv("PARAM_VALUE", 2.0, cond=lambda m: m.param_id == "NO_SUCH_PARAM") is None


@pytest.mark.timeout(60)
def test_param_set_valid_value_is_echoed_and_kept(mav):
    c = mav(speedup=10)
    c.wait_heartbeat(c.wall(5))
    before = c.param_read("MIS_TAKEOFF_ALT")
    new = 7.5 if before.param_value != 7.5 else 6.25
    echo = c.param_set("MIS_TAKEOFF_ALT", new)
    assert echo.param_type == REAL32
    assert echo.param_value == pytest.approx(new, abs=1e-5)
    assert echo.param_index == before.param_index
    assert c.param_read("MIS_TAKEOFF_ALT").param_value == pytest.approx(new, abs=1e-5)


@pytest.mark.timeout(60)
def test_param_set_out_of_range_echoes_the_unchanged_value_with_a_statustext(mav):
    c = mav(speedup=10)
    c.wait_heartbeat(c.wall(5))
    before = c.param_read("MIS_TAKEOFF_ALT").param_value
    n_text = len(c.statustexts)
    echo = c.param_set("MIS_TAKEOFF_ALT", 1.0e6)
    assert echo.param_value == pytest.approx(before, abs=1e-6)
    c.wait_statustext(n_text, cond=lambda t: "MIS_TAKEOFF_ALT" in t.upper(), what="naming MIS_TAKEOFF_ALT")
    assert c.param_read("MIS_TAKEOFF_ALT").param_value == pytest.approx(before, abs=1e-6)
    # NaN is refused the same way.
    echo = c.param_set("MIS_TAKEOFF_ALT", float("nan"))
    assert echo.param_value == pytest.approx(before, abs=1e-6)


@pytest.mark.timeout(60)
def test_int32_parameters_are_encoded_bytewise(mav):
    c = mav(speedup=10)
    c.wait_heartbeat(c.wall(5))
    pv = c.param_read("SYS_FAILURE_EN")
    assert pv.param_type == INT32
    assert harness.bytewise_float_to_int(pv.param_value) == 0
    # Set 1 as PX4 clients do: the float whose bits are 0x00000001 (not 1.0).
    echo = c.param_set("SYS_FAILURE_EN", harness.bytewise_int_to_float(1), INT32)
    assert echo.param_type == INT32
    assert harness.bytewise_float_to_int(echo.param_value) == 1, echo.param_value
    assert harness.bytewise_float_to_int(c.param_read("SYS_FAILURE_EN").param_value) == 1
    # Out of range (5 for a 0..1 flag): unchanged echo and a STATUSTEXT.
    n_text = len(c.statustexts)
    echo = c.param_set("SYS_FAILURE_EN", harness.bytewise_int_to_float(5), INT32)
    assert harness.bytewise_float_to_int(echo.param_value) == 1
    c.wait_statustext(n_text, what="for the out-of-range INT32")
    echo = c.param_set("SYS_FAILURE_EN", harness.bytewise_int_to_float(0), INT32)
    assert harness.bytewise_float_to_int(echo.param_value) == 0
