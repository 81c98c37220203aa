#!/usr/bin/env python3
"""The pymavlink mission flight (upload, arm, start, follow, land: examples/pymavlink_mission.py)
at increasing --speedup; prints a table and the highest speedup at which it (and every
lower one) still passes. For docs/performance.md. Not a pytest test.

    python tests/python/speedup_sweep.py                       # 50 100 200 400 800
    python tests/python/speedup_sweep.py --speedups 100 200 300 --repeat 3
"""

import argparse
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import harness  # noqa: E402


def one_flight(speedup, timeout_s):
    port = harness.free_udp_port()
    log_dir = Path(tempfile.mkdtemp(prefix="sweep-%g-" % speedup))
    proc = subprocess.Popen([sys.executable, str(harness.EXAMPLES / "pymavlink_mission.py"),
                             "--connect", "udpin:127.0.0.1:%d" % port, "--timeout", str(timeout_s)],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    first = proc.stdout.readline()  # "listening on ...": the port is bound
    try:
        v = harness.Vehicle(["udpout:127.0.0.1:%d" % port], speedup=speedup, log_dir=log_dir).start()
    except BaseException:
        proc.kill()
        proc.wait()
        raise
    t0 = time.monotonic()
    out = None
    while out is None:
        try:
            out, _ = proc.communicate(timeout=0.5)
        except subprocess.TimeoutExpired:
            if not v.alive() or time.monotonic() - t0 > timeout_s + 30:
                proc.kill()
                out, _ = proc.communicate()
    wall = time.monotonic() - t0
    died = not v.alive()
    rc_vehicle = v.stop()
    out = first + out
    m = re.search(r"flight took ([0-9.]+) s simulated, ([0-9.]+) s wall", out)
    sim_s, flight_wall_s = (float(m.group(1)), float(m.group(2))) if m else (None, None)
    failure = None
    if proc.returncode != 0:
        fm = re.search(r"FAILED: (.*)", out)
        failure = fm.group(1) if fm else "exit code %s" % proc.returncode
    if died:
        failure = (failure or "") + " (vehicle exited with %s: %s)" % (rc_vehicle, v.stderr_tail(300).strip())
    return {"ok": failure is None, "failure": failure, "wall_s": wall, "sim_s": sim_s,
            "flight_wall_s": flight_wall_s, "log": str(log_dir), "out": out}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--speedups", type=float, nargs="+", default=[50, 100, 200, 400, 800])
    ap.add_argument("--repeat", type=int, default=2, help="flights per speedup; all must pass")
    ap.add_argument("--timeout", type=float, default=120.0, help="wall seconds per flight")
    ap.add_argument("-v", "--verbose", action="store_true", help="print each flight's output")
    args = ap.parse_args()

    print("binary: %s" % harness.quadsitl_bin())
    print("%8s %6s %10s %10s %10s  %s" % ("speedup", "result", "sim [s]", "wall [s]", "achieved", "failure"))
    best = None
    chain_ok = True
    for x in args.speedups:
        results = [one_flight(x, args.timeout) for _ in range(args.repeat)]
        for r in results:
            achieved = (r["sim_s"] / r["flight_wall_s"]) if r["sim_s"] and r["flight_wall_s"] else float("nan")
            print("%8g %6s %10s %10.2f %9.0fx  %s" % (
                x, "pass" if r["ok"] else "FAIL", "%.1f" % r["sim_s"] if r["sim_s"] else "-",
                r["flight_wall_s"] or r["wall_s"], achieved, r["failure"] or ""), flush=True)
            if args.verbose or not r["ok"]:
                print("    log: %s" % r["log"])
            if args.verbose:
                print("    " + r["out"].replace("\n", "\n    "))
        if all(r["ok"] for r in results) and chain_ok:
            best = x
        else:
            chain_ok = False
    if best is None:
        print("highest passing speedup: none")
        return 1
    print("highest passing speedup: %g" % best)
    return 0


if __name__ == "__main__":
    sys.exit(main())
