#!/usr/bin/env python3
"""Spread a quadsitl campaign over a Dask cluster and merge the results into one Parquet file.

Each Dask task runs ``quadsitl campaign SPEC --out SHARD.parquet --shard k/N`` on a worker
(the runs with ``run % N == k - 1``; within a shard, quadsitl flies on ``--jobs`` threads)
and sends the shard's Parquet bytes back; the driver concatenates them (pyarrow), sorts by
run index and writes one file, then prints the summary with
``quadsitl campaign SPEC --out MERGED --resume`` (which finds every run present and flies
nothing). The merged table equals a single-machine ``quadsitl campaign`` of the same spec
in every column but ``wall_time_s`` and ``realtime_factor``.

    # a local cluster of 2 worker processes:
    python tools/campaign_dask.py campaigns/lake_wind.toml --out lake.parquet --local-workers 2
    # a real cluster (quadsitl, the spec and its missions at the same paths on every worker):
    python tools/campaign_dask.py campaigns/lake_wind.toml --out lake.parquet \\
        --scheduler tcp://scheduler-host:8786

Why Dask and not Ray: the driver only needs "run this command on some worker and give me
its bytes back"; dask.distributed does that with a pure-Python install (a few MB of
wheels), a scheduler that is one command (`dask scheduler`, `dask worker ADDR`) and a
LocalCluster for CI, while Ray's wheels are several hundred MB with a native core that
this job does not need.
"""

from __future__ import annotations

import argparse
import io
import os
import shutil
import subprocess
import sys
import tempfile
import time


def run_shard(quadsitl: str, spec: str, k: int, n: int, jobs: int) -> bytes:
    """On a worker: fly shard k/n of the spec; return the shard's Parquet file."""
    with tempfile.TemporaryDirectory(prefix="quadsitl-shard-") as tmp:
        out = os.path.join(tmp, f"shard-{k}-of-{n}.parquet")
        cmd = [quadsitl, "campaign", spec, "--out", out, "--shard", f"{k}/{n}"]
        if jobs > 0:
            cmd += ["--jobs", str(jobs)]
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)} exited {p.returncode}: {p.stderr.strip()}")
        with open(out, "rb") as f:
            return f.read()


def merge(shards: list[bytes], out: str) -> int:
    """Concatenate the shards' tables, sort by run and write `out` (uncompressed, so
    every Parquet reader, quadsitl's own included, reads it). Returns the row count."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    tables = [pq.read_table(io.BytesIO(b)) for b in shards]
    fingerprints = {t.schema.metadata.get(b"quadsitl.campaign.spec_fnv1a64") for t in tables}
    if len(fingerprints) != 1:
        raise RuntimeError(f"shards come from different specs: {fingerprints}")
    table = pa.concat_tables(tables).sort_by("run")
    runs = table.column("run").to_pylist()
    if len(set(runs)) != len(runs):
        raise RuntimeError("a run appears in more than one shard")
    tmp = out + ".partial"
    pq.write_table(table, tmp, compression="none", use_dictionary=False)
    os.replace(tmp, out)
    return table.num_rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("spec", help="campaign spec (TOML)")
    ap.add_argument("--out", required=True, help="merged results (Parquet)")
    where = ap.add_mutually_exclusive_group()
    where.add_argument("--scheduler", help="address of a running Dask scheduler, e.g. tcp://host:8786")
    where.add_argument("--local-workers", type=int, default=2, help="start a LocalCluster of this many worker processes (default 2)")
    ap.add_argument("--shards", type=int, default=0, help="number of shards (default: 4 per worker thread)")
    ap.add_argument("--jobs", type=int, default=1, help="quadsitl --jobs within each shard (default 1: one Dask thread = one core)")
    ap.add_argument("--quadsitl", default=os.environ.get("QUADSITL_BIN") or shutil.which("quadsitl") or "quadsitl", help="the quadsitl binary (same path on every worker)")
    ap.add_argument("--summary-json", help="write the summary as JSON here too")
    a = ap.parse_args(argv)

    from dask.distributed import Client, LocalCluster

    spec = os.path.abspath(a.spec)
    quadsitl = os.path.abspath(a.quadsitl) if os.path.exists(a.quadsitl) else a.quadsitl
    cluster = None
    if a.scheduler:
        client = Client(a.scheduler)
    else:
        cluster = LocalCluster(n_workers=a.local_workers, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
    try:
        threads = sum(client.nthreads().values()) or 1
        n = a.shards if a.shards > 0 else 4 * threads
        t0 = time.monotonic()
        futures = [client.submit(run_shard, quadsitl, spec, k, n, a.jobs, pure=False, key=f"quadsitl-shard-{k}-of-{n}") for k in range(1, n + 1)]
        shards = client.gather(futures)
        rows = merge(shards, a.out)
        dt = time.monotonic() - t0
        print(f"dask: {rows} runs in {n} shards on {threads} worker threads in {dt:.1f} s ({rows / dt * 3600:.0f} runs/h)", file=sys.stderr)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    cmd = [quadsitl, "campaign", spec, "--out", a.out, "--resume"]
    if a.summary_json:
        cmd += ["--summary-json", a.summary_json]
    return subprocess.run(cmd).returncode


if __name__ == "__main__":
    sys.exit(main())
