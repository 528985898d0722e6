"""Fuzzing the command line: any arguments give exit code 0, 1 (a failed model or run) or 2
(bad input) and never a traceback; `--debug` is the only way to see one."""

from __future__ import annotations

import contextlib
import io
import os
from pathlib import Path

from bondsim_fuzz import FUZZ_SLOW, MARKER, PAYLOADS, time_limit
from hypothesis import given
from hypothesis import strategies as st

from bondsim.cli import main

GALLERY = Path(__file__).resolve().parents[2] / "examples" / "gallery"
FILES = [str(GALLERY / "dc_motor.toml"), "missing.toml", "/", os.devnull,
         str(Path(__file__)), *PAYLOADS[:2]]
COMMANDS = ["demo", "check", "equations", "linearize", "simulate", "draw", "nope", "--help"]
OPTIONS = ["--latex", "--listing", "--numeric", "--at", "x=1", "R=nan", "--t-end", "1e308",
           "-1", "nan", "0.01", "--output", "/dev/null/x.csv", "--plot", "--progress",
           "--engine", "layered", "--debug", "-o", "--", ""]


@FUZZ_SLOW
@given(st.sampled_from(COMMANDS), st.lists(st.sampled_from(FILES), max_size=1),
       st.lists(st.sampled_from(OPTIONS), max_size=4))
def test_command_line_exits_with_a_code(command, files, options):
    argv = [command, *files, *options]
    if "simulate" == command and "--t-end" not in options:
        argv += ["--t-end", "0.1"]  # the gallery's own end time is long for a fuzz budget
    err, out = io.StringIO(), io.StringIO()
    MARKER.unlink(missing_ok=True)
    with time_limit(), contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        code = main(argv)
    assert not MARKER.exists()
    assert code in (0, 1, 2), (argv, code)
    if "--debug" not in argv:
        assert "Traceback" not in err.getvalue(), (argv, err.getvalue())
