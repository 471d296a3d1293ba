"""Every literature reference value used by the tests, with its source and tolerance.

Sources: the bibliography and reference data of validation/REFERENCES.md; "the dissertation" is
P. W. Loveday's dissertation (validation/REFERENCES.md §1).

Each section belongs to one module; add values only in your section.
"""

# --- Flügge exact solution (chapter 3) -------------------------------------------------------
# The dissertation's chapter 3 is also published as Loveday & Rogers 1998 (its ref. [40]).
# Frequency factor Δ = ω a sqrt(ρ(1−ν²)/E), ν = 0.3.

#: The dissertation's Table 3.1: (L/a, h/a, n, m, ends, Δ of the dissertation's exact Flügge solution, Δ of the
#: literature: [45] for clamped-free, 3-D elasticity [42] (Armenàkas et al.) for simply supported).
#: "Simply Supported" = without axial constraint (shear diaphragm v = w = N_x = M_x = 0).
FLUGGE_TABLE_3_1 = (
    (1.14, 0.05, 2, 1, ("clamped", "free"), 0.308, 0.308),
    (1.37, 0.05, 4, 1, ("clamped", "free"), 0.245, 0.245),
    (1.0, 0.05, 4, 1, ("simply-supported", "simply-supported"), 0.496, 0.492),
    (1.0, 0.1, 4, 1, ("simply-supported", "simply-supported"), 0.779, 0.752),
    (1.0, 0.05, 2, 1, ("simply-supported", "simply-supported"), 0.677, 0.675),
    (1.0, 0.1, 2, 1, ("simply-supported", "simply-supported"), 0.747, 0.738),
)
#: Tolerances: the h/a = 0.05 rows to the printed three digits (|Δ − printed| <= 5e-4),
#: the h/a = 0.1 rows within 0.2 % relative (the dissertation's own solution, re-derived, must
#: reproduce its printed column).
FLUGGE_TABLE_3_1_TOL_H01 = 2e-3

#: The dissertation's §3.4: Bryan factor of the L/a = 1 cylinder clamped at one end (free at the other);
#: h/a = 0.1 per the Fig. 3.5 configuration (validation/REFERENCES.md §3). Tolerance 0.5 % (the Bryan-factor tolerance used throughout).
FLUGGE_BRYAN_CLAMPED_FREE = {"L_over_a": 1.0, "h_over_a": 0.1, "n": 2, "bryan_factor": 0.3556, "rtol": 5e-3}

#: The dissertation's §3.4 claim: one-end support (L/a = 1, h/a = 0.1, n = 2), "removing the axial constraint
#: reduced the natural frequency of this mode by 75 %". Checked, not reproduced for h/a = 0.1:
#: the exact solution and an independent Ritz solution both give 59.8 %; they give 75.7 % for
#: h/a = 0.05 (the both-ends study's thickness). tests/test_flugge.py::test_axial_release_*.
FLUGGE_AXIAL_RELEASE_CLAIM = 0.75

#: The dissertation's §3.4 / §3.5: boundary stiffness matters only for 1e-2 <= k* <= 1e2.
FLUGGE_SENSITIVE_RANGE = (1e-2, 1e2)

#: Bryan (1890), rings and infinite cylinders, inextensional: BF = 2/(n²+1); ring frequency
#: Δ_R² = β n²(n²−1)²/(n²+1), β = h²/12a² (the dissertation's §3.3.3-3.3.4). Closed forms, computed in
#: validation.flugge.ring_bryan_factor / ring_frequency_factor. Long-cylinder tolerance 0.5 %.
FLUGGE_RING_LIMIT_RTOL = 5e-3

