"""MAVSDK (which supports ArduPilot) against `--autopilot ardupilot` over UDP: it detects
an ArduPilot autopilot, arms and takes off through its ArduPilot code paths (GUIDED,
NAV_TAKEOFF relative), uploads a mission (MAVSDK adds ArduPilot's home item 0 itself),
downloads it back and flies it to the end, then lands. Waits on the simulated clock."""

import asyncio

import pytest
from mavsdk.asyncio import Autopilot
from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync
from mavsdk.asyncio.plugins.telemetry import FlightMode, LandedState
from mavsdk.plugins.mission_raw import MissionItem as RawItem

import harness
from mavsdk_client import Drone, run

AP = dict(extra=["--autopilot", "ardupilot"])
SPEEDUP = 8
STREAM_GROUPS = ("RAW_SENS", "EXT_STAT", "POSITION", "EXTRA1", "EXTRA2", "EXTRA3", "RC_CHAN")


@pytest.mark.timeout(150)
def test_mavsdk_ardupilot_takeoff_mission_land(quadsitl):
    async def scenario():
        async with Drone(quadsitl, speedup=SPEEDUP, **AP) as d:
            assert await d.system.autopilot_type() == Autopilot.ARDUPILOT
            # An ArduPilot link streams nothing until asked, and MAVSDK never asks: its
            # users set the link's SRn_* rates, here through MAVSDK's own param plugin
            # (ArduPilot's C-cast encoding). The vehicle's only link is SERIAL0.
            for group in STREAM_GROUPS:
                await d.param.set_param_int("SR0_" + group, 10)
                assert await d.param.get_param_int("SR0_" + group) == 10
            raw = MissionRawAsync(d.system)
            await d.wait_health()
            home = await d.home()
            await d.action.set_takeoff_altitude(8.0)
            await d.action.arm()
            await d.first(d.telemetry.subscribe_armed(), lambda a: a, 5, "armed")
            await d.action.takeoff()
            await d.first(d.telemetry.subscribe_position(), lambda p: abs(p.relative_altitude_m - 8.0) < 0.5,
                          60, "at takeoff altitude")
            await d.first(d.telemetry.subscribe_in_air(), lambda x: x, 10, "in air")
            # MAVSDK's MissionRaw (what MAVSDK documents for ArduPilot): item 0 is home,
            # the vehicle writes its own there; the user items count from 1.
            pts = [(20.0, 0.0), (20.0, 20.0), (0.0, 0.0)]
            rel = 6  # MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
            items = [RawItem(0, 0, 16, 1, 1, 0, 0, 0, 0, 0, 0, 0.0, 0)]
            for i, (n, e) in enumerate(pts):
                lat, lon = harness.offset_deg(home.latitude_deg, home.longitude_deg, n, e)
                items.append(RawItem(i + 1, rel, 16, 0, 1, 0, 2.0, 0, 0, round(lat * 1e7),
                                     round(lon * 1e7), 10.0, 0))
            await raw.upload_mission(items)
            down = await raw.download_mission()
            assert len(down) == len(items), down
            assert (down[0].x, down[0].y) == (round(home.latitude_deg * 1e7),
                                              round(home.longitude_deg * 1e7)), "item 0 = home"
            for a, b in zip(down[1:], items[1:]):
                assert (a.command, a.x, a.y) == (b.command, b.x, b.y)
                assert a.frame in (3, 6), "relative altitude (ArduPilot answers frame 3)"
                assert a.z == pytest.approx(10.0, abs=0.01)
            progress = []

            async def watch():
                async for p in raw.subscribe_mission_progress():
                    progress.append((p.current, p.total))

            watcher = asyncio.ensure_future(watch())
            await raw.start_mission()
            await d.first(d.telemetry.subscribe_flight_mode(), lambda m: m == FlightMode.MISSION, 5, "AUTO")
            deadline = asyncio.get_running_loop().time() + d.wall(120)
            while not (await raw.is_mission_finished()):
                assert asyncio.get_running_loop().time() < deadline, "progress %s" % progress[-5:]
                d.vehicle.check_alive()
                await asyncio.sleep(0.05)
            watcher.cancel()
            with pytest.raises(asyncio.CancelledError):
                await watcher
            assert {t for _, t in progress} == {len(items)}, progress
            currents = [c for c, _ in progress]
            assert currents == sorted(currents), progress
            assert {1, 2, 3} <= set(currents), progress
            p = await d.first(d.telemetry.subscribe_position(), lambda p: True, 5, "position")
            assert harness.distance_m(p.latitude_deg, p.longitude_deg, home.latitude_deg,
                                      home.longitude_deg) < 3.0, "ends at the last waypoint"
            await d.action.land()
            await d.first(d.telemetry.subscribe_landed_state(), lambda s: s == LandedState.ON_GROUND,
                          60, "ON_GROUND")
            await d.first(d.telemetry.subscribe_armed(), lambda a: not a, 30, "disarmed")
            p = await d.first(d.telemetry.subscribe_position(), lambda p: True, 5, "position")
            assert harness.distance_m(p.latitude_deg, p.longitude_deg, home.latitude_deg,
                                      home.longitude_deg) < 3.0

    run(scenario(), 140)
