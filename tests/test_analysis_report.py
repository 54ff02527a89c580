"""The report: files, their agreement with the metrics, partial studies, the command, Chromium."""

from __future__ import annotations

import argparse
import base64
import csv
import json
import re
import shutil
import subprocess

import numpy as np
import pytest

from adr.analysis.report import analyze, tally_table_text
from adr.analysis.cli import add_command, main
from conftest import skip_without
from test_analysis_studydir import write_study

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def study_root(tmp_path_factory):
    root = tmp_path_factory.mktemp("studies")
    write_study(root / "a", participant="A")
    write_study(
        root / "b",
        participant="B",
        order=("ADR_s", "ADR"),
        seed=2,
        outcome=lambda phase, tid: tid % 3 != 0 if phase == "baseline" else tid % 4 != 0,
    )
    return root


@pytest.fixture(scope="module")
def report(study_root, tmp_path_factory):
    return analyze([study_root], tmp_path_factory.mktemp("report"))


def embedded_images(html_text):
    return re.findall(r'<img src="data:image/png;base64,([A-Za-z0-9+/=]+)"', html_text)


def test_writes_every_file(report):
    for path in (report.html, report.tallies_csv, report.per_target_csv, report.summary_json):
        assert path.is_file() and path.stat().st_size > 0
    assert report.problems == []


def test_tallies_csv_matches_the_analysis(report):
    rows = list(csv.DictReader(report.tallies_csv.open()))
    assert [(r["participant"], r["condition"]) for r in rows] == [
        ("A", "ADR"),
        ("A", "ADR_s"),
        ("B", "ADR"),
        ("B", "ADR_s"),
    ]
    for r in rows:
        pa = next(a for a in report.analyses if a.participant == r["participant"])
        t = pa.tallies[r["condition"]]
        assert [int(r[k]) for k in ("green", "blue", "red", "gray")] == [
            t.green,
            t.blue,
            t.red,
            t.gray,
        ]
        assert int(r["compared"]) == 125


def test_tallies_follow_the_hand_made_outcomes(report):
    # B: noADR reaches tid % 3 != 0, remapped tid % 4 != 0.
    b = next(a for a in report.analyses if a.participant == "B").tallies["ADR"]
    ids = np.arange(125)
    before, after = ids % 3 != 0, ids % 4 != 0
    assert b.green == int((after & ~before).sum()) and b.blue == int((after & before).sum())
    assert b.red == int((before & ~after).sum()) and b.gray == int((~before & ~after).sum())


def test_per_target_csv_has_a_row_per_condition_and_target(report):
    rows = list(csv.DictReader(report.per_target_csv.open()))
    assert len(rows) == 2 * 3 * 125
    colours = {r["colour_vs_noADR"] for r in rows if r["condition"] != "noADR"}
    assert colours == {"green", "blue", "red", "gray"}
    assert all(r["colour_vs_noADR"] == "" for r in rows if r["condition"] == "noADR")
    # Path change only where both reached.
    for r in rows:
        assert (r["path_change_vs_noADR"] != "") == (r["colour_vs_noADR"] == "blue")


def test_summary_states_the_test_and_its_numbers(report):
    s = json.loads(report.summary_json.read_text())
    pa = next(a for a in report.analyses if a.participant == "A")
    tests = s["participants"]["A"]["tests"]["ADR"]
    assert [t["test"] for t in tests] == [t.test for t in pa.tests if t.condition == "ADR"]
    assert len(tests) == 5  # McNemar, effort, two paired time tests, log-rank
    n = sum(len(p["tests"]["ADR"]) + len(p["tests"]["ADR_s"]) for p in s["participants"].values())
    assert (
        s["tests_in_report"] == n + len(s["group"])
        and str(n + len(s["group"])) in (s["multiple_comparisons"])
    )
    for t in tests:
        assert t["p"] <= t["p_holm"] <= 1.0
    assert s["participants"]["B"]["order"] == ["ADR_s", "ADR"]
    assert s["could_not_compute"] == []


def test_html_is_self_contained_with_every_figure_embedded(report):
    text = report.html.read_text()
    assert 'id="tally-table"' in text and "Holm" in text and 'id="summary"' in text
    images = embedded_images(text)
    assert len(images) == len(report.figures) == text.count("<img ")
    for data in images:
        assert base64.b64decode(data).startswith(PNG)
    # Opens offline: nothing is fetched from elsewhere.
    assert not re.search(r'(src|href)="(?!data:)', text)
    assert (report.out / "figures").is_dir()
    assert len(list((report.out / "figures").glob("*.png"))) == len(report.figures)


def test_each_participant_gets_its_figures(report):
    keys = {f.key for f in report.figures}
    for who in ("A", "B"):
        assert {
            f"{who}_targets",
            f"{who}_reach_profile",
            f"{who}_reach_hulls",
            f"{who}_displacement",
        } <= keys
        assert f"{who}_first_reach" in keys
    assert {"tallies", "time_to_first_reach"} <= keys


def test_tally_text_has_the_table_layout(report):
    text = tally_table_text(report.analyses)
    head = text.splitlines()[0].split()
    assert head[:6] == ["Participant", "Condition", "Green", "Blue", "Red", "Gray"]
    assert len(text.splitlines()) == 2 + 4 + 2  # header, rows, blank line, legend
    assert "Green: reached only with the remapping" in text


def test_parallel_jobs_give_the_same_tables(study_root, report, tmp_path):
    again = analyze([study_root], tmp_path / "r2", jobs=2, figures=False)
    assert again.tallies_csv.read_text() == report.tallies_csv.read_text()
    assert again.per_target_csv.read_text() == report.per_target_csv.read_text()


