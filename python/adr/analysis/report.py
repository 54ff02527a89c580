"""The study report: ``report.html`` (self-contained), ``tallies.csv``, ``per_target.csv``,
``summary.json`` and the figures as PNG files, from one or more study directories.

:func:`analyze` is the whole job: find the studies, read them, compute the metrics, draw the
figures and write the files. Whatever could not be read or computed is listed in the report's
"Could not compute" section and in ``summary.json``; nothing in a study's files makes it fail.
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
from adr.analysis.metrics import (
    COLOURS,
    LEVELS,
    OUTCOMES,
    REFERENCE,
    REMAPPED,
    ParticipantAnalysis,
    analyse_study,
    target_levels,
)

__all__ = [
    "Figure",
    "Report",
    "analyze",
    "overview_figures",
    "participant_figures",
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
    if figures:
        over, over_problems = overview_figures(analyses)
        figs = over + figs
        drawing += over_problems
    return write_report(analyses, problems + drawing, out, figures=figs, progress=say)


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


def tally_table_text(analyses: Sequence[ParticipantAnalysis]) -> str:
    """The tallies as a plain-text table in the layout of the paper's Table I."""
    head = (
        f"{'Participant':<14}{'Condition':<11}{'Green':>6}{'Blue':>6}{'Red':>6}{'Gray':>6}"
        f"{'Not compared':>14}"
    )
    lines = [head, "-" * len(head)]
    for pa in analyses:
        first = True
        for cond in REMAPPED:
            t = pa.tallies.get(cond)
            name = pa.participant if first else ""
            if t is None:
                lines.append(f"{name:<14}{cond:<11}{'(not computed)':>38}")
            else:
                lines.append(
                    f"{name:<14}{cond:<11}{t.green:>6}{t.blue:>6}{t.red:>6}{t.gray:>6}"
                    f"{t.not_compared:>14}"
                )
            first = False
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
    return [
        [pa.participant, c, t.green, t.blue, t.red, t.gray, t.compared, t.not_compared]
        for pa in analyses
        for c in REMAPPED
        if (t := pa.tallies.get(c)) is not None
    ]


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
                        r.path_length,
                        r.raw_path_length,
                        c.colour if c else "",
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
    "path_length",
    "raw_path_length",
    "colour_vs_noADR",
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
)


