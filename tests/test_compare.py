"""`adr compare`: inputs of every kind, ordering by date, option differences, unreadable inputs,
and the block bootstrap on constructed recordings with a known change and with none."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

import adr
from adr.cli import main
from adr.compare import compare, read_visit
from adr.compare.stats import bootstrap, change, measures
from adr.directions import DIRECTIONS
from adr.recording import sidecar_path, write_recording, write_sidecar

RATE = 60.0


def limit_of(shrink: float = 1.0, centre_deg: float = 225.0, width_deg: float = 40.0):
    """A person's reach per direction; ``shrink`` scales it down around ``centre_deg``."""

    def limit(a):
        base = 0.6 + 0.12 * np.cos(a - 0.7) + 0.04 * np.cos(2 * a)
        d = np.angle(np.exp(1j * (a - np.radians(centre_deg))))
        w = np.exp(-0.5 * (d / np.radians(width_deg)) ** 2)
        return base * (1.0 - (1.0 - shrink) * w)

    return limit


def visit_recording(seed: int, limit, seconds: float = 90.0):
    """(xyz, t) of a calibration-like session: reaches out to the limit in random directions
    (with twist), held there, back to neutral; seeded."""
    rng = np.random.default_rng(seed)
    n = int(seconds * RATE)
    xyz = np.zeros((n, 3))
    pos, target, switch = np.zeros(3), np.zeros(3), 0
    for i in range(n):
        if i >= switch:
            if target[:2].any():
                target = np.zeros(3)
                switch = i + int(rng.uniform(0.3, 0.8) * RATE)
            else:
                a = rng.uniform(0, 2 * np.pi)
                r = min(1.0, rng.uniform(0.6, 1.5)) * float(limit(a))
                target = np.array([r * np.cos(a), r * np.sin(a), rng.uniform(-0.5, 0.6)])
                switch = i + int(rng.uniform(1.0, 2.0) * RATE)
        pos += 0.12 * (target - pos)
        r_xy = np.hypot(pos[0], pos[1])
        lim = float(limit(np.arctan2(pos[1], pos[0])))
        if r_xy > lim:
            pos[:2] *= lim / r_xy
        xyz[i] = pos + rng.normal(0.0, 3e-4, 3)
    return np.clip(xyz, -1.0, 1.0), np.arange(n) / RATE


def write_visit(folder, name, xyz, t, date):
    path = folder / name
    write_recording(path, xyz, t)
    write_sidecar(sidecar_path(path), {"date": date, "device": "test"})
    return path


@pytest.fixture(scope="module")
def same_person(tmp_path_factory):
    folder = tmp_path_factory.mktemp("visits")
    a = write_visit(folder, "a.csv", *visit_recording(1, limit_of()), "2026-12-01T10:00:00+00:00")
    b = write_visit(folder, "b.csv", *visit_recording(2, limit_of()), "2027-01-05T10:00:00+00:00")
    return folder, a, b


@pytest.fixture(scope="module")
def shrunk(tmp_path_factory):
    folder = tmp_path_factory.mktemp("shrunk")
    a = write_visit(folder, "a.csv", *visit_recording(3, limit_of()), "2026-12-01T10:00:00+00:00")
    b = write_visit(
        folder, "b.csv", *visit_recording(4, limit_of(0.75)), "2027-01-05T10:00:00+00:00"
    )
    return folder, a, b


def run(tmp_path, monkeypatch, capsys, *args):
    monkeypatch.chdir(tmp_path)
    code = main(["compare", *map(str, args)])
    out, err = capsys.readouterr()
    return code, out, err


# --------------------------------------------------------------------------------------------
# The bootstrap on constructed data


def test_a_known_loss_of_reach_to_the_lower_left_is_found_with_its_size(shrunk):
    _, a, b = shrunk
    result = compare([read_visit(a, {}), read_visit(b, {})], replicates=150, seed=1)
    (c,) = result["changes"]
    sector = c["changes"]["sector"]
    k = DIRECTIONS.index("lower left")
    est, lo, hi = sector["estimate"][0][k], sector["low"][0][k], sector["high"][0][k]
    # The reach there was scaled by 0.75 at the centre of the loss (less at its sides).
    assert -0.3 < est < -0.12
    assert hi < 0 and lo < est < hi
    flag = next(f for f in c["flags"] if "lower left" in f)
    assert flag.startswith("Reach toward the lower left fell by") and "since 2026-12-01" in flag
    assert (
        "CI" in flag
        and flag.endswith("rebuild the map")
        or any(f.endswith("rebuild the map") for f in c["flags"])
    )
    # Directions away from the loss did not change beyond noise.
    for name in ("right", "upper right", "forward"):
        j = DIRECTIONS.index(name)
        assert sector["low"][0][j] <= 0 <= sector["high"][0][j], name
        assert not any(f"toward the {name} " in f or f"reach {name} " in f for f in c["flags"])


def test_the_same_person_twice_shows_no_change_beyond_noise(same_person):
    _, a, b = same_person
    result = compare([read_visit(b, {}), read_visit(a, {})], replicates=150, seed=2)
    (c,) = result["changes"]
    assert c["flags"] == ["No change beyond noise since 2026-12-01"]


