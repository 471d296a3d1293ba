"""The CalculiX 3-D cross-check of the reference device (validation/calculix_device.py).

Always run (no ccx needed): the c^E conversion against the closed-form inverse of a
transversely isotropic compliance, the ccx ANISO order, and the deck's mesh (positive Jacobians,
no unmerged faces inside, the parts' masses against the analytic geometry). The ccx run itself is
skipped where CalculiX is not installed (CI).
"""
from __future__ import annotations

import numpy as np
import pytest

from gyrofem.fem.case import default_case
from gyrofem.fem.materials import PZT5A_DATA, get_material
from gyrofem.meshes.checks import analytic_volumes
from gyrofem.validation import calculix_device as cd


def test_short_circuit_stiffness_is_the_closed_form_inverse():
    """c^E of a 6mm ceramic from s^E in closed form (e.g. IEEE Std 176-1987, the hexagonal
    class relations): with D = s33 (s11 + s12) − 2 s13²,
    c11 + c12 = s33/D, c11 − c12 = 1/(s11 − s12), c13 = −s13/D, c33 = (s11 + s12)/D,
    c44 = 1/s44, c66 = 1/s66."""
    s = PZT5A_DATA
    D = s.s33E * (s.s11E + s.s12E) - 2 * s.s13E ** 2
    cp, cm = s.s33E / D, 1.0 / (s.s11E - s.s12E)
    want = np.zeros((6, 6))
    want[0, 0] = want[1, 1] = 0.5 * (cp + cm)
    want[0, 1] = want[1, 0] = 0.5 * (cp - cm)
    want[0, 2] = want[2, 0] = want[1, 2] = want[2, 1] = -s.s13E / D
    want[2, 2] = (s.s11E + s.s12E) / D
    want[3, 3] = want[4, 4] = 1.0 / s.s55E
    want[5, 5] = 1.0 / s.s66E
    c = cd.short_circuit_stiffness(get_material("PZT-5A"))
    # s66 is tabulated (44.3) rather than 2 (s11 − s12) = 44.28: c66 differs from (c11 − c12)/2 by 5e-4
    assert np.allclose(c, want, rtol=1e-12, atol=1e-12 * abs(want).max())
    assert 120e9 < c[0, 0] < 122e9 and 110e9 < c[2, 2] < 112e9       # c11E ≈ 121 GPa, c33E ≈ 111 GPa
    assert np.allclose(c, get_material("PZT-5A").stiffness, rtol=1e-12)


def test_aniso_order():
    """CalculiX's 21 ANISO constants: D1111 D1122 D2222 D1133 D2233 D3333 D1112 D2212 D3312 D1212
    D1113 D2213 D3313 D1213 D1313 D1123 D2223 D3323 D1223 D1323 D2323 (ccx manual, *ELASTIC)."""
    rng = np.random.default_rng(3)
    a = rng.normal(size=(6, 6))
    c = a + a.T
    d = cd.aniso_constants(c)
    assert np.array_equal(cd.stiffness_from_aniso(d), c)
    # Voigt 11 22 33 23 13 12 → 0..5
    assert d[0] == c[0, 0] and d[1] == c[0, 1] and d[5] == c[2, 2]
    assert d[9] == c[5, 5] and d[14] == c[4, 4] and d[20] == c[3, 3]
    assert d[6] == c[0, 5] and d[15] == c[0, 3] and d[13] == c[4, 5]


@pytest.fixture(scope="module")
def coarse():
    case = default_case()
    return case, cd.solid_model(case, cd.Density.level(1))


def test_deck_mesh_is_one_merged_continuum(coarse):
    case, m = coarse
    vol = cd.element_volumes(m)                          # raises on a non-positive Jacobian
    assert vol.min() > 0
    # no face inside the body left unmerged: two free faces at the same place would be one
    free = cd.free_faces(m)
    centre = m.points[free].mean(axis=1)
    key = np.round(centre / 1e-9).astype(np.int64)
    assert len(np.unique(key, axis=0)) == len(key)
    # the junction ring (z = 0, R_i < r < R_o) and the stem/disk interface carry no free face
    r = np.hypot(centre[:, 0], centre[:, 1])
    cyl, b = case.cylinder, case.base
    assert not np.any((np.abs(centre[:, 2]) < 1e-9) & (r > cyl.inner_radius + 1e-6))
    assert not np.any((np.abs(centre[:, 2] + b.disk_thickness) < 1e-9) & (r < b.stem_radius - 1e-6))
    # every node is used, the clamp is the stem's far face
    assert np.array_equal(np.unique(m.elements), np.arange(len(m.points)))
    assert np.allclose(m.points[m.clamp, 2], -b.disk_thickness - b.stem_length)
    assert np.hypot(*m.points[m.clamp, :2].T).max() <= b.stem_radius * (1 + 1e-12)


