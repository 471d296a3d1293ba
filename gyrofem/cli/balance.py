"""``gyrofem balance CASE.toml -o OUT``: trim masses that null the n = 2 split (gyrofem.studies.balance),
or with ``--electrical`` the displacement/velocity-feedback gains between nets that do it
electronically (gyrofem.studies.springs).

Examples::

    gyrofem balance cases/point_mass.toml -o out/trim                      # 16 lip sites, 0.01 mg
    gyrofem balance case.toml -o out/trim --removal --resolution-mg 0.001 --harmonics 1,3
    gyrofem balance case.toml -o out/trim --removal point              # negative point masses (small splits)
    gyrofem balance case.toml -o out/trim --site-angles 0,30,60,90,120,150 --goal align
    gyrofem balance case.toml -o out/trim --measured meas.toml             # measured split + angle
    gyrofem balance cases/reference_vcg_16plates.toml -o out/springs --electrical

Writes OUT/trimmed.toml (the case with every trim site, re-verified by a fresh solve),
OUT/balance.json (settings, every iteration, the verification, provenance) and OUT/trim.png
(masses on the unrolled lip, split per iteration). ``--electrical`` writes OUT/balance.json and
OUT/springs.png. OUT must be empty or absent unless ``--force``.
"""
from __future__ import annotations

import argparse
import json


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("case", help="case file (TOML)")
    parser.add_argument("-o", "--output", required=True, help="output folder (must be empty unless --force)")
    parser.add_argument("--force", action="store_true", help="write into a non-empty output folder")
    parser.add_argument("--measured", default=None, help="measurement file (MEAS.toml): its [pair] split and "
                        "mode angle replace the model's in the first design step")
    parser.add_argument("--sites", type=int, default=16, help="equally spaced lip sites (default 16)")
    parser.add_argument("--first-deg", type=float, default=0.0, help="angle of the first site (default 0)")
    parser.add_argument("--site-angles", default=None, help="explicit lip site angles [deg], comma-separated")
    parser.add_argument("--resolution-mg", type=float, default=0.01, help="mass resolution [mg] (0: continuous)")
    parser.add_argument("--limit-mg", type=float, default=5.0, help="largest mass per site [mg] (default 5)")
    parser.add_argument("--removal", nargs="?", const="elements", default=None, choices=("elements", "point"),
                        help="remove mass instead of adding: 'elements' (default: material taken from the shell "
                             "elements at each site, the mass matrix stays definite) or 'point' (negative point "
                             "masses, ≈ 0.1 mg per site at most)")
    parser.add_argument("--goal", default="null", choices=("null", "align"),
                        help="null the split (default) or only align the axes with the electrodes")
    parser.add_argument("--harmonics", default="", help="also null these harmonics of the mass distribution: '1', '3' or '1,3'")
    parser.add_argument("--target-hz", type=float, default=1e-3, help="split to reach [Hz] (default 1e-3)")
    parser.add_argument("--max-resolves", type=int, default=3, help="FE re-solves at most (default 3)")
    parser.add_argument("--electrical", action="store_true", help="electronic balancing by feedback gains instead")
    parser.add_argument("--json", action="store_true", help="print the result as one JSON object")


_REMOVAL_MODELS = {
    "point": "negative point mass: kinetic energy only, the removed material's stiffness neglected (small removals)",
    "elements": "material taken uniformly from the shell elements at each site (M_F scaled by 1 - r/m_F, M stays "
                "positive definite for r < m_F; the removed material's stiffness neglected): fem.assembly.removal",
}


