"""Geometric checks of a ResonatorMesh: positive Jacobians, watertight solids (trimesh), volumes
and masses against closed forms.

Volumes: shell parts by Gauss quadrature (3×3 in-plane, 2 through the thickness) of the
degenerated-shell map x(ξ, η, ζ) = Σ N_i(ξ, η) [m_i + ζ (h_i/2) d_i]; solids by 3×3×3 Gauss
quadrature of the hexahedron27 map. Closed forms (``analytic_volumes``):

* wall with flats: 2π a h L - Σ_f l_f [R_o² α_f - d_f w_f/2] (pocket of a flat = l_f × circular
  segment of R_o cut by the chord at d_f, α_f = atan(w_f / 2 d_f)); the shell ramps the flat's
  axial ends over one element row, so this holds to the ramp's volume, not exactly;
* the wall under a flat: l_f (d_f w_f/2 - R_i² α_f) (area between the chord and the inner circle);
* plate on a flat: w l t (exact); plate on the curved surface: A t (1 + t / 2R_o) (radial extrusion
  of its footprint A = w l);
* base disk (wall outer radius R_o) and stem: π R_o² t_d + π r_s² L_s.
"""
from __future__ import annotations

import math

import numpy as np

from gyrofem.meshes.lattice import HEX27_FACES

_G3 = (np.array([-math.sqrt(0.6), 0.0, math.sqrt(0.6)]), np.array([5 / 9, 8 / 9, 5 / 9]))
_G2 = (np.array([-1 / math.sqrt(3), 1 / math.sqrt(3)]), np.array([1.0, 1.0]))


def _lagrange2(x):
    """1D quadratic Lagrange values and derivatives at nodes (-1, 1, 0) (VTK: ends then middle)."""
    N = np.stack([0.5 * x * (x - 1), 0.5 * x * (x + 1), 1 - x * x])
    dN = np.stack([x - 0.5, x + 0.5, -2 * x])
    return N, dN


_Q9 = [(0, 0), (1, 0), (1, 1), (0, 1), (2, 0), (1, 2), (2, 1), (0, 2), (2, 2)]   # (ξ idx, η idx) in (-1, 1, 0)


def quad9_shape(xi, eta):
    """(9, nq) shape values and ξ/η derivatives of the VTK quad9 at points (xi, eta)."""
    Nx, dNx = _lagrange2(xi)
    Ny, dNy = _lagrange2(eta)
    N = np.stack([Nx[a] * Ny[b] for a, b in _Q9])
    dxi = np.stack([dNx[a] * Ny[b] for a, b in _Q9])
    deta = np.stack([Nx[a] * dNy[b] for a, b in _Q9])
    return N, dxi, deta


def _hex27_index():
    from gyrofem.meshes.lattice import HEX27_OFFSETS
    # lattice offset 0 -> node -1, 2 -> +1, 1 -> 0 ; in _lagrange2 order (-1, 1, 0) = (0, 1, 2)
    m = {0: 0, 2: 1, 1: 2}
    return [(m[a], m[b], m[c]) for a, b, c in HEX27_OFFSETS]


def hex27_jacobians(points: np.ndarray, elements: np.ndarray):
    """det J (E, 27) at the 3×3×3 Gauss points and the weights (27,)."""
    g, w = _G3
    X, Y, Z = np.meshgrid(g, g, g, indexing="ij")
    W = (w[:, None, None] * w[None, :, None] * w[None, None, :]).ravel()
    Nx, dNx = _lagrange2(X.ravel())
    Ny, dNy = _lagrange2(Y.ravel())
    Nz, dNz = _lagrange2(Z.ravel())
    idx = _hex27_index()
    d1 = np.stack([dNx[a] * Ny[b] * Nz[c] for a, b, c in idx])
    d2 = np.stack([Nx[a] * dNy[b] * Nz[c] for a, b, c in idx])
    d3 = np.stack([Nx[a] * Ny[b] * dNz[c] for a, b, c in idx])
    P = points[elements]                                   # (E, 27, 3)
    J = np.stack([np.einsum("enk,nq->eqk", P, d) for d in (d1, d2, d3)], axis=-1)   # (E, q, 3, 3)
    return np.linalg.det(J), W


