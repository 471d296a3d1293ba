"""The n = 2 pair as a 2×2 system in the electrode frame, and its first-order response to point
masses — the common ground of balancing, calibration and identification.

Frame and split vector
----------------------
Let φ₁, φ₂ be the M-normalised FE pair (ω₁ ≤ ω₂). The electrode frame (fem.reduction.two_mode's convention)
has coordinates q = (x, y): x the n-wave with radial antinode at 0° (primary sense), y the same
rotated by +90°/n. The lip Fourier coefficients (cos nθ, sin nθ) of the radial displacement of
φ₁, φ₂ (fem.reduction.two_mode.lip_fourier) give the 2×2 matrix F; its orthogonal polar factor U maps modal
to frame coordinates, q = U a. The pair's stiffness per unit modal mass in the frame is

    A = U Λ Uᵀ = ω̄² I − b R(2nθ_ω),   Λ = diag(ω₁², ω₂²),   b = (ω₂² − ω₁²)/2 ≥ 0,

R(φ) = [[cos φ, sin φ], [sin φ, −cos φ]], θ_ω the lower mode's radial antinode. The **split
vector** is P = b (cos 2nθ_ω, sin 2nθ_ω) = −(½(A₁₁ − A₂₂), A₁₂) [rad²/s²]; in hertz
P_Hz = P / (2π ω̄ₐ), ω̄ₐ = (ω₁ + ω₂)/2, so |P_Hz| = f₂ − f₁ (exactly). P = 0 ⇔ degenerate pair.

Point-mass sensitivity (first order, derived)
---------------------------------------------
A point mass m at a material point X adds the kinetic energy ½ m |u(X)|², u(X) = B r (B the
3 × ndof map from the solver DOFs to the displacement at X: fem.elements.shell.surface_point_map at a
node, or the quadratic lip-edge interpolation between nodes, composed with the model's constraint
map T). The global mass matrix becomes M + m BᵀB and the stiffness is unchanged. On the pair's
Ritz basis r = Φ a (Φ = [φ₁, φ₂], ΦᵀMΦ = I, ΦᵀKΦ = Λ) the 2×2 pencil is (Λ, I + m S) with

    S = (BΦ)ᵀ(BΦ),   S_ij = t_iᵀ t_j,   t_i = u_i(X) the displacement of mode i at X.

Its eigenvalues are those of the symmetric (I + mS)^(−½) Λ (I + mS)^(−½) = Λ − (m/2)(SΛ + ΛS)
+ O(m²), so dA/dm = −½ U (SΛ + ΛS) Uᵀ and dP/dm = −(½(dA₁₁ − dA₂₂), dA₁₂). For a degenerate
pair (Λ = ω̄²I) this is −ω̄² U S Uᵀ: the mode with the larger kinetic energy at X is lowered
more, the lower mode's antinode moves to X (Fox's result; dissertation §2.4.2). Coupling of the pair to
the other modes through m BᵀB is second order in m (mass ≪ modal mass) and is left out.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from gyrofem.fem.errors import GyrofemInputError


@dataclass(frozen=True)
class PairState:
    """One FE solve of a case reduced to its pair (see the module docstring)."""

    frequencies_hz: tuple           # (f1, f2)
    split_hz: float                 # f2 − f1
    mode_angle_deg: float           # lower mode's radial antinode, [0, 180/n)
    split_vector_hz: np.ndarray     # P_Hz (2,)
    mean_omega: float               # ω̄ₐ [rad/s]
    frame: np.ndarray               # U (2, 2): q = U a
    shapes: np.ndarray              # Φ (ndof, 2)
    lam: np.ndarray                 # (ω₁², ω₂²)
    n: int = 2


def split_vector(A: np.ndarray) -> np.ndarray:
    """P = −(½(A₁₁ − A₂₂), A₁₂) of a 2×2 frame matrix (units of A)."""
    return -np.array([0.5 * (A[0, 0] - A[1, 1]), A[0, 1]])


def polar_frame(F: np.ndarray) -> np.ndarray:
    """Orthogonal polar factor of the column-normalised lip-coefficient matrix F (2, 2)."""
    Fn = F / np.linalg.norm(F, axis=0)
    W, _, Vt = np.linalg.svd(Fn)
    return W @ Vt


def pair_state(model, modes, pair, n: int = 2) -> PairState:
    """PairState of a solved model (gyrofem.cli.modes.compute's ModeSet and PairResult)."""
    from gyrofem.fem.solvers.harmonic import mode_geometry
    from gyrofem.fem.reduction.two_mode import lip_fourier
    Phi = modes.shapes[:, list(pair.indices)]
    lam = (2 * np.pi * np.asarray(pair.frequencies_hz)) ** 2
    U = polar_frame(lip_fourier(Phi, mode_geometry(model), n))
    A = U @ np.diag(lam) @ U.T
    wbar = 0.5 * float(np.sum(np.sqrt(lam)))
    P = split_vector(A) / (2 * np.pi * wbar)
    return PairState(tuple(pair.frequencies_hz), float(pair.frequency_split_hz), float(pair.mode_angle_deg),
                     P, wbar, U, Phi, lam, n)


def solve_case(case, n_modes: int = 12, target_hz: float | None = None):
    """Mesh, assemble and solve ``case`` (nets shorted): (mesh, model, modes, pair, PairState).
    ``target_hz``: compute the modes nearest it (default: the lowest)."""
    from gyrofem import meshes
    from gyrofem.fem.assembly.assemble import assemble
    from gyrofem.fem.solvers.modal import modal_analysis
    mesh = meshes.build(case)
    model = assemble(mesh, case)
    modes, pair, _, note = modal_analysis(case, mesh, model, n_modes=n_modes, target_hz=target_hz)
    if pair is None:
        raise GyrofemInputError(f"{case.source}: no n = 2 pair found ({note})")
    return mesh, model, modes, pair, pair_state(model, modes, pair)


# ------------------------------------------------------------------------------ point maps
def _shell_rows(model) -> sp.csr_matrix:
    n_shell = int(model.info.n_shell_dofs)
    return model.T[:n_shell].tocsr()


def node_point_map(mesh, model, node: int, zeta: float = 0.0) -> sp.csr_matrix:
    """B (3 × ndof): displacement of mid + ζ(h/2)d at shell node ``node`` in the solver DOFs."""
    from gyrofem.fem.elements.shell import surface_point_map
    return (surface_point_map(mesh.shell, [int(node)], zeta) @ _shell_rows(model)).tocsr()


def lip_point_map(mesh, model, theta: float) -> sp.csr_matrix:
    """B (3 × ndof) of the mid-surface lip point at angle ``theta`` [rad], anywhere on the lip:
    the node there if there is one, else the quadratic interpolation u = Σ N_a(ξ) u_a along the
    lip edge containing θ (ξ from θ(ξ) = Σ N_a θ_a, the element's own parametrisation)."""
    edges = np.asarray(mesh.shell.edge_sets["lip_edge"])
    mid = mesh.shell.mid
    th = np.arctan2(mid[:, 1], mid[:, 0])
    Tm = model.info.shell_translation
    for e in edges:
        a0 = th[e[0]]
        d1 = (th[e[1]] - a0) % (2 * np.pi)
        dm = (th[e[2]] - a0) % (2 * np.pi)
        if d1 > np.pi:              # edge oriented clockwise: swap ends
            e = np.array([e[1], e[0], e[2]])
            a0 = th[e[0]]
            d1 = (th[e[1]] - a0) % (2 * np.pi)
            dm = (th[e[2]] - a0) % (2 * np.pi)
        t = (theta - a0) % (2 * np.pi)
        if t <= d1 + 1e-12:
            # θ(ξ) = N0 0 + N1 d1 + Nm dm, ξ ∈ [−1, 1]; N0 = ξ(ξ−1)/2, N1 = ξ(ξ+1)/2, Nm = 1 − ξ²
            c2 = 0.5 * d1 - dm
            c1 = 0.5 * d1
            c0 = dm - t
            if abs(c2) < 1e-14 * d1:
                xi = -c0 / c1
            else:
                roots = np.roots([c2, c1, c0])
                roots = roots[np.isreal(roots)].real
                xi = float(roots[np.argmin(np.abs(roots))])
            N = np.array([0.5 * xi * (xi - 1), 0.5 * xi * (xi + 1), 1 - xi * xi])
            rows = [Tm[3 * int(k):3 * int(k) + 3] for k in e]
            return sp.csr_matrix(sum(w * r for w, r in zip(N, rows)))
    raise GyrofemInputError(f"no lip edge contains θ = {np.degrees(theta):g}°")


def mass_sensitivity(state: PairState, B: sp.csr_matrix) -> tuple[np.ndarray, float]:
    """(dP_Hz/dm (2,) [Hz/kg], d f̄/dm [Hz/kg]) of a point mass whose displacement map is B."""
    t = B @ state.shapes                                  # (3, 2): t_i = u_i(X)
    return _pencil_sensitivity(state, t.T @ t)


def mass_matrix_sensitivity(state: PairState, D) -> tuple[np.ndarray, float]:
    """(dP_Hz/dm, d f̄/dm) of a mass change M + m D (D [1/1] per kg, solver DOFs; e.g. a removal
    footprint's M_F/m_F, fem.assembly.removal): the derivation above with S = Φᵀ D Φ in place of
    (BΦ)ᵀ(BΦ) (for D = BᵀB the two are the same)."""
    return _pencil_sensitivity(state, state.shapes.T @ (D @ state.shapes))


def _pencil_sensitivity(state: PairState, S: np.ndarray) -> tuple[np.ndarray, float]:
    L = np.diag(state.lam)
    dA = -0.5 * state.frame @ (S @ L + L @ S) @ state.frame.T
    dP = split_vector(dA) / (2 * np.pi * state.mean_omega)
    dmean = 0.5 * np.trace(dA) / (2 * state.mean_omega) / (2 * np.pi)
    return dP, float(dmean)


def predicted_pair(state: PairState, masses, maps) -> dict:
    """First-order pair after adding ``masses`` [kg] at the points of ``maps``: split, angle."""
    P = state.split_vector_hz.copy()
    for m, B in zip(masses, maps):
        P = P + m * mass_sensitivity(state, B)[0]
    return {"split_vector_hz": P, "split_hz": float(np.hypot(*P)),
            "mode_angle_deg": float(np.degrees(np.arctan2(P[1], P[0]) / (2 * state.n)) % (180.0 / state.n))}
