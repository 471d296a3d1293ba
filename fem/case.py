"""Case files: TOML (SI units, angles ``*_deg``) -> validated frozen dataclasses.

``load_case(path)`` / ``load_case_text(text, source)`` return a :class:`Case`. Every omitted key
takes the value of the reference device (validation/REFERENCES.md §4: steel cylinder a = 10 mm,
h = 0.5 mm, L = 15 mm on a 6 mm base disk with a 4.5 mm x 3 mm stem; eight PZT-5A plates
3 x 2 x 0.5 mm centred 3 mm below the lip on 2.4 x 3.6 mm flats; Loveday's dissertation's nets; Q = 2400).
The full key reference is the "Case file reference" section of README.md.

Loading is strict: an unknown key (with the nearest valid key suggested), a wrong type, a string
where a number is expected (units are never parsed: write SI numbers), a non-positive size, a flat
deeper than the wall, a ceramic outside its flat, past the lip or into the base, overlapping
ceramics (exact test on the real solids), a point mass off the wall, a mesh too coarse for n = 2
(< 8 elements per circumferential wavelength), an unknown material or net member: each raises
:class:`fem.errors.GyrofemInputError` with one line ``<file>:<line>: <key>: <what is wrong>``.

Geometry conventions (fem/__init__.py): base at z = 0, lip at z = L, θ from x counter-clockwise
seen from the lip. A ceramic's rotation is about its outward normal, counter-clockwise seen from
outside, measured from the (circumferential, axial) axes. Δθ of a ceramic on a flat moves its
centre on the flat plane to s = d·tan Δθ (d = distance of the flat plane from the axis).
"""
from __future__ import annotations

import difflib
import json
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from gyrofem.fem.errors import GyrofemInputError

SUPPORT_KINDS = ("clamped", "free", "simply-supported", "simply-supported-axial", "springs", "base-disk")
NET_ROLES = ("primary_drive", "primary_sense", "secondary_drive", "secondary_sense", "none")
ANALYSES = ("modes", "rotating_modes", "harmonic", "reduce", "control", "export")
#: Default electrode nets of the 8-ceramic layout (the dissertation's §1.1, validation/REFERENCES.md §4); ceramic k
#: sits at θ = 45°(k-1): primary drive 90°/270°, primary sense 0°/180°, secondary sense
#: 45°/225°, secondary drive 135°/315°.
DEFAULT_NETS_8 = (("primary_drive", (3, 7), "primary_drive"),
                  ("primary_sense", (1, 5), "primary_sense"),
                  ("secondary_sense", (2, 6), "secondary_sense"),
                  ("secondary_drive", (4, 8), "secondary_drive"))


# ----------------------------------------------------------------------------- dataclasses
@dataclass(frozen=True)
class Cylinder:
    mean_radius: float          # a [m]
    wall_thickness: float       # h [m]
    length: float               # L [m], base (z = 0) to lip (z = L)
    material: str = "steel"

    @property
    def outer_radius(self) -> float:
        return self.mean_radius + 0.5 * self.wall_thickness

    @property
    def inner_radius(self) -> float:
        return self.mean_radius - 0.5 * self.wall_thickness


@dataclass(frozen=True)
class EndSupport:
    """Support of one end. Springs per unit edge length in the local axial (u), tangential (v),
    radial (w) directions [N/m²] and rotational about the tangent (k_rot, [N/rad]); always stored
    dimensional. k* = k / (E h / L) for u, v, w and k_rot* = k_rot / (E h³ / L) (the dissertation's §3.4)."""
    kind: str
    k_u: float = 0.0
    k_v: float = 0.0
    k_w: float = 0.0
    k_rot: float = 0.0
    nondimensional_input: bool = False


@dataclass(frozen=True)
class Supports:
    base: EndSupport            # end z = 0
    lip: EndSupport             # end z = L


@dataclass(frozen=True)
class BaseDisk:
    """Solid base disk (z from -disk_thickness to 0, the wall stands on its top face) on a central
    stem (z from -disk_thickness - stem_length to -disk_thickness) clamped at its far end."""
    disk_thickness: float
    stem_radius: float
    stem_length: float
    material: str = "steel"
    #: "superelement": the base is condensed once onto the wall's foot (exact statics + every
    #: fixed-interface mode below ``superelement_cutoff_hz``; fem/assembly/superelement.py); "solid": the
    #: full hexahedral base in every solve
    model: str = "superelement"
    superelement_cutoff_hz: float = 2.0e5


@dataclass(frozen=True)
class FlatSpot:
    """Planar cut of the outer surface: plane at distance ``plane_distance`` from the axis, normal
    along θ = ``theta``, ``width`` (chord at the outer radius) × ``length`` (axial)."""
    index: int
    theta: float                # [rad]
    z_center: float             # [m]
    width: float                # [m]
    length: float               # [m]
    depth: float                # [m] outer radius - plane distance
    plane_distance: float       # [m]

    @property
    def half_angle(self) -> float:
        return math.atan2(0.5 * self.width, self.plane_distance)


@dataclass(frozen=True)
class Ceramic:
    """Piezoceramic plate. ``theta``/``z_center`` are the nominal position; ``dtheta``, ``dz``,
    ``rotation`` the misplacement (rotation about the plate's normal, counter-clockwise seen from
    outside). ``poling`` = +1 radially outward, -1 inward. ``flat`` = index of its flat or None."""
    index: int                  # 1-based
    theta: float                # nominal [rad]
    z_center: float             # nominal [m]
    length: float               # axial [m]
    width: float                # circumferential [m]
    thickness: float            # radial [m]
    material: str
    poling: int
    bonding: str                # "flat" | "curved"
    dtheta: float = 0.0         # [rad]
    dz: float = 0.0             # [m]
    rotation: float = 0.0       # [rad]
    flat: int | None = None


@dataclass(frozen=True)
class Net:
    name: str
    members: tuple              # ceramic indices (1-based)
    role: str


@dataclass(frozen=True)
class PointMassSpec:
    mass: float                 # [kg]
    theta: float                # [rad]
    z: float                    # [m]
    location: str               # "lip" | "wall"
    surface: str = "outer"      # "outer" | "mid" | "inner"
    #: how a negative mass is modelled: "point" (a negative point mass, M indefinite beyond
    #: ≈ 0.1 mg per lip node) or "elements" (the mass taken from the shell elements at the
    #: site, M stays definite: fem.assembly.removal)
    removal: str = "point"

    @property
    def zeta(self) -> float:
        return {"outer": 1.0, "mid": 0.0, "inner": -1.0}[self.surface]


@dataclass(frozen=True)
class ThicknessHarmonic:
    """h(θ) = h0 (1 + Σ amplitude·cos(order·(θ - phase))); relative amplitude, about the mid-surface."""
    order: int
    amplitude: float
    phase: float                # [rad]


@dataclass(frozen=True)
class Ovality:
    """Mid-surface radius a(θ) = a0 + amplitude·cos(2(θ - phase)) [m]."""
    amplitude: float
    phase: float


@dataclass(frozen=True)
class Imperfections:
    point_masses: tuple = ()
    thickness_harmonics: tuple = ()
    ovality: Ovality | None = None


@dataclass(frozen=True)
class Damping:
    """Either a modal quality factor Q, or a damping imperfection: amplitude decay time constants
    tau_1, tau_2 [s] along principal axes at ``axis`` and ``axis + 90°/n`` (n = 2)."""
    quality_factor: float | None = 2400.0
    tau_1: float | None = None
    tau_2: float | None = None
    axis: float = 0.0           # [rad]


@dataclass(frozen=True)
class MeshSpec:
    n_circumferential: int = 40     # target elements around (refined at flats/ceramics; 48 on the reference device)
    n_axial: int = 12               # target elements along L
    order: int = 2
    patch_elements: int = 2         # minimum elements across a flat/ceramic patch per direction
    frame_layers: int = 1           # element layers between a ceramic and its flat's edge
    ceramic_thickness_elements: int = 1
    # base mesh (meshes/base.py; its docstring has the convergence study: at these counts the
    # n = 2 pair is 0.03 % above its extrapolated limit, n = 1 and torsion 0.18 % / 0.05 %)
    base_radial_elements: int = 8   # disk rings r_t -> inner wall radius, graded toward the wall
    disk_axial_elements: int = 12   # disk layers, graded toward the wall junction and the stem corner
    stem_axial_elements: int = 4    # stem layers, graded toward the stem/disk corner
    stem_radial_elements: int = 4   # stem rings r_s/2 -> r_s, graded toward the stem/disk corner
    corner_radial_elements: int = 4 # disk rings r_s -> r_s + 0.15 (r_wall - r_s), graded from the corner
    foot_stub_layers: int = 4       # the wall's foot as hexahedron27 layers on the base (0: the shell stands on the disk)
    foot_stub_height: float = 1.25e-3  # [m] its height: the wall's shell starts there, tied on the stub's top
    wall_ring_elements: int = 2     # hexahedra across the wall's thickness in the base's wall ring and the stub
    stub_tie: str = "distributing"  # the shell on the stub's top: "distributing" or "rigid" fibre (fem/assembly/foot_tie.py;
                                    # unused without a stub, like foot_stub_height)
    curved_margin: float = 0.15     # patch margin around a curved-bonded ceramic / its size
    flat_step: float = 1e-4         # [m] if > 0: length of the ramp that stands for a flat's axial end step
                                    # (0: one regular element row, 5.5 Hz stiffer on n = 2; validation/REFERENCES.md §4)