def test_quarter_models(coarse):
    """The deck's mesh is mirror symmetric about y = 0 and x = 0 (node for node), so a quadrant
    with the mirror conditions carries exactly the whole model's modes of that class; the
    quadrant holds a quarter of the elements and none crosses a plane."""
    from scipy.spatial import cKDTree
    case, m = coarse
    tree = cKDTree(m.points)
    scale = np.abs(m.points).max()
    for S in (np.diag([1.0, -1.0, 1.0]), np.diag([-1.0, 1.0, 1.0])):
        assert tree.query(m.points @ S)[0].max() < 1e-12 * scale
    for kind, (dy, dx) in cd.QUARTER_CLASSES.items():
        q = cd.quarter(m, kind)
        assert 4 * len(q.elements) == len(m.elements)
        assert q.points[:, :2].min() > -1e-12 * scale
        assert q.symmetry["SYMY0"][1] == dy and q.symmetry["SYMX0"][1] == dx
        assert np.allclose(q.points[q.symmetry["SYMY0"][0], 1], 0.0, atol=1e-12 * scale)
        assert sum(len(v) for v in q.element_sets.values()) == len(q.elements)
    # unfolding a rigid rotation about z (antisymmetric about both planes) gives the rotation
    q = cd.quarter(m, "AA")
    P = q.points[q.wall_mid]
    U = np.stack([-P[:, 1], P[:, 0], 0 * P[:, 0]], axis=1)[None]
    Pf, Uf = cd.unfold(P, U, "AA")
    assert np.allclose(Uf[0], np.stack([-Pf[:, 1], Pf[:, 0], 0 * Pf[:, 0]], axis=1))
    assert cd.classify(Pf, Uf)[0][:2] == (0, "θ")


def test_deck_masses(coarse):
    """Masses of the deck's parts against the analytic geometry (validation/REFERENCES.md §4):
    base and plates to 1e-5 (quadratic arcs), the wall to 2e-3 (the flats' axial end steps are
    ramps over one element in the product's wall mesh, which both models share)."""
    case, m = coarse
    vol = cd.element_volumes(m)
    exact = analytic_volumes(case.replace({"mesh.foot_stub_layers": 0}))   # the deck's wall is solid to z = 0
    base = vol[m.element_sets["DISK"]].sum() + vol[m.element_sets["STEM"]].sum()
    assert base == pytest.approx(exact["base"], rel=1e-5)
    for k in range(1, 9):
        assert vol[m.element_sets[f"PLATE{k}"]].sum() == pytest.approx(exact[f"ceramic_{k}"], rel=1e-9)
    assert vol[m.element_sets["WALL"]].sum() == pytest.approx(exact["wall"], rel=2e-3)


def test_deck_text(coarse, tmp_path):
    case, m = coarse
    deck = cd.write_deck(m, case, tmp_path / "device.inp", n_modes=20)
    text = deck.read_text()
    assert text.count("*ELEMENT, TYPE=C3D20R") == len(m.element_sets)
    assert "*ELASTIC, TYPE=ANISO" in text and "*FREQUENCY" in text
    assert "CLAMP, 1, 3" in text
    # every number field fits ccx's 20-character limit
    for line in text.split("*NODE, NSET=NALL")[1].splitlines()[1:200]:
        if line and not line.startswith("*"):
            assert max(len(f.strip()) for f in line.split(",")) <= 20


def test_richardson_recovers_a_power_law():
    s = [1.0, 1.5, 2.0]
    f = [100.0 + 3.0 * x ** -1.3 for x in s]
    r = cd.richardson(s, f)
    assert r["f_inf"] == pytest.approx(100.0, abs=1e-9) and r["p"] == pytest.approx(1.3, abs=1e-9)


