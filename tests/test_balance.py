"""Mechanical and electronic balancing (gyrofem.studies.balance, gyrofem.studies.springs) on the clamped
reference device (cases/reference_vcg_clamped.toml) on a coarse mesh (24 × 6 target elements).

References: (i) full FE solves (finite differences of the split vector against the first-order
point-mass sensitivity, derived in gyrofem.studies.pair2); (ii) the fresh solve of the written trimmed
case; (iii) the closed-loop eigen-solution of the feedback loops (independent of the 2×2 design);
(iv) the dissertation's chapter-4 conclusion that arbitrary principal axes need sixteen plates.
"""
from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

os.environ.setdefault("GYROFEM_QUIET", "1")
ROOT = Path(__file__).resolve().parent.parent
COARSE = {"n_circumferential = 40": "n_circumferential = 24", "n_axial = 12": "n_axial = 6"}
MASS_15 = "\n[[imperfections.point_masses]]\nmass = 1.0e-6\ntheta_deg = 15.0\n"
# plate 3 (90°): with the 4th harmonic at 10° plate 2's flat (45°) narrows by 13 µm and a 1° shift
# (0.18 mm on the flat) no longer fits its 0.2 mm clearance; plate 3's flat widens instead
PLATE = "\n[[ceramics.misplacement]]\nceramic = 3\ndtheta_deg = 1.0\ndz = 0.1e-3\n"
HARM4 = "\n[[imperfections.thickness_harmonics]]\norder = 4\namplitude = 0.01\nphase_deg = 10.0\n"


def coarse(name="reference_vcg_clamped.toml", extra=""):
    """The case file ``name`` plus ``extra``, on the coarse wall (validated Case.replace keys: a
    case without a [mesh] section takes the defaults, which a text replacement would miss)."""
    from gyrofem.fem.case import load_case_text
    text = (ROOT / "cases" / name).read_text(encoding="utf-8")
    return load_case_text(text + extra, f"{name}+imperfection").replace(
        {"mesh.n_circumferential": 24, "mesh.n_axial": 6})


def test_first_order_split_sensitivity_equals_full_solves():
    """0.1 mg at a lip site: the FE split vector moves by m·dP/dm within 1 % (device with 1 mg at 15°)."""
    from gyrofem.studies.balance import MG, case_with_trim, lip_sites, site_gradients
    from gyrofem.studies.pair2 import solve_case
    case = coarse(extra=MASS_15)
    sites = lip_sites(case, 16)
    _, trial0 = case_with_trim(case, sites, np.zeros(16))
    mesh, model, _, _, st0 = solve_case(trial0)
    G = site_gradients(mesh, model, st0, trial0, sites)
    for j in (0, 3):                        # a site above a plate (0°) and one between plates (67.5°)
        m = np.zeros(16)
        m[j] = 0.1 * MG
        _, trial = case_with_trim(case, sites, m)
        st = solve_case(trial)[-1]
        fd = st.split_vector_hz - st0.split_vector_hz
        assert np.linalg.norm(fd - G[:, j] * m[j]) < 0.01 * np.linalg.norm(fd)
        d_split = st.split_hz - st0.split_hz
        first = np.hypot(*(st0.split_vector_hz + G[:, j] * m[j])) - st0.split_hz
        assert first == pytest.approx(d_split, rel=0.01)


@pytest.mark.parametrize("label,extra", [("a: 1 mg at 15°", MASS_15), ("b: plate 3 by 1° and 0.1 mm", PLATE),
                                         ("c: 1 % h4 at 10°", HARM4), ("d: all three", MASS_15 + PLATE + HARM4)])
def test_balance_nulls_the_split_within_three_resolves(label, extra):
    """Continuous trim masses at 16 lip sites: the fresh solve of the written case < 1 mHz after ≤ 3 re-solves."""
    _balanced(coarse(extra=extra), removal=False)


def test_removal_nulls_a_small_split():
    """Negative point masses, within their model's limit (½ m_pd per site): 0.1 mg at 15° (≈ 0.85 Hz)."""
    res = _balanced(coarse(extra=MASS_15.replace("1.0e-6", "1.0e-7")), removal="point")
    pd = np.array(res.settings["indefinite_mass_threshold_per_site_kg"])
    assert np.all(-res.masses_kg <= 0.5 * pd + 1e-15)


def test_removal_beyond_its_model_is_refused():
    """1 mg at 15° needs ≈ 1.35 mg removed: beyond ½ m_pd at the sites: one-line refusal."""
    from gyrofem.fem.errors import GyrofemInputError
    from gyrofem.studies.balance import balance
    with pytest.raises(GyrofemInputError) as exc:
        balance(coarse(extra=MASS_15), resolution=0.0, removal="point")
    assert "\n" not in str(exc.value) and "indefinite" in str(exc.value)


