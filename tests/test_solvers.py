"""Sparse LDLᵀ with inertia and the Sturm-checked eigen-solver (fem/solvers).

Independent references:
* the fixed-fixed spring chain, K = tridiag(−1, 2, −1): λ_j = 2 − 2 cos(jπ/(n+1)) (closed form),
  so the number of eigenvalues below any shift is known exactly;
* a ring of N equal masses m with nearest- and second-neighbour springs k1, k2 and ground springs
  kg (a circulant, N-fold cyclic structure): the Fourier modes cos jθ_i, sin jθ_i (θ_i = 2πi/N) are
  exact with λ_j = (kg + 2k1(1 − cos(2πj/N)) + 2k2(1 − cos(4πj/N)))/m, each j = 1 … N/2 − 1 an exactly
  degenerate pair (j and N − j);
* the ring of n nodes with a phase θ on its bonds, H = 2I − e^{iθ}S − e^{−iθ}Sᵀ (S the cyclic
  shift; complex Hermitian): λ_j = 2 − 2 cos(2πj/n + θ), j = 0 … n − 1 (closed form).
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from gyrofem.fem.solvers.eigen import Band, Below, Lowest, Nearest, eigensolve, sturm_count
from gyrofem.fem.solvers.factor import HermitianLDLFactor, LDLFactor, SparseFactor

N_RING = 720
KG, K1, K2, MASS = 1.0e3, 4.0e5, 1.0e5, 2.0e-3


def _chain(n):
    return sp.diags([-np.ones(n - 1), 2 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1], format="csr")


def _ring():
    n = N_RING
    i = np.arange(n)
    S1 = sp.csr_matrix((np.ones(n), (i, (i + 1) % n)), shape=(n, n))
    S2 = S1 @ S1
    eye = sp.identity(n, format="csr")
    K = (KG * eye + K1 * (2 * eye - S1 - S1.T) + K2 * (2 * eye - S2 - S2.T)).tocsr()
    M = (MASS * eye).tocsr()
    j = np.arange(n)
    lam = np.sort((KG + 2 * K1 * (1 - np.cos(2 * np.pi * j / n)) + 2 * K2 * (1 - np.cos(4 * np.pi * j / n))) / MASS)
    return K, M, lam


def _hz(lam):
    return np.sqrt(lam) / (2 * np.pi)


def test_low_memory_sturm_count_refactors_in_place(monkeypatch):
    import gyrofem.fem.solvers.factor as factor_module
    n = 3000
    A = _chain(n)
    lam = 2 - 2 * np.cos(np.arange(1, n + 1) * np.pi / (n + 1))
    monkeypatch.setattr(factor_module, "LOW_MEMORY_BYTES", 0)
    F = LDLFactor(A - 0.3 * sp.identity(n))
    B = np.random.default_rng(0).standard_normal((n, 3))
    X = F.solve(B)
    assert F.negative_eigenvalues_of(A - 1.7 * sp.identity(n)) == int(np.sum(lam < 1.7))
    assert np.array_equal(F.solve(B), X)                    # the shift's factor is restored exactly


def test_ldl_inertia_equals_the_exact_eigenvalue_count():
    n = 3000
    A = _chain(n)
    lam = 2 - 2 * np.cos(np.arange(1, n + 1) * np.pi / (n + 1))
    rng = np.random.default_rng(1)
    for sigma in (-0.5, 0.3, 1.7, 3.9):
        F = LDLFactor(A - sigma * sp.identity(n))
        assert F.inertia == (int(np.sum(lam < sigma)), 0, int(np.sum(lam > sigma)))
        B = rng.standard_normal((n, 5))                 # a block of right-hand sides, one call
        X = F.solve(B)
        assert np.abs((A - sigma * sp.identity(n)) @ X - B).max() < 1e-8
        np.testing.assert_allclose(F.solve(B[:, 2]), X[:, 2], rtol=0, atol=1e-12 * np.abs(X).max())
    # a second numerical factorization on the first one's symbolic analysis (the Sturm count at a
    # band edge next to the shift's factor): the same count, and the first factor still solves
    F = LDLFactor(A - 0.3 * sp.identity(n))
    for sigma in (1.7, 3.9, -0.5):
        assert F.negative_eigenvalues_of(A - sigma * sp.identity(n)) == int(np.sum(lam < sigma))
    X = F.solve(B)
    assert np.abs((A - 0.3 * sp.identity(n)) @ X - B).max() < 1e-8
    # the general entry point takes LDLᵀ for symmetric matrices and reports the same inertia
    assert SparseFactor(A - 1.7 * sp.identity(n)).inertia == (int(np.sum(lam < 1.7)), 0, int(np.sum(lam > 1.7)))
    # a non-symmetric matrix goes to LU (no inertia)
    assert SparseFactor(A + sp.diags(np.ones(n - 1), 1)).inertia is None


def test_hermitian_ldl_inertia_equals_the_exact_count_and_half_the_real_forms():
    """Complex Hermitian LDLᴴ (PARDISO type −4, 1×1 pivots): the inertia of H − σI is the closed-form
    count of the phased ring; the real form [[A, B], [−B, A]] of H = A − iB has each eigenvalue
    twice (its real LDLᵀ counts double); block solves and a sibling factorization."""
    n, theta = 2000, 0.3
    i = np.arange(n)
    S = sp.csr_matrix((np.ones(n), (i, (i + 1) % n)), shape=(n, n))
    H = (2 * sp.identity(n) - np.exp(1j * theta) * S - np.exp(-1j * theta) * S.T).tocsr()
    lam = 2 - 2 * np.cos(2 * np.pi * i / n + theta)
    rng = np.random.default_rng(2)
    B = rng.standard_normal((n, 4)) + 1j * rng.standard_normal((n, 4))
    for sigma in (-0.5, 0.3, 1.7, 3.9):
        A = (H - sigma * sp.identity(n)).tocsr()
        F = HermitianLDLFactor(A)
        assert F.perturbed_pivots == 0
        assert F.inertia == (int(np.sum(lam < sigma)), 0, int(np.sum(lam > sigma)))
        X = F.solve(B)
        assert np.abs(A @ X - B).max() < 1e-8 * np.abs(X).max()
        R = sp.bmat([[A.real, -A.imag], [A.imag, A.real]], format="csr")       # A − iB with B = −Im A
        assert LDLFactor(R).inertia == tuple(2 * c for c in F.inertia)
    F = HermitianLDLFactor((H - 0.3 * sp.identity(n)).tocsr())
    with F.sibling((H - 1.7 * sp.identity(n)).tocsr()) as G:
        assert G.perturbed_pivots == 0 and G.n_negative == int(np.sum(lam < 1.7))
    X = F.solve(B)
    assert np.abs((H - 0.3 * sp.identity(n)) @ X - B).max() < 1e-8 * np.abs(X).max()


def _plain_lanczos(K, M, v0, steps):
    """Textbook shift-invert Lanczos at σ = 0 (OP = K⁻¹M, M inner product, full
    reorthogonalization): Ritz values after ``steps`` steps (stops at an invariant subspace)."""
    F = LDLFactor(K)
    q = v0 / np.sqrt(v0 @ (M @ v0))
    Q = [q]
    T_alpha, T_beta = [], []
    for _ in range(steps):
        w = F.solve(M @ Q[-1])
        for qq in Q:                                          # full reorthogonalization (twice)
            w -= qq * (qq @ (M @ w))
        for qq in Q:
            w -= qq * (qq @ (M @ w))
        alpha = Q[-1] @ (M @ F.solve(M @ Q[-1]))
        T_alpha.append(alpha)
        beta = np.sqrt(max(w @ (M @ w), 0.0))
        if beta < 1e-10 * abs(alpha):
            break
        T_beta.append(beta)
        Q.append(w / beta)
    k = len(T_alpha)
    T = np.diag(T_alpha) + np.diag(T_beta[:k - 1], 1) + np.diag(T_beta[:k - 1], -1)
    theta = np.linalg.eigvalsh(T)
    return np.sort(1.0 / theta[theta > 0])


def test_symmetric_start_misses_pair_members_the_sturm_checked_solver_does_not():
    K, M, lam = _ring()
    cutoff = 0.5 * (_hz(lam[10]) + _hz(lam[11]))         # j = 0 and the pairs j = 1 … 5
    n_below = sturm_count(K, M, (2 * np.pi * cutoff) ** 2)
    assert n_below == 11 == int(np.sum(_hz(lam) < cutoff))
    # a uniform start (all ones) is the j = 0 mode itself: the Krylov space never leaves it
    ritz = _plain_lanczos(K, M, np.ones(N_RING), steps=40)
    assert int(np.sum(_hz(ritz) < cutoff)) == 1
    # a start symmetric about node 0 has no component on any sin jθ mode: exactly one member of
    # each degenerate pair is found (converged to 1e-13), the other is missed. The partners enter
    # only through round-off, after more steps (here from about 25 on): whether they are found
    # depends on the round-off, i.e. on the machine — the failure of the former superelement solve
    e0 = np.zeros(N_RING)
    e0[0] = 1.0
    ritz = _plain_lanczos(K, M, e0, steps=20)
    found = ritz[_hz(ritz) < cutoff]
    assert found.size == 6
    np.testing.assert_allclose(found, lam[[0, 1, 3, 5, 7, 9]], rtol=1e-9)
    # the Sturm-checked solve: all 11, every pair complete, counts recorded
    res = eigensolve(K, M, Below(cutoff))
    np.testing.assert_allclose(res.eigenvalues, lam[:11], rtol=1e-10)
    assert res.meta["found"] == 11 and res.meta["sturm_counts"] == [0, 11]
    # the same answer to the last digit on a second run (seeded start)
    again = eigensolve(K, M, Below(cutoff))
    assert np.array_equal(again.eigenvalues, res.eigenvalues)


def test_band_edges_never_cut_a_pair_and_say_so():
    K, M, lam = _ring()
    f_pair = _hz(lam[5])                                     # j = 3: lam[5] == lam[6]
    res = eigensolve(K, M, Band(0.5 * (_hz(lam[0]) + _hz(lam[1])), f_pair * (1 + 1e-9)))
    np.testing.assert_allclose(res.eigenvalues, lam[1:7], rtol=1e-10)
    assert res.meta["edges_moved"] and res.meta["band_hz"][1] > res.meta["band_hz_requested"][1]
    assert res.meta["sturm_counts"] == [1, 7]
    low = eigensolve(K, M, Lowest(4))                         # the 4th is half of the j = 2 pair
    np.testing.assert_allclose(low.eigenvalues, lam[:5], rtol=1e-10)
    near = eigensolve(K, M, Nearest(3, _hz(lam[7])))          # j = 4 pair and a neighbour pair
    assert near.eigenvalues.size in (4, 5) and np.any(np.isclose(near.eigenvalues, lam[7], rtol=1e-10))
    assert np.sum(np.isclose(near.eigenvalues, lam[7], rtol=1e-9)) == 2


def _ring_with_update():
    """The ring with a rank-2 stiffness update U C⁻¹ Uᵀ of the kind an open electrode net adds
    (U: the charge each unit nodal displacement puts on two "nets", supported on two arcs of the
    ring; C: their 2 × 2 capacitance, symmetric positive definite): it breaks the cyclic symmetry,
    so the pairs it couples to split. Returns K, M, the update and the updated stiffness formed
    explicitly (sparse: U is zero outside its arcs)."""
    from gyrofem.fem.solvers.eigen import LowRankUpdate
    K, M, _ = _ring()
    U = np.zeros((N_RING, 2))
    U[10:40, 0] = np.linspace(1.0, 2.0, 30)
    U[200:215, 1] = np.cos(np.linspace(0.0, 2.0, 15))
    U[30:40, 1] = 0.5                                   # the two nets overlap on one arc
    C = np.array([[2.0, 0.4], [0.4, 1.0]]) * 1e-5       # U C⁻¹ Uᵀ ~ 1e5–1e6: as strong as the springs
    Us = sp.csr_matrix(U)
    K_u = (K + Us @ sp.csr_matrix(np.linalg.inv(C)) @ Us.T).tocsr()
    return K, M, LowRankUpdate(U, C), K_u


def test_updated_stiffness_sturm_count_by_haynsworth_equals_a_direct_factorization():
    """neg(A + U C⁻¹ Uᵀ) = neg(A) + pos(C + Uᵀ A⁻¹ U) − r for A = K − σM nonsingular, C positive
    definite of size r. Derivation (fem.solvers.eigen's docstring): the bordered matrix
    B = [[A, U], [Uᵀ, −C]] has, by Haynsworth's inertia additivity over its two Schur complements,
    In(B) = In(−C) + In(A + U C⁻¹ Uᵀ) = In(A) + In(−C − Uᵀ A⁻¹ U), and neg(−C) = r. Independent
    references: the inertia of an LDLᵀ of the explicitly formed A + U C⁻¹ Uᵀ and the count of the
    dense generalized eigenvalues, at shifts below, between and above the split pairs (both
    signs of every term: pos(S) runs from 0 to r over these shifts)."""
    import scipy.linalg as sla

    from gyrofem.fem.solvers.eigen import ShiftInvert, shifted
    K, M, upd, K_u = _ring_with_update()
    lam_u = sla.eigh(K_u.toarray(), M.toarray(), eigvals_only=True)
    mids = 0.5 * (lam_u[:-1] + lam_u[1:])
    shifts = np.concatenate([[-0.5 * lam_u[0], 0.5 * lam_u[0]], mids[[0, 1, 2, 5, 10, 40, 200, 500, 700]]])
    seen_pos = set()
    for sigma in shifts:
        op = ShiftInvert(K, M, float(sigma), upd)
        direct = LDLFactor(shifted(K_u, M, float(sigma))).inertia[0]
        assert op.count_below == direct == int(np.sum(lam_u < sigma)), sigma
        A = shifted(K, M, float(sigma)).toarray()             # pos(C + Uᵀ A⁻¹ U), densely
        seen_pos.add(int(np.sum(np.linalg.eigvalsh(upd.C + upd.U.T @ np.linalg.solve(A, upd.U)) > 0)))
        # the Woodbury solve is the inverse of the formed matrix
        b = np.random.default_rng(1).standard_normal(N_RING)
        A_u = shifted(K_u, M, float(sigma))
        x = op.solve(b)
        assert np.abs(A_u @ x - b).max() <= 1e-9 * np.abs(b).max()
    assert seen_pos == {0, 1, 2}        # every case of the correction term met


def test_updated_pencil_eigenpairs_on_the_unupdated_factor_equal_a_direct_solve():
    """The eigen-solve of (K + U C⁻¹ Uᵀ, M) on the factor of K − σM (Woodbury shift-invert, the
    Haynsworth Sturm count) returns the dense generalized eigenvalues of the formed matrix, to
    1e-10 relative, with the count at each edge equal to the direct count."""
    import scipy.linalg as sla
    K, M, upd, K_u = _ring_with_update()
    lam_u = sla.eigh(K_u.toarray(), M.toarray(), eigvals_only=True)
    low = eigensolve(K, M, Lowest(12), update=upd)
    np.testing.assert_allclose(low.eigenvalues, lam_u[:low.eigenvalues.size], rtol=1e-10)
    assert low.eigenvalues.size >= 12
    f_lo, f_hi = _hz(lam_u[6]) * (1 - 1e-6), _hz(lam_u[17]) * (1 + 1e-6)
    band = eigensolve(K, M, Band(f_lo, f_hi), update=upd)
    lo, hi = (2 * np.pi * np.asarray(band.meta["band_hz"])) ** 2
    expected = lam_u[(lam_u >= lo) & (lam_u < hi)]
    np.testing.assert_allclose(band.eigenvalues, expected, rtol=1e-10)
    assert band.meta["sturm_counts"] == [int(np.sum(lam_u < lo)), int(np.sum(lam_u < hi))]


def test_pardiso_stays_on_one_thread_after_threadpoolctl_restores_mkl():
    """threadpoolctl limits and then restores "BLAS" threads around the shell assembly and the
    solves (fem.elements.shell.single_thread_blas); once MKL is loaded (by PARDISO) it is one of
    those libraries, and its restore is a thread-local mkl_set_num_threads_local(max threads) that
    overrides PARDISO's one-thread domain setting. Every PARDISO call must still run on one thread
    (the results' independence of the thread count; a slot-2 refactorization on 2 threads after
    that sequence crashed the process in tests/test_modes.py when run after this file)."""
    import ctypes

    from threadpoolctl import ThreadpoolController

    import gyrofem.fem.solvers.factor as factor_module
    lib = factor_module._mkl()
    n = 2000
    A = _chain(n)
    lam = 2 - 2 * np.cos(np.arange(1, n + 1) * np.pi / (n + 1))
    F = LDLFactor(A - 0.3 * sp.identity(n))                      # MKL loaded from here on
    controller = ThreadpoolController()                          # created after: it controls MKL
    with controller.limit(limits=1, user_api="blas"):
        pass
    # here (2 cores) PARDISO's domain now reports 2 threads: the restore undid the domain setting
    pardiso_threads = lambda: int(lib.MKL_Domain_Get_Max_Threads(ctypes.c_int(4)))  # noqa: E731
    with factor_module._one_pardiso_thread():     # what every PARDISO call runs inside
        assert pardiso_threads() == 1
    assert F.negative_eigenvalues_of(A - 1.7 * sp.identity(n)) == int(np.sum(lam < 1.7))
    X = F.solve(np.ones(n))
    assert np.abs((A - 0.3 * sp.identity(n)) @ X - 1).max() < 1e-8