# --- Shell element benchmarks ----------------------------------------------------------------
# FE shell (fem/elements/shell.py, MITC9) against the exact Flügge solution (validation/flugge.py) and the
# the dissertation's Table 3.1 (FLUGGE_TABLE_3_1 above). Tolerances (relative, one per check below):
# the accuracy required of the shell element.
#: Table 3.1 rows with h/a = 0.05 (FE vs exact Flügge and vs the printed value), relative.
SHELL_TABLE_3_1_RTOL = 3e-3
#: simply supported (both variants), n = 2, 3, 4, h/a = 0.01, 0.05, 0.1: frequency factor.
SHELL_SIMPLY_SUPPORTED_RTOL = 5e-3
#: edge springs k* ∈ {1e-2, 0.1, 1, 10, 100}, one and both ends, n = 2 (the dissertation's Figs. 3.2-3.5 set-up).
SHELL_SPRINGS_FREQUENCY_RTOL = 5e-3
SHELL_SPRINGS_BRYAN_RTOL = 1e-2
SHELL_SPRINGS_KSTAR = (1e-2, 0.1, 1.0, 10.0, 100.0)
#: Bryan factor from the rotating FE solve vs the exact solution's eq. 3.9 value.
SHELL_BRYAN_RTOL = 5e-3
#: locking: on one mesh, h/a = 0.005 as accurate as h/a = 0.05 (both errors within 0.5 %).
SHELL_LOCKING_RTOL = 5e-3
#: required: rigid-body frequencies of a free shell below 1e-6 of the first elastic frequency.
SHELL_RIGID_BODY_RATIO = 1e-6
#: Point-mass perturbation (validation/REFERENCES.md §5, first order): δω_i/ω_i = −½ m |φ_i(P)|²/M_i.
#: Checked for a small mass (1e-4 of the wall mass) within 2 % of the FE split.
SHELL_POINT_MASS_RTOL = 2e-2
#: Pinched cylinder with rigid end diaphragms (Belytschko et al. 1985, CMAME 51, "shell obstacle
#: course"; MacNeal & Harder 1985 variant with diaphragms): R = 300, L = 600, t = 3, E = 3e6,
#: ν = 0.3, two opposite unit loads at mid-length; radial displacement under the load
#: 1.8248e-5 (thin-shell reference). Shear-deformable elements converge slowly and slightly above
#: (the Reissner-Mindlin point-load displacement is log-singular): tolerance 2 %.
PINCHED_CYLINDER = {"radius": 300.0, "length": 600.0, "thickness": 3.0, "youngs_modulus": 3e6, "poisson": 0.3,
                    "load": 1.0, "displacement": 1.8248e-5, "rtol": 2e-2}
#: Scordelis–Lo roof (Scordelis & Lo 1964; MacNeal & Harder 1985, "A proposed standard set of
#: problems to test finite element accuracy", Finite Elem. Anal. Des. 1, 3-20; Belytschko et al.
#: 1985, CMAME 51): cylindrical panel R = 25, L = 50, t = 0.25, ±40°, E = 4.32e8, ν = 0, dead
#: load 90 per unit area (vertical), ends on rigid diaphragms, straight edges free; vertical
#: displacement at the midpoint of a free edge 0.3024 (MacNeal & Harder's target value, also used by
#: Belytschko et al.). Tolerance 1 % for the physical (shear-deformable) element on a moderate
#: mesh. The converged Kirchhoff–Love (thin-shell) value is 0.3006 (Kiendl 2011, PhD thesis TU
#: München, §6.2.1, isogeometric Kirchhoff–Love shell; the value the tIGAr/ShNAPr Scordelis–Lo
#: demo prints as its reference): the element's Kirchhoff–Love limit is checked against it within
#: 0.1 % (the printed 4 digits ±0.02 % plus the limit switch's own approximation).
SCORDELIS_LO_ROOF = {"radius": 25.0, "length": 50.0, "thickness": 0.25, "half_angle_deg": 40.0,
                     "youngs_modulus": 4.32e8, "poisson": 0.0, "load": 90.0, "displacement": 0.3024,
                     "rtol": 1e-2, "displacement_kirchhoff_love": 0.3006, "rtol_kirchhoff_love": 1e-3,
                     "source": "MacNeal & Harder 1985 (FEAD 1, 3-20), Belytschko et al. 1985; KL: Kiendl 2011"}