def _summary(
    analyses: Sequence[ParticipantAnalysis], problems: Sequence[Problem], outcome: str
) -> dict[str, Any]:
    import adr

    people = {}
    for pa in analyses:
        s = pa.study
        prof = s.profile
        people[pa.participant] = {
            "folder": s.path.name,
            "order": s.order,
            "phases": (s.session or {}).get("phases"),
            "conditions": s.conditions(),
            "trials": s.n_trials,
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
            "path_change": {
                c: {
                    "n": p.n,
                    "delivered_mean": _num(p.delivered_mean),
                    "delivered_sd": _num(p.delivered_sd),
                    "raw_mean": _num(p.raw_mean),
                    "raw_sd": _num(p.raw_sd),
                    "delivered_relative": _num(p.delivered_relative),
                    "raw_relative": _num(p.raw_relative),
                    "by_twist": [
                        {"twist": LEVELS[k], "n": n, "delivered_mean": _num(d), "raw_mean": _num(r)}
                        for k, (n, d, r) in enumerate(p.by_twist)
                    ],
                }
                for c, p in pa.paths.items()
            },
            "time_to_first_reach": {
                c: {"n": t.n, "mean": _num(t.mean), "sd": _num(t.sd)} for c, t in pa.times.items()
            },
            "tests": {
                c: {
                    "vs": REFERENCE,
                    "test": t.test,
                    "t": _num(t.t),
                    "p": _num(t.p),
                    "df": _num(t.df),
                    "n_reference": t.n_reference,
                    "n_condition": t.n_condition,
                }
                for c, t in pa.tests.items()
            },
        }
    return {
        "software": f"adr {adr.__version__}",
        "created": _dt.datetime.now(_dt.UTC).astimezone().isoformat(timespec="seconds"),
        "outcome": outcome,
        "time_test": "Welch's t-test (unequal variances), two-sided, each remapped condition "
        "against noADR, over trials that reached their target",
        "participants": people,
        "could_not_compute": [
            {"where": p.where, "what": p.what, "message": p.message} for p in problems
        ],
    }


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
        "Time to first reach",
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
        "Per-target effect of remapping and path length change",
        lambda: fg.target_effects_figure(pa),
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
"""


def _fmt(v: float, digits: int = 2) -> str:
    return "–" if v is None or not math.isfinite(v) else f"{v:.{digits}f}"


def _fmt_p(p: float) -> str:
    if not math.isfinite(p):
        return "–"
    return f"{p:.2g}" if p >= 1e-4 else f"{p:.1e}"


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


def _html_times(analyses: Sequence[ParticipantAnalysis]) -> str:
    rows = []
    for pa in analyses:
        for cond in (REFERENCE,) + REMAPPED:
            ts = pa.times.get(cond)
            if ts is None:
                continue
            test = pa.tests.get(cond)
            if cond == REFERENCE:
                cmp = '<td colspan="4" class="l">(reference)</td>'
            elif test is None:
                cmp = '<td colspan="4" class="l">not computed (see above)</td>'
            else:
                cmp = (
                    f"<td>{test.t:+.2f}</td><td>{test.df:.1f}</td><td>{_fmt_p(test.p)}</td>"
                    f"<td>{test.stars}</td>"
                )
            rows.append(
                f'<tr><td class="l">{html.escape(pa.participant)}</td>'
                f'<td class="l">{_LABEL[cond]}</td><td>{ts.n}</td>'
                f"<td>{_fmt(ts.mean)} ± {_fmt(ts.sd)}</td>{cmp}</tr>"
            )
    if not rows:
        return "<p>No trial reached its target; nothing to show.</p>"
    return (
        '<table id="time-table"><thead><tr><th class="l">Participant</th><th class="l">Condition'
        "</th><th>n</th><th>mean ± sd (s)</th><th>t</th><th>df</th><th>p</th><th></th></tr>"
        "</thead><tbody>" + "".join(rows) + "</tbody></table>"
    )


def _html_paths(analyses: Sequence[ParticipantAnalysis]) -> str:
    rows = []
    for pa in analyses:
        for cond in REMAPPED:
            p = pa.paths.get(cond)
            if p is None:
                continue
            rel = f"{p.delivered_relative:+.0%}" if math.isfinite(p.delivered_relative) else "–"
            rrel = f"{p.raw_relative:+.0%}" if math.isfinite(p.raw_relative) else "–"
            rows.append(
                f'<tr><td class="l">{html.escape(pa.participant)}</td>'
                f'<td class="l">{_LABEL[cond]}</td><td>{p.n}</td>'
                f"<td>{_fmt(p.delivered_mean)} ± {_fmt(p.delivered_sd)}</td><td>{rel}</td>"
                f"<td>{_fmt(p.raw_mean)} ± {_fmt(p.raw_sd)}</td><td>{rrel}</td></tr>"
            )
    if not rows:
        return "<p>No target was reached in both ¬ADR and a remapped condition.</p>"
    return (
        '<table id="path-table"><thead><tr><th class="l">Participant</th><th class="l">'
        "Condition</th><th>targets</th><th>Δ delivered path</th><th>relative</th>"
        "<th>Δ raw path</th><th>relative</th></tr></thead><tbody>"
        + "".join(rows)
        + "</tbody></table>"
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
    people = []
    for pa in analyses:
        s = pa.study
        facts = [f"{s.n_trials} trials from folder <code>{html.escape(s.path.name)}</code>"]
        if s.order:
            facts.append(
                "remapped order "
                + " then ".join(_LABEL.get(c, html.escape(str(c))) for c in s.order)
            )
        if s.profile is not None:
            facts.append(f"reach coverage {s.profile.coverage:.0%}")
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

<h2 id="could-not-compute">Could not compute</h2>
{_html_problems(problems)}

<h2>Target completion</h2>
<p>Each target under ADR and ADR<sub>s</sub> against ¬ADR: <b>green</b> reached only with the
remapping, <b>blue</b> with both, <b>red</b> only without, <b>gray</b> with neither. A target
counts as reached when {reached}. "Not compared": targets not presented in both conditions.</p>
{_html_tally(analyses)}

<h2>Time to first reach</h2>
<p>Seconds from the trial's start to the dot's first entry within tolerance, over the trials
that got there. Mean ± sample sd; each remapped condition against ¬ADR with Welch's t-test
(unequal variances, two-sided; <code>scipy.stats.ttest_ind(equal_var=False)</code>);
t &gt; 0 means slower with the remapping; df by Welch–Satterthwaite.</p>
{_html_times(analyses)}

<h2>Path length change</h2>
<p>For targets reached in both ¬ADR and the remapped condition (blue): remapped minus ¬ADR
path length in control units, from the trial's start to its end; delivered = the command
path, raw = the stick path (the person's effort). Relative: mean of per-target ratios − 1.</p>
{_html_paths(analyses)}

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
    progress: Callable[[str], None] | None = None,
) -> Report:
    """Write the report files for computed analyses and drawn figures (see :func:`analyze`).

    ``problems`` are those found outside the studies (folders, figures); each study's own
    reading and analysis problems are added from ``analyses``.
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
    _write_csv(folder / "tallies.csv", _TALLY_HEADER, _tally_rows(analyses))
    _write_csv(folder / "per_target.csv", _PER_TARGET_HEADER, _per_target_rows(analyses))
    summary = _summary(analyses, all_problems, outcome)
    _write_text(folder / "summary.json", json.dumps(summary, indent=2, allow_nan=False) + "\n")
    _write_text(folder / "report.html", _html(analyses, all_problems, figures, outcome))
    say(f"report written to {folder / 'report.html'}")
    return Report(out=folder, analyses=list(analyses), problems=all_problems, figures=list(figures))
