"""Checks made before the expensive work (meshing, assembly, the superelement generation pass).

Everything that can be decided from the case and the command-line options is checked here, so a
bad input is one line and exit code 2 in about a second instead of after minutes of work:

* :func:`check_wiring` — the nets the requested analyses need exist and couple to the n-pattern
  pair (the two-mode reduction needs a primary and a secondary net whose n-pattern coupling
  vectors are not parallel; the harmonic sweep needs at least one net);
* :func:`estimate_dofs` / :func:`check_size` — a lower bound of the mesh's DOF count from the
  ``[mesh]`` densities (refused above ``max_dofs`` before meshing), then the exact count of the
  built mesh (refused before assembly), with a peak-memory estimate in the message;
* :func:`output_folder`, :func:`output_file` — output paths writable, not clashing with an
  existing file, a non-empty folder refused unless ``force``;
* :func:`plausibility` — warnings (not errors) for inputs outside the range where the results
  mean what they say.

Coupling of a net to the n-pattern pair (cylinder θ convention of fem/__init__.py): a thin plate
at θ_k on a mode w = cos n(θ − φ) produces a charge ∝ p_k cos n(θ_k − φ) (p_k = ±1 its poling),
so the net's coupling to the pair (cos nθ, sin nθ) is the 2-vector
b = Σ_k p_k (cos nθ_k, sin nθ_k). The frame quality is the reduction's own criterion
(fem.reduction.two_mode._pair_score): with A = Σ_primary b̂b̂ᵀ − Σ_secondary b̂b̂ᵀ, q = (λmax − λmin)/#nets,
1 for the 8-plate layout (primary nets see cos 2θ, secondary sin 2θ), 0 when every net sees the
same pattern (no frame, no two-mode model).
"""
from __future__ import annotations

import math
import os
from pathlib import Path

from gyrofem.fem.errors import GyrofemInputError

#: default limit of the mesh DOF count (before ties and condensation); raise it with
#: ``[analysis] max_dofs`` or ``--max-dofs``. The reference device has 225 331 mesh DOFs.
DEFAULT_MAX_DOFS = 400_000
#: peak memory per mesh DOF of the direct solves [bytes]: measured 3.1 GB for the reference device
#: with the full solid base (69k DOFs, 2 cores); an estimate for the message, not a limit
BYTES_PER_DOF = 45.0e3
#: frame quality below which the primary and secondary nets do not define the pair's frame
MIN_FRAME_QUALITY = 0.1
#: analyses that need the two-mode reduction (a primary and a secondary net)
TWO_MODE_ANALYSES = ("reduce", "export", "control")


def _fail(case, path: tuple, message: str):
    from gyrofem.fem.case import fail_at
    fail_at(case, path, message)


def net_pattern(case, net, n: int = 2) -> tuple[float, float]:
    """b = Σ_k p_k (cos nθ_k, sin nθ_k) of ``net``'s members (as placed, misplacement included)."""
    by_index = {c.index: c for c in case.ceramics}
    bx = by = 0.0
    for m in net.members:
        c = by_index[m]
        th = c.theta + c.dtheta
        bx += c.poling * math.cos(n * th)
        by += c.poling * math.sin(n * th)
    return bx, by


def frame_quality(case, n: int = 2) -> float:
    """(λmax − λmin)/#nets of A = Σ_primary b̂b̂ᵀ − Σ_secondary b̂b̂ᵀ (module docstring)."""
    import numpy as np
    A = np.zeros((2, 2))
    count = 0
    for net in case.nets:
        sign = 1.0 if net.role.startswith("primary") else -1.0 if net.role.startswith("secondary") else 0.0
        if not sign:
            continue
        b = np.array(net_pattern(case, net, n))
        count += 1
        if np.linalg.norm(b) > 1e-9:
            A += sign * np.outer(b, b) / (b @ b)
    lam = np.linalg.eigvalsh(A)
    return float((lam[-1] - lam[0]) / max(count, 1))


