"""Acceptance checks of the two-mode reduction on the reference device WITH its base
(cases/reference_vcg.toml: cylinder on a solid base disk and stem, eight PZT-5A plates) with a
1 mg point mass on the lip at 15°, Q = 2400, drive nets driven, sense nets open.

For CI time the mesh is coarser than the case's (24 × 6 wall elements instead of 40 × 12, base
2 radial × 2 axial instead of 4 × 6: ≈ 25k DOFs instead of 69k); reduced and full models share
the mesh, so the comparison measures the reduction alone. The figures on the default mesh are
printed by bench/reduce.py.

"Full" responses: fem.reduction.two_mode.reference_response (GMRES to a relative residual 1e-10 on the
full coupled system, structural damping K(1 + i/Q) as fem.solvers.harmonic), at 0, ±1, ±2, ±5
half-power bandwidths around each resonance and at half the lower one. Full eigen-solutions: fem.solvers.modes (shift-invert, wave-number classification,
rotating QEP, two-mode Bryan factor of the split pair) on the full matrices with the sense nets
on charge amplifiers (K_e = K).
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
MESH = dict(n_circumferential=24, n_axial=6, base_radial_elements=2, disk_axial_elements=2, stem_axial_elements=2,
            stem_radial_elements=1, corner_radial_elements=0)


@pytest.fixture(scope="module")
def device():
    from gyrofem import meshes
    from gyrofem.fem.assembly.assemble import assemble
    from gyrofem.fem.case import Imperfections, PointMassSpec, load_case
    from gyrofem.fem.reduction.two_mode import two_mode
    case = load_case(os.path.join(os.path.dirname(__file__), "..", "cases", "reference_vcg.toml"))
    assert case.base is not None
    case = dataclasses.replace(
        case, mesh=dataclasses.replace(case.mesh, **MESH),
        base=dataclasses.replace(case.base, model="solid"),      # the full hexahedral base
        imperfections=Imperfections(point_masses=(PointMassSpec(1e-6, math.radians(15.0), case.cylinder.length,
                                                                "lip", "mid"),)))
    model = assemble(meshes.build(case), case)
    assert 15_000 < model.ndof < 40_000                  # with the base's solid elements
    red = two_mode(model, damping={"quality_factor": Q_FACTOR})
    return model, red


def test_base_device_responses_near_resonance_and_at_half_frequency(device):
    """±5 half-power bandwidths: 1 % in magnitude and 1° in phase; f/2: 2 % (correction "auto" =
    residual modes, which contain the static correction as their DC limit)."""
    from gyrofem.fem.reduction.two_mode import reference_response
    model, red = device
    assert red.n_residual > 0 and any("n=4" in lab for lab in red.residual_labels)
    f1, f2 = red.meta["pair_frequencies_hz"]
    assert f2 - f1 > 1.0                                   # 1 mg splits the pair by several Hz
    conds = red.meta["conditions"]
    offsets = np.array([-5.0, -2.0, -1.0, 0.0, 1.0, 2.0, 5.0]) / Q_FACTOR
    freqs = np.concatenate([f1 * (1 + offsets), f2 * (1 + offsets)])
    H = reference_response(model, conds, freqs, quality_factor=Q_FACTOR)
    ratio = red.frequency_response(freqs) / H
    assert np.abs(np.abs(ratio) - 1).max() < TOL["magnitude_rel"]
    assert np.degrees(np.abs(np.angle(ratio))).max() < TOL["phase_deg"]
    fh = np.array([0.5 * f1])
    Hh = reference_response(model, conds, fh, quality_factor=Q_FACTOR)
    assert np.abs(red.frequency_response(fh) / Hh - 1).max() < TOL["static_half_freq_rel"]


def test_base_device_split_angle_bryan_against_full_eigen_solutions(device):
    """Reduced split, mode angle, Bryan factor vs fem.solvers.modes on the full matrices: 1e-3 Hz, 0.1°,
    0.5 %; the rotating pair frequencies vs the full rotating QEP: 1e-3 Hz."""
    from gyrofem.fem.solvers.modes import ModeGeometry, analyse_pair, classify_modes, solve_modes
    from gyrofem.fem.reduction.two_mode import two_mode
    model, _ = device
    conds = {n: ("driven" if r.endswith("drive") else "charge") for n, r in model.net_roles.items()}
    red = two_mode(model, conds, residual_modes=0)
    p = red.generic_gyro_parameters()
    modes = solve_modes(model.M, model.K, 8, target_hz=0.98 * p["frequency_hz"])
    geo = ModeGeometry(points=model.info.shell_points, translation=model.info.shell_translation)
    modes.classes = classify_modes(modes.shapes, geo)
    pair = analyse_pair(model.M, model.K, model.G, modes, geo, n=2)
    assert p["frequency_hz"] == pytest.approx(pair.frequencies_hz[0], abs=TOL["split_hz"])
    assert p["split_hz"] == pytest.approx(pair.frequency_split_hz, abs=TOL["split_hz"])
    d_angle = (p["mode_angle_deg"] - pair.mode_angle_deg + 45.0) % 90.0 - 45.0
    assert abs(d_angle) < TOL["mode_angle_deg"]
    assert p["bryan_factor"] == pytest.approx(pair.bryan_factor, rel=TOL["bryan_rel"])
    A, *_ = red.state_space_matrices(rotation_rate=pair.rotation_rate)
    w = np.sort(np.abs(np.linalg.eigvals(A).imag))[::2]
    assert w[0] / (2 * np.pi) == pytest.approx(pair.omega_minus / (2 * np.pi), abs=TOL["split_hz"])
    assert w[1] / (2 * np.pi) == pytest.approx(pair.omega_plus / (2 * np.pi), abs=TOL["split_hz"])
