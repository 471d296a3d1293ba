"""Mesh data passed from ``meshes`` to ``fem``. Plain frozen dataclasses of numpy arrays.

Shell part (the wall; the base too when modelled as a shell)
------------------------------------------------------------
* Degenerated-shell description: every node carries an outer ("top") and an inner ("bottom")
  surface point. Mid-surface point = (top + bottom)/2, thickness h = |top - bottom|, director
  d = (top - bottom)/h. Flat spots and thickness harmonics are represented exactly by moving the
  top/bottom points.
* Elements are 9-node quadrilaterals ("quad9", meshio/VTK order): corners 0,1,2,3 counter-clockwise,
  mid-edge nodes 4 (edge 0-1), 5 (edge 1-2), 6 (edge 2-3), 7 (edge 3-0), centre 8. Reference
  coordinates (ξ, η) ∈ [-1, 1]²: node 0 at (-1,-1), 1 at (1,-1), 2 at (1,1), 3 at (-1,1).
  Orientation: ∂x/∂ξ × ∂x/∂η points to the top (outer) side, i.e. along +d.
  Generators for the cylinder use ξ along +θ (circumferential) and η along +z (axial), which gives
  the outward normal.
* Edge sets are 3-node quadratic edges (end, end, middle) for distributed edge springs.

Solid parts (ceramics, base disk, stem)
---------------------------------------
* 27-node hexahedra ("hexahedron27", meshio/VTK order) on ``points``. Face sets are 9-node
  quadrilateral faces (VTK quad9 order), e.g. the electrode faces of a ceramic.
* A piezoelectric part has a unit poling axis per element (``poling``), which for a ceramic is its
  own outward (or inward, if poled inward) normal, rotated with its misplacement.

Ties (exact kinematic constraints, eliminated by a sparse transformation in ``fem``)
-------------------------------------------------------------------------------------
Solid node ``solid_nodes[k]`` of ``solid_part`` follows shell node ``shell_nodes[k]`` at thickness
coordinate ``zeta[k]`` ∈ [-1, 1] (+1 = top/outer surface, 0 = mid-surface, -1 = bottom):
``u_solid = u_mid + zeta·(h/2)·(θ × d)`` with the shell node's h and d. The solid node coincides
geometrically with ``mid + zeta·(h/2)·d`` of that shell node (checked by the mesher).
A ``FootTie`` ties the wall's foot to a base meshed on its own (non-coincident) lattice: the foot
nodes are then the dependent side (fem/assembly/foot_tie.py).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class ShellMesh:
    top: np.ndarray                 # (N, 3) outer surface points [m]
    bottom: np.ndarray              # (N, 3) inner surface points [m]
    elements: np.ndarray            # (E, 9) int, quad9 connectivity
    element_tags: dict = field(default_factory=dict)   # name -> (k,) element indices
    node_sets: dict = field(default_factory=dict)      # name -> (k,) node indices ("lip_edge", "base_edge")
    edge_sets: dict = field(default_factory=dict)      # name -> (k, 3) quadratic edges (node indices)
    material: str = "steel"

    @property
    def mid(self) -> np.ndarray:
        return 0.5 * (self.top + self.bottom)

    @property
    def thickness(self) -> np.ndarray:
        return np.linalg.norm(self.top - self.bottom, axis=1)

    @property
    def director(self) -> np.ndarray:
        d = self.top - self.bottom
        return d / np.linalg.norm(d, axis=1)[:, None]


@dataclass(frozen=True)
class SolidPart:
    name: str                       # "ceramic_1", ..., "base", "stem"
    points: np.ndarray              # (P, 3) [m]
    elements: np.ndarray            # (E, 27) int, hexahedron27 connectivity
    material: str                   # key in the material library
    poling: np.ndarray | None = None  # (E, 3) unit poling axis per element (piezo parts), else None
    face_sets: dict = field(default_factory=dict)  # name -> (k, 9) quad9 faces ("electrode_inner", "electrode_outer", "clamp")
    node_sets: dict = field(default_factory=dict)  # name -> (k,) node indices


@dataclass(frozen=True)
class TieSet:
    name: str
    solid_part: str                 # SolidPart.name
    solid_nodes: np.ndarray         # (K,) node indices in that part
    shell_nodes: np.ndarray         # (K,) node indices of the shell
    zeta: np.ndarray                # (K,) thickness coordinate in [-1, 1]
    #: "rigid": each solid node follows its shell node's material point at ζ (the rigid-fibre
    #: tie, exact); "distributing": each shell node follows the weighted least-squares rigid-fibre
    #: fit of its solid nodes, which stay free to stretch and warp across the thickness
    #: (fem/assembly/foot_tie.py ``apply_distributing``)
    coupling: str = "rigid"


@dataclass(frozen=True)
class FootTie:
    """Non-conforming tie of the shell's foot to a solid part's top face (the base), with nodes
    that need not coincide (fem/assembly/assemble.py ``foot_tie_transform``).

    The solid part carries, along its own θ lattice, *lines* of three top-face nodes
    ``ring_nodes[j] = (inner, mid, outer)`` at the radii of the nominal wall's inner, mid and
    outer surfaces, on a radial line at angle ``line_theta[j]`` (ζ = −1, 0, +1 of a virtual
    shell node on the base, director e_r, thickness ``line_thickness[j]``); ``faces`` (F, 9) are
    the quad9 top faces of the wall ring these lines span. The wall's foot nodes
    ``shell_nodes`` (z = 0) are the dependent side: their points ζ = −1, 0, +1 are interpolated
    on the faces."""
    name: str
    solid_part: str
    #: (L, m) node indices in that part, inner to outer per line: m = 3 (ζ = -1, 0, +1), or
    #: 2n + 1 with n = ``[mesh] wall_ring_elements`` > 1 (then only a solid dependent side)
    ring_nodes: np.ndarray
    line_theta: np.ndarray          # (L,) angle of each line [rad]
    line_thickness: np.ndarray      # (L,) outer minus inner radius of each line [m]
    faces: np.ndarray               # (F, 9) quad9 top faces of the wall ring
    shell_nodes: np.ndarray         # (K,) the shell's foot nodes (empty when a solid part is the dependent side)
    #: a solid part whose ``dependent_nodes`` (3 DOFs each) follow the ring faces' field at their
    #: points instead of the shell's foot: the wall's own solid stub standing on the base
    #: (meshes.base.build_wall_stub; fem/assembly/foot_tie.py ``solid_map``)
    dependent_part: str = ""
    dependent_nodes: np.ndarray | None = None


@dataclass(frozen=True)
class PointMass:
    mass: float                     # [kg]
    shell_node: int                 # node it sits on
    zeta: float = 1.0               # thickness coordinate (+1 outer surface)
    removal: str = "point"          # negative mass: "point" mass, or taken from the "elements" at the node


@dataclass(frozen=True)
class ResonatorMesh:
    shell: ShellMesh
    solids: tuple = ()              # tuple[SolidPart, ...]
    ties: tuple = ()                # tuple[TieSet, ...]
    point_masses: tuple = ()        # tuple[PointMass, ...]
    foot_ties: tuple = ()           # tuple[FootTie, ...] (non-conforming shell-foot ties)
    meta: dict = field(default_factory=dict)  # sizes, densities, case name
