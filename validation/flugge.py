"""Exact solution of Flügge's shell equations for a thin circular cylinder with elastic ends,
rotating slowly about its axis (Loveday's dissertation, chapter 3, Appendix B; Warburton's method extended).

Theory
------
Mid-surface displacements (axial u, tangential v, radial w positive outward) of the n-th
circumferential harmonic, written as a travelling wave (the dissertation's eq. 3.5)::

    u = U(ξ) cos(nθ + ωt),   v = V(ξ) sin(nθ + ωt),   w = W(ξ) cos(nθ + ωt),   ξ = x/a.

Strain energy: Flügge's, the dissertation's eq. 3.2 (checked term by term: its Euler-Lagrange equations are
Flügge's equations of motion as given by Leissa, NASA SP-288, ch. 2), with k = β = h²/12a² kept
to first order (Flügge's theory is itself first order in k; no k² terms exist in it). After the
θ-integration it is a quadratic form e(z) = zᵀHz in the jet z = (U, U', V, V', W, W', W'')
(' = d/dξ), see :func:`energy_matrix`.

Kinetic energy: the dissertation's eq. 3.1 with rotation Ω about the cylinder axis; Ω² terms dropped,
Coriolis terms kept. **Sign convention (the package's, stated in gyrofem.fem's docstring):** Ω > 0 rotates the cylinder
in the +θ direction (counter-clockwise seen from the lip); v is positive in +θ. Then the
inertia terms are ρh(v̈ + 2Ωẇ) and ρh(ẅ − 2Ωv̇). (The dissertation's eq. 3.1 writes v̇ − Ω(a+w), i.e.
the opposite sense of Ω; the Bryan factor below is defined physically, so it is unaffected.)
With the travelling wave the equations reduce to the real, self-adjoint ODE system

    Σ_p (−d/dξ)^p ∂(½e)/∂c^(p) − Δ² M_r Q = 0,   M_r = [[1,0,0],[0,1,2r],[0,2r,1]],

Δ = ω a √(ρ(1−ν²)/E) (the frequency factor), r = Ω/ω = Ω̄/Δ with Ω̄ = Ω a √(ρ(1−ν²)/E).
Substituting Q = Q̂ e^{αξ} gives the 3×3 system P(α) Q̂ = 0 (the dissertation's eq. 3.6, re-derived here:
:func:`characteristic_matrix`); det P is a quartic in α² (:func:`characteristic_polynomial`),
so there are eight roots ±α_j, real, imaginary or complex, whatever Δ is. Amplitude ratios
(the dissertation's Appendix B) are the null vectors of P(α_j), computed numerically.

Boundary conditions
-------------------
Natural boundary conditions follow from the same energy plus the edge springs of eq. 3.2,
energy per unit edge length ½(k_u u² + k_v v² + k_w w² + k_rot (∂w/∂x)²) at each end. At
ξ = ℓ = L/a:  G_q + κ_q q = 0, at ξ = 0:  −G_q + κ_q q = 0, for q ∈ (U, V, W, W'), where
G_U = N_x, G_V = effective membrane shear, G_W = effective (Kirchhoff) transverse shear,
G_W' = M_x (all in the non-dimensional scaling of :func:`energy_matrix`). These reproduce the
the dissertation's eq. 3.4 including the factor 3 of the effective shear. κ_q = ∞ (an exact constraint
q = 0) is a row of the boundary matrix by itself, not a large number. Named ends:

=========================  =========================================================
``clamped``                u = v = w = ∂w/∂x = 0
``free``                   N_x = effective shears = M_x = 0
``simply-supported``       shear diaphragm: v = w = 0, N_x = M_x = 0
``simply-supported-axial`` u = v = w = 0, M_x = 0
=========================  =========================================================

Spring non-dimensionalisation (the dissertation's §3.4): k_u* = k_u/(Eh/L), k_v* = k_v/(Eh/L),
k_w* = k_w/(Eh/L), k_rot* = k_rot/(Eh³/L). Dimensional springs are per unit edge length:
k_u, k_v, k_w in N/m² (force per unit length per unit displacement), k_rot in N (moment per
unit length per radian of ∂w/∂x).

Frequency search
----------------
The general solution is Σ_j c_j Q̂_j e^{α_j(ξ−ξ_j)} with ξ_j = ℓ when Re α_j > 0 and 0
otherwise (every exponential ≤ 1 in the shell: no overflow for long cylinders). The 8×8
boundary matrix B(Δ) acts on c. The real, normalisation-free function

    f(Δ) = det B · exp(iℓ Σ_{Re α_j>0} Im α_j) / det X,

X the 8×8 matrix of the state vectors (U, U', V, V', W, W', W'', W''') of the eight
solutions, equals det[B₀; B_ℓ exp(Aℓ)] (the transfer-matrix determinant of the real state
equation y' = Ay) times a positive factor, so it is real and changes sign at every simple
natural frequency, independent of how roots are ordered or null vectors normalised. Roots are
bracketed on a geometric grid in Δ (ratio 1.01, vectorised) and refined with Brent's method:

* the grid starts at half the lowest free-free frequency of the same n (a lower bound for any
  ends: springs add energy, constraints restrict the trial space; the free-free scan itself
  starts at 0.1 Δ_R, thin free-free cylinders having their lowest mode at 0.95-1.0 Δ_R);
* grid steps across which the axial phase ℓΣ|Im α|/2π changes by more than 1/2 are subdivided
  (each axial mode adds about one half-wave);
* long cylinders (ℓ >= 5) get extra points geometrically close to the infinite-cylinder (α = 0)
  frequencies, where their axial modes crowd together;
* a local minimum of |f| between equal signs (two roots in one step) is re-scanned 64x finer.

The reported ``residual`` (σ_min/σ_max of the column-normalised B at the root) checks each mode.
Tests compare m = 1..6 with the Navier closed form (crowded long cylinders included) and
m = 1..4 with an independent Ritz solution for random elastic ends.

Bryan factor
------------
Physically: relative to the cylinder the standing-wave pattern precesses at −BF·Ω (it lags).
Eq. 3.9: BF = (ω_p + ω_q)/(2nΩ), ω_p > 0 and ω_q < 0 the travelling-wave roots of the ansatz
cos(nθ + ωt) (ω_p the wave travelling against the rotation). Eq. 3.10 in our convention (v ∝
sin, w ∝ cos): BF = −(2/n) ∫VW dξ / ∫(U² + V² + W²) dξ (= 2/(n²+1) for an inextensional ring,
where V = −W/n).
"""
from __future__ import annotations

