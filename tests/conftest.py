"""Shared pytest fixtures."""

import os
import select
import shutil
import subprocess

import pytest

#: Set (to 1) by CI: there, a test that needs something from the environment (Xvfb, Chromium,
#: mypy, a guest kernel) fails when it is missing instead of skipping, so a broken look-up
#: cannot pass green.
REQUIRE_ENV = "ADR_REQUIRE_ENV"


def skip_without(what: str) -> None:
    """Skips the running test because ``what`` is missing from the environment, or fails it
    when ``ADR_REQUIRE_ENV`` is set (as in CI)."""
    if os.environ.get(REQUIRE_ENV, "") not in ("", "0"):
        pytest.fail(f"{what} ({REQUIRE_ENV} is set, so this test may not skip)", pytrace=False)
    pytest.skip(what)


UINPUT = "/dev/uinput"


def pytest_configure(config):
    config.addinivalue_line(
        "markers",
        "uinput: needs a writable /dev/uinput (a kernel with the uinput module); "
        ".ci/run runs these in a virtme-ng guest",
    )


def pytest_collection_modifyitems(config, items):
    if os.access(UINPUT, os.W_OK):
        return
    skip = pytest.mark.skip(
        reason=f"{UINPUT} is missing or not writable here (this kernel has no uinput); "
        ".ci/run runs these tests in a virtme-ng guest with .ci/uinput-guest"
    )
    for item in items:
        if "uinput" in item.keywords:
            item.add_marker(skip)


