"""Geofence and rally points with real MAVSDK (and pymavlink where simpler):
Geofence.upload_geofence / clear_geofence; MissionRaw.import_qgroundcontrol_mission of a
.plan with geoFence and rallyPoints, then upload_mission / upload_geofence /
upload_rally_points and the mission's RTL landing at the rally point; a breach in
flight → GF_ACTION (return) seen as the mode in HEARTBEAT, the STATUSTEXT and the landing
at the closest rally point; pymavlink sees the SYS_STATUS geofence bit and a mission
crossing the fence refused with its item number."""

import asyncio
import contextlib

import pytest
from mavsdk.asyncio.plugins.geofence import GeofenceAsync
from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync
from mavsdk.plugins.geofence import Circle, FenceType, GeofenceData, Point, Polygon
from mavsdk.plugins.mission_raw import MissionItem as RawItem
from mavsdk.asyncio.plugins.telemetry import FlightMode

import harness
from mavsdk_client import Drone, run

PLAN = harness.REPO / "missions" / "fence_rally.plan"
# The plan's plannedHomePosition; its first rally point is 40 m N, 50 m E of it.
PLAN_HOME = (44.28913333, 20.44005278, 295.656)
GEOFENCE_BIT = 0x100000  # MAV_SYS_STATUS_GEOFENCE


def square(home, d, fence_type):
    pts = [harness.offset_deg(home[0], home[1], n, e) for n, e in ((-d, -d), (-d, d), (d, d), (d, -d))]
    return Polygon([Point(lat, lon) for lat, lon in pts], fence_type)


async def landed_position(d, sim_s):
    await d.first(d.telemetry.subscribe_in_air(), lambda x: not x, sim_s, "on the ground")
    await d.first(d.telemetry.subscribe_armed(), lambda a: not a, 30, "disarmed")
    return await d.first(d.telemetry.subscribe_position(), lambda p: True, 5, "position")


@pytest.mark.timeout(120)
def test_mavsdk_geofence_upload_clear_and_plan_import_lands_at_rally(quadsitl):
    async def scenario():
        async with Drone(quadsitl, speedup=40, home=PLAN_HOME) as d:
            fence = GeofenceAsync(d.system)
            raw = MissionRawAsync(d.system)
            await d.wait_health()
            # Geofence plugin: polygon inclusion + circle exclusion, download, clear.
            data = GeofenceData(
                polygons=[square(PLAN_HOME, 100.0, FenceType.INCLUSION)],
                circles=[Circle(Point(*harness.offset_deg(PLAN_HOME[0], PLAN_HOME[1], -50.0, -50.0)),
                                15.0, FenceType.EXCLUSION)])
            await fence.upload_geofence(data)
            down = await raw.download_geofence()
            assert [i.command for i in down] == [5001] * 4 + [5004]
            assert all(i.param1 == 4 for i in down[:4]) and down[4].param1 == pytest.approx(15.0)
            await fence.clear_geofence()
            assert len(await raw.download_geofence()) == 0

            # The sample .plan: mission, geoFence, rallyPoints as MAVSDK imports them.
            imported = await raw.import_qgroundcontrol_mission(str(PLAN))
            assert len(imported.geofence_items) == 5 and len(imported.rally_items) == 2
            await raw.upload_geofence(imported.geofence_items)
            await raw.upload_rally_points(imported.rally_items)
            await raw.upload_mission(imported.mission_items)
            assert len(await raw.download_rallypoints()) == 2
            await d.action.arm()
            await raw.start_mission()
            p = await landed_position(d, 200)
            rally = harness.offset_deg(PLAN_HOME[0], PLAN_HOME[1], 40.0, 50.0)
            dist = harness.distance_m(p.latitude_deg, p.longitude_deg, *rally)
            assert dist < 2.0, "the mission's RTL landed %.1f m from rally point 1" % dist

    run(scenario(), 110)


