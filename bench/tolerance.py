"""Tolerance studies: the pair model against the full chain (accuracy, envelope of validity) and
throughput (full path per sample, perturbation path, 1 -> 2 Dask workers). Prints its figures;
``--json FILE`` writes them.

    python bench/tolerance.py validate [--samples 50] [--mesh 24x6] [--workers 2]
    python bench/tolerance.py masses [--samples 15] [--mesh 40x6]
    python bench/tolerance.py throughput [--full-samples 3] [--scaling-samples 16]
    python bench/tolerance.py scaling [--scaling-samples 16]
    python bench/tolerance.py base-steel

validate: the clamped reference device (coarse mesh) with small tolerances on every plate (Δθ,
Δz, rotation, e31, ε33, s11), the steel (E, ρ), thickness harmonics 2, 3, 4 and ovality (random
phases); ``--samples`` devices by both paths (full path on a Dask LocalCluster). Reported: split
relative error, mode-angle error, FTR zero-rate-offset error. Envelope: the same unit samples
with every imperfection × s (fem/studies/sampling.scaled; s = 1.5 … 8), ``--envelope-samples`` (16)
devices per s: where the errors pass 2 % / 0.5°. No point masses here: on a 24-around mesh a mass's grid line alone splits the pair
by 0.3-0.4 Hz (the full path's discretisation error; tests/tolerance_cases.py); ``masses`` runs
them at 40 around, between the plates.

throughput: seconds per full-path sample (wall and CPU, in this process) on the reference
device on its base disk (one base superelement for every sample: the shell-foot tie keeps it
for misplaced plates, thickness harmonics and the wall's steel scatter), and on the clamped
reference device; perturbation-path samples per second (in this process, and through a Dask
study); then ``scaling``.

scaling: full-path Dask studies of ``--scaling-samples`` (16) samples of the base-disk reference
device (plates, 4th harmonic, wall E) with 1 and 2 workers: efficiency t1 / (2 t2) by wall time
(samples phase, and whole study), and by the workers' CPU time (t1_cpu / t2_cpu per sample: what
the second worker costs when the machine has no free core), with where the time went (cluster
start, per-worker warm-up, client CPU, workers' busy fraction, the full path's stages, each
worker's first-sample extra). The machine may be shared: wall times are what this run measured,
with the load average.

base-steel: why [tolerances.steel] scatters the wall only — the reference device's n = 2 pair
with the wall's E + 1 %, with the base's E + 1 % (a second base superelement, generated once)
and with both.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

ROOT = os.path.join(os.path.dirname(__file__), "..")

VALIDATE = """
[case]
name = "tolerance_validate"
[supports.base]
type = "clamped"
[mesh]
n_circumferential = {nc}
n_axial = {na}
[tolerances]
seed = 2026
[tolerances.ceramics]
dtheta_deg = {{dist = "normal", sigma = 0.03}}
dz = {{dist = "normal", sigma = 5e-6}}
rotation_deg = {{dist = "normal", sigma = 0.2}}
e31 = {{dist = "normal", sigma = 0.02}}
eps33 = {{dist = "normal", sigma = 0.02}}
s11 = {{dist = "normal", sigma = 0.01}}
[tolerances.steel]
youngs_modulus = {{dist = "normal", sigma = 0.005}}
density = {{dist = "normal", sigma = 0.005}}
[[tolerances.thickness_harmonics]]
order = 4
amplitude = {{dist = "uniform", low = 2e-4, high = 6e-4}}
[[tolerances.thickness_harmonics]]
order = 2
amplitude = {{dist = "normal", sigma = 5e-4}}
[[tolerances.thickness_harmonics]]
order = 3
amplitude = {{dist = "normal", sigma = 5e-4}}
[tolerances.ovality]
amplitude = {{dist = "normal", sigma = 1e-6}}
"""

MASSES = """
[case]
name = "tolerance_masses"
[supports.base]
type = "clamped"
[mesh]
n_circumferential = {nc}
n_axial = {na}
[tolerances]
seed = 99
[[tolerances.point_masses]]
mass = {{dist = "uniform", low = 3e-7, high = 1e-6}}
theta_deg = {{dist = "uniform", low = 12.0, high = 33.0}}
[[tolerances.point_masses]]
mass = {{dist = "uniform", low = 3e-7, high = 1e-6}}
theta_deg = {{dist = "uniform", low = 102.0, high = 123.0}}
location = "wall"
z = 5e-3
[[tolerances.thickness_harmonics]]
order = 4
amplitude = {{dist = "uniform", low = 0.0, high = 4e-4}}
"""


def _mesh(text):
    nc, na = (int(x) for x in text.lower().split("x"))
    return nc, na


def _compare(case, sens, U, scale, workers, label):
    from gyrofem.studies import paths
    from gyrofem.studies.sampling import values_from_unit
    from gyrofem.studies.tolerance import _Cluster, full_task
    tol = case.tolerances
    V = values_from_unit(tol.parameters, U, scale)
    pert = paths.perturbation_samples(sens, case, V)
    t0 = time.perf_counter()
    with _Cluster(workers, None) as client:
        cf = client.scatter(case, broadcast=True, hash=False)
        futs = [client.submit(full_task, cf, i, V[i], 1.0, pure=False) for i in range(len(V))]
        full = [f.result() for f in futs]
    wall = time.perf_counter() - t0
    rows = []
    for i, (f, p) in enumerate(zip(full, pert)):
        if f["status"] != "ok":
            rows.append({"sample": i, "error": f["error"]})
            continue
        rows.append({"sample": i, "split_full": f["split_hz"], "split_pert": p["split_hz"],
                     "split_rel_err": p["split_hz"] / f["split_hz"] - 1.0,
                     "angle_full": f["mode_angle_deg"], "angle_pert": p["mode_angle_deg"],
                     "angle_err_deg": math.remainder(p["mode_angle_deg"] - f["mode_angle_deg"], 90.0),
                     "zro_ftr_full": f["zro_ftr_deg_s"], "zro_ftr_pert": p["zro_ftr_deg_s"],
                     "zro_ftr_rel_err": p["zro_ftr_deg_s"] / f["zro_ftr_deg_s"] - 1.0 if f["zro_ftr_deg_s"] else math.nan,
                     "freq_err_hz": p["frequency_hz"] - f["frequency_hz"]})
    # the full path remeshes each device: beyond some imperfection size the mesher adapts its
    # lattice to the imperfect device (another topology), so full and pair model no longer see
    # the same discretisation; such devices are flagged and the errors also given without them
    from gyrofem import meshes
    from gyrofem.studies.sampling import apply

    def topology(v):
        m = meshes.build(apply(case, v))
        return (len(m.shell.elements), tuple(len(p.points) for p in m.solids))
    nominal = topology(0.0 * V[0] + paths._neutral(tol))
    for r in rows:
        if "error" not in r:
            r["same_topology"] = topology(V[r["sample"]]) == nominal
    ok = [r for r in rows if "error" not in r]
    same = [r for r in ok if r["same_topology"]]
    summary = {"label": label, "scale": scale, "samples": len(rows), "failed": len(rows) - len(ok),
               "remeshed": len(ok) - len(same),
               "max_abs_split_rel_err_same_mesh": max(abs(r["split_rel_err"]) for r in same) if same else None,
               "max_abs_angle_err_deg_same_mesh": max(abs(r["angle_err_deg"]) for r in same) if same else None,
               "full_wall_s": wall,
               "split_hz_range": [min(r["split_full"] for r in ok), max(r["split_full"] for r in ok)] if ok else None,
               "max_abs_split_rel_err": max(abs(r["split_rel_err"]) for r in ok) if ok else None,
               "p95_abs_split_rel_err": float(np.quantile([abs(r["split_rel_err"]) for r in ok], 0.95)) if ok else None,
               "max_abs_angle_err_deg": max(abs(r["angle_err_deg"]) for r in ok) if ok else None,
               "max_abs_zro_ftr_rel_err": max(abs(r["zro_ftr_rel_err"]) for r in ok) if ok else None,
               "max_abs_freq_err_hz": max(abs(r["freq_err_hz"]) for r in ok) if ok else None}
    return summary, rows


def validate(args, text, scales):
    from gyrofem.fem.case import load_case_text
    from gyrofem.studies.sampling import unit_sample
    from gyrofem.studies.tolerance import _Cluster
    from gyrofem.studies import paths
    nc, na = _mesh(args.mesh)
    case = load_case_text(text.format(nc=nc, na=na), "bench")
    tol = case.tolerances
    t0, c0 = time.perf_counter(), time.process_time()
    with _Cluster(args.workers, None) as client:
        sens = paths.sensitivity(case, submit=lambda fn, *a: client.submit(fn, *a, pure=False))
    gen = {"coordinates": len(sens.coords), "model_builds": 2 * len(sens.coords) + 1,
           "wall_s": time.perf_counter() - t0, "cpu_s_client": time.process_time() - c0, "ndof": sens.ndof}
    print(f"perturbation model: {gen['coordinates']} coordinates, {gen['model_builds']} model builds, "
          f"{gen['wall_s']:.1f} s wall on {args.workers} workers ({sens.ndof} DOFs)")
    U = np.array([unit_sample(tol.seed, i, len(tol.parameters)) for i in range(args.samples)])
    main, rows = _compare(case, sens, U, 1.0, args.workers, "tolerances as given")
    print(json.dumps(main))
    envelope = []
    for s in scales:
        e, erows = _compare(case, sens, U[:args.envelope_samples], s, args.workers, f"scale {s:g}")
        e["rows"] = erows
        envelope.append(e)
        print(json.dumps({k: v for k, v in e.items() if k != "rows"}))
    return {"case": case.text, "generation": gen, "comparison": main, "rows": rows, "envelope": envelope}


def throughput(args):
    from gyrofem.fem.case import load_case_text
    from gyrofem.studies import paths
    from gyrofem.studies.sampling import unit_sample, values_from_unit
    from gyrofem.studies.tolerance import run_tolerance_study
    os.environ["GYROFEM_QUIET"] = "1"
    out = {}

    def per_sample(case_text, source, label, n):
        case = load_case_text(case_text, source)
        tol = case.tolerances
        times, stages = [], []
        for i in range(n):
            v = values_from_unit(tol.parameters, unit_sample(tol.seed, i, len(tol.parameters)))
            t, c = time.perf_counter(), time.process_time()
            st = {}
            m = paths.full_sample(case, v, stages=st)
            times.append((time.perf_counter() - t, time.process_time() - c))
            stages.append({k: [round(x, 3) for x in wc] for k, wc in st.items()})
        w = [a for a, _ in times]
        cp = [b for _, b in times]
        out[label] = {"samples": n, "wall_s": w, "cpu_s": cp, "median_wall_s": float(np.median(w)),
                      "median_cpu_s": float(np.median(cp)), "last_split_hz": m["split_hz"],
                      "stages_wall_cpu_s": stages, "load_average": os.getloadavg()}
        print(label, json.dumps(out[label]))

    ref = open(os.path.join(ROOT, "cases", "reference_vcg.toml")).read().split("[analysis]")[0]
    clamped = open(os.path.join(ROOT, "cases", "reference_vcg_clamped.toml")).read()
    # the tolerances of reference_scaling_case, cumulatively: plates; + a 4th harmonic; + wall E
    plates = SCALING_TOLERANCES.split("[[tolerances.thickness_harmonics]]")[0]
    harm = SCALING_TOLERANCES.split("[tolerances.steel]")[0]
    steel = "[tolerances.steel]" + SCALING_TOLERANCES.split("[tolerances.steel]")[1]
    # warm the base superelement cache (generation pass) before timing
    t, c = time.perf_counter(), time.process_time()
    _, m0 = paths.build_model(load_case_text(ref, "reference"))
    se = next(iter(m0.info.superelements.values()))
    out["base_generation"] = {"wall_s": time.perf_counter() - t, "cpu_s": time.process_time() - c,
                              "cache_hit": se.cache_hit, "generation_s": se.generation_s}
    print("base superelement", json.dumps(out["base_generation"]))
    per_sample(ref + plates, "reference+plates", "reference device (base superelement), plates misplaced", args.full_samples)
    per_sample(ref + harm, "reference+h4", "reference device (base superelement), plates + 4th harmonic", args.full_samples)
    per_sample(ref + harm + steel, "reference+h4+steel", "reference device (base superelement), plates + 4th harmonic + wall E",
               args.full_samples)
    per_sample(clamped + harm, "clamped+h4", "clamped reference device, plates + 4th harmonic", args.full_samples)

    # perturbation throughput: 8 plates' Δθ + a 4th harmonic (10 linear coordinates; the cost per
    # sample grows only mildly with the coordinate count: one (S, C) x (C, 2, 2) product)
    coarse = (clamped.replace("n_circumferential = 40", "n_circumferential = 24").replace("n_axial = 12", "n_axial = 6")
              .split("[analysis]")[0] + harm)
    case = load_case_text(coarse, "coarse")
    sens = paths.sensitivity(case)
    tol = case.tolerances
    U = np.array([unit_sample(tol.seed, i, len(tol.parameters)) for i in range(20000)])
    V = values_from_unit(tol.parameters, U)
    t, c = time.perf_counter(), time.process_time()
    paths.perturbation_samples(sens, case, V)
    dt, dc = time.perf_counter() - t, time.process_time() - c
    out["perturbation_in_process"] = {"samples": len(V), "wall_s": dt, "cpu_s": dc, "samples_per_s": len(V) / dt}
    print("perturbation path in process", json.dumps(out["perturbation_in_process"]))
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "coarse.toml")
        open(path, "w").write(coarse)
        r = run_tolerance_study(path, 20000, out=os.path.join(tmp, "p"), method="perturbation", workers=2,
                                sobol_samples=0, progress=False)
        out["perturbation_dask_2_workers"] = {"samples": 20000, "samples_s": r.timings["samples_s"],
                                              "samples_per_s": 20000 / r.timings["samples_s"],
                                              "perturbation_model_s": r.timings.get("perturbation_model_s")}
        print("perturbation path, Dask study", json.dumps(out["perturbation_dask_2_workers"]))
    assert ref + harm + steel == reference_scaling_case()
    out["scaling_full"] = scaling(reference_scaling_case(), args.scaling_samples)
    os.environ.pop("GYROFEM_QUIET", None)
    out["load_average"] = os.getloadavg()
    return out


def scaling(case_text: str, samples: int, worker_counts=(1, 2)) -> dict:
    """Full-path Dask studies of ``samples`` samples with 1 and 2 workers, and where each one's
    time went: cluster start (worker processes) and the workers' warm-up (imports, once per
    worker), the samples phase, the client's CPU in it (Parquet parts, scheduler of the
    LocalCluster), the workers' busy fraction (Σ worker wall / (workers × samples phase)), the
    full path's stages per sample (wall and CPU) and each worker's first-sample extra CPU."""
    from gyrofem.studies.tolerance import run_tolerance_study
    scal = {}
    with tempfile.TemporaryDirectory() as tmp:
        spath = os.path.join(tmp, "scaling.toml")
        open(spath, "w").write(case_text)
        for k in worker_counts:
            la = os.getloadavg()
            t, c = time.perf_counter(), time.process_time()
            r = run_tolerance_study(spath, samples, out=os.path.join(tmp, f"s{k}"), method="full", workers=k,
                                    sobol_samples=0, progress=False)
            tm = r.timings
            scal[k] = {"samples_s": tm["samples_s"], "wall_s": tm["wall_s"], "cpu_s_client_total": time.process_time() - c,
                       "cluster_start_s": tm["cluster_start_s"], "worker_warmup_s": tm["worker_warmup_s"],
                       "samples_client_cpu_s": tm["samples_client_cpu_s"],
                       "worker_wall_s_per_sample": tm["worker_wall_s_per_sample"],
                       "worker_cpu_s_per_sample": tm["worker_cpu_s_per_sample"],
                       "worker_busy_fraction": tm.get("worker_busy_fraction"),
                       "first_sample_extra_cpu_s": tm.get("first_sample_extra_cpu_s"),
                       "stage_wall_s_per_sample": tm.get("stage_wall_s_per_sample"),
                       "stage_cpu_s_per_sample": tm.get("stage_cpu_s_per_sample"),
                       "workers_used": tm.get("workers_used"), "failed": r.n_failed,
                       "load_average_before": la, "load_average_after": os.getloadavg()}
            print("scaling", k, json.dumps(scal[k]), flush=True)
    res = {"samples": samples, "workers": scal}
    if 1 in scal and 2 in scal:
        res["efficiency_1_to_2_wall_samples_phase"] = scal[1]["samples_s"] / (2 * scal[2]["samples_s"])
        res["efficiency_1_to_2_wall_whole_study"] = scal[1]["wall_s"] / (2 * scal[2]["wall_s"])
        res["efficiency_1_to_2_cpu"] = scal[1]["worker_cpu_s_per_sample"] / scal[2]["worker_cpu_s_per_sample"]
        print(f"1 -> 2 workers, {samples} samples: wall efficiency {res['efficiency_1_to_2_wall_samples_phase']:.3f} "
              f"(samples phase), {res['efficiency_1_to_2_wall_whole_study']:.3f} (whole study); worker CPU per sample "
              f"{scal[1]['worker_cpu_s_per_sample']:.2f} -> {scal[2]['worker_cpu_s_per_sample']:.2f} s "
              f"(CPU efficiency {res['efficiency_1_to_2_cpu']:.3f}); busy fraction "
              f"{scal[1]['worker_busy_fraction']:.3f} / {scal[2]['worker_busy_fraction']:.3f}; load average "
              f"{scal[1]['load_average_before'][0]:.1f} -> {scal[2]['load_average_after'][0]:.1f}", flush=True)
    return res


def reference_scaling_case() -> str:
    """The base-disk reference device (default mesh) with plates misplaced, a 4th harmonic and
    the wall's E scattered: the device of ``throughput``'s and ``scaling``'s 1 -> 2 workers."""
    ref = open(os.path.join(ROOT, "cases", "reference_vcg.toml")).read().split("[analysis]")[0]
    return ref + SCALING_TOLERANCES


