"""A MAVSDK (PyPI `mavsdk` 4.x, the native binding's asyncio API) session against one
test vehicle, with bounded waits on telemetry streams.

mavsdk 4.x notes (differences from the old gRPC MAVSDK-Python):
- `from mavsdk.asyncio import Mavsdk, Configuration, ComponentType`; a `Mavsdk` needs a
  `Configuration` (ground station: system id 245), `add_any_connection(url)` returns a
  handle, `first_autopilot(timeout_s)` returns a System or None. No `System()`.
- Plugins are constructed from the system: `ActionAsync(system)`, `TelemetryAsync(system)`.
- Streams are async generators (`telemetry.subscribe_position()`); unsubscribing
  happens when the generator is closed, so we always wrap them in `aclosing`.
- Connection URLs: `udpin://0.0.0.0:PORT` listens, `udpout://HOST:PORT` sends first.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import time

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.mavlink_direct import MavlinkDirectAsync
from mavsdk.asyncio.plugins.mission import MissionAsync
from mavsdk.asyncio.plugins.offboard import OffboardAsync
from mavsdk.asyncio.plugins.param import ParamAsync
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

import harness


class Drone:
    """`async with Drone(quadsitl, speedup)`: a vehicle on a free port and a MAVSDK session."""

    def __init__(self, quadsitl, speedup: float = 10.0, **vehicle_kw):
        self._start_vehicle = quadsitl
        self.speedup = speedup
        self.vehicle_kw = vehicle_kw
        self.vehicle = None

    async def __aenter__(self):
        port = harness.free_udp_port()
        cfg = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
        self.mavsdk = Mavsdk(cfg)
        # Listen first, then start the vehicle that sends to us.
        await self.mavsdk.add_any_connection("udpin://0.0.0.0:%d" % port)
        self.vehicle = self._start_vehicle(["udpout:127.0.0.1:%d" % port], speedup=self.speedup,
                                           **self.vehicle_kw)
        deadline = time.monotonic() + self.wall(10.0)
        self.system = None
        while self.system is None:
            self.vehicle.check_alive()
            if time.monotonic() > deadline:
                raise AssertionError("MAVSDK found no autopilot\n" + self.vehicle.stderr_tail())
            self.system = await self.mavsdk.first_autopilot(timeout_s=0.5)
        self.action = ActionAsync(self.system)
        self.telemetry = TelemetryAsync(self.system)
        self.mission = MissionAsync(self.system)
        self.param = ParamAsync(self.system)
        self.offboard = OffboardAsync(self.system)
        self.direct = MavlinkDirectAsync(self.system)
        return self

    async def __aexit__(self, *exc):
        self.mavsdk.destroy()

    def wall(self, sim_s: float, slack_s: float = 10.0) -> float:
        return sim_s / self.speedup * 3.0 + slack_s

    async def first(self, gen, pred, sim_s: float, what: str):
        """First item of async generator `gen` with pred(item), within wall(sim_s)."""

        async def scan():
            async with contextlib.aclosing(gen) as g:
                async for x in g:
                    if pred(x):
                        return x

        try:
            return await asyncio.wait_for(scan(), self.wall(sim_s))
        except asyncio.TimeoutError:
            self.vehicle.check_alive()
            raise AssertionError("timed out waiting for %s\n--- quadsitl stderr ---\n%s"
                                 % (what, self.vehicle.stderr_tail(2000))) from None

    async def wait_health(self, sim_s: float = 60.0):
        """Global position, home and armable, as MAVSDK examples wait for them."""
        return await self.first(
            self.telemetry.subscribe_health(),
            lambda h: h.is_global_position_ok and h.is_home_position_ok and h.is_armable,
            sim_s, "health: global position, home, armable")

    async def home(self):
        return await self.first(self.telemetry.subscribe_home(), lambda h: True, 10.0, "home")

    async def direct_messages(self, name: str, sim_s: float, stop=None):
        """(wall_time, fields dict) of every `name` message for `sim_s` simulated seconds,
        timed on the messages' own time_boot_ms."""
        out = []

        def enough(msg):
            fields = json.loads(msg.fields_json)
            out.append((time.monotonic(), fields))
            t0 = out[0][1]["time_boot_ms"]
            return fields["time_boot_ms"] - t0 >= sim_s * 1000.0

        await self.first(self.direct.subscribe_message(name), enough, sim_s, "%s for %.1f s" % (name, sim_s))
        return out


def run(coro, timeout_s: float):
    """Run a scenario with an overall wall-clock bound."""
    return asyncio.run(asyncio.wait_for(coro, timeout_s))
