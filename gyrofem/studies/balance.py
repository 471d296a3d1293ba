"""Mechanical balancing: trim masses that null the n = 2 split (Loveday's dissertation, §1.3, §2.4; Fox's equivalent
point mass; Rourke's multiple trim masses), designed on the FE model and verified by FE re-solves.

Method (Newton on the FE model)
-------------------------------
The trim acts through the pair's 2×2 dynamics (gyrofem.studies.pair2): a mass m_s at site s moves
the split vector by m_s·g_s, g_s = dP_Hz/dm from the FE modes' displacement at the site (the
derivation is in gyrofem.studies.pair2). Iteration k, with trims m⁽ᵏ⁾ and the FE pair P⁽ᵏ⁾, g⁽ᵏ⁾:

    choose m⁽ᵏ⁺¹⁾ = res·n (n integer, lo ≤ m ≤ hi) minimising
        ‖P⁽ᵏ⁾ + G⁽ᵏ⁾(m⁽ᵏ⁺¹⁾ − m⁽ᵏ⁾)‖₁  (+ w Σ‖harmonic h of all point masses‖₁)  + ε Σ|m|

(a mixed-integer linear programme, scipy.optimize.milp; ε makes the least total trim win among
equal residuals, and among equal trims the lowest site index — a symmetric device's sites 90°/n
apart act alike on the pair, so the choice must not follow round-off), then re-solve the FE model with m⁽ᵏ⁺¹⁾. The goal "null" drives both components
of P to zero (degenerate pair: no split, so no axes to misalign); "align" drives only the
sin 2nθ component to zero, leaving the split with its axes on the electrodes (θ_ω = 0 or 90°/n).

Sites: 16 lip positions (22.5° apart from ``first_deg``) by default, or any angles. The trimmed
case lists every site, including those that received no mass (mass = 0 keeps the site's grid
line, so the trimmed case meshes exactly as the model the trim was designed on: the fresh solve of
the written file is the same discrete model; a changed grid alone would move a split of a few mHz).

Mass resolution and its floor. With resolution Δm the achievable trims form a set of lattice
points: 16 equally spaced lip sites give g_s along only four directions (±cos 2nθ, ±sin 2nθ
axes; 4θ_s ∈ {0°, 90°, 180°, 270°}), so one site per direction sets each split component to a
multiple of |g|Δm (residual up to |g|Δm/√2). The sites of one direction do not have equal |g|
(above a plate or between plates, and the imperfection: 49.5–59.7 mHz per 0.01 mg on the base-disk
reference device), so two of them combine into much finer steps n₁g₁ + n₂g₂ (first-order floor
≈ 0.1 mHz with a few hundred quanta), at the price of larger redistributions. The design's change
penalty (``change_cost``, below) keeps redistributions where the linearisation holds, and its
best residual on the last linearisation is reported as ``quantization_floor_hz``.

Mass removal (``removal="elements"``, also ``removal=True``): each site's trim is material taken
from the shell elements at the site (its footprint: the two lip-row elements beside the site's
node), fem.assembly.removal: M → M − (r/m_F) M_F, which stays positive definite for every removal
r below the footprint's mass m_F; balance allows r ≤ ½ m_F per site (and ≤ ``limit``). The
sensitivity of a site is that of the mass change −M_F/m_F per kg (gyrofem.studies.pair2's
derivation with S = Φᵀ(M_F/m_F)Φ); the removed material's stiffness is neglected, as for a point
mass (fem.assembly.removal states the neglected term). The written case carries
``removal = "elements"`` on every site, so its fresh solve is the same discrete model.

Negative point masses (``removal="point"``, the earlier model). Limits of that model: (i) removal
takes away kinetic energy only; the removed material's strain energy (the lip carries the largest
circumferential bending strain of the n = 2 mode) is neglected, so it holds for removals much
smaller than the lip element's mass and is first order in that ratio; (ii) beyond
m_pd = 1/λ_max(B M⁻¹ Bᵀ) (:func:`removal_limits`, ~0.1-0.2 mg per lip node on the reference
meshes) the discrete mass matrix is indefinite: a spurious negative-mass mode appears and the
symmetric-definite Lanczos solve breaks down. Each site's removal is therefore limited to ½ m_pd
(mesh-dependent: the node's share of the wall's mass), and a split that needs more is refused
with that reason — removal by negative point masses trims only small splits (≈ 1 Hz on the
reference device); larger ones need added mass. fem.case bounds a negative mass to 1e-2 of the
wall's mass.

Harmonics 1 and 3 (``harmonics=(1, 3)``): the k-th circumferential harmonic of all point masses
(the case's and the trims') Σ m e^{ikθ} is driven to zero too (k = 1: the centre of mass on the
axis, which couples the n = 1 base motion and costs Q; k = 3 as in multi-harmonic trimming).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from gyrofem.fem.case import PointMassSpec, load_case_text
from gyrofem.fem.errors import GyrofemInputError
from gyrofem.fem.progress import log
from gyrofem.studies.pair2 import mass_matrix_sensitivity, mass_sensitivity, node_point_map, solve_case

MG = 1e-6   # kg per mg


@dataclass(frozen=True)
class TrimSite:
    theta: float                # [rad]
    z: float                    # [m]
    location: str = "lip"       # "lip" | "wall"
    surface: str = "mid"        # "mid" | "outer" | "inner"

    @property
    def theta_deg(self) -> float:
        return math.degrees(self.theta)

    @property
    def zeta(self) -> float:
        return {"outer": 1.0, "mid": 0.0, "inner": -1.0}[self.surface]


def lip_sites(case, count: int = 16, first_deg: float = 0.0) -> tuple:
    """``count`` equally spaced lip sites from ``first_deg``."""
    if count < 2:
        raise GyrofemInputError(f"balance: need at least 2 trim sites, got {count}")
    return tuple(TrimSite(math.radians(first_deg + 360.0 * k / count), case.cylinder.length) for k in range(count))


def sites_at(case, angles_deg) -> tuple:
    """Lip sites at the given angles [deg]."""
    angles = [float(a) for a in angles_deg]
    if len(angles) < 2:
        raise GyrofemInputError("balance: need at least 2 trim sites")
    if len({round(a % 360.0, 9) for a in angles}) != len(angles):
        raise GyrofemInputError("balance: trim site angles repeat")
    return tuple(TrimSite(math.radians(a), case.cylinder.length) for a in angles)


def _mass_text(m: float) -> str:
    return f"{float(m) + 0.0:.6e}"          # + 0.0: no "-0" for an empty removal site


def _removal_kind(removal) -> str | None:
    """None (added mass), "point" or "elements" from the ``removal`` argument (True = "elements")."""
    if removal is False or removal is None:
        return None
    if removal is True:
        return "elements"
    if removal not in ("point", "elements"):
        raise GyrofemInputError(f"balance: removal must be 'point' or 'elements', got {removal!r}")
    return removal


def trimmed_case_text(case, sites, masses, note: str = "", removal=None) -> str:
    """The case text with one [[imperfections.point_masses]] per site (zero masses included);
    ``removal`` "elements": each site carries removal = "elements" (fem.assembly.removal)."""
    kind = _removal_kind(removal)
    lines = [case.text.rstrip(), "", f"# ---- trim masses written by gyrofem balance{(': ' + note) if note else ''}",
             "# mass = 0: a trim site left empty (keeps its grid line: the case meshes as designed)"]
    for s, m in zip(sites, masses):
        lines += ["[[imperfections.point_masses]]", f"mass = {_mass_text(m)}",
                  f"theta_deg = {s.theta_deg:.9g}", f"location = \"{s.location}\""]
        if s.location != "lip":
            lines.append(f"z = {s.z!r}")
        lines.append(f"surface = \"{s.surface}\"")
        if kind == "elements":
            lines.append("removal = \"elements\"")
        lines.append("")
    return "\n".join(lines)


def case_with_trim(case, sites, masses, note: str = "", removal=None):
    """(text, Case) of ``case`` with the trim (validated by the case loader)."""
    text = trimmed_case_text(case, sites, masses, note, removal)
    return text, load_case_text(text, case.source)


def _site_node(mesh, case, site: TrimSite) -> int:
    mid = mesh.shell.mid
    th = np.arctan2(mid[:, 1], mid[:, 0])
    dth = np.abs((th - site.theta + np.pi) % (2 * np.pi) - np.pi)
    d = np.hypot(case.cylinder.mean_radius * dth, mid[:, 2] - site.z)
    k = int(np.argmin(d))
    if d[k] > 1e-9:
        raise GyrofemInputError(f"balance: no wall node at the trim site θ = {site.theta_deg:g}°")
    return k


def site_gradients(mesh, model, state, case, sites, removal=None) -> np.ndarray:
    """G (2, S): dP_Hz/dm of each site [Hz/kg] (first order, gyrofem.studies.pair2); ``removal``
    "elements": of the footprint mass change M_F/m_F per kg (m < 0 removes)."""
    if _removal_kind(removal) == "elements":
        return np.column_stack([mass_matrix_sensitivity(state, D)[0] for D, _ in removal_footprints(mesh, model, case, sites)])
    return np.column_stack([mass_sensitivity(state, node_point_map(mesh, model, _site_node(mesh, case, s), s.zeta))[0]
                            for s in sites])


def removal_footprints(mesh, model, case, sites) -> list:
    """Per site (D, m_F): the footprint's mass matrix per kg of its mass, D = Tᵀ(M_F/m_F)T in the
    solver DOFs (T the shell rows of the model's constraint map), and its mass m_F [kg]
    (fem.assembly.removal)."""
    from gyrofem.fem.assembly.removal import footprint
    from gyrofem.fem.elements.shell import ShellMaterial
    steel = case.material(mesh.shell.material or case.cylinder.material)
    mat = ShellMaterial(steel.youngs_modulus, steel.poisson_ratio, steel.density)
    Ts = model.T[:int(model.info.n_shell_dofs)].tocsr()
    out = []
    for s in sites:
        fp = footprint(mesh.shell, mat, _site_node(mesh, case, s))
        out.append(((Ts.T @ fp.M @ Ts).tocsr() / fp.mass, fp.mass))
    return out


def removal_limits(mesh, model, case, sites) -> np.ndarray:
    """Per site, the negative point mass at which M − |m| BᵀB stops being positive definite:
    m_pd = 1/λ_max(B M⁻¹ Bᵀ) [kg] (B the site's 3 × ndof displacement map). Beyond it the
    discrete model has a spurious negative-mass mode and the Lanczos solve (M-inner product)
    breaks down. It is a property of the mesh (the node's share of the wall's mass: ~0.1-0.2 mg
    on the reference meshes), so it shrinks as the mesh is refined; balance allows half of it."""
    from gyrofem.fem.solvers.harmonic import SparseFactor
    F = SparseFactor(model.M.tocsr())
    out = []
    for s in sites:
        B = node_point_map(mesh, model, _site_node(mesh, case, s), s.zeta)
        X = F.solve(np.asarray(B.T.todense()))
        out.append(1.0 / float(np.linalg.eigvalsh(np.asarray(B @ X)).max()))
    return np.array(out)


def harmonic_rows(case, sites, orders) -> tuple[np.ndarray, np.ndarray]:
    """(H (2k, S), h0 (2k,)): the cos/sin parts of Σ m e^{ikθ} of the trims and of the case's own
    point masses (trim sites excluded) [kg]."""
    H, h0 = [], []
    site_keys = {round(s.theta, 9) for s in sites}
    own = [p for p in case.imperfections.point_masses if round(p.theta, 9) not in site_keys]
    for k in orders:
        for f in (np.cos, np.sin):
            H.append([f(k * s.theta) for s in sites])
            h0.append(sum(p.mass * f(k * p.theta) for p in own))
    return np.array(H).reshape(-1, len(sites)), np.array(h0)


def design_trim(P: np.ndarray, G: np.ndarray, current: np.ndarray, *, resolution: float, lower: np.ndarray,
                upper: np.ndarray, goal: str = "null", H: np.ndarray | None = None, h0: np.ndarray | None = None,
                reference: np.ndarray | None = None, change_cost: float = 0.05):
    """The trim m (S,) [kg] of the linearised problem (module docstring) and its predicted
    residual split vector [Hz]. ``resolution`` 0 = continuous masses.

    ``reference`` (S,) [kg]: each quantum moved away from it costs ``change_cost`` × the split of
    one quantum, so the design stays where the linearisation holds (moving masses between sites of
    nearly equal sensitivity would reach a finer first-order lattice point at the price of large
    redistributions whose second-order error is larger than the gain)."""
    from scipy.optimize import Bounds, LinearConstraint, milp
    S = G.shape[1]
    rows = [0, 1] if goal == "null" else [1]
    A = G[rows]
    b = -(P[rows] - G[rows] @ current)                 # A m − r⁺ + r⁻ = b
    scale = float(np.median(np.linalg.norm(G, axis=0))) or 1.0      # Hz per kg
    unit = resolution if resolution > 0 else 1e-11
    eps = 1e-4 * scale * unit / max(1.0, S)           # per quantum of trim: far below one quantum of split
    nr = len(rows)
    nh = 0 if H is None or not len(H) else H.shape[0]
    # variables: counts n (S), split slacks r⁺, r⁻ (nr each) [Hz], harmonic slacks (nh each) [quanta]
    sign = 1.0 if np.all(lower >= 0) else -1.0          # Σ|m| = sign Σ m (all trims of one sign)
    nd = 0 if reference is None else S
    # ties between sites of equal sensitivity (on a symmetric device, sites 90°/n apart act alike on
    # the pair) go to the lowest site index: without it the optimiser's choice among them follows
    # round-off (the arbitrary basis of a degenerate pair), so the same input could give another trim
    tie = 1.0 + 1e-3 * np.arange(S) / S
    c = np.concatenate([sign * eps * tie, np.ones(2 * nr), (scale * unit) * np.ones(2 * nh),
                        (change_cost * scale * unit) * np.ones(2 * nd)])
    Aeq = np.zeros((nr + nh + nd, S + 2 * nr + 2 * nh + 2 * nd))
    beq = np.zeros(nr + nh + nd)
    if nd:                                  # n − n_ref = d⁺ − d⁻
        o = S + 2 * nr + 2 * nh
        Aeq[nr + nh:, :S] = np.eye(S)
        Aeq[nr + nh:, o:o + S] = -np.eye(S)
        Aeq[nr + nh:, o + S:] = np.eye(S)
        beq[nr + nh:] = reference / unit
    Aeq[:nr, :S] = A * unit
    Aeq[:nr, S:S + nr] = -np.eye(nr)
    Aeq[:nr, S + nr:S + 2 * nr] = np.eye(nr)
    beq[:nr] = b
    if nh:                                  # H n + h0/unit = h⁺ − h⁻  (one quantum costs one quantum of split)
        Aeq[nr:nr + nh, :S] = H
        Aeq[nr:nr + nh, S + 2 * nr:S + 2 * nr + nh] = -np.eye(nh)
        Aeq[nr:nr + nh, S + 2 * nr + nh:S + 2 * nr + 2 * nh] = np.eye(nh)
        beq[nr:nr + nh] = -h0 / unit
    ns = 2 * nr + 2 * nh + 2 * nd
    lo = np.concatenate([np.ceil(lower / unit - 1e-9) if resolution > 0 else lower / unit, np.zeros(ns)])
    hi = np.concatenate([np.floor(upper / unit + 1e-9) if resolution > 0 else upper / unit, np.full(ns, np.inf)])
    integrality = np.concatenate([np.full(S, 1 if resolution > 0 else 0), np.zeros(ns)])
    res = milp(c, constraints=LinearConstraint(Aeq, beq, beq), integrality=integrality, bounds=Bounds(lo, hi),
               options={"time_limit": 20.0, "mip_rel_gap": 1e-6})
    if res.x is None:
        raise GyrofemInputError(f"balance: no trim within the per-site limits [{-np.max(-lower) / MG:.4g}, "
                                f"{np.max(upper) / MG:.4g}] mg reaches the target ({res.message.rstrip('.')})"
                                + ("; a removal this large is beyond the negative-point-mass model: add mass "
                                   "instead or use more sites" if np.all(upper <= 0) else ""))
    counts = np.round(res.x[:S]) if resolution > 0 else res.x[:S]
    m = counts * unit + 0.0
    return m, P + G @ (m - current)


@dataclass
class BalanceResult:
    sites: tuple
    masses_kg: np.ndarray
    iterations: list = field(default_factory=list)     # dicts, iteration 0 = untrimmed
    before: dict = field(default_factory=dict)         # the case as given (no site lines)
    trimmed_text: str = ""
    converged: bool = False
    quantization_floor_hz: float = 0.0
    settings: dict = field(default_factory=dict)


def _state_row(k, state, masses, predicted, seconds):
    return {"iteration": k, "masses_kg": [float(m) for m in masses], "frequencies_hz": list(state.frequencies_hz),
            "split_hz": state.split_hz, "mode_angle_deg": state.mode_angle_deg,
            "split_vector_hz": [float(x) for x in state.split_vector_hz],
            "predicted_split_hz": None if predicted is None else float(np.hypot(*predicted)),
            "seconds": round(seconds, 3)}


def balance(case, *, sites=None, resolution: float = 0.01 * MG, limit: float = 5.0 * MG, removal: bool = False,
            target_split_hz: float = 1e-3, max_resolves: int = 3, goal: str = "null", harmonics=(),
            n_modes: int = 12, measured_split=None) -> BalanceResult:
    """Trim ``case`` (see the module docstring). ``limit`` is the per-site mass limit [kg];
    ``measured_split`` = (split_hz, angle_deg): the device's measured split and lower-mode angle;
    the difference from the model's untrimmed split vector is kept as an offset (the device = the
    model + an equivalent imperfection of the pair), so every iteration designs and converges on
    the predicted device split (``device_split_hz`` in the rows); the model supplies the
    sensitivities."""
    if goal not in ("null", "align"):
        raise GyrofemInputError(f"balance: goal must be 'null' or 'align', got {goal!r}")
    if resolution < 0 or not limit > 0:
        raise GyrofemInputError("balance: resolution must be ≥ 0 and the per-site limit > 0")
    if max_resolves < 1:
        raise GyrofemInputError("balance: max_resolves must be ≥ 1")
    for h in harmonics:
        if h not in (1, 3):
            raise GyrofemInputError(f"balance: harmonics may be 1 and 3, got {h}")
    kind = _removal_kind(removal)
    sites = tuple(sites) if sites is not None else lip_sites(case)
    S = len(sites)
    lower = np.full(S, -limit if removal else 0.0)
    upper = np.full(S, 0.0 if removal else limit)
    H, h0 = harmonic_rows(case, sites, harmonics) if harmonics else (None, None)
    result = BalanceResult(sites, np.zeros(S), settings={
        "resolution_kg": resolution, "limit_kg": limit, "removal": kind or False, "goal": goal,
        "target_split_hz": target_split_hz, "max_resolves": max_resolves, "harmonics": list(harmonics)})
    t = time.perf_counter()
    _, _, _, _, st0 = solve_case(case, n_modes)
    result.before = _state_row(None, st0, [], None, time.perf_counter() - t)
    log(f"balance: as given {st0.split_hz:.6g} Hz split at {st0.mode_angle_deg:.3f} deg")
    masses = np.zeros(S)
    predicted = None
    for k in range(max_resolves + 1):
        t = time.perf_counter()
        text, trial = case_with_trim(case, sites, masses, f"iteration {k}", kind)
        # point removal: modes nearest the pair (a negative point mass adds a spurious mode of negative ω²)
        target = float(np.mean(st0.frequencies_hz)) if kind == "point" else None
        mesh, model, _, _, state = solve_case(trial, n_modes, target)
        row = _state_row(k, state, masses, predicted, time.perf_counter() - t)
        result.iterations.append(row)
        log(f"balance: iteration {k}: split {state.split_hz:.6g} Hz at {state.mode_angle_deg:.3f} deg"
            + ("" if predicted is None else f" (first order predicted {np.hypot(*predicted):.4g} Hz)")
            + f", total trim {np.sum(np.abs(masses)) / MG:.4f} mg")
        if k == 0 and measured_split is not None:
            # the measured device = the model + an offset of the split vector (Fox: an equivalent
            # imperfection acting on the pair only); kept through the iterations
            f, a = measured_split
            offset = f * np.array([math.cos(4 * math.radians(a)), math.sin(4 * math.radians(a))]) - state.split_vector_hz
            result.settings["measured_offset_hz"] = offset.tolist()
        Pdev = state.split_vector_hz + (offset if measured_split is not None else 0.0)
        if measured_split is not None:
            row["device_split_hz"] = float(np.hypot(*Pdev))
            row["device_mode_angle_deg"] = float(np.degrees(np.arctan2(Pdev[1], Pdev[0]) / 4) % 90.0)
        reached = (float(np.hypot(*Pdev)) if goal == "null" else abs(Pdev[1])) < target_split_hz
        if k > 0 and reached:
            result.converged = True
        if result.converged or k == max_resolves:
            result.masses_kg, result.trimmed_text = masses, text
            break
        G = site_gradients(mesh, model, state, trial, sites, kind)
        if k == 0 and kind == "point":
            pd = removal_limits(mesh, model, trial, sites)
            result.settings["indefinite_mass_threshold_per_site_kg"] = [float(x) for x in pd]
            lower = np.maximum(lower, -0.5 * pd)
        if k == 0 and kind == "elements":
            mf = np.array([m for _, m in removal_footprints(mesh, model, trial, sites)])
            result.settings["footprint_mass_per_site_kg"] = [float(x) for x in mf]
            lower = np.maximum(lower, -0.5 * mf)
        P = Pdev
        reference = masses
        if k == 0 and resolution > 0:      # round near the continuous least-mass trim
            reference = design_trim(P, G, masses, resolution=0.0, lower=lower, upper=upper, goal=goal, H=H, h0=h0)[0]
        new, predicted = design_trim(P, G, masses, resolution=resolution, lower=lower, upper=upper, goal=goal, H=H,
                                     h0=h0, reference=reference if (resolution > 0 or k > 0) else None)
        if k == 0:
            reach = float(np.hypot(*design_trim(P, G, masses, resolution=0.0, lower=lower, upper=upper, goal=goal)[1]))
            if reach > target_split_hz:
                what = (f"removal (per-site limit {np.min(-lower) / MG:.3g} to {np.max(-lower) / MG:.3g} mg: half the "
                    "negative point mass that makes the mass matrix indefinite on this mesh)") if kind == "point" \
                else (f"removal from the elements at the sites (per-site limit {np.min(-lower) / MG:.3g} to "
                      f"{np.max(-lower) / MG:.3g} mg: the smaller of --limit-mg and half the footprint's mass)") if kind \
                else f"added mass (per-site limit {limit / MG:g} mg)"
                raise GyrofemInputError(f"balance: the {len(sites)} sites cannot null {state.split_hz:.4g} Hz by {what}: "
                                        f"first-order residual {reach:.3g} Hz")
        if resolution > 0:          # the lattice-limited best residual of this linearisation
            result.quantization_floor_hz = float(np.hypot(*predicted) if goal == "null" else abs(predicted[1]))
        if np.array_equal(new, masses) and resolution > 0 and k < max_resolves:
            # stuck on the penalised design's floor with a re-solve left: a tenth of the change
            # penalty lets the design redistribute a few quanta (the re-solve verifies it)
            new, predicted = design_trim(P, G, masses, resolution=resolution, lower=lower, upper=upper, goal=goal,
                                         H=H, h0=h0, reference=reference, change_cost=0.005)
            result.quantization_floor_hz = float(np.hypot(*predicted) if goal == "null" else abs(predicted[1]))
        if np.array_equal(new, masses):
            result.masses_kg, result.trimmed_text = masses, text
            log("balance: the best trim at this resolution is already applied (quantization floor)")
            break
        masses = new
    return result


def verify(text: str, source: str, n_modes: int = 12, target_hz: float | None = None) -> dict:
    """Fresh solve of a written trimmed case: split, angle, frequencies (modes nearest
    ``target_hz`` if given: needed after a removal, see :func:`balance`)."""
    case = load_case_text(text, source)
    _, _, _, _, st = solve_case(case, n_modes, target_hz)
    return {"frequencies_hz": list(st.frequencies_hz), "split_hz": st.split_hz, "mode_angle_deg": st.mode_angle_deg}


def point_masses_of(case) -> list:
    """(θ [deg], mass [kg]) of the case's own point masses (for plots)."""
    return [(math.degrees(p.theta), p.mass) for p in case.imperfections.point_masses if isinstance(p, PointMassSpec)]
