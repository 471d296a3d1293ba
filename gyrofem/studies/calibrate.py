"""Calibration of a case to measurements: bounded least squares on the FE model (Loveday's dissertation, §4.4: the
support stiffness and the piezoelectric scale fitted by hand; here by scipy.optimize.least_squares).

Parameters (``PARAMETERS``): case dimensions and materials that need a new FE model
(``stem_radius``, ``disk_thickness``, ``stem_length``, ``support_stiffness`` — all base springs
scaled —, ``youngs_modulus`` and ``density`` of the wall/base steel, ``e31_scale`` and
``eps33_scale`` of the plates' material), entered as factors on the case's values; the equivalent
point mass on the lip (``point_mass``: mass [mg] and angle [deg], Fox's "equivalent point mass"
for the pair); the pair's damping (``damping``: τ₁, τ₂ [s], axis [deg]) or ``quality_factor``.

Forward model. For each set of FE parameters: mesh, assemble, the lowest modes (nets shorted)
with their factorization (cached). The point mass m at lip angle θ enters exactly as
M + m BᵀB (B: the quadratic lip-edge interpolation, gyrofem.studies.pair2.lip_point_map — no new
mesh, so θ is continuous) on the Ritz basis [modes, (K − σM)⁻¹[Θ, Bᵀ]] (fem.solvers.harmonic.ritz_model:
the static responses to the nets and to a point force at the mass hold the local distortion), on
which every quantity is a small dense problem:

* pair mean, split, mode angle (gyrofem.studies.pair2 on the two Ritz modes nearest the pair);
* other modes (n, m): the FE frequency (mean of a degenerate pair) shifted to first order by the
  mass, δ(ω²) = −ω² m |u_k(X)|²;
* k_eff of a net (eq. 2.19 in its frequency form, fem.solvers.harmonic.k_eff_from_frequencies): the pair
  member most coupled to the net, shorted vs open (Θ_j C_jj⁻¹ Θ_jᵀ added) on the Ritz basis;
* |v_s/v_d| at low frequency and near the pair (``transfer``), |Y| of a net: fem.solvers.harmonic's
  modal response on the Ritz model, structural damping from the case's Q (or from τ₁, τ₂:
  Q = ω̄ τ̄/2 with τ̄ the mean decay time);
* τ₁, τ₂, axis, Q: the damping parameters themselves (the FE model takes damping as input).

Fit: residuals r_i = (model_i − measured_i)/σ_i (angles wrapped: mode angle mod 90°, damping axis
mod 90°); ``least_squares(method="trf")`` with bounds and forward-difference Jacobian. At the
solution: covariance C = (JᵀJ)⁻¹ (J of the normalised residuals), standard errors √C_ii,
correlations C_ij/√(C_ii C_jj); a parameter is reported not identifiable when JᵀJ is
(numerically) singular along it or its correlation with another exceeds 0.995 in magnitude (e.g.
E and ρ from frequencies alone: frequencies depend on E/ρ, except through the plates).
"""
from __future__ import annotations

import math
import time
import tomllib
from dataclasses import dataclass, field, replace

import numpy as np
import scipy.sparse as sp

from gyrofem.fem.errors import GyrofemInputError
from gyrofem.fem.progress import log

#: parameter -> (kind, description, unit of the fitted value)
PARAMETERS = {
    "stem_radius": ("fe", "base stem radius", "m"),
    "disk_thickness": ("fe", "base disk thickness", "m"),
    "stem_length": ("fe", "base stem length", "m"),
    "support_stiffness": ("fe", "scale of the base-edge springs k_u, k_v, k_w, k_rot", "-"),
    "youngs_modulus": ("fe", "Young's modulus of the wall/base steel", "Pa"),
    "density": ("fe", "density of the wall/base steel", "kg/m³"),
    "e31_scale": ("fe", "scale of e31 of the plates", "-"),
    "eps33_scale": ("fe", "scale of ε33^T of the plates", "-"),
    "point_mass": ("mass", "equivalent point mass on the lip: mass [mg], angle [deg]", "mg, deg"),
    "damping": ("damping", "pair damping: tau_1 [s], tau_2 [s], axis [deg]", "s, s, deg"),
    "quality_factor": ("q", "quality factor of the pair", "-"),
}
MG = 1e-6


