"""Craig–Bampton superelement of the solid base (fem/assembly/superelement.py).

References (all independent of the code under test):
* the orthogonal cyclic basis block-diagonalises K, M, G exactly (group theory: the matrices
  commute with the 8-fold rotation) — checked against explicit products Vᵀ A V;
* the cyclic generation pass equals the textbook Craig–Bampton reduction of the whole part
  (no symmetry used) to round-off;
* the reduced device equals the full device with its hexahedral base (the solid model of
  ``[base] model = "solid"``): statics exactly (Craig–Bampton keeps the static condensation),
  the n = 2 pair and its Bryan factor within 1e-5 with the default cutoff (2e5 Hz ≈ 15 × f_pair).
Coarse device (wall 24 × 6, base 2 × 2) for CI time; the default mesh: bench/coupled.py.
"""
from __future__ import annotations

import dataclasses
import functools
import os

import numpy as np
import pytest
import scipy.sparse as sp

os.environ.setdefault("GYROFEM_QUIET", "1")
MESH = dict(n_circumferential=24, n_axial=6, base_radial_elements=2, disk_axial_elements=2, stem_axial_elements=2,
            stem_radial_elements=1, corner_radial_elements=0)


@pytest.fixture(scope="module")
def coarse(tmp_path_factory):
    from gyrofem import meshes
    from gyrofem.fem.case import default_case
    from gyrofem.fem.elements.solid import assemble_solid
    old = os.environ.get("GYROFEM_CACHE_DIR")
    os.environ["GYROFEM_CACHE_DIR"] = str(tmp_path_factory.mktemp("se_cache"))
    case = default_case()
    case = dataclasses.replace(case, mesh=dataclasses.replace(case.mesh, **MESH))
    mesh = meshes.build(case)
    base = next(p for p in mesh.solids if p.name == "base")
    mat = case.material(base.material)
    iface = np.unique(np.asarray(mesh.foot_ties[0].ring_nodes).ravel())      # the base's own wall ring
    clamp = np.unique(np.asarray(base.face_sets["clamp"]).ravel())
    mats = assemble_solid(base.points, base.elements, mat, None)
    yield dict(case=case, mesh=mesh, base=base, mat=mat, iface=iface, clamp=clamp, mats=mats)
    if old is None:
        os.environ.pop("GYROFEM_CACHE_DIR", None)
    else:
        os.environ["GYROFEM_CACHE_DIR"] = old


def test_cyclic_basis_block_diagonalises_the_base(coarse):
    from gyrofem.fem.assembly import superelement as S
    base, mats = coarse["base"], coarse["mats"]
    N, P = S.symmetry_order(base.points, base.elements)
    assert N == 8                                     # V = elements around / 6 (meshes/base.py)
    assert max(S.commutes(A, P, N) for A in (mats.K, mats.M, mats.G)) < 1e-12
    on_axis = np.hypot(base.points[:, 0], base.points[:, 1]) < 1e-12
    b = S.cyclic_basis(len(base.points), P, N, on_axis)
    V = b.V
    assert abs(V.T @ V - sp.identity(V.shape[0])).max() < 1e-13
    for A in (mats.K, mats.M, mats.G):
        full = (V.T @ A @ V).tocoo()
        off = b.block[full.row] != b.block[full.col]
        assert np.abs(full.data[off]).max(initial=0.0) <= 1e-13 * np.abs(full.data).max()
        blocks = S.harmonic_blocks(A, b)
        for k, H in blocks.items():
            cols = np.flatnonzero(b.block == k)
            ref = (V[:, cols].T @ A @ V[:, cols]).toarray()
            assert np.abs(H.toarray() - ref).max() <= 1e-13 * np.abs(ref).max()


def test_cyclic_generation_equals_direct_craig_bampton(coarse):
    from gyrofem.fem.assembly import superelement as S
    c = coarse
    # the production path: per-sector element assembly (S.sector_elements), not c["mats"]
    cyc = S.generate(c["base"].points, c["base"].elements, c["mat"], c["iface"], c["clamp"], 2e5)
    assert cyc.symmetry_order == 8
    # the cos/sin blocks 0 < k < 4 through the complex Hermitian LDLᴴ of half their size
    assert {k: b["hermitian"] for k, b in cyc.meta["block_timings_s"].items()} == {
        0: False, 1: True, 2: True, 3: True, 4: False}
    dofs = lambda n: (3 * n[:, None] + np.arange(3)).ravel()  # noqa: E731
    K, M, G, lam = S.craig_bampton_dense(c["mats"].K, c["mats"].M, c["mats"].G, dofs(c["iface"]), dofs(c["clamp"]), 2e5)
    nb = cyc.n_interface_dofs
    for A, B in ((cyc.K, K), (cyc.M, M), (cyc.G, G)):
        assert np.abs(A[:nb, :nb] - B[:nb, :nb]).max() <= 1e-12 * np.abs(B[:nb, :nb]).max()
    np.testing.assert_allclose(np.sort(cyc.mode_frequencies_hz), np.sort(np.sqrt(lam)) / (2 * np.pi), rtol=1e-9)
    # the whole reduced pencil (interface + modal coordinates, any basis of degenerate modes)
    import scipy.linalg as sla
    w_cyc = sla.eigh(cyc.K, cyc.M, eigvals_only=True)
    w_dir = sla.eigh(K, M, eigvals_only=True)
    np.testing.assert_allclose(w_cyc, w_dir, rtol=1e-9, atol=1e-9 * w_dir.max())


