"""The fuzz layer's budget: hypothesis profiles, chosen by the environment variable
``BONDSIM_FUZZ``.

- unset or ``ci``: a fixed seed (``derandomize``), few examples per test, so the whole layer
  runs in about a minute on two cores; the same inputs every run.
- ``long``: many examples from a random seed, for a run on demand
  (``BONDSIM_FUZZ=long python -m pytest tests/fuzz``); ``BONDSIM_FUZZ_EXAMPLES=n`` sets the
  number of examples per test for either profile.

Every test applies `bondsim_fuzz.FUZZ` (or `FUZZ_SLOW`, fewer examples, for tests that derive
and simulate a model in every example), the chosen profile, with its own decorator, so the
settings of the other property tests are left alone. Each example must answer within `DEADLINE_MS`
(hypothesis' ``deadline``) and is interrupted after `bondsim_fuzz.HANG_SECONDS`.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, Phase, settings

sys.path.insert(0, str(Path(__file__).parent))  # the tests import `bondsim_fuzz` beside them

from bondsim_fuzz import MARKER, PROFILES  # noqa: E402

DEADLINE_MS = 5000
# No "explain" phase: it re-runs failing cases at length to annotate them.
_PHASES = [Phase.explicit, Phase.reuse, Phase.generate, Phase.target, Phase.shrink]
_COMMON = dict(deadline=DEADLINE_MS, database=None, print_blob=True, phases=_PHASES,
               suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much,
                                      HealthCheck.data_too_large])
settings.register_profile(PROFILES["ci"], max_examples=25, derandomize=True, **_COMMON)
settings.register_profile(PROFILES["long"], max_examples=2000, derandomize=False, **_COMMON)


@pytest.fixture(autouse=True, scope="session")
def _no_marker_before():
    MARKER.unlink(missing_ok=True)
    yield
    MARKER.unlink(missing_ok=True)
