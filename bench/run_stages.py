"""Per-stage cost of ``gyrofem run`` warm (base superelement from the cache), wall and CPU seconds.

    python bench/run_stages.py                         # the embedded reference device, 3 runs
    python bench/run_stages.py --case cases/reference_vcg_clamped.toml --repeat 1
    python bench/run_stages.py --profile /tmp/run.prof # also a cProfile of the last run

Each run is its own process (fresh imports, like the command line): ``run_case`` with every
``fem.progress.stage`` recorded (wall and CPU seconds, nested stages listed under their parent),
the process' total wall and CPU time from its start (imports included), its peak resident
memory, and the target of the issue: the whole run against ``modal solve + I/O`` (the modal
solve and pair, writing the mode shapes / pair plot, the admittance files and the reduced model).
``--repeat N`` runs N + 1 processes: the first is not counted (it warms the base superelement
cache and the file cache). The machine may be shared: the load average is printed; compare CPU
times.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

T0 = time.perf_counter(), time.process_time()
ROOT = Path(__file__).resolve().parent.parent

#: stages counted as "modal solve + I/O" (prefixes of the stage messages of gyrofem.run / fem.solvers.modal)
MODAL_AND_IO = ("shift-invert Lanczos", "n = 2 pair and rotating solve", "writing mode shapes",
                "writing the admittance", "exporting the reduced model")


def one(case: str | None, out: str, prof: str | None) -> dict:
    os.environ.setdefault("GYROFEM_QUIET", "1")
    import contextlib

    import gyrofem.fem.progress as progress

    records: list = []
    depth = [0]

    @contextlib.contextmanager
    def stage(message: str):
        w, c = time.perf_counter(), time.process_time()
        rec = {"stage": message, "depth": depth[0]}
        records.append(rec)                              # in the order the stages start
        depth[0] += 1
        try:
            yield
        finally:
            depth[0] -= 1
            rec.update(wall_s=round(time.perf_counter() - w, 3), cpu_s=round(time.process_time() - c, 3))
    progress.stage = stage
    from gyrofem.run import run_case
    t = time.perf_counter(), time.process_time()
    if prof:
        import cProfile
        pr = cProfile.Profile()
        pr.enable()
    summary = run_case(case, out)
    if prof:
        pr.disable()
        pr.dump_stats(prof)
    total = {"wall_s": round(time.perf_counter() - T0[0], 3), "cpu_s": round(time.process_time() - T0[1], 3),
             "run_case_wall_s": round(time.perf_counter() - t[0], 3),
             "run_case_cpu_s": round(time.process_time() - t[1], 3)}
    modal_io = [r for r in records if r["depth"] == 0 and r["stage"].startswith(MODAL_AND_IO)]
    mio = {"wall_s": round(sum(r["wall_s"] for r in modal_io), 3), "cpu_s": round(sum(r["cpu_s"] for r in modal_io), 3)}
    se = summary.get("base_superelement", {})
    return {"dofs": summary["dofs"], "cache_hit": se.get("cache_hit"), "stages": records, "total": total,
            "modal_solve_plus_io": mio,
            "ratio_wall": round(total["wall_s"] / mio["wall_s"], 2) if mio["wall_s"] else None,
            "ratio_cpu": round(total["cpu_s"] / mio["cpu_s"], 2) if mio["cpu_s"] else None,
            "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
            "load_average": os.getloadavg()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default=None, help="case file (default: the embedded reference device)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--profile", default=None, help="write a cProfile of the last run here")
    ap.add_argument("--json", action="store_true", help="print every run as JSON")
    ap.add_argument("--one", nargs=2, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.one:
        case, out = args.one
        print(json.dumps(one(None if case == "-" else case, out, args.profile)))
        return 0
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.repeat + 1):
            cmd = [sys.executable, __file__, "--one", args.case or "-", str(Path(tmp) / f"run{k}")]
            if args.profile and k == args.repeat:
                cmd += ["--profile", args.profile]
            proc = subprocess.run(cmd, capture_output=True, text=True)
            if proc.returncode != 0:
                print(proc.stderr, file=sys.stderr)
                return 1
            r = json.loads(proc.stdout.strip().splitlines()[-1])
            if k == 0 and not r["cache_hit"] and r["cache_hit"] is not None:
                print("(first run generated the base superelement: not counted)")
                continue
            if k == 0 and args.repeat > 0:
                continue                                    # first run: warms the file cache
            runs.append(r)
    for r in runs:
        if args.json:
            print(json.dumps(r))
        print(f"{r['dofs']} DOFs: total {r['total']['wall_s']:.2f} s wall / {r['total']['cpu_s']:.2f} s CPU "
              f"(run_case {r['total']['run_case_wall_s']:.2f} / {r['total']['run_case_cpu_s']:.2f}); "
              f"modal solve + I/O {r['modal_solve_plus_io']['wall_s']:.2f} / {r['modal_solve_plus_io']['cpu_s']:.2f}; "
              f"ratio {r['ratio_wall']} wall, {r['ratio_cpu']} CPU; peak {r['peak_rss_mb']:.0f} MB; "
              f"load {r['load_average'][0]:.2f}")
    last = runs[-1]
    print("stages of the last run (wall / CPU s):")
    for s in last["stages"]:
        print(f"  {'  ' * s['depth']}{s['stage'][:90]:<{92 - 2 * s['depth']}} {s['wall_s']:7.3f} {s['cpu_s']:7.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
