"""The presets describe people: calibrated on the baseline only, documented as tables."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from adr import task
from adr.sim import PAPER_PRESETS, PRESETS, make_participant, preset_table

DOCS = Path(__file__).resolve().parents[1] / "docs" / "simulation.md"
README = Path(__file__).resolve().parents[1] / "README.md"


def baseline_completion(tmp_path, preset, seed=0):
    """The fraction of the 125 ¬ADR targets completed after training: nothing remapped."""
    options = task.TaskOptions(participant=f"{preset}-{seed}", seed=seed)
    participant = make_participant(preset, seed=seed)
    for phase in ("training", "baseline"):
        task.run_protocol(tmp_path / preset, options, participant, headless=True, phase=phase)
    trials = task.read_trials(tmp_path / preset / "trials.csv")
    done = trials["completed"][trials["phase"] == "baseline"]
    assert done.size == 125
    return float(np.mean(done))


@pytest.fixture(scope="module")
def completion(tmp_path_factory):
    root = tmp_path_factory.mktemp("baseline")
    return {name: baseline_completion(root, name) for name in PRESETS}


@pytest.mark.parametrize("preset", PAPER_PRESETS)
def test_paper_like_presets_complete_at_least_88_percent_of_the_baseline(completion, preset):
    # The paper's six participants each completed >= 88 % of the targets without remapping.
    assert completion[preset] >= 0.88


def test_severe_is_outside_the_papers_range(completion):
    assert completion["severe"] < 0.6


def test_docs_and_readme_show_the_presets_as_they_are():
    table = preset_table()
    assert table in DOCS.read_text(encoding="utf-8")
    assert table in README.read_text(encoding="utf-8")
