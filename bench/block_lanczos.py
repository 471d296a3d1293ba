"""Experiment (not product code): a block thick-restart shift-invert Lanczos against ARPACK.

    python bench/block_lanczos.py                        # clamped device, 56x20 (≈ 34k DOFs)
    python bench/block_lanczos.py --sizes 136x42 --blocks 4 8 --modes 20

Question it answers (the target: the whole Sturm-checked eigen-solve within 2.5× one factorization): ARPACK's
single-vector shift-invert Lanczos spends ~89 single-right-hand-side solves on the 20 lowest
modes, plus ≈ 3 products M·x per solve and its own BLAS-2 reorthogonalisation; a PARDISO solve
of an 8-column block costs ≈ 1/3.4 of 8 single solves at 149k DOFs. Does a block method reach
the same eigenpairs with few enough extra columns to be cheaper? Printed per size: ARPACK's
solves and seconds (the product's ``_lanczos``, same k and tolerance), and per block size the
columns solved, the restarts, the seconds and the largest relative difference of the converged
eigenvalues from ARPACK's. Wall and CPU seconds (the machine may be shared).

Method (one statement; K, M symmetric, M positive semi-definite, OP = (K − σM)⁻¹M is
M-self-adjoint): basis Q M-orthonormal, with MQ = M Q kept, so that each column costs one M
product and one solve (in blocks). For the newest block X: W_X = OP M X, its projection
C = Qᵀ M W_X (new columns of T = Qᵀ M OP M Q, symmetric) and its remainder E = W_X − Q C
(twice, for round-off): OP M Q = Q T + E e_Xᵀ (the block Lanczos relation), so the eigenpairs
(μ, z) of T give Ritz values λ = σ + 1/μ, vectors y = Q z and residuals OP M y − μ y = E z_X
(z_X: z's entries on the newest block), ρ = ‖E z_X‖_M / |μ| from the b × b Gram matrix of E
(ARPACK's relative criterion). The next block is E M-orthonormalised. When the basis is full
(``max_dim``), thick restart: keep the ``keep`` Ritz vectors of largest |μ| (Q Z, MQ Z,
T = diag(μ)); their residuals are still in span(E), so the next block is the same. Stops when the ``want`` dominant
Ritz pairs have ρ ≤ ``tol``.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def _clock():
    return time.perf_counter(), time.process_time()


def _since(t):
    w, c = _clock()
    return round(w - t[0], 3), round(c - t[1], 3)


def _m_orthonormal(X, MX, Q, MQ, drop=1e-10, top=None):
    """X against the M-orthonormal Q (twice), then M-orthonormal (at most ``top`` directions,
    the largest); MX transformed alongside."""
    for _ in range(2):
        C = MQ.T @ X
        X = X - Q @ C
        MX = MX - MQ @ C
    g, V = np.linalg.eigh(X.T @ MX)
    keep = g > drop ** 2 * max(float(g.max()), 1e-300)
    if top is not None:
        keep[: max(0, g.size - top)] = False          # eigh: ascending
    T = V[:, keep] / np.sqrt(g[keep])
    return X @ T, MX @ T


def block_lanczos(solve, M, sigma, want, block, rng, tol=1e-10, max_dim=None, keep=None, max_columns=2000):
    """Thick-restart block shift-invert Lanczos (module docstring). Returns (λ ascending of the
    converged of the ``want`` dominant, columns solved, restarts, largest ρ of the ``want``)."""
    n = M.shape[0]
    max_dim = int(max_dim or max(2 * want, want + 3 * block))
    keep = int(keep or want + block)
    cap = max_dim + block
    Qa, MQa = np.empty((n, cap), order="F"), np.empty((n, cap), order="F")   # no copies per block
    m = 0
    X = rng.standard_normal((n, block))
    X, MX = _m_orthonormal(X, M @ X, Qa[:, :0], MQa[:, :0])
    T = np.zeros((0, 0))
    columns, restarts = 0, 0
    while True:
        WX = solve(MX)
        columns += X.shape[1]
        b = X.shape[1]
        Qa[:, m:m + b], MQa[:, m:m + b] = X, MX
        m += b
        Q, MQ = Qa[:, :m], MQa[:, :m]
        C = MQ.T @ WX                                   # T's new columns: Qᵀ M OP M X
        E = WX - Q @ C
        C2 = MQ.T @ E                                   # second pass (round-off)
        E = E - Q @ C2
        C = C + C2
        T = np.block([[T, C[: m - b]], [C[: m - b].T, 0.5 * (C[m - b:] + C[m - b:].T)]]) if T.size else \
            0.5 * (C + C.T)
        ME = M @ E
        full = m + block > max_dim
        if full or columns >= max_columns:
            mu, Z = np.linalg.eigh(T)
            order = np.argsort(-np.abs(mu), kind="stable")
            mu, Z = mu[order], Z[:, order]
            G = E.T @ ME                                 # ρ_z = ‖E z_X‖_M / |μ|: the residual lies in span(E)
            zX = Z[m - b:, :want]
            rho = np.sqrt(np.abs(np.einsum("ij,ij->j", zX, G @ zX))) / np.abs(mu[:want])
            if rho.max() <= tol or columns >= max_columns:
                lam = sigma + 1.0 / mu[:want]
                return np.sort(lam[rho <= tol]), columns, restarts, float(rho.max())
            Zk = Z[:, :keep]
            Qa[:, :keep], MQa[:, :keep] = Q @ Zk, MQ @ Zk
            m = keep
            Q, MQ, T = Qa[:, :m], MQa[:, :m], np.diag(mu[:keep])
            restarts += 1
        # the next block: E M-orthonormalised (it is M-orthogonal to span(Q) already; once more
        # against the compressed Q for round-off). After a restart the kept Ritz vectors' residuals
        # E z_X lie in span(E), so this is the Krylov–Schur continuation too.
        X, MX = _m_orthonormal(E, ME, Q, MQ)
        if not X.shape[1]:
            mu = np.linalg.eigvalsh(T)
            return np.sort(sigma + 1.0 / mu[np.argsort(-np.abs(mu))[:want]]), columns, restarts, 0.0


def one(case_path, size, n_modes, blocks, tol, max_dims=(None,)):
    os.environ.setdefault("GYROFEM_QUIET", "1")
    from gyrofem import meshes
    from gyrofem.fem.assembly.assemble import assemble
    from gyrofem.fem.case import load_case
    from gyrofem.fem.elements.shell import single_thread_blas
    from gyrofem.fem.solvers import eigen
    nc, na = (int(v) for v in size.split("x"))
    case = load_case(case_path)
    case = dataclasses.replace(case, mesh=dataclasses.replace(case.mesh, n_circumferential=nc, n_axial=na))
    model = assemble(meshes.build(case), case)
    K, M = model.K.tocsr(), model.M.tocsr()
    sigma = eigen.default_shift(K, M)
    t = _clock()
    op = eigen.ShiftInvert(K, M, sigma)
    out = {"mesh": size, "ndof": int(model.ndof), "factor_s": _since(t)}
    guard = max(4, int(np.ceil(0.2 * n_modes)))
    want = n_modes + guard                        # what eigensolve asks ARPACK for
    calls = [0]

    def counted(x):
        calls[0] += 1
        return op.solve(x)

    class Op:                                     # the product's _lanczos on a counted operator
        shape, dtype = op.shape, op.dtype
        sigma = op.sigma
        solve = staticmethod(counted)
    with single_thread_blas():
        t = _clock()
        lam_a, _ = eigen._lanczos(Op, M, want, np.random.default_rng(0), 1e-12)
        out["arpack"] = {"k": want, "solves": calls[0], "seconds": _since(t)}
        lam_a = np.sort(lam_a)
        for b, md in ((b, md) for b in blocks for md in max_dims):
            t = _clock()
            lam_b, cols, restarts, rho = block_lanczos(op.solve, M, sigma, want, b, np.random.default_rng(0), tol=tol,
                                                       max_dim=md)
            m = min(lam_b.size, lam_a.size)
            out[f"block{b}" + (f"_dim{md}" if md else "")] = {"columns": cols, "restarts": restarts, "seconds": _since(t), "converged": int(lam_b.size),
                                "max_residual": rho,
                                "max_rel_diff_vs_arpack": float(np.abs(lam_b[:m] / lam_a[:m] - 1).max()) if m else None}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default=str(ROOT / "cases" / "reference_vcg_clamped.toml"))
    ap.add_argument("--sizes", nargs="*", default=["56x20"])
    ap.add_argument("--modes", type=int, default=20)
    ap.add_argument("--blocks", nargs="*", type=int, default=[4, 8])
    ap.add_argument("--tol", type=float, default=1e-10)
    ap.add_argument("--max-dims", nargs="*", type=int, default=[0],
                    help="basis sizes before a thick restart (0: max(2 want, want + 3 block))")
    ap.add_argument("--one", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.one:
        print(json.dumps(one(args.case, args.sizes[0], args.modes, args.blocks, args.tol,
                             [d or None for d in args.max_dims])))
        return 0
    for size in args.sizes:
        cmd = [sys.executable, __file__, "--one", "--case", args.case, "--sizes", size, "--modes", str(args.modes),
               "--tol", str(args.tol), "--blocks", *map(str, args.blocks), "--max-dims", *map(str, args.max_dims)]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        print(proc.stdout.strip() if proc.returncode == 0 else {"mesh": size, "error": proc.stderr.strip().splitlines()[-1:]},
              flush=True)
    print(f"load average: {os.getloadavg()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