import dataclasses
import functools
import math
import numbers
from typing import Sequence, Union

import numpy as np

from gyrofem.fem.errors import GyrofemInputError

INF = math.inf

# --------------------------------------------------------------------------- end specifications


@dataclasses.dataclass(frozen=True)
class Springs:
    """Distributed edge springs of one end (the dissertation's Fig. 3.1b, eq. 3.2).

    k_u resists the axial displacement u, k_v the tangential v (positive in +θ), k_w the radial w
    (positive outward), k_rot the slope ∂w/∂x (rotation of the wall about the local tangential
    axis). Each spring is uncoupled: edge energy per unit length ½k q², so its sign convention
    does not matter (restoring force −k q on the shell, moment −k_rot ∂w/∂x). ``math.inf`` means
    an exact constraint q = 0, 0 means free.

    ``nondimensional=False``: k_u, k_v, k_w in N/m², k_rot in N (per unit edge length).
    ``nondimensional=True``: the dissertation's §3.4 values k* = k/(Eh/L) (k_rot* = k_rot/(Eh³/L)).
    """

    k_u: float = 0.0
    k_v: float = 0.0
    k_w: float = 0.0
    k_rot: float = 0.0
    nondimensional: bool = False

    def __post_init__(self):
        for name in ("k_u", "k_v", "k_w", "k_rot"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, numbers.Real) or math.isnan(value) or value < 0:
                raise GyrofemInputError(f"spring {name} must be a number >= 0 (inf = rigid), got {value!r}")
            object.__setattr__(self, name, float(value))

    def values(self) -> tuple[float, float, float, float]:
        return (float(self.k_u), float(self.k_v), float(self.k_w), float(self.k_rot))


NAMED_ENDS: dict[str, Springs] = {
    "clamped": Springs(INF, INF, INF, INF, nondimensional=True),
    "free": Springs(0.0, 0.0, 0.0, 0.0, nondimensional=True),
    "simply-supported": Springs(0.0, INF, INF, 0.0, nondimensional=True),
    "simply-supported-axial": Springs(INF, INF, INF, 0.0, nondimensional=True),
}

EndSpec = Union[str, Springs]


def end_springs(end: EndSpec) -> Springs:
    """The :class:`Springs` of a named end or a Springs itself."""
    if isinstance(end, Springs):
        return end
    if isinstance(end, str) and end in NAMED_ENDS:
        return NAMED_ENDS[end]
    raise GyrofemInputError(
        f"unknown end {end!r}: use one of {', '.join(NAMED_ENDS)} or a Springs")


def nondimensional_springs(springs: Springs, youngs_modulus: float, thickness: float,
                           length: float) -> Springs:
    """k* of the dissertation's §3.4: k_u,v,w* = k/(Eh/L), k_rot* = k_rot/(Eh³/L). Returns a nondimensional Springs."""
    if springs.nondimensional:
        return springs
    _positive(youngs_modulus=youngs_modulus, thickness=thickness, length=length)
    s = youngs_modulus * thickness / length
    r = youngs_modulus * thickness ** 3 / length
    return Springs(springs.k_u / s, springs.k_v / s, springs.k_w / s, springs.k_rot / r, True)


def dimensional_springs(springs: Springs, youngs_modulus: float, radius: float, thickness: float,
                        poisson: float = 0.3, *, length: float | None = None) -> Springs:
    """Dimensional edge springs per unit edge length (N/m² for k_u, k_v, k_w; N for k_rot).

    Inverse of the dissertation's §3.4: k_u = k_u*·Eh/L, k_v = k_v*·Eh/L, k_w = k_w*·Eh/L,
    k_rot = k_rot*·Eh³/L (L = the cylinder length, needed only for nondimensional input).
    k_u resists the axial, k_v the tangential (+θ), k_w the radial (outward) mid-surface
    displacement and k_rot the slope ∂w/∂x (rotation about the local tangential axis); the
    edge energy per unit length is ½k q² for each, so the restoring force is −k q whatever the
    sign convention of q. ``radius`` and ``poisson`` do not enter the §3.4 scaling (they are
    accepted for symmetry with :func:`solve`). Infinite (rigid) springs stay infinite.
    """
    if not springs.nondimensional:
        return springs
    if length is None:
        raise GyrofemInputError("dimensional_springs: length (the cylinder length L, m) is required "
                                "to convert nondimensional k* = k/(Eh/L)")
    _positive(youngs_modulus=youngs_modulus, radius=radius, thickness=thickness, length=length)
    s = youngs_modulus * thickness / length
    r = youngs_modulus * thickness ** 3 / length
    return Springs(springs.k_u * s, springs.k_v * s, springs.k_w * s, springs.k_rot * r, False)


