"""Shape checks for recordings handed to the engine (values are checked in Rust, per sample)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def refuse_non_real(a: ArrayLike, what: str) -> None:
    """Raises ValueError for complex numbers or a structured dtype, which no conversion fits."""
    dtype = getattr(a, "dtype", None)
    if dtype is None:
        try:
            dtype = np.asarray(a).dtype
        except (TypeError, ValueError):
            return  # ragged or odd input: the conversion that follows reports it
    if dtype.names is not None or dtype.kind == "V":
        raise ValueError(
            f"{what} has a structured dtype {dtype}; give a plain array of numbers, for example "
            "np.column_stack([a['x'], a['y'], a['z']])"
        )
    if dtype.kind == "c":
        raise ValueError(
            f"{what} is complex ({dtype}); joystick samples are real numbers, and dropping the "
            "imaginary part would hide a mistake: give the real part yourself if that is meant"
        )


def as_samples(
    xyz: ArrayLike, t: ArrayLike | None
) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """Returns xyz as a C-contiguous (n, 2|3) float64 array and t as (n,) float64 or None."""
    refuse_non_real(xyz, "xyz")
    try:
        x = np.ascontiguousarray(xyz, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"xyz must be an (n, 3) or (n, 2) array of numbers: {e}") from None
    if x.ndim != 2 or x.shape[1] not in (2, 3):
        raise ValueError(f"xyz must have shape (n, 3) or (n, 2), got {x.shape}")
    if t is None:
        return x, None
    refuse_non_real(t, "t")
    try:
        tt = np.ascontiguousarray(t, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"t must be an (n,) array of seconds: {e}") from None
    if tt.ndim != 1:
        raise ValueError(f"t must have shape (n,), got {tt.shape}")
    return x, tt
