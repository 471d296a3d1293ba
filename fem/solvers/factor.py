"""Sparse factorizations: a symmetric LDLᵀ with inertia (the symmetric problems) and LU (the rest).

* :class:`LDLFactor` — P A Pᵀ = L D Lᵀ (D block diagonal with 1×1 and 2×2
  Bunch–Kaufman pivots) by Intel oneMKL PARDISO (matrix type −2, real symmetric indefinite; METIS
  nested-dissection ordering, symmetric scaling and weighted matching, pivots perturbed to
  ±1e-8‖A‖ with iterative refinement). It reports the **inertia** of A: by Sylvester's law of
  inertia, D has as many negative eigenvalues as A. For A = K − σM with M positive definite this is
  the Sturm count: the number of eigenvalues of K φ = λ M φ below σ. Solves take blocks of
  right-hand sides (n, k) in one call (one pass through the factor for all k columns).
  Why PARDISO: it installs from wheels alone (``pypardiso`` + ``mkl``, no compiler), reports the
  inertia exactly (``iparm(22)``/``iparm(23)``, checked on matrices with known eigenvalue counts in
  ``tests/test_solvers.py``), factors in a fraction of SuperLU's memory and time on these
  matrices (bench/eigen.py), and is maintained by Intel; the MUMPS wheels on PyPI stop at NumPy 1
  and scikit-sparse's CHOLMOD has no indefinite factorization (no inertia).
* :class:`HermitianLDLFactor` — P A Pᵀ = L D Lᴴ of a complex Hermitian A (PARDISO type −4, 1×1
  pivots so that it reports the inertia; the cyclic superelement's cos/sin harmonic blocks).
* :class:`LUFactor` / :class:`ComplexLUFactor` — SuperLU in a nested-dissection order
  (:mod:`fem.solvers.ordering`) for matrices that are not symmetric (rotating or
  velocity-feedback operators, complex harmonic matrices with gyroscopic terms).
* :class:`SparseFactor` — the general entry point (real symmetric → LDLᵀ, otherwise LU, dense
  LAPACK for small nearly dense matrices; complex matrices with one step of iterative refinement).
* :func:`factorize` — the same choice as a function.
"""
from __future__ import annotations

import contextlib
import ctypes
import functools

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from gyrofem.fem.solvers.ordering import nested_dissection


def is_symmetric(A, rtol: float = 1e-13) -> bool:
    """max |A − Aᵀ| ≤ rtol · max |A| (sparse or dense, real)."""
    if sp.issparse(A):
        D = (A - A.T).tocoo()
        big = abs(A).max() if A.nnz else 0.0
        return (abs(D.data).max() if D.nnz else 0.0) <= rtol * big
    A = np.asarray(A)
    return bool(np.abs(A - A.T).max() <= rtol * np.abs(A).max())


# --------------------------------------------------------------------------- PARDISO
@functools.lru_cache(maxsize=1)
def _pardiso_function():
    """The ``pardiso`` entry point of MKL's runtime library (located by ``pypardiso``)."""
    lib = _mkl()
    try:                                # the PARDISO domain on one thread (see _one_pardiso_thread)
        lib.MKL_Domain_Set_Num_Threads(ctypes.c_int(1), ctypes.c_int(4))
    except AttributeError:                                 # pragma: no cover - very old MKL
        lib.MKL_Set_Num_Threads(ctypes.c_int(1))
    lib.MKL_Set_Num_Threads_Local.restype = ctypes.c_int
    fn = lib.pardiso
    i32 = ctypes.POINTER(ctypes.c_int32)
    fn.argtypes = [ctypes.POINTER(ctypes.c_int64), i32, i32, i32, i32, i32, ctypes.c_void_p, i32, i32, i32,
                   i32, i32, i32, ctypes.c_void_p, ctypes.c_void_p, i32]
    fn.restype = None
    return fn


