"""MAVSDK (PyPI mavsdk 4.x, asyncio API of the native binding) flies the vehicle the way
its users do: connect, wait for health, arm, take off, goto, land; a mission with
progress until finished, then return to launch; parameters; offboard velocity;
telemetry rates."""

import asyncio
import math

import pytest
from mavsdk.asyncio import Autopilot
from mavsdk.asyncio.plugins.mission import MissionItem, MissionPlan
from mavsdk.asyncio.plugins.offboard import VelocityNedYaw
from mavsdk.asyncio.plugins.param import ParamError
from mavsdk.asyncio.plugins.telemetry import FlightMode, LandedState

import harness
from mavsdk_client import Drone, run


async def take_off(d, alt_m):
    await d.action.set_takeoff_altitude(alt_m)
    assert await d.action.get_takeoff_altitude() == pytest.approx(alt_m, abs=1e-3)
    await d.action.arm()
    await d.first(d.telemetry.subscribe_armed(), lambda a: a, 5, "armed")
    await d.action.takeoff()
    await d.first(d.telemetry.subscribe_position(), lambda p: abs(p.relative_altitude_m - alt_m) < 0.5,
                  60, "at takeoff altitude")
    await d.first(d.telemetry.subscribe_in_air(), lambda x: x, 10, "in air")
    await d.first(d.telemetry.subscribe_flight_mode(), lambda m: m == FlightMode.HOLD, 30, "HOLD after takeoff")


async def land_and_disarm(d, sim_s=90):
    await d.first(d.telemetry.subscribe_in_air(), lambda x: not x, sim_s, "on the ground")
    await d.first(d.telemetry.subscribe_landed_state(), lambda s: s == LandedState.ON_GROUND, 10, "ON_GROUND")
    await d.first(d.telemetry.subscribe_armed(), lambda a: not a, 30, "disarmed")


@pytest.mark.timeout(150)
def test_mavsdk_connect_health_arm_takeoff_goto_land(quadsitl):
    async def scenario():
        async with Drone(quadsitl, speedup=10) as d:
            assert await d.system.autopilot_type() == Autopilot.PX4
            assert await d.system.get_system_id() == 1
            await d.wait_health()
            home = await d.home()
            await take_off(d, 8.0)
            lat, lon = harness.offset_deg(home.latitude_deg, home.longitude_deg, 25.0, 15.0)
            alt = home.absolute_altitude_m + 12.0
            await d.action.goto_location(lat, lon, alt, 90.0)
            p = await d.first(
                d.telemetry.subscribe_position(),
                lambda p: harness.distance_m(p.latitude_deg, p.longitude_deg, lat, lon) < 1.0
                and abs(p.absolute_altitude_m - alt) < 0.5, 60, "at the goto target")
            assert abs(p.relative_altitude_m - 12.0) < 0.6
            # Yaw follows the goto's yaw (90° = east), within 5°.
            await d.first(d.telemetry.subscribe_attitude_euler(),
                          lambda a: abs(((a.yaw_deg - 90.0) + 180) % 360 - 180) < 5, 20, "yaw 90°")
            await d.action.land()
            await d.first(d.telemetry.subscribe_flight_mode(), lambda m: m == FlightMode.LAND, 5, "LAND mode")
            await land_and_disarm(d)
            p = await d.first(d.telemetry.subscribe_position(), lambda p: True, 5, "position")
            assert harness.distance_m(p.latitude_deg, p.longitude_deg, lat, lon) < 1.5
            assert abs(p.relative_altitude_m) < 0.3

    run(scenario(), 140)


def mavsdk_mission_items(home):
    """Four user items like MAVSDK's own mission example: speed, gimbal, a photo, a
    loiter time (these expand to DO_CHANGE_SPEED, gimbal and camera MAVLink items)."""
    lat0, lon0 = home.latitude_deg, home.longitude_deg
    pts = [(25.0, 0.0), (25.0, 25.0), (0.0, 25.0), (5.0, 5.0)]
    items = []
    for i, (n, e) in enumerate(pts):
        lat, lon = harness.offset_deg(lat0, lon0, n, e)
        kw = dict(latitude_deg=lat, longitude_deg=lon, relative_altitude_m=10.0, speed_m_s=5.0,
                  is_fly_through=(i == 1), acceptance_radius_m=2.0)
        if i == 2:
            kw.update(gimbal_pitch_deg=-45.0, gimbal_yaw_deg=0.0,
                      camera_action=MissionItem.CameraAction.TAKE_PHOTO, loiter_time_s=1.0)
        items.append(MissionItem(**kw))
    return items