#: Pinched hemisphere with an 18° hole (MacNeal & Harder 1985, FEAD 1, 3-20, "proposed doubly-curved
#: shell problem"): R = 10, t = 0.04, E = 6.825e7, ν = 0.3, free equator and hole edge, four radial
#: point loads F = 2 alternating in sign at 90° on the equator; radial displacement under a load
#: 0.094 (their theoretical value, computed for the closed hemisphere; Belytschko et al. 1985 use
#: 0.093). Two printed digits (±0.5 %) and the small hole/closed difference: tolerance 1 %.
PINCHED_HEMISPHERE = {"radius": 10.0, "thickness": 0.04, "youngs_modulus": 6.825e7, "poisson": 0.3,
                      "hole_deg": 18.0, "load": 2.0, "displacement": 0.094, "rtol": 1e-2,
                      "source": "MacNeal & Harder 1985 (FEAD 1, 3-20); Belytschko et al. 1985 quote 0.093"}

# --- Piezoelectric elements and the coupled resonator (chapter 2) ----------------------------
# Derived stress-charge constants of PZT-5A (validation/REFERENCES.md §2 check values, derived there from
# Erturk & Inman 2011 Table E.1 by c = s^-1, e = d c, eps^S = eps^T - d c d^T); rel. tolerance 0.5 %.
PZT5A_STRESS_CHARGE_CHECK = {
    "c11E": 12.03e10, "e31": -5.35, "e33": 15.78, "eps33S_rel": 827.0, "k31": 0.344,
    "source": "validation/REFERENCES.md §2 (derived from Erturk & Inman 2011, Table E.1)", "rtol": 5e-3,
}
# PZT-4 stress-charge constants as printed by Berlincourt, Curran & Jaffe (1964) next to their
# strain-charge data: the printed set is rounded and not exactly self-consistent, so the elastic
# and piezoelectric constants are compared within 2 %, eps33S within 5 %.
PZT4_STRESS_CHARGE_PUBLISHED = {
    "c11E": 13.9e10, "c33E": 11.5e10, "c44E": 2.56e10, "e31": -5.2, "e33": 15.1, "e15": 12.7,
    "eps33S_rel": 635.0,
    "source": "Berlincourt, Curran & Jaffe, Physical Acoustics I-A (1964), PZT-4", "rtol": 2e-2,
    "rtol_eps": 5e-2,
}
# PZT-4 stress-charge constants as printed by two vendors' transcriptions of the Berlincourt data
# (converted by them from the same strain-charge set, to 5-6 digits): the COMSOL Material Library
# "Lead Zirconate Titanate (PZT-4)" (cE, eES, epsilonrS) and the ANSYS Technology Demonstration
# Guide §39.4 ultrasonic transducer, "taken from Berlincourt" (e, eps^S to 4-5 digits). A check
# of the entered strain-charge numbers and of our conversion: relative tolerance 1e-4 (6-digit
# prints), 1e-3 for the permittivities (ANSYS prints 762/663).
PZT4_STRESS_CHARGE_VENDOR = {
    "c11E": 13.8999e10, "c12E": 7.78366e10, "c13E": 7.42836e10, "c33E": 11.5412e10, "c44E": 2.5641e10,
    "c66E": 3.0581e10, "e31": -5.20279, "e33": 15.0804, "e15": 12.7179, "eps11S_rel": 762.5, "eps33S_rel": 663.2,
    "source": "COMSOL Material Library PZT-4; ANSYS Technology Demonstration Guide §39.4 (Berlincourt data)",
    "rtol": 1e-4, "rtol_eps": 1e-3,
}
# Loveday's dissertation, chapter 2: reference device results (their geometry, Fig. 2.2).
SEED_CH2 = {
    "clamped_n2_frequency_hz": 19.845e3,   # §2.4.1 model
    "measured_n2_frequency_hz": (14e3, 16e3),
    "UVW_ratio": (-0.155, -0.493, 1.0),    # generalized coordinates U1:V1:W1
    "k_eff_model": 0.0317, "k_eff_measured": 0.0321,  # eq. 2.19, one ceramic driven, 7 open
    "Q_vacuum": 2400.0, "Q_air": 1600.0,
    "radial_amplitude_per_volt_m": 0.5e-6,
    "source": "the dissertation's §2.4.1, eq. 2.19, Figs. 2.3-2.4",
}