def test_sector_assembly_equals_the_whole_part_where_the_harmonic_blocks_read_it(coarse):
    """An assembled entry A[r, c] sums the elements holding both nodes, so the elements touching
    one node per orbit or an axis node give the whole part's rows of those nodes (and, the
    matrices being symmetric or skew, their columns): the harmonic blocks from them equal the
    blocks from the whole part's matrices."""
    from gyrofem.fem.assembly import superelement as S
    from gyrofem.fem.elements.solid import assemble_solid
    base, mats = coarse["base"], coarse["mats"]
    N, P = S.symmetry_order(base.points, base.elements)
    on_axis = np.hypot(base.points[:, 0], base.points[:, 1]) <= S._axis_tol(base.points)
    b = S.cyclic_basis(len(base.points), P, N, on_axis)
    sel = S.sector_elements(base.elements, b)
    assert sel.size < 0.3 * len(base.elements)                      # about one sector of eight
    part = assemble_solid(base.points, base.elements[sel], coarse["mat"], None)
    nodes = np.concatenate([b.orbits[:, 0], b.axis])
    rows = (3 * nodes[:, None] + np.arange(3)).ravel()
    for A, B in ((part.K, mats.K), (part.M, mats.M), (part.G, mats.G)):
        ref = B.tocsr()[rows]
        assert abs(A.tocsr()[rows] - ref).max() <= 1e-15 * abs(ref).max()
        HA, HB = S.harmonic_blocks(A, b), S.harmonic_blocks(B, b)
        for k in HB:
            assert abs(HA[k] - HB[k]).max() <= 1e-14 * abs(HB[k]).max()


def test_element_equivariance_checks_the_rotation_of_the_element_matrices(coarse):
    """Element matrices of the rotated elements are Q A_e Qᵀ for the base's 8-fold rotation
    (round-off), and not for a 4-fold rotation operator paired with the 8-fold node map."""
    from gyrofem.fem.assembly import superelement as S
    base = coarse["base"]
    N, P = S.symmetry_order(base.points, base.elements)
    assert N == 8
    assert S.element_equivariance(base.points, base.elements, coarse["mat"], P, N) < 1e-12
    assert S.element_equivariance(base.points, base.elements, coarse["mat"], P, 4) > 1e-2
    # the mesh without the image of the first sampled element (element 0): no image to compare
    els = base.elements
    img = np.flatnonzero((np.sort(els, axis=1) == np.sort(P[els[0]])).all(axis=1))
    assert img.size == 1 and img[0] != 0
    assert S.element_equivariance(base.points, np.delete(els, img[0], axis=0), coarse["mat"], P, N) == np.inf


def test_superelement_device_equals_the_solid_base_device(coarse):
    """Statics exactly (the wall's, and the base's own field recovered from the superelement to
    single precision), the n = 2 pair and Bryan factor within 1e-5 of the full hexahedral base."""
    import scipy.sparse.linalg as spla

    from gyrofem.fem.assembly.assemble import assemble
    from gyrofem.fem.solvers.modal import modal_analysis
    case, mesh = coarse["case"], coarse["mesh"]
    out = {}
    for model in ("solid", "superelement"):
        c = dataclasses.replace(case, base=dataclasses.replace(case.base, model=model))
        m = assemble(mesh, c)
        _, pair, pj, _ = modal_analysis(c, mesh, m, n_modes=16)
        j = list(m.net_names).index("primary_drive")
        r = spla.spsolve(m.K.tocsc(), m.theta[:, j])            # static response to 1 V on the drive net
        out[model] = (m, np.array(pj["frequencies_hz"]), pj["bryan_factor"], m.info.shell_translation @ r,
                      m.theta[:, j] @ r, r)
    solid, se = out["solid"], out["superelement"]
    # the base's own static field, recovered from the superelement coordinates (single precision)
    from gyrofem.fem.assembly.superelement import recover
    base = coarse["base"]
    off_s = solid[0].info.part_offsets["base"]
    u_solid = solid[0].T[off_s:off_s + 3 * len(base.points)] @ solid[5]
    sobj = se[0].info.superelement_objects["base"]
    off = se[0].info.part_offsets["base"]
    u_se = recover(sobj, base.points, base.elements, se[0].T[off:off + sobj.ndof] @ se[5])[:, 0]
    np.testing.assert_allclose(u_se, u_solid, rtol=0, atol=1e-5 * np.abs(u_solid).max())
    assert solid[0].ndof - se[0].ndof > 0.5 * 3 * len(base.points)     # most of the base's DOFs are condensed
    info = se[0].info.superelements["base"]
    assert info.symmetry_order == 8 and info.modes > 0 and max(info.mode_frequencies_hz) < 2e5
    # statics: the Craig–Bampton basis contains the exact static condensation
    np.testing.assert_allclose(se[3], solid[3], rtol=0, atol=1e-9 * np.abs(solid[3]).max())
    assert se[4] == pytest.approx(solid[4], rel=1e-9)             # static charge (free − blocked)
    np.testing.assert_allclose(se[1], solid[1], rtol=1e-5)
    assert se[2] == pytest.approx(solid[2], rel=1e-5)
    assert abs(se[1][1] - se[1][0]) / se[1][0] < 1e-6             # the ideal pair stays degenerate


