"""Errors by kind in control design (issue 12): an infeasible design is a `DesignError`, a
search that finds nothing a `ConvergenceError`, a missing python-control `MissingDependency`,
a wrong argument type a `TypeError`. The first two are not `ModelError`s: the model is fine."""

import sys

import numpy as np
import pytest

from bondsim import LinearSystem, ModelError, System
from bondsim.analysis import to_transfer_function
from bondsim.control import (
    acker,
    lqr,
    observer,
    place,
    reduced_observer,
    reference_gain,
    tune_pid,
)
from bondsim.core.errors import BondsimError, ConvergenceError, DesignError, MissingDependency

INTEGRATOR = LinearSystem([[0.0]], [[1.0]], [[1.0]], [[0.0]])
DOUBLE_INTEGRATOR = LinearSystem([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]],
                                 [[0.0]])


@pytest.mark.parametrize("design, message", [
    # x2 is decoupled from the input: its eigenvalue 2 cannot be moved
    (lambda: place(LinearSystem(np.diag([1.0, 2.0]), [[1.0], [0.0]], [[1.0, 1.0]], [[0.0]]),
                   [-1, -2]), "uncontrollable mode"),
    (lambda: acker(LinearSystem(np.diag([1.0, 2.0]), [[1.0], [0.0]], [[1.0, 1.0]], [[0.0]]),
                   [-1, -2]), "uncontrollable mode"),
    # a triple pole with two inputs that act as one (rank B = 1): the robust method cannot
    # place it and Ackermann's formula is for one input
    (lambda: place(LinearSystem(np.diag([1.0, 1.0], 1), [[0.0, 0.0], [0.0, 0.0], [1.0, 1.0]],
                                np.eye(3), np.zeros((3, 2))), [-1, -1, -1]),
     "repeated 3 times needs rank"),
    (lambda: place(DOUBLE_INTEGRATOR, [-1, -2, -3]), "3 poles given for 2 states"),
    (lambda: place(DOUBLE_INTEGRATOR, [-1 + 1j, -2]), "needs its conjugate"),
    (lambda: place(DOUBLE_INTEGRATOR, [np.nan, -2]), "must be finite"),
    (lambda: acker(LinearSystem(np.eye(2), np.eye(2), np.eye(2), np.zeros((2, 2))), [-1, -2]),
     "use place"),
    (lambda: observer(LinearSystem(np.zeros((2, 2)), [[0.0], [1.0]], [[0.0, 1.0]], [[0.0]]),
                      [-1, -2]), "unobservable mode"),
    (lambda: reduced_observer(LinearSystem(np.zeros((2, 2)), [[0.0], [1.0]],
                                           [[1.0, 0.0], [2.0, 0.0]], np.zeros((2, 1))), []),
     "linearly dependent"),
    # dx/dt = u with no weight on x: the Riccati solution P = 0 leaves the pole at 0
    (lambda: lqr(INTEGRATOR, 0, 1), "does not stabilize"),
    (lambda: lqr(LinearSystem(np.diag([1.0, 2.0]), [[1.0], [0.0]], np.eye(2),
                              np.zeros((2, 1))), 1, 1), "not stabilizable"),
    (lambda: lqr(INTEGRATOR, -1, 1), "Q must be symmetric positive semidefinite"),
    (lambda: lqr(INTEGRATOR, 1, 0), "R must be symmetric positive definite"),
    # K = 0 leaves the integrator's pole at s = 0: no reference gain can fix the DC gain
    (lambda: reference_gain(INTEGRATOR, [[0.0]]), "closed-loop pole at s = 0"),
    (lambda: tune_pid(LinearSystem([[-1.0]], [[1.0]], [[0.0]], [[0.0]]), rise_time=1.0),
     "transfer function is zero"),
])
def test_infeasible_designs_are_design_errors(design, message):
    with pytest.raises(DesignError, match=message) as caught:
        design()
    assert isinstance(caught.value, BondsimError) and not isinstance(caught.value, ModelError)


def test_a_plant_no_pi_controller_stabilizes_is_a_convergence_error():
    """(s - 1)/((s - 2)(s + 1)) under kp + ki/s has the characteristic polynomial
    s^3 + (kp - 1) s^2 + (ki - kp - 2) s - ki: positive coefficients need ki < 0,
    kp < ki - 2 < -2 and kp > 1 at once, so no PI gains stabilize it."""
    plant = LinearSystem([[0.0, 1.0], [2.0, 1.0]], [[0.0], [1.0]], [[-1.0, 1.0]], [[0.0]])
    with pytest.raises(ConvergenceError, match="found no stabilizing gains"):
        tune_pid(plant, rise_time=1.0, structure="pi")


@pytest.fixture
def no_control(monkeypatch):
    monkeypatch.setitem(sys.modules, "control", None)  # makes `import control` fail


@pytest.mark.parametrize("design", [
    lambda: place(DOUBLE_INTEGRATOR, [-1, -2]),
    lambda: acker(DOUBLE_INTEGRATOR, [-1, -2]),
    lambda: lqr(INTEGRATOR, 1, 1),
    lambda: to_transfer_function(INTEGRATOR),
], ids=["place", "acker", "lqr", "to_transfer_function"])
def test_without_python_control_the_extra_is_named(no_control, design):
    with pytest.raises(MissingDependency, match=r"pip install 'bondsim\[control\]'"):
        design()


@pytest.mark.parametrize("design, message", [
    (lambda: place(System([], []), []), "needs a LinearSystem, got a System; linearize"),
    (lambda: place("A", [-1]), "needs a LinearSystem, got str"),
    (lambda: place(INTEGRATOR, ["minus one"]), "poles must be a sequence of numbers"),
    (lambda: lqr(INTEGRATOR, "heavy", 1), "Q must be a number or an array of numbers"),
    (lambda: tune_pid([[1.0]], rise_time=1.0), "tune_pid needs a LinearSystem, got list"),
])
def test_wrong_argument_types_are_type_errors(design, message):
    with pytest.raises(TypeError, match=message):
        design()


@pytest.mark.parametrize("design, message", [
    (lambda: lqr(INTEGRATOR, np.nan, 1), "lqr: Q has entries that are NaN or infinite"),
    (lambda: lqr(INTEGRATOR, [[1.0, 0.0]], 1), r"lqr: Q has shape \(1, 2\), expected \(1, 1\)"),
    (lambda: reference_gain(INTEGRATOR, [[np.inf]]), "K has entries that are NaN or infinite"),
])
def test_gains_and_weights_must_be_finite_and_of_the_right_shape(design, message):
    with pytest.raises(ModelError, match=message):
        design()
