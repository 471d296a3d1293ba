"""Identification of an equivalent point mass from drive→sense responses — the dissertation's experiment of
§2.4.2 (Figs. 2.5/2.6): a resonator balanced to a split below 0.5 Hz, then 1.55 mg added on the
lip at about 22.5°; voltage responses measured exciting one pair of plates and sensing at the pair
90° away and at the pair 45° away, before and after; Q = 1600 in air.

:func:`experiment` computes those responses with the FE model (the mass in the case file, on its
own mesh node) and :func:`identify` recovers the mass and its angle from the "after" responses:
least squares of |v_s/v_d| at the sweep's frequencies (gyrofem.studies.calibrate with ``transfer``
quantities and the parameter ``point_mass`` on the balanced case, where the mass enters through
the lip interpolation map, gyrofem.studies.pair2), started from the best point of a coarse
(mass, angle) scan and from its +90° twin — a mass at θ and at θ + 90° give the same split with
the mode order swapped, and a scan at the wrong mass can prefer the wrong one — the lower final
cost wins.
"""
from __future__ import annotations

import numpy as np

from gyrofem.studies.calibrate import Forward, calibrate
from gyrofem.studies.measured import Measurements, Quantity

MG = 1e-6


def _template(drive: str, senses, freqs) -> Measurements:
    qs = [Quantity(f"transfer {drive}→{s} {f:.3f} Hz", "transfer", 1.0, 1.0, {"drive": drive, "sense": s, "frequency_hz": float(f)},
                   "V/V") for s in senses for f in freqs]
    return Measurements("template", "<responses>", tuple(qs))


def responses(case, drive: str, senses, freqs, point_mass=None) -> dict:
    """|v_sense / v_drive| (sense nets and all others open) at ``freqs`` [Hz] for each sense net;
    ``point_mass`` = (mass [kg], θ [deg]) added through the lip map (None: the case as it is)."""
    tpl = _template(drive, senses, freqs)
    params = ["point_mass"] if point_mass is not None else []
    x = [] if point_mass is None else [point_mass[0] / MG, point_mass[1]]
    v = Forward(case, tpl, params).predict(np.array(x, float))
    n = len(freqs)
    return {s: v[k * n:(k + 1) * n] for k, s in enumerate(senses)}


def experiment(balanced_case, *, mass: float = 1.55 * MG, theta_deg: float = 22.5, drive: str = "primary_drive",
               senses=("primary_sense", "secondary_sense"), points: int = 161, half_band_hz: float | None = None) -> dict:
    """Before/after responses of the dissertation's experiment (JSON-ready) and the after case text."""
    from gyrofem.fem.case import load_case_text
    from gyrofem.studies.pair2 import solve_case
    text = balanced_case.text.rstrip() + (f"\n\n# the dissertation's experiment (§2.4.2): {mass / MG:g} mg added at {theta_deg:g} deg\n"
                                          f"[[imperfections.point_masses]]\nmass = {mass!r}\ntheta_deg = {theta_deg!r}\n"
                                          "location = \"lip\"\nsurface = \"mid\"\n")
    after = load_case_text(text, balanced_case.source + " + mass")
    st_before = solve_case(balanced_case)[-1]
    st_after = solve_case(after)[-1]
    f0 = float(np.mean(st_after.frequencies_hz))
    half = half_band_hz or max(3.0 * st_after.split_hz, 20.0)
    freqs = np.linspace(f0 - half, f0 + half, points)
    before = responses(balanced_case, drive, senses, freqs)
    aft = responses(after, drive, senses, freqs)
    return {"frequencies_hz": freqs, "before": before, "after": aft, "after_text": text,
            "pair_before": {"split_hz": st_before.split_hz, "mode_angle_deg": st_before.mode_angle_deg,
                            "frequencies_hz": list(st_before.frequencies_hz)},
            "pair_after": {"split_hz": st_after.split_hz, "mode_angle_deg": st_after.mode_angle_deg,
                           "frequencies_hz": list(st_after.frequencies_hz)},
            "mass_kg": mass, "theta_deg": theta_deg, "drive": drive, "senses": list(senses)}


