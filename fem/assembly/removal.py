"""Material removal from the shell elements around a site (trimming by removal, M stays definite).

Model
-----
A removal of mass r [kg] at a wall node X takes material uniformly from the *footprint* F of X:
the shell elements that contain the node (the two lip-row elements beside a lip node; four
elements at an interior wall node). With m_F the footprint's mass and α = r/m_F the fraction
removed, the footprint's density becomes (1 − α)ρ, so its consistent mass and Coriolis matrices
scale by (1 − α):

    M(r) = M − α M_F,   G(r) = G − α G_F,   α = r / m_F,   m_F = e_xᵀ M_F e_x

(M_F, G_F the footprint's elements assembled alone; e_x a unit rigid translation, so m_F is the
footprint's total mass). Several removals add their α per
element; each element's total α must stay below 1 (no more material can be taken than is there).

Definiteness (derived): the assembled M = (M − M_F) + M_F with both parts positive semidefinite
(sums of element mass matrices), hence M − αM_F = (1 − α)M + α(M − M_F) ⪰ (1 − α)M ≻ 0 for
α < 1: the pencil (M(r), M) has its eigenvalues in [1 − α, 1]. A negative point mass −r BᵀB
instead turns M indefinite once r > 1/λ_max(B M⁻¹ Bᵀ) (≈ 0.1 mg per lip node on the reference
meshes), which is why removal is modelled here and not by negative point masses.

Stiffness: kept. The removed material's strain energy is neglected, exactly as a point mass's
stiffness is; the model is the first-order kinetic-energy effect of taking mass away (the balance
design and the FE re-solves use the same M(r), so the trim is exact for this model). The neglected
term would change ω² of a mode φ by −α φᵀK_Fφ against the kept +α ω² φᵀM_Fφ (the mass term);
for the n = 2 pair at a lip footprint of the clamped reference device (coarse mesh) the ratio
φᵀK_Fφ / (ω² φᵀM_Fφ) is 0.08–0.10: a removal that took the footprint's stiffness away in
proportion to its mass would change the result by ≈ 10 % (≈ 30 % for a thinning, bending ∝ h³).

Footprint and mesh: the footprint is the mesh's elements at the site, so the removed material's
extent follows the mesh; as the mesh is refined the footprint shrinks towards the site (the
negative point mass's limit) and so does the largest removal it admits, m_F; M stays definite for
every r < m_F.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import scipy.sparse as sp

from gyrofem.fem.errors import GyrofemInputError


@dataclasses.dataclass(frozen=True)
class Footprint:
    node: int
    elements: np.ndarray        # shell element indices
    M: sp.csr_matrix            # footprint mass matrix (shell DOFs)
    G: sp.csr_matrix            # footprint Coriolis matrix per unit Ω (shell DOFs)
    mass: float                 # m_F [kg]


def footprint_elements(shell_mesh, node: int) -> np.ndarray:
    """Indices of the shell elements that contain ``node``."""
    els = np.flatnonzero(np.any(np.asarray(shell_mesh.elements) == int(node), axis=1))
    if els.size == 0:
        raise GyrofemInputError(f"material removal: shell node {node} belongs to no element")
    return els


def footprint(shell_mesh, material, node: int) -> Footprint:
    """The footprint of a removal at ``node`` with its matrices (see the module docstring)."""
    from gyrofem.fem.elements.shell import DOFS_PER_NODE, assemble_shell
    els = footprint_elements(shell_mesh, node)
    sub = dataclasses.replace(shell_mesh, elements=np.asarray(shell_mesh.elements)[els])
    sh = assemble_shell(sub, material)
    q = np.zeros(sh.M.shape[0])
    q[0::DOFS_PER_NODE] = 1.0           # unit x translation of every node (DOF 0 = mid-surface u_x)
    mass = float(q @ (sh.M @ q))
    return Footprint(int(node), els, sh.M.tocsr(), sh.G.tocsr(), mass)


def removal_matrices(shell_mesh, material, removals, where: str = "imperfections.point_masses"):
    """(ΔM, ΔG, footprints) of ``removals`` = [(index, r [kg] ≥ 0, node), ...] in shell DOFs:
    ΔM = −Σ α_i M_F,i (module docstring). One-line error naming the entry when an element would
    lose more than its mass."""
    ndof = None
    dM = dG = None
    alpha_e: dict = {}
    fps = []
    for index, r, node in removals:
        if r < 0:
            raise GyrofemInputError(f"{where}[{index}]: a removal takes mass away (r ≥ 0), got {r:g} kg")
        fp = footprint(shell_mesh, material, node)
        fps.append(fp)
        a = r / fp.mass
        for e in fp.elements.tolist():
            alpha_e[e] = alpha_e.get(e, 0.0) + a
            if alpha_e[e] >= 1.0:
                raise GyrofemInputError(
                    f"{where}[{index}]: removing {r:g} kg leaves shell element {e} no material (the footprint "
                    f"of the site, {fp.elements.size} elements, holds {fp.mass:.4g} kg; overlapping removals add)")
        if ndof is None:
            ndof = fp.M.shape[0]
            dM = sp.csr_matrix((ndof, ndof))
            dG = sp.csr_matrix((ndof, ndof))
        dM = dM - a * fp.M
        dG = dG - a * fp.G
    return dM, dG, tuple(fps)
