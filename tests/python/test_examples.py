"""The scripts in examples/ run against a test vehicle and say what they did."""

import re
import subprocess
import sys

import pytest

import harness


def run_example_against_vehicle(quadsitl, script, example_args, link, speedup, timeout_s):
    """Start the example first (it binds its port and prints 'listening on'), then the
    vehicle sending to that port; return (exit code, stdout)."""
    proc = subprocess.Popen([sys.executable, str(harness.EXAMPLES / script), *example_args],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        first = ""
        for _ in range(100):  # MAVSDK may log a few lines before ours
            line = proc.stdout.readline()
            first += line
            if line.startswith("listening on") or not line:
                break
        assert "listening on" in first, first
        v = quadsitl([link], speedup=speedup)
        try:
            out, _ = proc.communicate(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            out, _ = proc.communicate()
            v.check_alive()
            pytest.fail("%s did not finish in %.0f s:\n%s%s" % (script, timeout_s, first, out))
        v.check_alive()
        return proc.returncode, first + out
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


@pytest.mark.timeout(150)
def test_pymavlink_mission_example(quadsitl):
    port = harness.free_udp_port()
    rc, out = run_example_against_vehicle(
        quadsitl, "pymavlink_mission.py", ["--connect", "udpin:127.0.0.1:%d" % port, "--timeout", "120"],
        "udpout:127.0.0.1:%d" % port, speedup=20, timeout_s=140)
    assert rc == 0, out
    assert "mission uploaded: 5 items" in out, out
    for seq in range(5):
        assert "reached item %d\n" % seq in out, out
    assert "landed and disarmed" in out
    assert "mission complete" in out
    m = re.search(r"landed ([0-9.]+) m from home", out)
    assert m and float(m.group(1)) < 2.0, out


@pytest.mark.timeout(150)
def test_mavsdk_mission_example(quadsitl):
    port = harness.free_udp_port()
    rc, out = run_example_against_vehicle(
        quadsitl, "mavsdk_mission.py", ["--url", "udpin://0.0.0.0:%d" % port, "--timeout", "120"],
        "udpout:127.0.0.1:%d" % port, speedup=10, timeout_s=140)
    assert rc == 0, out
    for line in ("health ok", "mission uploaded: 4 items", "armed", "mission started",
                 "mission progress: 4/4", "mission finished", "landed", "disarmed", "done"):
        assert line in out, (line, out)


@pytest.mark.timeout(60)
def test_telemetry_listener_example(quadsitl):
    port = harness.free_udp_port()
    rc, out = run_example_against_vehicle(
        quadsitl, "telemetry_listener.py",
        ["--connect", "udpin:127.0.0.1:%d" % port, "--duration", "5", "--timeout", "40"],
        "udpout:127.0.0.1:%d" % port, speedup=10, timeout_s=50)
    assert rc == 0, out
    assert re.search(r"heartbeat from system 1 component 1: type 2 autopilot 12", out), out
    status = re.findall(r"^t=([0-9.]+) s mode=\S+ armed=no lat=", out, re.M)
    assert len(status) >= 5, out
    rates = dict(re.findall(r"^  (\w+)\s+([0-9.]+) Hz$", out, re.M))
    assert float(rates["HEARTBEAT"]) == pytest.approx(1.0, abs=0.25), rates
    assert float(rates["GLOBAL_POSITION_INT"]) > 1.0, rates
