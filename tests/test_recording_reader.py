"""Reading recordings: the fast parse gives exactly what was written, and any problem still
gets the careful parse's message naming the file and the line."""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from adr import recording
from adr.recording import read_recording, write_recording


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(1, 300),
    cols=st.sampled_from([2, 3]),
    seed=st.integers(0, 2**32 - 1),
    crlf=st.booleans(),
    bom=st.booleans(),
)
def test_what_is_written_is_read_back_exactly(tmp_path_factory, n, cols, seed, crlf, bom):
    rng = np.random.default_rng(seed)
    xyz = rng.uniform(-1, 1, (n, cols)) * rng.choice([1e-300, 1e-6, 1.0, 3.0], (n, cols))
    xyz.flat[rng.integers(0, xyz.size, 3)] = [np.nan, np.inf, -np.inf]
    t = np.cumsum(rng.uniform(0, 0.1, n))
    path = tmp_path_factory.mktemp("rec") / "r.csv"
    write_recording(path, xyz, t)
    text = path.read_text()
    if crlf:
        text = text.replace("\n", "\r\n")
    path.write_bytes(("\ufeff" if bom else "").encode() + text.encode())
    got_xyz, got_t = read_recording(path)
    np.testing.assert_array_equal(got_xyz, xyz)  # NaN == NaN here, bit-exact otherwise
    np.testing.assert_array_equal(got_t, t)


@pytest.mark.parametrize(
    "bad, message",
    [
        ("0.5,0.1,x,0.0", "line 1002: field 3 (y) is not a number: 'x'"),
        ("0.5,0.1,0.2", "line 1002: 3 fields, expected 4"),
        ("0.5,0.1,0.2,0.3,0.4", "line 1002: 5 fields, expected 4"),
        ("", "line 1002: empty line in the middle of the data"),
        ("0.5,1_000,0.2,0.3", "line 1002: field 2 (x) is not a number: '1_000'"),
    ],
)
def test_a_bad_line_deep_in_a_large_file_is_named(tmp_path, bad, message):
    path = tmp_path / "r.csv"
    write_recording(path, np.zeros((2000, 3)), np.arange(2000) / 60)
    lines = path.read_text().split("\n")
    lines[1001] = bad
    path.write_text("\n".join(lines))
    with pytest.raises(ValueError, match=re.escape(f"{path}: {message}")):
        read_recording(path)


def _large_recording(path, n=30_000):
    """A recording of over 1 MiB, which the engine parses in pieces on the cores."""
    rng = np.random.default_rng(5)
    xyz = rng.uniform(-1, 1, (n, 3))
    xyz[::997] = np.nan
    t = np.cumsum(rng.uniform(0, 0.01, n))
    write_recording(path, xyz, t)
    assert path.stat().st_size > 1 << 20
    return xyz, t


def test_a_file_parsed_in_pieces_is_read_back_exactly(tmp_path):
    xyz, t = _large_recording(tmp_path / "r.csv")
    # The engine's parse itself, not the careful one it would fall back to.
    fast = recording._parse_fast((tmp_path / "r.csv").read_bytes())
    assert fast is not None
    np.testing.assert_array_equal(fast, np.column_stack([t, xyz]))
    got_xyz, got_t = read_recording(tmp_path / "r.csv")
    np.testing.assert_array_equal(got_xyz, xyz)
    np.testing.assert_array_equal(got_t, t)


@pytest.mark.parametrize("where", ["at the cut", "after the cut", "last"])
@pytest.mark.parametrize("bad", ["", "0.5,0.1,0.2", "0.5,0.1,x,0.0"])
def test_a_bad_line_in_any_piece_of_a_large_file_is_named(tmp_path, where, bad):
    path = tmp_path / "r.csv"
    _large_recording(path)
    text = path.read_text()
    lines = text.split("\n")
    # The cut between two pieces falls on the first line end at or after the middle byte.
    middle_line = text.count("\n", 0, len(text) // 2)  # 0-based index of the line holding it
    index = {"at the cut": middle_line + 1, "after the cut": middle_line + 5000, "last": -2}[where]
    index = index % (len(lines) - 1)
    if bad == "" and index == len(lines) - 2:
        index -= 1  # a blank last line is allowed: put the empty line before it
    lines[index] = bad
    path.write_text("\n".join(lines))
    with pytest.raises(ValueError, match=re.escape(f"{path}: line {index + 1}:")):
        read_recording(path)
