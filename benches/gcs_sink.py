#!/usr/bin/env python3
"""A ground-station sink for the many-vehicle measurement (docs/performance.md).

Listens on a UDP port (default 127.0.0.1:14550, the shared GCS port of
`quadsitl run --vehicles N`), consumes every datagram and prints, every
--every seconds: datagrams per second, how many vehicles (source addresses) sent a
HEARTBEAT in that window, and the achieved real-time ratio of each vehicle's clock
(min and max over vehicles of d(ATTITUDE.time_boot_ms) / d(wall)).

Standard library only, so it costs little CPU beside the simulator. Usage:

    python3 benches/gcs_sink.py --seconds 60 [--port 14550] [--every 10]
"""
import argparse
import socket
import struct
import time


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--host", default="127.0.0.1")
    ap.add_argument("--port", type=int, default=14550)
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--every", type=float, default=10.0)
    a = ap.parse_args()
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 8 << 20)
    s.bind((a.host, a.port))
    s.settimeout(0.5)
    t_end = time.monotonic() + a.seconds
    win_start = time.monotonic()
    n = 0
    hb = set()
    first = {}  # sysid -> (wall, time_boot_ms) at window start
    last = {}
    ratios_all = []
    while True:
        now = time.monotonic()
        if now >= win_start + a.every or now >= t_end:
            dt = now - win_start
            ratios = []
            for sid, (w1, t1) in last.items():
                if sid in first:
                    w0, t0 = first[sid]
                    if w1 - w0 > 0.5 * dt:
                        ratios.append((t1 - t0) * 1e-3 / (w1 - w0))
            r = (min(ratios), max(ratios)) if ratios else (float("nan"),) * 2
            ratios_all.extend(ratios)
            print(
                f"{dt:5.1f}s  {n / dt:8.0f} datagrams/s  {len(hb):5d} vehicles heartbeating"
                f"  ratio min {r[0]:.3f} max {r[1]:.3f}",
                flush=True,
            )
            n, hb, first = 0, set(), dict(last)
            win_start = now
            if now >= t_end:
                break
        try:
            data, src = s.recvfrom(4096)
        except socket.timeout:
            continue
        n += 1
        if len(data) < 10 or data[0] != 0xFD:
            continue
        # Vehicles are told apart by source address: each sends from its own socket,
        # and beyond 255 vehicles MAVLink's one-byte system ids repeat.
        sid = src
        msgid = data[7] | data[8] << 8 | data[9] << 16
        if msgid == 0:
            hb.add(sid)
        elif msgid == 30 and len(data) >= 14:
            (tb,) = struct.unpack_from("<I", data, 10)
            t = time.monotonic()
            last[sid] = (t, tb)
            first.setdefault(sid, (t, tb))
    if ratios_all:
        print(f"overall ratio min {min(ratios_all):.3f} max {max(ratios_all):.3f}")


if __name__ == "__main__":
    main()