def test_the_false_alarm_rate_of_the_intervals_is_near_five_percent():
    # Pairs of visits of the same person: every 95 % interval of a change should miss zero in
    # about 5 % of pairs. Counted over the pooled coverage and the eight sectors' reach.
    limit = limit_of()
    misses = decisions = 0
    rng = np.random.default_rng(7)
    for k in range(24):
        a = visit_recording(100 + 2 * k, limit, seconds=60.0)
        b = visit_recording(101 + 2 * k, limit, seconds=60.0)
        ma, mb = measures(adr.bias_profile(*a)), measures(adr.bias_profile(*b))
        ba = bootstrap(*a, {}, replicates=50, rng=rng)
        bb = bootstrap(*b, {}, replicates=50, rng=rng)
        for key, idx in [("coverage", (0,))] + [("sector", (0, j)) for j in range(8)]:
            c = change(key, ma, mb, ba, bb)
            lo, hi = np.asarray(c.low)[idx], np.asarray(c.high)[idx]
            misses += not (lo <= 0.0 <= hi)
            decisions += 1
    rate = misses / decisions
    print(f"false-alarm rate {rate:.3f} over {decisions} intervals")
    assert 0.01 <= rate <= 0.10, rate


def test_a_visit_too_short_for_the_bootstrap_says_so(same_person, tmp_path):
    _, a, _ = same_person
    xyz, t = visit_recording(9, limit_of(), seconds=12.0)
    short = write_visit(tmp_path, "short.csv", xyz, t, "2027-02-01T10:00:00+00:00")
    result = compare([read_visit(a, {}), read_visit(short, {})], replicates=40)
    assert any("too short for the bootstrap" in n for n in result["notes"])
    assert result["changes"][0]["has_ci"] is False


# --------------------------------------------------------------------------------------------
# The command line: inputs, order, files


def test_compare_writes_html_and_json_in_date_order(same_person, tmp_path, monkeypatch, capsys):
    folder, a, b = same_person
    # Given newest first; compared oldest first.
    code, out, err = run(tmp_path, monkeypatch, capsys, b, a, "-o", "cmp", "--bootstrap", "40")
    assert code == 0, err
    got = json.loads((tmp_path / "cmp" / "compare.json").read_text())
    assert [v["date"][:10] for v in got["visits"]] == ["2026-12-01", "2027-01-05"]
    assert got["visits"][0]["date_source"] == "sidecar"
    assert len(got["visits"][0]["measures"]["reach"][0]) == 360
    assert len(got["visits"][0]["measures"]["reach"]) == 6  # pooled and 5 bins
    assert got["visits"][0]["inflection_frequency"]["share"]
    page = (tmp_path / "cmp" / "compare.html").read_text()
    assert page.count('class="visit"') == 2 and 'class="band"' in page
    assert "<script" not in page and "http" not in page.replace("http://www.w3.org/2000/svg", "")
    assert "2026-12-01" in out


def test_maps_built_with_different_options_say_which(same_person, tmp_path, monkeypatch, capsys):
    _, a, b = same_person
    monkeypatch.chdir(tmp_path)
    assert main(["build", str(a), "-o", "ma", "--resolution", "80"]) == 0
    assert main(["build", str(b), "-o", "mb", "--z-bins", "3"]) == 0
    capsys.readouterr()
    code, out, err = run(
        tmp_path, monkeypatch, capsys, "ma", "mb", "-o", "cmp", "--bootstrap", "40"
    )
    assert code == 0, err
    assert "different resolution" in out and "different z_bins" in out
    assert "changes only the map" in out and "changes the profile" in out
    got = json.loads((tmp_path / "cmp" / "compare.json").read_text())
    # The maps are dated by their recordings (build.json) and bootstrapped from them.
    assert [v["date"][:10] for v in got["visits"]] == ["2026-12-01", "2027-01-05"]
    assert got["changes"][0]["has_ci"]


def test_profiles_and_study_folders_are_inputs_too(same_person, tmp_path, monkeypatch, capsys):
    _, a, b = same_person
    monkeypatch.chdir(tmp_path)
    assert main(["build", str(a), "-o", "ma"]) == 0
    capsys.readouterr()
    v = read_visit(tmp_path / "ma" / "profile.json", {})
    assert v.kind == "profile" and v.date.startswith("2026-12-01")
    os.remove(tmp_path / "ma" / "build.json")
    v = read_visit(tmp_path / "ma" / "profile.json", {})
    assert v.date_source == "file time" and any("records no date" in n for n in v.notes)
    assert v.xyz is None


@pytest.mark.parametrize(
    "name, content, words",
    [
        ("broken.npz", b"PK\x03\x04 not a zip", "not a readable adr map file"),
        ("broken.json", b'{"mean": [0, 0', "line 1"),
        ("broken.csv", b"t,x,y,z\n0,0,0,0\n0.1,0,zz,0\n", "broken.csv: line 3"),
        ("notes.txt", b"hello", "bad header"),
    ],
)
def test_an_unreadable_input_is_named(
    same_person, tmp_path, monkeypatch, capsys, name, content, words
):
    _, a, _ = same_person
    (tmp_path / name).write_bytes(content)
    code, _, err = run(tmp_path, monkeypatch, capsys, a, name, "-o", "cmp")
    assert code != 0 and err.count("\n") == 1 and "Traceback" not in err
    assert name in err and words in err
    assert not (tmp_path / "cmp").exists()


def test_a_missing_input_is_named(same_person, tmp_path, monkeypatch, capsys):
    _, a, _ = same_person
    code, _, err = run(tmp_path, monkeypatch, capsys, a, "nowhere.csv")
    assert code != 0 and "nowhere.csv" in err and "no such file" in err


def test_one_input_is_not_a_comparison(same_person, tmp_path, monkeypatch, capsys):
    _, a, _ = same_person
    code, _, err = run(tmp_path, monkeypatch, capsys, a)
    assert code != 0 and "at least two" in err
