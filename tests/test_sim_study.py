"""Whole simulated studies: planning, parallel runs with progress, the demo, the commands."""

from __future__ import annotations

import pytest

from adr.analysis.load import load_study
from adr.sim.cli import main
from adr.sim import PRESETS, ParticipantParams
from adr.sim.population import draw_population
from adr.sim.study import DEMO_PRESETS, demo, plan, simulate
from adr.task.targets import CONDITION_ORDERS

TINY = {"targets": 3, "training_targets": 1, "timeout": 4.0}


def test_plan_names_seeds_and_folders(tmp_path):
    planned = plan(["full", "tremor", "full"], tmp_path, seed=10)
    assert [p.participant for p in planned] == ["full", "tremor", "full-2"]
    assert [p.seed for p in planned] == [10, 11, 12]
    assert planned[2].folder == tmp_path / "full-2"


@pytest.mark.parametrize("presets", [list(DEMO_PRESETS), list(PRESETS)])
def test_planned_orders_alternate_so_half_start_with_each(tmp_path, presets):
    orders = [p.order for p in plan(presets, tmp_path)]
    assert orders == [CONDITION_ORDERS[i % 2] for i in range(len(presets))]
    assert (
        abs(orders.count(CONDITION_ORDERS[0]) - orders.count(CONDITION_ORDERS[1]))
        == len(presets) % 2
    )


def test_plan_refuses_unknown_presets_naming_the_known_ones(tmp_path):
    with pytest.raises(ValueError, match="'athlete'.*choose from full"):
        plan(["full", "athlete"], tmp_path)
    with pytest.raises(ValueError, match="no participants"):
        plan([], tmp_path)


def test_bad_options_fail_before_anything_runs(tmp_path):
    with pytest.raises(ValueError, match="timeout"):
        simulate(["full"], tmp_path / "x", options={"timeout": -1.0})
    with pytest.raises(ValueError, match="participant"):
        simulate(["full"], tmp_path / "x", options={"participant": "me"})
    assert not (tmp_path / "x" / "full").exists()


def test_parallel_participants_each_run_the_whole_protocol(tmp_path):
    lines = []
    results = simulate(["full", "severe"], tmp_path, jobs=2, options=TINY, progress=lines.append)
    for r in results:
        assert r.error is None
        assert r.phases == {"training": "done", "baseline": "done", "ADR": "done", "ADR_s": "done"}
        study = load_study(r.planned.folder)
        assert study.remap is not None and study.n_trials == 9
        assert study.order == list(r.planned.order)
        assert study.session["order_rule"].startswith("alternating by position")
    assert [tuple(load_study(r.planned.folder).order) for r in results] == list(CONDITION_ORDERS)
    assert lines and "100%" in lines[-1] and "2/2 participants" in lines[-1]


def test_demo_simulates_the_seven_presets_and_reports(tmp_path):
    d = demo(tmp_path, jobs=2, options=TINY)
    assert [r.planned.preset for r in d.results] == list(DEMO_PRESETS)
    assert set(DEMO_PRESETS) == set(PRESETS)
    assert d.report.html.is_file()
    assert {pa.participant for pa in d.report.analyses} == set(DEMO_PRESETS)


def test_simulate_command(tmp_path, capsys):
    code = main(
        [
            "simulate",
            "--participants",
            "full",
            "--out",
            str(tmp_path),
            "--jobs",
            "1",
            "--targets",
            "2",
            "--training-targets",
            "1",
            "--timeout",
            "4",
        ]
    )
    assert code == 0
    out = capsys.readouterr().out
    assert "full" in out and "adr analyze" in out
    assert (tmp_path / "full" / "trials.csv").is_file()


def test_simulate_paper_mode_reaches_every_participants_map(tmp_path):
    import json

    from adr.task.conditions import PAPER_MAP_OPTIONS

    argv = ["simulate", "--participants", "full", "--out", str(tmp_path), "--jobs", "1"]
    assert main([*argv, "--targets", "2", "--training-targets", "1", "--paper"]) == 0
    session = json.loads((tmp_path / "full" / "session.json").read_text())
    assert session["options"]["map_options"] == PAPER_MAP_OPTIONS


def test_simulate_command_lists_presets_for_a_wrong_name(tmp_path, capsys):
    with pytest.raises(SystemExit):
        main(["simulate", "--participants", "nobody", "--out", str(tmp_path)])
    assert "choose from full" in capsys.readouterr().err


def test_population_is_drawn_the_same_for_the_same_seed_and_varies():
    a, b, c = draw_population(40, seed=3), draw_population(40, seed=3), draw_population(40, seed=4)
    assert a == b and a != c
    assert [p.name for p in a[:2]] == ["P001", "P002"]
    assert all(isinstance(p, ParticipantParams) for p in a)
    cover = [p.reach.coverage() for p in a]
    assert min(cover) < 0.85 < max(cover)  # limited and near-full reach both drawn
    assert 0 < sum(p.tremor_amplitude > 0 for p in a) < 40
    assert len({p.reaction_time for p in a}) == 40
    with pytest.raises(ValueError, match="whole number"):
        draw_population(0)


def test_simulate_population_command_runs_drawn_people_and_records_them(tmp_path, capsys):
    import json

    args = ["simulate", "--population", "2", "--seed", "5", "--out", str(tmp_path)]
    code = main(
        [*args, "--jobs", "2", "--targets", "2", "--training-targets", "1", "--timeout", "4"]
    )
    assert code == 0
    assert "P001" in capsys.readouterr().out
    for p in draw_population(2, seed=5):
        session = json.loads((tmp_path / p.name / "session.json").read_text())
        assert session["runs"][-1]["participant_params"]["reaction_time"] == p.reaction_time
        assert load_study(tmp_path / p.name).n_trials == 6  # 2 targets x 3 phases


def test_simulate_takes_presets_or_a_population_not_both(tmp_path, capsys):
    with pytest.raises(SystemExit):
        main(["simulate", "--population", "2", "--participants", "full", "--out", str(tmp_path)])
    assert "not allowed with" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["simulate", "--population", "0", "--out", str(tmp_path)])
    assert "whole number >= 1" in capsys.readouterr().err
