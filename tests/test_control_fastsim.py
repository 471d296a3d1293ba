"""Averaged model (eq. 5.12 + Table 5.1) against direct integration of eq. 5.2 with the loops on
the fast signals (VCO, lock-in demodulation): the averaged model must agree within 1 %.

Scaled case so that steady state comes within a few hundred cycles: 100 Hz lower frequency,
0.5 Hz split at θ_ω = 10°, τ1 = 0.10 s / τ2 = 0.11 s at θ_τ = 30° (both imperfections: the split
is 0.16 mode bandwidths, as for Loveday's dissertation's 1 Hz at Q = 2400), loops at 2 Hz, lock-in filters 25 Hz.
"""
import math

import pytest

from gyrofem.fem.control import fastsim, loops, steady
from gyrofem.fem.control.gyro import GenericGyro, coefficients
from gyrofem.validation.references import CONTROL_TOLERANCES as TOL

SCHEMES = ("open-loop", "damping-loop", "ftr", "ftr-ys", "ftr-yc")
RATE = 1.0          # rad/s, second run for the scale factor (offsets are ~0.3-0.7 rad/s)


@pytest.mark.slow
def test_averaged_steady_state_matches_fast_signal_simulation():
    gy = GenericGyro(100.0, 0.5, 10.0, 0.10, 0.11, 30.0, 0.3, 2)
    runs, gains_of = [], {}
    for scheme in SCHEMES:
        g = loops.design(gy, scheme, 1.0, frequency_loop_hz=2.0, amplitude_loop_hz=2.0, rebalance_loop_hz=2.0,
                         added_damping=1.0)
        gains_of[scheme] = g
        runs += [(g, 0.0), (g, RATE)]
    res = fastsim.simulate_fast(gy, runs, duration=5.0, lpf_hz=25.0, average_s=1.0)
    assert res.cycles == pytest.approx(500.0)
    co = coefficients(gy)
    for i, scheme in enumerate(SCHEMES):
        st = [steady.steady_state(co, scheme, r, 1.0, gains_of[scheme].damping_kp) for r in (0.0, RATE)]
        avg = [float(s.output[0]) for s in st]
        out = res.yc if scheme in ("open-loop", "damping-loop", "ftr-ys") else res.fys
        fast = [out[2 * i], out[2 * i + 1]]
        sf_avg, sf_fast = (avg[1] - avg[0]) / RATE, (fast[1] - fast[0]) / RATE
        off_avg, off_fast = math.degrees(avg[0] / sf_avg), math.degrees(fast[0] / sf_fast)
        assert sf_fast == pytest.approx(sf_avg, rel=TOL["fast_vs_averaged"]), scheme
        assert off_fast == pytest.approx(off_avg, rel=TOL["fast_vs_averaged"]), scheme
        assert abs(off_avg) > 5.0                                   # a sizeable offset is compared
        assert res.frequency_hz[2 * i] == pytest.approx(st[0].frequency_hz[0], abs=0.01 * gy.split_hz)
        assert res.xc[2 * i] == pytest.approx(1.0, rel=1e-4) and abs(res.xs[2 * i]) < 1e-4