def check_wiring(case, analyses, n: int = 2) -> None:
    """One-line error when the nets cannot serve ``analyses`` (names from [analysis] run)."""
    wanted = set(analyses)
    ncer = len(case.ceramics)
    if "harmonic" in wanted and not case.nets:
        _fail(case, ("ceramics", "count"), "the harmonic analysis drives an electrode net, but the case has no "
                                           "ceramics: remove \"harmonic\" from analysis.run or add ceramics")
    if not wanted & set(TWO_MODE_ANALYSES):
        return
    needs = f"analysis.run asks for {', '.join(sorted(wanted & set(TWO_MODE_ANALYSES)))}"
    if not case.nets:
        _fail(case, ("analysis", "run"), f"{needs}, which needs electrode nets, but the case has no ceramics")
    has_nets_table = any(k[:1] == ("nets",) for k in _lines(case))
    roles = {net.role for net in case.nets}
    primary = [r for r in roles if r.startswith("primary")]
    secondary = [r for r in roles if r.startswith("secondary")]
    if not primary or not secondary:
        missing = " and ".join(w for w, have in (("a primary", primary), ("a secondary", secondary)) if not have)
        if has_nets_table:
            _fail(case, ("nets",), f"{needs}, which needs {missing} net (role primary_drive/primary_sense and "
                                   "secondary_drive/secondary_sense) to define the pair's electrode frame")
        _fail(case, ("ceramics", "count"), f"ceramics.count = {ncer} gets the default nets "
              f"({', '.join(net.name for net in case.nets)}, role \"none\"), but {needs}, which needs {missing} "
              "net: add [nets.NAME] tables with members and roles")
    for net in case.nets:
        if net.role.startswith(("primary", "secondary")):
            bx, by = net_pattern(case, net, n)
            if math.hypot(bx, by) < 1e-6 * len(net.members):
                _fail(case, ("nets", net.name, "members"),
                      f"net '{net.name}' (ceramics {list(net.members)}): its plates' n = {n} couplings cancel "
                      f"(Σ p·exp(i{n}θ) = 0), so it neither drives nor senses the n = {n} pair")
    q = frame_quality(case, n)
    if q < MIN_FRAME_QUALITY:
        _fail(case, ("nets",), f"the primary and secondary nets see the same n = {n} pattern (frame quality "
                               f"{q:.3f} < {MIN_FRAME_QUALITY}): their plates must sit 90°/n apart in the pattern, "
                               "as in the 8-plate layout (primary 0°/90°, secondary 45°/135°)")


def _lines(case) -> dict:
    from gyrofem.fem.case import _key_lines
    return _key_lines(case.text or "")


# ------------------------------------------------------------------------------------------ size
def estimate_dofs(case) -> int:
    """Lower bound of the mesh DOF count from the case's ``[mesh]`` densities (no meshing).

    Wall: quad9 shell, (2 N_θ)(2 N_z + 1) nodes × 5 DOFs; base disk (hex27):
    (2 N_θ)(2 n_radial + 1)(2 (n_disk + n_stem) + 1) nodes × 3 on the wall's θ lattice; each plate
    at least (2 p + 1)²·(2 t + 1) nodes × 4 (p = patch_elements, t = ceramic_thickness_elements).
    Refinement at flats, plates and point masses only adds nodes, so this never exceeds the
    mesh's count (reference device: 147 040 estimated, 225 331 meshed)."""
    m = case.mesh
    nt, nz = int(m.n_circumferential), int(m.n_axial)
    dofs = 5 * (2 * nt) * (2 * nz + 1)
    if case.base is not None:
        dofs += 3 * (2 * nt) * (2 * m.base_radial_elements + 1) * (2 * (m.disk_axial_elements + m.stem_axial_elements) + 1)
    dofs += len(case.ceramics) * 4 * (2 * m.patch_elements + 1) ** 2 * (2 * m.ceramic_thickness_elements + 1)
    return int(dofs)


def mesh_dofs(mesh) -> int:
    """Exact DOF count of a built mesh before ties (shell 5, elastic solid 3, piezo solid 4 per node)."""
    dofs = 5 * int(len(mesh.shell.top))
    for p in mesh.solids:
        dofs += (4 if p.poling is not None else 3) * int(len(p.points))
    return dofs


def _memory_text(dofs: int) -> str:
    return f"≈ {dofs * BYTES_PER_DOF / 1e9:.3g} GB peak memory"


def max_dofs_of(case, override: int | None = None) -> int:
    if override is not None:
        if override <= 0:
            raise GyrofemInputError(f"--max-dofs must be > 0, got {override}")
        return int(override)
    return int(getattr(case.analysis, "max_dofs", None) or DEFAULT_MAX_DOFS)


def check_size(case, max_dofs: int | None = None, mesh=None) -> int:
    """Refuse a model above the DOF limit: before meshing from :func:`estimate_dofs` (a lower
    bound), and with ``mesh`` from its exact count (before assembly). Returns the count used."""
    limit = max_dofs_of(case, max_dofs)
    dofs = mesh_dofs(mesh) if mesh is not None else estimate_dofs(case)
    if dofs > limit:
        what = "the mesh has" if mesh is not None else "the [mesh] densities give at least"
        _fail(case, ("mesh", "n_circumferential"),
              f"{what} {dofs:,} DOFs ({_memory_text(dofs)}), above the limit of {limit:,}: use a coarser "
              "[mesh], or raise the limit with [analysis] max_dofs or --max-dofs")
    return dofs


# ----------------------------------------------------------------------------------------- paths
def _writable_dir(folder: Path, what: str) -> None:
    probe = folder
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if not probe.is_dir():
        raise GyrofemInputError(f"{what}: {probe} is a file, not a folder")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise GyrofemInputError(f"{what}: cannot write in {probe} (permission denied)")


