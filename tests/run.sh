#!/usr/bin/env bash
# Every test quadsitl has, from a fresh machine: builds the release binary, runs the Rust
# unit and integration tests, creates a Python venv with pymavlink, mavsdk and pytest from
# PyPI, and runs the Python end-to-end tests against the release binary.
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== cargo build --release"
cargo build --release --locked

echo "== cargo test --release"
cargo test --release --locked

echo "== python venv"
VENV="${QUADSITL_VENV:-.venv}"
if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV"
fi
"$VENV/bin/python" -m pip install --quiet --disable-pip-version-check -r tests/python/requirements.txt
# MAVProxy without its GUI/map dependencies (opencv, wxPython, matplotlib, ...): its
# console, parameter, arm and waypoint modules need only pymavlink and pyserial.
"$VENV/bin/python" -m pip install --quiet --disable-pip-version-check --no-deps MAVProxy==1.8.75

echo "== pytest"
export QUADSITL_BIN="$PWD/target/release/quadsitl"
set +e
"$VENV/bin/python" -m pytest -q tests/python
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
  echo "pytest: no Python tests collected"
  rc=0
fi
exit "$rc"