@dataclass(frozen=True)
class Analysis:
    run: tuple = ("modes", "harmonic", "reduce")
    output: str = "results"
    n_modes: int = 20
    #: refuse meshes above this many DOFs (before ties) before the work; fem.preflight
    max_dofs: int = 400_000


@dataclass(frozen=True)
class Case:
    name: str
    description: str
    cylinder: Cylinder
    supports: Supports
    base: BaseDisk | None
    flats: tuple
    ceramics: tuple
    nets: tuple
    imperfections: Imperfections
    damping: Damping
    rotation_rate: float            # [rad/s] about +z
    mesh: MeshSpec
    analysis: Analysis
    material_overrides: dict = field(default_factory=dict)  # canonical material name -> {key: value}
    source: str = "<text>"
    text: str = ""
    tolerances: "Tolerances | None" = None     # [tolerances] (Monte-Carlo studies), see _read_tolerances

    def material(self, name: str):
        """The material ``name`` from fem.materials with this case's overrides applied."""
        from gyrofem.fem.materials import canonical_name, get_material
        return get_material(name, self.material_overrides.get(canonical_name(name)))

    def density(self, name: str) -> float:
        return float(self.material(name).density)

    def replace(self, changes: dict | None = None, /, **tables) -> "Case":
        """This case with case-file keys changed, validated like a file (:func:`load_case_text`).

        ``changes`` maps dotted case-file keys to values in the file's units (SI, ``*_deg`` in
        degrees), e.g. ``{"base.stem_length": 3.5e-3, "imperfections.point_masses":
        [{"mass": 1e-6, "theta_deg": 10.0}]}``; keyword arguments give whole tables, merged key by
        key, e.g. ``replace(base={"stem_length": 3.5e-3})``. A value ``None`` deletes the key (its
        default applies again). The new case's ``text`` is the changed file, headed by a comment
        naming the case it came from and every change, so provenance (which hashes the text)
        records it; ``source`` says ``<name> + replace(...)``. Bad values raise the same one-line
        :class:`~gyrofem.fem.errors.GyrofemInputError` as a case file, naming the key.

        (``dataclasses.replace`` on a Case skips validation and keeps the old text: do not use it.)
        """
        flat = dict(changes or {})
        for table, values in tables.items():
            if not isinstance(values, dict):
                raise GyrofemInputError(f"Case.replace: {table}= must be a dict of that table's keys, "
                                        f"got {type(values).__name__}")
            flat.update({f"{table}.{k}": v for k, v in values.items()})
        for key in flat:
            if not isinstance(key, str) or not key or any(not part for part in key.split(".")):
                raise GyrofemInputError(f"Case.replace: {key!r} is not a dotted case-file key (e.g. 'base.stem_length')")
        data = tomllib.loads(self.text) if self.text.strip() else {}
        for key, value in flat.items():
            *parents, leaf = key.split(".")
            node = data
            for i, part in enumerate(parents):
                nxt = node.setdefault(part, {})
                if not isinstance(nxt, dict):
                    raise GyrofemInputError(f"Case.replace: {'.'.join(parents[:i + 1])} is not a table")
                node = nxt
            if value is None:
                node.pop(leaf, None)
            else:
                node[leaf] = value
        listed = ", ".join(f"{k} = {_toml_value(v) if v is not None else '(default)'}" for k, v in flat.items())
        header = f"# {self.name}: derived from {self.source} by Case.replace: {listed}\n"
        source = f"{self.source} + replace({', '.join(flat)})"
        return load_case_text(header + case_to_toml(data), source)


# ----------------------------------------------------------------------------- line locator
_HEADER = re.compile(r"^\s*(\[\[?)\s*([^\]]+?)\s*\]\]?\s*(#.*)?$")
_KEYLINE = re.compile(r"^\s*([A-Za-z0-9_\-\"'.\s]+?)\s*=")


def _split_key(text: str) -> list[str]:
    parts = re.findall(r'"([^"]*)"|\'([^\']*)\'|([^.\s]+)', text)
    return [a or b or c for a, b, c in parts]


def _key_lines(text: str) -> dict:
    """Map key paths (tuples, array-of-table entries indexed) to 1-based line numbers."""
    lines: dict = {}
    table: tuple = ()
    counters: dict = {}
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        head = _HEADER.match(line)
        if head and not _KEYLINE.match(line):
            path = tuple(_split_key(head.group(2)))
            if head.group(1) == "[[":
                counters[path] = counters.get(path, -1) + 1
                table = path + (counters[path],)
            else:
                table = _resolve(path, counters)
            lines.setdefault(table, number)
            continue
        key = _KEYLINE.match(line)
        if key:
            lines.setdefault(table + tuple(_split_key(key.group(1))), number)
    return lines


def _resolve(path: tuple, counters: dict) -> tuple:
    """Insert the current array index after every prefix that is an array of tables."""
    out: tuple = ()
    plain: tuple = ()
    for part in path:
        out, plain = out + (part,), plain + (part,)
        if plain in counters:
            out = out + (counters[plain],)
    return out


def _fmt(path: tuple) -> str:
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (("." if out else "") + str(p))
    return out


class _Ctx:
    """Error reporting with file and line."""

    def __init__(self, text: str, source: str):
        self.source = source
        self.lines = _key_lines(text)

    def fail(self, path: tuple, message: str):
        line = None
        for k in range(len(path), 0, -1):
            line = self.lines.get(tuple(path[:k]))
            if line is None:    # e.g. an array of tables: its first entry
                inside = [v for key, v in self.lines.items() if key[:k] == tuple(path[:k])]
                line = min(inside) if inside else None
            if line is not None:
                break
        where = f"{self.source}:{line}" if line else self.source
        raise GyrofemInputError(f"{where}: {_fmt(path) or '(top level)'}: {message}")


# ----------------------------------------------------------------------------- typed readers
class _Table:
    """A TOML table being consumed key by key; ``done()`` rejects leftover (unknown) keys."""

    def __init__(self, ctx: _Ctx, data, path: tuple, allowed: tuple):
        if not isinstance(data, dict):
            ctx.fail(path, f"expected a table, got {type(data).__name__}")
        self.ctx, self.data, self.path, self.allowed = ctx, data, path, allowed
        for key in data:
            if key not in allowed:
                near = difflib.get_close_matches(key, allowed, n=1, cutoff=0.5)
                hint = f" (did you mean '{near[0]}'?)" if near else f" (valid: {', '.join(allowed)})"
                ctx.fail(path + (key,), f"unknown key{hint}")

    def has(self, key: str) -> bool:
        return key in self.data

    def raw(self, key: str, default=None):
        return self.data.get(key, default)

    def number(self, key: str, default=None, *, positive=False, nonnegative=False, unit="",
               minimum=None, maximum=None):
        path = self.path + (key,)
        if key not in self.data:
            return default
        value = self.data[key]
        if isinstance(value, str):
            self.ctx.fail(path, f"expected a number{f' in {unit}' if unit else ''}, got the string "
                                f"{value!r} (units are not parsed: write the SI value as a number)")
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.ctx.fail(path, f"expected a number{f' in {unit}' if unit else ''}, got {type(value).__name__}")
        value = float(value)
        if not math.isfinite(value):
            self.ctx.fail(path, f"must be finite, got {value}")
        if positive and value <= 0.0:
            self.ctx.fail(path, f"must be positive, got {value:g}")
        if nonnegative and value < 0.0:
            self.ctx.fail(path, f"must be non-negative, got {value:g}")
        if minimum is not None and value < minimum:
            self.ctx.fail(path, f"must be ≥ {minimum:g}, got {value:g}")
        if maximum is not None and value > maximum:
            self.ctx.fail(path, f"must be ≤ {maximum:g}, got {value:g}")
        return value

    def integer(self, key: str, default=None, *, minimum=None):
        path = self.path + (key,)
        if key not in self.data:
            return default
        value = self.data[key]
        if isinstance(value, bool) or not isinstance(value, int):
            self.ctx.fail(path, f"expected an integer, got {type(value).__name__} {value!r}")
        if minimum is not None and value < minimum:
            self.ctx.fail(path, f"must be ≥ {minimum}, got {value}")
        return int(value)

    def string(self, key: str, default=None, *, choices=None):
        path = self.path + (key,)
        if key not in self.data:
            return default
        value = self.data[key]
        if not isinstance(value, str):
            self.ctx.fail(path, f"expected a string, got {type(value).__name__} {value!r}")
        if choices is not None and value not in choices:
            near = difflib.get_close_matches(value, choices, n=1, cutoff=0.5)
            hint = f" (did you mean '{near[0]}'?)" if near else ""
            self.ctx.fail(path, f"'{value}' is not one of {', '.join(choices)}{hint}")
        return value

    def boolean(self, key: str, default=None):
        if key not in self.data:
            return default
        value = self.data[key]
        if not isinstance(value, bool):
            self.ctx.fail(self.path + (key,), f"expected true or false, got {value!r}")
        return value

    def table(self, key: str, allowed: tuple):
        return _Table(self.ctx, self.data.get(key, {}), self.path + (key,), allowed)

    def tables(self, key: str, allowed: tuple) -> list:
        value = self.data.get(key, [])
        if not isinstance(value, list):
            self.ctx.fail(self.path + (key,), f"expected an array of tables ([[{_fmt(self.path + (key,))}]]), got {type(value).__name__}")
        return [_Table(self.ctx, item, self.path + (key, i), allowed) for i, item in enumerate(value)]

    def fail(self, key, message):
        key = () if key is None else (key if isinstance(key, tuple) else (key,))
        self.ctx.fail(self.path + key, message)


