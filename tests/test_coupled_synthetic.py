"""Coupled shell + piezo-solid model (fem.assembly.assemble) on a synthetic ideal device (tests/coupled_device.py):
exact ties, symmetry/skewness, the degenerate n = 2 pair, the vanishing 45° pair response, the
Bryan factor, eq. 2.19 k_eff vs the open/short shift, reciprocity, modal vs direct sweeps."""
import os

import numpy as np
import pytest

from coupled_device import clamped_case, synthetic_device
from gyrofem.fem.assembly.assemble import assemble, rewire
from gyrofem.fem.assembly.electrodes import NetCondition
from gyrofem.fem.solvers.harmonic import (StructuralDamping, analyse_sweep, coupled_modes, coupled_pair, direct_response, k_eff_from_admittance,
                          k_eff_from_frequencies, modal_response, pair_transfer, ritz_model)

os.environ.setdefault("GYROFEM_QUIET", "1")
SMALL = {"n_circ": 48, "n_axial": 8}   # coarse but still 8-fold symmetric


@pytest.fixture(scope="module")
def device():
    return assemble(synthetic_device(**SMALL), clamped_case())


@pytest.fixture(scope="module")
def pair(device):
    return coupled_pair(device, n_modes=8, target_hz=None)


def test_ties_follow_shell_kinematics(device):
    """Every tied ceramic node moves exactly with the shell's outer surface point (u = T r)."""
    mesh = synthetic_device(**SMALL)
    rng = np.random.default_rng(3)
    r = rng.normal(size=device.ndof)
    u = device.T @ r
    from gyrofem.fem.elements.shell import surface_point_map
    n_shell = device.info.n_shell_dofs
    for tie in mesh.ties:
        off = device.info.part_offsets[tie.solid_part]
        us = u[off + (3 * tie.solid_nodes[:, None] + np.arange(3)).ravel()]
        ushell = surface_point_map(mesh.shell, tie.shell_nodes, tie.zeta) @ u[:n_shell]
        np.testing.assert_allclose(us, ushell, rtol=1e-12, atol=1e-14)


def test_matrices_symmetric_skew(device):
    for A in (device.K, device.M):
        assert abs(A - A.T).max() <= 1e-12 * abs(A).max()
    assert abs(device.G).max() > 0
    assert abs(device.G + device.G.T).max() <= 1e-12 * abs(device.G).max()
    np.testing.assert_allclose(device.capacitance, device.capacitance.T)
    assert np.all(np.linalg.eigvalsh(device.capacitance) > 0)


def test_n2_pair_degenerate_and_bryan_factor(pair):
    res, _ = pair
    f1, f2 = res.frequencies_hz
    assert abs(f2 - f1) / f1 < 1e-6
    # ring (inextensional) limit 2/(n²+1) = 0.4 bounds a clamped-free cylinder from above
    # (validation/REFERENCES.md §3: 0.3556 for L/a = 1, h/a = 0.1); this one has L/a = 1.5, h/a = 0.05
    assert 0.33 < res.bryan_factor < 0.4
    assert res.bryan_factor == pytest.approx(res.bryan_factor_first_order, rel=1e-3)


def test_pair_response_at_45deg_vanishes(device, pair):
    res, ms = pair
    shapes = ms.shapes[:, list(res.indices)]
    at90 = pair_transfer(device, shapes, "primary_drive", "primary_sense")
    at45 = pair_transfer(device, shapes, "primary_drive", "secondary_sense")
    assert abs(at90) > 0
    assert abs(at45) <= 1e-8 * abs(at90)


@pytest.fixture(scope="module")
def single_ceramic(device):
    """Electrode-level wiring: ceramic 1 alone, the other seven open (the dissertation's Fig. 2.3)."""
    return rewire(device, {f"ceramic_{k}": [k] for k in range(1, 9)})


