"""Fitting a simulated participant to recorded data (adr.sim.fit): the API, honesty, bad inputs,
the baseline match, and recovery of known parameters."""

import json
import math
import shutil

import numpy as np
import pytest

from adr.recording import write_recording
from adr.sim.fit import (
    BaselineMatch,
    Estimate,
    FittedParticipant,
    baseline_match,
    fit_participant,
)
from adr.sim.population import central_participant
from adr.sim.recovery import BOUNDS, recover, recovery_table
from adr.sim.presets import PRESETS
from adr.sim.study import Planned, simulate_one
from adr.task import baseline_samples, read_ticks

# Small studies: enough trials for every estimate, quick to simulate.
SMALL = {"training_targets": 10, "targets": 60}


def _simulate(folder, params, seed=3, options=SMALL, phases=("training", "baseline")):
    planned = Planned(params.name, params.name, seed, folder, params=params)
    result = simulate_one(planned, options, phases=phases)
    assert result.error is None, result.error
    return result


@pytest.fixture(scope="module")
def tremor_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fit") / "tremor"
    _simulate(folder, PRESETS["tremor"])
    return folder


@pytest.fixture(scope="module")
def tremor_fit(tremor_folder):
    return fit_participant(tremor_folder, seed=1, bootstrap=20)


def test_simulating_only_some_phases_stops_after_them(tremor_folder):
    session = json.loads((tremor_folder / "session.json").read_text())
    assert session["phases"] == {
        "training": "done",
        "baseline": "done",
        "ADR": "pending",
        "ADR_s": "pending",
    }


def test_fit_of_the_tremor_preset_finds_its_known_parameters(tremor_fit):
    truth = PRESETS["tremor"]
    e = tremor_fit.estimates
    assert isinstance(tremor_fit, FittedParticipant)
    assert all(isinstance(v, Estimate) for v in e.values())
    assert abs(e["tremor_hz"].value - truth.tremor_hz) < 0.3
    assert abs(e["tremor_amplitude"].value / truth.tremor_amplitude - 1) < 0.25
    assert abs(e["tremor_twist"].value / truth.tremor_twist - 1) < 0.35
    assert abs(e["reaction_time"].value - truth.reaction_time) < 0.03
    assert abs(e["max_speed"].value / truth.max_speed - 1) < 0.15
    assert abs(e["mt_slope"].value / truth.mt_slope - 1) < 0.25
    # The fitted participant is that person: the fitted values, named after the ID.
    p = tremor_fit.params
    assert p.name == "tremor"
    assert p.tremor_hz == e["tremor_hz"].value
    assert p.reach.radius[0] == e["r0"].value
    assert p.reach.twist_minus == e["twist_minus"].value


def test_intervals_hold_their_values_and_have_errors(tremor_fit):
    for name, est in tremor_fit.estimates.items():
        assert est.how, name
        assert math.isfinite(est.se) and est.se >= 0, name
        assert est.lo <= est.hi, name
    # A parameter the data pin down has a narrow interval around its value.
    rt = tremor_fit.estimates["reaction_time"]
    assert rt.lo <= rt.value + 1e-9 and rt.value - 1e-9 <= rt.hi
    assert rt.hi - rt.lo < 0.05


def test_rows_list_fitted_and_population_parameters(tremor_fit):
    rows = tremor_fit.rows()
    names = [r["name"] for r in rows]
    assert len(names) == len(set(names))
    assert set(tremor_fit.estimates) <= set(names)
    assert all(set(r) == {"name", "value", "se", "lo", "hi", "how"} for r in rows)
    centre = central_participant()
    learn = next(r for r in rows if r["name"] == "learn_rate")
    assert learn["how"] == "not fitted (population value)"
    assert learn["value"] == centre.learn_rate == tremor_fit.params.learn_rate
    assert math.isnan(learn["se"])
    assert tremor_fit.params.fatigue_time == centre.fatigue_time


