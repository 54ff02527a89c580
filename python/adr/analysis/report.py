"""The study report: ``report.html`` (self-contained), ``tallies.csv``, ``per_target.csv``,
``effort_by_twist.csv``, ``tests.csv``, ``summary.json`` and the figures as PNG files, from one or
more study directories.

:func:`analyze` is the whole job: find the studies, read them, compute the metrics and tests,
run the group tests and Holm's adjustment over every test (:func:`across_participants`), draw
the figures and write the files. The HTML opens with a plain-language summary per participant
(:func:`plain_summary`), generated from the numbers, then the tables for researchers. Whatever
could not be read or computed is listed in the report's "Could not compute" section and in
``summary.json``; nothing in a study's files makes it fail.
"""

from __future__ import annotations

import base64
import csv
import datetime as _dt
import html
import io
import json
import math
import os
import re
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from collections.abc import Callable, Iterable, Sequence

from adr.atomic import atomic_open
from adr.analysis import figures as fg
from adr.analysis.load import Problem, Study, find_studies, load_study
from adr.analysis import stats
from adr.analysis.metrics import (
    COLOURS,
    LEVELS,
    OUTCOMES,
    REFERENCE,
    REMAPPED,
    TEST_EFFORT,
    TEST_MCNEMAR,
    TEST_LOGRANK,
    TEST_TIME_T,
    TEST_TIME_WILCOXON,
    ParticipantAnalysis,
    StatTest,
    adjust,
    analyse_study,
    group_effects,
    target_levels,
)

__all__ = [
    "Figure",
    "Report",
    "analyze",
    "overview_figures",
    "participant_figures",
    "across_participants",
    "plain_summary",
    "summary_table_text",
    "tally_table_text",
    "write_report",
]

_LABEL = {"noADR": "¬ADR", "ADR": "ADR", "ADR_s": "ADR<sub>s</sub>"}
_TEXT_LABEL = {"noADR": "noADR", "ADR": "ADR", "ADR_s": "ADR_s"}


@dataclass(frozen=True)
class Figure:
    """A rendered figure: where it goes in the report, its caption and its PNG bytes."""

    key: str
    section: str
    caption: str
    png: bytes


@dataclass
class Report:
    """What :func:`analyze` wrote.

    Attributes:
        out: the report folder; ``html``, ``tallies_csv``, ``per_target_csv``, ``summary_json``
            the files in it (figures are in ``out/figures``).
        analyses: one per participant.
        problems: everything that could not be read or computed.
        figures: the figures in the report.
    """

    out: Path
    analyses: list[ParticipantAnalysis]
    problems: list[Problem]
    figures: list[Figure] = field(default_factory=list)
    group: list[StatTest] = field(default_factory=list)

    @property
    def html(self) -> Path:
        return self.out / "report.html"

    @property
    def tallies_csv(self) -> Path:
        return self.out / "tallies.csv"

    @property
    def per_target_csv(self) -> Path:
        return self.out / "per_target.csv"

    @property
    def summary_json(self) -> Path:
        return self.out / "summary.json"


def analyze(
    dirs: Iterable[str | os.PathLike[str]],
    out: str | os.PathLike[str],
    *,
    outcome: str = "completed",
    figures: bool = True,
    jobs: int = 1,
    progress: Callable[[str], None] | None = None,
) -> Report:
    """Analyse study directories and write the report into ``out`` (created if needed).

    Args:
        dirs: study directories, or folders whose subfolders are study directories.
        out: the report folder.
        outcome: what counts as reaching a target: "completed" (held for the whole hold time,
            the paper's target completion) or "reached" (a first entry within tolerance).
        figures: draw the figures (False writes only the tables, faster).
        jobs: participants analysed and drawn in parallel processes.
        progress: called with a short line per step.

    Raises:
        ValueError: a bad ``outcome`` or ``jobs``.
        OSError: ``out`` cannot be written.
    """
    if outcome not in OUTCOMES:
        raise ValueError(f"outcome must be one of {OUTCOMES}, got {outcome!r}")
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"jobs must be a whole number >= 1, got {jobs!r}")
    say = progress or (lambda text: None)
    paths, problems = find_studies(dirs)
    studies = [load_study(p) for p in paths]
    _unique_ids(studies)
    work = [(s, outcome, figures) for s in studies]
    if jobs > 1 and len(studies) > 1:
        with ProcessPoolExecutor(max_workers=min(jobs, len(studies))) as pool:
            done = []
            for result in pool.map(_participant, work):
                say(f"analysed {result[0].participant}")
                done.append(result)
    else:
        done = []
        for item in work:
            say(f"analysing {item[0].participant}")
            done.append(_participant(item))
    analyses = [pa for pa, _, _ in done]
    figs = [f for _, fs, _ in done for f in fs]
    drawing = [p for _, _, ps in done for p in ps]
    group, group_problems = across_participants(analyses)
    if figures:
        over, over_problems = overview_figures(analyses)
        figs = over + figs
        drawing += over_problems
    return write_report(
        analyses,
        problems + group_problems + drawing,
        out,
        figures=figs,
        group=group,
        progress=say,
    )


