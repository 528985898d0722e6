"""Fuzzing model files: TOML documents, and files that are not what they claim to be."""

from __future__ import annotations

import pytest
from bondsim_fuzz import FUZZ, outcome, toml_documents
from hypothesis import given
from hypothesis import strategies as st

import bondsim as bs
from bondsim.core.errors import BondsimError
from bondsim.io import loads


@FUZZ
@given(toml_documents())
def test_toml_document_is_loaded_or_refused(text):
    model = outcome(loads, text, source="fuzz.toml")
    if model is not None:
        outcome(model.system)
        outcome(model.simulate)


@FUZZ
@given(st.binary(max_size=200), st.sampled_from(["model.toml", "model.txt"]))
def test_any_bytes_in_a_file_are_loaded_or_refused(tmp_path_factory, data, filename):
    path = tmp_path_factory.mktemp("fuzz") / filename
    path.write_bytes(data)
    outcome(bs.load, path)


@pytest.mark.parametrize("where", ["directory", "missing.toml", "directory.toml"])
def test_a_path_that_is_no_file_is_refused(tmp_path, where):
    """Like `open`, a path that names no readable file is an OSError (the CLI reports it as a
    usage error), or a bondsim error; nothing else."""
    (tmp_path / "directory").mkdir()
    (tmp_path / "directory.toml").mkdir()
    with pytest.raises((BondsimError, OSError)):
        bs.load(tmp_path / where)