def test_same_seed_same_fit_other_seed_other_intervals(tremor_folder, tremor_fit):
    again = fit_participant(tremor_folder, seed=1, bootstrap=20)
    assert again.estimates == tremor_fit.estimates
    other = fit_participant(tremor_folder, seed=2, bootstrap=20)
    assert other.estimates["max_speed"].value == tremor_fit.estimates["max_speed"].value
    assert other.estimates["max_speed"].se != tremor_fit.estimates["max_speed"].se


def test_the_fit_never_reads_the_simulation_metadata(tremor_folder, tmp_path):
    """session.json of a simulated study names the simulated person: the fit must not see it."""
    original = fit_participant(tremor_folder, seed=4, bootstrap=5)
    copy = tmp_path / "tremor"
    shutil.copytree(tremor_folder, copy)
    path = copy / "session.json"
    session = json.loads(path.read_text())
    assert any("participant_params" in run or "preset" in run for run in session["runs"])
    # Strip what only a simulation writes, and lie about the rest.
    for run in session["runs"]:
        for key in ("participant_params", "preset", "participant_seed"):
            run.pop(key, None)
        run["input"] = "joystick"
    path.write_text(json.dumps(session))
    stripped = fit_participant(copy, seed=4, bootstrap=5)
    assert stripped.estimates == original.estimates
    assert stripped.params == original.params
    # Another person's parameters in the metadata change nothing either.
    for run in session["runs"]:
        run["participant_params"] = PRESETS["full"].as_dict()
        run["preset"] = "full"
    path.write_text(json.dumps(session))
    assert fit_participant(copy, seed=4, bootstrap=5).estimates == original.estimates
    path.unlink()  # and no session.json at all
    assert fit_participant(copy, seed=4, bootstrap=5).estimates == original.estimates


def test_fit_from_a_recording_of_the_baseline(tremor_folder, tmp_path):
    xyz, t = baseline_samples(read_ticks(tremor_folder / "ticks.csv"))
    path = tmp_path / "rec.csv"
    write_recording(path, xyz, t)
    fit = fit_participant(path, seed=0, bootstrap=10)
    assert fit.source == str(path)
    assert fit.params.name == "rec"
    e = fit.estimates
    assert abs(e["tremor_hz"].value - 5.5) < 0.5
    assert set(e) >= {"r0", "twist_minus", "twist_plus", "max_speed", "tremor_amplitude"}
    # A recording has no targets: reaction time and aim noise stay at the population's.
    assert "reaction_time" not in e and "endpoint_noise" not in e
    assert fit.params.reaction_time == central_participant().reaction_time


# -- bad inputs ------------------------------------------------------------------------------


def test_missing_source_is_named(tmp_path):
    with pytest.raises(ValueError, match=r"nowhere.*does not exist"):
        fit_participant(tmp_path / "nowhere")


def test_folder_without_logs_is_named(tmp_path):
    with pytest.raises(ValueError, match=r"trials\.csv: missing"):
        fit_participant(tmp_path)


def test_folder_without_a_baseline_is_named(tmp_path):
    folder = tmp_path / "early"
    _simulate(
        folder, PRESETS["full"], options={"training_targets": 5, "targets": 5}, phases=("training",)
    )
    with pytest.raises(ValueError, match=r"ticks\.csv: no baseline ticks"):
        fit_participant(folder)


def test_too_few_trials_is_named(tmp_path):
    folder = tmp_path / "short"
    _simulate(folder, PRESETS["full"], options={"training_targets": 5, "targets": 6})
    with pytest.raises(ValueError, match=r"short.*at least 10 are needed"):
        fit_participant(folder)


def test_damaged_log_is_named_and_left_alone(tremor_folder, tmp_path):
    copy = tmp_path / "damaged"
    shutil.copytree(tremor_folder, copy)
    ticks = copy / "ticks.csv"
    lines = ticks.read_text().split("\n")
    lines[5] = lines[5].replace(",", ",oops,", 1)
    ticks.write_text("\n".join(lines))
    before = ticks.read_bytes()
    with pytest.raises(ValueError, match=r"ticks\.csv: line 6"):
        fit_participant(copy)
    assert ticks.read_bytes() == before


