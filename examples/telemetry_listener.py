#!/usr/bin/env python3
"""Listen to a quadsitl vehicle with pymavlink and print what it says.

    cargo run --release -- run          # in one terminal (GCS link -> udp 127.0.0.1:14550)
    python examples/telemetry_listener.py --duration 10

Prints the vehicle's identity, then one status line per simulated second (mode, armed,
position, altitude, attitude, battery, GPS), STATUSTEXTs as they come, and at the end
the rate of every message type measured on the vehicle's clock (time_boot_ms, i.e.
simulated time, so the rates are the same at any --speedup). Exit 0 after --duration
simulated seconds, 1 if the vehicle is silent or the --timeout (wall seconds) expires.
"""

import argparse
import collections
import math
import os
import sys
import time

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

mavlink = mavutil.mavlink


def say(*a):
    print(*a, flush=True)


def listen(args):
    m = mavutil.mavlink_connection(args.connect, source_system=255)
    say("listening on %s" % args.connect)
    hb = m.wait_heartbeat(timeout=args.timeout)
    if hb is None:
        say("FAILED: no heartbeat")
        return 1
    sysid = hb.get_srcSystem()
    say("heartbeat from system %d component %d: type %d autopilot %d mode %s"
        % (sysid, hb.get_srcComponent(), hb.type, hb.autopilot, m.flightmode))
    deadline = time.monotonic() + args.timeout
    counts = collections.Counter()
    sim_ms = None
    start_ms = None
    next_line_ms = None
    last = {}
    chunks = {}  # STATUSTEXT id -> texts of its chunks so far
    while True:
        if time.monotonic() > deadline:
            say("FAILED: timed out after %.0f wall seconds" % args.timeout)
            return 1
        msg = m.recv_match(blocking=True, timeout=0.5)
        if msg is None or msg.get_srcSystem() != sysid or msg.get_type() == "BAD_DATA":
            continue
        t = msg.get_type()
        last[t] = msg
        stamp = getattr(msg, "time_boot_ms", None)
        if isinstance(stamp, int) and (sim_ms is None or stamp > sim_ms):
            sim_ms = stamp
        if sim_ms is None:
            continue
        if start_ms is None:
            start_ms = next_line_ms = sim_ms
        counts[t] += 1
        if t == "STATUSTEXT":
            # A text over 50 bytes comes in MAVLink 2 chunks sharing a non-zero id; the
            # chunk shorter than 50 bytes is the last one.
            cid = getattr(msg, "id", 0)
            if cid == 0:
                say("statustext [%d]: %s" % (msg.severity, msg.text))
            else:
                chunks.setdefault(cid, []).append(msg.text)
                if len(msg.text) < 50:
                    say("statustext [%d]: %s" % (msg.severity, "".join(chunks.pop(cid))))
        if sim_ms >= next_line_ms:
            next_line_ms += 1000
            say(status_line(sim_ms, last, m))
        if sim_ms - start_ms >= args.duration * 1000:
            break
    span_s = (sim_ms - start_ms) / 1000.0
    say("message rates over %.1f s of simulated time:" % span_s)
    for t, n in sorted(counts.items()):
        say("  %-24s %7.1f Hz" % (t, n / span_s))
    return 0


def status_line(sim_ms, last, m):
    parts = ["t=%.1f s" % (sim_ms / 1000.0)]
    hb = last.get("HEARTBEAT")
    if hb is not None:
        armed = bool(hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
        parts.append("mode=%s armed=%s" % (mavutil.interpret_px4_mode(hb.base_mode, hb.custom_mode),
                                           "yes" if armed else "no"))
    p = last.get("GLOBAL_POSITION_INT")
    if p is not None:
        parts.append("lat=%.7f lon=%.7f alt=%.2f rel_alt=%.2f"
                     % (p.lat / 1e7, p.lon / 1e7, p.alt / 1000.0, p.relative_alt / 1000.0))
    a = last.get("ATTITUDE")
    if a is not None:
        parts.append("roll=%.1f pitch=%.1f yaw=%.1f" % tuple(math.degrees(v) for v in (a.roll, a.pitch, a.yaw)))
    b = last.get("BATTERY_STATUS")
    if b is not None:
        parts.append("battery=%d%%" % b.battery_remaining)
    g = last.get("GPS_RAW_INT")
    if g is not None:
        parts.append("gps_fix=%d sats=%d" % (g.fix_type, g.satellites_visible))
    return " ".join(parts)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--connect", default="udpin:0.0.0.0:14550", help="pymavlink connection string")
    ap.add_argument("--duration", type=float, default=10.0, help="simulated seconds to listen")
    ap.add_argument("--timeout", type=float, default=120.0, help="give up after this many wall seconds")
    return listen(ap.parse_args())


if __name__ == "__main__":
    sys.exit(main())
