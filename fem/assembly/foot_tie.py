"""Non-conforming tie of the wall's foot (shell) to the base's top face (solid), exact, no penalty.

Why: the base is one design for a whole imperfection study (fem/assembly/superelement.py condenses it
once), while the wall's foot moves with every imperfection: its θ lattice gains lines at point
masses and its points move radially with thickness harmonics and ovality. The two meshes then
do not share nodes, and the tie must support every foot point.

Kinematics (units: m; a :class:`meshes.types.FootTie` carries the data):

* **The base's wall ring** (the top-face strip under the wall, one quadratic element across the
  wall from the inner to the outer radius) moves as a rigid fibre on each of its own θ lattice
  lines j — the rigid three-point tie of a shell node, applied to a virtual node of the base at
  the line's mid point, director e_r(θ_j), thickness h_j::

      u(ring node j, ζ) = U_j + ζ (h_j/2) (a_j e_θ(θ_j) + b_j e_z),     ζ = −1, 0, +1

  with 5 coordinates q_j = (U_j, a_j, b_j) per line (the fibre's mid-point translation and its
  tip's tangential and axial displacement relative to it). Between the lines the quad9 face
  field is the usual isoparametric interpolation: u(ξ, η) = Σ_a N_a(ξ, η) u_a.
* **The shell's foot is the dependent side.** For each foot node its points X_ζ = mid + ζ (h/2) d
  (ζ = −1, 0, +1, the shell's own thickness and director) are located on the ring's faces (the
  face that contains the point's angle; local (ξ, η) by Newton on the face's isoparametric map
  x(ξ, η) = Σ N_a x_a, extrapolated across the wall by at most ``MAX_RADIAL_EXTRAPOLATION`` of
  the element for foot points moved by ovality or thickness harmonics), and the base's field
  there, P = [u(X_−1); u(X_0); u(X_1)] = B q (9 rows), defines the foot node's 5 DOFs q_f as the
  rigid-fibre motion that reproduces it::

      q_f = A_f⁺ B q,    A_f (9 × 5) = the shell's surface-point map of the node at ζ = −1, 0, 1

  (``fem.elements.shell.surface_point_map``; A_f⁺ = (A_fᵀA_f)⁻¹A_fᵀ). Of the 9 point conditions
  u(X_ζ) = A_f q_f, 8 hold exactly (the three points' mean translation and the two transverse
  components of their relative motion: the ring field is affine in ζ along a radial line,
  because a face's lines of constant angular coordinate are straight lines through the axis);
  the 9th — no stretch of the fibre, e_r · (u(X_1) − u(X_−1)) = 0 — holds in the least-squares
  sense: the interpolated field stretches the fibre by (h/2) Σ_i N_i γ_i sin(θ − θ_i) (γ_i the
  lines' in-plane rotations), which vanishes at the lines and is O(Δθ² ∂γ/∂θ) between them.
  Imposing it exactly too would over-constrain (lock) the ring's in-plane rotation wherever the
  foot has three or more nodes inside one base element.
* **Where the nodes coincide** (a perfect wall meshed on the base's lattice) each foot point is a
  ring node (N_a = δ to round-off), B q is a rigid-fibre motion and q_f = A_f⁺ A_v q_j spans the
  same space as the conforming rigid three-point tie (ring nodes following the foot node): the
  same constrained model, to round-off.

The transformation is applied after the other constraints (fem/assembly/assemble.py): the columns of the
ring's and the foot's DOFs are replaced by the lines' coordinates q.

**A solid dependent side** (``tie.dependent_part``: the wall's own solid stub standing on the base,
meshes.base.build_wall_stub; the default junction): each stub bottom node follows the ring faces'
field at its own point, u(X) = Σ_a N_a(ξ, η) u_a (``solid_map``; 3 DOFs per node, the ring not
rigidified, no fit: exact for every field the faces represent, extrapolated across the ring by
at most ``MAX_RADIAL_EXTRAPOLATION`` for µm-moved stub points). Where the nodes coincide it is the
merge of the two meshes (N_a = δ), the conforming model. The singular corner is then inside the
3-D solids (the stub's foot on the disk), not at the edges of a rigid strip.

Accuracy (measured; the junction is the rigid strip under the foot, a stress singularity, so its
discretisation matters): every base line should carry a foot node — then the tie is exact (the
perfect wall: the conforming tie to 1e-14) or, with extra foot nodes between the lines (a point
mass splitting its element; a wall twice as fine), within 1.2e-5 of the conforming model. Foot
nodes *between* the lines with lines left without a node are not: a plain cylinder on its base,
wall turned by half an element against the base, −0.46 % on the n = 2 pair (a quarter element
−0.05 %); a base twice as fine as the wall −1.2 %. The mesher therefore keeps the foot on the base's
lines (meshes.layout.build_grid ``like``); ``info["lines_without_foot_node"]`` reports the others.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from gyrofem.fem.errors import GyrofemInputError

#: how far (fraction of the ring element's half-width, i.e. of |η| − 1) a foot point may lie
#: outside the base's wall ring radially (ovality, thickness harmonics move the foot by µm)
MAX_RADIAL_EXTRAPOLATION = 0.25

#: angular tolerance on the containing face (local coordinate beyond ±1)
ANGULAR_TOL = 1e-9


def line_maps(tie) -> np.ndarray:
    """(L, m, 3, 5) A_v: u(ring node of line j at level l, component c) = A_v[j, l, c] · q_j, the
    line's m nodes at ζ_l = −1 … +1 evenly (m = 3, or 2n + 1 with n elements across the ring)."""
    th = np.asarray(tie.line_theta, float)
    h = np.asarray(tie.line_thickness, float)
    L, m = np.shape(tie.ring_nodes)
    e_t = np.stack([-np.sin(th), np.cos(th), np.zeros(L)], axis=1)
    e_z = np.tile([0.0, 0.0, 1.0], (L, 1))
    A = np.zeros((L, m, 3, 5))
    for lev, zeta in enumerate(np.linspace(-1.0, 1.0, m)):
        A[:, lev, :, :3] = np.eye(3)
        A[:, lev, :, 3] = zeta * 0.5 * h[:, None] * e_t
        A[:, lev, :, 4] = zeta * 0.5 * h[:, None] * e_z
    return A


