"""Eigen-solver benchmark: cost of the Sturm-checked solve against one factorization, peak memory.

    python bench/eigen.py                      # clamped device at about 10k, 34k, 79k, 149k, 205k DOFs
    python bench/eigen.py --sizes 40x12 --pair # one size (elements around x along), with pair + Bryan
    python bench/eigen.py --repeat 3 --below-hz 2e5 --case cases/reference_vcg.toml

Each size runs in its own process (so that the peak resident memory, ``ru_maxrss``, is that
size's): build and assemble the clamped reference device with the wall mesh refined, then

* ``factor_s``: one LDLᵀ factorization of K − σM (PARDISO, σ = the solver's default shift);
* ``solve_s`` / ``solve_nosturm_s``: :func:`fem.solvers.eigen.eigensolve` for the lowest
  ``--modes`` modes (the modal solve of ``gyrofem modes``) with and without the Sturm check, each
  including its own factorization(s);
* ``ratio`` = solve_s / factor_s and ``ratio_nosturm``; ``sturm_extra_factorizations`` (the
  check's cost is at most one factorization per band edge);
* with ``--pair``: classification, the n = 2 pair and its Bryan factor (``fem.solvers.modes``);
* with ``--below-hz``: the Sturm-checked band solve of every mode below that frequency, the
  count against the inertia count, pairs complete, and ``--repeat`` runs compared to the last
  digit (the frequencies' largest relative difference between runs).

* with ``--breakdown``: where the checked solve's time goes — one single-right-hand-side solve
  and the per-column cost of 8- and 32-column block solves on that factor, one sibling numerical
  refactorization (the Sturm count's, symbolic analysis reused), and the checked solve's
  operator applications (calls, columns, seconds inside the solves) against the rest (ARPACK's
  own work, the Rayleigh–Ritz steps, the sibling count).

Wall and CPU seconds are printed (the machine may be shared: compare CPU and wall).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

SIZES = ["24x8", "56x20", "96x30", "136x42", "176x50"]   # ≈ 10k, 34k, 79k, 149k, 205k DOFs (clamped device)


def _clock():
    return time.perf_counter(), time.process_time()


def _since(t):
    w, c = _clock()
    return round(w - t[0], 3), round(c - t[1], 3)


def _breakdown(F, K, M, sigma, out) -> None:
    """Per-solve and per-refactorization costs on the factor F of K − σM (``--breakdown``)."""
    from gyrofem.fem.elements.shell import single_thread_blas
    from gyrofem.fem.solvers.eigen import shifted
    n = K.shape[0]
    rng = np.random.default_rng(0)
    with single_thread_blas():
        b = rng.standard_normal(n)
        F.solve(b)                                          # first call: any lazy setup
        t = _clock()
        for _ in range(5):
            F.solve(b)
        w, c = _since(t)
        out["single_solve_s"] = (round(w / 5, 4), round(c / 5, 4))
        for k in (8, 32):
            B = rng.standard_normal((n, k))
            t = _clock()
            F.solve(B)
            w, c = _since(t)
            out[f"block{k}_solve_per_column_s"] = (round(w / k, 4), round(c / k, 4))
        e = 4.0 * abs(sigma) + (2 * np.pi * 3e4) ** 2           # a shift inside the spectrum
        A = shifted(K, M, e)
        t = _clock()
        with F.sibling(A) as S:
            out["sibling_refactorization_s"] = _since(t) if S is not None else None


def _counted_solves(stats):
    """Wrap ShiftInvert.solve to count the checked solve's operator applications."""
    from gyrofem.fem.solvers import eigen
    orig = eigen.ShiftInvert.solve

    def solve(self, b):
        t = _clock()
        x = orig(self, b)
        w, c = _since(t)
        stats["calls"] += 1
        stats["columns"] += 1 if np.ndim(b) == 1 else int(np.shape(b)[1])
        stats["wall_s"] += w
        stats["cpu_s"] += c
        return x
    eigen.ShiftInvert.solve = solve
    return orig


