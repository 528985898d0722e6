"""The fuzz layer's budget: hypothesis profiles, chosen by the environment variable
``BONDSIM_FUZZ``.

- unset or ``ci``: a fixed seed (``derandomize``), few examples per test, so the whole layer
  runs in about a minute on two cores; the same inputs every run.
- ``long``: many examples from a random seed, for a run on demand
  (``BONDSIM_FUZZ=long python -m pytest tests/fuzz``); ``BONDSIM_FUZZ_EXAMPLES=n`` sets the
  number of examples per test for either profile.

Every test applies `FUZZ` (or `FUZZ_SLOW`, fewer examples, for tests that derive and simulate
a model in every example), the chosen profile, with its own decorator, so the settings of the
other property tests are left alone. Each example must answer within `DEADLINE_MS`
(hypothesis' ``deadline``) and is interrupted after `strategies.HANG_SECONDS`.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, Phase, settings

sys.path.insert(0, str(Path(__file__).parent))  # the tests import `strategies` beside them

from strategies import MARKER  # noqa: E402

DEADLINE_MS = 5000
# No "explain" phase: it re-runs failing cases at length to annotate them.
_PHASES = [Phase.explicit, Phase.reuse, Phase.generate, Phase.target, Phase.shrink]
_COMMON = dict(deadline=DEADLINE_MS, database=None, print_blob=True, phases=_PHASES,
               suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much,
                                      HealthCheck.data_too_large])
settings.register_profile("bondsim-fuzz-ci", max_examples=25, derandomize=True, **_COMMON)
settings.register_profile("bondsim-fuzz-long", max_examples=2000, derandomize=False,
                          **_COMMON)
PROFILE = "bondsim-fuzz-long" if os.environ.get("BONDSIM_FUZZ") == "long" else "bondsim-fuzz-ci"
# BONDSIM_FUZZ_EXAMPLES=n overrides the profile's number of examples per test.
EXAMPLES = int(os.environ.get("BONDSIM_FUZZ_EXAMPLES", "0")) or None


def _profile(share: float):
    def apply(test):
        chosen = settings(settings.get_profile(PROFILE))
        examples = EXAMPLES or max(1, round(chosen.max_examples * share))
        return settings(chosen, max_examples=examples)(test)

    return apply


#: Apply the chosen fuzz profile to a test.
FUZZ = _profile(1.0)
#: The same for a test whose every example derives and simulates a model: fewer examples.
FUZZ_SLOW = _profile(0.4)


@pytest.fixture(autouse=True, scope="session")
def _no_marker_before():
    MARKER.unlink(missing_ok=True)
    yield
    MARKER.unlink(missing_ok=True)
