#!/usr/bin/env python3
"""Fly a small square mission on quadsitl with pymavlink, the way a PX4 user would.

    cargo run --release -- run          # in one terminal (GCS link -> udp 127.0.0.1:14550)
    python examples/pymavlink_mission.py

Steps: wait for the vehicle's heartbeat and a GPS fix, read home, upload a mission
(TAKEOFF, three corners of a square, LAND at home) with MISSION_COUNT / MISSION_REQUEST_INT
/ MISSION_ITEM_INT, arm, MISSION_START, follow MISSION_CURRENT and MISSION_ITEM_REACHED,
wait until landed and disarmed. Exit 0 when every item was reached and the vehicle landed
within --land-tol-m of home; 1 otherwise.

Times are read from the vehicle (time_boot_ms, simulated time), so the script works the
same at any `--speedup`; --timeout bounds the whole run in wall seconds.
"""

import argparse
import math
import os
import socket
import sys
import time

os.environ.setdefault("MAVLINK20", "1")  # talk MAVLink 2 from the first byte
from pymavlink import mavutil  # noqa: E402

mavlink = mavutil.mavlink
NAN = float("nan")


class Failed(Exception):
    pass


def say(*a):
    print(*a, flush=True)


def offset_deg(lat, lon, north_m, east_m):
    r = 6378137.0
    return (lat + math.degrees(north_m / r),
            lon + math.degrees(east_m / (r * math.cos(math.radians(lat)))))


def distance_m(lat1, lon1, lat2, lon2):
    r = 6378137.0
    dn = math.radians(lat2 - lat1) * r
    de = math.radians(lon2 - lon1) * r * math.cos(math.radians((lat1 + lat2) / 2))
    return math.hypot(dn, de)


