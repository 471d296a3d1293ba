"""meshes.build: conformity, exact geometry of flats and plates, ties, tags, volumes against
closed forms (meshes/checks.py docstring), imperfections, misplaced and rotated ceramics."""
import math
from pathlib import Path

import numpy as np
import pytest

from gyrofem import meshes
from gyrofem.fem.case import ceramic_footprint, load_case, load_case_text
from gyrofem.meshes.checks import analytic_volumes, check_mesh, masses, shell_volume

CASES = sorted((Path(__file__).resolve().parents[1] / "cases").glob("*.toml"))
CLAMPED = '[supports.base]\ntype = "clamped"\n'


def _build(text):
    case = load_case_text(text)
    return case, meshes.build(case)


@pytest.mark.parametrize("path", CASES, ids=[p.stem for p in CASES])
def test_every_case_meshes_and_passes_checks(path):
    case = load_case(path)
    mesh = meshes.build(case)
    report = check_mesh(mesh, case)
    assert report["shell_min_jacobian"] > 0 and report["shell_unused_nodes"] == 0
    for name, s in report["solids"].items():
        assert s["watertight"] and s["winding_consistent"], name
        assert s["min_jacobian"] > 0 and s["unused_nodes"] == 0, name
        assert math.isclose(s["surface_volume"], s["volume"], rel_tol=2e-3), name
    assert report["tie_gap"] < 1e-15
    from gyrofem.meshes.layout import foot_stub
    wall_stub = case.base is not None and case.base.model == "superelement" and foot_stub(case)[0] > 0
    assert len(mesh.solids) == len(case.ceramics) + (case.base is not None) + wall_stub


def test_plain_cylinder_volume_converges_at_interpolation_order():
    """Quadratic interpolation of the circle: volume error O(Δθ⁴) (observed rate ≥ 3.5)."""
    errs = []
    for n in (16, 32):
        case, mesh = _build(CLAMPED + f"[ceramics]\ncount = 0\n[flats]\nlayout = \"none\"\n[mesh]\nn_circumferential = {n}\n")
        a, h, L = 10e-3, 0.5e-3, 15e-3
        errs.append(abs(shell_volume(mesh.shell) / (2 * math.pi * a * h * L) - 1))
    assert errs[1] < 1e-5
    assert math.log2(errs[0] / errs[1]) > 3.5


def test_flat_top_points_lie_on_the_plane_and_flat_volume():
    case, mesh = _build(CLAMPED)
    shell = mesh.shell
    vol = analytic_volumes(case)
    for f in case.flats:
        nodes = np.unique(shell.elements[shell.element_tags[f"flat_{f.index}"]])
        n = np.array([math.cos(f.theta), math.sin(f.theta), 0.0])
        assert np.abs(shell.top[nodes] @ n - f.plane_distance).max() < 1e-15
        # remaining wall under the flat: l (d w/2 - R_i² α), inner surface interpolated
        assert math.isclose(shell_volume(shell, shell.element_tags[f"flat_{f.index}"]), vol[f"flat_{f.index}"], rel_tol=1e-5)
        # the thinnest point is the flat's centre line: h = d - R_i
        assert math.isclose(shell.thickness[nodes].min(), f.plane_distance - case.cylinder.inner_radius, rel_tol=1e-12)


def test_wall_volume_with_flats_within_ramp():
    """Wall = cylinder - pockets, up to the ramp the shell puts at each flat's axial ends: one
    quadratic element row whose end node dips by the pocket, i.e. 1/6 of the row × the pocket's
    cross-section per end."""
    case, mesh = _build(CLAMPED)
    exact = analytic_volumes(case)["wall"]
    Ro = case.cylinder.outer_radius
    row = case.cylinder.length / case.mesh.n_axial
    ramp = sum(2 * row / 6 * (Ro ** 2 * math.atan2(f.width / 2, f.plane_distance) - f.plane_distance * f.width / 2)
               for f in case.flats)
    assert abs(shell_volume(mesh.shell) - exact) < 1.5 * ramp + 1e-6 * exact


def test_plates_on_flats_are_exact_boxes_and_tied():
    case, mesh = _build(CLAMPED)
    vols = analytic_volumes(case)
    rep = check_mesh(mesh, case)
    for part in mesh.solids:
        assert math.isclose(rep["volumes"][part.name], vols[part.name], rel_tol=1e-9)
        inner = part.points[part.node_sets["electrode_inner"]]
        outer = part.points[part.node_sets["electrode_outer"]]
        c = case.ceramics[int(part.name.split("_")[1]) - 1]
        f = case.flats[c.flat - 1]
        n = np.array([math.cos(f.theta), math.sin(f.theta), 0.0])
        assert np.abs(inner @ n - f.plane_distance).max() < 1e-15
        assert np.abs(outer @ n - f.plane_distance - c.thickness).max() < 1e-15
        assert np.allclose(part.poling, n, atol=1e-15)
    total = masses(mesh, case)
    assert math.isclose(total["ceramic_1"], 7750.0 * 3e-9, rel_tol=1e-9)   # PZT-5A ρ = 7750 kg/m³