# The dissertation's §2.4.2: one misplaced ceramic splits the pair by about 2.76 Hz per degree of circumferential
# misplacement (small errors, their device: compared as a trend and order of magnitude only) and
# orients the modes with a node and an antinode 22.5° from the ceramic.
# validation/misplaced_ceramic.py (table), tests/test_misplaced_results.py (first-order theory).
SEED_MISPLACED_SPLIT_HZ_PER_DEG = 2.76
SEED_MISPLACED_MODE_OFFSET_DEG = 22.5

# --- Two-mode reduced model -----------------------------------------------------------------

#: Bryan factor of a thin ring / infinite cylinder in inextensional n-wave vibration, 2/(n²+1)
#: (validation/REFERENCES.md §3; e.g. Fox 1990, the dissertation's §3.4): 0.4 for n = 2. Exact for the inextensional
#: Rayleigh-Ritz ring used in tests/test_reduce.py. Tolerance there: 1e-12 relative.
RING_BRYAN_FACTOR_N2 = 2.0 / (2**2 + 1)

#: First-order point-mass perturbation of a natural frequency (validation/REFERENCES.md §5, Rayleigh
#: quotient): δω_i/ω_i = −½ m |φ_i(P)|² / M_i. For the n = 2 ring with a mass on the lip at the
#: x antinode: |φ_x|² = w² = 1, |φ_y|² = v² = 1/4 → split/ω = (3/8) m/M₂. Used with tolerance
#: 0.3 % (second order ~ m/M₂ = 1e-3).
POINT_MASS_SPLIT_COEFFICIENT_RING_N2 = 3.0 / 8.0

#: The dissertation (chapter 2, their device): a point mass at the lip splits the n = 2 pair by ≈ 19 Hz per mg,
#: linear in mass. Our reference device has other dimensions: compare as a magnitude only.
SEED_POINT_MASS_SPLIT_HZ_PER_MG = 19.0

#: The dissertation's Table 5.1 / §5.6 example resonator for the generic gyro (eq. 5.1): 15 kHz, 1 Hz split,
#: damping time constants 25 s and 25.5 s (amplitude decay times in our convention).
SEED_GENERIC_GYRO_EXAMPLE = dict(frequency_hz=15e3, split_hz=1.0, tau1_s=25.0, tau2_s=25.5)

#: Required accuracy of the reduced model: reduced vs full FE response 1 % magnitude, 1° phase over
#: ±5 half-power bandwidths; with static correction 2 % at half the resonance; reduced split,
#: mode angle and Bryan factor vs full eigen-solutions 1e-3 Hz, 0.1°, 0.5 %.
REDUCE_TOLERANCES = dict(magnitude_rel=0.01, phase_deg=1.0, static_half_freq_rel=0.02,
                         split_hz=1e-3, mode_angle_deg=0.1, bryan_rel=0.005)

# --- Averaged control analysis (chapters 5, 6) ----------------------------------------------
#: The dissertation's §5.6 resonator: 15 kHz lower frequency with a 1 Hz split (frequency imperfection) and
#: damping time constants 25 s / 25.5 s (damping imperfection); n = 2. Bryan factor 0.3 is an
#: example value of ours (the dissertation's ch. 5 gives none; ring value 0.4, clamped cylinder 0.3556).
CONTROL_SEED_RESONATOR = {
    "frequency_hz": 15000.0, "split_hz": 1.0, "tau1_s": 25.0, "tau2_s": 25.5, "n": 2,
    "bryan_factor": 0.3,
    "source": "the dissertation's §5.6.1 (Figs. 5.9-5.16); bryan_factor: example value, between clamped cylinder and ring",
}
#: The dissertation's device Q in vacuum (chapter 2, validation/REFERENCES.md §3); used as the damping of the frequency-
#: imperfection studies, for which the dissertation states no damping.
CONTROL_SEED_Q_VACUUM = {"value": 2400.0, "source": "the dissertation's chapter 2 / validation/REFERENCES.md §3"}
#: The dissertation's §5.5.1: VCO free-running 14.6 kHz, amplitude set-point 1 V, frequency loop settles in
#: ≈ 0.6 s, amplitude in ≈ 1.2 s (their gains unknown: compare as magnitudes only).
CONTROL_SEED_STARTUP = {"free_running_hz": 14600.0, "amplitude_setpoint_V": 1.0, "frequency_settle_s": 0.6,
                        "amplitude_settle_s": 1.2, "source": "the dissertation's §5.5.1, Figs. 5.7/5.8"}
