"""``gyrofem harmonic CASE.toml``: admittance of one net (the others open, shorted or on charge
amplifiers), transfer functions to every other net, radial displacement per volt and k_eff
(eq. 2.19) when the sweep brackets a resonance and its anti-resonance.

Example::

    gyrofem harmonic cases/reference_vcg.toml --net primary_drive --others open \\
        --from 14e3 --to 24e3 --points 400 --json
    gyrofem harmonic cases/reference_vcg.toml --electrode-level --net ceramic_1 --plot fig23.png

Without --from/--to the sweep spans ±3 % around the n = 2 pair. The default method is the fast
modal sweep (lowest modes + static correction, see fem.solvers.harmonic); --method direct solves the full
model at every frequency.
"""
from __future__ import annotations

import argparse
import json
import sys
import time


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("case", nargs="?", default=None, help="case file (default: cases/reference_vcg.toml)")
    parser.add_argument("--net", default=None, help="driven net (default: the primary_drive net)")
    parser.add_argument("--others", default="open", choices=("open", "shorted", "charge_amp"),
                        help="condition of every other net (default open)")
    parser.add_argument("--electrode-level", action="store_true",
                        help="one net per ceramic (ceramic_1 ... ceramic_8) instead of the case's nets")
    parser.add_argument("--from", dest="f_from", type=float, default=None, help="start frequency [Hz]")
    parser.add_argument("--to", dest="f_to", type=float, default=None, help="end frequency [Hz]")
    parser.add_argument("--points", type=int, default=400, help="number of frequencies (default 400)")
    parser.add_argument("--method", default="modal", choices=("modal", "direct"), help="sweep method")
    parser.add_argument("--modes", type=int, default=20, help="modes in the modal sweep (default 20)")
    parser.add_argument("--quality-factor", type=float, default=None, help="override the case's Q")
    parser.add_argument("--voltage", type=float, default=1.0, help="drive amplitude [V] (default 1)")
    parser.add_argument("--plot", default=None, help="write a PNG figure (admittance and transfer functions)")
    parser.add_argument("-o", "--output", default=None,
                        help="output folder, new or empty: harmonic.json (full result) and admittance.png")
    parser.add_argument("--force", action="store_true", help="replace a non-empty output folder whole")
    parser.add_argument("--max-dofs", dest="max_dofs", type=int, default=None,
                        help="refuse meshes above this many DOFs (default: [analysis] max_dofs, 400000)")
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from gyrofem.api import build
    from gyrofem.fem.case import embedded_case, load_case
    from gyrofem.fem.errors import GyrofemInputError
    from gyrofem.fem.solvers.harmonic import StructuralDamping, analyse_sweep
    from gyrofem.fem.provenance import provenance

    if args.points < 3:
        raise GyrofemInputError(f"--points must be >= 3, got {args.points}")
    if (args.f_from is None) != (args.f_to is None):
        raise GyrofemInputError("--from and --to must be given together")
    if args.f_from is not None and not 0 < args.f_from < args.f_to:
        raise GyrofemInputError(f"--from/--to: need 0 < from < to, got {args.f_from} and {args.f_to}")
    if args.modes < 1:
        raise GyrofemInputError(f"--modes must be >= 1, got {args.modes}")
    if args.quality_factor is not None and not args.quality_factor > 0:
        raise GyrofemInputError(f"--quality-factor must be > 0, got {args.quality_factor}")
    if not (np.isfinite(args.voltage) and args.voltage != 0):
        raise GyrofemInputError(f"--voltage must be a finite non-zero number, got {args.voltage}")
    from gyrofem.fem import preflight
    preflight.output_file(args.plot, "--plot")
    out_dir = None if args.output is None else preflight.output_folder(args.output, "-o/--output", args.force)
    case = load_case(args.case) if args.case else embedded_case()
    preflight.check_wiring(case, ("harmonic",))
    names = [f"ceramic_{c.index}" for c in case.ceramics] if args.electrode_level else [n.name for n in case.nets]
    if args.net is not None and args.net not in names:
        raise GyrofemInputError(f"--net: '{args.net}' is not a net of this case (nets: {', '.join(names)})")
    t0 = time.perf_counter()
    model = build(case, max_dofs=args.max_dofs, electrode_level=args.electrode_level).model
    net = args.net
    if net is None:
        net = next((n for n in model.net_names if model.net_roles.get(n) == "primary_drive"), model.net_names[0])
    if net not in model.net_names:
        raise GyrofemInputError(f"--net: '{net}' is not a net of this model (nets: {', '.join(model.net_names)})")
    q = args.quality_factor if args.quality_factor is not None else case.damping.quality_factor
    damping = StructuralDamping(quality_factor=q) if q else StructuralDamping()
    band = None if args.f_from is None else np.linspace(args.f_from, args.f_to, args.points)
    result = analyse_sweep(model, net, others=args.others, frequencies_hz=band, points=args.points,
                           damping=damping, method=args.method, n_modes=args.modes, voltage=args.voltage)
    result["timing_s"] = {"total": time.perf_counter() - t0, **result.get("timing_s", {})}
    result["provenance"] = {k: v for k, v in provenance(case_text=case.text or None, case_path=case.source,
                                                        dofs=int(model.ndof)).items() if k != "case_text"}
    if args.plot:
        from gyrofem.fem.plots.admittance import plot_sweep
        plot_sweep({**result, "case": case.name}, args.plot)
        result["plot"] = args.plot
    if out_dir is not None:
        import shutil
        import tempfile
        from pathlib import Path

        from gyrofem.fem.plots.admittance import plot_sweep
        out_dir.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.gyrofem-", dir=out_dir.parent))
        try:
            (tmp / "harmonic.json").write_text(json.dumps(result, indent=1, default=float) + "\n")
            plot_sweep({**result, "case": case.name}, str(tmp / "admittance.png"))
            preflight.replace_folder(tmp, out_dir)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    if args.json:
        print(json.dumps(result, default=float))
    else:
        ke = result.get("k_eff")
        print(f"case {case.name}: {model.ndof} DOFs; net {net} driven, others {args.others}; "
              f"{args.points} points {result['frequencies_hz'][0]:.1f}-{result['frequencies_hz'][-1]:.1f} Hz ({args.method})")
        if result.get("n2_pair_hz"):
            print(f"  n = 2 pair: {result['n2_pair_hz'][0]:.2f}, {result['n2_pair_hz'][1]:.2f} Hz")
        print(f"  peak |Y| {result['peak_admittance_S']:.4g} S at {result['peak_frequency_hz']:.2f} Hz; "
              f"radial lip amplitude {result['peak_radial_m_per_V'] * 1e6:.4g} um/V")
        print(f"  k_eff (eq. 2.19): {ke['k_eff']:.4f}" if ke else "  k_eff: sweep does not bracket a resonance and anti-resonance")
    return 0


if __name__ == "__main__":  # pragma: no cover
    from gyrofem.cli.main import main
    sys.exit(main(["harmonic", *sys.argv[1:]]))
