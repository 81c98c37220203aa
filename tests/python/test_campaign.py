"""Campaigns: the Dask driver on a real LocalCluster (2 worker processes) against a
single-machine `quadsitl campaign` of the same 200-run lake spec, read with pandas/pyarrow;
--resume after a shard and after Ctrl-C; spec errors."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

import harness

pd = pytest.importorskip("pandas")
pq = pytest.importorskip("pyarrow.parquet")
pytest.importorskip("dask.distributed")

DRIVER = harness.REPO / "tools" / "campaign_dask.py"
# Columns that measure the host, not the flight.
WALL = ["wall_time_s", "realtime_factor"]

# 200 in CI; QUADSITL_CAMPAIGN_RUNS=N runs fewer on a loaded developer machine.
# physics_hz = 250 (PX4 SITL's lockstep rate): the lake flies in 0.29 CPU-s instead of
# 0.9 s at 1 kHz, so the 2 × 200 runs fit the CI budget; the flight is the same mission,
# completed with the same accuracy (max cross-track 0.75 m vs 0.76 m in a 6 m/s wind).
LAKE_RUNS = int(os.environ.get("QUADSITL_CAMPAIGN_RUNS", "200"))
LAKE_SPEC = """
random_seed = 15
draws = {runs}
timeout_s = 3600
physics_hz = 250
start_time = 1700000000
mission = "{mission}"
[random]
seed = {{ integer = [1, 1000000] }}
wind_speed_m_s = {{ uniform = [0, 8] }}
wind_from_deg = {{ uniform = [0, 360] }}
gust_m_s = {{ uniform = [0, 3] }}
"""

SMOKE_SPEC = """
random_seed = 3
draws = {draws}
timeout_s = 600
mission = "{mission}"
[grid]
wind_speed_m_s = [0, 6]
[random]
seed = {{ integer = [1, 1000] }}
wind_from_deg = {{ uniform = [0, 360] }}
[params]
MPC_XY_CRUISE = 4
"""


def campaign(*args, check=True):
    p = subprocess.run([harness.quadsitl_bin(), "campaign", *map(str, args)],
                       capture_output=True, text=True, timeout=120)
    if check:
        assert p.returncode == 0, p.stderr
    return p


def table(path):
    return pd.read_parquet(path).drop(columns=WALL)


@pytest.mark.timeout(300)
def test_dask_driver_equals_single_machine(tmp_path):
    spec = tmp_path / "lake.toml"
    spec.write_text(LAKE_SPEC.format(runs=LAKE_RUNS, mission=harness.REPO / "missions" / "garasi_lake.waypoints"))
    merged, single = tmp_path / "merged.parquet", tmp_path / "single.parquet"
    p = subprocess.run([sys.executable, str(DRIVER), str(spec), "--out", str(merged),
                        "--local-workers", "2", "--shards", "8", "--quadsitl", harness.quadsitl_bin(),
                        "--summary-json", str(tmp_path / "dask.json")],
                       capture_output=True, text=True, timeout=280)
    assert p.returncode == 0, p.stderr[-4000:]
    assert "runs in 8 shards" in p.stderr
    r = campaign(spec, "--out", single, "--summary-json", tmp_path / "single.json")

    a, b = table(merged), table(single)
    n = LAKE_RUNS
    assert len(a) == n and list(a["run"]) == list(range(n))
    pd.testing.assert_frame_equal(a, b)
    # Every input and figure is there, typed as pandas users expect.
    for col in ["seed", "wind_speed_m_s", "wind_from_deg", "gust_m_s", "outcome", "completed",
                "max_cross_track_m", "max_alt_error_m", "battery_used_pct", "items_reached",
                "waypoint_miss_m", "landing_error_m", "command"]:
        assert col in a.columns, col
    assert a["seed"].dtype == "int64" and a["completed"].dtype == bool
    assert a["wind_speed_m_s"].between(0, 8).all() and a["gust_m_s"].between(0, 3).all()
    assert a["seed"].nunique() > 0.95 * n and a["wind_from_deg"].nunique() == n
    assert set(a["outcome"]) <= {"completed", "failsafe", "crashed", "timed_out", "failed"}
    assert (a["completed"] == (a["outcome"] == "completed")).all()
    assert len(a.loc[0, "items_reached"]) > 5

    # The summary: the same from both, and consistent with the table.
    s = json.loads((tmp_path / "dask.json").read_text())
    assert s == json.loads((tmp_path / "single.json").read_text())
    assert s["runs"] == s["expected_runs"] == n
    assert s["completed"] == int(a["completed"].sum())
    assert abs(s["pass_rate_pct"] - 100.0 * a["completed"].mean()) < 1e-9
    assert s["pass_rate_pct"] > 90.0, s
    worst = a.sort_values(["max_cross_track_m", "run"], ascending=[False, True]).iloc[0]
    w = s["worst_cross_track_m"][0]
    assert (w["run"], w["seed"], w["value"]) == (worst["run"], worst["seed"], worst["max_cross_track_m"])
    assert s["worst_battery_used_pct"][0]["value"] == a["battery_used_pct"].max()
    assert "pass rate:" in r.stdout and w["command"] in r.stdout

    # The summary's command re-flies that run alone, bit for bit.
    cmd = w["command"].split()
    assert cmd[:2] == ["quadsitl", "fly"]
    fly = subprocess.run([harness.quadsitl_bin(), *cmd[1:]], capture_output=True, text=True, timeout=60)
    rep = json.loads(fly.stdout)
    assert rep["max_cross_track_m"] == worst["max_cross_track_m"]
    assert rep["battery_used_pct"] == worst["battery_used_pct"]
    assert rep["sim_time_s"] == worst["sim_time_s"]


@pytest.mark.timeout(90)
def test_resume_after_a_shard_and_after_ctrl_c(tmp_path):
    spec = tmp_path / "smoke.toml"
    spec.write_text(SMOKE_SPEC.format(draws=30, mission=harness.REPO / "missions" / "smoke.waypoints"))
    full, part = tmp_path / "full.parquet", tmp_path / "part.parquet"
    campaign(spec, "--out", full)
    ref = table(full)
    assert len(ref) == 60 and (ref["param_MPC_XY_CRUISE"] == 4.0).all()
    assert set(ref.loc[ref["run"] >= 30, "wind_speed_m_s"]) == {6.0}
    # The row's command carries the parameter override (`fly --param`) and re-flies it.
    cmd = ref.loc[45, "command"].split()
    assert "--param" in cmd and "MPC_XY_CRUISE=4" in cmd
    rep = json.loads(subprocess.run([harness.quadsitl_bin(), *cmd[1:]], capture_output=True,
                                    text=True, timeout=60).stdout)
    assert (rep["sim_time_s"], rep["max_cross_track_m"]) == (ref.loc[45, "sim_time_s"], ref.loc[45, "max_cross_track_m"])
    bad = subprocess.run([harness.quadsitl_bin(), *cmd[1:-1], "MPC_XY_CRUISE=400"], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "MPC_XY_CRUISE" in bad.stderr and "out of range" in bad.stderr, bad.stderr

    # Half the runs, then --resume flies exactly the other half.
    campaign(spec, "--out", part, "--shard", "2/2", "--jobs", "1")
    assert list(table(part)["run"]) == list(range(1, 60, 2))
    r = campaign(spec, "--out", part, "--resume")
    assert "resuming, 30 runs already" in r.stderr
    pd.testing.assert_frame_equal(table(part), ref)

    # Ctrl-C: the finished runs are kept; --resume completes the same table.
    part.unlink()
    p = subprocess.Popen([harness.quadsitl_bin(), "campaign", str(spec), "--out", str(part), "--jobs", "1"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(1.5)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    if p.returncode == 0:
        pytest.skip("the campaign finished before Ctrl-C (machine faster than expected)")
    assert p.returncode == 130, err
    assert "continue with --resume" in err
    kept = table(part)
    assert 0 < len(kept) < 60
    pd.testing.assert_frame_equal(kept.reset_index(drop=True),
                                  ref[ref["run"].isin(kept["run"])].reset_index(drop=True))
    campaign(spec, "--out", part, "--resume")
    pd.testing.assert_frame_equal(table(part), ref)

    # --resume refuses another spec's results.
    spec.write_text(SMOKE_SPEC.format(draws=31, mission=harness.REPO / "missions" / "smoke.waypoints"))
    r = campaign(spec, "--out", part, "--resume", check=False)
    assert r.returncode == 2 and "another spec" in r.stderr


@pytest.mark.timeout(30)
@pytest.mark.parametrize("body,where", [
    ('mission = "m"\n[random]\nwind_speed_m_s = { uniform = [0, 80] }\n', ":3: random.wind_speed_m_s: 80 outside 0..40"),
    ('mission = "m"\nfailures = [{ at_s = 10, what = "motor 1" }]\n', ":2: failures: not supported yet"),
    ('mission = "m"\n[params]\nNOT_A_PARAM = 1\n', ":3: params.NOT_A_PARAM: unknown parameter"),
    ('mission = "m"\nwind = "5,0"\n', ":2: wind: unknown field"),
    ('mission = "nowhere.plan"\n', ":1: mission:"),
])
def test_spec_errors_name_file_line_and_field(tmp_path, body, where):
    spec = tmp_path / "bad.toml"
    spec.write_text(body)
    r = campaign(spec, "--out", tmp_path / "x.parquet", check=False)
    assert r.returncode == 2, r.stderr
    assert str(spec) + where in r.stderr, r.stderr
    assert not (tmp_path / "x.parquet").exists()
