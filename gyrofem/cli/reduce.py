"""``gyrofem reduce CASE.toml -o OUT [--format json|npz|mat|all]``: the two-mode reduced model,
written as ``OUT/reduced_model.<format>`` (OUT: a new or empty folder, ``--force`` replaces it
whole; the same ``-o FOLDER`` rule as ``gyrofem run``). ``gyrofem control OUT`` reads
``OUT/reduced_model.json``.

Chain: load_case → meshes.build → fem.assembly.assemble.assemble → fem.reduction.two_mode.two_mode → fem.reduction.export.write.
Electrical conditions: drive nets driven; sense nets open (``--sense voltage``, voltage amplifiers)
or on charge amplifiers (``--sense charge``), Loveday's dissertation's §6.3. Damping from the case: its quality
factor (modal, c_i = ω_i/Q) or its damping imperfection (tau_1, tau_2, axis).
Residual modes of the truncated modes' feed-through (``--residual-modes``, fem.reduction.two_mode.two_mode)
are written too (optional ``residual_modes`` block; the control analysis reads the two-mode gyro).
``--json`` prints one JSON object (generic-gyro parameters, electrode gains, residual-mode labels,
files written).
"""
from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("case", nargs="?", default=None, help="case file (default: the embedded reference device)")
    parser.add_argument("-o", "--output", default="reduced_model",
                        help="output folder, new or empty; files OUT/reduced_model.<format> (default: reduced_model)")
    parser.add_argument("--force", action="store_true", help="replace a non-empty output folder whole")
    parser.add_argument("--format", choices=("json", "npz", "mat", "all"), default="json",
                        help="file format (default json; all = json, npz and mat)")
    parser.add_argument("--max-dofs", dest="max_dofs", type=int, default=None,
                        help="refuse meshes above this many DOFs (default: [analysis] max_dofs, 400000)")
    parser.add_argument("--sense", choices=("voltage", "charge"), default="voltage",
                        help="sense nets open (voltage amplifiers) or on charge amplifiers")
    parser.add_argument("--target-hz", type=float, default=None, help="frequency near the n = 2 pair (default: search)")
    parser.add_argument("--modes", type=int, default=12, help="modes computed around the target to find the pair")
    parser.add_argument("--no-static-correction", action="store_true", help="omit the residual-flexibility term "
                        "(and the residual modes)")
    parser.add_argument("--residual-modes", type=int, default=16,
                        help="extra eigenpairs searched for residual modes of the truncated modes' feed-through "
                             "(0: none; see fem.reduction.two_mode.two_mode)")
    parser.add_argument("--json", action="store_true", help="print a JSON summary on stdout")


def build(case_path, max_dofs=None, analyses=("reduce",)):
    """(case, mesh, model) for a case file (None: the embedded default case); the case is checked
    against ``analyses`` and the DOF limit before meshing (fem.preflight)."""
    from gyrofem.api import build as build_device
    from gyrofem.fem.case import embedded_case, load_case

    dev = build_device(embedded_case() if case_path is None else load_case(case_path), max_dofs=max_dofs,
                       analyses=analyses)
    return dev.case, dev.mesh, dev.model


def reduce_case(case_path=None, sense="voltage", target_hz=None, nev=12, static_correction=True, residual_modes=16,
                max_dofs=None):
    """The ReducedModel of a case (with provenance), plus the case/mesh/model it came from."""
    from gyrofem.fem.damping import damping_spec
    from gyrofem.fem.provenance import mesh_sizes, model_provenance, provenance
    from gyrofem.fem.reduction.two_mode import sense_conditions, two_mode

    case, mesh, model = build(case_path, max_dofs)
    prov = provenance(case_text=getattr(case, "text", None) or None,
                      case_path=None if case_path is None else str(case_path),
                      dofs=int(model.ndof), mesh=mesh_sizes(mesh), **model_provenance(model))
    reduced = two_mode(model, sense_conditions(model, sense), target_hz=target_hz, damping=damping_spec(case),
                       nev=nev, static_correction=static_correction, residual_modes=residual_modes, provenance=prov)
    return reduced, (case, mesh, model)


def run(args: argparse.Namespace) -> int:
    import json
    import shutil
    import tempfile
    from pathlib import Path

    from gyrofem.fem import preflight
    from gyrofem.fem.errors import GyrofemInputError
    from gyrofem.fem.reduction.export import FORMATS, electrode_gains, write

    if args.residual_modes < 0:
        raise GyrofemInputError(f"--residual-modes must be >= 0, got {args.residual_modes}")
    if args.modes < 2:
        raise GyrofemInputError(f"--modes must be >= 2, got {args.modes}")
    if args.target_hz is not None and not args.target_hz > 0:
        raise GyrofemInputError(f"--target-hz must be > 0, got {args.target_hz}")
    out = preflight.output_folder(args.output, "-o/--output", args.force)
    reduced, _ = reduce_case(args.case, args.sense, args.target_hz, args.modes, not args.no_static_correction,
                             args.residual_modes, args.max_dofs)
    formats = FORMATS if args.format == "all" else (args.format,)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.gyrofem-", dir=out.parent))
    try:
        for f in formats:
            write(reduced, tmp / f"reduced_model.{f}", f)
        preflight.replace_folder(tmp, out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    written = [str(out / f"reduced_model.{f}") for f in formats]
    summary = {"generic_gyro": reduced.generic_gyro_parameters(), "electrode_gains": electrode_gains(reduced),
               "pair_frequencies_hz": reduced.meta.get("pair_frequencies_hz"),
               "residual_modes": list(reduced.residual_labels), "files": written}
    if args.json:
        print(json.dumps(summary))
    else:
        p = summary["generic_gyro"]
        from gyrofem.fem.results import angle_text, pair_angle_fields
        fields = pair_angle_fields(p["split_hz"], p["frequency_hz"], p["mode_angle_deg"])
        print(f"n = {p['n']} pair: {p['frequency_hz']:.3f} Hz, split {p['split_hz']:.4g} Hz, "
              f"{angle_text(fields)}, Bryan factor {p['bryan_factor']:.4f}, "
              f"tau {p['tau1_s']:.4g} s / {p['tau2_s']:.4g} s at {p['damping_angle_deg']:.2f} deg")
        if reduced.n_residual:
            print(f"residual modes ({reduced.n_residual}): " + "; ".join(reduced.residual_labels))
        print("written: " + ", ".join(written))
    return 0
