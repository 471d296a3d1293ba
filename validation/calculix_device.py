"""Independent 3-D cross-check of a device on its base: a CalculiX (ccx) C3D20R model.

    python -m gyrofem.validation.calculix_device --study --json OUT        # the convergence study
    python -m gyrofem.validation.calculix_device [CASE.toml] [--levels 1,1.5] [--circumferential 80]
                                                 [--workdir DIR] [--json OUT] [--foot] [--full]

Question: the product models the wall as a shell (MITC9) tied by a rigid three-point fibre to a
hexahedron27 base. How far is that from 3-D elasticity of the same geometry? This module writes
the WHOLE device as 3-D solids for CalculiX, runs ccx, reads the frequencies and classifies the
modes, on a family of meshes refined in every direction, and extrapolates the limit.

Model (ceramics short-circuited: no electric field, stiffness c^E)
-------------------------------------------------------------------
3-D linear elasticity, σ = c ε, kinetic energy ½∫ρ|u̇|²dV, CalculiX's 20-node serendipity
hexahedra with reduced (2×2×2) integration (C3D20R), consistent mass, ``*FREQUENCY`` (ARPACK,
shift-invert). SI units throughout (m, kg, s, Pa, Hz).

* Wall (steel): solid hexahedra through the thickness, ``wall_layers`` layers; x(ξ, η, ζ) =
  mid + (ζ/2)(top − bottom) at the quad9 wall nodes of the product's mesher (the flats'
  planar outer faces and the round inner surface are the mesher's surface points).
* Plates (PZT-5A, case material data): the product's plate lattice (boxes on the flats: the
  flat's outer face points of the wall nodes under the plate, extruded along the flat's normal),
  hexahedron27 → its 20 serendipity nodes. Stiffness c^E = (s^E)⁻¹ of the case's strain-charge
  data (``short_circuit_stiffness``; checked against the closed form of a transversely isotropic
  compliance in tests/test_calculix_device.py), written as ``*ELASTIC, TYPE=ANISO`` in a local
  frame per plate (``*ORIENTATION``: local 1 = e_θ of the plate centre, 2 = e_z, 3 = e_θ × e_z =
  the flat's outward normal = the poling axis; c^E is transversely isotropic about 3, so the
  in-plane axes and the poling sign do not matter).
* Base disk r ≤ R_o (the wall's outer radius), z ∈ [−t_d, 0], and stem r ≤ r_s, z ∈ [−t_d − L_s,
  −t_d] (steel): meshed HERE (``base_section``), not by the product's base mesher: an O-grid
  cross-section (a square block of (N/4)² elements on the axis, its corners at 45°, 135°, …,
  4-fold symmetric with mirror planes x = 0 and y = 0, blended to the circle r_c; rings
  r_c → r_s graded toward the stem radius; rings r_s → R_i graded toward both the stem radius
  and the wall; the wall ring R_i → R_o with the wall's own through-thickness
  layers), N elements around on the wall foot's θ lattice; z layers graded toward the stem/disk
  corner (z = −t_d), the junction (z = 0) and the clamp. Grading is a fixed map of a uniform
  parameter (``graded``), so the refinement levels are one self-similar mesh family.
* Junction: conforming. Every part's 20 nodes per element are generated from coordinates and
  coincident nodes (within 1e-9 of the model size) are merged, so the wall's foot shares its
  nodes with the disk's top face, and the plates' bonded faces share theirs with the flats.
  No *TIE, no MPC: one continuum.
* Support: every node of the stem's far face z = −t_d − L_s clamped (u = 0), as the product's
  "clamp" face set; ``foot=True`` instead drops the base and clamps the wall's foot face z = 0
  (the wall's solid-vs-shell difference without the base and junction).

Shared with the product: the case reader (``fem.case``), the material constants, and the wall and
plate geometry (``meshes.resonator.build``: the wall's quad9 node points and the plates' node
lattice). Not shared: the element formulation and the eigen solver (CalculiX's), the solid wall,
the base mesh and the junction (conforming solid, here).

Quarter models (the default): the mesh is mirror symmetric about y = 0 and x = 0 (the plates
sit at 0°, 45°, …), so each mode is symmetric (S) or antisymmetric (A) about each plane. The
quadrant x, y ≥ 0 with the mirror conditions (S: normal displacement zero on the plane, A: the
in-plane ones) gives the modes of one class exactly: SS holds cos 2θ, AA sin 2θ and torsion,
SA the rocking pair's cos θ member (``quarter``, ``analyse_quarters``); three quadrant runs cost
about a sixth of the whole model's CPU (measured: the same frequencies to the printed 0.01 Hz).

Modes are classified from the wall's mid-surface displacements (``classify``): the circumferential
harmonic content of (u_r, u_θ, u_z) of the wall's nodes; the dominant harmonic is n; n = 0 with
u_θ dominant is torsion. Pairs (n ≥ 1) are reported by their mean; the square centre block makes
the base only 4-fold symmetric, so the n = 2 pair may split by a little (reported).

Limit: with refinement levels s (element counts ∝ s in every direction but θ; the θ correction
from a 96-around run at one level is added), the frequencies decrease toward the limit. The
Richardson fit f(s) = f∞ + C s^−p through the three finest levels (``richardson``) is reported,
but on the reference device the fitted p is not stable between level triples, so the limit is
bracketed (``bracket``): above by the finest level, below by its extrapolation at the slowest
possible order P_MIN = 2λ = 1.09 of the free 270° corners; the midpoint ± half the interval.
"""
from __future__ import annotations

import dataclasses
import json
import math
import os
import re
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gyrofem.meshes.lattice import HEX27_OFFSETS, QUAD9_OFFSETS

#: the 20 serendipity nodes of a hexahedron27 lattice in CalculiX C3D20 order (corners, bottom
#: edges, top edges, vertical edges) — the first 20 of the VTK hexahedron27 order
HEX20_OFFSETS = HEX27_OFFSETS[:20]


# ---------------------------------------------------------------------------------------------
# Mesh densities
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Density:
    """Element counts of one mesh of the family (level s multiplies every count).

    Wall: ``n_circumferential`` / ``n_axial`` targets of the product's mesher, ``wall_layers``
    through the thickness; plates ``plate_layers``; base: ``blend`` (square block → r_c),
    ``stem_rings`` (r_c → r_s), ``disk_rings`` (r_s → R_i), ``stem_layers``, ``disk_layers``.
    """
    n_circumferential: int = 40
    n_axial: int = 12
    wall_layers: int = 2
    plate_layers: int = 1
    blend: int = 1
    stem_rings: int = 2
    disk_rings: int = 4
    stem_layers: int = 2
    disk_layers: int = 6
    foot_rows: int = 1

    @classmethod
    def level(cls, s: float, n_circumferential: int = 40, foot_rows: float = 0.0) -> "Density":
        """Every count of the default multiplied by ``s`` (rounded half to even), except the
        wall's circumferential target, given apart (the product's mesher puts 6·8 elements
        between the flats' and plates' edges, so the reference device only takes 48 or 96
        elements around: targets ≤ 40 and 48–80; the θ direction cannot follow s), and the foot
        row split, round(foot_rows·s) rows (0: not split)."""
        base = cls()
        counts = {f.name: max(1, int(round(getattr(base, f.name) * s))) for f in dataclasses.fields(cls)}
        counts["n_circumferential"] = int(n_circumferential)
        counts["foot_rows"] = max(1, int(round(foot_rows * s)))
        return cls(**counts)


