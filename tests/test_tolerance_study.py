"""Tolerance studies: case section, reproducibility, resumption after SIGTERM, failures, CLI.

Bit-identical sample tables (the Parquet file's bytes) with 1 and 2 local Dask workers, on a
rerun with the same seed, and after a run killed with SIGTERM half-way and resumed.
Coarse clamped device, full path, 4 samples (tests/tolerance_cases.py STUDY).
"""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from gyrofem.fem.case import load_case_text
from gyrofem.fem.errors import GyrofemInputError
from gyrofem.studies.sampling import sample_values, unit_sample, values_from_unit
from tolerance_cases import STUDY, case_text

N = 4
ROOT = Path(__file__).resolve().parents[1]


def _gyrofem():
    exe = Path(sys.executable).with_name("gyrofem")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "gyrofem.cli.main"]


@pytest.fixture(scope="module")
def case_file(tmp_path_factory):
    p = tmp_path_factory.mktemp("tol") / "study.toml"
    p.write_text(case_text(STUDY, name="tolerance_study_test"))
    return p


def _run(case_file, out, workers=None, scheduler=None, method="full", samples=N, extra=()):
    cmd = _gyrofem() + ["tolerance", str(case_file), "--samples", str(samples), "--method", method,
                        "--sobol-samples", "0", "--no-progress", "-o", str(out), *extra]
    if workers:
        cmd += ["--workers", str(workers)]
    if scheduler:
        cmd += ["--scheduler", scheduler]
    env = dict(os.environ, GYROFEM_QUIET="1")
    return subprocess.run(cmd, capture_output=True, text=True, timeout=600, env=env, cwd=ROOT)


