"""The build options: one list, the engine's.

The Rust engine defines every build option and its default (``adr._core.default_options()``).
Here they get their Python types (:class:`BuildOptions`, checked against the engine's list by
the tests), and :func:`takes_options` derives the keyword signatures of ``adr.build_map`` and
``adr.bias_profile`` from them, so no other place writes the options out again.
"""

from __future__ import annotations

import functools
import inspect
from collections.abc import Callable
from typing import Any, TypedDict, TypeVar

from adr import _core

__all__ = ["PROFILE_OPTIONS", "BuildOptions", "ProfileOptions", "defaults", "takes_options"]


class BuildOptions(TypedDict, total=False):
    """Every build option and its type; the meanings are in ``adr.build_map``'s docstring."""

    resolution: int
    z_bins: int
    gate: str
    lookup: str
    deadzone: float
    max_gain: float | None
    gamma: float
    anti_deadzone: float
    twist: str
    twist_deadzone: float
    blend: float
    omit_unstable: bool
    f_rate: float
    window: int
    f_omit: float
    turn_deg: float
    min_step: float
    sample_rate: float
    min_bin_samples: int
    reach: str


class ProfileOptions(TypedDict, total=False):
    """The build options a bias profile depends on: the gate, the bins, omission, the reach model."""

    gate: str
    z_bins: int
    deadzone: float
    omit_unstable: bool
    f_rate: float
    window: int
    f_omit: float
    turn_deg: float
    min_step: float
    sample_rate: float
    min_bin_samples: int
    reach: str


#: The names :func:`adr.bias_profile` takes.
PROFILE_OPTIONS: tuple[str, ...] = tuple(ProfileOptions.__annotations__)


def defaults() -> dict[str, Any]:
    """Every build option with the engine's default, in the engine's order (a fresh dict)."""
    return _core.default_options()


F = TypeVar("F", bound=Callable[..., Any])


def takes_options(names: tuple[str, ...] | None = None) -> Callable[[F], F]:
    """Gives a function ``f(xyz, t=None, **options)`` the keyword-only options ``names`` (all
    the engine's by default) in its signature, with the engine's defaults, and refuses any
    other keyword with a ``TypeError``, as a written-out signature would."""

    def wrap(fn: F) -> F:
        engine = defaults()
        chosen = tuple(engine) if names is None else names
        hints = BuildOptions.__annotations__
        sig = inspect.signature(fn)
        head = [p for p in sig.parameters.values() if p.kind != p.VAR_KEYWORD]
        keywords = [
            inspect.Parameter(
                n, inspect.Parameter.KEYWORD_ONLY, default=engine[n], annotation=hints[n]
            )
            for n in chosen
        ]
        allowed = frozenset(chosen)

        @functools.wraps(fn)
        def call(*args: Any, **options: Any) -> Any:
            unknown = sorted(set(options) - allowed)
            if unknown:
                raise TypeError(
                    f"{fn.__name__}() got an unexpected keyword argument {unknown[0]!r}; "
                    f"its options are {', '.join(chosen)}"
                )
            return fn(*args, **options)

        call.__signature__ = sig.replace(parameters=head + keywords)  # type: ignore[attr-defined]
        return call  # type: ignore[return-value]

    return wrap
