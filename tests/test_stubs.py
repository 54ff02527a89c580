"""The typed surface cannot drift from the compiled engine: stubs and option defaults."""

from __future__ import annotations

import importlib.util
import inspect
import subprocess
import sys

import numpy as np
import pytest

import adr
from adr import _core, reference
from conftest import random_cloud, skip_without


def keyword_defaults(fn):
    return {
        name: p.default
        for name, p in inspect.signature(fn).parameters.items()
        if p.kind is inspect.Parameter.KEYWORD_ONLY
    }


def test_stub_matches_the_compiled_module(tmp_path):
    if importlib.util.find_spec("mypy") is None:
        skip_without("mypy is not installed; it checks the stub")
    result = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "adr._core"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stdout + result.stderr


def test_build_map_defaults_are_the_engines_defaults():
    assert keyword_defaults(adr.build_map) == _core.default_options()


def test_bias_profile_defaults_are_the_engines_defaults():
    defaults = keyword_defaults(adr.bias_profile)
    engine = _core.default_options()
    assert defaults and set(defaults) <= set(engine)
    assert defaults == {name: engine[name] for name in defaults}


def test_bias_profile_takes_every_option_that_changes_a_profile():
    # Options a profile depends on: what omission, binning, the gate and the reach model read.
    assert set(keyword_defaults(adr.bias_profile)) == {
        "reach",
        "gate",
        "z_bins",
        "deadzone",
        "omit_unstable",
        "f_rate",
        "window",
        "f_omit",
        "turn_deg",
        "min_step",
        "sample_rate",
        "min_bin_samples",
    }


def test_the_python_option_types_are_the_engines_option_list():
    from adr.options import BuildOptions, ProfileOptions

    assert list(BuildOptions.__annotations__) == list(_core.default_options())
    assert set(ProfileOptions.__annotations__) <= set(BuildOptions.__annotations__)
    for name, hint in ProfileOptions.__annotations__.items():
        assert hint == BuildOptions.__annotations__[name]


def test_an_unknown_option_is_a_type_error_naming_it():
    with pytest.raises(TypeError, match="'resolutoin'"):
        adr.build_map(random_cloud(0), omit_unstable=False, resolutoin=64)  # type: ignore[call-arg]
    with pytest.raises(TypeError, match="'resolution'"):
        adr.bias_profile(random_cloud(0), resolution=64)  # type: ignore[call-arg]


def test_reference_defaults_are_the_engines_defaults():
    assert reference.DEFAULTS == _core.default_options()
    assert keyword_defaults(reference.build_map) == _core.default_options()


def test_map_built_with_defaults_reports_the_engines_defaults():
    remap = adr.build_map(random_cloud(0), omit_unstable=False)
    expected = dict(_core.default_options(), omit_unstable=False)
    assert remap.options == expected


def test_options_after_the_data_are_keyword_only():
    with pytest.raises(TypeError):
        adr.build_map(random_cloud(0), None, 64)  # type: ignore[misc]
    with pytest.raises(TypeError):
        adr.bias_profile(random_cloud(0), None, "circle")  # type: ignore[misc]


def test_package_names_its_public_api():
    for name in ("build_map", "bias_profile", "RemapSet", "BiasProfile", "reference"):
        assert name in adr.__all__ and hasattr(adr, name)


def test_engine_apply_returns_float64_arrays_of_the_input_shape():
    remap = adr.build_map(random_cloud(0), omit_unstable=False, resolution=8)
    for u in (np.zeros(3), np.zeros((5, 3)), [0.1, 0.2, 0.3], np.zeros(3, dtype=np.float32)):
        out = remap(u)
        assert isinstance(out, np.ndarray) and out.dtype == np.float64
        assert out.shape == np.shape(u)