# ----------------------------------------------------------------------------- sections
_TOP = ("case", "materials", "cylinder", "supports", "base", "flats", "ceramics", "nets",
        "imperfections", "damping", "rotation", "mesh", "analysis", "tolerances")


def _material_name(tab: _Table, key: str, default: str, overrides: dict) -> str:
    name = tab.string(key, default)
    from gyrofem.fem.materials import get_material
    try:
        get_material(name, None)
    except GyrofemInputError as exc:
        tab.fail(key, str(exc))
    return name


def _read_materials(root: _Table) -> dict:
    from gyrofem.fem.materials import MATERIALS, canonical_name, get_material
    data = root.raw("materials", {})
    if not isinstance(data, dict):
        root.fail("materials", "expected a table of per-material overrides")
    out = {}
    for name, table in data.items():
        path = ("materials", name)
        if canonical_name(name) not in MATERIALS:
            near = difflib.get_close_matches(canonical_name(name), list(MATERIALS), n=1, cutoff=0.5)
            hint = f" (did you mean '{near[0]}'?)" if near else ""
            root.ctx.fail(path, f"unknown material{hint} (known: {', '.join(sorted(MATERIALS))})")
        if not isinstance(table, dict):
            root.ctx.fail(path, "expected a table of overrides, e.g. e31_scale = 0.85")
        for key, value in table.items():
            if isinstance(value, str) or isinstance(value, bool) or not isinstance(value, (int, float)):
                root.ctx.fail(path + (key,), f"expected a number in SI units, got {value!r}")
        for key, value in table.items():
            problem = _override_problem(key, float(value)) if key in _override_keys(name) else None
            if problem:
                root.ctx.fail(path + (key,), problem)
        try:
            mat = get_material(name, dict(table))
        except (ArithmeticError, ValueError) as exc:
            if not isinstance(exc, GyrofemInputError):
                root.ctx.fail(path + (next(iter(table)),), f"material '{name}' with these overrides: {exc}")
            bad = [k for k in table if k not in _override_keys(name)]
            key = bad[0] if bad else next(iter(table), None)
            root.ctx.fail(path + ((key,) if key else ()), str(exc))
        problem = _material_problem(mat)
        if problem:
            root.ctx.fail(path + (next(iter(table)),) if table else path, f"material '{name}' with these overrides: {problem}")
        out[canonical_name(name)] = {k: float(v) for k, v in table.items()}
    return out


def _override_keys(name: str) -> set:
    from gyrofem.fem.materials import _ISOTROPIC_KEYS, _PIEZO_KEYS, MATERIALS, canonical_name
    mat = MATERIALS.get(canonical_name(name))
    return set(_PIEZO_KEYS if getattr(mat, "is_piezoelectric", False) else _ISOTROPIC_KEYS)


def _override_problem(key: str, value: float) -> str | None:
    """Range of one material constant, in the user's key names (SI units)."""
    if not math.isfinite(value):
        return f"must be finite, got {value}"
    if key == "poisson_ratio":
        if not -1.0 < value < 0.5:
            return f"must lie in (-1, 0.5) for a stable isotropic solid, got {value:g}"
        return None
    if key in ("youngs_modulus", "density") or key.startswith(("s11", "s12", "s33", "s44", "s55", "s66", "eps")):
        if key not in ("s12E", "s13E") and value <= 0.0:
            return f"must be positive, got {value:g}"
    if key == "e31_scale" and not 0.0 < value <= 2.0:
        return f"e31_scale must be in (0, 2], got {value:g}"
    return None


def _material_problem(mat) -> str | None:
    """Positive-definiteness of the elastic stiffness (and of a piezoceramic's clamped
    permittivity ε^S): a material outside it is an unstable solid, the FE matrices indefinite."""
    import numpy as np
    c = mat.stiffness() if callable(mat.stiffness) else mat.stiffness
    c = np.asarray(c, dtype=float)
    if not np.all(np.isfinite(c)) or np.linalg.eigvalsh(0.5 * (c + c.T))[0] <= 0.0:
        return "the elastic stiffness is not positive definite (an unstable solid)"
    eps = getattr(mat, "permittivity", None)
    if eps is not None:
        eps = np.asarray(eps, dtype=float)
        if not np.all(np.isfinite(eps)) or np.linalg.eigvalsh(0.5 * (eps + eps.T))[0] <= 0.0:
            return "the clamped permittivity eps^S = eps^T - d c^E d^T is not positive (couplings k > 1)"
    return None


def _read_support(sup: _Table, end: str, cyl: Cylinder, youngs: float) -> EndSupport:
    keys = ("type", "k_u", "k_v", "k_w", "k_rot", "nondimensional")
    default = {"base": "base-disk", "lip": "free"}[end]
    tab = sup.table(end, keys)
    kind = tab.string("type", default, choices=SUPPORT_KINDS)
    if kind == "base-disk" and end == "lip":
        tab.fail("type", "a base disk can only support the base end (z = 0)")
    springs = [k for k in keys[1:] if tab.has(k)]
    if kind != "springs":
        if springs:
            tab.fail(springs[0], f"spring constants need type = \"springs\" (type is \"{kind}\")")
        return EndSupport(kind)
    nondim = tab.boolean("nondimensional", False)
    h, L = cyl.wall_thickness, cyl.length
    scale = {"k_u": youngs * h / L, "k_v": youngs * h / L, "k_w": youngs * h / L,
             "k_rot": youngs * h ** 3 / L}
    units = {"k_u": "N/m²", "k_v": "N/m²", "k_w": "N/m²", "k_rot": "N/rad"}
    values = {}
    for k in ("k_u", "k_v", "k_w", "k_rot"):
        v = tab.number(k, 0.0, nonnegative=True, unit="(dimensionless k*)" if nondim else units[k])
        values[k] = v * scale[k] if nondim else v
    return EndSupport("springs", nondimensional_input=nondim, **values)


def _read_flats(root: _Table, cyl: Cylinder, nominal: list, bonding: str) -> tuple:
    tab = root.table("flats", ("layout", "width", "depth", "length", "list"))
    layout = tab.string("layout", "per-ceramic" if bonding == "flat" else "none",
                        choices=("per-ceramic", "list", "none"))
    Ro = cyl.outer_radius

    def geometry(t: _Table, width_default, length_default):
        if t.has("width") and t.has("depth"):
            t.fail("depth", "give either width or depth of a flat, not both")
        length = t.number("length", length_default, positive=True, unit="m")
        if t.has("depth"):
            depth = t.number("depth", positive=True, unit="m")
            if depth >= cyl.wall_thickness:
                t.fail("depth", f"flat deeper than the wall: depth {depth * 1e3:g} mm ≥ wall thickness "
                                f"{cyl.wall_thickness * 1e3:g} mm")
            width = 2.0 * math.sqrt(Ro ** 2 - (Ro - depth) ** 2)
        else:
            width = t.number("width", width_default, positive=True, unit="m")
            if width >= 2.0 * Ro:
                t.fail("width", f"flat wider than the cylinder's outer diameter ({width * 1e3:g} mm)")
            depth = Ro - math.sqrt(Ro ** 2 - (0.5 * width) ** 2)
            if depth >= cyl.wall_thickness:
                t.fail("width", f"flat deeper than the wall: width {width * 1e3:g} mm cuts "
                                f"{depth * 1e3:.4g} mm ≥ wall thickness {cyl.wall_thickness * 1e3:g} mm")
        return width, length, depth

    if layout == "none":
        for k in ("width", "depth", "length", "list"):
            if tab.has(k):
                tab.fail(k, "flats.layout is \"none\": remove this key or choose a layout")
        return ()
    flats = []
    if layout == "per-ceramic":
        if tab.has("list"):
            tab.fail("list", "explicit flats need layout = \"list\"")
        width, length, depth = geometry(tab, 2.4e-3, 3.6e-3)
        for i, (theta, z) in enumerate(nominal, start=1):
            flats.append(FlatSpot(i, theta, z, width, length, depth, Ro - depth))
    else:
        for k in ("width", "depth", "length"):
            if tab.has(k):
                tab.fail(k, "with layout = \"list\" give the size in each [[flats.list]] entry")
        entries = tab.tables("list", ("theta_deg", "z_center", "width", "depth", "length"))
        if not entries:
            tab.fail("layout", "layout = \"list\" needs at least one [[flats.list]] entry")
        for i, t in enumerate(entries, start=1):
            for req in ("theta_deg", "z_center"):
                if not t.has(req):
                    t.fail(None, f"missing key '{req}'")
            theta = math.radians(t.number("theta_deg"))
            z = t.number("z_center", unit="m")
            width, length, depth = geometry(t, 2.4e-3, 3.6e-3)
            if z - 0.5 * length < -1e-12 or z + 0.5 * length > cyl.length + 1e-12:
                t.fail("z_center", f"flat {i} reaches outside the wall (z from {(z - length / 2) * 1e3:g} "
                                   f"to {(z + length / 2) * 1e3:g} mm, wall 0 to {cyl.length * 1e3:g} mm)")
            flats.append(FlatSpot(i, theta, z, width, length, depth, Ro - depth))
    for f in flats:
        if f.z_center - 0.5 * f.length < -1e-12 or f.z_center + 0.5 * f.length > cyl.length + 1e-12:
            tab.fail("length", f"flat {f.index} reaches outside the wall (z from "
                               f"{(f.z_center - f.length / 2) * 1e3:g} to {(f.z_center + f.length / 2) * 1e3:g} mm)")
    _check_flats_disjoint(tab, flats)
    return tuple(flats)