# ------------------------------------------------------------------------------ case editing
def _toml_value(v) -> str:
    import json
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(type(v))


def dump_toml(data: dict, prefix: str = "") -> str:
    """TOML text of a case-like nested dict (scalars, lists of scalars, tables, arrays of tables)."""
    out = []
    scalars = {k: v for k, v in data.items() if not isinstance(v, dict) and not (isinstance(v, list) and v and isinstance(v[0], dict))}
    if scalars and prefix:
        out.append(f"[{prefix}]")
    for k, v in scalars.items():
        out.append(f"{_key(k)} = {_toml_value(v)}")
    if scalars:
        out.append("")
    for k, v in data.items():
        name = f"{prefix}.{_key(k)}" if prefix else _key(k)
        if isinstance(v, dict):
            out.append(dump_toml(v, name))
        elif isinstance(v, list) and v and isinstance(v[0], dict):
            for item in v:
                out.append(f"[[{name}]]")
                out.append(dump_toml(item, "").rstrip())
                out.append("")
    return "\n".join(out)


def _key(k: str) -> str:
    return k if k.replace("_", "").replace("-", "").isalnum() else f'"{k}"'


def case_data(case) -> dict:
    return tomllib.loads(case.text or "")


def _ceramic_material(case) -> str:
    return case.ceramics[0].material if case.ceramics else "PZT-5A"


def edited_case_text(case, fe: dict, point_mass=None, damping=None, quality_factor=None, header: str = "") -> str:
    """The case text with the FE parameter factors ``fe`` applied, the equivalent point mass
    (mass [kg], θ [rad]) appended and the damping replaced."""
    from gyrofem.fem.materials import get_material
    d = case_data(case)
    if any(k in fe for k in ("stem_radius", "disk_thickness", "stem_length")):
        if case.base is None:
            raise GyrofemInputError(f"{case.source}: base dimensions are calibration parameters only for a base-disk support")
        b = d.setdefault("base", {})
        for k in ("stem_radius", "disk_thickness", "stem_length"):
            if k in fe:
                b[k] = float(getattr(case.base, k) * fe[k])
    if "support_stiffness" in fe:
        sup = case.supports.base
        if sup.kind != "springs":
            raise GyrofemInputError(f"{case.source}: support_stiffness needs supports.base.type = \"springs\"")
        t = d.setdefault("supports", {}).setdefault("base", {})
        t["nondimensional"] = False
        for k in ("k_u", "k_v", "k_w", "k_rot"):
            t[k] = float(getattr(sup, k) * fe["support_stiffness"])
    mats = d.setdefault("materials", {})
    steel = case.material(case.cylinder.material)
    for k, attr in (("youngs_modulus", "youngs_modulus"), ("density", "density")):
        if k in fe:
            mats.setdefault(case.cylinder.material, {})[attr] = float(getattr(steel, attr) * fe[k])
    cer = _ceramic_material(case)
    if "e31_scale" in fe:
        mats.setdefault(cer, {})["e31_scale"] = float(case.material(cer).e31_scale * fe["e31_scale"])
    if "eps33_scale" in fe:
        base_eps = case.material_overrides.get(cer.lower().replace("-", ""), {}).get(
            "eps33T_rel", get_material(cer, None).strain_charge.eps33T_rel)
        mats.setdefault(cer, {})["eps33T_rel"] = float(base_eps * fe["eps33_scale"])
    if not mats:
        d.pop("materials")
    if point_mass is not None:
        m, th = point_mass
        imp = d.setdefault("imperfections", {})
        imp.setdefault("point_masses", []).append({"mass": float(m), "theta_deg": float(math.degrees(th)),
                                                   "location": "lip", "surface": "mid"})
    if damping is not None:
        d["damping"] = {"tau_1": float(damping[0]), "tau_2": float(damping[1]), "axis_deg": float(damping[2])}
    if quality_factor is not None:
        d["damping"] = {"quality_factor": float(quality_factor)}
    return (header + "\n" if header else "") + dump_toml(d)


