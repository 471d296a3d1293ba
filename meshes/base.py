"""Solid base disk + stem (one hexahedron27 part "base"), tied to the wall's base edge.

Geometry (z up, wall on the disk's top face z = 0): disk z ∈ [-t_d, 0], r ≤ R_o (the wall's outer
surface); stem z ∈ [-t_d - L_s, -t_d], r ≤ r_s, clamped on its far face ("clamp" face set).

Cross-section (quad9, extruded to hexahedron27), from the axis outwards:

* V = N/6 kite-shaped quadrilaterals around a centre node on the axis (outer corners on the
  circle r_c = r_s/2), and ``stem_radial_elements`` rings from r_c to r_s (together the stem's
  section), with N/3 elements around — V-fold symmetric like the shell lattice (a square centre
  block would be 4-fold and split the n = 2 pair);
* ``corner_radial_elements`` rings from r_s to r_a = r_s + CORNER_SPAN (r_in − r_s) on the same
  coarse lattice (the disk just outside the stem/disk corner);
* a 3:1 transition ring (r_a to r_t = r_s + 0.3 (r_in − r_s)): each coarse edge faces three fine
  edges on r_t, covered by four quadrilaterals (two interior nodes at mid-radius) — conforming,
  all-quad;
* ``base_radial_elements`` rings from r_t to the wall's inner surface r_in, with N elements
  around on the shell's own θ lattice (N = number of shell elements around; the wall grid makes
  it a multiple of 6·S, S = the symmetry order of the ceramic layout, so that V is a multiple of S);
* ``[mesh] wall_ring_elements`` n elements from the inner to the outer wall surface (the wall
  ring), its 2n + 1 lattice radii evenly spaced from the shell's bottom to its top points (the
  middle one the shell's mid point).

Layers: ``stem_axial_elements`` in the stem and ``disk_axial_elements`` in the disk; with a foot
stub (``[mesh] foot_stub_layers``, ``foot_stub_height`` h_s: meshes.layout.foot_stub) the
wall's foot z ∈ [0, h_s] is hexahedron27 too (n elements across the wall, as the ring), and
the shell starts at z = h_s, tied on the stub's top to the 2n + 1 nodes of its line
(``[mesh] stub_tie``: "distributing", the default — the shell node follows their weighted
least-squares rigid-fibre fit, fem/assembly/foot_tie.py ``distributing_map`` — or "rigid", the
nodes following the shell's fibre, which forbids the face's Poisson thickness change: 4.6 Hz
stiff on n = 2, validation/REFERENCES.md §4).

Grading (geometric, each element's mid-node at its midpoint): two singular places govern the
convergence — the wall's junction with the disk (r_in, z = 0: a re-entrant corner of the solid
junction, or the edges of the rigid strip the shell's foot makes without a stub) and the
re-entrant stem/disk corner (r_s, z = −t_d). The disk layers grow by DISK_GRADING = 1.5 from
both faces towards the middle, the fine rings by RING_GRADING = 1.5 from the wall inwards, and
the stem layers, the stem's rings, the corner rings and the stub's layers by CORNER_GRADING = 1.5
away from the corner (the stub's: away from the disk).

Convergence (bench/coupled.py --base-convergence, ``[base] model = "solid"``, wall 48 × 12,
2026-12-20, shared 2-core machine: wall seconds ≈ 2-3 × CPU; measured with the junction of that
day — one element across, the rigid-fibre stub tie, one-row flat ramps — so the absolute values
are 12 Hz above today's default, the base's own convergence unchanged). Counts (radial, disk, stem z,
stem r, corner r); the reference device's n = 1 rocking pair, n = 2 pair and torsion mode [Hz]:

    one direction doubled at L2 = (4, 6, 2, 2, 2), rigid strip (no stub):
      L2                          12,853.13  n=1 12,535.44  torsion 15,636.06    77,536 DOFs
      base_radial_elements 8      −0.005 %        −0.001 %           −0.001 %
      disk_axial_elements 12      −0.105 %        −0.075 %           −0.041 %
      stem_axial_elements 4       −0.022 %        −0.130 %           −0.044 %
      stem_radial_elements 4      −0.007 %        −0.044 %           −0.016 %
      corner_radial_elements 4    −0.003 %        −0.016 %           −0.005 %
      two elements across the wall ring  −0.007 %  (with the stub −0.020 %)
    all together, L = (2L, 3L, L, L, L):     rigid strip                 foot stub 1.25 mm / 4
      L1    37,576 / 43,528 DOFs            12,924.85                   12,884.79
      L2    77,536 / 83,488                 12,853.13                   12,827.95
      L3   136,696 / 142,648                12,836.31                   12,817.99
      L4   215,056 / 221,008                12,831.12                   12,814.63   (default)
      Richardson L2-L3-L4 (h ∝ 1/L)         12,825.7 (order 2.3)        12,810.6 (order 2.1;
                                                                        L1-L2-L3: 12,810.5)
    with the stub, n = 1: 12,633.2 / 12,533.6 / 12,505.0 / 12,493.0 → 12,470.8 (order 1.5);
    torsion 15,700.6 / 15,635.6 / 15,619.6 / 15,613.8 → 15,605.9 (order 1.9); Bryan factor
    0.37440 / 0.37443 / 0.37443 / 0.37443 (rigid strip 0.37433 / 0.37438 / 0.37440 / 0.37440).

So the default (L4 with the stub) is 0.031 % above the limit on n = 2, 0.18 % on n = 1 and
0.05 % on torsion; L3 is 0.058 % above on n = 2. Grading ratio 2 instead of 1.5 (disk and
corner): L2 12,825.00, L3 12,817.04 Hz (−0.02 %, −0.007 %). The junction (stub vs rigid strip,
measured on the same base): the rigid strip is 0.12 % stiff at the limit; stub height 2.5 mm
instead of 1.25 mm −0.006 %, 2 instead of 4 layers +0.018 %; a distributing coupling
(``assemble(..., foot_rigid_ring=False)``, superelement, L2) 12,777.0 Hz: −0.59 % against the
rigid strip and the Bryan factor +2.8e-4 — too soft. Cost: the base is 3-D, so its factor fills
densely (L4 with ``model = "solid"``: 221k DOFs, 168 s CPU, 7.7 GB); by default it therefore
enters the model as a Craig–Bampton superelement (``[base] model = "superelement"``,
fem/assembly/superelement.py), generated once per cyclic harmonic of this mesh's V-fold
symmetry and cached: the warm coupled solve does not depend on the base mesh.

Two ways of meshing it (meshes/resonator.py):

* ``[base] model = "solid"`` (``build_base``): on the wall's own foot — the disk's top face
  (the stub's top, with a stub: the stub is then the base's wall ring extruded) holds, for every
  shell base-edge node, solid nodes at ζ = -1, 0, +1 (tie set "tie_base", the rigid three-point
  tie, exact), imperfections included (a conforming reference);
* ``[base] model = "superelement"`` (``build_own_base``): on its own wall ring at z = 0, the
  nominal device's lattice and radii (``own_foot``), so the base mesh — and its cached
  superelement — is one per base design, whatever the wall's imperfections (and whether there is
  a stub). Without a stub the wall's foot is tied to it by a non-conforming
  :class:`meshes.types.FootTie` (fem/assembly/foot_tie.py; on a perfect wall it coincides with
  the conforming tie, ``conforming_tie``). With a stub the stub is the wall's own part
  "foot_stub" (``build_wall_stub``: it follows the wall's thickness harmonics and ovality), the
  shell is tied on its top, and its bottom nodes follow the base's ring faces (the FootTie with
  a solid dependent side, ``foot_tie.solid_map``; coincident nodes on a perfect wall).

Angles inside the section follow the shell lattice (a fine node
at lattice index j sits at θ_j; coarse nodes at every third fine corner), so all shared edges
are built from the same numbers. Element tags (meta["solid_element_tags"]["base"]): "disk", "stem"
(and "stub" for a solid base with a stub; the wall's own stub part: "stub").
"""
from __future__ import annotations

