"""MAVProxy (`--master tcp:127.0.0.1:PORT`, as against ArduPilot SITL's 5760) flying the
`--autopilot ardupilot` vehicle with its ArduCopter commands: parameter download,
`mode guided`, `arm throttle`, `takeoff 10`, `param set`, `mode loiter` with `rc 3 1500`,
`wp load`, `mode auto`. What MAVProxy prints is checked, and what the vehicle does is
checked by a second client (pymavlink on an extra udpout link of the same vehicle)."""

import re
import shutil
import socket
import subprocess
import sys
import tempfile
import queue
import threading
import time
from pathlib import Path

import pytest

import harness
from harness import mavlink, mavutil

ROOT = Path(__file__).resolve().parents[2]
MAVPROXY = shutil.which("mavproxy.py", path=str(Path(sys.executable).parent))
# MAVProxy resends RC overrides at 10 Hz wall: at 2x that is 5 Hz simulated, well inside
# the 0.5 s (COM_RC_LOSS_T) after which stick input counts as lost.
SPEEDUP = 2.0


def free_tcp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.timeout(120)
def test_mavproxy_flies_the_arducopter(quadsitl):
    assert MAVPROXY, "mavproxy.py not installed in the test venv (tests/run.sh installs it)"
    tcp = free_tcp_port()
    udp = harness.free_udp_port()
    obs = harness.MavClient(udp)
    v = quadsitl(["tcpin:127.0.0.1:%d" % tcp, "udpout:127.0.0.1:%d" % udp], speedup=SPEEDUP,
                 extra=["--autopilot", "ardupilot"])
    obs.vehicle = v
    obs.sysid = v.sysid
    obs.wait_heartbeat(obs.wall(5))
    obs.conn.mav.request_data_stream_send(obs.target, 0, mavlink.MAV_DATA_STREAM_ALL, 5, 1)
    mission = ROOT / "missions" / "smoke.waypoints"
    rows = sum(1 for line in mission.read_text().splitlines()[1:] if line.strip())

    def mode():
        hb = obs.recv("HEARTBEAT", obs.wall(2), cond=lambda m: m.get_srcComponent() == 1)
        return mavutil.mode_string_v10(hb)

    with tempfile.TemporaryDirectory() as cwd:
        p = subprocess.Popen(
            [MAVPROXY, "--master=tcp:127.0.0.1:%d" % tcp, "--nowait"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
            text=True, cwd=cwd)
        out = []
        lines = queue.Queue()
        # A reader thread, so that waiting for a line MAVProxy never prints stays bounded.
        threading.Thread(target=lambda: [lines.put(l) for l in p.stdout], daemon=True).start()

        def send(cmd, wait_for=None, timeout=30):
            if cmd:
                p.stdin.write(cmd + "\n")
                p.stdin.flush()
            if wait_for is None:
                return None
            deadline = time.monotonic() + timeout
            while time.monotonic() < deadline:
                try:
                    line = lines.get(timeout=0.2)
                except queue.Empty:
                    continue
                out.append(line)
                if re.search(wait_for, line):
                    return line
            raise AssertionError("no %r after %r:\n%s" % (wait_for, cmd, "".join(out[-40:])))

        try:
            send(None, r"AP: ArduCopter V4\.\d+\.\d+")
            got = send(None, r"Received \d+ parameters")
            assert int(re.search(r"Received (\d+) parameters", got).group(1)) >= 20
            send("mode guided", r"Mode GUIDED")
            send("arm throttle", r"^ARMED")
            send("takeoff 10", r"NAV_TAKEOFF: ACCEPTED")
            obs.wait_rel_alt(10.0, 0.7, sim_s=30)
            assert mode() == "GUIDED"

            send("param set WPNAV_SPEED 500")
            deadline = time.monotonic() + 10
            while obs.param_read("WPNAV_SPEED").param_value != pytest.approx(500.0):
                assert time.monotonic() < deadline, "WPNAV_SPEED never became 500"

            # LOITER flies on the sticks: throttle centred holds the altitude.
            send("rc 3 1500")
            obs.wait_sim(1.0)
            n = len(obs.statustexts)
            send("mode loiter", r"Mode LOITER")
            alts = [m.relative_alt / 1000.0 for m in obs.collect(5.0, "GLOBAL_POSITION_INT")]
            assert alts and max(abs(a - 10.0) for a in alts) < 1.5, alts
            assert mode() == "LOITER"
            lost = [t for _, _, t in obs.statustexts[n:] if "Manual control lost" in t]
            assert not lost, "the sticks were not used: %s" % lost

            send("wp load %s" % mission, r"MISSION_ACK: TYPE_MISSION: ACCEPTED")
            assert any("Sent all %d waypoints" % rows in l for l in out), "".join(out[-20:])
            send("rc 3 0")
            send("mode auto", r"Mode AUTO")
            obs.recv("MISSION_CURRENT", obs.wall(60), cond=lambda m: m.seq >= 2,
                     what="AUTO past its take-off item")
            assert mode() == "AUTO"
        finally:
            p.stdin.write("exit\n")
            p.stdin.flush()
            try:
                p.wait(timeout=5)
            except subprocess.TimeoutExpired:
                p.kill()
    obs.close()
    assert v.proc.poll() is None, "vehicle exited"
