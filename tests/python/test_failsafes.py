"""Failsafes seen from real clients (PX4 semantics): the battery with PX4 SITL's
SIM_BAT_DRAIN (low → critical → return → emergency → land), a ground station that stops
heartbeating (NAV_DLL_ACT 2 → return), sticks that stop in POSCTL (NAV_RCL_ACT 2 →
return), and flight termination from MAVSDK's Action.terminate()."""

import json
import time

import pytest
from pymavlink.dialects.v20 import common as mavlink

import harness
from mavsdk_client import Drone, run

NAN = float("nan")
INT32 = mavlink.MAV_PARAM_TYPE_INT32


def takeoff(c, alt_m=5.0):
    c.param_set("MIS_TAKEOFF_ALT", alt_m)
    c.arm()
    ack = c.command_long(mavlink.MAV_CMD_NAV_TAKEOFF, NAN, NAN, NAN, NAN, NAN, NAN, NAN)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED, (ack, c.statustexts[-3:])
    c.wait_rel_alt(alt_m, 0.5, sim_s=30)
    c.wait_mode("LOITER", sim_s=30)


def gcs_heartbeat(c):
    c.conn.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)


def texts_since(c, n):
    return [t for _, _, t in c.statustexts[n:]]


def joined(c, n):
    """The STATUSTEXTs since the `n`-th as one string (pymavlink shows a text longer than
    50 bytes as its MAVLink 2 chunks; they follow each other)."""
    out, prev = "", 0
    for t in texts_since(c, n):
        out += t if prev == 50 else "|" + t  # after a full 50-byte chunk comes the rest
        prev = len(t.encode())
    return out


@pytest.mark.timeout(90)
def test_battery_drain_returns_then_lands_with_charge_state_and_system_status(mav):
    c = mav(speedup=40)
    c.wait_ready()
    c.param_set("SIM_BAT_DRAIN", 100.0)
    c.param_set("SIM_BAT_MIN_PCT", 0.0)
    n = len(c.statustexts)
    takeoff(c)
    charge, system, modes = [], [], []

    def watch(m):
        t = m.get_type()
        if t == "BATTERY_STATUS" and (not charge or charge[-1] != m.charge_state):
            charge.append(m.charge_state)
        elif t == "HEARTBEAT" and m.get_srcComponent() == 1:
            if not system or system[-1] != m.system_status:
                system.append(m.system_status)
            name = harness.px4_mode_name(m)
            if not modes or modes[-1] != name:
                modes.append(name)
            return not (m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
        return False

    c.recv(["BATTERY_STATUS", "HEARTBEAT"], c.wall(150), cond=watch, what="landed and disarmed")
    t = joined(c, n)
    low = t.find("Low battery level, return advised")
    crit = t.find("Critical battery level (7% remaining): returning to launch")
    emer = t.find("Emergency battery level (5% remaining): landing")
    assert 0 <= low < crit < emer, t
    assert "RTL" in modes and "LAND" in modes[modes.index("RTL"):], modes
    assert charge[:4] == [mavlink.MAV_BATTERY_CHARGE_STATE_OK, mavlink.MAV_BATTERY_CHARGE_STATE_LOW,
                          mavlink.MAV_BATTERY_CHARGE_STATE_CRITICAL,
                          mavlink.MAV_BATTERY_CHARGE_STATE_EMERGENCY], charge
    assert mavlink.MAV_STATE_CRITICAL in system and mavlink.MAV_STATE_EMERGENCY in system, system
    assert system.index(mavlink.MAV_STATE_CRITICAL) < system.index(mavlink.MAV_STATE_EMERGENCY)


@pytest.mark.timeout(90)
def test_a_ground_station_that_stops_heartbeating_triggers_return(mav):
    c = mav(speedup=20)
    c.wait_ready()
    c.param_set("NAV_DLL_ACT", harness.bytewise_int_to_float(2), INT32)
    gcs_heartbeat(c)  # the vehicle has now seen a ground station; from here on: silence
    takeoff(c)
    n = len(c.statustexts)
    start = c.sim_ms
    hb = c.wait_mode("RTL", sim_s=15)
    assert c.sim_ms - start > 10_000 - 8_000  # not before COM_DL_LOSS_T (take-off took some)
    assert "|Connection to ground station lost: returning to launch" in joined(c, n), joined(c, n)
    assert hb.system_status in (mavlink.MAV_STATE_CRITICAL, mavlink.MAV_STATE_ACTIVE)
    c.recv("HEARTBEAT", c.wall(2), cond=lambda m: m.get_srcComponent() == 1
           and m.system_status == mavlink.MAV_STATE_CRITICAL, what="CRITICAL while in failsafe")
    gcs_heartbeat(c)
    c.wait_statustext(n, c.wall(2), cond=lambda x: x.startswith("GCS connection regained"))


@pytest.mark.timeout(90)
def test_sticks_that_stop_in_position_mode_trigger_return(mav):
    c = mav(speedup=10)
    c.wait_ready()
    takeoff(c, 3.0)

    def sticks(sim_s):
        end = time.monotonic() + sim_s / 10.0
        while time.monotonic() < end:
            c.conn.mav.manual_control_send(c.target, 0, 0, 500, 0, 0)
            time.sleep(0.005)

    sticks(0.5)
    c.conn.mav.command_long_send(c.target, 0, mavlink.MAV_CMD_DO_SET_MODE, 0, 1, 3, 0, 0, 0, 0, 0)
    sticks(2.0)
    n = len(c.statustexts)
    c.wait_mode("POSCTL", sim_s=2)
    sticks(1.0)
    c.wait_mode("POSCTL", sim_s=1)
    n = len(c.statustexts)
    c.wait_mode("RTL", sim_s=3)  # sticks stopped: COM_RC_LOSS_T 0.5 s, NAV_RCL_ACT 2
    assert "Manual control lost: returning to launch" in texts_since(c, n), texts_since(c, n)
    sticks(0.3)
    c.wait_statustext(n, c.wall(2), cond=lambda x: x.startswith("Manual control regained after"))


@pytest.mark.timeout(90)
def test_mavsdk_terminate_stops_the_motors_and_the_vehicle_falls(quadsitl):
    from mavsdk.asyncio.plugins.telemetry import FlightMode

    async def scenario():
        async with Drone(quadsitl, speedup=10) as d:
            await d.wait_health()
            await d.action.set_takeoff_altitude(5.0)
            await d.action.arm()
            await d.action.takeoff()
            await d.first(d.telemetry.subscribe_position(), lambda p: p.relative_altitude_m > 4.5, 30,
                          "at 5 m")
            await d.first(d.telemetry.subscribe_flight_mode(), lambda m: m == FlightMode.HOLD, 10, "HOLD")
            await d.action.terminate()
            await d.first(d.telemetry.subscribe_position(), lambda p: p.relative_altitude_m < 0.5, 5,
                          "fallen to the ground")

            def terminated(msg):
                f = json.loads(msg.fields_json)
                v = f.get("system_status")
                return v == mavlink.MAV_STATE_FLIGHT_TERMINATION or "FLIGHT_TERMINATION" in str(v)

            await d.first(d.direct.subscribe_message("HEARTBEAT"), terminated, 3,
                          "HEARTBEAT system_status FLIGHT_TERMINATION")

    run(scenario(), 80)
