"""Sampling of manufacturing tolerances and the imperfect case of one sample.

A study with D scattered parameters (``Case.tolerances.parameters``, in their fixed order) maps
each sample index i to a point u_i of the unit cube (0, 1)^D and then through each parameter's
inverse CDF (``Distribution.ppf``) to physical values. u_i comes from its own generator
``numpy.random.default_rng(SeedSequence(seed, spawn_key=(i,)))`` — the i-th child of the study's
seed sequence — so a sample's values depend on (seed, i) only: not on how many samples are run,
on which worker runs it or in which order. A tolerance scale factor s (yield curves) uses the
same u_i and multiplies every imperfection whose nominal is zero by s, scales a damping time
constant's spread about its centre, and leaves phases and angles of placement alone.

``apply(case, values)`` returns the imperfect device as a :class:`ScatteredCase`: plate
misplacements added to the case's own, point masses and thickness harmonics appended, ovality
added as a phasor (a cos 2(θ − φ) + b cos 2(θ − ψ) is one cos 2θ-harmonic), relative material
scatter multiplied in (plate e31 → e31_scale, ε33 → eps33T_rel, s11 → s11E with s66E =
2(s11E − s12E) kept transversely isotropic; steel E, ν, ρ of the wall), damping time constants
replaced. Per-plate materials are carried by the case (``plate_overrides``) and named
``<material>#<k>`` on the mesh's ceramic parts (:func:`tag_plate_materials`), so
``fem.assembly.assemble`` (which asks ``case.material(part.material)``) gets each plate its own
constants.

Steel scatter is the **wall's** (the shell's material, ``wall_overrides``, named
``<material>#wall`` on the shell mesh): a base disk of the same steel keeps its nominal
constants, so one base superelement (one cache entry, fem/assembly/superelement.py) serves every
sample of a study. Scattering the base too would make each sample's superelement new (a
generation pass per sample, 16 s CPU on the reference device). What that leaves out
(``python bench/tolerance.py base-steel``, reference device): the base's E + 1 % raises the
n = 2 pair's frequency as much as the wall's E + 1 % does (+0.25 % each; the base carries 49 %
of a uniform change), but it does not split the pair (the base stays axisymmetric: split and
Bryan factor change by < 3·10⁻⁵ Hz and 1·10⁻⁴ relative) — so split, mode angle and zero-rate
offset are the wall's, while a frequency scatter from steel shared by wall and base would be
about twice the wall's alone.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from gyrofem.fem.case import (Case, Damping, Ovality, PointMassSpec, ThicknessHarmonic, _assign_flats,
                      _check_ceramic_overlaps, _check_ceramics_axial, _Ctx, _Table)
from gyrofem.fem.errors import GyrofemInputError

_FIELDS = {"e31": "e31_scale", "eps33": "eps33T_rel", "s11": "s11E"}


def unit_sample(seed: int, index: int, dim: int) -> np.ndarray:
    """u_i ∈ (0, 1)^dim of sample ``index`` (independent of every other sample)."""
    rng = np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(int(index),)))
    u = rng.random(dim)
    return np.where(u == 0.0, 0.5 ** 53, u)     # ppf(0) = -inf for a normal


#: parameters that are angles of where an imperfection sits (never scaled)
_PLACEMENT = {("harmonic", "phase"), ("point_mass", "theta"), ("ovality", "phase"), ("damping", "axis")}


def scaled(parameter, value, u, scale: float):
    """The value of ``parameter`` at u with its tolerance × ``scale``: an imperfection whose
    nominal is zero (misplacements, material scatter, masses, amplitudes) is multiplied by s
    (the tolerance tightened or widened about the perfect device); a damping time constant is
    scaled about its distribution's centre; a phase or angle of placement is not scaled."""
    t = parameter.target
    key = (t[0], t[-1])
    if key in _PLACEMENT or scale == 1.0:
        return value
    if t[0] == "damping":
        return parameter.dist.ppf(u, scale)
    return scale * value


