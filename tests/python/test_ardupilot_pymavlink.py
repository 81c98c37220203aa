"""`--autopilot ardupilot` driven the way ArduPilot's pymavlink tutorials do, over TCP
(`tcp:127.0.0.1:PORT`, a free port standing in for SITL's 5760): identity and
`mode_mapping()`, `set_mode('GUIDED')`, `arducopter_arm()`, NAV_TAKEOFF with a relative
altitude, SET_POSITION_TARGET_GLOBAL_INT / _LOCAL_NED, refusals with their texts, a
mission with item 0 = home flown in AUTO, RTL and LAND, and ArduCopter-named parameters
sent C-cast. All waits are on the simulated clock (vehicle at --speedup 40)."""

import math
import socket
import time

import pytest

import harness
from harness import mavlink, mavutil

SPEEDUP = 40.0


def free_tcp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class TcpClient(harness.MavClient):
    """harness.MavClient over pymavlink's `tcp:` connection (a TCP client)."""

    def __init__(self, port: int, vehicle):
        deadline = time.monotonic() + 10
        while True:
            try:
                self.conn = mavutil.mavlink_connection("tcp:127.0.0.1:%d" % port, source_system=255,
                                                       retries=0)
                break
            except (ConnectionRefusedError, OSError):
                vehicle.check_alive()
                assert time.monotonic() < deadline, "vehicle never listened on TCP %d" % port
                time.sleep(0.1)
        self.vehicle = vehicle
        self.source_system = 255
        self.sysid = vehicle.sysid
        self.sim_ms = 0
        self.statustexts = []
        self.statustext_chunks = []
        self.last = {}
        self.heartbeat_count = 0

    def mode(self, hb) -> str:
        return mavutil.mode_string_v10(hb)

    def wait_ap_mode(self, name: str, sim_s: float = 10.0):
        return self.recv("HEARTBEAT", self.wall(sim_s),
                         cond=lambda m: m.get_srcComponent() == 1 and self.mode(m) == name,
                         what="in mode %s" % name)

    def ap_set_mode(self, name: str):
        """pymavlink's own set_mode(name) (ArduPilot table), its ACK."""
        self.conn.set_mode(name)
        return self.recv("COMMAND_ACK", 5.0, cond=lambda m: m.command == mavlink.MAV_CMD_DO_SET_MODE)


@pytest.fixture
def ap(quadsitl):
    clients = []

    def start():
        port = free_tcp_port()
        v = quadsitl(["tcpin:127.0.0.1:%d" % port], speedup=SPEEDUP,
                     extra=["--autopilot", "ardupilot"])
        c = TcpClient(port, v)
        clients.append(c)
        hb = c.wait_heartbeat(c.wall(5))
        # ArduPilot sends little until asked: ask for everything at 10 Hz, as MAVProxy does.
        c.conn.mav.request_data_stream_send(c.target, 0, mavlink.MAV_DATA_STREAM_ALL, 10, 1)
        return c, hb

    yield start
    for c in clients:
        c.close()


def wait_ready(c):
    c.recv("GPS_RAW_INT", c.wall(30), cond=lambda m: m.fix_type >= 3, what="3D fix")
    c.recv("GLOBAL_POSITION_INT", c.wall(5))


def ready_home(c):
    """Wait for a 3D fix; the vehicle's home (HOME_POSITION) and its lat, lon [deg]."""
    wait_ready(c)
    home = c.request_message(mavlink.MAVLINK_MSG_ID_HOME_POSITION, "HOME_POSITION")
    return home, home.latitude / 1e7, home.longitude / 1e7


