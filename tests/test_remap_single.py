"""One sample through `RemapSet.__call__`: every way of passing it (float64 array, strided or
read-only view, list, tuple, integers) gives bit for bit the row the batch path gives, as a new
float64 array of shape (columns,)."""

import numpy as np
import pytest

from test_runtime_support import person_map, two_axis_map


@pytest.mark.parametrize("lookup", ["nearest", "exact"])
def test_every_form_of_one_sample_gives_the_batch_row(lookup):
    m = person_map(lookup=lookup)
    rng = np.random.default_rng(11)
    u = np.vstack([rng.uniform(-1.2, 1.2, (300, 3)), [[0.0, 0.0, 0.0], [np.nan, 0.1, 0.0]]])
    batch = m(u)
    strided = np.repeat(u, 2, axis=1)[:, ::2]
    for i, row in enumerate(u):
        ro = row.copy()
        ro.setflags(write=False)
        for given in (row, strided[i], ro, row.tolist(), tuple(row.tolist())):
            out = m(given)
            assert isinstance(out, np.ndarray) and out.dtype == np.float64 and out.shape == (3,)
            np.testing.assert_array_equal(out, batch[i])
    assert out is not m(given)  # a fresh array each call
    np.testing.assert_array_equal(m([0, 0, 0]), m(np.zeros(3)))


def test_a_two_axis_map_takes_two_values_and_refuses_three():
    m = two_axis_map()
    u = np.array([[0.3, -0.2], [0.0, 0.5]])
    batch = m(u)
    for i, row in enumerate(u):
        np.testing.assert_array_equal(m(row), batch[i])
        np.testing.assert_array_equal(m(row.tolist()), batch[i])
    for bad in ([0.1, 0.2, 0.3], np.zeros(3), (0.1,)):
        with pytest.raises(ValueError, match="shape"):
            m(bad)


def test_a_sample_of_the_wrong_length_or_type_is_refused():
    m = person_map()
    for bad in ([0.1, 0.2], np.zeros(4), (0.1, 0.2, 0.3, 0.4)):
        with pytest.raises(ValueError, match="shape"):
            m(bad)
    with pytest.raises((TypeError, ValueError)):
        m(["a", 0.0, 0.0])
