"""A bond-graph plant in a control loop (issue 5): a mass-spring-damper driven by an MSe
whose effort is a PID of the measured position tracks a step reference exactly."""

import numpy as np
import pytest

import bondsim as bs
from bondsim.control import summing_junction
from bondsim.signals import step


def test_msd_with_pid_on_the_measured_position_tracks_a_step():
    plant = bs.BondGraph.from_text("""
        MSe:u -> 1:v
        1:v -> I:m
        1:v -> R:b
        1:v -> C:k      compliance = 1/k
        C:k -> Dq:x
    """, name="plant").state_equations()
    assert plant.inputs[0].name == "u" and plant.outputs[0].name == "x"
    pid = bs.PID(40.0, 30.0, 5.0, derivative_filter=0.01)  # input e, output u
    error = summing_junction(["r", "-x"], output="e")
    loop = bs.interconnect([plant, pid, error], inputs=["r"], outputs=["x"])
    params = {"m": 1.0, "b": 0.5, "k": 4.0}
    # the closed loop is stable: every pole in the left half plane
    lin = loop.linearize().numeric(params)
    assert np.all(np.linalg.eigvals(lin.A).real < 0)
    res = loop.simulate(np.linspace(0, 15, 301), inputs={"r": step(0.2, t0=1.0)},
                        params=params, rtol=1e-9, atol=1e-12)
    # integral action: no steady-state error; the DC gain of the loop is exactly one
    assert res["x"][-1] == pytest.approx(0.2, abs=1e-5)
    assert lin.dcgain()[0, 0] == pytest.approx(1.0, abs=1e-9)
    assert np.all(np.abs(res["x"][res.t < 1.0]) < 1e-12)