#: grading exponent q of ``graded`` (element size at a graded end ∝ (1/n)^q)
GRADING = 1.8
#: square block corner radius and blend circle, fractions of the stem radius
SQUARE_RADIUS = 0.5
BLEND_RADIUS = 0.75


def graded(n: int, toward: str, q: float = GRADING) -> np.ndarray:
    """2n + 1 node levels x ∈ [0, 1] of n elements: x = g(s) at s = k/n, mid-nodes at the
    midpoints of their elements (straight sides). g(s) = s^q ("start": fine at x = 0),
    1 − (1 − s)^q ("end"), s^q/(s^q + (1 − s)^q) ("both"), s ("none")."""
    s = np.arange(n + 1) / n
    if toward == "start":
        x = s ** q
    elif toward == "end":
        x = 1.0 - (1.0 - s) ** q
    elif toward == "both":
        x = s ** q / (s ** q + (1.0 - s) ** q)
    elif toward == "none":
        x = s
    else:
        raise ValueError(f"graded: toward = {toward!r}")
    out = np.empty(2 * n + 1)
    out[0::2] = x
    out[1::2] = 0.5 * (x[:-1] + x[1:])
    return out


# ---------------------------------------------------------------------------------------------
# Materials
# ---------------------------------------------------------------------------------------------

def short_circuit_stiffness(material) -> np.ndarray:
    """c^E = (s^E)⁻¹ (6×6, Voigt order 11, 22, 33, 23, 13, 12, engineering shear strains) [Pa]
    of a piezoelectric material's published strain-charge data (E = 0: electrodes shorted)."""
    data = material.strain_charge
    if data is None:
        return np.asarray(material.stiffness, float)
    c = np.linalg.inv(data.compliance())
    return 0.5 * (c + c.T)


#: CalculiX *ELASTIC, TYPE=ANISO order of the 21 constants D_ijkl, as Voigt index pairs
#: (11→0, 22→1, 33→2, 23→3, 13→4, 12→5)
_ANISO_ORDER = [(0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2), (0, 5), (1, 5), (2, 5), (5, 5),
                (0, 4), (1, 4), (2, 4), (4, 5), (4, 4), (0, 3), (1, 3), (2, 3), (3, 5), (3, 4), (3, 3)]


def aniso_constants(c: np.ndarray) -> list[float]:
    """The 21 CalculiX constants D1111, D1122, D2222, D1133, D2233, D3333, D1112, D2212, D3312,
    D1212, D1113, D2213, D3313, D1213, D1313, D1123, D2223, D3323, D1223, D1323, D2323 of a Voigt
    stiffness (D_ijkl = c_IJ: tensor shear components equal the engineering-strain Voigt ones)."""
    return [float(c[i, j]) for i, j in _ANISO_ORDER]


def stiffness_from_aniso(d: list[float]) -> np.ndarray:
    """Inverse of ``aniso_constants`` (a symmetric 6×6 Voigt stiffness)."""
    c = np.zeros((6, 6))
    for (i, j), v in zip(_ANISO_ORDER, d):
        c[i, j] = c[j, i] = v
    return c


# ---------------------------------------------------------------------------------------------
# Geometry
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class SolidModel:
    """The device as 20-node hexahedra: ``points`` (P, 3) [m], ``elements`` (E, 20) 0-based in
    C3D20 order, ``element_sets`` name → element indices ("WALL", "PLATE1".., "DISK", "STEM"),
    ``materials`` set name → material name, ``orientations`` set name → (a, b) local-axis points,
    ``clamp`` node indices, ``wall_mid`` node indices of the wall's mid-surface (ζ = 0) nodes."""
    points: np.ndarray
    elements: np.ndarray
    element_sets: dict
    materials: dict
    orientations: dict
    clamp: np.ndarray
    wall_mid: np.ndarray
    meta: dict
    symmetry: dict = dataclasses.field(default_factory=dict)   # set name -> (node indices, fixed dofs 1..3)

    @property
    def n_dofs(self) -> int:
        """Unconstrained displacement DOFs minus the clamped ones."""
        return 3 * (len(self.points) - len(self.clamp))


def _case_at(case, d: Density):
    # foot_stub_layers = 0: the product's wall stub is a model of this very junction; here the
    # wall is solid through its whole height anyway, extruded from the shell wall standing on z = 0
    mesh = dataclasses.replace(case.mesh, n_circumferential=d.n_circumferential, n_axial=d.n_axial,
                               ceramic_thickness_elements=d.plate_layers, foot_stub_layers=0)
    base = dataclasses.replace(case.base, model="solid") if case.base is not None else None
    return dataclasses.replace(case, mesh=mesh, base=base)


def _wall_hex(shell, layers: int, foot_rows: int = 1):
    """(E·layers, 20, 3) coordinates of the wall's hexahedra and (E·layers, 20) lattice tags
    (-1 except the mid-surface level, which holds the shell node id, or 0 in a split foot row).

    ``foot_rows`` > 1 splits the wall's lowest element row (it stands on the base: the inner
    corner of the junction is a reentrant edge) into that many rows graded toward z = 0
    (``graded(·, "start")``): the row is a plain cylinder (below every flat), so the new nodes are
    its own points moved along z, exactly on the geometry."""
    zeta = -1.0 + np.arange(2 * layers + 1) / layers
    mid, half = shell.mid, 0.5 * (shell.top - shell.bottom)
    el = shell.elements
    lat = np.empty((len(el), 3, 3), dtype=np.int64)
    for k, (a, b) in enumerate(QUAD9_OFFSETS):
        lat[:, a, b] = el[:, k]
    zmin = mid[el][..., 2].min(axis=1)
    scale = float(np.abs(mid).max())
    split = (np.abs(zmin) < 1e-9 * scale) if foot_rows > 1 else np.zeros(len(el), bool)
    hexes, tags = [], []
    for layer in range(layers):
        keep = ~split
        ids = np.stack([lat[keep][:, a, b] for a, b, c in HEX20_OFFSETS], axis=1)          # (E, 20)
        lev = 2 * layer + HEX20_OFFSETS[:, 2]
        z = zeta[lev]
        hexes.append(mid[ids] + z[None, :, None] * half[ids])
        tags.append(np.where(np.isclose(z, 0.0)[None, :], ids, -1))
    if split.any():
        L = lat[split]
        Z = mid[L][..., 2]                                     # (E, 3, 3)
        axial_a = np.abs(Z[:, 2, 0] - Z[:, 0, 0]) > np.abs(Z[:, 0, 2] - Z[:, 0, 0])
        L = np.where(axial_a[:, None, None], L.transpose(0, 2, 1), L)     # axis 1 (b) along z
        Z = mid[L][..., 2]
        down = Z[:, 0, 2] < Z[:, 0, 0]
        L = np.where(down[:, None, None], L[:, :, ::-1], L)                # b = 0 at the foot
        Z = mid[L][..., 2]
        xy = mid[L][..., :2]
        if np.abs(xy - xy[:, :, :1]).max() > 1e-9 * scale or np.abs(Z[:, :, 0]).max() > 1e-9 * scale:
            raise ValueError("calculix_device: the wall's foot row is not a plain cylinder; cannot split it")
        z1 = Z[:, 0, 2]
        g = graded(foot_rows, "start")
        for layer in range(layers):
            for row in range(foot_rows):
                base = np.stack([L[:, a, 0] for a, b, c in HEX20_OFFSETS], axis=1)         # (E, 20) nodes at z = 0
                zl = zeta[2 * layer + HEX20_OFFSETS[:, 2]]
                P = mid[base] + zl[None, :, None] * half[base]
                P[..., 2] = z1[:, None] * g[2 * row + HEX20_OFFSETS[:, 1]][None, :]
                hexes.append(P)
                tags.append(np.where(np.isclose(zl, 0.0)[None, :], 0, -1).repeat(len(L), axis=0))
    return np.concatenate(hexes), np.concatenate(tags)