@contextlib.contextmanager
def _one_pardiso_thread():
    """PARDISO on one thread for the ``with`` block (a thread-local MKL setting, the caller's
    restored after).

    Its parallel factorization and solves sum in a thread-dependent order, so the last digits
    (and the basis chosen inside a degenerate eigenspace downstream) would depend on the thread
    count; sequential, they do not. Setting the PARDISO domain once is not enough:
    ``threadpoolctl`` (BLAS limited to one thread around the shell assembly and the solves,
    fem.elements.shell.single_thread_blas) sees MKL once it is loaded and restores its "previous"
    count with mkl_set_num_threads_local(max threads), a thread-local setting that overrides the
    domain's: PARDISO then ran on 2 threads for the rest of the process (measured), and a second
    numerical factorization into factor slot 2 after that crashed the process (segmentation
    fault; tests/test_solvers.py runs that sequence)."""
    lib = _mkl()
    previous = lib.MKL_Set_Num_Threads_Local(ctypes.c_int(1))
    try:
        yield
    finally:
        lib.MKL_Set_Num_Threads_Local(ctypes.c_int(previous))


@functools.lru_cache(maxsize=1)
def _mkl():
    import pypardiso
    return pypardiso.PyPardisoSolver().libmkl


def _upper_with_diagonal(A) -> sp.csr_matrix:
    """Upper triangle of A in CSR with every diagonal entry stored (PARDISO's symmetric input;
    explicit zeros kept). Fast path for a canonical CSR whose diagonal is in the pattern (K − σM
    of an assembled model): a mask on the stored entries, no COO round trip; otherwise the
    diagonal is added by a COO → CSR conversion (same result)."""
    n = A.shape[0]
    A = sp.csr_matrix(A)
    if not A.has_canonical_format:
        A = A.copy()
        A.sum_duplicates()                         # sorted indices, no duplicates
    counts = np.diff(A.indptr)
    rows = np.repeat(np.arange(n, dtype=A.indices.dtype), counts)
    keep = A.indices >= rows
    has_diag = np.zeros(n, bool)
    has_diag[rows[A.indices == rows]] = True
    if has_diag.all():
        indptr = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(np.bincount(rows[keep], minlength=n), out=indptr[1:])
        return sp.csr_matrix((A.data[keep], A.indices[keep], indptr), shape=(n, n))
    U = sp.triu(A, format="coo")
    Ut = sp.csr_matrix((np.concatenate([U.data, np.zeros(n)]),
                        (np.concatenate([U.row, np.arange(n)]), np.concatenate([U.col, np.arange(n)]))),
                       shape=(n, n))
    Ut.sum_duplicates()
    Ut.sort_indices()
    return Ut


class SolverError(RuntimeError):
    """A sparse factorization failed (singular or out of memory)."""


_PARDISO_ERRORS = {-1: "input inconsistent", -2: "not enough memory", -3: "reordering problem",
                   -4: "zero pivot, numerical factorization or iterative refinement problem",
                   -5: "unclassified (internal) error", -6: "reordering failed", -7: "diagonal matrix is singular",
                   -8: "32-bit integer overflow", -9: "not enough memory for out-of-core",
                   -10: "error opening out-of-core files", -11: "read/write error with out-of-core files",
                   -12: "wrong pardiso_64 call"}


#: above this factor size (PARDISO's reported memory) a Sturm count refactors in place instead of
#: holding a second factor (bench/eigen.py: the clamped device at 150k+ DOFs within 4 GB)
LOW_MEMORY_BYTES = 512 * 2**20


