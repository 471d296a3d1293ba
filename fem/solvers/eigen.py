"""The eigen-solver of K φ = λ M φ (K, M real symmetric, M positive definite), λ = ω² [rad²/s²].

Requests (:class:`Lowest`, :class:`Band`, :class:`Below`, :class:`Nearest`) are answered by
shift-invert Lanczos (ARPACK ``eigsh``, mode 3: OP = (K − σM)⁻¹ M, M inner product) on one
:class:`LDLFactor` of K − σM, optionally with a low-rank stiffness update K + U C⁻¹ Uᵀ (open
electrode nets, C their capacitance) applied by the Woodbury identity

    (A + U C⁻¹ Uᵀ)⁻¹ = A⁻¹ − A⁻¹ U (C + Uᵀ A⁻¹ U)⁻¹ Uᵀ A⁻¹,      A = K − σM.

**Never a missed mode.** Every answer is checked by the Sturm sequence property: the number of
eigenvalues below a shift e equals the number of negative pivots of an LDLᵀ of K − eM
(Sylvester's law of inertia). With the update, by the Haynsworth inertia additivity of the
bordered matrix [[A, U], [Uᵀ, −C]] (Schur complements on A and on −C):

    neg(A + U C⁻¹ Uᵀ) = neg(A) + pos(C + Uᵀ A⁻¹ U) − r      (C positive definite, r its size).

The count of eigenvalues in the band [e_lo, e_hi) is count(e_hi) − count(e_lo). When the
Lanczos run found fewer, the found vectors are deflated (OP → P OP, P the M-orthogonal
projector onto their complement) and Lanczos is restarted from a new seeded random vector for
the missing ones, until the counts agree (or :class:`EigenCountError` names the band and both
counts). Each merge ends with a Rayleigh–Ritz step on all vectors found so far.

**Reproducible, symmetry-breaking starts.** The start vector is drawn from
``numpy.random.default_rng(seed)`` (seed fixed, default 0): a uniform start on a symmetric
structure (e.g. all ones on a cyclic part) has no component on the modes of other symmetry
classes, which then enter the Krylov space only through round-off — on some machines and BLAS
thread counts and not on others. A random start has a component on every mode.

**Clusters stay whole.** A band edge never separates eigenvalues closer than ``cluster_rtol``
(relative): the edge is moved past the cluster (to the middle of the next gap) and the move is
recorded in the result's ``meta`` (``band_hz`` used vs ``band_hz_requested``).

Small problems (n ≤ ``DENSE_LIMIT``) are solved densely (LAPACK ``eigh``: every eigenvalue).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from gyrofem.fem.solvers.factor import LDLFactor, factorize

DENSE_LIMIT = 600


class EigenCountError(RuntimeError):
    """The Lanczos count and the Sturm count of a band could not be made to agree."""


# --------------------------------------------------------------------------- requests
@dataclass(frozen=True)
class Lowest:
    """The ``n`` lowest eigenpairs (more when the n-th belongs to a cluster)."""
    n: int


@dataclass(frozen=True)
class Band:
    """Every eigenpair with ``f_lo_hz`` ≤ f < ``f_hi_hz`` (f_lo ≤ 0: from −∞, rigid modes included)."""
    f_lo_hz: float
    f_hi_hz: float


def Below(cutoff_hz: float) -> Band:     # noqa: N802 - a request constructor
    """Every eigenpair below ``cutoff_hz`` (rigid-body modes included)."""
    return Band(0.0, float(cutoff_hz))


@dataclass(frozen=True)
class Nearest:
    """The ``n`` eigenpairs nearest ``target_hz`` (more when a cluster sits at the end)."""
    n: int
    target_hz: float


def _lam(f_hz: float) -> float:
    return (2 * math.pi * f_hz) ** 2


def _hz(lam) -> np.ndarray:
    return np.sqrt(np.clip(np.asarray(lam, float), 0.0, None)) / (2 * math.pi)


# --------------------------------------------------------------------------- operators
def default_shift(K, M) -> float:
    """A small negative shift below every eigenvalue of a (possibly free, singular) structure:
    −1e-6 × median(diag K / diag M) [rad²/s²]."""
    dk, dm = K.diagonal(), M.diagonal()
    ok = dm > 0
    return -1e-6 * float(np.median(np.abs(dk[ok]) / dm[ok]))


def shifted(K, M, sigma: float) -> sp.csr_matrix:
    """K − σM in CSR, stored where K or M is nonzero — for σ = 0 too (SciPy's K − 0·M keeps K's
    pattern only) — so that every shift of one pencil has one sparsity pattern and reuses one
    ordering and symbolic analysis (:meth:`LDLFactor.sibling`). Values exact: K − 0·M = K."""
    if sigma != 0.0:
        return sp.csr_matrix(K - sigma * M)
    Kc, Mc = sp.coo_matrix(K), sp.coo_matrix(M)
    rows = np.concatenate([Kc.row, Mc.row])
    cols = np.concatenate([Kc.col, Mc.col])
    vals = sp.coo_matrix((np.concatenate([Kc.data, np.zeros(Mc.nnz)]), (rows, cols)), shape=K.shape).tocsr()
    mags = sp.coo_matrix((np.concatenate([np.abs(Kc.data), np.abs(Mc.data)]), (rows, cols)), shape=K.shape).tocsr()
    keep = mags.data != 0.0
    del mags, rows, cols
    if keep.all():
        return vals
    row = np.repeat(np.arange(K.shape[0]), np.diff(vals.indptr))
    indptr = np.concatenate([[0], np.cumsum(np.bincount(row[keep], minlength=K.shape[0]))])
    return sp.csr_matrix((vals.data[keep], vals.indices[keep], indptr), shape=K.shape)


@dataclass(frozen=True)
class LowRankUpdate:
    """The stiffness update U C⁻¹ Uᵀ (U: n × r, C: r × r symmetric positive definite)."""
    U: np.ndarray
    C: np.ndarray

    @property
    def rank(self) -> int:
        return int(self.U.shape[1])

    def apply(self, x):
        return self.U @ np.linalg.solve(self.C, self.U.T @ x)


class ShiftInvert:
    """(K + U C⁻¹ Uᵀ − σM)⁻¹ from one :class:`LDLFactor` of K − σM (module docstring).

    ``solve(b)`` takes (n,) or (n, k); ``count_below`` = number of eigenvalues below σ;
    ``factor`` the LDLᵀ of K − σM (reusable for any other solve with that matrix)."""

    def __init__(self, K, M, sigma: float, update: LowRankUpdate | None = None, factor=None):
        self.sigma = float(sigma)
        self.shape = K.shape
        self.dtype = np.dtype(float)
        self.factor = factor if factor is not None else factorize(shifted(K, M, self.sigma))
        self.update = update if update is not None and update.rank else None
        if self.update is not None:
            U = np.asarray(self.update.U, float)
            self.AiU = self.factor.solve(U)
            S = self.update.C + U.T @ self.AiU
            self._S = 0.5 * (S + S.T)
            self._S_inv = np.linalg.inv(self._S)

    @property
    def perm(self):
        return getattr(self.factor, "perm", None)

    @property
    def count_below(self) -> int | None:
        inertia = getattr(self.factor, "inertia", None)
        if inertia is None:
            return None
        neg = inertia[0]
        if self.update is not None:
            neg += int(np.sum(np.linalg.eigvalsh(self._S) > 0)) - self.update.rank
        return int(neg)

    def solve(self, b):
        b = np.asarray(b, dtype=float) if not np.iscomplexobj(b) else np.asarray(b)
        x = self.factor.solve(b)
        if self.update is not None:
            x = x - self.AiU @ (self._S_inv @ (self.update.U.T @ x))
        return x


def sturm_count(K, M, lam: float, update: LowRankUpdate | None = None, like=None) -> int:
    """Number of eigenvalues of (K + U C⁻¹ Uᵀ) φ = λ M φ below ``lam`` (one LDLᵀ of K − lam M;
    ``like``: a factor of K − σM with a ``sibling`` method (:meth:`LDLFactor.sibling`: its
    ordering and symbolic analysis reused when the pattern is the same); with the update, the
    Haynsworth count of the module docstring on that factor)."""
    A = shifted(K, M, lam)
    like = getattr(like, "ldl", like)
    if callable(getattr(like, "sibling", None)):
        with like.sibling(A) as F:
            if F is not None:
                return ShiftInvert(K, M, lam, update, factor=F).count_below
    op = ShiftInvert(K, M, lam, update, factor=LDLFactor(A))
    return op.count_below


def lowest_modes_operator(K, M, update: LowRankUpdate | None = None) -> ShiftInvert:
    """The shift-invert operator for the lowest modes: σ = 0 when the LDLᵀ of K shows it
    positive definite (inertia (0, 0, n) and no perturbed pivot: a supported structure), so that
    the same factor is K⁻¹ for the static solves of a reduction or static correction; otherwise
    (a free structure: K singular; DOFs without mass: K indefinite) σ = :func:`default_shift`
    (one more factorization when K was tried first). ``operator.positive_definite`` says which."""
    M = sp.csr_matrix(M)
    massless = bool(np.any(np.asarray(M.diagonal()) == 0.0))
    if not massless:
        F = factorize(shifted(K, M, 0.0))
        pd = (isinstance(F, LDLFactor) and F.inertia == (0, 0, F.n) and F.perturbed_pivots == 0)
        if pd:
            op = ShiftInvert(K, M, 0.0, update, factor=F)
            op.positive_definite = True
            return op
        del F
    op = ShiftInvert(K, M, default_shift(K, M), update)
    op.positive_definite = False
    return op


# --------------------------------------------------------------------------- result
@dataclass(frozen=True)
class EigenResult:
    """Eigenpairs ascending: ``eigenvalues`` λ = ω² [rad²/s²], ``shapes`` (n, k) M-orthonormal;
    ``operator``: the :class:`ShiftInvert` at ``sigma`` (reusable); ``meta``: the request, the
    band used and requested [Hz], the Sturm counts at its edges, Lanczos rounds, seed, number of
    factorizations."""
    eigenvalues: np.ndarray
    shapes: np.ndarray
    sigma: float
    operator: object
    meta: dict = field(default_factory=dict)

    @property
    def frequencies_hz(self) -> np.ndarray:
        return _hz(self.eigenvalues)


# --------------------------------------------------------------------------- helpers
def _m_orthonormal_ritz(K_mv, M, Q):
    """Rayleigh–Ritz on span(Q): (λ, Φ) ascending, Φ M-orthonormal (rank-revealing)."""
    MQ = M @ Q
    C = Q.T @ MQ
    w, V = np.linalg.eigh(0.5 * (C + C.T))
    keep = w > 1e-12 * w.max()
    Q = Q @ (V[:, keep] / np.sqrt(w[keep]))
    Kr = Q.T @ K_mv(Q)
    lam, Y = np.linalg.eigh(0.5 * (Kr + Kr.T))
    Phi = Q @ Y
    norms = np.sqrt(np.einsum("ij,ij->j", Phi, M @ Phi))
    return lam, Phi / norms


def _lanczos(op: ShiftInvert, M, k, rng, tol, deflate=None):
    """k eigenpairs of the pencil nearest σ by ARPACK, start vector from ``rng``; ``deflate``:
    M-orthonormal vectors kept out of the Krylov space."""
    n = op.shape[0]
    if deflate is not None and deflate.shape[1]:
        MD = M @ deflate

        def solve(x):
            y = op.solve(x)
            return y - deflate @ (MD.T @ y)
        room = n - deflate.shape[1]
    else:
        solve, MD, room = op.solve, None, n
    k = int(min(k, room - 2))
    if k < 1:
        return np.zeros(0), np.zeros((n, 0))
    v0 = rng.standard_normal(n)
    if MD is not None:
        v0 = v0 - deflate @ (MD.T @ v0)
    OPinv = spla.LinearOperator((n, n), matvec=solve, dtype=float)
    A = spla.LinearOperator((n, n), matvec=lambda x: x, dtype=float)    # not used in mode 3
    vals, vecs = spla.eigsh(A, k=k, M=M, sigma=op.sigma, OPinv=OPinv, which="LM", tol=tol, v0=v0,
                            ncv=min(room - 1, max(2 * k + 1, k + 16)))
    return vals, vecs


def _cluster_tol(lam_ref, scale, rtol):
    return rtol * max(abs(lam_ref), 1e-9 * scale)


def _safe_upper_edge(e, lam, scale, rtol):
    """Smallest edge ≥ e with no computed eigenvalue within the cluster tolerance (moved past
    chains of close eigenvalues, to the middle of the next gap)."""
    lam = np.sort(lam)
    near = np.flatnonzero(np.abs(lam - e) <= np.array([_cluster_tol(x, scale, rtol) for x in lam]))
    if near.size == 0:
        return e
    j = int(near.max())
    while j + 1 < lam.size and lam[j + 1] - lam[j] <= _cluster_tol(lam[j + 1], scale, rtol):
        j += 1
    if j + 1 < lam.size:
        return 0.5 * (lam[j] + lam[j + 1])
    return lam[j] + 4 * _cluster_tol(lam[j], scale, rtol)


def _safe_lower_edge(e, lam, scale, rtol):
    return -_safe_upper_edge(-e, -np.asarray(lam), scale, rtol)


# --------------------------------------------------------------------------- the solver
def eigensolve(K, M, request, *, sigma: float | None = None, operator: ShiftInvert | None = None,
               update: LowRankUpdate | None = None, seed: int = 0, tol: float | None = None,
               cluster_rtol: float = 1e-6, sturm: bool = True, max_rounds: int = 6) -> EigenResult:
    """Answer ``request`` (:class:`Lowest`, :class:`Band` / :func:`Below`, :class:`Nearest`) for
    (K + U C⁻¹ Uᵀ) φ = λ M φ, Sturm-checked (module docstring).

    ``sigma``: the Lanczos shift [rad²/s²] (default: :func:`default_shift` for lowest / low bands,
    the band's middle, or the target); ``operator``: a :class:`ShiftInvert` to reuse (its σ is
    used); ``sturm=False`` skips the count check (benchmarks only); ``tol``: ARPACK's relative
    tolerance of the Ritz values of OP (default 1e-12; the eigenvalues, from a final
    Rayleigh–Ritz step with K and M, are accurate to about its square). BLAS runs on one thread
    inside (thousands of small dense products: OpenBLAS threads only add overhead to them)."""
    from gyrofem.fem.elements.shell import single_thread_blas
    if tol is None:
        tol = 1e-12
    with single_thread_blas():
        return _eigensolve(K, M, request, sigma, operator, update, seed, tol, cluster_rtol, sturm, max_rounds)


def _eigensolve(K, M, request, sigma, operator, update, seed, tol, cluster_rtol, sturm, max_rounds):
    K = sp.csr_matrix(K)
    M = sp.csr_matrix(M)
    n = K.shape[0]
    upd = update if update is not None and update.rank else None

    def K_mv(X):
        return K @ X + (upd.apply(X) if upd is not None else 0)

    dk, dm = K.diagonal(), M.diagonal()
    scale = float(np.median(np.abs(dk[dm > 0]) / dm[dm > 0])) if np.any(dm > 0) else 1.0
    meta = {"request": _describe(request), "seed": int(seed), "cluster_rtol": cluster_rtol}

    if n <= DENSE_LIMIT:
        return _dense(K_mv, K, M, request, scale, cluster_rtol, meta, n, sigma, operator, update)

    # ---- shift and the nominal band edges (λ), with their Sturm counts where known a priori
    factorizations = 0
    lo_e, hi_e = -np.inf, np.inf
    if isinstance(request, Lowest):
        if request.n < 1:
            raise ValueError("eigensolve: Lowest.n must be ≥ 1")
        s0 = default_shift(K, M)
    elif isinstance(request, Band):
        lo_e = -np.inf if request.f_lo_hz <= 0 else _lam(request.f_lo_hz)
        hi_e = _lam(request.f_hi_hz)
        s0 = default_shift(K, M) if lo_e == -np.inf else 0.5 * (lo_e + hi_e)
    elif isinstance(request, Nearest):
        s0 = _lam(request.target_hz)
    else:
        raise TypeError(f"eigensolve: unknown request {request!r}")
    if operator is not None:
        op = operator
    else:
        op = ShiftInvert(K, M, s0 if sigma is None else sigma, upd)
        factorizations += 1
        for _ in range(3):
            # σ on (or within round-off of) an eigenvalue, e.g. a target equal to a mode's
            # frequency: PARDISO perturbs the vanishing pivots and the solves lose accuracy; move σ
            if not getattr(op.factor, "perturbed_pivots", 0):
                break
            shifted = op.sigma + 1e-6 * max(abs(op.sigma), 1e-6 * scale)
            meta["shift_moved_off_an_eigenvalue"] = [op.sigma, shifted]
            op = ShiftInvert(K, M, shifted, upd)
            factorizations += 1
    counts: dict = {}

    massless = bool(np.any(np.asarray(M.diagonal()) == 0.0))

    def count(e):
        if e == -np.inf:
            if not massless:
                return 0            # K + |σ|M positive definite for σ → −∞: no eigenvalue below
            # DOFs without mass (piezo potentials kept as unknowns: a negative-definite block of the
            # saddle matrix) give K − σM negative pivots at every σ; count them at σ = −scale, where
            # the mechanical part is positive definite, so band counts are differences as usual.
            # A negative shift of the operator counts the same without a factorization: with the
            # potentials condensed, K_c = K_mm + L K_ii⁻¹ Lᵀ is positive semi-definite, so no
            # eigenvalue lies below σ < 0 (a negative one, an unstable structure, would be found
            # by Lanczos and not counted: EigenCountError, never a silent short list)
            if op.sigma < 0 and op.count_below is not None:
                counts.setdefault(e, op.count_below)
                return counts[e]
            e = -scale
        if e not in counts:
            nonlocal factorizations
            if e == op.sigma and op.count_below is not None:
                counts[e] = op.count_below
            else:
                counts[e] = sturm_count(K, M, e, upd, like=getattr(op, "factor", None))
                factorizations += 1
        return counts[e]

    rng = np.random.default_rng(seed)
    if isinstance(request, Band):
        expected0 = count(hi_e) - count(lo_e) if sturm else None
        if expected0 == 0:
            meta.update(band_hz=[float(request.f_lo_hz), float(request.f_hi_hz)],
                        band_hz_requested=[float(request.f_lo_hz), float(request.f_hi_hz)],
                        sturm_counts=[count(lo_e), count(hi_e)], found=0, rounds=0, factorizations=factorizations,
                        edges_moved=False)
            return EigenResult(np.zeros(0), np.zeros((n, 0)), op.sigma, op, meta)
        want = expected0 if expected0 is not None else 12
    else:
        want = request.n
    guard = max(4, int(math.ceil(0.2 * want)))
    lam, Phi = _lanczos(op, M, want + guard, rng, tol)
    lam, Phi = _m_orthonormal_ritz(K_mv, M, Phi)
    rounds = 1
    while True:
        lo_u, hi_u = _band_edges(request, lam, lo_e, hi_e, scale, cluster_rtol, op.sigma)
        inside = (lam >= lo_u) & (lam < hi_u)
        found = int(inside.sum())
        if not sturm:
            expected = found
            break
        expected = count(hi_u) - count(lo_u)
        if found == expected:
            break
        if found > expected or rounds >= max_rounds:
            raise EigenCountError(
                f"eigen-solve: band [{_hz(max(lo_u, 0)):.6g}, {_hz(hi_u):.6g}) Hz: Lanczos found {found} "
                f"eigenvalue(s), the Sturm count (inertia of K − σM at the band edges) is {expected} "
                f"after {rounds} round(s)")
        missing = expected - found
        new_lam, new_Phi = _lanczos(op, M, missing + guard, rng, tol, deflate=Phi)
        rounds += 1
        lam, Phi = _m_orthonormal_ritz(K_mv, M, np.column_stack([Phi, new_Phi]))
    lam, Phi = lam[inside], Phi[:, inside]
    req_band = _requested_band_hz(request)
    used = [float(_hz(max(lo_u, 0.0))) if lo_u > -np.inf else 0.0, float(_hz(hi_u))]
    meta.update(band_hz=used, band_hz_requested=req_band,
                edges_moved=bool(req_band is not None and (
                    (lo_e > -np.inf and lo_u != lo_e) or (hi_e < np.inf and hi_u != hi_e))),
                sturm_counts=[count(lo_u), count(hi_u)] if sturm else None, found=found, rounds=rounds,
                factorizations=factorizations, n_returned=int(lam.size))
    return EigenResult(lam, Phi, op.sigma, op, meta)


def _band_edges(request, lam, lo_e, hi_e, scale, rtol, sigma):
    """The band [lo, hi) in λ the request selects among the computed ``lam``, edges made safe."""
    lam = np.sort(lam)
    if isinstance(request, Band):
        lo = lo_e if lo_e == -np.inf else _safe_lower_edge(lo_e, lam, scale, rtol)
        return lo, _safe_upper_edge(hi_e, lam, scale, rtol)
    if isinstance(request, Lowest):
        k = min(request.n, lam.size)
        if k < lam.size:
            e = 0.5 * (lam[k - 1] + lam[k])
        else:
            e = lam[-1] + 4 * _cluster_tol(lam[-1], scale, rtol)
        return -np.inf, _safe_upper_edge(e, lam, scale, rtol)
    # Nearest: the n nearest σ, then both edges into the neighbouring gaps
    order = np.argsort(np.abs(lam - sigma), kind="stable")[: min(request.n, lam.size)]
    a, b = lam[order].min(), lam[order].max()
    ia, ib = int(np.searchsorted(lam, a)), int(np.searchsorted(lam, b, side="right")) - 1
    lo = 0.5 * (lam[ia - 1] + lam[ia]) if ia > 0 else a - 4 * _cluster_tol(a, scale, rtol)
    hi = 0.5 * (lam[ib] + lam[ib + 1]) if ib + 1 < lam.size else b + 4 * _cluster_tol(b, scale, rtol)
    return _safe_lower_edge(lo, lam, scale, rtol), _safe_upper_edge(hi, lam, scale, rtol)


def _requested_band_hz(request):
    if isinstance(request, Band):
        return [float(request.f_lo_hz), float(request.f_hi_hz)]
    return None


def _describe(request) -> dict:
    if isinstance(request, Lowest):
        return {"lowest": request.n}
    if isinstance(request, Band):
        return {"band_hz": [request.f_lo_hz, request.f_hi_hz]}
    if isinstance(request, Nearest):
        return {"nearest": request.n, "target_hz": request.target_hz}
    return {"request": repr(request)}


def _dense(K_mv, K, M, request, scale, rtol, meta, n, sigma, operator, update):
    """Every eigenpair by LAPACK (small problems); the same selection rules."""
    Kd = K_mv(np.eye(n))
    lam, Phi = sla.eigh(0.5 * (Kd + Kd.T), M.toarray())
    s = sigma if sigma is not None else (operator.sigma if operator is not None else
                                         (_lam(request.target_hz) if isinstance(request, Nearest) else default_shift(K, M)))
    lo_e = hi_e = None
    if isinstance(request, Band):
        lo_e = -np.inf if request.f_lo_hz <= 0 else _lam(request.f_lo_hz)
        hi_e = _lam(request.f_hi_hz)
    lo, hi = _band_edges(request, lam, lo_e, hi_e, scale, rtol, s)
    inside = (lam >= lo) & (lam < hi)
    req_band = _requested_band_hz(request)
    meta.update(band_hz=[float(_hz(max(lo, 0.0))) if lo > -np.inf else 0.0, float(_hz(hi))],
                band_hz_requested=req_band, edges_moved=bool(req_band is not None and (
                    (lo_e > -np.inf and lo != lo_e) or hi != hi_e)),
                sturm_counts="dense (every eigenvalue computed)", found=int(inside.sum()), rounds=0,
                factorizations=0, n_returned=int(inside.sum()))

    class _Lazy:
        """The shift-invert operator at σ, factored on first use."""
        def __init__(self):
            self.sigma, self.shape, self.dtype, self._op = float(s), K.shape, np.dtype(float), operator

        def solve(self, b):
            if self._op is None:
                self._op = ShiftInvert(K, M, self.sigma, update)
            return self._op.solve(b)

        @property
        def perm(self):
            return None
    return EigenResult(lam[inside], Phi[:, inside], float(s), _Lazy(), meta)