def free_line_maps(tie) -> np.ndarray:
    """(L, m, 3, 3m): the identity — a line's coordinates are its m nodes' displacements (the
    ring not rigidified: a distributing coupling, ``rigid_ring=False``; m = 3, or 2n + 1 with n
    elements across the ring, ``[mesh] wall_ring_elements``)."""
    L, m = np.shape(tie.ring_nodes)
    A = np.zeros((L, m, 3, 3 * m))
    for lev in range(m):
        for c in range(3):
            A[:, lev, c, 3 * lev + c] = 1.0
    return A


def locate(points_xy: np.ndarray, faces: np.ndarray, nodes_xy: np.ndarray):
    """Face index and local (ξ, η) of each point on a ring of quad9 faces (2-D, z dropped).

    The containing face is the one whose angular span holds the point's angle; (ξ, η) by Newton
    on x(ξ, η) = Σ N_a(ξ, η) x_a. Returns (face (P,), xi (P,), eta (P,), angular axis per face
    (F,) 0 = ξ, 1 = η)."""
    from gyrofem.fem.elements.shell_basis import shape_functions
    P = len(points_xy)
    X = nodes_xy[faces]                                               # (F, 9, 2)
    centre = X[:, 8]
    phi_c = np.arctan2(centre[:, 1], centre[:, 0])
    corner_phi = np.arctan2(X[:, :4, 1], X[:, :4, 0])
    rel = (corner_phi - phi_c[:, None] + np.pi) % (2 * np.pi) - np.pi
    lo, hi = rel.min(axis=1), rel.max(axis=1)
    # which local axis runs around: corners 0 -> 1 along ξ
    d01 = np.abs(rel[:, 1] - rel[:, 0])
    d03 = np.abs(rel[:, 3] - rel[:, 0])
    ang_axis = np.where(d01 > d03, 0, 1)
    phi_p = np.arctan2(points_xy[:, 1], points_xy[:, 0])
    relp = (phi_p[:, None] - phi_c[None, :] + np.pi) % (2 * np.pi) - np.pi     # (P, F)
    outside = np.maximum(np.maximum(lo[None] - relp, relp - hi[None]), 0.0)        # 0 inside the span
    key = outside + 1e-3 * np.abs(relp - 0.5 * (lo + hi)[None]) * (outside > 0)
    # several faces across the ring (``[mesh] wall_ring_elements`` > 1) share an angular span: of
    # those, the one whose radial span holds the point (or, for µm-moved points, the nearest)
    r_corner = np.linalg.norm(X[:, :4], axis=2)
    r_lo, r_hi = r_corner.min(axis=1), r_corner.max(axis=1)
    r_p = np.linalg.norm(points_xy, axis=1)
    rad_out = np.maximum(np.maximum(r_lo[None] - r_p[:, None], r_p[:, None] - r_hi[None]), 0.0) / (r_hi - r_lo)[None]
    face = np.argmin(np.where(key <= key.min(axis=1, keepdims=True) + 1e-12, rad_out, np.inf), axis=1)
    miss = outside[np.arange(P), face]
    if miss.max(initial=0.0) > 1e-9:
        bad = int(np.argmax(miss))
        raise GyrofemInputError(f"base tie: foot point {bad} at θ = {np.degrees(phi_p[bad]):.6g}° is on no face "
                                "of the base's wall ring")
    xi = np.zeros(P)
    eta = np.zeros(P)
    Xf = X[face]
    for _ in range(30):
        N, Nr, Ns = shape_functions(xi, eta)
        x = np.einsum("pa,pak->pk", N, Xf)
        J = np.stack([np.einsum("pa,pak->pk", Nr, Xf), np.einsum("pa,pak->pk", Ns, Xf)], axis=2)   # (P, 2, 2)
        step = np.linalg.solve(J, (points_xy - x)[..., None])[..., 0]
        xi += step[:, 0]
        eta += step[:, 1]
        if np.abs(step).max() < 1e-15:
            break
    N, _, _ = shape_functions(xi, eta)
    resid = np.abs(np.einsum("pa,pak->pk", N, Xf) - points_xy).max(initial=0.0)
    scale = float(np.abs(nodes_xy).max())
    if resid > 1e-12 * scale:
        raise GyrofemInputError(f"base tie: locating the foot points on the base's faces did not converge "
                                f"(residual {resid:.3g} m)")
    return face, xi, eta, ang_axis


