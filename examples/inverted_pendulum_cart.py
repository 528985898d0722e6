"""Mughal Ex. 2.2: an inverted pendulum on a cart, by Lagrange's equations.

A cart of mass M on a line (position x, pushed by a force F) carries a pendulum of mass m at
length l, theta measured from the upright vertical (U = m g l cos theta). Expected, at the
upright equilibrium: A = [[0, 0, 1, 0], [0, 0, 0, 1], [0, -m g/M, 0, 0],
[0, (M + m) g/(M l), 0, 0]], B = [0, 0, 1/M, -1/(M l)]^T; one unstable pole.
"""

import numpy as np
import sympy as sp

from bondsim.lagrange import Force, LagrangianModel, PointMass, gravity

x, theta, l = sp.symbols("x theta l")
cart = PointMass("M", x=x)
bob = PointMass("m", x=x + l * sp.sin(theta), y=l * sp.cos(theta))
model = LagrangianModel([x, theta], T=[cart, bob], V=[gravity(bob)], forces=[Force("F", x)],
                        inputs=["F"])
print("mass matrix M(q) =", model.mass_matrix)
print("Coriolis/centrifugal =", model.coriolis.T)
print("gravity =", model.gravity.T)

sys = model.system()
print(sys)
lin = sys.linearize()  # at the upright equilibrium x = theta = 0
print(lin)
A, B, C, D = lin.numeric({"M": 1.0, "m": 0.1, "l": 0.5, "g": 9.81})
print("poles at upright:", np.round(np.linalg.eigvals(A), 4))