def _balanced(case, removal):
    from gyrofem.studies.balance import MG, balance, verify
    res = balance(case, resolution=0.0, removal=removal, limit=5.0 * MG, max_resolves=3)
    assert res.converged and len(res.iterations) - 1 <= 3
    assert (np.all(res.masses_kg <= 0) if removal else np.all(res.masses_kg >= 0))
    fresh = verify(res.trimmed_text, "trimmed.toml",
                   target_hz=float(np.mean(res.before["frequencies_hz"])) if removal == "point" else None)
    assert fresh["split_hz"] < 1e-3 < res.before["split_hz"]
    assert fresh["split_hz"] == pytest.approx(res.iterations[-1]["split_hz"], rel=1e-6, abs=1e-9)
    return res


@pytest.fixture(scope="module")
def quantized_trim():
    """The 1 mg mass at 15° trimmed at 0.01 mg resolution (default target 1 mHz, 3 re-solves)."""
    from gyrofem.studies.balance import MG, balance
    return balance(coarse(extra=MASS_15), resolution=0.01 * MG, max_resolves=3)


def test_quantized_trim_is_on_the_lattice_and_below_its_bound(quantized_trim):
    """0.01 mg resolution: every trim mass is a whole number of quanta, and the FE split after the
    trim is below the lattice bound |g|·Δm/√2 (one site per split direction) and below 1 % of the
    untrimmed split."""
    from gyrofem.studies.balance import MG
    res = quantized_trim
    final = res.iterations[-1]["split_hz"]
    assert np.allclose(res.masses_kg / (0.01 * MG), np.round(res.masses_kg / (0.01 * MG)), atol=1e-6)
    quantum = 8.47 / 1.0 * 0.01            # Hz per 0.01 mg (the 1 mg mass gives 8.47 Hz on this mesh)
    assert final < quantum / np.sqrt(2)
    assert final < 1e-2 * res.before["split_hz"]


@pytest.mark.xfail(strict=True, reason=(
    "finding: since the flats' end steps are 0.1 mm ramps (mesh.flat_step = 1e-4, the default), the "
    "last quantized step (+4, +7 and +3 quanta at three sites, ~1.2 Hz of individual effects "
    "cancelling to 20 mHz) lands at 0.98 mHz where its first-order design predicted 0.16 mHz; "
    "with one-row ramps it landed at 0.22 mHz as predicted. The trim meets its 1 mHz target, so "
    "balance stops there. The first-order prediction of that redistribution is 0.8 mHz off; not "
    "explained yet (suspect: second-order terms of the moved quanta)"))
def test_quantized_trim_reaches_its_predicted_lattice_floor(quantized_trim):
    """The FE split after the trim equals the first-order quantization floor predicted by the
    design (±20 % and ±0.2 mHz)."""
    res = quantized_trim
    final = res.iterations[-1]["split_hz"]
    assert final == pytest.approx(res.quantization_floor_hz, rel=0.2, abs=2e-4)


def test_harmonics_one_and_three_of_the_trimmed_distribution_vanish():
    from gyrofem.studies.balance import MG, balance, harmonic_rows
    case = coarse(extra=MASS_15)
    res = balance(case, resolution=0.0, harmonics=(1, 3), max_resolves=3)
    assert res.converged
    H, h0 = harmonic_rows(case, res.sites, (1, 3))
    assert np.max(np.abs(H @ res.masses_kg + h0)) < 1e-3 * MG


def test_balance_cli_writes_and_verifies(tmp_path):
    from gyrofem.cli.main import main
    text = (ROOT / "cases" / "reference_vcg_clamped.toml").read_text(encoding="utf-8")
    for a, b in COARSE.items():
        assert a in text, f"the case no longer has '{a}': update COARSE"
        text = text.replace(a, b)
    case = tmp_path / "a.toml"
    case.write_text(text + MASS_15, encoding="utf-8")
    out = tmp_path / "out"
    assert main(["balance", str(case), "-o", str(out), "--resolution-mg", "0", "--json"]) == 0
    doc = json.loads((out / "balance.json").read_text())
    assert doc["verification"]["split_hz"] < 1e-3 and doc["fe_resolves"] <= 3
    assert (out / "trimmed.toml").exists() and (out / "trim.png").stat().st_size > 10000
    assert main(["balance", str(case), "-o", str(out)]) == 2        # non-empty folder refused


def test_sixteen_plates_null_a_1hz_split_at_10deg_closed_loop():
    """Same-axis displacement loops on 16 plates; the closed-loop eigen-solution's split < 1 mHz.
    Velocity loops alone make the two decay times equal (τ 20/21 s at 30°)."""
    from gyrofem.studies.springs import electrical_balance
    extra = "\n[[imperfections.point_masses]]\nmass = 1.2e-7\ntheta_deg = 10.0\n[damping]\ntau_1 = 20.0\ntau_2 = 21.0\naxis_deg = 30.0\n"
    res = electrical_balance(coarse("reference_vcg_16plates.toml", extra))
    assert 0.8 < res["open_loop"]["split_hz"] < 1.2 and abs(res["open_loop"]["mode_angle_deg"] - 10.0) < 0.5
    assert res["closed_loop"]["split_hz"] < 1e-3
    t1, t2 = res["closed_loop_dampers_only"]["decay_times_s"]
    assert abs(t1 - t2) < 1e-5 * t1
    o1, o2 = res["closed_loop_open_damping"]["decay_times_s"]
    assert abs(o1 - o2) > 0.05