def across_participants(
    analyses: Sequence[ParticipantAnalysis],
) -> tuple[list[StatTest], list[Problem]]:
    """The group tests, then Holm over every test of the report (each participant's and the
    group's), set in place on each analysis; returns the adjusted group tests."""
    _, group, problems = group_effects(list(analyses))
    adjusted = adjust([t for pa in analyses for t in pa.tests] + group)
    k = 0
    for pa in analyses:
        pa.tests = adjusted[k : k + len(pa.tests)]
        k += len(pa.tests)
    return adjusted[k:], problems


def _participant(
    item: tuple[Study, str, bool],
) -> tuple[ParticipantAnalysis, list[Figure], list[Problem]]:
    study, outcome, draw = item
    pa = analyse_study(study, outcome=outcome)
    figs, problems = participant_figures(pa) if draw else ([], [])
    return pa, figs, problems


def _unique_ids(studies: Sequence[Any]) -> None:
    """Two folders of the same participant get the folder name added, so rows stay apart."""
    seen: dict[str, int] = {}
    for s in studies:
        seen[s.participant] = seen.get(s.participant, 0) + 1
    for s in studies:
        if seen[s.participant] > 1:
            s.participant = f"{s.participant} ({s.path.name})"


# --------------------------------------------------------------------------------------------
# Tables

#: What each tally colour means, as the terminal table's legend says it.
LEGEND = (
    "Green: reached only with the remapping; Blue: reached in both; Red: reached only "
    "without it (lost); Gray: reached in neither; Not compared: not shown in both. "
    "McNemar p: exact test of green against red (Holm-adjusted in brackets)."
)


def tally_table_text(analyses: Sequence[ParticipantAnalysis]) -> str:
    """The tallies as a plain-text table in the layout of the paper's Table I, with a legend
    and, per row, the exact McNemar p (Holm-adjusted when the report set it)."""
    head = (
        f"{'Participant':<14}{'Condition':<11}{'Green':>6}{'Blue':>6}{'Red':>6}{'Gray':>6}"
        f"{'Not compared':>14}  {'McNemar p':<18}"
    )
    lines = [head, "-" * len(head)]
    for pa in analyses:
        first = True
        for cond in REMAPPED:
            t = pa.tallies.get(cond)
            name = pa.participant if first else ""
            if t is None:
                lines.append(f"{name:<14}{cond:<11}{'(could not compute)':>38}")
            else:
                test = pa.test(cond, TEST_MCNEMAR)
                p = "" if test is None else _p_text(test)
                lines.append(
                    f"{name:<14}{cond:<11}{t.green:>6}{t.blue:>6}{t.red:>6}{t.gray:>6}"
                    f"{t.not_compared:>14}  {p:<18}"
                )
            first = False
    return "\n".join(lines + ["", LEGEND])


def _p_text(t: StatTest) -> str:
    adj = f" [{stats.fmt_p(t.p_holm)}]" if math.isfinite(t.p_holm) else ""
    return stats.fmt_p(t.p) + adj


def _pct(v: float) -> str:
    return "–" if not math.isfinite(v) else f"{v:+.0%}"


def summary_table_text(analyses: Sequence[ParticipantAnalysis]) -> str:
    """One line per participant and remapped condition: tallies, the paired time difference
    with its CI and n, and the raw reach path change with its CI and n."""
    head = (
        f"{'Participant':<14}{'Cond':<7}{'G':>4}{'B':>5}{'R':>4}{'Gy':>4}  "
        f"{'Δ time s, median [95% CI] (n)':<32}{'raw reach path [95% CI] (n)':<30}"
    )
    lines = [head, "-" * len(head)]
    for pa in analyses:
        for cond in REMAPPED:
            t = pa.tallies.get(cond)
            if t is None:
                continue
            pt = pa.times.get(cond)
            time = (
                "could not compute"
                if pt is None
                else f"{pt.difference.median:+.3f} [{pt.difference.low:+.3f}, "
                f"{pt.difference.high:+.3f}] ({pt.n})"
            )
            e = pa.efforts.get(cond)
            eff = (
                "could not compute"
                if e is None
                else f"{_pct(e.raw.median)} [{_pct(e.raw.low)}, {_pct(e.raw.high)}] ({e.n})"
            )
            lines.append(
                f"{pa.participant:<14}{cond:<7}{t.green:>4}{t.blue:>5}{t.red:>4}{t.gray:>4}  "
                f"{time:<32}{eff:<30}"
            )
    return "\n".join(lines)


def _num(v: float | int | None) -> Any:
    """A JSON/CSV-safe number: NaN and None become None."""
    if v is None:
        return None
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def _csv_value(v: Any) -> str:
    v = _num(v)
    if v is None:
        return ""
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def _write_csv(path: Path, header: Sequence[str], rows: Iterable[Sequence[Any]]) -> None:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for r in rows:
        w.writerow([_csv_value(v) for v in r])
    _write_text(path, buf.getvalue())


