"""MAVSDK's service plugins against the vehicle: Calibration (gyro to success, accel
waiting for a turn that never comes and cancelled, level horizon), LogFiles (entries
and download of a short flight's .tlog, read back with pymavlink), Action.reboot
(parameters back at defaults, same position, same connection), Action.kill in the air,
and shutdown ending a single-vehicle process with exit status 0."""

import asyncio
import math
import time

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink

from mavsdk.asyncio.plugins.calibration import CalibrationAsync
from mavsdk.asyncio.plugins.log_files import LogFilesAsync
from mavsdk.plugins.calibration import CalibrationError, CalibrationResult

import harness
from mavsdk_client import Drone, run
from test_mavsdk import land_and_disarm, take_off


@pytest.mark.timeout(60)
def test_calibrate_gyro_and_level_horizon_succeed_on_a_still_vehicle(quadsitl):
    async def scenario():
        async with Drone(quadsitl, speedup=20) as d:
            await d.wait_health()
            cal = CalibrationAsync(d.system)
            progress, last = [], None
            async for result, data in cal.calibrate_gyro():
                last = result
                if data.has_progress:
                    progress.append(data.progress)
            assert last == CalibrationResult.SUCCESS
            assert progress and max(progress) >= 0.9, progress
            # The offsets are the measured bias of the simulated gyro (small, non-zero).
            offs = [await d.param.get_param_float("CAL_GYRO0_%sOFF" % a) for a in "XYZ"]
            assert all(abs(o) < 0.05 for o in offs), offs
            assert any(o != 0.0 for o in offs), offs
            last = None
            async for result, data in cal.calibrate_level_horizon():
                last = result
            assert last == CalibrationResult.SUCCESS
            x = await d.param.get_param_float("SENS_BOARD_X_OFF")
            assert abs(x) < 2.0, x

    run(scenario(), 55)


@pytest.mark.timeout(60)
def test_accel_calibration_says_what_it_waits_for_and_can_be_cancelled(quadsitl):
    async def scenario():
        # Real time: the prompts come within 1.3 s of simulated time each.
        async with Drone(quadsitl, speedup=1) as d:
            await d.wait_health(sim_s=10)
            cal = CalibrationAsync(d.system)
            texts = []
            with pytest.raises(CalibrationError) as err:
                async for result, data in cal.calibrate_accelerometer():
                    if data.has_status_text:
                        texts.append(data.status_text)
                        if data.status_text.startswith("pending: back front left right up") \
                                and "down" not in data.status_text:
                            await cal.cancel()
            assert err.value.result == CalibrationResult.CANCELLED, (err.value.result, texts)
            assert "pending: back front left right up down" in texts, texts
            assert "down orientation detected" in texts, texts
            assert "down side done, rotate to a different side" in texts, texts
            # Nothing was stored: an accel calibration needs six sides.
            assert await d.param.get_param_float("CAL_ACC0_XOFF") == 0.0

    run(scenario(), 55)


@pytest.mark.timeout(60)
def test_accel_calibration_alone_times_out_and_armed_is_refused(mav):
    c = mav(speedup=30)
    c.wait_ready()
    n = len(c.statustexts)
    ack = c.command_long(mavlink.MAV_CMD_PREFLIGHT_CALIBRATION, 0, 0, 0, 0, 1, 0, 0)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED
    c.wait_statustext(n, c.wall(30), cond=lambda t: t.startswith("[cal] calibration failed"))
    texts = [t for _, _, t in c.statustexts[n:]]
    assert texts[-1] == "[cal] calibration failed: timeout: no motion", texts
    assert texts.count("[cal] down side already completed") == 5, texts
    c.arm()
    n = len(c.statustexts)
    ack = c.command_long(mavlink.MAV_CMD_PREFLIGHT_CALIBRATION, 1, 0, 0, 0, 0, 0, 0)
    assert ack.result == mavlink.MAV_RESULT_TEMPORARILY_REJECTED, ack
    assert "armed" in c.wait_statustext(n, 5.0)
    ack = c.command_long(mavlink.MAV_CMD_PREFLIGHT_CALIBRATION, 0, 0, 1, 0, 0, 0, 0)
    assert ack.result == mavlink.MAV_RESULT_UNSUPPORTED, ack


