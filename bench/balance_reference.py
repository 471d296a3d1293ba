"""Balancing and identification measured on the base-disk reference device (cases/reference_vcg.toml,
the embedded default; default mesh unless ``--quick``): the numbers of the compensation note.

    python bench/balance_reference.py [--quick] [--only balance|sensitivity|experiment|lattice|floor]
                                      [--cases a,b,c,d] [-o OUT.json] [--figure PNG]

* balance: imperfections (a) 1 mg at 15°, (b) plate 3 by 1° and 0.1 mm, (c) a 1 % 4th thickness
  harmonic at 10°, (d) all three; 16 lip sites; added mass and removal (material from the lip
  elements, fem.assembly.removal), each at 0.01 mg resolution and continuous; ≤ 3 FE re-solves;
  the written trimmed case solved afresh. Per run: split before, per iteration, fresh, the
  design's quantization floor, the trim, wall/CPU seconds.
* sensitivity: 0.1 mg at a site above a plate (0°) and between plates (67.5°) on the device (a):
  the FE split-vector change against m·dP/dm (gyrofem.studies.pair2).
* experiment: the dissertation's §2.4.2 experiment (Figs. 2.5/2.6): (b) balanced at 16 sites,
  0.01 mg, Q = 1600; + 1.55 mg at 22.5°; drive → sense at the 90° and 45° pairs; identification
  from the "after" curves with 0.1 % noise; the figure (``--figure``).
* lattice: the 0.01 mg trim at a second row of 16 sites 11.25° from the first (32 lip sites:
  the split vector's site directions 4θ_s every 45° instead of 90°).
* floor: the first-order 0.01 mg floor at 16 sites by brute force on the FE site gradients
  (independent of the MILP design), base-disk and clamped devices with (a).

(b)/(d) use plate 3 (90°): with the 4th harmonic at 10° plate 2's flat narrows and a 1° shift no
longer fits its clearance (the case loader refuses it). The machine may be shared: wall and CPU
seconds and the load average are reported.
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
os.environ.setdefault("GYROFEM_QUIET", "1")

MASS_15 = "\n[[imperfections.point_masses]]\nmass = 1.0e-6\ntheta_deg = 15.0\n"
PLATE = "\n[[ceramics.misplacement]]\nceramic = 3\ndtheta_deg = 1.0\ndz = 0.1e-3\n"
HARM4 = "\n[[imperfections.thickness_harmonics]]\norder = 4\namplitude = 0.01\nphase_deg = 10.0\n"
CASES = {"a": MASS_15, "b": PLATE, "c": HARM4, "d": MASS_15 + PLATE + HARM4}
QUICK = {"n_circumferential = 40": "n_circumferential = 16", "n_axial = 12": "n_axial = 4",
         "base_radial_elements = 8": "base_radial_elements = 1", "disk_axial_elements = 12": "disk_axial_elements = 1",
         "stem_axial_elements = 4": "stem_axial_elements = 1", "stem_radial_elements = 4": "stem_radial_elements = 1",
         "corner_radial_elements = 4": "corner_radial_elements = 0", "foot_stub_layers = 4": "foot_stub_layers = 0"}


def _clock():
    return time.perf_counter(), time.process_time()


def _since(t):
    w, c = _clock()
    return round(w - t[0], 2), round(c - t[1], 2)


def device(extra: str, quick: bool, q: float | None = None):
    from gyrofem.fem.case import load_case_text
    text = (ROOT / "cases" / "reference_vcg.toml").read_text(encoding="utf-8")
    if quick:
        for a, b in QUICK.items():
            text = text.replace(a, b)
    if q is not None:
        text = text.replace("quality_factor = 2400.0", f"quality_factor = {q!r}")
    return load_case_text(text + extra, "reference_vcg.toml" + (" (quick)" if quick else ""))


def run_balance(label: str, extra: str, quick: bool, removal, resolution_mg: float, sites=None) -> dict:
    from gyrofem.studies.balance import MG, balance, verify
    case = device(extra, quick)
    t = _clock()
    res = balance(case, sites=sites, resolution=resolution_mg * MG, removal=removal, max_resolves=3)
    fresh = verify(res.trimmed_text, "trimmed.toml",
                   target_hz=float(sum(res.before["frequencies_hz"]) / 2) if removal == "point" else None)
    wall, cpu = _since(t)
    trim = {f"{s.theta_deg:g}": round(float(m) / MG, 6) for s, m in zip(res.sites, res.masses_kg) if m}
    return {"case": label, "removal": removal or False, "resolution_mg": resolution_mg, "sites": len(res.sites),
            "before_hz": res.before["split_hz"], "before_angle_deg": res.before["mode_angle_deg"],
            "iterations_hz": [r["split_hz"] for r in res.iterations], "fe_resolves": len(res.iterations) - 1,
            "fresh_hz": fresh["split_hz"], "converged": res.converged,
            "quantization_floor_hz": res.quantization_floor_hz, "trim_mg": trim,
            "total_mg": round(float(sum(abs(m) for m in res.masses_kg)) / MG, 6), "wall_s": wall, "cpu_s": cpu}


def bench_balance(quick: bool, cases=tuple(CASES)) -> list:
    out = []
    for label in cases:
        extra = CASES[label]
        for removal in (False, "elements"):
            for res in (0.01, 0.0):
                r = run_balance(label, extra, quick, removal, res)
                print(json.dumps(r), file=sys.stderr, flush=True)
                out.append(r)
    return out


def bench_sensitivity(quick: bool) -> list:
    import numpy as np
    from gyrofem.studies.balance import MG, case_with_trim, lip_sites, site_gradients
    from gyrofem.studies.pair2 import solve_case
    case = device(MASS_15, quick)
    sites = lip_sites(case, 16)
    out = []
    for removal in (None, "elements"):
        _, trial0 = case_with_trim(case, sites, np.zeros(16), removal=removal)
        mesh, model, _, _, st0 = solve_case(trial0)
        G = site_gradients(mesh, model, st0, trial0, sites, removal)
        for j in (0, 3):
            m = np.zeros(16)
            m[j] = (-0.1 if removal else 0.1) * MG
            _, trial = case_with_trim(case, sites, m, removal=removal)
            st = solve_case(trial)[-1]
            fd = st.split_vector_hz - st0.split_vector_hz
            first = G[:, j] * m[j]
            out.append({"removal": removal or False, "site_deg": sites[j].theta_deg, "mass_mg": m[j] / MG,
                        "fd_hz": fd.tolist(), "first_order_hz": first.tolist(),
                        "vector_error": float(np.linalg.norm(fd - first) / np.linalg.norm(fd)),
                        "split_change_fd_hz": st.split_hz - st0.split_hz,
                        "split_change_first_hz": float(np.hypot(*(st0.split_vector_hz + first)) - st0.split_hz)})
            print(json.dumps(out[-1]), file=sys.stderr, flush=True)
    return out


def bench_experiment(quick: bool, figure: str | None) -> dict:
    from gyrofem.fem.case import load_case_text
    from gyrofem.studies.balance import MG, balance
    from gyrofem.studies.identify import experiment, identify, plot
    case = device(PLATE.replace("ceramic = 3", "ceramic = 2"), quick, q=1600.0)
    t = _clock()
    res = balance(case, resolution=0.01 * MG, max_resolves=3)
    balanced = load_case_text(res.trimmed_text, "balanced.toml")
    t_bal = _since(t)
    t = _clock()
    exp = experiment(balanced, points=81 if quick else 161)
    t_exp = _since(t)
    t = _clock()
    ident = identify(balanced, exp["frequencies_hz"], exp["after"])
    t_id = _since(t)
    if figure:
        plot(figure, exp, ident, "reference_vcg (base disk): the dissertation's §2.4.2 experiment, computed")
    import numpy as np
    return {"unbalanced_hz": res.before["split_hz"], "balanced_hz": exp["pair_before"]["split_hz"],
            "balance_iterations_hz": [r["split_hz"] for r in res.iterations],
            "after": exp["pair_after"], "identified": ident,
            "max_45deg_before": float(np.max(exp["before"]["secondary_sense"])),
            "max_45deg_after": float(np.max(exp["after"]["secondary_sense"])),
            "points_per_curve": len(exp["frequencies_hz"]),
            "seconds": {"balance": t_bal, "experiment": t_exp, "identify": t_id}}


def bench_lattice(quick: bool, cases=tuple(CASES)) -> list:
    from gyrofem.studies.balance import lip_sites, sites_at
    case = device("", quick)
    two_rows = sites_at(case, [s.theta_deg for s in lip_sites(case, 16)] + [s.theta_deg + 11.25 for s in lip_sites(case, 16)])
    out = []
    for label in cases:
        r = run_balance(label, CASES[label], quick, False, 0.01, sites=two_rows)
        r["layout"] = "32 lip sites (16 + 16 at +11.25°)"
        print(json.dumps(r), file=sys.stderr, flush=True)
        out.append(r)
    return out


def bench_floor(quick: bool, label: str = "a", clamped: bool = False) -> dict:
    """First-order 0.01 mg floor at 16 lip sites by brute force on the FE site gradients G (not the
    MILP): per split component c, min over n ≥ 0 (≤ 400 quanta, at most two sites) of
    |P_c + Σ n_i G_c,i| — with the sites of the one direction that reduces P_c ("coarse": as many
    quanta as one site needs) and with the sites of both directions; cross terms neglected."""
    import itertools

    import numpy as np

    from gyrofem.fem.case import load_case_text
    from gyrofem.studies.balance import MG, case_with_trim, lip_sites, site_gradients
    from gyrofem.studies.pair2 import solve_case
    if clamped:
        case = load_case_text((ROOT / "cases" / "reference_vcg_clamped.toml").read_text(encoding="utf-8") + CASES[label],
                              "reference_vcg_clamped.toml")
    else:
        case = device(CASES[label], quick)
    sites = lip_sites(case, 16)
    _, trial = case_with_trim(case, sites, np.zeros(16))
    mesh, model, _, _, st = solve_case(trial)
    G = site_gradients(mesh, model, st, trial, sites) * 0.01 * MG * 1e3       # mHz per quantum
    P = st.split_vector_hz * 1e3
    group = np.round(np.degrees(np.arctan2(G[1], G[0])) % 360 / 90).astype(int) % 4    # +x, +y, −x, −y
    n = np.arange(401)

    def floor(c, groups):
        cand = [k for k in range(16) if group[k] in groups]
        best = abs(P[c])
        for i, j in itertools.combinations_with_replacement(cand, 2):
            v = np.abs(P[c] + n[:, None] * G[c, i] + (n[None, :] * G[c, j] if i != j else 0.0))
            best = min(best, float(v.min()))
        return best
    reduce = [2 if P[0] > 0 else 0, 3 if P[1] > 0 else 1]
    coarse = [floor(c, [reduce[c]]) for c in (0, 1)]
    both = [floor(0, [0, 2]), floor(1, [1, 3])]
    mag = np.linalg.norm(G, axis=0)
    return {"device": case.source + f" ({label})", "split_mhz": float(np.hypot(*P)),
            "step_per_quantum_mhz": [float(mag.min()), float(mag.max())],
            "floor_one_direction_mhz": float(np.hypot(*coarse)), "floor_both_directions_mhz": float(np.hypot(*both))}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="coarsest mesh (16 × 4, base 1 × 1)")
    p.add_argument("--only", choices=("balance", "sensitivity", "experiment", "lattice", "floor"), default=None)
    p.add_argument("--cases", default="a,b,c,d", help="imperfections for balance/lattice (default a,b,c,d)")
    p.add_argument("-o", "--output", default=None, help="write the JSON here too")
    p.add_argument("--figure", default=None, help="PNG of the experiment")
    a = p.parse_args()
    out = {"cpu_count": os.cpu_count(), "load_average_start": os.getloadavg(), "mesh": "quick" if a.quick else "default"}
    t = _clock()
    cases = [c.strip() for c in a.cases.split(",") if c.strip()]
    if any(c not in CASES for c in cases):
        p.error(f"--cases: expected some of a,b,c,d, got {a.cases!r}")
    for name, fn in (("sensitivity", lambda: bench_sensitivity(a.quick)), ("balance", lambda: bench_balance(a.quick, cases)),
                     ("experiment", lambda: bench_experiment(a.quick, a.figure)),
                     ("lattice", lambda: bench_lattice(a.quick, cases)),
                     ("floor", lambda: [bench_floor(a.quick), bench_floor(a.quick, clamped=True)])):
        if a.only in (None, name):
            out[name] = fn()
    out["total_wall_cpu_s"] = _since(t)
    out["load_average_end"] = os.getloadavg()
    out["peak_rss_mb"] = round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1)
    text = json.dumps(out, indent=1, default=float)
    if a.output:
        Path(a.output).write_text(text + "\n", encoding="utf-8")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
