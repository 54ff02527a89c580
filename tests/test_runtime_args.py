"""Bad constructor arguments are refused with an error that names the argument."""

import numpy as np
import pytest

import adr
from test_runtime_support import person_map, two_axis_map


@pytest.mark.parametrize(
    "options, name",
    [
        (dict(smoothing=True, smooth_window=0.0), "smooth_window"),
        (dict(smoothing=True, smooth_window=11.0), r"smooth_window must be in \(0, 10\] s"),
        (dict(smoothing=True, smooth_window=float("nan")), "smooth_window"),
        (dict(smoothing="lowpass", cutoff=0.0), "cutoff"),
        (dict(smoothing="lowpass", cutoff=1e6), r"cutoff must be in \(0, 1000\] Hz"),
        (dict(smoothing="one_euro", min_cutoff=-1.0), "min_cutoff"),
        (dict(smoothing="one_euro", beta=-1.0), "beta"),
        (dict(smoothing="one_euro", d_cutoff=float("inf")), "d_cutoff"),
        (dict(smoothing="kalman"), "smoothing must be"),
        (dict(smoothing=True, alpha=1.5), "alpha"),
        (dict(smoothing=True, alpha="sometimes"), "alpha"),
        (dict(window=2**40), r"window must be between 1 and 100000"),
        (dict(f_rate=1e9), r"f_rate must be in \(0, 10000"),
        (dict(smoothing=True, f_lower=20.0, f_upper=20.0), "f_lower"),
        (dict(smoothing=True, f_lower=25.0, f_upper=20.0), "f_upper"),
        (dict(smoothing=True, f_lower=-1.0), "f_lower"),
        (dict(max_hold=-0.1), "max_hold"),
        (dict(max_hold=0.0), "max_hold"),
        (dict(max_hold=float("nan")), "max_hold"),
        (dict(decay=0.0), "decay"),
        (dict(decay=-1.0), "decay"),
        (dict(speed_margin=0.0), "speed_margin"),
        (dict(f_rate=0.0), "f_rate"),
        (dict(window=0), "window"),
        (dict(turn_deg=0.0), "turn_deg"),
        (dict(turn_deg=200.0), "turn_deg"),
    ],
)
def test_bad_option_is_a_value_error_naming_it(options, name):
    with pytest.raises(ValueError, match=name):
        adr.Remapper(person_map(), **options)


def test_k_in_ticks_is_gone():
    # A count of ticks means a different time at every rate; the window is smooth_window (s).
    with pytest.raises(TypeError, match=r"\bk\b"):
        adr.Remapper(person_map(), smoothing=True, k=20)


@pytest.mark.parametrize(
    "name, value",
    [
        ("max_hold", True),
        ("smooth_window", True),
        ("f_lower", False),
        ("window", True),
        ("speed_margin", np.True_),
        ("alpha", True),
    ],
)
def test_a_boolean_is_not_taken_for_a_number(name, value):
    with pytest.raises(ValueError, match=rf"{name} must be"):
        adr.Remapper(person_map(), smoothing=True, **{name: value})


@pytest.mark.parametrize("remap", [None, 42, "home", [0.1, 0.2], np.zeros(3)], ids=repr)
def test_non_remapset_is_a_type_error_saying_what_is_needed(remap):
    with pytest.raises(TypeError, match="RemapSet"):
        adr.Remapper(remap)


def test_non_remapset_context_is_a_type_error_naming_the_context():
    with pytest.raises(TypeError, match="'street'.*RemapSet"):
        adr.Remapper({"home": person_map(), "street": "not a map"})


def test_no_maps_is_a_value_error():
    with pytest.raises(ValueError, match="at least one map"):
        adr.Remapper({})


def test_maps_with_different_axes_are_refused():
    with pytest.raises(ValueError, match="axes"):
        adr.Remapper({"home": person_map(), "flat": two_axis_map()})


def test_single_map_is_the_default_context():
    r = adr.Remapper(person_map())
    assert r.context == "default" and list(r.contexts) == ["default"]
