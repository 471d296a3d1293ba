"""Craig–Bampton superelement of a cyclically symmetric elastic part (the solid base disk + stem).

Why: the base of the reference device is 3-D (53 k of its 69 k DOFs) and its sparse factor fills
20× more than the whole wall; every analysis (modes, harmonic, reduction, each electrical
condition) refactorizes it. The base is linear, steel and never imperfect, so — as an ANSYS
"substructure generation pass" — it is condensed once onto the DOFs it shares with the wall and
reused everywhere. Nothing else of the model is approximated. Its interface is the base's own
top-face wall ring (meshes/base.py ``build_own_base``: the nominal device's lattice), not the
wall's nodes, so one generation pass — one cache entry — serves every imperfect wall tied to it
(fem/assembly/foot_tie.py).

Craig–Bampton (fixed-interface) reduction of a part with interface DOFs b and interior DOFs i
(clamped DOFs removed), exact in statics::

    u_i = Ψ u_b + Φ η,     Ψ = −K_ii⁻¹ K_ib,     K_ii Φ = M_ii Φ Λ,  Φᵀ M_ii Φ = I

    K̂ = [S 0; 0 Λ],  S = K_bb + K_bi Ψ        (the exact static condensation, Schur complement)
    M̂ = [M_bb + Ψᵀ M_ib + M_bi Ψ + Ψᵀ M_ii Ψ,  (M_bi + Ψᵀ M_ii) Φ;  sym.,  I]
    Ĝ = the same congruence of the skew gyroscopic matrix (rotation about the part's axis z).

Units: u [m], η [m·√kg] (mass-normalised), K [N/m], M, G [kg]. Φ keeps every fixed-interface
mode below ``cutoff_hz``; the truncation error of a system mode at ω is O(Σ_dropped (ω/ω_j)²)
times its modal participation (statics are exact). :func:`craig_bampton_dense` is the textbook
version on the whole part (tests, small parts).

Cyclic symmetry (what makes the generation pass cheap): the base mesh is N-fold symmetric about z
(N = V = elements-around/6, ``meshes/base.py``) and steel is isotropic, so K, M and G commute with
the rotation Q by α = 2π/N (node permutation × rotation of the displacement components). The
real isotypic subspaces H_k (k = 0 … ⌊N/2⌋: harmonic k and N − k together) are invariant, and an
orthonormal basis of each is built orbit by orbit: a node orbit a_0 … a_{N−1} (a_{j+1} = Q a_j)
with the rotated-frame component vectors b_{j,c} = R^j e_c gives

    k = 0:          Σ_j b_{j,c} / √N
    0 < k < N/2:    √(2/N) Σ_j cos(kjα) b_{j,c},   √(2/N) Σ_j sin(kjα) b_{j,c}
    k = N/2:        Σ_j (−1)^j b_{j,c} / √N

(nodes on the axis: their z component is in H_0, x and y in H_1). With V = [V_0 … V_⌊N/2⌋]
orthogonal, VᵀKV is block diagonal, so each block is reduced on its own (an n/N- or
2n/N-DOF 3-D problem instead of the n-DOF one) and the superelement is reassembled exactly:
S = Σ_k W_k S_k W_kᵀ with W_k the interface rows of V_k (and likewise M̂, Ĝ). Only the rows of
one node per orbit enter the blocks, so only the elements touching those nodes (about one
sector) are assembled. The symmetry is detected from the mesh (points and elements mapped onto
themselves) and checked on the element matrices (Q A_e Qᵀ = A_Qe on sampled elements) or on
given assembled matrices (‖QK − KQ‖ on random vectors); a part without it is reduced directly.
A cos/sin block 0 < k < N/2 is the real form [[A, B], [−B, A]] of the Hermitian A − iB (every
eigenvalue twice); its K_ii is factored as that Hermitian matrix of half the size
(:class:`_RealFormFactor`), the Sturm count is twice its inertia.
"""
from __future__ import annotations

import ast
import contextlib
import hashlib
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from gyrofem.fem.errors import GyrofemInputError
from gyrofem.fem.solvers.factor import LDLFactor

#: format of the cached generation-pass files (bump when the stored arrays or their meaning
#: change); a change of the code that computes them reaches the key by itself (:func:`_code_digest`)
CACHE_VERSION = 3


@dataclass(frozen=True)
class Superelement:
    """Reduced matrices of a part on [u_B (3 per interface node, Cartesian), η].

    ``interface_nodes``: the part's node indices whose 3 DOFs come first (in that order);
    ``K``, ``M``, ``G``: dense (3 n_B + n_η)² [N/m, kg, kg]; ``mode_frequencies_hz``: the kept
    fixed-interface modes (ascending within each harmonic block, ``mode_harmonics`` their k)."""

    interface_nodes: np.ndarray
    K: np.ndarray
    M: np.ndarray
    G: np.ndarray
    mode_frequencies_hz: np.ndarray
    mode_harmonics: np.ndarray
    cutoff_hz: float
    symmetry_order: int
    meta: dict = field(default_factory=dict)
    #: per harmonic block (cyclic generation only): interior basis columns, W_k, Ψ_k, Φ_k in single
    #: precision — enough to recover the part's displacement field for output (:func:`recover`)
    recovery: tuple | None = None

    @property
    def n_interface_dofs(self) -> int:
        return 3 * len(self.interface_nodes)

    @property
    def n_modes(self) -> int:
        return len(self.mode_frequencies_hz)

    @property
    def ndof(self) -> int:
        return self.K.shape[0]


# --------------------------------------------------------------------------- cyclic symmetry
def _rotation(alpha: float) -> np.ndarray:
    c, s = math.cos(alpha), math.sin(alpha)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_permutation(points: np.ndarray, elements: np.ndarray, order: int, tol: float) -> np.ndarray | None:
    """P with points[P[j]] = R(2π/order) points[j] for every node, or None if the mesh (points and
    the element node sets) is not invariant under that rotation about z."""
    from scipy.spatial import cKDTree
    if order < 2:
        return None
    rotated = points @ _rotation(2 * math.pi / order).T
    d, P = cKDTree(points).query(rotated, distance_upper_bound=tol)
    if not np.all(np.isfinite(d)) or np.unique(P).size != P.size:
        return None
    mapped = np.sort(P[elements], axis=1)
    own = np.sort(elements, axis=1)
    key = lambda a: np.ascontiguousarray(a).view([("", a.dtype)] * a.shape[1]).ravel()  # noqa: E731
    if not np.array_equal(np.sort(key(mapped)), np.sort(key(own))):
        return None
    return P.astype(np.int64)


def _axis_tol(points: np.ndarray) -> float:
    """Distance below which a node counts as on the axis / as coincident [m]."""
    return 1e-9 * max(1.0, float(np.ptp(points, axis=0).max())) + 1e-12


