"""Kinematic Jacobians of a two-link planar arm (Spong, Craig)."""

import pytest
import sympy as sp

from bondsim import ModelError
from bondsim.lagrange import (
    forward_kinematics,
    jacobian,
    joint_space_inertia,
    joint_space_stiffness,
    singular_configurations,
)

q1, q2, L1, L2 = sp.symbols("theta1 theta2 L1 L2")


def test_relative_angles_det_is_l1_l2_sin_theta2():
    end = forward_kinematics([L1, L2], [q1, q2], relative=True)[-1]
    J = jacobian(end, [q1, q2])
    s = singular_configurations(J, [q1, q2])
    assert sp.simplify(s.determinant - L1 * L2 * sp.sin(q2)) == 0
    assert s.complete
    assert {sol[q2] for sol in s.configurations} == {0, sp.pi}  # stretched out, folded back


def test_absolute_angles_det_is_l1_l2_sin_of_the_difference():
    end = forward_kinematics([L1, L2], [q1, q2])[-1]
    s = singular_configurations(jacobian(end, [q1, q2]), [q1, q2])
    assert sp.simplify(s.determinant - L1 * L2 * sp.sin(q2 - q1)) == 0
    for sol in s.configurations:  # the links are aligned
        assert sp.simplify(sp.sin(q2 - q1).xreplace(sol)) == 0
    assert len(s.configurations) == 2


def test_task_space_mass_and_stiffness_seen_by_the_joints():
    m, k = sp.symbols("m k")
    end = forward_kinematics([L1, L2], [q1, q2], relative=True)[-1]
    J = jacobian(end, [q1, q2])
    Mq = joint_space_inertia(J, m)  # a point mass m at the end effector
    expected = m * sp.Matrix([[L1**2 + L2**2 + 2 * L1 * L2 * sp.cos(q2),
                               L2**2 + L1 * L2 * sp.cos(q2)],
                              [L2**2 + L1 * L2 * sp.cos(q2), L2**2]])
    assert sp.simplify(Mq - expected) == sp.zeros(2)
    Kq = joint_space_stiffness(J, sp.diag(k, k))
    assert sp.simplify(Kq - expected * k / m) == sp.zeros(2)
    with pytest.raises(ModelError, match="3x3"):
        joint_space_inertia(J, sp.eye(3))


def test_non_square_jacobian_uses_the_gram_determinant():
    end = forward_kinematics([L1], [q1])[-1]
    s = singular_configurations(jacobian(end, [q1]), [q1])
    assert sp.simplify(s.determinant - L1**2) == 0 and s.configurations == ()
