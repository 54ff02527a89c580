"""Shape checks for recordings handed to the engine (values are checked in Rust, per sample)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def as_samples(
    xyz: ArrayLike, t: ArrayLike | None
) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """Returns xyz as a C-contiguous (n, 2|3) float64 array and t as (n,) float64 or None."""
    try:
        x = np.ascontiguousarray(xyz, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"xyz must be an (n, 3) or (n, 2) array of numbers: {e}") from None
    if x.ndim != 2 or x.shape[1] not in (2, 3):
        raise ValueError(f"xyz must have shape (n, 3) or (n, 2), got {x.shape}")
    if t is None:
        return x, None
    try:
        tt = np.ascontiguousarray(t, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"t must be an (n,) array of seconds: {e}") from None
    if tt.ndim != 1:
        raise ValueError(f"t must have shape (n,), got {tt.shape}")
    return x, tt
