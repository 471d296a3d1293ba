"""Benchmark of the compensation studies (fem/studies): mechanical balancing (three FE re-solves)
and a five-parameter calibration on synthetic measurements.

    python bench/compensation.py [--quick] [--json]

* balance: the base-disk reference device (cases/reference_vcg.toml, the embedded default;
  default mesh, 17,817 DOFs with the trim sites; ``--device clamped``: the clamped device,
  15,760 DOFs) with 1 mg at 15°, 16 lip sites, continuous masses, three re-solves forced: wall and
  CPU seconds per FE solve and in total (run twice: the second run is the "warm" one — imports,
  the base superelement's cache);
* calibrate: the reference device on a base (solid base, coarse mesh 24 × 6, base 2 × 2) with
  the synthetic truth stem radius −5 %, e31 × 0.85, E + 2 %, 0.7 mg at 33° (τ 20/21 s at 30°
  given to the model: five parameters stem_radius, youngs_modulus, e31_scale, point_mass (2)):
  wall/CPU seconds, FE solves, model evaluations, recovered values.

``--quick`` uses the coarse clamped mesh for the balance. Peak memory (ru_maxrss) is reported.
The machine is shared: compare CPU seconds, not wall seconds, between runs.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
os.environ.setdefault("GYROFEM_QUIET", "1")


def _clock():
    return time.perf_counter(), time.process_time()


def _since(t):
    w, c = _clock()
    return round(w - t[0], 2), round(c - t[1], 2)


def bench_balance(quick: bool, device: str = "base") -> dict:
    from gyrofem.fem.case import load_case_text
    from gyrofem.studies.balance import balance
    name = "reference_vcg.toml" if device == "base" else "reference_vcg_clamped.toml"
    text = (ROOT / "cases" / name).read_text(encoding="utf-8")
    if quick:
        text = text.replace("n_circumferential = 40", "n_circumferential = 24").replace("n_axial = 12", "n_axial = 6")
    case = load_case_text(text + "\n[[imperfections.point_masses]]\nmass = 1.0e-6\ntheta_deg = 15.0\n", "bench_a.toml")
    runs = []
    for label in ("cold", "warm"):
        t = _clock()
        res = balance(case, resolution=0.0, max_resolves=3, target_split_hz=1e-9)     # force three re-solves
        wall, cpu = _since(t)
        runs.append({"run": label, "wall_s": wall, "cpu_s": cpu, "fe_solves": len(res.iterations) + 1,
                     "solve_s": [r["seconds"] for r in res.iterations],
                     "splits_hz": [r["split_hz"] for r in res.iterations]})
    return {"case": f"{name} + 1 mg at 15°", "mesh": "coarse" if quick else "default", "runs": runs}


def bench_calibration() -> dict:
    import numpy as np

    from gyrofem.fem.case import load_case_text
    from gyrofem.studies.calibrate import calibrate, synthetic
    from gyrofem.studies.measured import load_measurements_text
    ref = (ROOT / "cases" / "reference_vcg.toml").read_text(encoding="utf-8")
    for a, b in {"n_circumferential = 40": "n_circumferential = 24", "n_axial = 12": "n_axial = 6",
                 "base_radial_elements = 8": "base_radial_elements = 2", "disk_axial_elements = 12": "disk_axial_elements = 2",
                 "stem_axial_elements = 4": "stem_axial_elements = 2", "stem_radial_elements = 4": "stem_radial_elements = 1",
                 "corner_radial_elements = 4": "corner_radial_elements = 0", "foot_stub_layers = 4": "foot_stub_layers = 0",
                 'model = "superelement"': 'model = "solid"',
                 "quality_factor = 2400.0": "tau_1 = 20.0\ntau_2 = 21.0\naxis_deg = 30.0"}.items():
        ref = ref.replace(a, b)
    nominal = load_case_text(ref, "nominal.toml")
    truth = load_case_text(ref.replace("stem_radius = 4.5e-3", "stem_radius = 4.275e-3")
                           + "\n[materials.steel]\nyoungs_modulus = 214.2e9\n[materials.\"PZT-5A\"]\ne31_scale = 0.85\n"
                             "[[imperfections.point_masses]]\nmass = 0.7e-6\ntheta_deg = 33.0\n", "truth.toml")
    template = load_measurements_text(TEMPLATE, "template")
    t = _clock()
    meas = synthetic(truth, template)
    synth = _since(t)
    t = _clock()
    cal = calibrate(nominal, meas, ["stem_radius", "youngs_modulus", "e31_scale", "point_mass"])
    wall, cpu = _since(t)
    truth_v = [0.95, 1.02, 0.85, 0.7, 33.0]
    return {"parameters": cal.names, "fitted": cal.values.tolist(), "truth": truth_v,
            "relative_or_abs_error": [float((v - tv) / tv) if n != "point_mass_angle_deg" else float(v - tv)
                                      for n, v, tv in zip(cal.names, cal.values, truth_v)],
            "standard_errors": cal.standard_errors.tolist(),
            "within_3_se": bool(np.all(np.abs(cal.values - truth_v) < 3 * cal.standard_errors)),
            "wall_s": wall, "cpu_s": cpu, "synthetic_wall_s": synth[0], "fe_solves": cal.fe_solves,
            "model_evaluations": cal.evaluations, "warnings": cal.warnings}


TEMPLATE = """
[pair]
mean_frequency_hz = 1.0
mean_frequency_sigma_hz = 1.0
split_hz = 1.0
split_sigma_hz = 1.0
mode_angle_deg = 1.0
mode_angle_sigma_deg = 1.0
[[modes]]
n = 1
m = 1
frequency_hz = 1.0
sigma_hz = 1.0
[[modes]]
n = 3
m = 1
frequency_hz = 1.0
sigma_hz = 1.0
[[k_eff]]
net = "primary_drive"
value = 1.0
sigma = 1.0
[[low_frequency_response]]
drive = "primary_drive"
sense = "primary_sense"
frequency_hz = 1000.0
value = 1.0
sigma = 1.0
"""


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true")
    p.add_argument("--json", action="store_true")
    p.add_argument("--only", choices=("balance", "calibrate"), default=None)
    p.add_argument("--device", choices=("base", "clamped"), default="base", help="balance: the base-disk (default) "
                   "or the clamped reference device")
    a = p.parse_args()
    out = {"cpu_count": os.cpu_count(), "load_average_start": os.getloadavg()}
    if a.only in (None, "balance"):
        out["balance"] = bench_balance(a.quick, a.device)
    if a.only in (None, "calibrate"):
        out["calibrate"] = bench_calibration()
    out["load_average_end"] = os.getloadavg()
    out["peak_rss_mb"] = round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1)
    print(json.dumps(out, indent=None if a.json else 1, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())