def foot_map(shell_mesh, tie, part_points: np.ndarray, rigid_ring: bool = True):
    """The foot's dependence on the lines' coordinates: (F (5K × 5L) sparse, info) with
    q_foot[5k + d] = (F q)[5k + d] for foot node k = ``tie.shell_nodes[k]`` (module docstring);
    ``info``: largest angular/radial local-coordinate excess, the largest relative misfit of
    the 9 point conditions in the least-squares fit (the fibre stretch), and whether every foot
    point coincides with a ring node."""
    from gyrofem.fem.elements.shell import DOFS_PER_NODE, surface_point_map
    foot = np.asarray(tie.shell_nodes, np.int64)
    K = foot.size
    ring = np.asarray(tie.ring_nodes, np.int64)
    L, m = ring.shape
    line_of = {}
    for j in range(L):
        for lev in range(m):
            line_of[int(ring[j, lev])] = (j, lev)
    faces = np.asarray(tie.faces, np.int64)
    if not all(int(n) in line_of for n in faces.ravel()):
        raise GyrofemInputError(f"tie '{tie.name}': a face node is not on a ring line")
    face_line = np.vectorize(lambda n: line_of[int(n)][0])(faces)
    face_lev = np.vectorize(lambda n: line_of[int(n)][1])(faces)
    Av = line_maps(tie) if rigid_ring else free_line_maps(tie)
    nq = Av.shape[-1]
    # the foot points (ζ = -1, 0, +1 of each foot node)
    mid, h, d = shell_mesh.mid[foot], shell_mesh.thickness[foot], shell_mesh.director[foot]
    zetas = np.array([-1.0, 0.0, 1.0])
    X = mid[:, None, :] + zetas[None, :, None] * 0.5 * h[:, None, None] * d[:, None, :]    # (K, 3, 3)
    pts = X.reshape(-1, 3)
    face, xi, eta, ang, rad = _locate_on_ring(tie, pts, faces, part_points, ring,
                                              ("the wall's foot", "a foot point"))
    from gyrofem.fem.elements.shell_basis import shape_functions
    N, _, _ = shape_functions(xi, eta)                                  # (3K, 9)
    # P (3K points × 3 comps) = Σ_a N_a A_v[line_a, lev_a] q_line_a
    Bl = face_line[face]                                                # (3K, 9)
    Bv = face_lev[face]
    coeff = N[:, :, None, None] * Av[Bl, Bv]                            # (3K, 9, 3, nq)
    # the foot's 9 × 5 surface-point maps and their pseudo-inverses
    A = surface_point_map(shell_mesh, np.repeat(foot, 3), np.tile(zetas, K)).tocsr()
    cols = (DOFS_PER_NODE * foot[:, None] + np.arange(DOFS_PER_NODE)).ravel()
    Af = A[:, cols].toarray().reshape(K, 9, K, 5)[np.arange(K), :, np.arange(K), :]     # (K, 9, 5)
    Af_pinv = np.linalg.pinv(Af)                                        # (K, 5, 9)
    # dense per foot node: lines touched by its 3 points
    rows, cols_out, vals = [], [], []
    misfit = 0.0
    for k in range(K):
        c = coeff[3 * k:3 * k + 3]                                      # (3 points, 9, 3, 5)
        lines = np.unique(Bl[3 * k:3 * k + 3])
        Pk = np.zeros((9, lines.size * nq))
        pos = {int(j): i for i, j in enumerate(lines)}
        for p in range(3):
            for a in range(9):
                i = pos[int(Bl[3 * k + p, a])]
                Pk[3 * p:3 * p + 3, nq * i:nq * i + nq] += c[p, a]
        Fk = Af_pinv[k] @ Pk                                            # (5, 5 n_lines)
        res = Af[k] @ Fk - Pk
        misfit = max(misfit, float(np.abs(res).max() / max(np.abs(Pk).max(), 1e-300)))
        r, cc = np.meshgrid(5 * k + np.arange(5), (nq * lines[:, None] + np.arange(nq)).ravel(), indexing="ij")
        rows.append(r.ravel()); cols_out.append(cc.ravel()); vals.append(Fk.ravel())
    F = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols_out))), shape=(5 * K, nq * L))
    F.eliminate_zeros()
    lc = np.stack([xi, eta], axis=1)
    node_hit = np.isclose(np.abs(lc), 1.0, atol=1e-9) | np.isclose(lc, 0.0, atol=1e-9)
    th_f = np.arctan2(mid[:, 1], mid[:, 0])
    gap = np.abs((np.asarray(tie.line_theta)[:, None] - th_f[None, :] + np.pi) % (2 * np.pi) - np.pi).min(axis=1)
    info = {"angular_excess": float(max(ang.max() - 1.0, 0.0)), "radial_excess": float(max(rad.max() - 1.0, 0.0)),
            "stretch_misfit": misfit, "coincident": bool(node_hit.all()), "foot_nodes": int(K), "lines": int(L),
            "lines_without_foot_node": int(np.sum(gap > 1e-9))}
    return F, info


