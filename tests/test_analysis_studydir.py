"""Reading study folders: complete, partial, truncated and damaged ones.

``write_study`` makes a hand-made study folder in the task's layout (session.json, trials.csv,
ticks.csv, map.npz, profile.json); the other analysis tests use it too.
"""

from __future__ import annotations

import json
from pathlib import Path
from collections.abc import Callable

import numpy as np
import pytest

import adr
from adr.analysis.load import TICK_COLUMNS, TRIAL_COLUMNS, find_studies, load_study
from adr.mapfile import map_checksum

LEVELS = (-0.8, -0.4, 0.0, 0.4, 0.8)
PHASE_CONDITION = {"training": "noADR", "baseline": "noADR", "ADR": "ADR", "ADR_s": "ADR_s"}


def target_xyz(tid: int) -> tuple[float, float, float]:
    return LEVELS[tid % 5], LEVELS[(tid // 5) % 5], LEVELS[tid // 25]


def default_outcome(phase: str, tid: int) -> bool:
    """¬ADR misses the outer ring of x (|x| = 0.8); the remapped conditions miss target 0."""
    x = target_xyz(tid)[0]
    if phase in ("training", "baseline"):
        return abs(x) < 0.8
    return tid != 0


def synthetic_recording(seed: int = 0, n: int = 3000) -> tuple[np.ndarray, np.ndarray]:
    """A smooth wandering stick inside a limited, lopsided reach (radius 0.45 to 0.75)."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 60.0
    phase = np.cumsum(rng.normal(0, 0.05, n))
    radius = 0.6 + 0.15 * np.cos(phase) * np.abs(np.sin(0.37 * t))
    ang = 0.9 * t + 0.3 * np.sin(0.2 * t)
    xyz = np.column_stack([radius * np.cos(ang), radius * np.sin(ang), 0.5 * np.sin(0.13 * t)])
    return xyz, t


def write_study(
    folder: Path,
    participant: str = "S1",
    *,
    outcome: Callable[[str, int], bool] = default_outcome,
    phases: dict[str, str] | None = None,
    targets: dict[str, list[int]] | None = None,
    order: tuple[str, str] = ("ADR", "ADR_s"),
    with_map: bool = True,
    with_ticks: bool = True,
    seed: int = 0,
) -> Path:
    """Write a study folder; ``phases`` gives each phase's status, ``targets`` the targets run
    per phase (default: 25 training, all 125 in the others, for each phase marked run)."""
    folder.mkdir(parents=True, exist_ok=True)
    phases = phases or {"training": "done", "baseline": "done", "ADR": "done", "ADR_s": "done"}
    rng = np.random.default_rng(seed)
    if targets is None:
        targets = {
            p: (list(range(25)) if p == "training" else list(range(125)))
            for p, s in phases.items()
            if s != "pending"
        }
    run = [p for p in ("training", "baseline") + order if p in targets]

    remap = None
    xyz, tt = synthetic_recording(seed)
    if with_map:
        remap = adr.build_map(xyz, tt, resolution=40)
        remap.save(folder / "map.npz")
        (folder / "profile.json").write_text(json.dumps(remap.profile.to_dict()))

    session = {
        "software": adr.__version__,
        "participant": participant,
        "options": {"position_tol": 0.08, "size_tol": 0.1, "hold": 2.0, "timeout": 20.0},
        "seeds": {"targets": seed},
        "order": list(order),
        "map_checksum": map_checksum(remap) if remap is not None else None,
        "started": "2026-01-01T10:00:00+00:00",
        "ended": None,
        "phases": phases,
    }
    (folder / "session.json").write_text(json.dumps(session, indent=2))

    trial_lines = [",".join(TRIAL_COLUMNS)]
    tick_lines = [",".join(TICK_COLUMNS)]
    sample = 0
    for phase in run:
        cond = PHASE_CONDITION[phase]
        for k, tid in enumerate(targets[phase]):
            x, y, z = target_xyz(tid)
            ok = outcome(phase, tid)
            dist = float(np.sqrt(x * x + y * y + z * z))
            ttfr = 0.5 + dist + rng.uniform(0, 0.4) if ok else ""
            ttc = ttfr + 2.0 if ok else ""
            path = round(dist + 0.2 + rng.uniform(0, 0.1), 6)
            raw = round(path * (0.7 if cond != "noADR" else 1.0), 6)
            trial_lines.append(
                ",".join(
                    str(v)
                    for v in (
                        participant,
                        phase,
                        cond,
                        k,
                        tid,
                        x,
                        y,
                        z,
                        int(ok),
                        ttfr,
                        ttc,
                        path,
                        raw,
                        round(0.8 * path, 6),  # reach phase: most of the path
                        round(0.8 * raw, 6),
                    )
                )
            )
            if with_ticks:
                for j in range(30):
                    u = xyz[sample % len(xyz)]
                    sample += 1
                    tick_lines.append(
                        ",".join(
                            str(v)
                            for v in (
                                participant,
                                phase,
                                cond,
                                k,
                                tid,
                                x,
                                y,
                                z,
                                round(j / 60, 6),
                                *u.round(6),
                                *u.round(6),
                                "reaching",
                                0,
                            )
                        )
                    )
    (folder / "trials.csv").write_text("\n".join(trial_lines) + "\n")
    if with_ticks:
        (folder / "ticks.csv").write_text("\n".join(tick_lines) + "\n")
    return folder


def problems_text(study) -> str:
    return "\n".join(str(p) for p in study.problems)


# --- a complete study -----------------------------------------------------------------------


def test_fixture_writes_the_task_layout(tmp_path):
    d = write_study(tmp_path / "s1")
    assert (d / "trials.csv").read_text().splitlines()[0] == ",".join(TRIAL_COLUMNS)
    assert (d / "ticks.csv").read_text().splitlines()[0] == ",".join(TICK_COLUMNS)
    assert {p.name for p in d.iterdir()} >= {
        "session.json",
        "trials.csv",
        "ticks.csv",
        "map.npz",
        "profile.json",
    }


def test_complete_study_reads_without_problems(tmp_path):
    study = load_study(write_study(tmp_path / "s1", participant="P7"))
    assert study.problems == []
    assert study.participant == "P7"
    assert study.conditions() == ["noADR", "ADR", "ADR_s"]
    # Training is practice: not analysed.
    assert study.n_trials == 375
    assert set(study.trials["phase"].tolist()) == {"baseline", "ADR", "ADR_s"}
    assert study.remap is not None and study.profile is not None
    assert study.order == ["ADR", "ADR_s"]


def test_trial_values_are_read_as_written(tmp_path):
    d = write_study(tmp_path / "s1")
    study = load_study(d)
    line = (d / "trials.csv").read_text().splitlines()[26]  # first baseline row
    fields = line.split(",")
    assert study.trials["target_id"][0] == int(fields[4])
    assert study.trials["completed"][0] == (fields[8] == "1")
    assert study.trials["path_length"][0] == float(fields[11])
    assert np.isnan(study.trials["time_to_first_reach"][0]) == (fields[9] == "")


def test_baseline_samples_come_from_the_baseline_ticks(tmp_path):
    study = load_study(write_study(tmp_path / "s1"))
    xyz, t = study.baseline_samples()
    assert xyz.shape == (125 * 30, 3) and t.shape == (125 * 30,)
    assert np.all(np.abs(xyz) <= 1)


# --- what is missing or damaged -------------------------------------------------------------


def test_missing_session_is_reported_and_the_rest_is_read(tmp_path):
    d = write_study(tmp_path / "folder_name")
    (d / "session.json").unlink()
    study = load_study(d)
    assert "session.json: missing" in problems_text(study)
    assert study.participant == "S1"  # from trials.csv
    assert study.n_trials == 375


def test_damaged_session_names_line_and_column(tmp_path):
    d = write_study(tmp_path / "s1")
    text = (d / "session.json").read_text()
    (d / "session.json").write_text(text[: len(text) // 2])
    msg = problems_text(load_study(d))
    assert "session.json: not valid JSON at line" in msg and "cut off" in msg


def test_missing_trials_is_reported(tmp_path):
    d = write_study(tmp_path / "s1")
    (d / "trials.csv").unlink()
    study = load_study(d)
    msg = problems_text(study)
    assert "trials.csv: missing" in msg
    assert study.n_trials == 0
    for cond in ("noADR", "ADR", "ADR_s"):
        assert f"{cond}: phase" in msg


def test_cut_off_last_line_is_dropped_and_named(tmp_path):
    d = write_study(tmp_path / "s1")
    text = (d / "trials.csv").read_text()
    (d / "trials.csv").write_text(text[:-25])  # stops mid-row, without a line ending
    study = load_study(d)
    n_lines = len(text.splitlines())
    assert f"trials.csv: line {n_lines} is cut off" in problems_text(study)
    assert study.n_trials == 374


def test_bad_rows_are_skipped_and_named_with_line_and_column(tmp_path):
    d = write_study(tmp_path / "s1")
    lines = (d / "trials.csv").read_text().splitlines()
    f = lines[30].split(",")
    f[8] = "yes"
    lines[30] = ",".join(f)
    lines[40] = lines[40] + ",extra"
    (d / "trials.csv").write_text("\n".join(lines) + "\n")
    study = load_study(d)
    msg = problems_text(study)
    assert "2 row(s) could not be read" in msg
    assert "line 31: column completed: must be 0 or 1, got 'yes'" in msg
    assert "line 41: 16 fields, expected 15" in msg
    assert study.n_trials == 373


def test_wrong_header_is_reported(tmp_path):
    d = write_study(tmp_path / "s1")
    (d / "trials.csv").write_text("a,b,c\n1,2,3\n")
    msg = problems_text(load_study(d))
    assert "trials.csv: header lacks participant" in msg


def test_empty_trials_file_is_reported(tmp_path):
    d = write_study(tmp_path / "s1")
    (d / "trials.csv").write_text("")
    assert "trials.csv: empty" in problems_text(load_study(d))


def test_phase_not_run_and_partial_phase_are_reported(tmp_path):
    d = write_study(
        tmp_path / "s1",
        phases={"training": "done", "baseline": "done", "ADR": "partial", "ADR_s": "pending"},
        targets={"training": list(range(25)), "baseline": list(range(125)), "ADR": list(range(60))},
    )
    study = load_study(d)
    msg = problems_text(study)
    assert "ADR_s: phase ADR_s was not run (session.json: pending)" in msg
    assert "ADR: phase ADR is partial: 60 trials" in msg
    assert study.conditions() == ["noADR", "ADR"]


def test_damaged_map_falls_back_to_profile_json(tmp_path):
    d = write_study(tmp_path / "s1")
    data = (d / "map.npz").read_bytes()
    (d / "map.npz").write_bytes(data[: len(data) // 3])
    study = load_study(d)
    assert "map.npz: cannot be used" in problems_text(study)
    assert study.remap is None and study.profile is not None


def test_missing_map_and_profile_are_reported(tmp_path):
    d = write_study(tmp_path / "s1", with_map=False)
    msg = problems_text(load_study(d))
    assert "map.npz: missing" in msg and "profile.json: missing" in msg


def test_map_other_than_the_sessions_is_reported(tmp_path):
    d = write_study(tmp_path / "s1")
    other = adr.build_map(*synthetic_recording(seed=5), resolution=40)
    other.save(d / "map.npz")
    assert "checksum differs" in problems_text(load_study(d))


def test_missing_ticks_only_cost_the_samples(tmp_path):
    study = load_study(write_study(tmp_path / "s1", with_ticks=False))
    assert study.problems == []
    assert study.baseline_samples() is None
    assert "ticks.csv: missing" in problems_text(study)


# --- finding studies ------------------------------------------------------------------------


def test_a_folder_of_studies_counts_as_each_of_them(tmp_path):
    write_study(tmp_path / "sim" / "b", participant="B", with_map=False, with_ticks=False)
    write_study(tmp_path / "sim" / "a", participant="A", with_map=False, with_ticks=False)
    (tmp_path / "sim" / "notes").mkdir()
    found, problems = find_studies([tmp_path / "sim"])
    assert [p.name for p in found] == ["a", "b"]
    assert problems == []


def test_folders_without_studies_are_reported(tmp_path):
    (tmp_path / "empty").mkdir()
    found, problems = find_studies([tmp_path / "empty", tmp_path / "nowhere"])
    assert found == []
    text = "\n".join(map(str, problems))
    assert "no study here" in text and "does not exist" in text


@pytest.mark.parametrize(
    "name", ["session.json", "trials.csv", "ticks.csv", "map.npz", "profile.json"]
)
def test_any_file_cut_to_any_length_never_raises(tmp_path, name):
    d = write_study(tmp_path / "s1")
    data = (d / name).read_bytes()
    for cut in (0, 1, len(data) // 7, len(data) // 2, len(data) - 1):
        (d / name).write_bytes(data[:cut])
        study = load_study(d)
        study.baseline_samples()


def test_trials_without_reach_path_columns_are_read_and_say_what_is_lost(tmp_path):
    d = write_study(tmp_path / "old")
    lines = (d / "trials.csv").read_text().splitlines()
    old = [",".join(line.split(",")[:-2]) for line in lines]  # as an older adr wrote them
    (d / "trials.csv").write_text("\n".join(old) + "\n")
    study = load_study(d)
    assert study.n_trials == len(lines) - 1 - 25  # training rows are not analysed
    assert np.isnan(study.trials["raw_reach_path_length"]).all()
    assert "no reach-phase path columns" in problems_text(study)
