"""MAVSDK (PyPI mavsdk 4.x) drives the navigation modes the way its users do:
Action.do_orbit, the FollowMe plugin (set_config, start, set_target_location, stop), and
a mission with set_return_to_launch_after_mission(True) that counts as finished while
the vehicle flies home in Return mode, then lands."""

import asyncio
import math

import pytest
from mavsdk.asyncio.plugins.action import ActionError, OrbitYawBehavior
from mavsdk.asyncio.plugins.follow_me import Config, FollowMeAsync, TargetLocation
from mavsdk.asyncio.plugins.mission import MissionItem, MissionPlan
from mavsdk.asyncio.plugins.telemetry import FlightMode

import harness
from mavsdk_client import Drone, run
from test_mavsdk import land_and_disarm, take_off


@pytest.mark.timeout(120)
def test_mavsdk_do_orbit_circles_the_centre(quadsitl):
    async def scenario():
        async with Drone(quadsitl, speedup=20) as d:
            await d.wait_health()
            home = await d.home()
            # On the ground: refused.
            with pytest.raises(ActionError):
                await d.action.do_orbit(10.0, 2.0, OrbitYawBehavior.HOLD_FRONT_TO_CIRCLE_CENTER,
                                        home.latitude_deg, home.longitude_deg, home.absolute_altitude_m + 10)
            await take_off(d, 10.0)
            clat, clon = harness.offset_deg(home.latitude_deg, home.longitude_deg, 20.0, 0.0)
            alt = home.absolute_altitude_m + 12.0
            # Radius below 1 m: refused.
            with pytest.raises(ActionError):
                await d.action.do_orbit(0.5, 2.0, OrbitYawBehavior.HOLD_FRONT_TO_CIRCLE_CENTER, clat, clon, alt)
            await d.action.do_orbit(12.0, 3.0, OrbitYawBehavior.HOLD_FRONT_TO_CIRCLE_CENTER, clat, clon, alt)
            # Approach (from the centre's south: 8 m), then on the circle for a while.
            on = await d.first(d.telemetry.subscribe_position(),
                               lambda p: abs(harness.distance_m(p.latitude_deg, p.longitude_deg, clat, clon) - 12.0) < 0.5
                               and abs(p.absolute_altitude_m - alt) < 0.5, 60, "on the 12 m circle")
            errors, bearings = [], []

            def sample(p):
                dn = math.radians(p.latitude_deg - clat) * 6378137.0
                de = math.radians(p.longitude_deg - clon) * 6378137.0 * math.cos(math.radians(clat))
                errors.append(math.hypot(dn, de) - 12.0)
                bearings.append(math.atan2(de, dn))
                return len(errors) >= 150

            await d.first(d.telemetry.subscribe_position(), sample, 120, "150 positions on the orbit")
            worst = max(abs(e) for e in errors[30:])
            assert worst < 0.6, "radius error up to %.2f m" % worst
            # Clockwise (positive radius): the bearing from the centre increases.
            turn = sum(math.remainder(b - a, 2 * math.pi) for a, b in zip(bearings, bearings[1:]))
            assert turn > 1.0, "turned %.2f rad" % turn
            await d.action.return_to_launch()
            await d.first(d.telemetry.subscribe_flight_mode(), lambda m: m == FlightMode.RETURN_TO_LAUNCH, 5, "RTL")
            await land_and_disarm(d, sim_s=120)

    run(scenario(), 110)