def test_inward_poling_flips_axis():
    _, mesh = _build(CLAMPED + '[ceramics]\npoling = "inward"\n')
    p = mesh.solids[2]       # ceramic 3 at 90°
    assert np.allclose(p.poling, [0.0, -1.0, 0.0], atol=1e-15)


def test_curved_plates_volume_and_radial_poling():
    case, mesh = _build(CLAMPED + '[ceramics]\nbonding = "curved"\n')
    vols = analytic_volumes(case)
    rep = check_mesh(mesh, case)
    Ro = case.cylinder.outer_radius
    for part in mesh.solids:
        assert math.isclose(rep["volumes"][part.name], vols[part.name], rel_tol=1e-5)
        r_in = np.hypot(*part.points[part.node_sets["electrode_inner"], :2].T)
        assert np.abs(r_in - Ro).max() < 1e-15
        centre = part.points[part.elements].mean(axis=1)
        radial = centre[:, :2] / np.hypot(*centre[:, :2].T)[:, None]
        assert np.allclose(part.poling[:, :2], radial, atol=1e-12)


def test_misplaced_ceramic_position():
    """Δθ moves the plate's centre on the flat to s = d tan Δθ; Δz moves it axially."""
    case, mesh = _build(CLAMPED + "[[ceramics.misplacement]]\nceramic = 3\ndtheta_deg = 1.0\ndz = 1e-4\n")
    c, f = case.ceramics[2], case.flats[2]
    part = mesh.solids[2]
    face = part.points[part.node_sets["electrode_inner"]]
    t = np.array([-math.sin(f.theta), math.cos(f.theta), 0.0])
    s = face @ t
    assert math.isclose(0.5 * (s.min() + s.max()), f.plane_distance * math.tan(math.radians(1.0)), rel_tol=1e-12)
    assert math.isclose(0.5 * (face[:, 2].min() + face[:, 2].max()), 12e-3 + 1e-4, rel_tol=1e-12)
    assert math.isclose(s.max() - s.min(), c.width, rel_tol=1e-12)


@pytest.mark.parametrize("bonding,rotation", [("flat", 3.0), ("flat", 5.0), ("flat", 7.0), ("flat", -7.9),
                                              ("curved", 20.0), ("curved", -25.0), ("curved", 45.0)])
def test_rotated_ceramic_edges_are_mesh_lines(bonding, rotation):
    """The shell elements under the plate tile exactly its rotated rectangle: their outline is
    the plate's outline and their area its area (flat: exactly). Rotations up to the fit limit
    (reference flats: the 3 × 2 mm plate's corner touches the 3.6 × 2.4 mm flat's edge at about
    ±7.9° (with the loader's clearance); the loader refuses beyond) mesh with convex elements: every corner angle of every
    shell element between 5° and 175° (sine > 0.087), positive Jacobians, ties closed."""
    case, mesh = _build(CLAMPED + f'[ceramics]\nbonding = "{bonding}"\n'
                        f"[[ceramics.misplacement]]\nceramic = 2\nrotation_deg = {rotation}\n")
    c = case.ceramics[1]
    flat = case.flats[c.flat - 1] if c.flat else None
    corners, s_c, z_c = ceramic_footprint(c, case.cylinder, flat)
    part = mesh.solids[1]
    lattice = part.points[part.node_sets["bonded"]]
    tie = mesh.ties[1]
    assert np.array_equal(mesh.shell.top[tie.shell_nodes], lattice)
    # local coordinates of the bonded nodes in the rotated plate frame
    if flat is not None:
        t = np.array([-math.sin(flat.theta), math.cos(flat.theta), 0.0])
        s = lattice @ t
    else:
        th = np.arctan2(lattice[:, 1], lattice[:, 0]) - (c.theta + c.dtheta)
        s = case.cylinder.outer_radius * th
    z = lattice[:, 2]
    a = (s - s_c) * math.cos(c.rotation) + (z - z_c) * math.sin(c.rotation)
    b = -(s - s_c) * math.sin(c.rotation) + (z - z_c) * math.cos(c.rotation)
    assert np.abs(a).max() <= c.width / 2 * (1 + 1e-12) and np.abs(b).max() <= c.length / 2 * (1 + 1e-12)
    on_edge = np.isclose(np.abs(a), c.width / 2, rtol=1e-12) | np.isclose(np.abs(b), c.length / 2, rtol=1e-12)
    assert on_edge.sum() > 8
    report = check_mesh(mesh, case)
    vol = report["volumes"][part.name]
    assert math.isclose(vol, analytic_volumes(case)[part.name], rel_tol=1e-9 if flat is not None else 1e-5)
    assert report["shell_min_jacobian"] > 0 and report["shell_min_corner_sine"] > math.sin(math.radians(5.0))
    assert report["tie_gap"] < 1e-15 and report["shell_unused_nodes"] == 0
    for s in report["solids"].values():
        assert s["min_jacobian"] > 0 and s["watertight"]