# ------------------------------------------------------------------------------ forward model
@dataclass
class _FE:
    case: object
    mesh: object
    model: object
    modes: object
    pair: object


class Forward:
    """Predicted measured quantities for parameter values (see the module docstring)."""

    def __init__(self, case, meas, parameters, n_modes: int = 12, fixed_masses=()):
        from gyrofem.studies.measured import check_nets
        for p in parameters:
            if p not in PARAMETERS:
                raise GyrofemInputError(f"calibrate: unknown parameter '{p}' (known: {', '.join(PARAMETERS)})")
        if "damping" in parameters and "quality_factor" in parameters:
            raise GyrofemInputError("calibrate: fit either damping (tau_1, tau_2, axis) or quality_factor, not both")
        self.case, self.meas, self.parameters, self.n_modes = case, meas, list(parameters), n_modes
        # lip point masses (mass [kg], θ [rad]) held fixed and applied like the fitted one
        self.fixed_masses = tuple((float(m), float(t)) for m, t in fixed_masses)
        self._cache: dict = {}
        self.evaluations = 0
        self.fe_solves = 0
        wired = {k for net in case.nets for k in net.members}
        check_nets(meas, [n.name for n in case.nets] + [f"ceramic_{c.index}" for c in case.ceramics if c.index not in wired])

    # vector layout
    def names(self) -> list:
        out = []
        for p in self.parameters:
            out += {"point_mass": ["point_mass_mg", "point_mass_angle_deg"],
                    "damping": ["tau_1_s", "tau_2_s", "damping_axis_deg"]}.get(p, [p])
        return out

    def unpack(self, x) -> dict:
        x = list(np.asarray(x, float))
        out = {"fe": {}, "mass": None, "damping": None, "q": None}
        for p in self.parameters:
            kind = PARAMETERS[p][0]
            if kind == "fe":
                out["fe"][p] = x.pop(0)
            elif kind == "mass":
                out["mass"] = (x.pop(0) * MG, math.radians(x.pop(0)))
            elif kind == "damping":
                out["damping"] = (x.pop(0), x.pop(0), x.pop(0))
            else:
                out["q"] = x.pop(0)
        return out

    def fe(self, factors: dict) -> _FE:
        key = tuple(sorted((k, round(float(v), 12)) for k, v in factors.items() if v != 1.0))
        if key not in self._cache:
            from gyrofem.fem.case import load_case_text
            from gyrofem.studies.pair2 import solve_case
            case = load_case_text(edited_case_text(self.case, dict(key)), self.case.source) if key else self.case
            t = time.perf_counter()
            mesh, model, modes, pair, _ = solve_case(case, self.n_modes)
            self.fe_solves += 1
            log(f"calibrate: FE solve {self.fe_solves} ({', '.join(f'{k} × {v:.6g}' for k, v in key) or 'case values'}): "
                f"{time.perf_counter() - t:.1f} s")
            self._cache[key] = _FE(case, mesh, model, modes, pair)
            if len(self._cache) > 6:            # each entry holds a factorization (≈ 100-200 MB)
                self._cache.pop(next(iter(self._cache)))
        return self._cache[key]

    def predict(self, x) -> np.ndarray:
        from gyrofem.fem.solvers.harmonic import StructuralDamping, k_eff_from_frequencies, modal_response, ritz_model
        from gyrofem.fem.reduction.two_mode import lip_fourier
        from gyrofem.studies.pair2 import lip_point_map, polar_frame, split_vector
        self.evaluations += 1
        self._responses = {}
        u = self.unpack(x)
        fe = self.fe(u["fe"])
        model, ms, pair = fe.model, fe.modes, fe.pair
        geo = _geometry(model)
        lumped = ([u["mass"]] if u["mass"] is not None else []) + list(self.fixed_masses)
        maps = [lip_point_map(fe.mesh, model, th) for _, th in lumped]
        if lumped:
            mod_m = replace(model, M=(model.M + sum(m * (B.T @ B) for (m, _), B in zip(lumped, maps))).tocsr())
            extra = np.asarray(sp.vstack(maps).todense()).T
        else:
            mod_m, extra = model, np.asarray(lip_point_map(fe.mesh, model, 0.0).todense()).T
        ritz = ritz_model(mod_m, modes=ms, extra=extra)
        lam, X = _eigh(ritz.K, ritz.M)
        # the pair: the two Ritz modes with most weight in the mass-free pair
        P0 = ritz.basis.T @ (mod_m.M @ ms.shapes[:, list(pair.indices)])      # (m, 2) coordinates of the pair
        w = np.sum((X.T @ (ritz.M @ P0)) ** 2, axis=1)
        idx = np.sort(np.argsort(w)[-2:])
        shapes = ritz.basis @ X[:, idx]
        om2 = lam[idx]
        U = polar_frame(lip_fourier(shapes, geo, 2))
        A = U @ np.diag(om2) @ U.T
        wbar = 0.5 * float(np.sum(np.sqrt(om2)))
        P = split_vector(A) / (2 * np.pi * wbar)
        f_pair = np.sqrt(om2) / (2 * np.pi)
        damping = self._damping(u)
        out = []
        for q in self.meas.quantities:
            k = q.kind
            if k == "pair_mean":
                out.append(float(f_pair.mean()))
            elif k == "pair_split":
                out.append(float(np.hypot(*P)))
            elif k == "pair_angle":
                out.append(float(np.degrees(np.arctan2(P[1], P[0]) / 4.0) % 90.0))
            elif k == "mode":
                out.append(self._mode(fe, q.spec["n"], q.spec["m"], [m for m, _ in lumped], maps))
            elif k == "tau_1":
                out.append(damping["tau"][0])
            elif k == "tau_2":
                out.append(damping["tau"][1])
            elif k == "damping_axis":
                out.append(damping["tau"][2])
            elif k == "quality_factor":
                out.append(damping["Q"])
            elif k == "k_eff":
                out.append(_k_eff(ritz, X[:, idx], q.spec["net"], k_eff_from_frequencies))
            elif k in ("low_frequency", "transfer", "admittance"):
                out.append(self._response(ritz, q, damping["Q"], modal_response, StructuralDamping))
        self._responses = {}
        return np.array(out)

    def _response(self, ritz, q, Q, modal_response, StructuralDamping) -> float:
        """|v_s/v_d| or |Y| from one modal sweep per drive net over all its requested frequencies
        (the drive net driven at 1 V, every other net open)."""
        from gyrofem.fem.assembly.electrodes import NetCondition
        net = q.spec.get("net", q.spec.get("drive"))
        cache = getattr(self, "_responses", None)
        if cache is None:
            cache = self._responses = {}
        if net not in cache:
            freqs = sorted({p.spec["frequency_hz"] for p in self.meas.quantities
                            if p.kind in ("low_frequency", "transfer", "admittance")
                            and p.spec.get("net", p.spec.get("drive")) == net})
            cond = {n: (NetCondition("driven", 1.0) if n == net else NetCondition("open")) for n in ritz.net_names}
            cache[net] = (freqs, modal_response(ritz, freqs, cond, StructuralDamping(quality_factor=Q)))
        freqs, r = cache[net]
        i = freqs.index(q.spec["frequency_hz"])
        if q.kind == "admittance":
            return float(np.abs(r.admittance(net))[i])
        return float(np.abs(r.v[r.net(q.spec["sense"]), i] / r.v[r.net(net), i]))

    def _damping(self, u) -> dict:
        d = self.case.damping
        if u["damping"] is not None:
            t1, t2, ax = u["damping"]
        elif d.tau_1 is not None:
            t1, t2, ax = d.tau_1, d.tau_2, math.degrees(d.axis)
        else:
            t1 = t2 = None
            ax = 0.0
        if u["q"] is not None:
            Q = u["q"]
        elif t1 is not None:
            fe = self.fe(u["fe"])
            Q = 2 * np.pi * float(np.mean(fe.pair.frequencies_hz)) * 0.5 * (t1 + t2) / 2.0
        else:
            Q = d.quality_factor or 2400.0
        return {"tau": (t1, t2, ax % 90.0 if t1 is not None else ax), "Q": float(Q)}

    def _mode(self, fe, n, m, masses, maps) -> float:
        idx = [i for i, c in enumerate(fe.modes.classes) if c.n == n and c.m == m]
        if not idx:
            found = sorted({(c.n, c.m) for c in fe.modes.classes})
            raise GyrofemInputError(f"{self.meas.source}: mode ({n},{m}) not among the model's {len(fe.modes.classes)} "
                                    f"lowest modes {found}")
        idx = idx[:2] if n > 0 else idx[:1]
        f = fe.modes.frequencies_hz[idx]
        d = np.zeros(len(idx))
        for mass, B in zip(masses, maps):
            t = B @ fe.modes.shapes[:, idx]                 # (3, k)
            d += mass * np.sum(t * t, axis=0)
        f = f * np.sqrt(1.0 - d)                            # δ(ω²)/ω² = −Σ m|u_k(X)|² (first order)
        return float(np.mean(f))


