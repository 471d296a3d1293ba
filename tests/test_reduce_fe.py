"""Acceptance checks on the coupled FE resonator (fem.assembly.assemble): the two-mode reduction against
the full model.

Model: the clamped-wall reference device (cases/reference_vcg_clamped.toml) on a coarse mesh
(16 × 4 wall elements, ~6300 DOFs) so that the full harmonic solves stay cheap; a 1 mg point mass
on the lip at 15°, Q = 2400. Reduced and full models share the mesh, so the comparison measures
the reduction alone. The reference device with its base: tests/test_reduce_base.py (coarse
mesh) and bench/reduce.py (default mesh, prints its figures).

"Full" responses: fem.reduction.two_mode.reference_response (GMRES to a relative residual 1e-10 on the full
coupled system with structural damping K(1 + i/Q), as fem.solvers.harmonic), checked against a dense
direct solve in tests/test_reduce.py. Full eigen-solutions: fem.solvers.modes (shift-invert, wave-number
classification, rotating QEP) on the full matrices.
"""
from __future__ import annotations

import dataclasses
import math
import os

import numpy as np
import pytest

from gyrofem.validation import references as ref

pytestmark = pytest.mark.slow
TOL = ref.REDUCE_TOLERANCES
Q_FACTOR = 2400.0


def _case(mass_deg: float | None):
    from gyrofem.fem.case import Imperfections, PointMassSpec, load_case
    root = os.path.join(os.path.dirname(__file__), "..", "cases", "reference_vcg_clamped.toml")
    case = load_case(root)
    masses = () if mass_deg is None else (
        PointMassSpec(1e-6, math.radians(mass_deg), case.cylinder.length, "lip", "mid"),)
    return dataclasses.replace(case, mesh=dataclasses.replace(case.mesh, n_circumferential=16, n_axial=4),
                               imperfections=Imperfections(point_masses=masses))


def _model(mass_deg):
    from gyrofem import meshes
    from gyrofem.fem.assembly.assemble import assemble
    case = _case(mass_deg)
    return assemble(meshes.build(case), case)


@pytest.fixture(scope="module")
def device():
    from gyrofem.fem.reduction.two_mode import two_mode
    model = _model(15.0)
    red = two_mode(model, damping={"quality_factor": Q_FACTOR})
    return model, red


def test_responses_match_full_model_around_both_resonances(device):
    """±5 half-power bandwidths around each resonance: 1 % in magnitude, 1° in phase."""
    from gyrofem.fem.reduction.two_mode import reference_response
    model, red = device
    f1, f2 = red.meta["pair_frequencies_hz"]
    offsets = np.array([-5.0, -2.0, -1.0, 0.0, 1.0, 2.0, 5.0])
    freqs = np.concatenate([f1 * (1 + offsets / Q_FACTOR), f2 * (1 + offsets / Q_FACTOR)])
    H = reference_response(model, red.meta["conditions"], freqs, quality_factor=Q_FACTOR)
    Hr = red.frequency_response(freqs)                       # correction "auto" (= residual modes)
    assert np.abs(Hr / H - 1).max() < TOL["magnitude_rel"]
    assert np.degrees(np.abs(np.angle(Hr / H))).max() < TOL["phase_deg"]


def test_static_correction_at_half_the_resonance(device):
    """Residual flexibility (+ residual mass) at f/2: improves on the bare pair by an order of
    magnitude; the 2 % target is met only when the strongly coupled n = 4 and aliased n = 6 modes
    are far (see the test below)."""
    from gyrofem.fem.reduction.two_mode import reference_response
    model, red = device
    fh = [0.5 * red.meta["pair_frequencies_hz"][0]]
    H = reference_response(model, red.meta["conditions"], fh, quality_factor=Q_FACTOR)
    err = {c: float(np.abs(red.frequency_response(fh, correction=c) / H - 1).max())
           for c in ("none", "static", "static2")}
    assert err["static2"] < err["static"] < err["none"]
    assert err["static2"] < 0.2 * err["none"]


