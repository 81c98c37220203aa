"""Test harness: start the quadsitl binary on free UDP ports and talk to it.

Used by conftest.py (fixtures), the tests and speedup_sweep.py. Everything that waits
is bounded by a wall-clock timeout derived from the simulated duration it waits for
(`wall_s(sim_s)`), and "how long" on the vehicle is always measured on the vehicle's
own clock (`time_boot_ms`), never on the wall clock: the vehicle runs at `--speedup X`.
"""

from __future__ import annotations

import math
import os
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Callable, Iterable, Optional

# MAVLink 2 from the first byte (the vehicle speaks MAVLink 2; pymavlink would otherwise
# start in MAVLink 1 and switch on the first v2 frame it hears).
os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

mavlink = mavutil.mavlink

REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples"


def quadsitl_bin() -> str:
    """The binary under test: $QUADSITL_BIN, else target/release/quadsitl of this repo."""
    return os.environ.get("QUADSITL_BIN", str(REPO / "target" / "release" / "quadsitl"))


def free_udp_port() -> int:
    """A UDP port on 127.0.0.1 that nothing is bound to right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


# Default home of the tests (any fixed location works; this one is the seed 003 lake
# region, 44.29 N 20.44 E, 290 m AMSL).
HOME = (44.2900, 20.4400, 290.0)

# PX4 custom main / sub modes (CLIENTS.md).
PX4_MAIN = {"MANUAL": 1, "ALTCTL": 2, "POSCTL": 3, "AUTO": 4, "ACRO": 5, "OFFBOARD": 6, "STABILIZED": 7}
PX4_AUTO_SUB = {"READY": 1, "TAKEOFF": 2, "LOITER": 3, "MISSION": 4, "RTL": 5, "LAND": 6}

NAN = float("nan")
INF = float("inf")


class VehicleDied(AssertionError):
    """The quadsitl process ended while a test still needed it."""


class Vehicle:
    """One `quadsitl run` process with explicit links, killed on `stop()`."""

    def __init__(self, links: Iterable[str], speedup: float = 10.0, sysid: Optional[int] = None,
                 home: Optional[tuple] = HOME, extra: Iterable[str] = (), log_dir: Optional[Path] = None):
        self.speedup = float(speedup)
        self.sysid = 1 if sysid is None else int(sysid)
        args = [quadsitl_bin(), "run", "--speedup", repr(self.speedup)]
        for link in links:
            args += ["--link", link]
        if sysid is not None:
            args += ["--sysid", str(sysid)]
        if home is not None:
            args += ["--home", "%.7f,%.7f,%.2f" % home]
        args += list(extra)
        self.args = args
        log_dir = Path(log_dir) if log_dir else Path(tempfile.mkdtemp(prefix="quadsitl-"))
        self.stderr_path = log_dir / "quadsitl.stderr"
        self.stdout_path = log_dir / "quadsitl.stdout"
        self.proc: Optional[subprocess.Popen] = None
        self.stopped = False
        self.reported = False  # a death already raised as VehicleDied

    def start(self) -> "Vehicle":
        if not os.access(self.args[0], os.X_OK):
            raise VehicleDied("quadsitl binary not found at %s: run `cargo build --release` or set "
                              "QUADSITL_BIN" % self.args[0])
        self._err = open(self.stderr_path, "wb")
        self._out = open(self.stdout_path, "wb")
        self.proc = subprocess.Popen(self.args, stdout=self._out, stderr=self._err,
                                     stdin=subprocess.DEVNULL)
        return self

    def stderr_tail(self, n_chars: int = 4000) -> str:
        try:
            text = self.stderr_path.read_text(errors="replace")
        except OSError:
            return "<no stderr>"
        return text[-n_chars:]

    def alive(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def check_alive(self) -> None:
        """Raise VehicleDied (with its stderr) if the process has ended."""
        if self.proc is not None and not self.stopped and self.proc.poll() is not None:
            self.reported = True
            raise VehicleDied("quadsitl exited with code %s\ncommand: %s\n--- stderr ---\n%s"
                              % (self.proc.returncode, " ".join(self.args), self.stderr_tail()))

    def stop(self, timeout_s: float = 10.0) -> Optional[int]:
        """SIGTERM, wait, SIGKILL if needed. Returns the exit code."""
        if self.proc is None:
            return None
        self.stopped = True
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout_s)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)
        for f in (self._err, self._out):
            f.close()
        return self.proc.returncode

    def wall_s(self, sim_s: float, slack_s: float = 10.0) -> float:
        """Wall-clock bound for something that takes `sim_s` simulated seconds."""
        return sim_s / max(self.speedup, 1e-3) * 3.0 + slack_s


# --------------------------------------------------------------------------------------
# pymavlink client
# --------------------------------------------------------------------------------------


def bytewise_int_to_float(value: int) -> float:
    """PX4's INT32 parameter encoding: the int's bytes reinterpreted as a float."""
    return struct.unpack("<f", struct.pack("<i", int(value)))[0]


def bytewise_float_to_int(value: float) -> int:
    return struct.unpack("<i", struct.pack("<f", value))[0]


def px4_mode_name(hb) -> str:
    return mavutil.interpret_px4_mode(hb.base_mode, hb.custom_mode)


def distance_m(lat1, lon1, lat2, lon2) -> float:
    """Horizontal distance (equirectangular; metres accuracy is ample for tests)."""
    r = 6378137.0
    dn = math.radians(lat2 - lat1) * r
    de = math.radians(lon2 - lon1) * r * math.cos(math.radians((lat1 + lat2) / 2))
    return math.hypot(dn, de)


def offset_deg(lat, lon, north_m, east_m):
    """(lat, lon) moved by north_m / east_m metres."""
    r = 6378137.0
    return (lat + math.degrees(north_m / r),
            lon + math.degrees(east_m / (r * math.cos(math.radians(lat)))))


# Reply messages that carry the client they are for in target_system.
_ADDRESSED = {"COMMAND_ACK", "MISSION_ACK", "MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_COUNT",
              "MISSION_ITEM", "MISSION_ITEM_INT", "FILE_TRANSFER_PROTOCOL"}


class MavClient:
    """A pymavlink connection to one test vehicle, plus bounded waits.

    Every received message goes through `_pump`, which keeps the latest simulated time
    (`sim_ms`, from any message with `time_boot_ms`), the STATUSTEXTs and the latest
    message of each type, so that waiting for one message never loses another.
    """

    def __init__(self, port: int, source_system: int = 255, vehicle: Optional[Vehicle] = None):
        self.conn = mavutil.mavlink_connection("udpin:127.0.0.1:%d" % port, source_system=source_system)
        # Large receive buffer: at high speedup the vehicle sends thousands of messages
        # per wall second.
        try:
            self.conn.port.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 8 * 1024 * 1024)
        except OSError:
            pass
        self.vehicle = vehicle
        self.source_system = source_system
        self.sysid: Optional[int] = vehicle.sysid if vehicle else None
        self.sim_ms: int = 0
        self.statustexts: list = []  # (sim_ms, severity, text)
        self.statustext_chunks: list = []  # (id, chunk_seq, text): MAVLink 2 chunking fields
        self.last: dict = {}
        self.heartbeat_count = 0

    # -- receiving ---------------------------------------------------------------------

    def _check(self):
        if self.vehicle is not None:
            self.vehicle.check_alive()

    def _pump(self, timeout_s: float):
        m = self.conn.recv_match(blocking=True, timeout=timeout_s)
        if m is None:
            return None
        if m.get_type() == "BAD_DATA":
            return None
        if self.sysid is not None and m.get_srcSystem() != self.sysid:
            return None
        # Replies addressed to another client (the vehicle may send them on every link).
        if getattr(m, "target_system", 0) not in (0, self.source_system) and m.get_type() in _ADDRESSED:
            return None
        t = getattr(m, "time_boot_ms", None)
        if isinstance(t, int) and t > self.sim_ms:
            self.sim_ms = t
        mtype = m.get_type()
        self.last[mtype] = m
        if mtype == "STATUSTEXT":
            self.statustexts.append((self.sim_ms, m.severity, m.text))
            self.statustext_chunks.append((m.id, m.chunk_seq, m.text))
        elif mtype == "HEARTBEAT" and m.get_srcComponent() == 1:
            self.heartbeat_count += 1
        return m

    def recv(self, types, timeout_s: float, cond: Optional[Callable] = None, what: str = ""):
        """Next message of `types` (str or list) satisfying `cond`, within `timeout_s` wall."""
        if isinstance(types, str):
            types = [types]
        deadline = time.monotonic() + timeout_s
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                self._check()
                raise AssertionError("timed out after %.1f s wall waiting for %s %s (sim t=%.2f s)%s"
                                     % (timeout_s, "/".join(types), what, self.sim_ms / 1000.0,
                                        self._stderr_hint()))
            m = self._pump(min(left, 0.25))
            if m is None:
                self._check()
                continue
            if m.get_type() in types and (cond is None or cond(m)):
                return m

    def wait_statustext(self, since: int, timeout_s: float = 5.0, cond: Optional[Callable] = None,
                        what: str = "") -> str:
        """A STATUSTEXT received after the first `since` ones (it may already have been
        pumped while waiting for something else, e.g. before a PARAM_VALUE echo)."""
        ok = (lambda text: True) if cond is None else cond
        for _, _, text in self.statustexts[since:]:
            if ok(text):
                return text
        m = self.recv("STATUSTEXT", timeout_s, cond=lambda m: ok(m.text), what=what)
        return m.text

    def try_recv(self, types, timeout_s: float, cond: Optional[Callable] = None):
        try:
            return self.recv(types, timeout_s, cond)
        except VehicleDied:
            raise
        except AssertionError:
            return None

    def _stderr_hint(self) -> str:
        if self.vehicle is None:
            return ""
        return "\n--- quadsitl stderr (tail) ---\n" + self.vehicle.stderr_tail(2000)

    def wall(self, sim_s: float, slack_s: float = 10.0) -> float:
        if self.vehicle is None:
            return sim_s * 3.0 + slack_s
        return self.vehicle.wall_s(sim_s, slack_s)

    def wait_sim(self, sim_s: float) -> None:
        """Let `sim_s` simulated seconds pass (measured on time_boot_ms)."""
        start = self.sim_ms
        self.recv(["ATTITUDE", "GLOBAL_POSITION_INT", "LOCAL_POSITION_NED", "SYS_STATUS",
                   "HIGHRES_IMU", "ALTITUDE", "SYSTEM_TIME", "HEARTBEAT"],
                  self.wall(sim_s),
                  cond=lambda m: self.sim_ms - start >= sim_s * 1000.0,
                  what="for %.1f s of simulated time" % sim_s)

    def collect(self, sim_s: float, types=None) -> list:
        """All messages (of `types`, or all) received during the next `sim_s` sim seconds."""
        # Refresh the simulated clock first: messages read by pymavlink directly (e.g. its
        # own wait_heartbeat) did not update it, and a stale start would shorten the window.
        self._pump(self.wall(0.2))
        start = self.sim_ms
        out = []
        deadline = time.monotonic() + self.wall(sim_s)
        if isinstance(types, str):
            types = [types]
        while self.sim_ms - start < sim_s * 1000.0:
            if time.monotonic() > deadline:
                self._check()
                raise AssertionError("simulated time did not advance by %.1f s%s" % (sim_s, self._stderr_hint()))
            m = self._pump(0.25)
            if m is None:
                self._check()
                continue
            if types is None or m.get_type() in types:
                out.append(m)
        return out

    # -- connecting --------------------------------------------------------------------

    def wait_heartbeat(self, timeout_s: float = 20.0):
        """pymavlink's wait_heartbeat, bounded, locking onto component 1 of our vehicle."""
        hb = self.recv("HEARTBEAT", timeout_s, cond=lambda m: m.get_srcComponent() == 1)
        self.conn.target_system = hb.get_srcSystem()
        self.conn.target_component = 0  # what pymavlink scripts leave it at
        self.sysid = hb.get_srcSystem()
        return hb

    def wait_ready(self, timeout_sim_s: float = 60.0):
        """Heartbeat, then SYS_STATUS says pre-arm checks pass and GPS is healthy."""
        self.wait_heartbeat(self.wall(10.0))
        prearm = mavlink.MAV_SYS_STATUS_PREARM_CHECK
        gps = mavlink.MAV_SYS_STATUS_SENSOR_GPS
        self.recv("SYS_STATUS", self.wall(timeout_sim_s),
                  cond=lambda m: (m.onboard_control_sensors_health & (prearm | gps)) == (prearm | gps),
                  what="with PREARM_CHECK and GPS healthy")
        self.recv("GPS_RAW_INT", self.wall(timeout_sim_s), cond=lambda m: m.fix_type >= 3,
                  what="with a 3D fix")
        return self.request_message(mavlink.MAVLINK_MSG_ID_HOME_POSITION, "HOME_POSITION")

    # -- sending -----------------------------------------------------------------------

    @property
    def target(self) -> int:
        return self.conn.target_system

    def command_long(self, cmd: int, p1=0.0, p2=0.0, p3=0.0, p4=0.0, p5=0.0, p6=0.0, p7=0.0,
                     target_system: Optional[int] = None, confirmation: int = 0,
                     timeout_s: float = 5.0, expect_ack: bool = True):
        """Send COMMAND_LONG once and return its COMMAND_ACK (or None)."""
        ts = self.target if target_system is None else target_system
        self.conn.mav.command_long_send(ts, 0, cmd, confirmation, p1, p2, p3, p4, p5, p6, p7)
        if not expect_ack:
            return None
        return self.recv("COMMAND_ACK", timeout_s, cond=lambda m: m.command == cmd,
                         what="for command %d" % cmd)

    def command_int(self, cmd: int, frame: int, p1=0.0, p2=0.0, p3=0.0, p4=0.0, x=0, y=0, z=0.0,
                    timeout_s: float = 5.0):
        self.conn.mav.command_int_send(self.target, 0, frame, cmd, 0, 0, p1, p2, p3, p4, x, y, z)
        return self.recv("COMMAND_ACK", timeout_s, cond=lambda m: m.command == cmd,
                         what="for command %d" % cmd)

    def request_message(self, msg_id: int, msg_type: str, timeout_s: float = 5.0):
        """MAV_CMD_REQUEST_MESSAGE; returns the requested message (ACK must be ACCEPTED)."""
        self.conn.mav.command_long_send(self.target, 0, mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                                        msg_id, 0, 0, 0, 0, 0, 0)
        got = {}

        def cond(m):
            if m.get_type() == "COMMAND_ACK" and m.command == mavlink.MAV_CMD_REQUEST_MESSAGE:
                got["ack"] = m
            elif m.get_type() == msg_type:
                got["msg"] = m
            return "ack" in got and "msg" in got

        self.recv(["COMMAND_ACK", msg_type], timeout_s, cond=cond, what="after REQUEST_MESSAGE")
        assert got["ack"].result == mavlink.MAV_RESULT_ACCEPTED, got["ack"]
        return got["msg"]

    def arm(self):
        ack = self.command_long(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        assert ack.result == mavlink.MAV_RESULT_ACCEPTED, "arm refused: %s; statustexts %s" % (ack, self.statustexts[-5:])
        self.wait_armed(True)

    def wait_armed(self, armed: bool, sim_s: float = 5.0):
        flag = mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        return self.recv("HEARTBEAT", self.wall(sim_s),
                         cond=lambda m: m.get_srcComponent() == 1 and bool(m.base_mode & flag) == armed,
                         what="armed=%s" % armed)

    def wait_mode(self, name: str, sim_s: float = 10.0):
        return self.recv("HEARTBEAT", self.wall(sim_s),
                         cond=lambda m: m.get_srcComponent() == 1 and px4_mode_name(m) == name,
                         what="in mode %s" % name)

    def set_mode(self, name: str):
        """pymavlink's own set_mode (PX4 table), then the ACK and the heartbeat."""
        self.conn.set_mode(name)
        ack = self.recv("COMMAND_ACK", 5.0, cond=lambda m: m.command == mavlink.MAV_CMD_DO_SET_MODE)
        assert ack.result == mavlink.MAV_RESULT_ACCEPTED, "set_mode %s refused: %s %s" % (name, ack, self.statustexts[-3:])
        return self.wait_mode(name)

    def wait_landed_state(self, state: int, sim_s: float):
        return self.recv("EXTENDED_SYS_STATE", self.wall(sim_s), cond=lambda m: m.landed_state == state,
                         what="landed_state=%d" % state)

    def wait_rel_alt(self, alt_m: float, tol_m: float, sim_s: float):
        return self.recv("GLOBAL_POSITION_INT", self.wall(sim_s),
                         cond=lambda m: abs(m.relative_alt / 1000.0 - alt_m) <= tol_m,
                         what="relative_alt %.1f±%.1f m" % (alt_m, tol_m))

    def position(self):
        return self.recv("GLOBAL_POSITION_INT", self.wall(2.0))

    # -- parameters ----------------------------------------------------------------------

    def param_read(self, name: str, timeout_s: float = 5.0):
        self.conn.mav.param_request_read_send(self.target, 0, name.encode(), -1)
        return self.recv("PARAM_VALUE", timeout_s, cond=lambda m: m.param_id == name,
                         what="for %s" % name)

    def param_set(self, name: str, value: float, ptype: int = mavlink.MAV_PARAM_TYPE_REAL32,
                  timeout_s: float = 5.0):
        """PARAM_SET and the PARAM_VALUE echo (whatever value it carries)."""
        self.conn.mav.param_set_send(self.target, 0, name.encode(), value, ptype)
        return self.recv("PARAM_VALUE", timeout_s, cond=lambda m: m.param_id == name,
                         what="echo for %s" % name)

    # -- missions ------------------------------------------------------------------------

    def upload(self, items: list, timeout_s: float = 15.0):
        """Upload MISSION_ITEM / MISSION_ITEM_INT messages the way MAVWPLoader scripts do.

        `items` are pymavlink message objects (seq 0..n-1, PX4 numbering: no home row).
        The vehicle may request with MISSION_REQUEST_INT or MISSION_REQUEST; we answer
        with the stored form. Returns the final MISSION_ACK.
        """
        from pymavlink import mavwp

        wp = mavwp.MAVWPLoader(target_system=self.target, target_component=0)
        for it in items:
            it.target_system = self.target
            it.target_component = 0
            wp.add(it)
        self.conn.mav.mission_count_send(self.target, 0, wp.count(), mavlink.MAV_MISSION_TYPE_MISSION)
        deadline = time.monotonic() + timeout_s
        while True:
            m = self.recv(["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"],
                          max(0.1, deadline - time.monotonic()), what="during upload")
            if m.get_type() == "MISSION_ACK":
                return m
            assert 0 <= m.seq < wp.count(), "vehicle requested seq %d of %d" % (m.seq, wp.count())
            self.conn.mav.send(wp.wp(m.seq))

    def download(self, timeout_s: float = 15.0) -> list:
        """MISSION_REQUEST_LIST → MISSION_COUNT → MISSION_REQUEST_INT each → MISSION_ACK."""
        self.conn.mav.mission_request_list_send(self.target, 0, mavlink.MAV_MISSION_TYPE_MISSION)
        cnt = self.recv("MISSION_COUNT", timeout_s)
        items = []
        for seq in range(cnt.count):
            for attempt in range(3):
                self.conn.mav.mission_request_int_send(self.target, 0, seq, mavlink.MAV_MISSION_TYPE_MISSION)
                it = self.try_recv("MISSION_ITEM_INT", 2.0, cond=lambda m, s=seq: m.seq == s)
                if it is not None:
                    break
            assert it is not None, "no MISSION_ITEM_INT %d in download" % seq
            items.append(it)
        self.conn.mav.mission_ack_send(self.target, 0, mavlink.MAV_MISSION_ACCEPTED, mavlink.MAV_MISSION_TYPE_MISSION)
        return items

    def close(self):
        try:
            self.conn.close()
        except Exception:
            pass


def mission_item_int(seq, cmd, lat=0.0, lon=0.0, alt=0.0, p1=0.0, p2=0.0, p3=0.0, p4=0.0,
                     frame=mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT):
    return mavlink.MAVLink_mission_item_int_message(
        0, 0, seq, frame, cmd, 0, 1, p1, p2, p3, p4,
        int(round(lat * 1e7)), int(round(lon * 1e7)), alt, mavlink.MAV_MISSION_TYPE_MISSION)


def mission_item_float(seq, cmd, lat=0.0, lon=0.0, alt=0.0, p1=0.0, p2=0.0, p3=0.0, p4=0.0,
                       frame=mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT):
    return mavlink.MAVLink_mission_item_message(
        0, 0, seq, frame, cmd, 0, 1, p1, p2, p3, p4, lat, lon, alt, mavlink.MAV_MISSION_TYPE_MISSION)


def run_example(script: str, args: list, timeout_s: float) -> subprocess.CompletedProcess:
    """Run examples/<script> with the test venv's python; capture its output."""
    return subprocess.run([sys.executable, str(EXAMPLES / script), *args], capture_output=True,
                          text=True, timeout=timeout_s)