def test_superelement_admittance_equals_the_solid_base(coarse):
    """Admittance of the primary drive net (others open, Q = 2400) around the pair: k_eff (eq. 2.19,
    from the polished extrema) equals the solid-base model's within 1e-4 and |Y| away from the
    resonances within 1e-5 — the electrode coupling is untouched by the condensation of the
    (non-piezoelectric) base. At the resonance a relative frequency shift δ moves a response
    sampled on a fixed grid by up to 2Qδ; with δ ≤ 1e-6 (measured 9e-7) the peak radial amplitude
    per volt must agree within 2Q·1e-6 ≈ 5e-3."""
    from gyrofem.fem.assembly.assemble import assemble
    from gyrofem.fem.solvers.harmonic import StructuralDamping, analyse_sweep
    case, mesh = coarse["case"], coarse["mesh"]
    out = {}
    for model in ("solid", "superelement"):
        c = dataclasses.replace(case, base=dataclasses.replace(case.base, model=model))
        m = assemble(mesh, c)
        out[model] = analyse_sweep(m, "primary_drive", "open", np.linspace(12.85e3, 13.1e3, 201),
                                   damping=StructuralDamping(quality_factor=2400.0), n_modes=20)
    a, b = out["superelement"], out["solid"]
    assert a["k_eff"]["k_eff"] == pytest.approx(b["k_eff"]["k_eff"], rel=1e-4)
    assert a["peak_radial_m_per_V"] == pytest.approx(b["peak_radial_m_per_V"], rel=2 * 2400.0 * 1e-6)
    ya, yb = np.asarray(a["admittance_S"]["abs"]), np.asarray(b["admittance_S"]["abs"])
    far = np.r_[0:20, len(ya) - 20:len(ya)]                        # the band ends, off the pair
    np.testing.assert_allclose(ya[far], yb[far], rtol=1e-5)


def test_cache_roundtrip_and_key(coarse, tmp_path, monkeypatch):
    from gyrofem.fem.assembly import superelement as S
    monkeypatch.setenv("GYROFEM_CACHE_DIR", str(tmp_path))
    c = coarse
    first = S.part_superelement(c["base"], c["mat"], c["iface"], c["clamp"], 1e5)
    assert first.meta["cache_hit"] is False and list(tmp_path.glob("superelement-*.npz"))
    again = S.part_superelement(c["base"], c["mat"], c["iface"], c["clamp"], 1e5)
    assert again.meta["cache_hit"] is True
    for a, b in ((first.K, again.K), (first.M, again.M), (first.G, again.G)):
        assert np.array_equal(a, b)
    x = np.random.default_rng(1).standard_normal((first.ndof, 2))       # field recovery, read lazily
    u1 = S.recover(first, c["base"].points, c["base"].elements, x)
    u2 = S.recover(again, c["base"].points, c["base"].elements, x)
    assert again.recovery is None and np.array_equal(u1, u2)
    k1 = S.cache_key(c["base"].points, c["base"].elements, c["mat"], c["iface"], c["clamp"], 1e5)
    assert k1 != S.cache_key(c["base"].points, c["base"].elements, c["mat"], c["iface"], c["clamp"], 2e5)
    moved = c["base"].points.copy(); moved[0, 2] += 1e-7
    assert k1 != S.cache_key(moved, c["base"].elements, c["mat"], c["iface"], c["clamp"], 1e5)
    # a truncated cache file is regenerated and overwritten, not an error
    (path,) = tmp_path.glob("superelement-*.npz")
    path.write_bytes(path.read_bytes()[:1000])
    redone = S.part_superelement(c["base"], c["mat"], c["iface"], c["clamp"], 1e5)
    assert redone.meta["cache_hit"] is False and np.array_equal(redone.K, first.K)
    assert S.part_superelement(c["base"], c["mat"], c["iface"], c["clamp"], 1e5).meta["cache_hit"] is True
    monkeypatch.setenv("GYROFEM_CACHE_DIR", "off")
    assert S.cache_dir() is None and S.load_cached(k1) is None


def test_cache_key_follows_the_code_not_its_docstrings_or_comments():
    """The code part of the key is the syntax tree without docstrings: a docstring, a comment or
    the layout edited keeps it (no generation pass for the user), a changed number or statement
    changes it."""
    from pathlib import Path

    from gyrofem.fem.assembly import superelement as S
    src = Path(S.__file__).read_text(encoding="utf-8")
    d = S.code_digest_of(src)
    assert src.startswith('"""') and "\ndef _cb_block(" in src and "> 1e-9" in src
    docs = '"""Edited. ' + src[3:]                                             # the module docstring
    docs = docs.replace('\n    """', '\n    """Edited. ', 1)                  # and a function's
    comment = src.replace("\ndef _cb_block(", "\n# a new comment\ndef _cb_block(", 1)
    layout = src.replace("\nimport numpy as np\n", "\n\nimport numpy as np  # arrays\n", 1)
    for edited in (docs, comment, layout):
        assert edited != src and S.code_digest_of(edited) == d
    code = src.replace("> 1e-9", "> 1e-8", 1)
    assert code != src and S.code_digest_of(code) != d
    # a function whose body was only its docstring stays valid code (and equal to one with pass)
    assert S.code_digest_of('def f():\n    """doc."""\n') == S.code_digest_of("def f():\n    pass\n")
    fem = Path(S.__file__).resolve().parent.parent
    assert all((fem / name).is_file() for name in S.CONTENT_MODULES)