# --- partial and damaged studies -------------------------------------------------------------


def test_partial_study_reports_what_is_missing(tmp_path):
    d = write_study(
        tmp_path / "p",
        participant="P",
        with_ticks=False,
        phases={"training": "done", "baseline": "partial", "ADR": "pending", "ADR_s": "pending"},
        targets={"training": list(range(25)), "baseline": list(range(40))},
        with_map=False,
    )
    rep = analyze([d], tmp_path / "out")
    text = rep.html.read_text()
    section = text.split('id="could-not-compute"')[1].split("<h2")[0]
    for needed in (
        "phase ADR was not run",
        "phase ADR_s was not run",
        "map.npz: missing",
        "phase baseline is partial",
    ):
        assert needed in section
    assert 'id="tally-table"' in text and "not computed" in text
    summary = json.loads(rep.summary_json.read_text())
    assert summary["participants"]["P"]["tallies"] == {}
    assert len(summary["could_not_compute"]) == len(rep.problems)


def test_truncated_study_still_reports(tmp_path):
    d = write_study(tmp_path / "t", participant="T")
    for name in ("trials.csv", "ticks.csv"):
        data = (d / name).read_bytes()
        (d / name).write_bytes(data[: int(len(data) * 0.6)])
    (d / "session.json").write_text('{"participant": "T", "pha')
    rep = analyze([d], tmp_path / "out")
    messages = "\n".join(map(str, rep.problems))
    assert "trials.csv: line" in messages and "cut off" in messages
    assert "session.json: not valid JSON" in messages
    assert rep.analyses[0].tallies  # the trials that survived are still compared


def test_no_studies_at_all_still_writes_a_report(tmp_path):
    rep = analyze([tmp_path / "nothing"], tmp_path / "out")
    assert rep.analyses == []
    assert "does not exist" in rep.html.read_text()


def test_bad_outcome_is_refused(study_root, tmp_path):
    with pytest.raises(ValueError, match="outcome"):
        analyze([study_root], tmp_path / "out", outcome="held")


# --- the command ------------------------------------------------------------------------------


def test_command_adds_to_a_parser_and_prints_the_table(study_root, tmp_path, capsys):
    parser = argparse.ArgumentParser(prog="adr")
    add_command(parser.add_subparsers(dest="command"))
    args = parser.parse_args(
        ["analyze", str(study_root), "--out", str(tmp_path / "r"), "--no-figures"]
    )
    assert args.run(args) == 0
    out = capsys.readouterr().out
    assert "Participant" in out and "report.html" in out


def test_command_refuses_a_missing_folder_and_writes_no_report(tmp_path, capsys):
    assert main(["analyze", str(tmp_path / "missing"), "--out", str(tmp_path / "r")]) == 1
    err = capsys.readouterr().err
    assert err.startswith("adr analyze: error: ") and "missing: no such study folder" in err
    assert not (tmp_path / "r").exists()


def test_command_fails_softly_on_a_folder_without_studies(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    assert main(["analyze", str(tmp_path / "empty"), "--out", str(tmp_path / "r")]) == 1
    out = capsys.readouterr().out
    assert "report.html" in out and (tmp_path / "r" / "report.html").is_file()


# --- in a browser -----------------------------------------------------------------------------

_CHECK = """<script>
window.addEventListener('load', function () {
  var out = document.createElement('pre');
  out.id = 'img-check';
  out.textContent = JSON.stringify(Array.prototype.map.call(document.images, function (i) {
    return [i.complete, i.naturalWidth, i.naturalHeight];
  }));
  document.body.appendChild(out);
});
</script></body>"""


@pytest.fixture
def chromium():
    """The Chromium executable; without one the test skips (fails under ADR_REQUIRE_ENV)."""
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        skip_without("chromium is not installed; the report test renders the page with it")
    return exe


def test_report_renders_in_headless_chromium(report, tmp_path, chromium):
    page = tmp_path / "check.html"
    page.write_text(report.html.read_text().replace("</body>", _CHECK))
    done = subprocess.run(
        [
            chromium,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--hide-scrollbars",
            "--virtual-time-budget=10000",
            "--dump-dom",
            page.as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    dom = done.stdout
    found = re.search(r'<pre id="img-check">(.*?)</pre>', dom)
    assert found, f"the page did not load: {done.stderr[-2000:]}"
    images = json.loads(found.group(1))
    assert len(images) == len(report.figures)
    for complete, width, height in images:
        assert complete and width > 0 and height > 0
    assert 'id="tally-table"' in dom
    table = dom.split('id="tally-table"')[1].split("</table>")[0]
    assert table.count("<tr>") == 1 + 4  # header and one row per participant and condition


def test_map_warnings_open_the_participants_summary(tmp_path):
    # A baseline that only went as far as the targets (a raster over their square) and a
    # tremor-like omission: both are said in the report, not left for the reader to find.
    import adr
    from adr.mapfile import map_checksum
    from test_checks import _wander

    d = write_study(tmp_path / "s" / "w", participant="W")
    xyz, t = _wander(square=0.84)
    remap = adr.build_map(xyz, t, omit_unstable=False, resolution=40, z_bins=1)
    remap.save(d / "map.npz")
    session = json.loads((d / "session.json").read_text())
    session["map_checksum"] = map_checksum(remap)
    (d / "session.json").write_text(json.dumps(session))
    rep = analyze([d], tmp_path / "r", figures=False)
    (pa,) = rep.analyses
    assert any("square the task's targets span" in w for w in pa.warnings)
    text = rep.html.read_text()
    assert "Check the map first" in text and "square the task" in text
    assert json.loads(rep.summary_json.read_text())["participants"]["W"]["warnings"]
