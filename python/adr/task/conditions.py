"""The study's conditions: what turns the raw stick sample into the delivered command.

Every condition runs through the same runtime, :class:`adr.Remapper` (guard, start-up
interlock, resets); they differ only in the map:

- ``"noADR"``: the identity map (:func:`identity_map`), so the command is the stick itself.
- ``"ADR"``: the person's map, ``smoothing=False``.
- ``"ADR_s"``: the person's map with tremor smoothing, ``smoothing=True``.

The guard's speed check needs the person's speed bound, which comes from the baseline's
profile. The ¬ADR phases run before there is one, so the identity map carries a bound only
when it is given one (``make_controller("noADR", remap)`` takes ``remap``'s).

A controller is any object with ``step(u, t) -> (3,) array`` and ``state.fault``; ``reset()`` is
called when a trial's clock starts, when it exists (see ``docs/definitions.md``, "Trial start").
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any, Protocol
from collections.abc import Callable

import numpy as np

__all__ = [
    "CONDITIONS",
    "PAPER_MAP_OPTIONS",
    "Controller",
    "ControllerFactory",
    "identity_map",
    "make_controller",
    "paper_map_options",
]

#: Condition names, as they appear in the logs.
CONDITIONS: tuple[str, ...] = ("noADR", "ADR", "ADR_s")

#: The map exactly as the paper built it (``--paper``): twist passed through, no gain cap,
#: nearest-cell lookup of a 160 x 160 table, hard switch between 5 equal-width twist bins (the
#: only kind adr builds), convex hulls. The guard stays on in every condition. docs/departures.md lists the
#: rest.
PAPER_MAP_OPTIONS: dict[str, Any] = {
    "twist": "keep",
    "max_gain": None,
    "lookup": "nearest",
    "blend": 0.0,
    "resolution": 160,
    "z_bins": 5,
    "reach": "hull",
}


def paper_map_options(given: dict[str, Any] | None = None) -> dict[str, Any]:
    """:data:`PAPER_MAP_OPTIONS` with ``given`` options that do not contradict it.

    Raises:
        ValueError: ``given`` sets one of the paper's options to another value.
    """
    given = dict(given or {})
    clash = sorted(k for k in given if k in PAPER_MAP_OPTIONS and given[k] != PAPER_MAP_OPTIONS[k])
    if clash:
        raise ValueError(
            "--paper builds the map as the paper did, so it cannot be combined with "
            + ", ".join(f"{k}={given[k]!r} (the paper: {PAPER_MAP_OPTIONS[k]!r})" for k in clash)
        )
    return {**given, **PAPER_MAP_OPTIONS}


class Controller(Protocol):
    """What the task needs from a condition."""

    @property
    def state(self) -> Any:
        """The last tick's state; ``state.fault`` says whether the guard distrusted it."""
        ...

    def step(self, u: np.ndarray | None, t: float) -> np.ndarray:
        """The command for one tick, shape (3,), in [-1, 1]."""
        ...


#: Makes the controller of a condition from the map (None before there is one).
ControllerFactory = Callable[[str, Any | None], Controller]


@functools.cache
def _identity_engine() -> Any:
    import adr

    # With max_gain = 1, R_eff = max(R_H, R_U) = R_U for any hull inside U, so φ(u) = u; twist
    # is kept and the lookup is exact, so no table step either. The samples only have to give
    # a valid build.
    g = np.linspace(-1.0, 1.0, 5)
    xyz = np.array([(x, y, z) for x in g for y in g for z in (-1.0, 0.0, 1.0)])
    return adr.build_map(
        xyz,
        max_gain=1.0,
        lookup="exact",
        twist="keep",
        z_bins=1,
        resolution=2,
        omit_unstable=False,
    )


def identity_map(speed_bound: float = 0.0) -> Any:
    """The ¬ADR map: φ(u) = u on U (to rounding), as an :class:`adr.RemapSet`.

    Args:
        speed_bound: the guard's speed bound (units/s) it carries; 0 gives no speed check.
    """
    base = _identity_engine()
    import adr

    return adr.RemapSet(base.engine, dataclasses.replace(base.profile, speed_bound=speed_bound))


def make_controller(condition: str, remap: Any = None) -> Controller:
    """The controller of a condition (the default :data:`ControllerFactory`).

    Args:
        condition: one of :data:`CONDITIONS`.
        remap: the person's map; needed by ADR and ADR_s. Given to ¬ADR, its speed bound is
            used for the guard, so ¬ADR and a remapped condition differ in the map only.

    Raises:
        ValueError: unknown condition, or a remapped condition without a map.
    """
    if condition not in CONDITIONS:
        raise ValueError(f"unknown condition {condition!r}; expected one of {CONDITIONS}")
    from adr.runtime import Remapper

    if condition == "noADR":
        bound = 0.0 if remap is None else float(remap.profile.speed_bound)
        return Remapper(identity_map(bound), smoothing=False)
    if remap is None:
        raise ValueError(f"condition {condition} needs a map")
    return Remapper(remap, smoothing=condition == "ADR_s")