def test_cache_key_covers_every_module_a_generation_pass_imports(tmp_path):
    """Run a (4-fold symmetric, axis nodes included) generation pass in a fresh interpreter; each
    package module it imports must be in the key's CONTENT_MODULES or declared content-neutral."""
    import subprocess
    import sys
    code = """
import json, sys
import numpy as np
from gyrofem.fem.assembly import superelement as S
from gyrofem.fem.elements.solid import box_hex27
from gyrofem.fem.materials import IsotropicMaterial
pts, els, faces = box_hex27((2.0, 2.0, 1.0), (2, 2, 1), origin=(-1.0, -1.0, 0.0))
mat = IsotropicMaterial(name="steel", youngs_modulus=2e11, poisson_ratio=0.3, density=7800.0)
top = np.unique(faces["z+"]); clamp = np.unique(faces["z-"])
se = S.generate(pts, els, mat, top, clamp, 1e4)
print(json.dumps([se.symmetry_order, {n: getattr(m, "__file__", None) for n, m in sys.modules.items()
                                       if n == "gyrofem" or n.startswith("gyrofem.")}]))
"""
    env = dict(os.environ, GYROFEM_CACHE_DIR=str(tmp_path))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, env=env,
                         timeout=300)
    assert out.returncode == 0, out.stderr
    import json
    from pathlib import Path

    from gyrofem.fem.assembly import superelement as S
    order, loaded = json.loads(out.stdout.splitlines()[-1])
    assert order == 4
    fem = Path(S.__file__).resolve().parent.parent
    content = {str(fem / n) for n in S.CONTENT_MODULES}
    missing = [n for n, f in loaded.items() if n not in S.CONTENT_NEUTRAL_MODULES
               and str(Path(f).resolve()) not in content]
    assert not missing, f"modules of the generation pass not in the cache key: {missing}"


def test_symmetry_detection_rejects_a_perturbed_mesh(coarse):
    from gyrofem.fem.assembly import superelement as S
    pts = coarse["base"].points.copy()
    pts[np.argmax(np.hypot(pts[:, 0], pts[:, 1])), 0] += 1e-6
    assert S.symmetry_order(pts, coarse["base"].elements)[0] < 8


def _without_stub(case):
    """The case with the shell's foot standing on the base (no solid wall stub): the same base design."""
    return dataclasses.replace(case, mesh=dataclasses.replace(case.mesh, foot_stub_layers=0, foot_stub_height=0.0))


def test_stub_tie_merges_coincident_nodes_and_moves_rigidly(coarse):
    """The wall's solid stub on the base (fem/assembly/foot_tie.py ``solid_map``): on the perfect
    device every stub bottom node coincides with a ring node and the map is that selection
    (one weight 1 per DOF, to 1e-12); on a wall with a 1 % thickness harmonic (stub points µm off
    the nominal ring) a rigid motion of the ring, t + w × x, moves every stub node by t + w × x
    at its own point (1e-12: quad9 interpolation is exact for affine fields, extrapolated too)."""
    import math

    from gyrofem import meshes
    from gyrofem.fem.assembly import foot_tie
    from gyrofem.fem.case import Imperfections, ThicknessHarmonic
    base = coarse["base"]
    ft = coarse["mesh"].foot_ties[0]
    stub = next(p for p in coarse["mesh"].solids if p.name == ft.dependent_part)
    F, info = foot_tie.solid_map(ft, base.points, stub.points[ft.dependent_nodes])
    assert info["coincident"] and F.shape == (3 * len(ft.dependent_nodes), 3 * ft.ring_nodes.size)
    Fd = F.toarray()
    assert np.allclose(np.sort(np.abs(Fd), axis=1)[:, -1], 1.0, rtol=0, atol=1e-12)
    assert np.abs(Fd).sum(axis=1).max() < 1 + 1e-11
    ring_pts = base.points[ft.ring_nodes]
    np.testing.assert_allclose((F @ ring_pts.reshape(-1)).reshape(-1, 3), stub.points[ft.dependent_nodes], atol=1e-15)
    case = dataclasses.replace(coarse["case"], imperfections=Imperfections(
        thickness_harmonics=(ThicknessHarmonic(4, 0.01, math.radians(10.0)),)))
    mesh = meshes.build(case)
    ft = mesh.foot_ties[0]
    stub = next(p for p in mesh.solids if p.name == ft.dependent_part)
    x = stub.points[ft.dependent_nodes]
    F, info = foot_tie.solid_map(ft, base.points, x)
    assert not info["coincident"] and 0 < info["radial_excess"] < 0.05
    rng = np.random.default_rng(5)
    for _ in range(3):
        t, w = rng.standard_normal(3) * 1e-6, rng.standard_normal(3) * 1e-4
        u = F @ (t + np.cross(w, ring_pts)).reshape(-1)
        np.testing.assert_allclose(u.reshape(-1, 3), t + np.cross(w, x), rtol=0, atol=1e-12 * np.abs(u).max())