class Flight:
    def __init__(self, url, deadline):
        self.m = mavutil.mavlink_connection(url, source_system=255)
        try:  # at high speedup the vehicle sends thousands of messages a second
            self.m.port.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 8 * 1024 * 1024)
        except (AttributeError, OSError):
            pass
        self.deadline = deadline
        self.reached = []
        self.current = -1
        self.pos = None
        self.armed = False
        self.sim_ms = 0  # latest time_boot_ms heard (vehicle's simulated clock)

    def recv(self, types, cond=lambda m: True, timeout=None):
        """Next message of `types` with cond(m); also tracks progress and prints it."""
        end = self.deadline if timeout is None else min(self.deadline, time.monotonic() + timeout)
        while True:
            left = end - time.monotonic()
            if left <= 0:
                return None
            m = self.m.recv_match(blocking=True, timeout=min(left, 0.5))
            if m is None or m.get_srcSystem() != self.m.target_system or m.get_srcComponent() != 1:
                continue
            t = m.get_type()
            stamp = getattr(m, "time_boot_ms", None)
            if isinstance(stamp, int) and stamp > self.sim_ms:
                self.sim_ms = stamp
            if t == "GLOBAL_POSITION_INT":
                self.pos = m
            elif t == "MISSION_CURRENT" and m.seq != self.current and self.armed:
                self.current = m.seq
                say("current item %d" % m.seq)
            elif t == "MISSION_ITEM_REACHED":
                self.reached.append(m.seq)
                say("reached item %d" % m.seq)
            elif t == "STATUSTEXT":
                say("vehicle: %s" % m.text)
            elif t == "HEARTBEAT":
                self.armed = bool(m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
            if t in types and cond(m):
                return m

    def command(self, cmd, *params):
        """COMMAND_LONG, resent (confirmation 1, 2) if no ACK within 1 s wall."""
        p = list(params) + [0.0] * (7 - len(params))
        for confirmation in range(3):
            self.m.mav.command_long_send(self.m.target_system, 0, cmd, confirmation, *p)
            ack = self.recv(["COMMAND_ACK"], lambda a: a.command == cmd, timeout=1.0)
            if ack is not None:
                if ack.result != mavlink.MAV_RESULT_ACCEPTED:
                    raise Failed("command %d refused: result %d" % (cmd, ack.result))
                return
        raise Failed("no COMMAND_ACK for command %d" % cmd)

    def upload(self, items):
        n = len(items)
        for attempt in range(5):
            self.m.mav.mission_count_send(self.m.target_system, 0, n, mavlink.MAV_MISSION_TYPE_MISSION)
            first = self.recv(["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], timeout=1.0)
            if first is not None:
                break
        else:
            raise Failed("no answer to MISSION_COUNT")
        m = first
        while True:
            if m is None:
                raise Failed("mission upload stalled")
            if m.get_type() == "MISSION_ACK":
                if m.type != mavlink.MAV_MISSION_ACCEPTED:
                    raise Failed("mission refused: MAV_MISSION_RESULT %d" % m.type)
                return
            self.m.mav.send(items[m.seq])
            m = self.recv(["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], timeout=5.0)


def mission(home_lat, home_lon, alt, side):
    def item(seq, cmd, lat, lon, z, p1=0.0, p2=0.0, p4=NAN, frame=mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT):
        return mavlink.MAVLink_mission_item_int_message(
            0, 0, seq, frame, cmd, 0, 1, p1, p2, 0.0, p4,
            int(round(lat * 1e7)), int(round(lon * 1e7)), z, mavlink.MAV_MISSION_TYPE_MISSION)

    corners = [offset_deg(home_lat, home_lon, side, 0), offset_deg(home_lat, home_lon, side, side),
               offset_deg(home_lat, home_lon, 0, side)]
    items = [item(0, mavlink.MAV_CMD_NAV_TAKEOFF, home_lat, home_lon, alt)]
    for i, (lat, lon) in enumerate(corners):
        items.append(item(i + 1, mavlink.MAV_CMD_NAV_WAYPOINT, lat, lon, alt, p2=2.0))
    items.append(item(len(items), mavlink.MAV_CMD_NAV_LAND, home_lat, home_lon, 0.0))
    return items


def fly(args):
    deadline = time.monotonic() + args.timeout
    f = Flight(args.connect, deadline)
    say("listening on %s" % args.connect)
    hb = f.m.wait_heartbeat(timeout=args.timeout)
    if hb is None:
        raise Failed("no heartbeat")
    say("heartbeat from system %d: type %d autopilot %d mode %s"
        % (hb.get_srcSystem(), hb.type, hb.autopilot, f.m.flightmode))
    prearm = mavlink.MAV_SYS_STATUS_PREARM_CHECK | mavlink.MAV_SYS_STATUS_SENSOR_GPS
    if f.recv(["SYS_STATUS"], lambda s: s.onboard_control_sensors_health & prearm == prearm) is None:
        raise Failed("vehicle never became ready (pre-arm checks / GPS)")
    f.m.mav.command_long_send(f.m.target_system, 0, mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                              mavlink.MAVLINK_MSG_ID_HOME_POSITION, 0, 0, 0, 0, 0, 0)
    home = f.recv(["HOME_POSITION"], timeout=5.0)
    if home is None:
        raise Failed("no HOME_POSITION")
    hlat, hlon = home.latitude / 1e7, home.longitude / 1e7
    say("home %.7f %.7f %.2f m" % (hlat, hlon, home.altitude / 1000.0))

    items = mission(hlat, hlon, args.alt, args.size)
    f.upload(items)
    say("mission uploaded: %d items" % len(items))
    sim0, wall0 = f.sim_ms, time.monotonic()
    f.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    f.armed = True
    say("armed")
    f.command(mavlink.MAV_CMD_MISSION_START, 0, 0)
    say("mission started")

    # Follow until disarmed after landing (a heartbeat queued before the arm may still
    # say disarmed: wait for an armed one first).
    armed_flag = mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    if f.recv(["HEARTBEAT"], lambda h: h.base_mode & armed_flag, timeout=10.0) is None:
        raise Failed("no armed heartbeat")
    hb = f.recv(["HEARTBEAT"], lambda h: not h.base_mode & armed_flag)
    if hb is None:
        raise Failed("mission not finished in time; reached %s" % f.reached)
    say("landed and disarmed")
    say("flight took %.1f s simulated, %.2f s wall" % ((f.sim_ms - sim0) / 1000.0, time.monotonic() - wall0))
    f.recv(["MISSION_ITEM_REACHED"], timeout=0.5)  # a last report still in flight
    missing = sorted(set(range(len(items))) - set(f.reached))
    if missing:
        raise Failed("items never reported reached: %s" % missing)
    pos = f.pos or f.recv(["GLOBAL_POSITION_INT"], timeout=2.0)
    d = distance_m(pos.lat / 1e7, pos.lon / 1e7, hlat, hlon)
    say("landed %.2f m from home" % d)
    if d > args.land_tol_m:
        raise Failed("landed too far from home")
    say("mission complete")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--connect", default="udpin:0.0.0.0:14550", help="pymavlink connection string")
    ap.add_argument("--alt", type=float, default=10.0, help="mission altitude above home [m]")
    ap.add_argument("--size", type=float, default=30.0, help="side of the square [m]")
    ap.add_argument("--land-tol-m", type=float, default=2.0, help="allowed landing distance from home [m]")
    ap.add_argument("--timeout", type=float, default=300.0, help="give up after this many wall seconds")
    args = ap.parse_args()
    try:
        fly(args)
    except Failed as e:
        say("FAILED: %s" % e)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