def _harmonics(text: str) -> tuple:
    from gyrofem.fem.errors import GyrofemInputError
    try:
        out = tuple(int(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise GyrofemInputError(f"--harmonics: expected '1', '3' or '1,3', got {text!r}") from None
    if any(h not in (1, 3) for h in out):
        raise GyrofemInputError(f"--harmonics: only 1 and 3 are supported, got {text!r}")
    return out


def _check(args):
    from gyrofem.fem.errors import GyrofemInputError
    if args.resolution_mg < 0:
        raise GyrofemInputError(f"--resolution-mg must be ≥ 0, got {args.resolution_mg:g}")
    if not args.limit_mg > 0:
        raise GyrofemInputError(f"--limit-mg must be > 0, got {args.limit_mg:g}")
    if not args.target_hz > 0:
        raise GyrofemInputError(f"--target-hz must be > 0, got {args.target_hz:g}")
    if args.max_resolves < 1:
        raise GyrofemInputError(f"--max-resolves must be ≥ 1, got {args.max_resolves}")
    if args.sites < 2:
        raise GyrofemInputError(f"--sites must be ≥ 2, got {args.sites}")


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    import numpy as np

    from gyrofem.fem.case import load_case
    from gyrofem.fem.errors import GyrofemInputError
    from gyrofem.fem.provenance import provenance
    from gyrofem.studies.outdir import Staging, check_output

    _check(args)
    harmonics = _harmonics(args.harmonics)
    out = check_output(args.output, args.force)
    case = load_case(args.case)
    measured = None
    if args.measured:
        from gyrofem.studies.measured import load_measurements
        meas = load_measurements(args.measured)
        if meas.split_hz is None or meas.mode_angle_deg is None:
            raise GyrofemInputError(f"{args.measured}: [pair] needs the split (frequencies_hz or split_hz) and "
                                    "mode_angle_deg for balancing")
        measured = (meas.split_hz, meas.mode_angle_deg)
    prov = provenance(case_text=case.text, case_path=args.case)
    prov.pop("case_text", None)
    if args.electrical:
        return _electrical(args, case, out, prov)
    from gyrofem.studies import balance as bal
    from gyrofem.studies.plots import plot_trim
    if args.site_angles:
        try:
            angles = [float(x) for x in args.site_angles.split(",") if x.strip()]
        except ValueError:
            raise GyrofemInputError(f"--site-angles: expected comma-separated degrees, got {args.site_angles!r}") from None
        sites = bal.sites_at(case, angles)
    else:
        sites = bal.lip_sites(case, args.sites, args.first_deg)
    result = bal.balance(case, sites=sites, resolution=args.resolution_mg * bal.MG, limit=args.limit_mg * bal.MG,
                         removal=args.removal, target_split_hz=args.target_hz, max_resolves=args.max_resolves,
                         goal=args.goal, harmonics=harmonics, measured_split=measured)
    with Staging(out) as tmp:
        (tmp / "trimmed.toml").write_text(result.trimmed_text + "\n", encoding="utf-8")
        check = bal.verify((tmp / "trimmed.toml").read_text(encoding="utf-8"), str(out / "trimmed.toml"),
                           target_hz=float(np.mean(result.before["frequencies_hz"])) if args.removal == "point" else None)
        if measured is not None:        # the fresh model solve + the measured offset = the device predicted
            check["device_split_hz_predicted"] = result.iterations[-1].get("device_split_hz")
        doc = {"case": case.name, "settings": result.settings,
               "sites_deg": [s.theta_deg for s in result.sites],
               "masses_mg": [float(m) / bal.MG for m in result.masses_kg],
               "total_mass_mg": float(sum(abs(m) for m in result.masses_kg)) / bal.MG,
               "before": result.before, "iterations": result.iterations,
               "fe_resolves": len(result.iterations) - 1, "converged": result.converged,
               "quantization_floor_hz": result.quantization_floor_hz,
               "verification": check, "removal_model": _REMOVAL_MODELS.get(args.removal),
               "measured_split": None if measured is None else {"split_hz": measured[0], "mode_angle_deg": measured[1]},
               "provenance": prov}
        (tmp / "balance.json").write_text(json.dumps(doc, indent=1, default=float) + "\n", encoding="utf-8")
        plot_trim(tmp / "trim.png", result, case, f"{case.name}: trim at {len(result.sites)} sites, "
                                                  f"split {result.before['split_hz']:.4g} → {check['split_hz']:.3g} Hz")
    if args.json:
        print(json.dumps(doc, default=float))
    else:
        for r in result.iterations:
            print(f"solve {r['iteration']}: split {r['split_hz']:.6g} Hz at {r['mode_angle_deg']:.3f} deg")
        print(f"trim: " + ", ".join(f"{m / bal.MG:.2f} mg at {s.theta_deg:g}°" for s, m in zip(result.sites, result.masses_kg) if m))
        print(f"fresh solve of {Path(out) / 'trimmed.toml'}: split {check['split_hz']:.4g} Hz"
              + ("" if result.converged else f" (target {args.target_hz:g} Hz not reached; quantization floor "
                                              f"{result.quantization_floor_hz:.3g} Hz at {args.resolution_mg:g} mg)"))
    return 0


def _electrical(args, case, out, prov) -> int:
    from gyrofem.studies.outdir import Staging
    from gyrofem.studies.springs import electrical_balance, plot_springs
    res = electrical_balance(case, target_split_hz=args.target_hz)
    with Staging(out) as tmp:
        doc = dict(res, case=case.name, provenance=prov)
        (tmp / "balance.json").write_text(json.dumps(doc, indent=1, default=float) + "\n", encoding="utf-8")
        plot_springs(tmp / "springs.png", res, case.name)
    if args.json:
        print(json.dumps(doc, default=float))
    else:
        print(f"open loop: split {res['open_loop']['split_hz']:.6g} Hz at {res['open_loop']['mode_angle_deg']:.3f} deg")
        for loop in res["loops"]:
            print(f"  {loop['sense']} → {loop['drive']}: g_d = {loop['displacement_gain']:+.6f}")
        print(f"closed loop: split {res['closed_loop']['split_hz']:.4g} Hz")
    return 0