def symmetry_order(points: np.ndarray, elements: np.ndarray, candidates=None, tol: float | None = None):
    """Largest N (among ``candidates``, default 2 … 96) for which the mesh is N-fold symmetric about
    z; returns (N, P) or (1, None)."""
    points = np.asarray(points, float)
    elements = np.asarray(elements, np.int64)
    if tol is None:
        tol = _axis_tol(points)
    r = np.hypot(points[:, 0], points[:, 1])
    n_off = int(np.sum(r > tol))
    cands = sorted(candidates if candidates is not None else range(2, 97), reverse=True)
    for N in cands:
        if n_off % N:
            continue
        P = rotation_permutation(points, elements, N, tol)
        if P is not None:
            return N, P
    return 1, None


def _orbits(P: np.ndarray, N: int, on_axis: np.ndarray) -> np.ndarray:
    """(n_orbits, N) node orbits a_0, Q a_0, … of the off-axis nodes (a_0 = smallest index)."""
    n = P.size
    seen = on_axis.copy()
    rows = []
    for a in range(n):
        if seen[a]:
            continue
        orb = [a]
        for _ in range(N - 1):
            orb.append(int(P[orb[-1]]))
        if orb[-1] == a or P[orb[-1]] != a or len(set(orb)) != N:
            raise RuntimeError("rotation permutation has an orbit shorter than the symmetry order")
        seen[orb] = True
        rows.append(orb)
    return np.asarray(rows, dtype=np.int64).reshape(-1, N)


@dataclass(frozen=True)
class CyclicBasis:
    """Orthogonal V (n_dof × n_dof, sparse) whose column blocks span the invariant subspaces H_k.

    ``block[c]`` = harmonic k of column c; ``node[c]`` = a node of the orbit the column lives on
    (its orbit's a_0, or the axis node)."""

    V: sp.csc_matrix
    block: np.ndarray
    node: np.ndarray
    order: int
    orbits: np.ndarray              # (n_orbits, N) node orbits (a_{p,j} = orbits[p, j])
    axis: np.ndarray                # nodes on the axis


