"""The README's pymavlink and MAVSDK snippets work as pasted: each is extracted from
README.md and run against `quadsitl run` with its default links (127.0.0.1:14550 GCS and
127.0.0.1:14540 API), as a newcomer would run them."""

import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BIN = os.environ.get("QUADSITL_BIN", str(ROOT / "target" / "release" / "quadsitl"))


def snippets():
    text = (ROOT / "README.md").read_text()
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def run_snippet(code: str, speedup: str) -> subprocess.CompletedProcess:
    vehicle = subprocess.Popen([BIN, "run", "--speedup", speedup],
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    finally:
        vehicle.send_signal(signal.SIGTERM)
        try:
            vehicle.wait(timeout=5)
        except subprocess.TimeoutExpired:
            vehicle.kill()


def test_readme_has_a_pymavlink_and_a_mavsdk_snippet():
    s = snippets()
    assert any("pymavlink" in c for c in s)
    assert any("mavsdk" in c for c in s)


@pytest.mark.timeout(150)
@pytest.mark.parametrize("kind", ["pymavlink", "mavsdk"])
def test_readme_snippet_runs_as_pasted(kind):
    code = next(c for c in snippets() if f"from {kind}" in c)
    r = run_snippet(code, "4")
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    assert "relative altitude" in r.stdout
    if kind == "mavsdk":
        assert "landed" in r.stdout
