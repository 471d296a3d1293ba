"""Coupled-model benchmark and reference-device results.

    python bench/coupled.py [CASE.toml ...] [--out DIR] [--points 400] [--repeat 1] [--check 0]
    python bench/coupled.py --base-convergence      # n = 2 pair vs base mesh density
    python bench/coupled.py --imperfection-sequence # ten imperfect walls on one base design
    python bench/coupled.py --solid-comparison a_mass_1mg_10deg,c_ovality_5um,d_misplaced_plate
                                                    # imperfect devices: superelement vs the full solid base

For each case (default: cases/reference_vcg.toml and cases/reference_vcg_clamped.toml) prints
DOFs (wall / ceramics / base+stem), timings (wall and CPU) of the coupled solve and of the
shell-only solve at the same wall mesh measured in the same process, their breakdown (mesh,
shell and solid assembly, potential condensation, tie elimination u = T r and reduction,
nested-dissection factorization of K − σM with its fill, Lanczos solves, classification,
Bryan factor), the 400-point admittance sweep, the modal sweep's error against direct solves,
and the results next to Loveday's dissertation's (§2.4.1; their geometry, unknown, differs from ours:
validation/REFERENCES.md §4): n = 2 frequencies, split, Bryan factor, U:V:W, k_eff of ceramic 1 with
the other seven open (Q = 2400, and at Q = 1e6), radial lip amplitude per volt with the primary
drive driven, and figures like the dissertation's Figs. 2.3 (admittance) and 2.4 (90°/45° responses).

Definition of the ratio (``coupled_over_shell``)
------------------------------------------------
* coupled solve = mesh the resonator (meshes.build) + assemble the coupled model (shell,
  solids, condensation of the ceramic potentials, ties, supports) + the n = 2 pair;
* shell-only solve at the same wall mesh = mesh the wall alone with the same element grid (the
  same (θ, z) lattice, flats included; no ceramics, no base solids) + assemble the shell + its
  support + the n = 2 pair. The support is of the same condition type as the wall's: its base
  edge clamped (for a base-disk case the clamp stands where the disk holds the wall);
* "the n = 2 pair" is the same code on both sides (:func:`pair_solve`): the lowest ``n_modes``
  modes (same number on both sides) by shift-invert Lanczos on one nested-dissection LU of
  K − σM (σ slightly negative), the classification, and the pair with its Bryan factor.
Both sides run in the same process, alternately, ``--repeat`` times; the ratio uses the
fastest run of each, for wall time and CPU time (time.process_time) separately.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
os.environ.setdefault("GYROFEM_QUIET", "1")

DISSERTATION = {"clamped_n2_hz": 19.845e3, "uvw_max_ratio": (-0.114, -0.493, 1.0), "uvw_generalized": (-0.155, -0.493, 1.0),
        "k_eff": 0.0317, "radial_um_per_V": 0.5}


def _clock():
    return time.perf_counter(), time.process_time()


class _Timer:
    """Accumulates wall and CPU seconds per key: ``with timer("name"): ...``."""

    def __init__(self):
        self.wall, self.cpu = {}, {}

    def __call__(self, key):
        timer = self

        class _Ctx:
            def __enter__(self):
                self.t = _clock()

            def __exit__(self, *exc):
                w, c = _clock()
                timer.wall[key] = timer.wall.get(key, 0.0) + w - self.t[0]
                timer.cpu[key] = timer.cpu.get(key, 0.0) + c - self.t[1]
        return _Ctx()

    def record(self):
        return {k: {"wall_s": round(self.wall[k], 4), "cpu_s": round(self.cpu[k], 4)} for k in self.wall}


class _CountingFactor:
    """The factorization with a count of solves (right-hand-side columns)."""

    def __init__(self, factor):
        self.factor, self.solves, self.calls = factor, 0, 0

    def solve(self, b):
        self.calls += 1
        self.solves += 1 if np.ndim(b) == 1 else np.shape(b)[1]
        return self.factor.solve(b)


def pair_solve(M, K, G, geometry, n_modes: int, timer: _Timer):
    """The n = 2 pair, the same code for the coupled model and the bare wall: σ = −1e-6 ×
    median(diag K / diag M), LDLᵀ of K − σM (fem.solvers.factor.SparseFactor, as
    fem.solvers.harmonic.coupled_modes), the ``n_modes`` lowest modes by shift-invert Lanczos
    (fem.solvers.modes.solve_modes), classification, pair + Bryan factor (fem.solvers.modes.analyse_pair)."""
    from gyrofem.fem.solvers.harmonic import SparseFactor
    from gyrofem.fem.solvers.modes import analyse_pair, classify_modes, solve_modes
    with timer("factorization"):
        dk, dm = K.diagonal(), M.diagonal()
        sigma = -1e-6 * float(np.median(np.abs(dk[dm > 0]) / dm[dm > 0]))
        factor = _CountingFactor(SparseFactor(K - sigma * M))
    with timer("lanczos"):
        ms = solve_modes(M, K, n_modes=n_modes, sigma=sigma, factor=factor)
    lanczos_solves = factor.solves
    with timer("classify"):
        ms.classes = classify_modes(ms.shapes, geometry)
    with timer("pair_bryan"):
        pr = analyse_pair(M, K, G, ms, classes=ms.classes)
    fill = getattr(factor.factor, "fill", None)
    info = {"lanczos_solves": lanczos_solves, "factor_fill": int(fill) if fill is not None else None,
            "K_nnz": int(K.nnz)}
    return pr, ms, info


def _instrument_assembly(timer: _Timer):
    """Time the pieces of fem.assembly.assemble.assemble (wrapping its module-level helpers)."""
    import gyrofem.fem.assembly.assemble as fa
    import gyrofem.fem.elements.shell as fs

    def wrap(mod, name, key):
        fn = getattr(mod, name)

        def timed(*a, **k):
            with timer(key):
                return fn(*a, **k)
        setattr(mod, name, timed)
        return lambda: setattr(mod, name, fn)
    return [wrap(fs, "assemble_shell", "assemble_shell"), wrap(fa, "assemble_solid", "assemble_solids"),
            wrap(fa, "condense_part", "condense_potentials"), wrap(fa, "_tie_transform", "tie_transform")]


def dof_split(model) -> dict:
    """Reduced DOFs r (u = T r) by owner: wall (shell columns), ceramics, base (+ stem)."""
    n_shell = model.info.n_shell_dofs
    T = model.T.tocsc()
    T.sort_indices()
    first = T.indices[T.indptr[:-1]]                     # lowest physical row of each column
    out = {"wall": int(np.sum(first < n_shell)), "ceramics": 0, "base": 0}
    offs = sorted(model.info.part_offsets.items(), key=lambda kv: kv[1])
    starts = np.array([o for _, o in offs])
    part = np.searchsorted(starts, first[first >= n_shell], side="right") - 1
    for j, (name, _) in enumerate(offs):
        key = "ceramics" if name.startswith("ceramic_") else "base"
        out[key] += int(np.sum(part == j))
    return out


def coupled_solve(case, n_modes: int):
    """mesh + assemble + pair of the coupled model; (mesh, model, pair, modes, timer, info)."""
    from gyrofem import meshes
    from gyrofem.fem.assembly.assemble import assemble
    from gyrofem.fem.solvers.harmonic import mode_geometry
    timer = _Timer()
    undo = _instrument_assembly(timer)
    try:
        t = _clock()
        with timer("mesh"):
            mesh = meshes.build(case)
        with timer("assemble"):
            model = assemble(mesh, case)
        pair, ms, info = pair_solve(model.M, model.K, model.G, mode_geometry(model), n_modes, timer)
        w, c = _clock()
    finally:
        for u in undo:
            u()
    info.update(total_wall_s=w - t[0], total_cpu_s=c - t[1], ndof=int(model.ndof))
    return mesh, model, pair, ms, timer, info


def shell_only_solve(case, n_modes: int):
    """The wall alone at the same element grid, base edge clamped (see the module docstring)."""
    from gyrofem.fem.solvers.modes import ModeGeometry
    from gyrofem.fem.elements.shell import ShellMaterial, assemble_shell, constraint_basis, translation_map
    from gyrofem.meshes.layout import build_grid, build_patches
    from gyrofem.meshes.wall import build_wall
    timer = _Timer()
    t = _clock()
    with timer("mesh"):
        patches = build_patches(case)
        grid = build_grid(case, patches, multiple_of=6 if case.base is not None else 1)   # as meshes.resonator
        shell, _, _ = build_wall(case, patches, grid)
    steel = case.material(case.cylinder.material)
    with timer("assemble"):
        sh = assemble_shell(shell, ShellMaterial(steel.youngs_modulus, steel.poisson_ratio, steel.density))
        T = constraint_basis(shell, [("base_edge", "clamped")])
        Tt = T.T.tocsr()
        K, M, G = (Tt @ sh.K @ T).tocsr(), (Tt @ sh.M @ T).tocsr(), (Tt @ sh.G @ T).tocsr()
        geometry = ModeGeometry(shell.mid, (translation_map(shell) @ T).tocsr())
    pair, ms, info = pair_solve(M, K, G, geometry, n_modes, timer)
    w, c = _clock()
    info.update(total_wall_s=w - t[0], total_cpu_s=c - t[1], ndof=int(K.shape[0]))
    return pair, timer, info


def run_case(path, out: Path, points: int, check: int = 3, repeat: int = 1, n_modes: int = 16,
             check_max_dofs: int = 40000) -> dict:
    from gyrofem.fem.assembly.assemble import rewire
    from gyrofem.fem.case import load_case
    from gyrofem.fem.solvers.harmonic import StructuralDamping, analyse_sweep, pair_band, uvw_ratio
    from gyrofem.fem.plots.admittance import plot_sweep, plot_transfers

    case = load_case(path)
    rec = {"case": case.name}
    if case.base is not None and case.base.model == "superelement":
        # generation pass (cold: empty cache) once; the timed runs below are use passes (warm)
        import tempfile
        os.environ["GYROFEM_CACHE_DIR"] = tempfile.mkdtemp(prefix="gyrofem-bench-cache-")
        _, cmodel, cpair, _, _, cinfo = coupled_solve(case, n_modes)
        se = cmodel.info.superelements["base"]
        rec["superelement"] = {"cold_total_wall_s": cinfo["total_wall_s"], "cold_total_cpu_s": cinfo["total_cpu_s"],
                               "generation_s": se.generation_s, "modes": se.modes, "cutoff_hz": se.cutoff_hz,
                               "symmetry_order": se.symmetry_order, "interface_nodes": se.interface_nodes,
                               "solid_dofs_replaced": se.solid_dofs_replaced}
        solid_case = dataclasses.replace(case, base=dataclasses.replace(case.base, model="solid"))
        _, smodel0, spair0, _, _, sinfo0 = coupled_solve(solid_case, n_modes)
        rec["solid_base"] = {"definition": "the same device with the full hexahedral base in the solve",
                             "dofs": int(smodel0.ndof), "total_wall_s": sinfo0["total_wall_s"],
                             "total_cpu_s": sinfo0["total_cpu_s"], "factor_fill": sinfo0["factor_fill"],
                             "n2_hz": list(spair0.frequencies_hz), "bryan_factor": spair0.bryan_factor}
        rec["superelement"]["n2_relative_error"] = float(np.max(np.abs(np.array(cpair.frequencies_hz)
                                                                        / np.array(spair0.frequencies_hz) - 1)))
        rec["superelement"]["bryan_relative_error"] = float(cpair.bryan_factor / spair0.bryan_factor - 1)
    coupled_runs, shell_runs = [], []
    for _ in range(max(1, repeat)):            # alternately, in the same process
        coupled_runs.append(coupled_solve(case, n_modes))
        shell_runs.append(shell_only_solve(case, n_modes))
    best_c = min(coupled_runs, key=lambda r: r[5]["total_wall_s"])
    best_s = min(shell_runs, key=lambda r: r[2]["total_wall_s"])
    mesh, model, pair, ms, timer, info = best_c
    spr, stimer, sinfo = best_s
    rec["dofs"] = model.ndof
    rec["dofs_split"] = dof_split(model)
    rec["n_physical_dofs"] = model.meta.get("n_physical_dofs")
    rec["coupled"] = {"total_wall_s": info["total_wall_s"], "total_cpu_s": info["total_cpu_s"],
                      "lanczos_solves": info["lanczos_solves"], "factor_fill": info["factor_fill"],
                      "K_nnz": info["K_nnz"], "n_modes": n_modes, "stages": timer.record()}
    rec["shell_only"] = {"definition": "same wall element grid alone (no ceramics, no base), base edge clamped, "
                                       "same pair_solve", "dofs": sinfo["ndof"],
                         "total_wall_s": sinfo["total_wall_s"], "total_cpu_s": sinfo["total_cpu_s"],
                         "lanczos_solves": sinfo["lanczos_solves"], "factor_fill": sinfo["factor_fill"],
                         "K_nnz": sinfo["K_nnz"], "n_modes": n_modes, "stages": stimer.record(),
                         "n2_hz": list(spr.frequencies_hz), "bryan_factor": spr.bryan_factor}
    rec["coupled_over_shell"] = {"wall": min(r[5]["total_wall_s"] for r in coupled_runs)
                                 / min(r[2]["total_wall_s"] for r in shell_runs),
                                 "cpu": min(r[5]["total_cpu_s"] for r in coupled_runs)
                                 / min(r[2]["total_cpu_s"] for r in shell_runs),
                                 "repeats": len(coupled_runs)}
    # the same structure without its ceramics and nets (wall with its flats, base, stem): what the
    # piezoelectric coupling itself costs, as opposed to the solid base
    _, smodel, _, _, _, sinfo2 = coupled_solve(dataclasses.replace(case, ceramics=(), nets=()), n_modes)
    rec["structure_only"] = {"definition": "same case without ceramics and nets (wall with flats, base, stem)",
                             "dofs": int(smodel.ndof), "dofs_split": dof_split(smodel),
                             "total_wall_s": sinfo2["total_wall_s"], "total_cpu_s": sinfo2["total_cpu_s"],
                             "factor_fill": sinfo2["factor_fill"]}
    rec["coupled_over_structure"] = {"wall": info["total_wall_s"] / sinfo2["total_wall_s"],
                                     "cpu": info["total_cpu_s"] / sinfo2["total_cpu_s"]}
    rec["n2_hz"] = list(pair.frequencies_hz)
    rec["split_hz"] = pair.frequency_split_hz
    rec["split_relative"] = pair.frequency_split_hz / pair.frequencies_hz[0]
    rec["bryan_factor"] = pair.bryan_factor
    rec["bryan_factor_first_order"] = pair.bryan_factor_first_order
    rec["uvw"] = uvw_ratio(model, ms.shapes[:, pair.indices[0]], pair.mode_angle_deg)
    f0 = float(np.mean(pair.frequencies_hz))
    q = case.damping.quality_factor or 2400.0
    freqs = pair_band(pair.frequencies_hz, ms.frequencies_hz, points)   # stops short of the n = 1, 3 pairs
    # primary drive driven, others open: radial µm/V and 90°/45° voltage responses (Fig. 2.4)
    if model.ndof > check_max_dofs and check:
        rec["direct_check_skipped"] = (f"{model.ndof} DOFs > --check-max-dofs {check_max_dofs}: the complex "
                                       "direct solves take long and need GBs here")
        check = 0
    res = analyse_sweep(model, "primary_drive", "open", freqs, damping=StructuralDamping(quality_factor=q), n_modes=20,
                        check_points=check, modes=ms)
    rec["ritz_s"] = res["timing_s"]["ritz_basis"]
    rec["sweep_points"] = points
    rec["sweep_s"] = res["timing_s"]["sweep"]
    if "modal_error" in res:
        rec["direct_check_s_per_point"] = res["timing_s"]["direct_check"] / len(res["modal_error"]["frequencies_hz"])
        rec["modal_error_max"] = max(res["modal_error"]["relative_admittance_error"])
    rec["radial_um_per_V"] = res["peak_radial_m_per_V"] * 1e6
    rec["primary_pair_k_eff"] = (res["k_eff"] or {}).get("k_eff")
    plot_sweep(res, str(out / f"{case.name}_primary_drive.png"))
    plot_transfers({"90° (primary sense)": (freqs, res["transfer"]["primary_sense"]["abs"]),
                    "45° (secondary sense)": (freqs, res["transfer"]["secondary_sense"]["abs"])},
                   str(out / f"{case.name}_fig2_4.png"), title=f"{case.name}: primary drive → sense, open (Q = {q:g})")
    rec["sense45_over_sense90_at_peak"] = float(np.max(res["transfer"]["secondary_sense"]["abs"])
                                                / np.max(res["transfer"]["primary_sense"]["abs"]))
    # ceramic 1 alone, other seven open (Fig. 2.3, eq. 2.19)
    single = rewire(model, {f"ceramic_{k}": [k] for k in range(1, 9)})
    for qq in (q, 1e6):
        r1 = analyse_sweep(single, "ceramic_1", "open", np.linspace(0.99 * f0, 1.01 * f0, points),
                           damping=StructuralDamping(quality_factor=qq), n_modes=20, modes=ms)
        rec[f"k_eff_ceramic1_Q{qq:g}"] = (r1["k_eff"] or {}).get("k_eff")
        if qq == q:
            plot_sweep(r1, str(out / f"{case.name}_fig2_3.png"))
    return rec


#: base mesh keys of the convergence study (meshes/base.py): the directions refined one at a time
BASE_KEYS = ("base_radial_elements", "disk_axial_elements", "stem_axial_elements", "stem_radial_elements",
             "corner_radial_elements")

def _level(L: int, **over) -> dict:
    """Counts of the study's family L = (2L, 3L, L, L, L) (meshes/base.py docstring)."""
    return {**dict(zip(BASE_KEYS, (2 * L, 3 * L, L, L, L))), **over}


