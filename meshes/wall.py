"""The cylinder wall as a quad9 degenerated-shell mesh with exact flats, imperfections and
ceramic footprints.

Surface points of a node at (θ, z) (director radial, e_r = (cos θ, sin θ, 0)):

* bottom (inner) = (a(θ) - h(θ)/2) e_r + z e_z
* top (outer)    = (a(θ) + h(θ)/2) e_r + z e_z, except on a flat (θ_f, plane distance d), where
  top = (d / cos(θ - θ_f)) e_r + z e_z lies exactly on the plane {x · e_r(θ_f) = d}.

a(θ) = a0 + δ cos 2(θ - φ) (ovality), h(θ) = h0 (1 + Σ a_k cos k(θ - φ_k)) (thickness harmonics).
The flat's ends in z are a step in reality; the shell represents it as a ramp over the adjacent
element row (the nodes on the flat's edges are on the plane).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gyrofem.fem.case import Case, inner_radius_at, outer_radius_at
from gyrofem.fem.errors import GyrofemInputError
from gyrofem.meshes.lattice import quad9_block
from gyrofem.meshes.layout import Grid, plate_feet
from gyrofem.meshes.types import ShellMesh


@dataclass(frozen=True)
class PatchNodes:
    """Shell node lattice of a ceramic footprint: ``ids`` (2 n_w + 1, 2 n_l + 1), ξ along the
    ceramic's width axis, η along its length axis."""
    patch: int
    ids: np.ndarray
    elements: np.ndarray        # shell element indices under the ceramic


def _e_r(theta):
    return np.stack([np.cos(theta), np.sin(theta), np.zeros_like(theta)], axis=-1)


def surface_points(case: Case, patches: tuple, theta, z, patch_index=None, s=None):
    """Top and bottom points (n, 3) of nodes at (θ, z). Nodes inside or on the edge of a flat
    get top points on its plane (``patch_index``/``s`` force the patch and its s-coordinate)."""
    theta = np.asarray(theta, dtype=float)
    z = np.asarray(z, dtype=float)
    imp = case.imperfections
    e_r = _e_r(theta)
    e_z = np.stack([np.zeros_like(z), np.zeros_like(z), z], axis=-1)
    top = outer_radius_at(case.cylinder, imp, theta)[:, None] * e_r + e_z
    bottom = inner_radius_at(case.cylinder, imp, theta)[:, None] * e_r + e_z
    tol = 1e-12
    for k, p in enumerate(patches):
        if p.plane_distance is None:
            continue
        if patch_index is not None:
            mask = np.asarray(patch_index) == k
        else:
            ss = p.s_of(theta)
            mask = ((ss >= p.s_min - tol) & (ss <= p.s_max + tol) & (z >= p.z_min - tol) & (z <= p.z_max + tol)
                    & (np.cos(theta - p.theta_c) > 0))
        if not mask.any():
            continue
        r = p.plane_distance / np.cos(theta[mask] - p.theta_c)
        top[mask] = r[:, None] * e_r[mask] + e_z[mask]
    return top, bottom


def _periodic(index, n):
    return np.mod(index, n)


