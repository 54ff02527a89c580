"""The example recording shipped with adr, and the seeded script that makes it.

It imitates three minutes of a person with limited, asymmetric reach playing a center-out game
at 60 Hz: reaches towards random targets that stop at the edge of their reach, rests at neutral,
a little sensor noise, and two short 12 Hz tremor bursts (which omission should drop).

Regenerate the shipped file with ``python -m adr.example`` (same seed, same file).
"""

from __future__ import annotations

import argparse
from importlib import resources
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

EXAMPLE_NAME = "example_recording.csv"
SEED = 20221


def reach_limit(angle: NDArray[np.float64] | float) -> NDArray[np.float64]:
    """Maximum x–y deflection per direction: strong to the right and forward, weak to the left."""
    a = np.asarray(angle, dtype=np.float64)
    return 0.48 + 0.14 * np.cos(a) + 0.06 * np.sin(a) + 0.04 * np.cos(2 * a)


def synthetic_recording(
    seconds: float = 180.0,
    rate: float = 60.0,
    seed: int = SEED,
    z_range: tuple[float, float] = (-0.35, 0.6),
    tremor_bursts: int = 2,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """A seeded center-out recording of a person with limited reach: (xyz (n, 3), t (n,))."""
    rng = np.random.default_rng(seed)
    n = int(seconds * rate)
    t = np.arange(n) / rate
    xyz = np.zeros((n, 3))
    pos = np.zeros(3)
    target = np.zeros(3)
    next_switch = 0
    for i in range(n):
        if i >= next_switch:
            # Alternate a reach (to the edge of reach, or part way) with a rest at neutral.
            if np.any(target):
                target = np.zeros(3)
                next_switch = i + int(rng.uniform(0.5, 1.2) * rate)
            else:
                a = rng.uniform(0, 2 * np.pi)
                r = min(1.0, rng.uniform(0.3, 1.6)) * float(reach_limit(a))
                target = np.array([r * np.cos(a), r * np.sin(a), rng.uniform(*z_range)])
                next_switch = i + int(rng.uniform(1.5, 3.0) * rate)
        pos += 0.12 * (target - pos)
        # The limb cannot pass its reach, whatever the target.
        r_xy = np.hypot(pos[0], pos[1])
        limit = float(reach_limit(np.arctan2(pos[1], pos[0])))
        if r_xy > limit:
            pos[:2] *= limit / r_xy
        pos[2] = np.clip(pos[2], *z_range)
        xyz[i] = pos + rng.normal(0.0, 0.0003, 3)
    for start in rng.choice(
        np.arange(int(20 * rate), n - int(5 * rate)), tremor_bursts, replace=False
    ):
        k = np.arange(int(1.5 * rate))
        wobble = 0.06 * np.sin(2 * np.pi * 12.0 * k / rate)
        xyz[start + k, 0] += wobble
        xyz[start + k, 1] -= 0.6 * wobble
    # Five decimals is finer than any joystick resolves and keeps the shipped file small.
    return np.round(np.clip(xyz, -1.0, 1.0), 5).astype(np.float64), t


def example_path() -> Path:
    """Path of the example recording inside the installed package."""
    return Path(str(resources.files("adr") / "data" / EXAMPLE_NAME))


def main(argv: list[str] | None = None) -> None:
    from adr.recording import write_recording

    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("-o", "--out", type=Path, default=Path(__file__).parent / "data" / EXAMPLE_NAME)
    args = ap.parse_args(argv)
    xyz, t = synthetic_recording()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    write_recording(args.out, xyz, t)
    print(f"wrote {len(t)} samples to {args.out}")


if __name__ == "__main__":
    main()