def _angle_gap(a: float, b: float) -> float:
    """Signed smallest difference a - b wrapped into (-π, π]."""
    d = (a - b + math.pi) % (2.0 * math.pi) - math.pi
    return d


def _check_flats_disjoint(tab: _Table, flats: list):
    for i, f in enumerate(flats):
        for g in flats[i + 1:]:
            dth = abs(_angle_gap(f.theta, g.theta))
            if dth < f.half_angle + g.half_angle and abs(f.z_center - g.z_center) < 0.5 * (f.length + g.length):
                if tab.has("list"):
                    tab.fail("list", f"flats {f.index} and {g.index} overlap")
                key = _set_key(tab, (("flats", "width"), ("flats", "depth"), ("ceramics", "pitch_deg"),
                                     ("ceramics", "count")), ("flats", "width"))
                tab.ctx.fail(key, f"flats {f.index} and {g.index} overlap (per-ceramic flats "
                                  f"{f.width * 1e3:.4g} mm wide, {math.degrees(2 * f.half_angle):.3g}° of arc, "
                                  f"{math.degrees(abs(dth)):.3g}° apart)")


def _read_ceramics(root: _Table, cyl: Cylinder, overrides: dict):
    keys = ("count", "first_deg", "pitch_deg", "z_center", "length", "width", "thickness",
            "material", "poling", "bonding", "misplacement")
    tab = root.table("ceramics", keys)
    count = tab.integer("count", 8, minimum=0)
    first = math.radians(tab.number("first_deg", 0.0))
    pitch = math.radians(tab.number("pitch_deg", 360.0 / count if count else 45.0))
    z_center = tab.number("z_center", cyl.length - 3.0e-3, unit="m")
    length = tab.number("length", 3.0e-3, positive=True, unit="m")
    width = tab.number("width", 2.0e-3, positive=True, unit="m")
    thickness = tab.number("thickness", 0.5e-3, positive=True, unit="m")
    for key, value, limit, what in (("thickness", thickness, cyl.mean_radius, "the cylinder's mean radius"),
                                    ("width", width, 2.0 * cyl.outer_radius, "the cylinder's outer diameter"),
                                    ("length", length, cyl.length, "the cylinder's length")):
        if count and value >= limit:
            tab.fail(key, f"ceramic {key} {value:g} m is not below {what} ({limit:g} m)")
    material = _material_name(tab, "material", "PZT-5A", overrides)
    if count and not getattr(_material_obj(material, overrides), "is_piezoelectric", False):
        tab.fail("material", f"'{material}' is not a piezoelectric material")
    poling = {"outward": 1, "inward": -1}[tab.string("poling", "outward", choices=("outward", "inward"))]
    bonding = tab.string("bonding", "flat", choices=("flat", "curved"))
    nominal = [(first + k * pitch, z_center) for k in range(count)]
    misplaced = {}
    tab.entry = {}
    for i, t in enumerate(tab.tables("misplacement", ("ceramic", "dtheta_deg", "dz", "rotation_deg"))):
        if not t.has("ceramic"):
            t.fail(None, "missing key 'ceramic' (1-based index of the misplaced ceramic)")
        k = t.integer("ceramic")
        if not 1 <= k <= count:
            t.fail("ceramic", f"no ceramic {k} (there are {count})")
        if k in misplaced:
            t.fail("ceramic", f"ceramic {k} is misplaced twice")
        rot = math.radians(t.number("rotation_deg", 0.0))
        if abs(rot) > math.radians(45.0):
            t.fail("rotation_deg", "rotation about the normal must be within ±45°")
        misplaced[k] = (math.radians(t.number("dtheta_deg", 0.0)), t.number("dz", 0.0, unit="m"), rot)
        tab.entry[k] = i
    ceramics = tuple(Ceramic(k + 1, th, z, length, width, thickness, material, poling, bonding,
                             *misplaced.get(k + 1, (0.0, 0.0, 0.0)))
                     for k, (th, z) in enumerate(nominal))
    return tab, ceramics, nominal, bonding


def _set_key(tab: _Table, candidates: tuple, fallback: tuple) -> tuple:
    """The first of ``candidates`` (key paths) the file actually sets, else ``fallback``: an
    error caused by a combination of keys names the one the user wrote."""
    for path in candidates:
        if path in tab.ctx.lines:
            return path
    return fallback


def _ceramic_key(tab: _Table, c: Ceramic, fallback: str):
    """Key path to report a problem of ceramic c: its misplacement entry if it has one."""
    i = getattr(tab, "entry", {}).get(c.index)
    return fallback if i is None else ("misplacement", i)


def _material_obj(name, overrides):
    from gyrofem.fem.materials import canonical_name, get_material
    return get_material(name, overrides.get(canonical_name(name)))


def ceramic_footprint(c: Ceramic, cyl: Cylinder, flat: FlatSpot | None):
    """Corners (4, 2) of the plate's bonded face in the local (s, z) coordinates of its patch:
    on a flat, s is the in-plane tangential coordinate from the flat centre line; on the curved
    surface, s = R_o·(θ - θ_c) is the arc length at the outer radius from the ceramic's centre.
    Returns (corners, centre_s, centre_z), corners counter-clockwise from (-w/2, -l/2)."""
    if flat is not None:
        s_c = flat.plane_distance * math.tan(c.theta + c.dtheta - flat.theta)
    else:
        s_c = 0.0
    z_c = c.z_center + c.dz
    u = (math.cos(c.rotation), math.sin(c.rotation))
    v = (-math.sin(c.rotation), math.cos(c.rotation))
    corners = []
    for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
        da, db = 0.5 * a * c.width, 0.5 * b * c.length
        corners.append((s_c + da * u[0] + db * v[0], z_c + da * u[1] + db * v[1]))
    return corners, s_c, z_c


def _assign_flats(tab: _Table, ceramics: tuple, flats: tuple, cyl: Cylinder) -> tuple:
    out = []
    for c in ceramics:
        if c.bonding != "flat":
            out.append(c)
            continue
        host = None
        for f in flats:
            if abs(_angle_gap(c.theta, f.theta)) <= f.half_angle and abs(c.z_center - f.z_center) <= 0.5 * f.length:
                host = f
                break
        if host is None:
            tab.fail("bonding", f"ceramic {c.index} is bonded on a flat but no flat contains its nominal centre")
        corners, _, _ = ceramic_footprint(c, cyl, host)
        for s, z in corners:
            margin = min(0.5 * host.width - abs(s), 0.5 * host.length - abs(z - host.z_center))
            if margin <= 1e-3 * min(host.width, host.length):
                tab.fail(_ceramic_key(tab, c, "width"),
                         f"ceramic {c.index} ({c.width * 1e3:g} × {c.length * 1e3:g} mm, misplaced by "
                         f"dtheta_deg={math.degrees(c.dtheta):g}, dz={c.dz:g} m, rotation_deg="
                         f"{math.degrees(c.rotation):g}) does not fit inside its flat {host.index} "
                         f"({host.width * 1e3:g} × {host.length * 1e3:g} mm) with clearance: corner at "
                         f"s = {s * 1e3:.4g} mm, z = {z * 1e3:.4g} mm")
        out.append(Ceramic(**{**c.__dict__, "flat": host.index}))
    return tuple(out)


def _check_ceramics_axial(tab: _Table, ceramics: tuple, flats: tuple, cyl: Cylinder):
    by_index = {f.index: f for f in flats}
    for c in ceramics:
        corners, _, _ = ceramic_footprint(c, cyl, by_index.get(c.flat))
        zmin, zmax = min(z for _, z in corners), max(z for _, z in corners)
        key = _ceramic_key(tab, c, "z_center")
        if zmax >= cyl.length - 1e-12:
            tab.fail(key, f"ceramic {c.index} extends past the lip (top edge at z = {zmax * 1e3:.4g} mm, "
                          f"lip at {cyl.length * 1e3:g} mm)")
        if zmin <= 1e-12:
            tab.fail(key, f"ceramic {c.index} extends into the base (bottom edge at z = {zmin * 1e3:.4g} mm < 0)")


