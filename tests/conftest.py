"""Shared test setup: a non-interactive matplotlib backend, repo paths."""

import os
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")

import pytest  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = REPO / "scenarios"
# The ideal robot (the simulated arms are the controllers' model, read
# exactly): an overlay on the scenarios, whose default is the realistic iiwa.
IDEAL = (REPO / "robots" / "ideal.yaml").read_text()


@pytest.fixture
def scenarios_dir() -> Path:
    return SCENARIOS
