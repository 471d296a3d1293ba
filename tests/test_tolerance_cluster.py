"""A real Dask cluster on this machine: ``dask scheduler`` and two ``dask worker`` processes on
127.0.0.1 (separate processes, as a cluster is used), started and always torn down here, bounded
in time. ``gyrofem tolerance --scheduler`` runs 20 perturbation-path samples (the pair model's
finite-difference model builds run on the cluster's workers too) and 2 full-path samples; the
sample tables are byte-identical to those of a local run."""
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tolerance_cases import STUDY, case_text

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
DASK = BIN / "dask"


def _dask(command: str) -> list[str]:
    """``dask scheduler`` / ``dask worker``: the console script beside this Python when pip put it
    there, else the same command by its module (a venv that takes dask from the system's
    site-packages has no script of its own): never a skip of the cluster test."""
    if DASK.exists():
        return [str(DASK), command]
    return [sys.executable, "-m", f"distributed.cli.dask_{command}"]


def _gyrofem(*args, timeout=600):
    exe = BIN / "gyrofem"
    cmd = ([str(exe)] if exe.exists() else [sys.executable, "-m", "gyrofem.cli.main"]) + list(args)
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=ROOT,
                          env=dict(os.environ, GYROFEM_QUIET="1"))


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("cluster")
    sched_file = tmp / "scheduler.json"
    env = dict(os.environ, GYROFEM_QUIET="1", OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    procs = []
    logs = []

    def start(args, name):
        log = open(tmp / f"{name}.log", "w")
        logs.append(log)
        procs.append(subprocess.Popen(_dask(args[0]) + args[1:], stdout=log, stderr=subprocess.STDOUT, env=env, cwd=ROOT))

    try:
        start(["scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
               "--scheduler-file", str(sched_file), "--idle-timeout", "600"], "scheduler")
        deadline = time.monotonic() + 60
        while not sched_file.exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        assert sched_file.exists(), "dask scheduler did not start"
        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        for k in range(2):
            start(["worker", address, "--host", "127.0.0.1", "--nworkers", "1", "--nthreads", "1",
                   "--no-dashboard", "--death-timeout", "60", "--name", f"w{k}"], f"worker{k}")
        from dask.distributed import Client
        with Client(address, timeout=30) as c:
            c.wait_for_workers(2, timeout=90)
            assert len(c.scheduler_info(n_workers=-1)["workers"]) == 2
        yield address
    finally:
        for p in reversed(procs):
            if p.poll() is None:
                p.terminate()
        for p in reversed(procs):
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        for log in logs:
            log.close()


@pytest.fixture(scope="module")
def case_file(tmp_path_factory):
    p = tmp_path_factory.mktemp("case") / "study.toml"
    p.write_text(case_text(STUDY, name="tolerance_cluster_test"))
    return p


@pytest.mark.parametrize("method, samples", [("perturbation", 20), ("full", 2)])
def test_cluster_equals_local(cluster, case_file, tmp_path, method, samples):
    common = ["tolerance", str(case_file), "--samples", str(samples), "--method", method, "--sobol-samples", "0",
              "--no-progress"]
    remote = _gyrofem(*common, "--scheduler", cluster, "-o", str(tmp_path / "remote"))
    assert remote.returncode == 0, remote.stderr
    summary = json.loads((tmp_path / "remote" / "summary.json").read_text())
    assert summary["provenance"]["workers"] == 2 and summary["provenance"]["scheduler"] == cluster
    local = _gyrofem(*common, "--workers", "1", "-o", str(tmp_path / "local"))
    assert local.returncode == 0, local.stderr
    for name in ("samples.parquet", "samples.csv"):
        assert (tmp_path / "remote" / name).read_bytes() == (tmp_path / "local" / name).read_bytes()