#: rows (name, {key: value}) of the default study (meshes/base.py docstring): each direction
#: doubled alone at L2, then the family L1 … L4 (every direction together; Richardson on L2-L4)
BASE_SEQUENCE = ((("L2", _level(2)),)
                 + tuple((f"L2 {k} x2", _level(2, **{k: 2 * _level(2)[k]})) for k in BASE_KEYS)
                 + tuple((f"L{L}", _level(L)) for L in (1, 3, 4)))


def device_modes(ms) -> dict:
    """The reference device's lowest n = 1 rocking pair (mean), the n = 2 pair's neighbours are in
    the PairResult; the lowest torsion mode (n = 0 with < 10 % radial motion) [Hz]."""
    f = np.asarray(ms.frequencies_hz)
    n1 = [k for k, c in enumerate(ms.classes) if c.n == 1][:2]
    tor = [k for k, c in enumerate(ms.classes) if c.n == 0 and c.radial_fraction < 0.1][:1]
    return {"n1_hz": float(np.mean(f[n1])) if len(n1) == 2 else None,
            "torsion_hz": float(f[tor[0]]) if tor else None}


def _peak_rss_gb() -> float:
    import resource
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 ** 2


def base_convergence(path, sequence=None, n_modes: int = 16, model: str = "solid",
                     rigid_ring: bool = True) -> list[dict]:
    """n = 1, n = 2 (and its Bryan factor) and torsion of the case for each base mesh of
    ``sequence`` ((name, {mesh key: value}) rows applied over the case's mesh; default
    ``BASE_SEQUENCE``), the wall grid and the foot stub as in the case. ``model``: "solid" (the
    full base, no generation pass: the cheaper path when every row is a new base mesh) or
    "superelement". Per row: DOFs, wall and CPU s, peak RSS of the process so far [GB]; with the
    default sequence the Richardson limits of L2-L3-L4 are printed at the end."""
    from dataclasses import replace
    from gyrofem.fem.assembly.assemble import assemble
    from gyrofem.fem.case import load_case
    from gyrofem import meshes
    from gyrofem.fem.solvers.harmonic import mode_geometry
    case = load_case(path)
    case = replace(case, base=replace(case.base, model=model))
    default = sequence is None
    sequence = BASE_SEQUENCE if default else sequence
    rows = []
    for name, over in sequence:
        c = replace(case, mesh=replace(case.mesh, **over))
        t = _clock()
        model_ = assemble(meshes.build(c), c, foot_rigid_ring=rigid_ring)
        timer = _Timer()
        pair, ms, info = pair_solve(model_.M, model_.K, model_.G, mode_geometry(model_), n_modes, timer)
        w, cpu = _clock()
        row = {"name": name, **{k: getattr(c.mesh, k) for k in BASE_KEYS}, "dofs": int(model_.ndof),
               "n2_hz": float(np.mean(pair.frequencies_hz)), "bryan_factor": float(pair.bryan_factor),
               **device_modes(ms), "wall_s": w - t[0], "cpu_s": cpu - t[1], "peak_rss_gb": _peak_rss_gb(),
               "factor_fill": info["factor_fill"]}
        rows.append(row)
        print(f"  {name:28s} {row['dofs']:7d} DOFs  n=2 {row['n2_hz']:.2f}  n=1 {row['n1_hz']:.2f}  torsion "
              f"{row['torsion_hz']:.2f} Hz  Bryan {row['bryan_factor']:.6f}; {row['wall_s']:.1f} s wall, "
              f"{row['cpu_s']:.1f} s CPU, peak {row['peak_rss_gb']:.2f} GB", flush=True)
        del model_, ms, pair
    if default:
        by = {r["name"]: r for r in rows}
        for q in ("n2_hz", "n1_hz", "torsion_hz", "bryan_factor"):
            ext = richardson([by[f"L{L}"][q] for L in (2, 3, 4)], [1 / 2, 1 / 3, 1 / 4])
            rows.append({"name": f"Richardson L2-L3-L4 {q}", **ext})
            print(f"  Richardson L2-L3-L4 {q}: limit {ext['limit']}, observed order {ext['order']}", flush=True)
    return rows


