"""Meta-tests: every public analysis function documents itself with a running example,
rejects unknown keywords, and LinearSystem delegates to it."""

import inspect
import subprocess
import sys

import numpy as np
import pytest
import sympy as sp

import bondsim.analysis as analysis
from bondsim import LinearSystem

FUNCTIONS = [getattr(analysis, name) for name in analysis.__all__
             if inspect.isfunction(getattr(analysis, name))]


@pytest.mark.parametrize("function", FUNCTIONS, ids=lambda f: f.__name__)
def test_public_function_is_documented_with_an_example(function):
    doc = inspect.getdoc(function) or ""
    assert "Examples\n--------" in doc and ">>>" in doc, function.__name__


@pytest.mark.parametrize("function", FUNCTIONS, ids=lambda f: f.__name__)
def test_public_function_rejects_unknown_keywords(function):
    kinds = {p.kind for p in inspect.signature(function).parameters.values()}
    assert inspect.Parameter.VAR_KEYWORD not in kinds
    with pytest.raises(TypeError):
        function(LinearSystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), no_such_option=1)


@pytest.mark.parametrize("function", FUNCTIONS, ids=lambda f: f.__name__)
def test_documented_parameters_exist(function):
    doc = inspect.getdoc(function) or ""
    if "Parameters\n----------" not in doc:
        return
    section = doc.split("Parameters\n----------")[1].split("\n\n")[0]
    names = set(inspect.signature(function).parameters)
    for line in section.splitlines():
        if line and not line.startswith(" ") and ":" in line:
            for name in line.split(":")[0].split(","):
                assert name.strip() in names, (function.__name__, name)


def test_linear_system_methods_delegate():
    A = sp.Matrix([[0, 1], [-2, -3]])
    lin = LinearSystem(A, sp.Matrix([0, 1]), sp.Matrix([[3, 2]]), sp.zeros(1, 1))
    assert lin.poles() == analysis.poles(lin)
    assert lin.zeros() == analysis.zeros(lin)
    assert lin.dcgain() == analysis.dcgain(lin)
    assert lin.transfer_function() == analysis.transfer_function(lin)
    assert lin.minimal().A == analysis.minimal(lin).A
    assert lin.controllable() and lin.observable()
    t = np.linspace(0, 1, 5)
    for method in ("step_response", "impulse_response"):
        np.testing.assert_allclose(getattr(lin, method)(t).y, getattr(analysis, method)(lin, t).y)
    np.testing.assert_allclose(lin.initial_response(t, [1, 0]).y,
                               analysis.initial_response(lin, t, [1, 0]).y)
    np.testing.assert_allclose(lin.forced_response(t, t).y,
                               analysis.forced_response(lin, t, t).y)


def test_core_does_not_import_analysis():
    code = "import sys, bondsim; print(any('bondsim.analysis' in m for m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"