def _positive(**values):
    for name, value in values.items():
        if value is None or not np.isfinite(value) or value <= 0:
            raise GyrofemInputError(f"{name} must be a positive number, got {value!r}")


def _kappa(springs: Springs, L_over_a: float, h_over_a: float, nu: float,
           youngs_modulus: float | None, radius: float | None) -> np.ndarray:
    """Spring coefficients κ in the non-dimensional energy (edge term ½κ q², q ∈ U, V, W, dW/dξ).

    Energy scale Eh/(2(1−ν²))·π: κ_{u,v,w} = k a(1−ν²)/(Eh) = k*(1−ν²)a/L,
    κ_rot = k_rot(1−ν²)/(Eha) = k_rot*(1−ν²)(h/a)²(a/L).
    """
    k = np.array(springs.values())
    if springs.nondimensional or np.all((k == 0) | np.isinf(k)):   # 0 and ∞ need no scale
        scale = (1 - nu ** 2) / L_over_a * np.array([1.0, 1.0, 1.0, h_over_a ** 2])
    else:
        if youngs_modulus is None or radius is None:
            raise GyrofemInputError("dimensional springs need youngs_modulus and radius "
                                    "(or give nondimensional k*)")
        _positive(youngs_modulus=youngs_modulus, radius=radius)
        h = h_over_a * radius
        scale = (1 - nu ** 2) / (youngs_modulus * h) * np.array([radius, radius, radius, 1.0 / radius])
    with np.errstate(invalid="ignore"):
        out = k * scale
    out[np.isinf(k)] = INF
    return out


# --------------------------------------------------------------------------- the operator

#: jet z = (U, U', V, V', W, W', W''): (component, derivative order)
JET = ((0, 0), (0, 1), (1, 0), (1, 1), (2, 0), (2, 1), (2, 2))
#: boundary quantities q: (component, order) of U, V, W, W'
BOUNDARY_QUANTITIES = ((0, 0), (1, 0), (2, 0), (2, 1))


def energy_matrix(n: int, nu: float, k: float) -> np.ndarray:
    """H (7×7, symmetric) with Flügge's strain energy density (the dissertation's eq. 3.2 after ∫dθ/π)
    e = zᵀ H z, z = (U, U', V, V', W, W', W''), energy = Eh/(2(1−ν²)) π ∫ e dξ.

    Membrane: U'² + (nV + W)² + 2νU'(nV + W) + (1−ν)/2 (V' − nU)².
    Bending (× k = h²/12a²): W''² + (n²−1)²W² − 2νn²W''W + 2(1−ν)n²W'² + (1−ν)/2 n²U²
    + (1−ν)n²UW' − 2U'W'' + (3/2)(1−ν)V'² − 2νnVW'' + 3(1−ν)nV'W'.
    """
    terms = [  # (i, j, coefficient of z_i z_j)
        (1, 1, 1.0), (2, 2, n * n), (4, 4, 1.0), (4, 2, 2 * n), (1, 2, 2 * nu * n), (1, 4, 2 * nu),
        (0, 0, 0.5 * (1 - nu) * n * n), (3, 3, 0.5 * (1 - nu)), (0, 3, -(1 - nu) * n),
        # bending, times k
        (6, 6, k), (4, 4, k * (n * n - 1) ** 2), (6, 4, -2 * k * nu * n * n),
        (5, 5, 2 * k * (1 - nu) * n * n), (0, 0, 0.5 * k * (1 - nu) * n * n),
        (0, 5, k * (1 - nu) * n * n), (1, 6, -2 * k), (3, 3, 1.5 * k * (1 - nu)),
        (2, 6, -2 * k * nu * n), (3, 5, 3 * k * (1 - nu) * n),
    ]
    H = np.zeros((7, 7))
    for i, j, c in terms:
        if i == j:
            H[i, i] += c
        else:
            H[i, j] += 0.5 * c
            H[j, i] += 0.5 * c
    return H


def _stiffness_polynomials(H: np.ndarray) -> np.ndarray:
    """Coefficients (3, 3, 5) in α of the stiffness part of P(α): Σ H_ij (−α)^{p_i} α^{p_j}."""
    P = np.zeros((3, 3, 5))
    for i, (ci, pi) in enumerate(JET):
        for j, (cj, pj) in enumerate(JET):
            P[ci, cj, pi + pj] += H[i, j] * (-1) ** pi
    return P


def _force_polynomials(H: np.ndarray) -> np.ndarray:
    """Coefficients (4, 3, 5) in α of the generalised edge forces G_q(α)·Q̂ conjugate to
    q = U, V, W, W' (boundary terms of the integration by parts, outward at ξ = ℓ)."""
    G = np.zeros((4, 3, 5))
    for q, (c, r) in enumerate(BOUNDARY_QUANTITIES):
        for i, (ci, pi) in enumerate(JET):
            if ci != c or pi <= r:
                continue
            s = pi - r - 1
            for j, (cj, pj) in enumerate(JET):
                G[q, cj, s + pj] += (-1) ** s * H[i, j]
    return G


@dataclasses.dataclass(frozen=True, eq=False)
class _Operator:
    """Δ-independent data of one (n, ν, k) problem."""

    n: int
    nu: float
    k: float
    H: np.ndarray
    P_stiff: np.ndarray   # (3, 3, 5)
    G: np.ndarray         # (4, 3, 5)
    poly_s: tuple         # s = α² polynomial pieces for det P