def richardson(f: tuple, h: tuple) -> dict:
    """Richardson extrapolation of three results ``f`` on meshes of size ``h`` (coarsest first; h
    ∝ 1/level for a family refined in every direction together): f(h) = f∞ + C hᵖ, the observed
    order p solving (f1 − f2)/(f2 − f3) = (h1ᵖ − h2ᵖ)/(h2ᵖ − h3ᵖ) (bisection on p ∈ [0.05, 20]),
    and the limit f∞ = f3 − C h3ᵖ. ``order``/``limit`` None where the differences do not decrease
    monotonically (no asymptotic range)."""
    f1, f2, f3 = (float(x) for x in f)
    h1, h2, h3 = (float(x) for x in h)
    d1, d2 = f1 - f2, f2 - f3
    if d1 == 0 or d2 == 0 or d1 * d2 < 0:
        return {"order": None, "limit": None}
    target = d1 / d2

    def g(p):
        return (h1 ** p - h2 ** p) / (h2 ** p - h3 ** p) - target
    lo, hi = 0.05, 20.0
    if g(lo) * g(hi) > 0:
        return {"order": None, "limit": None}
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if g(lo) * g(mid) > 0 else (lo, mid)
    p = 0.5 * (lo + hi)
    C = d2 / (h2 ** p - h3 ** p)
    return {"order": float(p), "limit": float(f3 - C * h3 ** p)}