def test_nonconforming_tie_reproduces_the_conforming_tie(coarse):
    """Perfect device: the wall's foot coincides with the base's own ring lines, so the
    non-conforming foot tie (fem/assembly/foot_tie.py) must give the same model as the rigid three-point
    conforming tie (the ring nodes following the foot nodes): pair, Bryan factor and admittance
    to 1e-9."""
    from gyrofem.fem.assembly.assemble import assemble
    from gyrofem.fem.solvers.harmonic import StructuralDamping, analyse_sweep
    from gyrofem.fem.solvers.modal import modal_analysis
    from gyrofem import meshes
    from gyrofem.meshes.base import conforming_tie
    case = _without_stub(coarse["case"])          # the shell's foot on the base (the same base design)
    mesh = meshes.build(case)
    ft = mesh.foot_ties[0]
    conf = dataclasses.replace(mesh, ties=mesh.ties + (conforming_tie(ft, mesh.shell, coarse["base"]),), foot_ties=())
    out = {}
    for name, m_ in (("foot", mesh), ("conforming", conf)):
        m = assemble(m_, case)
        pj = modal_analysis(case, m_, m, n_modes=16)[2]
        sw = analyse_sweep(m, "primary_drive", "open", np.linspace(12.85e3, 13.1e3, 101),
                           damping=StructuralDamping(quality_factor=2400.0), n_modes=20)
        out[name] = (m, pj, sw)
    (a, pa, sa), (b, pb, sb) = out["foot"], out["conforming"]
    assert a.info.foot_ties["tie_base"]["coincident"] and not b.info.foot_ties
    assert a.ndof == b.ndof
    np.testing.assert_allclose(pa["frequencies_hz"], pb["frequencies_hz"], rtol=1e-9)
    assert pa["bryan_factor"] == pytest.approx(pb["bryan_factor"], rel=1e-9)
    assert sa["k_eff"]["k_eff"] == pytest.approx(sb["k_eff"]["k_eff"], rel=1e-9)
    np.testing.assert_allclose(sa["admittance_S"]["abs"], sb["admittance_S"]["abs"], rtol=1e-9)


def test_foot_tie_supports_every_foot_point_on_a_shifted_lattice(coarse):
    """The wall turned by 1.9° against the base (no foot node on a ring line): every foot point
    lies on a wall-ring face, and a rigid motion of the base (translation + rotation, evaluated
    on the ring lines) moves every foot node rigidly with it (its three points ζ = -1, 0, +1 to
    1e-12) — the interpolation is exact for the fields the quadratic faces represent."""
    import math

    from gyrofem import meshes
    from gyrofem.fem.assembly import foot_tie
    from gyrofem.fem.elements.shell import DOFS_PER_NODE, surface_point_map
    mesh, base = meshes.build(_without_stub(coarse["case"])), coarse["base"]
    a = math.radians(1.9)
    R = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1.0]])
    shell = dataclasses.replace(mesh.shell, top=mesh.shell.top @ R.T, bottom=mesh.shell.bottom @ R.T)
    ft = mesh.foot_ties[0]
    F, info = foot_tie.foot_map(shell, ft, base.points)
    assert not info["coincident"] and info["angular_excess"] == 0.0 and info["stretch_misfit"] < 1e-4
    rng = np.random.default_rng(3)
    for _ in range(3):
        t, w = rng.standard_normal(3) * 1e-6, rng.standard_normal(3) * 1e-4
        ring_pts = base.points[ft.ring_nodes]                                     # (L, m, 3)
        u_ring = t + np.cross(w, ring_pts)
        Av = foot_tie.line_maps(ft)                                               # (L, m, 3, 5)
        # line coordinates of the rigid motion: U = u(mid), tip = u(outer) − u(mid) along e_θ, e_z
        th = ft.line_theta
        e_t = np.stack([-np.sin(th), np.cos(th), np.zeros_like(th)], 1)
        mid = ft.ring_nodes.shape[1] // 2
        tip = (u_ring[:, -1] - u_ring[:, mid]) / (0.5 * ft.line_thickness[:, None])
        q = np.column_stack([u_ring[:, mid], np.einsum("lc,lc->l", tip, e_t), tip[:, 2]])
        np.testing.assert_allclose(np.einsum("ljcd,ld->ljc", Av, q), u_ring, rtol=0, atol=1e-14)
        # the distributing variant (ring not rigidified: its nodes' displacements are the coordinates)
        Fd, _ = foot_tie.foot_map(shell, ft, base.points, rigid_ring=False)
        for qf in (F @ q.ravel(), Fd @ u_ring.ravel()):
            foot = ft.shell_nodes
            full = np.zeros(DOFS_PER_NODE * len(shell.top))
            full[(DOFS_PER_NODE * foot[:, None] + np.arange(DOFS_PER_NODE)).ravel()] = qf
            for z in (-1.0, 0.0, 1.0):
                u = (surface_point_map(shell, foot, z) @ full).reshape(-1, 3)
                x = shell.mid[foot] + z * 0.5 * (shell.top - shell.bottom)[foot]
                np.testing.assert_allclose(u, t + np.cross(w, x), rtol=0, atol=1e-12 * np.abs(u).max())