def test_eight_plates_refuse_a_split_off_the_electrode_axes():
    from gyrofem.fem.errors import GyrofemInputError
    from gyrofem.studies.springs import electrical_balance
    extra = "\n[[imperfections.point_masses]]\nmass = 1.2e-7\ntheta_deg = 10.0\n"
    with pytest.raises(GyrofemInputError) as exc:
        electrical_balance(coarse(extra=extra))
    msg = str(exc.value)
    assert "\n" not in msg and "sixteen plates" in msg and "0° or 45°" in msg


def test_eight_plates_null_a_split_on_the_electrode_axes():
    """A mass at 0° puts the axes on the electrodes (to 0.2° on this coarse, not mirror-symmetric
    mesh: a quadrature part of 14 mHz): the primary/secondary loops null the rest, so the closed
    loop keeps about the quadrature part |P_y| only."""
    from gyrofem.studies.springs import electrical_balance
    extra = "\n[[imperfections.point_masses]]\nmass = 1.2e-7\ntheta_deg = 0.0\n"
    res = electrical_balance(coarse(extra=extra), target_split_hz=0.02)
    split, angle = res["open_loop"]["split_hz"], np.radians(res["open_loop"]["mode_angle_deg"])
    quadrature = abs(split * np.sin(4 * angle))
    assert split > 0.5 and quadrature < 0.02
    # what is left is of the order of the quadrature part (the loops' own small quadrature action,
    # from the same mesh asymmetry, moves it a little): nulled to the electrode-axis component
    assert 0.5 * quadrature < res["closed_loop"]["split_hz"] < 1.05 * quadrature


def test_trim_from_a_measured_split_balances_the_real_device():
    """The model is the perfect device; the 'measurement' is the split and angle of the device with
    1 mg at 15° (its own FE solve). The trim designed from the measurement, put on that device and
    solved afresh, leaves < 2 % of its split (the rest: the mass's own second-order effect, absent
    from the perfect model's sensitivities)."""
    from gyrofem.fem.case import load_case_text
    from gyrofem.studies.balance import balance, lip_sites, trimmed_case_text, verify
    from gyrofem.studies.pair2 import solve_case
    device = coarse(extra=MASS_15)
    _, _, _, _, st = solve_case(device)
    res = balance(coarse(), resolution=0.0, measured_split=(st.split_hz, st.mode_angle_deg), max_resolves=3)
    assert res.converged and res.iterations[-1]["device_split_hz"] < 1e-3
    on_device = trimmed_case_text(device, lip_sites(device), res.masses_kg)
    fresh = verify(load_case_text(on_device, "device+trim.toml").text, "device+trim.toml")
    assert fresh["split_hz"] < 0.02 * st.split_hz


@pytest.mark.parametrize("removal", [False, "elements"], ids=["added", "removed"])
def test_base_disk_device_balances_at_the_resolution(removal):
    """The base-disk reference device (cases/reference_vcg.toml, coarsest mesh: 16 × 4, base 1 × 1,
    superelement base), 1 mg at 15°, 16 lip sites, 0.01 mg: the written case solved afresh is below
    1 mHz or 1000× below its split before, within three re-solves."""
    from gyrofem.studies.balance import MG, balance, verify
    text = (ROOT / "cases" / "reference_vcg.toml").read_text(encoding="utf-8")
    from gyrofem.fem.case import load_case_text
    # the coarsest mesh by validated keys (a text replacement silently misses when the file's
    # defaults change); no wall stub (the shell's foot on the disk), as the other coarse tests
    case = load_case_text(text + MASS_15, "reference_vcg.toml+mass").replace(mesh={
        "n_circumferential": 16, "n_axial": 4, "base_radial_elements": 1, "disk_axial_elements": 1,
        "stem_axial_elements": 1, "stem_radial_elements": 1, "corner_radial_elements": 0, "foot_stub_layers": 0})
    res = balance(case, resolution=0.01 * MG, removal=removal, max_resolves=3)
    assert len(res.iterations) - 1 <= 3
    assert np.allclose(res.masses_kg / (0.01 * MG), np.round(res.masses_kg / (0.01 * MG)), atol=1e-6)
    fresh = verify(res.trimmed_text, "trimmed.toml")
    assert fresh["split_hz"] == pytest.approx(res.iterations[-1]["split_hz"], rel=1e-6, abs=1e-9)
    assert fresh["split_hz"] < 1e-3 or fresh["split_hz"] < 1e-3 * res.iterations[0]["split_hz"]