def imperfection_sequence(path, runs: int = 10, n_modes: int = 16, repeat: int = 2) -> dict:
    """Ten imperfect walls on one base design (fresh cache): the perfect device cold (the one
    generation pass) and warm, then ``runs`` devices each with a 1 mg lip mass at a different
    angle and a 0.5 % thickness harmonic of order 2 … 5 at a different phase. Per run: DOFs,
    whether the base came from the cache, the coupled solve (mesh + assemble + pair, wall and CPU)
    and its ratio to the perfect device's warm solve (each solve ``repeat`` times, the fastest
    counts, as in run_case); the number of cache files at the end."""
    import math
    import tempfile

    from gyrofem.fem.case import Imperfections, PointMassSpec, ThicknessHarmonic, load_case
    case = load_case(path)
    cache = tempfile.mkdtemp(prefix="gyrofem-bench-sequence-")
    os.environ["GYROFEM_CACHE_DIR"] = cache
    rec = {"case": case.name, "cache_dir": cache}
    _, m0, p0, _, _, cold = coupled_solve(case, n_modes)
    warms = [coupled_solve(case, n_modes) for _ in range(max(1, repeat))]
    _, m1, p1, _, _, warm = min(warms, key=lambda r: r[5]["total_wall_s"])
    rec["perfect"] = {"dofs": int(m1.ndof), "cold_wall_s": cold["total_wall_s"], "cold_cpu_s": cold["total_cpu_s"],
                      "warm_wall_s": warm["total_wall_s"], "warm_cpu_s": warm["total_cpu_s"],
                      "generation_s": m0.info.superelements["base"].generation_s,
                      "n2_hz": list(p1.frequencies_hz), "bryan_factor": p1.bryan_factor}
    print(f"  perfect device: {m1.ndof} DOFs, cold {cold['total_wall_s']:.2f} s, warm {warm['total_wall_s']:.2f} s wall "
          f"({warm['total_cpu_s']:.2f} s CPU)", flush=True)
    rows = []
    for i in range(runs):
        imp = Imperfections(point_masses=(PointMassSpec(1e-6, math.radians(7.0 + 31.0 * i), case.cylinder.length, "lip",
                                                        "mid"),),
                            thickness_harmonics=(ThicknessHarmonic(2 + i % 4, 0.005, math.radians(13.0 * i)),))
        c = dataclasses.replace(case, imperfections=imp)
        tries = [coupled_solve(c, n_modes) for _ in range(max(1, repeat))]
        _, m, p, _, _, info = min(tries, key=lambda r: r[5]["total_wall_s"])
        se = tries[0][1].info.superelements["base"]
        row = {"mass_deg": 7.0 + 31.0 * i, "harmonic_order": 2 + i % 4, "harmonic_phase_deg": 13.0 * i,
               "dofs": int(m.ndof), "cache_hit": bool(se.cache_hit), "wall_s": info["total_wall_s"],
               "cpu_s": info["total_cpu_s"], "first_try_wall_s": tries[0][5]["total_wall_s"],
               "over_perfect_wall": info["total_wall_s"] / warm["total_wall_s"],
               "over_perfect_cpu": info["total_cpu_s"] / warm["total_cpu_s"], "n2_hz": list(p.frequencies_hz),
               "split_hz": p.frequency_split_hz, "bryan_factor": p.bryan_factor}
        rows.append(row)
        print(f"  run {i + 1}: mass at {row['mass_deg']:.0f} deg, h{row['harmonic_order']} at {row['harmonic_phase_deg']:.0f} deg: "
              f"{row['dofs']} DOFs, base {'cached' if row['cache_hit'] else 'GENERATED'}, {row['wall_s']:.2f} s wall "
              f"({row['over_perfect_wall']:.2f}x), {row['cpu_s']:.2f} s CPU ({row['over_perfect_cpu']:.2f}x); "
              f"split {row['split_hz']:.3f} Hz", flush=True)
    rec["runs"] = rows
    rec["generation_passes"] = 1 + sum(not r["cache_hit"] for r in rows)
    rec["cache_files"] = sorted(p.name for p in Path(cache).glob("superelement-*.npz"))
    rec["max_over_perfect_wall"] = max(r["over_perfect_wall"] for r in rows)
    rec["max_over_perfect_cpu"] = max(r["over_perfect_cpu"] for r in rows)
    print(f"  generation passes: {rec['generation_passes']}; cache files: {len(rec['cache_files'])}; "
          f"worst warm solve {rec['max_over_perfect_wall']:.2f}x wall, {rec['max_over_perfect_cpu']:.2f}x CPU "
          "of the perfect device's", flush=True)
    return rec


