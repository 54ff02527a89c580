"""What ``adr tune`` writes: ``recommended.json``, ``map.npz`` and ``tune.html``.

The report is one self-contained HTML file (figures embedded as PNG): the recommendation and
its predicted effect against the defaults with CIs, the fitted participant, how well its
simulated baseline matches the real one, the search, and the options that mattered most.
Nothing here writes into the study folder.
"""

from __future__ import annotations

import datetime as _dt
import html
import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from adr.analysis.report import _CSS, Figure, _html_figure
from adr.atomic import atomic_open
from adr.tune import space
from adr.tune.objective import PATH_WEIGHT, TIME_WEIGHT
from adr.tune.search import SearchSettings, TuneResult

__all__ = ["FORMAT", "recommendation", "search_figure", "effect_figure", "write_outputs"]

FORMAT = "adr-tune-recommendation"
OBJECTIVE_TEXT = f"J = C - {TIME_WEIGHT} T / T_lim - {PATH_WEIGHT} P"
CAVEAT = (
    "Validated in simulation only: the options were chosen for a simulated participant fitted "
    "to this person's recorded data. The study folder and its map are unchanged; the "
    "clinician decides whether to use the recommendation."
)


def _num(v: Any) -> Any:
    if isinstance(v, (float, np.floating)):
        return None if not math.isfinite(float(v)) else float(v)
    if isinstance(v, (np.integer,)):
        return int(v)
    return v


def _effects_json(result: TuneResult) -> dict[str, Any]:
    return {
        e.measure: {
            "defaults": _num(e.defaults),
            "recommended": _num(e.recommended),
            "difference": _num(e.difference),
            "ci95": [_num(e.low), _num(e.high)],
            "seeds": e.n,
        }
        for e in result.effects
    }


def recommendation(
    result: TuneResult,
    settings: SearchSettings,
    *,
    study: str,
    participant: str,
    fitted: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """The content of ``recommended.json``."""
    return {
        "format": FORMAT,
        "version": 1,
        "created": _dt.datetime.now(_dt.UTC).astimezone().isoformat(timespec="seconds"),
        "study": study,
        "participant": participant,
        **result.candidate.as_dict(),
        "defaults_kept": result.defaults_kept,
        "objective": OBJECTIVE_TEXT,
        "predicted_effect": _effects_json(result),
        "predicted_effect_of": "the recommendation"
        if not result.defaults_kept
        else f"the best other candidate ({result.compared}), not recommended",
        "importance": [
            {
                "option": i.name,
                "spread": _num(i.spread),
                "lengthscale": _num(i.lengthscale),
                "used": i.used,
            }
            for i in result.importance
        ],
        "search": {
            "budget": settings.budget,
            "initial": settings.initial,
            "top": settings.top,
            "repeats": settings.repeats,
            "workers": settings.workers,
            "seed": settings.seed,
            "targets": settings.block.targets,
            "warmup": settings.block.warmup,
            "evaluations": len(result.evaluations),
            "seconds": round(result.seconds, 1),
        },
        "fitted_participant": dict(fitted or {}),
        "note": CAVEAT,
    }


# -- figures -------------------------------------------------------------------------------


def search_figure(result: TuneResult) -> Figure:
    """Objective against evaluation (search stages), failed builds marked, best so far."""
    from matplotlib.figure import Figure as MplFigure

    from adr.analysis.figures import png

    evs = [e for e in result.evaluations if e.stage in ("initial", "search")]
    fig = MplFigure(figsize=(7.5, 3.4))
    ax = fig.add_subplot(1, 1, 1)
    y = np.array([e.objective for e in evs])
    n = np.arange(1, len(evs) + 1)
    ok = np.isfinite(y)
    stage = np.array([e.stage for e in evs])
    for name, colour in (("initial", "#999999"), ("search", "#1f77b4")):
        sel = ok & (stage == name)
        ax.plot(
            n[sel],
            y[sel],
            "o",
            ms=4,
            color=colour,
            label=f"{name} design" if name == "initial" else "proposed by EI",
        )
    if (~ok).any():
        low = np.nanmin(y) if ok.any() else 0.0
        ax.plot(n[~ok], np.full((~ok).sum(), low), "x", color="#d62728", label="map not buildable")
    best = np.maximum.accumulate(np.where(ok, y, -np.inf))
    ax.step(
        n[np.isfinite(best)],
        best[np.isfinite(best)],
        where="post",
        color="#ff7f0e",
        label="best so far",
    )
    base = space.snap(space.defaults_point())
    d = [e for e in evs if np.allclose(e.point, base)]
    if d:
        ax.axhline(d[0].objective, color="k", lw=0.8, ls="--", label="defaults (same seed)")
    ax.set_xlabel("evaluation")
    ax.set_ylabel("objective J")
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    return Figure(
        "search",
        "search",
        "The search: each evaluation's objective (one block, the search's seed), and the best so far.",
        png(fig),
    )


def effect_figure(result: TuneResult) -> Figure:
    """Per measure: the defaults' and the recommendation's means, and the paired difference
    with its 95 % CI."""
    from matplotlib.figure import Figure as MplFigure

    from adr.analysis.figures import png

    fig = MplFigure(figsize=(8.0, 2.6))
    for k, e in enumerate(result.effects):
        ax = fig.add_subplot(1, len(result.effects), k + 1)
        ax.axhline(0.0, color="k", lw=0.7)
        if math.isfinite(e.difference):
            ax.errorbar(
                [0],
                [e.difference],
                yerr=[[e.difference - e.low], [e.high - e.difference]],
                fmt="o",
                color="#1f77b4",
                capsize=4,
            )
        ax.set_xticks([])
        ax.set_title(e.measure, fontsize=8)
        ax.tick_params(labelsize=7)
    fig.suptitle("difference from the defaults (mean over seeds, 95 % bootstrap CI)", fontsize=8)
    fig.tight_layout()
    return Figure(
        "effect",
        "effect",
        f"Predicted effect of {'the recommendation' if not result.defaults_kept else 'the best other candidate'} against the defaults.",
        png(fig),
    )


# -- HTML ----------------------------------------------------------------------------------


def _cell(v: Any) -> str:
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (float, np.floating)):
        return "—" if not math.isfinite(float(v)) else f"{float(v):.4g}"
    if isinstance(v, (list, tuple)):
        return html.escape(", ".join(_cell(x) for x in v))
    return html.escape(str(v))


