"""Calibration to measurements (gyrofem.studies.calibrate, gyrofem.studies.measured).

Reference: synthetic measurements made by the model of a known "truth" case (its FE model
rebuilt with the truth's dimensions and materials; its point mass applied through the lip-edge
interpolation on that model's lattice, as the fit applies it — a mass meshed on a node of its own
moves the lattice, see test_a_meshed_mass_moves_the_solid_base_lattice), with 0.1 % noise: the fit must recover the truth within 1 % (mass 2 %, angle 0.5°) and within three
standard errors. Coarsest base-disk mesh (16 × 4 around/along, base 1 × 1, solid base): the FE
solves dominate (≈ 15 of them, a few seconds each)."""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

os.environ.setdefault("GYROFEM_QUIET", "1")
ROOT = Path(__file__).resolve().parent.parent
COARSEST = {"n_circumferential = 40": "n_circumferential = 16", "n_axial = 12": "n_axial = 4",
            "base_radial_elements = 8": "base_radial_elements = 1", "disk_axial_elements = 12": "disk_axial_elements = 1",
            "stem_axial_elements = 4": "stem_axial_elements = 1", "stem_radial_elements = 4": "stem_radial_elements = 1",
            "corner_radial_elements = 4": "corner_radial_elements = 0", "foot_stub_layers = 4": "foot_stub_layers = 0",
            'model = "superelement"': 'model = "solid"',
            "quality_factor = 2400.0": "tau_1 = 25.0\ntau_2 = 25.5\naxis_deg = 0.0"}
TRUTH = ("\n[materials.steel]\nyoungs_modulus = 214.2e9\n[materials.\"PZT-5A\"]\ne31_scale = 0.85\n"
         "[[imperfections.point_masses]]\nmass = 0.7e-6\ntheta_deg = 33.0\n")


def _ref():
    text = (ROOT / "cases" / "reference_vcg.toml").read_text(encoding="utf-8")
    for a, b in COARSEST.items():
        assert a in text, f"cases/reference_vcg.toml no longer has '{a}': update COARSEST"
        text = text.replace(a, b)
    return text


