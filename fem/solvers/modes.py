"""Natural modes, wave-number classification, the n = 2 pair and the rotating (gyroscopic) pair.

Generic in the model: every function takes sparse (M, K, G) in the solver's DOFs and a
:class:`ModeGeometry` (nodal positions and the sparse map from solver DOFs to their
translations), so the same code serves the bare shell and the coupled piezo model.

Equations
---------
* Non-rotating: K φ = ω² M φ, solved by the Sturm-checked shift-invert Lanczos of
  :mod:`fem.solvers.eigen` (an LDLᵀ factorisation of K − σM that is kept for reuse).
* Rotating about +z at rate Ω (rotating frame, spin softening neglected as in Loveday's dissertation):
  M q̈ + Ω G q̇ + K q = 0, q = q̂ e^{λt}, λ = iω: (λ²M + λΩG + K) q̂ = 0. Two solvers:
  ``"projected"`` (default) — Rayleigh-Ritz on the computed modes enriched with the first- and
  second-order Coriolis corrections (K − σM)⁻¹ G φ of the pair, reusing the factorisation; the
  small QEP is linearised and solved densely; ``"shift-invert"`` — the full linearisation
  A z = λ B z (z = [q; λq], A = [[0, I], [−K, −ΩG]], B = diag(I, M)) with complex shift-invert
  Arnoldi at σ = iω₀, needing one complex factorisation of K + σΩG + σ²M.
* Bryan factor BF = (ω₊ − ω₋)/(2nΩ) (the dissertation's eq. 3.9 with our sign convention: ω₊ > ω₋ > 0 the two
  frequencies of the pair seen in the rotating frame). First-order cross-check: with the pair
  M-normalised, γ = φ₁ᵀ G φ₂ and BF₁ = |γ|/(2n); the 2×2 projected QEP
  (ω₁² − ω²)(ω₂² − ω²) − Ω²ω²γ² = 0 gives the first-order ω₊, ω₋, symmetric about ω₀.

Classification: the radial displacement w = u·e_r of each ring of nodes (nodes of equal z) is
Fourier-analysed in θ (trapezoidal weights); the power Σ_rings |c_n|² picks the wave number n
(modes with little radial motion — torsion, axial — use all three cylindrical components). The
axial index m = 1 + the number of sign changes along z of the n-th harmonic (phase-aligned).
Mode angle: θ₀ with w ∝ cos n(θ − θ₀), reported in [0, 180/n) degrees (antinode of the lower
mode of the pair).
"""
from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from gyrofem.fem.errors import GyrofemInputError
from gyrofem.fem.elements.shell import single_thread_blas


@dataclass(frozen=True)
class ModeGeometry:
    """Nodal positions ``points`` (P, 3) [m] and ``translation`` (3P × ndof, sparse): the map
    from solver DOFs to the translations of these points (rows x, y, z per point)."""

    points: np.ndarray
    translation: sp.csr_matrix

    def displacements(self, shapes: np.ndarray) -> np.ndarray:
        """(P, 3, k) translations of the points for mode shapes (ndof, k)."""
        U = self.translation @ np.asarray(shapes).reshape(shapes.shape[0], -1)
        return U.reshape(len(self.points), 3, -1)


@dataclass(frozen=True)
class ModeClass:
    n: int                  # circumferential wave number
    m: int                  # axial index (1 + sign changes along z)
    radial_fraction: float  # share of radial motion in the mode's displacement
    angle_deg: float        # θ₀ of w ∝ cos n(θ − θ₀), in [0, 180/n)


@dataclass
class ModeSet:
    """Modes sorted by frequency; ``factor``: the kept shift-invert operator (K − σM)⁻¹
    (:class:`fem.solvers.eigen.ShiftInvert`, ``.solve`` for blocks of vectors)."""

    frequencies_hz: np.ndarray
    shapes: np.ndarray                  # (ndof, k), M-orthonormal
    sigma: float                        # shift [rad²/s²]
    factor: object = None
    classes: list = field(default_factory=list)
    meta: dict = field(default_factory=dict)        # the eigen-solve's request, band, Sturm counts


# --------------------------------------------------------------------------------------------
# eigen-solves
# --------------------------------------------------------------------------------------------

def _single_threaded(fn):
    """Run ``fn`` with BLAS on one thread (its BLAS calls are tiny; see fem.elements.shell.single_thread_blas)."""
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with single_thread_blas():
            return fn(*args, **kwargs)
    return wrapper