@pytest.mark.parametrize("imperfection", ["point_mass", "misplaced_plate"])
def test_imperfect_device_keeps_the_superelement(coarse, imperfection):
    """Against the full solid base meshed on the wall's own foot (``model = "solid"``: the
    conforming base and rigid three-point tie): a 1 mg lip mass at 10° (our wall lattice is split
    only in the element holding it, the base keeps its own mesh and superelement, tied
    non-conformingly; the solid reference's wall has a lattice of its own, meshes.resonator) and a
    misplaced flat-bonded plate (dθ 1°, dz 0.1 mm; the same wall in both): pair within 1e-4, split
    within 1 %, mode angle within 0.1°, Bryan factor within 1e-4."""
    import math

    from gyrofem import meshes
    from gyrofem.fem.assembly import superelement as S
    from gyrofem.fem.assembly.assemble import assemble
    from gyrofem.fem.case import Imperfections, PointMassSpec
    from gyrofem.fem.solvers.modal import modal_analysis
    if imperfection == "point_mass":
        case = dataclasses.replace(coarse["case"], imperfections=Imperfections(point_masses=(
            PointMassSpec(1e-6, math.radians(10.0), coarse["case"].cylinder.length, "lip", "mid"),)))
    else:
        cer = list(coarse["case"].ceramics)
        cer[1] = dataclasses.replace(cer[1], dtheta=math.radians(1.0), dz=1e-4)
        case = dataclasses.replace(coarse["case"], ceramics=tuple(cer))
    res, walls = {}, {}
    for model in ("solid", "superelement"):
        c = dataclasses.replace(case, base=dataclasses.replace(case.base, model=model))
        mesh = meshes.build(c)
        walls[model] = mesh.shell.mid
        base = next(p for p in mesh.solids if p.name == "base")
        if model == "superelement":
            assert S.symmetry_order(base.points, base.elements)[0] == 8
            assert np.array_equal(base.points, coarse["base"].points)          # one base design
        m = assemble(mesh, c)
        assert m.info.base_model.startswith(model)
        res[model] = modal_analysis(c, mesh, m, n_modes=16)[2]
    if imperfection == "misplaced_plate":
        assert np.array_equal(walls["solid"], walls["superelement"])
    a, b = res["superelement"], res["solid"]
    assert b["frequency_split_hz"] > 1.0                          # 1 mg splits the pair by several Hz
    np.testing.assert_allclose(a["frequencies_hz"], b["frequencies_hz"], rtol=1e-4)
    assert a["frequency_split_hz"] == pytest.approx(b["frequency_split_hz"], rel=1e-2)
    assert a["mode_angle_deg"] == pytest.approx(b["mode_angle_deg"], abs=0.1)
    assert a["bryan_factor"] == pytest.approx(b["bryan_factor"], rel=1e-4)


def _solid_vs_superelement(case):
    from gyrofem import meshes
    from gyrofem.fem.assembly.assemble import assemble
    from gyrofem.fem.solvers.modal import modal_analysis as compute
    res = {}
    for model in ("solid", "superelement"):
        c = dataclasses.replace(case, base=dataclasses.replace(case.base, model=model))
        mesh = meshes.build(c)
        m = assemble(mesh, c)
        res[model] = compute(c, mesh, m, n_modes=16)[2]
    return res["superelement"], res["solid"]


def test_ovality_on_one_base_design(coarse):
    """5 µm ovality (mesh: the foot stays on the base's lines): pair within 1e-4 and Bryan factor
    within 1e-4 of the conforming solid base (measured 2e-6, 1e-6). Its split is 2e-6 of the
    frequency in both models (0.023 vs 0.043 Hz here), below what either discretisation resolves,
    so the pair's order and angle are not compared and the split only in absolute terms (1e-5 f)."""
    from gyrofem.fem.case import Imperfections, Ovality
    a, b = _solid_vs_superelement(dataclasses.replace(coarse["case"], imperfections=Imperfections(
        ovality=Ovality(5e-6, 0.0))))
    np.testing.assert_allclose(a["frequencies_hz"], b["frequencies_hz"], rtol=1e-4)
    assert a["bryan_factor"] == pytest.approx(b["bryan_factor"], rel=1e-4)
    assert abs(a["frequency_split_hz"] - b["frequency_split_hz"]) < 1e-5 * b["frequencies_hz"][0]


@pytest.mark.xfail(strict=True, reason="the conforming solid reference is another device: its base's rim and wall "
                   "ring follow h(θ) (µm) and split the pair by themselves (test_thickness_harmonic_gap_is_the_"
                   "reference_bases_own_harmonic); the base design is nominal: +11 % split with the wall's stub "
                   "(coarse; +13 % with the shell's foot on the disk)")
def test_thickness_harmonic_on_one_base_design(coarse):
    """1 % order-4 thickness harmonic at 10°: split within 1 % and mode angle within 0.1° of the
    conforming solid base (the must-show; not met: measured 26.45 vs 23.41 Hz, 0.15°)."""
    import math

    from gyrofem.fem.case import Imperfections, ThicknessHarmonic
    a, b = _solid_vs_superelement(dataclasses.replace(coarse["case"], imperfections=Imperfections(
        thickness_harmonics=(ThicknessHarmonic(4, 0.01, math.radians(10.0)),))))
    np.testing.assert_allclose(a["frequencies_hz"], b["frequencies_hz"], rtol=1e-4)
    assert a["frequency_split_hz"] == pytest.approx(b["frequency_split_hz"], rel=1e-2)
    assert a["mode_angle_deg"] == pytest.approx(b["mode_angle_deg"], abs=0.1)


