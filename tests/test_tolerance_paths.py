"""Perturbation path vs the full chain, and Sobol indices against an independent calculation.

The first-order pair model (fem/studies/paths.py) is compared with full remesh-assemble-reduce
solves of the same imperfect devices (coarse clamped reference device, small imperfections:
splits of 0.3-4 Hz, far above the coarse mesh's own 0.02 Hz split): split within 2 %, mode angle
within 0.5°. The 50-sample version and the envelope of validity are in bench/tolerance.py.
"""
import math

import numpy as np
import pytest

from gyrofem.fem.case import load_case_text
from gyrofem.studies import paths
from gyrofem.studies.sampling import apply, sample_values
from tolerance_cases import MASS, SMALL, SOBOL, STEEL, case_text


@pytest.fixture(scope="module")
def small():
    case = load_case_text(case_text(SMALL), "small.toml")
    return case, paths.sensitivity(case)


def test_nominal_pair_model_equals_two_mode(small):
    """(1) at zero imperfection: the pair of two_mode (frequency, split, angle, Bryan factor)."""
    case, sens = small
    zero = paths._neutral(case.tolerances)
    got = sens.evaluate(case.tolerances, zero[None])[0]
    ref = sens.nominal
    assert got["frequency_hz"] == pytest.approx(ref["frequency_hz"], rel=1e-9)
    assert got["split_hz"] == pytest.approx(ref["split_hz"], abs=1e-6)
    assert got["bryan_factor"] == pytest.approx(ref["bryan_factor"], rel=1e-6)


def test_perturbation_matches_full_on_small_imperfections(small):
    case, sens = small
    for i in range(5):
        v = sample_values(case, i)
        full = paths.full_sample(case, v)
        pert = paths.perturbation_samples(sens, case, v[None])[0]
        assert full["split_hz"] > 0.2
        assert pert["split_hz"] == pytest.approx(full["split_hz"], rel=0.02), i
        d = math.remainder(pert["mode_angle_deg"] - full["mode_angle_deg"], 90.0)
        assert abs(d) < 0.5, (i, pert["mode_angle_deg"], full["mode_angle_deg"])
        assert pert["zro_ftr_deg_s"] == pytest.approx(full["zro_ftr_deg_s"], rel=0.05, abs=1e-4)


def test_steel_scatter_times_plates_matches_full():
    """The wall's E and ρ scattered by ±2 % with two misplaced plates: the split of a plate is
    the small difference of the wall's and the plate's stiffness and mass changes, so the wall's
    steel moves it by several % (without the steel × imperfection products, paths.py docstring,
    the pair model is off by 7–8 % here; without their mode-shape part by 2.2 %); with them
    within 0.5 % and 0.2° (measured 0.07 %)."""
    import dataclasses
    case = load_case_text(case_text(STEEL), "steel.toml")
    sens = paths.sensitivity(case)
    first_order = dataclasses.replace(sens, dKw=0 * sens.dKw, dMw=0 * sens.dMw, dKE=0 * sens.dKE, dKrho=0 * sens.dKrho)
    names = [p.name for p in case.tolerances.parameters]
    jE, jr = names.index("steel.youngs_modulus"), names.index("steel.density")
    worst_first_order = 0.0
    for i, (e, r) in enumerate(((0.02, -0.02), (-0.02, 0.02), (0.02, 0.02))):
        v = sample_values(case, i)
        v[jE], v[jr] = e, r
        full = paths.full_sample(case, v)
        pert = paths.perturbation_samples(sens, case, v[None])[0]
        assert full["split_hz"] > 0.2
        assert pert["split_hz"] == pytest.approx(full["split_hz"], rel=0.005), i
        assert abs(math.remainder(pert["mode_angle_deg"] - full["mode_angle_deg"], 90.0)) < 0.2, i
        lin = paths.perturbation_samples(first_order, case, v[None])[0]
        worst_first_order = max(worst_first_order, abs(lin["split_hz"] / full["split_hz"] - 1.0))
    assert worst_first_order > 0.02


