"""``gyrofem feedback CASE.toml``: displacement and velocity feedback from a sense net to a drive
net — the "electrical spring" and "electrical damper" of Loveday's dissertation's chapter 4 (fem.solvers.feedback).

Example::

    gyrofem feedback cases/reference_vcg_clamped.toml --sense primary_sense --drive primary_drive \\
        --displacement-gains=-2:2:9 --json --plot fig4_2.png
    gyrofem feedback cases/reference_vcg_clamped.toml --velocity-gains=-1:1:9 --plot fig4_3.png

Gains: comma-separated numbers or ``start:stop:count`` (write ``--displacement-gains=-2:2:9`` with '=' when the list starts with a minus sign). The displacement gain g_d is v_d / v_s;
the velocity gain g_v is normalised by the open-loop frequency ω₀ (v_d = (g_v/ω₀) dv_s/dt). The
other nets are shorted (default) or open. Printed: the tracked pair member's frequency and Q per
gain, the first-order slopes, and the frequency with the drive net simply left open (the dissertation's
check: equal to g_d = −1).
"""
from __future__ import annotations

import argparse
import json


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("case", nargs="?", default=None, help="case file (default: cases/reference_vcg.toml)")
    parser.add_argument("--sense", default=None, help="sense net, left open (default: the primary_sense net)")
    parser.add_argument("--drive", default=None, help="drive net fed back (default: the primary_drive net)")
    parser.add_argument("--displacement-gains", default="0", help="g_d values: 'a,b,c' or 'start:stop:count'")
    parser.add_argument("--velocity-gains", default="0", help="g_v values (normalised by ω₀), same forms")
    parser.add_argument("--others", default="shorted", choices=("shorted", "open"), help="every other net")
    parser.add_argument("--quality-factor", type=float, default=None, help="inherent Q (default: the case's)")
    parser.add_argument("--modes", type=int, default=12, help="open-loop modes in the Ritz basis (default 12)")
    parser.add_argument("--plot", default=None, help="PNG: frequency vs g_d (Fig. 4.2) and/or Q vs g_v (Fig. 4.3)")
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def parse_gains(text: str, option: str) -> list[float]:
    """'a,b,c' or 'start:stop:count' -> list of floats (one-line error naming ``option``)."""
    import numpy as np

    from gyrofem.fem.errors import GyrofemInputError
    try:
        if ":" in text:
            a, b, n = text.split(":")
            count = int(n)
            if count < 1:
                raise ValueError
            return [float(x) for x in np.linspace(float(a), float(b), count)]
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise GyrofemInputError(f"{option}: expected 'a,b,c' or 'start:stop:count', got {text!r}") from None


def _net(model, given, role):
    if given is not None:
        return given
    for name in model.net_names:
        if model.net_roles.get(name) == role:
            return name
    from gyrofem.fem.errors import GyrofemInputError
    raise GyrofemInputError(f"no net has the role {role}; give --{role.split('_')[1]}")