def values_from_unit(parameters, u, scale: float = 1.0) -> np.ndarray:
    """Physical values (D,) — or (S, D) for u of shape (S, D) — of the parameters at u, with
    every tolerance × ``scale`` (:func:`scaled`)."""
    u = np.asarray(u, dtype=float)
    cols = [np.asarray(scaled(p, p.dist.ppf(u[..., j]), u[..., j], scale), float) for j, p in enumerate(parameters)]
    return np.stack(cols, axis=-1)


def sample_values(case: Case, index: int, scale: float = 1.0) -> np.ndarray:
    tol = case.tolerances
    return values_from_unit(tol.parameters, unit_sample(tol.seed, index, len(tol.parameters)), scale)


@dataclasses.dataclass(frozen=True)
class ScatteredCase(Case):
    """A Case whose plates may each have their own material constants: ``plate_overrides`` =
    ((k, ((key, value), ...)), ...) applied on top of the case's overrides of the plate's
    material; a mesh part's material ``"<name>#<k>"`` selects plate k's. ``wall_overrides`` =
    ((key, value), ...) likewise for the wall's material, selected by ``"<name>#wall"``."""
    plate_overrides: tuple = ()
    wall_overrides: tuple = ()

    def material(self, name: str):
        if "#" in name:
            from gyrofem.fem.materials import canonical_name, get_material
            base, k = name.rsplit("#", 1)
            ov = dict(self.material_overrides.get(canonical_name(base)) or {})
            ov.update(dict(self.wall_overrides) if k == "wall" else dict(dict(self.plate_overrides).get(int(k), ())))
            return get_material(base, ov)
        return super().material(name)


def tag_plate_materials(mesh, case):
    """The mesh with each scattered plate's part material renamed ``<material>#<k>`` and, when
    the wall's steel is scattered, the shell's material ``<material>#wall``."""
    own = dict(getattr(case, "plate_overrides", ()) or ())
    if own:
        from gyrofem.fem.assembly.assemble import ceramic_index
        solids = tuple(dataclasses.replace(p, material=f"{p.material}#{ceramic_index(p)}")
                       if ceramic_index(p) in own else p for p in mesh.solids)
        mesh = dataclasses.replace(mesh, solids=solids)
    if getattr(case, "wall_overrides", ()):
        shell = mesh.shell
        mesh = dataclasses.replace(mesh, shell=dataclasses.replace(shell, material=f"{shell.material or case.cylinder.material}#wall"))
    return mesh


def _check_plates(case: Case, ceramics: tuple) -> tuple:
    """The case loader's plate checks (inside its flat, off the lip and base, no overlap)."""
    tab = _Table(_Ctx("", "tolerance sample"), {}, ("ceramics",), ())
    tab.entry = {}
    if any(c.bonding == "flat" for c in ceramics):
        ceramics = _assign_flats(tab, tuple(dataclasses.replace(c, flat=None) for c in ceramics),
                                 case.flats, case.cylinder)
    _check_ceramics_axial(tab, ceramics, case.flats, case.cylinder)
    _check_ceramic_overlaps(tab, ceramics, case.flats, case.cylinder)
    return ceramics


