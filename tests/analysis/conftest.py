"""Shared fixtures: a non-interactive matplotlib backend, and the textbook systems."""

import pytest
import sympy as sp

from bondsim import LinearSystem


@pytest.fixture(autouse=True, scope="session")
def agg_backend():
    """Plots go to the non-interactive Agg backend; no windows, no display needed."""
    try:
        import matplotlib
    except ImportError:  # plot tests skip themselves
        yield
        return
    matplotlib.use("Agg")
    yield
    import matplotlib.pyplot as plt

    plt.close("all")


def _exact(A, B, C, D, **names):
    return LinearSystem(sp.Matrix(A), sp.Matrix(B), sp.Matrix(C), sp.Matrix(D), **names)


def _companion(num, den):
    (b1, b0), (_, a1, a0) = num, den
    return _exact([[0, 1], [-a0, -a1]], [0, 1], [[b0, b1]], [[0]])


@pytest.fixture
def exact():
    """Build a LinearSystem of exact (sympy) numbers from four nested lists."""
    return _exact


@pytest.fixture
def companion():
    """Controllable canonical form of (b1 s + b0)/(s^2 + a1 s + a0) from (b1, b0),
    (1, a1, a0): A = [[0, 1], [-a0, -a1]], B = [0, 1]^T, C = [b0, b1], D = 0."""
    return _companion
