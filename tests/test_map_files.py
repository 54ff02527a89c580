"""Map files and pickles: round trips give the same map; damaged or foreign files are refused.

A map file is an .npz without pickled objects: a format tag, a version, the map's parts (hulls,
twist reach, options, profile), its tables and a SHA-256 checksum of all of them. Loading checks
the checksum and rebuilds the tables from the parts, so a file whose checksum was recomputed
after an edit is refused too.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import pickle
import zipfile

import numpy as np
import pytest

import adr
from conftest import center_out_recording, probe_inputs


@pytest.fixture(scope="module")
def remap():
    xyz, t = center_out_recording(2, 30.0)
    return adr.build_map(xyz, t, resolution=12, z_bins=3)


@pytest.fixture
def saved(remap, tmp_path):
    path = tmp_path / "map.npz"
    remap.save(path)
    return path


def assert_same_map(a, b):
    assert a == b
    np.testing.assert_array_equal(a.table, b.table)
    assert a.options == b.options
    assert a.profile == b.profile
    u = probe_inputs(1, columns=a.columns)
    np.testing.assert_array_equal(a(u), b(u))


MAPS = {
    "defaults": dict(),
    "circle_exact_full_stretch": dict(
        gate="circle",
        lookup="exact",
        max_gain=None,
        deadzone=0.05,
        anti_deadzone=0.1,
        gamma=1.5,
        resolution=10,
    ),
    "bilinear_blend_keep": dict(
        lookup="bilinear", blend=0.7, twist="keep", twist_deadzone=0.1, z_bins=4, resolution=20
    ),
}


# ----------------------------------------------------------------------------- round trips


@pytest.mark.parametrize("name", sorted(MAPS))
def test_save_then_load_gives_the_same_map(name, tmp_path):
    xyz, t = center_out_recording(3, 30.0)
    remap = adr.build_map(xyz, t, **MAPS[name])
    remap.save(tmp_path / "m.npz")
    assert_same_map(adr.RemapSet.load(tmp_path / "m.npz"), remap)


def test_two_axis_map_survives_save_and_load(tmp_path):
    xyz, t = center_out_recording(3, 30.0, two_axis=True)
    remap = adr.build_map(xyz, t, resolution=16)
    remap.save(str(tmp_path / "m.npz"))  # a str path works as well as a Path
    loaded = adr.RemapSet.load(str(tmp_path / "m.npz"))
    assert loaded.columns == 2
    assert_same_map(loaded, remap)


@pytest.mark.parametrize("protocol", range(2, pickle.HIGHEST_PROTOCOL + 1))
def test_pickle_round_trip_gives_the_same_map(remap, protocol):
    assert_same_map(pickle.loads(pickle.dumps(remap, protocol=protocol)), remap)


def test_two_axis_map_survives_pickling():
    xyz, t = center_out_recording(3, 30.0, two_axis=True)
    remap = adr.build_map(xyz, t, resolution=16, lookup="bilinear")
    assert_same_map(pickle.loads(pickle.dumps(remap)), remap)


def test_map_file_holds_no_pickled_objects(saved):
    with np.load(saved, allow_pickle=False) as z:
        kinds = {k: z[k].dtype.kind for k in z.files}
    assert "O" not in kinds.values()
    assert {"format", "version", "checksum", "table", "options", "profile"} <= set(kinds)


def test_saving_over_a_map_replaces_it_and_leaves_no_temporary_file(remap, tmp_path):
    other = adr.build_map(*center_out_recording(4, 30.0), resolution=8)
    path = tmp_path / "m.npz"
    other.save(path)
    remap.save(path)
    assert os.listdir(tmp_path) == ["m.npz"]
    assert_same_map(adr.RemapSet.load(path), remap)


def test_failed_save_leaves_the_previous_file_intact(remap, saved, monkeypatch):
    before = saved.read_bytes()

    def half_written(f, **arrays):
        f.write(b"PK\x03\x04 half a zip")
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez", half_written)
    other = adr.build_map(*center_out_recording(4, 30.0), resolution=8)
    with pytest.raises(OSError, match="disk full"):
        other.save(saved)
    assert saved.read_bytes() == before
    assert os.listdir(saved.parent) == [saved.name]


def test_loading_a_missing_file_names_it(tmp_path):
    with pytest.raises(FileNotFoundError, match="nothing.npz"):
        adr.RemapSet.load(tmp_path / "nothing.npz")


# --------------------------------------------------------------------- damaged files


def refused(path, match="."):
    with pytest.raises(ValueError, match=match) as info:
        adr.RemapSet.load(path)
    assert os.fspath(path) in str(info.value)  # the message names the file
    return str(info.value)


@pytest.mark.parametrize("keep", [0.0, 0.001, 0.3, 0.6, 0.9, 0.999])
def test_truncated_file_is_refused(saved, keep):
    raw = saved.read_bytes()
    saved.write_bytes(raw[: int(len(raw) * keep)])
    refused(saved)


def test_file_cut_short_by_one_byte_is_refused(saved):
    saved.write_bytes(saved.read_bytes()[:-1])
    refused(saved)


def member_span(path, name):
    """Byte range of one member's stored data inside the zip."""
    with zipfile.ZipFile(path) as z:
        info = z.getinfo(name)
    raw = path.read_bytes()
    start = (
        info.header_offset
        + 30
        + int.from_bytes(raw[info.header_offset + 26 : info.header_offset + 28], "little")
        + int.from_bytes(raw[info.header_offset + 28 : info.header_offset + 30], "little")
    )
    return start, start + info.compress_size


