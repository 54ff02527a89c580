"""What adr tune writes: the recommendation, the map built with it from the person's baseline,
and a self-contained report."""

import json
import re

import numpy as np
import pytest

import adr
from adr.analysis.stats import bootstrap_ci, median_ci
from adr.mapfile import read_map
from adr.sim.presets import PRESETS
from adr.tune.block import BlockSettings, read_baseline
from adr.tune.report import FORMAT, write_outputs
from adr.tune.search import SearchSettings, tune


@pytest.fixture(scope="module")
def small_run(small_study):
    base = read_baseline(small_study)
    s = SearchSettings(
        budget=5, initial=4, repeats=2, top=1, workers=1, block=BlockSettings(targets=4, warmup=2)
    )
    return base, s, tune(PRESETS["full"], base, s)


def test_writes_the_recommendation_its_map_and_the_report(tmp_path, small_study, small_run):
    base, s, r = small_run
    fit_rows = [{"parameter": "reaction_time", "value": 0.25, "se": 0.01}]
    match_rows = [{"measure": "completion", "real": 0.9, "fitted": 0.88}]
    paths = write_outputs(
        tmp_path / "out",
        r,
        s,
        base,
        participant="P1",
        study=str(small_study),
        fit_rows=fit_rows,
        match_rows=match_rows,
        fit_source="study folder",
    )
    rec = json.loads(paths["recommended.json"].read_text())
    assert rec["format"] == FORMAT and rec["participant"] == "P1"
    assert rec["map_options"] == r.candidate.map_options
    assert rec["runtime_options"] == r.candidate.runtime_options
    j = rec["predicted_effect"]["objective"]
    assert j["seeds"] == 2 and j["ci95"][0] <= j["difference"] <= j["ci95"][1]
    assert rec["search"]["evaluations"] == len(r.evaluations)
    # The map is the recommendation's, built from the baseline, as a map file.
    remap, _ = read_map(paths["map.npz"])
    expect = adr.build_map(*base, **r.candidate.map_options)
    u = np.array([[0.3, -0.2, 0.1], [-0.6, 0.5, -0.4]])
    assert np.allclose(remap(u), expect(u))
    for k, v in r.candidate.map_options.items():
        assert remap.options[k] == v
    page = paths["tune.html"].read_text()
    for table in ("options-table", "effect-table", "fit-table", "match-table", "importance-table"):
        assert f'id="{table}"' in page
    assert "reaction_time" in page and "fitted" in page
    assert page.count("data:image/png;base64,") == 2
    assert not re.search(r'(src|href)="(?!data:)', page)  # self-contained
    assert "Validated in simulation only" in page


def test_bootstrap_ci_of_the_mean_and_the_median_as_before():
    est, lo, hi, n = bootstrap_ci([1.0, 2.0, 3.0, 4.0, np.nan], np.mean)
    assert (est, n) == (2.5, 4) and 1.0 <= lo <= est <= hi <= 4.0
    assert bootstrap_ci([], np.mean) is None
    m = median_ci([3.0, 1.0, 2.0])
    assert m.median == 2.0 and 1.0 <= m.low <= m.high <= 3.0
    assert bootstrap_ci([5.0] * 6, np.mean)[:3] == (5.0, 5.0, 5.0)