def solid_volume(part) -> float:
    det, W = hex27_jacobians(part.points, part.elements)
    return float((det * W).sum())


def shell_jacobians(shell, elements=None):
    """det J (E, 18) of the degenerated-shell map at 3×3×2 Gauss points and weights (18,)."""
    el = shell.elements if elements is None else shell.elements[elements]
    g, w = _G3
    gz, wz = _G2
    X, Y = np.meshgrid(g, g, indexing="ij")
    N, dxi, deta = quad9_shape(X.ravel(), Y.ravel())
    mid = shell.mid[el]
    half = 0.5 * (shell.top - shell.bottom)[el]            # (h/2) d
    dets, weights = [], []
    for z, wzk in zip(gz, wz):
        P = mid + z * half
        a1 = np.einsum("enk,nq->eqk", P, dxi)
        a2 = np.einsum("enk,nq->eqk", P, deta)
        a3 = np.einsum("enk,nq->eqk", half, N)
        dets.append(np.einsum("eqk,eqk->eq", np.cross(a1, a2), a3))
        weights.append((w[:, None] * w[None, :]).ravel() * wzk)
    return np.concatenate(dets, axis=1), np.concatenate(weights)


def shell_corner_sines(shell, elements=None) -> np.ndarray:
    """(E, 4) quality of each quad9 corner of the outer surface: sin of the corner angle,
    ((x_q - x_p) × (x_r - x_p)) · n / (|x_q - x_p| |x_r - x_p|) with n the outward radial
    direction at the corner (ratio of the corner's Jacobian to the product of its edge lengths,
    the "scaled Jacobian"; 1 for a right angle, ≤ 0 for a folded element)."""
    el = shell.elements if elements is None else shell.elements[elements]
    x = shell.top[el[:, :4]]                               # (E, 4, 3)
    n = x.copy()
    n[..., 2] = 0.0
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    out = np.empty(x.shape[:2])
    for c in range(4):
        e1 = x[:, (c + 1) % 4] - x[:, c]
        e2 = x[:, (c + 3) % 4] - x[:, c]
        out[:, c] = np.einsum("ek,ek->e", np.cross(e1, e2), n[:, c]) / (
            np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1))
    return out


def shell_volume(shell, elements=None) -> float:
    det, W = shell_jacobians(shell, elements)
    return float((det * W).sum())


def boundary_faces(part) -> np.ndarray:
    """Quad9 faces (outward order) that belong to exactly one element."""
    faces = np.concatenate([part.elements[:, HEX27_FACES[f]] for f in HEX27_FACES])
    key = np.sort(faces[:, :4], axis=1)
    _, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    return faces[counts[inverse.ravel()] == 1]


def _triangulate_quad9(faces: np.ndarray) -> np.ndarray:
    """8 triangles per quad9 face, fanned around its centre node (keeps the face's orientation)."""
    ring = faces[:, [0, 4, 1, 5, 2, 6, 3, 7]]
    c = faces[:, 8]
    tris = [np.stack([c, ring[:, k], ring[:, (k + 1) % 8]], axis=1) for k in range(8)]
    return np.concatenate(tris)


def surface_trimesh(part):
    import trimesh
    tris = _triangulate_quad9(boundary_faces(part))
    return trimesh.Trimesh(vertices=part.points, faces=tris, process=False)