def test_flat_rotation_sweep_up_to_the_fit_limit():
    """Every rotation the loader accepts on the reference flat meshes (convex elements: every
    corner angle ≥ 7°, exact plate volume w l t, closed ties); just past the fit limit the loader
    refuses."""
    from gyrofem.fem.errors import GyrofemInputError
    for rotation in (-7.9, -6.5, -4.0, -1.0, 1.0, 2.5, 4.0, 5.5, 6.5, 7.5, 7.9):
        case, mesh = _build(CLAMPED + f"[[ceramics.misplacement]]\nceramic = 2\nrotation_deg = {rotation}\n")
        report = check_mesh(mesh, case)
        assert report["shell_min_jacobian"] > 0 and report["shell_min_corner_sine"] > math.sin(math.radians(7.0)), rotation
        assert report["tie_gap"] < 1e-15
        assert math.isclose(report["volumes"]["ceramic_2"], 2e-3 * 3e-3 * 0.5e-3, rel_tol=1e-9)
    with pytest.raises(GyrofemInputError, match="does not fit inside its flat"):
        load_case_text(CLAMPED + "[[ceramics.misplacement]]\nceramic = 2\nrotation_deg = 8.0\n")


def test_base_disk_tie_and_volume():
    """Shell base-edge points at ζ = -1, 0, +1 are disk top-face nodes (the conforming solid base
    of model = "solid"; and, on the perfect device, the base's own ring lines of the superelement
    model); disk + stem volume π R_o² t_d + π r_s² L_s; clamp face at z = -(t_d + L_s)."""
    import dataclasses

    from gyrofem.meshes.base import conforming_tie
    case = load_case(CASES[[p.stem for p in CASES].index("reference_vcg")])
    # the shell's foot on the disk (no solid wall stub: test_foot_stub_replaces_the_walls_foot)
    case = dataclasses.replace(case, mesh=dataclasses.replace(case.mesh, foot_stub_layers=0))
    solid = dataclasses.replace(case, base=dataclasses.replace(case.base, model="solid"))
    m_solid = meshes.build(solid)
    mesh = meshes.build(case)
    base = next(p for p in mesh.solids if p.name == "base")
    tie = next(t for t in m_solid.ties if t.name == "tie_base")
    n = case.mesh.wall_ring_elements                                 # the ring's lines: 2n + 1 nodes
    assert sorted(set(tie.zeta.tolist())) == np.linspace(-1.0, 1.0, 2 * n + 1).tolist()
    assert set(tie.shell_nodes.tolist()) == set(m_solid.shell.node_sets["base_edge"].tolist())
    assert np.array_equal(next(p for p in m_solid.solids if p.name == "base").points, base.points)
    assert np.abs(base.points[tie.solid_nodes, 2]).max() == 0.0
    (ft,) = mesh.foot_ties
    conf = conforming_tie(ft, mesh.shell, base)          # the perfect wall sits on the ring lines
    assert np.array_equal(np.sort(conf.solid_nodes), np.sort(tie.solid_nodes))
    rep = check_mesh(mesh, case)
    assert math.isclose(rep["volumes"]["base"], analytic_volumes(case)["base"], rel_tol=1e-5)
    clamp = base.points[base.node_sets["clamp"]]
    assert np.allclose(clamp[:, 2], -9e-3, atol=1e-18)
    assert math.isclose(np.hypot(*clamp[:, :2].T).max(), 4.5e-3, rel_tol=1e-12)
    tags = mesh.meta["solid_element_tags"]["base"]
    assert len(tags["disk"]) + len(tags["stem"]) == len(base.elements)