def html_table(rows: Sequence[Mapping[str, Any]], table_id: str) -> str:
    """Rows of dicts as a table (the first row's keys are the columns)."""
    if not rows:
        return '<p class="note">(none)</p>'
    cols = list(rows[0])
    head = "".join(f'<th class="l">{html.escape(str(c))}</th>' for c in cols)
    body = "".join(
        "<tr>" + "".join(f'<td class="l">{_cell(r.get(c))}</td>' for c in cols) + "</tr>"
        for r in rows
    )
    return f'<table id="{table_id}"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'


def _options_rows(result: TuneResult) -> list[dict[str, Any]]:
    base = space.decode(space.defaults_point())
    b = {**base.map_options, **base.runtime_options}
    r = {**result.candidate.map_options, **result.candidate.runtime_options}
    kind = {d.name: d.kind for d in space.DIMS}
    return [
        {
            "option": k,
            "kind": kind.get(k, "runtime"),
            "defaults": b.get(k, "—"),
            "recommended": r.get(k, "—"),
        }
        for k in dict.fromkeys([*r, *b])
    ]


def _effect_rows(result: TuneResult) -> list[dict[str, Any]]:
    return [
        {
            "measure": e.measure,
            "defaults": e.defaults,
            "recommended" if not result.defaults_kept else "best other": e.recommended,
            "difference": e.difference,
            "95 % CI": f"[{_cell(e.low)}, {_cell(e.high)}]",
            "seeds": e.n,
        }
        for e in result.effects
    ]