def takeoff(c, alt_m=10.0):
    ack = c.ap_set_mode("GUIDED")
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED, c.statustexts[-3:]
    c.wait_ap_mode("GUIDED")
    c.conn.arducopter_arm()
    ack = c.recv("COMMAND_ACK", 5, cond=lambda m: m.command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED, c.statustexts[-3:]
    c.wait_armed(True)
    ack = c.command_long(mavlink.MAV_CMD_NAV_TAKEOFF, p7=alt_m)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED, c.statustexts[-3:]
    c.wait_rel_alt(alt_m, 0.5, sim_s=30)


@pytest.mark.timeout(120)
def test_identity_modes_refusals_and_params(ap):
    c, hb = ap()
    assert hb.autopilot == mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA
    assert hb.type == mavlink.MAV_TYPE_QUADROTOR
    mapping = c.conn.mode_mapping()
    assert mapping["GUIDED"] == 4 and mapping["AUTO"] == 3 and mapping["LOITER"] == 5
    assert c.conn.flightmode in mapping, c.conn.flightmode
    wait_ready(c)
    v = c.request_message(mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION, "AUTOPILOT_VERSION")
    assert v.flight_sw_version >> 24 == 4
    assert v.capabilities & mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
    assert not v.capabilities & mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE

    # A mode this vehicle does not have, and AUTO without a mission: refused with a reason.
    n = len(c.statustexts)
    ack = c.ap_set_mode("ACRO")
    assert ack.result == mavlink.MAV_RESULT_UNSUPPORTED
    assert "ACRO" in c.wait_statustext(n)
    n = len(c.statustexts)
    ack = c.ap_set_mode("AUTO")
    assert ack.result == mavlink.MAV_RESULT_DENIED
    assert "Mode change to AUTO failed" in c.wait_statustext(n)
    # Arming in RTL is not ArduCopter's way.
    assert c.ap_set_mode("RTL").result == mavlink.MAV_RESULT_ACCEPTED
    c.wait_ap_mode("RTL")
    n = len(c.statustexts)
    c.conn.arducopter_arm()
    ack = c.recv("COMMAND_ACK", 5, cond=lambda m: m.command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM)
    assert ack.result == mavlink.MAV_RESULT_FAILED
    assert c.wait_statustext(n) == "Arm: Mode not armable"
    # Takeoff outside GUIDED fails.
    ack = c.command_long(mavlink.MAV_CMD_NAV_TAKEOFF, p7=10)
    assert ack.result == mavlink.MAV_RESULT_FAILED

    # Parameters: ArduCopter names, units and types, values C-cast.
    p = c.param_read("WPNAV_SPEED")
    assert p.param_type == mavlink.MAV_PARAM_TYPE_REAL32 and p.param_value == pytest.approx(1000.0)
    p = c.param_read("ANGLE_MAX")
    assert p.param_type == mavlink.MAV_PARAM_TYPE_INT16 and p.param_value == 4500.0
    p = c.param_set("WPNAV_SPEED", 500.0)
    assert p.param_value == pytest.approx(500.0)
    p = c.param_set("RTL_ALT", 2000.0, mavlink.MAV_PARAM_TYPE_INT32)
    assert p.param_value == 2000.0
    n = len(c.statustexts)
    p = c.param_set("FRAME_CLASS", 2.0, mavlink.MAV_PARAM_TYPE_INT8)
    assert p.param_value == 1.0, "read-only: stays a quad"
    assert "FRAME_CLASS" in c.wait_statustext(n)
    # A parameter PX4 has but ArduCopter does not is not served under its PX4 name.
    c.conn.mav.param_request_read_send(c.target, 0, b"MPC_XY_CRUISE", -1)
    assert c.try_recv("PARAM_VALUE", 1.0, cond=lambda m: m.param_id == "MPC_XY_CRUISE") is None


@pytest.mark.timeout(120)
def test_guided_takeoff_position_targets_then_rtl(ap):
    c, _ = ap()
    wait_ready(c)
    takeoff(c, 10.0)
    c.wait_ap_mode("GUIDED")  # still GUIDED after the climb
    home = c.position()
    # SET_POSITION_TARGET_GLOBAL_INT, relative altitude, position only: 25 m north, 15 m up.
    lat, lon = harness.offset_deg(home.lat / 1e7, home.lon / 1e7, 25.0, 0.0)
    mask = 0b0000110111111000  # use position only
    c.conn.mav.set_position_target_global_int_send(
        0, c.target, 0, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mask,
        int(lat * 1e7), int(lon * 1e7), 15.0, 0, 0, 0, 0, 0, 0, 0, 0)

    def near(m, lat, lon, alt):
        return (harness.distance_m(m.lat / 1e7, m.lon / 1e7, lat, lon) < 1.5
                and abs(m.relative_alt / 1000.0 - alt) < 1.0)

    c.recv("GLOBAL_POSITION_INT", c.wall(40), cond=lambda m: near(m, lat, lon, 15.0),
           what="at the global target")
    # One target, no stream: the vehicle stays there (ArduPilot's position targets persist).
    c.wait_sim(3.0)
    assert near(c.position(), lat, lon, 15.0)
    # SET_POSITION_TARGET_LOCAL_NED, LOCAL_OFFSET_NED: 10 m east of where it is.
    c.conn.mav.set_position_target_local_ned_send(
        0, c.target, 0, mavlink.MAV_FRAME_LOCAL_OFFSET_NED, mask, 0.0, 10.0, 0.0, 0, 0, 0, 0, 0, 0, 0, 0)
    lat2, lon2 = harness.offset_deg(lat, lon, 0.0, 10.0)
    c.recv("GLOBAL_POSITION_INT", c.wall(30), cond=lambda m: near(m, lat2, lon2, 15.0),
           what="at the local offset target")
    hb = c.wait_ap_mode("GUIDED")
    assert hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    # CONDITION_YAW to 90 deg absolute.
    ack = c.command_long(mavlink.MAV_CMD_CONDITION_YAW, 90.0, 30.0, 1.0, 0.0)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED, c.statustexts[-3:]
    c.recv("ATTITUDE", c.wall(20), cond=lambda m: abs(math.degrees(m.yaw) - 90.0) < 5.0,
           what="yaw 90 deg")
    # RTL: returns, lands, disarms; ArduPilot reports RTL throughout the descent.
    assert c.ap_set_mode("RTL").result == mavlink.MAV_RESULT_ACCEPTED
    c.wait_ap_mode("RTL")
    c.wait_armed(False, sim_s=120)
    end = c.position()
    assert harness.distance_m(end.lat / 1e7, end.lon / 1e7, home.lat / 1e7, home.lon / 1e7) < 2.0
    assert abs(end.relative_alt) < 500


@pytest.mark.timeout(120)
def test_mission_with_home_item_in_auto_then_land(ap):
    c, _ = ap()
    home, hlat, hlon = ready_home(c)
    north = harness.offset_deg(hlat, hlon, 30.0, 0.0)
    rel = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    items = [
        # Item 0: what ArduPilot GCSs put there (home); the vehicle writes its own.
        harness.mission_item_int(0, mavlink.MAV_CMD_NAV_WAYPOINT, 1.0, 2.0, 3.0,
                                 frame=mavlink.MAV_FRAME_GLOBAL_INT),
        harness.mission_item_int(1, mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 8.0, frame=rel),
        harness.mission_item_int(2, mavlink.MAV_CMD_NAV_WAYPOINT, north[0], north[1], 8.0, frame=rel),
        harness.mission_item_int(3, mavlink.MAV_CMD_NAV_WAYPOINT, hlat, hlon, 8.0, frame=rel),
        harness.mission_item_int(4, mavlink.MAV_CMD_NAV_LAND, hlat, hlon, 0.0, frame=rel),
    ]
    ack = c.upload(items)
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED, c.statustexts[-3:]
    got = c.download()
    assert len(got) == 5
    assert (got[0].x, got[0].y) == (home.latitude, home.longitude), "item 0 is the vehicle's home"
    assert got[1].command == mavlink.MAV_CMD_NAV_TAKEOFF and got[4].command == mavlink.MAV_CMD_NAV_LAND
    # Legacy float MISSION_REQUEST is served too.
    c.conn.mav.mission_request_send(c.target, 0, 2, mavlink.MAV_MISSION_TYPE_MISSION)
    it = c.recv("MISSION_ITEM", 5, cond=lambda m: m.seq == 2)
    assert abs(it.x - north[0]) < 1e-5
    # The ArduPilot way: arm in GUIDED, AUTO, MISSION_START from the ground.
    assert c.ap_set_mode("GUIDED").result == mavlink.MAV_RESULT_ACCEPTED
    c.wait_ap_mode("GUIDED")
    c.arm()
    assert c.ap_set_mode("AUTO").result == mavlink.MAV_RESULT_ACCEPTED
    ack = c.command_long(mavlink.MAV_CMD_MISSION_START)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED, c.statustexts[-3:]
    c.wait_ap_mode("AUTO")
    reached = []
    cur = []
    deadline = time.monotonic() + c.wall(150)
    while 3 not in reached:
        assert time.monotonic() < deadline, "reached %s, current %s" % (reached, cur[-5:])
        m = c.recv(["MISSION_ITEM_REACHED", "MISSION_CURRENT"], c.wall(60))
        if m.get_type() == "MISSION_ITEM_REACHED":
            reached.append(m.seq)
        else:
            cur.append(m.seq)
            assert m.total == 5, "total counts home"
    assert reached[:3] == [1, 2, 3], reached
    assert 0 not in cur, "home is never the current item"
    c.wait_armed(False, sim_s=90)
    end = c.position()
    assert harness.distance_m(end.lat / 1e7, end.lon / 1e7, hlat, hlon) < 2.0


@pytest.mark.timeout(90)
def test_land_command_in_guided(ap):
    c, _ = ap()
    wait_ready(c)
    takeoff(c, 6.0)
    assert c.ap_set_mode("LAND").result == mavlink.MAV_RESULT_ACCEPTED
    c.wait_ap_mode("LAND")
    c.wait_armed(False, sim_s=60)