def test_keff_admittance_vs_open_short(single_ceramic, pair):
    model = single_ceramic
    f0 = pair[0].frequencies_hz[0]
    others = {f"ceramic_{k}": "open" for k in range(2, 9)}
    ms_s, _ = coupled_modes(model, {**others, "ceramic_1": "shorted"}, n_modes=6, target_hz=f0)
    ms_o, _ = coupled_modes(model, {**others, "ceramic_1": "open"}, n_modes=6, target_hz=f0)
    # the pair member with its antinode on ceramic 1 couples to it; the other is unchanged
    th = model.theta[:, 0]
    i_s = int(np.argmax(np.abs(th @ ms_s.shapes)))
    i_o = int(np.argmax(np.abs(th @ ms_o.shapes)))
    fs, fo = ms_s.frequencies_hz[i_s], ms_o.frequencies_hz[i_o]
    k_shift = k_eff_from_frequencies(fs, fo)
    # the open/short shift (≈ k²f/2 ≈ 5 Hz) is below the Q = 2400 bandwidth (7.5 Hz), which moves
    # the |Y| extrema: the consistency check of eq. 2.19 is made at light damping (Q = 1e6)
    freqs = np.linspace(fs - 20.0, fo + 20.0, 400)
    ritz = ritz_model(model, n_modes=16, around_hz=f0)
    cond = {**others, "ceramic_1": NetCondition("driven", 1.0)}
    resp = modal_response(ritz, freqs, cond, StructuralDamping(quality_factor=1e6))
    ke = k_eff_from_admittance(freqs, resp.admittance("ceramic_1"))
    assert ke is not None
    assert ke["k_eff"] == pytest.approx(k_shift, rel=2e-2)
    # fast sweep vs full direct solve at a few frequencies
    probe = freqs[[0, 399]]
    direct = direct_response(model, probe, cond, StructuralDamping(quality_factor=1e6))
    Yd, Ym = direct.admittance("ceramic_1"), resp.admittance("ceramic_1")[[0, 399]]
    assert np.max(np.abs(Ym - Yd) / np.abs(Yd)) < 1e-3


def test_reciprocity(device, pair):
    """Full direct solve: charge on the sense net per drive volt = the reverse (others open)."""
    f0 = pair[0].frequencies_hz[0]
    freqs = np.array([1.002 * f0])
    d = StructuralDamping(quality_factor=2400.0)
    a = direct_response(device, freqs, {"primary_drive": NetCondition("driven", 1.0), "primary_sense": "charge_amp",
                                        "secondary_sense": "open", "secondary_drive": "open"}, d)
    b = direct_response(device, freqs, {"primary_sense": NetCondition("driven", 1.0), "primary_drive": "charge_amp",
                                        "secondary_sense": "open", "secondary_drive": "open"}, d)
    assert abs(a.q[a.net("primary_sense")][0]) > 0
    np.testing.assert_allclose(a.q[a.net("primary_sense")], b.q[b.net("primary_drive")], rtol=1e-8)
    # passivity: a damped structure absorbs power from the driven net (Re Y > 0), and the
    # modal sweep agrees with this full complex solve at Q = 2400 near resonance
    Y = a.admittance("primary_drive")
    assert Y.real[0] > 0
    ritz = ritz_model(device, n_modes=12, around_hz=f0)
    m = modal_response(ritz, freqs, {"primary_drive": NetCondition("driven", 1.0), "primary_sense": "charge_amp",
                                     "secondary_sense": "open", "secondary_drive": "open"}, d)
    np.testing.assert_allclose(m.admittance("primary_drive"), Y, rtol=1e-3)


def test_sweep_summary_radial_amplitude(device, pair):
    """analyse_sweep: the radial lip amplitude per volt above the drive ceramics peaks at the pair."""
    f0 = pair[0].frequencies_hz[0]
    freqs = np.linspace(0.99 * f0, 1.01 * f0, 201)
    res = analyse_sweep(device, "primary_drive", "open", freqs, damping=StructuralDamping(quality_factor=2400.0), n_modes=12)
    w = np.asarray(res["radial_lip_m_per_V"]["abs"])
    assert res["radial_lip_m_per_V"]["theta_deg"] == 90.0
    assert abs(freqs[int(np.argmax(w))] - f0) < 0.002 * f0
    assert w.max() > 10 * w[0]
    assert set(res["transfer"]) == {"primary_sense", "secondary_sense", "secondary_drive"}