def test_edges_tags_and_orientation():
    case, mesh = _build(CLAMPED)
    s = mesh.shell
    assert np.allclose(s.top[s.node_sets["lip_edge"], 2], 15e-3) and np.allclose(s.top[s.node_sets["base_edge"], 2], 0.0)
    assert s.edge_sets["lip_edge"].shape == (mesh.meta["n_theta_elements"], 3)
    # ∂x/∂ξ × ∂x/∂η points along +director (outward): checked via positive 3D Jacobian
    assert check_mesh(mesh, case)["shell_min_jacobian"] > 0
    # ≥ 8 elements per n = 2 wavelength: largest angular element span ≤ 22.5°
    th = np.unwrap(np.arctan2(s.mid[s.node_sets["lip_edge"], 1], s.mid[s.node_sets["lip_edge"], 0]))
    assert np.degrees(np.abs(np.diff(th[::2])).max()) <= 22.5


def test_thickness_harmonic_and_ovality_move_the_surfaces():
    """h(θ) = h0 (1 + a4 cos 4(θ - φ4)), a(θ) = a0 + δ cos 2(θ - φ) on nodes off the flats."""
    case, mesh = _build(CLAMPED + "[ceramics]\ncount = 0\n[flats]\nlayout = \"none\"\n"
                        "[[imperfections.thickness_harmonics]]\norder = 4\namplitude = 0.03\nphase_deg = 10.0\n"
                        "[imperfections.ovality]\namplitude = 2e-5\nphase_deg = 30.0\n")
    s = mesh.shell
    th = np.arctan2(s.mid[:, 1], s.mid[:, 0])
    assert np.allclose(s.thickness, 0.5e-3 * (1 + 0.03 * np.cos(4 * (th - math.radians(10)))), rtol=0, atol=1e-16)
    assert np.allclose(np.hypot(*s.mid[:, :2].T), 10e-3 + 2e-5 * np.cos(2 * (th - math.radians(30))), rtol=0, atol=1e-16)


def test_point_mass_on_a_node():
    case = load_case(CASES[[p.stem for p in CASES].index("point_mass")])
    mesh = meshes.build(case)
    (pm,) = mesh.point_masses
    x = mesh.shell.mid[pm.shell_node]
    assert math.isclose(math.degrees(math.atan2(x[1], x[0])), 22.5, abs_tol=1e-9) and math.isclose(x[2], 15e-3)
    assert pm.mass == 1e-6 and pm.zeta == 0.0
    _, wall = _build(CLAMPED + "[[imperfections.point_masses]]\nmass = 2e-6\ntheta_deg = 20.0\nz = 5e-3\n")
    x = wall.shell.mid[wall.point_masses[0].shell_node]
    assert math.isclose(x[2], 5e-3) and wall.point_masses[0].zeta == 1.0


def test_total_mass_against_closed_forms():
    """Σ ρ V of every part vs the closed forms (steel 7850, PZT-5A 7750 kg/m³): plates exact,
    base and wall to interpolation tolerance plus the flats' ramps (see the wall test)."""
    from gyrofem.validation.references import MESH_DENSITIES
    case = load_case(CASES[[p.stem for p in CASES].index("reference_vcg")])
    mesh = meshes.build(case)
    got = masses(mesh, case)
    vol = analytic_volumes(case)
    steel, pzt = MESH_DENSITIES["steel"], MESH_DENSITIES["PZT-5A"]
    expected = steel * (vol["wall"] + vol["base"] + vol.get("foot_stub", 0.0)) + pzt * sum(vol[f"ceramic_{k}"] for k in range(1, 9))
    assert math.isclose(got["total"], expected, rel_tol=2e-4)
    assert math.isclose(got["base"], steel * vol["base"], rel_tol=1e-5)
    assert math.isclose(got["ceramic_5"], pzt * 3e-9, rel_tol=1e-9)


def test_explicit_flats_without_ceramics():
    """Two listed flats at different heights, no plates: both planes exact, grid lines through
    all their edges (each flat's elements tile exactly its rectangle)."""
    case, mesh = _build(CLAMPED + '[ceramics]\ncount = 0\n[flats]\nlayout = "list"\n'
                        "[[flats.list]]\ntheta_deg = 30.0\nz_center = 4e-3\nwidth = 3e-3\nlength = 2e-3\n"
                        "[[flats.list]]\ntheta_deg = 200.0\nz_center = 10e-3\ndepth = 5e-5\nlength = 4e-3\n"
                        "[mesh]\nn_circumferential = 48\n")
    s = mesh.shell
    vol = analytic_volumes(case)
    for f in case.flats:
        idx = s.element_tags[f"flat_{f.index}"]
        nodes = np.unique(s.elements[idx])
        n = np.array([math.cos(f.theta), math.sin(f.theta), 0.0])
        assert np.abs(s.top[nodes] @ n - f.plane_distance).max() < 1e-15
        z = s.top[nodes, 2]
        assert math.isclose(z.min(), f.z_center - f.length / 2) and math.isclose(z.max(), f.z_center + f.length / 2)
        assert math.isclose(shell_volume(s, idx), vol[f"flat_{f.index}"], rel_tol=1e-5)


