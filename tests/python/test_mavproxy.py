"""MAVProxy (PyPI MAVProxy 1.8.75) against the vehicle, as its users drive it: parameter
download (MAVLink FTP is NAKed, so it falls back to PARAM_REQUEST_LIST), `arm throttle`,
`wp load` of a WPL 110 file, `wp list` back. MAVProxy reads commands from stdin; the
pauses between them are wall time for MAVProxy's own prompt handling, the vehicle side is
checked from what MAVProxy prints."""

import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

import harness

ROOT = Path(__file__).resolve().parents[2]
MAVPROXY = shutil.which("mavproxy.py", path=str(Path(sys.executable).parent))


@pytest.mark.timeout(90)
def test_mavproxy_fetches_params_arms_and_loads_a_mission(quadsitl):
    assert MAVPROXY, "mavproxy.py not installed in the test venv (tests/run.sh installs it)"
    port = harness.free_udp_port()
    v = quadsitl(["udpout:127.0.0.1:%d" % port], speedup=2)
    mission = ROOT / "missions" / "smoke.waypoints"
    rows = sum(1 for line in mission.read_text().splitlines()[1:] if line.strip())
    with tempfile.TemporaryDirectory() as cwd:
        p = subprocess.Popen(
            [MAVPROXY, "--master=udpin:127.0.0.1:%d" % port, "--nowait"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
            text=True, cwd=cwd)
        out = []

        def send(cmd, wait_for, timeout=30):
            if cmd:
                p.stdin.write(cmd + "\n")
                p.stdin.flush()
            deadline = time.monotonic() + timeout
            while time.monotonic() < deadline:
                line = p.stdout.readline()
                if not line:
                    break
                out.append(line)
                if re.search(wait_for, line):
                    return line
            raise AssertionError("no %r after %r:\n%s" % (wait_for, cmd, "".join(out[-40:])))

        try:
            got = send(None, r"Received \d+ parameters")
            n = int(re.search(r"Received (\d+) parameters", got).group(1))
            assert n >= 50, got
            send("arm throttle", r"^ARMED")
            send("wp load %s" % mission, r"MISSION_ACK: TYPE_MISSION: ACCEPTED")
            assert any("Sent all %d waypoints" % rows in l for l in out), "".join(out[-20:])
            send("wp list", r"Saved %d waypoints" % rows)
        finally:
            p.stdin.write("exit\n")
            p.stdin.flush()
            try:
                p.wait(timeout=5)
            except subprocess.TimeoutExpired:
                p.kill()
    assert v.proc.poll() is None, "vehicle exited"
