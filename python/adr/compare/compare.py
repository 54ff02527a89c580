"""Compare visits: every measure per visit, every change against the reference visit with its
95 % interval, and the plain-language flags a clinician acts on."""

from __future__ import annotations

import math
from statistics import NormalDist
from typing import Any

import numpy as np

from adr.directions import DIRECTIONS, TOWARD

from .stats import Bootstrap, Change, bootstrap, change, frequency_histogram, measures
from .visits import Visit, option_differences

__all__ = ["compare", "flags"]

#: The pooled measures a flag can be about, and how to name them. The speed bound's change is
#: reported with its interval but never flagged: that interval is too narrow (see
#: docs/definitions.md), and the speed bound only sets how fast a move the guard accepts.
_SCALARS = {
    "coverage": "coverage",
    "z_minus": "twist reach to the - side (Z-)",
    "z_plus": "twist reach to the + side (Z+)",
}


def _day(date: str) -> str:
    return date[:10]


def _pct(v: float) -> str:
    return f"{abs(v) * 100:.0f}%"


def _ci(c: Change, idx: Any) -> tuple[float, float] | None:
    if c.low is None or c.high is None:
        return None
    return float(np.asarray(c.low)[idx]), float(np.asarray(c.high)[idx])


def _relative_flag(what: str, est: float, ci: tuple[float, float] | None, since: str) -> str:
    verb = "fell" if est < 0 else "rose"
    if ci is None:
        interval = "no CI"
    else:
        lo, hi = sorted((abs(ci[0]), abs(ci[1])))
        interval = f"CI {lo * 100:.0f}–{hi * 100:.0f}%"
    return f"{what} {verb} by {_pct(est)} ({interval}) since {since}"


#: The findings a visit can raise: 8 sectors, coverage, Z-, Z+, the omitted share.
FINDINGS = 12
#: A finding needs |z| beyond this: the 95 % level shared by the findings (Bonferroni), so a
#: visit with no real change raises any finding at all in at most about 5 % of comparisons.
Z_FINDING = float(NormalDist().inv_cdf(1.0 - 0.05 / (2 * FINDINGS)))


def _significant(c: Change, idx: Any, min_change: float) -> bool:
    est = float(np.asarray(c.estimate)[idx])
    if not math.isfinite(est) or abs(est) < min_change:
        return False
    if c.score is None:
        return True
    score = float(np.asarray(c.score)[idx])
    return math.isfinite(score) and abs(score) >= Z_FINDING


def flags(ref: Visit, changes: dict[str, Change], *, min_change: float, has_ci: bool) -> list[str]:
    """Plain-language findings for one visit against the reference.

    A finding needs the change to be at least ``min_change`` (relative; for the omitted share,
    absolute) and, when there is an interval, a z score beyond :data:`Z_FINDING`: each interval
    shown is 95 %, and the findings together keep a 5 % false-alarm rate.
    """
    since = _day(ref.date)
    out = []
    sector = changes["sector"]
    for k, name in enumerate(TOWARD):
        est = float(np.asarray(sector.estimate)[0, k])
        ci = _ci(sector, (0, k))
        if _significant(sector, (0, k), min_change):
            out.append(_relative_flag(f"reach {name}", est, ci, since))
    for key, name in _SCALARS.items():
        c = changes[key]
        idx = (0,) if key == "coverage" else ()
        est = float(np.asarray(c.estimate)[idx])
        ci = _ci(c, idx)
        if _significant(c, idx, min_change):
            out.append(
                _relative_flag(name[0].upper() + name[1:] if not out else name, est, ci, since)
            )
    c = changes["omitted"]
    est = float(c.estimate)
    ci = _ci(c, ())
    if _significant(c, (), min_change):
        verb = "fell" if est < 0 else "rose"
        interval = "no CI" if ci is None else f"CI {ci[0] * 100:+.0f} to {ci[1] * 100:+.0f} points"
        out.append(
            f"the share of samples omitted as unstable {verb} by {abs(est) * 100:.0f} points "
            f"({interval}) since {since}"
            + ("; more fast direction changes (tremor?)" if est > 0 else "")
        )
    if out:
        if any(f.startswith(("reach ", "Reach ", "coverage", "Coverage")) for f in out):
            out[-1] += "; rebuild the map"
        if not has_ci:
            out.append(
                "no uncertainty for this pair (see the notes): a change this large is "
                "reported whatever its noise"
            )
        return [f[0].upper() + f[1:] for f in out]
    if has_ci:
        return [f"No change beyond noise since {since}"]
    return [f"No change of at least {min_change:.0%} since {since} (no uncertainty: see the notes)"]


