"""``gyrofem modes CASE.toml``: natural modes of the resonator, the n = 2 pair and its Bryan
factor (Loveday's dissertation, ch. 2-3).

Examples::

    gyrofem modes cases/plain_cylinder.toml --json
    gyrofem modes cases/reference_vcg.toml --n-modes 30 --vtu modes.vtu --plot pair.png

Pipeline: ``fem.case.load_case`` → ``gyrofem.api.build`` (preflight, ``meshes.build``, ``assemble``; all electrode
nets short-circuited, v = 0, unless ``--electrodes open``) → shift-invert Lanczos
(``fem.solvers.modes.solve_modes``) → classification by (n, m) → the (n, 1) pair, its split, the angle of
the lower mode's radial antinode and the Bryan factor of the rotating quadratic eigenproblem
M q̈ + Ω G q̇ + K q = 0 (Ω = 1e-4 ω₀ unless ``--rotation-rate``). Without CASE: the reference device.
JSON: ``{"modes": [{frequency_hz, n, m, radial_fraction}], "pair": {mode_numbers (1-based),
frequencies_hz, frequency_split_hz, degenerate, mode_angle_deg (null when degenerate, see
fem.results), bryan_factor, bryan_factor_first_order, omega_plus_rad_s,
omega_minus_rad_s, rotation_rate_rad_s}, "dofs", "provenance"}``.
"""
from __future__ import annotations

import argparse
import json
import sys

from gyrofem.fem.errors import GyrofemInputError, one_line


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("case", nargs="?", default=None, help="case file (TOML); default: the reference device")
    parser.add_argument("--n-modes", dest="n_modes", type=int, default=20, help="modes to compute (default 20)")
    parser.add_argument("--target-hz", dest="target_hz", type=float, default=None,
                        help="compute the modes nearest this frequency (default: the lowest)")
    parser.add_argument("--n", type=int, default=2, help="circumferential wave number of the pair (default 2)")
    parser.add_argument("--rotation-rate", dest="rotation_rate", type=float, default=None,
                        help="Ω [rad/s] for the rotating solve (default 1e-4 ω0)")
    parser.add_argument("--rotating-method", dest="rotating_method", default="projected",
                        choices=("projected", "shift-invert"), help="QEP solver (default projected)")
    parser.add_argument("--electrodes", default="short", choices=("short", "open"),
                        help="electrode nets short-circuited (default) or open")
    parser.add_argument("--vtu", default=None, help="write the mode shapes to this VTU file")
    parser.add_argument("--plot", default=None, help="write the pair's radial patterns to this PNG")
    parser.add_argument("--max-dofs", dest="max_dofs", type=int, default=None,
                        help="refuse meshes above this many DOFs (default: the case's [analysis] max_dofs, 400000)")
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def run(args: argparse.Namespace) -> int:
    from gyrofem.fem.outputs import write_mode_outputs
    from gyrofem.fem.solvers.modal import modal_analysis
    import numpy as np

    from gyrofem.api import build
    from gyrofem.fem.case import embedded_case, load_case
    from gyrofem.fem.solvers.modes import mode_table
    from gyrofem.fem.provenance import model_provenance, provenance

    if args.n_modes < 2:
        raise GyrofemInputError(f"--n-modes must be >= 2, got {args.n_modes}")
    if args.n < 1:
        raise GyrofemInputError(f"--n must be >= 1, got {args.n}")
    if args.target_hz is not None and not args.target_hz > 0:
        raise GyrofemInputError(f"--target-hz must be > 0, got {args.target_hz}")
    if args.rotation_rate is not None and not args.rotation_rate > 0:
        raise GyrofemInputError(f"--rotation-rate must be > 0, got {args.rotation_rate}")
    from gyrofem.fem import preflight
    preflight.no_clash(vtu=args.vtu, plot=args.plot)
    preflight.output_file(args.vtu, "--vtu")
    preflight.output_file(args.plot, "--plot")
    case_text = None
    if args.case is None:
        case = embedded_case()
    else:
        case = load_case(args.case)
        case_text = case.text
    dev = build(case, max_dofs=args.max_dofs)
    mesh, model = dev.mesh, dev.model
    modes, pair, pair_json, pair_note = modal_analysis(
        case, mesh, model, n_modes=args.n_modes, target_hz=args.target_hz, n=args.n,
        rotation_rate=args.rotation_rate, rotating_method=args.rotating_method, electrodes=args.electrodes)
    if pair is None:    # nothing written: an error, not a result
        raise GyrofemInputError(f"--n {args.n}: no n = {args.n} pair among the {args.n_modes} computed modes "
                                f"({one_line(pair_note)}); raise --n-modes or give --target-hz near the pair")
    prov = provenance(case_text=case_text, case_path=args.case, dofs=int(model.ndof), **model_provenance(model))
    write_mode_outputs(mesh, model, modes, pair, prov, f"{case.name}: n = {args.n} pair", args.vtu, args.plot)
    result = {"case": case.name, "dofs": int(model.ndof), "electrodes": args.electrodes,
              "modes": mode_table(modes), "pair": pair_json, "provenance": prov}
    if pair is None:
        result["pair_note"] = pair_note
    if args.json:
        print(json.dumps(result, default=float))
    else:
        from gyrofem.fem.results import angle_text
        for k, row in enumerate(result["modes"], start=1):
            print(f"mode {k:3d}  {row['frequency_hz']:12.3f} Hz  n = {row['n']:2d}  m = {row['m']}")
        if pair_json:
            f1, f2 = pair_json["frequencies_hz"]
            print(f"n = {args.n} pair (modes {pair_json['mode_numbers'][0]}, {pair_json['mode_numbers'][1]}): "
                  f"{f1:.3f} / {f2:.3f} Hz, split {pair_json['frequency_split_hz']:.4g} Hz, "
                  f"{angle_text(pair_json)}, Bryan factor {pair_json['bryan_factor']:.5f}")
    sys.stdout.flush()
    return 0 if np.all(np.isfinite(modes.frequencies_hz)) else 1