def _locate_on_ring(tie, pts, faces, part_points, ring, names):
    """The dependent points ``pts`` (P, 3) on the ring's top faces: (face, ξ, η, |angular
    coordinate|, |radial coordinate|) per point, after the checks that they lie on the top face's
    plane, between its faces and within ``MAX_RADIAL_EXTRAPOLATION`` of the ring (one-line errors
    naming the tie; ``names`` = (what stands on the ring, one of its points))."""
    whole, one = names
    scale = float(np.abs(part_points).max())
    z_off = float(np.abs(pts[:, 2] - part_points[ring[:, 1], 2].mean()).max())
    if z_off > 1e-9 * scale:
        raise GyrofemInputError(f"tie '{tie.name}': {whole} is {z_off:.3g} m off the base's top face")
    face, xi, eta, ang_axis = locate(pts[:, :2], faces, part_points[:, :2])
    lc = np.stack([xi, eta], axis=1)
    ax = ang_axis[face]
    ang = np.abs(lc[np.arange(len(pts)), ax])
    rad = np.abs(lc[np.arange(len(pts)), 1 - ax])
    if ang.max() > 1 + ANGULAR_TOL:
        raise GyrofemInputError(f"tie '{tie.name}': {one} falls between the base's faces")
    if rad.max() > 1 + MAX_RADIAL_EXTRAPOLATION:
        raise GyrofemInputError(f"tie '{tie.name}': {whole} lies outside the base's wall ring by "
                                f"{(rad.max() - 1):.3g} of its half-width (more than {MAX_RADIAL_EXTRAPOLATION})")
    return face, xi, eta, ang, rad