def factorize(K, M, sigma: float, perm=None):
    """LDLᵀ of K − σM with its inertia (:class:`fem.solvers.factor.LDLFactor`); ``perm`` is
    ignored (PARDISO orders by METIS itself) and kept for existing callers."""
    from gyrofem.fem.solvers.factor import factorize as _factorize

    return _factorize((K - sigma * M).tocsr())


def solve_modes(M, K, n_modes: int = 12, *, target_hz: float | None = None, factor=None,
                sigma: float | None = None, update=None, seed: int = 0) -> ModeSet:
    """The ``n_modes`` lowest modes, or the ``n_modes`` nearest ``target_hz`` (Sturm-checked:
    :func:`fem.solvers.eigen.eigensolve`; a cluster at the end of the list is completed, so a
    degenerate pair is never cut and slightly more modes may come back — see ``meta``).

    ``sigma`` [rad²/s²] and ``factor`` (of K − σM, or a :class:`fem.solvers.eigen.ShiftInvert`)
    reuse a shift and its factorization; ``update`` a :class:`fem.solvers.eigen.LowRankUpdate`
    (K + U C⁻¹ Uᵀ). For the lowest modes (no shift, factor or target given) the shift is σ = 0
    when the LDLᵀ of K shows it positive definite (a supported device: the kept factor is then
    K⁻¹ itself, reused by the two-mode reduction and the static corrections), otherwise slightly
    negative (:func:`fem.solvers.eigen.default_shift`), so free structures (singular K) work.
    """
    from gyrofem.fem.solvers.eigen import (Lowest, Nearest, ShiftInvert, default_shift, eigensolve,
                                            lowest_modes_operator)
    n = M.shape[0]
    if n_modes < 1 or n_modes >= n - 1:
        raise GyrofemInputError(f"modes: n_modes must be in 1..{n - 2}, got {n_modes}")
    request = Lowest(n_modes) if target_hz is None else Nearest(n_modes, float(target_hz))
    if isinstance(factor, ShiftInvert):
        op = factor
    elif factor is None and sigma is None and target_hz is None:
        op = lowest_modes_operator(K, M, update)        # σ = 0 if K is positive definite
    else:
        if sigma is None:
            sigma = default_shift(K, M) if target_hz is None else (2 * np.pi * target_hz) ** 2
        op = ShiftInvert(K, M, sigma, update, factor=factor)
    with single_thread_blas():
        res = eigensolve(K, M, request, operator=op, update=update, seed=seed)
    return ModeSet(frequencies_hz=res.frequencies_hz, shapes=res.shapes, sigma=op.sigma, factor=op, meta=res.meta)


# --------------------------------------------------------------------------------------------
# classification
# --------------------------------------------------------------------------------------------

def _rings(points: np.ndarray):
    z = points[:, 2]
    span = max(np.ptp(z), 1e-30)
    key = np.round((z - z.min()) / span * 1e6).astype(np.int64)
    uniq, inv = np.unique(key, return_inverse=True)
    if len(uniq) > 400:          # unstructured along z: fall back to 60 bins
        inv = np.minimum((60 * (z - z.min()) / span).astype(int), 59)
        uniq = np.unique(inv)
        inv = np.searchsorted(uniq, inv)
    return inv, len(uniq)


def _complete_rings(theta, ring, n_rings) -> np.ndarray:
    """Rings that go all the way round: largest angular gap below three mean spacings 2π/p.

    A ring made only of the nodes of a local patch (e.g. a plate moved off the regular grid)
    spans a few degrees and has a gap of nearly 2π; it carries no circumferential harmonic
    information and is left out of the Fourier analysis (at least one ring is always kept)."""
    keep = np.zeros(n_rings, bool)
    for j in range(n_rings):
        th = np.sort(theta[ring == j])
        if len(th) < 3:
            continue
        gap = np.max(np.diff(np.concatenate([th, [th[0] + 2 * np.pi]])))
        keep[j] = gap < 3 * 2 * np.pi / len(th)
    if not keep.any():
        keep[np.argmax(np.bincount(ring, minlength=n_rings))] = True
    return keep


