"""Shared makers for the runtime tests: maps built from synthetic recordings, and test signals.

This module holds no tests; the runtime test files import from it.
"""

import functools

import numpy as np

import adr
from adr.example import synthetic_recording


def center_out(reach, *, z_reach=0.4, seconds=40.0, rate=60.0, seed=0):
    """A center-out recording of a person whose x–y reach is a disc of radius `reach`.

    Each trial moves from neutral to a random direction at full or partial reach along a
    minimum-jerk profile, holds, and returns. Returns (xyz (n, 3), t (n,)).
    """
    rng = np.random.default_rng(seed)
    n = int(seconds * rate)
    t = np.arange(n) / rate
    xyz = np.zeros((n, 3))
    i = 0
    while i < n:
        a = rng.uniform(0.0, 2.0 * np.pi)
        r = reach * min(1.0, rng.uniform(0.5, 1.4))
        goal = np.array([r * np.cos(a), r * np.sin(a), rng.uniform(-z_reach, z_reach)])
        move = int(rng.uniform(0.6, 1.0) * rate)
        hold = int(rng.uniform(0.2, 0.5) * rate)
        s = np.arange(move) / move
        profile = 10 * s**3 - 15 * s**4 + 6 * s**5
        trial = np.concatenate([profile, np.ones(hold), profile[::-1], np.zeros(hold)])
        seg = trial[:, None] * goal[None, :]
        m = min(len(seg), n - i)
        xyz[i : i + m] = seg[:m]
        i += m
    xyz += rng.normal(0.0, 2e-4, xyz.shape)
    return np.clip(xyz, -1.0, 1.0), t


@functools.cache
def person_map(lookup="exact", deadzone=0.0):
    """The map of the example person (limited, asymmetric reach), built from a minute of play."""
    xyz, t = synthetic_recording(seconds=60.0)
    return adr.build_map(xyz, t, lookup=lookup, deadzone=deadzone)


@functools.cache
def disc_map(reach, z_reach=0.4, seed=0):
    """The exact map of a person whose reach is a disc of radius `reach`, twist ±`z_reach`."""
    xyz, t = center_out(reach, z_reach=z_reach, seed=seed)
    return adr.build_map(xyz, t, lookup="exact")


@functools.cache
def two_axis_map():
    xyz, t = synthetic_recording(seconds=60.0)
    return adr.build_map(xyz[:, :2], t, lookup="exact")


def released(remapper, t0=0.0, rate=100.0):
    """Centres the stick once so the start-up interlock lets go; returns the next free time."""
    remapper.step([0.0, 0.0, 0.0], t0)
    assert not remapper.state.interlocked
    return t0 + 1.0 / rate


def glide(remapper, start, end, t0, *, seconds=1.0, rate=100.0):
    """Moves the stick in a straight line from `start` to `end`, slowly, one tick per 1/rate s.

    Returns (inputs (n, 3), times (n,), outputs (n, 3)); the last input is exactly `end`.
    """
    n = max(2, int(round(seconds * rate)))
    s = np.linspace(0.0, 1.0, n)[:, None]
    u = (1.0 - s) * np.asarray(start, dtype=float) + s * np.asarray(end, dtype=float)
    t = t0 + np.arange(n) / rate
    out = np.array([remapper.step(ui, ti) for ui, ti in zip(u, t)])
    return u, t, out


def tremor_signal(
    rate, *, seconds=8.0, tremor=(2.0, 6.0), amplitude=0.03, jitter=0.0, noise=0.0, seed=0
):
    """A slow reach out of neutral with a 12 Hz tremor burst over `tremor` (s), at `rate` Hz.

    `jitter` moves each timestamp by up to that fraction of a period (an uneven loop), keeping
    them increasing; `noise` adds Gaussian sensor noise of that standard deviation.
    Returns (xyz (n, 3), t (n,)).
    """
    rng = np.random.default_rng(seed)
    n = int(seconds * rate)
    t = np.arange(n) / rate
    if jitter:
        t = t + rng.uniform(-jitter, jitter, n) / rate
        t[0] = 0.0
    x = 0.2 * (1.0 - np.cos(2 * np.pi * 0.15 * t))
    y = 0.1 * np.sin(2 * np.pi * 0.13 * t)
    z = 0.1 * np.sin(2 * np.pi * 0.1 * t)
    wobble = np.where(
        (t >= tremor[0]) & (t < tremor[1]), amplitude * np.sin(2 * np.pi * 12.0 * t), 0.0
    )
    xyz = np.column_stack([x + wobble, y - 0.6 * wobble, z])
    if noise:
        xyz = xyz + rng.normal(0.0, noise, xyz.shape)
    return xyz, t