@pytest.mark.parametrize(
    "member",
    ["table.npy", "profile.npy", "hull_0.npy", "checksum.npy", "options.npy", "version.npy"],
)
def test_flipped_byte_in_the_stored_data_is_refused(saved, member):
    start, end = member_span(saved, member)
    raw = bytearray(saved.read_bytes())
    raw[(start + end) // 2] ^= 0x10
    saved.write_bytes(bytes(raw))
    refused(saved)


def test_any_flipped_byte_is_refused_or_changes_nothing(tmp_path):
    small = adr.build_map(*center_out_recording(2, 30.0), resolution=4, z_bins=1)
    path = tmp_path / "small.npz"
    small.save(path)
    raw = path.read_bytes()
    # The first members' local headers, the end of the file (central directory and its end
    # records) byte by byte, and a sample of everything else.
    with zipfile.ZipFile(path) as z:
        starts = [i.header_offset for i in z.infolist()[:2]]
    positions = {p for s in starts for p in range(s, s + 64)} | set(range(len(raw) - 400, len(raw)))
    positions |= set(np.random.default_rng(0).integers(0, len(raw), 200).tolist())
    damaged = tmp_path / "damaged.npz"
    for pos in sorted(positions):
        flipped = bytearray(raw)
        flipped[pos] ^= 0x01
        damaged.write_bytes(bytes(flipped))
        try:
            loaded = adr.RemapSet.load(damaged)
        except ValueError:
            continue
        assert loaded == small, f"byte {pos} changed the map without being noticed"


def test_plain_text_file_is_refused(tmp_path):
    path = tmp_path / "notes.npz"
    path.write_text("t,x,y,z\n0,0,0,0\n")
    refused(path)


def test_empty_file_is_refused(tmp_path):
    path = tmp_path / "empty.npz"
    path.write_bytes(b"")
    refused(path)


def test_zip_of_other_files_is_refused(tmp_path):
    path = tmp_path / "other.npz"
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("readme.txt", "hello")
    refused(path)


def test_single_npy_array_is_refused(tmp_path):
    path = tmp_path / "array.npz"
    with open(path, "wb") as f:
        np.save(f, np.arange(10.0))
    refused(path)


def test_foreign_npz_is_refused(tmp_path):
    path = tmp_path / "foreign.npz"
    np.savez(path, weights=np.random.default_rng(0).normal(size=(5, 5)), labels=np.arange(5))
    refused(path, "not an adr map file")


def test_npz_with_another_format_tag_is_refused(tmp_path):
    path = tmp_path / "tagged.npz"
    np.savez(path, format=np.array("other-map"), version=np.array(1))
    refused(path, "format")


@pytest.mark.parametrize(
    "version",
    [np.array(2), np.array(0), np.array([1, 2]), np.array("one"), np.array(1.5)],
    ids=["2", "0", "vector", "text", "1.5"],
)
def test_map_file_of_another_version_is_refused(remap, saved, version):
    arrays = read_arrays(saved)
    arrays["version"] = version
    write_with_checksum(saved, arrays)
    refused(saved, "version")


class _Trap:
    """Unpickling this would create a file: a stand-in for code run by a malicious file."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (open, (self.marker, "w"))


def test_pickled_objects_in_a_file_are_never_unpickled(saved, tmp_path):
    marker = tmp_path / "code-ran"
    arrays = read_arrays(saved)
    trap = np.empty(1, dtype=object)
    trap[0] = _Trap(str(marker))
    arrays["profile"] = trap
    write_with_checksum(saved, arrays)
    refused(saved)
    assert not marker.exists()


def test_pickle_file_is_never_unpickled(tmp_path):
    marker = tmp_path / "code-ran"
    path = tmp_path / "map.npz"
    path.write_bytes(pickle.dumps(_Trap(str(marker))))
    refused(path)
    assert not marker.exists()


# ---------------------------------------- edits with a recomputed checksum are still refused


def read_arrays(path):
    with np.load(path, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def checksum(arrays):
    """The file's checksum: SHA-256 over the entries by name (name, dtype, shape, bytes)."""
    h = hashlib.sha256()
    for key in sorted(k for k in arrays if k != "checksum"):
        a = np.ascontiguousarray(arrays[key])
        h.update(key.encode())
        h.update(str(a.dtype).encode())
        h.update(repr(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def write_with_checksum(path, arrays):
    arrays = dict(arrays)
    arrays["checksum"] = np.array(checksum(arrays))
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    path.write_bytes(buf.getvalue())


def test_checksum_is_sha256_of_the_entries(saved):
    # The premise of the tests below: their edits carry a checksum the loader accepts.
    arrays = read_arrays(saved)
    assert str(arrays["checksum"]) == checksum(arrays)


def test_edited_entry_without_a_new_checksum_is_refused(saved):
    arrays = read_arrays(saved)
    arrays["z_reach"] = arrays["z_reach"] * 0.5
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    saved.write_bytes(buf.getvalue())
    refused(saved, "checksum")


def test_altered_table_with_a_matching_checksum_is_refused(saved):
    arrays = read_arrays(saved)
    table = arrays["table"].copy()
    table[0, 3, 4, 0] += 0.25
    arrays["table"] = table
    write_with_checksum(saved, arrays)
    refused(saved, "table")


def test_altered_hull_with_a_matching_checksum_is_refused(saved):
    arrays = read_arrays(saved)
    arrays["hull_1"] = arrays["hull_1"] * 0.9
    write_with_checksum(saved, arrays)
    refused(saved)


def edit_json(saved, key, edit):
    arrays = read_arrays(saved)
    d = json.loads(str(arrays[key]))
    edit(d)
    arrays[key] = np.array(json.dumps(d))
    write_with_checksum(saved, arrays)


def test_altered_options_with_a_matching_checksum_are_refused(saved):
    edit_json(saved, "options", lambda o: o.update(resolution=13))
    refused(saved)


@pytest.mark.parametrize(
    "edit",
    [
        lambda o: o.update(lookup="cubic"),
        lambda o: o.update(max_gain=-1.0),
        lambda o: o.update(colour="red"),
        lambda o: o.update(z_bins=2),
    ],
    ids=["unknown_lookup", "bad_gain", "unknown_option", "bin_count"],
)
def test_invalid_options_with_a_matching_checksum_are_refused(saved, edit):
    edit_json(saved, "options", edit)
    refused(saved)


def test_profile_missing_a_field_with_a_matching_checksum_is_refused(saved):
    edit_json(saved, "profile", lambda p: p.pop("coverage"))
    refused(saved, "coverage")


@pytest.mark.parametrize(
    "key, value",
    [
        ("options", np.array("{not json")),
        ("options", np.array("[1, 2, 3]")),
        ("hull_0", np.array([[np.nan, 0.0], [0.5, 0.0], [0.0, 0.5]])),
        ("hull_0", np.array([[0.0, 0.0], [5.0, 0.0], [0.0, 0.5]])),
        ("hull_0", np.zeros((3, 3))),
        ("hull_0", np.array([[0.0, 0.0], [0.5, 0.0]])),
        ("z_reach", np.array([0.2, 0.3, 0.4])),
        ("z_reach", np.array([np.inf, 0.3])),
        ("n_bins", np.array(7)),
        ("two_axis", np.array("maybe")),
    ],
    ids=[
        "options_not_json",
        "options_not_a_dict",
        "hull_nan",
        "hull_outside_U",
        "hull_3_columns",
        "hull_2_vertices",
        "z_reach_3_values",
        "z_reach_inf",
        "n_bins_too_many",
        "two_axis_text",
    ],
)
def test_malformed_entry_with_a_matching_checksum_is_refused(saved, key, value):
    arrays = read_arrays(saved)
    arrays[key] = value
    write_with_checksum(saved, arrays)
    refused(saved)


def test_missing_entry_with_a_matching_checksum_is_refused(saved):
    arrays = read_arrays(saved)
    del arrays["hull_2"]
    write_with_checksum(saved, arrays)
    refused(saved, "hull_2")