def _geometry(model):
    from gyrofem.fem.solvers.harmonic import mode_geometry
    return mode_geometry(model)


def _eigh(K, M):
    import scipy.linalg as sla
    return sla.eigh(K, M)


def _k_eff(ritz, Xp, net, kfun) -> float:
    """k_eff of ``net`` (frequency form) for the pair member most coupled to it, on the Ritz model."""
    import scipy.linalg as sla
    j = list(ritz.net_names).index(net)
    th = ritz.theta[:, j]
    c = float(ritz.capacitance[j, j])
    a = th @ Xp
    k = int(np.argmax(np.abs(a)))
    lam_s = float(Xp[:, k] @ ritz.K @ Xp[:, k])
    lam_o, V = sla.eigh(ritz.K + np.outer(th, th) / c, ritz.M)
    o = int(np.argmax(np.abs(V.T @ (ritz.M @ Xp[:, k]))))
    return kfun(math.sqrt(lam_s) / (2 * np.pi), math.sqrt(lam_o[o]) / (2 * np.pi))


# ------------------------------------------------------------------------------ the fit
@dataclass
class Calibration:
    names: list
    values: np.ndarray
    initial: np.ndarray
    standard_errors: np.ndarray
    correlations: np.ndarray
    quantities: list
    warnings: list = field(default_factory=list)
    cost: float = 0.0
    evaluations: int = 0
    fe_solves: int = 0
    seconds: float = 0.0
    message: str = ""
    calibrated_text: str = ""


