"""Failure injection (MAV_CMD_INJECT_FAILURE) from real clients: MAVSDK's Failure plugin
breaks the GPS in a mission (health false, position-loss failsafe, landed; restore →
health true), pymavlink breaks a motor in hover (crash, disarm), two motors (attitude
failure detector), and is refused while SYS_FAILURE_EN is 0 or for a combination that
means nothing."""

import asyncio
import math
import time

import pytest
from mavsdk.asyncio.plugins.failure import FailureAsync, FailureError, FailureType, FailureUnit
from mavsdk.asyncio.plugins.mission import MissionItem, MissionPlan
from mavsdk.asyncio.plugins.telemetry import FlightMode

import harness
from harness import NAN, mavlink
from mavsdk_client import Drone, run

INJECT = mavlink.MAV_CMD_INJECT_FAILURE
MOTOR, GPS = 101, 4
OFF, GARBAGE = 1, 3


def enable_failures(c):
    echo = c.param_set("SYS_FAILURE_EN", harness.bytewise_int_to_float(1), mavlink.MAV_PARAM_TYPE_INT32)
    assert harness.bytewise_float_to_int(echo.param_value) == 1


def hover(c, alt_m):
    echo = c.param_set("MIS_TAKEOFF_ALT", alt_m)
    assert echo.param_value == pytest.approx(alt_m, abs=1e-4)
    c.arm()
    ack = c.command_long(mavlink.MAV_CMD_NAV_TAKEOFF, NAN, NAN, NAN, NAN, NAN, NAN, NAN)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED, ack
    c.wait_rel_alt(alt_m, 0.5, sim_s=60)
    c.wait_mode("LOITER", sim_s=30)


def hovering(mav, alt_m=15.0):
    """A vehicle with failure injection enabled, hovering at `alt_m`; returns the client
    and the number of STATUSTEXTs received so far."""
    c = mav(speedup=25)
    c.wait_ready()
    enable_failures(c)
    hover(c, alt_m)
    return c, len(c.statustexts)


def mission_items(home, n=4):
    items = []
    for k in range(n):
        lat, lon = harness.offset_deg(home.latitude_deg, home.longitude_deg, 30.0 * (k + 1), 0.0)
        items.append(MissionItem(latitude_deg=lat, longitude_deg=lon, relative_altitude_m=15.0,
                                 speed_m_s=8.0, is_fly_through=True, acceptance_radius_m=2.0))
    return items


@pytest.mark.timeout(150)
def test_mavsdk_gps_off_in_mission_failsafe_lands_and_restore_brings_health_back(quadsitl):
    async def scenario():
        async with Drone(quadsitl, speedup=25) as d:
            await d.wait_health()
            # MAVSDK's Failure plugin reads SYS_FAILURE_EN when it starts (and refuses by
            # itself while it is 0), so enable first.
            await d.param.set_param_int("SYS_FAILURE_EN", 1)
            failure = FailureAsync(d.system)
            # A type that means nothing for the unit: UNSUPPORTED → FailureError.
            with pytest.raises(FailureError):
                await failure.inject(FailureUnit.SYSTEM_MOTOR, FailureType.GARBAGE, 1)
            home = await d.home()
            await d.mission.upload_mission(MissionPlan(mission_items(home)))
            await d.action.arm()
            await d.mission.start_mission()
            await d.first(d.telemetry.subscribe_flight_mode(), lambda m: m == FlightMode.MISSION, 5, "MISSION")
            await d.first(d.telemetry.subscribe_position(), lambda p: p.relative_altitude_m > 12.0, 60,
                          "climbing in the mission")
            texts = []

            async def watch():
                async for t in d.telemetry.subscribe_status_text():
                    texts.append(t.text)

            watcher = asyncio.ensure_future(watch())
            await failure.inject(FailureUnit.SENSOR_GPS, FailureType.OFF, 0)
            await d.first(d.telemetry.subscribe_health(), lambda h: not h.is_global_position_ok, 5,
                          "global position not ok")
            await d.first(d.telemetry.subscribe_flight_mode(), lambda m: m == FlightMode.LAND, 5,
                          "failsafe descent (LAND)")
            await d.first(d.telemetry.subscribe_armed(), lambda a: not a, 60, "landed and disarmed")
            assert any("no global position: descending" in t for t in texts), texts
            assert any("GPS lost" in t for t in texts), texts
            await failure.inject(FailureUnit.SENSOR_GPS, FailureType.OK, 0)
            await d.first(d.telemetry.subscribe_health(), lambda h: h.is_global_position_ok, 5,
                          "global position ok again")
            await asyncio.sleep(0.2)
            watcher.cancel()
            assert any("GPS regained" in t for t in texts), texts

    run(scenario(), 140)


@pytest.mark.timeout(90)
def test_pymavlink_motor_off_in_hover_crashes_and_disarms(mav):
    c, n = hovering(mav)
    ack = c.command_long(INJECT, MOTOR, OFF, 1)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED, ack
    c.wait_statustext(n, c.wall(10), cond=lambda t: t.startswith("Crash"), what="crash")
    c.wait_armed(False, sim_s=5)


