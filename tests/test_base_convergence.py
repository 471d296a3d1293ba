"""bench/coupled.py's base-convergence helpers (loaded by path: bench/ must not go on sys.path)."""
import importlib.util
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parent.parent / "bench" / "coupled.py"


def _bench():
    spec = importlib.util.spec_from_file_location("bench_coupled", BENCH)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_richardson_recovers_a_known_power_law():
    """f(h) = f∞ + C hᵖ sampled at h = 1/2, 1/3, 1/4 (the study's family): the observed order and
    the limit come back exactly; non-monotone differences give no extrapolation."""
    bc = _bench()
    for p, C in ((2.0, 50.0), (1.3, -7.0), (3.5, 1e3)):
        f = [12_800.0 + C * h ** p for h in (1 / 2, 1 / 3, 1 / 4)]
        r = bc.richardson(f, (1 / 2, 1 / 3, 1 / 4))
        assert r["order"] == pytest.approx(p, rel=1e-9) and r["limit"] == pytest.approx(12_800.0, rel=1e-12)
    assert bc.richardson([1.0, 2.0, 1.5], (1 / 2, 1 / 3, 1 / 4))["limit"] is None


def test_default_sequence_refines_every_direction():
    """Every base mesh key is doubled alone at L2, and the family L1-L4 refines them together."""
    bc = _bench()
    names = [n for n, _ in bc.BASE_SEQUENCE]
    assert {f"L2 {k} x2" for k in bc.BASE_KEYS} <= set(names) and {"L1", "L2", "L3", "L4"} <= set(names)
    rows = dict(bc.BASE_SEQUENCE)
    for k in bc.BASE_KEYS:
        assert rows[f"L2 {k} x2"][k] == 2 * rows["L2"][k]
        assert all(rows[f"L2 {k} x2"][j] == rows["L2"][j] for j in bc.BASE_KEYS if j != k)
