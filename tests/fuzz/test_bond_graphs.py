"""Random small valid bond graphs (see `bondsim_fuzz.valid_bond_graphs`) must derive and simulate.

The energy balance of random passive networks is checked in tests/bondgraph/test_properties.py;
here every valid graph, linear or not, written as text, must give a System with a state per
store and a successful, finite run.
"""

from __future__ import annotations

import numpy as np
from bondsim_fuzz import FUZZ_SLOW, outcome, time_limit, valid_bond_graphs
from hypothesis import given

import bondsim as bs


@FUZZ_SLOW
@given(valid_bond_graphs())
def test_valid_graph_derives_and_simulates(case):
    text, params = case
    with time_limit():
        system = bs.BondGraph.from_text(text).state_equations()
        stores = sum(line.split("-> ")[-1][:2] in ("C:", "I:") for line in text.splitlines())
        assert len(system.states) == stores
        result = system.simulate(2.0, params=params)
    assert result.success, result.message
    assert np.isfinite(result.x).all()
    outcome(lambda: result)  # the common checks: no marker, no NaN