def test_steel_scatter_is_the_walls():
    """[tolerances.steel] scatters the wall's material only: the base disk (same steel) keeps
    its nominal constants, so one base superelement serves the whole study."""
    from gyrofem.fem.case import embedded_case_path
    text = open(embedded_case_path("reference_vcg.toml")).read() + STEEL
    case = load_case_text(text, "ref_steel.toml")
    v = np.zeros(len(case.tolerances.parameters))
    names = [p.name for p in case.tolerances.parameters]
    v[names.index("steel.youngs_modulus")] = 0.01
    sc = apply(case, v)
    nominal = case.material("steel")
    assert sc.material("steel").youngs_modulus == nominal.youngs_modulus
    assert sc.material(sc.base.material).youngs_modulus == nominal.youngs_modulus
    assert sc.material("steel#wall").youngs_modulus == pytest.approx(1.01 * nominal.youngs_modulus, rel=1e-15)
    from gyrofem import meshes
    from gyrofem.studies.sampling import tag_plate_materials
    mesh = tag_plate_materials(meshes.build(sc), sc)
    assert mesh.shell.material == "steel#wall"
    assert {p.material for p in mesh.solids if p.name == "base"} == {"steel"}


def test_point_masses_match_full():
    """Lip and wall masses of 0.5-1 mg between the plates (40 around, whose own grid-line
    artefact is 0.01-0.05 Hz: see tests/tolerance_cases), splits of 4-10 Hz."""
    case = load_case_text(case_text(MASS, nc=40), "mass.toml")
    sens = paths.sensitivity(case)
    for i in range(3):
        v = sample_values(case, i)
        full = paths.full_sample(case, v)
        pert = paths.perturbation_samples(sens, case, v[None])[0]
        assert pert["split_hz"] == pytest.approx(full["split_hz"], rel=0.02), i
        d = math.remainder(pert["mode_angle_deg"] - full["mode_angle_deg"], 90.0)
        assert abs(d) < 0.5, (i, pert["mode_angle_deg"], full["mode_angle_deg"])


def _split_sobol_reference(alpha, beta, a_max, m_max, n=801):
    """Sobol indices of f = |A e^{iψ1} + B e^{iψ2}|, A = α a, a ~ U(0, a_max), B = β m,
    m ~ U(0, m_max), ψ1, ψ2 independent uniform (the random phases 4φ, 4θ): to first order the
    traceless 2×2 stiffness of the pair is a reflection R(4·angle) for both a 4th thickness
    harmonic and a lip mass, so the split is the modulus of the sum of two phasors. By symmetry
    E[f | a, φ] depends on A alone, so S1 = ST-complement pairs follow from one-dimensional
    conditional means.

    The phase difference ψ = ψ2 − ψ1 is uniform and integrates in closed form:
    g(A, B) = E_ψ|A + B e^{iψ}| = (2/π)(A + B) E(4AB/(A + B)²), E the complete elliptic
    integral of the second kind with parameter m = k² (scipy.special.ellipe; A = B gives 4A/π),
    and E_ψ|A + B e^{iψ}|² = A² + B² exactly. So E[f|a] = mean_m g, E[f|m] = mean_a g and
    Var f = mean(A² + B²) − mean(g)², with midpoint quadrature over a and m only (n × n; the
    earlier n × n × n quadrature over ψ as well peaked at 12 GB and agreed with this to 1e-6)."""
    from scipy.special import ellipe
    x = (np.arange(n) + 0.5) / n
    A = alpha * a_max * x[:, None]
    B = beta * m_max * x[None, :]
    g = (2 / np.pi) * (A + B) * ellipe(4 * A * B / (A + B) ** 2)
    var = (A ** 2 + B ** 2).mean() - g.mean() ** 2
    s_h4 = g.mean(axis=1).var() / var
    s_mass = g.mean(axis=0).var() / var
    return s_h4, s_mass


def test_sobol_indices_known_answer():
    from gyrofem.studies.tolerance import sobol_indices
    case = load_case_text(case_text(SOBOL, nc=40), "sobol.toml")
    sens = paths.sensitivity(case)
    tol = case.tolerances
    names = [p.name for p in tol.parameters]
    # alpha, beta from the full chain: each imperfection alone
    v = paths._neutral(tol)
    v[names.index("h4.amplitude")] = 5e-4
    alpha = paths.full_sample(case, v)["split_hz"] / 5e-4
    v = paths._neutral(tol)
    v[names.index("mass1.mass")] = 2e-7
    v[names.index("mass1.theta_deg")] = 22.5      # between plates (tests/tolerance_cases.py)
    beta = paths.full_sample(case, v)["split_hz"] / 2e-7
    s_h4, s_mass = _split_sobol_reference(alpha, beta, 5e-4, 2e-7)
    got = sobol_indices(sens, case, 2048)["indices"]["split_hz"]
    assert got["thickness harmonic 4"]["S1"] == pytest.approx(s_h4, abs=0.05)
    assert got["point mass 1"]["S1"] == pytest.approx(s_mass, abs=0.05)
    assert abs(got["thickness harmonic 3"]["S1"]) < 0.05
    assert abs(got["thickness harmonic 3"]["ST"]) < 0.05