def initial_values(case, meas, parameters) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x0, lower, upper): FE factors 1 (bounds 0.5…2), the point mass at 0.5 mg at the measured
    lower-mode antinode (Fox: the mass sits there) or 0°, the damping at the case's or 25 s."""
    x0, lo, hi = [], [], []
    for p in parameters:
        kind = PARAMETERS[p][0]
        if kind == "fe":
            x0.append(1.0); lo.append(0.5); hi.append(2.0)
        elif kind == "mass":
            ang = meas.mode_angle_deg if meas.mode_angle_deg is not None else 0.0
            x0 += [0.5, ang]; lo += [0.0, ang - 90.0]; hi += [20.0, ang + 90.0]
        elif kind == "damping":
            d = case.damping
            t1, t2, ax = (d.tau_1, d.tau_2, math.degrees(d.axis)) if d.tau_1 else (25.0, 25.0, 0.0)
            x0 += [t1, t2 * (1 + 1e-3), ax + 1.0]; lo += [1e-3, 1e-3, -90.0]; hi += [1e6, 1e6, 180.0]
        else:
            x0.append(case.damping.quality_factor or 2400.0); lo.append(1.0); hi.append(1e9)
    return np.array(x0), np.array(lo), np.array(hi)


def _residuals(fwd, meas, x):
    pred = fwd.predict(x)
    val = np.array([q.value for q in meas.quantities])
    sig = np.array([q.sigma for q in meas.quantities])
    r = pred - val
    for i, q in enumerate(meas.quantities):
        if q.kind in ("pair_angle", "damping_axis"):
            r[i] = (r[i] + 45.0) % 90.0 - 45.0
    return r / sig, pred


