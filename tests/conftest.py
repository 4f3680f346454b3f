"""Shared test set-up: hypothesis profiles and the paper model.

Profiles: ``ci`` (default, fast) and ``slow`` (thorough, on demand):
``HYPOTHESIS_PROFILE=slow pytest``.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

ROOT = Path(__file__).resolve().parent.parent
PAPER_MODEL = ROOT / "examples" / "paper_hexarm.toml"

settings.register_profile(
    "ci", max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile(
    "slow", max_examples=2000, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture(scope="session")
def paper_model():
    import aerman

    return aerman.load_model(PAPER_MODEL)