#: Closed forms checked by tests/test_control_*.py (derived in fem/control docstrings):
#:   open-loop step (eq. 5.15): Y_c = -gΩX̄c/c (1 - e^{-ct/2});   damping loop (eq. 5.17): c -> c + K_p/ν
#:   damping-imperfection offset (any scheme): Ω_0 = Δ(1/τ) sin(2nθ_τ) / (2nk), Δ(1/τ) = 1/τ1 - 1/τ2
#:   (Lynch 1995; validation/REFERENCES.md §5 "generic vibratory gyro").
#: Required accuracy of the control analysis: averaged vs fast-signal integration 1 %; perfect resonator
#: offset 1e-9 °/s, scale factor 1e-6; frequency-imperfection zeros 1 % of peak; damping loop
#: offset×(1+K) 2 %; FTR(Y_s) 1e-6 of open loop; FTR(Y_c) 1 %; damping-imperfection closed form 1 %;
#: eq. 5.20 additivity error 5 %.
CONTROL_TOLERANCES = {"fast_vs_averaged": 0.01, "perfect_offset_deg_per_s": 1e-9, "perfect_scale_factor": 1e-6,
                      "frequency_zero_fraction_of_peak": 0.01, "damping_loop_product": 0.02,
                      "ftr_ys_fraction": 1e-6, "ftr_yc_fraction": 0.01, "damping_closed_form": 0.01,
                      "additivity_eq_5_20": 0.05, "source": "required accuracy of the control analysis"}
#: Chapter 6 figure of merit exponents (the dissertation's §6.3): voltage sensing ε33S/e31² -> (-2, +1);
#: charge amplifier 1/e31² -> (-2, 0) for scale factor and zero-rate output.
CONTROL_MERIT_EXPONENTS = {"voltage": (-2.0, 1.0), "charge": (-2.0, 0.0), "source": "the dissertation's §6.3, eq. 6.14"}

# --- Case files and meshes ------------------------------------------------------------------
#: Reference device = the defaults of every case file (validation/REFERENCES.md §4: representative
#: dimensions chosen for this project, the dissertation's Fig. 2.2 dimensions are not in its text). SI.
REFERENCE_DEVICE = {
    "mean_radius": 10.0e-3, "wall_thickness": 0.50e-3, "length": 15.0e-3,
    "disk_thickness": 6.0e-3, "stem_radius": 4.5e-3, "stem_length": 3.0e-3,
    "ceramic_count": 8, "ceramic_pitch_deg": 45.0, "ceramic_length": 3.0e-3, "ceramic_width": 2.0e-3,
    "ceramic_thickness": 0.50e-3, "ceramic_lip_distance": 3.0e-3,
    "flat_width": 2.4e-3, "flat_length": 3.6e-3, "quality_factor": 2400.0,
    "source": "validation/REFERENCES.md §4 (representative values); Q = 2400 in vacuum: the dissertation's ch. 2",
}
#: Default electrode nets (the dissertation's §1.1): ceramic k at θ = 45°(k-1).
REFERENCE_NETS = {
    "primary_drive": (3, 7), "primary_sense": (1, 5), "secondary_sense": (2, 6), "secondary_drive": (4, 8),
    "source": "the dissertation's §1.1 via validation/REFERENCES.md §4: drive 90°/270°, sense 0°/180°, secondary sense 45°/225°, secondary drive 135°/315°",
}
#: Non-dimensional boundary stiffness (the dissertation's §3.4): k* = k/(E h/L) for u, v, w; k_w'* = k_w'/(E h³/L).
SPRING_NONDIMENSIONALISATION = {"translational": "E*h/L", "rotational": "E*h**3/L", "source": "the dissertation's §3.4"}
#: Densities used by the mass checks [kg/m³]: steel 7850 (conventional, validation/REFERENCES.md §2),
#: PZT-5A 7750 (Erturk & Inman 2011, App. E, Table E.1).
MESH_DENSITIES = {"steel": 7850.0, "PZT-5A": 7750.0, "source": "validation/REFERENCES.md §2"}
#: Mesh-check tolerances (closed forms in meshes/checks.py): exact parts (plates on flats, top
#: points on flat planes) 1e-9 relative; curved parts (quadratic interpolation of circles,
#: error O(Δθ⁴)) 1e-5 relative at the default density.
MESH_VOLUME_TOLERANCE = {"exact": 1e-9, "curved": 1e-5, "source": "interpolation order of quad9/hex27 geometry"}