def plot(study, path: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    gd = [p.displacement_gain for p in study.points]
    gv = [p.velocity_gain for p in study.points]
    panels = [k for k, g in (("d", gd), ("v", gv)) if len(set(g)) > 1] or ["d"]
    fig, axes = plt.subplots(1, len(panels), figsize=(5.5 * len(panels), 4.0), squeeze=False)
    for ax, kind in zip(axes[0], panels):
        if kind == "d":
            ax.plot(gd, [p.frequency_hz - study.open_loop_hz for p in study.points], "o-", label="closed loop (Ritz)")
            ax.plot(gd, [study.slope_hz_per_gain * g for g in gd], "--", label="first order")
            ax.axhline(study.drive_open_hz - study.open_loop_hz, color="0.5", lw=0.8, label="drive net open")
            ax.set_xlabel("displacement feedback gain g_d = v_d / v_s")
            ax.set_ylabel(f"frequency change [Hz] (f₀ = {study.open_loop_hz:.1f} Hz)")
            ax.set_title("electrical spring (the dissertation's Fig. 4.2)")
        else:
            ax.plot(gv, [p.quality_factor for p in study.points], "o-", label="closed loop (Ritz)")
            ax.set_xlabel("velocity feedback gain g_v (v_d = g_v/ω₀ · dv_s/dt)")
            ax.set_ylabel("Q")
            ax.set_title("electrical damper (the dissertation's Fig. 4.3)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"{study.sense} → {study.drive}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def run(args: argparse.Namespace) -> int:
    from gyrofem.api import build
    from gyrofem.fem.case import embedded_case, load_case
    from gyrofem.fem.solvers.feedback import closed_loop
    from gyrofem.fem.progress import stage
    from gyrofem.fem.provenance import model_provenance, provenance

    from gyrofem.fem import preflight
    from gyrofem.fem.errors import GyrofemInputError
    gd = parse_gains(args.displacement_gains, "--displacement-gains")
    gv = parse_gains(args.velocity_gains, "--velocity-gains")
    if not gd or not gv:
        raise GyrofemInputError("--displacement-gains/--velocity-gains: give at least one value")
    if len(gd) > 1 and len(gv) > 1 and len(gd) != len(gv):
        raise GyrofemInputError(f"--displacement-gains has {len(gd)} values and --velocity-gains {len(gv)}: "
                                "give one of them a single value or both the same count")
    if args.modes < 2:
        raise GyrofemInputError(f"--modes must be >= 2, got {args.modes}")
    if args.quality_factor is not None and not args.quality_factor > 0:
        raise GyrofemInputError(f"--quality-factor must be > 0, got {args.quality_factor}")
    preflight.output_file(args.plot, "--plot")
    case = load_case(args.case) if args.case else embedded_case()
    names = [n.name for n in case.nets]
    for option, given, role in (("--sense", args.sense, "primary_sense"), ("--drive", args.drive, "primary_drive")):
        if given is not None and given not in names:
            raise GyrofemInputError(f"{option}: '{given}' is not a net of this case (nets: {', '.join(names) or 'none'})")
        if given is None and not any(n.role == role for n in case.nets):
            raise GyrofemInputError(f"{option}: no net of this case has the role {role} (nets: {', '.join(names) or 'none'}); "
                                    f"give {option} NET")
    if (args.sense or "primary_sense") == (args.drive or "primary_drive") and args.sense is not None:
        raise GyrofemInputError("--sense and --drive name the same net")
    model = build(case).model
    sense, drive = _net(model, args.sense, "primary_sense"), _net(model, args.drive, "primary_drive")
    with stage(f"closed-loop modes, {max(len(gd), len(gv))} gain setting(s)"):
        q = args.quality_factor if args.quality_factor is not None else case.damping.quality_factor
        if q is None:
            raise GyrofemInputError("feedback: the case gives a damping imperfection (tau_1, tau_2), "
                                    "not a quality factor: give --quality-factor")
        study = closed_loop(model, sense, drive, gd, gv, others=args.others, quality_factor=q,
                            n_modes=args.modes)
    if args.plot:
        plot(study, args.plot)
    prov = provenance(case_text=case.text, case_path=case.source, dofs=int(model.ndof), **model_provenance(model))
    out = {"case": case.name, "sense": sense, "drive": drive, "others": args.others,
           "open_loop_hz": study.open_loop_hz, "quality_factor": study.quality_factor,
           "slope_hz_per_unit_displacement_gain": study.slope_hz_per_gain,
           "inverse_q_slope_per_unit_velocity_gain": study.q_slope_per_gain,
           "drive_open_hz": study.drive_open_hz,
           "points": [{"displacement_gain": p.displacement_gain, "velocity_gain": p.velocity_gain,
                       "frequency_hz": p.frequency_hz, "quality_factor": p.quality_factor,
                       "nearby_frequencies_hz": list(p.nearby_frequencies_hz)} for p in study.points],
           "ritz_basis": study.basis_size, "provenance": {k: v for k, v in prov.items() if k != "case_text"}}
    if args.json:
        print(json.dumps(out, default=float))
    else:
        print(f"{case.name}: {sense} (open) → {drive}; tracked mode {study.open_loop_hz:.3f} Hz, Q {study.quality_factor:g}")
        print(f"  first order: {study.slope_hz_per_gain:+.4f} Hz per unit g_d, d(1/Q)/dg_v {study.q_slope_per_gain:+.3e};"
              f" drive net open instead: {study.drive_open_hz - study.open_loop_hz:+.4f} Hz")
        for p in study.points:
            print(f"  g_d {p.displacement_gain:+7.3f}  g_v {p.velocity_gain:+7.3f}:  {p.frequency_hz:11.4f} Hz"
                  f" ({p.frequency_hz - study.open_loop_hz:+8.4f}),  Q {p.quality_factor:9.1f}")
    return 0