def solid_map(tie, part_points: np.ndarray, dep_points: np.ndarray):
    """A solid part standing on the ring (the wall's own stub, ``tie.dependent_nodes`` at
    ``dep_points`` (K, 3)): each dependent node follows the ring faces' field at its point,
    u(X_k) = Σ_a N_a(ξ_k, η_k) u_a (3 DOFs per node, isoparametric interpolation on the face that
    holds the point's angle; (ξ, η) as in ``locate``, radial extrapolation up to
    ``MAX_RADIAL_EXTRAPOLATION`` for µm-moved points). Returns (F (3K × 3mL) sparse on the lines'
    free coordinates 3mj + 3·level + c, as ``free_line_maps``, m = the ring's nodes per line:
    2n + 1 for n elements across the ring; info). Exact for every motion the
    faces represent; where the points coincide with ring nodes, F merges them (N_a = δ)."""
    from gyrofem.fem.elements.shell_basis import shape_functions
    ring = np.asarray(tie.ring_nodes, np.int64)
    L, m = ring.shape
    line_of = {int(ring[j, lev]): (j, lev) for j in range(L) for lev in range(m)}
    faces = np.asarray(tie.faces, np.int64)
    if not all(int(n) in line_of for n in faces.ravel()):
        raise GyrofemInputError(f"tie '{tie.name}': a face node is not on a ring line")
    face_line = np.vectorize(lambda n: line_of[int(n)][0])(faces)
    face_lev = np.vectorize(lambda n: line_of[int(n)][1])(faces)
    face, xi, eta, ang, rad = _locate_on_ring(tie, dep_points, faces, part_points, ring,
                                              ("the stub", "a stub node"))
    N, _, _ = shape_functions(xi, eta)                                  # (K, 9)
    K = len(dep_points)
    col = 3 * m * face_line[face] + 3 * face_lev[face]                  # (K, 9)
    rows = (3 * np.arange(K)[:, None, None] + np.arange(3)[None, None, :]) * np.ones((1, 9, 1), np.int64)
    cols = col[:, :, None] + np.arange(3)[None, None, :]
    vals = np.repeat(N[:, :, None], 3, axis=2)
    F = sp.csr_matrix((vals.ravel(), (rows.ravel(), cols.ravel())), shape=(3 * K, 3 * m * L))
    F.sum_duplicates()
    F.eliminate_zeros()
    lc = np.stack([xi, eta], axis=1)
    node_hit = np.isclose(np.abs(lc), 1.0, atol=1e-9) | np.isclose(lc, 0.0, atol=1e-9)
    th_d = np.arctan2(dep_points[:, 1], dep_points[:, 0])
    gap = np.abs((np.asarray(tie.line_theta)[:, None] - th_d[None, :] + np.pi) % (2 * np.pi) - np.pi).min(axis=1)
    info = {"angular_excess": float(max(ang.max() - 1.0, 0.0)), "radial_excess": float(max(rad.max() - 1.0, 0.0)),
            "stretch_misfit": 0.0, "coincident": bool(node_hit.all()), "foot_nodes": int(K), "lines": int(L),
            "lines_without_foot_node": int(np.sum(gap > 1e-9)), "dependent": "solid"}
    return F, info