@pytest.mark.timeout(120)
def test_log_files_entries_and_download_after_a_short_flight(quadsitl, tmp_path):
    async def scenario():
        async with Drone(quadsitl, speedup=20) as d:
            await d.wait_health()
            logs = LogFilesAsync(d.system)
            await take_off(d, 3.0)
            await d.action.land()
            await land_and_disarm(d)
            entries = await logs.get_entries()
            assert len(entries) == 1, entries
            e = entries[0]
            assert e.id == 0 and e.size_bytes > 1000, (e.id, e.size_bytes)
            assert e.date.startswith("20"), e.date
            path = tmp_path / "flight.tlog"
            last = None
            async for result, data in logs.download_log_file(e, str(path)):
                last = result
            assert path.stat().st_size == e.size_bytes
            return path

    path = run(scenario(), 110)
    log = mavutil.mavlink_connection(str(path))
    types, armed_hb, stamps = {}, 0, []
    while True:
        m = log.recv_match()
        if m is None:
            break
        if m.get_type() == "BAD_DATA":
            continue
        types[m.get_type()] = types.get(m.get_type(), 0) + 1
        stamps.append(m._timestamp)
        if m.get_type() == "HEARTBEAT" and m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED:
            armed_hb += 1
    assert types.get("HEARTBEAT", 0) > 5 and types.get("GLOBAL_POSITION_INT", 0) > 5, types
    assert armed_hb > 5, types
    assert "BAD_DATA" not in types
    # Simulated UTC, non-decreasing, spanning the flight (> 5 s of simulated time).
    assert stamps == sorted(stamps)
    assert stamps[0] > 1.5e9 and stamps[-1] - stamps[0] > 5.0, (stamps[0], stamps[-1])


@pytest.mark.timeout(90)
def test_reboot_resets_parameters_and_keeps_the_connection(quadsitl):
    async def scenario():
        async with Drone(quadsitl, speedup=20) as d:
            await d.wait_health()
            await d.param.set_param_float("RTL_RETURN_ALT", 42.5)
            assert await d.param.get_param_float("RTL_RETURN_ALT") == pytest.approx(42.5)
            before = await d.first(d.telemetry.subscribe_position(), lambda p: True, 5, "position")
            await d.action.reboot()
            # The fresh autopilot: defaults again, health regained, same place, same link.
            await d.wait_health()
            assert await d.param.get_param_float("RTL_RETURN_ALT") == pytest.approx(60.0)
            p = await d.first(d.telemetry.subscribe_position(), lambda p: True, 5, "position")
            assert harness.distance_m(p.latitude_deg, p.longitude_deg,
                                      before.latitude_deg, before.longitude_deg) < 2.0
            await take_off(d, 3.0)

    run(scenario(), 85)


@pytest.mark.timeout(90)
def test_reboot_refused_when_armed_kill_stops_motors_in_the_air(mav):
    c = mav(speedup=20)
    c.wait_ready()
    c.arm()
    n = len(c.statustexts)
    ack = c.command_long(mavlink.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1)
    assert ack.result == mavlink.MAV_RESULT_DENIED, ack
    assert "armed" in c.wait_statustext(n, 5.0)
    ack = c.command_long(mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, float("nan"), float("nan"),
                         float("nan"), c.position().alt / 1000.0 + 10.0)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED, ack
    c.wait_rel_alt(10.0, 1.0, 30.0)
    # MAVSDK Action.kill: disarm with the force magic, in the air.
    ack = c.command_long(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 21196)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED, ack
    c.wait_armed(False, 2.0)
    out = c.recv("SERVO_OUTPUT_RAW", c.wall(1.0))
    out = c.recv("SERVO_OUTPUT_RAW", c.wall(1.0))
    assert max(out.servo1_raw, out.servo2_raw, out.servo3_raw, out.servo4_raw) <= 1000, out
    # It falls: 10 m in well under 3 s of simulated time.
    c.recv("GLOBAL_POSITION_INT", c.wall(5.0), cond=lambda m: m.relative_alt < 1000, what="fallen")


@pytest.mark.timeout(60)
def test_shutdown_ends_a_single_vehicle_process_with_status_0(mav):
    c = mav(speedup=20)
    c.wait_ready()
    ack = c.command_long(mavlink.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 3)
    assert ack.result == mavlink.MAV_RESULT_DENIED, ack
    ack = c.command_long(mavlink.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 2)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED, ack
    v = c.vehicle
    deadline = time.monotonic() + 10
    while v.proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert v.proc.returncode == 0, v.stderr_tail()
    v.reported = True