def _html(
    result: TuneResult,
    settings: SearchSettings,
    *,
    participant: str,
    study: str,
    fit_rows: Sequence[Mapping[str, Any]],
    match_rows: Sequence[Mapping[str, Any]],
    fit_source: str,
    figures: Sequence[Figure],
) -> str:
    fig = {f.key: f for f in figures}
    if result.defaults_kept:
        verdict = (
            "<p><b>The defaults stay.</b> No candidate beat the engine's defaults on the "
            f"repeats; the best other one was {html.escape(result.compared)}.</p>"
        )
    else:
        j = next(e for e in result.effects if e.measure == "objective")
        verdict = (
            f"<p><b>Recommended:</b> {html.escape(result.candidate.label())}. Predicted gain in "
            f"the objective over the defaults: {_cell(j.difference)} "
            f"(95 % CI {_cell(j.low)} to {_cell(j.high)}, {j.n} fresh seeds not used to choose "
            "it).</p>"
        )
    imp = [
        {
            "option": i.name,
            "spread of the GP mean (J)": i.spread if i.used else "not used",
            "ARD lengthscale": i.lengthscale,
        }
        for i in result.importance
    ]
    stages = {s: len(result.stage(s)) for s in ("initial", "search", "repeats", "confirmation")}
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>adr tune: {html.escape(participant)}</title>
<style>{_CSS}</style></head><body>
<h1>Tuning the map of {html.escape(participant)}</h1>
<p class="note">Study folder {html.escape(study)}. {html.escape(CAVEAT)}</p>
{verdict}
<h2>The recommendation</h2>
{html_table(_options_rows(result), "options-table")}
<h2>Predicted effect against the defaults</h2>
<p class="note">Objective {html.escape(OBJECTIVE_TEXT)}: C the share of the block's targets
completed, T the mean time to first reach (never reached = the time limit T_lim), P the mean raw
reach path of the completed targets. Mean paired differences over seeds, percentile bootstrap
95 % CIs.</p>
{html_table(_effect_rows(result), "effect-table")}
{_html_figure(fig["effect"]) if "effect" in fig else ""}
<h2>The fitted participant</h2>
<p class="note">The simulated person the options were searched on, fitted to the study's
recorded data ({html.escape(fit_source)}); it never saw anyone's true parameters.</p>
{html_table(fit_rows, "fit-table")}
<h2>Baseline match</h2>
<p class="note">The fitted participant's simulated baseline against the real one.</p>
{html_table(match_rows, "match-table")}
<h2>The search</h2>
<p class="note">{stages["initial"]} initial points (the defaults and a Sobol design), {stages["search"]}
proposed by expected improvement of a Gaussian process (Matérn 5/2, ARD), each one block of
{settings.block.targets} targets after {settings.block.warmup} warm-up targets; then the best
{settings.top} and the defaults over {settings.repeats} fresh seeds ({stages["repeats"]} blocks)
and the confirmation ({stages["confirmation"]} blocks). {len(result.evaluations)} evaluations in
{result.seconds:.0f} s on {settings.workers} worker(s).</p>
{_html_figure(fig["search"]) if "search" in fig else ""}
<h2>The options that mattered most</h2>
<p class="note">Each option swept alone over its range, the others at the recommendation: the
spread of the GP's predicted objective. A short lengthscale also means the option mattered.</p>
{html_table(imp, "importance-table")}
</body></html>
"""


def write_outputs(
    out: str | os.PathLike[str],
    result: TuneResult,
    settings: SearchSettings,
    baseline: tuple[Any, Any],
    *,
    participant: str,
    study: str,
    fit_rows: Sequence[Mapping[str, Any]] = (),
    match_rows: Sequence[Mapping[str, Any]] = (),
    fit_source: str = "",
    fitted: Mapping[str, Any] | None = None,
) -> dict[str, Path]:
    """Writes recommended.json, map.npz (built with the recommendation from ``baseline``) and
    tune.html into ``out`` (created); returns their paths."""
    import adr

    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    paths = {n: folder / n for n in ("recommended.json", "map.npz", "tune.html")}
    remap = adr.build_map(*baseline, **result.candidate.map_options)
    remap.save(paths["map.npz"])
    rec = recommendation(result, settings, study=study, participant=participant, fitted=fitted)
    with atomic_open(paths["recommended.json"], "w") as f:
        json.dump(rec, f, indent=2)
        f.write("\n")
    figures = [search_figure(result), effect_figure(result)]
    text = _html(
        result,
        settings,
        participant=participant,
        study=study,
        fit_rows=fit_rows,
        match_rows=match_rows,
        fit_source=fit_source,
        figures=figures,
    )
    with atomic_open(paths["tune.html"], "w") as f:
        f.write(text)
    return paths
