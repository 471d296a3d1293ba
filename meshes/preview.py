"""PNG preview of a mesh: the unrolled wall (θ in degrees across, z in mm up) with every shell
element edge, flats (blue) and ceramic footprints (red, as bonded, including misplacement and
rotation) outlined, and point masses marked. Plot module: matplotlib with the Agg backend."""
from __future__ import annotations

import numpy as np


def _unrolled(mesh):
    mid = mesh.shell.mid
    theta = np.degrees(np.mod(np.arctan2(mid[:, 1], mid[:, 0]), 2 * np.pi))
    return theta, mid[:, 2] * 1e3


def write_preview(mesh, case, path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection, PolyCollection

    from gyrofem.meshes.layout import build_patches

    theta, z = _unrolled(mesh)
    el = mesh.shell.elements
    ring = el[:, [0, 4, 1, 5, 2, 6, 3, 7, 0]]
    T, Z = theta[ring], z[ring]
    wrap = (T.max(axis=1) - T.min(axis=1)) > 180.0
    T[wrap] = np.where(T[wrap] < 180.0, T[wrap] + 360.0, T[wrap])
    fig, ax = plt.subplots(figsize=(14, 4.5))
    under = np.zeros(len(el), dtype=bool)
    for name, idx in mesh.shell.element_tags.items():
        if name.startswith("under_ceramic_"):
            under[idx] = True
    patches = build_patches(case)
    for shift in (-360.0, 0.0, 360.0):      # periodic copies, clipped to [0, 360]
        ax.add_collection(PolyCollection(np.stack([T[under] + shift, Z[under]], axis=-1), facecolors="#f6c8c8",
                                         edgecolors="none"))
        ax.add_collection(LineCollection(np.stack([T + shift, Z], axis=-1), colors="0.55", linewidths=0.35))
        for p in patches:
            if p.plane_distance is not None:
                t0, t1 = np.degrees(p.theta_range) + shift
                ax.plot([t0, t1, t1, t0, t0], np.array([p.z_min, p.z_min, p.z_max, p.z_max, p.z_min]) * 1e3,
                        color="tab:blue", lw=1.2)
            if p.ceramic is not None:
                c = np.array(p.corners + (p.corners[0],))
                tc = np.degrees(p.theta_of(c[:, 0])) + shift
                ax.plot(tc, c[:, 1] * 1e3, color="tab:red", lw=1.2)
                if 0.0 <= tc.mean() < 360.0:
                    ax.text(tc.mean(), c[:, 1].max() * 1e3 + 0.15, str(p.ceramic.index), ha="center", fontsize=8,
                            color="tab:red")
    for pm in mesh.point_masses:
        ax.plot(theta[pm.shell_node], z[pm.shell_node], "k*", ms=9)
    ax.set_xlim(0.0, 360.0)
    ax.set_ylim(z.min() - 0.3, z.max() + 0.6)
    ax.set_xlabel("θ [deg] (from x, counter-clockwise seen from the lip)")
    ax.set_ylabel("z [mm] (base 0, lip L)")
    ax.set_title(f"{case.name}: unrolled wall, {len(el)} quad9 shell elements; flats blue, ceramics red")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