import numpy as np

from gyrofem.fem.case import Case
from gyrofem.meshes.lattice import HEX27_FACES, QUAD9_OFFSETS
from gyrofem.meshes.layout import Grid, foot_stub
from gyrofem.meshes.types import FootTie, ShellMesh, SolidPart, TieSet

#: quad9 node positions in a unit cell, (u, v) ∈ {0, ½, 1}², VTK order
_Q9_UV = QUAD9_OFFSETS / 2.0


#: growth ratio of successive disk layers from the wall junction (z = 0) down, and of the fine
#: rings from the wall inwards (1 = uniform; see the module docstring for the convergence study)
DISK_GRADING = 1.5
RING_GRADING = 1.5
#: growth ratio of the stem's layers and rings and of the disk's rings from the stem/disk corner
#: (r = r_s, z = -t_d; a re-entrant corner, stress singular), and the span of the disk's corner
#: rings outside r_s as a fraction of (inner wall radius − r_s)
CORNER_GRADING = 1.5
CORNER_SPAN = 0.15
#: hexahedron27 from a quad9 (corners c, mid-edges m, centre 8) and z-levels 2k, 2k+1, 2k+2
_QUAD_OF_HEX = [0, 1, 2, 3, 0, 1, 2, 3, 4, 5, 6, 7, 4, 5, 6, 7, 0, 1, 2, 3, 7, 5, 4, 6, 8, 8, 8]
_LEVEL_OF_HEX = [0] * 4 + [2] * 4 + [0] * 4 + [2] * 4 + [1] * 4 + [1, 1, 1, 1, 0, 2, 1]


