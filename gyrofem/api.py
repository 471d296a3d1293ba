"""The public Python API of gyrofem: plain functions from a case to typed results.

Every ``gyrofem`` subcommand is a thin wrapper over these functions (they parse options, call
them and format what they return). Units are SI throughout (m, kg, s, Hz, V, C, rad/s), angles in
degrees where a name ends in ``_deg``. Example (the README's Python section runs this verbatim)::

    import gyrofem

    case = gyrofem.load_case()                          # the embedded reference device
    case = case.replace({"base.stem_length": 3.5e-3})   # validated like a case file
    dev = gyrofem.build(case)                           # mesh + coupled FE model
    result = gyrofem.modes(dev)
    print(result.pair.frequencies_hz, result.pair.bryan_factor)
    reduced = gyrofem.reduce(dev, modal=result)         # two-mode reduced model (reusing its factorization)
    ftr = gyrofem.control(reduced, "ftr")               # force-to-rebalance offset and scale factor
    print(ftr.zero_rate_offset_deg_per_s, ftr.scale_factor, ftr.output_unit)

The chain's stages and the objects they return:

============================  ===============================================================
``load_case(path=None)``      :class:`~gyrofem.fem.case.Case` (frozen, validated); ``None``
                              gives the embedded reference device. ``Case.replace`` changes it
                              with the same validation and records the change.
``build(case)``               :class:`Device`: the case, its mesh and the assembled coupled model
                              (wiring and DOF limit checked before meshing)
``modes(dev)``                :class:`ModalResult`: natural modes (classified by n, m), the n = 2
                              pair (frequencies, split, mode angle, Bryan factor)
``harmonic(dev, net)``        admittance sweep of one net with k_eff (dict; see
                              :func:`gyrofem.fem.solvers.harmonic.analyse_sweep`)
``reduce(dev)``               :class:`~gyrofem.fem.reduction.two_mode.ReducedModel`: the two-mode generic gyro
``export(reduced, path)``     the reduced model as JSON / NPZ / MAT
``control(reduced, scheme)``  :class:`~gyrofem.fem.control.steady.Performance`: zero-rate
                              offset and scale factor of open loop, damping loop or FTR
============================  ===============================================================
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

__all__ = ["Device", "ModalResult", "load_case", "load_case_text", "build", "modes", "harmonic",
           "reduce", "export", "control", "provenance"]


def load_case(path=None):
    """The validated :class:`~gyrofem.fem.case.Case` of the case file at ``path`` (str or Path);
    ``None``: the embedded reference device (``cases/reference_vcg.toml`` shipped in the
    package). Raises :class:`~gyrofem.fem.errors.GyrofemInputError` (one line naming file, line and
    key) for a bad file."""
    from gyrofem.fem.case import embedded_case, load_case as _load
    return embedded_case() if path is None else _load(path)


def load_case_text(text: str, source: str = "<text>"):
    """The validated Case of TOML ``text`` (``source`` names it in error messages)."""
    from gyrofem.fem.case import load_case_text as _load_text
    return _load_text(text, source)


@dataclass(frozen=True)
class Device:
    """A case meshed and assembled: the input of every analysis.

    ``mesh`` is the :class:`~gyrofem.meshes.types.ResonatorMesh` (shell wall, ceramics, base, ties)
    and ``model`` the :class:`~gyrofem.fem.assembly.model.FEModel` (K, M, G per unit rotation rate about +z,
    electrode nets; a solid base condensed to its superelement unless the case says otherwise)."""

    case: object
    mesh: object
    model: object

    @property
    def dofs(self) -> int:
        return int(self.model.ndof)


def build(case, *, max_dofs: int | None = None, electrode_level: bool = False, analyses=()) -> Device:
    """Mesh ``case`` (a Case, or a path / None as :func:`load_case` takes) and assemble its coupled
    electromechanical model (progress lines on stderr).

    Checked before the expensive work, each a one-line
    :class:`~gyrofem.fem.errors.GyrofemInputError` naming the key: the electrode nets can serve
    ``analyses`` (names as in ``[analysis] run``); the DOF count is within ``max_dofs`` (default:
    the case's ``[analysis] max_dofs``) — estimated before meshing, counted after it, before
    assembly. ``electrode_level``: one net per ceramic electrode instead of the case's nets."""
    from gyrofem import meshes
    from gyrofem.fem import preflight
    from gyrofem.fem.assembly.assemble import assemble
    from gyrofem.fem.progress import stage

    if case is None or isinstance(case, (str, Path)):
        case = load_case(case)
    if analyses:
        preflight.check_wiring(case, analyses)
    preflight.check_size(case, max_dofs)
    with stage("meshing"):
        mesh = meshes.build(case)
    preflight.check_size(case, max_dofs, mesh)
    with stage("assembling the coupled model"):
        model = assemble(mesh, case, electrode_level=electrode_level)
    return Device(case, mesh, model)


def provenance(dev: Device) -> dict:
    """Provenance of results computed on ``dev``: case text hash and path, code version, units,
    DOFs, mesh sizes and how the base entered (see :mod:`gyrofem.fem.provenance`)."""
    from gyrofem.fem.provenance import mesh_sizes, model_provenance, provenance as _provenance
    return _provenance(case_text=dev.case.text or None, case_path=dev.case.source, dofs=dev.dofs,
                       mesh=mesh_sizes(dev.mesh), **model_provenance(dev.model))


@dataclass(frozen=True)
class ModalResult:
    """Natural modes of a device and its (n, 1) pair.

    ``modes``: :class:`~gyrofem.fem.solvers.modes.ModeSet` (frequencies [Hz], M-normalised shapes,
    classes with circumferential order n and axial order m); ``pair``:
    :class:`~gyrofem.fem.solvers.modes.PairResult` (frequencies [Hz], split [Hz], mode angle [deg], Bryan
    factor from the rotating solve and to first order) or ``None`` with ``note`` saying why."""

    modes: object
    pair: object | None
    pair_summary: dict | None
    note: str | None

    def table(self) -> list[dict]:
        """One row per mode: frequency_hz, n, m (as ``gyrofem modes`` prints them)."""
        from gyrofem.fem.solvers.modes import mode_table
        return mode_table(self.modes)


def modes(dev: Device, *, n_modes: int | None = None, target_hz: float | None = None, n: int = 2,
          rotation_rate: float | None = None, electrodes: str = "short") -> ModalResult:
    """Natural modes of ``dev`` and its (n, 1) pair with the Bryan factor.

    ``n_modes``: modes wanted (default: the case's ``[analysis] n_modes``); ``target_hz``: shift
    of the eigen-solve (default: from the lowest modes up); ``rotation_rate`` [rad/s] of the
    rotating solve (default: the case's ``[rotation] rate``, or a small perturbation rate for the
    Bryan factor when that is 0); ``electrodes``: "short" (all nets grounded) or "open"."""
    from gyrofem.fem.solvers.modal import modal_analysis
    if n_modes is None:
        n_modes = dev.case.analysis.n_modes
    if rotation_rate is None:
        rotation_rate = dev.case.rotation_rate or None
    ms, pair, pair_json, note = modal_analysis(dev.case, dev.mesh, dev.model, n_modes=n_modes, target_hz=target_hz, n=n,
                                        rotation_rate=rotation_rate, electrodes=electrodes)
    return ModalResult(ms, pair, pair_json, note)


def harmonic(dev: Device, net: str | None = None, *, others: str = "open", points: int = 400,
             frequencies_hz=None, quality_factor: float | None = None, modal: ModalResult | None = None) -> dict:
    """Admittance sweep of electrode ``net`` (default: the primary drive) with the other nets
    ``others`` ("open" or "short"): admittance [S], k_eff (eq. 2.19 of Loveday's dissertation)
    from the admittance extrema, peak radial displacement per volt [m/V]. Structuraldamping: structural
    loss factor 1/Q (``quality_factor``, default the case's). ``modal``: a :func:`modes` result
    whose modes and factorization the Ritz basis reuses and whose pair sets the default band."""
    from gyrofem.fem.solvers.harmonic import StructuralDamping, analyse_sweep, pair_band

    model = dev.model
    if net is None:
        net = next((k for k in model.net_names if model.net_roles.get(k) == "primary_drive"), model.net_names[0])
    q = quality_factor if quality_factor is not None else dev.case.damping.quality_factor
    band, reuse = frequencies_hz, None
    if band is None and modal is not None and modal.pair_summary is not None:
        band = pair_band(modal.pair_summary["frequencies_hz"], modal.modes.frequencies_hz, points)
        reuse = modal.modes
    return analyse_sweep(model, net, others=others, frequencies_hz=band, points=points,
                         damping=StructuralDamping(quality_factor=q) if q else StructuralDamping(), modes=reuse)


def reduce(dev: Device, *, sense: str = "voltage", target_hz: float | None = None, nev: int = 12,
           static_correction: bool = True, residual_modes: int = 16, modal: ModalResult | None = None):
    """The two-mode reduced model (generic gyro, eq. 5.1 of Loveday's dissertation) of ``dev``'s
    n = 2 pair, with electrode gains, residual modes and provenance. ``sense``: "voltage" (open
    sense nets, gains in V/m) or "charge" (sense nets held at 0 V by a charge amplifier, C/m).
    ``modal``: a :func:`modes` result of ``dev`` (electrodes "short") whose factorization of K
    the reduction reuses (no new factorization on a supported device; the result is the same)."""
    from gyrofem.fem.reduction.two_mode import sense_conditions, two_mode
    from gyrofem.fem.damping import damping_spec
    return two_mode(dev.model, sense_conditions(dev.model, sense), target_hz=target_hz, damping=damping_spec(dev.case),
                    nev=nev, static_correction=static_correction, residual_modes=residual_modes,
                    provenance=provenance(dev), modes=modal.modes if modal is not None else None)


def export(reduced, path, fmt: str | None = None) -> Path:
    """Write ``reduced`` to ``path`` as "json", "npz" or "mat" (default: from the suffix)."""
    from gyrofem.fem.reduction import export as _export
    path = Path(path)
    _export.write(reduced, path, fmt or path.suffix.lstrip(".").lower())
    return path


def control(reduced, scheme: str = "ftr", *, added_damping: float = 0.0, amplitude: float = 1.0):
    """Steady-state performance of a control scheme on the reduced model (averaged equations,
    chapter 5 of Loveday's dissertation): "open-loop", "damping-loop" (``added_damping`` = extra
    damping ratio of the loop) or "ftr" (force-to-rebalance). ``amplitude``: the drive amplitude
    set-point in sense units (V for voltage sensing). Returns zero-rate offset [deg/s], scale
    factor [output unit per rad/s], operating frequency [Hz]."""
    from gyrofem.fem.control.gyro import from_parameters
    from gyrofem.fem.control.steady import performance
    from gyrofem.fem.reduction.export import electrode_gains
    gyro = from_parameters(reduced.generic_gyro_parameters(), electrode_gains(reduced), where="reduced model")
    return performance(gyro, scheme, added_damping=added_damping, amplitude_volts=amplitude)