def _template(damping=True):
    import importlib.util
    spec = importlib.util.spec_from_file_location("bench_compensation", ROOT / "bench" / "compensation.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)             # by path: the tests run from any working directory
    TEMPLATE = bench.TEMPLATE
    from gyrofem.studies.measured import load_measurements_text
    extra = "[damping]\ntau_1 = 1.0\ntau_2 = 1.0\naxis_deg = 1.0\ntau_sigma_s = 1.0\naxis_sigma_deg = 1.0\n" if damping else ""
    return load_measurements_text(TEMPLATE + extra, "template")


def test_synthetic_calibration_recovers_the_truth():
    from gyrofem.fem.case import load_case_text
    from gyrofem.studies.calibrate import calibrate, synthetic
    ref = _ref()
    nominal = load_case_text(ref, "nominal.toml")
    truth = load_case_text(ref.replace("stem_radius = 4.5e-3", "stem_radius = 4.275e-3")
                           .replace("tau_1 = 25.0\ntau_2 = 25.5\naxis_deg = 0.0", "tau_1 = 20.0\ntau_2 = 21.0\naxis_deg = 30.0")
                           + TRUTH, "truth.toml")
    meas = synthetic(truth, _template())
    cal = calibrate(nominal, meas, ["stem_radius", "youngs_modulus", "e31_scale", "point_mass", "damping"])
    truth_v = np.array([0.95, 1.02, 0.85, 0.7, 33.0, 20.0, 21.0, 30.0])
    v, se = cal.values, cal.standard_errors
    rel = np.abs(v - truth_v) / truth_v
    assert np.all(rel[[0, 1, 2, 5, 6]] < 0.01), dict(zip(cal.names, v))
    assert rel[3] < 0.02 and abs(v[4] - 33.0) < 0.5 and abs(v[7] - 30.0) < 0.5
    assert np.all(np.abs(v - truth_v) < 3 * se), dict(zip(cal.names, (v - truth_v) / se))
    assert not cal.warnings
    # the calibrated case is a valid case with the fitted values
    c = load_case_text(cal.calibrated_text, "calibrated.toml")
    assert c.base.stem_radius == pytest.approx(4.5e-3 * v[0], rel=1e-12)
    assert c.imperfections.point_masses[-1].mass == pytest.approx(v[3] * 1e-6, rel=1e-12)


def test_a_meshed_mass_moves_the_solid_base_lattice():
    """Why the synthetic truth interpolates its mass: on a solid base a point mass on a node of its
    own makes the wall be meshed afresh (the 3:1 base transition needs the foot's elements in threes
    of similar width), so a massless marker at 33° alone changes the lattice and splits the ideal
    device's pair by a discretization artefact of the order of the 0.7 mg mass's effect, which no
    calibration parameter represents. Independent expectation: the nominal device is cyclically
    symmetric (split < 1 mHz); the marker carries no mass, so any split it causes is the mesh's."""
    from gyrofem.fem.case import load_case_text
    from gyrofem.studies.pair2 import solve_case
    ref = _ref()
    m0, _, _, _, s0 = solve_case(load_case_text(ref, "nominal.toml"))
    m1, _, _, _, s1 = solve_case(load_case_text(ref + "\n[[imperfections.point_masses]]\nmass = 0.0\ntheta_deg = 33.0\n",
                                                "marker.toml"))
    assert s0.split_hz < 1e-3
    assert m1.meta["n_theta_elements"] != m0.meta["n_theta_elements"]
    assert s1.split_hz > 0.05          # measured 0.31 Hz (coarsest mesh, 36 vs 48 elements around)


def test_e_and_rho_from_frequencies_alone_warn():
    from gyrofem.fem.case import load_case_text
    from gyrofem.studies.calibrate import calibrate, synthetic
    from gyrofem.studies.measured import Measurements
    ref = _ref()
    nominal = load_case_text(ref, "nominal.toml")
    truth = load_case_text(ref + "\n[materials.steel]\nyoungs_modulus = 214.2e9\n", "truth.toml")
    full = synthetic(truth, _template(damping=False))
    freq = Measurements("frequencies", "freq", tuple(q for q in full.quantities if q.kind in ("pair_mean", "mode")))
    cal = calibrate(nominal, freq, ["youngs_modulus", "density"], max_nfev=8)
    assert any("identifiable" in w and "youngs_modulus" in w and "density" in w for w in cal.warnings), cal.warnings


@pytest.mark.parametrize("text,expect", [
    ("[pair]\nsplit_hz = 1.0\n", "pair.split_hz: a measured value needs its standard uncertainty 'split_sigma_hz'"),
    ("[pair]\nsplit_hz = \"1 Hz\"\nsplit_sigma_hz = 0.1\n", "pair.split_hz: expected a number in Hz, got the string"),
    ("[pair]\nsplt_hz = 1.0\n", "pair.splt_hz: unknown key (did you mean 'split_hz'?)"),
    ("[[modes]]\nn = 2\nfrequency_hz = 1.0\nsigma_hz = 1.0\n", "modes[0]: missing key 'm'"),
    ("[pair]\nmode_angle_deg = 95.0\nmode_angle_sigma_deg = 0.1\n", "pair.mode_angle_deg: the lower mode's antinode is given in [0, 90)"),
    ("[damping]\ntau_1 = 20.0\n", "damping: missing key 'tau_2'"),
    ("[[k_eff]]\nnet = \"primary_drive\"\nvalue = 0.03\nsigma = -1.0\n", "k_eff[0].sigma: must be positive"),
    ("", "no measured quantity"),
])
def test_measurement_file_errors_are_one_line(text, expect):
    from gyrofem.fem.errors import GyrofemInputError
    from gyrofem.studies.measured import load_measurements_text
    with pytest.raises(GyrofemInputError) as exc:
        load_measurements_text(text, "meas.toml")
    msg = str(exc.value)
    assert "\n" not in msg and expect in msg and msg.startswith("meas.toml")


def test_calibrate_cli_refuses_unknown_net_before_work(tmp_path, capsys):
    from gyrofem.cli.main import main
    meas = tmp_path / "m.toml"
    meas.write_text("[[k_eff]]\nnet = \"no_such_net\"\nvalue = 0.03\nsigma = 1e-4\n", encoding="utf-8")
    case = tmp_path / "c.toml"
    case.write_text(_ref(), encoding="utf-8")
    code = main(["calibrate", str(case), "--measured", str(meas), "-o", str(tmp_path / "out"), "--parameters", "bogus"])
    assert code == 2 and "unknown parameter 'bogus'" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