@pytest.mark.skipif(cd.ccx_executable() is None, reason="CalculiX (ccx) is not installed")
def test_ccx_reads_the_plate_material_in_its_frame(tmp_path):
    """One PZT-5A cube (C3D20, its edges along the plate frame e_θ, e_z, n at θ = 30°, written by
    ``write_deck``) under uniform uniaxial stress σ along n, then along e_θ: the strains must be
    the compliance's columns, ε = s^E σ (s13, s13, s33) and (s11, s12, s13), exactly (a linear
    displacement field), so ccx reads the ANISO order and the *ORIENTATION as intended.
    Rigid motions are removed by constraints the homogeneous strain satisfies (origin fixed;
    the corners on e_θ and e_z keep u·n = 0, the one on e_θ u_z = 0)."""
    import subprocess
    phi = np.radians(30.0)
    n = np.array([np.cos(phi), np.sin(phi), 0.0])
    e_z = np.array([0.0, 0.0, 1.0])
    e_t = np.cross(e_z, n)
    a = 1e-3
    lattice = np.stack(np.meshgrid(*[np.arange(3)] * 3, indexing="ij"), axis=-1).reshape(-1, 3)
    offsets = cd.HEX20_OFFSETS
    keep = [int(np.flatnonzero((lattice == o).all(1))[0]) for o in offsets]
    local = lattice[keep] * (a / 2)
    points = local[:, :1] * e_t + local[:, 1:2] * e_z + local[:, 2:3] * n
    model = cd.SolidModel(points=points, elements=np.arange(20)[None, :], element_sets={"PLATE1": np.array([0])},
                          materials={"PLATE1": "PZT-5A"}, orientations={"PLATE1": (e_t, e_z)},
                          clamp=np.array([], int), wall_mid=np.array([], int), meta={"density": {}, "foot": False})
    sigma = 1e6

    def node(x):
        return int(np.flatnonzero((np.abs(local - np.asarray(x) * a) < 1e-12).all(1))[0]) + 1

    def face_loads(axis, direction):
        lines = []
        for side, sign in ((0.0, -1.0), (1.0, 1.0)):
            on = np.flatnonzero(np.abs(local[:, axis] - side * a) < 1e-12)
            for k in on:
                corner = np.count_nonzero(np.isclose(local[k], 0.0) | np.isclose(local[k], a)) == 3
                f = sign * sigma * a * a * (-1.0 / 12.0 if corner else 1.0 / 3.0) * direction
                lines += [f"{k + 1}, {j + 1}, {f[j]:.12e}" for j in range(3)]
        return lines

    o, A, B = node([0, 0, 0]), node([1, 0, 0]), node([0, 1, 0])
    step = ["*BOUNDARY", f"{o}, 1, 3", f"{A}, 3, 3", "*EQUATION", "2", f"{A}, 1, {n[0]:.15f}, {A}, 2, {n[1]:.15f}",
            "*EQUATION", "2", f"{B}, 1, {n[0]:.15f}, {B}, 2, {n[1]:.15f}"]
    for axis, direction in ((2, n), (0, e_t)):
        step += ["*STEP", "*STATIC", "*CLOAD, OP=NEW", *face_loads(axis, direction),
                 "*NODE PRINT, NSET=NALL", "U", "*END STEP"]
    cd.write_deck(model, default_case(), tmp_path / "cube.inp", element_type="C3D20", step="\n".join(step) + "\n")
    subprocess.run([cd.ccx_executable(), "-i", "cube"], cwd=tmp_path, check=True, capture_output=True)
    text = (tmp_path / "cube.dat").read_text()
    blocks = text.split("displacements (vx,vy,vz) for set NALL")[1:]
    assert len(blocks) == 2
    s = PZT5A_DATA
    for block, want in zip(blocks, ((s.s13E, s.s13E, s.s33E), (s.s11E, s.s12E, s.s13E))):
        rows = [line.split() for line in block.splitlines()[1:] if len(line.split()) == 4]
        u = np.array([[float(v) for v in r[1:]] for r in rows])[np.argsort([int(r[0]) for r in rows])]
        # the strain as the least-squares gradient of u over the nodes, in the plate frame
        R = np.stack([e_t, e_z, n])
        grad = np.linalg.lstsq(np.c_[local, np.ones(20)], u @ R.T, rcond=None)[0][:3]
        eps = 0.5 * (grad + grad.T)
        assert np.allclose(np.diag(eps), np.array(want) * sigma, rtol=2e-5)
        assert np.abs(eps - np.diag(np.diag(eps))).max() < 1e-5 * np.abs(eps).max()