def test_static_correction_within_two_percent_at_half_resonance(device):
    """The requirement "with the static correction, within 2 % at half the resonance": the static
    correction with residual modes (correction "auto" = "modes": the strongly coupled truncated
    modes n = 4, n = 6 as second-order terms plus the Krylov residual vectors carrying the exact
    static flexibility and residual mass of the rest). A constant correction cannot meet it on
    this device: n = 4 (+9 %, ~5x the n = 2 electrode coupling per unit amplitude) and the
    aliased n = 6 change the truncated modes' contribution by tens of % between DC and f/2
    (16x4 mesh: 45 % static only, 11 % with the residual mass; asserted above as ordering)."""
    from gyrofem.fem.reduction.two_mode import reference_response
    model, red = device
    assert red.n_residual > 0
    assert any("n=4" in lab for lab in red.residual_labels)
    fh = [0.5 * red.meta["pair_frequencies_hz"][0]]
    H = reference_response(model, red.meta["conditions"], fh, quality_factor=Q_FACTOR)
    assert np.abs(red.frequency_response(fh) / H - 1).max() < TOL["static_half_freq_rel"]
    assert np.abs(red.frequency_response(fh, correction="static") / H - 1).max() > TOL["static_half_freq_rel"]


def test_split_angle_bryan_against_full_eigen_solutions(device):
    """Reduced split / mode angle / Bryan factor vs fem.solvers.modes on the full matrices (charge
    amplifiers: K_e = K): 1e-3 Hz, 0.1°, 0.5 %."""
    from gyrofem.fem.solvers.modes import ModeGeometry, analyse_pair, classify_modes, solve_modes
    from gyrofem.fem.reduction.two_mode import two_mode
    model, _ = device
    conds = {n: ("driven" if r.endswith("drive") else "charge") for n, r in model.net_roles.items()}
    red = two_mode(model, conds)
    p = red.generic_gyro_parameters()
    modes = solve_modes(model.M, model.K, 8, target_hz=0.98 * p["frequency_hz"])
    geo = ModeGeometry(points=model.info.shell_points, translation=model.info.shell_translation)
    modes.classes = classify_modes(modes.shapes, geo)
    pair = analyse_pair(model.M, model.K, model.G, modes, geo, n=2)
    assert p["split_hz"] == pytest.approx(pair.frequency_split_hz, abs=TOL["split_hz"])
    assert p["frequency_hz"] == pytest.approx(pair.frequencies_hz[0], abs=TOL["split_hz"])
    d_angle = (p["mode_angle_deg"] - pair.mode_angle_deg + 45.0) % 90.0 - 45.0
    assert abs(d_angle) < TOL["mode_angle_deg"]
    # rotating pair: full QEP frequencies vs the reduced 2-DOF model at the same rate
    rate = pair.rotation_rate
    A, *_ = red.state_space_matrices(rotation_rate=rate)
    w = np.sort(np.abs(np.linalg.eigvals(A).imag))[::2]
    assert w[0] / (2 * np.pi) == pytest.approx(pair.omega_minus / (2 * np.pi), abs=TOL["split_hz"])
    assert w[1] / (2 * np.pi) == pytest.approx(pair.omega_plus / (2 * np.pi), abs=TOL["split_hz"])
    # Bryan factor of the ideal device (degenerate pair): reduced projection vs full QEP
    ideal = _model(None)
    red0 = two_mode(ideal, conds)
    modes0 = solve_modes(ideal.M, ideal.K, 8, target_hz=0.98 * red0.generic_gyro_parameters()["frequency_hz"])
    geo0 = ModeGeometry(points=ideal.info.shell_points, translation=ideal.info.shell_translation)
    modes0.classes = classify_modes(modes0.shapes, geo0)
    pair0 = analyse_pair(ideal.M, ideal.K, ideal.G, modes0, geo0, n=2)
    assert red0.generic_gyro_parameters()["bryan_factor"] == pytest.approx(pair0.bryan_factor, rel=TOL["bryan_rel"])


@pytest.mark.parametrize("mass_deg, expected", [(0.0, 0.0), (22.5, 22.5)])
def test_mode_angle_follows_point_mass_on_the_device(mass_deg, expected):
    """θ_ω = 0° for a mass at a primary electrode, 22.5° midway to a secondary one (n = 2):
    the mirror lines of the 8-ceramic device, where symmetry fixes the axes exactly."""
    from gyrofem.fem.reduction.two_mode import two_mode
    p = two_mode(_model(mass_deg)).generic_gyro_parameters()
    assert p["mode_angle_deg"] == pytest.approx(expected, abs=TOL["mode_angle_deg"])
    assert p["split_hz"] > 1.0                       # a 1 mg mass splits the pair by several Hz