@pytest.fixture(scope="session")
def _xvfb():
    """One virtual X server (Xvfb) for the whole run; its display name, e.g. ":3"."""
    exe = shutil.which("Xvfb")
    if exe is None:
        skip_without("Xvfb is not installed; window tests need a virtual display")
    read_end, write_end = os.pipe()
    proc = subprocess.Popen(
        [exe, "-displayfd", str(write_end), "-screen", "0", "1024x768x24", "-nolisten", "tcp"],
        pass_fds=(write_end,),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    os.close(write_end)
    try:
        ready, _, _ = select.select([read_end], [], [], 20.0)
        number = os.read(read_end, 16).decode().strip() if ready else ""
        if not number.isdigit():
            raise RuntimeError("Xvfb did not report a display number within 20 s")
        yield f":{number}"
    finally:
        os.close(read_end)
        proc.terminate()
        proc.wait(timeout=10)


@pytest.fixture
def x_display(_xvfb, monkeypatch):
    """A virtual X display for a window test: DISPLAY names it during that test only.

    Skips only when Xvfb is not installed (and fails then under ``ADR_REQUIRE_ENV``).
    """
    monkeypatch.setenv("DISPLAY", _xvfb)
    return _xvfb


# --------------------------------------------------------------------------------------------
# Data for the engine tests: joystick recordings, point clouds and hypothesis strategies.
#
# * ``center_out_recording``: what the 3D center-out task records from a person with limited,
#   asymmetric reach: reaches towards targets that stop at the edge of the person's reach, rests
#   at neutral, a little sensor noise, at 60 Hz with (optionally jittered) timestamps.
# * ``random_cloud``: plain random points (no time order), for geometry. Successive points jump
#   about, so they read as unstable; build clouds with ``omit_unstable=False``.
#
# Both are seeded and cached; the cached arrays are read-only, so no test can change them for
# another.

import functools  # noqa: E402

import numpy as np  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

RATE = 60.0  # Hz, the rate of the recordings


def _frozen(*arrays):
    for a in arrays:
        a.setflags(write=False)
    return arrays if len(arrays) > 1 else arrays[0]


def reach_limit(rng):
    """A random asymmetric reach function: maximum x–y deflection per direction (0.25 to 0.95)."""
    base = rng.uniform(0.4, 0.7)
    c1, p1 = rng.uniform(0.05, 0.2), rng.uniform(0, 2 * np.pi)
    c2, p2 = rng.uniform(0.0, 0.06), rng.uniform(0, 2 * np.pi)

    def limit(a):
        r = base + c1 * np.cos(a - p1) + c2 * np.cos(2 * (a - p2))
        return np.clip(r, 0.25, 0.95)

    return limit


@functools.lru_cache(maxsize=64)
def center_out_recording(
    seed: int,
    seconds: float = 60.0,
    *,
    z_range: tuple[float, float] = (-0.4, 0.6),
    jitter: float = 0.0,
    noise: float = 3e-4,
    two_axis: bool = False,
):
    """(xyz, t) of a seeded center-out game: reach, hold, return to neutral, rest, repeat.

    The limb follows its target with a first-order lag and cannot pass ``reach_limit``; twist
    follows its own target in ``z_range``. ``jitter`` (a fraction of the sample period) makes the
    timestamps uneven but still increasing.
    """
    rng = np.random.default_rng(seed)
    limit = reach_limit(rng)
    n = int(seconds * RATE)
    xyz = np.zeros((n, 3))
    pos = np.zeros(3)
    target = np.zeros(3)
    switch = 0
    for i in range(n):
        if i >= switch:
            if target[:2].any():
                target = np.array([0.0, 0.0, rng.uniform(*z_range) * rng.uniform(0, 1)])
                switch = i + int(rng.uniform(0.4, 1.0) * RATE)
            else:
                a = rng.uniform(0, 2 * np.pi)
                r = min(1.0, rng.uniform(0.4, 1.5)) * float(limit(a))
                target = np.array([r * np.cos(a), r * np.sin(a), rng.uniform(*z_range)])
                switch = i + int(rng.uniform(1.2, 2.5) * RATE)
        pos += 0.1 * (target - pos)
        r_xy = np.hypot(pos[0], pos[1])
        lim = float(limit(np.arctan2(pos[1], pos[0])))
        if r_xy > lim:
            pos[:2] *= lim / r_xy
        xyz[i] = pos + rng.normal(0.0, noise, 3)
    xyz = np.clip(xyz, -1.0, 1.0)
    t = np.arange(n) / RATE + 10.0
    if jitter:
        t = t + rng.uniform(-jitter / 2, jitter / 2, n) / RATE
    if two_axis:
        xyz = np.ascontiguousarray(xyz[:, :2])
    return _frozen(xyz, t)


@functools.lru_cache(maxsize=64)
def random_cloud(
    seed: int,
    n: int = 1500,
    *,
    centre: tuple[float, float] | None = None,
    z_range: tuple[float, float] = (-0.5, 0.7),
    two_axis: bool = False,
):
    """n random points in an ellipse of random size and tilt, with z uniform in z_range.

    The ellipse is centred at ``centre`` (default: a random point near the origin, so the origin
    may be inside the cloud, near its edge or outside it).
    """
    rng = np.random.default_rng(seed)
    cx, cy = centre if centre is not None else rng.uniform(-0.3, 0.3, 2)
    a, b = rng.uniform(0.15, 0.6, 2)
    tilt = rng.uniform(0, np.pi)
    rad = np.sqrt(rng.uniform(0, 1, n))
    ang = rng.uniform(0, 2 * np.pi, n)
    ex, ey = a * rad * np.cos(ang), b * rad * np.sin(ang)
    x = cx + ex * np.cos(tilt) - ey * np.sin(tilt)
    y = cy + ex * np.sin(tilt) + ey * np.cos(tilt)
    z = rng.uniform(*z_range, n)
    xyz = np.clip(np.column_stack([x, y, z]), -1.0, 1.0)
    if two_axis:
        xyz = np.ascontiguousarray(xyz[:, :2])
    return _frozen(xyz)


def lattice(spacing: float, keep, z: float = 0.0):
    """Points of a square lattice over [-1, 1]^2 (through the origin) where keep(x, y) holds."""
    g = np.arange(-int(1 / spacing), int(1 / spacing) + 1) * spacing
    g = g[np.abs(g) <= 1.0]
    x, y = np.meshgrid(g, g, indexing="ij")
    x, y = x.ravel(), y.ravel()
    sel = keep(x, y)
    return np.column_stack([x[sel], y[sel], np.full(np.count_nonzero(sel), z)])


def probe_inputs(seed: int, n: int = 4000, columns: int = 3):
    """Inputs to apply a map to: inside U, a little outside it, on its faces, and non-finite."""
    rng = np.random.default_rng(seed)
    u = rng.uniform(-1.0, 1.0, (n, columns))
    u[: n // 8] *= 1.3  # some beyond the cube, to be clipped
    u[n // 8 : n // 4] *= 0.05  # near neutral
    face = rng.integers(0, columns, n // 16)
    u[n // 4 : n // 4 + n // 16][np.arange(n // 16), face] = rng.choice([-1.0, 1.0], n // 16)
    u[-8:] = 0.0
    u[-7, 0], u[-6, 1], u[-5, columns - 1] = np.nan, np.inf, -np.inf
    u[-4, :2] = 1e-12  # tiny but not zero
    return u


seeds = st.integers(min_value=0, max_value=2**31 - 1)

#: Build options in the ranges the engine accepts.
map_options = st.fixed_dictionaries(
    {
        "gate": st.sampled_from(["square", "circle"]),
        "lookup": st.sampled_from(["nearest", "bilinear", "exact"]),
        "resolution": st.integers(2, 40),
        "z_bins": st.integers(1, 6),
        "deadzone": st.one_of(st.just(0.0), st.floats(0.0, 0.2)),
        "max_gain": st.one_of(st.none(), st.floats(1.0, 10.0)),
        "gamma": st.one_of(st.just(1.0), st.floats(0.3, 3.0)),
        "anti_deadzone": st.one_of(st.just(0.0), st.floats(0.0, 0.5)),
        "twist": st.sampled_from(["stretch", "keep"]),
        "twist_deadzone": st.one_of(st.just(0.0), st.floats(0.0, 0.2)),
        "blend": st.one_of(st.just(0.0), st.floats(0.0, 1.0)),
    }
)


@pytest.fixture(scope="session")
def small_study(tmp_path_factory):
    """A simulated person's study folder with training and a 25-target baseline (the map is
    built from it), for the tuner's tests: the folder's path."""
    from adr.sim.presets import make_participant
    from adr.task import TaskOptions, run_protocol

    folder = tmp_path_factory.mktemp("study") / "P1"
    options = TaskOptions(participant="P1", seed=0, targets=25, training_targets=5)
    for phase in ("training", "baseline"):
        run_protocol(folder, options, make_participant("full", seed=0), phase=phase)
    return folder