def _operator(n: int, nu: float, k: float) -> _Operator:
    H = energy_matrix(n, nu, k)
    P = _stiffness_polynomials(H)
    return _Operator(n, nu, k, H, P, _force_polynomials(H), _det_basis(P))


def _det_basis(P: np.ndarray) -> np.ndarray:
    """(8, 5) s-polynomial coefficients C with det P = Σ_j mono_j(d, c) C_j, d = Δ², c = 2Ω̄Δ,
    mono = (1, d, d², d³, c, c², cd, c²d).

    P has even entries A (U-U, V-V, W-W, V-W; Δ enters as A_ii − d, A_23 − c) and odd entries
    α·b (U-V, U-W) with P_VU(α) = P_UV(−α), so
    det = a11(a22a33 − a23²) + s(b12²a33 − 2b12b13a23 + b13²a22), s = α².
    """
    A1, A2, A3, A23 = (P[i, j, 0::2] for i, j in ((0, 0), (1, 1), (2, 2), (1, 2)))
    b12, b13 = P[0, 1, 1::2], P[0, 2, 1::2]

    def pad(p):
        out = np.zeros(9)
        out[:len(p)] = p
        return out

    def mul(*ps):
        out = np.array([1.0])
        for p in ps:
            out = np.convolve(out, p)
        return pad(out)

    def shift(p):   # multiply by s
        return np.concatenate([[0.0], p[:-1]])

    one = pad([1.0])
    terms = [
        mul(A1, A2, A3) - mul(A1, A23, A23)
        + shift(mul(b12, b12, A3) - 2 * mul(b12, b13, A23) + mul(b13, b13, A2)),       # 1
        -(mul(A1, A2) + mul(A1, A3) + mul(A2, A3)) + mul(A23, A23)
        - shift(mul(b12, b12) + mul(b13, b13)),                                        # d
        pad(A1 + A2 + A3),                                                             # d²
        -one,                                                                          # d³
        2 * mul(A1, A23) + 2 * shift(mul(b12, b13)),                                   # c
        -pad(A1),                                                                      # c²
        -2 * pad(A23),                                                                 # cd
        one,                                                                           # c²d
    ]
    C = np.zeros((8, 5))
    for j, t in enumerate(terms):
        assert not np.any(t[5:])  # degree 4 in s
        C[j] = t[:5]
    return C


def characteristic_matrix(alpha, delta: float, n: int, nu: float, h_over_a: float,
                          omega_bar: float = 0.0) -> np.ndarray:
    """P(α) of the dissertation's eq. 3.6 (re-derived): P(α)·(U₀, V₀, W₀) = 0 for Q = Q̂ e^{αx/a}.

    Rows: axial, tangential, radial equations (signs such that the stiffness part is the
    positive energy operator); mass part −Δ²M_r with the Coriolis entries −2Ω̄Δ in (V, W).
    """
    op = _operator(n, nu, h_over_a ** 2 / 12)
    alpha = np.asarray(alpha, dtype=complex)
    powers = alpha[..., None] ** np.arange(5)
    P = np.einsum("ijp,...p->...ij", op.P_stiff, powers)
    P = P - delta ** 2 * np.eye(3)
    P[..., 1, 2] -= 2 * omega_bar * delta
    P[..., 2, 1] -= 2 * omega_bar * delta
    return P


