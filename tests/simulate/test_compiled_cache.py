"""Compiled code is cached by the back end, keyed weakly on the System (issue 12)."""

import gc
import pickle
import weakref

import numpy as np
import sympy as sp

import bondsim as bs
from bondsim.simulate.compiled import compile_system


def test_a_model_with_other_parameters_is_not_run_on_stale_code():
    """Issue 12's reproduction: the first run compiles the graph's System; the Model's System
    with C = 2 must be compiled for itself. Closed form q_C = exp(-t/(R C))."""
    bg = bs.BondGraph.from_text("Se:E -> 1:a\n1:a -> R:R\n1:a -> C:C")
    first = bg.state_equations().simulate(4, x0={"q_C": 1}, inputs={"E": 0},
                                          params={"R": 1, "C": 1})
    np.testing.assert_allclose(first["q_C"], np.exp(-first.t), atol=1e-5)
    model = bs.Model(bg, parameters={"R": 1, "C": 2}, initial={"q_C": 1}, inputs={"E": 0})
    run = model.simulate(4)
    np.testing.assert_allclose(run["q_C"], np.exp(-run.t / 2), atol=1e-5)


def test_the_cache_gives_one_compilation_per_system_and_backend():
    x, k = sp.symbols("x k")
    system = bs.System([x], [-k * x])
    same = bs.System([x], [-k * x])
    assert compile_system(system) is compile_system(system)
    assert compile_system(same) is not compile_system(system)
    assert compile_system(system).system is system


def test_the_cache_does_not_keep_a_system_alive():
    x, k = sp.symbols("x k")
    system = bs.System([x], [-k * x], params={k: 2})
    compiled = compile_system(system)
    run = system.simulate(1, x0=[1.0])
    np.testing.assert_allclose(run.x[0, -1], np.exp(-2), rtol=1e-5)
    alive = weakref.ref(system)
    del system, run
    gc.collect()
    assert alive() is None
    assert compiled.system is None
    # the code itself still works: it holds the parameter defaults, not the System
    assert compiled.rhs(0.0, np.array([3.0]), [], compiled.parameters()).tolist() == [-6.0]


def test_compiled_code_pickles_with_its_system_and_serves_the_copy():
    """A worker process that receives (system, compiled) uses the code as it is."""
    x, k = sp.symbols("x k")
    system = bs.System([x], [-k * x], params={k: 3})
    system_copy, compiled_copy = pickle.loads(pickle.dumps((system, compile_system(system))))
    assert compile_system(system_copy) is compiled_copy
    assert compiled_copy.system is system_copy
    p = compiled_copy.parameters()
    assert compiled_copy.rhs(0.0, np.array([1.0]), [], p).tolist() == [-3.0]