def _graded_levels(n: int, ratio: float, both: bool = False) -> np.ndarray:
    """2n + 1 node levels s ∈ [0, 1] of n elements growing by ``ratio`` from s = 0 (``both``:
    from s = 0 and from s = 1 towards the middle), with every element's mid-node at its midpoint
    (straight-sided quadratic elements)."""
    i = np.arange(n)
    h = float(ratio) ** (np.minimum(i, n - 1 - i) if both else i)
    edges = np.concatenate([[0.0], np.cumsum(h) / h.sum()])
    levels = np.empty(2 * n + 1)
    levels[0::2] = edges
    levels[1::2] = 0.5 * (edges[:-1] + edges[1:])
    return levels


def _lattice_quads(X: np.ndarray, Y: np.ndarray, periodic: bool) -> np.ndarray:
    """(E, 9, 2) quad9 node coordinates of a structured lattice (axis 0 = ξ, axis 1 = η)."""
    if periodic:
        X = np.concatenate([X, X[:, :1]], axis=1)
        Y = np.concatenate([Y, Y[:, :1]], axis=1)
    na, nb = (X.shape[0] - 1) // 2, (X.shape[1] - 1) // 2
    i, j = np.meshgrid(np.arange(na), np.arange(nb), indexing="ij")
    i, j = 2 * i.ravel(), 2 * j.ravel()
    return np.stack([np.stack([X[i + a, j + b], Y[i + a, j + b]], axis=-1) for a, b in QUAD9_OFFSETS], axis=1)


def _polar_quads(corners: np.ndarray, phi_of) -> np.ndarray:
    """(E, 9, 2) quad9 coordinates of quads given by 4 corners in logical (r, ι) coordinates
    (ι = shell lattice index, φ = phi_of(ι)): nodes bilinear in (r, ι), then mapped to (x, y)."""
    u, v = _Q9_UV[:, 0], _Q9_UV[:, 1]
    w = np.stack([(1 - u) * (1 - v), u * (1 - v), u * v, (1 - u) * v], axis=1)   # (9, 4)
    logical = np.einsum("nc,eck->enk", w, corners)                                # (E, 9, 2)
    r, phi = logical[..., 0], phi_of(logical[..., 1])
    return np.stack([r * np.cos(phi), r * np.sin(phi)], axis=-1)