def one(case_path: str, size: str, n_modes: int, pair: bool, below_hz: float | None, repeat: int,
        breakdown: bool = False) -> dict:
    os.environ.setdefault("GYROFEM_QUIET", "1")
    from gyrofem import meshes
    from gyrofem.fem.assembly.assemble import assemble
    from gyrofem.fem.case import load_case
    from gyrofem.fem.solvers.eigen import Below, Lowest, default_shift, eigensolve
    from gyrofem.fem.solvers.factor import LDLFactor
    nc, na = (int(v) for v in size.split("x"))
    case = load_case(case_path)
    case = dataclasses.replace(case, mesh=dataclasses.replace(case.mesh, n_circumferential=nc, n_axial=na))
    t = _clock()
    mesh = meshes.build(case)
    model = assemble(mesh, case)
    out = {"case": Path(case_path).name, "mesh": size, "ndof": int(model.ndof), "assemble_s": _since(t),
           "peak_rss_after_assembly_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1)}
    K, M = model.K.tocsr(), model.M.tocsr()
    sigma = default_shift(K, M)
    t = _clock()
    F = LDLFactor((K - sigma * M).tocsr())
    out["factor_s"] = _since(t)
    out["factor_entries"] = F.fill
    out["pardiso_memory_mb"] = round(F.memory_bytes / 2**20, 1)
    if breakdown:
        _breakdown(F, K, M, sigma, out)
    del F
    t = _clock()
    lam0 = eigensolve(K, M, Lowest(n_modes), sturm=False).eigenvalues     # its factor freed here
    out["solve_nosturm_s"] = _since(t)
    out["peak_rss_before_checked_solve_mb"] = round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1)
    stats = {"calls": 0, "columns": 0, "wall_s": 0.0, "cpu_s": 0.0}
    if breakdown:
        from gyrofem.fem.solvers import eigen
        orig = _counted_solves(stats)
    t = _clock()
    res = eigensolve(K, M, Lowest(n_modes))
    out["solve_s"] = _since(t)
    if breakdown:
        eigen.ShiftInvert.solve = orig
        out["checked_solve_operator"] = {k: (round(v, 3) if isinstance(v, float) else v) for k, v in stats.items()}
        out["checked_solve_factorizations"] = res.meta["factorizations"]
    out["ratio_nosturm"] = round(out["solve_nosturm_s"][0] / out["factor_s"][0], 2)
    out["ratio"] = round(out["solve_s"][0] / out["factor_s"][0], 2)
    out["ratio_cpu"] = round(out["solve_s"][1] / out["factor_s"][1], 2)
    out["sturm_extra_factorizations"] = res.meta["factorizations"] - 1
    out["sturm_counts"] = res.meta["sturm_counts"]
    out["lowest_same_as_unchecked"] = bool(np.allclose(res.eigenvalues[:lam0.size], lam0[:res.eigenvalues.size],
                                                       rtol=1e-10))
    if pair:
        from gyrofem.fem.solvers.harmonic import mode_geometry
        from gyrofem.fem.solvers.modes import ModeSet, analyse_pair, classify_modes
        t = _clock()
        ms = ModeSet(res.frequencies_hz, res.shapes, res.sigma, res.operator, meta=res.meta)
        ms.classes = classify_modes(ms.shapes, mode_geometry(model))
        pr = analyse_pair(M, K, model.G, ms, classes=ms.classes)
        out["pair_s"] = _since(t)
        out["pair_hz"] = [round(f, 4) for f in pr.frequencies_hz]
        out["bryan_factor"] = round(pr.bryan_factor, 6)
    if below_hz:
        runs = []
        for _ in range(repeat):
            t = _clock()
            r = eigensolve(K, M, Below(below_hz))
            runs.append((r, _since(t)))
        r = runs[0][0]
        f = r.frequencies_hz
        spread = max(float(np.max(np.abs(x.frequencies_hz / f - 1))) if x.frequencies_hz.size == f.size else np.inf
                     for x, _ in runs)
        out["below"] = {"cutoff_hz": below_hz, "modes": int(f.size), "sturm_count": r.meta["sturm_counts"][1]
                        - r.meta["sturm_counts"][0], "band_hz_used": r.meta["band_hz"], "rounds": r.meta["rounds"],
                        "seconds": [s for _, s in runs], "max_relative_difference_between_runs": spread,
                        "pairs_complete": pairs_complete(model, r),
                        "frequencies_hz": [float(x) for x in f]}
    out["peak_rss_mb"] = round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1)
    out["threads"] = {k: os.environ.get(k) for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}
    return out


def pairs_complete(model, res, symmetry: int = 8, rtol: float = 1e-6) -> dict:
    """Classify every mode by its wave number n; under the device's ``symmetry``-fold cyclic
    symmetry (8 ceramics) a mode of harmonic class k = min(n mod S, S − n mod S) ∉ {0, S/2} is
    one member of a degenerate pair (group theory: those classes are two-dimensional), so it
    must have a partner of the same n within ``rtol``; classes 0 and S/2 (n = 0, 4, 8, ...) are
    split singlets. Returns the number of modes that must be paired and the lone ones."""
    from gyrofem.fem.solvers.harmonic import mode_geometry
    from gyrofem.fem.solvers.modes import classify_modes
    classes = classify_modes(res.shapes, mode_geometry(model))
    f = res.frequencies_hz
    must, lone = 0, []
    for i, c in enumerate(classes):
        k = c.n % symmetry
        if min(k, symmetry - k) in (0, symmetry / 2):
            continue
        must += 1
        if not any(j != i and d.n == c.n and abs(f[j] / f[i] - 1) < rtol for j, d in enumerate(classes)):
            lone.append({"frequency_hz": round(float(f[i]), 3), "n": c.n, "m": c.m})
    return {"modes_in_pairs": must, "lone": lone}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default=str(ROOT / "cases" / "reference_vcg_clamped.toml"))
    ap.add_argument("--sizes", nargs="*", default=SIZES, help="wall meshes 'around x along' (default: %(default)s)")
    ap.add_argument("--modes", type=int, default=20)
    ap.add_argument("--pair", action="store_true", help="also the n = 2 pair and Bryan factor")
    ap.add_argument("--below-hz", type=float, default=None, help="also every mode below this frequency")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--breakdown", action="store_true", help="also where the checked solve's time goes")
    ap.add_argument("--one", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.one:
        print(json.dumps(one(args.case, args.sizes[0], args.modes, args.pair, args.below_hz, args.repeat,
                             args.breakdown)))
        return 0
    rows = []
    for size in args.sizes:
        cmd = [sys.executable, __file__, "--one", "--case", args.case, "--sizes", size, "--modes", str(args.modes),
               "--repeat", str(args.repeat)] + (["--pair"] if args.pair else []) + \
              (["--breakdown"] if args.breakdown else []) + \
              (["--below-hz", str(args.below_hz)] if args.below_hz else [])
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            rows.append({"mesh": size, "error": proc.stderr.strip().splitlines()[-1:]})
        else:
            rows.append(json.loads(proc.stdout.strip().splitlines()[-1]))
        print(json.dumps(rows[-1]), flush=True)
    print(f"load average: {os.getloadavg()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
