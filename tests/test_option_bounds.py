"""Every size option has an upper bound, refused with a ValueError that states the range, and no
option combination makes a build or a tick run unbounded.

Measured on the old engine: build_map(window=2**40) aborted the process on allocation,
window=2**63-1 raised pyo3's PanicException (which `except Exception` does not catch), and
f_rate=1e9 with window=10**8 ran for minutes ignoring Ctrl-C.
"""

import subprocess
import sys
import textwrap

import numpy as np
import pytest

import adr
from adr import reference as ref


def recording(n=600, rate=60.0):
    t = np.arange(n) / rate
    xyz = np.column_stack([0.3 * np.sin(t), 0.3 * np.cos(t) - 0.3, 0.1 * np.sin(3 * t)])
    return xyz, t


def in_child(code, seconds=60.0):
    """Runs `code` in a fresh interpreter (so an abort cannot take the test run down);
    returns (returncode, stderr)."""
    prelude = "import numpy as np, adr\nt = np.arange(600) / 60.0\n"
    prelude += "xyz = np.column_stack([0.3 * np.sin(t), 0.3 * np.cos(t) - 0.3, 0.1 * np.sin(t)])\n"
    p = subprocess.run(
        [sys.executable, "-c", prelude + textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=seconds,
    )
    return p.returncode, p.stderr


@pytest.mark.parametrize(
    "options, message",
    [
        (dict(window=2**40), r"window must be between 1 and 100000"),
        (dict(window=2**63 - 1), r"window must be between 1 and 100000"),
        (dict(window=2**64), r"window is out of range"),
        (dict(window=-(2**70)), r"window is out of range"),
        (dict(f_rate=1e9, window=10**8), r"f_rate must be in \(0, 10000"),
        (dict(f_rate=float("inf")), r"f_rate must be in \(0, 10000"),
        (dict(min_bin_samples=10**12), r"min_bin_samples must be between 0 and 1000000000"),
        (dict(resolution=2**62), r"resolution must be between 2 and 4096"),
        (dict(z_bins=2**62), r"z_bins must be between 1 and 256"),
    ],
    ids=repr,
)
def test_absurd_size_is_a_value_error_stating_the_range(options, message):
    code = f"""
        try:
            adr.build_map(xyz, t, **{options!r})
        except ValueError as e:
            print(e)
            raise SystemExit(3)
    """
    rc, err = in_child(code)
    assert rc == 1 or rc == 3, err  # not a signal (negative) and not a PanicException (1)
    assert "PanicException" not in err and "panicked" not in err
    with pytest.raises(ValueError, match=message):
        adr.build_map(*recording(), **options)


@pytest.mark.parametrize(
    "name, value",
    [
        ("max_gain", True),
        ("z_bins", True),
        ("resolution", True),
        ("deadzone", False),
        ("window", True),
        ("f_rate", np.True_),
        ("min_bin_samples", False),
    ],
)
def test_a_boolean_is_not_taken_for_a_number(name, value):
    with pytest.raises(ValueError, match=rf"{name} must be a number, not a boolean"):
        adr.build_map(*recording(), **{name: value})


def test_omit_unstable_still_takes_a_boolean():
    m = adr.build_map(*recording(), omit_unstable=False)
    assert m.options["omit_unstable"] is False


def test_the_largest_rate_and_window_allowed_build_promptly_and_match_the_reference():
    # Every raw interval spans about 170 resampled steps at 10 kHz; each is skipped in one go.
    xyz, t = recording()
    opts = dict(f_rate=10_000.0, window=100_000)
    rc, err = in_child(f"adr.build_map(xyz, t, omit_unstable=True, **{opts!r})", seconds=20.0)
    assert rc == 0, err
    engine = adr.bias_profile(xyz, t, **opts)
    expected = ref.inflection_frequency(xyz[:, :2], t, **opts)
    assert engine.n_omitted_unstable == int(np.sum(expected > 8.0))
