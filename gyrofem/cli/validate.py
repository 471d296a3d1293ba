"""``gyrofem validate``: the FE model against exact and published solutions.

Examples::

    gyrofem validate flugge --L-over-a 1.14 --h-over-a 0.05 --n 2 --m 1 --ends clamped-free --json
    gyrofem validate flugge --L-over-a 1 --h-over-a 0.1 --ends springs-free \\
        --springs-0 k_u=1,k_v=inf,k_w=inf,k_rot=inf --nondimensional --kirchhoff-limit --json
    gyrofem validate table31 --json          # Loveday's dissertation's Table 3.1 rows
    gyrofem validate scordelis-lo --mesh 16 16 --json    # static shell benchmarks (below)
    gyrofem validate pinched-hemisphere --json
    gyrofem validate pinched-cylinder --json

``flugge`` builds the plain steel cylinder (``meshes.plain_cylinder``, default converged mesh
``validation.shell_cylinder.default_mesh``: ≥ 8 elements per circumferential wave, ≥ 10 per radius
axially), solves it with the FE shell (shift-invert Lanczos, rotating pair by the projected
QEP) and the same problem with ``validation/flugge.py``, and prints
``{"fe": {frequency_factor, bryan_factor, dofs, ...}, "exact": {...}, "relative_error": {...}}``.
Same geometry/end vocabulary as ``gyrofem flugge``. ``--kirchhoff-limit`` uses the element's
Kirchhoff-Love limit (transverse shear ×1000, rotary inertia ×1e-6): Flügge's own assumptions;
the default physical element includes shear deformation and rotary inertia (thick-wall physics,
closer to 3-D elasticity).

Static shell benchmarks (``validation/shell_benchmarks.py``, references in
``validation/references.py``): ``scordelis-lo`` (MacNeal & Harder's roof, full panel N_CIRC ×
N_AXIAL, default 16 × 16; vertical displacement at the free-edge midpoint vs 0.3024),
``pinched-hemisphere`` (18° hole, quarter model N_CIRC × N_CIRC, default 16; radial displacement
under the load vs 0.094), ``pinched-cylinder`` (end diaphragms, N_CIRC × N_AXIAL with N_AXIAL
even, default 32 × 16; vs 1.8248e-5). JSON: ``{"benchmark", "fe": {displacement, dofs, ...},
"reference": {displacement, source, rtol}, "relative_error", "element", "provenance"}``.
``--kirchhoff-limit`` applies to the roof and the hemisphere (transverse shear × 1000).
"""
from __future__ import annotations

import argparse
import json
import sys

KIRCHHOFF_LIMIT = {"shear_factor": 1e3 * 5 / 6, "rotary_inertia": 1e-6}

#: static benchmark -> (reference name in validation.references, default mesh)
STATIC_BENCHMARKS = {"scordelis-lo": ("SCORDELIS_LO_ROOF", (16, 16)),
                     "pinched-hemisphere": ("PINCHED_HEMISPHERE", (16, 16)),
                     "pinched-cylinder": ("PINCHED_CYLINDER", (32, 16))}


def _static_setup(args):
    """(N_CIRC, N_AXIAL, shear factor) of a static benchmark run, input checked."""
    from gyrofem.fem.errors import GyrofemInputError

    nc, na = tuple(args.mesh) if args.mesh else STATIC_BENCHMARKS[args.what][1]
    if args.what == "pinched-hemisphere" and na != nc:
        raise GyrofemInputError(f"--mesh {nc} {na}: the pinched hemisphere uses n x n elements (give equal numbers)")
    if args.what == "pinched-cylinder":
        if args.kirchhoff_limit:
            raise GyrofemInputError("--kirchhoff-limit: not available for the pinched cylinder")
        if na % 2:
            raise GyrofemInputError(f"--mesh {nc} {na}: the pinched cylinder needs an even N_AXIAL (a node ring at mid-length)")
    return nc, na, (KIRCHHOFF_LIMIT["shear_factor"] if args.kirchhoff_limit else None)


def _static(args, element: str, nc: int, na: int, kappa) -> dict:
    from gyrofem.validation import references, shell_benchmarks

    ref_name = STATIC_BENCHMARKS[args.what][0]
    if args.what == "scordelis-lo":
        fe = shell_benchmarks.scordelis_lo_roof(nc, na, shear_factor=kappa)
    elif args.what == "pinched-hemisphere":
        fe = shell_benchmarks.pinched_hemisphere(nc, shear_factor=kappa)
    else:
        fe = shell_benchmarks.pinched_cylinder(nc, na)
    ref = getattr(references, ref_name)
    reference = {"displacement": ref["displacement"], "rtol": ref["rtol"],
                 "source": ref.get("source", f"validation/references.py {ref_name}")}
    if "displacement_kirchhoff_love" in ref:
        reference["displacement_kirchhoff_love"] = ref["displacement_kirchhoff_love"]
    return {"benchmark": args.what, "fe": fe, "reference": reference,
            "relative_error": fe["displacement"] / ref["displacement"] - 1.0, "element": element}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from gyrofem.cli.flugge import add_geometry_arguments

    parser.add_argument("what", choices=("flugge", "table31") + tuple(STATIC_BENCHMARKS),
                        help="flugge: one case; table31: the dissertation's Table 3.1; "
                             "scordelis-lo / pinched-hemisphere / pinched-cylinder: static shell benchmarks")
    add_geometry_arguments(parser)
    parser.add_argument("--mesh", nargs=2, type=int, metavar=("N_CIRC", "N_AXIAL"), default=None,
                        help="FE elements around and along (default: converged default mesh)")
    parser.add_argument("--kirchhoff-limit", dest="kirchhoff_limit", action="store_true",
                        help="use the element's Kirchhoff-Love limit (Flügge's assumptions)")
    parser.add_argument("--rotating-method", dest="rotating_method", default="projected",
                        choices=("projected", "shift-invert"), help="QEP solver (default projected)")