def _plain_columns(T, rows, what, name):
    """The column each of ``rows`` copies (each row must be a plain copy of one column of T)."""
    nnz = np.diff(T.indptr)[rows]
    if np.any(nnz != 1) or not np.allclose(T.data[T.indptr[rows]], 1.0, rtol=0, atol=1e-15):
        raise GyrofemInputError(f"tie '{name}': the {what} carries another constraint (a support or tie)")
    return T.indices[T.indptr[rows]]


def apply_solid(T: sp.csr_matrix, tie, part_points: np.ndarray, dep_points: np.ndarray, ring_rows: np.ndarray,
                dep_rows: np.ndarray):
    """T → T' with the dependent solid nodes' columns eliminated by ``solid_map`` (the ring keeps
    its own columns). ``ring_rows`` (L, m, 3) and ``dep_rows`` (K, 3): physical rows."""
    T = sp.csr_matrix(T)
    c_ring = _plain_columns(T, np.asarray(ring_rows, np.int64).ravel(), "base's wall ring", tie.name)
    c_dep = _plain_columns(T, np.asarray(dep_rows, np.int64).ravel(), "stub's bottom", tie.name)
    n = T.shape[1]
    # stub nodes glued to coincident ring nodes already (fem/assembly/assemble.py glues coincident
    # steel nodes of solid parts) keep that: it is the interpolation's own result there (N_a = δ)
    glued = np.isin(c_dep, c_ring)
    dep = np.zeros(n, bool)
    dep[c_dep[~glued]] = True
    if dep.sum() != np.count_nonzero(~glued):
        raise GyrofemInputError(f"tie '{tie.name}': stub DOFs share a column")
    F, info = solid_map(tie, part_points, dep_points)
    info["glued"] = int(np.count_nonzero(glued))
    F = F[np.flatnonzero(~glued)]
    c_dep = c_dep[~glued]
    kept = np.flatnonzero(~dep)
    new_of = -np.ones(n, np.int64)
    new_of[kept] = np.arange(kept.size)
    Fc = F.tocoo()
    S = sp.csr_matrix((np.concatenate([np.ones(kept.size), Fc.data]),
                       (np.concatenate([kept, c_dep[Fc.row]]), np.concatenate([np.arange(kept.size),
                                                                               new_of[c_ring[Fc.col]]]))),
                      shape=(n, kept.size))
    return (T @ S).tocsr(), info


def apply(T: sp.csr_matrix, shell_mesh, tie, part_points: np.ndarray, ring_rows: np.ndarray, n_shell: int,
          rigid_ring: bool = True):
    """T (n_phys × n) → T' (n_phys × n') with the ring's and the foot's columns replaced by the lines'
    coordinates (appended last). ``ring_rows`` (L, 3, 3): physical row of ring node (j, level)
    component c. Every such row, and every foot DOF row, must be a plain copy of one column of T
    (no other constraint on them)."""
    from gyrofem.fem.elements.shell import DOFS_PER_NODE
    T = sp.csr_matrix(T)
    foot = np.asarray(tie.shell_nodes, np.int64)
    foot_rows = (DOFS_PER_NODE * foot[:, None] + np.arange(DOFS_PER_NODE)).ravel()

    def col_of(rows, what):
        nnz = np.diff(T.indptr)[rows]
        if np.any(nnz != 1):
            raise GyrofemInputError(f"tie '{tie.name}': the {what} carries another constraint (a support or tie)")
        c = T.indices[T.indptr[rows]]
        if not np.allclose(T.data[T.indptr[rows]], 1.0, rtol=0, atol=1e-15):
            raise GyrofemInputError(f"tie '{tie.name}': the {what} carries another constraint (a support or tie)")
        return c

    c_ring = col_of(np.asarray(ring_rows, np.int64).ravel(), "base's wall ring")
    c_foot = col_of(foot_rows, "wall's foot")
    n = T.shape[1]
    L = len(tie.ring_nodes)
    dep = np.zeros(n, bool)
    dep[c_ring] = True
    dep[c_foot] = True
    if dep.sum() != c_ring.size + c_foot.size:
        raise GyrofemInputError(f"tie '{tie.name}': ring or foot DOFs share a column")
    if not rigid_ring:          # distributing: the ring stays free, the foot follows its points
        F, info = foot_map(shell_mesh, tie, part_points, rigid_ring=False)
        dep[c_ring] = False
        kept = np.flatnonzero(~dep)
        new_of = -np.ones(n, np.int64)
        new_of[kept] = np.arange(kept.size)
        Fc = F.tocoo()
        S = sp.csr_matrix((np.concatenate([np.ones(kept.size), Fc.data]),
                           (np.concatenate([kept, c_foot[Fc.row]]), np.concatenate([np.arange(kept.size),
                                                                                   new_of[c_ring[Fc.col]]]))),
                          shape=(n, kept.size))
        return (T @ S).tocsr(), info
    kept = np.flatnonzero(~dep)
    n_new = kept.size + 5 * L
    F, info = foot_map(shell_mesh, tie, part_points)
    Av = line_maps(tie).reshape(L, 3 * np.shape(tie.ring_nodes)[1], 5)   # rows (level, comp)
    rows = [kept, np.repeat(c_ring, 5)]
    cols = [np.arange(kept.size), (kept.size + 5 * np.repeat(np.arange(L), Av.shape[1])[:, None] + np.arange(5)).ravel()]
    vals = [np.ones(kept.size), Av.reshape(-1)]
    Fc = F.tocoo()
    rows.append(c_foot[Fc.row]); cols.append(kept.size + Fc.col); vals.append(Fc.data)
    S = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n_new))
    return (T @ S).tocsr(), info