def cyclic_basis(n_nodes: int, P: np.ndarray, N: int, on_axis: np.ndarray) -> CyclicBasis:
    """:class:`CyclicBasis` of the 3-DOF-per-node field (module docstring)."""
    orbits = _orbits(P, N, on_axis)
    n_orb = len(orbits)
    alpha = 2 * math.pi / N
    Rj = np.stack([_rotation(j * alpha) for j in range(N)])          # (N, 3, 3)
    j = np.arange(N)
    funcs = []                                                        # (k, weights over j)
    funcs.append((0, np.full(N, 1 / math.sqrt(N))))
    for k in range(1, (N + 1) // 2):
        funcs.append((k, math.sqrt(2 / N) * np.cos(k * j * alpha)))
        funcs.append((k, math.sqrt(2 / N) * np.sin(k * j * alpha)))
    if N % 2 == 0:
        funcs.append((N // 2, (-1.0) ** j / math.sqrt(N)))
    rows, cols, vals, blocks, nodes = [], [], [], [], []
    col = 0
    # generic orbits: column (orbit, func, c) ; entries rows 3 a_j + d, values w_j (R^j)_{dc}
    for k, w in funcs:
        for c in range(3):
            val = w[None, :, None] * Rj[None, :, :, c]                # (1, N, 3)
            val = np.broadcast_to(val, (n_orb, N, 3))
            r = 3 * orbits[:, :, None] + np.arange(3)[None, None, :]  # (n_orb, N, 3)
            cc = col + np.arange(n_orb)
            rows.append(r.ravel()); cols.append(np.repeat(cc, N * 3)); vals.append(val.ravel())
            blocks.append(np.full(n_orb, k)); nodes.append(orbits[:, 0])
            col += n_orb
    axis = np.flatnonzero(on_axis)
    for comp, k in ((2, 0), (0, 1), (1, 1)):          # axis: z in H_0, x and y in H_1 (N ≥ 2)
        rows.append(3 * axis + comp); cols.append(col + np.arange(axis.size)); vals.append(np.ones(axis.size))
        blocks.append(np.full(axis.size, k)); nodes.append(axis)
        col += axis.size
    n = 3 * n_nodes
    if col != n:
        raise RuntimeError(f"cyclic basis has {col} columns for {n} DOFs")
    V = sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n))
    block = np.concatenate(blocks)
    order = np.argsort(block, kind="stable")
    return CyclicBasis(V=V[:, order].tocsc(), block=block[order], node=np.concatenate(nodes)[order], order=N,
                       orbits=orbits, axis=axis)


def _sector_coupling(p, d, e, a, q, m, n_orb, N) -> sp.csr_matrix:
    """X[(d,p), (c,q)·N + m] = Σ_e a (R^m)_{ec}: the rows of one node per orbit, columns rotated
    into their orbit's frame and split by orbit position m (so that H_k = X P_k, P_k the phases)."""
    alpha = 2 * math.pi / N
    Rm = np.stack([_rotation(j * alpha) for j in range(N)])
    r_i = d * n_orb + p
    rows = np.tile(r_i, 3)
    cols = np.concatenate([(c * n_orb + q) * N + m for c in range(3)])
    vals = np.concatenate([a * Rm[m, e, c] for c in range(3)])
    return sp.csr_matrix((vals, (rows, cols)), shape=(3 * n_orb, 3 * n_orb * N))


def harmonic_block(A: sp.spmatrix, basis: CyclicBasis, k: int) -> sp.csr_matrix:
    """V_kᵀ A V_k (:func:`harmonic_blocks` for one k)."""
    return harmonic_blocks(A, basis, (k,))[k]


def harmonic_blocks(A: sp.spmatrix, basis: CyclicBasis, ks=None, *, lazy: bool = False):
    """{k: V_kᵀ A V_k} for a matrix A commuting with the symmetry (K, M or the skew G), without the
    n × n products: with w_q = N^-½ Σ_l e^{iklα} b_{q,l} and the invariance b_{p,j}ᵀ A b_{q,l} =
    b_{p,0}ᵀ A b_{q,l−j},

        H_k[(d,p),(c,q)] = w_pᴴ A w_q = Σ_m e^{ikmα} (A_{a_p0, a_qm} R^m)_{dc}

    needs only the rows of one node per orbit (1/N of A; A may be assembled from the elements of
    :func:`sector_elements` alone). In the real cos/sin basis of
    :func:`cyclic_basis` the block is Re H (k = 0, N/2) or [[Re H, Im H], [−Im H, Re H]] (cos and
    sin parts: from w_{−k}ᵀ A w_k = 0, c_pᵀAc_q = s_pᵀAs_q and c_pᵀAs_q = −s_pᵀAc_q); rows and columns
    of nodes on the axis are added by direct products with their few basis columns. ``lazy``:
    return the function k ↦ V_kᵀ A V_k instead (the shared sector coupling computed once; one
    block in memory at a time)."""
    N = basis.order
    orbits = basis.orbits
    n_orb = len(orbits)
    n_nodes = A.shape[0] // 3
    orbit_of = -np.ones(n_nodes, np.int64); pos_of = -np.ones(n_nodes, np.int64)
    orbit_of[orbits] = np.arange(n_orb)[:, None]
    pos_of[orbits] = np.arange(N)[None, :]
    reps = orbits[:, 0]
    rows = (3 * reps[:, None] + np.arange(3)).ravel()            # row i = 3 p + d
    Ar = sp.csr_matrix(A)[rows].tocoo()
    p, d = np.divmod(Ar.row, 3)
    v, e = np.divmod(Ar.col, 3)
    gen = orbit_of[v] >= 0
    p, d, e, a = p[gen], d[gen], e[gen], Ar.data[gen]
    q, m = orbit_of[v[gen]], pos_of[v[gen]]
    alpha = 2 * math.pi / N
    ng = 3 * n_orb
    X = _sector_coupling(p, d, e, a, q, m, n_orb, N)
    j = np.arange(ng * N)
    cj, mj = np.divmod(j, N)
    AT = A.T.tocsr()
    ks = range(N // 2 + 1) if ks is None else ks
    if lazy:
        return lambda k: _one_block(A, AT, basis, int(k), X, j, cj, mj, alpha, ng)
    return {k: _one_block(A, AT, basis, int(k), X, j, cj, mj, alpha, ng) for k in ks}


def _one_block(A, AT, basis, k, X, j, cj, mj, alpha, ng):
    N = basis.order
    paired = 0 < k and 2 * k != N
    P_re = sp.csr_matrix((np.cos(k * mj * alpha), (j, cj)), shape=(ng * N, ng))
    Z_re = X @ P_re
    if paired:
        P_im = sp.csr_matrix((np.sin(k * mj * alpha), (j, cj)), shape=(ng * N, ng))
        Z_im = X @ P_im
        H_gen = sp.bmat([[Z_re, Z_im], [-Z_im, Z_re]], format="csr")
    else:
        H_gen = Z_re.tocsr()
    n_gen = H_gen.shape[0]
    cols_k = np.flatnonzero(basis.block == k)
    m_k = cols_k.size
    n_ax = m_k - n_gen
    H = sp.block_diag([H_gen, sp.csr_matrix((n_ax, n_ax))], format="csr") if n_ax else H_gen
    if n_ax:
        Vk = basis.V[:, cols_k]
        Vax = basis.V[:, cols_k[n_gen:]]
        col_part = (Vk.T @ (A @ Vax)).tocoo()                        # (m_k, n_ax)
        row_part = ((AT @ Vax).T @ Vk).tocoo()                       # (n_ax, m_k)
        keep = col_part.row < n_gen                                  # axis-axis from row_part only
        H = H + sp.csr_matrix((col_part.data[keep], (col_part.row[keep], col_part.col[keep] + n_gen)), shape=(m_k, m_k)) \
              + sp.csr_matrix((row_part.data, (row_part.row + n_gen, row_part.col)), shape=(m_k, m_k))
    return H.tocsr()


def _symmetry_operator(P: np.ndarray, N: int):
    """x ↦ Q x, the rotation by 2π/N of a 3-DOF-per-node field: (Q x)[P[a]] = R x[a]."""
    R = _rotation(2 * math.pi / N)
    n_nodes = P.size

    def Q(x):
        y = np.empty_like(x)
        y.reshape(n_nodes, 3)[P] = x.reshape(n_nodes, 3) @ R.T
        return y

    return Q


def commutes(A: sp.spmatrix, P: np.ndarray, N: int, rng=None) -> float:
    """max over 3 random vectors of ‖Q A x − A Q x‖ / ‖A x‖ for the symmetry operator Q."""
    rng = np.random.default_rng(0) if rng is None else rng
    Q = _symmetry_operator(P, N)
    worst = 0.0
    for _ in range(3):
        x = rng.standard_normal(3 * P.size)
        ax = A @ x
        worst = max(worst, float(np.linalg.norm(Q(ax) - A @ Q(x)) / np.linalg.norm(ax)))
    return worst


def sector_elements(elements: np.ndarray, basis: CyclicBasis) -> np.ndarray:
    """Indices of the elements that touch the first node a_p0 of an orbit or a node on the axis:
    the only elements :func:`harmonic_blocks` needs (the rows of one node per orbit, and the rows
    and columns of the axis nodes). An entry A[r, c] of an assembled matrix is the sum over the
    elements holding both r and c, so the matrices of these elements alone equal the whole
    part's in those rows and columns (bit for bit: the same contributions, summed in the same
    element order). On the default 8-fold base: 17 % of the elements (one sector and its
    neighbours' first layer)."""
    elements = np.asarray(elements, np.int64)
    n_nodes = int(max(elements.max() + 1, basis.orbits.max(initial=-1) + 1, basis.axis.max(initial=-1) + 1))
    needed = np.zeros(n_nodes, bool)
    needed[basis.orbits[:, 0]] = True
    needed[basis.axis] = True
    return np.flatnonzero(needed[elements].any(axis=1))


def element_equivariance(points, elements, material, P: np.ndarray, N: int, n_sample: int = 16) -> float:
    """Frame check of the element matrices under the symmetry: max over ``n_sample`` elements e
    (evenly spread through the list) and 3 random vectors of ‖A_e' Q x − Q A_e x‖ / ‖A_e x‖, A = K, M
    and G assembled from e alone and from e' = the mesh's element on the rotated node set P[e]
    (A_e' = Q A_e Qᵀ exactly when the material is isotropic about z and the element kernel frame
    indifferent). With the mesh's invariance (:func:`rotation_permutation`: the element node sets
    map onto each other) this is what makes the assembled K, M, G commute with Q, checked without
    assembling the whole part (:func:`commutes` checks the assembled matrices themselves). inf if
    an image element is missing."""
    from gyrofem.fem.elements.solid import assemble_solid
    points = np.asarray(points, float)
    elements = np.asarray(elements, np.int64)
    E = len(elements)
    idx = np.unique(np.linspace(0, E - 1, min(n_sample, E)).round().astype(np.int64))
    where = {np.sort(row).tobytes(): j for j, row in enumerate(elements)}
    img = [where.get(np.sort(P[elements[e]]).tobytes()) for e in idx]
    if any(j is None for j in img):
        return math.inf
    A = assemble_solid(points, elements[idx], material, None)
    B = assemble_solid(points, elements[np.asarray(img, np.int64)], material, None)
    Q = _symmetry_operator(P, N)
    rng = np.random.default_rng(0)
    worst = 0.0
    for a, b in ((A.K, B.K), (A.M, B.M), (A.G, B.G)):
        for _ in range(3):
            x = rng.standard_normal(3 * P.size)
            ax = a @ x
            worst = max(worst, float(np.linalg.norm(b @ Q(x) - Q(ax)) / np.linalg.norm(ax)))
    return worst


# --------------------------------------------------------------------------- Craig–Bampton
def _user_s() -> float:
    """User CPU seconds of the process (NaN where the resource module is missing)."""
    try:
        import resource
    except ImportError:                                    # pragma: no cover - not POSIX
        return math.nan
    return resource.getrusage(resource.RUSAGE_SELF).ru_utime


class _Clock:
    """Per-stage wall, CPU (user + system) and user seconds of the process summed into
    ``timings`` (``{stage: [wall_s, cpu_s, user_s]}``; None: not recorded). ``with clock(name):``
    or start/stop. User and system apart because on a loaded virtual machine first-touch page
    faults of fresh memory cost seconds of system time per GB (bench/superelement.py)."""

    def __init__(self, timings):
        self.timings, self._open = timings, None

    def start(self, name):
        self.stop()
        self._open = (name, time.perf_counter(), time.process_time(), _user_s())

    def stop(self):
        if self._open is not None and self.timings is not None:
            name, t, c, u = self._open
            acc = self.timings.setdefault(name, [0.0, 0.0, 0.0])
            acc[0] += time.perf_counter() - t
            acc[1] += time.process_time() - c
            acc[2] += _user_s() - u
        self._open = None

    @contextlib.contextmanager
    def __call__(self, name):
        self.start(name)
        try:
            yield
        finally:
            self.stop()


def _fixed_interface_modes(K_ii, M_ii, factor, cutoff_hz: float):
    """All eigenpairs of K_ii φ = λ M_ii φ with f < cutoff (mass-normalised): the Sturm-checked
    band solve of :mod:`fem.solvers.eigen` (seeded random start, count from the inertia of
    K_ii − λ_cut M_ii), shift-invert at σ = 0 reusing ``factor`` (the LDLᵀ of K_ii). A block
    Lanczos (8 or 4 vectors a step, full reorthogonalisation) was measured on the k = 1 block
    (49,744 DOFs) and not kept: it needed 144 / 88 vectors where ARPACK needs 38, and a solve
    with 8 right-hand sides costs ≈ 2.3 single ones, so it was slower (3.8 vs 2.0 s CPU)."""
    from gyrofem.fem.solvers.eigen import Below, ShiftInvert, eigensolve
    op = ShiftInvert(K_ii, M_ii, 0.0, factor=factor)
    res = eigensolve(K_ii, M_ii, Below(cutoff_hz), operator=op)
    return res.eigenvalues, res.shapes


def _partition(A, i, b):
    """(A_ii CSR, A_ib CSC, A_bb dense, A_bi CSR) of a sparse A for disjoint index sets i and b
    (rows and columns outside both dropped; each set's order kept) in one pass over A's entries:
    the same matrices as the fancy-indexed A[i][:, i], A[i][:, b], A[b][:, b], A[b][:, i] (for
    sorted sets also the same sorted column order), without their row and column selections of
    the whole matrix."""
    A = sp.csr_matrix(A)
    if not A.has_canonical_format:
        A = A.copy()
        A.sum_duplicates()
    n = A.shape[0]
    part = np.full(n, -1, np.int8)
    where = np.zeros(n, np.int64)
    part[i], where[i] = 0, np.arange(len(i))
    part[b], where[b] = 1, np.arange(len(b))
    rows = np.repeat(np.arange(n), np.diff(A.indptr))
    pr, pc = part[rows], part[A.indices]
    sizes = (len(i), len(b))

    def take(r, c):
        m = (pr == r) & (pc == c)
        return sp.csr_matrix((A.data[m], (where[rows[m]], where[A.indices[m]])), shape=(sizes[r], sizes[c]))

    return take(0, 0), take(0, 1).tocsc(), take(1, 1).toarray(), take(1, 0)


def _complex_half(R, h: int) -> sp.csr_matrix:
    """A − iB of a real form R = [[A, B], [−B, A]] (2h × 2h, sparse), on the pattern of R's first
    h rows (entries (r, c) and (r, c + h) merged, explicit zeros kept: two real forms with one
    pattern give one pattern, as :meth:`fem.solvers.factor.LDLFactor.sibling` needs)."""
    R = sp.csr_matrix(R)
    top = R[:h].tocoo()
    upper = top.col >= h
    vals = np.where(upper, -1j * top.data, top.data)
    C = sp.csr_matrix((vals, (top.row, np.where(upper, top.col - h, top.col))), shape=(h, h))
    C.sum_duplicates()
    return C


def _is_real_form(R, h: int, hc: int | None = None, tol: float = 1e-13) -> bool:
    """‖R_22 − R_11‖, ‖R_21 + R_12‖ ≤ tol·‖R‖ (max norms): R = [[A, B], [−B, A]] with the row
    halves at h and the column halves at ``hc`` (default h)."""
    hc = h if hc is None else hc
    R = sp.csr_matrix(R)
    if R.shape != (2 * h, 2 * hc):
        return False
    scale = abs(R).max() if R.nnz else 0.0
    return bool(abs(R[h:, hc:] - R[:h, :hc]).max() <= tol * scale
                and abs(R[h:, :hc] + R[:h, hc:]).max() <= tol * scale)


def _hermitian_ok(F) -> bool:
    return F.perturbed_pivots == 0


class _RealFormFactor:
    """The factorization of a real form R = [[A, B], [−B, A]] (2h DOFs) through the complex
    Hermitian LDLᴴ of H = A − iB (h DOFs, :class:`fem.solvers.factor.HermitianLDLFactor`).

    R [u; v] = b  ⟺  H (u + iv) = b_1 + i b_2, so ``solve`` is one complex solve of half the size;
    every eigenvalue of R is one of H, twice (``inertia`` doubled). Why: the cos/sin harmonic
    blocks 0 < k < N/2 are real forms; on the default base's k = 2 block (PARDISO on one thread,
    shared machine; bench/superelement.py ``--floor`` repeats it) the LDLᴴ took 2.9 s user
    against 5.0 s for the real LDLᵀ, 301 against 501 MB, the constraint modes 1.0 against 2.4 s,
    single solves the same (0.052 against 0.056 s). It offers what the eigen-solver uses of a
    factor (``solve``, ``inertia``, ``perturbed_pivots``, ``sibling`` for the Sturm count,
    :func:`fem.solvers.eigen.sturm_count`) and holds no PARDISO handle of its own."""

    def __init__(self, H, h: int):
        self.hermitian, self.h = H, h
        self.n = 2 * h
        self.shape = (self.n, self.n)
        self.dtype = np.dtype(float)
        self.fill, self.memory_bytes = getattr(H, "fill", None), getattr(H, "memory_bytes", None)
        self.perturbed_pivots = H.perturbed_pivots
        self.n_negative, self.n_positive = 2 * H.n_negative, 2 * H.n_positive

    @property
    def inertia(self) -> tuple:
        return self.n_negative, self.n - self.n_negative - self.n_positive, self.n_positive

    def solve(self, b) -> np.ndarray:
        b = np.asarray(b, float)
        z = self.hermitian.solve(b[:self.h] + 1j * b[self.h:])
        return np.concatenate([z.real, z.imag], axis=0)

    def solve_partnered(self, b) -> np.ndarray:
        """R⁻¹ [b, J b] for b (2h, k) and J [x; y] = [−y; x] (R commutes with J): k complex
        solves for 2k right-hand sides, R⁻¹ J b = J R⁻¹ b."""
        x = self.solve(b)
        return np.hstack([x, np.concatenate([-x[self.h:], x[:self.h]], axis=0)])

    @contextlib.contextmanager
    def sibling(self, B):
        """:meth:`fem.solvers.factor.LDLFactor.sibling` for a real form B on R's pattern (None if
        B is not one, its pattern differs, or a pivot of the Hermitian sibling was perturbed)."""
        if not _is_real_form(B, self.h):
            yield None
            return
        with self.hermitian.sibling(_complex_half(B, self.h)) as F:
            yield None if F is None or not _hermitian_ok(F) else _RealFormFactor(F, self.h)


def _real_form_order(basis: CyclicBasis, k: int):
    """Order of harmonic block k's columns in which the block is a real form [[A, B], [−B, A]]
    (:func:`harmonic_blocks`: cos part, then sin part; the axis columns of k = 1 — x of every axis
    node, then y — split after each: [cos, x, sin, y]); None for k = 0 and N/2 (real blocks)."""
    N = basis.order
    if k == 0 or 2 * k == N:
        return None
    in_k = basis.block == k
    m = int(in_k.sum())
    n_ax = int(np.isin(basis.node[in_k], basis.axis).sum())
    n_gen = m - n_ax
    if n_ax % 2 or n_gen % 2:
        return None
    ng, na = n_gen // 2, n_ax // 2
    return np.concatenate([np.arange(ng), n_gen + np.arange(na), ng + np.arange(ng), n_gen + na + np.arange(na)])


def _cb_block(K, M, G, i, b, cutoff_hz, timings=None, keep=None, half: bool = False):
    """Craig–Bampton of one (block of a) part: dense K̂, M̂, Ĝ on [b, η] and the kept λ
    (``keep``: a list that receives (Ψ, Φ, whether the Hermitian form was used)). ``half``:
    i = [i₁, i₂] and b = [b₁, b₂] pair each DOF with its partner, so that K_ii, M_ii and K_ib are
    real forms [[A, B], [−B, A]] — then (checked) K_ii is factored as the complex Hermitian A − iB
    of half the size (:class:`_RealFormFactor`), the constraint modes of b₂ follow from those of
    b₁ (Ψ₂ = J Ψ₁), and the Sturm count is the doubled inertia of the Hermitian sibling; the
    matrices returned are the same to round-off."""
    from gyrofem.fem.solvers.eigen import shifted
    from gyrofem.fem.solvers.factor import HermitianLDLFactor
    clock = _Clock(timings)
    clock.start("block_extraction")
    # the couplings to the interface stay sparse (a few entries per interface DOF): products with
    # them cost nnz · n_b, not n_i · n_b² as dense ones did
    Kii, Kib, Kbb, _ = _partition(K, i, b)
    Mii, Mib, Mbb, _ = _partition(M, i, b)
    Gii, Gib, Gbb, Gbi = _partition(G, i, b)
    # K_ii stored on the union pattern of K_ii and M_ii (values exact: K_ii − 0·M_ii): the Sturm
    # count at the cutoff (K_ii − λ_c M_ii, same pattern) is then a second numerical
    # factorization on this one's ordering and symbolic analysis (LDLFactor.sibling) instead of
    # a factorization from scratch — on the cos/sin blocks K_ii lacks entries M_ii has, and it
    # was one. K_ii is symmetric (a stiffness), so LDLᵀ without SparseFactor's symmetry test.
    Kii = shifted(Kii, Mii, 0.0)
    clock.stop()
    with clock("factor"):
        factor = None
        h = Kii.shape[0] // 2
        if (half and len(b) % 2 == 0 and _is_real_form(Kii, h) and _is_real_form(Mii, h)
                and _is_real_form(Kib, h, len(b) // 2)):
            H = HermitianLDLFactor(_complex_half(Kii, h))
            factor = _RealFormFactor(H, h) if _hermitian_ok(H) else None
        if factor is None:
            factor = LDLFactor(Kii)
    with clock("constraint_modes"):
        if isinstance(factor, _RealFormFactor):
            Psi = -factor.solve_partnered(Kib[:, :len(b) // 2].toarray())
        else:
            Psi = -factor.solve(Kib.toarray())           # (n_i, n_b): one block solve
    with clock("fixed_interface_modes"):
        lam, Phi = _fixed_interface_modes(Kii, Mii, factor, cutoff_hz)
    clock.start("projection_onto_modes")
    nb = len(b)
    S = Kbb + np.asarray(Kib.T @ Psi)
    MiiPsi = Mii @ Psi
    GiiPsi = Gii @ Psi
    PtAP = Psi.T @ np.hstack([MiiPsi, GiiPsi])           # Ψᵀ M_ii Ψ and Ψᵀ G_ii Ψ in one product
    MibT_Psi = np.asarray(Mib.T @ Psi)                    # M_biΨ  (= (Ψᵀ M_ib)ᵀ)
    Mhat_bb = Mbb + MibT_Psi.T + MibT_Psi + PtAP[:, :nb]
    Mhat_qb = Phi.T @ MiiPsi + np.asarray(Mib.T @ Phi).T  # (n_q, n_b)
    Ghat_bb = Gbb + np.asarray(Gib.T @ Psi).T + np.asarray(Gbi @ Psi) + PtAP[:, nb:]
    Ghat_qb = np.asarray(Gib.T @ Phi).T + Phi.T @ GiiPsi  # rows η, cols b
    GiiPhi = Gii @ Phi
    Ghat_bq = np.asarray(Gbi @ Phi) + Psi.T @ GiiPhi      # rows b, cols η
    Ghat_qq = Phi.T @ GiiPhi
    nq = lam.size
    Kh = np.zeros((nb + nq, nb + nq)); Mh = np.zeros_like(Kh); Gh = np.zeros_like(Kh)
    Kh[:nb, :nb] = 0.5 * (S + S.T)
    Kh[nb:, nb:] = np.diag(lam)
    Mh[:nb, :nb] = 0.5 * (Mhat_bb + Mhat_bb.T)
    Mh[nb:, :nb] = Mhat_qb; Mh[:nb, nb:] = Mhat_qb.T
    Mh[nb:, nb:] = np.eye(nq)
    Gh[:nb, :nb] = Ghat_bb; Gh[nb:, :nb] = Ghat_qb; Gh[:nb, nb:] = Ghat_bq; Gh[nb:, nb:] = Ghat_qq
    Gh = 0.5 * (Gh - Gh.T)
    clock.stop()
    if keep is not None:
        keep.append((Psi, Phi, isinstance(factor, _RealFormFactor)))
    return Kh, Mh, Gh, lam


def craig_bampton_dense(K, M, G, interface_dofs, fixed_dofs, cutoff_hz: float):
    """Textbook Craig–Bampton on the whole part (no symmetry): (K̂, M̂, Ĝ, λ) on [interface, η]."""
    n = K.shape[0]
    b = np.asarray(interface_dofs, np.int64)
    drop = np.zeros(n, bool); drop[b] = True; drop[np.asarray(fixed_dofs, np.int64)] = True
    i = np.flatnonzero(~drop)
    return _cb_block(K, M, G, i, b, cutoff_hz)


def generate(points, elements, material, interface_nodes, fixed_nodes, cutoff_hz: float,
             *, mats=None, symmetry: bool = True, log=None) -> Superelement:
    """Generation pass: the :class:`Superelement` of an elastic solid part (module docstring).

    ``interface_nodes``: node indices shared with the rest of the model (all 3 DOFs);
    ``fixed_nodes``: clamped nodes; ``mats``: the part's assembled :class:`fem.elements.solid.SolidMatrices`
    (its symmetry then checked on them, :func:`commutes`); if None, a symmetric part assembles
    only the elements of :func:`sector_elements` — about one sector: the rows the harmonic blocks
    read, identical to the whole part's — and checks the rotation on sampled element matrices
    (:func:`element_equivariance`); a part without symmetry is assembled whole. On the default
    base this took the element assembly from 36.6 s wall (30 s of it system time: first-touch page
    faults of the whole part's triplets; idle) to 1.3–4.2 s (loaded), with the cached content the
    same bit for bit (bench/superelement.py). ``symmetry``: True
    (detect), False (direct reduction) or a precomputed (N, P) of :func:`symmetry_order`.

    BLAS runs on one thread: OpenBLAS splits its dense products differently for each thread
    count, and the cached content is the same bit for bit on any machine setting (measured on
    the coarse base: a different SHA-256 of K̂, M̂, Ĝ with 1 and 2 threads before, the same now)."""
    from gyrofem.fem.elements.shell import single_thread_blas
    with single_thread_blas(), _reuse_freed_memory():
        return _generate(points, elements, material, interface_nodes, fixed_nodes, cutoff_hz, mats=mats,
                         symmetry=symmetry, log=log)


#: glibc's mallopt parameters and their defaults (malloc(3)): M_TRIM_THRESHOLD, M_MMAP_MAX
_M_TRIM_THRESHOLD, _M_MMAP_MAX = -1, -4
_GLIBC_DEFAULTS = {_M_TRIM_THRESHOLD: 128 * 1024, _M_MMAP_MAX: 65536}


@contextlib.contextmanager
def _reuse_freed_memory():
    """Inside the block, glibc's malloc serves large arrays from its heap and keeps what is freed
    there (M_MMAP_MAX = 0, M_TRIM_THRESHOLD = 2 GiB), then restores its defaults and returns the
    free memory to the system (malloc_trim(0)).

    Why: by default every array above the mmap threshold (≤ 32 MB) is a fresh mapping, freed on
    release, and the next one faults its pages in again. The pass allocates and frees many
    GB-sized arrays (element matrices, COO/CSR copies, dense constraint modes); on the shared
    virtual machine of bench/superelement.py a first-touch fault costs seconds of system time per
    GB: near idle the default base's pass took 107 s wall for 43 s user + 43 s system; with freed
    memory reused, 81 s wall for 47 s user + 31 s system (all but the heap's first growth in the
    element assembly gone), peak RSS 3.43 instead of 3.60 GB, the cached content identical bit for
    bit (the allocator does not change any arithmetic). A no-op where
    the C library is not glibc, or when the user set MALLOC_MMAP_MAX_ / MALLOC_TRIM_THRESHOLD_
    (their choice is kept). After the block glibc's sliding mmap threshold stays at its fixed
    default (any mallopt call ends that adaptation for the process)."""
    libc = None
    if not any(v in os.environ for v in ("MALLOC_MMAP_MAX_", "MALLOC_TRIM_THRESHOLD_")):
        try:
            import ctypes
            libc = ctypes.CDLL("libc.so.6")
            libc.mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
            libc.malloc_trim.argtypes = [ctypes.c_size_t]
            libc.mallopt(_M_MMAP_MAX, 0)
            libc.mallopt(_M_TRIM_THRESHOLD, 2**31 - 1)
        except (OSError, AttributeError):                  # not glibc
            libc = None
    try:
        yield
    finally:
        if libc is not None:
            for param, value in _GLIBC_DEFAULTS.items():
                libc.mallopt(param, value)
            libc.malloc_trim(0)


def _generate(points, elements, material, interface_nodes, fixed_nodes, cutoff_hz: float,
              *, mats=None, symmetry: bool = True, log=None) -> Superelement:
    """The generation pass itself (:func:`generate`)."""
    from gyrofem.fem.elements.solid import assemble_solid
    t0, c0 = time.perf_counter(), time.process_time()
    timings: dict = {}                 # {stage: [wall, CPU, user s]}, summed over the harmonic blocks
    block_timings: dict = {}           # {k: {stage: [wall, CPU, user s]}} of the Craig–Bampton steps
    clock = _Clock(timings)
    points = np.asarray(points, float)
    elements = np.asarray(elements, np.int64)
    iface = np.asarray(interface_nodes, np.int64)
    fixed = np.unique(np.asarray(fixed_nodes, np.int64))
    if np.intersect1d(iface, fixed).size:
        raise GyrofemInputError("superelement: a node is both on the interface and clamped")
    n_nodes = len(points)
    dof = lambda nodes: (3 * nodes[:, None] + np.arange(3)).ravel()  # noqa: E731
    b_phys = dof(iface)
    clock.start("symmetry")
    if isinstance(symmetry, tuple):
        N, P = symmetry
    else:
        N, P = symmetry_order(points, elements) if symmetry else (1, None)
    if N > 1:
        on_iface = np.zeros(n_nodes, bool); on_iface[iface] = True
        on_fixed = np.zeros(n_nodes, bool); on_fixed[fixed] = True
        if not (np.array_equal(on_iface[P], on_iface) and np.array_equal(on_fixed[P], on_fixed)):
            N, P = 1, None
    clock.stop()
    basis = None
    if N > 1:
        with clock("cyclic_basis"):
            on_axis = np.hypot(points[:, 0], points[:, 1]) <= _axis_tol(points)
            basis = cyclic_basis(n_nodes, P, N, on_axis)
    if N > 1 and mats is None:
        # per-sector assembly: only the elements whose rows the harmonic blocks read
        # (sector_elements), the whole part's values in those rows; the symmetry of the matrices
        # checked on the element level (element_equivariance) instead of on the assembled part
        with clock("element_assembly"):
            mats = assemble_solid(points, elements[sector_elements(elements, basis)], material, None)
        with clock("symmetry"):
            if element_equivariance(points, elements, material, P, N) > 1e-9:
                N, P, basis, mats = 1, None, None, None
    elif N > 1:
        with clock("symmetry"):
            if max(commutes(mats.K, P, N), commutes(mats.M, P, N), commutes(mats.G, P, N)) > 1e-9:
                N, P, basis = 1, None, None
    if mats is None:
        with clock("element_assembly"):
            mats = assemble_solid(points, elements, material, None)
    K, M, G = mats.K.tocsr(), mats.M.tocsr(), mats.G.tocsr()
    if N == 1:
        Kh, Mh, Gh, lam = craig_bampton_dense(K, M, G, b_phys, dof(fixed), cutoff_hz)
        harm = np.zeros(lam.size, np.int64)
        se = Superelement(iface, Kh, Mh, Gh, np.sqrt(np.maximum(lam, 0)) / (2 * math.pi), harm,
                          float(cutoff_hz), 1, {"generation_s": time.perf_counter() - t0, "blocks": 1})
        return se
    clock.start("cyclic_basis")
    V = basis.V
    col_iface = np.isin(basis.node, iface)
    col_fixed = np.isin(basis.node, fixed)
    nb = b_phys.size
    # physical interface rows of V, in the order of b_phys
    Vb = V[b_phys].tocsc()
    Ks, Ms, Gs = [], [], []
    Wcols, lams, harms, rec = [], [], [], []
    blocks = np.unique(basis.block)
    with clock("harmonic_projection"):
        # one harmonic block of K, M, G in memory at a time, not all fifteen (the peak)
        projectors = [harmonic_blocks(A, basis, lazy=True) for A in (K, M, G)]
    for k in blocks:
        with clock("harmonic_projection"):
            mats_k = [project(int(k)) for project in projectors]
        clock.start("block_extraction")
        in_k = np.flatnonzero(basis.block == k)
        order = _real_form_order(basis, int(k))
        if order is not None and not np.array_equal(order, np.arange(order.size)):
            in_k = in_k[order]
            mats_k = [A[order][:, order] for A in mats_k]
        loc = np.flatnonzero(~col_fixed[in_k])
        cols = in_k[loc]
        is_b = col_iface[cols]
        b_loc, i_loc = np.flatnonzero(is_b), np.flatnonzero(~is_b)
        kept = []
        # the cos/sin partners: column j of the first half pairs with j + m/2 (same node)
        h = in_k.size // 2
        half = order is not None and all(
            x.size % 2 == 0 and np.array_equal(x[:x.size // 2] + h, x[x.size // 2:]) for x in (loc[i_loc], loc[b_loc]))
        clock.stop()
        per_block = {}
        # the clamped columns dropped by the interior/interface selection itself (indices in block k)
        Kh, Mh, Gh, lam = _cb_block(*mats_k, loc[i_loc], loc[b_loc], cutoff_hz, per_block, keep=kept, half=half)
        del mats_k
        for key, vals in per_block.items():
            acc = timings.setdefault(key, [0.0, 0.0, 0.0])
            for j, v in enumerate(vals):
                acc[j] += v
        block_timings[int(k)] = dict(per_block, interior_dofs=int(i_loc.size), interface_dofs=int(b_loc.size),
                                     hermitian=bool(kept[0][2]))
        clock.start("reassembly")
        Ks.append(Kh); Ms.append(Mh); Gs.append(Gh)
        Wcols.append(Vb[:, cols[b_loc]].toarray())          # (nb, nb_k): u_B = W u_k,b
        rec.append((cols[i_loc].astype(np.int32), Wcols[-1].astype(np.float32),
                    kept[0][0].astype(np.float32), kept[0][1].astype(np.float32)))
        lams.append(lam); harms.append(np.full(lam.size, int(k)))
        if log is not None:
            log(f"harmonic block k = {int(k)}: {i_loc.size} interior + {b_loc.size} interface DOFs, "
                f"{lam.size} fixed-interface mode(s) below {cutoff_hz:g} Hz")
    clock.start("reassembly")
    nq = sum(l.size for l in lams)
    Kt = np.zeros((nb + nq, nb + nq)); Mt = np.zeros_like(Kt); Gt = np.zeros_like(Kt)
    q0 = nb
    for Kh, Mh, Gh, W, lam in zip(Ks, Ms, Gs, Wcols, lams):
        m = W.shape[1]
        nq_k = lam.size
        # T_k maps [u_B, η_k] to the block's [u_k,b, η_k]: u_k,b = Wᵀ u_B
        for A, At in ((Kh, Kt), (Mh, Mt), (Gh, Gt)):
            At[:nb, :nb] += W @ A[:m, :m] @ W.T
            At[:nb, q0:q0 + nq_k] += W @ A[:m, m:]
            At[q0:q0 + nq_k, :nb] += A[m:, :m] @ W.T
            At[q0:q0 + nq_k, q0:q0 + nq_k] += A[m:, m:]
        q0 += nq_k
    lam = np.concatenate(lams)
    clock.stop()
    return Superelement(iface, 0.5 * (Kt + Kt.T), 0.5 * (Mt + Mt.T), 0.5 * (Gt - Gt.T),
                        np.sqrt(np.maximum(lam, 0)) / (2 * math.pi), np.concatenate(harms), float(cutoff_hz), N,
                        {"generation_s": time.perf_counter() - t0, "generation_cpu_s": time.process_time() - c0,
                         "blocks": int(blocks.size), "timings_s": timings,
                         "block_timings_s": block_timings},
                        tuple(rec))


def recover(se: Superelement, points, elements, coords: np.ndarray) -> np.ndarray | None:
    """Displacements (3 n_nodes, k) of the whole part from its superelement coordinates ``coords``
    ((3 n_B + n_η, k): [u_B, η]): u_i,k = Ψ_k W_kᵀ u_B + Φ_k η_k per harmonic block, mapped back by
    the cyclic basis; clamped DOFs zero. None if ``se`` carries no recovery data (direct reduction).
    Single precision (output only)."""
    blocks = se.recovery
    if blocks is None and se.meta.get("recovery_blocks") and se.meta.get("cache"):
        try:
            with np.load(se.meta["cache"], allow_pickle=False) as z:
                blocks = tuple(tuple(z[f"rec_{name}_{j}"] for name in ("cols", "W", "Psi", "Phi"))
                               for j in range(int(se.meta["recovery_blocks"])))
        except Exception:
            blocks = None
    if blocks is None:
        return None
    points = np.asarray(points, float)
    N, P = symmetry_order(points, elements)
    if N != se.symmetry_order:
        return None
    basis = cyclic_basis(len(points), P, N, np.hypot(points[:, 0], points[:, 1]) <= _axis_tol(points))
    coords = np.asarray(coords, float)
    coords = coords[:, None] if coords.ndim == 1 else coords
    nb = se.n_interface_dofs
    uB, eta = coords[:nb], coords[nb:]
    u = np.zeros((3 * len(points), coords.shape[1]))
    u[(3 * np.asarray(se.interface_nodes)[:, None] + np.arange(3)).ravel()] = uB
    q0 = 0
    for cols_i, W, Psi, Phi in blocks:
        nq = Phi.shape[1]
        ui = Psi @ (W.T @ uB) + Phi @ eta[q0:q0 + nq]
        u += basis.V[:, cols_i] @ ui
        q0 += nq
    return u


# --------------------------------------------------------------------------- cache
def cache_dir() -> Path | None:
    """Folder of cached generation passes (:func:`fem.cache.cache_dir`: $GYROFEM_CACHE_DIR, else
    $XDG_CACHE_HOME/gyrofem, else ~/.cache/gyrofem; ``GYROFEM_CACHE_DIR=off`` disables it)."""
    from gyrofem.fem.cache import cache_dir as _cache_dir
    return _cache_dir()


#: the modules whose code makes the cached content, as paths under the ``fem`` package folder:
#: the generation pass itself, the element matrices, the material law, the sparse LDLᵀ and its
#: ordering, the eigen-solver (tests/test_superelement.py runs a pass and checks that every
#: module of the package it imports is here or in :data:`CONTENT_NEUTRAL_MODULES`)
CONTENT_MODULES = ("assembly/superelement.py", "elements/solid.py", "materials.py", "solvers/factor.py",
                   "solvers/eigen.py", "solvers/ordering.py")
#: modules (dotted names) a generation pass imports whose code does not enter the content: the
#: package ``__init__`` files and version, the error class, the cache folder and its size bound,
#: and the shell element modules, imported for ``single_thread_blas`` only (a thread limit: the
#: content is the same for any BLAS thread count)
CONTENT_NEUTRAL_MODULES = ("gyrofem", "gyrofem.version", "gyrofem.fem", "gyrofem.fem.assembly",
                           "gyrofem.fem.elements", "gyrofem.fem.solvers", "gyrofem.fem.errors", "gyrofem.fem.cache",
                           "gyrofem.fem.elements.shell", "gyrofem.fem.elements.shell_basis")


class _StripDocstrings(ast.NodeTransformer):
    """Removes the string-constant expression statements (docstrings, bare strings: no-ops)."""

    def visit_Expr(self, node):
        if isinstance(node.value, ast.Constant) and isinstance(node.value.value, str):
            return None
        return node

    def generic_visit(self, node):
        node = super().generic_visit(node)
        if isinstance(getattr(node, "body", None), list) and not node.body:    # only a docstring
            node.body = [ast.Pass()]
        return node


def code_digest_of(source: str) -> str:
    """SHA-256 of the code of one module's ``source``: its syntax tree without docstrings (and
    without the comments, layout and line numbers the tree never holds), as ``ast.dump`` writes it.
    An edit of a docstring, a comment or the formatting keeps the digest; any change of the code
    changes it. (The dump's format belongs to the Python version: another Python gives other
    digests, i.e. one more generation pass.)"""
    tree = _StripDocstrings().visit(ast.parse(source))
    return hashlib.sha256(ast.dump(tree, annotate_fields=True, include_attributes=False).encode()).hexdigest()


def _code_digest() -> str:
    """Digest of the code of :data:`CONTENT_MODULES` (:func:`code_digest_of`) and of the numerical
    libraries' versions (NumPy, SciPy, MKL: their kernels decide the content's last digits)."""
    from importlib import metadata
    h = hashlib.sha256()
    fem = Path(__file__).resolve().parent.parent
    for name in CONTENT_MODULES:
        h.update(name.encode())
        try:
            h.update(code_digest_of((fem / name).read_text(encoding="utf-8")).encode())
        except (OSError, SyntaxError, ValueError):
            h.update(b"missing")
    for lib in ("numpy", "scipy", "mkl"):
        try:
            h.update(f"{lib}={metadata.version(lib)}".encode())
        except metadata.PackageNotFoundError:
            h.update(f"{lib}=none".encode())
    return h.hexdigest()


def cache_key(points, elements, material, interface_nodes, fixed_nodes, cutoff_hz) -> str:
    """SHA-256 of everything the generation pass depends on (the base's geometry and mesh, material,
    interface and clamp sets, cutoff, the code that computes it without its docstrings and
    comments, and the numerical libraries' versions: :func:`_code_digest`) — nothing of the wall:
    every wall tied to the same base design shares the entry."""
    h = hashlib.sha256()
    h.update(f"gyrofem-superelement-v{CACHE_VERSION}".encode())
    h.update(_code_digest().encode())
    for a in (np.asarray(points, np.float64), np.asarray(elements, np.int64),
              np.asarray(interface_nodes, np.int64), np.asarray(fixed_nodes, np.int64)):
        h.update(str(a.shape).encode()); h.update(np.ascontiguousarray(a).tobytes())
    h.update(repr((material.youngs_modulus, material.poisson_ratio, material.density)).encode())
    h.update(repr(float(cutoff_hz)).encode())
    return h.hexdigest()


def load_cached(key: str) -> Superelement | None:
    folder = cache_dir()
    if folder is None:
        return None
    path = folder / f"superelement-{key[:32]}.npz"
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as z:
            if str(z["key"]) != key or int(z["version"]) != CACHE_VERSION:
                return None
            n_rec = int(z["n_recovery"]) if "n_recovery" in z else 0
            from gyrofem.fem.cache import touch
            touch(path)                                  # least-recently-used order of the size bound
            # the recovery data (most of the file) is read only when a field is recovered
            return Superelement(z["interface_nodes"], z["K"], z["M"], z["G"], z["mode_frequencies_hz"],
                                z["mode_harmonics"], float(z["cutoff_hz"]), int(z["symmetry_order"]),
                                {"generation_s": float(z["generation_s"]), "cache": str(path), "cache_hit": True,
                                 "recovery_blocks": n_rec})
    except Exception:            # unreadable, truncated or foreign file: regenerate (and overwrite)
        return None


def store_cached(key: str, se: Superelement) -> Path | None:
    """Write ``se`` atomically to the cache (silently skipped if the folder is not writable)."""
    folder = cache_dir()
    if folder is None:
        return None
    try:
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / f"superelement-{key[:32]}.npz"
        tmp = folder / f".{path.name}.{os.getpid()}.tmp.npz"
        np.savez(tmp, key=key, version=CACHE_VERSION, interface_nodes=se.interface_nodes, K=se.K, M=se.M, G=se.G,
                 mode_frequencies_hz=se.mode_frequencies_hz, mode_harmonics=se.mode_harmonics,
                 cutoff_hz=se.cutoff_hz, symmetry_order=se.symmetry_order,
                 generation_s=float(se.meta.get("generation_s", 0.0)),
                 n_recovery=len(se.recovery or ()),
                 **{f"rec_{name}_{j}": arr for j, block in enumerate(se.recovery or ())
                    for name, arr in zip(("cols", "W", "Psi", "Phi"), block)})
        os.replace(tmp, path)
    except OSError:
        return None
    from gyrofem.fem.cache import evict
    evict(keep=path)                                     # GYROFEM_CACHE_MAX_MB, least recently used first
    return path


def part_superelement(part, material, interface_nodes, fixed_nodes, cutoff_hz: float, *, use_cache: bool = True,
                      log=None, symmetry=True) -> Superelement:
    """The superelement of a mesh :class:`meshes.types.SolidPart` (from the cache if generated
    before; ``symmetry`` as in :func:`generate`)."""
    key = cache_key(part.points, part.elements, material, interface_nodes, fixed_nodes, cutoff_hz)
    if use_cache:
        se = load_cached(key)
        if se is not None:
            return se
    se = generate(part.points, part.elements, material, interface_nodes, fixed_nodes, cutoff_hz, log=log,
                  symmetry=symmetry)
    if use_cache:
        path = store_cached(key, se)
        import dataclasses
        se = dataclasses.replace(se, meta=dict(se.meta, cache=str(path) if path else None, cache_hit=False))
    return se
