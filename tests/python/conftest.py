"""Fixtures for the end-to-end tests: a quadsitl process on free ports, killed on teardown.

- `quadsitl(links=[...], speedup=..., sysid=..., home=..., extra=[...])` starts one
  vehicle and returns a harness.Vehicle; teardown stops it (SIGTERM, then SIGKILL) and
  fails the test with the vehicle's stderr if it had exited on its own (a crash).
- `mav(speedup=..., **kw)` starts a vehicle streaming to a fresh pymavlink connection
  (bound first, so the vehicle's first packet has a listener) and returns a
  harness.MavClient with `.vehicle`.
- Every test is bounded in wall time: `@pytest.mark.timeout(S)` (default 120 s),
  enforced with SIGALRM so that no extra plugin is needed.
"""

from __future__ import annotations

import signal

import pytest

import harness


def pytest_configure(config):
    config.addinivalue_line("markers", "timeout(seconds): wall-clock bound of one test")


class WallTimeout(AssertionError):
    pass


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_call(item):
    marker = item.get_closest_marker("timeout")
    seconds = int(marker.args[0]) if marker else 120

    def on_alarm(signum, frame):
        raise WallTimeout("test exceeded its %d s wall-clock bound" % seconds)

    old = signal.signal(signal.SIGALRM, on_alarm)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


@pytest.fixture
def quadsitl(tmp_path):
    started = []

    def start(links, speedup=10.0, sysid=None, home=harness.HOME, extra=()):
        v = harness.Vehicle(links, speedup=speedup, sysid=sysid, home=home, extra=extra,
                            log_dir=tmp_path / ("vehicle%d" % len(started)))
        (tmp_path / ("vehicle%d" % len(started))).mkdir(exist_ok=True)
        started.append(v)
        return v.start()

    yield start

    crashed = []
    for v in started:
        if v.proc is not None and not v.stopped and not v.reported and v.proc.poll() is not None:
            crashed.append("quadsitl exited by itself with code %s\ncommand: %s\n--- stderr ---\n%s"
                           % (v.proc.returncode, " ".join(v.args), v.stderr_tail()))
        v.stop()
    if crashed:
        pytest.fail("\n\n".join(crashed), pytrace=False)


@pytest.fixture
def mav(quadsitl):
    clients = []

    def start(speedup=10.0, sysid=None, home=harness.HOME, extra=(), source_system=255):
        port = harness.free_udp_port()
        client = harness.MavClient(port, source_system=source_system)
        v = quadsitl(["udpout:127.0.0.1:%d" % port], speedup=speedup, sysid=sysid, home=home, extra=extra)
        client.vehicle = v
        client.sysid = v.sysid
        clients.append(client)
        return client

    yield start
    for c in clients:
        c.close()