#: the must-show imperfections compared against the full solid base (case-file keys, Case.replace):
#: (a) 1 mg at the lip at 10°, (b) a 1 % 4th thickness harmonic at 10°, (c) 5 µm ovality,
#: (d) ceramic 2 misplaced by 1° and 0.1 mm
SOLID_COMPARISON = {
    "a_mass_1mg_10deg": {"imperfections.point_masses": [{"mass": 1e-6, "theta_deg": 10.0, "location": "lip"}]},
    "b_harmonic4_1pc_10deg": {"imperfections.thickness_harmonics": [{"order": 4, "amplitude": 0.01,
                                                                     "phase_deg": 10.0}]},
    "c_ovality_5um": {"imperfections.ovality": {"amplitude": 5e-6}},
    "d_misplaced_plate": {"ceramics.misplacement": [{"ceramic": 2, "dtheta_deg": 1.0, "dz": 1e-4}]},
}


def solid_comparison(path, names=("a_mass_1mg_10deg", "c_ovality_5um", "d_misplaced_plate"),
                     n_modes: int = 16) -> list[dict]:
    """The imperfect devices of ``SOLID_COMPARISON`` (``names``) at the case's mesh, with the base
    as the cached superelement tied to the wall (the product's path) and as the full solid base
    meshed on the wall's own foot (``[base] model = "solid"``, conforming, 221k DOFs and ≈ 7.7 GB
    at the default mesh: run alone). Per device: the pair, split, mode angle and Bryan factor of
    both (fem.solvers.modal.modal_analysis), the relative differences against the must-show
    limits (pair 1e-4, split 1 %, angle 0.1°, Bryan 1e-4), DOFs, wall and CPU s, peak RSS of the
    process so far. Uses GYROFEM_CACHE_DIR as set (warm: no generation pass)."""
    import gc

    from gyrofem import meshes
    from gyrofem.fem.assembly.assemble import assemble
    from gyrofem.fem.case import load_case
    from gyrofem.fem.solvers.modal import modal_analysis
    case0 = load_case(path)
    rows = []
    for name in names:
        row = {"name": name, "changes": SOLID_COMPARISON[name]}
        for model in ("superelement", "solid"):
            c = case0.replace({**SOLID_COMPARISON[name], "base.model": model})
            t = _clock()
            mesh = meshes.build(c)
            m = assemble(mesh, c)
            pj = modal_analysis(c, mesh, m, n_modes=n_modes)[2]
            w, cpu = _clock()
            row[model] = {"dofs": int(m.ndof), "frequencies_hz": list(pj["frequencies_hz"]),
                          "split_hz": pj["frequency_split_hz"], "mode_angle_deg": pj["mode_angle_deg"],
                          "bryan_factor": pj["bryan_factor"], "wall_s": w - t[0], "cpu_s": cpu - t[1],
                          "peak_rss_gb": _peak_rss_gb()}
            del mesh, m
            gc.collect()
        a, b = row["superelement"], row["solid"]
        # n = 2: a mode at φ and at φ + 90° is the same shape (cos 2(θ − φ) changes sign only)
        da = abs(a["mode_angle_deg"] - b["mode_angle_deg"]) % 90.0
        row["differences"] = {
            "pair_rel": float(np.max(np.abs(np.array(a["frequencies_hz"]) / np.array(b["frequencies_hz"]) - 1))),
            "split_rel": float(a["split_hz"] / b["split_hz"] - 1) if b["split_hz"] else None,
            "angle_deg": float(min(da, 90.0 - da)),
            "bryan_rel": float(a["bryan_factor"] / b["bryan_factor"] - 1)}
        d = row["differences"]
        row["met"] = {"pair": d["pair_rel"] <= 1e-4, "split": d["split_rel"] is not None and abs(d["split_rel"]) <= 1e-2,
                      "angle": d["angle_deg"] <= 0.1, "bryan": abs(d["bryan_rel"]) <= 1e-4}
        rows.append(row)
        print(f"  {name}: superelement {a['dofs']} DOFs {a['frequencies_hz'][0]:.3f}/{a['frequencies_hz'][1]:.3f} Hz "
              f"split {a['split_hz']:.4f} Hz angle {a['mode_angle_deg']:.3f} deg Bryan {a['bryan_factor']:.6f} "
              f"({a['wall_s']:.0f} s wall, {a['cpu_s']:.0f} s CPU); solid {b['dofs']} DOFs "
              f"{b['frequencies_hz'][0]:.3f}/{b['frequencies_hz'][1]:.3f} Hz split {b['split_hz']:.4f} Hz angle "
              f"{b['mode_angle_deg']:.3f} deg Bryan {b['bryan_factor']:.6f} ({b['wall_s']:.0f} s wall, "
              f"{b['cpu_s']:.0f} s CPU, peak {b['peak_rss_gb']:.2f} GB); pair {d['pair_rel']:.1e}, split "
              f"{d['split_rel']:+.2%}, angle {d['angle_deg']:.3f} deg, Bryan {d['bryan_rel']:+.1e}; met: "
              + ", ".join(k for k, v in row["met"].items() if v), flush=True)
    return rows


