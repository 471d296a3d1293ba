"""README's Python section runs as printed, and what it prints is the physics of the case.

The ```python blocks of the "Python API" section are executed in order in one namespace (as a
reader pastes them into one session). The results are then checked against independent
expectations: the longer stem lowers the pair (a softer support; the base-flexibility trend of
Loveday's dissertation, ch. 2: clamped 19.8 kHz vs the device's 14–16 kHz), the pair of the
ideal device is degenerate, its Bryan factor from the rotating solve equals the first-order
perturbation value |φ₁ᵀGφ₂|/(2n) (two independent computations; to 1e-3 at the perturbation rate)
and lies below the ring limit 2/(n²+1) = 0.4 (Bryan 1890), and FTR's zero-rate offset is the
closed form of a damping asymmetry (validation/REFERENCES.md §5, Lynch 1995):
Ω₀ = Δ(1/τ) sin(2nθ_τ)/(2nk) with the reduced model's own τ₁, τ₂, θ_τ and k (within 1 %). The
ideal device's reduced model carries a split of a few mHz (3e-7 relative, below the 1e-6 at which
a pair is reported degenerate): the electrical conditions', not the reduction's — sense nets open
and drive nets shorted are symmetric under the half turn and the mirror about 22.5° only, which
enforce no degeneracy (all nets open or all shorted: 6e-13; tests/test_reduce_fe.py) — and the modal
damping c_i = ω_i/Q (fem/damping.py) turns it into τ₁ ≠ τ₂ in the same ratio; the check is that
the control analysis turns whatever Δ(1/τ) the model has into Lynch's offset.
"""
import math
import os
import re
from pathlib import Path

import pytest

os.environ.setdefault("GYROFEM_QUIET", "1")
README = Path(__file__).resolve().parents[1] / "README.md"


def _python_blocks():
    text = README.read_text(encoding="utf-8")
    section = text.split("## Python API", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```python\n(.*?)```", section, flags=re.S)


@pytest.fixture(scope="module")
def namespace():
    ns = {}
    for block in _python_blocks():
        exec(compile(block, str(README), "exec"), ns)   # noqa: S102 - the README's own examples
    return ns


def test_readme_has_the_promised_snippets():
    blocks = _python_blocks()
    assert len(blocks) >= 3
    joined = "\n".join(blocks)
    for call in ("load_case", ".replace(", "gyrofem.build", "gyrofem.modes", "bryan_factor", "gyrofem.reduce",
                 'gyrofem.control(reduced, "ftr")'):
        assert call in joined


def test_snippets_give_the_physics(namespace):
    import gyrofem
    case, longer, pair, ftr = namespace["case"], namespace["longer"], namespace["pair"], namespace["ftr"]
    assert longer.base.stem_length == 4.0e-3 and case.base.stem_length == 3.0e-3
    assert "replace(base.stem_length)" in longer.source and "base.stem_length = 0.004" in longer.text
    short = gyrofem.modes(gyrofem.build(case)).pair
    assert max(pair.frequencies_hz) < min(short.frequencies_hz)      # longer stem: softer support
    f = 0.5 * sum(pair.frequencies_hz)
    assert pair.frequency_split_hz < 1e-6 * f
    assert pair.bryan_factor == pytest.approx(pair.bryan_factor_first_order, rel=1e-3)
    assert 0 < pair.bryan_factor < 0.4
    p = namespace["reduced"].generic_gyro_parameters()
    lynch = ((1 / p["tau1_s"] - 1 / p["tau2_s"]) * math.sin(2 * p["n"] * math.radians(p["damping_angle_deg"]))
             / (2 * p["n"] * p["bryan_factor"]))
    assert abs(float(ftr.zero_rate_offset_deg_per_s)) == pytest.approx(abs(math.degrees(lynch)), rel=1e-2)
    assert float(ftr.scale_factor) != 0.0
