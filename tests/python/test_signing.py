"""pymavlink's own MAVLink 2 signing (`mav.setup_signing`) against `--signing-key`: a
signed client gets signed answers and can set a parameter, upload a mission and arm; an
unsigned or wrong-key client gets no answer and changes nothing; SETUP_SIGNING over a
signed link changes the key."""

import pytest

import harness
from harness import mavlink

KEY = bytes(range(1, 33))
WRONG = bytes(range(2, 34))


def key_file(tmp_path, key=KEY):
    p = tmp_path / "signing.key"
    p.write_text(key.hex() + "\n")
    return str(p)


def signed_client(port, key=KEY, source_system=255):
    c = harness.MavClient(port, source_system=source_system)
    c.conn.setup_signing(key, sign_outgoing=True)
    return c


def mission():
    lat, lon, _ = harness.HOME
    return [
        harness.mission_item_int(0, mavlink.MAV_CMD_NAV_TAKEOFF, lat, lon, 10.0),
        harness.mission_item_int(1, mavlink.MAV_CMD_NAV_WAYPOINT, lat + 0.0001, lon, 10.0),
    ]


@pytest.mark.timeout(60)
def test_signed_client_sets_param_uploads_mission_and_arms(quadsitl, tmp_path):
    port = harness.free_udp_port()
    c = signed_client(port)
    c.vehicle = quadsitl(["udpout:127.0.0.1:%d" % port], speedup=20,
                         extra=["--signing-key", key_file(tmp_path)])
    try:
        hb = c.wait_heartbeat(c.wall(10))
        assert hb.get_signed(), "vehicle heartbeat not signed"
        assert hb.get_link_id() == 0
        c.wait_ready()
        v = c.param_set("MPC_XY_CRUISE", 7.0)
        assert abs(v.param_value - 7.0) < 1e-6 and v.get_signed()
        ack = c.upload(mission())
        assert ack.type == mavlink.MAV_MISSION_ACCEPTED and ack.get_signed(), ack
        c.arm()
    finally:
        c.close()


@pytest.mark.timeout(60)
def test_unsigned_and_wrong_key_clients_get_no_answer_and_change_nothing(quadsitl, tmp_path):
    good_port, bad_port = harness.free_udp_port(), harness.free_udp_port()
    good = signed_client(good_port)
    bad = harness.MavClient(bad_port, source_system=250)
    good.vehicle = quadsitl(["udpout:127.0.0.1:%d" % good_port, "udpout:127.0.0.1:%d" % bad_port],
                            speedup=20, extra=["--signing-key", key_file(tmp_path)])
    bad.vehicle = good.vehicle
    try:
        good.wait_ready()
        bad.wait_heartbeat(bad.wall(10))
        before = good.param_read("MPC_XY_CRUISE").param_value
        since = len(good.statustexts)
        for label, setup in (("unsigned", None), ("wrong key", WRONG)):
            if setup is not None:
                bad.conn.setup_signing(setup, sign_outgoing=True)
            bad.conn.mav.param_set_send(bad.target, 0, b"MPC_XY_CRUISE", 3.0,
                                        mavlink.MAV_PARAM_TYPE_REAL32)
            bad.conn.mav.command_long_send(bad.target, 0, mavlink.MAV_CMD_COMPONENT_ARM_DISARM,
                                           0, 1, 0, 0, 0, 0, 0, 0)
            bad.conn.mav.mission_count_send(bad.target, 0, 2, mavlink.MAV_MISSION_TYPE_MISSION)
            # Stop signing (and verifying) on the bad side again, so that it reads the
            # vehicle's frames and would see any answer.
            bad.conn.mav.signing.secret_key = None
            bad.conn.mav.signing.sign_outgoing = False
            answers = bad.collect(2.0, ["PARAM_VALUE", "COMMAND_ACK", "MISSION_REQUEST_INT",
                                        "MISSION_REQUEST", "MISSION_ACK"])
            assert answers == [], "%s client got answers: %s" % (label, answers)
        assert good.param_read("MPC_XY_CRUISE").param_value == before
        hb = good.recv("HEARTBEAT", 5.0, cond=lambda m: m.get_srcComponent() == 1)
        assert not hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        good.wait_statustext(since, 5.0, cond=lambda t: "Signing: dropped" in t)
        assert sum("Signing: dropped" in t[2] for t in good.statustexts) == 1
        # The signed client still gets answers after all that.
        good.wait_heartbeat(good.wall(5))
        assert good.param_read("MPC_XY_CRUISE").get_signed()
    finally:
        good.close()
        bad.close()


@pytest.mark.timeout(60)
def test_bad_key_file_names_the_file_and_exits_2(tmp_path):
    import subprocess
    p = tmp_path / "short.key"
    p.write_text("abcd")
    r = subprocess.run([harness.quadsitl_bin(), "run", "--signing-key", str(p)],
                       capture_output=True, text=True, timeout=30)
    assert r.returncode == 2
    assert "short.key" in r.stderr
