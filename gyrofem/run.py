"""The main job: the whole chain on one case, its results written to a folder (``gyrofem run``
wraps :func:`run_case`).

Chain (each link is the library function the dedicated subcommand uses too)::

    load_case ─▶ meshes.build ─▶ fem.assembly.assemble.assemble ─▶ fem.reduction.two_mode.two_mode (n = 2 pair,
    split, mode angle, Bryan factor, electrode gains) ─▶ fem.solvers.harmonic.sweep (admittance of the
    primary drive net, others open; k_eff, Loveday's dissertation's eq. 2.19) ─▶ fem.reduction.export (JSON/NPZ/MAT)
    ─▶ fem.control (zero-rate offset and scale factor: open loop, damping loop, FTR)

Without CASE the embedded reference device (``cases/reference_vcg.toml``, shipped in the package
as ``fem.cases``) is used. Results go to the folder OUT (default: the case's ``[analysis] output``),
which must be new or empty; ``--force`` replaces a non-empty one whole (never a mix of two runs).
Everything checkable from the case and the options (output folder, nets against the requested
analyses, mesh size against ``max_dofs``) is checked before meshing (fem.preflight). Results are
written to a temporary folder first and moved into place at the end, so a failure or Ctrl-C
leaves no partial output behind. Plausibility warnings go to stderr and to ``warnings`` in
summary.json.
"""
from __future__ import annotations

import json


def _load(case_path):
    """A Case from a path, a Case (returned as it is) or None (the embedded default case)."""
    from gyrofem.fem.case import Case, embedded_case, load_case
    if isinstance(case_path, Case):
        return case_path
    return embedded_case() if case_path is None else load_case(case_path)


def _control_summary(reduced) -> dict:
    """Zero-rate offset and scale factor of the reduced model under the standard schemes."""
    from gyrofem.fem.control.gyro import from_parameters
    from gyrofem.fem.control.steady import performance
    from gyrofem.fem.reduction.export import electrode_gains

    gyro = from_parameters(reduced.generic_gyro_parameters(), electrode_gains(reduced), where="reduced model")
    out = {}
    for scheme, added in (("open-loop", 0.0), ("damping-loop", 1.0), ("ftr", 0.0)):
        perf = performance(gyro, scheme, added_damping=added)
        out[scheme] = {"zero_rate_offset_deg_per_s": float(perf.zero_rate_offset_deg_per_s),
                       "scale_factor": float(perf.scale_factor),
                       "scale_factor_unit": f"{perf.output_unit} per rad/s",
                       "operating_frequency_hz": float(perf.operating_frequency_hz)}
        if scheme == "damping-loop":
            out[scheme]["added_damping_ratio"] = added
    return out