def fibre_weights(m: int) -> np.ndarray:
    """(m,) the thickness weights of a line of m = 2n + 1 evenly spaced nodes (n quadratic
    elements across, ζ from −1 to +1): w_i = ½ ∫ N_i(ζ) dζ, the share of a uniform traction
    each node carries (1/6, 4/6, 1/6 of each element's length, normalised to Σ w = 1)."""
    if m < 3 or m % 2 == 0:
        raise ValueError(f"a fibre needs 2n + 1 ≥ 3 nodes, got {m}")
    n = (m - 1) // 2
    w = np.zeros(m)
    for e in range(n):
        w[2 * e:2 * e + 3] += np.array([1.0, 4.0, 1.0]) / (6.0 * n)
    return w


def distributing_map(shell_mesh, shell_nodes: np.ndarray, zeta: np.ndarray) -> np.ndarray:
    """(K, 5, 3m): the distributing coupling of a shell edge to a solid face (the shell on the
    wall's stub, ``TieSet.coupling = "distributing"``). Shell node k's 5 DOFs are the rigid-fibre
    motion that fits its m solid nodes (at ζ_l = −1 … +1 on its fibre) in the weighted least-squares
    sense::

        q_k = argmin Σ_l w_l |A_kl q − u_l|²  =  (A_kᵀ W A_k)⁻¹ A_kᵀ W [u_1; …; u_m]

    A_kl (3 × 5) the shell's surface-point map at ζ_l (``fem.elements.shell.surface_point_map``),
    W = diag(w_l) ⊗ I₃, w = ``fibre_weights`` (the nodes' shares of the thickness). So the
    shell's translation is the weighted mean of the face's motion and its two rotations the
    weighted first moment (for a straight fibre about its mid point: Σ w_l ζ_l u_l / Σ w_l ζ_l²
    times 2/h); the face itself stays free to stretch (its Poisson thickness change) and warp,
    which the rigid-fibre tie forbids. Exact (q_k recovered) when the face moves as a rigid fibre.
    Virtual work: the shell edge's force and moment resultants go to the face nodes in proportion
    to w_l and w_l ζ_l (the consistent loads of a uniform and a linear traction), so no energy is
    created or lost at the interface. ``shell_nodes`` (K,), ``zeta`` (K, m), ascending per row."""
    from gyrofem.fem.elements.shell import DOFS_PER_NODE, surface_point_map
    foot = np.asarray(shell_nodes, np.int64)
    z = np.asarray(zeta, float)
    K, m = z.shape
    w = np.repeat(fibre_weights(m), 3)                                   # (3m,)
    A = surface_point_map(shell_mesh, np.repeat(foot, m), z.ravel()).tocsr()
    cols = (DOFS_PER_NODE * foot[:, None] + np.arange(DOFS_PER_NODE)).ravel()
    # each point's rows hold only its own node's 5 columns: gather the (K, 3m, 5) blocks from the
    # nonzeros (a dense (3mK × 5K) copy would grow with K²)
    Ac = A[:, cols].tocoo()
    k_row, k_col = Ac.row // (3 * m), Ac.col // DOFS_PER_NODE
    if np.any(k_row != k_col):
        raise ValueError("distributing_map: a surface point depends on another node's DOFs")
    Ad = np.zeros((K, 3 * m, DOFS_PER_NODE))
    np.add.at(Ad, (k_row, Ac.row % (3 * m), Ac.col % DOFS_PER_NODE), Ac.data)             # (K, 3m, 5)
    AtW = np.transpose(Ad, (0, 2, 1)) * w[None, None, :]                # (K, 5, 3m)
    return np.linalg.solve(AtW @ Ad, AtW)


