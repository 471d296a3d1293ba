"""``gyrofem mesh CASE.toml -o OUT/ [--json]``: build the mesh of a case, check it, write
``OUT/<case>.vtu`` (+ ``.json`` sidecar, see meshes/io.py) and ``OUT/<case>_preview.png``.
``--json`` prints one JSON object: nodes, elements and DOFs per part, masses, checks, files.
DOF count convention (before tie elimination): shell 5 per node (3 translations + 2 director
rotations), elastic solid 3 per node, piezoelectric solid 4 per node (+ electric potential)."""
from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("case", help="case file (TOML)")
    parser.add_argument("-o", "--output", default=None,
                        help="output folder, new or empty (default: the case's analysis.output)")
    parser.add_argument("--force", action="store_true", help="replace a non-empty output folder whole")
    parser.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    parser.add_argument("--no-preview", action="store_true", help="skip the PNG preview")


def summary(mesh, case) -> dict:
    """Counts, DOFs, masses and check results of a mesh."""
    from gyrofem.meshes.checks import check_mesh, masses
    checks = check_mesh(mesh, case)
    parts = {"wall": {"nodes": int(len(mesh.shell.top)), "elements": int(len(mesh.shell.elements)),
                      "element_type": "quad9 shell", "dofs": 5 * int(len(mesh.shell.top))}}
    for p in mesh.solids:
        per = 4 if p.poling is not None else 3
        parts[p.name] = {"nodes": int(len(p.points)), "elements": int(len(p.elements)),
                         "element_type": "hexahedron27", "dofs": per * int(len(p.points))}
    return {
        "case": case.name,
        "parts": parts,
        "total": {k: int(sum(v[k] for v in parts.values())) for k in ("nodes", "elements", "dofs")},
        "masses_kg": masses(mesh, case),
        "checks": {"watertight": all(s["watertight"] for s in checks["solids"].values()),
                   "min_jacobian_positive": checks["shell_min_jacobian"] > 0
                   and all(s["min_jacobian"] > 0 for s in checks["solids"].values()),
                   "tie_gap_m": checks["tie_gap"]},
        "ties": {t.name: int(len(t.solid_nodes)) for t in mesh.ties},
        "foot_ties": {t.name: {"foot_nodes": int(len(t.shell_nodes)), "base_lines": int(len(t.ring_nodes)),
                               **({"stub_nodes": int(len(t.dependent_nodes)), "stub_part": t.dependent_part}
                                  if t.dependent_part else {})}
                      for t in mesh.foot_ties},
        "point_masses": len(mesh.point_masses),
    }


def run(args: argparse.Namespace) -> int:
    import json
    from pathlib import Path

    from gyrofem.fem.case import load_case
    from gyrofem.fem.progress import stage
    from gyrofem.fem.provenance import provenance
    from gyrofem import meshes
    from gyrofem.meshes.io import write_mesh

    import shutil
    import tempfile

    from gyrofem.fem import preflight
    case = load_case(args.case)
    final = preflight.output_folder(args.output if args.output is not None else case.analysis.output,
                                    "-o/--output", args.force)
    preflight.check_size(case)
    with stage(f"meshing {case.name}"):
        mesh = meshes.build(case)
    info = summary(mesh, case)
    final.parent.mkdir(parents=True, exist_ok=True)
    out = Path(tempfile.mkdtemp(prefix=f".{final.name}.gyrofem-", dir=final.parent))
    try:
        with stage(f"writing {final}"):
            write_mesh(mesh, out / f"{case.name}.vtu", provenance(case.text, case.source, mesh=info["total"]))
            names = sorted(p.name for p in out.iterdir())
            if not args.no_preview:
                from gyrofem.meshes.preview import write_preview
                write_preview(mesh, case, out / f"{case.name}_preview.png")
                names.append(f"{case.name}_preview.png")
            preflight.replace_folder(out, final)
    finally:
        shutil.rmtree(out, ignore_errors=True)
    files = [str(final / n) for n in names]
    info["files"] = files
    if args.json:
        print(json.dumps(info))
    else:
        t = info["total"]
        print(f"{case.name}: {t['nodes']} nodes, {t['elements']} elements, {t['dofs']} DOFs; "
              f"mass {info['masses_kg']['total'] * 1e3:.4f} g; wrote {', '.join(files)}")
    return 0