def run_case(case_path=None, output=None, points: int = 400, *, force: bool = False,
             max_dofs: int | None = None) -> dict:
    """Run the analyses the case lists in ``[analysis] run`` (modes, rotating_modes, harmonic,
    reduce, export, control); return the summary dict (also written to OUT/summary.json).
    ``case_path``: a case file, a :class:`~gyrofem.fem.case.Case` (e.g. from ``Case.replace``) or
    None for the embedded reference device.

    OUT must be new or empty unless ``force`` (then it is replaced whole at the end). Bad input
    raises GyrofemInputError before meshing (fem.preflight)."""
    import shutil
    import tempfile
    from pathlib import Path

    from gyrofem.api import build
    from gyrofem.fem.reduction import export
    from gyrofem.fem.solvers.harmonic import StructuralDamping, analyse_sweep, pair_band
    from gyrofem.fem.solvers.modes import mode_table
    from gyrofem.fem.outputs import write_mode_outputs
    from gyrofem.fem.solvers.modal import modal_analysis as compute_modes
    from gyrofem.fem.progress import stage
    from gyrofem.fem.provenance import mesh_sizes, model_provenance, provenance
    from gyrofem.fem.reduction.two_mode import two_mode
    from gyrofem.fem.damping import damping_spec

    from gyrofem.fem import preflight
    from gyrofem.fem.errors import GyrofemInputError
    from gyrofem.fem.results import pair_angle_fields

    if points < 3:
        raise GyrofemInputError(f"--points must be >= 3, got {points}")
    with stage("loading the case"):
        case = _load(case_path)
    wanted = set(case.analysis.run)
    warnings = preflight.plausibility(case)
    if wanted & {"modes", "rotating_modes"}:    # the rate is judged against the computed pair instead
        warnings = [w for w in warnings if not w.startswith("rotation.rate")]
    if output is None and case.analysis.output.strip() == "":
        from gyrofem.fem.case import fail_at
        fail_at(case, ("analysis", "output"), "empty output folder name (give a folder, or -o FOLDER)")
    if output is not None:
        warnings = [w for w in warnings if not w.startswith("analysis.output is empty")]
    out_dir = preflight.output_folder(output if output is not None else case.analysis.output,
                                      "-o/--output" if output is not None else f"{case.source}: analysis.output",
                                      force)
    preflight.check_wiring(case, wanted)
    preflight.check_size(case, max_dofs)           # before the warnings: a refused case prints only its error
    for w in warnings:
        preflight.warn(w)
    dev = build(case, max_dofs=max_dofs)            # (checks again, then meshes and assembles)
    mesh, model = dev.mesh, dev.model
    prov = provenance(case_text=case.text or None, case_path=case.source, dofs=int(model.ndof), mesh=mesh_sizes(mesh),
                      **model_provenance(model))
    summary = {"case": case.name, "dofs": int(model.ndof), "analyses": sorted(wanted), "nets": list(model.net_names)}
    summary.update(model_provenance(model))
    se = model.info.superelements.get("base")
    if se is not None:
        summary["base_superelement"].update({k: getattr(se, k) for k in ("solid_dofs_replaced", "generation_s", "cache_hit")})

    try:
        out_dir.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.gyrofem-", dir=out_dir.parent))
    except OSError as exc:
        raise GyrofemInputError(f"-o/--output: cannot create {out_dir} ({exc.strerror})") from None
    try:
        modes = None
        if wanted & {"modes", "rotating_modes"}:
            modes, pair, pair_json, note = compute_modes(case, mesh, model, n_modes=case.analysis.n_modes,
                                                          rotation_rate=case.rotation_rate or None)
            summary["modes"] = [{"mode": k, **row} for k, row in enumerate(mode_table(modes), start=1)]
            summary["pair"] = pair_json if pair_json is not None else {"note": note}
            if pair_json is not None:
                more = preflight.plausibility(case, frequency_hz=pair_json["frequencies_hz"][0])
                new = [w for w in more if w.startswith("rotation.rate")]
                warnings = [w for w in warnings if not w.startswith("rotation.rate")] + new
                for w in new:
                    preflight.warn(w)
            with stage("writing mode shapes (VTU) and the pair's radial patterns (PNG)"):
                write_mode_outputs(mesh, model, modes, pair, prov, f"{case.name}: n = 2 pair",
                                   vtu=tmp / "modes.vtu", plot=tmp / "n2_pair.png")
        if "harmonic" in wanted:
            drive = next((n for n in model.net_names if model.net_roles.get(n) == "primary_drive"), model.net_names[0])
            q = case.damping.quality_factor
            band = None
            if summary.get("pair", {}).get("frequencies_hz"):
                band = pair_band(summary["pair"]["frequencies_hz"], modes.frequencies_hz, points)
            with stage(f"admittance of net '{drive}' (others open), {points} points"):
                # the Ritz basis reuses the modes and the factorization of the modes stage
                sweep = analyse_sweep(model, drive, others="open", frequencies_hz=band, points=points,
                                      damping=StructuralDamping(quality_factor=q) if q else StructuralDamping(),
                                      modes=modes if band is not None else None)
            with stage("writing the admittance (JSON, PNG)"):
                (tmp / "harmonic.json").write_text(json.dumps(sweep, indent=1, default=float) + "\n")
                from gyrofem.fem.plots.admittance import plot_sweep
                plot_sweep({**sweep, "case": case.name}, str(tmp / "admittance.png"))
            summary["harmonic"] = {"net": drive, "others": "open", "points": points,
                                   "from_hz": float(sweep["frequencies_hz"][0]), "to_hz": float(sweep["frequencies_hz"][-1]),
                                   "k_eff": sweep.get("k_eff"), "peak_radial_m_per_V": sweep.get("peak_radial_m_per_V")}
            k = (sweep.get("k_eff") or {}).get("k_eff")
            if k is not None and q and k * k / 2.0 < 2.0 / q:
                # eq. 2.19 uses the |Y| extrema; when k²f/2 is not well above the bandwidth f/Q
                # damping pulls them apart and k_eff comes out too large (README, harmonic)
                warnings.append(preflight.warn(
                    f"k_eff = {k:.4g}: k²/2 = {k * k / 2:.3g} is within 2/Q = {2 / q:.3g}, so damping moves "
                    "the |Y| extrema and inflates k_eff (eq. 2.19 assumes k²f/2 >> f/Q)"))
        if wanted & {"reduce", "export", "control"}:
            with stage("two-mode reduction (n = 2 pair)"):
                # the modal solve's LDLᵀ of K (σ = 0, nets shorted) is reused: no new factorization
                reduced = two_mode(model, damping=damping_spec(case), provenance=prov, modes=modes)
            summary["reduced_model"] = reduced.generic_gyro_parameters()
            rm = summary["reduced_model"]
            rm.update(pair_angle_fields(rm["split_hz"], rm["frequency_hz"], rm["mode_angle_deg"]))
            if rm["degenerate"]:
                warnings.append(preflight.warn(
                    f"the reduced model's split {rm['split_hz']:.3g} Hz is below the resolvable "
                    f"{rm['frequency_hz'] * 1e-6:.3g} Hz (degenerate pair): its mode angle and the "
                    "control analysis' zero-rate offsets are numerical noise"))
            with stage("exporting the reduced model (JSON, NPZ, MAT)"):
                for fmt in ("json", "npz", "mat"):
                    export.write(reduced, tmp / f"reduced_model.{fmt}", fmt)
            if "control" in wanted:
                with stage("averaged control analysis (open loop, damping loop, FTR)"):
                    summary["control"] = _control_summary(reduced)
        summary["warnings"] = warnings
        summary["provenance"] = {k: v for k, v in prov.items() if k != "case_text"}
        (tmp / "summary.json").write_text(json.dumps(summary, indent=1, default=float) + "\n")
        if out_dir.exists() and any(out_dir.iterdir()) and not force:    # appeared during the run
            raise GyrofemInputError(f"-o/--output: {out_dir} was filled by something else during the run: "
                                    "nothing written (rerun with --force to replace it)")
        preflight.replace_folder(tmp, out_dir)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    summary["output"] = str(out_dir)
    return summary