def ceramic_halfspaces(c: Ceramic, cyl: Cylinder, flat: FlatSpot | None):
    """The plate as a convex set {x : A x ≤ b}: in Cartesian coordinates on a flat, in the
    coordinates (r, R_o·θ, z) (θ unwrapped around the ceramic centre) on the curved surface."""
    import numpy as np
    corners, s_c, z_c = ceramic_footprint(c, cyl, flat)
    cr, sr = math.cos(c.rotation), math.sin(c.rotation)
    # in-plane (s, z) constraints |u·(p - c)| ≤ w/2, |v·(p - c)| ≤ l/2
    rows, rhs = [], []
    for (us, uz), half in (((cr, sr), 0.5 * c.width), ((-sr, cr), 0.5 * c.length)):
        for sign in (1.0, -1.0):
            rows.append((sign * us, sign * uz))
            rhs.append(half + sign * (us * s_c + uz * z_c))
    if flat is not None:
        n = np.array([math.cos(flat.theta), math.sin(flat.theta), 0.0])
        t = np.array([-math.sin(flat.theta), math.cos(flat.theta), 0.0])
        e_z = np.array([0.0, 0.0, 1.0])
        A = [ (a * t + b * e_z) for a, b in rows]
        b = list(rhs)
        A += [n, -n]
        b += [flat.plane_distance + c.thickness, -flat.plane_distance]
        return np.array(A), np.array(b), "cartesian"
    A = [(0.0, a, b_) for a, b_ in rows]
    b = list(rhs)
    A += [(1.0, 0.0, 0.0), (-1.0, 0.0, 0.0)]
    b += [cyl.outer_radius + c.thickness, -cyl.outer_radius]
    return np.array(A), np.array(b), "cylindrical"


def ceramics_overlap(c1: Ceramic, c2: Ceramic, cyl: Cylinder, flats: dict) -> bool:
    """True when the two plates' solids share interior points (linear programme: maximise the
    depth t of a point x inside both, A x + t·|A_i| ≤ b; overlap iff t > 0). Exact for plates on
    flats (convex boxes); on the curved surface both are convex in (r, R_o θ, z)."""
    import numpy as np
    # exact pre-filter: disjoint bounding spheres cannot overlap
    centres = []
    for c in (c1, c2):
        th = c.theta + c.dtheta
        centres.append(np.array([cyl.outer_radius * math.cos(th), cyl.outer_radius * math.sin(th), c.z_center + c.dz]))
    reach = sum(math.hypot(c.width / 2, c.length / 2, c.thickness) + 1.5 * c.thickness
                for c in (c1, c2))
    if np.linalg.norm(centres[0] - centres[1]) > reach:
        return False
    from scipy.optimize import linprog
    A1, b1, frame = ceramic_halfspaces(c1, cyl, flats.get(c1.flat))
    A2, b2, frame2 = ceramic_halfspaces(c2, cyl, flats.get(c2.flat))
    if frame != frame2:
        return False    # mixed bonding never occurs (bonding is one setting for all plates)
    if frame == "cylindrical":
        # express plate 2 in plate 1's unwrapped arc coordinate
        shift = cyl.outer_radius * _angle_gap(c2.theta + c2.dtheta, c1.theta + c1.dtheta)
        b2 = b2 + A2[:, 1] * shift
    A = np.vstack([A1, A2])
    b = np.concatenate([b1, b2])
    norms = np.linalg.norm(A, axis=1)
    res = linprog(c=[0, 0, 0, -1.0], A_ub=np.hstack([A, norms[:, None]]), b_ub=b,
                  bounds=[(None, None)] * 3 + [(None, 1.0)], method="highs")
    return bool(res.status == 0 and -res.fun > 1e-12)


def _check_ceramic_overlaps(tab: _Table, ceramics: tuple, flats: tuple, cyl: Cylinder):
    by_index = {f.index: f for f in flats}
    for i, c1 in enumerate(ceramics):
        for c2 in ceramics[i + 1:]:
            if ceramics_overlap(c1, c2, cyl, by_index):
                c = c2 if c2.index in tab.entry else c1
                if c.index in tab.entry:
                    tab.fail(_ceramic_key(tab, c, "width"), f"ceramics {c1.index} and {c2.index} overlap")
                key = _set_key(tab, (("ceramics", "width"), ("ceramics", "pitch_deg"), ("ceramics", "count"),
                                     ("ceramics", "length")), ("ceramics", "width"))
                tab.ctx.fail(key, f"ceramics {c1.index} and {c2.index} overlap")