def _one(problem, args) -> dict:
    from gyrofem.fem.elements.shell import ShellMaterial
    from gyrofem.validation.shell_cylinder import compare_with_flugge

    E = problem.youngs_modulus or 210e9
    rho = problem.density or 7850.0
    radius = problem.radius or 1.0
    return compare_with_flugge(problem.L_over_a, problem.h_over_a, problem.n, problem.m, problem.ends,
                               mesh=tuple(args.mesh) if args.mesh else None,
                               material=ShellMaterial(E, problem.nu, rho), radius=radius,
                               rotating_method=args.rotating_method,
                               shell_options=KIRCHHOFF_LIMIT if args.kirchhoff_limit else None)


def run(args: argparse.Namespace) -> int:
    from gyrofem.fem.progress import stage
    from gyrofem.fem.provenance import provenance
    from gyrofem.cli.flugge import end_json, problem_from_args

    from gyrofem.fem.errors import GyrofemInputError

    if args.mesh is not None and (args.mesh[0] < 4 or args.mesh[1] < 1):
        raise GyrofemInputError(f"--mesh {args.mesh[0]} {args.mesh[1]}: need >= 4 elements around and >= 1 along")
    element = "kirchhoff-limit" if args.kirchhoff_limit else (
        "physical (Reissner-Mindlin, kappa 5/6)" if args.what in STATIC_BENCHMARKS
        else "physical (Reissner-Mindlin, kappa 5/6, rotary inertia)")
    if args.what == "flugge":
        problem = problem_from_args(args)
        with stage(f"FE shell vs exact Flügge: L/a {problem.L_over_a}, h/a {problem.h_over_a}, n {problem.n}"):
            result = _one(problem, args)
        result.update({"L_over_a": problem.L_over_a, "h_over_a": problem.h_over_a, "n": problem.n,
                       "m": problem.m, "nu": problem.nu, "ends": [end_json(e) for e in problem.ends],
                       "element": element})
    elif args.what in STATIC_BENCHMARKS:
        setup = _static_setup(args)
        with stage(f"static shell benchmark {args.what}"):
            result = _static(args, element, *setup)
    else:
        from argparse import Namespace

        from gyrofem.validation.references import FLUGGE_TABLE_3_1
        rows = []
        for L, h, n, m, ends, printed, literature in FLUGGE_TABLE_3_1:
            problem = problem_from_args(Namespace(**{**vars(args), "L_over_a": L, "h_over_a": h, "n": n, "m": m,
                                                     "ends": "-".join(ends), "springs_0": None, "springs_L": None}))
            with stage(f"Table 3.1 row L/a {L}, h/a {h}, n {n}, {ends[0]}-{ends[1]}"):
                r = _one(problem, args)
            rows.append({"L_over_a": L, "h_over_a": h, "n": n, "m": m, "ends": list(ends),
                         "dissertation_flugge": printed, "literature": literature, **r})
        result = {"table31": rows, "element": element}
    result["provenance"] = provenance()
    if args.json:
        print(json.dumps(result, default=float))
    elif args.what == "flugge":
        fe, ex, err = result["fe"], result["exact"], result["relative_error"]
        print(f"FE    ({fe['dofs']} DOFs): Delta = {fe['frequency_factor']:.6f}, Bryan factor = {fe['bryan_factor']:.6f}")
        print(f"exact Flügge       : Delta = {ex['frequency_factor']:.6f}, Bryan factor = {ex['bryan_factor']:.6f}")
        print(f"relative error     : {100 * err['frequency_factor']:+.3f} %, {100 * err['bryan_factor']:+.3f} %")
    elif args.what in STATIC_BENCHMARKS:
        fe, ref = result["fe"], result["reference"]
        print(f"{args.what} ({fe['dofs']} DOFs): displacement {fe['displacement']:.6g}, reference {ref['displacement']:.6g}"
              f" ({ref['source']}), relative error {100 * result['relative_error']:+.3f} %")
    else:
        print(f"{'L/a':>5} {'h/a':>5} {'n':>2} {'ends':<36} {'diss.':>6} {'lit.':>6} {'exact':>8} {'FE':>8} {'err %':>7}")
        for r in result["table31"]:
            print(f"{r['L_over_a']:5.2f} {r['h_over_a']:5.2f} {r['n']:2d} {'-'.join(r['ends']):<36} {r['dissertation_flugge']:6.3f} "
                  f"{r['literature']:6.3f} {r['exact']['frequency_factor']:8.5f} {r['fe']['frequency_factor']:8.5f} "
                  f"{100 * r['relative_error']['frequency_factor']:+7.3f}")
    sys.stdout.flush()
    return 0