def identify(balanced_case, freqs, measured: dict, *, drive: str = "primary_drive", noise: float = 1e-3,
             seed: int = 2, scan_deg: float = 11.25, scan_masses_mg=(0.5, 1.0, 2.0, 4.0)) -> dict:
    """Equivalent point mass (mass [mg], angle [deg]) and standard errors from the measured
    |v_s/v_d| curves ``measured`` (sense -> array over ``freqs``), each point with the relative
    uncertainty ``noise`` (and that much seeded noise added: the computed responses stand for a
    measurement)."""
    rng = np.random.default_rng(seed)
    qs = []
    for s, vals in measured.items():
        for f, v in zip(freqs, vals):
            sig = noise * abs(v)
            qs.append(Quantity(f"transfer {drive}→{s} {f:.3f} Hz", "transfer", float(v + sig * rng.standard_normal()),
                               float(sig), {"drive": drive, "sense": s, "frequency_hz": float(f)}, "V/V"))
    meas = Measurements("responses", "<responses>", tuple(qs))
    fwd = Forward(balanced_case, meas, ["point_mass"])
    val = np.array([q.value for q in qs])
    sig = np.array([q.sigma for q in qs])
    # coarse scan (masses ``scan_masses_mg``, the angle every scan_deg over 180°: θ and θ + 180° are equivalent
    # to first order), then least squares from the best point and from its +90° twin (the same
    # split with the mode order swapped); the lower cost wins
    scan = []
    for m in scan_masses_mg:
        for a in np.arange(0.0, 180.0, scan_deg):
            scan.append((float(np.sum(((fwd.predict(np.array([m, a])) - val) / sig) ** 2)), m, float(a)))
    best = min(scan)
    fits = []
    for a in (best[2], (best[2] + 90.0) % 180.0):
        twin = min((c for c in scan if abs(c[2] - a) < 1e-9), default=best)
        cal = calibrate(balanced_case, meas, ["point_mass"], x0=[twin[1], a])
        fits.append((cal.cost, cal))
    cal = min(fits, key=lambda c: c[0])[1]
    mass, angle = cal.values
    return {"mass_mg": float(mass), "theta_deg": float(angle % 180.0), "standard_errors": cal.standard_errors.tolist(),
            "scan_start": {"mass_mg": best[1], "theta_deg": best[2]}, "evaluations": cal.evaluations,
            "cost": cal.cost, "costs_of_both_branches": [float(c[0]) for c in fits], "points": len(qs)}


def plot(path, exp: dict, ident: dict | None, title: str) -> None:
    """The before/after responses at the 90° and the 45° pairs (the dissertation's Figs. 2.5/2.6)."""
    from gyrofem.studies.plots import plot_responses
    f = exp["frequencies_hz"]
    lab = {"primary_sense": "90°", "secondary_sense": "45°"}
    curves = {}
    for s in exp["senses"]:
        p = lab.get(s, s)
        curves[f"{p}|before (balanced, split {exp['pair_before']['split_hz']:.3g} Hz)"] = (f, exp["before"][s])
        curves[f"{p}|after +{exp['mass_kg'] / MG:g} mg at {exp['theta_deg']:g}° (split {exp['pair_after']['split_hz']:.3g} Hz)"] = (f, exp["after"][s])
    note = ("Loveday's dissertation, §2.4.2: a balanced device (split < 0.5 Hz), 1.55 mg added at about 22.5°; one pair excited, response at the "
            "pair 90° away and at the pair 45° away; Q = 1600 (air). After the mass both show the two separated resonances, "
            "and the 45° response (absent for a perfect device) appears because the modes no longer sit on the plates.")
    if ident:
        note += f"\nIdentified from the 'after' curves: {ident['mass_mg']:.4f} mg at {ident['theta_deg']:.3f}°."
    plot_responses(path, curves, title, note)
