"""Layout of the wall mesh: patches (flats and ceramics) and the global (θ, z) node lattice.

The wall is a structured quad9 grid in (θ, z) whose element lines pass through every break
point: the θ and z edges of every flat and of every ceramic patch, every point mass, the base and
the lip. A *patch* is a rectangle of that grid in local coordinates (s, z):

* on a flat (``plane_distance`` d): s is the in-plane tangential coordinate, θ = θ_f + atan(s/d);
* on the curved surface: s = R_o (θ - θ_c) (arc length at the outer radius).

A patch that carries a ceramic is re-meshed inside (``meshes.wall``): the ceramic's footprint,
possibly misplaced and rotated, becomes its own grid of n_w × n_l elements, joined to the patch
boundary by a ring of quadrilaterals (the plate's perimeter nodes paired with the boundary's by
polar angle about the plate's centre; straight ruled layers, Laplace-smoothed and with more
layers when needed to keep every element convex; when the plate's corners nearly touch the
patch edge, grid lines through the corners' feet (``plate_feet``) with matching element counts
(``_foot_ranges``) let each corner pair with the boundary node right opposite it), so that
element edges follow the ceramic's edges exactly. A flat's side edges are where its plane meets
the (possibly imperfect) outer surface (``flat_edges``). Inside flats, lattice values are uniform in s (so element edges on the plane are
straight and mid-nodes at their midpoints); elsewhere uniform in θ and z.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from gyrofem.fem.case import Case, Ceramic, ceramic_footprint
from gyrofem.fem.errors import GyrofemInputError

TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class Patch:
    theta_c: float              # reference angle: flat normal, or the ceramic centre [rad]
    s_min: float
    s_max: float
    z_min: float
    z_max: float
    plane_distance: float | None    # flat plane distance d, None on the curved surface
    outer_radius: float             # nominal R_o (maps s on the curved surface)
    flat: int | None = None         # flat index
    ceramic: Ceramic | None = None
    corners: tuple = ()             # ceramic footprint corners (4, 2) in (s, z)
    center: tuple = ()              # ceramic centre (s, z)

    def theta_of(self, s):
        s = np.asarray(s, dtype=float)
        if self.plane_distance is not None:
            return self.theta_c + np.arctan2(s, self.plane_distance)
        return self.theta_c + s / self.outer_radius

    def s_of(self, theta):
        d = np.asarray(theta, dtype=float) - self.theta_c
        d = (d + math.pi) % TWO_PI - math.pi
        if self.plane_distance is not None:
            return self.plane_distance * np.tan(d)
        return self.outer_radius * d

    @property
    def theta_range(self) -> tuple:
        return float(self.theta_of(self.s_min)), float(self.theta_of(self.s_max))


def build_patches(case: Case) -> tuple:
    """One patch per flat (carrying its ceramic, if any) and per curved-bonded ceramic."""
    cyl = case.cylinder
    Ro = cyl.outer_radius
    flats = {f.index: f for f in case.flats}
    on_flat = {c.flat: c for c in case.ceramics if c.flat is not None}
    patches = []
    for f in case.flats:
        c = on_flat.get(f.index)
        corners, center = ((), ())
        if c is not None:
            corners, s_c, z_c = ceramic_footprint(c, cyl, f)
            center = (s_c, z_c)
        s_lo, s_hi = flat_edges(case, f)
        if c is not None:
            _check_plate_on_flat(c, f, corners, s_lo, s_hi)
        patches.append(Patch(f.theta, s_lo, s_hi, f.z_center - 0.5 * f.length,
                             f.z_center + 0.5 * f.length, f.plane_distance, Ro, f.index, c,
                             tuple(corners), center))
    for c in case.ceramics:
        if c.flat is not None:
            continue
        corners, s_c, z_c = ceramic_footprint(c, cyl, None)
        corners = np.array(corners)
        m_s, m_z = _curved_margins(case.mesh.curved_margin * min(c.width, c.length), c)
        z_lo = max(corners[:, 1].min() - m_z, 0.0)
        z_hi = min(corners[:, 1].max() + m_z, cyl.length)
        patches.append(Patch(c.theta + c.dtheta, corners[:, 0].min() - m_s, corners[:, 0].max() + m_s,
                             z_lo, z_hi, None, Ro, None, c, tuple(map(tuple, corners)), (s_c, z_c)))
    _check_disjoint(patches)
    del flats
    return tuple(patches)


def flat_edges(case: Case, f) -> tuple:
    """In-plane coordinates (s_lo, s_hi) of a flat's side edges. The flat is the plane at distance
    d (``plane_distance``, from the case's nominal width/depth) from the axis, i.e. the cut is
    referenced to the tube's axis, as in a fixture; its side edges are where that plane meets the
    outer surface. For the nominal tube that is s = ±w/2. With thickness harmonics or ovality the
    outer radius R_o(θ) = a(θ) + h(θ)/2 differs from R_o, so the edges move: each is the first root
    φ > 0 of R_o(θ_f ± φ) cos φ = d (s = ±d tan φ), so that the shell's top surface is continuous
    across the edge (plane on the flat, perturbed cylinder beyond) instead of stepping there."""
    from gyrofem.fem.case import inner_radius_at, outer_radius_at
    imp = case.imperfections
    if not imp.thickness_harmonics and imp.ovality is None:
        return -0.5 * f.width, 0.5 * f.width
    from scipy.optimize import brentq
    d = f.plane_distance
    phi_nom = math.atan2(0.5 * f.width, d)
    out = []
    for sign in (-1.0, 1.0):
        g = lambda phi: float(outer_radius_at(case.cylinder, imp, np.array([f.theta + sign * phi]))[0]) * math.cos(phi) - d
        if g(0.0) <= 0:
            raise GyrofemInputError(f"flats: flat {f.index}: the imperfect outer surface at θ = {math.degrees(f.theta):g}° "
                                    "lies inside the flat's plane (imperfections deeper than the flat)")
        phis = np.linspace(0.0, min(4 * phi_nom, math.pi / 4), 801)
        vals = outer_radius_at(case.cylinder, imp, f.theta + sign * phis) * np.cos(phis) - d     # g, vectorised
        k = np.flatnonzero(vals <= 0)
        if k.size == 0:
            raise GyrofemInputError(f"flats: flat {f.index}: its plane does not meet the imperfect outer surface "
                                    f"within {math.degrees(phis[-1]):.3g}° of its centre")
        phi = brentq(g, phis[k[0] - 1], phis[k[0]], xtol=1e-15, rtol=1e-15)
        out.append(sign * d * math.tan(phi))
    # the flat must not cut through the imperfect inner surface either
    phis = np.linspace(math.atan2(out[0], d), math.atan2(out[1], d), 201)
    if np.any(d / np.cos(phis) <= inner_radius_at(case.cylinder, imp, f.theta + phis)):
        raise GyrofemInputError(f"flats: flat {f.index}: with the thickness harmonics/ovality its plane cuts "
                                "through the inner surface")
    return out[0], out[1]


def _check_plate_on_flat(c: Ceramic, f, corners, s_lo: float, s_hi: float):
    """The loader checks the plate against the nominal flat; with imperfections the edges move."""
    if abs(s_lo + 0.5 * f.width) < 1e-15 and abs(s_hi - 0.5 * f.width) < 1e-15:
        return
    clearance = 1e-3 * min(f.width, f.length)
    for s, _ in corners:
        if not (s_lo + clearance < s < s_hi - clearance):
            raise GyrofemInputError(f"ceramics: ceramic {c.index} does not fit inside flat {f.index} once the thickness "
                                    f"harmonics/ovality move its edges to s = {s_lo * 1e3:.4g} .. {s_hi * 1e3:.4g} mm "
                                    f"(corner at s = {s * 1e3:.4g} mm)")


def _curved_margins(margin: float, c: Ceramic) -> tuple:
    """Margins (s, z) of the patch around a rotated plate on the curved surface such that the
    straight ruled ring elements at its corners stay convex (rotations up to ~18°; beyond, the
    plain ``margin`` around the plate's bounding box): the line from a plate corner to the patch
    corner must stay inside the corner's exterior wedge, which needs
    m_s > tan|ψ| (w sin|ψ| + m_z) and m_z > tan|ψ| (l sin|ψ| + m_s); we take 1.5 × these."""
    psi = abs(c.rotation)
    if psi < 1e-12:
        return margin, margin
    k = 1.5 * math.tan(psi)
    if k >= 0.5:    # beyond ~18° these margins grow fast: keep the plain margin around the bounding
        return margin, margin   # box and let the ring search (meshes.wall) find convex elements
    sw, sl = c.width * math.sin(psi), c.length * math.sin(psi)
    m_s = (margin + k * sw + k * (margin + k * sl)) / (1 - k * k)
    m_z = margin + k * (sl + m_s)
    return m_s, m_z


def _check_disjoint(patches: list):
    for i, p in enumerate(patches):
        for q in patches[i + 1:]:
            a0, a1 = p.theta_range
            b0, b1 = q.theta_range
            dc = abs(((0.5 * (a0 + a1) - 0.5 * (b0 + b1)) + math.pi) % TWO_PI - math.pi)
            if dc < 0.5 * (a1 - a0 + b1 - b0) and p.z_min < q.z_max and q.z_min < p.z_max:
                who = lambda r: f"ceramic {r.ceramic.index}" if r.ceramic is not None else f"flat {r.flat}"
                raise GyrofemInputError(f"ceramics: {who(p)} and {who(q)} are too close to be meshed "
                                        "(their patches overlap; reduce mesh.curved_margin or move them)")


#: a rotated plate whose corner comes closer to its patch edge than this fraction of the plate's
#: smaller side "pinches" the ring: grid lines are put through its corners' feet on the edges
PINCH_FRACTION = 0.05


def plate_feet(p: Patch) -> tuple:
    """Feet of a pinched rotated plate's corners on its patch boundary: ((s, z) per corner c0..c3,
    counter-clockwise from the plate's (-w/2, -l/2) corner), or () when the plate is not rotated
    or not close to the edge. Rotated counter-clockwise (ψ > 0) the corners c0, c1, c2, c3 lean
    towards the bottom, right, top and left edges; clockwise towards left, bottom, right, top.
    With a boundary node right opposite each corner the ring elements across the narrow gaps
    are thin but right-angled instead of sheared along the gap (which inverts them near the fit
    limit); the ring pairing is consistent when the four patch-corner segments cut off by the
    feet have equal element counts (see ``build_grid``)."""
    c = p.ceramic
    if c is None or abs(c.rotation) < 1e-12 or not p.corners:
        return ()
    gaps = [min(s - p.s_min, p.s_max - s, z - p.z_min, p.z_max - z) for s, z in p.corners]
    boxed = p.plane_distance is None and 1.5 * math.tan(abs(c.rotation)) >= 0.5    # see _curved_margins
    if min(gaps) >= PINCH_FRACTION * min(c.width, c.length) and not boxed:
        return ()
    edges = ("bottom", "right", "top", "left") if c.rotation > 0 else ("left", "bottom", "right", "top")
    limit = PINCH_FRACTION * min(c.width, c.length)
    for (s, z), edge, gap in zip(p.corners, edges, gaps):
        nearest = ("left", "right", "bottom", "top")[int(np.argmin((s - p.s_min, p.s_max - s, z - p.z_min, p.z_max - z)))]
        if gap < limit and nearest != edge and not boxed:
            return ()   # pinched by the misplacement, not the rotation: plain ring (its plate lattice follows the edge)
    return tuple(_bisector_foot(p, k, edge) for k, edge in enumerate(edges))


def _bisector_foot(p: Patch, k: int, edge: str) -> tuple:
    """Where the exterior angle bisector of plate corner k meets the patch edge ``edge``: the ring
    elements on both sides of the corner's radial line then get 135° there (a foot straight
    across would give 90° + ψ and 180° - ψ). Falls back to the perpendicular foot if the
    bisector misses that edge."""
    P = np.array(p.corners)
    c = P[k]
    e1, e2 = P[(k + 1) % 4] - c, P[(k - 1) % 4] - c
    d = -(e1 / np.linalg.norm(e1) + e2 / np.linalg.norm(e2))
    s, z = float(c[0]), float(c[1])
    perpendicular = {"bottom": (s, p.z_min), "top": (s, p.z_max), "left": (p.s_min, z), "right": (p.s_max, z)}[edge]
    if edge in ("bottom", "top"):
        target, axis, lo, hi = (p.z_min if edge == "bottom" else p.z_max), 1, p.s_min, p.s_max
    else:
        target, axis, lo, hi = (p.s_min if edge == "left" else p.s_max), 0, p.z_min, p.z_max
    if abs(d[axis]) < 1e-12:
        return perpendicular
    t = (target - c[axis]) / d[axis]
    hit = c + t * d
    other = hit[1 - axis]
    margin = 0.05 * (hi - lo)
    if t <= 0 or not (lo + margin < other < hi - margin):
        return perpendicular
    return (float(hit[0]), target) if axis == 1 else (target, float(hit[1]))


def _pinch_breaks(case: Case, patches: tuple) -> tuple:
    """Extra grid lines (θ values, z values) through the plates' corner feet (``plate_feet``)."""
    thetas, zs = [], []
    for p in patches:
        for s, z in plate_feet(p):
            if s in (p.s_min, p.s_max):
                zs.append(float(z))
            else:
                thetas.append(float(p.theta_of(s)))
    return thetas, zs


def _foot_ranges(p: Patch) -> tuple:
    """The four boundary ranges whose element counts must be equal for the ring pairing of a
    pinched plate's corners with their feet (``plate_feet``) to be consistent: (θ ranges in s,
    z ranges), two each. Boundary nodes counted counter-clockwise from the patch corner
    (s_min, z_min) with N elements on the axial ends and M on the sides, the feet sit at N' = β
    (bottom), N + ρ (right), 2N + M - τ (top), 2N + 2M - λ (left), where β, τ count θ elements from
    s_min to the bottom/top foot and ρ, λ z elements from z_min to the right/left foot; the plate's
    corners sit at 0, N, N + M, 2N + M. One shift pairs all four iff β = ρ = N - τ = M - λ
    (rotated counter-clockwise, c0..c3 on bottom, right, top, left) or λ = τ = N - β = M - ρ
    (clockwise, c0..c3 on left, bottom, right, top). Returns () if the feet are not one per edge."""
    feet = plate_feet(p)
    if not feet:
        return ()
    bottom = [s for s, z in feet if z == p.z_min]
    top = [s for s, z in feet if z == p.z_max]
    right = [z for s, z in feet if s == p.s_max]
    left = [z for s, z in feet if s == p.s_min]
    if not (len(bottom) == len(top) == len(right) == len(left) == 1):
        return ()
    if p.ceramic.rotation > 0:
        return ((p.s_min, bottom[0]), (top[0], p.s_max)), ((p.z_min, right[0]), (left[0], p.z_max))
    return ((p.s_min, top[0]), (bottom[0], p.s_max)), ((p.z_min, left[0]), (right[0], p.z_max))


def _raise_range_counts(starts, ends, counts, lo, hi, K):
    """Add elements to the longest segment inside [lo, hi] until the range holds K; returns the
    range's count before."""
    m = (starts >= lo - 1e-12) & (ends <= hi + 1e-12)
    n = int(counts[m].sum())
    if n < K and m.any():
        idx = np.flatnonzero(m)
        counts[idx[np.argmax(ends[idx] - starts[idx])]] += K - n
    return n


def _corner_counts(patches, z_starts, z_ends, z_counts) -> dict:
    """For each pinched patch (``_foot_ranges``): the common count K = max over its four ranges
    (θ counts estimated from the patch's forced minimum, 1 per segment), the z ranges raised to K
    in ``z_counts`` in place; returns {patch index: (K, θ ranges in s)} for the θ lattice."""
    out = {}
    for k, p in enumerate(patches):
        ranges = _foot_ranges(p)
        if not ranges:
            continue
        K = max(_raise_range_counts(z_starts, z_ends, z_counts, lo, hi, 0) for lo, hi in ranges[1])
        K = max(K, 1)
        for lo, hi in ranges[1]:
            _raise_range_counts(z_starts, z_ends, z_counts, lo, hi, K)
        out[k] = (K, ranges[0])
    return out


@dataclass(frozen=True)
class Grid:
    """Global quadratic lattice: ``theta`` (2 N_θ,) periodic, ``z`` (2 N_z + 1,)."""
    theta: np.ndarray
    z: np.ndarray
    patch_theta: tuple          # per patch: (I0, n_w) lattice start index and element count
    patch_z: tuple              # per patch: (J0, n_l)
    theta_counts: tuple = ()    # elements per θ segment between breaks (starting at the first break)
    #: the lattice's θ at the foot z = 0 (None: = theta): the nominal device's, blended linearly
    #: into ``theta`` up to z = ``foot_blend_z`` (below every patch and point mass)
    theta_foot: np.ndarray | None = None
    foot_blend_z: float = 0.0
    #: height of the shell's foot: 0, or the top of a solid wall stub in the base
    #: (``foot_stub``); the lattice below it is not meshed as shell, and ``theta_foot`` holds there
    foot_z: float = 0.0

    def node_theta(self, z) -> np.ndarray:
        """(2 N_θ, len(z)) θ of the lattice nodes at heights ``z``."""
        z = np.atleast_1d(np.asarray(z, float))
        th = np.broadcast_to(self.theta[:, None], (self.theta.size, z.size)).copy()
        if self.theta_foot is None or self.foot_blend_z <= self.foot_z:
            return th
        w = np.clip((z - self.foot_z) / (self.foot_blend_z - self.foot_z), 0.0, 1.0)
        blended = self.theta_foot[:, None] + w[None, :] * (self.theta - self.theta_foot)[:, None]
        return np.where(w[None, :] >= 1.0, th, blended)

    @property
    def n_theta(self) -> int:
        return self.theta.size // 2

    @property
    def n_z(self) -> int:
        return (self.z.size - 1) // 2


def _segment_counts(lengths, target, forced):
    counts = np.maximum(1, np.ceil(np.asarray(lengths) / target - 1e-9)).astype(int)
    return np.maximum(counts, forced)


def _make_multiple(counts, lengths, owner, multiple):
    """Raise the segment counts until their sum is a multiple of ``multiple``, adding elements
    to whole classes of equivalent segments (same length, count and kind) so that a symmetric
    layout keeps its symmetry (an 8-fold device must keep a degenerate n = 2 pair); among the
    smallest additions, the one that refines the coarsest segments wins."""
    import itertools
    total = int(counts.sum())
    if total % multiple == 0:
        return counts
    keys = [(int(c), round(float(l) * 1e9), bool(o >= 0)) for c, l, o in zip(counts, lengths, owner)]
    classes = {}
    for i, k in enumerate(keys):
        classes.setdefault(k, []).append(i)
    groups = list(classes.values())
    best = None
    if len(groups) <= 8:
        for combo in itertools.product(range(7), repeat=len(groups)):
            add = sum(k * len(g) for k, g in zip(combo, groups))
            if add == 0 or (total + add) % multiple:
                continue
            coarse = -sum(k * lengths[g[0]] / counts[g[0]] for k, g in zip(combo, groups))
            if best is None or (add, coarse) < best[:2]:
                best = (add, coarse, combo)
    counts = counts.copy()
    if best is not None:
        for k, g in zip(best[2], groups):
            counts[g] += k
        return counts
    while counts.sum() % multiple:          # no symmetric choice: refine the coarsest free segment
        free = np.where(owner < 0, lengths / counts, 0.0)
        counts[np.argmax(free if free.any() else lengths / counts)] += 1
    return counts


def build_grid(case: Case, patches: tuple, multiple_of: int = 1, like: Grid | None = None, _z_only: bool = False):
    """Global (θ, z) lattice through all patch edges and point masses (the wall's own features
    only: a superelement base has its own mesh, meshes.base.build_own_base).

    ``like`` (the nominal device's grid, on which the base is meshed): when the case's θ breaks
    without its point masses are as many as ``like``'s segments (thickness harmonics, ovality and
    misplaced plates only move them), each segment keeps ``like``'s element count, so the foot's
    nodes stay on (or within the breaks' displacement of) the base's lattice lines; each point
    mass outside the patches then splits only the lattice element that contains it
    (``_split_for_masses``). Otherwise the lattice is built afresh."""
    if like is not None and like.theta_counts and case.imperfections.point_masses:
        outside = all(not any(_in_theta_range(p, m.theta) for p in patches) for m in case.imperfections.point_masses)
        if outside:
            bare = dataclasses.replace(case, imperfections=dataclasses.replace(case.imperfections, point_masses=()))
            grid = build_grid(bare, patches, multiple_of, like)
            zgrid = build_grid(case, patches, multiple_of, _z_only=True)   # z lattice with the masses' lines
            if grid.theta_counts == like.theta_counts and zgrid is not None:
                grid = dataclasses.replace(grid, z=zgrid.z, patch_z=zgrid.patch_z,
                                           foot_blend_z=_foot_blend_z(case, patches))
                return _split_for_masses(grid, [m.theta for m in case.imperfections.point_masses], multiple_of)
    cyl = case.cylinder
    spec = case.mesh
    pinch_theta, pinch_z = _pinch_breaks(case, patches)
    # ---- z
    zb = [0.0, cyl.length, foot_stub(case)[1]]
    for p in patches:
        zb += [p.z_min, p.z_max]
    zb += [m.z for m in case.imperfections.point_masses]
    zb += pinch_z
    if spec.flat_step > 0:          # short ramps at the flats' axial ends (the real step)
        for p in patches:
            if p.plane_distance is not None:
                zb += [p.z_min - spec.flat_step, p.z_max + spec.flat_step]
    zb = np.unique(np.round(np.clip(zb, 0.0, cyl.length), 15))
    zb = zb[np.concatenate([[True], np.diff(zb) > 1e-12])]
    z_starts, z_ends = zb[:-1], zb[1:]
    z_forced = np.zeros(z_starts.size, dtype=int)
    for p in patches:
        inside = (z_starts >= p.z_min - 1e-12) & (z_ends <= p.z_max + 1e-12)
        for s in np.flatnonzero(inside):
            z_forced[s] = max(z_forced[s], math.ceil(spec.patch_elements * (z_ends[s] - z_starts[s]) / (p.z_max - p.z_min) - 1e-9))
    z_counts = _segment_counts(z_ends - z_starts, cyl.length / spec.n_axial, z_forced)
    corner_count = _corner_counts(patches, z_starts, z_ends, z_counts)
    z = np.concatenate([a + (b - a) * np.arange(2 * n) / (2 * n) for a, b, n in zip(z_starts, z_ends, z_counts)]
                       + [[cyl.length]])
    z_start_index = np.concatenate([[0], np.cumsum(2 * z_counts)[:-1]])
    if _z_only:         # the z lattice alone (None where the θ lattice would refine it: pinched plates)
        if corner_count:
            return None
        patch_z = []
        for p in patches:
            j0 = int(np.flatnonzero(np.isclose(z_starts, p.z_min, atol=1e-12, rtol=0))[0]) if p.z_min > 1e-12 else 0
            j1 = int(np.flatnonzero(np.isclose(z_ends, p.z_max, atol=1e-12, rtol=0))[0])
            patch_z.append((int(z_start_index[j0]), int(z_counts[j0:j1 + 1].sum())))
        return Grid(np.zeros(0), z, (), tuple(patch_z), foot_z=foot_stub(case)[1])
    # ---- θ
    breaks = [] if (patches or case.imperfections.point_masses) else [0.0]
    for p in patches:
        breaks += list(p.theta_range)
    breaks += [m.theta for m in case.imperfections.point_masses]
    breaks += pinch_theta
    breaks = np.sort(np.mod(breaks, TWO_PI))
    keep = np.concatenate([[True], np.diff(breaks) > 1e-9])
    breaks = breaks[keep]
    if breaks.size > 1 and breaks[-1] > TWO_PI - 1e-9:
        breaks = breaks[:-1]
    starts = breaks
    ends = np.append(breaks[1:], breaks[0] + TWO_PI)
    mids = 0.5 * (starts + ends)
    owner = np.full(starts.size, -1)
    for k, p in enumerate(patches):
        a0, a1 = p.theta_range
        rel = np.mod(mids - a0, TWO_PI)
        owner[rel < (a1 - a0)] = k
    target = TWO_PI / spec.n_circumferential
    forced = np.zeros(starts.size, dtype=int)
    for k, p in enumerate(patches):
        a0, a1 = p.theta_range
        segs = np.flatnonzero(owner == k)
        for s in segs:
            forced[s] = math.ceil(spec.patch_elements * (ends[s] - starts[s]) / (a1 - a0) - 1e-9)
    counts = _segment_counts(ends - starts, target, forced)
    fixed_counts = like is not None and len(like.theta_counts) == counts.size and not corner_count
    if fixed_counts:
        counts = np.asarray(like.theta_counts, dtype=int)
    for k, (K, s_ranges) in corner_count.items():     # pinched patches: θ ranges as refined as z
        p = patches[k]
        segs = np.flatnonzero(owner == k)
        seg_s0 = p.s_of(starts[segs])
        seg_s1 = p.s_of(ends[segs])
        K = max([K] + [int(counts[segs][(seg_s0 >= lo - 1e-12) & (seg_s1 <= hi + 1e-12)].sum()) for lo, hi in s_ranges])
        for lo, hi in s_ranges:
            sub = counts[segs]
            _raise_range_counts(seg_s0, seg_s1, sub, lo, hi, K)
            counts[segs] = sub
        if K > corner_count[k][0]:      # z ranges follow a larger θ count
            for lo, hi in _foot_ranges(p)[1]:
                _raise_range_counts(z_starts, z_ends, z_counts, lo, hi, K)
            z = np.concatenate([a + (b - a) * np.arange(2 * n) / (2 * n) for a, b, n in zip(z_starts, z_ends, z_counts)]
                               + [[cyl.length]])
            z_start_index = np.concatenate([[0], np.cumsum(2 * z_counts)[:-1]])
    if not fixed_counts:
        counts = _make_multiple(counts, ends - starts, owner, multiple_of)
    theta = []
    for s, (a, b, n) in enumerate(zip(starts, ends, counts)):
        t = np.arange(2 * n) / (2 * n)
        if owner[s] >= 0 and patches[owner[s]].plane_distance is not None:
            p = patches[owner[s]]
            sa, sb = p.s_of(a), p.s_of(b)
            if sb < sa:     # wrapped through ±π of the flat's frame; cannot happen for real flats
                sb = sa + (b - a) * p.plane_distance
            vals = p.theta_of(sa + (sb - sa) * t)
            vals = a + (np.mod(vals - a + math.pi, TWO_PI) - math.pi)   # unwrap next to a
        else:
            vals = a + (b - a) * t
        theta.append(vals)
    theta = np.concatenate(theta)
    seg_start = np.concatenate([[0], np.cumsum(2 * counts)[:-1]])
    # ---- patch lattice ranges
    patch_theta, patch_z = [], []
    for k, p in enumerate(patches):
        segs = np.flatnonzero(owner == k)
        # segments of a patch are consecutive modulo the segment count
        order = sorted(segs, key=lambda s: np.mod(starts[s] - p.theta_range[0] + 1e-9, TWO_PI))
        I0 = int(seg_start[order[0]])
        n_w = int(counts[segs].sum())
        patch_theta.append((I0, n_w))
        j0 = int(np.flatnonzero(np.isclose(z_starts, p.z_min, atol=1e-12, rtol=0))[0]) if p.z_min > 1e-12 else 0
        j1 = int(np.flatnonzero(np.isclose(z_ends, p.z_max, atol=1e-12, rtol=0))[0])
        patch_z.append((int(z_start_index[j0]), int(z_counts[j0:j1 + 1].sum())))
    foot = None
    if fixed_counts and like.theta.size == theta.size and np.abs(like.theta - theta).max() > 0:
        foot = np.asarray(like.theta, float)        # the foot stays on the base's lattice lines
    return Grid(theta, z, tuple(patch_theta), tuple(patch_z), tuple(int(c) for c in counts), foot,
                _foot_blend_z(case, patches) if foot is not None else 0.0, foot_stub(case)[1])


def foot_stub(case: Case) -> tuple:
    """(layers, height [m]) of the solid wall stub in the base (``[mesh] foot_stub_layers``,
    ``foot_stub_height``; (0, 0.0): none, the shell's foot stands on the disk). With a stub the
    wall's shell starts at z = height, tied on the stub's top face, and the stub (the wall's
    cross-section at the foot, hexahedron27) stands on the disk (meshes/base.py)."""
    if case.base is None or case.mesh.foot_stub_layers == 0:
        return 0, 0.0
    return int(case.mesh.foot_stub_layers), float(case.mesh.foot_stub_height)


def _foot_blend_z(case: Case, patches: tuple) -> float:
    """Height below which the wall's θ lattice may bend from the base's lattice (at z = 0) to its
    own: the lowest patch edge (a flat's ramp row included) or point mass."""
    zs = [case.cylinder.length]
    for p in patches:
        zs.append(p.z_min - (case.mesh.flat_step if (p.plane_distance is not None and case.mesh.flat_step > 0) else 0.0))
    zs += [m.z for m in case.imperfections.point_masses]
    return max(0.0, float(min(zs)))


def _in_theta_range(p: Patch, theta: float) -> bool:
    a0, a1 = p.theta_range
    return bool(np.mod(theta - a0, TWO_PI) <= (a1 - a0) + 1e-12)


def _split_for_masses(grid: Grid, thetas, multiple_of: int) -> Grid:
    """The lattice with a node at each angle of ``thetas``: the element [c0, c1] (mid-node m) that
    contains θ_m is replaced by elements whose corners include c0, θ_m, m and c1 — every other
    node stays where it was — with 1 + a elements in all, a ≥ 2 the smallest multiple of
    ``multiple_of``, spread over the three sub-intervals by length (uniform in θ)."""
    theta = np.asarray(grid.theta, float)
    foot = None if grid.theta_foot is None else np.asarray(grid.theta_foot, float)
    add = max(1, int(multiple_of)) * math.ceil(2 / max(1, int(multiple_of)))
    patch_theta = [list(pt) for pt in grid.patch_theta]
    for tm in thetas:
        NT = theta.size
        nodes = np.mod(theta, TWO_PI)
        tm = float(np.mod(tm, TWO_PI))
        if np.min(np.abs((nodes - tm + math.pi) % TWO_PI - math.pi)) < 1e-9:
            continue                                     # already a node
        c0 = np.mod(theta[0::2], TWO_PI)
        rel = np.mod(tm - c0, TWO_PI)
        span = np.mod(np.roll(c0, -1) - c0, TWO_PI)
        e = int(np.flatnonzero(rel < span)[0])
        a, m = theta[2 * e], theta[2 * e + 1]
        b = theta[(2 * e + 2) % NT] + (TWO_PI if 2 * e + 2 >= NT else 0.0)
        t = a + np.mod(tm - a, TWO_PI)
        cuts = sorted([a, t, m, b])
        lengths = np.diff(cuts)
        pieces = 1 + add
        k = np.maximum(1, np.floor(pieces * lengths / lengths.sum()).astype(int))
        while k.sum() < pieces:
            k[np.argmax(lengths / k)] += 1
        while k.sum() > pieces:
            k[np.argmax(np.where(k > 1, k, 0))] -= 1
        def pieces_of(cuts_):
            return np.concatenate([lo + (hi - lo) * np.arange(2 * n) / (2 * n)
                                   for (lo, hi), n in zip(zip(cuts_[:-1], cuts_[1:]), k)])
        vals = pieces_of(cuts)
        theta = np.concatenate([theta[:2 * e], vals, theta[2 * e + 2:]])
        if foot is not None:        # the same split of the foot's element (θ_m mapped proportionally)
            af, mf = foot[2 * e], foot[2 * e + 1]
            bf = foot[(2 * e + 2) % NT] + (TWO_PI if 2 * e + 2 >= NT else 0.0)
            tf = af + (t - a) * (bf - af) / (b - a)
            foot = np.concatenate([foot[:2 * e], pieces_of(sorted([af, tf, mf, bf])), foot[2 * e + 2:]])
        ins = vals.size - 2
        for pt in patch_theta:
            if pt[0] > 2 * e:
                pt[0] += ins
    return dataclasses.replace(grid, theta=theta, patch_theta=tuple(tuple(pt) for pt in patch_theta),
                               theta_counts=(), theta_foot=foot)