def check_solid(part) -> dict:
    """Watertight, consistently wound, positive volume, positive Jacobian everywhere."""
    det, W = hex27_jacobians(part.points, part.elements)
    surf = surface_trimesh(part)
    used = np.zeros(len(part.points), dtype=bool)
    used[part.elements.ravel()] = True
    return {"watertight": bool(surf.is_watertight), "winding_consistent": bool(surf.is_winding_consistent),
            "volume": float((det * W).sum()), "surface_volume": float(surf.volume),
            "min_jacobian": float(det.min()), "unused_nodes": int((~used).sum())}


def analytic_volumes(case) -> dict:
    """Closed-form volumes of each part (see module docstring)."""
    cyl = case.cylinder
    a, h, L, Ro, Ri = cyl.mean_radius, cyl.wall_thickness, cyl.length, cyl.outer_radius, cyl.inner_radius
    out = {}
    wall = 2 * math.pi * a * h * L
    for f in case.flats:
        alpha = math.atan2(0.5 * f.width, f.plane_distance)
        wall -= f.length * (Ro ** 2 * alpha - f.plane_distance * 0.5 * f.width)
        out[f"flat_{f.index}"] = f.length * (f.plane_distance * 0.5 * f.width - Ri ** 2 * alpha)
    out["wall"] = wall
    for c in case.ceramics:
        v = c.width * c.length * c.thickness
        if c.flat is None:
            v *= 1 + c.thickness / (2 * Ro)
        out[f"ceramic_{c.index}"] = v
    if case.base is not None:
        b = case.base
        out["base"] = math.pi * Ro ** 2 * b.disk_thickness + math.pi * b.stem_radius ** 2 * b.stem_length
        from gyrofem.meshes.layout import foot_stub
        stub = 2 * math.pi * a * h * foot_stub(case)[1]       # the wall's foot meshed as solid (meshes.base)
        out["wall"] -= stub
        if b.model == "solid":
            out["base"] += stub                                # the conforming base's ring extruded
        elif stub:
            out["foot_stub"] = stub                            # the wall's own part on the nominal base
    return out


def mesh_volumes(mesh) -> dict:
    out = {"wall": shell_volume(mesh.shell)}
    for name, idx in mesh.shell.element_tags.items():
        if name.startswith("flat_"):
            out[name] = shell_volume(mesh.shell, idx)
    for part in mesh.solids:
        out[part.name] = solid_volume(part)
    return out


def masses(mesh, case) -> dict:
    """Mass [kg] of every part (wall, each solid) and the total, densities from the case's materials."""
    vol = mesh_volumes(mesh)
    out = {"wall": vol["wall"] * case.density(mesh.shell.material)}
    for part in mesh.solids:
        out[part.name] = vol[part.name] * case.density(part.material)
    out["point_masses"] = float(sum(p.mass for p in mesh.point_masses))
    out["total"] = float(sum(out.values()))
    return out


def tie_gap(mesh) -> float:
    """Largest distance between a tied solid node and its shell point mid + ζ (h/2) d [m]."""
    parts = {p.name: p for p in mesh.solids}
    s = mesh.shell
    gap = 0.0
    for t in mesh.ties:
        target = s.mid[t.shell_nodes] + t.zeta[:, None] * 0.5 * (s.top - s.bottom)[t.shell_nodes]
        gap = max(gap, float(np.abs(parts[t.solid_part].points[t.solid_nodes] - target).max(initial=0.0)))
    return gap


def check_mesh(mesh, case) -> dict:
    """All checks; raises nothing, returns a report dict (tests assert on it)."""
    det, _ = shell_jacobians(mesh.shell)
    used = np.zeros(len(mesh.shell.top), dtype=bool)
    used[mesh.shell.elements.ravel()] = True
    return {"shell_min_jacobian": float(det.min()), "shell_unused_nodes": int((~used).sum()),
            "shell_min_corner_sine": float(shell_corner_sines(mesh.shell).min()),
            "solids": {p.name: check_solid(p) for p in mesh.solids},
            "tie_gap": tie_gap(mesh), "volumes": mesh_volumes(mesh), "analytic_volumes": analytic_volumes(case)}
