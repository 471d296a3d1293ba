"""Write/read a ResonatorMesh: ``<stem>.vtu`` (meshio, opens in ParaView) + ``<stem>.json``.

VTU content: points = shell mid-surface points, then every solid's points; point data
``shell_top``, ``shell_bottom`` (shell nodes; the solid points repeat their position); cell blocks
in this order: shell quad9 elements, each solid's hexahedron27 elements, each face set (quad9),
each shell edge set (line3). Cell data: ``block`` (index into the JSON block list),
``tag_<name>`` (1 on the shell elements carrying that element tag), ``face_<name>`` (1 on the
face cells of that face set, e.g. ``face_electrode_outer``, ``face_clamp``), ``part`` (0 = shell,
k = k-th solid), ``poling`` (3 components on piezoelectric elements, else 0).
The JSON sidecar holds what VTU has no place for (node sets, ties, point masses, materials,
block names, meta) and the provenance. ``read_mesh`` rebuilds an identical ResonatorMesh.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from gyrofem.meshes.types import FootTie, PointMass, ResonatorMesh, ShellMesh, SolidPart, TieSet


def _jsonable(value):
    if isinstance(value, np.ndarray):
        return {"__array__": value.tolist(), "dtype": str(value.dtype)}
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.floating,)):
        return float(value)
    return value


def _unjson(value):
    if isinstance(value, dict):
        if "__array__" in value:
            return np.array(value["__array__"], dtype=value["dtype"])
        return {k: _unjson(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_unjson(v) for v in value]
    return value


def write_mesh(mesh: ResonatorMesh, path, provenance: dict | None = None) -> tuple:
    """Write ``path`` (.vtu) and its sidecar (.json); returns both paths."""
    import meshio
    path = Path(path).with_suffix(".vtu")
    path.parent.mkdir(parents=True, exist_ok=True)
    shell = mesh.shell
    offsets, points = [0], [shell.mid]
    for part in mesh.solids:
        offsets.append(offsets[-1] + len(points[-1]))
        points.append(part.points)
    n_pts = sum(len(p) for p in points)
    top = np.zeros((n_pts, 3))
    bottom = np.zeros((n_pts, 3))
    top[: len(shell.top)] = shell.top
    bottom[: len(shell.bottom)] = shell.bottom
    for k, part in enumerate(mesh.solids, start=1):
        top[offsets[k]: offsets[k] + len(part.points)] = part.points
        bottom[offsets[k]: offsets[k] + len(part.points)] = part.points
    blocks = [("shell", "elements", "quad9", shell.elements, 0)]
    for k, part in enumerate(mesh.solids, start=1):
        blocks.append((part.name, "elements", "hexahedron27", part.elements + offsets[k], k))
    for k, part in enumerate(mesh.solids, start=1):
        for name, faces in part.face_sets.items():
            blocks.append((part.name, f"face:{name}", "quad9", faces + offsets[k], k))
    for name, edges in shell.edge_sets.items():
        blocks.append(("shell", f"edge:{name}", "line3", edges, 0))
    cells = [(ctype, conn.astype(np.int64)) for _, _, ctype, conn, _ in blocks]
    cell_data = {"block": [np.full(len(c[1]), i, dtype=np.int64) for i, c in enumerate(cells)],
                 "part": [np.full(len(b[3]), b[4], dtype=np.int64) for b in blocks]}
    for tag, idx in shell.element_tags.items():
        arrays = [np.zeros(len(c[1]), dtype=np.int64) for c in cells]
        arrays[0][idx] = 1
        cell_data[f"tag_{tag}"] = arrays
    for kind in sorted({b[1] for b in blocks if b[1].startswith("face:")}):
        arrays = [np.full(len(c[1]), 1 if blocks[i][1] == kind else 0, dtype=np.int64) for i, c in enumerate(cells)]
        cell_data[f"face_{kind[5:]}"] = arrays
    poling = [np.zeros((len(c[1]), 3)) for c in cells]
    for i, (pname, kind, _, _, k) in enumerate(blocks):
        if kind == "elements" and k > 0 and mesh.solids[k - 1].poling is not None:
            poling[i] = np.asarray(mesh.solids[k - 1].poling, dtype=float)
    cell_data["poling"] = poling
    meshio.write(path, meshio.Mesh(np.concatenate(points), cells,
                                   point_data={"shell_top": top, "shell_bottom": bottom},
                                   cell_data=cell_data), binary=True)
    side = {
        "format": "gyrofem-mesh", "version": 1,
        "blocks": [[b[0], b[1]] for b in blocks],
        "point_offsets": offsets,
        "shell": {"n_nodes": len(shell.top), "material": shell.material, "node_sets": shell.node_sets,
                  "element_tags": list(shell.element_tags)},
        "solids": [{"name": p.name, "material": p.material, "n_points": len(p.points),
                    "piezo": p.poling is not None, "node_sets": p.node_sets} for p in mesh.solids],
        "ties": [{"name": t.name, "solid_part": t.solid_part, "solid_nodes": t.solid_nodes,
                  "shell_nodes": t.shell_nodes, "zeta": t.zeta, "coupling": t.coupling} for t in mesh.ties],
        "foot_ties": [{"name": t.name, "solid_part": t.solid_part, "ring_nodes": t.ring_nodes,
                       "line_theta": t.line_theta, "line_thickness": t.line_thickness, "faces": t.faces,
                       "shell_nodes": t.shell_nodes, "dependent_part": t.dependent_part,
                       "dependent_nodes": (np.zeros(0, np.int64) if t.dependent_nodes is None else t.dependent_nodes)}
                      for t in mesh.foot_ties],
        "point_masses": [{"mass": p.mass, "shell_node": p.shell_node, "zeta": p.zeta, "removal": p.removal}
                         for p in mesh.point_masses],
        "meta": mesh.meta,
        "provenance": provenance or {},
    }
    json_path = path.with_suffix(".json")
    json_path.write_text(json.dumps(_jsonable(side)))
    return path, json_path


def read_mesh(path) -> ResonatorMesh:
    """Read a mesh written by :func:`write_mesh` (give the .vtu or the .json path)."""
    import meshio
    path = Path(path)
    side = _unjson(json.loads(path.with_suffix(".json").read_text()))
    m = meshio.read(path.with_suffix(".vtu"))
    blocks = side["blocks"]
    offsets = side["point_offsets"]
    # meshio may merge consecutive blocks of one cell type: split them again by "block"
    conns = [None] * len(blocks)
    poling_blocks = [None] * len(blocks)
    for c, ids, pol in zip(m.cells, m.cell_data["block"], m.cell_data["poling"]):
        ids = np.asarray(ids).ravel()
        for b in np.unique(ids):
            conns[int(b)] = np.asarray(c.data, dtype=np.int64)[ids == b]
            poling_blocks[int(b)] = np.asarray(pol)[ids == b]
    tag_arrays = {k[4:]: np.concatenate([np.asarray(a).ravel() for a in v]) for k, v in m.cell_data.items()
                  if k.startswith("tag_")}
    n_shell = side["shell"]["n_nodes"]
    top = np.asarray(m.point_data["shell_top"])[:n_shell]
    bottom = np.asarray(m.point_data["shell_bottom"])[:n_shell]
    n_shell_el = len(conns[0])
    tags = {name: np.flatnonzero(tag_arrays[name][:n_shell_el]) for name in side["shell"]["element_tags"]}
    edge_sets = {kind.split(":", 1)[1]: conns[i] for i, (owner, kind) in enumerate(blocks)
                 if owner == "shell" and kind.startswith("edge:")}
    shell = ShellMesh(top=top, bottom=bottom, elements=conns[0], element_tags=tags,
                      node_sets={k: np.asarray(v, dtype=np.int64) for k, v in side["shell"]["node_sets"].items()},
                      edge_sets=edge_sets, material=side["shell"]["material"])
    solids = []
    pts = np.asarray(m.points)
    for k, info in enumerate(side["solids"], start=1):
        o = offsets[k]
        el_block = next(i for i, (owner, kind) in enumerate(blocks) if owner == info["name"] and kind == "elements")
        faces = {kind.split(":", 1)[1]: conns[i] - o for i, (owner, kind) in enumerate(blocks)
                 if owner == info["name"] and kind.startswith("face:")}
        poling = poling_blocks[el_block] if info["piezo"] else None
        solids.append(SolidPart(name=info["name"], points=pts[o:o + info["n_points"]], elements=conns[el_block] - o,
                                material=info["material"], poling=poling, face_sets=faces,
                                node_sets={k2: np.asarray(v, dtype=np.int64) for k2, v in info["node_sets"].items()}))
    ties = tuple(TieSet(t["name"], t["solid_part"], np.asarray(t["solid_nodes"]), np.asarray(t["shell_nodes"]),
                        np.asarray(t["zeta"], dtype=float), str(t.get("coupling", "rigid"))) for t in side["ties"])
    masses = tuple(PointMass(p["mass"], p["shell_node"], p["zeta"], p.get("removal", "point"))
                   for p in side["point_masses"])
    foot_ties = tuple(FootTie(t["name"], t["solid_part"], np.asarray(t["ring_nodes"], dtype=np.int64).reshape(len(t["line_theta"]), -1),
                              np.asarray(t["line_theta"], dtype=float), np.asarray(t["line_thickness"], dtype=float),
                              np.asarray(t["faces"], dtype=np.int64).reshape(-1, 9),
                              np.asarray(t["shell_nodes"], dtype=np.int64), str(t.get("dependent_part", "")),
                              (np.asarray(t["dependent_nodes"], dtype=np.int64) if t.get("dependent_part") else None))
                      for t in side.get("foot_ties", ()))
    return ResonatorMesh(shell=shell, solids=tuple(solids), ties=ties, point_masses=masses, foot_ties=foot_ties,
                         meta=side["meta"])