@pytest.mark.timeout(120)
def test_mavsdk_follow_me_follows_a_walking_target_then_stops(quadsitl):
    # MAVSDK sends FOLLOW_TARGET when set_target_location is called (and once a second of
    # wall time): call it every 0.1 s of wall time, i.e. every 0.5 s simulated at 5x.
    async def scenario():
        async with Drone(quadsitl, speedup=5) as d:
            follow = FollowMeAsync(d.system)
            await d.wait_health()
            home = await d.home()
            await take_off(d, 5.0)
            await follow.set_config(Config(follow_height_m=10.0, follow_distance_m=6.0, responsiveness=0.2,
                                           altitude_mode=Config.FollowAltitudeMode.CONSTANT,
                                           max_tangential_vel_m_s=4.0, follow_angle_deg=180.0))
            # MAVSDK wrote PX4's parameters.
            assert await d.param.get_param_float("FLW_TGT_HT") == pytest.approx(10.0)
            assert await d.param.get_param_float("FLW_TGT_DST") == pytest.approx(6.0)
            assert await d.param.get_param_float("FLW_TGT_RS") == pytest.approx(0.2)
            assert await d.param.get_param_float("FLW_TGT_MAX_VEL") == pytest.approx(4.0)
            assert await d.param.get_param_int("FLW_TGT_ALT_M") == 0
            await follow.start()
            await d.first(d.telemetry.subscribe_flight_mode(), lambda m: m == FlightMode.FOLLOW_ME, 5, "FOLLOW_ME")
            # The target walks north at 1 m/s (simulated) from home.
            t0 = None
            target = (home.latitude_deg, home.longitude_deg)
            loop = asyncio.get_running_loop()
            while True:
                now = loop.time()
                t0 = t0 or now
                sim_s = (now - t0) * d.speedup
                if sim_s > 40.0:
                    break
                target = harness.offset_deg(home.latitude_deg, home.longitude_deg, sim_s * 1.0, 0.0)
                await follow.set_target_location(TargetLocation(target[0], target[1], home.absolute_altitude_m,
                                                                0.0, 0.0, 0.0))
                d.vehicle.check_alive()
                await asyncio.sleep(0.1)
            p = await d.first(d.telemetry.subscribe_position(), lambda p: True, 5, "position")
            dist = harness.distance_m(p.latitude_deg, p.longitude_deg, target[0], target[1])
            behind = math.radians(target[0] - p.latitude_deg) * 6378137.0
            assert 4.0 < behind < 9.0 and dist < 9.5, "%.1f m behind, %.1f m away" % (behind, dist)
            assert abs(p.relative_altitude_m - 10.0) < 0.8, p.relative_altitude_m
            await follow.stop()
            await d.first(d.telemetry.subscribe_flight_mode(), lambda m: m == FlightMode.HOLD, 5, "HOLD after stop")
            await d.action.land()
            await land_and_disarm(d)

    run(scenario(), 110)


@pytest.mark.timeout(150)
def test_mavsdk_mission_with_rtl_after_is_finished_while_flying_home(quadsitl):
    async def scenario():
        async with Drone(quadsitl, speedup=20) as d:
            await d.wait_health()
            home = await d.home()
            items = []
            for n, e in [(40.0, 0.0), (40.0, 30.0)]:
                lat, lon = harness.offset_deg(home.latitude_deg, home.longitude_deg, n, e)
                items.append(MissionItem(latitude_deg=lat, longitude_deg=lon, relative_altitude_m=15.0,
                                         speed_m_s=8.0, is_fly_through=False, acceptance_radius_m=2.0))
            await d.mission.set_return_to_launch_after_mission(True)
            await d.mission.upload_mission(MissionPlan(items))
            await d.action.arm()
            await d.mission.start_mission()
            await d.first(d.telemetry.subscribe_flight_mode(), lambda m: m == FlightMode.MISSION, 5, "MISSION")
            # PX4: at the RTL item the mission is finished and the vehicle switches to Return.
            await d.first(d.telemetry.subscribe_flight_mode(), lambda m: m == FlightMode.RETURN_TO_LAUNCH,
                          120, "RETURN_TO_LAUNCH after the mission")
            deadline = asyncio.get_running_loop().time() + d.wall(20)
            while not await d.mission.is_mission_finished():
                assert asyncio.get_running_loop().time() < deadline, "mission not finished in Return mode"
                await asyncio.sleep(0.05)
            p = await d.first(d.telemetry.subscribe_position(), lambda p: True, 5, "position")
            away = harness.distance_m(p.latitude_deg, p.longitude_deg, home.latitude_deg, home.longitude_deg)
            assert away > 20.0 and p.relative_altitude_m > 5.0, \
                "finished only %.1f m from home at %.1f m" % (away, p.relative_altitude_m)
            await land_and_disarm(d, sim_s=150)
            p = await d.first(d.telemetry.subscribe_position(), lambda p: True, 5, "position")
            dist = harness.distance_m(p.latitude_deg, p.longitude_deg, home.latitude_deg, home.longitude_deg)
            assert dist < 1.5, "landed %.2f m from home" % dist

    run(scenario(), 140)