def test_python_control_equals_reduced_on_the_device(device):
    pytest.importorskip("control")
    _, red = device
    f1, f2 = red.meta["pair_frequencies_hz"]
    freqs = np.linspace(f1 - 20.0, f2 + 20.0, 41)
    for corr in ("resonant", "auto"):                  # 4 states; 4 + 2r states (residual modes)
        resp = red.to_state_space(correction=corr).frequency_response(2 * np.pi * freqs)
        data = resp.frdata if hasattr(resp, "frdata") else resp.fresp
        H_ss = np.moveaxis(np.asarray(data), -1, 0)
        H = red.frequency_response(freqs, correction=corr)
        assert np.allclose(H_ss, H, rtol=1e-9, atol=1e-12 * np.abs(H).max())


def test_export_round_trip_of_the_device_model(device, tmp_path):
    from gyrofem.fem.reduction.export import read, write_all
    _, red = device
    for path in write_all(red, tmp_path / "device.json"):
        back = read(path)
        assert np.allclose(back.frequency_response([red.meta["pair_frequencies_hz"][0]]),
                           red.frequency_response([red.meta["pair_frequencies_hz"][0]]), rtol=1e-15, atol=0)


def test_reduction_reuses_the_modal_factorization(device, monkeypatch):
    """``two_mode(modes=...)`` on the modal solve's LDLᵀ of K (σ = 0: the clamped device's K is
    positive definite) orders and factors nothing of its own — one full factorization for the
    modal solve and the reduction together (counted), the Sturm counts and the resonant shift as
    numerical refactorizations on its symbolic analysis — and gives the reduced model of the
    reduction that factors its own K: the 2×2 matrices, gains and corrections to 1e-9 relative,
    and the full model's responses at both resonances as the test above (1 %, 1°)."""
    from gyrofem.fem.errors import GyrofemInputError
    from gyrofem.fem.reduction.two_mode import reference_response, two_mode
    from gyrofem.fem.solvers import factor as factor_module
    from gyrofem.fem.solvers.harmonic import stiffness_with_conditions
    from gyrofem.fem.solvers.modes import solve_modes
    model, red = device
    counts = {"factorizations": 0, "siblings": 0}
    init, sibling = factor_module.LDLFactor.__init__, factor_module.LDLFactor.sibling

    def counted_init(self, A):
        counts["factorizations"] += 1
        init(self, A)

    def counted_sibling(self, B):
        counts["siblings"] += 1
        return sibling(self, B)
    monkeypatch.setattr(factor_module.LDLFactor, "__init__", counted_init)
    monkeypatch.setattr(factor_module.LDLFactor, "sibling", counted_sibling)
    modes = solve_modes(model.M, model.K, 20)
    assert modes.sigma == 0.0 and modes.factor.positive_definite
    reused = two_mode(model, damping={"quality_factor": Q_FACTOR}, modes=modes)
    assert counts["factorizations"] == 1
    assert counts["siblings"] == 3              # upper Sturm edge of the modes and of the reduction; f_res
    assert reused.meta["reused_modal_factor"] and not red.meta["reused_modal_factor"]
    for name in ("stiffness", "damping", "gyroscopic", "input_matrix", "output_matrix", "static_correction",
                 "resonant_correction", "static_correction_slope", "resonant_correction_slope",
                 "residual_frequencies_hz"):
        a, b = getattr(red, name), getattr(reused, name)
        assert a.shape == b.shape, name
        assert np.abs(b - a).max() <= 1e-9 * np.abs(a).max(), name
    # residual terms c_k b_kᵀ/(ω_k² − ω² + iωγ_k): each term's sign is arbitrary (c_k and b_k flip
    # together), so compare the terms' products and the summed response
    assert reused.residual_labels == red.residual_labels
    terms = lambda r: np.einsum("ok,ki->koi", r.residual_output, r.residual_input)  # noqa: E731
    assert np.abs(terms(reused) - terms(red)).max() <= 1e-9 * np.abs(terms(red)).max()
    f1, f2 = reused.meta["pair_frequencies_hz"]
    freqs = np.array([f1, 0.5 * (f1 + f2), f2])
    H = reference_response(model, reused.meta["conditions"], freqs, quality_factor=Q_FACTOR)
    Hr = reused.frequency_response(freqs)
    assert np.abs(Hr / H - 1).max() < TOL["magnitude_rel"]
    assert np.degrees(np.abs(np.angle(Hr / H))).max() < TOL["phase_deg"]
    # modes at a target frequency (another shift): not reusable, the reduction factors its own
    near = solve_modes(model.M, model.K, 8, target_hz=f1)
    assert not two_mode(model, damping={"quality_factor": Q_FACTOR}, modes=near).meta["reused_modal_factor"]
    # modes of another stiffness (every net open): refused, one line
    K_open = stiffness_with_conditions(model, {name: "open" for name in model.net_names})
    with pytest.raises(GyrofemInputError, match="modes= was not solved on this model's stiffness"):
        two_mode(model, modes=solve_modes(model.M, K_open, 8))