def _write_text(path: Path, text: str) -> None:
    with atomic_open(path, "w", encoding="utf-8") as f:
        f.write(text)


def _tally_rows(analyses: Sequence[ParticipantAnalysis]) -> list[list[Any]]:
    rows = []
    for pa in analyses:
        for c in REMAPPED:
            t = pa.tallies.get(c)
            if t is None:
                continue
            test = pa.test(c, TEST_MCNEMAR)
            rows.append(
                [
                    pa.participant,
                    c,
                    t.green,
                    t.blue,
                    t.red,
                    t.gray,
                    t.compared,
                    t.not_compared,
                    None if test is None else test.p,
                    None if test is None else test.p_holm,
                ]
            )
    return rows


def _per_target_rows(analyses: Sequence[ParticipantAnalysis]) -> list[list[Any]]:
    rows = []
    for pa in analyses:
        for cond in (REFERENCE,) + REMAPPED:
            results = pa.targets.get(cond, {})
            cmps = {c.target_id: c for c in pa.comparisons.get(cond, [])}
            for tid in sorted(results):
                r = results[tid]
                ix, iy, iz = target_levels(tid)
                c = cmps.get(tid)
                rows.append(
                    [
                        pa.participant,
                        cond,
                        tid,
                        LEVELS[ix],
                        LEVELS[iy],
                        LEVELS[iz],
                        r.n_trials,
                        r.success,
                        r.time_to_first_reach,
                        r.raw_reach_path_length,
                        r.reach_path_length,
                        r.path_length,
                        r.raw_path_length,
                        c.colour if c else "",
                        c.raw_reach_relative if c else None,
                        c.reach_relative if c else None,
                        c.path_change if c else None,
                        c.raw_path_change if c else None,
                    ]
                )
    return rows


_PER_TARGET_HEADER = (
    "participant",
    "condition",
    "target_id",
    "target_x",
    "target_y",
    "target_z",
    "n_trials",
    "success",
    "time_to_first_reach",
    "raw_reach_path_length",
    "reach_path_length",
    "path_length",
    "raw_path_length",
    "colour_vs_noADR",
    "raw_reach_path_relative_change_vs_noADR",
    "reach_path_relative_change_vs_noADR",
    "path_change_vs_noADR",
    "raw_path_change_vs_noADR",
)
_TALLY_HEADER = (
    "participant",
    "condition",
    "green",
    "blue",
    "red",
    "gray",
    "compared",
    "not_compared",
    "mcnemar_p",
    "mcnemar_p_holm",
)
_TEST_HEADER = ("participant", "condition", "measure", "test", "statistic", "n", "p", "p_holm")
_TWIST_HEADER = (
    "participant",
    "condition",
    "twist",
    "n_targets_reached_in_both",
    "raw_reach_path_median_relative_change",
    "reach_path_median_relative_change",
)


def _twist_rows(analyses: Sequence[ParticipantAnalysis]) -> list[list[Any]]:
    return [
        [pa.participant, c, LEVELS[k], n, raw, dlv]
        for pa in analyses
        for c, e in pa.efforts.items()
        for k, (n, raw, dlv) in enumerate(e.by_twist)
    ]


def _ci(ci: stats.MedianCI | None) -> Any:
    if ci is None:
        return None
    return {"median": ci.median, "ci_low": ci.low, "ci_high": ci.high, "n": ci.n}


def _test_json(t: StatTest) -> dict[str, Any]:
    return {
        "measure": t.measure,
        "test": t.test,
        "statistic": _num(t.statistic),
        "n": t.n,
        "p": _num(t.p),
        "p_holm": _num(t.p_holm),
    }


