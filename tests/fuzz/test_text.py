"""Fuzzing the text readers: bond-list text, expressions and signal texts.

For every input: a bondsim error or a `TypeError`, or a valid result; nothing executed; an
answer within the deadline; no NaN in a result (see `bondsim_fuzz.outcome`).
"""

from __future__ import annotations

from bondsim_fuzz import (
    FUZZ,
    assert_finite_where_accepted,
    bond_list_texts,
    expressions,
    outcome,
    signal_texts,
)
from hypothesis import given
from hypothesis import strategies as st

import bondsim as bs
from bondsim.core.expressions import parse_expression
from bondsim.signals import parse_signal


@FUZZ
@given(bond_list_texts())
def test_bond_list_text_is_read_or_refused(text):
    graph = outcome(bs.BondGraph.from_text, text)
    if graph is not None:
        system = outcome(graph.state_equations)
        if system is not None:
            assert all(isinstance(s, type(bs.t)) for s in system.states)


@FUZZ
@given(expressions())
def test_expression_text_is_parsed_or_refused(text):
    outcome(parse_expression, text)


@FUZZ
@given(st.one_of(st.none(), st.integers(), st.binary(max_size=10), st.lists(st.text())))
def test_bond_list_reader_refuses_what_is_not_text(value):
    assert outcome(bs.BondGraph.from_text, value) is None


@FUZZ
@given(signal_texts())
def test_signal_text_is_read_or_refused(text):
    signal = outcome(parse_signal, text)
    if signal is not None:
        assert outcome(parse_signal, repr(signal)) == signal
        assert_finite_where_accepted(signal, text)