# --- 3-D CalculiX model of the reference device (validation/calculix_device.py) ---------------
#: The default device (cases/reference_vcg.toml) as 3-D elasticity: CalculiX 2.20 C3D20R, ceramics
#: short-circuited (stiffness c^E, no electric field), conforming junction, stem face clamped;
#: validation/REFERENCES.md §4 (run 2026-12-20, `python -m gyrofem.validation.calculix_device
#: --study`, levels 1 … 3). The lowest n = 2 and n = 1 pairs (means) and the lowest
#: torsion mode [Hz]: the midpoint between the finest level (3, an upper bound: the sequence
#: decreases) and its extrapolation at the slowest order 2λ = 1.09 of the reentrant corners (a
#: lower bound), plus the 96-around correction measured at level 1.5; "error_hz" = half that
#: interval + |Δθ|/15.
CALCULIX_DEVICE = {"n2_hz": 12788.3, "n1_hz": 12465.9, "torsion_hz": 15607.1,
                   "error_hz": {"n2": 5.6, "n1": 4.6, "torsion": 2.0},
                   "source": "validation/REFERENCES.md §4 (CalculiX 2.20, validation/calculix_device.py)"}
#: Accuracy asked of the product's default device against it: the n = 2 pair within 0.05 % (the
#: gyroscope's operating mode), its neighbours n = 1 and torsion within 0.3 %. The reference's own
#: uncertainty is 4.4e-4 (n = 2), 3.7e-4 (n = 1), 1.3e-4 (torsion) of these values.
CALCULIX_DEVICE_RTOL = {"n2": 5e-4, "n1": 3e-3, "torsion": 3e-3}

# --- Figure of merit through the FE chain (validation/merit_chain.py) -----------------------
#: Tolerances. "figure_of_merit": |chain log-sensitivity − the dissertation's exponent| (required: 0.1), applied
#: to the charge amplifier (exponents CONTROL_MERIT_EXPONENTS). "offset_deg_per_s": the offset in
#: °/s is c21/g (the dissertation's eq. 6.14 ratio), independent of e and ε^S; allowed |S| (the O(k²) shifts of
#: g and ν are ~1e-4). "quasi_static": voltage sensing against the quasi-static open-circuit
#: prediction s = −q/(C + ΔC) (ΔC = residual free capacitance of the sense net; neglected: the
#: pair's own O(k²) ≈ 1.5e-4 coupling and the static/dynamic split of ΔC, ~1.5e-3 seen).
#: "closed_form": voltage sensing against −2 + 2κ²/(1+κ²) and 1/(1+κ²) (ΔC taken ∝ e², C ∝ ε^S
#: exactly; the interior-potential stiffening ∝ e²/ε^S makes b ∝ e^1.015 and adds ~0.035,
#: mesh-converged). "open_circuit": |s_chain/s_quasi-static − 1| (1.5e-3 seen).
MERIT_CHAIN_TOLERANCES = {"figure_of_merit": 0.1, "offset_deg_per_s": 1e-3, "quasi_static": 0.01,
                          "closed_form": 0.05, "open_circuit": 0.01,
                          "source": "required accuracy (0.1); others: error budget in validation/merit_chain.py"}