def _summary(
    analyses: Sequence[ParticipantAnalysis],
    problems: Sequence[Problem],
    outcome: str,
    group: Sequence[StatTest],
    n_tests: int,
) -> dict[str, Any]:
    import adr

    people = {}
    for pa in analyses:
        s = pa.study
        prof = s.profile
        people[pa.participant] = {
            "folder": s.path.name,
            "order": s.order,
            "order_rule": (s.session or {}).get("order_rule"),
            "phases": (s.session or {}).get("phases"),
            "conditions": s.conditions(),
            "trials": s.n_trials,
            "summary": [plain_summary(pa, c) for c in REMAPPED if c in pa.tallies],
            "warnings": pa.warnings,
            "profile": None
            if prof is None
            else {
                "coverage": float(prof.coverage),
                "z_reach": [float(v) for v in prof.z_reach],
                "n_kept": int(prof.n_kept),
                "n_samples": int(prof.n_samples),
            },
            "tallies": {
                c: {k: getattr(t, k) for k in COLOURS + ("compared", "not_compared")}
                for c, t in pa.tallies.items()
            },
            "effort": {
                c: {
                    "n": e.n,
                    "raw_reach_path_relative_change": _ci(e.raw),
                    "delivered_reach_path_relative_change": _ci(e.delivered),
                    "raw_reach_path_difference": _ci(e.raw_difference),
                    "by_twist": [
                        {"twist": LEVELS[k], "n": n, "raw": _num(r), "delivered": _num(d)}
                        for k, (n, r, d) in enumerate(e.by_twist)
                    ],
                }
                for c, e in pa.efforts.items()
            },
            "time_to_first_reach": {
                c: {
                    "paired_difference_s": _ci(t.difference),
                    "median_noADR_s": t.median_reference,
                    f"median_{c}_s": t.median_condition,
                }
                for c, t in pa.times.items()
            },
            "censored_time": {
                c: {
                    "targets": k.n,
                    "limit_s": k.limit,
                    "reached_noADR": k.reached_reference,
                    f"reached_{c}": k.reached_condition,
                }
                for c, k in pa.censored.items()
            },
            "tests": {c: [_test_json(t) for t in pa.tests if t.condition == c] for c in REMAPPED},
        }
    return {
        "software": f"adr {adr.__version__}",
        "created": _dt.datetime.now(_dt.UTC).astimezone().isoformat(timespec="seconds"),
        "outcome": outcome,
        "tests_in_report": n_tests,
        "multiple_comparisons": f"Holm over all {n_tests} tests of this report",
        "participants": people,
        "group": [dict(_test_json(t), condition=t.condition) for t in group],
        "could_not_compute": [
            {"where": p.where, "what": p.what, "message": p.message} for p in problems
        ],
    }


# --------------------------------------------------------------------------------------------
# The plain-language summary


def _where(cmps: Sequence[Any], colour: str) -> str:
    """Where targets of one colour are, in words (corners, twist levels)."""
    ids = [c.target_id for c in cmps if c.colour == colour]
    if not ids:
        return ""
    lv = [target_levels(t) for t in ids]
    corners = sum(1 for ix, iy, _ in lv if ix in (0, 4) and iy in (0, 4))
    twists: dict[float, int] = {}
    for _, _, iz in lv:
        twists[LEVELS[iz]] = twists.get(LEVELS[iz], 0) + 1
    common = sorted(z for z, n in twists.items() if n >= max(1, len(ids) / 4))
    parts = []
    if corners:
        parts.append(f"{corners} {'corner' if corners == 1 else 'corners'}")
    if common and len(common) < len(LEVELS):
        parts.append("mostly at twist " + " and ".join(f"{z:+g}" for z in common))
    return f" ({', '.join(parts)})" if parts else ""


def _significance(t: StatTest | None) -> str:
    if t is None or not math.isfinite(t.p_holm):
        return ""
    clear = "statistically clear" if t.p_holm < 0.05 else "not statistically clear"
    return f"; {clear}, adjusted p = {stats.fmt_p(t.p_holm)}"


def plain_summary(pa: ParticipantAnalysis, cond: str) -> str:
    """One paragraph for a clinician, generated from the numbers of one condition."""
    name = {"ADR": "the map", "ADR_s": "the smoothed map"}[cond]
    who = pa.participant
    t = pa.tallies.get(cond)
    if t is None:
        return f"With {name}: could not compare {who} with ¬ADR (see 'Could not compute')."
    if t.green or t.red:
        gained = (
            f"reached {t.green} more {'target' if t.green == 1 else 'targets'}"
            f"{_where(pa.comparisons[cond], 'green')}"
            if t.green
            else "reached no new target"
        )
        lost = f"lost {t.red}{_where(pa.comparisons[cond], 'red')}" if t.red else "lost none"
        reach = f"{gained} and {lost}{_significance(pa.test(cond, TEST_MCNEMAR))}"
    else:
        reach = "reached the same targets as without it"
    sentences = [f"With {name}, {who} {reach}."]
    e = pa.efforts.get(cond)
    if e is not None:
        r = e.raw
        more = "less" if r.median < 0 else "more"
        sentences.append(
            f"Reaching the {e.n} targets reached both ways took {more} stick movement "
            f"({_pct(r.median)}, 95 % CI {_pct(r.low)} to {_pct(r.high)}"
            f"{_significance(pa.test(cond, TEST_EFFORT))})."
        )
    pt = pa.times.get(cond)
    if pt is not None:
        d = pt.difference
        speed = "sooner" if d.median < 0 else "later" if d.median > 0 else "no sooner"
        sentences.append(
            f"The dot first reached each target {abs(d.median):.2f} s {speed} (median over "
            f"{pt.n} targets, 95 % CI {d.low:+.2f} to {d.high:+.2f} s"
            f"{_significance(pa.test(cond, TEST_TIME_WILCOXON))})."
        )
    k = pa.censored.get(cond)
    if k is not None and k.reached_condition != k.reached_reference:
        sentences.append(
            f"Counting every target, {k.reached_condition} of {k.n} were entered within the "
            f"{k.limit:g} s limit, against {k.reached_reference} without remapping."
        )
    return " ".join(sentences)


# --------------------------------------------------------------------------------------------
# Figures


