"""Load test (issue 14): N ground stations flood COMMAND_LONG and PARAM_REQUEST_READ as
fast as they can while a quiet ground station flies a mission at --speedup 1.

Measured on the quiet ground station (pymavlink, its own udpout link; the flooders share
an udpin link, so every flooder is a peer that also receives telemetry):
- sim/wall ratio over the flood (time_boot_ms advance / wall time), goal >= 0.99;
- the largest wall gap between its heartbeats, goal <= 1.5 s;
- GLOBAL_POSITION_INT rate (set to 10 Hz), per simulated and per wall second, goal 10 %;
- its own commands' answer time (COMMAND_LONG -> COMMAND_ACK, wall), goal <= 50 ms;
- that no answer meant for it is addressed to anyone else, and that the mission advances.

Run (not part of CI; test_hardening.py runs a short variant):

    QUADSITL_BIN=$PWD/target/release/quadsitl /work/venv/bin/python tests/python/load_flood.py \
        --flooders 20 --seconds 20

Prints one JSON line with the figures (docs/reliability.md records them).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import socket
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import harness  # noqa: E402
from harness import mavlink, mission_item_int, offset_deg  # noqa: E402


def flooder(port: int, sysid: int, stop_at: float, counter, nice: int) -> None:
    """Send COMMAND_LONG and PARAM_REQUEST_READ to 127.0.0.1:port as fast as possible."""
    if nice:
        os.nice(nice)
    mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=190)
    mav.robust_parsing = True
    cmd = mavlink.MAVLink_command_long_message(1, 1, mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                                               mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION,
                                               0, 0, 0, 0, 0, 0).pack(mav)
    prr = mavlink.MAVLink_param_request_read_message(1, 1, b"MIS_TAKEOFF_ALT", -1).pack(mav)
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.setblocking(False)
    sent = 0
    while time.monotonic() < stop_at:
        for _ in range(64):
            for b in (cmd, prr):
                try:
                    s.sendto(b, ("127.0.0.1", port))
                    sent += 1
                except (BlockingIOError, OSError):
                    pass
        # Drain replies so the kernel does not keep them (they are not measured).
        try:
            while True:
                s.recv(65536)
        except (BlockingIOError, OSError):
            pass
    with counter.get_lock():
        counter.value += sent


def square_mission(home, side_m=60.0, alt_m=15.0):
    lat, lon, _ = home
    pts = [(0, 0), (side_m, 0), (side_m, side_m), (0, side_m)]
    items = [mission_item_int(0, mavlink.MAV_CMD_NAV_TAKEOFF, lat, lon, alt_m)]
    for i, (n, e) in enumerate(pts[1:] * 3, start=1):
        la, lo = offset_deg(lat, lon, n, e)
        items.append(mission_item_int(i, mavlink.MAV_CMD_NAV_WAYPOINT, la, lo, alt_m))
    items.append(mission_item_int(len(items), mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH))
    return items


def run(flooders: int = 20, seconds: float = 20.0, speedup: float = 1.0, nice: int = 0,
        binary: str = None) -> dict:
    gcs_port = harness.free_udp_port()
    flood_port = harness.free_udp_port()
    c = harness.MavClient(gcs_port)
    if binary:
        os.environ["QUADSITL_BIN"] = binary
    v = harness.Vehicle(["udpout:127.0.0.1:%d" % gcs_port, "udpin:127.0.0.1:%d" % flood_port],
                        speedup=speedup).start()
    c.vehicle = v
    c.sysid = v.sysid
    try:
        c.wait_ready()
        ack = c.command_long(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL,
                             mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 100_000)
        assert ack.result == mavlink.MAV_RESULT_ACCEPTED, ack
        assert c.upload(square_mission(harness.HOME)).type == mavlink.MAV_MISSION_ACCEPTED
        c.arm()
        ack = c.command_long(mavlink.MAV_CMD_MISSION_START, 0, 0)
        assert ack.result == mavlink.MAV_RESULT_ACCEPTED, ack
        c.wait_sim(2.0)

        counter = mp.Value("q", 0)
        t0 = time.monotonic()
        stop_at = t0 + seconds
        procs = [mp.Process(target=flooder, args=(flood_port, 100 + i, stop_at, counter, nice))
                 for i in range(flooders)]
        for p in procs:
            p.start()
        hb_wall, gpi_sim_ms, latencies, wrong = [], [], [], 0
        reached = set()
        sim0 = None
        next_cmd = time.monotonic()
        pending = None
        while time.monotonic() < stop_at:
            now = time.monotonic()
            if pending is None and now >= next_cmd:
                c.conn.mav.command_long_send(c.target, 1, mavlink.MAV_CMD_GET_HOME_POSITION,
                                             0, 0, 0, 0, 0, 0, 0, 0)
                pending = now
                next_cmd = now + 0.25
            # Raw receive (the harness's pump hides answers addressed to others: here
            # they are counted).
            m = c.conn.recv_match(blocking=True, timeout=0.05)
            if m is None or m.get_type() == "BAD_DATA" or m.get_srcSystem() != c.sysid:
                continue
            tb = getattr(m, "time_boot_ms", None)
            if isinstance(tb, int) and tb > c.sim_ms:
                c.sim_ms = tb
            t = m.get_type()
            if sim0 is None and c.sim_ms:
                sim0 = (c.sim_ms, time.monotonic())
            if t == "HEARTBEAT" and m.get_srcComponent() == 1:
                hb_wall.append(time.monotonic())
            elif t == "GLOBAL_POSITION_INT":
                gpi_sim_ms.append(m.time_boot_ms)
            elif t == "COMMAND_ACK":
                if m.target_system not in (0, 255):
                    wrong += 1
                elif m.command == mavlink.MAV_CMD_GET_HOME_POSITION and pending is not None:
                    latencies.append(time.monotonic() - pending)
                    pending = None
            elif t == "MISSION_ITEM_REACHED":
                reached.add(m.seq)
            if pending is not None and time.monotonic() - pending > 2.0:
                latencies.append(float("inf"))  # lost
                pending = None
        sim1 = (c.sim_ms, time.monotonic())
        for p in procs:
            p.join(10)
        gaps = [b - a for a, b in zip(hb_wall, hb_wall[1:])]
        # Include the time from the flood start to the first heartbeat and from the last
        # one to the end.
        if hb_wall:
            gaps += [hb_wall[0] - t0, stop_at - hb_wall[-1]]
        wall = sim1[1] - sim0[1]
        gpi_sim_s = (gpi_sim_ms[-1] - gpi_sim_ms[0]) / 1000.0 if len(gpi_sim_ms) > 1 else 0.0
        fin = sorted(x for x in latencies if x != float("inf"))
        out = {
            "flooders": flooders,
            "seconds": seconds,
            "speedup": speedup,
            "flooder_nice": nice,
            "flood_datagrams_sent": counter.value,
            "sim_wall_ratio": (sim1[0] - sim0[0]) / 1000.0 / wall / speedup,
            "heartbeats": len(hb_wall),
            "max_heartbeat_gap_s": max(gaps) if gaps else None,
            "gpi_rate_per_sim_s": (len(gpi_sim_ms) - 1) / gpi_sim_s if gpi_sim_s > 0 else 0.0,
            "gpi_rate_per_wall_s": len(gpi_sim_ms) / wall,
            "commands": len(latencies),
            "commands_lost": sum(1 for x in latencies if x == float("inf")),
            "ack_ms_median": 1000 * fin[len(fin) // 2] if fin else None,
            "ack_ms_p95": 1000 * fin[int(len(fin) * 0.95)] if fin else None,
            "ack_ms_max": 1000 * fin[-1] if fin else None,
            "acks_for_others": wrong,
            "mission_items_reached": sorted(reached),
            "vehicle_alive": v.alive(),
        }
        return out
    finally:
        c.close()
        v.stop()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--flooders", type=int, default=20)
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--speedup", type=float, default=1.0)
    ap.add_argument("--nice", type=int, default=0,
                    help="nice increment of the flooder processes (19: they only use CPU the "
                         "vehicle and the quiet ground station leave; on a small shared host "
                         "the flooders otherwise starve the measuring client itself)")
    a = ap.parse_args()
    print(json.dumps(run(a.flooders, a.seconds, a.speedup, a.nice)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
