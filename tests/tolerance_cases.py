"""Case texts of the tolerance-study tests: the clamped reference device on a coarse mesh
(24 × 6 target elements; the flats make it 48 around), with small [tolerances] sets.

A point mass adds a grid line through the wall, and on the 24-around mesh that alone splits
the pair by 0.3-0.4 Hz (a 1e-9 kg mass; 0.01-0.05 Hz at 40 around, 0.01 Hz at 64): the
full path's discretisation error, not physics. Point-mass tests use 40 around, with the
masses' angles between the plates: a grid line through a plate's patch (a mass at 271.3°, over
plate 7) gives a mesh-dependent split on the full path (1.1e-7 kg: 1.45 / 0.96 / 1.10 Hz at
40 / 64 / 96 around, against 0.90-0.91 Hz at 30°; the pair model gives 0.96 Hz)."""

COARSE = """
[case]
name = "{name}"
[supports.base]
type = "clamped"
[mesh]
n_circumferential = {nc}
n_axial = 6
[damping]
quality_factor = 2400.0
"""


def case_text(tolerances: str, name: str = "tolerance_test", nc: int = 24) -> str:
    return COARSE.format(name=name, nc=nc) + tolerances


#: small imperfections on a few plates: the perturbation-vs-full test
SMALL = """
[tolerances]
seed = 7
[tolerances.ceramics]
plates = [2, 3]
dtheta_deg = {dist = "normal", sigma = 0.05}
e31 = {dist = "normal", sigma = 0.02}
[[tolerances.thickness_harmonics]]
order = 4
amplitude = {dist = "uniform", low = 4e-4, high = 8e-4}
"""

#: point masses alone (exact in the pair model for any angle): 40 around
MASS = """
[tolerances]
seed = 5
[[tolerances.point_masses]]
mass = {dist = "uniform", low = 5e-7, high = 1e-6}
theta_deg = {dist = "uniform", low = 12.0, high = 33.0}
[[tolerances.point_masses]]
mass = {dist = "uniform", low = 5e-7, high = 1e-6}
theta_deg = {dist = "uniform", low = 57.0, high = 78.0}
location = "wall"
z = 5.0e-3
"""

#: the study tests (reproducibility, resumption, cluster): one plate, one harmonic
STUDY = """
[tolerances]
seed = 11
[tolerances.ceramics]
plates = [2]
dtheta_deg = {dist = "normal", sigma = 0.1}
[[tolerances.thickness_harmonics]]
order = 4
amplitude = {dist = "uniform", low = 0.0, high = 5e-4}
[tolerances.damping]
tau_1 = {dist = "uniform", low = 0.040, high = 0.044}
tau_2 = {dist = "uniform", low = 0.040, high = 0.044}
axis_deg = {dist = "uniform", low = 0.0, high = 45.0}
"""

#: Sobol known answer: a 4th harmonic and a point mass split the pair, a 3rd does not
SOBOL = """
[tolerances]
seed = 3
[[tolerances.point_masses]]
mass = {dist = "uniform", low = 0.0, high = 2e-7}
[[tolerances.thickness_harmonics]]
order = 4
amplitude = {dist = "uniform", low = 0.0, high = 5e-4}
[[tolerances.thickness_harmonics]]
order = 3
amplitude = {dist = "uniform", low = 0.0, high = 5e-3}
"""

#: two misplaced plates and the wall's steel: the steel × plate products of the pair model
STEEL = """
[tolerances]
seed = 13
[tolerances.ceramics]
plates = [2, 3]
dtheta_deg = {dist = "normal", sigma = 0.05}
[tolerances.steel]
youngs_modulus = {dist = "uniform", low = -0.02, high = 0.02}
density = {dist = "uniform", low = -0.02, high = 0.02}
"""
