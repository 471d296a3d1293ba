r"""The two ways to evaluate one imperfect resonator of a tolerance study.

Full path (:func:`full_sample`)
    ``sampling.apply`` → ``meshes.build`` → ``fem.assembly.assemble.assemble`` → ``fem.reduction.two_mode.two_mode``
    (drive nets driven, sense nets open, the case's damping; no feed-through corrections: the
    generic-gyro parameters do not use them) → ``ReducedModel.generic_gyro_parameters`` →
    :func:`control_metrics`.

Perturbation path (:class:`PairSensitivity`)
    First-order changes of the nominal pair's 2×2 dynamics, from one eigen-solve (one
    factorization) of the nominal device. Let Ψ (ndof × 2) be the nominal n-pair in the frame of
    ``two_mode`` (x: cos nθ on the lip, y: sin nθ, lip-radial normalisation), with
    K_e = K + Θ_o C_oo⁻¹ Θ_oᵀ the stiffness with the sense nets open (Loveday's dissertation, eq. 6.4) and
    Ψᵀ M Ψ = m I, Ψᵀ K_e Ψ = m diag-in-frame(λ₁, λ₂). For an imperfect device K_e + δK_e,
    M + δM, G + δG, write its pair φ = Ψ a + χ with χ M-orthogonal to Ψ. Projecting
    (K_e + δK_e − λ(M + δM)) φ = 0 on Ψ gives

        [Ψᵀ(K_e + δK_e)Ψ − λ Ψᵀ(M + δM)Ψ] a = −Ψᵀ(δK_e − λ δM) χ,

    and χ = O(δ), so the right-hand side is O(δ²): the pair's frequencies and axes are, to first
    order, those of the 2×2 generalized problem

        K_r a = λ M_r a,   K_r = Ψᵀ(K_e + δK_e)Ψ,   M_r = Ψᵀ(M + δM)Ψ,                  (1)

    exactly the degenerate (or nearly degenerate) first-order perturbation theory of the pair
    (it needs no assumption that δ is small against the nominal split). Rotation enters through
    G_r = Ψᵀ(G + δG)Ψ; in M_r-orthonormal coordinates the skew 2×2 G_r becomes G_r/√det M_r, so
    the Bryan factor is k = G_r[1,0]/(2n √det M_r) (the two_mode convention G/m = 2nk[[0,−1],[1,0]]).

    Each imperfection enters (1) linearly through a few coordinates ξ_j:
    plate Δθ, Δz, rotation and relative material scatter directly; a thickness harmonic
    h₀(1 + a cos k(θ − φ)) through (a cos kφ, a sin kφ); ovality δ cos 2(θ − φ) through
    (δ cos 2φ, δ sin 2φ). The 2×2 sensitivities ∂K_r/∂ξ_j, ∂M_r/∂ξ_j, ∂G_r/∂ξ_j are central
    differences of Ψᵀ K_e(±h_j) Ψ, ... on meshes of identical topology (the mesh follows the
    imperfection by moving nodes: the derivative is that of the discrete model, the same
    discretisation the full path solves; a changed topology is refused). A point mass m at
    (θ, z) is exact in (1) for any θ: δM_r = m U(θ)ᵀU(θ), δG_r = 2m U(θ)ᵀ[e_z×]U(θ), with
    U(θ) (3 × 2) the displacement of Ψ at the mass point (``fem.elements.shell.surface_point_map`` at the
    ring's nodes, a least-squares Fourier series in θ between them, linear between rings in z).

    With (1) solved for (λ₁ ≤ λ₂, a₁): frequency √λ₁/2π, split (√λ₂ − √λ₁)/2π, mode angle from
    the lip pattern of Ψa₁ (as two_mode defines it). Damping: the case's (or the sample's) τ₁,
    τ₂, axis directly; a quality factor Q as two_mode applies it (c_i = ω_i/Q along the modes).

    Products of the wall's steel scatter with every other imperfection (kept, exact in (1)):
    the shell's stiffness is linear in its Young's modulus E and its mass in its density ρ
    (fem.elements.shell, isotropic at fixed ν), so with e_E, e_ρ the relative scatter of the
    wall's E and ρ (fem/studies/sampling.py: the wall only)

        K_r(ξ, e) = K_r(ξ) + e_E [K_w,r(ξ) − K_w,r(0)],   M_r(ξ, e) = M_r(ξ) + e_ρ [M_w,r(ξ) − M_w,r(0)]

    beyond the two linear terms, with K_w,r = (T_s Ψ)ᵀ K_shell (T_s Ψ) the wall's share of K_r
    (T_s: the shell rows of the model's constraint map). To first order in ξ the bracket is
    ξ_j ∂K_w,r/∂ξ_j, the central difference of the wall share on the same two meshes as ∂K_r/∂ξ_j
    (no extra model build). The steel also changes the pair's shape, because the plates do not
    follow the wall's E/ρ: with A = K_e − λ₀M (λ₀ the nominal pair's mean eigenvalue), the
    second-order (Löwdin) correction of the pair's 2×2 matrix from the product of two changes
    δA_a, δA_b is −[(δA_aΨ)ᵀ R (δA_bΨ) + (δA_bΨ)ᵀ R (δA_aΨ)], R the resolvent of A on the
    complement of Ψ (M-orthogonal to it). For the steel δA_E = e_E K_w and δA_ρ = −λ₀ e_ρ M_w,
    so with Y_E = R K_wΨ and Y_ρ = −λ₀ R M_wΨ (ndof × 2 each: one bordered factorization

        [[K − λ₀M, Θ_o, MΨ], [Θ_oᵀ, −C_oo, 0], [(MΨ)ᵀ, 0, 0]] [Y; φ; μ] = [F; 0; 0]

    of the nominal model, four solves) the product with coordinate j is
    −e ξ_j ∂/∂ξ_j [Y ᵀ A(ξ) Ψ + (Yᵀ A(ξ) Ψ)ᵀ], again a central difference on the FD meshes.
    These products matter because a plate's (or a harmonic's) split is the small difference of
    the wall's and the plate's stiffness and mass changes: 1 % on the wall's E or ρ moves such a
    split by 2–4 % (measured: tests/test_tolerance_paths.py, bench/tolerance.py validate).

    Neglected: the other O(δ²) terms (mode-shape change feeding back on the pair, products of
    the other imperfections, of ν with the rest) — the envelope of validity is measured against
    the full path (``python bench/tolerance.py validate``, tests/test_tolerance_paths.py).
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from gyrofem.fem.errors import GyrofemInputError

#: control schemes evaluated per sample (zero-rate offset and scale factor)
SCHEMES = ("open-loop", "damping-loop", "ftr")
GYRO_COLUMNS = ("frequency_hz", "split_hz", "mode_angle_deg", "tau1_s", "tau2_s", "damping_angle_deg", "bryan_factor")
METRIC_COLUMNS = GYRO_COLUMNS + tuple(f"zro_{s.replace('-', '_')}_deg_s" for s in SCHEMES) \
    + tuple(f"sf_{s.replace('-', '_')}" for s in SCHEMES)


def _quiet():
    os.environ["GYROFEM_QUIET"] = "1"


def control_metrics(gyros: list[dict], added_damping: float = 1.0) -> list[dict]:
    """Zero-rate offset [°/s] and scale factor (unit electrode gains: modal output per rad/s,
    amplitude set-point 1) of each control scheme, for a list of generic-gyro parameter dicts
    (``fem.control.steady.performance``; the offset does not depend on the electrode gains).
    A scheme whose steady state fails for a gyro (e.g. several open-loop lock points when the
    split is wide against the mode bandwidth) gets NaN there and its message in ``error``."""
    from gyrofem.fem.control.gyro import GenericGyro
    from gyrofem.fem.control.steady import performance
    keys = ("frequency_hz", "split_hz", "mode_angle_deg", "tau1_s", "tau2_s", "damping_angle_deg", "bryan_factor", "n")
    out = [{c: float(g[c]) for c in GYRO_COLUMNS} for g in gyros]
    gys = [GenericGyro(**{k: g[k] for k in keys}) for g in gyros]
    for s in SCHEMES:
        name = s.replace("-", "_")
        kd = added_damping if s == "damping-loop" else 0.0
        try:
            perf = performance(gys, s, added_damping=kd)
            pairs = list(zip(np.atleast_1d(perf.zero_rate_offset_deg_per_s), np.atleast_1d(perf.scale_factor)))
        except Exception:  # noqa: BLE001 - one bad set must not fail the others
            pairs = []
            for row, gy in zip(out, gys):
                try:
                    p = performance(gy, s, added_damping=kd)
                    pairs.append((p.zero_rate_offset_deg_per_s, p.scale_factor))
                except Exception as exc:  # noqa: BLE001 - recorded per sample
                    pairs.append((math.nan, math.nan))
                    row["error"] = (row.get("error", "") + f"; {s}: " if row.get("error") else f"{s}: ") + _message(exc)
        for row, (zro, sf) in zip(out, pairs):
            row[f"zro_{name}_deg_s"] = float(zro)
            row[f"sf_{name}"] = float(sf)
    return out


def _message(exc) -> str:
    return f"{type(exc).__name__}: {exc}".splitlines()[0][:300]


# ----------------------------------------------------------------------------- full path
def build_model(case):
    """(mesh, model) of a (scattered) case."""
    from gyrofem import meshes
    from gyrofem.fem.assembly.assemble import assemble
    from gyrofem.studies.sampling import tag_plate_materials
    mesh = tag_plate_materials(meshes.build(case), case)
    return mesh, assemble(mesh, case)


def reduce_pair(model, case, nev: int = 8):
    from gyrofem.fem.reduction.two_mode import two_mode
    from gyrofem.fem.reduction.two_mode import sense_conditions
    from gyrofem.fem.damping import damping_spec
    return two_mode(model, sense_conditions(model, "voltage"), damping=damping_spec(case), nev=nev,
                    static_correction=False, residual_modes=0)


#: the stages of a full-path sample (``full_sample(..., stages=...)``)
FULL_STAGES = ("mesh", "assemble", "two_mode", "control")


def full_sample(case, values, added_damping: float = 1.0, stages: dict | None = None) -> dict:
    """Metrics (``METRIC_COLUMNS``) of the imperfect device with parameter ``values``.
    ``stages``, if given, receives each stage's (wall, CPU) seconds of this process
    (``FULL_STAGES``: meshing, assembly with the base superelement read, two-mode reduction,
    control metrics)."""
    import time
    from gyrofem import meshes
    from gyrofem.fem.assembly.assemble import assemble
    from gyrofem.studies.sampling import apply, tag_plate_materials
    _quiet()
    clock = [time.perf_counter(), time.process_time()]

    def lap(name):
        now = [time.perf_counter(), time.process_time()]
        if stages is not None:
            stages[name] = (now[0] - clock[0], now[1] - clock[1])
        clock[:] = now
    scattered = apply(case, values)
    mesh = tag_plate_materials(meshes.build(scattered), scattered)
    lap("mesh")
    model = assemble(mesh, scattered)
    lap("assemble")
    params = reduce_pair(model, scattered).generic_gyro_parameters()
    lap("two_mode")
    out = control_metrics([params], added_damping)[0]
    lap("control")
    return out


#: modules a sample imports lazily on its first call (measured: 1.3 s CPU of a worker's first
#: full-path sample were imports: scipy.optimize from the flats' layout, scipy.stats/special
#: for the distributions, the PARDISO wrapper, ...); optional ones are skipped if absent
_WARM_MODULES = ("gyrofem.meshes", "gyrofem.fem.assembly.assemble", "gyrofem.fem.reduction.two_mode",
                 "gyrofem.fem.control.steady", "gyrofem.fem.damping", "gyrofem.fem.solvers.factor",
                 "gyrofem.fem.solvers.eigen", "gyrofem.studies.sampling", "scipy.optimize", "scipy.spatial",
                 "scipy.special", "scipy.stats", "scipy.fft", "scipy.sparse.linalg", "threadpoolctl", "pypardiso")


def warm_worker() -> float:
    """Import what a full-path or perturbation sample needs (a worker's start-up, run once per
    worker, in parallel, when a study's cluster starts, instead of inside its first sample).
    Imports only: no solver state is touched. Returns the seconds it took."""
    import importlib
    import time
    t0 = time.perf_counter()
    _quiet()
    for name in _WARM_MODULES:
        try:
            importlib.import_module(name)
        except ImportError:
            if name.startswith("gyrofem"):
                raise
    return time.perf_counter() - t0


# ----------------------------------------------------------------------------- perturbation path
def _projector(model, Psi):
    """(K_r, M_r, G_r) = Ψᵀ(K_e, M, G)Ψ of a model, sense nets open."""
    import scipy.sparse as sp
    from gyrofem.fem.reduction.two_mode import default_conditions
    conds = default_conditions(model)
    o = [i for i, nm in enumerate(model.net_names) if conds[nm] == "open"]
    theta = model.theta.toarray() if sp.issparse(model.theta) else np.asarray(model.theta, float)
    Kr = Psi.T @ (model.K @ Psi)
    if o:
        PT = Psi.T @ theta[:, o]
        Kr = Kr + PT @ np.linalg.solve(np.asarray(model.capacitance)[np.ix_(o, o)], PT.T)
    Mr = Psi.T @ (model.M @ Psi)
    Gr = Psi.T @ (model.G @ Psi)
    return 0.5 * (Kr + Kr.T), 0.5 * (Mr + Mr.T), 0.5 * (Gr - Gr.T)


def _wall_share(mesh, model, Psi, case):
    """(K_w,r, M_w,r) = (T_s Ψ)ᵀ (K_shell, M_shell) (T_s Ψ): the wall's steel share of the
    projected matrices at the case's nominal wall material (no supports' springs, no point
    masses: the parts proportional to the wall's E and ρ)."""
    from gyrofem.fem.elements.shell import ShellMaterial, assemble_shell
    steel = case.material(case.cylinder.material)
    sh = assemble_shell(mesh.shell, ShellMaterial(steel.youngs_modulus, steel.poisson_ratio, steel.density))
    U = model.T[: model.info.n_shell_dofs] @ Psi
    Kw, Mw = U.T @ (sh.K @ U), U.T @ (sh.M @ U)
    return 0.5 * (Kw + Kw.T), 0.5 * (Mw + Mw.T)


def _steel_response(mesh, model, Psi, case, lam0: float) -> np.ndarray:
    """Y = [Y_E, Y_ρ] (ndof × 4) of the module docstring: R K_wΨ and −λ₀ R M_wΨ, R the
    resolvent of K_e − λ₀M on the M-orthogonal complement of the nominal pair (bordered solve:
    the pair's own near-singularity is removed by the constraint ΨᵀMY = 0)."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla
    from gyrofem.fem.elements.shell import ShellMaterial, assemble_shell
    from gyrofem.fem.reduction.two_mode import default_conditions
    steel = case.material(case.cylinder.material)
    sh = assemble_shell(mesh.shell, ShellMaterial(steel.youngs_modulus, steel.poisson_ratio, steel.density))
    Ts = model.T[: model.info.n_shell_dofs]
    U = Ts @ Psi
    F = np.hstack([Ts.T @ (sh.K @ U), -lam0 * (Ts.T @ (sh.M @ U))])
    conds = default_conditions(model)
    o = [i for i, nm in enumerate(model.net_names) if conds[nm] == "open"]
    theta = model.theta.toarray() if sp.issparse(model.theta) else np.asarray(model.theta, float)
    MPsi = model.M @ Psi
    n = int(model.ndof)
    Th = sp.csr_matrix(theta[:, o]) if o else sp.csr_matrix((n, 0))
    C = sp.csr_matrix(np.asarray(model.capacitance)[np.ix_(o, o)]) if o else sp.csr_matrix((0, 0))
    big = sp.bmat([[model.K - lam0 * model.M, Th, sp.csr_matrix(MPsi)],
                   [Th.T, -C, None], [sp.csr_matrix(MPsi).T, None, sp.csr_matrix((2, 2))]], format="csc")
    rhs = np.vstack([F, np.zeros((len(o) + 2, 4))])
    return np.asarray(spla.splu(big).solve(rhs))[:n]


def _pair_residual(model, Psi, Y, lam0: float) -> np.ndarray:
    """Yᵀ (K_e − λ₀M) Ψ (4 × 2) of a model (sense nets open)."""
    import scipy.sparse as sp
    from gyrofem.fem.reduction.two_mode import default_conditions
    conds = default_conditions(model)
    o = [i for i, nm in enumerate(model.net_names) if conds[nm] == "open"]
    theta = model.theta.toarray() if sp.issparse(model.theta) else np.asarray(model.theta, float)
    AP = model.K @ Psi - lam0 * (model.M @ Psi)
    if o:
        Th = theta[:, o]
        AP = AP + Th @ np.linalg.solve(np.asarray(model.capacitance)[np.ix_(o, o)], Th.T @ Psi)
    return Y.T @ AP


def steel_indices(tolerances) -> tuple:
    """Indices of the wall's E and ρ scatter in ``tolerances.parameters`` (None where absent)."""
    find = lambda key: next((j for j, p in enumerate(tolerances.parameters) if p.target == ("steel", key)), None)  # noqa: E731
    return find("youngs_modulus"), find("density")


def _layout(mesh, model) -> tuple:
    return (int(model.ndof), mesh.shell.elements.tobytes(), tuple(p.elements.tobytes() for p in mesh.solids),
            tuple(t.shell_nodes.tobytes() for t in mesh.ties))


def _fourier_fit(theta, values, order: int):
    """Least-squares coefficients of values(θ) ≈ Σ_{k ≤ order} (a_k cos kθ + b_k sin kθ)."""
    cols = [np.ones_like(theta)]
    for k in range(1, order + 1):
        cols += [np.cos(k * theta), np.sin(k * theta)]
    A = np.column_stack(cols)
    return np.linalg.lstsq(A, values.reshape(len(theta), -1), rcond=None)[0]


def _fourier_eval(coef, theta, shape):
    order = (coef.shape[0] - 1) // 2
    cols = [np.ones_like(theta)]
    for k in range(1, order + 1):
        cols += [np.cos(k * theta), np.sin(k * theta)]
    return (np.column_stack(cols) @ coef).reshape((len(theta),) + shape)


@dataclass(frozen=True)
class MassRing:
    """U(θ) (3 × 2) of the nominal pair on one or two rings (linear in z between them)."""
    coefs: tuple        # Fourier coefficients per ring, each (2K+1, 6)
    weights: tuple      # interpolation weight per ring


def _mass_ring(mesh, model, Psi, spec, case) -> MassRing:
    from gyrofem.fem.elements.shell import surface_point_map
    shell = mesh.shell
    z_all = shell.mid[:, 2]
    z = case.cylinder.length if spec.location == "lip" else spec.z
    levels = np.unique(np.round(z_all, 12))
    if z >= levels.max() - 1e-12:
        pick = [(levels.max(), 1.0)]
    elif z <= levels.min():
        pick = [(levels.min(), 1.0)]
    else:
        hi = int(np.searchsorted(levels, z))
        z0, z1 = levels[hi - 1], levels[hi]
        w1 = (z - z0) / (z1 - z0)
        pick = [(z0, 1.0 - w1), (z1, w1)]
    zeta = {"outer": 1.0, "mid": 0.0, "inner": -1.0}[spec.surface]
    T_shell = model.T[: model.info.n_shell_dofs]
    shapes = T_shell @ Psi
    coefs, weights = [], []
    for level, w in pick:
        nodes = np.flatnonzero(np.abs(z_all - level) < 1e-9)
        th = np.arctan2(shell.mid[nodes, 1], shell.mid[nodes, 0])
        U = (surface_point_map(shell, nodes, zeta) @ shapes).reshape(len(nodes), 3, 2)
        coefs.append(_fourier_fit(th, U, min(16, (len(nodes) - 1) // 2 - 1)))
        weights.append(w)
    return MassRing(tuple(coefs), tuple(weights))


def _mass_terms(ring: MassRing, mass, theta_rad):
    """δM_r, δG_r (S, 2, 2) of masses (S,) at angles (S,) [rad]."""
    U = sum(w * _fourier_eval(c, np.asarray(theta_rad, float), (3, 2)) for c, w in zip(ring.coefs, ring.weights))
    S = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    m = np.asarray(mass, float)[:, None, None]
    dM = m * np.einsum("sci,scj->sij", U, U)
    dG = 2.0 * m * np.einsum("sci,cd,sdj->sij", U, S, U)
    return dM, dG


def linear_coordinates(tolerances) -> list[tuple]:
    """The coordinates ξ_j of (1): (name, kind, index-or-key, ...) in a fixed order."""
    coords = []
    for j, p in enumerate(tolerances.parameters):
        t = p.target
        if t[0] in ("ceramic", "plate_material", "steel"):
            coords.append((p.name, "direct", j))
    for i, order in enumerate(tolerances.harmonic_orders):
        coords += [(f"h{order}.cos", "harmonic", i, "cos"), (f"h{order}.sin", "harmonic", i, "sin")]
    if any(p.target[0] == "ovality" for p in tolerances.parameters):
        coords += [("ovality.cos", "ovality", 0, "cos"), ("ovality.sin", "ovality", 0, "sin")]
    return coords


def _index(tolerances, target) -> int:
    return next(j for j, p in enumerate(tolerances.parameters) if p.target == target)


def _neutral(tolerances) -> np.ndarray:
    """Parameter values of the nominal device (damping at its distributions' centres)."""
    v = np.zeros(len(tolerances.parameters))
    for j, p in enumerate(tolerances.parameters):
        if p.target[0] == "damping":
            v[j] = p.dist.centre
    return v


def _width(d) -> float:
    return d.sigma if d.kind != "uniform" else 0.5 * (d.high - d.low)


def coordinate_values(tolerances, coord, xi: float) -> np.ndarray:
    """Parameter values putting coordinate ``coord`` at ξ (all others nominal)."""
    v = _neutral(tolerances)
    kind = coord[1]
    if kind == "direct":
        v[coord[2]] = xi
        return v
    if kind == "harmonic":
        i = coord[2]
        order = tolerances.harmonic_orders[i]
        ja, jp = _index(tolerances, ("harmonic", i, "amplitude")), _index(tolerances, ("harmonic", i, "phase"))
    else:
        order = 2
        ja, jp = _index(tolerances, ("ovality", "amplitude")), _index(tolerances, ("ovality", "phase"))
    # a cos k(θ - φ) with a cos kφ = ξ (sin: a sin kφ = ξ), a ≥ 0
    base = 0.0 if coord[3] == "cos" else 90.0
    v[ja] = abs(xi)
    v[jp] = (base + (180.0 if xi < 0 else 0.0)) / order
    return v


def coordinate_step(tolerances, coord) -> float:
    """FD step h_j: 2 % of the coordinate's spread (σ or half-width). The mesh follows a plate
    by moving nodes, and the projected matrices carry large higher-order terms of that motion:
    a plate Δθ step of σ/4 gave a slope 4 % off, σ/20 0.2 % (central differences, O(h²))."""
    if coord[1] == "direct":
        return 0.02 * _width(tolerances.parameters[coord[2]].dist)
    j = _index(tolerances, ("harmonic", coord[2], "amplitude") if coord[1] == "harmonic" else ("ovality", "amplitude"))
    d = tolerances.parameters[j].dist
    return 0.02 * max(_width(d), abs(d.centre))


def _sensitivity_task(case, Psi, layout, coord, h, Y=None, lam0=0.0):
    """(dK, dM, dG, dK_w, dM_w, dZ) of one coordinate by central differences (a Dask task); the
    wall shares' derivatives dK_w, dM_w and dZ = ∂(Yᵀ A Ψ)/∂ξ (4 × 2; module docstring) are zero
    for the steel's own coordinates (the shell is linear in E and ρ) and without steel scatter."""
    from gyrofem.studies.sampling import apply
    _quiet()
    out = []
    steel = coord[1] == "direct" and case.tolerances.parameters[coord[2]].target[0] == "steel"
    for sign in (1.0, -1.0):
        mesh, model = build_model(apply(case, coordinate_values(case.tolerances, coord, sign * h)))
        if _layout(mesh, model) != layout:
            raise GyrofemInputError(f"perturbation path: the mesh at {coord[0]} = {sign * h:+g} has another topology "
                                    "than the nominal's (use --method full, or a [base] model that does not change)")
        if steel or Y is None:
            wall = (np.zeros((2, 2)), np.zeros((2, 2)), np.zeros((4, 2)))
        else:
            wall = _wall_share(mesh, model, Psi, case) + (_pair_residual(model, Psi, Y, lam0),)
        out.append(_projector(model, Psi) + wall)
    return tuple((a - b) / (2.0 * h) for a, b in zip(*out))


@dataclass(frozen=True)
class PairSensitivity:
    """The nominal pair and the 2×2 sensitivities of (1) (module docstring)."""
    n: int
    lip: np.ndarray            # (2, 2) lip Fourier coefficients (cos, sin) of Ψ's columns
    K0: np.ndarray
    M0: np.ndarray
    G0: np.ndarray
    coords: tuple              # linear coordinates (see linear_coordinates)
    steps: np.ndarray
    dK: np.ndarray             # (C, 2, 2)
    dM: np.ndarray
    dG: np.ndarray
    dKw: np.ndarray            # (C, 2, 2) derivatives of the wall's stiffness share (× e_E)
    dMw: np.ndarray            # (C, 2, 2) derivatives of the wall's mass share (× e_ρ)
    dKE: np.ndarray            # (C, 2, 2) the steel's mode-shape products (× e_E, into K_r)
    dKrho: np.ndarray          # (C, 2, 2) (× e_ρ, into K_r)
    rings: tuple               # MassRing per tolerance point mass
    nominal: dict              # two_mode's generic-gyro parameters of the nominal device
    quality_factor: float | None
    damping: tuple             # nominal (tau_1, tau_2, axis_rad) or None
    ndof: int

    def evaluate(self, tolerances, values) -> list[dict]:
        """Generic-gyro parameter dicts of samples ``values`` (S, D), to first order."""
        from gyrofem.fem.reduction.two_mode import _wrap_axis
        values = np.atleast_2d(np.asarray(values, float))
        S = len(values)
        X = np.zeros((S, len(self.coords)))
        for c, coord in enumerate(self.coords):
            if coord[1] == "direct":
                X[:, c] = values[:, coord[2]]
                continue
            if coord[1] == "harmonic":
                i = coord[2]
                order = tolerances.harmonic_orders[i]
                ja, jp = _index(tolerances, ("harmonic", i, "amplitude")), _index(tolerances, ("harmonic", i, "phase"))
            else:
                order, ja, jp = 2, _index(tolerances, ("ovality", "amplitude")), _index(tolerances, ("ovality", "phase"))
            ph = np.radians(values[:, jp]) * order
            X[:, c] = values[:, ja] * (np.cos(ph) if coord[3] == "cos" else np.sin(ph))
        K = self.K0 + np.einsum("sc,cij->sij", X, self.dK)
        M = self.M0 + np.einsum("sc,cij->sij", X, self.dM)
        G = self.G0 + np.einsum("sc,cij->sij", X, self.dG)
        jE, jrho = steel_indices(tolerances)
        if jE is not None:          # wall E × every other imperfection (module docstring)
            K = K + values[:, jE, None, None] * np.einsum("sc,cij->sij", X, self.dKw + self.dKE)
        if jrho is not None:
            M = M + values[:, jrho, None, None] * np.einsum("sc,cij->sij", X, self.dMw)
            K = K + values[:, jrho, None, None] * np.einsum("sc,cij->sij", X, self.dKrho)
        for i, ring in enumerate(self.rings):
            jm, jt = _index(tolerances, ("point_mass", i, "mass")), _index(tolerances, ("point_mass", i, "theta"))
            dM, dG = _mass_terms(ring, values[:, jm], np.radians(values[:, jt]))
            M, G = M + dM, G + dG
        # 2x2 generalized eigenproblem, closed form via L^-1 K L^-T (L = Cholesky of M)
        l11 = np.sqrt(M[:, 0, 0])
        l21 = M[:, 1, 0] / l11
        l22 = np.sqrt(M[:, 1, 1] - l21 ** 2)
        Linv = np.zeros((S, 2, 2))
        Linv[:, 0, 0] = 1 / l11
        Linv[:, 1, 1] = 1 / l22
        Linv[:, 1, 0] = -l21 / (l11 * l22)
        A = Linv @ K @ np.transpose(Linv, (0, 2, 1))
        lam, vec = np.linalg.eigh(0.5 * (A + np.transpose(A, (0, 2, 1))))
        a1 = np.einsum("sji,sj->si", Linv, vec[:, :, 0])            # a = L^-T y
        w = a1 @ self.lip.T                                          # lip (cos, sin) of Ψ a1
        detM = M[:, 0, 0] * M[:, 1, 1] - M[:, 0, 1] ** 2
        bryan = G[:, 1, 0] / (2 * self.n * np.sqrt(detM))
        om = np.sqrt(lam)
        out = []
        for s in range(S):
            angle = _wrap_axis(math.atan2(w[s, 1], w[s, 0]) / self.n, self.n)
            row = {"frequency_hz": om[s, 0] / (2 * math.pi), "split_hz": (om[s, 1] - om[s, 0]) / (2 * math.pi),
                   "mode_angle_deg": math.degrees(angle), "bryan_factor": float(bryan[s]), "n": self.n}
            row.update(self._damping(tolerances, values[s], om[s], angle))
            out.append(row)
        return out

    def _damping(self, tolerances, v, om, angle) -> dict:
        from gyrofem.fem.reduction.two_mode import _wrap_axis
        d = {}
        for j, p in enumerate(tolerances.parameters):
            if p.target[0] == "damping":
                d[p.target[1]] = v[j]
        if self.damping is None and not d:
            Q = self.quality_factor
            # c_i = ω_i/Q along the modes: the maximum-damping axis is the upper mode's
            return {"tau1_s": 2 * Q / om[1], "tau2_s": 2 * Q / om[0],
                    "damping_angle_deg": math.degrees(_wrap_axis(angle + math.pi / (2 * self.n), self.n))}
        t1, t2, ax = self.damping if self.damping is not None else (None, None, 0.0)
        t1, t2 = d.get("tau_1", t1), d.get("tau_2", t2)
        ax = math.radians(d["axis"]) if "axis" in d else ax
        # canonical form (generic_gyro_parameters): tau1 <= tau2, tau1's axis
        if t1 > t2:
            t1, t2, ax = t2, t1, ax + math.pi / (2 * self.n)
        return {"tau1_s": float(t1), "tau2_s": float(t2),
                "damping_angle_deg": math.degrees(_wrap_axis(ax, self.n)) if t1 != t2 else 0.0}


def nominal_pair(case, nev: int = 8):
    """(mesh, model, Ψ, lip, two_mode result) of the nominal device (the one factorization)."""
    from gyrofem.fem.reduction.two_mode import _eigenpairs, _electrical, _geometric_frame, _geometry_of, lip_fourier
    from gyrofem.fem.reduction.two_mode import sense_conditions
    from gyrofem.studies.sampling import apply
    _quiet()
    nominal = apply(case, _neutral(case.tolerances))
    mesh, model = build_model(nominal)
    reduced = reduce_pair(model, nominal, nev=nev)
    conds = sense_conditions(model, "voltage")
    _, _, _, Uo, Coo, *_ = _electrical(model, conds)
    lam, phi, _ = _eigenpairs(model.K.tocsr(), model.M.tocsr(), Uo, Coo, None, nev)
    i, j = reduced.meta["pair_indices"]
    Phi = phi[:, [i, j]]
    geo = _geometry_of(model, None)
    W = lip_fourier(Phi, geo, reduced.n)
    E = _geometric_frame(W)
    Psi = Phi @ E
    Psi = Psi / abs((W @ E)[0, 0])
    return mesh, model, Psi, lip_fourier(Psi, geo, reduced.n), reduced


def sensitivity(case, submit=None) -> PairSensitivity:
    """Build the perturbation model of ``case`` (its [tolerances]). ``submit(fn, *args)`` runs
    the finite-difference tasks (a Dask client's submit; default: in this process)."""
    tol = case.tolerances
    mesh, model, Psi, lip, reduced = nominal_pair(case)
    K0, M0, G0 = _projector(model, Psi)
    layout = _layout(mesh, model)
    coords = linear_coordinates(tol)
    steps = np.array([coordinate_step(tol, c) for c in coords])
    lam0 = 0.5 * float(np.trace(np.linalg.solve(M0, K0)))
    Y = _steel_response(mesh, model, Psi, case, lam0) if any(j is not None for j in steel_indices(tol)) else None
    if submit is None:
        results = [_sensitivity_task(case, Psi, layout, c, h, Y, lam0) for c, h in zip(coords, steps)]
    else:
        futures = [submit(_sensitivity_task, case, Psi, layout, c, float(h), Y, lam0) for c, h in zip(coords, steps)]
        results = [f.result() for f in futures]
    dK = np.array([r[0] for r in results]).reshape(-1, 2, 2)
    dM = np.array([r[1] for r in results]).reshape(-1, 2, 2)
    dG = np.array([r[2] for r in results]).reshape(-1, 2, 2)
    dKw = np.array([r[3] for r in results]).reshape(-1, 2, 2)
    dMw = np.array([r[4] for r in results]).reshape(-1, 2, 2)
    dZ = np.array([r[5] for r in results]).reshape(-1, 4, 2)
    dKE = -(dZ[:, :2] + np.transpose(dZ[:, :2], (0, 2, 1)))
    dKrho = -(dZ[:, 2:] + np.transpose(dZ[:, 2:], (0, 2, 1)))
    rings = tuple(_mass_ring(mesh, model, Psi, spec, case) for spec in tol.point_masses)
    d = case.damping
    damping = None if d.tau_1 is None else (d.tau_1, d.tau_2, d.axis)
    return PairSensitivity(reduced.n, lip, K0, M0, G0, tuple(coords), steps, dK, dM, dG, dKw, dMw, dKE, dKrho, rings,
                           reduced.generic_gyro_parameters(), d.quality_factor, damping, int(model.ndof))


def perturbation_samples(sens: PairSensitivity, case, values, added_damping: float = 1.0) -> list[dict]:
    """Metrics of samples ``values`` (S, D) on the perturbation path."""
    return control_metrics(sens.evaluate(case.tolerances, values), added_damping)