def calibrate(case, meas, parameters, *, x0=None, n_modes: int = 12, max_nfev: int = 40, tol: float = 1e-6) -> Calibration:
    """Bounded least squares of ``parameters`` to ``meas`` (module docstring); ``tol`` is
    least_squares' xtol = ftol = gtol: 1e-6 relative steps are far below the standard errors of
    0.1 %-accurate data (the five-parameter bench: the values agree with tol = 1e-8 to 1e-6
    relative, below 1e-3 standard errors, with 24 FE solves instead of 36)."""
    from scipy.optimize import least_squares
    t0 = time.perf_counter()
    fwd = Forward(case, meas, parameters, n_modes)
    x_init, lo, hi = initial_values(case, meas, parameters)
    if x0 is not None:
        x_init = np.asarray(x0, float)
        for i, n in enumerate(fwd.names()):         # angle bounds: ±90° about the given start
            if n == "point_mass_angle_deg":
                lo[i], hi[i] = x_init[i] - 90.0, x_init[i] + 90.0
    if len(x_init) > len(meas.quantities):
        raise GyrofemInputError(f"calibrate: {len(x_init)} parameters but only {len(meas.quantities)} measured quantities")
    r0, p0 = _residuals(fwd, meas, x_init)
    steps = np.array([1e-5 if PARAMETERS.get(n, ("fe",))[0] == "fe" else 1e-4 for n in fwd.names()])
    res = least_squares(lambda x: _residuals(fwd, meas, x)[0], x_init, bounds=(lo, hi), method="trf",
                        x_scale="jac", diff_step=steps, max_nfev=max_nfev, xtol=tol, ftol=tol, gtol=tol)
    r1, p1 = _residuals(fwd, meas, res.x)
    J = res.jac
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    names = fwd.names()
    warnings = []
    tol = 1e-7 * s[0]
    sinv2 = np.where(s > tol, 1.0 / np.maximum(s, 1e-300) ** 2, 0.0)
    cov = (Vt.T * sinv2) @ Vt
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se, se)
    for k in np.flatnonzero(s <= tol):
        v = Vt[k]
        warnings.append("not identifiable from these measurements: the combination "
                        + " ".join(f"{c:+.3f}·{n}" for c, n in zip(v, names) if abs(c) > 0.05))
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            if np.isfinite(corr[i, j]) and abs(corr[i, j]) > 0.995:
                warnings.append(f"{names[i]} and {names[j]} are not separately identifiable from these measurements "
                                f"(correlation {corr[i, j]:+.5f}: only a combination is determined)")
    for w in warnings:
        log("calibrate: WARNING " + w)
    quantities = [{"name": q.name, "kind": q.kind, "measured": q.value, "sigma": q.sigma, "unit": q.unit,
                   "initial_model": float(a), "model": float(b), "initial_normalised_residual": float(c),
                   "normalised_residual": float(d)}
                  for q, a, b, c, d in zip(meas.quantities, p0, p1, r0, r1)]
    values = res.x
    u = fwd.unpack(values)
    text = edited_case_text(case, u["fe"], point_mass=u["mass"], damping=u["damping"], quality_factor=u["q"],
                            header=f"# calibrated by gyrofem calibrate from {case.source} and {meas.source}\n"
                                   "# (comments of the original case are not kept; SI units)")
    return Calibration(names, values, x_init, se, corr, quantities, warnings, float(res.cost), fwd.evaluations,
                       fwd.fe_solves, time.perf_counter() - t0, res.message, text)


