"""Material removal from the shell elements at a site (fem.assembly.removal) and balancing by removal.

References: (i) the definiteness bound derived in fem.assembly.removal (the pencil (M − αM_F, M)
has its eigenvalues in [1 − α, 1]) against the negative point mass of the same size, which
makes M indefinite (1/λ_max(B M⁻¹ Bᵀ) ≈ 0.1 mg); (ii) the mass of a rigid translation (the removed
mass is exactly r); (iii) full FE solves (finite differences of the split vector against the
first-order sensitivity of the footprint's mass change); (iv) the fresh solve of the written
trimmed case. Clamped reference device on the coarse mesh of tests/test_balance.py.
"""
from __future__ import annotations

import os

import numpy as np
import pytest

os.environ.setdefault("GYROFEM_QUIET", "1")

from test_balance import HARM4, MASS_15, PLATE, _balanced, coarse  # noqa: E402  (tests/ is on the path)


def _site_model():
    from gyrofem.studies.balance import case_with_trim, lip_sites
    from gyrofem.studies.pair2 import solve_case
    case = coarse(extra=MASS_15)
    sites = lip_sites(case, 16)
    _, trial = case_with_trim(case, sites, np.zeros(16), removal="elements")
    mesh, model, _, _, state = solve_case(trial)
    return case, sites, trial, mesh, model, state


@pytest.fixture(scope="module")
def site_model():
    return _site_model()


def test_removal_keeps_the_mass_matrix_definite(site_model):
    """0.9 of the footprint's mass removed: the smallest eigenvalue of (M(r), M) is ≥ 1 − α > 0;
    a negative point mass of the same r at the same node: λ_min < 0 (indefinite)."""
    import scipy.sparse.linalg as sla
    from gyrofem.fem.assembly.removal import footprint, removal_matrices
    from gyrofem.fem.elements.shell import ShellMaterial
    from gyrofem.studies.balance import _site_node
    from gyrofem.studies.pair2 import node_point_map
    case, sites, trial, mesh, model, _ = site_model
    steel = trial.material(trial.cylinder.material)
    mat = ShellMaterial(steel.youngs_modulus, steel.poisson_ratio, steel.density)
    node = _site_node(mesh, trial, sites[1])
    fp = footprint(mesh.shell, mat, node)
    r = 0.9 * fp.mass
    dM, _, _ = removal_matrices(mesh.shell, mat, [(0, r, node)])
    Ts = model.T[:int(model.info.n_shell_dofs)].tocsr()
    # the removed mass is exactly r: kinetic energy of a unit rigid translation (shell DOF 0 = u_x)
    ex = np.zeros(dM.shape[0])
    ex[0::5] = 1.0
    assert -(ex @ (dM @ ex)) == pytest.approx(r, rel=1e-12)
    M = model.M.tocsc()
    # largest eigenvalue of (−ΔM, M) in the solver DOFs = α λ_max(M_F, M) ≤ α
    D = (Ts.T @ (-dM) @ Ts).tocsc()
    lam = sla.eigsh(D, k=1, M=M, which="LA", return_eigenvectors=False, tol=1e-10)[0]
    assert 0.0 < lam <= 0.9 + 1e-9               # λ_min(M(r), M) = 1 − lam ≥ 0.1
    # the negative point mass of the same r: r λ_max(B M⁻¹ Bᵀ) > 1, i.e. M − r BᵀB indefinite
    B = node_point_map(mesh, model, node, 0.0)
    X = sla.splu(M).solve(np.asarray(B.T.todense()))
    assert r * float(np.linalg.eigvalsh(np.asarray(B @ X)).max()) > 10.0


def test_removal_first_order_sensitivity_equals_full_solves(site_model):
    """0.1 mg removed at a site above a plate (0°) and one between plates (67.5°): the FE split
    vector moves by m·dP/dm (footprint M_F/m_F) within 1 %."""
    from gyrofem.studies.balance import MG, case_with_trim, site_gradients
    from gyrofem.studies.pair2 import solve_case
    case, sites, trial, mesh, model, st0 = site_model
    G = site_gradients(mesh, model, st0, trial, sites, "elements")
    for j in (0, 3):
        m = np.zeros(16)
        m[j] = -0.1 * MG
        _, tr = case_with_trim(case, sites, m, removal="elements")
        fd = solve_case(tr)[-1].split_vector_hz - st0.split_vector_hz
        assert np.linalg.norm(fd - G[:, j] * m[j]) < 0.01 * np.linalg.norm(fd)


def test_removal_beyond_the_footprint_is_refused(tmp_path, capsys):
    """More than the footprint's material at one site: one-line error naming the file, exit 2."""
    from gyrofem.cli.main import main
    text = coarse().text + ("\n[[imperfections.point_masses]]\nmass = -3.0e-5\ntheta_deg = 0.0\n"
                            "removal = \"elements\"\n")
    path = tmp_path / "too_much.toml"
    path.write_text(text, encoding="utf-8")
    assert main(["modes", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(path) in err[0] and "imperfections.point_masses[0]" in err[0]
    assert "no material" in err[0]


@pytest.mark.parametrize("label,extra", [("a: 1 mg at 15°", MASS_15), ("b: plate 3 by 1° and 0.1 mm", PLATE),
                                         ("c: 1 % h4 at 10°", HARM4), ("d: all three", MASS_15 + PLATE + HARM4)],
                         ids=["a", "b", "c", "d"])
def test_removal_balance_nulls_the_split_within_three_resolves(label, extra):
    """Material removed at 16 lip sites (continuous): fresh solve of the written case < 1 mHz
    after ≤ 3 re-solves, every site within half its footprint's mass."""
    res = _balanced(coarse(extra=extra), removal="elements")
    mf = np.array(res.settings["footprint_mass_per_site_kg"])
    assert np.all(-res.masses_kg <= 0.5 * mf + 1e-15)
    assert 'removal = "elements"' in res.trimmed_text


def test_balance_cli_removal_writes_and_verifies(tmp_path):
    """`gyrofem balance --removal`: material from the elements, written on every site, verified."""
    import json

    from gyrofem.cli.main import main
    case = tmp_path / "a.toml"
    case.write_text(coarse(extra=MASS_15).text, encoding="utf-8")
    out = tmp_path / "out"
    assert main(["balance", str(case), "-o", str(out), "--resolution-mg", "0", "--removal", "--json"]) == 0
    doc = json.loads((out / "balance.json").read_text())
    assert doc["verification"]["split_hz"] < 1e-3 and doc["fe_resolves"] <= 3
    assert doc["settings"]["removal"] == "elements" and "definite" in doc["removal_model"]
    assert all(m <= 0 for m in doc["masses_mg"])
    assert (out / "trimmed.toml").read_text().count('removal = "elements"') == 16