def test_symmetric_layout_keeps_its_symmetry():
    """With a base disk the count around must be a multiple of 12; it is raised by whole classes
    of equal segments, so the 8-fold reference layout stays 8-fold: the element boundary angles
    repeat every 45° (a requirement for the degenerate n = 2 pair of the ideal device)."""
    for n in (16, 40, 48, 64):
        case, mesh = _build(f"[mesh]\nn_circumferential = {n}\n")
        N = mesh.meta["n_theta_elements"]
        assert N % 12 == 0 and N % 8 == 0
        lip = mesh.shell.node_sets["lip_edge"]
        th = np.mod(np.degrees(np.arctan2(mesh.shell.mid[lip, 1], mesh.shell.mid[lip, 0])), 360.0)
        diff = np.mod(th[:, None] + 45.0 - th[None, :] + 180.0, 360.0) - 180.0
        assert np.abs(diff).min(axis=1).max() < 1e-9


def test_base_is_as_symmetric_as_the_device():
    """The base's nodes map onto themselves under a 45° turn about the axis (8-fold layout): the
    solid base must not lower the device's symmetry (a 4-fold base splits the n = 2 pair)."""
    from scipy.spatial import cKDTree
    case = load_case(CASES[[p.stem for p in CASES].index("reference_vcg")])
    base = next(p for p in meshes.build(case).solids if p.name == "base")
    c, s = math.cos(math.pi / 4), math.sin(math.pi / 4)
    turned = base.points @ np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    dist, _ = cKDTree(base.points).query(turned)
    assert dist.max() < 1e-12


def test_flat_step_option_shortens_the_ramp():
    """mesh.flat_step = δ puts grid lines δ outside each flat's axial ends: the ramp volume
    shrinks to 2 (δ/6) × pocket cross-section per flat."""
    case, mesh = _build(CLAMPED + "[mesh]\nflat_step = 0.1e-3\n")
    exact = analytic_volumes(case)["wall"]
    Ro = case.cylinder.outer_radius
    ramp = sum(2 * 0.1e-3 / 6 * (Ro ** 2 * math.atan2(f.width / 2, f.plane_distance) - f.plane_distance * f.width / 2)
               for f in case.flats)
    assert abs(shell_volume(mesh.shell) - exact) < 1.5 * ramp + 1e-6 * exact
    assert check_mesh(mesh, case)["shell_min_jacobian"] > 0


def test_mesh_level_refusals_are_one_line_input_errors():
    """What only the mesher can see is refused like bad input: a point mass squeezed into the
    narrow gap between a plate rotated to its fit limit and the flat's corner. (A plate rotated by
    40° on the curved surface with its top corner 10 µm below the lip, and a point mass inside a
    plate's patch, used to be refused here; both now mesh.)"""
    from gyrofem.fem.errors import GyrofemInputError
    case = load_case_text(CLAMPED + '[ceramics]\nbonding = "curved"\nz_center = 13.2e-3\n'
                          "[[ceramics.misplacement]]\nceramic = 1\nrotation_deg = 40.0\n")
    report = check_mesh(meshes.build(case), case)
    assert report["shell_min_corner_sine"] > 0.2 and report["tie_gap"] < 1e-15
    case = load_case_text(CLAMPED + "[[imperfections.point_masses]]\nmass = 1e-6\ntheta_deg = 51.6\nz = 10.3e-3\n"
                          "[[ceramics.misplacement]]\nceramic = 2\nrotation_deg = 7.5\n")
    with pytest.raises(GyrofemInputError, match=r"point_masses: no valid mesh of ceramic 2's patch"):
        meshes.build(case)


@pytest.mark.parametrize("theta,z,rotation,where", [
    (0.3, 12.05e-3, 0.0, "plate"), (0.0, 12.0e-3, 0.0, "plate"), (5.5, 12.0e-3, 0.0, "plate"),
    (6.5, 13.7e-3, 0.0, "ring"), (0.0, 10.25e-3, 0.0, "ring"), (6.6, 10.25e-3, 0.0, "ring"),
    (51.0, 12.05e-3, 7.5, "ring"), (45.1, 12.05e-3, 7.5, "plate")])