def test_short_recording_is_named(tmp_path):
    path = tmp_path / "short.csv"
    t = np.arange(100) / 60.0
    write_recording(path, np.zeros((100, 3)), t)
    with pytest.raises(ValueError, match=r"short\.csv: 100 samples; the recording is too short"):
        fit_participant(path)


def test_recording_with_nan_is_named(tmp_path):
    path = tmp_path / "gaps.csv"
    t = np.arange(2000) / 60.0
    xyz = np.zeros((2000, 3))
    xyz[700, 1] = np.nan
    path.write_text(
        "t,x,y,z\n"
        + "".join(",".join(map(repr, [a, *row])) + "\n" for a, row in zip(t.tolist(), xyz.tolist()))
    )
    with pytest.raises(ValueError, match=r"gaps\.csv: line 702: a value is not finite"):
        fit_participant(path)


def test_bad_bootstrap_count_is_refused(tremor_folder):
    with pytest.raises(ValueError, match="bootstrap"):
        fit_participant(tremor_folder, bootstrap=-1)


# -- the baseline match -----------------------------------------------------------------------


def test_baseline_match_sets_the_fitted_baseline_beside_the_real(tremor_folder, tremor_fit):
    match = baseline_match(tremor_fit, tremor_folder, seeds=(5, 6))
    assert isinstance(match, BaselineMatch)
    rows = match.rows()
    assert [r["measure"] for r in rows] == list(match.measures)
    assert all(len(v) == 2 for v in match.fitted.values())
    real = match.real
    fitted = match.fitted_mean
    assert 0.0 <= real["completion"] <= 1.0
    # The fitted person is the same kind of person: close on every measure.
    assert abs(fitted["completion"] - real["completion"]) <= 0.15
    t_real, t_fit = real["median time to first reach (s)"], fitted["median time to first reach (s)"]
    assert abs(t_fit / t_real - 1) < 0.25
    p_real, p_fit = real["median raw reach path"], fitted["median raw reach path"]
    assert abs(p_fit / p_real - 1) < 0.25


def test_baseline_match_needs_a_study_folder(tremor_fit, tmp_path):
    path = tmp_path / "rec.csv"
    path.write_text("t,x,y,z\n")
    with pytest.raises(ValueError, match="not a study folder"):
        baseline_match(tremor_fit, path)
    with pytest.raises(ValueError, match="seeds"):
        baseline_match(tremor_fit, tmp_path, seeds=())


# -- recovery ---------------------------------------------------------------------------------


def test_recovery_of_people_drawn_from_the_population(tmp_path):
    """Three people drawn from the population (one with a tremor, one with a dented reach),
    on a shorter baseline: every fitted parameter within the error docs/simulation.md states."""
    recovered = recover(3, tmp_path, seed=3, bootstrap=0, options=SMALL)
    assert sum(r.truth.tremor_hz > 0 for r in recovered) == 1
    assert sum(r.truth.reach.notch_depth > 0 for r in recovered) == 1
    assert all(r.tremor_found for r in recovered)
    checked = set()
    for r in recovered:
        for name, (err, _) in r.errors.items():
            assert abs(err) <= BOUNDS[name], (r.truth.name, name, err)
            checked.add(name)
    assert checked == set(BOUNDS)
    table = recovery_table(recovered)
    assert "| reaction_time | absolute | 3 |" in table
    assert "called right for 3 of 3 people (1 had a tremor)" in table


def test_recovery_counts_a_missed_tremor(tremor_folder, tremor_fit):
    from dataclasses import replace

    from adr.sim.recovery import _compare

    missed = replace(
        tremor_fit,
        estimates={
            **tremor_fit.estimates,
            "tremor_hz": replace(tremor_fit.estimates["tremor_hz"], value=0.0),
        },
    )
    r = _compare(PRESETS["tremor"], missed)
    assert not r.tremor_found
    assert "tremor_hz" not in r.errors
    assert _compare(PRESETS["tremor"], tremor_fit).tremor_found