class LDLFactor:
    """P A Pᵀ = L D Lᵀ of a real symmetric sparse A (PARDISO, module docstring).

    ``solve(b)`` for b of shape (n,) or (n, k); ``inertia`` = (n_negative, n_zero, n_positive)
    eigenvalues of A; ``fill`` = entries of L; ``memory_bytes`` = PARDISO's peak memory."""

    _MTYPE = -2
    _DTYPE = np.dtype(np.float64)

    def __init__(self, A):
        A = sp.csr_matrix(A)
        if A.shape[0] != A.shape[1]:
            raise ValueError(f"{type(self).__name__}: matrix must be square, got {A.shape}")
        if np.iscomplexobj(A.data) and self._DTYPE.kind != "c":
            raise TypeError("LDLFactor: real matrices only (complex ones use SparseFactor)")
        n = A.shape[0]
        Ut = _upper_with_diagonal(A)
        self.n = n
        self.shape = A.shape
        self.dtype = self._DTYPE
        self._a = np.ascontiguousarray(Ut.data, dtype=self._DTYPE)
        self._ia = np.ascontiguousarray(Ut.indptr, dtype=np.int32)
        self._ja = np.ascontiguousarray(Ut.indices, dtype=np.int32)
        self._pt = np.zeros(64, dtype=np.int64)
        self._iparm = np.zeros(64, dtype=np.int32)
        ip = self._iparm
        ip[0] = 1       # iparm(1): non-default values below
        ip[1] = 2       # (2) METIS nested dissection
        ip[9] = 8       # (10) pivot perturbation 1e-8
        ip[17] = -1     # (18) report the number of factor entries
        ip[34] = 1      # (35) zero-based indices
        self._pivoting(ip)
        self._fn = _pardiso_function()
        self._alive = True
        z = np.zeros((n, 1), self._DTYPE)
        self._call(12, z, z.copy())
        self.n_negative = int(ip[22])
        self.n_positive = int(ip[21])
        self.perturbed_pivots = int(ip[13])
        self.fill = int(ip[17])
        self.memory_bytes = 1024 * int(max(ip[14], ip[15] + ip[16]))

    @staticmethod
    def _pivoting(ip):
        ip[10] = 1      # (11) symmetric scaling
        ip[12] = 1      # (13) symmetric weighted matching (both recommended for indefinite matrices)
        ip[20] = 1      # (21) Bunch–Kaufman 1×1 and 2×2 pivots

    @property
    def inertia(self) -> tuple:
        """(negative, zero, positive) eigenvalue counts of A (zero = n − the others)."""
        return self.n_negative, self.n - self.n_negative - self.n_positive, self.n_positive

    def negative_eigenvalues_of(self, B) -> int | None:
        """Number of negative eigenvalues of a symmetric B with the same sparsity pattern as A
        (e.g. K − eM next to K − σM) by :meth:`sibling`; None if the pattern differs (then
        factor B on its own)."""
        with self.sibling(B) as F:
            return None if F is None else F.n_negative

    @contextlib.contextmanager
    def sibling(self, B):
        """A second numerical LDLᵀ of a symmetric B with A's sparsity pattern (e.g. K − eM next to
        K − σM) that reuses A's ordering and symbolic analysis, for the ``with`` block:
        yields an object with ``solve``, ``n_negative``, ``inertia`` (None if the pattern
        differs: then factor B on its own). PARDISO phase 22 into factor slot 2, A's factor kept;
        for factors above ``LOW_MEMORY_BYTES`` B goes into A's own slot and A is refactored at
        the end of the block (one more numerical factorization; never two large factors at once).
        A must not be used inside the block."""
        Bt = _upper_with_diagonal(B)
        if not (np.array_equal(Bt.indptr, self._ia) and np.array_equal(Bt.indices, self._ja)):
            yield None
            return
        data = np.ascontiguousarray(Bt.data, dtype=self._DTYPE)
        del Bt
        z = np.zeros((self.n, 1), self._DTYPE)
        slot = 2 if self.memory_bytes <= LOW_MEMORY_BYTES else 1
        self._call(22, z, z.copy(), mnum=slot, a=data)
        sib = _Sibling(self, slot, data)
        try:
            yield sib
        finally:
            sib._alive = False
            if slot == 2:
                self._call(0, z, z.copy(), mnum=2, a=data)           # release slot 2
            else:
                self._call(22, z, z.copy(), mnum=1)                 # A's values back

    def _call(self, phase, b, x, mnum=1, a=None):
        err = ctypes.c_int32(0)
        i32 = ctypes.POINTER(ctypes.c_int32)
        a = self._a if a is None else a
        nrhs = 1 if b.ndim == 1 else b.shape[1]
        with _one_pardiso_thread():
            self._fn(self._pt.ctypes.data_as(ctypes.POINTER(ctypes.c_int64)), ctypes.byref(ctypes.c_int32(2)),
                     ctypes.byref(ctypes.c_int32(mnum)),
                     ctypes.byref(ctypes.c_int32(self._MTYPE)), ctypes.byref(ctypes.c_int32(phase)),
                     ctypes.byref(ctypes.c_int32(self.n)), a.ctypes.data, self._ia.ctypes.data_as(i32),
                     self._ja.ctypes.data_as(i32), None, ctypes.byref(ctypes.c_int32(nrhs)),
                     self._iparm.ctypes.data_as(i32), ctypes.byref(ctypes.c_int32(0)), b.ctypes.data, x.ctypes.data,
                     ctypes.byref(err))
        if err.value != 0:
            raise SolverError(f"PARDISO phase {phase} failed ({err.value}: {_PARDISO_ERRORS.get(err.value, '?')}) "
                              f"on a {self.n}-DOF matrix")

    def solve(self, b) -> np.ndarray:
        return self._solve(b, 1, self._a)

    def _solve(self, b, mnum, a):
        b = np.asarray(b)
        if np.iscomplexobj(b) and self._DTYPE.kind != "c":
            return self._solve(b.real, mnum, a) + 1j * self._solve(b.imag, mnum, a)
        one = b.ndim == 1
        B = np.asfortranarray(b.reshape(self.n, -1), dtype=self._DTYPE)
        if B.shape[1] == 0:
            return np.zeros(b.shape)
        X = np.zeros_like(B, order="F")
        self._call(33, B, X, mnum=mnum, a=a)
        return X[:, 0].copy() if one else np.ascontiguousarray(X)

    def __del__(self):
        if getattr(self, "_alive", False):
            self._alive = False
            try:
                self._call(-1, np.zeros(1, self._DTYPE), np.zeros(1, self._DTYPE))
            except Exception:       # pragma: no cover - interpreter shutdown
                pass