def test_ideal_device_split_with_open_sense_nets_is_the_electrical_conditions_symmetry():
    """The ideal 8-ceramic device's reduced model (sense nets open, drive nets shorted) carries a
    split of ~3e-7 relative although its FE pair with all nets shorted is degenerate: the
    conditions, not the reduction. Ceramics k at 45°(k − 1); the open set {0°, 180°, 45°, 225°}
    is mapped onto itself by the half turn and the mirror about 22.5° only (not by the 45° turn,
    which maps a sense net onto a drive net): a group whose irreducible representations are all
    one-dimensional, so no degeneracy is enforced; the mirror exchanges x = cos 2θ and y = sin 2θ,
    so the split modes are (x ± y)/√2, axes at ±22.5°. Every net open or every net shorted keeps
    the 8-fold symmetry and the pair degenerate. Independent of the reduction: the full FE
    eigen-solves of K + Θ_o C_oo⁻¹ Θ_oᵀ for the three sets; the reduced split equals the sense-open
    FE split to 1e-9 relative (the reduced stiffness carries those eigenvalues)."""
    from gyrofem.fem.reduction.two_mode import two_mode
    from gyrofem.fem.solvers.eigen import Lowest, LowRankUpdate, eigensolve
    ideal = _model(None)
    idx = {name: i for i, name in enumerate(ideal.net_names)}
    red = two_mode(ideal, damping={"quality_factor": Q_FACTOR})
    f_red = red.meta["pair_frequencies_hz"]

    def n2_pair(open_nets):
        o = [idx[name] for name in open_nets]
        upd = LowRankUpdate(ideal.theta[:, o], ideal.capacitance[np.ix_(o, o)]) if o else None
        f = eigensolve(ideal.K, ideal.M, Lowest(8), update=upd).frequencies_hz
        return np.sort(f[np.argsort(np.abs(f - np.mean(f_red)), kind="stable")[:2]])   # the n = 2 pair
    sense = [n for n, r in ideal.net_roles.items() if r.endswith("sense")]
    shorted, all_open, sense_open = n2_pair([]), n2_pair(list(ideal.net_names)), n2_pair(sense)
    rel = lambda f: (f[1] - f[0]) / f[0]  # noqa: E731
    assert rel(shorted) < 1e-10 and rel(all_open) < 1e-10
    assert rel(sense_open) > 1e3 * max(rel(shorted), rel(all_open))
    assert np.allclose(f_red, sense_open, rtol=1e-9, atol=0)
    angle = red.generic_gyro_parameters()["mode_angle_deg"]
    assert abs(abs(angle) - 22.5) < 1e-3