@pytest.mark.timeout(90)
def test_pymavlink_two_motors_off_attitude_failure_then_crash(mav):
    c, n = hovering(mav)
    for instance in (1, 3):  # both front motors (PX4 quad-x numbering)
        assert c.command_long(INJECT, MOTOR, OFF, instance).result == mavlink.MAV_RESULT_ACCEPTED
    c.wait_statustext(n, c.wall(5), cond=lambda t: "Failure detector: attitude failure" in t,
                      what="attitude failure")
    c.wait_statustext(n, c.wall(10), cond=lambda t: t.startswith("Crash"), what="crash")
    c.wait_armed(False, sim_s=5)


@pytest.mark.timeout(60)
def test_pymavlink_refusals_with_reasons(mav):
    c = mav(speedup=20)
    c.wait_ready()
    n = len(c.statustexts)
    ack = c.command_long(INJECT, GPS, OFF, 0)
    assert ack.result == mavlink.MAV_RESULT_DENIED, ack
    c.wait_statustext(n, 5, cond=lambda t: "SYS_FAILURE_EN" in t, what="disabled reason")
    enable_failures(c)
    n = len(c.statustexts)
    ack = c.command_long(INJECT, MOTOR, GARBAGE, 1)
    assert ack.result == mavlink.MAV_RESULT_UNSUPPORTED, ack
    c.wait_statustext(n, 5, cond=lambda t: "not supported" in t, what="unsupported reason")
    assert c.command_long(INJECT, 50, OFF, 0).result == mavlink.MAV_RESULT_DENIED
    assert c.command_long(INJECT, MOTOR, OFF, 9).result == mavlink.MAV_RESULT_DENIED
    assert c.command_long(INJECT, GPS, NAN, 0).result == mavlink.MAV_RESULT_DENIED
    # Nothing was broken by the refusals: GPS still healthy.
    gps = mavlink.MAV_SYS_STATUS_SENSOR_GPS
    c.recv("SYS_STATUS", c.wall(3), cond=lambda m: m.onboard_control_sensors_health & gps)


BATTERY, RC_SIGNAL = 100, 104
OK, WRONG, DELAYED, INTERMITTENT = 0, 4, 6, 7
BATTERY_BIT = mavlink.MAV_SYS_STATUS_SENSOR_BATTERY
GPS_BIT = mavlink.MAV_SYS_STATUS_SENSOR_GPS


def sticks_and_pump(c, sim_s, speedup):
    """Send centred sticks (MANUAL_CONTROL) every ~5 ms wall for `sim_s` simulated
    seconds, reading the vehicle meanwhile (so STATUSTEXTs and HEARTBEATs are recorded)."""
    end = time.monotonic() + sim_s / speedup
    while time.monotonic() < end:
        c.conn.mav.manual_control_send(c.target, 0, 0, 500, 0, 0)
        c._pump(0.005)


@pytest.mark.timeout(90)
def test_pymavlink_rc_signal_off_in_posctl_returns_and_restore_regains(mav):
    speedup = 25  # hovering()'s
    c, n = hovering(mav, 5.0)
    sticks_and_pump(c, 0.5, speedup)
    c.conn.mav.command_long_send(c.target, 0, mavlink.MAV_CMD_DO_SET_MODE, 0, 1, 3, 0, 0, 0, 0, 0)
    sticks_and_pump(c, 1.0, speedup)
    assert c.last["HEARTBEAT"].custom_mode == 3 << 16, "POSCTL"
    # The sticks keep coming from the client, but the RC link no longer delivers them.
    c.conn.mav.command_long_send(c.target, 0, INJECT, 0, RC_SIGNAL, OFF, 0, 0, 0, 0, 0)
    n = len(c.statustexts)
    sticks_and_pump(c, 2.0, speedup)  # COM_RC_LOSS_T 0.5 s, NAV_RCL_ACT 2 (return)
    texts = [t for _, _, t in c.statustexts[n:]]
    assert "Failure injection: RC signal off" in texts, texts
    assert "Manual control lost: returning to launch" in texts, texts
    c.wait_mode("RTL", sim_s=2)
    n = len(c.statustexts)
    c.conn.mav.command_long_send(c.target, 0, INJECT, 0, RC_SIGNAL, OK, 0, 0, 0, 0, 0)
    sticks_and_pump(c, 1.0, speedup)
    c.wait_statustext(n, c.wall(1), cond=lambda t: t.startswith("Manual control regained after"),
                      what="manual control regained")