def compare(
    visits: list[Visit],
    *,
    reference: str = "first",
    replicates: int = 200,
    block: float = 5.0,
    seed: int = 0,
    min_change: float = 0.05,
) -> dict[str, Any]:
    """Compares visits (any order: they are sorted by date).

    Args:
        visits: at least two.
        reference: "first" compares every visit with the earliest, "previous" with the one
            before it.
        replicates, block: the block bootstrap (see :mod:`adr.compare.stats`).
        seed: seeds the bootstrap, so the same inputs give the same result.
        min_change: the smallest change a finding is raised for.

    Returns:
        a plain-JSON dict: ``visits`` (measures, dates, notes), ``changes`` (per later visit)
        and ``notes`` (e.g. options that differ between maps).
    """
    if len(visits) < 2:
        raise ValueError("compare needs at least two inputs")
    if reference not in ("first", "previous"):
        raise ValueError(f"reference must be 'first' or 'previous', got {reference!r}")
    order = sorted(visits, key=lambda v: v.date)
    rng = np.random.default_rng(seed)
    m = [measures(v.profile) for v in order]
    boots: list[Bootstrap | None] = []
    notes: list[str] = list(option_differences(order))
    bins = {len(v.profile.bin_hulls) for v in order}
    if len(bins) > 1:
        notes.append(
            f"the inputs have different numbers of twist bins ({sorted(bins)}): only the pooled "
            "measures are compared"
        )
    for v in order:
        notes.extend(v.notes)
        b = None
        if v.xyz is not None and v.t is not None:
            from .visits import PROFILE_OPTIONS

            opts = {k: v.options[k] for k in PROFILE_OPTIONS if k in v.options}
            b = bootstrap(v.xyz, v.t, opts, block=block, replicates=replicates, rng=rng)
            if b is None:
                notes.append(
                    f"{v.label} is too short for the bootstrap (fewer than 4 blocks of "
                    f"{block:g} s): its changes have no uncertainty"
                )
        boots.append(b)

    out_visits = []
    for v, mv, b in zip(order, m, boots):
        entry: dict[str, Any] = {
            "path": v.path,
            "label": v.label,
            "kind": v.kind,
            "date": v.date,
            "date_source": v.date_source,
            "bins": len(v.profile.bin_hulls),
            "samples": v.profile.n_samples,
            "measures": {k: np.asarray(x).tolist() for k, x in mv.items()},
            "bootstrap": None,
        }
        if b is not None:
            q = lambda a: np.quantile(a, [0.025, 0.975], axis=0).tolist()  # noqa: E731
            entry["bootstrap"] = {
                "blocks": b.blocks,
                "replicates": len(b.replicates["coverage"]),
                "failed": b.failed,
                "coverage_ci": q(b.replicates["coverage"][:, 0]),
            }
        if v.xyz is not None and v.t is not None:
            entry["inflection_frequency"] = frequency_histogram(v.xyz, v.t, _sample_opts(v))
        out_visits.append(entry)

    changes = []
    for i in range(1, len(order)):
        r = 0 if reference == "first" else i - 1
        same_bins = len(order[r].profile.bin_hulls) == len(order[i].profile.bin_hulls)
        cs = {}
        for key in m[i]:
            if not same_bins and key in ("reach", "sector", "coverage"):
                a = {key: m[r][key][:1]}
                bb = {key: m[i][key][:1]}
                ba = _first_row(boots[r], key)
                bi = _first_row(boots[i], key)
                cs[key] = change(key, a, bb, ba, bi)
            else:
                cs[key] = change(key, m[r], m[i], boots[r], boots[i])
        has_ci = boots[r] is not None and boots[i] is not None
        changes.append(
            {
                "from": order[r].label,
                "to": order[i].label,
                "from_date": order[r].date,
                "to_date": order[i].date,
                "has_ci": has_ci,
                "changes": {
                    k: {
                        "estimate": np.asarray(c.estimate).tolist(),
                        "low": None if c.low is None else np.asarray(c.low).tolist(),
                        "high": None if c.high is None else np.asarray(c.high).tolist(),
                    }
                    for k, c in cs.items()
                },
                "flags": flags(order[r], cs, min_change=min_change, has_ci=has_ci),
            }
        )
    return _clean(
        {
            "format": "adr-compare",
            "version": 1,
            "reference": reference,
            "bootstrap": {"replicates": replicates, "block_seconds": block, "seed": seed},
            "min_change": min_change,
            "directions": list(DIRECTIONS),
            "visits": out_visits,
            "changes": changes,
            "notes": notes,
        }
    )


def _clean(v: Any) -> Any:
    """Non-finite numbers (a change from zero reach) as None, so the result is plain JSON."""
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_clean(x) for x in v]
    return v


def _sample_opts(v: Visit) -> dict[str, Any]:
    from .visits import PROFILE_OPTIONS

    return {k: v.options[k] for k in PROFILE_OPTIONS if k in v.options}


def _first_row(b: Bootstrap | None, key: str) -> Bootstrap | None:
    if b is None:
        return None
    return Bootstrap({key: b.replicates[key][:, :1]}, b.blocks, b.failed)
