"""Two-mode reduced model of the resonator: the "generic vibratory gyro" (Loveday's dissertation, eq. 5.1, Lynch 1995).

Reduced equations (electrode frame, coordinates q = (x, y)):

    M q'' + (D + Ω G) q' + K q = B v_in          (modal forces, N per volt of each drive net)
    out = C q + (F + S) v_in                       (volts of open nets, coulombs of charge nets)

optionally with residual modes for the truncated modes (feed-through only, not rotation-coupled):

    η_k'' + γ_k η_k' + ω_k² η_k = b_kᵀ v_in,      out += Σ_k c_k η_k        (k = 1..r)

* x is the n-wave pattern with antinodes at the primary electrodes (primary sense at 0°, primary
  drive at 90°/n), y the same pattern rotated by +90°/n counter-clockwise (antinodes at the
  secondary electrodes). Physical displacement r ≈ Ψ q.
* M = m·I (the pair is M-orthogonal and both coordinates carry the same modal mass m);
  K, D symmetric; G per unit rotation rate Ω about +z, skew-symmetric; F the electrical
  feed-through between nets; S the optional static (residual-flexibility) correction.
* Residual modes (``two_mode(residual_modes=...)``): the truncated modes' drive→sense
  contribution R(ω) = Σ_{k ∉ pair} (Cφ_k)(φ_kᵀB)/(λ_k − ω² + iωγ_k) as second-order terms with
  their own frequency ω_k and damping γ_k (unit modal mass, η_k in kg^0.5·m): a few truncated
  modes selected by participation, plus Krylov residual vectors standing for all the rest
  (modal truncation augmentation); see ``two_mode`` for the equations and the error estimate.
  The two-mode gyro (K, D, G, B, C and ``generic_gyro_parameters``) is unchanged by them.

Generic-gyro parameters (eq. 5.1 divided by m), the conventions used throughout gyrofem:

    K/m = ω̄² I − ωΔω R(2nθ_ω),     ω̄² = (ω₁² + ω₂²)/2,  ωΔω = (ω₂² − ω₁²)/2 ≥ 0
    D/m = (1/τ₁ + 1/τ₂) I + Δ(1/τ) R(2nθ_τ),     Δ(1/τ) = 1/τ₁ − 1/τ₂
    G/m = 2nk [[0, −1], [1, 0]]        (so  ẍ − 2nkΩẏ + ...,  ÿ + 2nkΩẋ + ...  as in eq. 5.1)

with R(φ) = [[cos φ, sin φ], [sin φ, −cos φ]] and ω₁ ≤ ω₂ (ω₁ the LOWER natural frequency; its
axis is at the physical angle θ_ω from the primary electrodes). τ₁, τ₂ are the amplitude decay
times (x ∝ e^(−t/τ)) of the principal damping axes, τ₁'s axis at θ_τ: the principal damping
coefficients are 2/τ₁ and 2/τ₂. The dissertation's nomenclature defines Δ(1/τ) = ½(1/τ₁ − 1/τ₂); that is
inconsistent with eq. 5.1 (whose principal damping values 2/τ ± Δ(1/τ) must equal 2/τ₁, 2/τ₂ for
amplitude decay times τ₁, τ₂): we keep eq. 5.1 and use Δ(1/τ) = 1/τ₁ − 1/τ₂ (no ½), with the
the dissertation's mean 1/τ = ½(1/τ₁ + 1/τ₂). ``generic_gyro_parameters`` returns the canonical form
τ₁ ≤ τ₂ (θ_τ = the axis of MAXIMUM damping, as in the dissertation's 25 s / 25.5 s example) and angles
wrapped to (−90°/n, 90°/n]. For a ring, k = 2/(n²+1) > 0 in this convention (θ counter-clockwise
seen from +z, Ω about +z).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from gyrofem.fem.damping import check_quality_factor, modal_viscous, tau_matrix
from gyrofem.fem.errors import GyrofemInputError

GENERIC_KEYS = ("frequency_hz", "split_hz", "mode_angle_deg", "tau1_s", "tau2_s",
                "damping_angle_deg", "bryan_factor", "n")
CONDITIONS = ("driven", "open", "shorted", "charge")
PRIMARY_ROLES = ("primary_drive", "primary_sense")
CORRECTION_FIELDS = ("static_correction", "resonant_correction", "static_correction_slope", "resonant_correction_slope")
SECONDARY_ROLES = ("secondary_drive", "secondary_sense")
CORRECTIONS = ("auto", "none", "static", "static2", "resonant", "resonant2", "modes")
RESIDUAL_FIELDS = ("residual_frequencies_hz", "residual_damping", "residual_input", "residual_output")


def _reflection(phi: float) -> np.ndarray:
    """R(φ) = [[cos φ, sin φ], [sin φ, −cos φ]]: eigenvalue +1 along (cos φ/2, sin φ/2)."""
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, s], [s, -c]])


def _wrap_axis(angle: float, n: int) -> float:
    """Wrap an axis angle [rad] (defined modulo π/n) into (−π/(2n), π/(2n)]."""
    period = math.pi / n
    a = math.remainder(angle, period)
    if a <= -period / 2 * (1 - 1e-15):
        a += period
    return a


def _principal(A: np.ndarray, n: int) -> tuple[float, float, float]:
    """Eigen-decomposition of a symmetric 2×2 matrix written as a I − b R(2nθ), b ≥ 0.

    Returns (λ_low, λ_high, θ) with θ the physical angle [rad] of the λ_low axis, wrapped."""
    a = 0.5 * (A[0, 0] + A[1, 1])
    p = 0.5 * (A[0, 0] - A[1, 1])       # = −b cos 2nθ
    q = A[0, 1]                           # = −b sin 2nθ
    b = math.hypot(p, q)
    theta = 0.0 if b == 0.0 else _wrap_axis(math.atan2(-q, -p) / (2 * n), n)
    return a - b, a + b, theta


@dataclass(frozen=True)
class ReducedModel:
    """Two-mode reduced model (see module docstring for the equations and conventions).

    Shapes: mass, stiffness, damping, gyroscopic (2, 2); input_matrix (2, n_in) [N/V per modal
    coordinate unit]; output_matrix (n_out, 2); feedthrough, static_correction and
    resonant_correction (n_out, n_in).

    Corrections for the truncated modes (their drive→sense contribution R(ω), the full response
    minus the pair's), as Taylor expansions in ω² about two points:
    ``static_correction`` R(0) (residual flexibility, exact at DC) and ``static_correction_slope``
    dR/d(ω²) at 0 (residual mass: the second mode-acceleration term); ``resonant_correction``
    R(ω_r) at ``resonant_correction_hz`` = 0.999 × the lower pair frequency and its slope
    ``resonant_correction_slope`` [per (rad/s)²]. Strongly coupled neighbours (the n = 4 pair
    couples ~5× more per unit amplitude to the ceramics than n = 2) make R vary between DC and
    the pair, so no single constant serves both. ``frequency_response(correction=...)``:
    "none"; "static" R(0); "static2" R(0) + ω² R'(0); "resonant" R(ω_r); "resonant2"
    R(ω_r) + (ω² − ω_r²) R'(ω_r); "modes" the residual modes Σ_k c_k b_kᵀ/(ω_k² − ω² + iωγ_k)
    (``residual_*`` fields); "auto" (default) = "modes" when the model carries residual modes,
    else resonant2 where ω² > ω_r²/2 and static2 below (falling back to what the model
    carries). State space: "modes" adds 2r states; otherwise a constant D term ("auto" without
    residual modes = resonant there).

    Residual modes: ``residual_frequencies_hz`` (r,) ω_k/2π; ``residual_damping`` (r,) γ_k [1/s]
    (viscous per unit modal mass, γ_k = ω_k/Q); ``residual_input`` (r, n_in) b_kᵀ [N/V per unit
    modal coordinate]; ``residual_output`` (n_out, r) c_k [V or C per unit modal coordinate];
    ``residual_labels`` (what each term is: "mode ... Hz n=.. m=.." or "residual vector ... Hz").
    """

    n: int
    mass: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    gyroscopic: np.ndarray
    input_matrix: np.ndarray
    output_matrix: np.ndarray
    feedthrough: np.ndarray
    static_correction: np.ndarray | None = None
    resonant_correction: np.ndarray | None = None
    resonant_correction_hz: float = 0.0
    static_correction_slope: np.ndarray | None = None
    resonant_correction_slope: np.ndarray | None = None
    residual_frequencies_hz: np.ndarray | None = None
    residual_damping: np.ndarray | None = None
    residual_input: np.ndarray | None = None
    residual_output: np.ndarray | None = None
    residual_labels: tuple = ()
    input_names: tuple = ()
    output_names: tuple = ()
    output_units: tuple = ()
    coordinate: str = "unit modal mass"
    net_roles: dict = field(default_factory=dict)
    provenance: dict = field(default_factory=dict)
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        for name in ("mass", "stiffness", "damping", "gyroscopic"):
            a = np.asarray(getattr(self, name), dtype=float)
            if a.shape != (2, 2):
                raise GyrofemInputError(f"reduced model: {name} must be a 2x2 matrix, got shape {a.shape}")
            if not np.all(np.isfinite(a)):
                raise GyrofemInputError(f"reduced model: {name} has a non-finite entry (NaN or inf)")
            object.__setattr__(self, name, a)
        for name in ("mass", "stiffness"):
            a = getattr(self, name)
            if not np.allclose(a, a.T, rtol=1e-9, atol=0.0) or np.linalg.eigvalsh(0.5 * (a + a.T))[0] <= 0.0:
                raise GyrofemInputError(f"reduced model: {name} must be symmetric positive definite, got {a.tolist()}")
        B = np.atleast_2d(np.asarray(self.input_matrix, dtype=float)).reshape(2, -1)
        C = np.asarray(self.output_matrix, dtype=float).reshape(-1, 2)
        F = np.asarray(self.feedthrough, dtype=float).reshape(C.shape[0], B.shape[1])
        object.__setattr__(self, "input_matrix", B)
        object.__setattr__(self, "output_matrix", C)
        object.__setattr__(self, "feedthrough", F)
        for name in CORRECTION_FIELDS:
            if getattr(self, name) is not None:
                object.__setattr__(self, name, np.asarray(getattr(self, name), dtype=float).reshape(F.shape))
        object.__setattr__(self, "resonant_correction_hz", float(self.resonant_correction_hz))
        self._check_residual(B.shape[1], C.shape[0])
        object.__setattr__(self, "n", int(self.n))
        if self.n < 1:
            raise GyrofemInputError(f"reduced model: n must be a positive integer, got {self.n}")
        for name, size in (("input_names", B.shape[1]), ("output_names", C.shape[0]),
                           ("output_units", C.shape[0])):
            value = tuple(str(v) for v in getattr(self, name))
            if not value:
                value = tuple(f"{name[:-6]}{i}" if name != "output_units" else "V" for i in range(size))
            if len(value) != size:
                raise GyrofemInputError(f"reduced model: {name} has {len(value)} entries, expected {size}")
            object.__setattr__(self, name, value)

    def _check_residual(self, n_in: int, n_out: int) -> None:
        """Validate and normalise the residual-mode arrays (all None, or all given)."""
        given = [getattr(self, k) is not None for k in RESIDUAL_FIELDS]
        if not any(given):
            object.__setattr__(self, "residual_labels", ())
            return
        if not all(given):
            raise GyrofemInputError("reduced model: residual modes need residual_frequencies_hz, residual_damping, "
                                    "residual_input and residual_output together")
        f = np.asarray(self.residual_frequencies_hz, dtype=float).ravel()
        r = f.size
        g = np.asarray(self.residual_damping, dtype=float).ravel()
        bi = np.asarray(self.residual_input, dtype=float)
        co = np.asarray(self.residual_output, dtype=float)
        if g.size != r or bi.size != r * n_in or co.size != r * n_out:
            raise GyrofemInputError(f"reduced model: residual arrays do not match {r} residual modes, "
                                    f"{n_in} inputs and {n_out} outputs")
        if not (np.all(np.isfinite(f)) and np.all(f > 0) and np.all(np.isfinite(g)) and np.all(g >= 0)
                and np.all(np.isfinite(bi)) and np.all(np.isfinite(co))):
            raise GyrofemInputError("reduced model: residual frequencies must be finite and > 0, damping >= 0")
        labels = tuple(str(v) for v in self.residual_labels) or tuple(f"residual{k}" for k in range(r))
        if len(labels) != r:
            raise GyrofemInputError(f"reduced model: residual_labels has {len(labels)} entries, expected {r}")
        for k, v in (("residual_frequencies_hz", f), ("residual_damping", g),
                     ("residual_input", bi.reshape(r, n_in)), ("residual_output", co.reshape(n_out, r))):
            object.__setattr__(self, k, v)
        object.__setattr__(self, "residual_labels", labels)

    @property
    def n_residual(self) -> int:
        """Number of residual second-order terms (0 without them)."""
        return 0 if self.residual_frequencies_hz is None else int(self.residual_frequencies_hz.size)

    def residual_response(self, freqs_hz) -> np.ndarray:
        """Σ_k c_k b_kᵀ / (ω_k² − ω² + iω γ_k), shape (nf, n_out, n_in): the residual terms
        (zero without them). c_k = ``residual_output[:, k]``, b_k = ``residual_input[k]``."""
        w = 2 * np.pi * np.atleast_1d(np.asarray(freqs_hz, dtype=float))
        if not self.n_residual:
            return np.zeros((w.size,) + self.feedthrough.shape)
        wk = 2 * np.pi * self.residual_frequencies_hz
        den = wk[None, :] ** 2 - w[:, None] ** 2 + 1j * w[:, None] * self.residual_damping[None, :]
        return np.einsum("ok,fk,ki->foi", self.residual_output, 1.0 / den, self.residual_input)

    # ----------------------------------------------------------------- generic-gyro parameters
    @property
    def modal_mass(self) -> float:
        """The scalar modal mass m (M = m I)."""
        m = 0.5 * (self.mass[0, 0] + self.mass[1, 1])
        if abs(self.mass[0, 1]) + abs(self.mass[1, 0]) + abs(self.mass[0, 0] - self.mass[1, 1]) > 1e-12 * abs(m):
            raise ValueError("generic-gyro parameters need M = m I (equal, uncoupled modal masses)")
        return m

    def generic_gyro_parameters(self) -> dict:
        """The eq. 5.1 parameters under the names of ``gyrofem control --params``.

        ``frequency_hz`` lower natural frequency (Ω = 0), ``split_hz`` upper minus lower,
        ``mode_angle_deg`` physical angle of the lower-frequency axis from the primary electrodes,
        ``tau1_s`` ≤ ``tau2_s`` amplitude decay times of the principal damping axes (τ₁'s axis,
        the maximum-damping axis, at ``damping_angle_deg``; inf for an undamped axis),
        ``bryan_factor`` k from G/m = 2nk[[0,−1],[1,0]], ``n``.
        """
        m, n = self.modal_mass, self.n
        lo, hi, th_w = _principal(self.stiffness / m, n)
        if lo <= 0:
            raise ValueError("reduced stiffness is not positive definite")
        c_small, c_big, th_small = _principal(self.damping / m, n)
        th_tau = _wrap_axis(th_small + math.pi / (2 * n), n) if c_big != c_small else 0.0
        g = 0.5 * (self.gyroscopic[1, 0] - self.gyroscopic[0, 1]) / m
        w1, w2 = math.sqrt(lo), math.sqrt(hi)
        return {
            "frequency_hz": w1 / (2 * math.pi),
            "split_hz": (w2 - w1) / (2 * math.pi),
            "mode_angle_deg": math.degrees(th_w),
            "tau1_s": float(2.0 / c_big) if c_big > 0 else math.inf,
            "tau2_s": float(2.0 / c_small) if c_small > 0 else math.inf,
            "damping_angle_deg": math.degrees(th_tau),
            "bryan_factor": float(g / (2 * n)),
            "n": n,
        }

    @classmethod
    def from_generic_gyro(cls, params: dict, modal_mass: float = 1.0, input_matrix=None,
                          output_matrix=None, feedthrough=None, **kwargs) -> "ReducedModel":
        """Build the matrices from eq. 5.1 parameters (keys ``GENERIC_KEYS``; any τ order/angle).

        Default electrode gains: identity input (forces on x, y) and identity output (x, y)."""
        missing = [k for k in GENERIC_KEYS if k not in params]
        if missing:
            raise GyrofemInputError(f"generic-gyro parameters: missing {', '.join(missing)}")
        n = int(params["n"])
        w1 = 2 * math.pi * float(params["frequency_hz"])
        w2 = 2 * math.pi * (float(params["frequency_hz"]) + float(params["split_hz"]))
        if w1 <= 0 or w2 < w1:
            raise GyrofemInputError("generic-gyro parameters: need frequency_hz > 0 and split_hz >= 0")
        from gyrofem.fem.control.gyro import generic_gyro_matrices
        m = float(modal_mass)
        K, D, G = (m * A for A in generic_gyro_matrices(*(params[k] for k in GENERIC_KEYS)))
        B = np.eye(2) if input_matrix is None else input_matrix
        C = np.eye(2) if output_matrix is None else output_matrix
        B = np.atleast_2d(np.asarray(B, dtype=float)).reshape(2, -1)
        C = np.asarray(C, dtype=float).reshape(-1, 2)
        F = np.zeros((C.shape[0], B.shape[1])) if feedthrough is None else feedthrough
        return cls(n=n, mass=m * np.eye(2), stiffness=K, damping=D, gyroscopic=G,
                   input_matrix=B, output_matrix=C, feedthrough=F, **kwargs)

    # ----------------------------------------------------------------- responses
    def _correction(self, correction: str, freqs_hz=None):
        """The correction term, broadcastable to (nf, n_out, n_in) ("modes": the residual terms,
        handled by the callers; zero here)."""
        ok = CORRECTIONS
        if correction not in ok:
            raise GyrofemInputError(f"correction must be one of {', '.join(ok)}, got {correction!r}")
        if correction == "modes" and not self.n_residual:
            raise GyrofemInputError("correction 'modes': this reduced model carries no residual modes")
        zero = np.zeros_like(self.feedthrough)
        pick = lambda a: zero if a is None else a  # noqa: E731
        if correction in ("none", "modes"):
            return zero
        has_res = self.resonant_correction is not None
        if freqs_hz is None:                      # state space: a constant
            if correction in ("resonant", "resonant2") or (correction == "auto" and has_res):
                return pick(self.resonant_correction)
            return pick(self.static_correction)
        w2 = (2 * np.pi * np.atleast_1d(np.asarray(freqs_hz, dtype=float)))[:, None, None] ** 2
        static = pick(self.static_correction)[None] + (0.0 if correction == "static" else
                                                        w2 * pick(self.static_correction_slope)[None])
        if correction in ("static", "static2") or not has_res:
            return static
        wr2 = (2 * np.pi * self.resonant_correction_hz) ** 2
        res = self.resonant_correction[None] + (0.0 if correction == "resonant" else
                                                (w2 - wr2) * pick(self.resonant_correction_slope)[None])
        if correction in ("resonant", "resonant2"):
            return res
        return np.where(w2 > 0.5 * wr2, res, static)

    def frequency_response(self, freqs_hz, rotation_rate: float = 0.0, correction: str = "auto",
                           modal: bool = False) -> np.ndarray:
        """H(f) of shape (nf, n_out, n_in): out/v_in = C (K − ω²M + iω(D + ΩG))⁻¹ B + F + correction.

        ``correction``: "auto", "none", "static", "static2", "resonant", "resonant2" (see the
        class docstring). ``modal=True`` returns the coordinates per volt,
        shape (nf, 2, n_in)."""
        correction = self._resolve(correction)
        w = 2 * np.pi * np.atleast_1d(np.asarray(freqs_hz, dtype=float))
        Z = (self.stiffness[None] - w[:, None, None] ** 2 * self.mass[None]
             + 1j * w[:, None, None] * (self.damping + rotation_rate * self.gyroscopic)[None])
        Q = np.linalg.solve(Z, np.broadcast_to(self.input_matrix, (w.size, 2, self.input_matrix.shape[1])))
        if modal:
            return Q
        H = self.output_matrix[None] @ Q + self.feedthrough[None] + self._correction(correction, freqs_hz)
        return H + self.residual_response(freqs_hz) if correction == "modes" else H

    def _resolve(self, correction: str) -> str:
        """"auto" = "modes" when the model carries residual modes, else "auto" (see class doc)."""
        return "modes" if correction == "auto" and self.n_residual else correction

    def state_space_matrices(self, rotation_rate: float = 0.0, correction: str = "auto"):
        """(A, B, C, D) with state [x, y, ẋ, ẏ] (+ the residual states, see ``state_names``),
        inputs ``input_names``, outputs ``output_names``.

        ``correction``: "modes" (the residual modes as 2r extra states η_k, η̇_k with
        η̈_k + γ_k η̇_k + ω_k² η_k = b_kᵀ v_in, out += Σ c_k η_k; D = feed-through), "auto" (=
        "modes" when the model carries residual modes, else "resonant"), or a constant D term
        "none", "static", "resonant". The residual modes are not rotation-coupled (Ω only in the
        pair's block)."""
        correction = self._resolve(correction)
        Minv = np.linalg.inv(self.mass)
        A = np.block([[np.zeros((2, 2)), np.eye(2)],
                      [-Minv @ self.stiffness, -Minv @ (self.damping + rotation_rate * self.gyroscopic)]])
        B = np.vstack([np.zeros_like(self.input_matrix), Minv @ self.input_matrix])
        C = np.hstack([self.output_matrix, np.zeros_like(self.output_matrix)])
        D = self.feedthrough + self._correction(correction)
        if correction == "modes":
            r = self.n_residual
            wk2 = (2 * np.pi * self.residual_frequencies_hz) ** 2
            Ar = np.block([[np.zeros((r, r)), np.eye(r)], [-np.diag(wk2), -np.diag(self.residual_damping)]])
            A = np.block([[A, np.zeros((4, 2 * r))], [np.zeros((2 * r, 4)), Ar]])
            B = np.vstack([B, np.zeros_like(self.residual_input), self.residual_input])
            C = np.hstack([C, self.residual_output, np.zeros_like(self.residual_output)])
        return A, B, C, D

    def state_names(self, correction: str = "auto") -> list:
        """State order of ``state_space_matrices``/``to_state_space``: x, y, x_dot, y_dot, then
        (correction "modes") eta_1..eta_r, then eta_1_dot..eta_r_dot (residual term k =
        ``residual_labels[k-1]``, unit modal mass, coordinate in kg^0.5 m)."""
        names = ["x", "y", "x_dot", "y_dot"]
        if self._resolve(correction) == "modes":
            r = self.n_residual
            names += [f"eta_{k + 1}" for k in range(r)] + [f"eta_{k + 1}_dot" for k in range(r)]
        return names

    def to_state_space(self, rotation_rate: float = 0.0, correction: str = "auto"):
        """python-control ``StateSpace`` (optional dependency ``control``).

        States ``state_names(correction)`` (x, y, x_dot, y_dot, then the residual states);
        inputs ``input_names`` (volts); outputs ``output_names``."""
        try:
            import control
        except ImportError as exc:  # pragma: no cover - depends on the environment
            raise GyrofemInputError("python-control is not installed: pip install 'gyrofem[control]'") from exc
        A, B, C, D = self.state_space_matrices(rotation_rate, correction)
        return control.ss(A, B, C, D, states=self.state_names(correction),
                          inputs=list(self.input_names), outputs=list(self.output_names))

    def replace(self, **changes) -> "ReducedModel":
        return dataclasses.replace(self, **changes)


# =================================================================== reduction of an FE model
def default_conditions(model) -> dict:
    """Drive nets driven, sense nets open (voltage amplifiers), anything else shorted."""
    out = {}
    for name in model.net_names:
        role = model.net_roles.get(name, "")
        out[name] = "driven" if role.endswith("drive") else "open" if role.endswith("sense") else "shorted"
    return out


def _check_conditions(model, conditions: dict | None) -> dict:
    conds = default_conditions(model)
    for name, cond in (conditions or {}).items():
        if name not in model.net_names:
            raise GyrofemInputError(f"electrical condition for unknown net {name!r} (nets: {', '.join(model.net_names)})")
        if cond not in CONDITIONS:
            raise GyrofemInputError(f"net {name!r}: condition {cond!r} is not one of {', '.join(CONDITIONS)}")
        conds[name] = cond
    return conds


def _ShiftInvert(K, M, U, Coo, sigma: float, factor=None):      # noqa: N802 - kept name of the former class
    """(K + U C⁻¹ Uᵀ − σ M)⁻¹ by one LDLᵀ of K − σM (``factor``, or a new one) and the Woodbury
    identity (:class:`fem.solvers.eigen.ShiftInvert`).

    U = Θ_open, C = capacitance of the open nets: open nets stiffen K by Θ_o C_oo⁻¹ Θ_oᵀ (eq. 6.4)."""
    from gyrofem.fem.solvers.eigen import LowRankUpdate, ShiftInvert
    update = LowRankUpdate(np.asarray(U, dtype=float), np.asarray(Coo, dtype=float)) if U.shape[1] else None
    return ShiftInvert(K, M, sigma, update, factor=factor)


def _modal_operator(modes, K, M, U, Coo):
    """The open-net operator (K + U C⁻¹ Uᵀ)⁻¹ on the LDLᵀ of K that a modal solve kept
    (``modes.factor``: a :class:`fem.solvers.eigen.ShiftInvert` at σ = 0 without update, i.e.
    all nets shorted on a supported device) — no new factorization; None when the modes were
    solved at another shift (free structure, target frequency) or with an update.

    The factor must be of this K: checked by the normwise backward error of one solve,
    ‖Kx − b‖∞ / (‖K‖∞‖x‖∞ + ‖b‖∞) ≤ 1e-10 for a seeded random b (a backward-stable LDLᵀ of K
    gives ~1e-16; the factor of another stiffness, e.g. with open nets, gives orders more)."""
    from gyrofem.fem.solvers.eigen import ShiftInvert
    op = getattr(modes, "factor", None)
    if not isinstance(op, ShiftInvert) or op.sigma != 0.0 or op.update is not None:
        return None
    if op.shape != K.shape:
        raise GyrofemInputError(f"two-mode reduction: modes= has {op.shape[0]} DOFs, the model {K.shape[0]}")
    b = np.random.default_rng(0).standard_normal(K.shape[0])
    x = op.factor.solve(b)
    knorm = float(abs(K).sum(axis=1).max())
    err = float(np.abs(K @ x - b).max()) / (knorm * float(np.abs(x).max()) + float(np.abs(b).max()))
    if not err <= 1e-10:
        raise GyrofemInputError(f"two-mode reduction: modes= was not solved on this model's stiffness with every "
                                f"net shorted (backward error {err:.1e} of its factor)")
    from gyrofem.fem.elements.shell import single_thread_blas
    with single_thread_blas():           # as inside eigensolve: the Woodbury products summed in one order
        return _ShiftInvert(K, M, U, Coo, 0.0, factor=op.factor)


def _residual_at_shift(op0, K, M, U, Coo, sigma, residual):
    """``residual(op)`` with op = (K + U C⁻¹ Uᵀ − σM)⁻¹ on a sibling LDLᵀ of ``op0``'s factor
    (its ordering and symbolic analysis reused, :meth:`fem.solvers.factor.LDLFactor.sibling`),
    or on a factorization of its own when the patterns differ."""
    from gyrofem.fem.solvers.eigen import shifted
    from gyrofem.fem.solvers.factor import LDLFactor
    base = getattr(op0, "factor", None)
    base = getattr(base, "ldl", base)
    if isinstance(base, LDLFactor):
        with base.sibling(shifted(K, M, sigma)) as F:
            if F is not None:
                return residual(_ShiftInvert(K, M, U, Coo, sigma, factor=F))
    return residual(_ShiftInvert(K, M, U, Coo, sigma))


def _eigenpairs(K, M, U, Coo, target_hz, nev, op=None):
    """Eigenpairs of (K + U Coo⁻¹ Uᵀ) φ = ω² M φ nearest (2π target)² (the lowest for None),
    M-normalised, ascending, Sturm-checked (:func:`fem.solvers.eigen.eigensolve`), and the
    shift-invert operator (``op`` reuses one at the same shift)."""
    from gyrofem.fem.solvers.eigen import Lowest, LowRankUpdate, Nearest, eigensolve
    ndof = K.shape[0]
    update = LowRankUpdate(np.asarray(U, dtype=float), np.asarray(Coo, dtype=float)) if U.shape[1] else None
    nev = min(nev, ndof - 2)
    request = Lowest(nev) if target_hz is None else Nearest(nev, float(target_hz))
    # the lowest modes at σ = 0: the operator is then K_e⁻¹ itself, reused for the static correction
    res = eigensolve(K, M, request, update=update, operator=op, sigma=0.0 if target_hz is None else None)
    return res.eigenvalues, res.shapes, res.operator


def _frame_matrix(b: dict, roles: dict) -> np.ndarray:
    """A = Σ_primary b̂b̂ᵀ − Σ_secondary b̂b̂ᵀ for the nets' 2-vectors b_j = Φᵀθ_j."""
    A = np.zeros((2, 2))
    for name, vec in b.items():
        norm = np.linalg.norm(vec)
        if norm == 0:
            continue
        role = roles.get(name, "")
        sign = 1.0 if role in PRIMARY_ROLES else -1.0 if role in SECONDARY_ROLES else 0.0
        A += sign * np.outer(vec, vec) / norm**2
    return A


def _pair_score(c: np.ndarray, b_by_net: dict, roles: dict) -> float:
    """n-pattern score of a candidate pair: smallest singular value of its (net × 2) coupling
    times the frame quality (λmax − λmin)/(2·#nets) of A, which is 1 when the primary nets see
    one pattern only and the secondary nets only the other (the n = 2 pair with 8 ceramics)."""
    sv = np.linalg.svd(c, compute_uv=False)
    lam = np.linalg.eigvalsh(_frame_matrix(b_by_net, roles))
    nroles = sum(1 for k in b_by_net if roles.get(k, "") in PRIMARY_ROLES + SECONDARY_ROLES)
    quality = (lam[-1] - lam[0]) / max(nroles, 1)
    return float(sv[-1] * max(quality, 0.0))


def _signed_frame(Phi_theta: dict, roles: dict) -> np.ndarray:
    """Columns e_x, e_y (orthonormal) in the pair's M-orthonormal basis.

    e_x maximises the primary-net coupling and minimises the secondary one; signs: the
    primary-sense coupling θ_psᵀψ_x > 0 and secondary-sense θ_ssᵀψ_y > 0 (identical ceramics at
    0° and 45°, so y is x rotated by +90°/n); with a drive net only, θ_pdᵀψ_x < 0 (90°: cos 180°)
    and θ_sdᵀψ_y < 0 (135°: sin 270°)."""
    by_role = {roles.get(k, ""): v for k, v in Phi_theta.items()}
    if not any(r in by_role for r in PRIMARY_ROLES) or not any(r in by_role for r in SECONDARY_ROLES):
        raise GyrofemInputError("two-mode reduction: the model needs net_roles naming at least one primary "
                                "and one secondary net to define the electrode frame")
    lam, vec = np.linalg.eigh(_frame_matrix(Phi_theta, roles))
    ex = vec[:, -1]
    ey = np.array([-ex[1], ex[0]])
    if "primary_sense" in by_role:
        sx = np.sign(by_role["primary_sense"] @ ex)
    else:
        sx = -np.sign(by_role["primary_drive"] @ ex)
    if "secondary_sense" in by_role:
        sy = np.sign(by_role["secondary_sense"] @ ey)
    else:
        sy = -np.sign(by_role["secondary_drive"] @ ey)
    return np.column_stack([ex * (sx or 1.0), ey * (sy or 1.0)])


def _reduced_damping(spec, m, n, E, lam_pair, Psi, model):
    """Reduced damping matrix from ``spec`` (see ``two_mode``)."""
    if spec is None:
        if model.D is None:
            return np.zeros((2, 2)), "none"
        Dr = Psi.T @ (model.D @ Psi)
        return 0.5 * (Dr + Dr.T), "projected model.D"
    if "quality_factor" in spec:
        Q = check_quality_factor(spec["quality_factor"])
        c = modal_viscous(np.sqrt(lam_pair), Q)          # modal viscous: c_i = ω_i/Q (τ_i = 2Q/ω_i)
        return m * (E.T @ np.diag(c) @ E), f"modal Q = {Q:g}"
    try:
        t1, t2 = float(spec["tau1_s"]), float(spec["tau2_s"])
        th = math.radians(float(spec.get("damping_angle_deg", 0.0)))
    except (KeyError, TypeError, ValueError) as exc:
        raise GyrofemInputError("damping: give quality_factor, or tau1_s, tau2_s and damping_angle_deg") from exc
    D = tau_matrix(t1, t2, th, n, modal_mass=m)
    return D, f"time constants {t1:g} s, {t2:g} s, axis {math.degrees(th):g} deg"


def _geometry_of(model, geometry):
    """The ModeGeometry (points, translation) to use: the argument, else the model's shell geometry
    (``model.info``), else None (a model without a shell)."""
    if geometry is not None:
        return geometry
    info = getattr(model, "info", None)
    if info is not None and info.shell_points is not None and info.shell_translation is not None:
        return _Geometry(np.asarray(info.shell_points), info.shell_translation)
    return None


@dataclass(frozen=True)
class _Geometry:
    """points (P, 3) and translation (3P × ndof): as fem.solvers.modes.ModeGeometry."""
    points: np.ndarray
    translation: object

    def displacements(self, shapes):
        return (self.translation @ shapes).reshape(len(self.points), 3, -1)


def lip_fourier(Phi: np.ndarray, geometry, n: int) -> np.ndarray:
    """(2, k) Fourier coefficients (a_c, a_s) of the radial displacement on the lip ring,
    w(θ) ≈ a_c cos nθ + a_s sin nθ, for the shapes Phi (ndof, k).

    The lip ring = the geometry points at the largest z; periodic trapezoidal rule in θ
    (a = (1/π)∮ w cos nθ dθ), exact for the n-harmonic on a uniform ring of more than 2n points."""
    pts = np.asarray(geometry.points, dtype=float)
    z = pts[:, 2]
    ring = np.flatnonzero(z >= z.max() - 1e-9 * max(np.ptp(z), 1e-30))
    if ring.size < 2 * n + 1:
        raise GyrofemInputError(f"two-mode reduction: the lip ring has {ring.size} points, need > {2 * n}")
    U = geometry.displacements(Phi)[ring]                      # (P, 3, k)
    th = np.arctan2(pts[ring, 1], pts[ring, 0])
    order = np.argsort(th)
    th, U = th[order], U[order]
    w = U[:, 0] * np.cos(th)[:, None] + U[:, 1] * np.sin(th)[:, None]
    dth = 0.5 * (np.roll(th, -1) - np.roll(th, 1))
    dth[0] += np.pi
    dth[-1] += np.pi
    basis = np.vstack([np.cos(n * th), np.sin(n * th)]) * dth / np.pi
    return basis @ w


def _geometric_frame(W: np.ndarray) -> np.ndarray:
    """Electrode frame from the lip Fourier coefficients W (2 × 2: rows cos, sin; cols modes):
    ψ_x pure cos nθ (antinode at 0°, the primary-sense electrode), ψ_y pure sin nθ, both with a
    positive (outward) coefficient."""
    A = np.outer(W[0], W[0]) - np.outer(W[1], W[1])
    ex = np.linalg.eigh(A)[1][:, -1]
    ey = np.array([-ex[1], ex[0]])
    return np.column_stack([ex * (np.sign(W[0] @ ex) or 1.0), ey * (np.sign(W[1] @ ey) or 1.0)])


def _electrical(model, conds):
    """Condensation of the nets (the dissertation's eqs. 6.2-6.4): v_o = −C_oo⁻¹(Θ_oᵀ r + C_od v_d).

    Returns Θ (dense), driven and open net indices, Θ_o, C_oo, the input matrix B_full
    (ndof × n_driven, force per volt: Θ_d − Θ_o C_oo⁻¹ C_od), the output matrix C_full
    (n_out × ndof: −C_oo⁻¹Θ_oᵀ rows for open nets [V], Θ_cᵀ − C_co C_oo⁻¹ Θ_oᵀ for charge nets [C]),
    the feed-through F (n_out × n_driven), output names and units."""
    import scipy.sparse as sp
    names = list(model.net_names)
    Theta = model.theta.toarray() if sp.issparse(model.theta) else np.asarray(model.theta, dtype=float)
    Cap = np.asarray(model.capacitance, dtype=float)
    d = [i for i, nm in enumerate(names) if conds[nm] == "driven"]
    o = [i for i, nm in enumerate(names) if conds[nm] == "open"]
    Uo, Coo = Theta[:, o], Cap[np.ix_(o, o)]
    Cod = Cap[np.ix_(o, d)]
    Coo_inv_Uo_T = np.linalg.solve(Coo, Uo.T) if o else np.zeros((0, Theta.shape[0]))
    Coo_inv_Cod = np.linalg.solve(Coo, Cod) if o else np.zeros((0, len(d)))
    B_full = Theta[:, d] - Uo @ Coo_inv_Cod
    out_rows, out_ft, out_names, out_units = [], [], [], []
    for k, nm in enumerate(names):
        if conds[nm] == "open":
            r = o.index(k)
            out_rows.append(-Coo_inv_Uo_T[r])
            out_ft.append(-Coo_inv_Cod[r])
            out_units.append("V")
        elif conds[nm] == "charge":
            Cko = Cap[np.ix_([k], o)]
            out_rows.append(Theta[:, k] - (Cko @ Coo_inv_Uo_T).ravel())
            out_ft.append(Cap[k, d] - (Cko @ Coo_inv_Cod).ravel())
            out_units.append("C")
        else:
            continue
        out_names.append(nm)
    C_full = np.array(out_rows, dtype=float).reshape(len(out_names), Theta.shape[0])
    F = np.array(out_ft, dtype=float).reshape(len(out_names), len(d))
    return Theta, d, o, Uo, Coo, B_full, C_full, F, out_names, out_units


def _equivalent_q(damping, lam_pair) -> float | None:
    """The modal Q the residual terms get: the given Q, or ω̄τ̄/2 of a damping imperfection
    (c̄ = 1/τ₁ + 1/τ₂ = ω̄/Q), None without a damping spec."""
    if damping is None:
        return None
    if "quality_factor" in damping:
        return float(damping["quality_factor"])
    cbar = 1.0 / float(damping["tau1_s"]) + 1.0 / float(damping["tau2_s"])
    return float(np.sqrt(lam_pair).mean() / cbar)


def _band_top_hz(lam_pair, damping) -> float:
    """Upper edge of the design band: 5 half-power bandwidths above the upper pair frequency
    (1 % above it without damping)."""
    q = _equivalent_q(damping, lam_pair)
    return float(math.sqrt(lam_pair.max()) / (2 * math.pi) * (1 + (5.0 / q if q else 0.01)))


def _residual_modes(lam, phi, pair, cand, B, C, M, Ke_mv, op0, damping, lam_pair, model=None, *,
                    tol: float, band_top_hz: float, geometry=None) -> dict:
    """Residual second-order terms for the truncated modes (see ``two_mode``): the selected
    candidate modes J, then the Krylov residual vectors of the rest. Returns the ReducedModel
    residual_* fields plus "meta"."""
    Phi_p = phi[:, list(pair)]
    Cp, Bp = C @ Phi_p, Phi_p.T @ B
    scale = float(np.abs(Cp @ (Bp / lam[list(pair)][:, None])).max())     # the pair's static response
    wt2 = (2 * math.pi * band_top_hz) ** 2
    scores = {}
    for k in cand:
        x = wt2 / lam[k]
        scores[k] = float(np.abs(np.outer(C @ phi[:, k], phi[:, k] @ B)).max() / lam[k] * abs(x * x / (1 - x)))
    J = sorted((k for k in cand if scores[k] > tol * scale), key=lambda k: lam[k])
    Phi = phi[:, list(pair) + J]

    def deflate(X):
        return X - Phi @ (Phi.T @ (M @ X))
    X0 = op0.solve(B)
    X1 = deflate(op0.solve(B - M @ (Phi @ (Phi.T @ B))))
    X2 = deflate(op0.solve(M @ X1))
    X3 = deflate(op0.solve(M @ X2))
    s0 = float(np.einsum("ij,ij->j", X0, M @ X0).max())          # M-norm² of the full static deflection
    lam_bar = float(lam_pair.mean())
    V = np.hstack([X1, lam_bar * X2])                # both blocks on the scale of a static deflection
    for _ in range(2):                                # M-orthonormal basis, twice for round-off
        V = deflate(V)
        if not V.shape[1]:
            break
        g, U = np.linalg.eigh(V.T @ (M @ V))
        keep = g > 1e-16 * s0                         # drop directions below round-off of the static solve
        V = V @ (U[:, keep] / np.sqrt(g[keep]))
    Kv = V.T @ Ke_mv(V) if V.shape[1] else np.zeros((0, 0))
    lam_v, Z = np.linalg.eigh(0.5 * (Kv + Kv.T))
    if np.any(lam_v <= 0):
        raise RuntimeError("two-mode reduction: residual vectors with a non-positive Rayleigh quotient")
    Psi_v = V @ Z
    lam_all = np.concatenate([lam[J], lam_v])
    Psi_all = np.hstack([phi[:, J], Psi_v])
    c_all, b_all = C @ Psi_all, Psi_all.T @ B
    # first unmatched moment of the rest (Krylov residual vectors): true C X3 vs the terms' Σ c b / λ³
    E2 = C @ X3 - (c_all[:, len(J):] / lam_v[None] ** 3) @ b_all[len(J):]
    q = _equivalent_q(damping, lam_pair)
    if q:
        gamma = np.sqrt(lam_all) / q
        damping_note = f"modal Q = {q:g} (c_k = omega_k/Q)"
    elif model is not None and model.D is not None:
        gamma = np.einsum("ik,ik->k", Psi_all, model.D @ Psi_all)
        damping_note = "projected model.D (diagonal)"
    else:
        gamma = np.zeros_like(lam_all)
        damping_note = "none"
    labels = []
    classes = None
    if geometry is not None and J:
        from gyrofem.fem.solvers.modes import classify_modes
        try:
            classes = classify_modes(phi[:, J], geometry)
        except Exception:                               # noqa: BLE001 - labels are informative only
            classes = None
    for idx, k in enumerate(J):
        f = math.sqrt(lam[k]) / (2 * math.pi)
        labels.append(f"mode {f:.1f} Hz" + (f" n={classes[idx].n} m={classes[idx].m}" if classes else ""))
    labels += [f"residual vector {math.sqrt(v) / (2 * math.pi):.1f} Hz" for v in lam_v]
    rest = [k for k in cand if k not in J]
    meta = {
        "method": "selected truncated modes + Krylov residual vectors (K_e^-1 B, K_e^-1 M K_e^-1 B) of the rest",
        "selected_modes_hz": [float(math.sqrt(lam[k]) / (2 * math.pi)) for k in J],
        "selected_mode_scores": [scores[k] / scale for k in J],
        "candidates": len(cand),
        "highest_candidate_hz": float(math.sqrt(lam.max()) / (2 * math.pi)),
        "unselected_candidates_hz": [float(math.sqrt(lam[k]) / (2 * math.pi)) for k in rest],
        "max_unselected_score": float(max((scores[k] for k in rest), default=0.0) / scale),
        "residual_vector_frequencies_hz": [float(math.sqrt(v) / (2 * math.pi)) for v in lam_v],
        "band_top_hz": band_top_hz, "tol": tol, "pair_static_scale": scale,
        "error_moment": E2.tolist(),
        "damping": damping_note,
    }
    return {"residual_frequencies_hz": np.sqrt(lam_all) / (2 * math.pi), "residual_damping": gamma,
            "residual_input": b_all, "residual_output": c_all, "residual_labels": tuple(labels), "meta": meta}


def reference_response(model, conditions: dict | None, freqs_hz, *, quality_factor: float | None = None,
                       rotation_rate: float = 0.0, target_hz: float | None = None, tol: float = 1e-10) -> np.ndarray:
    """Full-model drive→sense transfer functions, to check a reduction: shape (nf, n_out, n_in),
    outputs/inputs ordered as in :func:`two_mode`.

    Solves, at each ω, [K(1 + i/Q) + iω(D + ΩG) − ω²M + Θ_o C_oo⁻¹ Θ_oᵀ] r = B v_d (structural
    damping from Q on the mechanical stiffness, as ``fem.solvers.harmonic``; or model.D) by GMRES to the
    relative residual ``tol``, preconditioned by the exact real factorisation at
    σ = (2π target)² (Woodbury for the open nets; ``target_hz`` must not be an eigenfrequency;
    default 0.99 × the lowest frequency); out = C r + F v_d."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla
    conds = _check_conditions(model, conditions)
    Theta, d, o, Uo, Coo, B_full, C_full, F, _, _ = _electrical(model, conds)
    K, M = sp.csr_matrix(model.K), sp.csr_matrix(model.M)
    freqs = np.atleast_1d(np.asarray(freqs_hz, dtype=float))
    # the preconditioner's shift must not sit on an eigenvalue (a singular factorisation):
    # default 1 % below the lowest requested frequency
    sigma = (2 * np.pi * (target_hz if target_hz is not None else 0.99 * float(freqs.min()))) ** 2
    pre = _ShiftInvert(K, M, Uo, Coo, sigma)
    ndof = K.shape[0]
    P = spla.LinearOperator((ndof, ndof), dtype=complex,
                            matvec=lambda x: pre.solve(x.real) + 1j * pre.solve(x.imag))
    eta = 0.0 if quality_factor is None else 1.0 / quality_factor
    D = None if model.D is None else sp.csr_matrix(model.D)
    G = sp.csr_matrix(model.G)
    Cinv = np.linalg.inv(Coo) if o else np.zeros((0, 0))
    H = np.zeros((freqs.size, C_full.shape[0], len(d)), dtype=complex)
    for k, f in enumerate(freqs):
        w = 2 * np.pi * f
        A = (K * (1 + 1j * eta) - w * w * M + (1j * w * rotation_rate) * G).tocsr()
        if D is not None:
            A = A + 1j * w * D

        def matvec(x, A=A):
            y = A @ x
            if o:
                y = y + Uo @ (Cinv @ (Uo.T @ x))
            return y
        op = spla.LinearOperator((ndof, ndof), matvec=matvec, dtype=complex)
        for j in range(len(d)):
            b = B_full[:, j].astype(complex)
            x, info = spla.gmres(op, b, M=P, rtol=tol, atol=0.0, restart=100, maxiter=3)
            if info != 0:   # the true residual stalls at round-off near a resonance: accept 1e-8
                res = np.linalg.norm(op @ x - b) / np.linalg.norm(b)
                if not res < 1e-8:
                    raise RuntimeError(f"reference_response: GMRES residual {res:.1e} at {f:g} Hz")
            H[k, :, j] = C_full @ x
        H[k] += F
    return H


def two_mode(model, conditions: dict | None = None, *, target_hz: float | None = None,
             damping: dict | None = None, n: int = 2, nev: int = 8, pair: tuple | None = None,
             static_correction: bool = True, frame: str = "auto", normalization: str = "auto",
             geometry=None, provenance: dict | None = None, residual_modes: int = 16,
             residual_tol: float = 1e-3, modes=None) -> ReducedModel:
    """Reduce a coupled FE model (``fem.assembly.model.FEModel``) to the two-mode generic gyro.

    ``conditions``: net -> "driven" (input, volts), "open" (q = 0, voltage output, stiffens by
    Θ_o C_oo⁻¹ Θ_oᵀ, the dissertation's eq. 6.4), "shorted" (v = 0, no output) or "charge" (v = 0, charge
    output, a charge amplifier, the dissertation's §6.3). Default: drive nets driven, sense nets open.

    The n-pair is the eigenpair of (K + Θ_o C_oo⁻¹ Θ_oᵀ, M) nearest ``target_hz`` (or among the
    lowest ``nev`` modes) with the strongest n-pattern electrode coupling (``pair`` overrides
    the choice, indices into the ``nev`` modes found), rotated within the pair to the electrode
    frame: x couples to the primary nets and not to the secondary ones (least squares over all
    nets), y ⟂ x (M-orthogonal), signs as in ``_signed_frame``. Ψ = Φ E s.

    ``damping``: None (project model.D, or undamped), {"quality_factor": Q} (modal, c_i = ω_i/Q),
    or {"tau1_s", "tau2_s", "damping_angle_deg"} (a damping imperfection, eq. 5.1).
    ``frame``: "electrodes" (geometry-free, from Θ as above), "geometry" (x = the pure cos nθ
    radial pattern on the lip ring, y = pure sin nθ, θ from global x; needs ``geometry``, a
    ``fem.solvers.modes.ModeGeometry``; default the model's shell geometry, ``model.info``), "auto" = geometry if given.
    ``normalization``: "modal_mass" (m = 1 kg, x in kg^0.5·m) or "lip_radial" (x, y in metres
    of the n-pattern radial amplitude on the lip, a_c(ψ_x) = 1; needs geometry); "auto" =
    lip_radial when geometry is available.
    ``static_correction``: compute the truncated modes' contribution R(f) to every drive→sense
    response at f = 0 (residual flexibility, S = C_out K_e⁻¹ B − C_r K_r⁻¹ B_r) and at
    f_r = 0.999 × the lower pair frequency (the resonant correction; 0.1 % below so that the
    factorisation is regular even for a degenerate pair; R varies on the scale of the distance
    to the next coupled mode, so R(f_r) is R at the pair to that accuracy).

    ``residual_modes`` (default 16; 0 = none; needs ``static_correction``): the truncated modes'
    contribution R(ω) = Σ_{k ∉ pair} c_k b_kᵀ/(λ_k − ω²) (c_k = Cφ_k, b_k = B_fullᵀφ_k,
    φ_k M-normalised eigenvectors of (K_e, M), K_e = K + Θ_o C_oo⁻¹ Θ_oᵀ) as r second-order
    terms, so that one model serves near resonance and far from it (the static and resonant
    corrections are Taylor expansions about one point each; the mode-acceleration series in
    ω²/λ_k diverges above the lowest truncated mode):

    1. ``residual_modes`` extra eigenpairs are computed with the pair (the ``nev`` nearest the
       shift are searched for the pair, the others are candidates). Candidate k gets the score
       s_k = max|c_k b_kᵀ|/λ_k · |x_k²/(1 − x_k)|, x_k = ω_t²/λ_k, ω_t = the top of the design
       band (5 half-power bandwidths above the upper pair frequency): the exact error of
       leaving mode k to a two-term (static + residual-mass) expansion at ω_t. The modes with
       s_k > ``residual_tol`` × max|C_r K_r⁻¹ B_r| (the pair's static response) are kept
       explicitly, each as c_k b_kᵀ/(λ_k − ω² + iωγ_k) (set J).
    2. The rest (every mode not in the pair or J, computed or not) is represented by the
       Krylov residual vectors X₁ = K_e⁻¹B_⊥, X₂ = K_e⁻¹M X₁ (B_⊥ = B − MΦΦᵀB, Φ = pair ∪ J,
       each M-deflated against Φ): the Rayleigh–Ritz pseudo-modes ψ_p of (K_e, M) on
       span{X₁, X₂} (at most 2 n_in terms, frequencies from their Rayleigh quotients). This
       one-sided Krylov projection reproduces the first two moments of the rest exactly —
       its static flexibility Σ_rest c b/λ (so the model is exact at DC) and its residual mass
       Σ_rest c b/λ² — while keeping every term a proper second-order system.
    3. Damping γ_k = ω_k/Q (the given Q, or Q = ω̄τ̄/2 of a damping imperfection, or the
       diagonal of ΨᵀDΨ for model.D, or 0).

    Error estimate (undamped, ω² below the lowest eigenvalue of the rest): the first unmatched
    moment, R(ω) − R̃(ω) ≈ ω⁴ E₂, E₂ = C X₃ − Σ_p c_p b_pᵀ/λ_p³ with X₃ = K_e⁻¹M X₂ (stored in
    ``meta["residual"]["error_moment"]``), plus for each unselected candidate at most
    s_k-like terms c_k b_kᵀ x²/(λ_k(1 − x)) near its own resonance (the largest score left out
    is ``meta["residual"]["max_unselected_score"]``, relative to the pair's static response).
    The modes left out are not represented at their own resonances: their resonances (and
    the frequencies above the highest selected mode) end the band where the model holds.

    ``modes``: a :class:`fem.solvers.modes.ModeSet` of this model with every net shorted (e.g.
    the modal solve of ``gyrofem run``) whose LDLᵀ of K at σ = 0 is reused (with ``target_hz``
    None): the open-net eigen-solve, its Sturm counts, the static and the resonant corrections
    then need no new ordering or factorization of their own (the counts and the resonant shift
    are numerical refactorizations on its symbolic analysis). Modes solved at another shift are
    not reusable and the reduction factors its own (``meta["reused_modal_factor"]`` says which).
    """
    import scipy.sparse as sp
    from gyrofem.fem.progress import stage

    conds = _check_conditions(model, conditions)
    names = list(model.net_names)
    Theta, d, o, Uo, Coo, B_full, C_full, F, out_names, out_units = _electrical(model, conds)
    Cap = np.asarray(model.capacitance, dtype=float)
    K = sp.csr_matrix(model.K)
    M = sp.csr_matrix(model.M)

    extra = int(residual_modes) if (static_correction and d and out_names) else 0
    if extra < 0:
        raise GyrofemInputError(f"two-mode reduction: residual_modes must be >= 0, got {residual_modes}")
    where = f"near {target_hz:g} Hz" if target_hz else f"(lowest {nev} modes)"
    reuse = _modal_operator(modes, K, M, Uo, Coo) if (modes is not None and target_hz is None) else None
    with stage(f"two-mode reduction: eigenpairs {where}" + (f" + {extra} residual-mode candidates" if extra else "")
               + (" on the modal solve's factor" if reuse is not None else "")):
        lam_all, phi_all, shift_op = _eigenpairs(K, M, Uo, Coo, target_hz, nev + extra, op=reuse)
    factor0 = shift_op if target_hz is None else None
    # the pair is searched among the nev modes nearest the shift (the modes a solve with
    # nev alone returns); the other computed modes are the residual-mode candidates
    sigma0 = 0.0 if target_hz is None else (2 * np.pi * target_hz) ** 2
    near = np.sort(np.argsort(np.abs(lam_all - sigma0), kind="stable")[:nev])
    lam, phi = lam_all[near], phi_all[:, near]
    c_all = Theta.T @ phi / np.sqrt(np.abs(np.diag(Cap)))[:, None]   # (nnets, nmodes)
    if pair is None:
        best, pair = -1.0, None
        for i in range(len(lam)):
            for j in range(i + 1, len(lam)):
                b = {nm: np.array([c_all[k, i], c_all[k, j]]) for k, nm in enumerate(names)}
                s = _pair_score(c_all[:, [i, j]], b, model.net_roles) / math.sqrt(math.sqrt(lam[i] * lam[j]))
                if s > best:
                    best, pair = s, (i, j)
        if pair is None or best <= 0:
            raise GyrofemInputError("two-mode reduction: no mode pair with an n-pattern electrode coupling found "
                                    "(give target_hz near the pair)")
    i, j = pair
    Phi = phi[:, [i, j]]
    lam_pair = lam[[i, j]]
    PhiT_theta = {nm: Phi.T @ Theta[:, k] for k, nm in enumerate(names)}
    geo = _geometry_of(model, geometry)
    if frame not in ("auto", "electrodes", "geometry") or normalization not in ("auto", "modal_mass", "lip_radial"):
        raise GyrofemInputError(f"two-mode reduction: unknown frame {frame!r} or normalization {normalization!r}")
    if geo is None and (frame == "geometry" or normalization == "lip_radial"):
        raise GyrofemInputError("two-mode reduction: frame/normalization needs the shell geometry (a model without a shell has none: pass geometry=)")
    W = lip_fourier(Phi, geo, n) if geo is not None else None
    E = _geometric_frame(W) if (frame == "geometry" or (frame == "auto" and geo is not None)) \
        else _signed_frame(PhiT_theta, model.net_roles)
    s = 1.0
    coordinate = "unit modal mass (m = 1 kg; x, y in kg^0.5 m)"
    if normalization == "lip_radial" or (normalization == "auto" and geo is not None):
        ax = (W @ E)[0, 0]
        if ax == 0:
            raise GyrofemInputError("two-mode reduction: the x pattern has no cos n-theta radial motion on the lip")
        s = 1.0 / abs(ax)
        coordinate = "m: radial amplitude of the n-wave pattern on the lip (x: cos n theta, y: sin n theta)"
    Psi = s * (Phi @ E)
    m = s * s
    Ke_pair = E.T @ np.diag(lam_pair) @ E * m
    Gr = Psi.T @ (sp.csr_matrix(model.G) @ Psi)
    Gr = 0.5 * (Gr - Gr.T)
    Dr, damping_note = _reduced_damping(damping, m, n, E, lam_pair, Psi, model)

    Br = Psi.T @ B_full
    Cr = C_full @ Psi
    S = S_res = S_slope = S_res_slope = None
    residual_terms = {}
    f_res = 0.0
    if static_correction and d:
        # residual of the truncated modes about σ: R(σ) = C X₁, dR/d(ω²)(σ) = C X₂ with
        # X₁ = (K_e − σM)⁻¹ (B − MΦΦᵀB), X₂ = (K_e − σM)⁻¹ M X₁, each M-deflated again: exactly
        # Σ_{k ∉ pair} (Cφ_k)(φ_kᵀB)/(λ_k − σ) and Σ_{k ∉ pair} (Cφ_k)(φ_kᵀB)/(λ_k − σ)²
        B_perp = B_full - M @ (Phi @ (Phi.T @ B_full))
        deflate = lambda X: X - Phi @ (Phi.T @ (M @ X))  # noqa: E731

        def residual(op):
            X1 = deflate(op.solve(B_perp))
            X2 = deflate(op.solve(M @ X1))
            return C_full @ X1, C_full @ X2
        with stage("two-mode reduction: static and resonant corrections (truncated modes)"):
            op0 = factor0 or _ShiftInvert(K, M, Uo, Coo, 0.0)
            S, S_slope = residual(op0)
            f_res = float((1.0 - 1e-3) * math.sqrt(lam_pair.min()) / (2 * math.pi))
            S_res, S_res_slope = _residual_at_shift(op0, K, M, Uo, Coo, (2 * math.pi * f_res) ** 2, residual)
        if extra:
            with stage("two-mode reduction: residual modes (selected truncated modes, Krylov residual vectors)"):
                Ke_mv = lambda X: K @ X + (Uo @ np.linalg.solve(Coo, Uo.T @ X) if o else 0.0)  # noqa: E731
                pair_all = (int(near[i]), int(near[j]))
                cand = [k for k in range(len(lam_all)) if k not in pair_all]
                residual_terms = _residual_modes(
                    lam_all, phi_all, pair_all, cand, B_full, C_full, M, Ke_mv, op0, damping, lam_pair, model,
                    tol=residual_tol, band_top_hz=_band_top_hz(lam_pair, damping), geometry=geo)
    meta = {
        "pair_frequencies_hz": [float(math.sqrt(v) / (2 * math.pi)) for v in lam_pair],
        "modes_found_hz": [float(math.sqrt(max(v, 0.0)) / (2 * math.pi)) for v in lam],
        "pair_indices": [int(i), int(j)],
        "conditions": conds,
        "damping": damping_note,
        "ndof": int(model.ndof),
        "reused_modal_factor": reuse is not None,
        "frame": "geometry" if (frame == "geometry" or (frame == "auto" and geo is not None)) else "electrodes",
        "frame_residual": float(np.linalg.norm([PhiT_theta[nm] @ E[:, 0] for nm in names
                                                if model.net_roles.get(nm, "") in SECONDARY_ROLES])),
    }
    residual_fields = {}
    if residual_terms:
        meta["residual"] = residual_terms.pop("meta")
        residual_fields = residual_terms
    return ReducedModel(
        n=n, mass=m * np.eye(2), stiffness=0.5 * (Ke_pair + Ke_pair.T), damping=Dr, gyroscopic=Gr,
        input_matrix=Br, output_matrix=Cr, feedthrough=F, static_correction=S,
        resonant_correction=S_res, resonant_correction_hz=f_res,
        static_correction_slope=S_slope, resonant_correction_slope=S_res_slope, **residual_fields,
        input_names=tuple(names[k] for k in d), output_names=tuple(out_names), output_units=tuple(out_units),
        coordinate=coordinate, net_roles=dict(model.net_roles), provenance=dict(provenance or {}), meta=meta)


def sense_conditions(model, sense: str) -> dict:
    from gyrofem.fem.reduction.two_mode import default_conditions
    conds = default_conditions(model)
    if sense == "charge":
        conds = {k: ("charge" if v == "open" else v) for k, v in conds.items()}
    return conds
