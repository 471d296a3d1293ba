"""Per-stage cost of the base superelement's generation pass (the first run on a base design).

    python bench/superelement.py                       # the default device's base, one pass
    python bench/superelement.py --floor               # also: one factorization per harmonic alone
    python bench/superelement.py --json out.json

The pass runs as ``fem.assembly.superelement.generate`` does on a cache miss (element assembly
included; the mesh is built first and timed apart), in this process, nothing read from or
written to the user's cache (the cache write is timed into a temporary folder). Per stage: wall
seconds, user and system CPU seconds of the process, and the peak resident memory.

Why user and system apart: on the shared VM these benches run on, first-touch page faults of
fresh memory cost 0.4–7 s of *system* time per GB (measured: touching 2 GB took 0.9–13.6 s of
system time depending on the other jobs), so CPU = user + system there depends on the load. The
user seconds are what an idle machine's CPU time is close to. ``--floor`` factors each harmonic
block's K_ii once more on its own (PARDISO LDLᵀ, one thread, ordering + symbolic + numeric) and
once numerically only at the cutoff (the Sturm sibling's cost), and for the cos/sin blocks
0 < k < N/2 the same with the complex Hermitian LDLᴴ of half the size that the pass uses there
(its count below the cutoff must be half the real form's): the floor of a pass that needs one
factorization per harmonic for the constraint modes and one more for the Sturm count.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import resource
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _usage():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return time.perf_counter(), r.ru_utime, r.ru_stime


def _since(u0):
    u1 = _usage()
    return {"wall_s": u1[0] - u0[0], "user_s": u1[1] - u0[1], "sys_s": u1[2] - u0[2]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default=None, help="case file (default: the default device)")
    ap.add_argument("--floor", action="store_true", help="time one factorization of each harmonic's K_ii alone")
    ap.add_argument("--json", default=None, help="write the record here")
    args = ap.parse_args(argv)
    os.environ.setdefault("GYROFEM_QUIET", "1")
    import numpy as np

    from gyrofem import meshes
    from gyrofem.fem.assembly import superelement as S
    from gyrofem.fem.case import default_case, load_case

    rec = {"load_average_start": os.getloadavg()}
    u = _usage()
    case = load_case(args.case) if args.case else default_case()
    mesh = meshes.build(case)
    base = next(p for p in mesh.solids if p.name == "base")
    mat = case.material(base.material)
    iface = np.unique(np.concatenate([np.asarray(t.ring_nodes).ravel() for t in mesh.foot_ties
                                      if t.solid_part == base.name]))
    clamp = np.unique(np.asarray(base.face_sets["clamp"]).ravel())
    cutoff = case.base.superelement_cutoff_hz
    stages = {"meshing": _since(u)}
    u = _usage()
    se = S.generate(base.points, base.elements, mat, iface, clamp, cutoff)
    stages["generation pass (generate)"] = _since(u)
    with tempfile.TemporaryDirectory() as tmp:
        old = os.environ.get("GYROFEM_CACHE_DIR")
        os.environ["GYROFEM_CACHE_DIR"] = tmp
        try:
            u = _usage()
            key = S.cache_key(base.points, base.elements, mat, iface, clamp, cutoff)
            S.store_cached(key, se)
            stages["cache key + write"] = _since(u)
            size = sum(p.stat().st_size for p in Path(tmp).glob("superelement-*.npz"))
        finally:
            if old is None:
                os.environ.pop("GYROFEM_CACHE_DIR", None)
            else:
                os.environ["GYROFEM_CACHE_DIR"] = old
    h = hashlib.sha256()
    for a in (se.K, se.M, se.G, se.mode_frequencies_hz):
        h.update(np.ascontiguousarray(a).tobytes())
    rec.update(solid_dofs=3 * len(base.points), interface_dofs=se.n_interface_dofs, modes=se.n_modes,
               symmetry_order=se.symmetry_order, cutoff_hz=cutoff, cache_file_mb=size / 2**20,
               content_sha256=h.hexdigest(), stages=stages,
               inner_stages_wall_cpu_user_s=se.meta.get("timings_s"), blocks=se.meta.get("block_timings_s"),
               generation_cpu_s=se.meta.get("generation_cpu_s"))
    if args.floor:
        rec["floor"] = _floor(base, mat, iface, clamp, cutoff)
    r = resource.getrusage(resource.RUSAGE_SELF)
    rec.update(process_user_s=r.ru_utime, process_sys_s=r.ru_stime, peak_rss_mb=r.ru_maxrss / 1024,
               load_average_end=os.getloadavg())
    _print(rec)
    if args.json:
        Path(args.json).write_text(json.dumps(rec, indent=1, default=float))
    return 0


def _floor(base, mat, iface, clamp, cutoff):
    """One PARDISO LDLᵀ of each harmonic's K_ii (full, and numeric only on the same analysis: the
    Sturm count of K_ii − λ_c M_ii); for the cos/sin blocks also the complex Hermitian LDLᴴ of half
    the size (the same two timings, its count: half the real form's)."""
    import numpy as np

    from gyrofem.fem.assembly import superelement as S
    from gyrofem.fem.elements.solid import assemble_solid
    from gyrofem.fem.solvers.eigen import shifted
    from gyrofem.fem.solvers.factor import HermitianLDLFactor, LDLFactor
    cutoff = float(cutoff)
    N, P = S.symmetry_order(base.points, base.elements)
    on_axis = np.hypot(base.points[:, 0], base.points[:, 1]) <= S._axis_tol(base.points)
    basis = S.cyclic_basis(len(base.points), P, N, on_axis)
    mats = assemble_solid(base.points, base.elements[S.sector_elements(base.elements, basis)], mat, None)
    ks = [int(k) for k in np.unique(basis.block)]
    pK = S.harmonic_blocks(mats.K, basis, ks)
    pM = S.harmonic_blocks(mats.M, basis, ks)
    col_iface, col_fixed = np.isin(basis.node, iface), np.isin(basis.node, clamp)
    out = {}
    lam_c = (2 * np.pi * cutoff) ** 2
    for k in ks:
        in_k = np.flatnonzero(basis.block == k)
        order = S._real_form_order(basis, k)
        if order is not None:
            in_k = in_k[order]
        Kk = pK[k] if order is None else pK[k][order][:, order]
        Mk = pM[k] if order is None else pM[k][order][:, order]
        loc = np.flatnonzero(~col_fixed[in_k])
        i = np.flatnonzero(~col_iface[in_k[loc]])
        Kii = Kk[loc][:, loc][i][:, i].tocsr()
        Mii = Mk[loc][:, loc][i][:, i].tocsr()
        A = shifted(Kii, Mii, 0.0)
        u = _usage()
        F = LDLFactor(A)
        full = _since(u)
        u = _usage()
        with F.sibling(shifted(Kii, Mii, lam_c)) as sib:
            numeric = _since(u)
            count = sib.n_negative
        out[k] = {"n": int(A.shape[0]), "factor_entries": F.fill, "factor_mb": F.memory_bytes / 2**20,
                  "full": full, "numeric_only": numeric, "count_below_cutoff": count}
        del F
        h = A.shape[0] // 2
        if order is not None and S._is_real_form(A, h):
            C = S._complex_half(A, h)
            u = _usage()
            H = HermitianLDLFactor(C)
            hfull = _since(u)
            u = _usage()
            with H.sibling(S._complex_half(shifted(Kii, Mii, lam_c), h)) as sib:
                hnumeric = _since(u)
                hcount, hpert = sib.n_negative, sib.perturbed_pivots
            out[k]["hermitian"] = {"n": h, "factor_entries": H.fill, "factor_mb": H.memory_bytes / 2**20,
                                   "full": hfull, "numeric_only": hnumeric, "count_below_cutoff": hcount,
                                   "perturbed_pivots": hpert}
            del H
    return out


def _print(rec):
    print(f"base superelement generation pass: {rec['solid_dofs']} solid DOFs -> {rec['interface_dofs']} interface "
          f"+ {rec['modes']} modes below {rec['cutoff_hz']:g} Hz ({rec['symmetry_order']}-fold cyclic), "
          f"cache file {rec['cache_file_mb']:.0f} MB, content {rec['content_sha256'][:16]}")
    print(f"{'stage':34s} {'wall s':>8s} {'user s':>8s} {'sys s':>8s}")
    for name, t in rec["stages"].items():
        print(f"{name:34s} {t['wall_s']:8.2f} {t['user_s']:8.2f} {t['sys_s']:8.2f}")
    print(f"{'  inside the pass':34s} {'wall s':>8s} {'user s':>8s} {'sys s':>8s}")
    for name, (w, c, u) in (rec["inner_stages_wall_cpu_user_s"] or {}).items():
        print(f"  {name:32s} {w:8.2f} {u:8.2f} {c - u:8.2f}")
    for k, b in (rec["blocks"] or {}).items():
        parts = ", ".join(f"{n} {v[2]:.2f}" for n, v in b.items() if isinstance(v, list))
        form = "complex Hermitian LDLᴴ" if b.get("hermitian") else "real LDLᵀ"
        print(f"  k = {k}: {b['interior_dofs']} interior + {b['interface_dofs']} interface DOFs ({form}); "
              f"user s: {parts}")
    for k, f in (rec.get("floor") or {}).items():
        for name, g in (("LDLT", f), ("LDLH", f.get("hermitian"))):
            if g is None:
                continue
            print(f"  floor k = {k} {name}: n = {g['n']}, L {g['factor_entries'] / 1e6:.1f} M entries "
                  f"({g['factor_mb']:.0f} MB): one factorization {g['full']['user_s']:.2f} user / "
                  f"{g['full']['sys_s']:.2f} sys s, numeric only {g['numeric_only']['user_s']:.2f} / "
                  f"{g['numeric_only']['sys_s']:.2f}; count below the cutoff {g['count_below_cutoff']}")
    print(f"process: user {rec['process_user_s']:.1f} s, sys {rec['process_sys_s']:.1f} s, peak RSS "
          f"{rec['peak_rss_mb']:.0f} MB; load average {rec['load_average_start'][0]:.1f} -> "
          f"{rec['load_average_end'][0]:.1f} (shared machine)")


if __name__ == "__main__":
    sys.exit(main())