def _on_base_of(nom, mesh, src):
    """mesh's wall and stub on a base of the nominal case ``nom`` meshed on src's stub bottom
    (an imperfect foot), tied as the conforming reference ties it."""
    from gyrofem.meshes import base as bm
    stub = next(p for p in src.solids if p.name == "foot_stub")
    m = np.shape(src.foot_ties[0].ring_nodes)[1]                    # nodes per line, inner … outer
    bot = stub.points[np.asarray(src.foot_ties[0].dependent_nodes).reshape(-1, m)]
    part, ring, faces, _ = bm._base_part(nom, bot[:, 0, :2], bot[:, m // 2, :2], bot[:, -1, :2])
    tie = dataclasses.replace(mesh.foot_ties[0], ring_nodes=ring, faces=faces,
                              line_theta=np.arctan2(bot[:, m // 2, 1], bot[:, m // 2, 0]),
                              line_thickness=np.linalg.norm(bot[:, -1] - bot[:, 0], axis=1))
    return dataclasses.replace(mesh, solids=tuple(p for p in mesh.solids if p.name != "base") + (part,),
                               foot_ties=(tie,))


def test_thickness_harmonic_gap_is_the_reference_bases_own_harmonic(coarse):
    """Why the 1 % order-4 thickness harmonic's split differs from the conforming solid base
    (the xfail above): that reference's base is meshed on the harmonic wall's foot, so its rim and
    wall ring carry the harmonic too (±2.5 µm). By first-order perturbation theory the splits of
    two small perturbations of a degenerate pair add as vectors s·e^{i 2n θ} (θ the lower mode's
    antinode). Measured on one solid-base model each: X = harmonic wall on the harmonic base
    (the reference), Y = harmonic wall on the nominal base (the one-base-design model, here
    with the base solid, not condensed), Z = nominal wall on the harmonic base. X = Y + Z to 1 %
    of |X|: the whole gap is the reference base's own harmonic (|Z| ≈ 11 % of |X|), not the tie."""
    import math

    from gyrofem import meshes
    from gyrofem.fem.assembly.assemble import assemble
    from gyrofem.fem.case import Imperfections, ThicknessHarmonic
    from gyrofem.fem.solvers.modal import modal_analysis
    nom = coarse["case"]
    harm = dataclasses.replace(nom, imperfections=Imperfections(
        thickness_harmonics=(ThicknessHarmonic(4, 0.01, math.radians(10.0)),)))
    solid = lambda c: dataclasses.replace(c, base=dataclasses.replace(c.base, model="solid"))   # noqa: E731
    m_h, m_n = meshes.build(harm), meshes.build(nom)            # superelement meshes: the wall's own stub

    on_base_of = functools.partial(_on_base_of, nom)
    split = {}
    for name, mesh, case in (("X", on_base_of(m_h, m_h), harm), ("Y", m_h, harm), ("Z", on_base_of(m_n, m_h), nom)):
        c = solid(case)
        r = modal_analysis(c, mesh, assemble(mesh, c), n_modes=16)[2]
        split[name] = r["frequency_split_hz"] * np.exp(4j * math.radians(r["mode_angle_deg"]))
    X, Y, Z = split["X"], split["Y"], split["Z"]
    assert abs(Z) > 0.05 * abs(X)                               # the reference base's own share is not small
    assert abs(X - (Y + Z)) < 0.01 * abs(X)


def test_ovality_split_is_the_reference_bases_own_as_much_as_the_walls(coarse):
    """Why the 5 µm ovality's split is not compared within 1 % (must-show (c); at the default
    mesh our model splits by 0.0805 Hz, the conforming solid base by 0.0240 Hz: 6e-6 and 2e-6 of
    f, bench/coupled.py --solid-comparison c_ovality_5um): a cos 2θ
    ovality splits the n = 2 pair only at second order (every first-order term ∫ cos 2θ φ_i φ_j dθ,
    φ = cos 2θ, sin 2θ, vanishes), so the splits of two such perturbations do not add,
    and the conforming reference's base, meshed on the oval foot, is oval too. On solid bases:
    X = oval wall on the oval base (the reference), Y = oval wall on the nominal base (our model,
    uncondensed), Z = nominal wall on the oval base. Measured here (coarse) 0.023 / 0.059 / 0.038 Hz: the
    reference base's own ovality (Z) splits the pair more than the whole reference (X), so the
    two models are different devices at this level, and the nominal device is degenerate."""
    from gyrofem import meshes
    from gyrofem.fem.assembly.assemble import assemble
    from gyrofem.fem.case import Imperfections, Ovality
    from gyrofem.fem.solvers.modal import modal_analysis
    nom = coarse["case"]
    ov = dataclasses.replace(nom, imperfections=Imperfections(ovality=Ovality(5e-6, 0.0)))
    solid = lambda c: dataclasses.replace(c, base=dataclasses.replace(c.base, model="solid"))   # noqa: E731
    m_o, m_n = meshes.build(ov), meshes.build(nom)
    split = {}
    for name, mesh, case in (("X", _on_base_of(nom, m_o, m_o), ov), ("Y", m_o, ov), ("Z", _on_base_of(nom, m_n, m_o), nom),
                             ("N", m_n, nom)):
        c = solid(case)
        r = modal_analysis(c, mesh, assemble(mesh, c), n_modes=16)[2]
        split[name] = r["frequency_split_hz"]
        f = r["frequencies_hz"][0]
    assert split["N"] < 1e-9 * f                                 # the nominal device: degenerate
    assert max(split.values()) < 1e-5 * f                        # all at the discretisation's level
    assert split["Z"] > split["X"] and split["Y"] > split["X"]   # neither part alone is the reference
    assert abs(split["X"] - (split["Y"] + split["Z"])) > 0.5 * split["X"]   # second order: no superposition


def test_one_element_across_with_the_rigid_fibre_superelement_equals_the_solid_base(coarse):
    """The previous default junction (``wall_ring_elements = 1``, ``stub_tie = "rigid"``: three
    nodes per ring line, the shell's rigid fibre on the stub's top): the superelement device
    still equals the full hexahedral base — the pair and its Bryan factor within 1e-5."""
    from gyrofem import meshes
    from gyrofem.fem.assembly.assemble import assemble
    from gyrofem.fem.solvers.modal import modal_analysis
    case = dataclasses.replace(coarse["case"], mesh=dataclasses.replace(coarse["case"].mesh, wall_ring_elements=1,
                                                                          stub_tie="rigid"))
    out = {}
    for model in ("solid", "superelement"):
        c = dataclasses.replace(case, base=dataclasses.replace(case.base, model=model))
        mesh = meshes.build(c)
        assert all(t.coupling == "rigid" for t in mesh.ties if t.name in ("tie_base", "tie_stub"))
        m = assemble(mesh, c)
        out[model] = modal_analysis(c, mesh, m, n_modes=16)[2]
    a, b = out["superelement"], out["solid"]
    np.testing.assert_allclose(a["frequencies_hz"], b["frequencies_hz"], rtol=1e-5)
    assert a["bryan_factor"] == pytest.approx(b["bryan_factor"], rel=1e-5)


@pytest.mark.parametrize("m", [3, 5, 7])
def test_distributing_coupling_fits_rigid_fibres_and_loads_by_thickness_shares(coarse, m):
    """The shell on the stub (fem/assembly/foot_tie.py ``distributing_map``), m = 2n + 1 nodes
    per fibre: (1) the thickness weights integrate the quadratic shape functions exactly (Σ w = 1,
    Σ w ζ = 0, Σ w ζ² = 1/3 = ½ ∫ ζ² dζ: Simpson's rule per element); (2) a face that moves as a
    rigid fibre, u_l = A_l q, gives back q (1e-12); (3) virtual work: a force F on the shell node
    loads the face nodes with w_l F (the consistent loads of a uniform traction), a moment with
    loads ∝ w_l ζ_l (a linear traction) — Dᵀ of the map."""
    from gyrofem.fem.assembly import foot_tie
    from gyrofem.fem.elements.shell import surface_point_map
    w = foot_tie.fibre_weights(m)
    z = np.linspace(-1.0, 1.0, m)
    assert w.sum() == pytest.approx(1.0, abs=1e-15) and abs(w @ z) < 1e-15
    assert w @ z ** 2 == pytest.approx(1.0 / 3.0, rel=1e-14)
    shell = coarse["mesh"].shell
    foot = np.asarray(shell.node_sets["base_edge"])[:7]
    Z = np.tile(z, (foot.size, 1))
    D = foot_tie.distributing_map(shell, foot, Z)                               # (K, 5, 3m)
    q = np.random.default_rng(3).standard_normal(5 * len(shell.top))
    u = (surface_point_map(shell, np.repeat(foot, m), Z.ravel()) @ q).reshape(foot.size, 3 * m)
    np.testing.assert_allclose(np.einsum("kij,kj->ki", D, u), q.reshape(-1, 5)[foot], rtol=0, atol=1e-12 * np.abs(q).max())
    for k in range(foot.size):
        for c in range(3):                  # a unit force along c on the shell node
            f = np.zeros(5)
            f[c] = 1.0
            loads = (D[k].T @ f).reshape(m, 3)
            np.testing.assert_allclose(loads[:, c], w, rtol=0, atol=1e-13)
            assert np.abs(np.delete(loads, c, axis=1)).max() < 1e-13
        for r in (3, 4):                    # a moment: loads ∝ w ζ, no resultant force
            f = np.zeros(5)
            f[r] = 1.0
            loads = (D[k].T @ f).reshape(m, 3)
            assert np.abs(loads.sum(axis=0)).max() < 1e-10 * np.abs(loads).max()
            ratio = loads[z != 0] / (w * z)[z != 0][:, None]
            np.testing.assert_allclose(ratio, np.broadcast_to(ratio[-1], ratio.shape), rtol=1e-10, atol=1e-10 * np.abs(ratio).max())
            assert np.abs(loads[z == 0]).max() < 1e-10 * np.abs(loads).max()
