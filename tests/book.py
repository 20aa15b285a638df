"""The book's numbers, written out here independently of the package and of the URDF.

Kelly, Santibáñez and Loría, *Control of Robot Manipulators in Joint Space*, chapter 5.
Tests compare the package against these, so a wrong number anywhere fails a test.
"""

import math

# Table 5.1: physical parameters of the Pelican robot arm (SI units).
L1 = 0.26  # m, length of link 1
L2 = 0.26  # m, length of link 2
LC1 = 0.0983  # m, distance to the centre of mass (link 1)
LC2 = 0.0229  # m, distance to the centre of mass (link 2)
M1 = 6.5225  # kg, mass of link 1
M2 = 2.0458  # kg, mass of link 2
I1 = 0.1213  # kg m², inertia relative to the centre of mass (link 1)
I2 = 0.0116  # kg m², inertia relative to the centre of mass (link 2)
G = 9.81  # m/s², gravity acceleration
#: The same numbers by parameter name (the keyword arguments of PelicanParams).
TABLE_5_1 = {
    "l1": L1,
    "l2": L2,
    "lc1": LC1,
    "lc2": LC2,
    "m1": M1,
    "m2": M2,
    "I1": I1,
    "I2": I2,
    "g": G,
}

# Table 5.2: numeric values of the bound constants, as printed (4 significant figures).
LAMBDA_MAX_M = 0.7193  # kg m²
K_M = 0.0974  # kg m²
K_C1 = 0.0487  # kg m²
K_C2 = 0.0974  # kg m²
K_G = 23.94  # kg m² / s²

# Actuator effort limits used for the Pelican in the book's later chapters, N m.
TAU_MAX = (150.0, 15.0)

# Eq. (5.7): reference trajectory parameters.
B = (math.pi / 4, math.pi / 3)  # rad
C = (math.pi / 9, math.pi / 6)  # rad
OMEGA = (4.0, 3.0)  # rad/s