def test_open_net_modes_on_the_shorted_modal_factor_equal_a_direct_factorization_of_the_open_net_matrix(device):
    """The reduction's open-net modes (sense nets open: K_o = K + Θ_o C_oo⁻¹ Θ_oᵀ, the
    dissertation's eq. 6.4) are solved on the modal solve's LDLᵀ of K with every net shorted
    (Woodbury shift-invert, fem.solvers.eigen) and Sturm-checked by the Haynsworth count
    neg(K_o − eM) = neg(K − eM) + pos(C_oo + Θ_oᵀ(K − eM)⁻¹Θ_o) − r. Independent reference: K_o
    formed explicitly (fem.solvers.harmonic.stiffness_with_conditions) and solved by SciPy's
    shift-invert Lanczos at σ = 0 on its own SuperLU factorization (another factorization, another
    library, another start; its eigenvalues taken as the Rayleigh quotients of its vectors on the
    formed matrices), and the count by the inertia of an LDLᵀ of K_o − eM formed
    explicitly at the solve's upper band edge e. Tolerances: the 8 modes the pair is chosen
    from and the reduced model's pair to 1e-10 relative (measured backward errors on the formed K_o: 1e-11 for the product's vectors, up to 3e-10 for SciPy's); the
    count exact."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    from gyrofem.fem.reduction.two_mode import _check_conditions, _electrical, two_mode
    from gyrofem.fem.solvers.eigen import Lowest, LowRankUpdate, ShiftInvert, eigensolve, shifted
    from gyrofem.fem.solvers.factor import LDLFactor
    from gyrofem.fem.solvers.harmonic import stiffness_with_conditions
    from gyrofem.fem.solvers.modes import solve_modes
    model, _ = device
    conds = _check_conditions(model, None)
    _, _, o, Uo, Coo, *_ = _electrical(model, conds)
    assert len(o) == 2                                      # the two sense nets
    modes = solve_modes(model.M, model.K, 20)               # nets shorted; σ = 0, its LDLᵀ kept
    K_o = stiffness_with_conditions(model, {name: ("open" if c == "open" else "shorted") for name, c in conds.items()})
    M = sp.csr_matrix(model.M)
    lam_arpack, V = spla.eigsh(sp.csc_matrix(K_o), k=30, M=sp.csc_matrix(M), sigma=0.0, which="LM",
                               tol=1e-13, v0=np.ones(model.ndof) + np.arange(model.ndof) / model.ndof)
    # SciPy's eigenvalues on SuperLU carry backward errors up to ~3e-10 here (measured: its value
    # and its own vector's Rayleigh quotient differed by 1.04e-10 on mode 5); the Rayleigh
    # quotients of its vectors on the formed K_o, M are accurate to the square of the vectors' error
    lam_direct = np.sort(np.einsum("ij,ij->j", V, K_o @ V) / np.einsum("ij,ij->j", V, M @ V))
    f_direct = np.sqrt(lam_direct) / (2 * np.pi)
    red = two_mode(model, damping={"quality_factor": Q_FACTOR}, modes=modes)
    assert red.meta["reused_modal_factor"]
    found = np.asarray(red.meta["modes_found_hz"])
    np.testing.assert_allclose(found, f_direct[:found.size], rtol=1e-10, atol=0)
    f_pair = np.sort(np.linalg.eigvalsh(red.stiffness / red.mass[0, 0]))
    np.testing.assert_allclose(np.sqrt(f_pair) / (2 * np.pi), red.meta["pair_frequencies_hz"], rtol=1e-10)
    assert np.any(np.abs(np.asarray(red.meta["pair_frequencies_hz"])[:, None] / f_direct[None, :] - 1) < 1e-10, axis=1).all()
    # the same solve as the reduction's (Lowest(nev + residual candidates) on the shorted factor):
    # its Sturm count at the upper edge against the direct inertia of the formed K_o − eM
    update = LowRankUpdate(Uo, Coo)
    res = eigensolve(model.K, M, Lowest(24), update=update,
                     operator=ShiftInvert(model.K, M, 0.0, update, factor=modes.factor.factor))
    e = (2 * np.pi * res.meta["band_hz"][1]) ** 2
    assert res.meta["sturm_counts"][1] == LDLFactor(shifted(K_o, M, e)).inertia[0] == res.eigenvalues.size
    np.testing.assert_allclose(res.eigenvalues, lam_direct[:res.eigenvalues.size], rtol=1e-10)
    # the open nets move the pair: the shorted modes are not the answer
    assert np.abs(modes.frequencies_hz[:found.size] / found - 1).max() > 1e-6