def physical_values(case, cal: Calibration) -> dict:
    """Fitted values in physical units (FE factors times the case's values)."""
    out = {}
    for n, v, s in zip(cal.names, cal.values, cal.standard_errors):
        ref = _reference(case, n)
        out[n] = {"value": float(v * ref), "standard_error": float(s * ref), "factor": float(v) if ref != 1.0 else None}
    return out


def _reference(case, name) -> float:
    if name in ("stem_radius", "disk_thickness", "stem_length"):
        return float(getattr(case.base, name)) if case.base else 1.0
    if name in ("youngs_modulus", "density"):
        return float(getattr(case.material(case.cylinder.material), name))
    if name == "e31_scale":
        return float(case.material(_ceramic_material(case)).e31_scale)
    return 1.0


def synthetic(truth_case, template, noise: float = 1e-3, seed: int = 1, n_modes: int = 12, masses: str = "interpolated"):
    """Measurements made by the model of ``truth_case`` for the quantities of ``template`` (kinds
    and specs; values ignored), each with relative noise ``noise`` (σ = noise·|value|, a seeded
    normal draw added).

    ``masses = "interpolated"`` (default): the truth's point masses on the lip mid-surface are
    taken off its mesh and applied as M + Σ m BᵀB through the lip-edge interpolation — the model
    that :class:`Forward` fits —, so the truth is meshed on the lattice of the case without them,
    the nominal case's lattice at equal dimensions. ``"meshed"``: each mass on a mesh node of its
    own. A meshed mass moves the lattice: on a solid base the wall is meshed afresh (on the
    coarsest test mesh 36 elements around instead of 48: a 0.31 Hz mesh-induced split with no mass,
    and a 0.7 mg mass's split-vector change 5.2 Hz against 4.0 Hz interpolated on 48 elements),
    a discretization jump that no parameter of the fit represents. Other point masses (on the wall,
    not at mid-surface, or removals from the elements) stay in the mesh."""
    from gyrofem.studies.measured import Measurements, Quantity
    if masses not in ("interpolated", "meshed"):
        raise GyrofemInputError(f"synthetic: masses must be 'interpolated' or 'meshed', got {masses!r}")
    fixed = []
    if masses == "interpolated" and truth_case.imperfections.point_masses:
        keep = []
        for pm in truth_case.imperfections.point_masses:
            if pm.location == "lip" and pm.surface == "mid" and getattr(pm, "removal", "point") == "point":
                fixed.append((pm.mass, pm.theta))
            else:
                keep.append(pm)
        truth_case = replace(truth_case, imperfections=replace(truth_case.imperfections, point_masses=tuple(keep)))
    fwd = Forward(truth_case, template, [], n_modes, fixed_masses=fixed)
    pred = fwd.predict(np.zeros(0))
    rng = np.random.default_rng(seed)
    qs = []
    for q, v in zip(template.quantities, pred):
        s = noise * abs(v)
        qs.append(Quantity(q.name, q.kind, float(v + s * rng.standard_normal()), float(s), q.spec, q.unit))
    return Measurements(f"synthetic from {truth_case.name}", f"synthetic({truth_case.source})", tuple(qs))