@pytest.fixture(scope="module")
def gyrofem_default():
    """gyrofem's default device (shell wall, superelement base, shorted nets): n = 1 pair mean,
    n = 2 pair mean and the torsion mode [Hz]."""
    from gyrofem import meshes
    from gyrofem.fem.assembly.assemble import assemble
    from gyrofem.fem.solvers.harmonic import coupled_pair
    case = default_case()
    res, ms = coupled_pair(assemble(meshes.build(case), case), n_modes=16, target_hz=None)
    f = np.asarray(ms.frequencies_hz)
    n1 = [i for i, c in enumerate(ms.classes) if c.n == 1][:2]
    torsion = [i for i, c in enumerate(ms.classes) if c.n == 0 and c.radial_fraction < 0.5][:1]
    return {"n2": float(np.mean(res.frequencies_hz)), "n1": float(f[n1].mean()), "torsion": float(f[torsion[0]])}


@pytest.mark.slow
@pytest.mark.parametrize("key", [
    pytest.param("n2", marks=pytest.mark.xfail(
        strict=True, raises=AssertionError,
        reason="n = 2 is +0.11 % above the converged 3-D model at the default mesh (12,802.2 vs 12,788.3 Hz; "
               "limit 0.05 %); measured in gyrofem: base mesh -4.0 Hz to its limit, the plates' electric field +1.5 Hz "
               "(not in the c^E-only reference), theta 48 -> 96 and the true flat step -0.8 Hz: about 7.6 Hz (0.06 %) "
               "is left between the converged models; on the clamped wall the shell on its 3-D stub is 4-9 Hz above "
               "CalculiX (validation/REFERENCES.md §4)")),
    "n1", "torsion"])
def test_default_device_against_the_3d_reference(gyrofem_default, key):
    """gyrofem's default result against the CalculiX reference (validation/references.py,
    CALCULIX_DEVICE): n = 2 within 0.05 %, n = 1 and torsion within 0.3 % (issue tolerances)."""
    from gyrofem.validation.references import CALCULIX_DEVICE, CALCULIX_DEVICE_RTOL
    ref = CALCULIX_DEVICE[key + "_hz"]
    assert gyrofem_default[key] == pytest.approx(ref, rel=CALCULIX_DEVICE_RTOL[key])


def test_foot_row_split_is_exact(coarse):
    """Splitting the wall's lowest row (graded toward the base) keeps the geometry (the same wall
    volume to 1e-12), the merge (no duplicate free faces) and the junction nodes."""
    case, m = coarse
    split = cd.solid_model(case, cd.Density(foot_rows=3))
    vol = cd.element_volumes(split)
    vol0 = cd.element_volumes(m)
    w = split.element_sets["WALL"]
    assert len(w) == len(m.element_sets["WALL"]) + 2 * 2 * 48        # 48 foot elements × 2 layers, 3 rows each
    assert vol[w].sum() == pytest.approx(vol0[m.element_sets["WALL"]].sum(), rel=1e-12)
    free = split.points[cd.free_faces(split)].mean(axis=1)
    key = np.round(free / 1e-9).astype(np.int64)
    assert len(np.unique(key, axis=0)) == len(key)
    z = np.unique(np.round(split.points[:, 2], 12))
    assert np.count_nonzero((z > 0) & (z < 1.2e-3)) == 2 * 3     # 3 graded rows: 5 inner levels + the row top (1.13 mm)


def test_bracket_and_its_slowest_order():
    """P_MIN = 2λ, λ the smallest root of sin(λω) + λ sin ω = 0 for a free 270° wedge (Williams
    1952); the bracket of a sequence converging at exactly that order holds the limit."""
    from scipy.optimize import brentq
    w = 1.5 * np.pi
    lam = brentq(lambda x: np.sin(x * w) + x * np.sin(w), 0.3, 0.7)
    assert cd.P_MIN == pytest.approx(2 * lam, abs=1e-3)
    f = [50.0 + 7.0 * s ** -cd.P_MIN for s in (1.5, 2.0)]
    b = cd.bracket([1.5, 2.0], f)
    assert b["lower"] == pytest.approx(50.0, abs=1e-9) and b["upper"] == f[1]
    faster = [50.0 + 7.0 * s ** -3.0 for s in (1.5, 2.0)]
    assert cd.bracket([1.5, 2.0], faster)["lower"] < 50.0 < faster[1]
