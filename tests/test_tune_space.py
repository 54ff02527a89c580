"""The tuner's search space: the defaults point is the engine's defaults, encode and decode
agree, and every point of the space is options the engine and the runtime accept."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import adr
from adr.options import defaults
from adr.runtime import Remapper
from adr.tune import space

D = len(space.DIMS)
points = st.lists(st.floats(0.0, 1.0), min_size=D, max_size=D).map(np.array)


def recording():
    n = 1200
    t = np.arange(n) / 60.0
    a = np.linspace(0, 12 * np.pi, n)
    r = 0.6 + 0.2 * np.sin(a / 5)
    xyz = np.column_stack([r * np.cos(a), r * np.sin(a), 0.5 * np.sin(a / 3)])
    return np.clip(xyz, -1, 1), t


def test_the_defaults_point_is_the_engines_defaults_without_smoothing():
    c = space.decode(space.defaults_point())
    engine = defaults()
    assert c.map_options == {k: engine[k] for k in c.map_options}
    assert set(c.map_options) == {
        "max_gain",
        "gamma",
        "anti_deadzone",
        "deadzone",
        "blend",
        "lookup",
        "reach",
        "f_omit",
    }
    assert c.runtime_options == {"smoothing": False}
    assert c.label() == "the defaults"


def test_hand_worked_coordinates():
    dims = {d.name: d for d in space.DIMS}
    # log scale: the geometric middle of 1 .. 10 is sqrt(10)
    assert dims["max_gain"].value(0.5) == pytest.approx(math.sqrt(10), rel=1e-6)
    assert dims["max_gain"].coordinate(5.0) == pytest.approx(math.log(5) / math.log(10))
    assert dims["blend"].value(0.25) == 0.25
    assert dims["deadzone"].value(1.0) == 0.15
    # three choices: [0, 1/3) -> the first, centre 1/6
    assert dims["lookup"].value(0.3) == "nearest" and dims["lookup"].value(0.34) == "bilinear"
    assert dims["lookup"].value(1.0) == "exact"
    assert dims["lookup"].coordinate("bilinear") == pytest.approx(0.5)
    assert dims["smoothing"].coordinate("lowpass") == pytest.approx(3.5 / 4)


@settings(max_examples=60, deadline=None)
@given(points)
def test_decode_then_encode_is_the_snapped_point(u):
    c = space.decode(u)
    back = space.encode(c)
    snapped = space.snap(u)
    for j, d in enumerate(space.DIMS):
        active = d.kind == "build" or d.name == "smoothing" or d.name in c.runtime_options
        if active:  # a filter parameter of a filter not chosen goes back to its default
            assert back[j] == pytest.approx(snapped[j], abs=1e-5), d.name
    assert space.decode(back) == c
    assert np.array_equal(space.snap(snapped), snapped)


def test_decode_keeps_only_the_chosen_filters_parameters():
    u = space.defaults_point().copy()
    j = space.names().index("smoothing")
    for filt, params in space.FILTER_PARAMS.items():
        u[j] = space.DIMS[j].coordinate(filt)
        ro = space.decode(u).runtime_options
        assert ro["smoothing"] == filt and set(ro) == {"smoothing", *params}


def test_every_range_edge_is_accepted_by_the_engine_and_the_runtime():
    xyz, t = recording()
    for d in space.DIMS:
        values = d.choices or (d.low, d.high)
        for v in values:
            u = space.defaults_point().copy()
            j = space.names().index(d.name)
            u[j] = d.coordinate(v)
            if d.kind == "runtime" and d.name != "smoothing":  # choose the filter it belongs to
                filt = next(f for f, ps in space.FILTER_PARAMS.items() if d.name in ps)
                k = space.names().index("smoothing")
                u[k] = space.DIMS[k].coordinate(filt)
            c = space.decode(u)
            remap = adr.build_map(xyz, t, **c.map_options)
            ctrl = Remapper(remap, **c.runtime_options)
            assert np.all(np.isfinite(ctrl.step([0.0, 0.0, 0.0], 0.0)))


def test_ranges_lie_inside_the_options_own_bounds():
    xyz, t = recording()
    # Just outside the engine's bounds is refused, so the ranges above are the engine's to keep.
    for name, bad in (
        ("max_gain", 0.99),
        ("gamma", 0.0),
        ("deadzone", 1.0),
        ("blend", 1.01),
        ("anti_deadzone", 1.0),
        ("f_omit", -1.0),
    ):
        with pytest.raises(ValueError, match=name):
            adr.build_map(xyz, t, **{name: bad})
    dims = {d.name: d for d in space.DIMS}
    assert dims["max_gain"].low >= 1.0 and dims["gamma"].low > 0
    assert 0 <= dims["deadzone"].low and dims["deadzone"].high < 1
    assert 0 <= dims["anti_deadzone"].low and dims["anti_deadzone"].high < 1
    assert (dims["blend"].low, dims["blend"].high) == (0.0, 1.0)
    assert set(dims["reach"].choices) == set(adr.REACH_MODELS)


@pytest.mark.parametrize(
    "bad, message",
    [
        ({"map_options": {"resolution": 80}}, "not in the search space: resolution"),
        ({"map_options": {"max_gain": 50.0}}, r"max_gain must be in \[1.0, 10.0\]"),
        ({"map_options": {"lookup": "cubic"}}, "lookup must be one of"),
        ({"runtime_options": {"smoothing": "kalman"}}, "smoothing must be one of"),
        ({"options": {}}, "map_options and runtime_options"),
    ],
)
def test_encode_refuses_what_is_not_in_the_space(bad, message):
    with pytest.raises(ValueError, match=message):
        space.encode(bad)


def test_decode_refuses_a_point_of_the_wrong_shape():
    with pytest.raises(ValueError, match=f"{D} finite coordinates"):
        space.decode(np.zeros(D - 1))
    with pytest.raises(ValueError, match="finite"):
        space.decode(np.full(D, np.nan))


def test_encode_takes_true_as_the_moving_average():
    u = space.encode({"runtime_options": {"smoothing": True}})
    assert space.decode(u).runtime_options["smoothing"] == "moving_average"