def _section(case: Case, bottom: np.ndarray, mid: np.ndarray, top: np.ndarray):
    """Quad9 elements of the cross-section as coordinates (E, 9, 2), a stem flag per element,
    and the (3, 2N) lattice coordinates of the wall ring (``bottom``, ``mid``, ``top``: the (2N, 2)
    inner, mid and outer points of the ring's quadratic θ lattice, counter-clockwise)."""
    N = len(mid) // 2
    if N % 6 or len(mid) != 2 * N:
        raise ValueError("the base section needs a multiple of 6 elements around")
    N3 = N // 3
    phi_lat = np.unwrap(np.arctan2(mid[:, 1], mid[:, 0]))
    phi_ext = np.concatenate([phi_lat, [phi_lat[0] + 2 * np.pi]])
    phi_of = lambda index: np.interp(index, np.arange(2 * N + 1), phi_ext)   # noqa: E731
    rs = case.base.stem_radius
    r_in = np.linalg.norm(bottom, axis=1)
    r_t = rs + 0.3 * (r_in.min() - rs)
    # --- centre: V = N3/2 kite quads around the axis (valence-V centre node), their outer
    # corners on the circle r_c at the coarse lattice angles, so the section keeps the V-fold
    # symmetry of the shell lattice (a 4-fold block would split the n = 2 pair)
    coarse_phi = phi_of(3.0 * np.arange(2 * N3))             # coarse lattice: corners even, mids odd
    r_c = 0.5 * rs
    rim = r_c * np.stack([np.cos(coarse_phi), np.sin(coarse_phi)], axis=1)      # (2 N3, 2)
    V = N3 // 2
    k = np.arange(V)
    O = np.zeros((V, 2))
    c1, c2, c3 = rim[(4 * k) % (2 * N3)], rim[(4 * k + 2) % (2 * N3)], rim[(4 * k + 4) % (2 * N3)]
    m12, m23 = rim[(4 * k + 1) % (2 * N3)], rim[(4 * k + 3) % (2 * N3)]
    m01, m30 = 0.5 * (O + c1), 0.5 * (c3 + O)
    centre = 0.5 * (m01 + m12 + m23 + m30) - 0.25 * (O + c1 + c2 + c3)
    quads = [np.stack([O, c1, c2, c3, m01, m12, m23, m30, centre], axis=1)]
    # --- rings r_c -> r_s on the coarse lattice (N3 elements around), finest next to the
    # stem/disk corner at r_s; then rings r_s -> r_a on the same lattice, finest next to r_s
    unit = np.stack([np.cos(coarse_phi), np.sin(coarse_phi)], axis=1)
    ns, nc = case.mesh.stem_radial_elements, case.mesh.corner_radial_elements
    radius = r_c + (rs - r_c) * (1.0 - _graded_levels(ns, CORNER_GRADING)[::-1])
    levels = radius[:, None, None] * unit[None]                                         # (2 ns + 1, 2 N3, 2)
    quads.append(_lattice_quads(levels[..., 0], levels[..., 1], periodic=True))
    n_stem = sum(len(qd) for qd in quads)
    r_a = rs + CORNER_SPAN * (r_in.min() - rs) if nc else rs
    if nc:
        radius = rs + (r_a - rs) * _graded_levels(nc, CORNER_GRADING)
        levels = radius[:, None, None] * unit[None]
        quads.append(_lattice_quads(levels[..., 0], levels[..., 1], periodic=True))
    # --- 3:1 transition r_a -> r_t (logical corners (r, ι))
    r_m = 0.5 * (r_a + r_t)
    i0 = 6.0 * np.arange(N3)
    T0, T1 = np.stack([np.full(N3, r_a), i0], 1), np.stack([np.full(N3, r_a), i0 + 6], 1)
    B = [np.stack([np.full(N3, r_t), i0 + 2 * k], 1) for k in range(4)]
    P1, P2 = np.stack([np.full(N3, r_m), i0 + 2], 1), np.stack([np.full(N3, r_m), i0 + 4], 1)
    # corner order (radial first, then angular) keeps e_r × e_θ = +z
    cells = [np.stack([T0, P1, B[1], B[0]], 1)[:, [0, 3, 2, 1]],     # T0, B0, B1, P1
             np.stack([P1, P2, B[2], B[1]], 1)[:, [0, 3, 2, 1]],     # P1, B1, B2, P2
             np.stack([P2, T1, B[3], B[2]], 1)[:, [0, 3, 2, 1]],     # P2, B2, B3, T1
             np.stack([T0, T1, P2, P1], 1)[:, [0, 3, 2, 1]]]         # T0, P1, P2, T1
    for cell in cells:
        quads.append(_orient(_polar_quads(cell, phi_of)))
    # --- rings r_t -> inner wall surface on the fine lattice, then the wall ring
    n2 = case.mesh.base_radial_elements
    t = _graded_levels(n2, RING_GRADING)[::-1, None]          # finest next to the wall
    t = 1.0 - t
    radius = (1 - t) * r_t + t * r_in[None, :]
    fine = np.stack([np.cos(phi_lat), np.sin(phi_lat)], axis=-1)
    rings = radius[..., None] * fine[None]
    rings[-1] = bottom
    quads.append(_lattice_quads(rings[..., 0], rings[..., 1], periodic=True))
    nw = case.mesh.wall_ring_elements
    wall = np.stack([bottom + (top - bottom) * (i / (2 * nw)) for i in range(2 * nw + 1)])
    wall[nw] = mid
    quads.append(_lattice_quads(wall[..., 0], wall[..., 1], periodic=True))
    quads = np.concatenate(quads)
    stem = np.zeros(len(quads), dtype=bool)
    stem[:n_stem] = True
    return quads, stem, wall