def output_folder(path, option: str = "-o/--output", force: bool = False, *, create_parents: bool = True) -> Path:
    """Check an output folder before the work: not an existing file, writable, and empty or
    absent (a non-empty one needs ``force``, and is then replaced whole at the end)."""
    if path is None or str(path).strip() == "":
        raise GyrofemInputError(f"{option}: empty output folder name (give a folder, e.g. results/mycase)")
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise GyrofemInputError(f"{option}: {folder} is an existing file, not a folder (give a folder name)")
    if not create_parents and not folder.parent.is_dir():
        raise GyrofemInputError(f"{option}: the parent folder {folder.parent} does not exist")
    _writable_dir(folder, option)
    if folder.is_dir() and any(folder.iterdir()) and not force:
        raise GyrofemInputError(f"{option}: {folder} is not empty (it may hold another run's results): choose a new "
                                "folder, or --force to replace it whole")
    return folder


def output_file(path, option: str) -> Path | None:
    """Check an output file name before the work: its folder exists and is writable, it is not a folder."""
    if path is None:
        return None
    if str(path).strip() == "":
        raise GyrofemInputError(f"{option}: empty file name")
    p = Path(path)
    if p.is_dir():
        raise GyrofemInputError(f"{option}: {p} is a folder (give a file name)")
    parent = p.parent
    if not parent.exists():
        raise GyrofemInputError(f"{option}: the folder {parent} does not exist (create it first)")
    if not parent.is_dir():
        raise GyrofemInputError(f"{option}: {parent} is a file, not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise GyrofemInputError(f"{option}: cannot write in {parent} (permission denied)")
    return p


def no_clash(**paths) -> None:
    """Two output options naming the same file: one line naming both."""
    seen: dict = {}
    for option, p in paths.items():
        if p is None:
            continue
        key = os.path.abspath(str(p))
        if key in seen:
            raise GyrofemInputError(f"--{seen[key]} and --{option} name the same file {p}")
        seen[key] = option.replace("_", "-")


def replace_folder(tmp: Path, folder: Path) -> None:
    """Move the finished temporary folder ``tmp`` to ``folder``, replacing whatever was there whole
    (the old folder is renamed aside first and removed after the move)."""
    import shutil
    old = None
    if folder.exists():
        old = folder.with_name(f".{folder.name}.old-{os.getpid()}")
        os.replace(folder, old)
    os.replace(tmp, folder)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


# --------------------------------------------------------------------------------- plausibility
def warn(message: str) -> str:
    """Print one warning line on stderr (always, also under GYROFEM_QUIET); return the message."""
    import sys
    from gyrofem.fem.errors import one_line
    print(f"[gyrofem] warning: {one_line(message)}", file=sys.stderr, flush=True)
    return message



def plausibility(case, *, rotation_rate: float | None = None, frequency_hz: float | None = None) -> list[str]:
    """One-line warnings for inputs where a result is computed but means less than it says.

    * rotation rate: the Bryan factor is a first-order (perturbation) quantity in Ω/ω₀; above
      Ω/ω₀ = 0.01 the second-order terms (spin softening, the Ω² shift) reach 1 % of the split
      they cause and the rotating solve leaves the range where "Bryan factor" is defined
      (ω₀ from ``frequency_hz`` or, without it, the thin-ring estimate of the n = 2 mode);
    * a point mass above 1 % of the wall's mass is no longer a small imperfection (the dissertation's
      split is linear in the mass only while m ≪ M_wall);
    * an empty ``[analysis] output`` name.
    """
    out = []
    rate = case.rotation_rate if rotation_rate is None else rotation_rate
    if rate:
        f0 = frequency_hz or ring_frequency_estimate(case)
        ratio = abs(rate) / (2 * math.pi * f0)
        if ratio > 0.01:
            out.append(f"rotation.rate = {rate:g} rad/s is {ratio:.3g} × the n = 2 angular frequency: the Bryan factor "
                       "is a first-order quantity, valid for Ω/ω₀ ≪ 1 (here above 0.01)")
    wall = wall_mass(case)
    for k, pm in enumerate(case.imperfections.point_masses):
        if pm.mass > 0.01 * wall:
            out.append(f"imperfections.point_masses[{k}].mass = {pm.mass:g} kg is {pm.mass / wall:.3g} × the wall's "
                       f"mass ({wall:.3g} kg): not a small imperfection (first-order split laws need m ≪ 1 %)")
    if case.analysis.output.strip() == "":
        out.append("analysis.output is empty: results go to the current folder's 'results' (give a folder name)")
    return out


def wall_mass(case) -> float:
    cyl = case.cylinder
    return float(case.density(cyl.material) * 2 * math.pi * cyl.mean_radius * cyl.wall_thickness * cyl.length)


def ring_frequency_estimate(case, n: int = 2) -> float:
    """Thin-ring inextensional n-mode frequency ω = √(E h²/(12 ρ a⁴ (1−ν²)))·n(n²−1)/√(n²+1)
    [Hz] — an order-of-magnitude ω₀ for the rotation-rate warning only."""
    cyl = case.cylinder
    mat = case.material(cyl.material)
    E, nu, rho = mat.youngs_modulus, getattr(mat, "poisson_ratio", 0.3), mat.density
    a, h = cyl.mean_radius, cyl.wall_thickness
    w = math.sqrt(E * h ** 2 / (12 * rho * a ** 4 * (1 - nu ** 2))) * n * (n * n - 1) / math.sqrt(n * n + 1)
    return w / (2 * math.pi)