def apply(case: Case, values) -> ScatteredCase:
    """The imperfect device of one sample (see the module docstring). ``values`` (D,) in the
    order of ``case.tolerances.parameters``. Raises GyrofemInputError for an impossible sample
    (a plate pushed off its flat, a wall thinned to nothing, a non-positive time constant)."""
    tol = case.tolerances
    values = np.asarray(values, dtype=float)
    cer = {c.index: dict(dtheta=c.dtheta, dz=c.dz, rotation=c.rotation) for c in case.ceramics}
    plates: dict = {}
    steel: dict = {}
    masses = [dict(mass=0.0, theta=0.0) for _ in tol.point_masses]
    harm = [dict(amplitude=0.0, phase=0.0) for _ in tol.harmonic_orders]
    oval = dict(amplitude=0.0, phase=0.0)
    damp: dict = {}
    for p, v in zip(tol.parameters, values):
        t = p.target
        v = float(v)
        if t[0] == "ceramic":
            cer[t[1]][t[2]] += math.radians(v) if t[2] in ("dtheta", "rotation") else v
        elif t[0] == "plate_material":
            plates.setdefault(t[1], {})[t[2]] = v
        elif t[0] == "steel":
            steel[t[1]] = v
        elif t[0] == "point_mass":
            masses[t[1]][t[2]] = v
        elif t[0] == "harmonic":
            harm[t[1]][t[2]] = v
        elif t[0] == "ovality":
            oval[t[1]] = v
        elif t[0] == "damping":
            damp[t[1]] = v
    ceramics = tuple(dataclasses.replace(c, **cer[c.index]) for c in case.ceramics)
    if any(abs(cer[c.index]["rotation"]) > math.radians(45.0) for c in case.ceramics):
        raise GyrofemInputError("tolerance sample: a plate rotation beyond ±45°")
    ceramics = _check_plates(case, ceramics)

    overrides = {k: dict(v) for k, v in case.material_overrides.items()}
    wall = {}
    if steel:       # the wall's material only (module docstring): the base keeps its superelement
        wall_mat = case.material(case.cylinder.material)
        wall = {name: float(getattr(wall_mat, name)) * (1.0 + x) for name, x in sorted(steel.items())}
    plate_overrides = []
    for k, scat in sorted(plates.items()):
        c = next(c for c in ceramics if c.index == k)
        mat = case.material(c.material)
        data = mat.strain_charge
        ov = {}
        for what, x in scat.items():
            if x <= -1.0:
                raise GyrofemInputError(f"tolerance sample: plate {k} {what} scatter {x:g} ≤ -1")
            if what == "e31":
                ov["e31_scale"] = mat.e31_scale * (1.0 + x)
            elif what == "eps33":
                ov["eps33T_rel"] = data.eps33T_rel * (1.0 + x)
            else:
                ov["s11E"] = data.s11E * (1.0 + x)
                ov["s66E"] = 2.0 * (ov["s11E"] - data.s12E)
        plate_overrides.append((k, tuple(sorted(ov.items()))))

    imp = case.imperfections
    pm = list(imp.point_masses)
    for spec, m in zip(tol.point_masses, masses):
        if m["mass"] > 0.0:
            z = case.cylinder.length if spec.location == "lip" else spec.z
            pm.append(PointMassSpec(m["mass"], math.radians(m["theta"]) % (2 * math.pi), z, spec.location, spec.surface))
    th = list(imp.thickness_harmonics)
    for order, h in zip(tol.harmonic_orders, harm):
        a, ph = h["amplitude"], math.radians(h["phase"])
        if a < 0.0:
            a, ph = -a, ph + math.pi / order
        if a > 0.0:
            th.append(ThicknessHarmonic(order, a, ph % (2 * math.pi / order)))
    if sum(h.amplitude for h in th) >= 1.0:
        raise GyrofemInputError("tolerance sample: the thickness harmonics' amplitudes sum to ≥ 1")
    ovality = imp.ovality
    if oval["amplitude"] != 0.0:
        z = oval["amplitude"] * np.exp(2j * math.radians(oval["phase"]))
        if ovality is not None:
            z = z + ovality.amplitude * np.exp(2j * ovality.phase)
        ovality = Ovality(float(abs(z)), float(np.angle(z) / 2.0) % math.pi)
    imperfections = dataclasses.replace(imp, point_masses=tuple(pm), thickness_harmonics=tuple(th), ovality=ovality)
    damping = case.damping
    if damp:
        t1 = damp.get("tau_1", damping.tau_1)
        t2 = damp.get("tau_2", damping.tau_2)
        axis = math.radians(damp["axis"]) if "axis" in damp else damping.axis
        if not (t1 > 0 and t2 > 0):
            raise GyrofemInputError(f"tolerance sample: non-positive damping time constant ({t1:g} s, {t2:g} s)")
        damping = Damping(None, float(t1), float(t2), float(axis))
    fields = {f.name: getattr(case, f.name) for f in dataclasses.fields(Case)}
    fields.update(ceramics=ceramics, material_overrides=overrides, imperfections=imperfections, damping=damping)
    return ScatteredCase(**fields, plate_overrides=tuple(plate_overrides), wall_overrides=tuple(wall.items()))
