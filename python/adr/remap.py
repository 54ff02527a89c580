"""Building a personal map and applying it: `build_map` and `RemapSet`."""

from __future__ import annotations

from os import PathLike
from typing import Any, Unpack

import numpy as np
from numpy.typing import ArrayLike, NDArray

from adr import _core
from adr.options import BuildOptions, takes_options
from adr.profile import BiasProfile
from adr.samples import as_samples, refuse_non_real

#: The reach models `build_map(reach=...)` knows, the paper's first.
REACH_MODELS: tuple[str, ...] = ("hull", "robust_hull", "star")


class RemapSet:
    """A built map φ: one table per twist bin, the exact map, and the profile it came from.

    Immutable. Call it on a (3,) or (n, 3) input (or (2,)/(n, 2) for a map built from x–y data);
    the output has the same shape and never leaves U = [-1, 1]^3. Non-finite rows give neutral.
    """

    __slots__ = ("_engine", "_profile", "_table")
    _engine: _core.MapEngine
    _profile: BiasProfile
    _table: NDArray[np.float64]

    def __init__(self, engine: _core.MapEngine, profile: BiasProfile) -> None:
        table = engine.table()
        table.setflags(write=False)
        object.__setattr__(self, "_engine", engine)
        object.__setattr__(self, "_profile", profile)
        object.__setattr__(self, "_table", table)

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError("a RemapSet is immutable; build a new one instead")

    def __delattr__(self, name: str) -> None:
        raise AttributeError("a RemapSet is immutable")

    def __call__(self, u: ArrayLike) -> NDArray[np.float64]:
        try:
            return self._engine.apply(u)  # type: ignore[arg-type]  # the engine checks the type
        except TypeError:
            # Lists, tuples, other dtypes: convert once, then the same path.
            refuse_non_real(u, "u")
            return self._engine.apply(np.asarray(u, dtype=np.float64))

    @property
    def engine(self) -> _core.MapEngine:
        """The Rust map, for the runtime (`adr.Remapper`)."""
        return self._engine

    @property
    def table(self) -> NDArray[np.float64]:
        """(z_bins, m, m, 2) read-only table, indexed [bin, ix, iy, component]."""
        return self._table

    @property
    def profile(self) -> BiasProfile:
        """The bias profile the map was built from."""
        return self._profile

    @property
    def options(self) -> dict[str, Any]:
        """The build options (a fresh dict)."""
        return dict(self._engine.options)

    @property
    def columns(self) -> int:
        """3, or 2 for a map built from x–y data."""
        return self._engine.columns

    @property
    def bin_edges(self) -> NDArray[np.float64]:
        return np.array(self._engine.bin_edges)

    def bin_of(self, z: float) -> int:
        """The twist bin that raw twist ``z`` selects: equal-width bins over ``bin_edges``,
        ``z`` clipped to their range, an inner edge in the bin above (0 for a 2-axis map)."""
        return self._engine.bin_index(float(z))

    @property
    def twist_limits(self) -> tuple[float, float]:
        """(Z-, Z+) after floors: the raw twist that maps to -1 and +1."""
        return self._engine.twist_limits

    def parts(self) -> dict[str, Any]:
        """Everything the map is made from, in plain data (for files and pickling)."""
        return {
            "bin_hulls": [np.array(h) for h in self._engine.bin_hulls],
            "z_reach": tuple(self._engine.z_reach),
            "two_axis": bool(self._engine.two_axis),
            "options": self.options,
            "profile": self._profile.to_dict(),
        }

    @classmethod
    def from_parts(cls, parts: dict[str, Any]) -> RemapSet:
        """Rebuilds a map from `parts()` output; the tables are recomputed, not trusted.

        Raises:
            ValueError: a part is malformed (see :func:`adr.mapfile.validate_parts`).
        """
        from adr.mapfile import validate_parts

        validate_parts(parts)
        hulls = [np.ascontiguousarray(h, dtype=np.float64) for h in parts["bin_hulls"]]
        engine = _core.MapEngine.from_parts(
            hulls, tuple(parts["z_reach"]), bool(parts["two_axis"]), dict(parts["options"])
        )
        return cls(engine, BiasProfile.from_dict(parts["profile"]))

    def __reduce__(self) -> tuple[Any, ...]:
        return (RemapSet.from_parts, (self.parts(),))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, RemapSet):
            return NotImplemented
        a, b = self.parts(), other.parts()
        return (
            a["options"] == b["options"]
            and a["z_reach"] == b["z_reach"]
            and a["two_axis"] == b["two_axis"]
            and len(a["bin_hulls"]) == len(b["bin_hulls"])
            and all(np.array_equal(x, y) for x, y in zip(a["bin_hulls"], b["bin_hulls"]))
            and self._profile == other._profile
        )

    __hash__ = None  # type: ignore[assignment]

    def save(self, path: str | PathLike[str], *, key: bytes | str | None = None) -> None:
        """Writes the map to an .npz file (no pickle; versioned; checksummed; atomic).

        Args:
            path: the file.
            key: sign the file with this key (HMAC-SHA256); None takes the key from the
                environment (``ADR_MAP_KEY_FILE`` or ``ADR_MAP_KEY``) if one is set there.
        """
        from adr.mapfile import save_map

        save_map(self, path, key=key)

    @classmethod
    def load(cls, path: str | PathLike[str], *, key: bytes | str | None = None) -> RemapSet:
        """Reads a map written by `save`. A truncated, altered or foreign file is a ValueError.

        Args:
            path: a regular file (a FIFO or a device is refused before it is opened).
            key: the signing key; None takes it from the environment as `save` does. With a
                key in effect only a map signed with it loads; a signed map needs its key.
        """
        from adr.mapfile import load_map

        return load_map(path, key=key)

    def __repr__(self) -> str:
        o = self._engine.options
        p = self._profile
        return (
            f"RemapSet({self._table.shape[0]} bins x {o['resolution']}x{o['resolution']}, "
            f"gate={o['gate']!r}, lookup={o['lookup']!r}, max_gain={o['max_gain']}, "
            f"from {p.n_kept} of {p.n_samples} samples, coverage {p.coverage:.1%})"
        )