def _orient(quads: np.ndarray) -> np.ndarray:
    """Flip quad9 node order where the (x, y) corner orientation is clockwise."""
    p = quads[:, :4]
    area = 0.5 * np.sum(p[:, :, 0] * np.roll(p[:, :, 1], -1, 1) - np.roll(p[:, :, 0], -1, 1) * p[:, :, 1], axis=1)
    flip = area < 0
    quads = quads.copy()
    quads[flip] = quads[flip][:, [0, 3, 2, 1, 7, 6, 5, 4, 8]]
    return quads


def merge_coincident(points: np.ndarray, tol: float):
    """Unique ids of coincident points (within tol): (ids into the unique list, unique coordinates)."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree
    pairs = cKDTree(points).query_pairs(tol, output_type="ndarray")
    n = len(points)
    graph = sp.coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    first = np.full(label.max() + 1, n)
    np.minimum.at(first, label, np.arange(n))
    order = np.argsort(first)                      # keep first-occurrence order
    rank = np.empty_like(order)
    rank[order] = np.arange(order.size)
    return rank[label], points[first[order]]


def _base_part(case: Case, bottom: np.ndarray, mid: np.ndarray, top: np.ndarray, stub=(0, 0.0)):
    """The "base" SolidPart on the wall ring (``_section``), the (2N, 3) top-face nodes of the
    ring's lattice lines (inner, mid, outer), the ring's (N, 9) top faces and the element tags.
    ``stub = (layers, height)``: the wall ring extruded from z = 0 to the height in that many
    hexahedron27 layers (graded from z = 0), so the ring's top face — the tie's — is the stub's."""
    b = case.base
    quads, stem_quad, wall = _section(case, bottom, mid, top)
    N = len(mid) // 2
    scale = float(np.abs(wall).max())
    ids2d, pts2d = merge_coincident(quads.reshape(-1, 2), 1e-9 * scale)
    conn2d = ids2d.reshape(-1, 9)
    nsz, ndz = case.mesh.stem_axial_elements, case.mesh.disk_axial_elements
    nst, h_stub = stub
    z_stem = -b.disk_thickness - b.stem_length * _graded_levels(nsz, CORNER_GRADING)   # corner first
    z = np.concatenate([z_stem[::-1][:-1], -b.disk_thickness * _graded_levels(ndz, DISK_GRADING, both=True)[::-1],
                        h_stub * _graded_levels(nst, CORNER_GRADING)[1:] if nst else []])
    K = z.size
    NR = N * case.mesh.wall_ring_elements                      # the wall ring is the section's last NR quads
    ring_quad = np.arange(len(conn2d)) >= len(conn2d) - NR
    quad_of_hex, level_of_hex = _QUAD_OF_HEX, _LEVEL_OF_HEX
    elements, layer = [], []
    for k in range(nsz + ndz + nst):
        sel = stem_quad if k < nsz else (ring_quad if k >= nsz + ndz else np.ones(len(conn2d), bool))
        quads_k = np.flatnonzero(sel)
        lev = 2 * k + np.array(level_of_hex)
        elements.append(conn2d[quads_k][:, quad_of_hex] * K + lev[None, :])
        layer.append(np.full(len(quads_k), 0 if k < nsz else (2 if k >= nsz + ndz else 1)))
    elements = np.concatenate(elements)
    layer = np.concatenate(layer)
    used, compact = np.unique(elements, return_inverse=True)
    elements = compact.reshape(elements.shape)
    points = np.column_stack([pts2d[used // K], z[used % K]])
    remap = np.full(len(pts2d) * K, -1, dtype=np.int64)
    remap[used] = np.arange(used.size)
    first = np.arange(len(elements)) < np.count_nonzero(stem_quad)        # stem elements at k = 0
    clamp = elements[first][:, HEX27_FACES["z-"]]
    # the top surface: the disk's top layer outside the wall ring, and the ring's (the stub's) top
    n_top_disk = np.cumsum(layer == 1)[-1]
    disk_top = np.flatnonzero(layer == 1)[n_top_disk - len(conn2d):]
    ring_top = np.flatnonzero(layer == 2)[-NR:] if nst else disk_top[-NR:]
    top_faces = np.concatenate([elements[disk_top[:-NR]][:, HEX27_FACES["z+"]], elements[ring_top][:, HEX27_FACES["z+"]]])
    part = SolidPart(name="base", points=points, elements=elements, material=b.material,
                     face_sets={"clamp": clamp, "top": top_faces},
                     node_sets={"clamp": np.unique(clamp), "top": np.unique(top_faces)})
    # the wall ring's lattice nodes (inner, mid, outer at z = 0) on the top level
    from scipy.spatial import cKDTree
    tree = cKDTree(pts2d)
    ring = []
    for level in range(len(wall)):
        d, i2d = tree.query(wall[level])
        assert d.max() < 1e-9 * scale
        ring.append(remap[i2d * K + (K - 1)])
    ring = np.stack(ring, axis=1)
    ring_faces = top_faces[-NR:]
    assert np.isin(ring_faces, ring).all()
    tags = {"disk": np.flatnonzero(layer == 1), "stem": np.flatnonzero(layer == 0)}
    if nst:
        tags["stub"] = np.flatnonzero(layer == 2)
    return part, ring, ring_faces, tags


def build_base(case: Case, shell: ShellMesh, grid: Grid):
    """The "base" SolidPart meshed on the wall's own foot (conforming: its wall ring's lattice
    radii are the foot's bottom, mid and top points, imperfections included), its TieSet to the
    shell base edge (the rigid three-point tie, exact) and its element tags. Used by
    ``[base] model = "solid"``."""
    base_nodes = shell.node_sets["base_edge"]
    part, ring, _, tags = _base_part(case, shell.bottom[base_nodes, :2], shell.mid[base_nodes, :2],
                                     shell.top[base_nodes, :2], foot_stub(case))
    nl = ring.shape[1]
    tie = TieSet(name="tie_base", solid_part="base", solid_nodes=ring.T.ravel(),
                 shell_nodes=np.tile(base_nodes, nl), zeta=np.repeat(np.linspace(-1.0, 1.0, nl), base_nodes.size),
                 coupling=case.mesh.stub_tie if foot_stub(case)[0] else "rigid")
    return part, tie, tags


def nominal_case(case: Case) -> Case:
    """The perfect device of ``case``: no point masses, thickness harmonics or ovality, every
    ceramic at its nominal place. The base design depends on nothing else of the wall."""
    import dataclasses

    from gyrofem.fem.case import Imperfections
    ceramics = tuple(dataclasses.replace(c, dtheta=0.0, dz=0.0, rotation=0.0) for c in case.ceramics)
    return dataclasses.replace(case, imperfections=Imperfections(), ceramics=ceramics)


def layout_symmetry(case: Case) -> int:
    """Order S of the nominal ceramic layout's rotational symmetry (count if equally spaced, else 1;
    8 without plates). The base section is made S-fold symmetric too (its centre has N/6-fold
    symmetry, and a V-fold mesh splits the n pair when V divides 2n: without plates S = 8 keeps a
    plain cylinder's n = 2 pair degenerate on coarse grids, where 24 elements around gave V = 4)."""
    n = len(case.ceramics)
    if n == 0:
        return 8
    th = np.sort(np.mod([c.theta for c in case.ceramics], 2 * np.pi))
    gaps = np.diff(np.append(th, th[0] + 2 * np.pi))
    return n if np.allclose(gaps, 2 * np.pi / n, atol=1e-12) else 1


def nominal_grid(case: Case):
    """(nominal case, its patches, its wall grid): the lattice the base is meshed on, N a multiple
    of 6·S (S = ``layout_symmetry``)."""
    from gyrofem.meshes.layout import build_grid, build_patches
    nom = nominal_case(case)
    patches = build_patches(nom)
    return nom, patches, build_grid(nom, patches, multiple_of=6 * layout_symmetry(nom))


def own_foot(case: Case):
    """The base's own wall ring: the (2N, 3) inner, mid and outer points at z = 0 of the nominal
    device's wall lattice (``nominal_case``; N a multiple of 6·S, S = ``layout_symmetry``), so the
    ring is S-fold symmetric whatever the imperfections, and coincides with the foot of a perfect
    wall meshed with the same settings."""
    from gyrofem.meshes.wall import surface_points
    nom, patches, grid = nominal_grid(case)
    theta = grid.theta
    top, bottom = surface_points(nom, patches, theta, np.full_like(theta, foot_stub(case)[1]))
    return bottom, 0.5 * (top + bottom), top


def build_own_base(case: Case, shell: ShellMesh):
    """The "base" SolidPart on its own wall ring (``own_foot``: one mesh per base design, whatever
    the wall), its :class:`FootTie` to the wall (non-conforming; fem/assembly/assemble.py), its
    element tags, and the wall's extra solid parts and tie sets. Used by ``[base] model =
    "superelement"``. Without a foot stub the FootTie ties the shell's foot; with one
    (meshes.layout.foot_stub) the stub is the wall's own (``build_wall_stub``: it follows the
    wall's thickness and ovality), the shell is tied on its top and the stub's bottom nodes are the
    FootTie's dependent side on the nominal base, so the base never sees the wall's imperfections."""
    bottom, mid, top = own_foot(case)
    part, ring, faces, tags = _base_part(case, bottom[:, :2], mid[:, :2], top[:, :2])
    theta = np.arctan2(mid[:, 1], mid[:, 0])
    common = dict(name="tie_base", solid_part="base", ring_nodes=ring, line_theta=theta,
                  line_thickness=np.linalg.norm(top - bottom, axis=1), faces=faces)
    if not foot_stub(case)[0]:
        tie = FootTie(**common, shell_nodes=np.asarray(shell.node_sets["base_edge"], dtype=np.int64))
        return part, tie, tags, (), ()
    stub, stub_tie, stub_bottom = build_wall_stub(case, shell)
    tie = FootTie(**common, shell_nodes=np.zeros(0, np.int64), dependent_part=stub.name,
                  dependent_nodes=stub_bottom.ravel())
    return part, tie, tags, (stub,), (stub_tie,)


def build_wall_stub(case: Case, shell: ShellMesh):
    """The wall's foot below the shell (z ∈ [0, h_s], meshes.layout.foot_stub) as a hexahedron27
    part "foot_stub" (the wall's material; the foot's own inner … outer points extruded
    vertically — below h_s the wall has no flats or plates, and its thickness harmonics and
    ovality do not depend on z; layers graded from z = 0 by CORNER_GRADING; ``[mesh]
    wall_ring_elements`` n across the wall), its TieSet to the shell's foot (z = h_s: the 2n + 1
    nodes of each line at ζ = −1 … +1; coupling ``[mesh] stub_tie``) and its (2N, 2n + 1) bottom
    nodes (z = 0; inner … mid … outer per lattice line)."""
    layers, height = foot_stub(case)
    foot = np.asarray(shell.node_sets["base_edge"], dtype=np.int64)
    nw = case.mesh.wall_ring_elements
    bottom, top = shell.bottom[foot, :2], shell.top[foot, :2]
    wall = np.stack([bottom + (top - bottom) * (i / (2 * nw)) for i in range(2 * nw + 1)])    # (2nw+1, 2N, 2)
    wall[nw] = shell.mid[foot, :2]
    quads = _lattice_quads(wall[..., 0], wall[..., 1], periodic=True)
    scale = float(np.abs(wall).max())
    ids2d, pts2d = merge_coincident(quads.reshape(-1, 2), 1e-9 * scale)
    conn2d = ids2d.reshape(-1, 9)
    z = height * _graded_levels(layers, CORNER_GRADING)
    K = z.size
    elements = np.concatenate([conn2d[:, _QUAD_OF_HEX] * K + (2 * k + np.array(_LEVEL_OF_HEX))[None, :]
                               for k in range(layers)])
    points = np.column_stack([np.repeat(pts2d, K, axis=0), np.tile(z, len(pts2d))])
    from scipy.spatial import cKDTree
    d, i2d = cKDTree(pts2d).query(wall.reshape(-1, 2))
    assert d.max() < 1e-9 * scale
    i2d = i2d.reshape(len(wall), -1).T                                                          # (2N, 2nw+1)
    stub = SolidPart(name="foot_stub", points=points, elements=elements, material=case.cylinder.material)
    top_nodes = i2d * K + (K - 1)
    tie = TieSet(name="tie_stub", solid_part="foot_stub", solid_nodes=top_nodes.T.ravel(),
                 shell_nodes=np.tile(foot, len(wall)), zeta=np.repeat(np.linspace(-1.0, 1.0, len(wall)), foot.size),
                 coupling=case.mesh.stub_tie)
    return stub, tie, i2d * K


def conforming_tie(tie: FootTie, shell: ShellMesh, part: SolidPart, tol: float = 1e-12) -> TieSet:
    """The rigid-fibre :class:`TieSet` equivalent to ``tie`` when every foot node coincides
    with a ring line (a perfect wall on the base's lattice): ring node (j, l) follows foot node k
    at ζ_l (the line's m nodes at ζ = −1 … +1 evenly). Raises ValueError where a foot point has no
    coincident ring node."""
    from scipy.spatial import cKDTree
    foot = np.asarray(tie.shell_nodes, np.int64)
    ring = np.asarray(tie.ring_nodes, np.int64)
    solid, shell_nodes, zeta = [], [], []
    for lev, z in enumerate(np.linspace(-1.0, 1.0, ring.shape[1])):
        pts = shell.mid[foot] + z * 0.5 * (shell.top - shell.bottom)[foot]
        d, j = cKDTree(part.points[ring[:, lev]]).query(pts)
        if d.max() > tol * max(1.0, float(np.abs(part.points).max())):
            raise ValueError("conforming_tie: the wall's foot does not coincide with the base's ring lines")
        solid.append(ring[j, lev]); shell_nodes.append(foot); zeta.append(np.full(foot.size, z))
    return TieSet(name=tie.name, solid_part=tie.solid_part, solid_nodes=np.concatenate(solid),
                  shell_nodes=np.concatenate(shell_nodes), zeta=np.concatenate(zeta))