def build_wall(case: Case, patches: tuple, grid: Grid):
    """ShellMesh of the wall and the ceramic footprint lattices (tuple of PatchNodes)."""
    NT, NZ = grid.theta.size, grid.z.size          # lattice sizes (2 N_θ periodic, 2 N_z + 1)
    removed = np.zeros((NT, NZ), dtype=bool)       # lattice nodes replaced by patch re-meshing
    removed_el = np.zeros((grid.n_theta, grid.n_z), dtype=bool)
    for k, p in enumerate(patches):
        if p.ceramic is None:
            continue
        I0, n_w = grid.patch_theta[k]
        J0, n_l = grid.patch_z[k]
        ii = _periodic(np.arange(I0 + 1, I0 + 2 * n_w), NT)
        removed[np.ix_(ii, np.arange(J0 + 1, J0 + 2 * n_l))] = True
        ei = _periodic(np.arange(I0 // 2, I0 // 2 + n_w), grid.n_theta)
        removed_el[np.ix_(ei, np.arange(J0 // 2, J0 // 2 + n_l))] = True
    # below the foot (a solid wall stub in the base stands there: meshes.layout.foot_stub) no shell
    j_foot = int(np.flatnonzero(np.isclose(grid.z, grid.foot_z, rtol=0, atol=1e-12))[0])
    removed[:, :j_foot] = True
    removed_el[:, :j_foot // 2] = True
    ids = np.full((NT, NZ), -1, dtype=np.int64)
    keep = ~removed
    ids[keep] = np.arange(keep.sum())
    TH, ZZ = np.meshgrid(grid.theta, grid.z, indexing="ij")
    TH = grid.node_theta(grid.z)                   # = grid.theta, or bent to the base's lattice at the foot
    theta_nodes, z_nodes = TH[keep], ZZ[keep]
    top, bottom = surface_points(case, patches, theta_nodes, z_nodes)
    tops, bottoms = [top], [bottom]
    n_nodes = top.shape[0]

    ext = np.concatenate([ids, ids[:1]], axis=0)    # periodic closure in θ
    elements = quad9_block(ext)
    el_index = np.arange(grid.n_theta * grid.n_z).reshape(grid.n_theta, grid.n_z)
    global_keep = ~removed_el.ravel()
    elements = [elements[global_keep]]
    n_elements = int(global_keep.sum())
    # element tags of the structured part (flat membership by element centre)
    centre_theta = np.concatenate([grid.theta[1::2]])
    centre_z = grid.z[1::2]
    kept_idx = el_index.ravel()[global_keep]
    kept_theta = centre_theta[kept_idx // grid.n_z]
    kept_z = centre_z[kept_idx % grid.n_z]
    tags = {}
    patch_nodes = []
    for k, p in enumerate(patches):
        if p.flat is not None:
            ss = p.s_of(kept_theta)
            inside = (ss > p.s_min) & (ss < p.s_max) & (kept_z > p.z_min) & (kept_z < p.z_max) & (np.cos(kept_theta - p.theta_c) > 0)
            tags[f"flat_{p.flat}"] = list(np.flatnonzero(inside))
    for k, p in enumerate(patches):
        if p.ceramic is None:
            continue
        lattice, new_pts, new_el, under = _remesh_patch(case, patches, grid, k, ids, n_nodes, n_elements)
        tops.append(new_pts[0])
        bottoms.append(new_pts[1])
        n_nodes += new_pts[0].shape[0]
        elements.append(new_el)
        all_new = np.arange(n_elements, n_elements + new_el.shape[0])
        if p.flat is not None:
            tags[f"flat_{p.flat}"] = list(tags.get(f"flat_{p.flat}", [])) + list(all_new)
        tags[f"under_ceramic_{p.ceramic.index}"] = list(n_elements + under)
        patch_nodes.append(PatchNodes(k, lattice, n_elements + under))
        n_elements += new_el.shape[0]
    elements = np.concatenate(elements).astype(np.int64)
    top = np.concatenate(tops)
    bottom = np.concatenate(bottoms)
    element_tags = {"wall": np.arange(elements.shape[0])}
    for name, idx in tags.items():
        element_tags[name] = np.asarray(sorted(idx), dtype=np.int64)
    base_nodes = ids[:, j_foot]
    lip_nodes = ids[:, -1]
    def edges(line):
        i = np.arange(grid.n_theta)
        return np.stack([line[2 * i], line[_periodic(2 * i + 2, NT)], line[2 * i + 1]], axis=1)
    shell = ShellMesh(top=top, bottom=bottom, elements=elements, element_tags=element_tags,
                      node_sets={"base_edge": base_nodes.copy(), "lip_edge": lip_nodes.copy()},
                      edge_sets={"base_edge": edges(base_nodes), "lip_edge": edges(lip_nodes)},
                      material=case.cylinder.material)
    return shell, tuple(patch_nodes), ids


def _perimeter(I0, n_w, J0, n_l, NT):
    """Lattice (I, J) of a patch boundary, counter-clockwise from its (s_min, z_min) corner."""
    I = list(range(I0, I0 + 2 * n_w)) + [I0 + 2 * n_w] * (2 * n_l) \
        + list(range(I0 + 2 * n_w, I0, -1)) + [I0] * (2 * n_l)
    J = [J0] * (2 * n_w) + list(range(J0, J0 + 2 * n_l)) \
        + [J0 + 2 * n_l] * (2 * n_w) + list(range(J0 + 2 * n_l, J0, -1))
    return np.mod(np.array(I), NT), np.array(J)


def _lattice_perimeter(a: np.ndarray) -> np.ndarray:
    """Entries of a (2n_w+1, 2n_l+1) lattice array around its boundary, same order as _perimeter."""
    return np.concatenate([a[:-1, 0], a[-1, :-1], a[:0:-1, -1], a[0, :0:-1]])


def _remesh_patch(case, patches, grid, k, ids, node_offset, element_offset):
    """Ceramic footprint grid + ruled ring to the patch boundary, in the patch's (s, z) plane."""
    p = patches[k]
    I0, n_w = grid.patch_theta[k]
    J0, n_l = grid.patch_z[k]
    NT = grid.theta.size
    bi, bj = _perimeter(I0, n_w, J0, n_l, NT)
    boundary_ids = ids[bi, bj]
    boundary_s = p.s_of(grid.theta[bi])
    boundary_z = grid.z[bj]
    # ceramic footprint lattice in (s, z)
    c = p.ceramic
    cr, sr = np.cos(c.rotation), np.sin(c.rotation)
    plate_pins, ring_pins = _patch_point_masses(case, p)
    a = _pinned_lattice(0.5 * c.width, n_w, [pa for pa, _ in plate_pins])
    b = _pinned_lattice(0.5 * c.length, n_l, [pb for _, pb in plate_pins])
    A, B = np.meshgrid(a, b, indexing="ij")
    cs = p.center[0] + A * cr - B * sr
    cz = p.center[1] + A * sr + B * cr
    lattice = np.full(A.shape, -1, dtype=np.int64)
    n_cer = A.size
    lattice.ravel()[:] = node_offset + np.arange(n_cer)
    # enough ring layers that the ring elements are not much longer than the wall's elements
    spec = case.mesh
    size = min(2 * np.pi * case.cylinder.mean_radius / spec.n_circumferential, case.cylinder.length / spec.n_axial)
    gap = np.hypot(boundary_s - _lattice_perimeter(cs), boundary_z - _lattice_perimeter(cz)).max()
    m = max(spec.frame_layers, int(np.ceil(gap / size - 0.25)))
    inner_ids0 = _lattice_perimeter(lattice)
    inner_s0, inner_z0 = _lattice_perimeter(cs), _lattice_perimeter(cz)
    # pair the plate's perimeter with the patch boundary by polar angle about the plate's centre
    # (shift the pairing by whole elements): a rotated plate's corners then meet the boundary
    # near their bisectors and the ring elements at those (reflex) corners stay convex
    P = boundary_s.size
    ang_b = np.arctan2(boundary_z - p.center[1], boundary_s - p.center[0])
    costs = []
    for shift in range(0, P, 2):
        ang_c = np.arctan2(np.roll(inner_z0, -shift) - p.center[1], np.roll(inner_s0, -shift) - p.center[0])
        costs.append((float(np.sum(np.abs(np.angle(np.exp(1j * (ang_b - ang_c)))))), shift))
    shifts = [sh for _, sh in sorted(costs)[:3]]
    feet = plate_feet(p)
    aligned = []
    if feet:    # the shift that puts each plate corner opposite its foot (meshes.layout.plate_feet)
        foot_index = [int(np.argmin(np.hypot(boundary_s - fs, boundary_z - fz))) for fs, fz in feet]
        corner_index = [0, 2 * n_w, 2 * n_w + 2 * n_l, 4 * n_w + 2 * n_l]   # plate corners on its perimeter
        cand = {(ci - fi) % P for ci, fi in zip(corner_index, foot_index)}
        aligned = sorted(cand)
    cer_el = quad9_block(lattice)

    def plate_lattice(shift, follow):
        """The plate's lattice (s, z), uniform, or (``follow``) with its corner parameters along
        each side following the paired boundary nodes' projections (averaged over opposite sides):
        across a narrow gap the ring elements then are rectangles rather than sheared slivers."""
        if not follow:
            return cs, cz
        paired = np.roll(np.arange(P), shift)       # plate perimeter index i <- boundary node paired[i]
        bs_, bz_ = boundary_s[paired], boundary_z[paired]
        pa = (bs_ - p.center[0]) * cr + (bz_ - p.center[1]) * sr
        pb = -(bs_ - p.center[0]) * sr + (bz_ - p.center[1]) * cr
        w2, l2 = 2 * n_w, 2 * n_l
        a_bot = pa[0:w2 + 1:2]
        a_top = pa[w2 + l2:2 * w2 + l2 + 1:2][::-1]
        b_right = pb[w2:w2 + l2 + 1:2]
        b_left = np.append(pb[2 * w2 + l2::2], pb[0])[::-1]
        out = []
        for u, v, half, n in ((a_bot, a_top, 0.5 * c.width, n_w), (b_right, b_left, 0.5 * c.length, n_l)):
            x = np.clip(0.5 * (u + v), -half, half)
            x[0], x[-1] = -half, half
            if np.any(np.diff(x) < 0.2 * 2 * half / n):
                x = np.linspace(-half, half, n + 1)
            pins = [pin[len(out)] for pin in plate_pins]
            out.append(_pinned_lattice(half, n, pins, x))
        A2, B2 = np.meshgrid(out[0], out[1], indexing="ij")
        return p.center[0] + A2 * cr - B2 * sr, p.center[1] + A2 * sr + B2 * cr

    def attempt(shift, layers, method, follow=False, pin_rank=0):
        cs_, cz_ = plate_lattice(shift, follow)
        inner_s, inner_z = np.roll(_lattice_perimeter(cs_), -shift), np.roll(_lattice_perimeter(cz_), -shift)
        layer_s, layer_z = _ring_layers(boundary_s, boundary_z, inner_s, inner_z, layers, method, ring_pins, pin_rank)
        next_id = node_offset + n_cer
        ring_ids = [boundary_ids]
        for _ in range(layer_s.shape[0]):
            ring_ids.append(next_id + np.arange(boundary_s.size))
            next_id += boundary_s.size
        ring_ids.append(np.roll(inner_ids0, -shift))
        ring = np.stack(ring_ids, axis=1)                     # (P, 2m+1), periodic along axis 0
        ring = np.concatenate([ring, ring[:1]], axis=0)
        ring_el = quad9_block(ring)
        new_s = [cs_.ravel()] + list(layer_s)
        new_z = [cz_.ravel()] + list(layer_z)
        q = _min_corner_quality(ring_el, np.concatenate(new_s), np.concatenate(new_z),
                                node_offset, boundary_ids, boundary_s, boundary_z)
        return q, ring_el, new_s, new_z

    # the first construction that works (straight or Laplace-smoothed layers) is kept unless its
    # elements are badly distorted (nearly touching rotated plates); then the best of a wider
    # search (more shifts and layers, a plate lattice following the boundary) is taken
    best = None
    for shift, layers, method in [(sh, layers, meth) for sh in shifts for layers, meth in
                                  [(m, "straight")] + [(j, "laplace") for j in range(max(m, 2), max(m, 2) + 3)]]:
        if ring_pins and layers < 2:
            layers = 2
        trial = attempt(shift, layers, method)
        if best is None or trial[0] > best[0]:
            best = trial
        if trial[0] > 0:
            break
    if best[0] < RING_QUALITY:
        for shift in aligned + [sh for _, sh in sorted(costs)[:4] if sh not in aligned]:
            for follow in (False, True):
                for layers, method in [(m, "straight")] + [(j, meth) for j in range(max(m, 2), max(m, 2) + (6 if ring_pins else 3))
                                                          for meth in SMOOTHERS]:
                    for rank in range(4 if ring_pins else 1):
                        trial = attempt(shift, max(layers, 2) if ring_pins else layers, method, follow, rank)
                        if trial[0] > best[0]:
                            best = trial
    q, ring_el, new_s, new_z = best
    if not q > 0:
        if ring_pins or plate_pins:
            raise GyrofemInputError(f"imperfections.point_masses: no valid mesh of ceramic {c.index}'s patch has a node "
                                    "at the point mass(es) inside it; move the mass a little")
        raise GyrofemInputError(f"ceramics: ceramic {c.index} is rotated/misplaced too far for its patch: the "
                                "elements between the ceramic and the flat's (patch's) edge would invert")
    s_all = np.concatenate(new_s)
    z_all = np.concatenate(new_z)
    theta_all = p.theta_of(s_all)
    top, bottom = surface_points(case, patches, theta_all, z_all,
                                 patch_index=np.full(s_all.size, k) if p.plane_distance is not None else np.full(s_all.size, -1))
    if p.plane_distance is not None:
        # exact plane point from (s, z), identical to the radial projection
        n = np.array([np.cos(p.theta_c), np.sin(p.theta_c), 0.0])
        tvec = np.array([-np.sin(p.theta_c), np.cos(p.theta_c), 0.0])
        top = p.plane_distance * n + s_all[:, None] * tvec + z_all[:, None] * np.array([0, 0, 1.0])
    elements = np.concatenate([cer_el, ring_el])
    under = np.arange(cer_el.shape[0])
    return lattice, (top, bottom), elements, under


def _patch_point_masses(case, p) -> tuple:
    """Point masses strictly inside the re-meshed patch ``p`` (on its boundary they sit on grid
    lines already): (plate pins as plate-frame (a, b), ring pins as patch (s, z))."""
    c = p.ceramic
    cr, sr = np.cos(c.rotation), np.sin(c.rotation)
    plate, ring = [], []
    tol = 1e-12
    for pm in case.imperfections.point_masses:
        d = (pm.theta - p.theta_c + np.pi) % (2 * np.pi) - np.pi
        if abs(d) > np.pi / 2:
            continue
        s, z = float(p.s_of(pm.theta)), pm.z
        if not (p.s_min + tol < s < p.s_max - tol and p.z_min + tol < z < p.z_max - tol):
            continue
        a = (s - p.center[0]) * cr + (z - p.center[1]) * sr
        b = -(s - p.center[0]) * sr + (z - p.center[1]) * cr
        if abs(a) <= 0.5 * c.width * (1 + 1e-9) and abs(b) <= 0.5 * c.length * (1 + 1e-9):
            plate.append((min(max(a, -0.5 * c.width), 0.5 * c.width), min(max(b, -0.5 * c.length), 0.5 * c.length)))
        else:
            ring.append((s, z))
    return plate, ring


def _pinned_lattice(half, n, pins, corners=None):
    """Quadratic lattice (2n + 1,) on [-half, half] (corner values ``corners`` or uniform) with the
    nearest interior corner moved onto each pin value (a point mass under the plate then has a
    node; a pin on the plate's edge needs none); mid-nodes at the midpoints."""
    x = np.linspace(-half, half, n + 1) if corners is None else np.array(corners, dtype=float)
    for v in pins:
        if np.min(np.abs(x - v)) <= 1e-12 * half:
            continue
        i = 1 + int(np.argmin(np.abs(x[1:-1] - v)))
        x[i] = v
    if np.any(np.diff(x) <= 0):
        raise GyrofemInputError("imperfections.point_masses: two point masses under one ceramic are too close "
                                "together to get their own mesh lines; merge them")
    full = np.empty(2 * n + 1)
    full[::2] = x
    full[1::2] = 0.5 * (x[:-1] + x[1:])
    return full


def _ring_layers(bs, bz, cs, cz, m, method="straight", pins=(), pin_rank=0):
    """Interior lattice rows (2m-1, P) of the ring between the patch boundary (bs, bz) and the
    plate's perimeter (cs, cz), both (P,) lattice points in the same order. Element corners
    start on straight lines between paired points; for m ≥ 2 they are then smoothed with the
    boundaries fixed if ``method`` is "laplace" (60 Jacobi sweeps of the 4-neighbour average).
    ``pins`` (s, z): points (point masses) that must be element corners: the ``pin_rank``-th
    nearest free corner (0: the nearest) is moved onto each. Mid-side and centre
    nodes are then set to midpoints (straight element edges)."""
    P = bs.size
    t = np.arange(m + 1)[:, None] / m
    S = (1 - t) * bs[None, ::2] + t * cs[None, ::2]          # corner grid (m+1, P/2)
    Z = (1 - t) * bz[None, ::2] + t * cz[None, ::2]
    pinned = []
    for ps, pz in pins:         # a point mass in the ring: a near free element corner moves onto it
        dist = np.hypot(S[1:-1] - ps, Z[1:-1] - pz)
        order = np.argsort(dist, axis=None)
        i, j = np.unravel_index(order[min(pin_rank, order.size - 1)], dist.shape)
        pinned.append((1 + i, j, ps, pz))

    def pin(S, Z):
        for i, j, ps, pz in pinned:
            S[i, j], Z[i, j] = ps, pz
    pin(S, Z)
    if m >= 2 and method == "laplace":   # (pinned corners stay put)
        for _ in range(60):
            S[1:-1] = 0.25 * (S[:-2] + S[2:] + np.roll(S[1:-1], 1, axis=1) + np.roll(S[1:-1], -1, axis=1))
            Z[1:-1] = 0.25 * (Z[:-2] + Z[2:] + np.roll(Z[1:-1], 1, axis=1) + np.roll(Z[1:-1], -1, axis=1))
            pin(S, Z)
    full_s = np.zeros((2 * m + 1, P))
    full_z = np.zeros((2 * m + 1, P))
    full_s[::2, ::2], full_z[::2, ::2] = S, Z
    full_s[::2, 1::2] = 0.5 * (S + np.roll(S, -1, axis=1))
    full_z[::2, 1::2] = 0.5 * (Z + np.roll(Z, -1, axis=1))
    full_s[0], full_z[0], full_s[-1], full_z[-1] = bs, bz, cs, cz
    full_s[1::2] = 0.5 * (full_s[:-1:2] + full_s[2::2])
    full_z[1::2] = 0.5 * (full_z[:-1:2] + full_z[2::2])
    return full_s[1:-1], full_z[1:-1]


#: below this minimum corner quality (sine of the worst element corner angle) the mesher searches
#: further ring constructions for a better one
RING_QUALITY = 0.2
#: smoothers tried by the wider ring search (a Winslow elliptic smoother was tried too and never
#: won on pinched rings: smoothed layers bulge out of the narrow gaps, so it was dropped)
SMOOTHERS = ("laplace",)


def _min_corner_quality(elements, s_new, z_new, node_offset, boundary_ids, boundary_s, boundary_z) -> float:
    """Minimum over the re-meshed elements' corners of the scaled (s, z) Jacobian
    (e1 × e2)/(|e1| |e2|) = sin of the corner angle; > 0 for every corner means every quad is
    convex, so its bilinear (straight-edged quad9) map has a positive Jacobian everywhere."""
    n_max = max(int(elements.max()) + 1, node_offset + s_new.size)
    S = np.full(n_max, np.nan)
    Z = np.full(n_max, np.nan)
    S[node_offset:node_offset + s_new.size] = s_new
    Z[node_offset:node_offset + z_new.size] = z_new
    S[boundary_ids] = boundary_s
    Z[boundary_ids] = boundary_z
    s, z = S[elements[:, :4]], Z[elements[:, :4]]
    worst = np.inf
    for c in range(4):
        p, q, r = c, (c + 1) % 4, (c + 3) % 4
        e1s, e1z = s[:, q] - s[:, p], z[:, q] - z[:, p]
        e2s, e2z = s[:, r] - s[:, p], z[:, r] - z[:, p]
        cross = (e1s * e2z - e1z * e2s) / (np.hypot(e1s, e1z) * np.hypot(e2s, e2z))
        cross = np.where(np.isfinite(cross), cross, -1.0)
        worst = min(worst, float(cross.min()))
    return worst