@pytest.mark.timeout(180)
def test_mavsdk_mission_progress_until_finished_then_rtl(quadsitl):
    async def scenario():
        async with Drone(quadsitl, speedup=10) as d:
            await d.wait_health()
            home = await d.home()
            await d.action.set_return_to_launch_altitude(15.0)
            assert await d.action.get_return_to_launch_altitude() == pytest.approx(15.0, abs=1e-3)
            items = mavsdk_mission_items(home)
            await d.mission.set_return_to_launch_after_mission(False)
            await d.mission.upload_mission(MissionPlan(items))
            down = await d.mission.download_mission()
            assert len(down.mission_items) == len(items)
            for a, b in zip(down.mission_items, items):
                assert a.latitude_deg == pytest.approx(b.latitude_deg, abs=2e-7)
                assert a.longitude_deg == pytest.approx(b.longitude_deg, abs=2e-7)
                assert a.relative_altitude_m == pytest.approx(10.0, abs=0.01)

            progress = []

            async def watch():
                async for p in d.mission.subscribe_mission_progress():
                    progress.append((p.current, p.total))

            watcher = asyncio.ensure_future(watch())
            await d.action.arm()
            await d.mission.start_mission()
            await d.first(d.telemetry.subscribe_flight_mode(), lambda m: m == FlightMode.MISSION, 5, "MISSION")
            deadline = asyncio.get_running_loop().time() + d.wall(180)
            # Finished as MAVSDK sees it: is_mission_finished() and progress current == total.
            while not (await d.mission.is_mission_finished() and progress and progress[-1][0] == len(items)):
                assert asyncio.get_running_loop().time() < deadline, "mission not finished; progress %s" % progress[-5:]
                d.vehicle.check_alive()
                await asyncio.sleep(0.05)
            watcher.cancel()
            with pytest.raises(asyncio.CancelledError):
                await watcher
            totals = {t for _, t in progress}
            assert totals == {len(items)}, progress
            currents = [c for c, _ in progress]
            assert currents == sorted(currents), progress
            assert currents[-1] == len(items), progress
            # Every user item was current at some point.
            assert set(range(len(items))) <= set(currents), progress
            await d.action.return_to_launch()
            await d.first(d.telemetry.subscribe_flight_mode(), lambda m: m == FlightMode.RETURN_TO_LAUNCH,
                          5, "RTL mode")
            await land_and_disarm(d, sim_s=120)
            p = await d.first(d.telemetry.subscribe_position(), lambda p: True, 5, "position")
            dist = harness.distance_m(p.latitude_deg, p.longitude_deg, home.latitude_deg, home.longitude_deg)
            assert dist < 1.5, "landed %.2f m from home" % dist

    run(scenario(), 170)


@pytest.mark.timeout(120)
def test_mavsdk_params_get_set_and_range(quadsitl):
    async def scenario():
        async with Drone(quadsitl, speedup=10) as d:
            v = await d.param.get_param_float("MIS_TAKEOFF_ALT")
            assert math.isfinite(v)
            await d.param.set_param_float("MIS_TAKEOFF_ALT", 6.5)
            assert await d.param.get_param_float("MIS_TAKEOFF_ALT") == pytest.approx(6.5, abs=1e-5)
            # INT32 through MAVSDK's PX4 (bytewise) encoding.
            assert await d.param.get_param_int("SYS_FAILURE_EN") == 0
            await d.param.set_param_int("SYS_FAILURE_EN", 1)
            assert await d.param.get_param_int("SYS_FAILURE_EN") == 1
            await d.param.set_param_int("SYS_FAILURE_EN", 0)
            # Out of range: refused, value unchanged.
            with pytest.raises(ParamError):
                await d.param.set_param_float("MIS_TAKEOFF_ALT", 1.0e6)
            assert await d.param.get_param_float("MIS_TAKEOFF_ALT") == pytest.approx(6.5, abs=1e-5)
            # Wrong name.
            with pytest.raises(ParamError):
                await d.param.get_param_float("NO_SUCH_PARAM")
            allp = await d.param.get_all_params()
            floats = {p.name: p.value for p in allp.float_params}
            ints = {p.name: p.value for p in allp.int_params}
            assert floats["MIS_TAKEOFF_ALT"] == pytest.approx(6.5, abs=1e-5)
            assert "RTL_RETURN_ALT" in floats
            assert ints["SYS_FAILURE_EN"] == 0

    run(scenario(), 110)