def _read_nets(root: _Table, ceramics: tuple) -> tuple:
    data = root.raw("nets", None)
    n = len(ceramics)
    if data is None:
        if n == 8:
            return tuple(Net(name, members, role) for name, members, role in DEFAULT_NETS_8)
        if n and n % 2 == 0:
            return tuple(Net(f"pair_{k}", (k, k + n // 2), "none") for k in range(1, n // 2 + 1))
        return tuple(Net(f"ceramic_{k}", (k,), "none") for k in range(1, n + 1))
    if not isinstance(data, dict):
        root.fail("nets", "expected tables [nets.NAME] with members = [...] and role = \"...\"")
    nets, used = [], {}
    for name in data:
        t = _Table(root.ctx, data[name], ("nets", name), ("members", "role"))
        members = t.raw("members")
        if not isinstance(members, list) or not members or not all(isinstance(m, int) and not isinstance(m, bool) for m in members):
            t.fail("members", "expected a non-empty list of ceramic indices (1-based integers)")
        for m in members:
            if not 1 <= m <= n:
                t.fail("members", f"unknown net member {m}: there are {n} ceramics (1..{n})")
            if m in used:
                t.fail("members", f"ceramic {m} is already in net '{used[m]}'")
            used[m] = name
        role = t.string("role", "none", choices=NET_ROLES)
        nets.append(Net(name, tuple(members), role))
    return tuple(nets)


#: a negative point mass (material removal) may be at most this fraction of the wall's mass
_REMOVAL_LIMIT = 1.0e-2


def _wall_mass(cyl: Cylinder, overrides: dict) -> float:
    """2π a h L ρ [kg] of the nominal wall."""
    rho = float(_material_obj(cyl.material, overrides).density)
    return 2.0 * math.pi * cyl.mean_radius * cyl.wall_thickness * cyl.length * rho


def _read_imperfections(root: _Table, cyl: Cylinder, overrides: dict | None = None) -> Imperfections:
    tab = root.table("imperfections", ("point_masses", "thickness_harmonics", "ovality"))
    masses = []
    for t in tab.tables("point_masses", ("mass", "theta_deg", "z", "location", "surface", "removal")):
        if not t.has("mass"):
            t.fail(None, "missing key 'mass' [kg]")
        # mass = 0 marks a trim site (its grid line stays, so a trimmed case meshes as it was
        # designed); mass < 0 is material removed, modelled as a negative point mass (kinetic
        # energy only: the removed material's stiffness is neglected; fem/studies/balance.py)
        mass = t.number("mass", unit="kg")
        if mass < 0.0 and -mass > _REMOVAL_LIMIT * _wall_mass(cyl, overrides or {}):
            t.fail("mass", f"removed mass {-mass:g} kg exceeds {_REMOVAL_LIMIT:g} of the wall's mass "
                           f"({_wall_mass(cyl, overrides or {}):.4g} kg): a negative point mass is a small-removal model")
        theta = math.radians(t.number("theta_deg", 0.0))
        location = t.string("location", "lip" if not t.has("z") else "wall", choices=("lip", "wall"))
        if location == "lip":
            z = t.number("z", cyl.length, unit="m")
            if abs(z - cyl.length) > 1e-12:
                t.fail("z", f"point mass off the surface: location = \"lip\" but z = {z:g} m ≠ L = {cyl.length:g} m")
        else:
            if not t.has("z"):
                t.fail(None, "missing key 'z' for a point mass on the wall")
            z = t.number("z", unit="m")
            if not 0.0 <= z <= cyl.length:
                t.fail("z", f"point mass off the surface: z = {z:g} m outside the wall [0, {cyl.length:g}] m")
        surface = t.string("surface", "mid" if location == "lip" else "outer", choices=("outer", "mid", "inner"))
        # removal = "elements": the (negative) mass is taken from the shell elements at the site
        # (fem.assembly.removal: M stays positive definite up to the elements' own mass)
        removal = t.string("removal", "point", choices=("point", "elements"))
        if removal == "elements" and mass > 0.0:
            t.fail("removal", f"removal = \"elements\" takes material away: mass must be ≤ 0 (minus the removed "
                              f"mass), got {mass:g} kg")
        masses.append(PointMassSpec(mass, theta, z, location, surface, removal))
    harmonics = []
    for t in tab.tables("thickness_harmonics", ("order", "amplitude", "phase_deg")):
        if not t.has("order") or not t.has("amplitude"):
            t.fail(None, "a thickness harmonic needs 'order' and 'amplitude' (relative)")
        order = t.integer("order", minimum=1)
        amp = t.number("amplitude", nonnegative=True)
        harmonics.append(ThicknessHarmonic(order, amp, math.radians(t.number("phase_deg", 0.0))))
    if sum(h.amplitude for h in harmonics) >= 1.0:
        tab.fail("thickness_harmonics", "the thickness harmonics' amplitudes sum to ≥ 1: the wall thickness would vanish")
    ovality = None
    if tab.has("ovality"):
        t = tab.table("ovality", ("amplitude", "phase_deg"))
        amp = t.number("amplitude", 0.0, nonnegative=True, unit="m")
        if amp >= 0.1 * cyl.mean_radius:
            t.fail("amplitude", f"ovality {amp:g} m is not small compared with the radius (≥ 10 %)")
        ovality = Ovality(amp, math.radians(t.number("phase_deg", 0.0)))
    return Imperfections(tuple(masses), tuple(harmonics), ovality)


def _read_damping(root: _Table) -> Damping:
    t = root.table("damping", ("quality_factor", "tau_1", "tau_2", "axis_deg"))
    if t.has("quality_factor") and (t.has("tau_1") or t.has("tau_2")):
        t.fail("tau_1", "give either quality_factor or the time constants tau_1, tau_2, not both")
    if t.has("tau_1") or t.has("tau_2"):
        if not (t.has("tau_1") and t.has("tau_2")):
            t.fail("tau_2" if t.has("tau_1") else "tau_1", "give both tau_1 and tau_2 [s]")
        return Damping(None, t.number("tau_1", positive=True, unit="s"), t.number("tau_2", positive=True, unit="s"),
                       math.radians(t.number("axis_deg", 0.0)))
    if t.has("axis_deg"):
        t.fail("axis_deg", "a damping axis needs the time constants tau_1, tau_2")
    return Damping(t.number("quality_factor", 2400.0, positive=True))


def _read_mesh(root: _Table) -> MeshSpec:
    d = MeshSpec()
    keys = tuple(MeshSpec.__dataclass_fields__)
    t = root.table("mesh", keys)
    values = {}
    for k in keys:
        if k == "curved_margin":
            values[k] = t.number(k, d.curved_margin, positive=True)
        elif k == "flat_step":
            values[k] = t.number(k, d.flat_step, nonnegative=True, unit="m")
        elif k in ("corner_radial_elements", "foot_stub_layers"):
            values[k] = t.integer(k, getattr(d, k), minimum=0)
        elif k == "foot_stub_height":
            values[k] = t.number(k, d.foot_stub_height, nonnegative=True, unit="m")
        elif k == "stub_tie":
            values[k] = t.string(k, d.stub_tie, choices=("rigid", "distributing"))
        else:
            values[k] = t.integer(k, getattr(d, k), minimum=1)
    if values["foot_stub_layers"] > 0 and values["foot_stub_height"] <= 0:
        t.fail("foot_stub_height", "a foot stub (foot_stub_layers ≥ 1) needs a height > 0 "
                                   "(foot_stub_layers = 0: the shell stands on the base)")
    if values["order"] != 2:
        t.fail("order", f"only quadratic elements (order = 2) are implemented, got {values['order']}")
    if values["n_circumferential"] < 16:
        t.fail("n_circumferential", f"mesh too coarse for the n = 2 mode: {values['n_circumferential']} "
                                    "elements around give fewer than 8 per circumferential wavelength (need ≥ 16)")
    return MeshSpec(**values)


def _read_analysis(root: _Table) -> Analysis:
    t = root.table("analysis", ("run", "output", "n_modes", "max_dofs"))
    run = t.raw("run", list(Analysis.run))
    if not isinstance(run, list) or not all(isinstance(r, str) for r in run):
        t.fail("run", f"expected a list of analysis names from {', '.join(ANALYSES)}")
    for r in run:
        if r not in ANALYSES:
            near = difflib.get_close_matches(r, ANALYSES, n=1, cutoff=0.5)
            t.fail("run", f"unknown analysis '{r}'" + (f" (did you mean '{near[0]}'?)" if near else f" (known: {', '.join(ANALYSES)})"))
    if len(set(run)) != len(run):
        t.fail("run", "an analysis is listed twice")
    output = t.string("output", "results")     # "" is refused by the commands unless -o is given
    return Analysis(tuple(run), output, t.integer("n_modes", 20, minimum=2),
                    t.integer("max_dofs", Analysis.max_dofs, minimum=1))


def mid_radius_at(cyl: Cylinder, imp: Imperfections, theta):
    """Mid-surface radius a(θ) = a0 + δ cos 2(θ - φ) (ovality) [m]; works on arrays."""
    import numpy as np
    theta = np.asarray(theta, dtype=float)
    a = np.full(theta.shape, cyl.mean_radius)
    if imp.ovality is not None:
        a = a + imp.ovality.amplitude * np.cos(2.0 * (theta - imp.ovality.phase))
    return a


def thickness_at(cyl: Cylinder, imp: Imperfections, theta):
    """Wall thickness h(θ) = h0 (1 + Σ a_k cos k(θ - φ_k)) [m]; works on arrays."""
    import numpy as np
    theta = np.asarray(theta, dtype=float)
    factor = np.ones(theta.shape)
    for hk in imp.thickness_harmonics:
        factor = factor + hk.amplitude * np.cos(hk.order * (theta - hk.phase))
    return cyl.wall_thickness * factor


def inner_radius_at(cyl: Cylinder, imp: Imperfections, theta):
    return mid_radius_at(cyl, imp, theta) - 0.5 * thickness_at(cyl, imp, theta)


def outer_radius_at(cyl: Cylinder, imp: Imperfections, theta):
    return mid_radius_at(cyl, imp, theta) + 0.5 * thickness_at(cyl, imp, theta)


# ----------------------------------------------------------------------------- TOML writer
def _toml_key(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else json.dumps(key, ensure_ascii=False)


def _toml_value(value) -> str:
    """A TOML literal: floats by ``repr`` (they round-trip exactly), strings as basic strings."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_toml_key(k)} = {_toml_value(v)}" for k, v in value.items()) + "}"
    raise GyrofemInputError(f"cannot write {type(value).__name__} value {value!r} to a case file")


def case_to_toml(data: dict, _path: tuple = ()) -> str:
    """Case-file text of a parsed case ``data`` (as ``tomllib.loads`` returns it): scalar keys first,
    then sub-tables ``[a.b]``, then arrays of tables ``[[a.b]]``; ``tomllib.loads`` of the result
    equals ``data``."""
    def is_table_array(v):
        return isinstance(v, list) and v and all(isinstance(x, dict) for x in v)

    lines = []
    scalars = [(k, v) for k, v in data.items() if not isinstance(v, dict) and not is_table_array(v)]
    if scalars and _path:
        lines.append(f"[{'.'.join(_toml_key(p) for p in _path)}]")
    lines += [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in scalars]
    out = "\n".join(lines) + ("\n" if lines else "")
    for k, v in data.items():
        if isinstance(v, dict):
            sub = case_to_toml(v, _path + (k,))
            if not sub.strip():                      # an empty table: keep its header
                sub = f"[{'.'.join(_toml_key(p) for p in _path + (k,))}]\n"
            out += ("\n" if out else "") + sub
        elif is_table_array(v):
            name = ".".join(_toml_key(p) for p in _path + (k,))
            for item in v:
                plain = {a: b for a, b in item.items() if not isinstance(b, dict)}
                out += ("\n" if out else "") + f"[[{name}]]\n" + "".join(
                    f"{_toml_key(a)} = {_toml_value(b)}\n" for a, b in plain.items())
                for a, b in item.items():
                    if isinstance(b, dict):
                        out += "\n" + case_to_toml(b, _path + (k, a))
    return out


# ----------------------------------------------------------------------------- entry points
def load_case_text(text: str, source: str = "<text>") -> Case:
    """Parse and validate a case given as TOML text (``source`` names it in error messages)."""
    if text.startswith("\ufeff"):     # UTF-8 byte-order mark (editors on Windows write one)
        text = text[1:]
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise GyrofemInputError(f"{source}: not valid TOML: {exc}") from None
    ctx = _Ctx(text, source)
    root = _Table(ctx, data, (), _TOP)

    head = root.table("case", ("name", "description"))
    name = head.string("name", Path(source).stem if source != "<text>" else "case")
    description = head.string("description", "")
    overrides = _read_materials(root)

    ct = root.table("cylinder", ("mean_radius", "wall_thickness", "length", "material"))
    cyl = Cylinder(ct.number("mean_radius", 10.0e-3, positive=True, unit="m"),
                   ct.number("wall_thickness", 0.5e-3, positive=True, unit="m"),
                   ct.number("length", 15.0e-3, positive=True, unit="m"),
                   _material_name(ct, "material", "steel", overrides))
    if cyl.wall_thickness >= cyl.mean_radius:
        ct.fail("wall_thickness", f"wall thickness {cyl.wall_thickness:g} m must be below the mean radius {cyl.mean_radius:g} m")
    youngs = getattr(_material_obj(cyl.material, overrides), "youngs_modulus", None)
    if youngs is None:
        ct.fail("material", f"'{cyl.material}' is not an isotropic (wall) material")

    st = root.table("supports", ("base", "lip"))
    supports = Supports(_read_support(st, "base", cyl, youngs), _read_support(st, "lip", cyl, youngs))

    base = None
    bt = root.table("base", ("disk_thickness", "stem_radius", "stem_length", "material", "model",
                             "superelement_cutoff_hz"))
    if supports.base.kind == "base-disk":
        base = BaseDisk(bt.number("disk_thickness", 6.0e-3, positive=True, unit="m"),
                        bt.number("stem_radius", 4.5e-3, positive=True, unit="m"),
                        bt.number("stem_length", 3.0e-3, positive=True, unit="m"),
                        _material_name(bt, "material", "steel", overrides),
                        bt.string("model", "superelement", choices=("superelement", "solid")),
                        bt.number("superelement_cutoff_hz", 2.0e5, positive=True, unit="Hz"))
        if getattr(_material_obj(base.material, overrides), "youngs_modulus", None) is None:
            bt.fail("material", f"'{base.material}' is not an isotropic (elastic) material: the base disk and stem are steel-like solids")
        if base.stem_radius >= 0.95 * cyl.inner_radius:
            bt.fail("stem_radius", f"stem radius {base.stem_radius:g} m must be below the wall's inner radius "
                                   f"{cyl.inner_radius:g} m (by 5 %)")
    elif bt.data:
        bt.fail(next(iter(bt.data)), f"a [base] table needs supports.base.type = \"base-disk\" (it is \"{supports.base.kind}\")")

    ctab, ceramics, nominal, bonding = _read_ceramics(root, cyl, overrides)
    flats = _read_flats(root, cyl, nominal, bonding)
    ceramics = _assign_flats(ctab, ceramics, flats, cyl)
    _check_ceramics_axial(ctab, ceramics, flats, cyl)
    _check_ceramic_overlaps(ctab, ceramics, flats, cyl)
    nets = _read_nets(root, ceramics)
    imperfections = _read_imperfections(root, cyl, overrides)
    for f in flats:
        inner = inner_radius_at(cyl, imperfections, f.theta)
        if f.plane_distance - inner <= 0.0:
            root.fail("imperfections" if imperfections.thickness_harmonics or imperfections.ovality else "flats",
                      f"flat {f.index} is deeper than the wall left by the imperfections at its centre")
    damping = _read_damping(root)
    rt = root.table("rotation", ("rate",))
    rotation_rate = rt.number("rate", 0.0, unit="rad/s")
    mesh = _read_mesh(root)
    analysis = _read_analysis(root)
    tolerances = _read_tolerances(root, ceramics, damping)
    return Case(name, description, cyl, supports, base, flats, ceramics, nets, imperfections,
                damping, rotation_rate, mesh, analysis, overrides, source, text, tolerances)


def load_case(path) -> Case:
    """Read and validate the case file at ``path``."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except IsADirectoryError:
        raise GyrofemInputError(f"{path}: is a folder, not a case file") from None
    except OSError as exc:
        raise GyrofemInputError(f"{path}: cannot read case file ({exc.strerror})") from None
    return load_case_text(decode_case_bytes(raw, str(path)), str(path))


def decode_case_bytes(raw: bytes, source: str) -> str:
    """Case-file bytes -> text: UTF-8, an optional UTF-8 byte-order mark dropped; anything else
    (another encoding, a binary file) is a one-line error naming the first bad byte's line."""
    if raw.startswith(b"\xef\xbb\xbf"):
        raw = raw[3:]
    if b"\x00" in raw:
        line = raw[:raw.index(b"\x00")].count(b"\n") + 1
        raise GyrofemInputError(f"{source}:{line}: not a text file (NUL byte): a case file is UTF-8 TOML text")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        raise GyrofemInputError(f"{source}:{line}: not UTF-8 text (byte 0x{raw[exc.start]:02x}): save the case "
                                "file as UTF-8 TOML") from None


def fail_at(case: Case, path: tuple, message: str):
    """Raise the one-line ``<file>:<line>: <key>: <message>`` error for a key path of a loaded
    case (checks made after loading, e.g. fem.preflight)."""
    _Ctx(case.text or "", case.source).fail(tuple(path), message)


def default_case() -> Case:
    """The reference device (all defaults)."""
    return load_case_text("", "<reference defaults>")


# ----------------------------------------------------------------------------- [tolerances]
# Manufacturing tolerances for Monte-Carlo studies (fem/studies/tolerance.py). Kept apart from
# the case's own sections: the nominal device is everything above; [tolerances] only says how
# each imperfection scatters around it. A distribution is an inline table:
#
#     {dist = "normal", sigma = S, mean = 0}
#     {dist = "truncnormal", sigma = S, mean = 0, low = A, high = B}   (at least one bound)
#     {dist = "uniform", low = A, high = B}
#
# in the key's unit (``*_deg`` degrees, lengths m, masses kg, ``tau_*`` s; material scatter is
# relative: the property is multiplied by 1 + x).
DISTRIBUTIONS = ("normal", "truncnormal", "uniform")
TOLERANCE_SCHEMES = ("open-loop", "damping-loop", "ftr")


@dataclass(frozen=True)
class Distribution:
    """One scalar distribution; ``ppf(u, scale)`` maps u ∈ (0, 1) to a value, the width (σ, the
    bounds' distance from the mean or the uniform half-width about its centre) × ``scale``."""
    kind: str
    mean: float = 0.0
    sigma: float = 0.0
    low: float = -math.inf
    high: float = math.inf

    @property
    def centre(self) -> float:
        return 0.5 * (self.low + self.high) if self.kind == "uniform" else self.mean

    def ppf(self, u, scale: float = 1.0):
        """Inverse CDF (vectorised): normal m + sσ Φ⁻¹(u); truncated normal
        m + sσ Φ⁻¹(Φ(α) + u(Φ(β) − Φ(α))), α, β = (bound − m)/σ; uniform c + s(low − c + u(high − low))."""
        import numpy as np
        from scipy.special import ndtr, ndtri
        u = np.asarray(u, dtype=float)
        if self.kind == "uniform":
            c = self.centre
            return c + scale * (self.low - c + u * (self.high - self.low))
        if self.kind == "normal":
            return self.mean + scale * self.sigma * ndtri(u)
        a = ndtr((self.low - self.mean) / self.sigma)
        b = ndtr((self.high - self.mean) / self.sigma)
        return self.mean + scale * self.sigma * ndtri(a + u * (b - a))

    def describe(self) -> str:
        if self.kind == "uniform":
            return f"uniform [{self.low:g}, {self.high:g}]"
        if self.kind == "normal":
            return f"normal {self.mean:g} ± {self.sigma:g} (1σ)"
        return f"truncated normal {self.mean:g} ± {self.sigma:g} (1σ) in [{self.low:g}, {self.high:g}]"


@dataclass(frozen=True)
class ToleranceParameter:
    """One scattered scalar. ``target`` says what it changes (fem/studies/sampling.apply):
    ("ceramic", k, "dtheta"|"dz"|"rotation"), ("plate_material", k, "e31"|"eps33"|"s11"),
    ("steel", "youngs_modulus"|"poisson_ratio"|"density"), ("point_mass", i, "mass"|"theta"),
    ("harmonic", i, "amplitude"|"phase"), ("ovality", "amplitude"|"phase"),
    ("damping", "tau_1"|"tau_2"|"axis"). Angles are stored in degrees as written; ``group``
    is the tolerance it belongs to (the unit of the Sobol indices)."""
    name: str
    group: str
    dist: Distribution
    target: tuple
    unit: str


@dataclass(frozen=True)
class ToleranceSpec:
    """Acceptance of one resonator: split ≤ max_split_hz and |zero-rate offset| ≤ max_zro (with
    ``scheme``; damping loop with ``added_damping`` × the mean damping)."""
    max_split_hz: float = 1.0
    max_zero_rate_offset_deg_per_s: float = 1.0
    scheme: str = "ftr"
    added_damping: float = 1.0


@dataclass(frozen=True)
class PointMassTolerance:
    location: str
    z: float
    surface: str


@dataclass(frozen=True)
class Tolerances:
    seed: int
    parameters: tuple                 # ToleranceParameter, in a fixed order
    spec: ToleranceSpec
    yield_scales: tuple
    point_masses: tuple = ()          # PointMassTolerance per [[tolerances.point_masses]]
    harmonic_orders: tuple = ()       # order per [[tolerances.thickness_harmonics]]

    @property
    def groups(self) -> tuple:
        out = []
        for p in self.parameters:
            if p.group not in out:
                out.append(p.group)
        return tuple(out)


def _read_distribution(tab: _Table, key: str, *, nonnegative: bool = False, unit: str = "") -> Distribution | None:
    if not tab.has(key):
        return None
    path = tab.path + (key,)
    raw = tab.raw(key)
    if not isinstance(raw, dict):
        tab.ctx.fail(path, f"expected a distribution table such as {{dist = \"normal\", sigma = ...}}"
                           f"{f' in {unit}' if unit else ''}, got {raw!r}")
    t = _Table(tab.ctx, raw, path, ("dist", "mean", "sigma", "low", "high"))
    if not t.has("dist"):
        t.fail(None, f"missing key 'dist' ({', '.join(DISTRIBUTIONS)})")
    kind = t.string("dist", choices=DISTRIBUTIONS)
    if kind == "uniform":
        for k in ("mean", "sigma"):
            if t.has(k):
                t.fail(k, "a uniform distribution takes low and high only")
        if not (t.has("low") and t.has("high")):
            t.fail(None, "a uniform distribution needs low and high")
        low, high = t.number("low", unit=unit), t.number("high", unit=unit)
        if not high > low:
            t.fail("high", f"high must be above low ({high:g} ≤ {low:g})")
        d = Distribution("uniform", low=low, high=high)
    else:
        if not t.has("sigma"):
            t.fail(None, f"a {kind} distribution needs sigma (its standard deviation{f' in {unit}' if unit else ''})")
        sigma = t.number("sigma", positive=True, unit=unit)
        mean = t.number("mean", 0.0, unit=unit)
        if kind == "normal":
            for k in ("low", "high"):
                if t.has(k):
                    t.fail(k, "bounds need dist = \"truncnormal\"")
            d = Distribution("normal", mean=mean, sigma=sigma)
        else:
            if not (t.has("low") or t.has("high")):
                t.fail(None, "a truncnormal distribution needs low and/or high")
            low, high = t.number("low", -math.inf, unit=unit), t.number("high", math.inf, unit=unit)
            if not low <= mean <= high or not low < high:
                t.fail("low" if mean < low or not low < high else "high", f"the mean {mean:g} must lie in [low, high] and low < high")
            d = Distribution("truncnormal", mean=mean, sigma=sigma, low=low, high=high)
    if nonnegative and (d.kind == "normal" or d.low < 0):
        t.fail("dist", "this quantity cannot be negative: use uniform or truncnormal with low ≥ 0")
    return d


def _read_tolerances(root: _Table, ceramics: tuple, damping: Damping) -> Tolerances | None:
    if not root.has("tolerances"):
        return None
    tab = root.table("tolerances", ("seed", "yield_scales", "spec", "ceramics", "steel", "point_masses",
                                    "thickness_harmonics", "ovality", "damping"))
    if not tab.has("seed"):
        tab.fail(None, "missing key 'seed' (a non-negative integer: the study's random seed)")
    seed = tab.integer("seed", minimum=0)
    scales = tab.raw("yield_scales", [0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0])
    if (not isinstance(scales, list) or not scales
            or not all(isinstance(s, (int, float)) and not isinstance(s, bool) and s > 0 for s in scales)):
        tab.fail("yield_scales", "expected a non-empty list of positive tolerance scale factors")
    st = tab.table("spec", ("max_split_hz", "max_zero_rate_offset_deg_per_s", "scheme", "added_damping"))
    spec = ToleranceSpec(st.number("max_split_hz", 1.0, positive=True, unit="Hz"),
                         st.number("max_zero_rate_offset_deg_per_s", 1.0, positive=True, unit="deg/s"),
                         st.string("scheme", "ftr", choices=TOLERANCE_SCHEMES),
                         st.number("added_damping", 1.0, nonnegative=True))
    params = []

    def add(name, group, d, target, unit):
        if d is not None:
            params.append(ToleranceParameter(name, group, d, target, unit))

    ct = tab.table("ceramics", ("plates", "dtheta_deg", "dz", "rotation_deg", "e31", "eps33", "s11"))
    plates = ct.raw("plates", [c.index for c in ceramics])
    if not isinstance(plates, list) or not all(isinstance(k, int) and not isinstance(k, bool) for k in plates):
        ct.fail("plates", "expected a list of ceramic indices (1-based)")
    for k in plates:
        if not 1 <= k <= len(ceramics):
            ct.fail("plates", f"no ceramic {k} (there are {len(ceramics)})")
    if len(set(plates)) != len(plates):
        ct.fail("plates", "a ceramic is listed twice")
    spec_keys = (("dtheta_deg", "dtheta", "deg", "ceramic", "plate Δθ"), ("dz", "dz", "m", "ceramic", "plate Δz"),
                 ("rotation_deg", "rotation", "deg", "ceramic", "plate rotation"),
                 ("e31", "e31", "relative", "plate_material", "plate e31"),
                 ("eps33", "eps33", "relative", "plate_material", "plate ε33"),
                 ("s11", "s11", "relative", "plate_material", "plate s11"))
    for key, what, unit, kind, group in spec_keys:
        d = _read_distribution(ct, key, unit=unit)
        if d is not None and kind == "plate_material" and d.low <= -1.0 and d.kind != "normal":
            ct.fail(key, "relative scatter must stay above -1 (low > -1)")
        for k in plates:
            add(f"ceramic{k}.{key}", group, d, (kind, k, what), unit)
    sm = tab.table("steel", ("youngs_modulus", "poisson_ratio", "density"))
    for key in ("youngs_modulus", "poisson_ratio", "density"):
        add(f"steel.{key}", f"steel {key.replace('_', ' ')}", _read_distribution(sm, key, unit="relative"),
            ("steel", key), "relative")
    masses = []
    for i, t in enumerate(tab.tables("point_masses", ("mass", "theta_deg", "location", "z", "surface"))):
        if not t.has("mass"):
            t.fail(None, "missing key 'mass' (a distribution in kg)")
        location = t.string("location", "lip", choices=("lip", "wall"))
        if location == "wall" and not t.has("z"):
            t.fail(None, "missing key 'z' for a point mass on the wall")
        if location == "lip" and t.has("z"):
            t.fail("z", "a lip mass sits at z = L: remove z or use location = \"wall\"")
        z = t.number("z", math.nan, unit="m")
        surface = t.string("surface", "mid" if location == "lip" else "outer", choices=("outer", "mid", "inner"))
        masses.append(PointMassTolerance(location, z, surface))
        group = f"point mass {i + 1}"
        add(f"mass{i + 1}.mass", group, _read_distribution(t, "mass", nonnegative=True, unit="kg"), ("point_mass", i, "mass"), "kg")
        theta = _read_distribution(t, "theta_deg", unit="deg") or Distribution("uniform", low=0.0, high=360.0)
        add(f"mass{i + 1}.theta_deg", group, theta, ("point_mass", i, "theta"), "deg")
    orders = []
    for i, t in enumerate(tab.tables("thickness_harmonics", ("order", "amplitude", "phase_deg"))):
        if not t.has("order") or not t.has("amplitude"):
            t.fail(None, "a thickness harmonic tolerance needs 'order' (1..6) and 'amplitude' (a distribution, relative)")
        order = t.integer("order", minimum=1)
        if order > 6:
            t.fail("order", f"thickness harmonics 1..6 are supported, got {order}")
        if order in orders:
            t.fail("order", f"harmonic {order} is listed twice")
        orders.append(order)
        group = f"thickness harmonic {order}"
        add(f"h{order}.amplitude", group, _read_distribution(t, "amplitude", unit="relative"), ("harmonic", i, "amplitude"), "relative")
        phase = _read_distribution(t, "phase_deg", unit="deg") or Distribution("uniform", low=0.0, high=360.0 / order)
        add(f"h{order}.phase_deg", group, phase, ("harmonic", i, "phase"), "deg")
    if tab.has("ovality"):
        ot = tab.table("ovality", ("amplitude", "phase_deg"))
        if not ot.has("amplitude"):
            ot.fail(None, "missing key 'amplitude' (a distribution in m)")
        add("ovality.amplitude", "ovality", _read_distribution(ot, "amplitude", unit="m"), ("ovality", "amplitude"), "m")
        add("ovality.phase_deg", "ovality", _read_distribution(ot, "phase_deg", unit="deg")
            or Distribution("uniform", low=0.0, high=180.0), ("ovality", "phase"), "deg")
    dt = tab.table("damping", ("tau_1", "tau_2", "axis_deg"))
    if dt.data:
        if damping.tau_1 is None and not (dt.has("tau_1") and dt.has("tau_2")):
            dt.fail(next(iter(dt.data)), "the case's damping is a quality factor: give distributions of both tau_1 and tau_2 (with their means, s)")
        for key, what, unit in (("tau_1", "tau_1", "s"), ("tau_2", "tau_2", "s"), ("axis_deg", "axis", "deg")):
            d = _read_distribution(dt, key, unit=unit, nonnegative=key != "axis_deg")
            if d is not None and key != "axis_deg" and d.kind != "uniform" and d.low <= 0:
                dt.fail(key, "a time constant must stay positive: use truncnormal with low > 0 or uniform")
            add(f"damping.{key}", "damping asymmetry", d, ("damping", what), unit)
    if not params:
        tab.fail(None, "no tolerance given (ceramics, steel, point_masses, thickness_harmonics, ovality or damping)")
    return Tolerances(seed, tuple(params), spec, tuple(float(s) for s in scales), tuple(masses), tuple(orders))


DEFAULT_CASE = "reference_vcg.toml"


def embedded_case_text(name: str = DEFAULT_CASE) -> str:
    """Text of a case file shipped inside the package (``cases/`` installed as ``fem.cases``)."""
    from importlib import resources
    return resources.files("gyrofem.cases").joinpath(name).read_text(encoding="utf-8")


def embedded_case(name: str = DEFAULT_CASE) -> Case:
    """The validated :class:`Case` of a case file shipped in the package (default: the reference
    device, ``cases/reference_vcg.toml``); its source reads ``<embedded NAME>``. The one way the
    API, the main job and every subcommand get the default case."""
    return load_case_text(embedded_case_text(name), f"<embedded {name}>")


def embedded_case_path(name: str = DEFAULT_CASE) -> str:
    """Path of a case file shipped in the package (``cases/`` installed as ``gyrofem.cases``), so
    defaults work from an installed package too, not only from a source checkout."""
    from importlib import resources
    return str(resources.files("gyrofem.cases").joinpath(name))
#: The strict readers, for other strict TOML formats (gyrofem.studies.measured): ``ErrorContext(text,
#: source)`` locates keys by line; ``StrictTable(ctx, data, path, allowed)`` consumes a table key by
#: key and rejects unknown keys (with the nearest valid one suggested).
ErrorContext = _Ctx
StrictTable = _Table