#: Thin-plate (T3 = 0) piezoelectric constants: ē31 = e31 − c13 e33/c33 = d31/(s11E + s12E),
#: ε̄33 = ε33S + e33²/c33 = ε33T − 2 d31²/(s11E + s12E) (IEEE Std 176-1987; Erturk & Inman,
#: Piezoelectric Energy Harvesting, Wiley 2011, §3.2 "e31-bar"). PZT-5A (Erturk & Inman Table E.1
#: data): ē31 = −171e-12/(16.4e-12 − 5.74e-12) = −16.04 C/m²; ε̄33 = 1700 ε0 − 2(171e-12)²/10.66e-12 = 1080 ε0.
PLATE_CONSTANTS_PZT5A = {"e31_plate_C_per_m2": -171e-12 / (16.4e-12 - 5.74e-12),
                         "eps33_plate_rel": 1700.0 - 2 * (171e-12) ** 2 / (16.4e-12 - 5.74e-12) / 8.8541878128e-12,
                         "source": "IEEE Std 176-1987; Erturk & Inman 2011 §3.2, App. E Table E.1"}

# --- Shell vs 3-D elasticity (validation/shell_vs_solid.py) ---------------------------------
#: 3-D linear elasticity (hex27 solid of fem/elements/solid.py on the same cylinder, ν = 0.3, mesh-
#: extrapolated) decides whether the physical shell's departures from Flügge are physics
#: (transverse shear, rotary inertia) or element error. References: the dissertation's Table 3.1
#: (FLUGGE_TABLE_3_1 above: Flügge values and the 3-D elasticity values of Armenàkas, Gazis &
#: Herrmann, "Free Vibrations of Circular Cylindrical Shells", Pergamon 1969 = the dissertation's ref. [42],
#: printed to 3 digits, simply supported = shear diaphragm v = w = 0 on the whole end face) and
#: the exact Flügge solution (validation/flugge.py). Tolerances:
#: "shell_vs_solid": physical shell vs the 3-D value, the shell's required Table 3.1 tolerance (0.3 %);
#: "solid_vs_literature": 3-D model vs Armenàkas et al. [42] to their printed 3 digits
#: (half a unit of the last digit, 5e-4 absolute) plus the 3-D discretisation estimate (5e-4).
SHELL_VS_SOLID = {"shell_vs_solid_rtol": 3e-3, "solid_vs_literature_atol": 1e-3,
                  "source": "the dissertation's Table 3.1 and ref. [42] (Armenàkas, Gazis & Herrmann 1969); required shell tolerance"}

# --- PVDF bimorph (validation/bimorph.py) ------------------------------------------------------
#: PVDF film, "Typical properties of piezo film" table of the Measurement Specialties (now TE
#: Connectivity) Piezo Film Sensors Technical Manual (1999): d31 = 23e-12, d32 = 3e-12 (uniaxially
#: stretched film), d33 = −33e-12 C/N; Young's modulus 2-4 GPa; ε/ε0 = 12; density 1780 kg/m³.
#: Not given there: ν (0.29 assumed) and d15 (0 assumed; no shear field arises in the bimorph).
PVDF_TE_MANUAL = {"d31": 23e-12, "d32": 3e-12, "d33": -33e-12, "youngs_modulus_range": (2e9, 4e9),
                  "eps_rel": 12.0, "density": 1780.0,
                  "source": "Measurement Specialties, Piezo Film Sensors Technical Manual (1999), typical properties"}
#: Tip deflection of the two-layer series bimorph (100 × 5 × 1 mm, 1 V) against the elementary
#: theory 3 d31 V L²/(2H²): within 1 % (the stiffening correction is 0.25-0.72 %); the mesh-
#: converged 3-D result must lie between the uniaxial and equal-biaxial stiffening corrections.
BIMORPH_TOLERANCES = {"elementary_rtol": 1e-2, "uniform_field_rtol": 1e-4,
                      "source": "elementary series-bimorph theory; derivation in validation/bimorph.py"}