class HermitianLDLFactor(LDLFactor):
    """P A Pᵀ = L D Lᴴ of a complex Hermitian sparse A (PARDISO matrix type −4) with 1×1 diagonal
    pivots only (no Bunch–Kaufman 2×2 pivots, no weighted matching), D real diagonal, so that the
    inertia of A (Sylvester: that of D) is reported exactly when no pivot was perturbed
    (``perturbed_pivots`` = 0; otherwise the counts are not a Sturm count: factor the real form).
    Measured: with 2×2 pivots PARDISO reports no inertia for type −4 (iparm(22), iparm(23) stay
    0); with 1×1 pivots, on the default base's k = 2 harmonic block (24,840 complex DOFs) the counts
    of K_ii − λ M_ii at λ/λ_c = 0.25, 1, 4 were 0, 2, 9 — half those of the real 2n form
    [[Re, Im], [−Im, Re]] (0, 4, 18), whose every eigenvalue is doubled. ``solve``, ``sibling``,
    ``inertia``, ``fill``, ``memory_bytes`` as in :class:`LDLFactor` (complex right-hand sides)."""

    _MTYPE = -4
    _DTYPE = np.dtype(np.complex128)

    @staticmethod
    def _pivoting(ip):
        ip[10] = 0      # (11) no scaling
        ip[12] = 0      # (13) no weighted matching (it brings 2×2 pivots)
        ip[20] = 0      # (21) 1×1 diagonal pivots (perturbed when tiny: see perturbed_pivots)


class _Sibling:
    """The LDLᵀ of :meth:`LDLFactor.sibling` (valid inside its ``with`` block only)."""

    def __init__(self, owner: LDLFactor, slot: int, data: np.ndarray):
        self._owner, self._slot, self._data, self._alive = owner, slot, data, True
        self.n, self.shape, self.dtype = owner.n, owner.shape, owner.dtype
        ip = owner._iparm
        self.n_negative, self.n_positive = int(ip[22]), int(ip[21])
        self.perturbed_pivots = int(ip[13])

    @property
    def inertia(self) -> tuple:
        return self.n_negative, self.n - self.n_negative - self.n_positive, self.n_positive

    def solve(self, b) -> np.ndarray:
        if not self._alive:
            raise RuntimeError("LDLFactor.sibling: the factor is used outside its with-block")
        return self._owner._solve(b, self._slot, self._data)