def test_point_mass_inside_a_plate_patch_gets_a_node(theta, z, rotation, where):
    """A point mass inside a ceramic's re-meshed patch gets a wall node at exactly its (θ, z):
    under the plate's footprint the plate lattice gets a line through it (the mass then sits at
    the bond interface, ζ = +1 of the wall node under the plate), in the ring between plate and
    flat edge a ring element corner is moved onto it. The mesh stays valid and the plate's
    bonded face still tiles the plate exactly (volume w l t)."""
    case, mesh = _build(CLAMPED + f"[[imperfections.point_masses]]\nmass = 1e-6\ntheta_deg = {theta}\nz = {z}\n"
                        f"[[ceramics.misplacement]]\nceramic = 2\nrotation_deg = {rotation}\n")
    (pm,) = mesh.point_masses
    x = mesh.shell.mid[pm.shell_node]
    assert math.isclose(math.degrees(math.atan2(x[1], x[0])), theta, abs_tol=1e-9) and abs(x[2] - z) < 1e-12
    k = 1 if theta < 22.5 else 2
    under = pm.shell_node in set(mesh.ties[k - 1].shell_nodes.tolist())
    assert under == (where == "plate") or (theta == 0.0 and z == 12.0e-3)
    report = check_mesh(mesh, case)
    assert report["shell_min_jacobian"] > 0 and report["shell_min_corner_sine"] > 0.04 and report["tie_gap"] < 1e-15
    assert math.isclose(report["volumes"][f"ceramic_{k}"], 2e-3 * 3e-3 * 0.5e-3, rel_tol=1e-9)


def test_flat_edges_follow_the_imperfect_outer_surface():
    """With thickness harmonics and ovality the flat keeps its plane (distance d from the axis,
    from the nominal width/depth) and its side edges move to where that plane meets the perturbed
    outer surface R_o(θ) = a(θ) + h(θ)/2 (meshes.layout.flat_edges): the edge nodes' top points lie
    on the plane and on the perturbed cylinder (1e-12 m), so the outer surface has no step there;
    the plates still sit exactly on the plane (volume w l t) and are tied."""
    from gyrofem.fem.case import outer_radius_at
    case, mesh = _build(CLAMPED + "[[imperfections.thickness_harmonics]]\norder = 4\namplitude = 0.05\nphase_deg = 10.0\n"
                        "[imperfections.ovality]\namplitude = 1e-5\nphase_deg = 30.0\n")
    top = mesh.shell.top
    moved = 0.0
    for f in case.flats:
        n = np.array([math.cos(f.theta), math.sin(f.theta), 0.0])
        t = np.array([-math.sin(f.theta), math.cos(f.theta), 0.0])
        zin = (top[:, 2] >= f.z_center - 0.5 * f.length - 1e-12) & (top[:, 2] <= f.z_center + 0.5 * f.length + 1e-12)
        near = zin & (top @ n > 0.9 * f.plane_distance)
        on = near & (np.abs(top @ n - f.plane_distance) < 1e-13)
        s = top @ t
        for edge in (s[on].min(), s[on].max()):
            nodes = np.flatnonzero(on & (np.abs(s - edge) < 1e-12))
            assert nodes.size >= 3
            th = np.arctan2(top[nodes, 1], top[nodes, 0])
            assert np.abs(np.hypot(top[nodes, 0], top[nodes, 1]) - outer_radius_at(case.cylinder, case.imperfections, th)).max() < 1e-12
            moved = max(moved, abs(abs(edge) - 0.5 * f.width))
    assert moved > 1e-5          # the edges really moved (by up to ~0.1 mm here)
    report = check_mesh(mesh, case)
    assert report["shell_min_jacobian"] > 0 and report["tie_gap"] < 1e-15
    for c in case.ceramics:
        assert math.isclose(report["volumes"][f"ceramic_{c.index}"], c.width * c.length * c.thickness, rel_tol=1e-9)


@pytest.mark.parametrize("amplitude,message", [(0.4, "lies inside the flat's plane"),
                                               (0.1, "does not fit inside flat 1 once the thickness harmonics")])
def test_imperfections_that_swallow_a_flat_are_refused(amplitude, message):
    """A 4th thickness harmonic with its trough on the flats lowers R_o there by h a / 2: beyond
    the flat's depth (70 µm) the plane no longer cuts the surface; at 25 µm the flat's edges move
    in by ≈ 25 µm / tan(6.7°) ≈ 0.2 mm and the 2 mm plate no longer fits its flat."""
    from gyrofem.fem.errors import GyrofemInputError
    case = load_case_text(CLAMPED + f"[[imperfections.thickness_harmonics]]\norder = 4\namplitude = {amplitude}\n"
                          "phase_deg = 45.0\n")
    with pytest.raises(GyrofemInputError, match=message):
        meshes.build(case)


