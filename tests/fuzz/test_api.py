"""Fuzzing public API arguments: `System.simulate`, signal constructors, control
constructors and `EquationModel` equations."""

from __future__ import annotations

import numpy as np
from bondsim_fuzz import (
    ANYTHING,
    FUZZ,
    NUMBERLIKE,
    PAYLOADS,
    assert_finite_where_accepted,
    expressions,
    outcome,
)
from hypothesis import given
from hypothesis import strategies as st

import bondsim as bs
from bondsim import signals
from bondsim.core.expressions import parse_expression

RC = bs.BondGraph.from_text("Se:E -> 1:a\n1:a -> R:R\n1:a -> C:C").state_equations()
TIMES = st.one_of(
    NUMBERLIKE, st.lists(st.floats(-10, 10), max_size=5), st.just(np.linspace(0, 1, 11)),
    st.just(np.array([1.0, 0.0])), st.just([]),
)
VALUES = st.dictionaries(st.sampled_from(["R", "C", "E", "q_C", "zz", "t"]), NUMBERLIKE,
                         max_size=3)


@FUZZ
@given(
    TIMES,
    st.one_of(st.none(), VALUES, ANYTHING),
    st.one_of(st.none(), VALUES, st.dictionaries(st.just("E"), st.sampled_from(
        ["step(1)", "sine(1, omega=1e308)", "white_noise(1, sample_time=1e-300)", *PAYLOADS]))),
    st.one_of(st.just({"R": 1.0, "C": 1.0}), VALUES, ANYTHING),
    st.fixed_dictionaries({}, optional={
        "method": st.sampled_from(["LSODA", "RK45", "BDF", "CVODE", "IDA", "nope", ""]),
        "rtol": NUMBERLIKE, "atol": NUMBERLIKE, "max_step": NUMBERLIKE,
    }),
)
def test_simulate_arguments(t, x0, inputs, params, options):
    outcome(RC.simulate, t, x0=x0, inputs=inputs, params=params, **options)


@FUZZ
@given(st.sampled_from(["constant", "step", "impulse", "ramp", "sine", "damped_sine",
                        "white_noise", "table"]),
       st.lists(NUMBERLIKE, max_size=4))
def test_signal_constructors(name, args):
    signal = outcome(getattr(signals, name), *args)
    if signal is not None:
        assert_finite_where_accepted(signal, f"{name}{tuple(args)}")


@FUZZ
@given(st.one_of(expressions(max_leaves=6), st.lists(NUMBERLIKE, min_size=1, max_size=4)),
       st.one_of(st.none(), st.lists(NUMBERLIKE, min_size=1, max_size=4)))
def test_transfer_function_system(num, den):
    from bondsim.control.controllers import transfer_function_system

    outcome(transfer_function_system, num, den)


@FUZZ
@given(st.sampled_from(["PID", "PI", "PD", "lead_lag", "saturation", "gain"]),
       st.lists(NUMBERLIKE, min_size=1, max_size=4),
       st.fixed_dictionaries({}, optional={"input": ANYTHING, "output": ANYTHING,
                                           "name": ANYTHING}))
def test_controller_constructors(name, args, keywords):
    """Gains given as text go through the one expression parser: what it refuses, a
    constructor refuses too (instead of making a symbol of any string)."""
    from bondsim import control

    unreadable = [a for a in args if isinstance(a, str) and outcome(parse_expression, a) is None]
    made = outcome(getattr(control, name), *args, **keywords)
    assert not (made is not None and unreadable), f"{name} accepted the gain text {unreadable}"


@FUZZ
@given(st.lists(st.one_of(
    st.sampled_from(["der(x) = v", "der(v) = -k*x - b*v", "y = 2*x", "0 = 0", "der(t) = 1"]),
    expressions(max_leaves=6).map(lambda e: f"der(x) = {e}"),
    expressions(max_leaves=6).map(lambda e: f"{e} = v"),
    expressions(max_leaves=6)), min_size=1, max_size=4))
def test_equation_model_equations(equations):
    from bondsim.components import EquationModel

    model = outcome(EquationModel, equations)
    if model is not None:
        outcome(model.system)