def _polymul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Batched polynomial product (coefficients ascending, last axis)."""
    out = np.zeros(a.shape[:-1] + (a.shape[-1] + b.shape[-1] - 1,), dtype=np.result_type(a, b))
    for i in range(a.shape[-1]):
        out[..., i:i + b.shape[-1]] += a[..., i:i + 1] * b
    return out


def _det_poly_s(op: _Operator, delta: np.ndarray, omega_bar: float) -> np.ndarray:
    """Coefficients (N, 5), ascending in s = α², of det P(α) for each Δ (see :func:`_det_basis`)."""
    d = delta ** 2
    c = 2 * omega_bar * delta
    mono = np.stack([np.ones_like(d), d, d * d, d * d * d, c, c * c, c * d, c * c * d], axis=1)
    return mono @ op.poly_s


def characteristic_polynomial(delta: float, n: int, nu: float, h_over_a: float,
                              omega_bar: float = 0.0) -> np.ndarray:
    """Coefficients c_0..c_4 (ascending) of det P(α) = Σ c_p α^{2p} (the quartic in α² of the dissertation's eq. 3.6)."""
    op = _operator(n, nu, h_over_a ** 2 / 12)
    return _det_poly_s(op, np.atleast_1d(np.asarray(delta, float)), omega_bar)[0]


def _roots_s(coef: np.ndarray) -> np.ndarray:
    """Roots (N, 4) of the quartics Σ c_p s^p (batched companion matrices)."""
    N = coef.shape[0]
    lead = coef[:, 4]
    C = np.zeros((N, 4, 4))
    C[:, 1:, :-1] = np.eye(3)
    C[:, :, -1] = -coef[:, :4] / lead[:, None]
    return np.linalg.eigvals(C)


# --------------------------------------------------------------------------- boundary matrix


@dataclasses.dataclass(frozen=True, eq=False)
class _Basis:
    alpha: np.ndarray    # (N, 8) complex roots
    Q: np.ndarray        # (N, 8, 3) null vectors (unit norm)
    ref: np.ndarray      # (N, 8) reference ξ of each exponential (0 or ℓ)
    B: np.ndarray        # (N, 8, 8) boundary matrix
    f: np.ndarray        # (N,) real normalised determinant
    f_imag: np.ndarray   # (N,) imaginary residue (check)


def _basis(op: _Operator, delta: np.ndarray, omega_bar: float, ell: float,
           kappa0: np.ndarray, kappaL: np.ndarray) -> _Basis:
    delta = np.atleast_1d(np.asarray(delta, float))
    s = _roots_s(_det_poly_s(op, delta, omega_bar))
    r = np.sqrt(s.astype(complex))
    alpha = np.concatenate([r, -r], axis=1)                      # (N, 8)
    # P(α_j) and its null vector
    powers = alpha[..., None] ** np.arange(5)                   # (N, 8, 5)
    P = np.einsum("ijp,nkp->nkij", op.P_stiff, powers)
    P = P - (delta ** 2)[:, None, None, None] * np.eye(3)
    cor = (2 * omega_bar * delta)[:, None]
    P[..., 1, 2] -= cor
    P[..., 2, 1] -= cor
    Q = _null_vectors(P)                                         # (N, 8, 3)
    # state vectors X (scaled by powers of ρ = max|α| to balance rows)
    rho = np.maximum(np.abs(alpha).max(axis=1), 1.0)[:, None]    # (N, 1)
    a_s = alpha / rho
    X = np.stack([Q[..., 0], a_s * Q[..., 0], Q[..., 1], a_s * Q[..., 1],
                  Q[..., 2], a_s * Q[..., 2], a_s ** 2 * Q[..., 2], a_s ** 3 * Q[..., 2]], axis=1)
    # boundary rows: values q and forces G_q for each root
    value = np.stack([Q[..., 0], Q[..., 1], Q[..., 2], alpha * Q[..., 2]], axis=1)   # (N, 4, 8)
    force = np.einsum("qcp,nkp,nkc->nqk", op.G, powers, Q)                           # (N, 4, 8)
    pos = alpha.real > 0
    ref = np.where(pos, ell, 0.0)
    e0 = np.exp(alpha * (0.0 - ref))
    eL = np.exp(alpha * (ell - ref))
    rows0 = _end_rows(value, -force, kappa0) * e0[:, None, :]
    rowsL = _end_rows(value, force, kappaL) * eL[:, None, :]
    B = np.concatenate([rows0, rowsL], axis=1)
    phase = np.exp(1j * ell * np.where(pos, alpha.imag, 0.0).sum(axis=1))
    with np.errstate(all="ignore"):
        g = np.linalg.det(B) * phase / np.linalg.det(X)
    return _Basis(alpha, Q, ref, B, g.real, g.imag)


def _null_vectors(P: np.ndarray) -> np.ndarray:
    """Unit null vectors of rank-2 3×3 matrices: the largest cross product of two rows
    (a column of the adjugate), which is exact for a singular matrix and cheap to batch."""
    a, b, c = P[..., 0, :], P[..., 1, :], P[..., 2, :]

    def cross(x, y):
        return np.stack([x[..., 1] * y[..., 2] - x[..., 2] * y[..., 1],
                         x[..., 2] * y[..., 0] - x[..., 0] * y[..., 2],
                         x[..., 0] * y[..., 1] - x[..., 1] * y[..., 0]], axis=-1)

    cands = np.stack([cross(a, b), cross(b, c), cross(c, a)], axis=-2)     # (..., 3, 3)
    norms = np.sqrt((np.abs(cands) ** 2).sum(axis=-1))
    best = norms.argmax(axis=-1)
    idx = np.indices(best.shape)
    return cands[(*idx, best)] / norms[(*idx, best)][..., None]


def _end_rows(value: np.ndarray, force: np.ndarray, kappa: np.ndarray) -> np.ndarray:
    """Rows (±G_q + κ q)/(1 + κ) (→ q exactly when κ = ∞)."""
    rows = np.empty_like(value)
    for q in range(4):
        kq = kappa[q]
        if math.isinf(kq):
            rows[:, q] = value[:, q]
        else:
            rows[:, q] = (force[:, q] + kq * value[:, q]) / (1.0 + kq)
    return rows


# --------------------------------------------------------------------------- the solver


@dataclasses.dataclass(frozen=True, eq=False)
class FluggeMode:
    """One natural mode (n, m) of the non-rotating cylinder, with its Bryan factor.

    ``frequency_factor`` Δ = ω a √(ρ(1−ν²)/E); ``bryan_factor`` from eq. 3.9 (travelling-wave
    frequencies at Ω/ω = ``rotation_ratio``); ``bryan_factor_shapes`` from eq. 3.10.
    ``shape(x_over_a)`` gives U, V, W (u = U cos nθ, v = V sin nθ, w = W cos nθ), scaled so the
    largest of max|U|, max|V|, max|W| is 1 and W (or that component) is positive there.
    """

    L_over_a: float
    h_over_a: float
    n: int
    m: int
    nu: float
    kappa0: tuple
    kappaL: tuple
    frequency_factor: float
    bryan_factor: float
    bryan_factor_shapes: float
    travelling_frequency_factors: tuple   # (Δ_p, Δ_q) of eq. 3.9 (Δ_q < 0)
    rotation_ratio: float
    roots: np.ndarray                      # the eight α at Δ
    residual: float                        # σ_min/σ_max of the column-normalised boundary matrix
    _coef: np.ndarray = dataclasses.field(repr=False, default=None)
    _Q: np.ndarray = dataclasses.field(repr=False, default=None)
    _ref: np.ndarray = dataclasses.field(repr=False, default=None)
    _scale: complex = dataclasses.field(repr=False, default=1.0)

    def shape(self, x_over_a) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Axial, tangential, radial amplitude functions U, V, W at ξ = x/a."""
        xi = np.asarray(x_over_a, float)
        if np.any(xi < -1e-12) or np.any(xi > self.L_over_a * (1 + 1e-12)):
            raise GyrofemInputError(f"x_over_a must lie in [0, {self.L_over_a}]")
        E = np.exp(self.roots[None, :] * (xi.reshape(-1, 1) - self._ref[None, :]))  # (M, 8)
        Q = np.einsum("mk,k,kc->cm", E, self._coef, self._Q) * self._scale
        Q = Q.real.reshape((3,) + xi.shape)
        return Q[0], Q[1], Q[2]

    def frequency_hz(self, radius: float, youngs_modulus: float, density: float) -> float:
        """f = Δ/(2π a √(ρ(1−ν²)/E))."""
        _positive(radius=radius, youngs_modulus=youngs_modulus, density=density)
        return self.frequency_factor / (2 * math.pi * radius * math.sqrt(density * (1 - self.nu ** 2) / youngs_modulus))


@dataclasses.dataclass(frozen=True, eq=False)
class _Problem:
    op: _Operator
    ell: float
    kappa0: np.ndarray
    kappaL: np.ndarray
    ring: float          # Δ_R of the infinite cylinder (0 for n = 1)

    def f(self, delta, omega_bar=0.0) -> np.ndarray:
        """f(Δ) of the module docstring; where the basis is exactly degenerate (a double root
        α, e.g. α = 0 at an infinite-cylinder frequency) f is evaluated at Δ(1 + 1e-9)."""
        return self.f_and_phase(delta, omega_bar)[0]

    def f_and_phase(self, delta, omega_bar=0.0) -> tuple[np.ndarray, np.ndarray]:
        """f(Δ) and the axial phase ℓ·Σ_j |Im α_j|/2 (over the 8 roots), in units of π.

        Each further axial mode adds about one half-wave, i.e. about 1 to the phase of some
        oscillatory root: a grid on which the phase changes by < 1/2 per step sees every root
        (used to adapt the scan to the root density, e.g. near the ring frequency of long shells).
        """
        delta = np.atleast_1d(np.asarray(delta, float))
        b = _basis(self.op, delta, omega_bar, self.ell, self.kappa0, self.kappaL)
        fv = b.f
        bad = ~np.isfinite(fv)
        if bad.any():
            fv[bad] = _basis(self.op, delta[bad] * (1 + 1e-9), omega_bar, self.ell,
                             self.kappa0, self.kappaL).f
        phase = self.ell * np.abs(b.alpha.imag).sum(axis=1) / (2 * math.pi)
        return fv, phase


def _problem(L_over_a, h_over_a, n, ends, nu, youngs_modulus=None, radius=None) -> _Problem:
    _validate(L_over_a, h_over_a, n, 1, nu)
    if len(ends) != 2:
        raise GyrofemInputError("ends must be a pair (end at x = 0, end at x = L)")
    s0, sL = end_springs(ends[0]), end_springs(ends[1])
    k0 = _kappa(s0, L_over_a, h_over_a, nu, youngs_modulus, radius)
    kL = _kappa(sL, L_over_a, h_over_a, nu, youngs_modulus, radius)
    k = h_over_a ** 2 / 12
    ring = math.sqrt(k * n ** 2 * (n ** 2 - 1) ** 2 / (n ** 2 + 1))
    return _Problem(_operator(int(n), float(nu), k), float(L_over_a), k0, kL, ring)


def _validate(L_over_a, h_over_a, n, m, nu):
    for name, value in (("L_over_a", L_over_a), ("h_over_a", h_over_a)):
        if not isinstance(value, (int, float, np.floating)) or not np.isfinite(value) or value <= 0:
            raise GyrofemInputError(f"{name} must be a positive number, got {value!r}")
    if h_over_a >= 0.5:
        raise GyrofemInputError(f"h_over_a = {h_over_a} is not a thin shell (need h/a < 0.5)")
    if int(n) != n or n < 1:
        raise GyrofemInputError(f"n (circumferential wave number) must be an integer >= 1, got {n!r}")
    if int(m) != m or m < 1:
        raise GyrofemInputError(f"m (axial mode index) must be an integer >= 1, got {m!r}")
    if not (-1.0 < nu < 0.5):
        raise GyrofemInputError(f"nu (Poisson's ratio) must lie in (-1, 0.5), got {nu!r}")


@functools.lru_cache(maxsize=256)
def _free_free_lowest(ell: float, n: int, nu: float, k: float) -> float:
    """Lowest free-free Δ (n >= 2): a rigorous lower bound for every end condition, since
    springs add energy and constraints restrict the trial space (Rayleigh)."""
    pb = _Problem(_operator(n, nu, k), ell, np.zeros(4), np.zeros(4), 0.0)
    ring = math.sqrt(k * n ** 2 * (n ** 2 - 1) ** 2 / (n ** 2 + 1))
    # Thin-shell free-free n >= 2 cylinders have their lowest mode close to the ring value
    # (0.95-1.0 Δ_R from very short to very long); a scan from 0.1 Δ_R leaves a 10x margin.
    return _scan(pb, 1, 0.0, 0.1 * ring)[0]


def _grid_start(pb: _Problem) -> float:
    if pb.op.n == 1:
        return 1e-6       # near-rigid n = 1 modes on soft springs can be very low
    # half the free-free value: margin against the free-free scan itself having missed its
    # lowest (ring-like and Rayleigh-like) pair, which nearly coincide in long cylinders
    return 0.5 * _free_free_lowest(pb.ell, pb.op.n, pb.op.nu, pb.op.k)


def find_roots(pb: _Problem, count: int, omega_bar: float = 0.0) -> list[float]:
    """The first ``count`` natural frequency factors Δ (ascending) of the problem."""
    return _scan(pb, count, omega_bar, _grid_start(pb))


def _scan(pb: _Problem, count: int, omega_bar: float, start: float, ratio: float = 1.01,
          delta_max: float = 50.0) -> list[float]:
    """Sign changes of f on a geometric grid from ``start`` (vectorised chunks), refined by Brent.

    Two roots closer than the grid step give no sign change but a local minimum of |f|
    between equal signs: such intervals are re-scanned on a 64× finer grid (twice if needed).
    """
    from scipy.optimize import brentq

    def fs(d):
        return pb.f(np.array([d]), omega_bar)[0]

    def brackets(grid, fv, depth):
        sign = np.sign(fv)
        found = [(grid[i], grid[i + 1]) for i in np.nonzero(sign[:-1] * sign[1:] < 0)[0]]
        if depth < 2:
            a = np.abs(fv)
            inner = np.nonzero((a[1:-1] < a[:-2]) & (a[1:-1] < a[2:])
                               & (sign[1:-1] == sign[:-2]) & (sign[1:-1] == sign[2:]))[0] + 1
            for i in inner:
                fine = np.linspace(grid[i - 1], grid[i + 1], 65)
                found += brackets(fine, pb.f(fine, omega_bar), depth + 1)
        return sorted(set(found))

    def refined(grid, fv, phase, level):
        """Insert points where the axial phase jumps by more than 1/2 between grid points."""
        jump = np.abs(np.diff(phase))
        need = np.nonzero(jump > 0.5)[0]
        if level >= 3 or need.size == 0:
            return grid, fv
        pieces_d, pieces_f, pieces_p = [grid], [fv], [phase]
        for i in need:
            k = int(min(400, math.ceil(jump[i] / 0.25)))
            sub = np.linspace(grid[i], grid[i + 1], k + 1)[1:-1]
            fsub, psub = pb.f_and_phase(sub, omega_bar)
            pieces_d.append(sub), pieces_f.append(fsub), pieces_p.append(psub)
        d, f_, p_ = (np.concatenate(x) for x in (pieces_d, pieces_f, pieces_p))
        order = np.argsort(d)
        return refined(d[order], f_[order], p_[order], level + 1)

    extra = _cutoff_grid(pb)
    roots: list[float] = []
    lo, chunk = start, 96
    prev = None
    while len(roots) < count:
        if lo > delta_max:
            raise GyrofemInputError(f"fewer than {count} modes found below Δ = {delta_max}")
        grid = lo * ratio ** np.arange(chunk)
        inside = extra[(extra > grid[0]) & (extra < grid[-1])]
        if inside.size:
            grid = np.union1d(grid, inside)
        fv, phase = pb.f_and_phase(grid, omega_bar)
        if prev is not None:   # overlap two points so minima/sign changes at chunk edges are seen
            grid = np.concatenate([prev[0], grid])
            fv = np.concatenate([prev[1], fv])
            phase = np.concatenate([prev[2], phase])
        prev = (grid[-2:], fv[-2:], phase[-2:])
        grid, fv = refined(grid, fv, phase, 0)
        for a, b in brackets(grid, fv, 0):
            if roots and a < roots[-1] * (1 + 1e-12):
                continue
            roots.append(brentq(fs, a, b, xtol=1e-15, rtol=1e-15, maxiter=200))
            if len(roots) == count:
                break
        lo = prev[0][-1] * ratio
    return roots


def _cutoff_grid(pb: _Problem) -> np.ndarray:
    """Extra scan points around the infinite-cylinder (α = 0) frequencies Δ_c of long shells.

    Just above (and below) each Δ_c the axial modes of a long cylinder crowd together
    (Δ − Δ_c ∝ (m'π/ℓ)^p, p = 2 or 4), far closer than the 1 % grid step: a geometric grid in
    |Δ − Δ_c| with ratio 1.05 from 1e-3 (π/ℓ)⁴ Δ_c to 0.05 Δ_c separates them.
    """
    if pb.ell < 5.0:
        return np.empty(0)
    P0 = pb.op.P_stiff[:, :, 0]
    cut = np.sqrt(np.clip(np.linalg.eigvalsh(0.5 * (P0 + P0.T)), 0.0, None))
    t_min = 1e-3 * (math.pi / pb.ell) ** 4
    t = t_min * 1.05 ** np.arange(int(math.log(0.05 / t_min) / math.log(1.05)) + 1)
    pts = [c * (1 + t) for c in cut if c > 0] + [c * (1 - t) for c in cut if c > 0]
    return np.sort(np.concatenate(pts)) if pts else np.empty(0)


def _refine_near(pb: _Problem, delta0: float, omega_bar: float) -> float:
    """Root of f(·, Ω̄) next to Δ0 (|dΔ/dΩ̄| <= 1, so within Δ0 ± 2|Ω̄|)."""
    from scipy.optimize import brentq

    width = 2.5 * abs(omega_bar) + 1e-12 * delta0
    a, b = delta0 - width, delta0 + width
    fa, fb = pb.f(np.array([a, b]), omega_bar)
    if fa * fb > 0:
        raise RuntimeError("rotating root not bracketed next to the non-rotating one")
    return brentq(lambda d: pb.f(np.array([d]), omega_bar)[0], a, b, xtol=1e-15, rtol=1e-15, maxiter=200)


def solve(L_over_a: float, h_over_a: float, n: int, m: int = 1,
          ends: Sequence[EndSpec] = ("clamped", "free"), nu: float = 0.3, *,
          youngs_modulus: float | None = None, radius: float | None = None,
          rotation_ratio: float = 1e-5) -> FluggeMode:
    """The m-th natural mode (ascending frequency, m = 1 lowest) with n circumferential waves.

    ``ends`` = (end at x = 0, end at x = L), each a name of :data:`NAMED_ENDS` or a
    :class:`Springs` (dimensional springs need ``youngs_modulus`` and ``radius``).
    ``rotation_ratio`` = Ω/ω used for the eq.-3.9 Bryan factor (Ω² terms are neglected by the
    theory, so keep it small; the result is O((Ω/ω)²)-accurate).
    """
    _validate(L_over_a, h_over_a, n, m, nu)
    pb = _problem(L_over_a, h_over_a, n, ends, nu, youngs_modulus, radius)
    delta = find_roots(pb, int(m))[-1]
    return _mode(pb, delta, int(m), rotation_ratio)


def travelling_wave_frequency_factors(L_over_a: float, h_over_a: float, n: int, m: int = 1,
                                      ends: Sequence[EndSpec] = ("clamped", "free"), nu: float = 0.3, *,
                                      rotation_factor: float, youngs_modulus: float | None = None,
                                      radius: float | None = None) -> tuple[float, float]:
    """Frequency factors (Δ_b, Δ_f) of the two travelling waves of mode (n, m) in the rotating
    frame (Coriolis terms only, Ω² terms neglected as in the dissertation's §3.3), for the non-dimensional rate
    Ω̄ = Ω a √(ρ(1−ν²)/E) (``rotation_factor``, Ω about +z, project convention).

    Δ_b: the wave travelling against the rotation (cos(nθ + ωt), ω > 0), Δ_f: with it
    (cos(nθ − ωt)); Δ_b − Δ_f ≈ 2 n BF Ω̄. Each is the root next to the non-rotating Δ
    (|dΔ/dΩ̄| <= 1), so keep |Ω̄| well below the spacing to neighbouring modes.
    """
    _validate(L_over_a, h_over_a, n, m, nu)
    pb = _problem(L_over_a, h_over_a, n, ends, nu, youngs_modulus, radius)
    delta = find_roots(pb, int(m))[-1]
    if rotation_factor == 0:
        return delta, delta
    return _refine_near(pb, delta, rotation_factor), _refine_near(pb, delta, -rotation_factor)


def _mode(pb: _Problem, delta: float, m: int, rotation_ratio: float) -> FluggeMode:
    n = pb.op.n
    basis = _basis(pb.op, np.array([delta]), 0.0, pb.ell, pb.kappa0, pb.kappaL)
    B = basis.B[0]
    norms = np.linalg.norm(B, axis=0)
    _, sv, vh = np.linalg.svd(B / norms)
    coef = vh[-1].conj() / norms
    alpha, Q, ref = basis.alpha[0], basis.Q[0], basis.ref[0]
    # make the shape real and scaled
    xi = _quadrature(pb.ell, np.abs(alpha).max())
    E = np.exp(alpha[None, :] * (xi[0][:, None] - ref[None, :]))
    F = np.einsum("mk,k,kc->cm", E, coef, Q)                       # (3, M) complex
    i = np.unravel_index(np.argmax(np.abs(F)), F.shape)
    scale = np.abs(F[i]) / F[i] / np.abs(F).max()
    F = (F * scale).real
    wq = xi[1]
    bf_shapes = -(2.0 / n) * np.sum(wq * F[1] * F[2]) / np.sum(wq * (F ** 2).sum(axis=0))
    # eq. 3.9 from the two travelling waves
    omega_bar = rotation_ratio * delta
    dp = _refine_near(pb, delta, omega_bar)
    dq = _refine_near(pb, delta, -omega_bar)
    bf = (dp - dq) / (2 * n * omega_bar)
    return FluggeMode(
        L_over_a=pb.ell, h_over_a=math.sqrt(12 * pb.op.k), n=n, m=m, nu=pb.op.nu,
        kappa0=tuple(pb.kappa0), kappaL=tuple(pb.kappaL), frequency_factor=float(delta),
        bryan_factor=float(bf), bryan_factor_shapes=float(bf_shapes),
        travelling_frequency_factors=(float(dp), float(-dq)), rotation_ratio=rotation_ratio,
        roots=alpha, residual=float(sv[-1] / sv[0]), _coef=coef, _Q=Q, _ref=ref, _scale=scale)


def _quadrature(ell: float, alpha_max: float, order: int = 16) -> tuple[np.ndarray, np.ndarray]:
    """Composite Gauss-Legendre points and weights on [0, ℓ], panels resolving e^{α ξ}."""
    panels = int(min(400, max(4, math.ceil(ell * max(alpha_max, 1.0) / 3.0))))
    x, w = np.polynomial.legendre.leggauss(order)
    edges = np.linspace(0.0, ell, panels + 1)
    half = 0.5 * np.diff(edges)
    mid = 0.5 * (edges[1:] + edges[:-1])
    pts = (mid[:, None] + half[:, None] * x[None, :]).ravel()
    wts = (half[:, None] * w[None, :]).ravel()
    return pts, wts


def ring_frequency_factor(n: int, h_over_a: float) -> float:
    """Δ_R² = β n²(n²−1)²/(n²+1), β = h²/12a² (infinite cylinder / ring, inextensional)."""
    beta = h_over_a ** 2 / 12
    return math.sqrt(beta * n ** 2 * (n ** 2 - 1) ** 2 / (n ** 2 + 1))


def ring_bryan_factor(n: int) -> float:
    """Bryan's 2/(n²+1)."""
    return 2.0 / (n ** 2 + 1)
