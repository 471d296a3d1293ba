"""Peak resident memory per stage of the clamped device refined: meshing, assembly, modes, pair.

    python bench/memory_stages.py --sizes 96x30            # ≈ 78k DOFs
    python bench/memory_stages.py --sizes 136x42 150x50    # ≈ 146k, 200k DOFs
    python bench/memory_stages.py --sizes 96x30 --trace    # + tracemalloc's top allocation sites

Each size runs in its own process. Every ``fem.progress.stage`` (meshing, shell assembly, solid
parts, potentials, reduction to the independent DOFs, the modal solve, the pair) is recorded with
the resident memory at its start and end (``/proc/self/statm``) and the process' peak so far
(``ru_maxrss``, which only grows: the peak *inside* a stage is the first stage whose
``peak_after_mb`` exceeds the previous one's). Then the modes (20 lowest, Sturm-checked), the
n = 2 pair and its Bryan factor (``fem.solvers.modes``), as ``gyrofem modes`` computes them.
Memory is not affected by the machine's load; times are wall / CPU seconds.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _rss_mb() -> float:
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def _peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def one(case_path: str, size: str, trace: bool) -> dict:
    os.environ.setdefault("GYROFEM_QUIET", "1")
    import contextlib
    import dataclasses

    import gyrofem.fem.progress as progress

    records = []
    depth = [0]

    @contextlib.contextmanager
    def stage(message: str):
        rec = {"stage": message, "depth": depth[0], "rss_before_mb": round(_rss_mb(), 1)}
        records.append(rec)
        w, c = time.perf_counter(), time.process_time()
        depth[0] += 1
        try:
            yield
        finally:
            depth[0] -= 1
            rec.update(rss_after_mb=round(_rss_mb(), 1), peak_after_mb=round(_peak_mb(), 1),
                       wall_s=round(time.perf_counter() - w, 2), cpu_s=round(time.process_time() - c, 2))
    progress.stage = stage
    if trace:
        import tracemalloc
        tracemalloc.start(8)
    from gyrofem import meshes
    from gyrofem.fem.assembly.assemble import assemble
    from gyrofem.fem.case import load_case
    from gyrofem.fem.solvers.modes import ModeGeometry, analyse_pair, classify_modes, solve_modes
    nc, na = (int(v) for v in size.split("x"))
    case = load_case(case_path)
    case = dataclasses.replace(case, mesh=dataclasses.replace(case.mesh, n_circumferential=nc, n_axial=na))
    with stage("meshing (meshes.build)"):
        mesh = meshes.build(case)
    with stage("assembly (fem.assembly.assemble)"):
        model = assemble(mesh, case)
    snap = None
    if trace:
        import tracemalloc
        snap = tracemalloc.take_snapshot()
        peak_traced = tracemalloc.get_traced_memory()[1] / 2**20
        tracemalloc.stop()
    K, M = model.K, model.M
    with stage("modes: 20 lowest, Sturm-checked (fem.solvers.modes.solve_modes)"):
        ms = solve_modes(M, K, 20)
    geometry = ModeGeometry(points=model.info.shell_points, translation=model.info.shell_translation)
    with stage("n = 2 pair and Bryan factor (fem.solvers.modes.analyse_pair)"):
        ms.classes = classify_modes(ms.shapes, geometry)
        pair = analyse_pair(M, K, model.G, ms, n=2, m=1, classes=ms.classes)
    out = {"mesh": size, "ndof": int(model.ndof), "K_nnz": int(K.nnz), "stages": records,
           "pair_hz": [round(float(f), 4) for f in pair.frequencies_hz], "bryan_factor": round(float(pair.bryan_factor), 6),
           "sigma": ms.sigma, "factor_mb": round(getattr(ms.factor.factor, "memory_bytes", 0) / 2**20, 1),
           "peak_rss_mb": round(_peak_mb(), 1), "load_average": os.getloadavg()}
    if snap is not None:
        out["traced_peak_during_build_mb"] = round(peak_traced, 1)
        out["top_allocations_alive_after_assembly"] = [
            f"{s.size / 2**20:.1f} MB {s.traceback.format()[-1].strip() if s.traceback else ''}"
            for s in snap.statistics("lineno")[:12]]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default=str(ROOT / "cases" / "reference_vcg_clamped.toml"))
    ap.add_argument("--sizes", nargs="*", default=["96x30"])
    ap.add_argument("--trace", action="store_true")
    ap.add_argument("--one", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.one:
        print(json.dumps(one(args.case, args.sizes[0], args.trace)))
        return 0
    for size in args.sizes:
        cmd = [sys.executable, __file__, "--one", "--case", args.case, "--sizes", size] + (["--trace"] if args.trace else [])
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            print(f"{size}: failed: {proc.stderr.strip().splitlines()[-1:]}")
            continue
        r = json.loads(proc.stdout.strip().splitlines()[-1])
        print(f"{r['mesh']}: {r['ndof']} DOFs, K nnz {r['K_nnz']}, peak {r['peak_rss_mb']:.0f} MB, factor "
              f"{r['factor_mb']:.0f} MB, σ = {r['sigma']:g}, pair {r['pair_hz']} Hz, Bryan {r['bryan_factor']}, "
              f"load {r['load_average'][0]:.1f}")
        for s in r["stages"]:
            print(f"  {'  ' * s['depth']}{s['stage'][:70]:<{72 - 2 * s['depth']}} rss {s['rss_before_mb']:7.0f} -> "
                  f"{s['rss_after_mb']:7.0f}  peak {s['peak_after_mb']:7.0f} MB  {s['wall_s']:6.1f} / {s['cpu_s']:6.1f} s")
        for line in r.get("top_allocations_alive_after_assembly", []):
            print("   ", line)
        if "traced_peak_during_build_mb" in r:
            print(f"    traced (Python/NumPy) peak during meshing + assembly: {r['traced_peak_during_build_mb']} MB")
        print(json.dumps(r), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