@pytest.mark.timeout(90)
def test_pymavlink_battery_monitor_off_is_unhealthy_warns_and_restore_heals(mav):
    c, n = hovering(mav, 5.0)
    c.recv("SYS_STATUS", c.wall(2), cond=lambda m: m.onboard_control_sensors_health & BATTERY_BIT)
    assert c.command_long(INJECT, BATTERY, OFF, 0).result == mavlink.MAV_RESULT_ACCEPTED
    c.wait_statustext(n, c.wall(2), cond=lambda t: t == "Battery unhealthy: no power monitor reading",
                      what="battery unhealthy")
    s = c.recv("SYS_STATUS", c.wall(2), cond=lambda m: not m.onboard_control_sensors_health & BATTERY_BIT,
               what="battery health off")
    assert (s.voltage_battery, s.battery_remaining) == (65535, -1), s
    # PX4's action for an unhealthy battery is a warning: the vehicle keeps hovering.
    c.wait_sim(2.0)
    hb = c.last["HEARTBEAT"]
    assert hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED and hb.custom_mode == (4 << 16) | (3 << 24), hb
    n = len(c.statustexts)
    assert c.command_long(INJECT, BATTERY, OK, 0).result == mavlink.MAV_RESULT_ACCEPTED
    c.wait_statustext(n, c.wall(2), cond=lambda t: t == "Battery reading regained", what="regained")
    s = c.recv("SYS_STATUS", c.wall(2), cond=lambda m: m.onboard_control_sensors_health & BATTERY_BIT,
               what="battery health back")
    assert 0 <= s.battery_remaining <= 100 and s.voltage_battery < 65535, s


def north_m(c, lat0_e7):
    return (c.last["GLOBAL_POSITION_INT"].lat - lat0_e7) * 1e-7 * 111_195.0


@pytest.mark.timeout(90)
def test_pymavlink_gps_wrong_is_rejected_by_the_gate_then_reset_to(mav):
    c, n = hovering(mav, 10.0)
    lat0 = c.recv("GLOBAL_POSITION_INT", c.wall(1)).lat
    assert c.command_long(INJECT, GPS, WRONG, 0).result == mavlink.MAV_RESULT_ACCEPTED
    # The 50 m jump fails the innovation gate: no fix accepted for 1 s → position lost.
    c.wait_statustext(n, c.wall(3), cond=lambda t: t.startswith("GPS lost"), what="GPS lost (gated)")
    # Consistent wrong fixes: the estimator resets to them (EKF2's reset after timeout).
    c.wait_statustext(n, c.wall(3), cond=lambda t: t.startswith("GPS regained"), what="reset to the fix")
    c.recv("GLOBAL_POSITION_INT", c.wall(2), cond=lambda m: north_m(c, lat0) > 40.0,
           what="estimate 50 m north")


def watch_gps_valid(c, sim_s):
    """Over `sim_s`: every SYS_STATUS has the GPS health bit, no 'GPS lost' text."""
    n = len(c.statustexts)
    msgs = c.collect(sim_s, ["SYS_STATUS", "HEARTBEAT"])
    sys = [m for m in msgs if m.get_type() == "SYS_STATUS"]
    assert len(sys) >= sim_s - 1, len(sys)
    assert all(m.onboard_control_sensors_health & GPS_BIT for m in sys)
    texts = [t for _, _, t in c.statustexts[n:]]
    assert not any(t.startswith("GPS lost") or "no global position" in t for t in texts), texts
    assert all(m.custom_mode == (4 << 16) | (3 << 24) for m in msgs if m.get_type() == "HEARTBEAT")


@pytest.mark.timeout(90)
@pytest.mark.parametrize("kind", [INTERMITTENT, DELAYED], ids=["intermittent", "delayed"])
def test_pymavlink_gps_intermittent_or_delayed_keeps_position_valid(mav, kind):
    c, n = hovering(mav, 10.0)
    p0 = c.recv("LOCAL_POSITION_NED", c.wall(1))
    assert c.command_long(INJECT, GPS, kind, 0).result == mavlink.MAV_RESULT_ACCEPTED
    watch_gps_valid(c, 8.0)
    p = c.recv("LOCAL_POSITION_NED", c.wall(1))
    assert math.hypot(p.x - p0.x, p.y - p0.y) < 2.0, (p0.x, p0.y, p.x, p.y)
    if kind == INTERMITTENT:
        assert abs(p.z - p0.z) < 1.0, (p0.z, p.z)
    # and the failure really is in force: restoring it is answered and announced
    n = len(c.statustexts)
    assert c.command_long(INJECT, GPS, OK, 0).result == mavlink.MAV_RESULT_ACCEPTED
    c.wait_statustext(n, c.wall(1), cond=lambda t: t == "Failure injection: GPS ok")


@pytest.mark.timeout(60)
@pytest.mark.xfail(strict=True, reason="known bug: a 0.5 s-late GPS fused as current makes the "
                   "height loop oscillate (observed 10 m → 17.6 m within 6 s); PX4 holds height on "
                   "the baro (EKF2_HGT_REF) and fuses GPS on its delayed horizon")
def test_pymavlink_gps_delayed_holds_altitude(mav):
    c, n = hovering(mav, 10.0)
    assert c.command_long(INJECT, GPS, DELAYED, 0).result == mavlink.MAV_RESULT_ACCEPTED
    alts = [m.relative_alt / 1000.0 for m in c.collect(8.0, "GLOBAL_POSITION_INT")]
    assert alts and max(abs(a - 10.0) for a in alts) < 1.5, (min(alts), max(alts))
