"""Lagrangian and Hamiltonian mechanics: from energies and generalized forces to a `System`.

Examples
--------
Mughal Ex. 2.1, the simple pendulum, from a point mass and gravity:

>>> import sympy
>>> from bondsim.lagrange import PointMass, gravity, lagrangian
>>> theta, l = sympy.symbols("theta l")
>>> bob = PointMass("m", x=l * sympy.sin(theta), y=-l * sympy.cos(theta))
>>> sys = lagrangian([theta], T=[bob], V=[gravity(bob)])
>>> sys.linearize().A
Matrix([
[   0, 1],
[-g/l, 0]])
"""

from .coordinates import velocity_symbol
from .elements import Damper, Force, Gravity, PointMass, RigidBody2D, Spring, Torque, gravity
from .hamilton import HamiltonianModel, PortHamiltonian, hamiltonian, to_hamiltonian
from .kinematics import (
    Singularities,
    forward_kinematics,
    jacobian,
    joint_space_inertia,
    joint_space_stiffness,
    singular_configurations,
)
from .model import BLOWUP_OPS, SYMBOLIC_LIMIT, LagrangianModel, lagrangian, solve_mass_matrix

__all__ = [
    "lagrangian", "hamiltonian", "to_hamiltonian", "LagrangianModel", "HamiltonianModel",
    "PortHamiltonian", "PointMass", "RigidBody2D", "Spring", "Damper", "Force", "Torque",
    "Gravity", "gravity", "forward_kinematics", "jacobian", "singular_configurations",
    "Singularities", "joint_space_inertia", "joint_space_stiffness", "solve_mass_matrix",
    "velocity_symbol", "SYMBOLIC_LIMIT", "BLOWUP_OPS",
]