@pytest.mark.timeout(150)
def test_mavsdk_offboard_velocity(quadsitl):
    # MAVSDK streams offboard setpoints at 20 Hz of wall time and the vehicle drops out of
    # OFFBOARD after 0.5 s of simulated time without one: keep the speedup low.
    async def scenario():
        async with Drone(quadsitl, speedup=2) as d:
            await d.wait_health()
            await take_off(d, 5.0)
            start = await d.first(d.telemetry.subscribe_position_velocity_ned(), lambda p: True, 5, "local position")
            await d.offboard.set_velocity_ned(VelocityNedYaw(0.0, 0.0, 0.0, 0.0))
            await d.offboard.start()
            await d.first(d.telemetry.subscribe_flight_mode(), lambda m: m == FlightMode.OFFBOARD, 5, "OFFBOARD")
            await d.offboard.set_velocity_ned(VelocityNedYaw(2.0, 0.0, 0.0, 0.0))
            await d.first(d.telemetry.subscribe_position_velocity_ned(),
                          lambda p: abs(p.velocity.north_m_s - 2.0) < 0.2, 10, "2 m/s north")
            moved = await d.first(d.telemetry.subscribe_position_velocity_ned(),
                                  lambda p: p.position.north_m - start.position.north_m > 8.0, 20, "8 m north")
            assert abs(moved.position.east_m - start.position.east_m) < 1.0
            assert abs(moved.position.down_m - start.position.down_m) < 1.0
            assert abs(moved.velocity.north_m_s - 2.0) < 0.3
            await d.offboard.set_velocity_ned(VelocityNedYaw(0.0, 0.0, 0.0, 0.0))
            await d.first(d.telemetry.subscribe_position_velocity_ned(),
                          lambda p: math.hypot(p.velocity.north_m_s, p.velocity.east_m_s) < 0.2, 10, "stopped")
            assert await d.offboard.is_active()
            await d.offboard.stop()
            await d.first(d.telemetry.subscribe_flight_mode(), lambda m: m == FlightMode.HOLD, 5, "HOLD after offboard")
            await d.action.land()
            await land_and_disarm(d)

    run(scenario(), 140)


@pytest.mark.timeout(120)
def test_mavsdk_set_rate_position_changes_the_rate(quadsitl):
    async def scenario():
        async with Drone(quadsitl, speedup=5) as d:
            await d.wait_health()
            for hz in (2.0, 10.0):
                await d.telemetry.set_rate_position(hz)
                await d.direct_messages("GLOBAL_POSITION_INT", 0.5)  # drain the old schedule
                positions = []

                async def count_positions():
                    async for _ in d.telemetry.subscribe_position():
                        positions.append(asyncio.get_running_loop().time())

                counter = asyncio.ensure_future(count_positions())
                msgs = await d.direct_messages("GLOBAL_POSITION_INT", 6.0)
                counter.cancel()
                with pytest.raises(asyncio.CancelledError):
                    await counter
                stamps = [f["time_boot_ms"] for _, f in msgs]
                rate = (len(stamps) - 1) / ((stamps[-1] - stamps[0]) / 1000.0)
                assert rate == pytest.approx(hz, rel=0.1), (hz, rate)
                # The position stream is fed by those messages.
                assert abs(len(positions) - len(msgs)) <= 3, (len(positions), len(msgs))

    run(scenario(), 110)