def test_point_mass_splits_only_its_element_and_keeps_the_base():
    """On a base device a lip mass at 10° (not on the lattice) adds no symmetric grid lines: the
    wall lattice is the nominal one with the element holding the mass split (6 more elements,
    so the count stays a multiple of 6), every base ring line keeps a foot node on it, and the
    base mesh is the perfect device's (one base design)."""
    case = load_case(CASES[[p.stem for p in CASES].index("reference_vcg")])
    perfect = meshes.build(case)
    imp = load_case_text(case.text + "\n[[imperfections.point_masses]]\nmass = 1e-6\ntheta_deg = 10.0\nlocation = \"lip\"\n")
    mesh = meshes.build(imp)
    assert mesh.meta["n_theta_elements"] == perfect.meta["n_theta_elements"] + 6
    base0 = next(p for p in perfect.solids if p.name == "base")
    base1 = next(p for p in mesh.solids if p.name == "base")
    assert np.array_equal(base0.points, base1.points) and np.array_equal(base0.elements, base1.elements)
    (ft,) = mesh.foot_ties
    foot = mesh.shell.mid[mesh.shell.node_sets["base_edge"]]      # the shell's foot (on the stub: the same θ)
    th = np.arctan2(foot[:, 1], foot[:, 0])
    gap = np.abs((th[None, :] - ft.line_theta[:, None] + np.pi) % (2 * np.pi) - np.pi).min(axis=1)
    assert gap.max() < 1e-12
    pm = mesh.point_masses[0]
    assert math.isclose(math.degrees(math.atan2(mesh.shell.mid[pm.shell_node, 1], mesh.shell.mid[pm.shell_node, 0])), 10.0)


def test_thickness_harmonic_keeps_the_foot_on_the_base_lines():
    """A 1 % order-4 thickness harmonic moves the flats' edges (their plane meets a thicker or
    thinner wall), so the wall's θ lattice moves; below the lowest flat it bends back to the
    nominal lattice, so every foot node stays on a base ring line (to round-off), and the flats'
    nodes stay on their planes."""
    case = load_case(CASES[[p.stem for p in CASES].index("reference_vcg")])
    imp = load_case_text(case.text + "\n[[imperfections.thickness_harmonics]]\norder = 4\namplitude = 0.01\nphase_deg = 10.0\n")
    mesh = meshes.build(imp)
    (ft,) = mesh.foot_ties
    foot = mesh.shell.mid[mesh.shell.node_sets["base_edge"]]      # the shell's foot (on the stub: the same θ)
    th = np.arctan2(foot[:, 1], foot[:, 0])
    assert np.abs((th - ft.line_theta + np.pi) % (2 * np.pi) - np.pi).max() < 1e-12
    lip = mesh.shell.mid[mesh.shell.node_sets["lip_edge"]]
    th_lip = np.arctan2(lip[:, 1], lip[:, 0])
    assert np.abs((th_lip - ft.line_theta + np.pi) % (2 * np.pi) - np.pi).max() > 1e-5     # the lattice did move
    s = mesh.shell
    for f in imp.flats:
        nodes = np.unique(s.elements[s.element_tags[f"flat_{f.index}"]])
        n = np.array([math.cos(f.theta), math.sin(f.theta), 0.0])
        assert np.abs(s.top[nodes] @ n - f.plane_distance).max() < 1e-15