# --------------------------------------------------------------------------- SuperLU
class LUFactor:
    """LU of A (symmetric pattern, any values) in a nested-dissection ordering; ``solve(b)``.

    SuperLU on the symmetrically permuted and symmetrically scaled matrix S P A Pᵀ S
    (S = |diag|^-1/2) with diagonal pivoting preferred (``SymmetricMode``). The scaling matters:
    in SI units the rotation DOFs of a thin wall have diagonal entries ~1e-7 of the translations',
    and unscaled threshold pivoting then leaves the diagonal and destroys the ordering (3× fill)."""

    def __init__(self, A, perm: np.ndarray | None = None):
        A = sp.csr_matrix(A)
        self.perm = nested_dissection(A) if perm is None else perm
        diag = np.abs(A.diagonal())
        diag[diag == 0] = 1.0
        self.scale = 1.0 / np.sqrt(diag)
        S = sp.diags(self.scale)
        Ap = (S @ A @ S)[self.perm][:, self.perm].tocsc()
        self.lu = spla.splu(Ap, permc_spec="NATURAL", diag_pivot_thresh=0.01,
                            options={"SymmetricMode": True})
        self.shape = A.shape
        self.dtype = A.dtype

    @property
    def fill(self) -> int:
        return int(self.lu.L.nnz + self.lu.U.nnz)

    def solve(self, b: np.ndarray) -> np.ndarray:
        b = np.asarray(b)
        x = np.empty(b.shape, dtype=np.result_type(b.dtype, self.dtype))
        sb = (b.T * self.scale).T
        x[self.perm] = self.lu.solve(np.ascontiguousarray(sb[self.perm]))
        return (x.T * self.scale).T


class ComplexLUFactor:
    """LU of a complex A = Aʳ + iAⁱ through the real equivalent [[Aʳ, −Aⁱ], [Aⁱ, Aʳ]] (node-wise
    interleaved nested-dissection order). SciPy's complex SuperLU is an order of magnitude slower
    than its real one on these matrices; the real form costs ≈ 8 real factorisations of A."""

    def __init__(self, A, perm: np.ndarray | None = None):
        A = sp.csr_matrix(A)
        n = A.shape[0]
        p = nested_dissection(A.real + abs(A.imag)) if perm is None else perm
        R = sp.bmat([[A.real, -A.imag], [A.imag, A.real]], format="csr")
        p2 = np.column_stack([p, p + n]).ravel()
        self.n = n
        self.real = LUFactor(R, p2)
        self.shape = A.shape

    @property
    def fill(self) -> int:
        return self.real.fill

    def solve(self, b: np.ndarray) -> np.ndarray:
        b = np.asarray(b, complex)
        y = self.real.solve(np.concatenate([b.real, b.imag]))
        return y[: self.n] + 1j * y[self.n:]


def factorize_lu(A, perm=None):
    """:class:`LUFactor` (real A) or :class:`ComplexLUFactor` (complex A) — non-symmetric matrices."""
    if np.iscomplexobj(A.data if sp.issparse(A) else A):
        return ComplexLUFactor(A, perm)
    return LUFactor(A, perm)


