"""Modes and harmonic response of the coupled electromechanical model (Loveday's dissertation, eqs. 2.7, 2.18, 2.19).

Model (:class:`fem.assembly.model.FEModel`)::

    M r̈ + (D + Ω G) ṙ + K r − Θ v = f,       Θᵀ r + C v = q

Harmonic response at ω (Ω = 0 unless given), with complex amplitudes (e^{iωt}) and damping

* structural, from a quality factor Q: K → K (1 + i/Q)   (the dissertation's "imaginary stiffness"), or
* Rayleigh: D = α M + β K,

and per-net conditions (:mod:`fem.assembly.electrodes`): the open nets are eliminated (q = 0), the others
have v prescribed (driven: V, shorted/charge_amp: 0)::

    [K* + iω(D + ΩG) − ω²M + Θ_O C_OO⁻¹ Θ_Oᵀ] r = f + (Θ_F − Θ_O C_OO⁻¹ C_OF) v_F
    v_O = −C_OO⁻¹ (Θ_Oᵀ r + C_OF v_F),       q = Θᵀ r + C v

The admittance of a driven net j is Y = iω q_j / v_j [S]; k_eff follows eq. 2.19 re-derived in its
usual form (Berlincourt; IEEE Std 176) from the frequencies of maximum and minimum |Y|::

    k_eff² = (f_min² − f_max²) / f_min²        (f_max: resonance, f_min: anti-resonance)

Fast sweeps use a Ritz basis: the lowest shorted-circuit modes near the band *plus the static
response to a unit voltage on every net* (static correction), on which every condition and
frequency is solved exactly in the reduced space. ``direct`` solves the full sparse system at
every frequency (one factorization per frequency: a factorization cannot be reused when ω
changes). The modal method's error against the direct one is measured by the tests and bench.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from gyrofem.fem.damping import check_quality_factor, loss_factor
from gyrofem.fem.assembly.electrodes import NetCondition, electrical_reduction, parse_conditions
from gyrofem.fem.errors import GyrofemInputError
from gyrofem.fem.assembly.model import FEModel
from gyrofem.fem.solvers.factor import SparseFactor  # noqa: F401  (lives in fem.solvers; importable from here too)


@dataclass(frozen=True)
class StructuralDamping:
    """Damping of a harmonic solve: ``quality_factor`` Q as the structural (hysteretic) stiffness
    K(1 + iη), η = 1/Q (the harmonic analysis's damping model, :mod:`gyrofem.fem.damping`), and/or
    Rayleigh ``alpha`` [1/s], ``beta`` [s] (D = αM + βK)."""

    quality_factor: float | None = None
    alpha: float = 0.0
    beta: float = 0.0

    def __post_init__(self):
        if self.quality_factor is not None:
            check_quality_factor(self.quality_factor, "harmonic damping")

    @property
    def loss_factor(self) -> float:
        return loss_factor(self.quality_factor)


@dataclass(frozen=True)
class Modes:
    frequencies_hz: np.ndarray   # (n,)
    shapes: np.ndarray           # (ndof, n), mass-normalised
    conditions: dict
    operator: object = None      # the shift-invert operator of the solve (fem.solvers.eigen.ShiftInvert)
    meta: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Response:
    """Complex amplitudes over frequency: r (ndof or reduced, nf), v and q (nnets, nf)."""

    frequencies_hz: np.ndarray
    r: np.ndarray | None
    v: np.ndarray
    q: np.ndarray
    net_names: tuple
    method: str

    def net(self, name: str) -> int:
        return list(self.net_names).index(name)

    def admittance(self, name: str) -> np.ndarray:
        """Y = iω q / v of a driven net [S]."""
        j = self.net(name)
        return 1j * 2 * np.pi * self.frequencies_hz * self.q[j] / self.v[j]


# ---------------------------------------------------------------------------------------------
# sparse factorization
# ---------------------------------------------------------------------------------------------

# ---------------------------------------------------------------------------------------------
# modes
# ---------------------------------------------------------------------------------------------

def _open_update(model: FEModel, conditions: dict):
    red = electrical_reduction(model.theta, model.capacitance, model.net_names, conditions)
    return red, red.theta_open, red.cinv_open


def natural_modes(model: FEModel, conditions: dict | None = None, n_modes: int = 10,
                  around_hz: float = 0.0) -> Modes:
    """Undamped, non-rotating modes nearest ``around_hz`` (the lowest for 0) with the given net
    conditions, Sturm-checked (:func:`fem.solvers.eigen.eigensolve`).

    Open nets add the rank-nO stiffness Θ_O C_OO⁻¹ Θ_Oᵀ; shift-invert uses the Woodbury identity
    on one LDLᵀ factorization of K − σM.
    """
    from gyrofem.fem.solvers.eigen import Lowest, LowRankUpdate, Nearest, eigensolve
    cond = parse_conditions(model.net_names, conditions)
    _, U, W = _open_update(model, cond)
    update = LowRankUpdate(np.asarray(U, float), np.linalg.inv(W)) if U.shape[1] else None
    request = Lowest(min(n_modes, model.ndof - 2)) if around_hz == 0.0 else Nearest(n_modes, float(around_hz))
    res = eigensolve(model.K, model.M, request, update=update)
    return Modes(frequencies_hz=res.frequencies_hz, shapes=res.shapes, conditions=cond, operator=res.operator,
                 meta=res.meta)


def _drive_vector(model: FEModel, cond: dict) -> np.ndarray:
    return np.array([complex(cond[n].voltage) if cond[n].kind == "driven" else 0.0 for n in model.net_names])


def _solve_frequency(K, M, D, G, rate, U, W, Theta, C, red, vfix, force, omega, eta):
    """One frequency, dense or sparse matrices."""
    dense = isinstance(K, np.ndarray)
    A = K * (1 + 1j * eta) - omega ** 2 * M
    if D is not None:
        A = A + 1j * omega * D
    if rate:
        A = A + 1j * omega * rate * G
    rhs = red.drive @ vfix
    if force is not None:
        rhs = rhs + force
    if dense:
        A = A + U @ W @ U.T
        r = np.linalg.solve(A, rhs)
    else:
        lu = SparseFactor(A)
        if U.shape[1]:
            Z = lu.solve(np.asfortranarray(U.astype(complex)))
            y = lu.solve(rhs.astype(complex))
            S = np.linalg.inv(W) + U.T @ Z
            r = y - Z @ np.linalg.solve(S, U.T @ y)
        else:
            r = lu.solve(rhs.astype(complex))
    nn = C.shape[0]
    v = np.zeros(nn, complex)
    v[red.fixed_idx] = vfix
    O = red.open_idx
    if O.size:
        v[O] = -W @ (U.T @ r + C[np.ix_(O, red.fixed_idx)] @ vfix)
    q = Theta.T @ r + C @ v
    return r, v, q


def _damping_matrix(K, M, damping: StructuralDamping):
    if damping.alpha == 0.0 and damping.beta == 0.0:
        return None
    return damping.alpha * M + damping.beta * K


def direct_response(model: FEModel, frequencies_hz, conditions: dict, damping: StructuralDamping = StructuralDamping(),
                    force: np.ndarray | None = None, rotation_rate: float = 0.0, keep_r: bool = False) -> Response:
    """Full sparse solve at each frequency (reference method)."""
    cond = parse_conditions(model.net_names, conditions)
    red = electrical_reduction(model.theta, model.capacitance, model.net_names, cond)
    vfix = _drive_vector(model, cond)[red.fixed_idx]
    D = model.D if model.D is not None else _damping_matrix(model.K, model.M, damping)
    fr = np.atleast_1d(np.asarray(frequencies_hz, float))
    nn = len(model.net_names)
    V = np.zeros((nn, fr.size), complex); Q = np.zeros_like(V)
    R = np.zeros((model.ndof, fr.size), complex) if keep_r else None
    for k, f in enumerate(fr):
        r, v, q = _solve_frequency(model.K, model.M, D, model.G, rotation_rate, red.theta_open, red.cinv_open,
                                   model.theta, model.capacitance, red, vfix, force, 2 * np.pi * f, damping.loss_factor)
        V[:, k], Q[:, k] = v, q
        if keep_r:
            R[:, k] = r
    return Response(fr, R, V, Q, tuple(model.net_names), "direct")


@dataclass(frozen=True)
class RitzModel:
    """Model projected on a Ritz basis B (ndof × m): r = B a; dense reduced matrices."""

    basis: np.ndarray
    K: np.ndarray
    M: np.ndarray
    G: np.ndarray
    theta: np.ndarray
    capacitance: np.ndarray
    net_names: tuple
    n_modes: int


def ritz_model(model: FEModel, n_modes: int = 20, around_hz: float = 0.0, extra: np.ndarray | None = None,
               modes=None) -> RitzModel:
    """Modal basis (all nets shorted) plus static correction (K + σ₀M)⁻¹Θ (and of ``extra`` loads),
    σ₀ = (0.2π·around_hz)² (zero for around_hz = 0: the plain static correction K⁻¹Θ).

    BLAS on one thread (the tall-skinny products BᵀMB: OpenBLAS threads spin on a loaded 2-core
    machine, measured 2.8 s instead of ~0.1 s in ``gyrofem run``)."""
    from gyrofem.fem.elements.shell import single_thread_blas
    with single_thread_blas():
        return _ritz_model(model, n_modes, around_hz, extra, modes)


def _ritz_model(model, n_modes, around_hz, extra, modes) -> RitzModel:
    loads = model.theta if extra is None else np.hstack([model.theta, extra])
    if modes is not None and getattr(modes, "factor", None) is not None:
        # reuse a computed mode set and its factorization (K_c − σM, σ ≤ 0 small): no new solve
        lu = modes.factor
    else:
        modes = natural_modes(model, {n: "shorted" for n in model.net_names}, n_modes=n_modes, around_hz=around_hz)
        # static correction; a small negative shift keeps it defined for free (unsupported) bodies
        shift = (2 * np.pi * 0.1 * around_hz) ** 2
        lu = SparseFactor(model.K + shift * model.M)
    static = lu.solve(np.asfortranarray(loads))
    B = np.hstack([modes.shapes, static])
    B = B / np.sqrt(np.einsum("ij,ij->j", B, model.M @ B))
    # M-orthonormalise (drop dependent columns)
    Mb = B.T @ (model.M @ B)
    w, Vv = np.linalg.eigh(0.5 * (Mb + Mb.T))
    keep = w > w.max() * 1e-12
    B = B @ (Vv[:, keep] / np.sqrt(w[keep]))
    K = B.T @ (model.K @ B)
    M = B.T @ (model.M @ B)
    G = B.T @ (model.G @ B)
    return RitzModel(basis=B, K=0.5 * (K + K.T), M=0.5 * (M + M.T), G=0.5 * (G - G.T), theta=B.T @ model.theta,
                     capacitance=model.capacitance, net_names=tuple(model.net_names), n_modes=modes.shapes.shape[1])


def modal_response(ritz: RitzModel, frequencies_hz, conditions: dict, damping: StructuralDamping = StructuralDamping(),
                   force: np.ndarray | None = None, rotation_rate: float = 0.0) -> Response:
    """Sweep on the Ritz model: exact in the reduced space (modal superposition + static correction)."""
    cond = parse_conditions(ritz.net_names, conditions)
    red = electrical_reduction(ritz.theta, ritz.capacitance, ritz.net_names, cond)
    vfix = np.array([complex(cond[n].voltage) if cond[n].kind == "driven" else 0.0 for n in ritz.net_names])[red.fixed_idx]
    D = _damping_matrix(ritz.K, ritz.M, damping)
    fred = None if force is None else ritz.basis.T @ force
    fr = np.atleast_1d(np.asarray(frequencies_hz, float))
    nn = len(ritz.net_names)
    V = np.zeros((nn, fr.size), complex); Q = np.zeros_like(V)
    Rr = np.zeros((ritz.K.shape[0], fr.size), complex)
    for k, f in enumerate(fr):
        r, v, q = _solve_frequency(ritz.K, ritz.M, D, ritz.G, rotation_rate, red.theta_open, red.cinv_open,
                                   ritz.theta, ritz.capacitance, red, vfix, fred, 2 * np.pi * f, damping.loss_factor)
        V[:, k], Q[:, k], Rr[:, k] = v, q, r
    return Response(fr, Rr, V, Q, ritz.net_names, "modal+static")


def sweep(model: FEModel, frequencies_hz, conditions: dict, damping: StructuralDamping = StructuralDamping(), method: str = "modal",
          n_modes: int = 20, rotation_rate: float = 0.0, force=None) -> Response:
    fr = np.atleast_1d(np.asarray(frequencies_hz, float))
    if method == "direct":
        return direct_response(model, fr, conditions, damping, force=force, rotation_rate=rotation_rate)
    if method != "modal":
        raise GyrofemInputError(f"sweep method '{method}' is unknown (use 'modal' or 'direct')")
    ritz = ritz_model(model, n_modes=n_modes, around_hz=float(fr.mean()),
                      extra=None if force is None else np.atleast_2d(force.T).T)
    return modal_response(ritz, fr, conditions, damping, force=force, rotation_rate=rotation_rate)


# ---------------------------------------------------------------------------------------------
# k_eff
# ---------------------------------------------------------------------------------------------

def _refine_extremum(f, y, k):
    """Parabolic refinement of an extremum of y at index k (on a uniform or near-uniform grid)."""
    if 0 < k < len(f) - 1:
        x0, x1, x2 = f[k - 1:k + 2]
        y0, y1, y2 = y[k - 1:k + 2]
        den = (x0 - x1) * (x0 - x2) * (x1 - x2)
        a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / den
        b = (x2 ** 2 * (y0 - y1) + x1 ** 2 * (y2 - y0) + x0 ** 2 * (y1 - y2)) / den
        if a != 0:
            return float(-b / (2 * a))
    return float(f[k])


def _polish_extremum(evaluate, f, k, sign):
    """Extremum of sign·log|Y| bracketed by the grid neighbours of index k, by bounded Brent
    search on ``evaluate`` (frequency [Hz] -> admittance), to 1e-9 relative in frequency."""
    from scipy.optimize import minimize_scalar

    lo, hi = float(f[k - 1]), float(f[k + 1])
    res = minimize_scalar(lambda x: -sign * float(np.log(np.abs(np.asarray(evaluate(np.array([x])))[0]))),
                          bounds=(lo, hi), method="bounded", options={"xatol": 1e-9 * hi})
    return float(res.x)


def k_eff_from_admittance(frequencies_hz, admittance, evaluate=None) -> dict | None:
    """Eq. 2.19 from the frequencies of max |Y| (resonance) and, above it, min |Y| (anti-resonance).

    The extrema are located on the sweep grid and then refined: by Brent's method on
    ``evaluate(f) -> Y(f)`` when given (the fast modal model: exact to the model whatever the grid),
    else by a parabola through the three grid points. At Q = 2400 the extrema are a few Hz apart
    and sharp: on a grid of ~1/3 bandwidth the parabola alone is biased by several per cent in
    k_eff (grid-dependent), the polished extrema are not.
    Returns None when the sweep does not bracket a resonance and its anti-resonance.
    """
    f = np.asarray(frequencies_hz, float)
    y = np.log(np.abs(np.asarray(admittance)))
    kmax = int(np.argmax(y))
    if kmax in (0, len(f) - 1):
        return None
    above = np.arange(kmax + 1, len(f))
    if above.size < 2:
        return None
    kmin = int(above[np.argmin(y[above])])
    if kmin == len(f) - 1:
        return None
    if evaluate is not None:
        f_max, f_min = _polish_extremum(evaluate, f, kmax, +1), _polish_extremum(evaluate, f, kmin, -1)
    else:
        f_max, f_min = _refine_extremum(f, y, kmax), _refine_extremum(f, y, kmin)
    k2 = (f_min ** 2 - f_max ** 2) / f_min ** 2
    return {"f_max_admittance_hz": f_max, "f_min_admittance_hz": f_min, "k_eff": float(np.sqrt(max(k2, 0.0))),
            "refinement": "brent on the model" if evaluate is not None else "parabola on the grid"}


def k_eff_from_frequencies(f_short_hz: float, f_open_hz: float) -> float:
    """k² = (f_open² − f_short²)/f_open²: the same definition from two eigen-solves."""
    return float(np.sqrt((f_open_hz ** 2 - f_short_hz ** 2) / f_open_hz ** 2))


def conditions_for(model: FEModel, net: str, others: str = "open", voltage: complex = 1.0) -> dict:
    """Net ``net`` driven at ``voltage``, every other net in condition ``others``."""
    if net not in model.net_names:
        raise GyrofemInputError(f"net '{net}' is unknown (nets: {', '.join(model.net_names)})")
    return {n: (NetCondition("driven", voltage) if n == net else NetCondition(others)) for n in model.net_names}


# ---------------------------------------------------------------------------------------------
# the n = 2 pair of the coupled model (fem.solvers.modes on the model with its electrical conditions)
# ---------------------------------------------------------------------------------------------

def stiffness_with_conditions(model: FEModel, conditions: dict | None = None) -> sp.csr_matrix:
    """K + Θ_O C_OO⁻¹ Θ_Oᵀ (open nets condensed), sparse (Θ is non-zero near the ceramics only)."""
    cond = parse_conditions(model.net_names, conditions)
    red = electrical_reduction(model.theta, model.capacitance, model.net_names, cond)
    if not red.open_idx.size:
        return model.K
    U = sp.csr_matrix(np.where(np.abs(red.theta_open) > 0, red.theta_open, 0.0))
    return (model.K + U @ sp.csr_matrix(red.cinv_open) @ U.T).tocsr()


def mode_geometry(model: FEModel):
    """fem.solvers.modes.ModeGeometry of the shell mid-surface nodes of an assembled resonator model."""
    from gyrofem.fem.solvers.modes import ModeGeometry
    return ModeGeometry(points=model.info.shell_points, translation=model.info.shell_translation)


def coupled_modes(model: FEModel, conditions: dict | None = None, n_modes: int = 12, target_hz: float | None = None):
    """fem.solvers.modes.ModeSet (classified) of the coupled model with the given net conditions."""
    from gyrofem.fem.solvers.modes import classify_modes, solve_modes
    K = stiffness_with_conditions(model, conditions)
    ms = solve_modes(model.M, K, n_modes=n_modes, target_hz=target_hz)
    ms.classes = classify_modes(ms.shapes, mode_geometry(model))
    return ms, K


def coupled_pair(model: FEModel, conditions: dict | None = None, n_modes: int = 12, target_hz: float | None = None,
                 n: int = 2, rotation_rate: float | None = None):
    """(PairResult, ModeSet) of the (n, 1) pair: frequencies, split, angle, Bryan factor (fem.solvers.modes)."""
    from gyrofem.fem.solvers.modes import analyse_pair
    ms, K = coupled_modes(model, conditions, n_modes=n_modes, target_hz=target_hz)
    return analyse_pair(model.M, K, model.G, ms, classes=ms.classes, n=n, rotation_rate=rotation_rate), ms


def pair_transfer(model: FEModel, shapes: np.ndarray, drive: str, sense: str) -> float:
    """Σ_pair (Θ_senseᵀ φ)(Θ_driveᵀ φ): the pair's residue in the drive→sense charge transfer
    (invariant to the choice of basis inside a degenerate pair)."""
    i, j = model.net_names.index(drive), model.net_names.index(sense)
    return float(np.sum((model.theta[:, j] @ shapes) * (model.theta[:, i] @ shapes)))


def radial_displacement(model: FEModel, r: np.ndarray, theta_deg: float, z: float | None = None) -> np.ndarray:
    """Radial displacement u·e_r of the shell mid-surface node nearest (θ, z) (z default: the lip)
    for reduced response vectors r (ndof,) or (ndof, k); complex allowed."""
    pts = model.info.shell_points
    zt = pts[:, 2].max() if z is None else z
    th = np.deg2rad(theta_deg)
    target = np.array([np.linalg.norm(pts[0, :2]) * np.cos(th), np.linalg.norm(pts[0, :2]) * np.sin(th), zt])
    cand = np.flatnonzero(np.isclose(pts[:, 2], pts[np.argmin(np.abs(pts[:, 2] - zt)), 2]))
    node = cand[np.argmin(np.linalg.norm(pts[cand, :2] / np.linalg.norm(pts[cand, :2], axis=1)[:, None]
                                         - target[:2] / np.linalg.norm(target[:2]), axis=1))]
    er = np.array([pts[node, 0], pts[node, 1], 0.0]); er /= np.linalg.norm(er)
    rows = model.info.shell_translation[3 * node:3 * node + 3]
    return er @ (rows @ r)


def _net_angle_deg(model: FEModel, net: str) -> float | None:
    """Nominal angle 45°(k−1) of the first ceramic k wired to ``net`` (ceramic numbering convention)."""
    W = model.info.wiring
    cer = model.info.ceramics
    if W is None or cer is None:
        return None
    j = list(model.net_names).index(net)
    members = [cer[i] for i in np.flatnonzero(W[:, j])]
    return 45.0 * (members[0] - 1) if members else None


def pair_band(pair_frequencies_hz, mode_frequencies_hz, points: int = 400, half_width: float = 0.03) -> np.ndarray:
    """Sweep grid around the n = 2 pair: f₀ ± min(``half_width``·f₀, half the distance from f₀ to
    the nearest other computed mode), f₀ the pair's mean. On the base-disk device the n = 1 and
    n = 3 pairs lie 2 % and 1.5 % from the pair: a fixed ±3 % band let a single ceramic's |Y|
    maximum (and so its k_eff) come from the n = 3 mode."""
    fp = np.asarray(pair_frequencies_hz, float)
    f0 = float(fp.mean())
    fm = np.asarray(mode_frequencies_hz, float)
    others = fm[np.min(np.abs(fm[:, None] - fp[None, :]), axis=1) > 1e-6 * f0]
    half = half_width * f0
    if others.size:
        half = min(half, 0.5 * float(np.min(np.abs(others - f0))))
    return np.linspace(f0 - half, f0 + half, points)


def analyse_sweep(model: FEModel, net: str, others: str = "open", frequencies_hz=None, points: int = 400,
                  damping: StructuralDamping = StructuralDamping(), method: str = "modal", n_modes: int = 20, voltage: float = 1.0,
                  check_points: int = 0, modes=None) -> dict:
    """Drive ``net`` at ``voltage``, the other nets ``others``; JSON-ready dict with the admittance,
    the transfer functions to every other net (voltage ratio v_j/v for open nets, charge q_j per
    volt [C/V] for shorted / charge-amplifier nets), the radial lip displacement per volt above the
    drive ceramic, k_eff (eq. 2.19) when bracketed, the n = 2 pair (when the band is automatic)
    and, with ``check_points`` > 0, the modal sweep's relative error against direct solves.
    ``modes``: a ModeSet with its factorization (e.g. from :func:`coupled_pair`) reused for the
    Ritz basis, so the sweep costs one multi-right-hand-side solve plus the reduced solves."""
    import time
    timing = {}
    result = {"net": net, "others": others, "method": method, "voltage_V": voltage,
              "quality_factor": damping.quality_factor, "rayleigh": [damping.alpha, damping.beta]}
    cond = conditions_for(model, net, others, voltage)
    if frequencies_hz is None:
        t = time.perf_counter()
        pcond = {n: ("shorted" if n == net else others) for n in model.net_names}
        pair, modes = coupled_pair(model, pcond, n_modes=max(16, n_modes), target_hz=None)
        timing["n2_pair"] = time.perf_counter() - t
        result["n2_pair_hz"] = list(pair.frequencies_hz)
        frequencies_hz = pair_band(pair.frequencies_hz, modes.frequencies_hz, points)
    fr = np.asarray(frequencies_hz, float)
    t = time.perf_counter()
    if method == "modal":
        ritz = ritz_model(model, n_modes=n_modes, around_hz=float(fr.mean()), modes=modes)
        timing["ritz_basis"] = time.perf_counter() - t
        t = time.perf_counter()
        resp = modal_response(ritz, fr, cond, damping)
        phys = ritz.basis
    else:
        resp = direct_response(model, fr, cond, damping, keep_r=True)
        phys = None
    timing["sweep"] = time.perf_counter() - t
    Y = resp.admittance(net)
    j = resp.net(net)
    result["frequencies_hz"] = fr.tolist()
    result["admittance_S"] = {"re": Y.real.tolist(), "im": Y.imag.tolist(), "abs": np.abs(Y).tolist()}
    transfers = {}
    for name in model.net_names:
        if name == net:
            continue
        k = resp.net(name)
        if cond[name].kind == "open":
            h, unit = resp.v[k] / resp.v[j], "V/V"
        else:
            h, unit = resp.q[k] / resp.v[j], "C/V"
        transfers[name] = {"unit": unit, "re": h.real.tolist(), "im": h.imag.tolist(), "abs": np.abs(h).tolist()}
    result["transfer"] = transfers
    ang = _net_angle_deg(model, net)
    if ang is not None:
        rr = resp.r if phys is None else None
        if phys is not None:
            row = radial_displacement(model, phys, ang)       # (m,) map Ritz coords -> radial
            w = row @ resp.r
        else:
            w = radial_displacement(model, rr, ang)
        w = w / resp.v[j]
        result["radial_lip_m_per_V"] = {"theta_deg": ang, "abs": np.abs(w).tolist()}
        result["peak_radial_m_per_V"] = float(np.abs(w).max())
    kmax = int(np.argmax(np.abs(Y)))
    result["peak_admittance_S"] = float(np.abs(Y[kmax]))
    result["peak_frequency_hz"] = float(fr[kmax])
    evaluate = None
    if method == "modal":
        def evaluate(f):
            return modal_response(ritz, f, cond, damping).admittance(net)
    result["k_eff"] = k_eff_from_admittance(fr, Y, evaluate)
    if check_points and method == "modal":
        idx = np.unique(np.linspace(0, fr.size - 1, check_points).round().astype(int))
        idx = np.unique(np.append(idx, kmax))
        t = time.perf_counter()
        d = direct_response(model, fr[idx], cond, damping)
        timing["direct_check"] = time.perf_counter() - t
        Yd = d.admittance(net)
        result["modal_error"] = {"frequencies_hz": fr[idx].tolist(),
                                 "relative_admittance_error": (np.abs(Y[idx] - Yd) / np.abs(Yd)).tolist()}
    result["timing_s"] = timing
    result["dofs"] = int(model.ndof)
    return result


def uvw_ratio(model: FEModel, shape: np.ndarray, angle_deg: float, n: int = 2) -> dict:
    """Amplitude ratio of the axial (U), tangential (V) and radial (W) parts of an n-mode with
    w ∝ cos n(θ − θ₀), u ∝ cos n(θ − θ₀), v ∝ sin n(θ − θ₀) (least squares per ring of shell nodes):
    the maxima over the length of U(z), V(z), W(z) (signed, W > 0), as the dissertation's "ratio in the
    maximum displacements" (§2.4.1), and their values at the lip."""
    pts = model.info.shell_points
    U = (model.info.shell_translation @ shape).reshape(-1, 3)
    th = np.arctan2(pts[:, 1], pts[:, 0])
    er = np.column_stack([np.cos(th), np.sin(th), np.zeros_like(th)])
    et = np.column_stack([-np.sin(th), np.cos(th), np.zeros_like(th)])
    w, v, u = np.sum(U * er, 1), np.sum(U * et, 1), U[:, 2]
    c, s = np.cos(n * (th - np.deg2rad(angle_deg))), np.sin(n * (th - np.deg2rad(angle_deg)))
    zk = np.round(pts[:, 2] / max(np.ptp(pts[:, 2]), 1e-30) * 1e6).astype(np.int64)
    rings = np.unique(zk)
    W = np.array([np.sum(w[zk == r] * c[zk == r]) / np.sum(c[zk == r] ** 2) for r in rings])
    V = np.array([np.sum(v[zk == r] * s[zk == r]) / np.sum(s[zk == r] ** 2) for r in rings])
    Uz = np.array([np.sum(u[zk == r] * c[zk == r]) / np.sum(c[zk == r] ** 2) for r in rings])
    sign = np.sign(W[np.argmax(np.abs(W))])
    W, V, Uz = W * sign, V * sign, Uz * sign
    wm = np.abs(W).max()
    pick = lambda a: float(a[np.argmax(np.abs(a))] / wm)  # noqa: E731
    return {"max_displacement_ratio": [pick(Uz), pick(V), 1.0],
            "lip_ratio": [float(Uz[-1] / W[-1]), float(V[-1] / W[-1]), 1.0]}