def _foot_ring(shell):
    """The wall foot's quadratic θ lattice: (2N,) node ids ordered counter-clockwise starting at
    an element corner, and a flag of corner nodes."""
    foot = np.asarray(shell.node_sets["base_edge"], dtype=np.int64)
    theta = np.arctan2(shell.mid[foot, 1], shell.mid[foot, 0])
    foot = foot[np.argsort(theta)]
    corners = np.zeros(len(shell.top), dtype=bool)
    corners[shell.elements[:, :4].ravel()] = True
    start = int(np.flatnonzero(corners[foot])[0])
    foot = np.roll(foot, -start)
    return foot, corners[foot]


def base_section(case, shell, d: Density):
    """Quad9 cross-section of the base as coordinates (E, 9, 2) and a stem flag per element.

    Lattice: ring levels i = 0..I (2 per element) × the foot's 2N angles φ_j; level 0 is the
    boundary of the square block (corners at radius SQUARE_RADIUS·r_s on four foot corner angles
    N/4 elements apart), blended to the circle r_c = BLEND_RADIUS·r_s, circles to r_s and R_i,
    and the wall ring R_i → R_o at the wall's through-thickness levels of the foot nodes.
    """
    foot, is_corner = _foot_ring(shell)
    n2 = len(foot)
    N = n2 // 2
    if N % 8:
        raise ValueError(f"base_section: the wall has {N} elements around; the square block needs a multiple of 8")
    if not is_corner[0::2].all():
        raise ValueError("base_section: the foot lattice does not alternate corner and mid nodes")
    m = N // 4
    # the square's corners on the foot's corner nodes nearest 45°, 135°, ...: its mid-lines are
    # then element edges on the planes x = 0 and y = 0 (the quarter models' mirror planes)
    theta = np.arctan2(shell.mid[foot, 1], shell.mid[foot, 0])
    j0 = int(np.argmin(np.abs(np.angle(np.exp(1j * (theta - np.pi / 4))))))
    if j0 % 2:
        raise ValueError("base_section: the foot has no element corner at 45°")
    foot = np.roll(foot, -j0)
    phi = np.unwrap(np.arctan2(shell.mid[foot, 1], shell.mid[foot, 0]))
    u = np.stack([np.cos(phi), np.sin(phi)], axis=1)                     # (2N, 2)
    rs = case.base.stem_radius
    ri = float(np.linalg.norm(shell.bottom[foot, :2], axis=1).min())
    a = SQUARE_RADIUS * rs
    C = a * u[[0, 2 * m, 4 * m, 6 * m]]                                  # square corners (ccw)
    sq_boundary = np.empty((n2, 2))
    for k in range(4):
        c0, c1 = C[k], C[(k + 1) % 4]
        D = c1 - c0
        j = np.arange(2 * m * k, 2 * m * (k + 1))
        cr = lambda p, q: p[..., 0] * q[..., 1] - p[..., 1] * q[..., 0]   # noqa: E731
        t = -cr(c0[None, :], u[j]) / cr(D[None, :], u[j])
        sq_boundary[j] = c0 + t[:, None] * D
    # square block lattice (2m+1)², Coons patch of its boundary
    M = 2 * m
    idx = np.arange(M + 1)
    south = sq_boundary[idx % n2]                                          # a = 0..M, b = 0
    east = sq_boundary[(M + idx) % n2]                                     # a = M, b = 0..M
    north = sq_boundary[(2 * M + (M - idx)) % n2]                          # a = 0..M, b = M
    west = sq_boundary[(3 * M + (M - idx)) % n2]                           # a = 0, b = 0..M
    s_ = idx / M
    U, V = np.meshgrid(s_, s_, indexing="ij")
    U, V = U[..., None], V[..., None]
    sq = ((1 - V) * south[:, None] + V * north[:, None] + (1 - U) * west[None, :] + U * east[None, :]
          - ((1 - U) * (1 - V) * south[0] + U * (1 - V) * south[M] + U * V * north[M] + (1 - U) * V * north[0]))
    quads = [_quads_of(sq, periodic=False)]
    stem = [np.ones(len(quads[0]), bool)]
    # rings
    rc = BLEND_RADIUS * rs
    levels = []
    for sb in graded(d.blend, "none"):
        levels.append((1 - sb) * sq_boundary + sb * rc * u)
    n_stem_levels = None
    for x in graded(d.stem_rings, "end")[1:]:
        levels.append((rc + x * (rs - rc)) * u)
    n_stem_levels = len(levels)
    for x in graded(d.disk_rings, "both")[1:]:
        levels.append((rs + x * (ri - rs)) * u)
    levels[-1] = shell.bottom[foot, :2]
    zeta = -1.0 + np.arange(2 * d.wall_layers + 1) / d.wall_layers
    half = 0.5 * (shell.top - shell.bottom)[foot, :2]
    for z in zeta[1:]:
        levels.append(shell.mid[foot, :2] + z * half)
    R = np.stack(levels)                                                   # (I+1, 2N, 2)
    ring_quads = _quads_of(R, periodic=True)
    n_around = N
    ring_stem = np.zeros(len(ring_quads), bool)
    ring_stem[: ((n_stem_levels - 1) // 2) * n_around] = True
    quads.append(ring_quads)
    stem.append(ring_stem)
    return np.concatenate(quads), np.concatenate(stem), foot


def _quads_of(P: np.ndarray, periodic: bool) -> np.ndarray:
    """(E, 9, 2) quad9 coordinates of a point lattice (2a+1, 2b+1, 2) (periodic along axis 1)
    ordered ξ along axis 0, η along axis 1, element index = i·b + j (i along axis 0)."""
    if periodic:
        P = np.concatenate([P, P[:, :1]], axis=1)
    na, nb = (P.shape[0] - 1) // 2, (P.shape[1] - 1) // 2
    i, j = np.meshgrid(np.arange(na), np.arange(nb), indexing="ij")
    i, j = 2 * i.ravel(), 2 * j.ravel()
    return np.stack([P[i + a, j + b] for a, b in QUAD9_OFFSETS], axis=1)


def _base_hex(case, quads: np.ndarray, stem: np.ndarray, d: Density):
    """(E, 20, 3) hexahedra of the base: the section extruded over the stem and disk z levels;
    element flags (True = stem) and the clamp level z."""
    b = case.base
    z_clamp = -b.disk_thickness - b.stem_length
    zs = z_clamp + b.stem_length * graded(d.stem_layers, "both")
    zd = -b.disk_thickness + b.disk_thickness * graded(d.disk_layers, "both")
    lat = np.empty((len(quads), 3, 3, 2))
    for k, (a, bb) in enumerate(QUAD9_OFFSETS):
        lat[:, a, bb] = quads[:, k]
    xy = np.stack([lat[:, a, bb] for a, bb, c in HEX20_OFFSETS], axis=1)       # (E, 20, 2)
    out, flag = [], []
    for zlev, sel, is_stem in ((zs, stem, True), (zd, np.ones(len(quads), bool), False)):
        for layer in range((len(zlev) - 1) // 2):
            z = zlev[2 * layer + HEX20_OFFSETS[:, 2]]
            pts = np.concatenate([xy[sel], np.broadcast_to(z[None, :, None], (int(sel.sum()), 20, 1))], axis=2)
            out.append(pts)
            flag.append(np.full(int(sel.sum()), is_stem))
    return np.concatenate(out), np.concatenate(flag), z_clamp


def _hex20_jacobian_sign(X: np.ndarray) -> np.ndarray:
    """Sign of det ∂x/∂ξ at the centre of each hexahedron (from its corners, trilinear)."""
    c = X[:, :8]
    dxi = (c[:, 1] + c[:, 2] + c[:, 5] + c[:, 6]) - (c[:, 0] + c[:, 3] + c[:, 4] + c[:, 7])
    deta = (c[:, 2] + c[:, 3] + c[:, 6] + c[:, 7]) - (c[:, 0] + c[:, 1] + c[:, 4] + c[:, 5])
    dzeta = (c[:, 4] + c[:, 5] + c[:, 6] + c[:, 7]) - (c[:, 0] + c[:, 1] + c[:, 2] + c[:, 3])
    return np.sign(np.einsum("ei,ei->e", dxi, np.cross(deta, dzeta)))


#: swap ξ ↔ η of a C3D20 element (mirrors it, flips the Jacobian's sign)
_SWAP = [np.flatnonzero((HEX20_OFFSETS == o[[1, 0, 2]]).all(axis=1))[0] for o in HEX20_OFFSETS]


def _merge(points: np.ndarray, tol: float):
    """Unique ids of coincident points (within tol), first occurrence first (deterministic):
    (ids into the unique list, unique coordinates) — the mesher's own merge."""
    from gyrofem.meshes.base import merge_coincident
    return merge_coincident(points, tol)


def solid_model(case, density: Density | None = None, foot: bool = False) -> SolidModel:
    """The whole device of ``case`` as 20-node hexahedra (see the module docstring)."""
    from gyrofem.meshes.resonator import build
    d = density or Density()
    if case.base is None and not foot:
        raise ValueError("calculix_device: the case has no base (use foot=True)")
    if case.imperfections.point_masses:
        raise ValueError("calculix_device: point masses are not modelled")
    c2 = _case_at(case, d)
    mesh = build(c2)
    shell = mesh.shell
    blocks, names, tags = [], [], []
    wall, wtag = _wall_hex(shell, d.wall_layers, d.foot_rows)
    blocks.append(wall); names.append(np.full(len(wall), "WALL", object)); tags.append(wtag)
    orientations, materials = {}, {"WALL": "steel"}
    for part in mesh.solids:
        if not part.name.startswith("ceramic_"):
            continue
        X = part.points[part.elements[:, :20]]
        name = "PLATE" + part.name.split("_")[1]
        blocks.append(X); names.append(np.full(len(X), name, object)); tags.append(np.full((len(X), 20), -1))
        n = part.poling[0] / np.linalg.norm(part.poling[0])
        e_z = np.array([0.0, 0.0, 1.0])
        e_t = np.cross(e_z, n)
        e_t /= np.linalg.norm(e_t)
        orientations[name] = (e_t, e_z)
        materials[name] = part.material
    z_clamp = 0.0
    if not foot:
        quads, stem, _ = base_section(c2, shell, d)
        X, is_stem, z_clamp = _base_hex(c2, quads, stem, d)
        blocks.append(X); names.append(np.where(is_stem, "STEM", "DISK").astype(object))
        tags.append(np.full((len(X), 20), -1))
        materials["DISK"] = materials["STEM"] = case.base.material
    X = np.concatenate(blocks)
    setname = np.concatenate(names)
    tag = np.concatenate(tags)
    flip = _hex20_jacobian_sign(X) < 0
    X[flip] = X[flip][:, _SWAP]
    tag[flip] = tag[flip][:, _SWAP]
    scale = float(np.abs(X).max())
    ids, points = _merge(X.reshape(-1, 3), 1e-9 * scale)
    elements = ids.reshape(-1, 20)
    sets = {}
    for s in dict.fromkeys(setname.tolist()):
        sets[s] = np.flatnonzero(setname == s)
    clamp = np.flatnonzero(np.abs(points[:, 2] - z_clamp) < 1e-9 * scale)
    mid_nodes = np.unique(elements[tag >= 0])
    meta = {"case": case.name, "density": dataclasses.asdict(d), "foot": foot,
            "n_theta_elements": int(mesh.meta["n_theta_elements"]), "n_z_elements": int(mesh.meta["n_z_elements"])}
    return SolidModel(points=points, elements=elements, element_sets=sets, materials=materials,
                      orientations=orientations, clamp=clamp, wall_mid=mid_nodes, meta=meta)


# ---------------------------------------------------------------------------------------------
# Quarter models (the device's mirror planes y = 0 and x = 0)
# ---------------------------------------------------------------------------------------------

#: mirror symmetry classes (about the plane y = 0, about the plane x = 0): fixed DOFs on each
#: plane — symmetric: the normal component (u_y on y = 0, u_x on x = 0), antisymmetric: the
#: in-plane ones. cos 2θ: SS; sin 2θ and torsion: AA; cos θ (rocking): SA (sin θ, AS, is its
#: degenerate partner: the two form one 2-D representation of the 4-fold group with mirrors)
QUARTER_CLASSES = {"SS": ((2,), (1,)), "AA": ((1, 3), (2, 3)), "SA": ((2,), (2, 3)), "AS": ((1, 3), (1,))}


def quarter(model: SolidModel, kind: str) -> SolidModel:
    """The quadrant x ≥ 0, y ≥ 0 of a model that is mirror symmetric about y = 0 and x = 0, with
    the mirror conditions of ``kind`` (``QUARTER_CLASSES``) on the two planes. Its modes are
    those of the whole model in that symmetry class (exactly, on a mirror-symmetric mesh)."""
    centre = model.points[model.elements].mean(axis=1)
    keep = (centre[:, 0] > 0) & (centre[:, 1] > 0)
    used, inverse = np.unique(model.elements[keep], return_inverse=True)
    elements = inverse.reshape(-1, 20)
    points = model.points[used]
    remap = np.full(len(model.points), -1)
    remap[used] = np.arange(len(used))
    old = np.flatnonzero(keep)
    sets = {}
    for name, idx in model.element_sets.items():
        mapped = np.searchsorted(old, idx[keep[idx]])
        if len(mapped):
            sets[name] = mapped
    scale = float(np.abs(points).max())
    on_y0 = np.flatnonzero(np.abs(points[:, 1]) < 1e-9 * scale)
    on_x0 = np.flatnonzero(np.abs(points[:, 0]) < 1e-9 * scale)
    dofs_y0, dofs_x0 = QUARTER_CLASSES[kind]
    sub = lambda nodes: remap[nodes][remap[nodes] >= 0]   # noqa: E731
    return dataclasses.replace(model, points=points, elements=elements, element_sets=sets,
                               materials={k: v for k, v in model.materials.items() if k in sets},
                               orientations={k: v for k, v in model.orientations.items() if k in sets},
                               clamp=sub(model.clamp), wall_mid=sub(model.wall_mid),
                               meta={**model.meta, "quarter": kind},
                               symmetry={"SYMY0": (on_y0, dofs_y0), "SYMX0": (on_x0, dofs_x0)})


def unfold(points: np.ndarray, U: np.ndarray, kind: str):
    """The whole ring of a quarter's points and mode displacements (modes, P, 3), mirrored by
    the symmetry class: across y = 0 by S_y = diag(1, −1, 1), across x = 0 by S_x, with u(Sp) =
    ±S u(p) (+ symmetric, − antisymmetric)."""
    sy = 1.0 if kind[0] == "S" else -1.0
    sx = 1.0 if kind[1] == "S" else -1.0
    Sy, Sx = np.diag([1.0, -1.0, 1.0]), np.diag([-1.0, 1.0, 1.0])
    P = [points, points @ Sy, points @ Sx, points @ Sy @ Sx]
    V = [U, sy * U @ Sy, sx * U @ Sx, sx * sy * U @ Sy @ Sx]
    return np.concatenate(P), np.concatenate(V, axis=1)


def analyse_quarters(case, density: Density, workdir, *, foot: bool = False, n_modes: int = 10,
                     threads: int = 2, kinds=("SS", "AA", "SA"), reuse: bool = False) -> dict:
    """The lowest modes of each mirror class from quarter models: n = 2 = mean of the lowest
    n = 2 of SS (cos 2θ) and AA (sin 2θ), their difference the split; torsion the lowest of AA;
    n = 1 the lowest of SA. Costs summed over the runs (peak RSS: the largest)."""
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    full = solid_model(case, density, foot=foot)
    t_mesh = time.perf_counter() - t0
    tag = "foot" if foot else "device"
    res = {"density": dataclasses.asdict(density), "n_theta_elements": full.meta["n_theta_elements"],
           "dofs_full": full.n_dofs, "mesh_s": t_mesh, "wall_s": 0.0, "cpu_s": 0.0, "peak_rss_mb": 0.0, "classes": {}}
    found = {}
    for kind in kinds:
        q = quarter(full, kind)
        deck = workdir / f"{tag}_{density.n_axial}_{density.disk_layers}_{kind}.inp"
        if not (reuse and deck.exists()):
            write_deck(q, case, deck, n_modes)
        cost = _run_or_reuse(deck, threads, reuse)
        freqs = read_frequencies(deck.with_suffix(".dat"))
        U = read_mode_displacements(deck.with_suffix(".dat"), len(q.wall_mid))
        P, V = unfold(q.points[np.sort(q.wall_mid)], U, kind)
        classes = classify(P, V)
        labels = [label(n, comp) for n, comp, _ in classes]
        res["classes"][kind] = {"dofs": q.n_dofs, "modes": [{"f_hz": float(f), "label": lb, "share": float(sh)}
                                                                 for f, lb, (_, _, sh) in zip(freqs, labels, classes)],
                                "deck": str(deck), **cost}
        res["wall_s"] += cost["wall_s"]
        res["cpu_s"] += cost["cpu_s"]
        res["peak_rss_mb"] = float(np.nanmax([res["peak_rss_mb"], cost["peak_rss_mb"]]))
        res["ccx_version"] = cost["ccx_version"] or res.get("ccx_version")
        for f, lb in zip(freqs, labels):
            found.setdefault((kind, lb), float(f))
    if ("SS", "n=2") in found and ("AA", "n=2") in found:
        a, b = found[("SS", "n=2")], found[("AA", "n=2")]
        res["n2"], res["n2_split"] = 0.5 * (a + b), abs(b - a)
    if ("AA", "torsion") in found:
        res["torsion"] = found[("AA", "torsion")]
    if ("SA", "n=1") in found:
        res["n1"] = found[("SA", "n=1")]
    res["dofs"] = max(c["dofs"] for c in res["classes"].values())
    return res


# ---------------------------------------------------------------------------------------------
# Checks of the mesh (pure numpy, no ccx)
# ---------------------------------------------------------------------------------------------

_GAUSS3 = (np.array([-math.sqrt(0.6), 0.0, math.sqrt(0.6)]), np.array([5.0, 8.0, 5.0]) / 9.0)


def _hex20_shape_derivatives(xi, eta, zeta):
    """(20, 3) derivatives of the C3D20 serendipity shape functions at one point."""
    o = HEX20_OFFSETS - 1.0                   # node natural coordinates in {-1, 0, 1}
    dN = np.zeros((20, 3))
    for k, (a, b, c) in enumerate(o):
        if a != 0 and b != 0 and c != 0:      # corner
            f = (1 + a * xi), (1 + b * eta), (1 + c * zeta)
            s = a * xi + b * eta + c * zeta - 2
            dN[k, 0] = 0.125 * a * f[1] * f[2] * (s + f[0])
            dN[k, 1] = 0.125 * b * f[0] * f[2] * (s + f[1])
            dN[k, 2] = 0.125 * c * f[0] * f[1] * (s + f[2])
        else:                                  # mid-edge: the zero coordinate is the edge's
            q = [xi, eta, zeta]
            n = [a, b, c]
            z = [i for i in range(3) if n[i] == 0][0]
            o1, o2 = [i for i in range(3) if i != z]
            g = 1 - q[z] ** 2
            h1, h2 = 1 + n[o1] * q[o1], 1 + n[o2] * q[o2]
            dN[k, z] = 0.25 * (-2 * q[z]) * h1 * h2
            dN[k, o1] = 0.25 * g * n[o1] * h2
            dN[k, o2] = 0.25 * g * h1 * n[o2]
    return dN


def element_volumes(model: SolidModel) -> np.ndarray:
    """Volume of every element (3×3×3 Gauss on the serendipity geometry) [m³], and raises if a
    Jacobian is not positive at a Gauss point."""
    x, w = _GAUSS3
    X = model.points[model.elements]
    vol = np.zeros(len(X))
    for i in range(3):
        for j in range(3):
            for k in range(3):
                dN = _hex20_shape_derivatives(x[i], x[j], x[k])
                J = np.einsum("enx,nd->exd", X, dN)
                det = np.linalg.det(J)
                if det.min() <= 0:
                    raise ValueError(f"calculix_device: non-positive Jacobian in {int((det <= 0).sum())} elements")
                vol += w[i] * w[j] * w[k] * det
    return vol


def free_faces(model: SolidModel) -> np.ndarray:
    """(F, 4) sorted corner ids of the element faces used by exactly one element (the model's
    boundary; a face inside the body listed here means a missing merge)."""
    faces = np.array([[0, 1, 2, 3], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]])
    f = np.sort(model.elements[:, faces].reshape(-1, 4), axis=1)
    uniq, count = np.unique(f, axis=0, return_counts=True)
    return uniq[count == 1]


# ---------------------------------------------------------------------------------------------
# Deck, run, results
# ---------------------------------------------------------------------------------------------

def _lines(values, per=8, fmt="{:.12g}"):
    values = list(values)
    return "\n".join(", ".join(fmt.format(v) for v in values[i:i + per]) for i in range(0, len(values), per))


def write_deck(model: SolidModel, case, path, n_modes: int = 20, *, element_type: str = "C3D20R",
               step: str | None = None) -> Path:
    """Write the CalculiX input deck (``path``, .inp) of ``model``: nodes, ``element_type``
    elements per set, materials (steel isotropic; piezo c^E anisotropic in each plate's frame),
    the clamp, and a *FREQUENCY step of ``n_modes`` modes printing the wall's mid-surface
    displacements (or the given ``step`` text instead)."""
    from gyrofem.fem.materials import PiezoelectricMaterial
    path = Path(path)
    out = ["*HEADING", f"gyrofem.validation.calculix_device: case {case.name}, "
                       f"density {json.dumps(model.meta['density'], sort_keys=True)}, foot={model.meta['foot']}",
           "*NODE, NSET=NALL"]
    pts = model.points
    out.extend(f"{i + 1}, {p[0]:.12e}, {p[1]:.12e}, {p[2]:.12e}" for i, p in enumerate(pts))
    eid = 0
    for name, idx in model.element_sets.items():
        out.append(f"*ELEMENT, TYPE={element_type}, ELSET={name}")
        for e in model.elements[idx]:
            eid += 1
            n = (e + 1).tolist()
            out.append(f"{eid}, " + ", ".join(map(str, n[:15])) + ",")
            out.append(", ".join(map(str, n[15:])))
    sym = {name: nodes for name, (nodes, _) in model.symmetry.items()}
    for set_name, nodes in (("CLAMP", model.clamp), ("WMID", model.wall_mid), *sym.items()):
        if len(nodes):
            out.append(f"*NSET, NSET={set_name}")
            out.append(_lines(np.asarray(nodes) + 1, per=16, fmt="{:d}"))
    written = set()
    for name, mat_name in model.materials.items():
        mat = case.material(mat_name)
        key = mat_name.upper().replace("-", "")
        if key in written:
            continue
        written.add(key)
        out.append(f"*MATERIAL, NAME={key}")
        if isinstance(mat, PiezoelectricMaterial):
            out.append("*ELASTIC, TYPE=ANISO")
            out.append(_lines(aniso_constants(short_circuit_stiffness(mat))))
        else:
            out.append("*ELASTIC")
            out.append(f"{mat.youngs_modulus:.12g}, {mat.poisson_ratio:.12g}")
        out.append("*DENSITY")
        out.append(f"{mat.density:.12g}")
    for name, (a, b) in model.orientations.items():
        out.append(f"*ORIENTATION, NAME=OR{name}, SYSTEM=RECTANGULAR")
        out.append(_lines(list(a) + list(b)))
    for name, mat_name in model.materials.items():
        key = mat_name.upper().replace("-", "")
        orient = f", ORIENTATION=OR{name}" if name in model.orientations else ""
        out.append(f"*SOLID SECTION, ELSET={name}, MATERIAL={key}{orient}")
    if step is None:
        out += ["*BOUNDARY", "CLAMP, 1, 3"]
        out += [f"{name}, {d}, {d}" for name, (nodes, dofs) in model.symmetry.items() if len(nodes) for d in dofs]
        out += ["*STEP", "*FREQUENCY, SOLVER=SPOOLES", f"{int(n_modes)}",
                "*NODE PRINT, NSET=WMID", "U", "*END STEP", ""]
    else:
        out.append(step)
    path.write_text("\n".join(out))
    return path


def ccx_executable() -> str | None:
    """Path of the CalculiX solver (``ccx`` on PATH or $GYROFEM_CCX), None if not installed."""
    exe = os.environ.get("GYROFEM_CCX") or shutil.which("ccx")
    return exe if exe and Path(exe).exists() else None


def ccx_version(exe: str) -> str:
    out = subprocess.run([exe, "-v"], capture_output=True, text=True).stdout
    m = re.search(r"Version\s+([\w.]+)", out)
    return m.group(1) if m else out.strip()


def run_ccx(deck: Path, threads: int = 2) -> dict:
    """Run ccx on ``deck`` (.inp) in its folder; wall and CPU seconds and the child's peak RSS."""
    exe = ccx_executable()
    if exe is None:
        raise RuntimeError("ccx (CalculiX) is not installed (apt-get install calculix-ccx)")
    env = dict(os.environ, OMP_NUM_THREADS=str(threads), CCX_NPROC_EQUATION_SOLVER=str(threads))
    t0 = time.perf_counter()
    with open(deck.with_suffix(".log"), "w") as log:
        p = subprocess.Popen([exe, "-i", deck.stem], cwd=deck.parent, stdout=log, stderr=subprocess.STDOUT, env=env)
        _, status, ru = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t0
    p.returncode = os.waitstatus_to_exitcode(status)
    if p.returncode != 0:
        tail = deck.with_suffix(".log").read_text()[-2000:]
        raise RuntimeError(f"ccx failed (exit {p.returncode}) on {deck}:\n{tail}")
    cost = {"wall_s": wall, "cpu_s": ru.ru_utime + ru.ru_stime, "peak_rss_mb": ru.ru_maxrss / 1024.0,
            "ccx": exe, "ccx_version": ccx_version(exe), "threads": threads}
    deck.with_suffix(".cost.json").write_text(json.dumps(cost, sort_keys=True))
    return cost


def _run_or_reuse(deck: Path, threads: int, reuse: bool) -> dict:
    """``run_ccx``, or with ``reuse`` the results already in the deck's folder (a .dat with the
    eigenvalue table; its cost from the .cost.json written by the run, NaN if absent)."""
    dat = deck.with_suffix(".dat")
    if reuse and dat.exists() and "E I G E N V A L U E" in dat.read_text():
        side = deck.with_suffix(".cost.json")
        if side.exists():
            return json.loads(side.read_text())
        return {"wall_s": float("nan"), "cpu_s": float("nan"), "peak_rss_mb": float("nan"), "ccx": None,
                "ccx_version": None, "threads": threads}
    return run_ccx(deck, threads=threads)


def read_frequencies(dat: Path) -> np.ndarray:
    """Frequencies [Hz] of the eigenvalue table in a ccx .dat file (its rows: mode number,
    eigenvalue, ω [rad/s], f [Hz], imaginary part; printed to 7 significant digits)."""
    text = Path(dat).read_text()
    if "E I G E N V A L U E   O U T P U T" not in text:
        raise ValueError(f"{dat}: no eigenvalue table (ccx did not finish the *FREQUENCY step)")
    block = text.split("E I G E N V A L U E   O U T P U T")[1].split("P A R T I C I P A T I O N")[0]
    freqs = [float(parts[3]) for parts in (line.split() for line in block.splitlines())
             if len(parts) == 5 and parts[0].isdigit()]
    return np.array(freqs)


def read_mode_displacements(dat: Path, n_nodes: int) -> np.ndarray:
    """(modes, nodes, 3) displacements of the printed node set per mode, in node-id order."""
    text = Path(dat).read_text()
    chunks = re.split(r"displacements \(vx,vy,vz\) for set WMID and time", text)[1:]
    modes = []
    for ch in chunks:
        rows = []
        for line in ch.splitlines()[1:]:
            parts = line.split()
            if len(parts) != 4:
                if rows:
                    break
                continue
            rows.append([float(v) for v in parts])
        a = np.array(rows)
        a = a[np.argsort(a[:, 0])]
        modes.append(a[:, 1:])
    return np.array(modes)


def classify(points: np.ndarray, U: np.ndarray, n_max: int = 8):
    """Per mode: (n, component, fraction) — the dominant circumferential harmonic n of the
    wall's mid-surface displacement (u_r, u_θ, u_z), the component carrying most of it, and that
    harmonic's share of the displacement's squared norm. n = 0 with u_θ is torsion."""
    theta = np.arctan2(points[:, 1], points[:, 0])
    c, s = np.cos(theta), np.sin(theta)
    out = []
    for u in U:
        comp = np.stack([c * u[:, 0] + s * u[:, 1], -s * u[:, 0] + c * u[:, 1], u[:, 2]])   # r, θ, z
        zkey = np.round(points[:, 2] / (1e-7 * np.abs(points).max())).astype(np.int64)
        energy = np.zeros((n_max + 1, 3))
        for zk in np.unique(zkey):
            sel = zkey == zk
            if sel.sum() < 2 * n_max + 2:
                continue
            e = np.exp(-1j * np.outer(np.arange(n_max + 1), theta[sel]))
            energy += np.abs(e @ comp[:, sel].T) ** 2
        n, k = np.unravel_index(np.argmax(energy), energy.shape)
        out.append((int(n), "r θ z".split()[k], float(energy[n].sum() / energy.sum())))
    return out


def label(n: int, comp: str) -> str:
    if n == 0:
        return {"θ": "torsion", "z": "axial", "r": "breathing"}[comp]
    return f"n={n}"


def summarize(freqs: np.ndarray, classes) -> dict:
    """Mode families: the lowest n = 1 pair, n = 2 pair, torsion (means, and pair splits) [Hz]."""
    lab = [label(n, comp) for n, comp, _ in classes]
    out = {}
    for key, want in (("n1", "n=1"), ("n2", "n=2"), ("torsion", "torsion")):
        idx = [i for i, l in enumerate(lab) if l == want]
        if not idx:
            continue
        if want == "torsion":
            out[key] = float(freqs[idx[0]])
        else:
            pair = freqs[idx[:2]]
            out[key] = float(pair.mean())
            out[key + "_split"] = float(pair[-1] - pair[0]) if len(pair) == 2 else None
    out["modes"] = [{"f_hz": float(f), "label": l, "share": float(sh)} for f, l, (_, _, sh) in zip(freqs, lab, classes)]
    return out


def analyse(case, density: Density, workdir, *, foot: bool = False, n_modes: int = 20, threads: int = 2,
            reuse: bool = False) -> dict:
    """Mesh, write, run ccx, read and classify one level; returns frequencies, sizes and cost."""
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    model = solid_model(case, density, foot=foot)
    tag = "foot" if foot else "device"
    deck = workdir / f"{tag}_{density.n_axial}_{density.disk_layers}.inp"
    if not (reuse and deck.exists()):
        write_deck(model, case, deck, n_modes)
    t_mesh = time.perf_counter() - t0
    cost = _run_or_reuse(deck, threads, reuse)
    freqs = read_frequencies(deck.with_suffix(".dat"))
    U = read_mode_displacements(deck.with_suffix(".dat"), len(model.wall_mid))
    classes = classify(model.points[np.sort(model.wall_mid)], U)
    res = summarize(freqs, classes)
    res.update({"density": dataclasses.asdict(density), "nodes": int(len(model.points)),
                "elements": int(len(model.elements)), "dofs": model.n_dofs, "mesh_s": t_mesh,
                "n_theta_elements": model.meta["n_theta_elements"], "deck": str(deck), **cost})
    return res


def richardson(levels, values) -> dict:
    """f(s) = f∞ + C s^−p through the three finest (s, f) points: p from the two differences
    (solved by bisection for unequal ratios), f∞, and |f_finest − f∞| as the error estimate."""
    s = np.asarray(levels, float)[-3:]
    f = np.asarray(values, float)[-3:]
    d1, d2 = f[1] - f[0], f[2] - f[1]
    if d1 == 0 or d2 / d1 <= 0:
        return {"f_inf": float(f[-1]), "p": None, "error": float(abs(d2)), "monotone": False}
    ratio = d2 / d1

    def g(p):
        return (s[2] ** -p - s[1] ** -p) / (s[1] ** -p - s[0] ** -p) - ratio
    lo, hi = 1e-3, 20.0
    if g(lo) * g(hi) > 0:
        return {"f_inf": float(f[-1]), "p": None, "error": float(abs(d2)), "monotone": True}
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if g(lo) * g(mid) <= 0:
            hi = mid
        else:
            lo = mid
    p = 0.5 * (lo + hi)
    C = d2 / (s[2] ** -p - s[1] ** -p)
    finf = f[2] - C * s[2] ** -p
    return {"f_inf": float(finf), "p": float(p), "error": float(abs(f[2] - finf)), "monotone": True}


#: the study's mesh family: refinement levels of every count but θ (48 elements around), and the
#: θ check (96 around) at level 1.5 (``study``'s theta_level)
STUDY_LEVELS = (1.0, 1.5, 2.0, 2.5, 3.0)
STUDY_THETA_TARGET = 80


def _level_run(case, density, workdir, *, full: bool, **kw) -> dict:
    if full:
        return analyse(case, density, workdir, **kw)
    kw["n_modes"] = min(kw.get("n_modes", 10), 10)
    return analyse_quarters(case, density, workdir, **kw)


def study(case, workdir, *, levels=STUDY_LEVELS, theta_target: int | None = STUDY_THETA_TARGET,
          foot: bool = False, n_modes: int = 20, threads: int = 2, full: bool = False, foot_rows: float = 0.0,
          theta_level: int = 1, reuse: bool = False, log=print) -> dict:
    """The convergence study: ``levels`` at the default θ lattice (48 around), the limit in s
    (``bracket``; ``richardson`` reported too), and the θ correction Δθ = f(s₀, 96 around) − f(s₀, 48 around) at the level
    s₀ = levels[theta_level] (1.5: at level 1 the θ doubling also refines the coarse base and
    over-corrects, measured −2.3 Hz against −0.4 Hz on n = 2), added to the limit: f∞ = f∞(s) +
    Δθ. The θ direction is smooth (the reentrant edges are circles), so the rest of its error is
    taken as |Δθ|/15 (quadratic elements, O(h⁴)), and the estimate is half the bracket + |Δθ|/15. Each level runs as three
    quarter models (``analyse_quarters``) unless ``full``."""
    workdir = Path(workdir)
    runs = []
    for s in levels:
        r = _level_run(case, Density.level(s, foot_rows=foot_rows), workdir / f"s{s:g}_c40_f{foot_rows:g}",
                       full=full, foot=foot, n_modes=n_modes, threads=threads, reuse=reuse)
        r["level"] = s
        runs.append(r)
        log(_run_line(r))
    theta = None
    if theta_target:
        s_theta = levels[min(theta_level, len(levels) - 1)]
        theta = _level_run(case, Density.level(s_theta, theta_target, foot_rows),
                           workdir / f"s{s_theta:g}_c{theta_target}_f{foot_rows:g}",
                           full=full, foot=foot, n_modes=n_modes, threads=threads, reuse=reuse)
        theta["level"] = s_theta
        log(_run_line(theta))
    return combine(case, runs, theta, log=log)


def combine(case, runs, theta=None, log=print) -> dict:
    """Limits of n = 1, n = 2 and torsion from the level runs (and the θ run), see ``study``."""
    out = {"case": case.name, "runs": runs, "theta_run": theta}
    for key in ("n1", "n2", "torsion"):
        if len(runs) < 3 or not all(key in r for r in runs):
            continue
        levels = [r["level"] for r in runs]
        values = [r[key] for r in runs]
        rich = richardson(levels, values)
        br = bracket(levels, values)
        res = {"richardson": rich, "bracket": br, "f_inf": br["f_mid"], "error": br["half_width"]}
        same = [r for r in runs if theta is not None and r["level"] == theta["level"]]
        d = 0.0
        if same and key in theta:
            d = theta[key] - same[0][key]
            res.update({"theta_correction": d, "f_inf": br["f_mid"] + d, "error": br["half_width"] + abs(d) / 15.0})
        out[key] = res
        log(f"{key}: limit {res['f_inf']:.2f} Hz ± {res['error']:.2f} (between {br['lower'] + d:.2f} and "
            f"{br['upper'] + d:.2f}, θ correction {d:+.2f} Hz; Richardson of the three finest: "
            f"{rich['f_inf'] + d:.2f}, p = {rich['p'] if rich['p'] is None else round(rich['p'], 2)})")
    from gyrofem.version import __version__
    exe = ccx_executable()
    out["provenance"] = {"code_version": __version__, "script": "python -m gyrofem.validation.calculix_device",
                         "ccx_version": ccx_version(exe) if exe else None,
                         "date_utc": time.strftime("%Y-%m-%d", time.gmtime()), "units": "Hz, s, MB"}
    return out


def _run_line(r: dict) -> str:
    size = f"{r['dofs_full']} DOFs (quarters ≤ {r['dofs']})" if "dofs_full" in r else f"{r['dofs']} DOFs"
    return (f"s = {r['level']:g}, {r['n_theta_elements']} around: {size}, n=1 {r.get('n1', float('nan')):.2f} Hz, "
            f"n=2 {r.get('n2', float('nan')):.2f} Hz (split {r.get('n2_split') or 0:.3f}), "
            f"torsion {r.get('torsion', float('nan')):.2f} Hz; ccx {r['wall_s']:.0f} s wall, "
            f"{r['cpu_s']:.0f} s CPU, {r['peak_rss_mb']:.0f} MB")


#: the slowest convergence order of a frequency on these meshes: the 270° reentrant edges (the
#: wall's inner foot corner, the stem/disk corner; both faces free) have the strain singularity
#: r^(λ−1), λ = 0.5445 (M. L. Williams, J. Appl. Mech. 19, 1952: the smallest root of
#: sin(λω) + λ sin ω = 0, wedge angle ω = 3π/2, checked in tests/test_calculix_device.py), and a
#: frequency's error on meshes not graded toward them falls as h^(2λ); grading only makes it faster
P_MIN = 1.089


def bracket(levels, values, p_min: float = P_MIN) -> dict:
    """Bounds of the limit from the two finest levels of a sequence decreasing toward it (a
    stiff-side discretisation): above, the finest value; below, its extrapolation at the
    slowest order ``p_min``, f₂ − (f₁ − f₂)·s₂^−p / (s₁^−p − s₂^−p). Returns the midpoint, the
    half width and both bounds."""
    s1, s2 = (float(x) for x in levels[-2:])
    f1, f2 = (float(x) for x in values[-2:])
    low = f2 - (f1 - f2) * s2 ** -p_min / (s1 ** -p_min - s2 ** -p_min)
    lo, hi = min(low, f2), max(low, f2)
    return {"f_mid": 0.5 * (lo + hi), "half_width": 0.5 * (hi - lo), "lower": lo, "upper": hi, "p_min": p_min,
            "decreasing": f2 <= f1}


def main(argv=None) -> int:
    import argparse
    from gyrofem.fem.case import default_case, load_case
    ap = argparse.ArgumentParser(prog="python -m gyrofem.validation.calculix_device", description=__doc__.split("\n")[0])
    ap.add_argument("case", nargs="?", help="case file (default: the reference device)")
    ap.add_argument("--study", action="store_true",
                    help="the convergence study: levels 1, 1.5, 2, 2.5, 3 (48 around) and the θ check (96 around) at level 1.5")
    ap.add_argument("--levels", default=None,
                    help="refinement levels s, comma-separated (default 1; with --study 1,1.5,2,2.5,3)")
    ap.add_argument("--circumferential", type=int, default=40,
                    help="the wall mesher's target elements around (40 → 48, 48–80 → 96 on the reference device)")
    ap.add_argument("--workdir", default="calculix_device", help="folder for decks and ccx output")
    ap.add_argument("--json", help="write the results as JSON here")
    ap.add_argument("--foot", action="store_true", help="no base: the wall clamped at its foot")
    ap.add_argument("--foot-rows", type=float, default=0.0,
                    help="split the wall's lowest element row into round(K·s) rows graded toward the base (0: no split)")
    ap.add_argument("--set", action="append", default=[], metavar="FIELD=COUNT",
                    help="override one Density count after scaling (e.g. disk_layers=12), repeatable")
    ap.add_argument("--reuse", action="store_true",
                    help="take the results of decks already run in WORKDIR (same mesh) instead of running ccx again")
    ap.add_argument("--full", action="store_true",
                    help="the whole model in one run (default: three quarter models per level, by mirror class)")
    ap.add_argument("--modes", type=int, default=20)
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args(argv)
    if args.levels is None:
        args.levels = ",".join(f"{x:g}" for x in STUDY_LEVELS) if args.study else "1"
    try:
        levels = [float(x) for x in args.levels.split(",")]
        if not levels or min(levels) <= 0:
            raise ValueError
    except ValueError:
        print(f"--levels: expected positive numbers separated by commas, got {args.levels!r}", file=sys.stderr)
        return 2
    overrides = {}
    fields = {f.name for f in dataclasses.fields(Density)}
    for item in args.set:
        key, _, value = item.partition("=")
        if key not in fields or not value.isdigit() or int(value) < 1:
            print(f"--set {item}: expected FIELD=COUNT with FIELD one of {', '.join(sorted(fields))}", file=sys.stderr)
            return 2
        overrides[key] = int(value)
    if overrides and args.study:
        print("--set: not with --study (the study's family is fixed)", file=sys.stderr)
        return 2
    if args.modes < 1 or args.threads < 1:
        print("--modes/--threads: expected a positive integer", file=sys.stderr)
        return 2
    if ccx_executable() is None:
        print("ccx: CalculiX is not installed (apt-get install calculix-ccx)", file=sys.stderr)
        return 2
    try:
        case = load_case(args.case) if args.case else default_case()
    except Exception as exc:   # the case reader's one-line message
        print(str(exc), file=sys.stderr)
        return 2
    if case.base is None and not args.foot:
        print("case: no [base] (use --foot for the wall clamped at its foot)", file=sys.stderr)
        return 2
    try:        # the deck's mesh at the first level: a case it cannot model fails here, before ccx runs
        solid_model(case, dataclasses.replace(Density.level(levels[0], args.circumferential, args.foot_rows),
                                              **overrides), foot=args.foot)
    except (ValueError, TypeError) as exc:
        print(f"{args.case or 'default case'}: {exc}", file=sys.stderr)
        return 2
    if args.study:
        summary = study(case, args.workdir, levels=tuple(levels), foot=args.foot, n_modes=args.modes, threads=args.threads, full=args.full,
                        foot_rows=args.foot_rows, reuse=args.reuse)
    else:
        runs = []
        for s in levels:
            tag = "".join(f"_{k}{v}" for k, v in sorted(overrides.items()))
            r = _level_run(case, dataclasses.replace(Density.level(s, args.circumferential, args.foot_rows), **overrides),
                           Path(args.workdir) / f"s{s:g}_c{args.circumferential}_f{args.foot_rows:g}{tag}", full=args.full,
                           foot=args.foot, n_modes=args.modes, threads=args.threads, reuse=args.reuse)
            r["level"] = s
            runs.append(r)
            print(_run_line(r), flush=True)
        summary = combine(case, runs)
    if args.json:
        Path(args.json).write_text(json.dumps(summary, indent=1, sort_keys=True))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
