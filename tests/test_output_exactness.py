"""Outputs do not depend on how the input is laid out in memory, and never leave U.

Regression tests for two defects found from outside: a Fortran-ordered batch was read in column
order (a zero row mapped to [0, 0.763, 0]), and bilinear lookup returned ±1.0000000000000002.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import adr
from adr.example import example_path
from adr.recording import read_recording


@pytest.fixture(scope="module")
def example():
    xyz, t = read_recording(example_path())
    return xyz, t


@pytest.fixture(scope="module", params=["nearest", "bilinear", "exact"])
def remap(request, example):
    xyz, t = example
    return adr.build_map(xyz, t, lookup=request.param)


def test_fortran_ordered_batch_maps_a_zero_row_to_neutral(example, remap):
    xyz, _ = example
    x, y, z = (xyz[:500, k].copy() for k in range(3))
    x[7] = y[7] = z[7] = 0.0
    fortran = np.vstack([x, y, z]).T  # the reproduction: an F-contiguous (n, 3) array
    assert fortran.flags.f_contiguous and not fortran.flags.c_contiguous
    out = remap(fortran)
    assert out[7].tolist() == [0.0, 0.0, 0.0]
    np.testing.assert_array_equal(out, remap(np.ascontiguousarray(fortran)))


def _layouts(base):
    """The same (n, 3) values in several memory layouts: F order, strided views, reversed rows."""
    n = base.shape[0]
    wide = np.zeros((n, 7))
    wide[:, 1:7:2] = base
    tall = np.zeros((2 * n, 3))
    tall[::2] = base
    yield "fortran", np.asfortranarray(base)
    yield "column stride", wide[:, 1:7:2]
    yield "row stride", tall[::2]
    yield "reversed", base[::-1][::-1]
    yield "transposed twice", base.T.copy().T


@settings(max_examples=60, deadline=None)
@given(
    rows=st.lists(
        st.tuples(*[st.floats(-1.0, 1.0, allow_nan=False) for _ in range(3)]),
        min_size=1,
        max_size=40,
    ),
    zero_at=st.integers(0, 39),
)
def test_every_memory_layout_gives_the_c_contiguous_answer(example, rows, zero_at):
    xyz, t = example
    base = np.array(rows, dtype=np.float64)
    base[zero_at % len(base)] = 0.0
    expected_by_mode = {}
    for lookup in ("nearest", "bilinear", "exact"):
        m = _cached_map(xyz, t, lookup)
        expected = m(np.ascontiguousarray(base))
        expected_by_mode[lookup] = expected
        assert expected[zero_at % len(base)].tolist() == [0.0, 0.0, 0.0]
        for name, arr in _layouts(base):
            np.testing.assert_array_equal(m(arr), expected, err_msg=f"{lookup}, {name}")


_maps: dict = {}


def _cached_map(xyz, t, lookup):
    if lookup not in _maps:
        _maps[lookup] = adr.build_map(xyz, t, lookup=lookup)
    return _maps[lookup]


def test_bilinear_lookup_at_the_reported_point_stays_inside_u(example):
    xyz, t = example
    m = adr.build_map(xyz, t, lookup="bilinear", resolution=161)
    u = np.array([0.5215452084498706, -0.9937316301984638, 0.5207007554334053])
    out = m(u)
    assert np.all(np.abs(out) <= 1.0), out.tolist()
    assert np.all(np.abs(m(u[None, :])) <= 1.0)


@settings(max_examples=40, deadline=None)
@given(resolution=st.integers(8, 200), seed=st.integers(0, 2**32 - 1))
def test_bilinear_outputs_never_leave_u(example, resolution, seed):
    xyz, t = example
    m = adr.build_map(xyz, t, lookup="bilinear", resolution=resolution)
    rng = np.random.default_rng(seed)
    u = rng.uniform(-1.0, 1.0, size=(4000, 3))
    # The corners and edges of U, where the table's outer cells are at the gate boundary.
    edge = rng.uniform(-1.0, 1.0, size=(2000, 3))
    edge[:1000, 0] = np.sign(edge[:1000, 0])
    edge[1000:, 1] = np.sign(edge[1000:, 1])
    out = m(np.vstack([u, edge]))
    assert np.abs(out).max() <= 1.0


def test_the_engine_builds_the_same_map_from_every_layout(example):
    # The engine reads C-ordered samples and times in place and copies any other layout in
    # row order; both must give the map a C-ordered copy gives.
    from adr import _core

    xyz, t = example
    base = np.ascontiguousarray(xyz[:3000])
    times = np.ascontiguousarray(t[:3000])
    strided_t = np.zeros(2 * len(times))
    strided_t[::2] = times
    want_engine, want = _core.build_map(base, times, {})
    u = np.random.default_rng(3).uniform(-1, 1, (200, 3))
    for name, layout in _layouts(base):
        engine, profile = _core.build_map(layout, strided_t[::2], {})
        np.testing.assert_array_equal(profile["hull"], want["hull"], err_msg=name)
        assert profile["speed_bound"] == want["speed_bound"], name
        np.testing.assert_array_equal(engine.apply(u), want_engine.apply(u), err_msg=name)
