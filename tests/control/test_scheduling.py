"""Gain scheduling on a nonlinear pendulum held at angles from 0 to 1.5 rad."""

import numpy as np
import pytest
import scipy.optimize
import sympy

from bondsim import ModelError, System
from bondsim.control import gain_schedule, interconnect, place

G_L = 9.81  # g / l, with m l^2 = 1


def _pendulum():
    # θ'' = -g/l sin θ - 0.2 θ' + τ  (θ from the hanging position)
    th, w, tau = sympy.symbols("theta omega tau")
    return System([th, w], [w, -G_L * sympy.sin(th) - 0.2 * w + tau], inputs=[tau])


def _schedule(plant):
    angles = [0.0, 0.5, 1.0, 1.5]
    points = [({"theta": a}, {"tau": G_L * np.sin(a)}) for a in angles]
    return gain_schedule(plant, points, lambda lin: place(lin, [-3, -4]), "theta")


def test_gains_at_design_points_match_hand_design():
    # A = [[0, 1], [-g/l cos θ0, -0.2]], B = [0, 1]: s^2 + (0.2 + k2) s + g/l cos θ0 + k1
    # = s^2 + 7 s + 12  ->  k1 = 12 - g/l cos θ0, k2 = 6.8
    schedule = _schedule(_pendulum())
    for a, K in zip(schedule.values, schedule.gains):
        np.testing.assert_allclose(K, [[12 - G_L * np.cos(a), 6.8]], atol=1e-8)
    np.testing.assert_allclose(schedule.gain(0.25), (schedule.gains[0] + schedule.gains[1]) / 2)


def test_scheduled_controller_moves_the_nonlinear_pendulum():
    plant = _pendulum()
    ctrl = _schedule(plant).controller(scheduling="r")
    loop = interconnect([plant, ctrl], inputs=["r"], outputs=["tau"])
    res = loop.simulate(10, inputs={"r": 1.0}, rtol=1e-9, atol=1e-11)
    assert abs(res["theta"][-1] - 1.0) < 1e-6  # a design point: exact equilibrium
    assert abs(res["tau"][-1] - G_L * np.sin(1.0)) < 1e-5
    # between design points the trim is interpolated: the loop settles where
    # u0(r) - k1(r) (θ - r) = g/l sin θ, with u0, k1 halfway between those at 1.0 and 1.5
    res = loop.simulate(10, inputs={"r": 1.25}, rtol=1e-9, atol=1e-11)
    u0 = G_L * (np.sin(1.0) + np.sin(1.5)) / 2
    k1 = 12 - G_L * (np.cos(1.0) + np.cos(1.5)) / 2
    settled = scipy.optimize.brentq(lambda th: u0 - k1 * (th - 1.25) - G_L * np.sin(th), 1, 1.5)
    assert abs(res["theta"][-1] - settled) < 1e-5
    assert abs(settled - 1.25) < 0.03


def test_schedule_errors():
    plant = _pendulum()
    with pytest.raises(ModelError, match="at least two"):
        gain_schedule(plant, [({"theta": 0}, {"tau": 0})], lambda lin: [[1, 1]], "theta")
    with pytest.raises(ModelError, match="not a state or input"):
        gain_schedule(plant, [({}, {}), ({}, {})], lambda lin: [[1, 1]], "phi")
    with pytest.raises(ModelError, match="shape"):
        gain_schedule(plant, [({"theta": 0}, {}), ({"theta": 1}, {})], lambda lin: [[1]],
                      "theta")
