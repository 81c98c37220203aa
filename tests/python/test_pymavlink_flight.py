"""pymavlink: arm, take off (NAV_TAKEOFF with NaN altitude = MIS_TAKEOFF_ALT), PX4 modes
through pymavlink's set_mode, reposition, land / return, disarm detection."""

import pytest

import harness
from harness import NAN, mavlink

ON_GROUND = mavlink.MAV_LANDED_STATE_ON_GROUND
IN_AIR = mavlink.MAV_LANDED_STATE_IN_AIR


def takeoff(c, alt_m):
    """Set MIS_TAKEOFF_ALT, arm, NAV_TAKEOFF with every param NaN, wait for the hover."""
    echo = c.param_set("MIS_TAKEOFF_ALT", alt_m)
    assert echo.param_value == pytest.approx(alt_m, abs=1e-4)
    c.arm()
    ack = c.command_long(mavlink.MAV_CMD_NAV_TAKEOFF, NAN, NAN, NAN, NAN, NAN, NAN, NAN)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED, (ack, c.statustexts[-3:])
    c.wait_rel_alt(alt_m, 0.5, sim_s=60)
    c.wait_landed_state(IN_AIR, sim_s=30)
    # PX4: AUTO.TAKEOFF, then AUTO.LOITER once at altitude.
    c.wait_mode("LOITER", sim_s=30)
    # Hovering: altitude holds within ±0.5 m for 3 s.
    for m in c.collect(3.0, "GLOBAL_POSITION_INT"):
        assert abs(m.relative_alt / 1000.0 - alt_m) < 0.5, m


@pytest.mark.timeout(120)
def test_arm_takeoff_loiter_land_disarm(mav):
    c = mav(speedup=20)
    c.wait_ready()
    hb = c.wait_heartbeat(5)
    assert not hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    takeoff(c, 8.0)
    # set_mode LOITER while loitering is accepted and kept.
    c.set_mode("LOITER")
    ack = c.command_long(mavlink.MAV_CMD_NAV_LAND, 0, 0, 0, NAN, NAN, NAN, NAN)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED
    c.wait_mode("LAND", sim_s=5)
    c.wait_landed_state(ON_GROUND, sim_s=60)
    # ... and disarms by itself after landing.
    c.wait_armed(False, sim_s=30)
    pos = c.position()
    assert abs(pos.relative_alt / 1000.0) < 0.3, pos


@pytest.mark.timeout(150)
def test_reposition_then_rtl_returns_home(mav):
    c = mav(speedup=20)
    home = c.wait_ready()
    echo = c.param_set("RTL_RETURN_ALT", 15.0)
    assert echo.param_value == pytest.approx(15.0, abs=1e-4)
    takeoff(c, 10.0)
    lat0, lon0 = home.latitude / 1e7, home.longitude / 1e7
    lat, lon = harness.offset_deg(lat0, lon0, 30.0, -20.0)
    amsl = home.altitude / 1000.0 + 12.0
    # DO_REPOSITION as COMMAND_INT (MAVSDK's goto_location form): p2=1 (change mode).
    ack = c.command_int(mavlink.MAV_CMD_DO_REPOSITION, mavlink.MAV_FRAME_GLOBAL, p1=-1, p2=1, p4=NAN,
                        x=int(round(lat * 1e7)), y=int(round(lon * 1e7)), z=amsl)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED, (ack, c.statustexts[-3:])
    c.recv("GLOBAL_POSITION_INT", c.wall(60),
           cond=lambda m: harness.distance_m(m.lat / 1e7, m.lon / 1e7, lat, lon) < 1.0
           and abs(m.alt / 1000.0 - amsl) < 0.5, what="at the reposition target")
    c.set_mode("RTL")
    c.wait_landed_state(ON_GROUND, sim_s=120)
    c.wait_armed(False, sim_s=30)
    pos = c.position()
    d = harness.distance_m(pos.lat / 1e7, pos.lon / 1e7, lat0, lon0)
    assert d < 1.0, "landed %.2f m from home" % d


@pytest.mark.timeout(60)
def test_takeoff_while_disarmed_is_refused_with_a_reason(mav):
    c = mav(speedup=10)
    c.wait_ready()
    n_text = len(c.statustexts)
    ack = c.command_long(mavlink.MAV_CMD_NAV_TAKEOFF, NAN, NAN, NAN, NAN, NAN, NAN, NAN)
    assert ack.result in (mavlink.MAV_RESULT_DENIED, mavlink.MAV_RESULT_TEMPORARILY_REJECTED), ack
    c.wait_statustext(n_text, what="saying why takeoff was refused")
    # Nothing happens: on the ground, disarmed, for the next 3 s.
    for m in c.collect(3.0, ["GLOBAL_POSITION_INT", "HEARTBEAT"]):
        if m.get_type() == "HEARTBEAT":
            assert not m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        else:
            assert abs(m.relative_alt / 1000.0) < 0.3


@pytest.mark.timeout(60)
def test_mission_start_without_a_mission_is_refused(mav):
    c = mav(speedup=10)
    c.wait_ready()
    c.conn.mav.mission_clear_all_send(c.target, 0, mavlink.MAV_MISSION_TYPE_MISSION)
    ack = c.recv("MISSION_ACK", 5.0)
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED
    c.arm()
    n_text = len(c.statustexts)
    ack = c.command_long(mavlink.MAV_CMD_MISSION_START, 0, 0)
    assert ack.result in (mavlink.MAV_RESULT_DENIED, mavlink.MAV_RESULT_TEMPORARILY_REJECTED,
                          mavlink.MAV_RESULT_FAILED), ack
    c.wait_statustext(n_text, what="saying why mission start was refused")
    for m in c.collect(3.0, ["GLOBAL_POSITION_INT", "HEARTBEAT"]):
        if m.get_type() == "HEARTBEAT":
            assert harness.px4_mode_name(m) != "MISSION"
        else:
            assert abs(m.relative_alt / 1000.0) < 0.3
    # Disarm on the ground is accepted.
    ack = c.command_long(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED
    c.wait_armed(False)
