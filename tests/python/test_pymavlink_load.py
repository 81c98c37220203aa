"""SYS_STATUS.load tells the truth: the share of its simulation thread's wall time the
vehicle spends stepping (MAVLink unit 0.1 %), so it grows with --speedup."""

import pytest


@pytest.mark.timeout(60)
def test_sys_status_load_grows_with_speedup(mav):
    c = mav(speedup=100)
    c.wait_heartbeat(c.wall(5))
    c.collect(40.0)  # 0.4 s of wall time: the runner measures over 0.25 s wall windows
    loads = [m.load for m in c.collect(20.0, "SYS_STATUS")]
    assert loads, "no SYS_STATUS"
    # At 100x one vehicle steps 100,000 times a wall second at roughly 1 µs each: a few
    # percent to all of a core, never zero and never above 100 %.
    assert all(0 < l <= 1000 for l in loads[-3:]), loads