@pytest.mark.parametrize("across", [1, 2])
def test_foot_stub_replaces_the_walls_foot(across):
    """[mesh] foot_stub_layers/height: the wall's foot up to the stub height h_s is hexahedron27
    (the wall's cross-section, ``wall_ring_elements`` across it, each line's 2n + 1 nodes evenly
    spaced from the inner to the outer surface), the shell starts there and is tied on the stub's
    top face.
    ``model = "solid"``: the stub is the conforming base's wall ring extruded (base volume
    π R_o² t_d + π r_s² L_s + 2π a h h_s, meshes.checks.analytic_volumes). Superelement: the
    stub is the wall's own part "foot_stub" (volume 2π a h h_s), the base design is the one
    without a stub (ring at z = 0), and the stub's bottom nodes are the FootTie's dependent side,
    on the base's ring nodes for the perfect device."""
    import dataclasses

    from gyrofem.fem.errors import GyrofemInputError
    case = load_case(CASES[[p.stem for p in CASES].index("reference_vcg")])
    case = dataclasses.replace(case, mesh=dataclasses.replace(case.mesh, n_circumferential=24, n_axial=6,
                                                              base_radial_elements=2, disk_axial_elements=2,
                                                              foot_stub_layers=3, foot_stub_height=1.25e-3,
                                                              wall_ring_elements=across))
    stub_volume = 2 * math.pi * 10e-3 * 0.5e-3 * 1.25e-3
    for model in ("solid", "superelement"):
        c = dataclasses.replace(case, base=dataclasses.replace(case.base, model=model))
        mesh = meshes.build(c)
        s = mesh.shell
        base = next(p for p in mesh.solids if p.name == "base")
        assert np.allclose(s.mid[s.node_sets["base_edge"], 2], 1.25e-3, rtol=0, atol=1e-15)
        assert s.mid[:, 2].min() == pytest.approx(1.25e-3, abs=1e-15)
        rep = check_mesh(mesh, c)
        ana = analytic_volumes(c)
        assert rep["solids"]["base"]["min_jacobian"] > 0 and rep["solids"]["base"]["watertight"]
        tags = mesh.meta["solid_element_tags"]
        if model == "solid":
            assert len(tags["base"]["stub"]) == 3 * across * mesh.meta["n_theta_elements"]
            assert len(tags["base"]["disk"]) + len(tags["base"]["stem"]) + len(tags["base"]["stub"]) == len(base.elements)
            assert np.isclose(base.points[:, 2].max(), 1.25e-3, rtol=0, atol=1e-15)
            assert math.isclose(rep["volumes"]["base"], ana["base"], rel_tol=1e-5)
            tie = next(t for t in mesh.ties if t.name == "tie_base")
            assert np.allclose(base.points[tie.solid_nodes, 2], 1.25e-3, rtol=0, atol=1e-15)
            assert rep["tie_gap"] < 1e-12
        else:
            stub = next(p for p in mesh.solids if p.name == "foot_stub")
            assert len(tags["foot_stub"]["stub"]) == len(stub.elements) == 3 * across * mesh.meta["n_theta_elements"]
            assert rep["solids"]["foot_stub"]["min_jacobian"] > 0 and rep["solids"]["foot_stub"]["watertight"]
            assert math.isclose(rep["volumes"]["foot_stub"], stub_volume, rel_tol=1e-5)
            assert math.isclose(ana["foot_stub"], stub_volume, rel_tol=1e-12)
            assert math.isclose(rep["volumes"]["base"], ana["base"], rel_tol=1e-5)
            assert base.points[:, 2].max() == 0.0
            (ft,) = mesh.foot_ties
            assert ft.dependent_part == "foot_stub" and ft.shell_nodes.size == 0
            assert ft.ring_nodes.shape[1] == 2 * across + 1
            d = np.abs(stub.points[ft.dependent_nodes].reshape(-1, 2 * across + 1, 3) - base.points[ft.ring_nodes]).max()
            assert d < 1e-15
            # the ring's lines: evenly spaced radially from the inner to the outer surface
            r = np.linalg.norm(base.points[ft.ring_nodes][..., :2], axis=2)
            assert np.abs(np.diff(r, 2, axis=1)).max() < 1e-15
            tie = next(t for t in mesh.ties if t.name == "tie_stub")
            gap = stub.points[tie.solid_nodes] - (s.mid[tie.shell_nodes] + tie.zeta[:, None] * 0.5 * (s.top - s.bottom)[tie.shell_nodes])
            assert np.abs(gap).max() < 1e-15
    # nothing of the wall's own below the stub's top; both keys or neither
    high = dataclasses.replace(case, mesh=dataclasses.replace(case.mesh, foot_stub_height=11e-3))
    with pytest.raises(GyrofemInputError, match="mesh.foot_stub_height"):
        meshes.build(high)
    with pytest.raises(GyrofemInputError, match="foot_stub_height"):
        load_case_text("[mesh]\nfoot_stub_layers = 2\nfoot_stub_height = 0.0\n")
    assert load_case_text("[mesh]\nfoot_stub_layers = 0\n").mesh.foot_stub_layers == 0
    # like foot_stub_height, stub_tie stays valid without a stub (the reference case file sets it)
    assert load_case_text('[mesh]\nfoot_stub_layers = 0\nstub_tie = "rigid"\n').mesh.stub_tie == "rigid"
    with pytest.raises(GyrofemInputError, match="mesh.stub_tie"):
        load_case_text('[mesh]\nstub_tie = "glued"\n')
    # without a stub the shell's foot stands on the ring (rigid-fibre lines of 2n + 1 nodes)
    bare = dataclasses.replace(case, mesh=dataclasses.replace(case.mesh, foot_stub_layers=0, foot_stub_height=0.0))
    (ft,) = meshes.build(bare).foot_ties
    assert ft.ring_nodes.shape[1] == 2 * across + 1 and ft.shell_nodes.size > 0