@pytest.fixture(scope="module")
def one_worker(case_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("w1") / "out"
    r = _run(case_file, out, workers=1)
    assert r.returncode == 0, r.stderr
    return out


# ----------------------------------------------------------------------------- case section
def test_distributions_against_scipy():
    from scipy import stats
    from gyrofem.fem.case import Distribution
    u = np.linspace(0.01, 0.99, 7)
    d = Distribution("truncnormal", mean=0.1, sigma=0.5, low=-0.2, high=1.0)
    ref = stats.truncnorm((-0.2 - 0.1) / 0.5, (1.0 - 0.1) / 0.5, loc=0.1, scale=0.5).ppf(u)
    assert np.allclose(d.ppf(u), ref, rtol=1e-10)
    assert np.allclose(Distribution("normal", mean=2.0, sigma=3.0).ppf(u), stats.norm(2.0, 3.0).ppf(u), rtol=1e-12)
    assert np.allclose(Distribution("uniform", low=-1.0, high=3.0).ppf(u, 0.5), 1.0 + 0.5 * (-2.0 + 4.0 * u))


def test_sample_depends_on_seed_and_index_only():
    case = load_case_text(case_text(STUDY), "s.toml")
    tol = case.tolerances
    a = unit_sample(tol.seed, 3, len(tol.parameters))
    assert np.array_equal(a, unit_sample(tol.seed, 3, len(tol.parameters)))
    assert not np.array_equal(a, unit_sample(tol.seed, 4, len(tol.parameters)))
    assert not np.array_equal(a, unit_sample(tol.seed + 1, 3, len(tol.parameters)))
    assert np.array_equal(sample_values(case, 3), values_from_unit(tol.parameters, a))


def test_tolerance_scale_keeps_phases_and_damping_centre():
    case = load_case_text(case_text(STUDY), "s.toml")
    tol = case.tolerances
    u = unit_sample(tol.seed, 0, len(tol.parameters))
    v1, v2 = values_from_unit(tol.parameters, u), values_from_unit(tol.parameters, u, 0.5)
    for p, a, b in zip(tol.parameters, v1, v2):
        if p.name in ("h4.phase_deg", "damping.axis_deg"):
            assert b == a
        elif p.target[0] == "damping":
            assert b - p.dist.centre == pytest.approx(0.5 * (a - p.dist.centre))
        else:
            assert b == pytest.approx(0.5 * a)


@pytest.mark.parametrize("text, where, what", [
    ("[tolerances]\n[tolerances.ceramics]\ndtheta_deg = {dist = \"normal\", sigma = 0.1}\n", ":", "missing key 'seed'"),
    ("[tolerances]\nseed = 1\n[tolerances.ceramics]\ndtheta_deg = 0.1\n", ":4:", "expected a distribution table"),
    ("[tolerances]\nseed = 1\n[tolerances.ceramics]\ndtheta = {dist = \"normal\", sigma = 0.1}\n", ":4:", "did you mean 'dtheta_deg'"),
    ("[tolerances]\nseed = 1\n[tolerances.ceramics]\ndz = {dist = \"gauss\", sigma = 1e-6}\n", ":4:", "is not one of"),
    ("[tolerances]\nseed = 1\n[tolerances.ceramics]\ndz = {dist = \"normal\", sigma = -1e-6}\n", ":4:", "must be positive"),
    ("[tolerances]\nseed = 1\n[tolerances.ceramics]\ndz = {dist = \"uniform\", low = 1e-6, high = -1e-6}\n", ":4:", "high must be above low"),
    ("[tolerances]\nseed = 1\n[[tolerances.point_masses]]\nmass = {dist = \"normal\", sigma = 1e-7}\n", ":4:", "cannot be negative"),
    ("[tolerances]\nseed = 1\n[[tolerances.thickness_harmonics]]\norder = 7\namplitude = {dist = \"normal\", sigma = 1e-4}\n", ":4:", "1..6"),
    ("[tolerances]\nseed = 1\n[tolerances.damping]\naxis_deg = {dist = \"uniform\", low = 0, high = 45}\n", ":4:", "give distributions of both tau_1 and tau_2"),
    ("[tolerances]\nseed = 1\n[tolerances.ceramics]\nplates = [9]\ndz = {dist = \"normal\", sigma = 1e-6}\n", ":4:", "no ceramic 9"),
    ("[tolerances]\nseed = 1\n", ":", "no tolerance given"),
])
def test_bad_tolerances_are_one_line_errors(text, where, what):
    with pytest.raises(GyrofemInputError) as exc:
        load_case_text(text, "bad.toml")
    msg = str(exc.value)
    assert msg.startswith("bad.toml" + where) and what in msg and "\n" not in msg, msg


# ----------------------------------------------------------------------------- study
def test_table_bit_identical_with_two_workers_and_on_rerun(case_file, one_worker, tmp_path):
    ref = (one_worker / "samples.parquet").read_bytes()
    out2 = tmp_path / "w2"
    r = _run(case_file, out2, workers=2)
    assert r.returncode == 0, r.stderr
    assert (out2 / "samples.parquet").read_bytes() == ref
    assert (out2 / "samples.csv").read_bytes() == (one_worker / "samples.csv").read_bytes()
    rerun = tmp_path / "rerun"
    assert _run(case_file, rerun, workers=1).returncode == 0
    assert (rerun / "samples.parquet").read_bytes() == ref


def test_table_content_and_provenance(one_worker):
    import pyarrow.parquet as pq
    t = pq.read_table(one_worker / "samples.parquet")
    meta = t.schema.metadata
    assert b"gyrofem.case_text" in meta and b"gyrofem.git_commit" in meta and meta[b"gyrofem.method"] == b"full"
    df = t.to_pandas()
    assert list(df["sample"]) == list(range(N))
    assert (df["status"] == "ok").all()
    assert np.all(df["split_hz"] > 0) and np.all(np.abs(df["mode_angle_deg"]) <= 45.0)
    for png in ("histograms.png",):
        assert (one_worker / png).stat().st_size > 10_000


def test_killed_run_resumes_to_the_same_table(case_file, one_worker, tmp_path):
    out = tmp_path / "killed"
    cmd = _gyrofem() + ["tolerance", str(case_file), "--samples", str(N), "--workers", "1", "--sobol-samples", "0",
                        "--no-progress", "-o", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=dict(os.environ, GYROFEM_QUIET="1"),
                            cwd=ROOT)
    try:
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline and len(list((out / "parts").glob("part-*.parquet"))) < N // 2:
            if proc.poll() is not None:
                break
            time.sleep(0.2)
        assert proc.poll() is None, "the run ended before it could be killed"
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    done = len(list((out / "parts").glob("part-*.parquet")))
    assert N // 2 <= done < N
    r = _run(case_file, out, workers=1)
    assert r.returncode == 0, r.stderr
    assert f"{done} found done" in r.stdout
    assert (out / "samples.parquet").read_bytes() == (one_worker / "samples.parquet").read_bytes()


def test_failing_sample_is_recorded_not_fatal(tmp_path):
    from gyrofem.studies.tolerance import run_tolerance_study
    # plate 2 moved by up to 5 deg: off its flat (6.7 deg half-angle less the plate's 5.6) for most samples
    text = case_text(STUDY.replace('sigma = 0.1}', 'sigma = 3.0}'), name="failing")
    case = load_case_text(text, "failing.toml")
    r = run_tolerance_study(case, 4, out=tmp_path / "f", method="full", workers=1, sobol_samples=0, progress=False)
    assert r.n_samples == 4 and 0 < r.n_failed
    bad = r.table[r.table["status"] == "failed"]
    assert bad["error"].str.contains("does not fit inside its flat").all()
    assert not bad["pass"].any()


def test_output_folder_rules(case_file, one_worker, tmp_path):
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    r = _run(case_file, other, workers=1)
    assert r.returncode == 2 and "not a tolerance study" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert (other / "notes.txt").exists()
    r = _run(case_file, one_worker, method="perturbation")
    assert r.returncode == 2 and "another study" in r.stderr
    r = _run(case_file, tmp_path / "x", samples=0)
    assert r.returncode == 2 and "--samples" in r.stderr
    assert not (tmp_path / "x").exists()
