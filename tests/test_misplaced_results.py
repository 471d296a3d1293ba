"""A misplaced ceramic on the clamped reference device: first-order perturbation theory of the
degenerate n = 2 pair (derived in validation/misplaced_ceramic.py's docstring).

In the pattern basis (cos 2θ, sin 2θ) a plate at θ_c perturbs the pair's 2×2 matrix by
a·I + b·R(4θ_c) + c·R(4θ_c + π/2), R(φ) = [[cos φ, sin φ], [sin φ, −cos φ]], c = 0 for a plate
that is mirror-symmetric about its centre line. A perturbation v·R(φ) splits the pair in
proportion to |v| with the lower mode's antinode at ψ₋ = φ/4 + 45° (mod 90°), so each
misplacement is a vector V = −Δf·(cos 4ψ₋, sin 4ψ₋) and misplacements add as vectors. Moving
plate k (θ_k = 45°(k−1)):

* by dθ = δ: V ∝ 2b sin 2δ·R(4θ_k + 2δ + π/2) → Δf ∝ |sin 2δ|, ψ = θ_k + δ/2 ± 22.5° (mod 90°);
* by dz: V ∝ ∂b/∂z·dz·R(4θ_k) → modes aligned with the plate (ψ = θ_k mod 45°);
* two plates 45° apart moved alike: R(4θ + π) = −R(4θ), the perturbations cancel.

Curved plates (bonded on the cylinder, no flats), so that a moved plate is an exact rotated copy
(mirror-symmetric, c = 0); a coarse 8-fold symmetric mesh (the relations hold on any such mesh).
Tolerances: angles 0.1° (measured ≤ 0.03°), the sin 2δ law 0.5 % (measured 0.01 %), vector
superposition 2 % / 0.3° (measured 1.4 % / 0.05°: the cross term (∂b/∂z dz)/b ≈ 1.5 % of the
angular vector, second order), cancellation 2 % of the single-plate split (measured 0.3 %).
"""
import os
import re

import numpy as np
import pytest

os.environ.setdefault("GYROFEM_QUIET", "1")

from gyrofem.validation.misplaced_ceramic import REFERENCE_CASE, Misplacement, build_model, pair  # noqa: E402

K = 2                    # the misplaced ceramic, at 45°
THETA_K = 45.0


def _curved_text():
    txt = REFERENCE_CASE.read_text()
    assert 'bonding = "flat"' in txt
    txt = txt.replace('bonding = "flat"', 'bonding = "curved"')
    txt, nflat = re.subn(r"\[flats\][^\[]*", "", txt)
    assert nflat == 1
    txt = re.sub(r"n_circumferential = \d+", "n_circumferential = 32", txt)
    return re.sub(r"n_axial = \d+", "n_axial = 8", txt)


def _split_and_angle(*mis):
    _, model = build_model(_curved_text() + "".join(m.toml() for m in mis))
    res, _, _ = pair(model)
    return res.frequency_split_hz, res.mode_angle_deg, float(np.mean(res.frequencies_hz))


def _vector(split, angle_deg):
    a = np.radians(4 * angle_deg)
    return -split * np.array([np.cos(a), np.sin(a)])


def _mod(angle, period):
    """angle folded into (−period/2, period/2]."""
    return (angle + 0.5 * period) % period - 0.5 * period


@pytest.fixture(scope="module")
def results():
    return {
        "ideal": _split_and_angle(),
        "dtheta1": _split_and_angle(Misplacement(K, dtheta_deg=1.0)),
        "dtheta2": _split_and_angle(Misplacement(K, dtheta_deg=2.0)),
        "dz": _split_and_angle(Misplacement(K, dz=0.1e-3)),
        "both": _split_and_angle(Misplacement(K, dtheta_deg=1.0, dz=0.1e-3)),
        "dz_pair45": _split_and_angle(Misplacement(K, dz=0.1e-3), Misplacement(K + 1, dz=0.1e-3)),
    }


def test_ideal_degenerate(results):
    split, _, f0 = results["ideal"]
    assert split < 1e-9 * f0


def test_angular_misplacement_orientation_and_sin2delta_law(results):
    for key, delta in (("dtheta1", 1.0), ("dtheta2", 2.0)):
        split, angle, f0 = results[key]
        assert split > 1e-5 * f0
        # antinodes at θ_k + δ/2 ± 22.5° (mod 90°): i.e. θ_k + δ/2 + 22.5° mod 45°
        assert abs(_mod(angle - (THETA_K + 0.5 * delta + 22.5), 45.0)) < 0.1, key
    ratio = results["dtheta2"][0] / results["dtheta1"][0]
    assert ratio == pytest.approx(np.sin(np.radians(4.0)) / np.sin(np.radians(2.0)), rel=5e-3)


def test_axial_misplacement_keeps_modes_on_the_plate(results):
    split, angle, f0 = results["dz"]
    assert split > 1e-6 * f0
    assert abs(_mod(angle - THETA_K, 45.0)) < 0.1


def test_misplacements_add_as_vectors(results):
    """dθ = 1° and dz = 0.1 mm together (cases/misplaced_ceramic.toml's values, curved plates):
    split and orientation from the vector sum of the two single misplacements."""
    v = _vector(*results["dtheta1"][:2]) + _vector(*results["dz"][:2])
    split, angle, _ = results["both"]
    assert split == pytest.approx(np.linalg.norm(v), rel=2e-2)
    predicted = np.degrees(np.arctan2(-v[1], -v[0])) / 4.0
    assert abs(_mod(angle - predicted, 90.0)) < 0.3


def test_two_plates_45deg_apart_cancel(results):
    """Plates 2 and 3 (45°, 90°) both moved by dz: R(π) = −R(2π), the pair stays degenerate to
    first order (second-order remainder ≪ the single-plate split)."""
    assert results["dz_pair45"][0] < 2e-2 * results["dz"][0]