def _draw(
    key: str,
    section: str,
    caption: str,
    make: Callable[[], Any],
    figures: list[Figure],
    problems: list[Problem],
    who: str,
) -> None:
    try:
        fig = make()
    except Exception as e:  # one figure that cannot be drawn must not cost the report
        problems.append(Problem(who, f"figure {caption!r}", f"could not be drawn ({e})"))
        return
    if fig is not None:
        figures.append(Figure(key, section, caption, fg.png(fig)))


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_") or "participant"


def overview_figures(
    analyses: Sequence[ParticipantAnalysis],
) -> tuple[list[Figure], list[Problem]]:
    """The figures across participants (tallies, time to first reach)."""
    figs: list[Figure] = []
    problems: list[Problem] = []
    _draw(
        "tallies",
        "overview",
        "Effect of remapping on reaching: tally per participant",
        lambda: fg.tally_figure(analyses),
        figs,
        problems,
        "all participants",
    )
    _draw(
        "time_to_first_reach",
        "overview",
        "Time to first reach: median paired difference per participant with its 95 % CI",
        lambda: fg.time_figure(analyses),
        figs,
        problems,
        "all participants",
    )
    return figs, problems


def participant_figures(pa: ParticipantAnalysis) -> tuple[list[Figure], list[Problem]]:
    """One participant's figures; the samples for the reach figure are read here."""
    figs: list[Figure] = []
    problems: list[Problem] = []
    who = pa.participant
    slug = _slug(who)
    _draw(
        f"{slug}_targets",
        who,
        "Per-target effect of remapping and reach path change",
        lambda: fg.target_effects_figure(pa),
        figs,
        problems,
        who,
    )
    _draw(
        f"{slug}_first_reach",
        who,
        "Time to first reach per condition (Kaplan–Meier; unreached censored at the limit)",
        lambda: fg.survival_figure(pa),
        figs,
        problems,
        who,
    )
    prof = pa.study.profile
    if prof is not None:
        _draw(
            f"{slug}_reach_profile",
            who,
            "Polar reach profile against the gate",
            lambda: fg.reach_profile_figure(prof, who),
            figs,
            problems,
            who,
        )
    remap = pa.study.remap
    if remap is not None:
        samples = pa.study.baseline_samples()
        xyz = None if samples is None else samples[0]
        _draw(
            f"{slug}_reach_hulls",
            who,
            "Reach hulls with the map's level sets and rays",
            lambda: fg.reach_hulls_figure(remap, xyz, who),
            figs,
            problems,
            who,
        )
        _draw(
            f"{slug}_displacement",
            who,
            "How the map moves points",
            lambda: fg.displacement_figure(remap, who),
            figs,
            problems,
            who,
        )
    return figs, problems


# --------------------------------------------------------------------------------------------
# HTML

_CSS = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1100px; color: #222;
       padding: 0 1em; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; margin-top: 2em; border-bottom: 1px solid #ddd; }