SCALING_TOLERANCES = """
[tolerances]
seed = 1
[tolerances.ceramics]
dtheta_deg = {dist = "normal", sigma = 0.05}
[[tolerances.thickness_harmonics]]
order = 4
amplitude = {dist = "uniform", low = 1e-4, high = 4e-4}
[tolerances.steel]
youngs_modulus = {dist = "normal", sigma = 0.01}
"""


def base_steel(args):
    """n = 2 pair of the reference device with the wall's, the base's and both E + 1 %."""
    import dataclasses

    from gyrofem.fem.case import load_case_text
    from gyrofem.studies import paths
    from gyrofem.studies.sampling import apply
    os.environ["GYROFEM_QUIET"] = "1"
    ref = open(os.path.join(ROOT, "cases", "reference_vcg.toml")).read().split("[analysis]")[0]
    case = load_case_text(ref + "\n[tolerances]\nseed = 1\n[tolerances.steel]\nyoungs_modulus = {dist = \"normal\", sigma = 0.01}\n",
                          "reference+steel")
    E = case.material("steel").youngs_modulus

    def pair(c):
        t, cp = time.perf_counter(), time.process_time()
        _, model = paths.build_model(c)
        g = paths.reduce_pair(model, c).generic_gyro_parameters()
        return {"frequency_hz": g["frequency_hz"], "split_hz": g["split_hz"], "bryan_factor": g["bryan_factor"],
                "wall_s": time.perf_counter() - t, "cpu_s": time.process_time() - cp}

    both = dataclasses.replace(case, material_overrides={**case.material_overrides, "steel": {"youngs_modulus": 1.01 * E}})
    out = {"nominal": pair(apply(case, [0.0])), "wall_E_plus_1pc": pair(apply(case, [0.01])),
           "wall_and_base_E_plus_1pc": pair(both)}
    f0 = out["nominal"]["frequency_hz"]
    for k in ("wall_E_plus_1pc", "wall_and_base_E_plus_1pc"):
        out[k]["relative_frequency_change"] = out[k]["frequency_hz"] / f0 - 1.0
    out["base_share_of_frequency_change"] = 1.0 - (out["wall_E_plus_1pc"]["relative_frequency_change"]
                                                   / out["wall_and_base_E_plus_1pc"]["relative_frequency_change"])
    print(json.dumps(out, indent=1))
    return out


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=("validate", "masses", "throughput", "scaling", "base-steel"))
    ap.add_argument("--samples", type=int, default=50)
    ap.add_argument("--mesh", default="24x6")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--full-samples", type=int, default=3)
    ap.add_argument("--envelope-samples", type=int, default=16, help="devices per scale factor of the envelope")
    ap.add_argument("--scaling-samples", type=int, default=16)
    ap.add_argument("--json", default=None, help="write the figures to this file")
    args = ap.parse_args(argv)
    os.environ.setdefault("GYROFEM_QUIET", "1")
    if args.what == "validate":
        res = validate(args, VALIDATE, (1.5, 2.0, 3.0, 4.0, 6.0, 8.0))
    elif args.what == "masses":
        if args.mesh == "24x6":
            args.mesh = "40x6"
        res = validate(args, MASSES, (2.0, 4.0))
    elif args.what == "scaling":
        res = scaling(reference_scaling_case(), args.scaling_samples)
    elif args.what == "base-steel":
        res = base_steel(args)
    else:
        res = throughput(args)
    res["load_average_end"] = os.getloadavg()
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(res, fh, indent=1, default=float)
    return res


if __name__ == "__main__":
    main()