@pytest.mark.timeout(120)
def test_mavsdk_breach_returns_to_the_closest_rally_point(quadsitl):
    async def scenario():
        async with Drone(quadsitl, speedup=40) as d:
            fence = GeofenceAsync(d.system)
            raw = MissionRawAsync(d.system)
            await d.wait_health()
            home = await d.home()
            h = (home.latitude_deg, home.longitude_deg)
            await fence.upload_geofence(GeofenceData(
                circles=[Circle(Point(*h), 80.0, FenceType.INCLUSION)]))
            rally = [harness.offset_deg(h[0], h[1], 0.0, 60.0), harness.offset_deg(h[0], h[1], -60.0, 0.0)]
            items = [RawItem(seq=i, frame=6, command=5100, current=0, autocontinue=1,
                             param1=0.0, param2=0.0, param3=0.0, param4=0.0,
                             x=int(round(lat * 1e7)), y=int(round(lon * 1e7)), z=0.0, mission_type=2)
                     for i, (lat, lon) in enumerate(rally)]
            await raw.upload_rally_points(items)
            await d.param.set_param_int("GF_ACTION", 3)
            await d.param.set_param_float("RTL_RETURN_ALT", 15.0)

            texts = []

            async def watch():
                async for t in d.telemetry.subscribe_status_text():
                    texts.append(t.text)

            watcher = asyncio.ensure_future(watch())
            await d.action.set_takeoff_altitude(10.0)
            await d.action.arm()
            await d.action.takeoff()
            await d.first(d.telemetry.subscribe_position(), lambda p: p.relative_altitude_m > 9.5, 60, "10 m")
            lat, lon = harness.offset_deg(h[0], h[1], 0.0, 150.0)
            await d.action.goto_location(lat, lon, home.absolute_altitude_m + 10.0, 90.0)
            await d.first(d.telemetry.subscribe_flight_mode(),
                          lambda m: m == FlightMode.RETURN_TO_LAUNCH, 60, "RTL on the breach")
            p = await landed_position(d, 120)
            watcher.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await watcher
            assert any(t.startswith("Geofence breached: outside the inclusion fence: returning")
                       for t in texts), texts
            dist = harness.distance_m(p.latitude_deg, p.longitude_deg, *rally[0])
            assert dist < 2.0, "landed %.1f m from the east rally point" % dist

    run(scenario(), 110)


@pytest.mark.timeout(60)
def test_pymavlink_geofence_bit_and_mission_refused_at_the_crossing_item(mav):
    m = mav(speedup=40)
    m.wait_ready()
    home = m.position()
    lat0, lon0 = home.lat * 1e-7, home.lon * 1e-7

    def send_items(mission_type, items):
        m.conn.mav.mission_count_send(m.target, 1, len(items), mission_type)
        while True:
            msg = m.recv(["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], 5.0, what="request/ack")
            if msg.get_type() == "MISSION_ACK":
                return msg.type
            cmd, frame, p1, lat, lon, z = items[msg.seq]
            m.conn.mav.mission_item_int_send(m.target, 1, msg.seq, frame, cmd, 0, 1, p1, 0, 0, 0,
                                            int(round(lat * 1e7)), int(round(lon * 1e7)), z, mission_type)

    circle = [(5003, 5, 100.0, lat0, lon0, 0.0)]
    assert send_items(mavlink.MAV_MISSION_TYPE_FENCE, circle) == mavlink.MAV_MISSION_ACCEPTED
    s = m.recv(["SYS_STATUS"], 3.0, cond=lambda s: s.onboard_control_sensors_present & GEOFENCE_BIT,
               what="SYS_STATUS with the geofence bit")
    assert s.onboard_control_sensors_health & GEOFENCE_BIT, "inside the fence: healthy"
    wp = lambda n, e: (16, 6, 0.0) + harness.offset_deg(lat0, lon0, n, e) + (10.0,)  # noqa: E731
    since = len(m.statustexts)
    result = send_items(mavlink.MAV_MISSION_TYPE_MISSION, [wp(20, 0), wp(40, 0), wp(150, 0)])
    assert result == mavlink.MAV_MISSION_ERROR
    m.wait_statustext(since, 5.0, cond=lambda t: t.startswith("mission rejected at item 2: outside"),
                      what="item 2 named")


mavlink = harness.mavlink