h3 { font-size: 1.05em; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 3px 8px; text-align: right; }
th { background: #f3f3f3; } td.l, th.l { text-align: left; }
td.green { color: #2ca02c; } td.blue { color: #1f77b4; } td.red { color: #d62728; }
td.gray { color: #777; }
.problems li { margin: 0.2em 0; } .none { color: #2a7a2a; }
figure { margin: 1em 0; } figcaption { font-size: 0.85em; color: #555; }
img { max-width: 100%; height: auto; }
.note { font-size: 0.85em; color: #555; }
.warn { color: #8a4b00; }
"""


def _html_tally(analyses: Sequence[ParticipantAnalysis]) -> str:
    rows = []
    for pa in analyses:
        for i, cond in enumerate(REMAPPED):
            name = (
                f'<td class="l" rowspan="{len(REMAPPED)}">{html.escape(pa.participant)}</td>'
                if i == 0
                else ""
            )
            t = pa.tallies.get(cond)
            if t is None:
                cells = '<td colspan="5" class="l">not computed (see below)</td>'
            else:
                cells = (
                    f'<td class="green">{t.green}</td><td class="blue">{t.blue}</td>'
                    f'<td class="red">{t.red}</td><td class="gray">{t.gray}</td>'
                    f"<td>{t.not_compared}</td>"
                )
            rows.append(f'<tr>{name}<td class="l">{_LABEL[cond]}</td>{cells}</tr>')
    return (
        '<table id="tally-table"><thead><tr><th class="l">Participant</th>'
        '<th class="l">Condition</th><th>Green</th><th>Blue</th><th>Red</th><th>Gray</th>'
        "<th>Not compared</th></tr></thead><tbody>" + "".join(rows) + "</tbody></table>"
    )


def _ci_text(ci: stats.MedianCI | None, pct: bool = False, digits: int = 3) -> str:
    if ci is None:
        return "–"
    f = _pct if pct else (lambda v: f"{v:+.{digits}f}")
    return f"{f(ci.median)} [{f(ci.low)}, {f(ci.high)}]"


def _p_cells(t: StatTest | None) -> str:
    if t is None:
        return '<td colspan="2" class="l">could not compute (see above)</td>'
    return f"<td>{stats.fmt_p(t.p)}</td><td>{stats.fmt_p(t.p_holm)}</td>"


def _html_times(analyses: Sequence[ParticipantAnalysis]) -> str:
    rows = []
    for pa in analyses:
        for cond in REMAPPED:
            pt = pa.times.get(cond)
            k = pa.censored.get(cond)
            if pt is None and k is None:
                continue
            paired = (
                '<td colspan="4" class="l">could not compute (see above)</td>'
                if pt is None
                else f"<td>{pt.n}</td><td>{pt.median_reference:.2f}</td>"
                f"<td>{pt.median_condition:.2f}</td><td>{_ci_text(pt.difference)}</td>"
            )
            cens = (
                "<td>–</td>"
                if k is None
                else f"<td>{k.reached_reference} / {k.reached_condition} of {k.n}</td>"
            )
            rows.append(
                f'<tr><td class="l">{html.escape(pa.participant)}</td>'
                f'<td class="l">{_LABEL[cond]}</td>{paired}'
                f"{_p_cells(pa.test(cond, TEST_TIME_WILCOXON))}"
                f"{_p_cells(pa.test(cond, TEST_TIME_T))}{cens}"
                f"{_p_cells(pa.test(cond, TEST_LOGRANK))}</tr>"
            )
    if not rows:
        return "<p>No time to first reach could be compared.</p>"
    return (
        '<table id="time-table"><thead><tr><th class="l" rowspan="2">Participant</th>'
        '<th class="l" rowspan="2">Condition</th><th colspan="4">targets reached in both</th>'
        '<th colspan="2">Wilcoxon</th><th colspan="2">paired t, log time</th>'
        '<th>censored</th><th colspan="2">log-rank</th></tr><tr><th>n</th>'
        "<th>median ¬ADR (s)</th><th>median (s)</th><th>Δ median [95% CI] (s)</th>"
        "<th>p</th><th>p Holm</th><th>p</th><th>p Holm</th><th>reached ¬ADR / remapped</th>"
        "<th>p</th><th>p Holm</th></tr></thead><tbody>" + "".join(rows) + "</tbody></table>"
    )


def _html_effort(analyses: Sequence[ParticipantAnalysis]) -> str:
    rows = []
    twist_rows = []
    for pa in analyses:
        for cond in REMAPPED:
            e = pa.efforts.get(cond)
            if e is None:
                continue
            rows.append(
                f'<tr><td class="l">{html.escape(pa.participant)}</td>'
                f'<td class="l">{_LABEL[cond]}</td><td>{e.n}</td>'
                f"<td>{_ci_text(e.raw, pct=True)}</td>"
                f"{_p_cells(pa.test(cond, TEST_EFFORT))}"
                f"<td>{_ci_text(e.raw_difference)}</td><td>{_ci_text(e.delivered, pct=True)}</td>"
                "</tr>"
            )
            cells = "".join(f"<td>{_pct(r)} / {_pct(d)} ({n})</td>" for n, r, d in e.by_twist)
            twist_rows.append(
                f'<tr><td class="l">{html.escape(pa.participant)}</td>'
                f'<td class="l">{_LABEL[cond]}</td>{cells}</tr>'
            )
    if not rows:
        return "<p>No target was reached in both ¬ADR and a remapped condition.</p>"
    twist_head = "".join(f"<th>twist {v:+g}</th>" for v in LEVELS)
    return (
        '<table id="effort-table"><thead><tr><th class="l">Participant</th><th class="l">'
        "Condition</th><th>targets</th><th>raw reach path, median change [95% CI]</th>"
        "<th>p (Wilcoxon)</th><th>p Holm</th><th>raw reach path Δ [95% CI] (units)</th>"
        "<th>delivered reach path, median change [95% CI] (secondary)</th></tr></thead>"
        "<tbody>" + "".join(rows) + "</tbody></table>"
        "<p>Per twist level (the paper's hulls; ±0.8 the extreme ones): median change of the "
        "raw / delivered reach path (targets).</p>"
        '<table id="effort-twist-table"><thead><tr><th class="l">Participant</th>'
        f'<th class="l">Condition</th>{twist_head}</tr></thead><tbody>'
        + "".join(twist_rows)
        + "</tbody></table>"
    )


def _html_group(group: Sequence[StatTest], analyses: Sequence[ParticipantAnalysis]) -> str:
    rows = []
    for cond in REMAPPED:
        for measure, label in (("time", "Δ time to first reach"), ("effort", "raw reach path")):
            t = next((g for g in group if g.condition == cond and g.measure == measure), None)
            values = []
            for pa in analyses:
                ci = (
                    pa.times[cond].difference
                    if measure == "time" and cond in pa.times
                    else pa.efforts[cond].raw
                    if measure == "effort" and cond in pa.efforts
                    else None
                )
                if ci is not None:
                    values.append(
                        f"{html.escape(pa.participant)} {_ci_text(ci, pct=measure == 'effort')}"
                    )
            if not values:
                continue
            p = (
                '<td colspan="3" class="l">could not compute (see above)</td>'
                if t is None
                else f"<td>{t.n}</td><td>{stats.fmt_p(t.p)}</td><td>{stats.fmt_p(t.p_holm)}</td>"
            )
            rows.append(
                f'<tr><td class="l">{_LABEL[cond]}</td><td class="l">{label}</td>'
                f'<td class="l">{"<br>".join(values)}</td>{p}</tr>'
            )
    if not rows:
        return "<p>No effect could be compared across participants.</p>"
    return (
        '<table id="group-table"><thead><tr><th class="l">Condition</th><th class="l">Measure'
        '</th><th class="l">each participant: median [95% CI]</th><th>participants</th>'
        "<th>p (Wilcoxon)</th><th>p Holm</th></tr></thead><tbody>"
        + "".join(rows)
        + "</tbody></table>"
    )


def _html_tests(analyses: Sequence[ParticipantAnalysis], group: Sequence[StatTest]) -> str:
    rows = [
        f'<tr><td class="l">{html.escape(t.participant)}</td><td class="l">{_LABEL[t.condition]}'
        f'</td><td class="l">{html.escape(t.test)}</td><td>{t.n}</td><td>{t.statistic:.3g}</td>'
        f"<td>{stats.fmt_p(t.p)}</td><td>{stats.fmt_p(t.p_holm)}</td></tr>"
        for t in [t for pa in analyses for t in pa.tests] + list(group)
    ]
    return (
        '<table id="tests-table"><thead><tr><th class="l">Participant</th><th class="l">'
        'Condition</th><th class="l">Test</th><th>n</th><th>statistic</th><th>p</th>'
        "<th>p Holm</th></tr></thead><tbody>" + "".join(rows) + "</tbody></table>"
    )


def _html_figure(f: Figure) -> str:
    data = base64.b64encode(f.png).decode("ascii")
    cap = html.escape(f.caption)
    return (
        f'<figure id="fig-{html.escape(f.key)}"><img src="data:image/png;base64,{data}" '
        f'alt="{cap}"><figcaption>{cap}</figcaption></figure>'
    )


def _html_problems(problems: Sequence[Problem]) -> str:
    if not problems:
        return '<p class="none">Everything was computed.</p>'
    items = "".join(
        f"<li><b>{html.escape(p.where)}</b> — {html.escape(p.what)}: {html.escape(p.message)}</li>"
        for p in problems
    )
    return f'<ul class="problems">{items}</ul>'


def _html(
    analyses: Sequence[ParticipantAnalysis],
    problems: Sequence[Problem],
    figures: Sequence[Figure],
    outcome: str,
    group: Sequence[StatTest] = (),
) -> str:
    import adr

    created = _dt.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M")
    fig_of: dict[str, list[Figure]] = {}
    for f in figures:
        fig_of.setdefault(f.section, []).append(f)
    reached = (
        "completed: the dot held on the target for the whole hold time"
        if outcome == "completed"
        else "reached: the dot entered the target's tolerance at least once"
    )
    n_tests = sum(len(pa.tests) for pa in analyses) + len(group)
    summaries = []
    people = []
    for pa in analyses:
        s = pa.study
        lines = "".join(
            f"<p>{html.escape(plain_summary(pa, c))}</p>" for c in REMAPPED if c in s.conditions()
        )
        if pa.warnings:
            lines += (
                '<p class="warn"><b>Check the map first:</b></p><ul class="warn">'
                + "".join(f"<li>{html.escape(w)}</li>" for w in pa.warnings)
                + "</ul>"
            )
        summaries.append(
            f'<div class="who"><h3>{html.escape(pa.participant)}</h3>'
            f"{lines or '<p>No remapped condition was run.</p>'}</div>"
        )
        facts = [f"{s.n_trials} trials from folder <code>{html.escape(s.path.name)}</code>"]
        if s.order:
            rule = (s.session or {}).get("order_rule")
            facts.append(
                "remapped order "
                + " then ".join(_LABEL.get(c, html.escape(str(c))) for c in s.order)
                + (f" ({html.escape(str(rule))})" if rule else "")
            )
        if s.profile is not None:
            model = s.profile.reach_model
            facts.append(f"reach model {html.escape(model)}, coverage {s.profile.coverage:.0%}")
            if model != "hull":
                convex = float(s.profile.convex_reach.mean())
                facts.append(
                    f"mean reach ratio {float(s.profile.reach.mean()):.2f} "
                    f"(convex hull {convex:.2f})"
                )
        body = "".join(_html_figure(f) for f in fig_of.get(pa.participant, []))
        people.append(
            f'<h3>{html.escape(pa.participant)}</h3><p class="note">{"; ".join(facts)}.</p>{body}'
        )
    overview = "".join(_html_figure(f) for f in fig_of.get("overview", []))
    names = ", ".join(html.escape(pa.participant) for pa in analyses) or "none"
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>adr study report</title><style>{_CSS}</style></head>
<body>
<h1>Study report</h1>
<p class="note">adr {html.escape(adr.__version__)}, {created}. Participants: {names}.</p>

<h2 id="summary">In short</h2>
<p class="note">Each remapped condition against the same person without remapping (¬ADR), on
the same targets. "Stick movement" is the length of the stick's own path until the dot first
reached the target; "faster" compares the time until then, target by target. CIs are 95 %
bootstrap intervals; "statistically clear" means a Holm-adjusted p below 0.05 over all
{n_tests} tests of this report.</p>
{"".join(summaries)}

<h2 id="could-not-compute">Could not compute</h2>
{_html_problems(problems)}

<h2>Target completion</h2>
<p>Each target under ADR and ADR<sub>s</sub> against ¬ADR: <b>green</b> reached only with the
remapping, <b>blue</b> with both, <b>red</b> only without, <b>gray</b> with neither. A target
counts as reached when {reached}. "Not compared": targets not presented in both conditions.
McNemar: the exact test of green against red (the targets whose outcome changed).</p>
{_html_tally(analyses)}

<h2>Effort: stick movement while reaching</h2>
<p>For targets reached in both ¬ADR and the remapped condition (blue): the path of the raw
stick (primary) and of the delivered command (secondary) from the trial's start to the dot's
first entry within tolerance, in control units. The hold that follows is left out (the map's
gain magnifies every tremor of a hold). Change: per-target remapped / ¬ADR − 1, median with a
bootstrap 95 % CI; the test is a Wilcoxon signed-rank test of the raw differences.</p>
{_html_effort(analyses)}

<h2>Time to first reach</h2>
<p>Seconds from the trial's start to the dot's first entry within tolerance. Paired by target
over the targets reached in both conditions: median of the differences (remapped − ¬ADR; &lt; 0
is faster with the remapping) with a bootstrap 95 % CI, a Wilcoxon signed-rank test of the
differences and a paired t-test on log(time + 1/60 s). Censored: every target shown in both
conditions, one not reached counted as censored at the time limit; Kaplan–Meier curves in the
figures and a log-rank test stratified by target.</p>
{_html_times(analyses)}

<h2>Across participants</h2>
<p>Each participant's median effect with its CI, and a Wilcoxon signed-rank test of the
participants' medians against 0.</p>
{_html_group(group, analyses)}

<h2>Every test</h2>
<p>{n_tests} tests in this report; p Holm is Holm's step-down adjustment over all of them.</p>
{_html_tests(analyses, group)}

<h2>Overview</h2>
{overview}

<h2>Participants</h2>
{"".join(people)}
</body></html>
"""


def write_report(
    analyses: Sequence[ParticipantAnalysis],
    problems: Sequence[Problem],
    out: str | os.PathLike[str],
    *,
    figures: Sequence[Figure] = (),
    group: Sequence[StatTest] = (),
    progress: Callable[[str], None] | None = None,
) -> Report:
    """Write the report files for computed analyses and drawn figures (see :func:`analyze`).

    ``problems`` are those found outside the studies (folders, figures, group tests); each
    study's own reading and analysis problems are added from ``analyses``. ``group`` are the
    group tests of :func:`across_participants`, which also sets the Holm-adjusted p's.
    """
    say = progress or (lambda text: None)
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    ids = {pa.participant for pa in analyses}
    all_problems = [p for p in problems if p.where not in ids]
    for pa in analyses:
        all_problems.extend(pa.study.problems)
        all_problems.extend(pa.problems)
        all_problems.extend(p for p in problems if p.where == pa.participant)
    outcome = analyses[0].outcome if analyses else "completed"
    fig_dir = folder / "figures"
    if figures:
        fig_dir.mkdir(exist_ok=True)
        for f in figures:
            (fig_dir / f"{f.key}.png").write_bytes(f.png)
    tests = [t for pa in analyses for t in pa.tests] + list(group)
    _write_csv(folder / "tallies.csv", _TALLY_HEADER, _tally_rows(analyses))
    _write_csv(folder / "per_target.csv", _PER_TARGET_HEADER, _per_target_rows(analyses))
    _write_csv(folder / "effort_by_twist.csv", _TWIST_HEADER, _twist_rows(analyses))
    _write_csv(
        folder / "tests.csv",
        _TEST_HEADER,
        [
            [t.participant, t.condition, t.measure, t.test, t.statistic, t.n, t.p, t.p_holm]
            for t in tests
        ],
    )
    summary = _summary(analyses, all_problems, outcome, group, len(tests))
    _write_text(folder / "summary.json", json.dumps(summary, indent=2, allow_nan=False) + "\n")
    _write_text(folder / "report.html", _html(analyses, all_problems, figures, outcome, group))
    say(f"report written to {folder / 'report.html'}")
    return Report(
        out=folder,
        analyses=list(analyses),
        problems=all_problems,
        figures=list(figures),
        group=list(group),
    )