@takes_options()
def build_map(
    xyz: ArrayLike, t: ArrayLike | None = None, **options: Unpack[BuildOptions]
) -> RemapSet:
    """Builds a person's map from a recording of their joystick use.

    Args:
        xyz: (n, 3) samples in [-1, 1] (x, y deflection, z twist), or (n, 2) for a 2-axis stick.
        t: (n,) increasing times in seconds; None means uniform at `sample_rate`.
        resolution: table cells per axis (m); z_bins: twist bins (the paper's m_z).
        gate: "square" or "circle", the shape of the x–y control space.
        lookup: "nearest" (the paper's table), "bilinear" (no steps) or "exact" (no table).
        deadzone: x–y radius mapped to neutral; anti_deadzone: output level just outside it.
        max_gain: cap on the stretch (None = the paper's full stretch); gamma: response curve.
        twist: "stretch" (by the person's twist reach) or "keep"; twist_deadzone: like deadzone.
        blend: 0 = hard switch between twist bins, 1 = linear between bin centres.
        omit_unstable, f_rate, window, f_omit, turn_deg, min_step: omission of unstable samples
            by inflection frequency (docs/definitions.md, "Omission"); sample_rate: assumed
            rate when t is None.
        min_bin_samples: a bin with fewer kept samples uses the pooled reach model.
        reach: the reach model of each twist bin: "hull" (the convex hull, the paper),
            "robust_hull" (a convex hull that stray samples cannot set) or "star" (a
            star-shaped polygon around the origin, which keeps a bay in the reach); see
            docs/definitions.md.

    Raises:
        ValueError: bad data (naming the row), too few usable samples, or a bad option value.
    """
    # The options go to the engine by name; it fills in the defaults and refuses bad values.
    x, tt = as_samples(xyz, t)
    engine, profile = _core.build_map(x, tt, dict(options))
    return RemapSet(engine, BiasProfile.from_dict(profile, checked=False))
