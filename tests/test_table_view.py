"""The map's table is handed out as a read-only view of the engine's memory, not a copy."""

import numpy as np
import pytest

import adr
from adr import reference
from adr.example import example_path
from adr.recording import read_recording


@pytest.fixture(scope="module")
def remap():
    xyz, t = read_recording(example_path())
    return adr.build_map(xyz, t, resolution=40)


def test_table_is_a_view_of_the_engine_memory(remap):
    again = remap.engine.table()
    assert np.shares_memory(remap.table, again)
    assert not remap.table.flags.owndata


@pytest.mark.parametrize(
    "make_view",
    [
        lambda t: t,
        lambda t: t.view(),
        lambda t: t[1:, ::2],
        lambda t: np.asarray(t),
        lambda t: t.reshape(-1),
        lambda t: t.T,
    ],
    ids=["table", "view", "slice", "asarray", "reshape", "transpose"],
)
def test_no_writeable_view_can_escape(remap, make_view):
    before = remap.table.copy()
    view = make_view(remap.table)
    with pytest.raises(ValueError):
        view.setflags(write=True)
    with pytest.raises(ValueError):
        view[...] = 0.0
    np.testing.assert_array_equal(remap.table, before)


def test_table_outlives_its_map():
    xyz, t = read_recording(example_path())
    table = adr.build_map(xyz, t, resolution=24).table
    expected = reference.build_map(xyz, t, resolution=24).table
    np.testing.assert_allclose(table, expected, atol=1e-9)
