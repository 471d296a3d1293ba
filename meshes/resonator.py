"""``build(case) -> ResonatorMesh``: the wall shell, the ceramic solids, the base/stem solid, their
tie sets and point masses, with all tags (see meshes/types.py for the data layout)."""
from __future__ import annotations

import numpy as np

from gyrofem.fem.case import Case
from gyrofem.fem.errors import GyrofemInputError
from gyrofem.meshes.ceramics import build_ceramics
from gyrofem.meshes.layout import build_grid, build_patches
from gyrofem.meshes.types import PointMass, ResonatorMesh
from gyrofem.meshes.wall import build_wall


def _point_masses(case: Case, shell) -> tuple:
    """Each point mass on the wall node at its (θ, z) (the grid has lines through it; inside a
    ceramic's re-meshed patch the ring or the plate lattice is given a node there). A mass under
    a plate's footprint sits on the wall node under the plate at the spec's ζ (outer: the bond
    interface), not on the plate's outer face: the plate thickness t is small next to the
    wavelength, so the offset only changes the mass's motion by O(t × wall rotation)."""
    out = []
    mid = shell.mid
    theta_n = np.arctan2(mid[:, 1], mid[:, 0])
    r = case.cylinder.mean_radius
    for i, pm in enumerate(case.imperfections.point_masses):
        dth = np.abs((theta_n - pm.theta + np.pi) % (2 * np.pi) - np.pi)
        dist = np.hypot(r * dth, mid[:, 2] - pm.z)
        node = int(np.argmin(dist))
        if dth[node] > 1e-9 or abs(mid[node, 2] - pm.z) > 1e-9:
            raise GyrofemInputError(f"imperfections.point_masses[{i}]: no wall node at θ = {np.degrees(pm.theta):g}°, "
                                    f"z = {pm.z:g} m (mesher bug or a mass inside a ceramic's patch that could not be placed)")
        out.append(PointMass(mass=pm.mass, shell_node=node, zeta=pm.zeta, removal=getattr(pm, "removal", "point")))
    return tuple(out)


def _check_stub(case: Case, patches: tuple) -> None:
    """The solid wall stub (meshes.layout.foot_stub) is the wall's plain cross-section: nothing of
    the wall's own (flats, plates, point masses) may stand below its top."""
    from gyrofem.meshes.layout import foot_stub
    layers, height = foot_stub(case)
    if not layers:
        return
    lowest = min([p.z_min for p in patches] + [m.z for m in case.imperfections.point_masses] + [case.cylinder.length])
    if height >= lowest:
        what = "the cylinder's length" if lowest == case.cylinder.length else "the lowest flat, plate or point mass"
        raise GyrofemInputError(f"mesh.foot_stub_height: {height:g} m reaches {what} at z = {lowest:g} m "
                                "(the stub is the wall's plain foot; lower it)")


def build(case: Case) -> ResonatorMesh:
    """Mesh the resonator described by ``case``. On a base: with ``[base] model = "solid"`` the
    base is meshed on the wall's foot and tied node to node (``TieSet``); with the superelement
    the base has its own mesh, one per base design (``meshes.base.build_own_base``), and the
    foot is tied to it by a non-conforming ``FootTie``."""
    patches = build_patches(case)
    has_base = case.base is not None
    if has_base:
        _check_stub(case, patches)
    # on a base the wall's lattice is the nominal device's (the base's own, meshes.base), moved
    # with the wall's features and split at point masses (meshes.layout.build_grid ``like``), so
    # the foot's nodes stay on the base's lattice lines; its element count stays a multiple of 6
    # (the conforming solid base of [base] model = "solid" needs it; both models share the wall)
    like = None
    if has_base and not (case.base.model == "solid" and case.imperfections.point_masses):
        # (a solid base is meshed on the wall's foot, and its 3:1 transition needs the foot's
        # elements in threes of similar width, which a mass's split element breaks: with point
        # masses the "solid" wall keeps a lattice of its own)
        from gyrofem.meshes.base import nominal_grid
        like = nominal_grid(case)[2]
    grid = build_grid(case, patches, multiple_of=6 if has_base else 1, like=like)
    shell, patch_nodes, _ = build_wall(case, patches, grid)
    solids, ties = build_ceramics(case, patches, shell, patch_nodes)
    meta = {"case": case.name, "n_theta_elements": grid.n_theta, "n_z_elements": grid.n_z,
            "solid_element_tags": {},
            # as-placed plate centres (after misplacement) for post-processing
            "ceramics": {f"ceramic_{c.index}": {"theta_deg": float(np.degrees(c.theta + c.dtheta)),
                                                "z": float(c.z_center + c.dz),
                                                "rotation_deg": float(np.degrees(c.rotation)),
                                                "flat": c.flat, "poling": c.poling} for c in case.ceramics},
            "flats": {f"flat_{f.index}": {"theta_deg": float(np.degrees(f.theta)), "z": f.z_center,
                                          "width": f.width, "length": f.length, "depth": f.depth}
                      for f in case.flats}}
    foot_ties = ()
    if has_base:
        if case.base.model == "solid":
            from gyrofem.meshes.base import build_base
            base, tie, tags = build_base(case, shell, grid)
            ties = ties + (tie,)
        else:
            from gyrofem.meshes.base import build_own_base
            base, tie, tags, extra, extra_ties = build_own_base(case, shell)
            foot_ties = (tie,)
            solids, ties = solids + extra, ties + extra_ties
            for part in extra:
                meta["solid_element_tags"][part.name] = {"stub": np.arange(len(part.elements))}
        solids = solids + (base,)
        meta["solid_element_tags"][base.name] = tags
    return ResonatorMesh(shell=shell, solids=solids, ties=ties, foot_ties=foot_ties,
                         point_masses=_point_masses(case, shell), meta=meta)
