#!/usr/bin/env python3
"""Fly a mission on quadsitl with MAVSDK (PyPI `mavsdk` >= 4, the native binding's
asyncio API), then return to launch.

    cargo run --release -- run          # in one terminal (API link -> udp 127.0.0.1:14540)
    python examples/mavsdk_mission.py

Steps: connect (`udpin://0.0.0.0:14540` listens for the vehicle), wait until MAVSDK's
health says global position, home and armable, upload four MissionItems (a square at
--alt m, one item with a gimbal angle, a photo and a loiter time), arm, start, print the
progress until the mission is finished, return to launch, wait until landed and disarmed.
Exit 0 on success, 1 on failure or after --timeout wall seconds.

mavsdk 4.x differs from the old gRPC MAVSDK-Python (`System()` / `drone.connect()`):
a `Mavsdk(Configuration)` object, `add_any_connection(url)`, `first_autopilot(timeout)`,
and plugins built from the system (`ActionAsync(system)`, ...).
"""

import argparse
import asyncio
import contextlib
import math
import sys

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.mission import MissionAsync, MissionItem, MissionPlan
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync


def say(*a):
    print(*a, flush=True)


def offset_deg(lat, lon, north_m, east_m):
    r = 6378137.0
    return (lat + math.degrees(north_m / r),
            lon + math.degrees(east_m / (r * math.cos(math.radians(lat)))))


async def first(gen, pred):
    """First item of a MAVSDK stream with pred(item); unsubscribes afterwards."""
    async with contextlib.aclosing(gen) as g:
        async for x in g:
            if pred(x):
                return x


async def fly(args):
    cfg = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(cfg) as mavsdk:
        await mavsdk.add_any_connection(args.url)
        say("listening on %s" % args.url)
        system = None
        while system is None:
            system = await mavsdk.first_autopilot(timeout_s=1.0)
        say("connected to system %d" % await system.get_system_id())
        action = ActionAsync(system)
        mission = MissionAsync(system)
        telemetry = TelemetryAsync(system)

        await first(telemetry.subscribe_health(),
                    lambda h: h.is_global_position_ok and h.is_home_position_ok and h.is_armable)
        say("health ok")
        home = await first(telemetry.subscribe_home(), lambda h: True)
        say("home %.7f %.7f %.2f m" % (home.latitude_deg, home.longitude_deg, home.absolute_altitude_m))

        items = []
        for i, (n, e) in enumerate([(args.size, 0), (args.size, args.size), (0, args.size), (0, 0)]):
            lat, lon = offset_deg(home.latitude_deg, home.longitude_deg, n, e)
            kw = dict(latitude_deg=lat, longitude_deg=lon, relative_altitude_m=args.alt,
                      speed_m_s=args.speed, is_fly_through=False, acceptance_radius_m=2.0)
            if i == 1:
                kw.update(gimbal_pitch_deg=-45.0, gimbal_yaw_deg=0.0, loiter_time_s=1.0,
                          camera_action=MissionItem.CameraAction.TAKE_PHOTO)
            items.append(MissionItem(**kw))
        await mission.set_return_to_launch_after_mission(False)
        await action.set_return_to_launch_altitude(args.rtl_alt)
        await mission.upload_mission(MissionPlan(items))
        say("mission uploaded: %d items" % len(items))

        await action.arm()
        say("armed")
        await mission.start_mission()
        say("mission started")

        async def show_progress():
            async for p in mission.subscribe_mission_progress():
                say("mission progress: %d/%d" % (p.current, p.total))

        printer = asyncio.ensure_future(show_progress())
        while not await mission.is_mission_finished():
            await asyncio.sleep(0.05)  # polling MAVSDK's state, not timing the vehicle
        await asyncio.sleep(0.2)  # let the last progress line through
        printer.cancel()
        say("mission finished")

        await action.return_to_launch()
        say("returning to launch")
        await first(telemetry.subscribe_in_air(), lambda x: not x)
        say("landed")
        await first(telemetry.subscribe_armed(), lambda a: not a)
        say("disarmed")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--url", default="udpin://0.0.0.0:14540", help="MAVSDK connection URL")
    ap.add_argument("--alt", type=float, default=10.0, help="mission altitude above home [m]")
    ap.add_argument("--size", type=float, default=30.0, help="side of the square [m]")
    ap.add_argument("--speed", type=float, default=5.0, help="mission speed [m/s]")
    ap.add_argument("--rtl-alt", type=float, default=15.0, help="return altitude above home [m]")
    ap.add_argument("--timeout", type=float, default=300.0, help="give up after this many wall seconds")
    args = ap.parse_args()
    try:
        asyncio.run(asyncio.wait_for(fly(args), args.timeout))
    except asyncio.TimeoutError:
        say("FAILED: timed out after %.0f s" % args.timeout)
        return 1
    except Exception as e:  # MAVSDK raises ActionError, MissionError, ...
        say("FAILED: %s: %s" % (type(e).__name__, e))
        return 1
    say("done")
    return 0


if __name__ == "__main__":
    sys.exit(main())
