"""Monte-Carlo tolerance studies on Dask: yield and sensitivity of imperfect resonators.

``run_tolerance_study(case, samples, out=..., method="full"|"perturbation")`` evaluates
``samples`` imperfect devices drawn from the case's ``[tolerances]`` (fem/case.py: distributions
of plate Δθ, Δz, rotation, plate e31/ε33/s11 and steel scatter, point masses, thickness
harmonics 1…6 and ovality with random phases, damping asymmetry; a seed), each by the full
chain or by the first-order pair model (fem/studies/paths.py, which derives it), and writes
under ``out``:

* ``samples.parquet`` / ``samples.csv`` — one row per sample, sorted by sample index: status
  (``ok`` | ``failed``), error, the parameter values (the case's units, angles in degrees) and
  the metrics: pair frequency [Hz], split [Hz], mode angle [deg], τ₁, τ₂ [s], damping axis
  [deg], Bryan factor, zero-rate offset [deg/s] and scale factor (modal output per rad/s at unit
  electrode gains and unit amplitude) of the open loop, the damping loop (added damping ratio
  ``spec.added_damping``) and force-to-rebalance, and ``pass`` (split ≤ spec.max_split_hz and
  |offset of spec.scheme| ≤ spec.max_zero_rate_offset_deg_per_s). The Parquet schema metadata
  holds the case text, its SHA-256, the method, the seed and the code version (no time stamps:
  the table is bit-identical for the same study, whatever the worker count or completion order).
* ``yield.csv`` + ``yield.png`` — yield versus a tolerance scale factor s (every imperfection
  × s about the perfect device, phases kept: fem/studies/sampling.scaled; the same unit
  samples), on the perturbation path (cheap), with the full-path yield at s = 1 when
  the method is full.
* ``sobol.csv`` + ``sobol.png`` — first-order and total Sobol indices (SALib, Saltelli design,
  Jansen/Saltelli estimators, groups = one tolerance each: "plate Δθ" covers every plate's Δθ, a
  point mass its mass and angle, a harmonic its amplitude and phase) of split, mode angle and
  zero-rate offset, on the perturbation path.
* ``histograms.png``, ``summary.json`` (counts, yield, timings, wall and CPU time, workers,
  full provenance with time stamps).

Reproducibility: sample i's parameters come from the i-th child of the study's SeedSequence
(fem/studies/sampling.py): independent of worker count and order. Execution: an in-process
``dask.distributed.LocalCluster`` (worker processes started and stopped by this call; ``workers``
of them, one thread each) or an existing cluster (``scheduler="tcp://host:port"``). Each finished
sample (full path) or chunk (perturbation path) is appended at once as a Parquet part under
``out/parts/`` (written to a temporary name, then renamed), so a killed run loses only the
samples in flight: calling again with the same case, method and code resumes (the folder's
``study.json`` identifies the study; another study's folder is refused unless ``force``). A
failing sample is recorded with its error and never stops the study.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import shutil
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gyrofem.fem.errors import GyrofemInputError
from gyrofem.studies import paths
from gyrofem.studies.sampling import sample_values, unit_sample, values_from_unit

METHODS = ("full", "perturbation")
SCHEMA = "gyrofem.tolerance_study"
SCHEMA_VERSION = 1
#: perturbation-path samples per Dask task (the per-sample cost is ~0.1 ms: tasks must be big)
CHUNK = 500
_STUDY_FILES = ("study.json", "parts", "samples.parquet", "samples.csv", "yield.csv", "yield.png", "sobol.csv",
                "sobol.png", "histograms.png", "summary.json", "sensitivity.npz")


@dataclass(frozen=True)
class ToleranceResult:
    """What :func:`run_tolerance_study` returns (the files are under ``out``)."""
    out: Path
    method: str
    table: object                 # pandas.DataFrame, sorted by sample
    n_samples: int
    n_failed: int
    yield_fraction: float         # at scale 1, by the study's method, with spec.scheme
    yield_by_scheme: dict         # {"open-loop": ..., "damping-loop": ..., "ftr": ...} at scale 1
    yield_curve: dict             # {"scale": [...], "yield_perturbation": [...]} (+ full at 1)
    sobol: dict | None            # {output: {group: {"S1", "S1_conf", "ST", "ST_conf"}}}
    files: tuple
    timings: dict
    resumed: int                  # samples found already done in ``out``
    notes: tuple = ()
    provenance: dict = field(default_factory=dict)


# ----------------------------------------------------------------------------- study identity
def _code_version() -> dict:
    from gyrofem.version import __version__
    from gyrofem.fem.provenance import git_commit
    return {"code_version": __version__, "git_commit": git_commit()}


def study_key(case, method: str) -> str:
    """SHA-256 of what a sample's result depends on: the case text, the method, the code."""
    text = json.dumps({"case": case.text, "method": method, **_code_version()}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def prepare_output(out: Path, case, method: str, force: bool) -> int:
    """Create or reopen ``out``. Returns the number of samples already there (0 for a new study).

    A missing or empty folder starts a study; a folder whose study.json has this study's key is
    resumed; anything else is refused (GyrofemInputError) unless ``force``, which removes the
    study files found there (only those) and starts afresh."""
    key = study_key(case, method)
    meta = out / "study.json"
    if out.exists() and not out.is_dir():
        raise GyrofemInputError(f"{out}: exists and is not a folder")
    if out.exists() and any(out.iterdir()):
        same = False
        if meta.exists():
            try:
                same = json.loads(meta.read_text()).get("study_key") == key
            except (OSError, json.JSONDecodeError):
                same = False
        if not same and not force:
            what = "another study (other case, method or code version)" if meta.exists() else "files that are not a tolerance study"
            raise GyrofemInputError(f"{out}: holds {what}; give a new or empty folder, or --force to replace it")
        if not same:
            for name in _STUDY_FILES:
                p = out / name
                if p.is_dir():
                    shutil.rmtree(p)
                elif p.exists():
                    p.unlink()
    (out / "parts").mkdir(parents=True, exist_ok=True)
    if not meta.exists():
        _atomic_write(meta, json.dumps({"schema": SCHEMA, "schema_version": SCHEMA_VERSION, "study_key": key,
                                        "method": method, "case_name": case.name, "seed": case.tolerances.seed,
                                        **_code_version()}, indent=1).encode())
    return len(_done_indices(out))


def _atomic_write(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    tmp.write_bytes(data)
    os.replace(tmp, path)


# ----------------------------------------------------------------------------- table and parts
def columns(case) -> tuple:
    return ("sample", "status", "error") + tuple(p.name for p in case.tolerances.parameters) + paths.METRIC_COLUMNS


def _schema(case, method: str):
    import pyarrow as pa
    fields = [pa.field("sample", pa.int64()), pa.field("status", pa.string()), pa.field("error", pa.string())]
    fields += [pa.field(p.name, pa.float64()) for p in case.tolerances.parameters]
    fields += [pa.field(c, pa.float64()) for c in paths.METRIC_COLUMNS]
    # per-sample worker wall and CPU time, the full path's stages, the worker process and the
    # sample's start/end (epoch s): in the parts only (not in the bit-identical table)
    fields += [pa.field(c, pa.float64()) for c in _TIMING_COLUMNS]
    meta = {"gyrofem.schema": SCHEMA, "gyrofem.method": method, "gyrofem.seed": str(case.tolerances.seed),
            "gyrofem.case_name": case.name, "gyrofem.case_sha256": hashlib.sha256(case.text.encode()).hexdigest(),
            "gyrofem.case_text": case.text, "gyrofem.units": _UNITS,
            **{f"gyrofem.{k}": str(v) for k, v in _code_version().items()}}
    return pa.schema(fields, metadata=meta)


_TIMING_COLUMNS = ("_wall_s", "_cpu_s", "_pid", "_t0", "_t1") + tuple(
    f"_{st}_{kind}_s" for st in paths.FULL_STAGES for kind in ("wall", "cpu"))

_UNITS = ("SI; angles in degrees (*_deg); split/frequency Hz; zro_* deg/s; sf_* modal output per rad/s "
          "(unit electrode gains, unit amplitude); material scatter relative (property x (1 + value))")


def _arrow_table(rows: list[dict], schema):
    import pyarrow as pa
    cols = {}
    for f in schema:
        if f.name in ("status", "error"):
            cols[f.name] = [r.get(f.name, "") for r in rows]
        elif f.name == "sample":
            cols[f.name] = [int(r["sample"]) for r in rows]
        else:
            cols[f.name] = [float(r.get(f.name, math.nan)) for r in rows]
    return pa.Table.from_pydict(cols, schema=schema)


def _write_part(out: Path, rows: list[dict], schema) -> None:
    import pyarrow.parquet as pq
    first, last = min(r["sample"] for r in rows), max(r["sample"] for r in rows)
    path = out / "parts" / f"part-{first:09d}-{last:09d}.parquet"
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    pq.write_table(_arrow_table(rows, schema), tmp)
    os.replace(tmp, path)


def _read_parts(out: Path):
    import pyarrow as pa
    import pyarrow.parquet as pq
    files = sorted((out / "parts").glob("part-*.parquet"))
    if not files:
        return None
    return pa.concat_tables([pq.read_table(f) for f in files])


def _done_indices(out: Path) -> set:
    t = _read_parts(out) if (out / "parts").exists() else None
    return set() if t is None else set(t.column("sample").to_pylist())


# ----------------------------------------------------------------------------- tasks
def full_task(case, index: int, values, added_damping: float) -> dict:
    """One full-path sample (a Dask task). Never raises: a failure becomes the row's error."""
    row = {"sample": int(index), "status": "ok", "error": ""}
    row.update({p.name: float(v) for p, v in zip(case.tolerances.parameters, values)})
    row["_pid"], row["_t0"] = float(os.getpid()), time.time()
    t0, c0 = time.perf_counter(), time.process_time()
    stages: dict = {}
    try:
        metrics = paths.full_sample(case, values, added_damping, stages=stages)
        row.update(metrics)      # a control scheme that failed leaves its message in "error"
    except Exception as exc:  # noqa: BLE001 - a failing sample is recorded, never fatal
        row.update(status="failed", error=paths._message(exc))
    row["_wall_s"], row["_cpu_s"] = time.perf_counter() - t0, time.process_time() - c0
    row["_t1"] = time.time()
    for st, (w, c) in stages.items():
        row[f"_{st}_wall_s"], row[f"_{st}_cpu_s"] = w, c
    return row


def perturbation_task(sens, case, indices, values, added_damping: float) -> list[dict]:
    """A chunk of perturbation-path samples (a Dask task)."""
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        metrics = paths.perturbation_samples(sens, case, values, added_damping)
    except Exception as exc:  # noqa: BLE001
        metrics = [{"error": paths._message(exc)}] * len(indices)
    rows = []
    for i, v, m in zip(indices, values, metrics):
        failed = "split_hz" not in m
        row = {"sample": int(i), "status": "failed" if failed else "ok", "error": m.get("error", "")}
        row.update({p.name: float(x) for p, x in zip(case.tolerances.parameters, v)})
        row.update({k: v2 for k, v2 in m.items() if k != "error"})
        rows.append(row)
    dt, dc = time.perf_counter() - t0, time.process_time() - c0
    for r in rows:
        r["_wall_s"], r["_cpu_s"] = dt / len(rows), dc / len(rows)
        r["_pid"] = float(os.getpid())
    return rows


# ----------------------------------------------------------------------------- progress
class Progress:
    """One status line on stderr: done/total, failures, seconds per sample, estimate left."""

    def __init__(self, total: int, done: int = 0, enabled: bool = True, label: str = "samples"):
        self.total, self.done, self.failed = total, done, 0
        self.start_done, self.t0 = done, time.perf_counter()
        self.enabled = enabled and os.environ.get("GYROFEM_QUIET", "") in ("", "0")
        self.tty = sys.stderr.isatty()
        self.label = label
        self._last = -1.0

    def update(self, n: int, failed: int = 0) -> None:
        self.done += n
        self.failed += failed
        if not self.enabled:
            return
        now = time.perf_counter()
        final = self.done >= self.total
        if not final and now - self._last < (0.5 if self.tty else 10.0):
            return
        self._last = now
        new = self.done - self.start_done
        el = now - self.t0
        rate = new / el if el > 0 and new else 0.0
        eta = (self.total - self.done) / rate if rate else math.nan
        width = 30
        filled = int(width * self.done / max(self.total, 1))
        bar = "#" * filled + "-" * (width - filled)
        msg = (f"[gyrofem] tolerance [{bar}] {self.done}/{self.total} {self.label}"
               f"{f', {self.failed} failed' if self.failed else ''}"
               f", {1 / rate if rate else math.nan:.3g} s/sample, {el:.0f} s elapsed"
               f"{'' if final else f', ~{eta:.0f} s left'}")
        print(("\r" + msg) if self.tty else msg, end="\n" if (final or not self.tty) else "", file=sys.stderr, flush=True)


# ----------------------------------------------------------------------------- the cluster
#: Dask settings of the in-process LocalCluster (its scheduler runs in this process, its workers
#: share the machine's cores with it). Measured on an idle 2-worker LocalCluster (30 s, CPU of a
#: core; a machine shared by others): the defaults cost 3–5 % in this process and 7–9 % in the
#: workers and nannies, ~10–14 % of one core taken from two workers on two cores; the worker's
#: statistical profiler (a stack sample every 10 ms) is half of the workers' part, the 20 ms
#: event-loop tick most of this process's. With these settings: 2 % + 2 %.
#: And glibc's malloc keeps its own trim threshold: the nanny's default MALLOC_TRIM_THRESHOLD_ =
#: 65536 (set before the worker spawns, to return memory to the OS eagerly) makes every sample
#: fault its pages in again: 4 full-path samples of cases/tolerance_study.toml in one process took
#: 0.81 M minor page faults and 3.6–7.3 s system CPU with it, 0.04 M and 1.3–1.6 s without (user
#: CPU 6.1–6.5 s either way). A worker then keeps its peak heap (≈ 0.6 GB here) between samples.
LOCAL_CLUSTER_CONFIG = {"distributed.worker.profile.enabled": False, "distributed.admin.tick.interval": "100ms",
                        "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}


class _Cluster:
    """Context manager: a Dask client on a LocalCluster (started here) or on ``scheduler``."""

    def __init__(self, workers: int | None, scheduler: str | None):
        self.workers, self.scheduler = workers, scheduler
        self.cluster = self.client = None
        self.warmup, self.warmup_s = None, 0.0

    def __enter__(self):
        import logging
        from dask.distributed import Client, LocalCluster
        if self.scheduler:
            try:
                self.client = Client(self.scheduler, timeout=20)
            except (OSError, TimeoutError) as exc:
                raise GyrofemInputError(f"--scheduler {self.scheduler}: cannot connect ({exc})".splitlines()[0]) from None
        else:
            import dask
            n = self.workers or 1
            with dask.config.set(LOCAL_CLUSTER_CONFIG):
                self.cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                                            silence_logs=logging.CRITICAL,
                                            env={"GYROFEM_QUIET": "1", "OMP_NUM_THREADS": "1",
                                                 "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"})
                self.client = Client(self.cluster)
        # each worker's imports once, in parallel, before the first task (not inside its first sample)
        t0 = time.perf_counter()
        try:
            self.warmup = self.client.run(paths.warm_worker)
        except Exception:  # noqa: BLE001 - a worker that cannot import gyrofem fails its samples, recorded there
            self.warmup = None
        self.warmup_s = time.perf_counter() - t0
        return self.client

    def n_workers(self) -> int:
        return len(self.client.scheduler_info(n_workers=-1)["workers"]) if self.client else 0

    def __exit__(self, *exc):
        for thing in (self.client, self.cluster):
            try:
                if thing is not None:
                    thing.close()
            except Exception:  # noqa: BLE001 - teardown must not mask the real error
                pass
        return False


def _sigterm_as_interrupt():
    """Turn SIGTERM into KeyboardInterrupt (main thread only) so the cluster is torn down and
    the finished samples stay on disk; returns a function restoring the previous handler."""
    import threading
    if threading.current_thread() is not threading.main_thread():
        return lambda: None

    def handler(signum, frame):
        raise KeyboardInterrupt("SIGTERM")
    old = signal.signal(signal.SIGTERM, handler)
    return lambda: signal.signal(signal.SIGTERM, old)


# ----------------------------------------------------------------------------- the study
def _load(case):
    from gyrofem.fem.case import Case, load_case
    if not isinstance(case, Case):
        case = load_case(case)
    if case.tolerances is None:
        raise GyrofemInputError(f"{case.source}: no [tolerances] section: nothing to scatter")
    return case


def run_tolerance_study(case, samples: int, *, out, method: str = "full", workers: int | None = None,
                        scheduler: str | None = None, sobol_samples: int = 256, force: bool = False,
                        progress: bool = True, max_samples_this_run: int | None = None) -> ToleranceResult:
    """Monte-Carlo tolerance study of ``case`` (a Case or a case-file path with [tolerances]).

    ``samples`` N: samples 0..N-1 (a later call with a larger N extends the study);
    ``method``: "full" (remesh, assemble, modes, two-mode reduction per sample) or
    "perturbation" (first-order pair model from one nominal factorization, fem/studies/paths.py);
    ``workers``: LocalCluster worker processes (default 1); ``scheduler``: address of an existing
    Dask scheduler instead (its workers must import this gyrofem); ``sobol_samples``: Saltelli
    base sample count (0: no Sobol indices, and a full study then builds no perturbation model:
    no yield curve either); ``force``: replace another study in ``out``;
    ``max_samples_this_run``: stop after that many new samples (tests of resumption).
    Returns a :class:`ToleranceResult`; see the module docstring for the files.
    """
    t_start, c_start = time.perf_counter(), time.process_time()
    case = _load(case)
    if method not in METHODS:
        raise GyrofemInputError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 1:
        raise GyrofemInputError(f"samples must be a positive integer, got {samples!r}")
    if workers is not None and (isinstance(workers, bool) or int(workers) != workers or workers < 1):
        raise GyrofemInputError(f"workers must be a positive integer, got {workers!r}")
    if workers is not None and scheduler:
        raise GyrofemInputError("give either workers (a local cluster) or scheduler (an existing one), not both")
    if sobol_samples < 0:
        raise GyrofemInputError(f"sobol_samples must be >= 0, got {sobol_samples}")
    out = Path(out)
    tol = case.tolerances
    spec = tol.spec
    resumed = prepare_output(out, case, method, force)
    schema = _schema(case, method)
    done = _done_indices(out)
    todo = [i for i in range(int(samples)) if i not in done]
    if max_samples_this_run is not None:
        todo = todo[: int(max_samples_this_run)]
    timings: dict = {"samples_computed": len(todo)}
    notes = []
    restore = _sigterm_as_interrupt()
    sens = None
    # the perturbation model also gives the yield curve and the Sobol indices of a full study
    need_sens = method == "perturbation" or sobol_samples > 0
    try:
        cluster = _Cluster(workers, scheduler)
        with cluster as client:
            cl_info = {"workers": len(client.scheduler_info(n_workers=-1)["workers"]),
                       "scheduler": scheduler or "LocalCluster"}
            timings["cluster_start_s"] = time.perf_counter() - t_start
            timings["worker_warmup_s"] = cluster.warmup_s
            if need_sens:
                t0 = time.perf_counter()
                try:
                    sens = _sensitivity_cached(out, case, client)
                except GyrofemInputError as exc:
                    if method == "perturbation":
                        raise
                    notes.append(f"no perturbation model ({exc}): no yield curve, no Sobol indices")
                timings["perturbation_model_s"] = time.perf_counter() - t0
            t0, c0, epoch0 = time.perf_counter(), time.process_time(), time.time()
            bar = Progress(len(todo) + 0, 0, progress)
            if todo:
                _run_samples(client, case, method, todo, sens, spec.added_damping, out, schema, bar)
            timings["samples_s"] = time.perf_counter() - t0
            # this process (client and, for a LocalCluster, the scheduler) during the samples phase
            timings["samples_client_cpu_s"] = time.process_time() - c0
    except KeyboardInterrupt:
        raise
    finally:
        restore()
    n_done_now = len(_done_indices(out))
    if todo:
        timings.update(_phase_timing(out, epoch0, cl_info["workers"], timings["samples_s"]))
    table = _final_table(out, case, method, schema, int(samples))
    files = [out / "samples.parquet", out / "samples.csv"]
    ok = table[table["status"] == "ok"]
    yield_fraction = float(table["pass"].mean()) if len(table) else math.nan
    by_scheme = {}
    for sch in paths.SCHEMES:
        z = table[f"zro_{sch.replace('-', '_')}_deg_s"]
        by_scheme[sch] = float(((table["status"] == "ok") & (table["split_hz"] <= spec.max_split_hz)
                                & (z.abs() <= spec.max_zero_rate_offset_deg_per_s)).mean()) if len(table) else math.nan
    curve = {"scale": list(tol.yield_scales)}
    if sens is not None:
        curve.update(_yield_curve(sens, case, int(samples)))
        if method == "full":
            curve["yield_full_at_1"] = yield_fraction
        _write_csv(out / "yield.csv", curve)
        files.append(out / "yield.csv")
    sobol = None
    if sens is not None and sobol_samples > 0:
        sobol = sobol_indices(sens, case, sobol_samples)
        _write_sobol_csv(out / "sobol.csv", sobol)
        files.append(out / "sobol.csv")
    from gyrofem.studies import plots
    files += plots.study_figures(out, table, case, curve if sens is not None else None, sobol, method)
    timings["wall_s"] = time.perf_counter() - t_start
    timings["cpu_s_this_process"] = time.process_time() - c_start
    timings.update({k: table.attrs[k] for k in ("worker_wall_s_per_sample", "worker_cpu_s_per_sample") if k in table.attrs})
    from gyrofem.fem.provenance import provenance
    prov = provenance(case_text=case.text, case_path=case.source, method=method, seed=tol.seed,
                      samples=int(samples), **cl_info)
    summary = {"schema": SCHEMA, "method": method, "samples": int(samples), "rows": int(len(table)),
               "failed": int((table["status"] != "ok").sum()), "resumed_from": resumed,
               "complete": n_done_now >= int(samples), "yield": yield_fraction, "yield_by_scheme": by_scheme,
               "spec": dataclasses.asdict(spec), "yield_curve": curve, "sobol": sobol,
               "timings": timings, "notes": notes, "provenance": prov,
               "statistics": {c: {"mean": float(ok[c].mean()), "std": float(ok[c].std()),
                                  "p95_abs": float(ok[c].abs().quantile(0.95))}
                              for c in ("split_hz", "mode_angle_deg", f"zro_{spec.scheme.replace('-', '_')}_deg_s")}
               if len(ok) else {}}
    _atomic_write(out / "summary.json", json.dumps(summary, indent=1, default=float).encode())
    files.append(out / "summary.json")
    return ToleranceResult(out, method, table, int(len(table)), int((table["status"] != "ok").sum()), yield_fraction,
                           by_scheme, curve, sobol, tuple(str(f) for f in files), timings, resumed, tuple(notes), prov)


def _run_samples(client, case, method, todo, sens, added_damping, out, schema, bar) -> None:
    from dask.distributed import as_completed
    tol = case.tolerances
    values = {i: sample_values(case, i) for i in todo}
    case_f = client.scatter(case, broadcast=True, hash=False)
    if method == "full":
        futures = [client.submit(full_task, case_f, i, values[i], added_damping, key=f"tolerance-full-{i}-{id(bar)}",
                                 pure=False) for i in todo]
        for fut in as_completed(futures):
            row = fut.result()
            _write_part(out, [row], schema)
            bar.update(1, int(row["status"] != "ok"))
            fut.release()
        return
    sens_f = client.scatter(sens, broadcast=True, hash=False)
    chunks = [todo[k:k + CHUNK] for k in range(0, len(todo), CHUNK)]
    futures = [client.submit(perturbation_task, sens_f, case_f, ch, np.array([values[i] for i in ch]),
                             added_damping, key=f"tolerance-pert-{ch[0]}-{id(bar)}", pure=False) for ch in chunks]
    del tol
    for fut in as_completed(futures):
        rows = fut.result()
        _write_part(out, rows, schema)
        bar.update(len(rows), sum(r["status"] != "ok" for r in rows))
        fut.release()


def _phase_timing(out: Path, since: float, workers: int, samples_s: float) -> dict:
    """Where a samples phase went, from this run's parts (rows started at or after ``since``):
    per-sample means of each full-path stage's worker wall and CPU seconds; each worker's first
    sample's extra CPU over the median of its others (its start-up left in the first task);
    the workers' busy fraction Σ worker wall / (workers × samples phase), whose complement is
    time no worker spent on a sample (scheduling, result round trips, the last samples' tail)."""
    t = _read_parts(out)
    if t is None or "_t0" not in t.column_names:
        return {}
    df = t.select([c for c in _TIMING_COLUMNS if c in t.column_names]).to_pandas()
    df = df[df["_t0"] >= since]
    if not len(df):
        return {}
    res = {"stage_wall_s_per_sample": {}, "stage_cpu_s_per_sample": {}}
    for st in paths.FULL_STAGES:
        for kind in ("wall", "cpu"):
            col = df[f"_{st}_{kind}_s"]
            if col.notna().any():
                res[f"stage_{kind}_s_per_sample"][st] = float(col.mean())
    extra = []
    for _, g in df.sort_values("_t0").groupby("_pid"):
        if len(g) > 1:
            extra.append(float(g["_cpu_s"].iloc[0] - g["_cpu_s"].iloc[1:].median()))
    res["first_sample_extra_cpu_s"] = float(np.mean(extra)) if extra else math.nan
    res["workers_used"] = int(df["_pid"].nunique())
    res["worker_busy_fraction"] = float(df["_wall_s"].sum() / (max(workers, 1) * samples_s)) if samples_s > 0 else math.nan
    return res


def _final_table(out: Path, case, method, schema, samples: int):
    """The sorted sample table (rows 0..samples-1 found), written as Parquet and CSV."""
    import pyarrow.compute as pc
    import pyarrow.parquet as pq
    t = _read_parts(out)
    if t is None:
        t = _arrow_table([], schema)
    t = t.filter(pc.less(t.column("sample"), samples))
    t = t.sort_by("sample")
    # one row per sample (a resumed part may repeat a sample finished twice: identical by construction)
    idx = t.column("sample").to_numpy()
    keep = np.concatenate([[True], idx[1:] != idx[:-1]]) if len(idx) else np.zeros(0, bool)
    import pyarrow as pa
    t = t.filter(pa.array(keep))
    timing = {"worker_wall_s_per_sample": float(np.nanmean(t.column("_wall_s").to_numpy())) if len(t) else math.nan,
              "worker_cpu_s_per_sample": float(np.nanmean(t.column("_cpu_s").to_numpy())) if len(t) else math.nan}
    t = t.drop_columns([c for c in t.column_names if c.startswith("_")])
    schema = pa.schema([f for f in schema if not f.name.startswith("_")], metadata=schema.metadata)
    df = t.to_pandas()
    df.attrs.update(timing)
    spec = case.tolerances.spec
    zro = df[f"zro_{spec.scheme.replace('-', '_')}_deg_s"]
    df["pass"] = (df["status"] == "ok") & (df["split_hz"] <= spec.max_split_hz) & \
        (zro.abs() <= spec.max_zero_rate_offset_deg_per_s)
    table = pa.Table.from_pandas(df, preserve_index=False).replace_schema_metadata(schema.metadata)
    tmp = out / ".samples.parquet.tmp"
    pq.write_table(table, tmp)
    os.replace(tmp, out / "samples.parquet")
    df.to_csv(out / ".samples.csv.tmp", index=False, float_format="%.17g")
    os.replace(out / ".samples.csv.tmp", out / "samples.csv")
    return df


def _write_csv(path: Path, cols: dict) -> None:
    keys = [k for k, v in cols.items() if isinstance(v, list)]
    n = len(cols[keys[0]])
    lines = [",".join(keys)] + [",".join(f"{cols[k][i]:.10g}" for k in keys) for i in range(n)]
    if "yield_full_at_1" in cols:
        lines.append(f"# full-path yield at scale 1: {cols['yield_full_at_1']:.10g}")
    path.write_text("\n".join(lines) + "\n")


# ----------------------------------------------------------------------------- perturbation products
def _sensitivity_cached(out: Path, case, client):
    """The perturbation model, built once per study (FD tasks on the cluster) and kept in
    ``out/sensitivity.npz`` (pickled) for resumed runs."""
    import pickle
    path = out / "sensitivity.npz"
    if path.exists():
        try:
            with open(path, "rb") as fh:
                stored = pickle.load(fh)
            if stored.get("study_key") == study_key(case, "any") and stored.get("case_text") == case.text:
                return stored["model"]
        except Exception:  # noqa: BLE001 - an unreadable cache is rebuilt
            pass
    def submit(fn, *args):
        return client.submit(fn, *args, pure=False)
    sens = paths.sensitivity(case, submit=submit)
    tmp = out / ".sensitivity.tmp"
    with open(tmp, "wb") as fh:
        pickle.dump({"study_key": study_key(case, "any"), "case_text": case.text, "model": sens}, fh)
    os.replace(tmp, path)
    return sens


def _yield_curve(sens, case, samples: int) -> dict:
    """Yield of samples 0..N-1 with every tolerance × s (sampling.scaled), perturbation path."""
    tol = case.tolerances
    spec = tol.spec
    U = np.array([unit_sample(tol.seed, i, len(tol.parameters)) for i in range(samples)])
    ys = []
    for s in tol.yield_scales:
        rows = paths.perturbation_samples(sens, case, values_from_unit(tol.parameters, U, s), spec.added_damping)
        ok = [r["split_hz"] <= spec.max_split_hz
              and abs(r[f"zro_{spec.scheme.replace('-', '_')}_deg_s"]) <= spec.max_zero_rate_offset_deg_per_s
              for r in rows]
        ys.append(float(np.mean(ok)))
    return {"yield_perturbation": ys}


SOBOL_OUTPUTS = ("split_hz", "mode_angle_deg", "zro")


def sobol_indices(sens, case, base_samples: int, seed: int | None = None) -> dict:
    """First-order (S1) and total (ST) Sobol indices, with 95 % confidence half-widths, of split,
    mode angle and zero-rate offset (the spec's scheme) to each tolerance group, on the
    perturbation path: SALib's Saltelli design on the unit cube (base_samples × (G + 2) points,
    G groups) mapped through each parameter's inverse CDF, then ``SALib.analyze.sobol``."""
    from SALib.analyze import sobol as sobol_analyze
    from SALib.sample import sobol as sobol_sample
    tol = case.tolerances
    spec = tol.spec
    seed = tol.seed if seed is None else seed
    names = [p.name for p in tol.parameters]
    groups = [p.group for p in tol.parameters]
    problem = {"num_vars": len(names), "names": names, "bounds": [[0.0, 1.0]] * len(names),
               "groups": groups if len(set(groups)) > 1 else None}
    if problem["groups"] is None:
        del problem["groups"]
    n = 1 << max(1, int(math.ceil(math.log2(max(base_samples, 2)))))
    U = sobol_sample.sample(problem, n, calc_second_order=False, seed=seed)
    U = np.clip(U, 1e-12, 1 - 1e-12)
    rows = paths.perturbation_samples(sens, case, values_from_unit(tol.parameters, U), spec.added_damping)
    key = f"zro_{spec.scheme.replace('-', '_')}_deg_s"
    Y = {"split_hz": np.array([r.get("split_hz", math.nan) for r in rows]),
         "mode_angle_deg": np.array([r.get("mode_angle_deg", math.nan) for r in rows]),
         "zro": np.array([r.get(key, math.nan) for r in rows])}
    out = {"base_samples": n, "evaluations": int(len(U)), "zro_scheme": spec.scheme, "indices": {}}
    glist = list(dict.fromkeys(groups))
    for name, y in Y.items():
        if not np.all(np.isfinite(y)) or np.ptp(y) == 0:
            out["indices"][name] = None
            continue
        Si = sobol_analyze.analyze(problem, y, calc_second_order=False, print_to_console=False, seed=seed)
        out["indices"][name] = {g: {"S1": float(Si["S1"][k]), "S1_conf": float(Si["S1_conf"][k]),
                                    "ST": float(Si["ST"][k]), "ST_conf": float(Si["ST_conf"][k])}
                                for k, g in enumerate(glist)}
    return out


def _write_sobol_csv(path: Path, sobol: dict) -> None:
    lines = [f"# Sobol indices (SALib), perturbation path, {sobol['evaluations']} evaluations; zro = {sobol['zro_scheme']}",
             "output,tolerance,S1,S1_conf,ST,ST_conf"]
    for out_name, groups in sobol["indices"].items():
        for g, v in (groups or {}).items():
            lines.append(f"{out_name},{g},{v['S1']:.6g},{v['S1_conf']:.3g},{v['ST']:.6g},{v['ST_conf']:.3g}")
    path.write_text("\n".join(lines) + "\n")