# --------------------------------------------------------------------------- general entry point
class SparseFactor:
    """Factor of a symmetric-pattern A (real or complex): ``solve`` takes (n,) or (n, k) right-hand
    sides (real or complex).

    * real symmetric A: :class:`LDLFactor` (``inertia`` available);
    * real non-symmetric A: :class:`LUFactor`;
    * small, nearly dense A (≤ 4000 rows, > 10 % filled; e.g. a lone ceramic after the exact
      condensation): dense LAPACK LU;
    * complex A (the harmonic matrix K(1 + iη) − ω²M + iωD + iωΩG): SciPy's complex SuperLU on
      the nested-dissection order of |A|, symmetrically equilibrated by s_i = 1/√(max_j |a_ij|)
      (diagonal entries of K − ω²M pass through zero near resonance, so the diagonal is no scale),
      threshold pivoting 0.1, then one step of iterative refinement; if the refined residual
      ‖b − Ax‖/‖b‖ exceeds 1e-6 the factor is rebuilt with RCM + SuperLU and the solve repeated.
    """

    def __init__(self, A):
        A = sp.csr_matrix(A, copy=True)
        self.shape, self.dtype = A.shape, A.dtype
        self._A = A
        self._direct = self._dense = self._lu = None
        if A.shape[0] <= 4000 and A.nnz > 0.1 * A.shape[0] ** 2:
            self._dense = sla.lu_factor(A.toarray())
            return
        if not np.iscomplexobj(A.data):
            self._direct = LDLFactor(A) if is_symmetric(A) else LUFactor(A)
            return
        try:
            self._factor(A, nested_dissection(abs(A)), equilibrate=True)
        except RuntimeError:                                   # pragma: no cover - singular in that order
            self._factor_rcm()

    @property
    def inertia(self):
        """(negative, zero, positive) of A when it was factored by :class:`LDLFactor`, else None."""
        return getattr(self._direct, "inertia", None)

    @property
    def fill(self):
        return getattr(self._direct, "fill", None)

    @property
    def ldl(self):
        """The :class:`LDLFactor` inside (real symmetric A), else None."""
        return self._direct if isinstance(self._direct, LDLFactor) else None

    def _factor(self, A, perm, equilibrate):
        if equilibrate:
            rowmax = np.asarray(abs(A).max(axis=1).todense()).ravel()
            rowmax[rowmax == 0] = 1.0
            self._s = 1.0 / np.sqrt(rowmax)
        else:
            self._s = np.ones(A.shape[0])
        S = sp.diags(self._s)
        self.perm = np.asarray(perm)
        self.inv = np.empty_like(self.perm)
        self.inv[self.perm] = np.arange(self.perm.size)
        self._lu = spla.splu((S @ A @ S)[self.perm][:, self.perm].tocsc(), permc_spec="NATURAL",
                             diag_pivot_thresh=0.1, options={"SymmetricMode": True})

    def _factor_rcm(self):
        from scipy.sparse.csgraph import reverse_cuthill_mckee
        self._factor(self._A, reverse_cuthill_mckee(self._A, symmetric_mode=True), equilibrate=False)
        self._rcm = True

    def _lu_solve(self, b):
        sb = (b.T * self._s).T
        return (self._lu.solve(np.ascontiguousarray(sb[self.perm]))[self.inv].T * self._s).T

    def solve(self, b):
        b = np.asarray(b)
        if np.iscomplexobj(b) and not np.iscomplexobj(np.empty(0, self.dtype)):
            return self.solve(b.real) + 1j * self.solve(b.imag)
        if self._dense is not None:
            return sla.lu_solve(self._dense, b)
        if self._direct is not None:
            return self._direct.solve(b)
        x = self._lu_solve(b)
        # one step of iterative refinement: the pivoting is restricted (SymmetricMode) and the
        # small drive→45° transfers at resonance need it (1e-7…1.5e-6 → ~1e-9 relative)
        x = x + self._lu_solve(b - self._A @ x)
        nb = np.linalg.norm(b)
        if nb > 0 and np.linalg.norm(b - self._A @ x) > 1e-6 * nb and not getattr(self, "_rcm", False):
            self._factor_rcm()
            return self.solve(b)
        return x


def factorize(A):
    """Factor of sparse A: :class:`LDLFactor` if real symmetric, else :class:`SparseFactor` (LU)."""
    A = sp.csr_matrix(A)
    if not np.iscomplexobj(A.data) and is_symmetric(A):
        return LDLFactor(A)
    return SparseFactor(A)