def _ring_fourier(theta, values, ring, n_rings, n_max):
    """c[ring, n, k] = (1/π) ∫ f e^{-inθ} dθ per ring (trapezoidal in θ)."""
    k = values.shape[1]
    c = np.zeros((n_rings, n_max + 1, k), complex)
    ns = np.arange(n_max + 1)
    for j in range(n_rings):
        idx = np.flatnonzero(ring == j)
        if len(idx) < 3:
            continue
        order = idx[np.argsort(theta[idx])]
        th = theta[order]
        gaps = np.diff(np.concatenate([th, [th[0] + 2 * np.pi]]))
        w = 0.5 * (gaps + np.roll(gaps, 1))
        E = np.exp(-1j * np.outer(ns, th)) * w[None, :] / np.pi      # (n, p)
        c[j] = E @ values[order]
    return c


@_single_threaded          # the per-ring (n × p)(p × k) Fourier products: 8x CPU with OpenBLAS threads
def classify_modes(shapes: np.ndarray, geometry: ModeGeometry, n_max: int | None = None) -> list[ModeClass]:
    """Wave numbers (n, m), radial fraction and orientation of each mode (columns of shapes).

    ``n_max`` defaults to the Nyquist limit of the coarsest ring (half its node count), so that
    no higher harmonic is mistaken for a low one.
    """
    pts = geometry.points
    U = geometry.displacements(shapes)                      # (P, 3, k)
    theta = np.arctan2(pts[:, 1], pts[:, 0])
    er = np.column_stack([np.cos(theta), np.sin(theta), np.zeros_like(theta)])
    et = np.column_stack([-np.sin(theta), np.cos(theta), np.zeros_like(theta)])
    w = np.einsum("pc,pck->pk", er, U)
    v = np.einsum("pc,pck->pk", et, U)
    u = U[:, 2, :]
    ring, n_rings = _rings(pts)
    keep = _complete_rings(theta, ring, n_rings)
    if not keep.all():          # partial rings (a misplaced plate's patch) would alias every n to 0, 1
        sel = keep[ring]
        theta, w, v, u, pts = theta[sel], w[sel], v[sel], u[sel], pts[sel]
        ring = np.searchsorted(np.flatnonzero(keep), ring[sel])
        n_rings = int(keep.sum())
    nyquist = max(1, np.bincount(ring).min() // 2)
    n_max = int(nyquist if n_max is None else min(n_max, nyquist))
    cw = _ring_fourier(theta, w, ring, n_rings, n_max)
    pw = np.sum(np.abs(cw) ** 2, axis=0)                    # (n, k)
    tot_w, tot = np.sum(w ** 2, 0), np.sum(w ** 2 + v ** 2 + u ** 2, 0)
    frac = tot_w / np.maximum(tot, 1e-300)
    cv = _ring_fourier(theta, v, ring, n_rings, n_max)
    cu = _ring_fourier(theta, u, ring, n_rings, n_max)
    p_all = pw + np.sum(np.abs(cv) ** 2, 0) + np.sum(np.abs(cu) ** 2, 0)
    # ring z positions for the axial profile
    zr = np.array([pts[ring == j, 2].mean() for j in range(n_rings)])
    zorder = np.argsort(zr)
    out = []
    for k in range(shapes.shape[1]):
        use_radial = frac[k] > 0.25
        power = pw[:, k] if use_radial else p_all[:, k]
        n = int(np.argmax(power))
        coeff = (cw if use_radial else (cw if frac[k] > 1e-3 else cv))[:, n, k][zorder]
        ref = np.sum(coeff ** 2)
        phase = np.angle(ref) / 2 if abs(ref) > 0 else 0.0
        prof = np.real(coeff * np.exp(-1j * phase))
        big = np.abs(prof) > 1e-2 * np.abs(prof).max() if np.abs(prof).max() > 0 else np.zeros_like(prof, bool)
        s = np.sign(prof[big])
        m = 1 + int(np.sum(s[1:] != s[:-1]))
        if n > 0:
            ang = np.degrees((-phase / n) % (np.pi / n))
        else:
            ang = 0.0
        out.append(ModeClass(n=n, m=m, radial_fraction=float(frac[k]), angle_deg=float(ang)))
    return out


# --------------------------------------------------------------------------------------------
# the pair and its rotation
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class PairResult:
    n: int
    m: int
    indices: tuple                      # positions of the pair in the ModeSet
    frequencies_hz: tuple               # (f1, f2), f1 <= f2
    frequency_split_hz: float
    mode_angle_deg: float               # radial antinode of the lower mode, [0, 180/n)
    gamma: float                        # |φ1ᵀ G φ2| (M-normalised) [-]
    bryan_factor_first_order: float     # |γ|/(2n)
    rotation_rate: float | None = None  # Ω used for the rotating solve [rad/s]
    omega_plus: float | None = None     # [rad/s]
    omega_minus: float | None = None
    bryan_factor: float | None = None   # (ω₊ − ω₋)/(2nΩ)
    method: str | None = None


def find_pair(classes: list[ModeClass], n: int = 2, m: int = 1) -> tuple[int, int]:
    """Indices of the two lowest modes classified (n, m)."""
    idx = [i for i, c in enumerate(classes) if c.n == n and c.m == m]
    if len(idx) < 2:
        found = sorted({(c.n, c.m) for c in classes})
        raise GyrofemInputError(f"modes: fewer than two (n={n}, m={m}) modes among the computed ones "
                                f"(found {found}); ask for more modes or a closer target")
    return idx[0], idx[1]


def _dense_qep(Mr, Kr, Gr, rate):
    """All eigenvalues λ of (λ²Mr + λ rate Gr + Kr) x = 0 (dense linearisation).

    Solved in the scaled variable μ = λ/ω_s, ω_s² = mean of diag(Kr)/diag(Mr), so that the
    linearised pencil is O(1): unscaled, K ~ ω² ~ 1e10 and the eigenvalue round-off (≈ 3e-5 of the
    Bryan factor at Ω = 1e-4 ω0) was visible in the travelling-wave frequencies."""
    k = Mr.shape[0]
    scale = float(np.sqrt(np.mean(np.abs(np.diag(Kr)) / np.abs(np.diag(Mr))))) or 1.0
    A = np.block([[np.zeros((k, k)), np.eye(k)], [-Kr / scale ** 2, -(rate / scale) * Gr]])
    B = np.block([[np.eye(k), np.zeros((k, k))], [np.zeros((k, k)), Mr]])
    return scale * sla.eig(A, B, right=False)


def _projected_pair(M, K, G, modes: ModeSet, pair, rate):
    phi = modes.shapes
    P = phi[:, list(pair)]
    basis = [phi]
    x = P
    for _ in range(2):      # first- and second-order Coriolis corrections
        rhs = G @ x
        rhs = rhs - (M @ P) @ (P.T @ rhs)
        x = modes.factor.solve(np.ascontiguousarray(rhs))      # both columns in one solve
        basis.append(x)
    Q = np.column_stack(basis)
    # M-orthonormalise (Cholesky-QR, twice for stability)
    for _ in range(2):
        C = Q.T @ (M @ Q)
        w, V = np.linalg.eigh(0.5 * (C + C.T))
        keep = w > 1e-14 * w.max()
        Q = Q @ (V[:, keep] / np.sqrt(w[keep]))
    Mr = Q.T @ (M @ Q)
    Kr = Q.T @ (K @ Q)
    Gr = Q.T @ (G @ Q)
    lam = _dense_qep(0.5 * (Mr + Mr.T), 0.5 * (Kr + Kr.T), 0.5 * (Gr - Gr.T), rate)
    return lam


def _shift_invert_pair(M, K, G, omega0, rate, k=4, perm=None):
    n = M.shape[0]
    sigma = 1j * omega0
    from gyrofem.fem.solvers.factor import SparseFactor

    P = (K + sigma * rate * G + sigma ** 2 * M).astype(complex)
    lu = SparseFactor(P)          # complex, non-symmetric: SuperLU with iterative refinement
    Gc = (rate * G).tocsr()

    def matvec(z):
        z1, z2 = z[:n], z[n:]
        b1, b2 = z1, M @ z2
        x = -lu.solve(np.asarray(b2 + Gc @ b1 + sigma * (M @ b1), complex))
        return np.concatenate([x, b1 + sigma * x])

    op = spla.LinearOperator((2 * n, 2 * n), matvec=matvec, dtype=complex)
    rng = np.random.default_rng(0)                         # reproducible start (fem.solvers.eigen)
    v0 = rng.standard_normal(2 * n) + 1j * rng.standard_normal(2 * n)
    mu = spla.eigs(op, k=k, which="LM", ncv=24, tol=1e-12, return_eigenvectors=False, v0=v0)
    return sigma + 1.0 / mu


def analyse_pair(M, K, G, modes: ModeSet, geometry: ModeGeometry | None = None, *, n: int = 2,
                 m: int = 1, rotation_rate: float | None = None, method: str = "projected",
                 classes=None, K_spin=None) -> PairResult:
    """The (n, m) pair of ``modes``: frequencies, split, angle, first-order and QEP Bryan factor.

    ``rotation_rate`` Ω [rad/s] for the QEP (default 1e-4 ω₀: small enough that the Ω² terms are
    negligible, large enough to resolve ω₊ − ω₋; for a split pair at least 2Δ/γ). The Bryan factor
    is √((ω₊ − ω₋)² − Δ²)/(2nΩ), Δ the non-rotating split (two-mode theory; = (ω₊ − ω₋)/(2nΩ) for
    a degenerate pair). ``method``: "projected" or "shift-invert".
    ``K_spin`` (per unit Ω², e.g. ``ShellSystem.K_spin`` reduced): solve
    M q̈ + ΩG q̇ + (K + Ω² K_spin) q = 0 instead (spin softening; off by default, as in the dissertation).
    """
    if classes is None:
        if geometry is None:
            raise GyrofemInputError("modes: analyse_pair needs a geometry or the mode classes")
        classes = modes.classes or classify_modes(modes.shapes, geometry)
    i1, i2 = find_pair(classes, n, m)
    f1, f2 = modes.frequencies_hz[i1], modes.frequencies_hz[i2]
    p1, p2 = modes.shapes[:, i1], modes.shapes[:, i2]
    gamma = float(abs(p1 @ (G @ p2)))
    bf1 = gamma / (2 * n)
    w1, w2 = 2 * np.pi * f1, 2 * np.pi * f2
    omega0 = 0.5 * (w1 + w2)
    # Default Ω: 1e-4 ω₀, raised for a split pair so that the Coriolis coupling Ωγ is not swamped
    # by the split Δ = ω₂ − ω₁ (then ω₊ − ω₋ = √(Δ² + (Ωγ)²) would carry mostly Δ).
    split = w2 - w1
    rate = float(rotation_rate) if rotation_rate is not None else (
        max(1e-4 * omega0, 2.0 * split / gamma) if gamma > 0 else 1e-4 * omega0)
    K_rot = K if K_spin is None else (K + rate ** 2 * K_spin)
    if method not in ("projected", "shift-invert"):
        raise GyrofemInputError(f"modes: unknown rotating method {method!r} (projected, shift-invert)")
    with single_thread_blas():
        if method == "projected":
            lam = _projected_pair(M, K_rot, G, modes, (i1, i2), rate)
        else:
            lam = _shift_invert_pair(M, K_rot, G, omega0, rate, perm=getattr(modes.factor, "perm", None))
    om = np.imag(lam)
    om = om[om > 0]
    near = om[np.argsort(np.abs(om - omega0))[:2]]
    w_minus, w_plus = float(near.min()), float(near.max())
    return PairResult(
        n=n, m=m, indices=(i1, i2), frequencies_hz=(float(f1), float(f2)),
        frequency_split_hz=float(f2 - f1), mode_angle_deg=classes[i1].angle_deg, gamma=gamma,
        bryan_factor_first_order=bf1, rotation_rate=rate, omega_plus=w_plus, omega_minus=w_minus,
        # two-mode first-order theory: (ω − ω₁)(ω − ω₂) = (Ωγ)²/4, so ω₊ − ω₋ = √(Δ² + (Ωγ)²) and
        # the Bryan factor γ/(2n) = √((ω₊ − ω₋)² − Δ²)/(2nΩ); for Δ = 0 this is (ω₊ − ω₋)/(2nΩ).
        bryan_factor=float(np.sqrt(max((w_plus - w_minus) ** 2 - split ** 2, 0.0))) / (2 * n * rate),
        method=method,
    )


def first_order_rotating_pair(omega1: float, omega2: float, gamma: float, rate: float):
    """ω₋, ω₊ [rad/s] of the 2×2 projected QEP (ω₁² − ω²)(ω₂² − ω²) = Ω²ω²γ²."""
    # ω⁴ − (ω₁² + ω₂² + Ω²γ²) ω² + ω₁²ω₂² = 0
    b = omega1 ** 2 + omega2 ** 2 + (rate * gamma) ** 2
    disc = np.sqrt(b * b - 4 * omega1 ** 2 * omega2 ** 2)
    return float(np.sqrt(0.5 * (b - disc))), float(np.sqrt(0.5 * (b + disc)))


def mode_table(modes: ModeSet) -> list[dict]:
    """JSON-ready rows: frequency_hz, n, m, radial_fraction."""
    return [{"frequency_hz": float(f), "n": c.n, "m": c.m, "radial_fraction": round(c.radial_fraction, 4)}
            for f, c in zip(modes.frequencies_hz, modes.classes)]