def summary_lines(rec: dict) -> list[str]:
    """Human-readable lines of the performance figures."""
    c, s, r = rec["coupled"], rec["shell_only"], rec["coupled_over_shell"]
    st = {k: v["wall_s"] for k, v in c["stages"].items()}
    lines = [f"== {rec['case']}: {rec['dofs']} DOFs (wall {rec['dofs_split']['wall']}, ceramics "
             f"{rec['dofs_split']['ceramics']}, base+stem {rec['dofs_split']['base']}; {rec['n_physical_dofs']} before u = T r)",
             f"   coupled solve (mesh + assemble + n = 2 pair): {c['total_wall_s']:.2f} s wall, {c['total_cpu_s']:.2f} s CPU; "
             f"factor fill {c['factor_fill'] / 1e6:.1f} M, {c['lanczos_solves']} Lanczos solves ({c['n_modes']} modes)",
             "   stages [wall s]: " + ", ".join(f"{k} {v:.2f}" for k, v in st.items()),
             f"   shell-only at the same wall mesh ({s['definition']}): {s['dofs']} DOFs, "
             f"{s['total_wall_s']:.2f} s wall, {s['total_cpu_s']:.2f} s CPU; fill {s['factor_fill'] / 1e6:.1f} M, "
             f"{s['lanczos_solves']} Lanczos solves",
             f"   coupled / shell-only: {r['wall']:.2f}x wall, {r['cpu']:.2f}x CPU (target 3x; fastest of {r['repeats']})",
             f"   same structure without ceramics and nets ({rec['structure_only']['dofs']} DOFs): "
             f"{rec['structure_only']['total_wall_s']:.2f} s wall; coupled / structure-only "
             f"{rec['coupled_over_structure']['wall']:.2f}x wall, {rec['coupled_over_structure']['cpu']:.2f}x CPU",
             *([f"   base superelement ({rec['superelement']['solid_dofs_replaced']} solid DOFs -> "
                f"{3 * rec['superelement']['interface_nodes']} interface + {rec['superelement']['modes']} modes below "
                f"{rec['superelement']['cutoff_hz']:g} Hz, {rec['superelement']['symmetry_order']}-fold cyclic): "
                f"generation pass {rec['superelement']['generation_s']:.2f} s, cold coupled solve "
                f"{rec['superelement']['cold_total_wall_s']:.2f} s wall (= {rec['superelement']['cold_total_wall_s'] / s['total_wall_s']:.1f}x "
                f"shell-only); the timed runs above are use passes (cached)",
                f"   full solid base instead: {rec['solid_base']['dofs']} DOFs, {rec['solid_base']['total_wall_s']:.2f} s wall, "
                f"fill {rec['solid_base']['factor_fill'] / 1e6:.1f} M; superelement vs solid: n = 2 "
                f"{rec['superelement']['n2_relative_error']:.1e}, Bryan {rec['superelement']['bryan_relative_error']:+.1e}"]
               if "superelement" in rec else []),
             f"   n = 2: {rec['n2_hz'][0]:.2f} / {rec['n2_hz'][1]:.2f} Hz, Bryan factor {rec['bryan_factor']:.5f}; "
             f"{rec['sweep_points']}-point sweep {rec['sweep_s']:.3f} s + Ritz basis {rec['ritz_s']:.3f} s (target 10 s)"]
    return lines


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("cases", nargs="*", default=[str(ROOT / "cases/reference_vcg.toml"),
                                                str(ROOT / "cases/reference_vcg_clamped.toml")])
    ap.add_argument("--out", default="bench_out")
    ap.add_argument("--points", type=int, default=400)
    ap.add_argument("--check", type=int, default=3,
                    help="direct complex solves checking the modal sweep (fem.solvers.harmonic: METIS-ordered complex LU, "
                         "a few seconds per point on the clamped device)")
    ap.add_argument("--check-max-dofs", type=int, default=100000, help="skip the direct check above this size")
    ap.add_argument("--repeat", type=int, default=1, help="coupled and shell-only solves, alternately; fastest counts")
    ap.add_argument("--modes", type=int, default=16, help="modes computed on both sides")
    ap.add_argument("--base-convergence", action="store_true",
                    help="only n = 1, n = 2 and torsion vs the base mesh (meshes/base.py), every direction, for the first case")
    ap.add_argument("--base-model", default="solid", choices=("solid", "superelement"),
                    help="base model of the convergence study (solid: no generation pass per mesh)")
    ap.add_argument("--imperfection-sequence", action="store_true",
                    help="only: ten imperfect walls (point masses, thickness harmonics) on one base design of the "
                         "first case: generation passes, cache files, warm coupled solve vs the perfect device's")
    ap.add_argument("--solid-comparison", default=None, metavar="NAMES",
                    help="only: imperfect devices of the first case, superelement vs the full solid base (must-show "
                         "tolerances); comma-separated names of SOLID_COMPARISON or 'all' (" + ", ".join(SOLID_COMPARISON) + ")")
    a = ap.parse_args(argv)
    if a.solid_comparison is not None:
        names = list(SOLID_COMPARISON) if a.solid_comparison == "all" else a.solid_comparison.split(",")
        bad = [n for n in names if n not in SOLID_COMPARISON]
        if bad:
            print(f"--solid-comparison: unknown {', '.join(bad)} (one of {', '.join(SOLID_COMPARISON)}, or all)",
                  file=sys.stderr)
            raise SystemExit(2)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    if a.solid_comparison is not None:
        rows = solid_comparison(a.cases[0], names, n_modes=a.modes)
        (out / "solid_comparison.json").write_text(json.dumps(rows, indent=1, default=float))
        return rows
    if a.imperfection_sequence:
        rec = imperfection_sequence(a.cases[0], n_modes=a.modes, repeat=max(2, a.repeat))
        (out / "imperfection_sequence.json").write_text(json.dumps(rec, indent=1, default=float))
        return rec
    if a.base_convergence:
        rows = base_convergence(a.cases[0], n_modes=a.modes, model=a.base_model)
        (out / "base_convergence.json").write_text(json.dumps(rows, indent=1, default=float))
        return rows
    records = []
    for c in a.cases:
        rec = run_case(c, out, a.points, a.check, a.repeat, a.modes, a.check_max_dofs)
        records.append(rec)
        print(json.dumps(rec, indent=1, default=float), flush=True)
    for rec in records:
        print("\n".join(summary_lines(rec)))
    print("\ndissertation (their geometry):", DISSERTATION)
    (out / "coupled_bench.json").write_text(json.dumps(records, indent=1, default=float))
    return records


if __name__ == "__main__":
    main()