def apply_distributing(T: sp.csr_matrix, shell_mesh, tie, solid_offset: int):
    """T → T' with the shell nodes of the distributing TieSet ``tie`` eliminated: their 5 DOF
    columns replaced by ``distributing_map`` of the tie's solid nodes' columns (physical rows
    ``solid_offset`` + 3·node + c). Every such row, and the shell nodes' rows, must be a plain copy
    of one column of T (no other constraint on them)."""
    from gyrofem.fem.elements.shell import DOFS_PER_NODE
    T = sp.csr_matrix(T)
    sn = np.asarray(tie.shell_nodes, np.int64)
    so = np.asarray(tie.solid_nodes, np.int64)
    zt = np.asarray(tie.zeta, float)
    foot, inv = np.unique(sn, return_inverse=True)
    K = foot.size
    if sn.size % K or np.any(np.bincount(inv) != sn.size // K):
        raise GyrofemInputError(f"tie '{tie.name}': a distributing tie needs the same number of solid nodes per shell node")
    m = sn.size // K
    order = np.lexsort((zt, inv))
    so, zt = so[order].reshape(K, m), zt[order].reshape(K, m)
    if not np.allclose(zt, np.linspace(-1.0, 1.0, m)[None, :], rtol=0, atol=1e-12):
        raise GyrofemInputError(f"tie '{tie.name}': a distributing tie needs its solid nodes evenly spaced from ζ = −1 to +1")
    D = distributing_map(shell_mesh, foot, zt)                           # (K, 5, 3m)
    c_foot = _plain_columns(T, (DOFS_PER_NODE * foot[:, None] + np.arange(DOFS_PER_NODE)).ravel(),
                            "shell's tied edge", tie.name).reshape(K, DOFS_PER_NODE)
    c_sol = _plain_columns(T, (solid_offset + 3 * so[:, :, None] + np.arange(3)).ravel(),
                           "solid's tied face", tie.name).reshape(K, 3 * m)
    n = T.shape[1]
    dep = np.zeros(n, bool)
    dep[c_foot.ravel()] = True
    if dep.sum() != c_foot.size or np.isin(c_sol, c_foot).any():
        raise GyrofemInputError(f"tie '{tie.name}': shell and solid DOFs share a column")
    kept = np.flatnonzero(~dep)
    new_of = -np.ones(n, np.int64)
    new_of[kept] = np.arange(kept.size)
    r = np.broadcast_to(c_foot[:, :, None], D.shape)
    c = np.broadcast_to(new_of[c_sol][:, None, :], D.shape)
    S = sp.csr_matrix((np.concatenate([np.ones(kept.size), D.ravel()]),
                       (np.concatenate([kept, r.ravel()]), np.concatenate([np.arange(kept.size), c.ravel()]))),
                      shape=(n, kept.size))
    S.eliminate_zeros()
    return (T @ S).tocsr(), {"shell_nodes": int(K), "nodes_per_fibre": int(m), "coupling": "distributing"}
