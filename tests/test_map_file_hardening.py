"""Map files from hostile hands: zip bombs, FIFOs and devices, forged content, keyed signatures.

Every test here keeps the reproduction it was written for: each of these files loaded (or hung,
or ate memory) before the loader checked the zip's directory, the entries' declared shapes, the
kind of file and every field.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import subprocess
import sys
import threading
import time
import tracemalloc
import zipfile

import numpy as np
import pytest

import adr
from adr.mapfile import TABLE_TOLERANCE
from conftest import center_out_recording
from test_map_files import checksum, read_arrays, write_with_checksum


@pytest.fixture(scope="module")
def remap():
    xyz, t = center_out_recording(2, 30.0)
    return adr.build_map(xyz, t, resolution=12, z_bins=3)


@pytest.fixture
def saved(remap, tmp_path):
    path = tmp_path / "map.npz"
    remap.save(path)
    return path


@pytest.fixture(autouse=True)
def no_key_in_the_environment(monkeypatch):
    monkeypatch.delenv("ADR_MAP_KEY", raising=False)
    monkeypatch.delenv("ADR_MAP_KEY_FILE", raising=False)


def refused(path, match=".", **kwargs):
    with pytest.raises(ValueError, match=match) as info:
        adr.RemapSet.load(path, **kwargs)
    assert os.fspath(path) in str(info.value)
    return str(info.value)


# ------------------------------------------------------------------------- zip bombs (item 5)

BOMB_BYTES = 200 * 2**20  # 200 MiB of zeros: about 200 KiB deflated


def add_deflated_zeros(path, name, nbytes, header=None):
    """Puts an entry of `nbytes` zeros (after an optional .npy header), deflated, in the zip."""
    with zipfile.ZipFile(path) as z:
        keep = {i.filename: z.read(i) for i in z.infolist() if i.filename != name}
    with zipfile.ZipFile(path, "w") as z:
        for n, data in keep.items():
            z.writestr(n, data)
        info = zipfile.ZipInfo(name)
        info.compress_type = zipfile.ZIP_DEFLATED
        with z.open(info, "w", force_zip64=True) as f:
            f.write(header or b"")
            chunk = bytes(1 << 20)
            for _ in range(nbytes // len(chunk)):
                f.write(chunk)


def npy_header(shape, dtype):
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        buf,
        {
            "descr": np.lib.format.dtype_to_descr(np.dtype(dtype)),
            "fortran_order": False,
            "shape": shape,
        },
    )
    return buf.getvalue()


def npy_bytes(a):
    buf = io.BytesIO()
    np.save(buf, a)
    return buf.getvalue()


def peak_bytes_of_load(path):
    tracemalloc.start()
    try:
        with pytest.raises(ValueError) as info:
            adr.RemapSet.load(path)
        return tracemalloc.get_traced_memory()[1], str(info.value)
    finally:
        tracemalloc.stop()


@pytest.mark.parametrize(
    "name, header",
    [
        ("bomb.npy", npy_header((BOMB_BYTES // 8,), "<f8")),  # an entry of no map file
        ("table.npy", npy_header((BOMB_BYTES // 8,), "<f8")),  # a map's own entry, deflated
        ("profile.npy", npy_header((), f"<U{BOMB_BYTES // 4}")),  # a 200 MB "JSON" string
    ],
    ids=["foreign_entry", "table", "profile"],
)
def test_zip_bomb_is_refused_before_it_is_decompressed(saved, name, header):
    add_deflated_zeros(saved, name, BOMB_BYTES, header)
    assert saved.stat().st_size < 2 * 2**20
    start = time.perf_counter()
    peak, message = peak_bytes_of_load(saved)
    assert time.perf_counter() - start < 2.0
    assert peak < 16 * 2**20, f"{peak / 2**20:.0f} MiB allocated while refusing the file"
    assert str(saved) in message and name in message


def test_entry_declaring_a_shape_larger_than_its_bytes_is_refused_before_reading(saved):
    arrays = read_arrays(saved)
    with zipfile.ZipFile(saved, "w") as z:
        for k, v in arrays.items():
            buf = io.BytesIO()
            np.save(buf, v)
            data = buf.getvalue()
            if k == "table":  # a header claiming 4096 x 4096 x 256 cells, then few bytes
                data = npy_header((256, 4096, 4096, 2), "<f8") + data[128:]
            z.writestr(f"{k}.npy", data)
    peak, message = peak_bytes_of_load(saved)
    assert peak < 16 * 2**20
    assert "table.npy" in message


def test_entry_declaring_a_dtype_of_the_wrong_kind_is_refused(saved):
    arrays = read_arrays(saved)
    arrays["table"] = arrays["table"].astype(np.complex128)
    write_with_checksum(saved, arrays)
    refused(saved, "table")


def test_a_table_that_does_not_fit_the_options_is_refused_by_its_header(saved):
    arrays = read_arrays(saved)
    arrays["table"] = np.zeros((3, 13, 13, 2))
    write_with_checksum(saved, arrays)
    refused(saved, r"table.*resolution 12")


def test_an_entry_listed_twice_is_refused(saved):
    with zipfile.ZipFile(saved, "a") as z, pytest.warns(UserWarning, match="Duplicate"):
        z.writestr("hull_0.npy", b"\x93NUMPY")
    refused(saved, "twice")


def test_a_file_larger_than_any_map_is_refused_without_reading_it(tmp_path):
    path = tmp_path / "huge.npz"
    with open(path, "wb") as f:
        f.truncate((1 << 30) + 1)  # sparse: no disk used
    start = time.perf_counter()
    peak, message = peak_bytes_of_load(path)
    assert time.perf_counter() - start < 1.0 and peak < 2**20
    assert "bytes" in message


# --------------------------------------------------------------- not regular files (item 6)


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs POSIX FIFOs")
def test_a_fifo_is_refused_at_once_instead_of_hanging(tmp_path):
    fifo = tmp_path / "map.npz"
    os.mkfifo(fifo)

    def unblock():  # a reader stuck in open() would otherwise wait for a writer for ever
        time.sleep(5.0)
        with contextlib.suppress(OSError):
            os.close(os.open(fifo, os.O_RDWR))

    threading.Thread(target=unblock, daemon=True).start()
    start = time.perf_counter()
    message = refused(fifo, "FIFO")
    assert time.perf_counter() - start < 1.0, "the loader waited for a writer"
    assert "regular file" in message


CHILD = """
import resource, sys
resource.setrlimit(resource.RLIMIT_AS, (2 * 2**30, 2 * 2**30))
import adr
try:
    adr.RemapSet.load(sys.argv[1])
except ValueError as e:
    print("ValueError:", e)
"""


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="needs /dev/zero")
def test_a_device_is_refused_instead_of_read_without_end():
    proc = subprocess.run(
        [sys.executable, "-c", CHILD, "/dev/zero"], capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "ValueError: /dev/zero: is a character device, not a regular file" in proc.stdout


def test_a_folder_is_refused(tmp_path):
    refused(tmp_path, "folder")


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs POSIX FIFOs")
def test_adr_build_refuses_a_fifo_at_once(tmp_path):
    fifo = tmp_path / "recording.csv"
    os.mkfifo(fifo)
    start = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "adr", "build", str(fifo), "-o", str(tmp_path / "m.npz")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert time.perf_counter() - start < 30
    assert proc.returncode != 0, proc.stderr
    assert "FIFO" in proc.stderr and str(fifo) in proc.stderr


# ------------------------------------------------------------------ forged content (item 7)


def edit_json(path, key, edit, **dumps):
    arrays = read_arrays(path)
    d = json.loads(str(arrays[key]))
    edit(d)
    arrays[key] = np.array(json.dumps(d, **dumps))
    write_with_checksum(path, arrays)


def set_hull(path, b, hull):
    arrays = read_arrays(path)
    arrays[f"hull_{b}"] = np.asarray(hull, dtype=np.float64)
    write_with_checksum(path, arrays)


SQUARE = [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]


@pytest.mark.parametrize(
    "hull, why",
    [
        (SQUARE[::-1], "counter-clockwise"),
        ([[-0.5, -0.5], [0.5, -0.5], [0.1, 0.0], [0.5, 0.5], [-0.5, 0.5]], "convex"),
        ([[0.2, 0.2], [0.6, 0.2], [0.6, 0.6], [0.2, 0.6]], "origin"),
        ([[-0.5, -0.5], [0.5, 0.5], [0.5, -0.5], [-0.5, 0.5]], "."),  # a bow tie
        (
            [[np.cos(a), np.sin(a)] for a in np.arange(5) * 4 * np.pi / 5],  # a pentagram
            "convex",
        ),
    ],
    ids=["clockwise", "not_convex", "origin_outside", "bow_tie", "pentagram"],
)
def test_forged_hull_with_a_matching_checksum_is_refused(saved, hull, why):
    set_hull(saved, 1, np.asarray(hull) * 0.99)
    refused(saved, rf"bin hull 1 .*{why}")


def test_hull_with_the_origin_as_a_vertex_loads(remap, tmp_path):
    # Hulls include the origin: for a one-sided reach it is a vertex, and such a map loads.
    xyz, t = center_out_recording(2, 30.0)
    xyz = np.abs(xyz) * [1, 1, 0]
    one_sided = adr.build_map(xyz, t, resolution=8, z_bins=1)
    assert any((np.abs(h) < 1e-12).all(axis=1).any() for h in one_sided.parts()["bin_hulls"])
    one_sided.save(tmp_path / "m.npz")
    assert adr.RemapSet.load(tmp_path / "m.npz") == one_sided


@pytest.mark.parametrize("bound", [float("nan"), 0.0, -1.0, 1e300, float("inf")])
def test_forged_speed_bound_is_refused(saved, bound):
    edit_json(saved, "profile", lambda p: p.update(speed_bound=bound))
    refused(saved, "speed_bound")


@pytest.mark.parametrize(
    "edit, match",
    [
        (lambda p: p.update(n_samples=float("inf")), "Infinity"),
        (lambda p: p.update(n_kept=-3), "n_kept"),
        (lambda p: p.update(n_omitted_unstable=10**9), "n_omitted_unstable"),
        (lambda p: p.update(coverage=float("nan")), "NaN"),
        (lambda p: p.update(coverage=1.5), "coverage"),
        (lambda p: p.update(gate="hexagon"), "gate"),
        (lambda p: p.update(hull=p["hull"][::-1]), "profile hull"),
        (lambda p: p.update(fallback_bins=[7]), "fallback_bins"),
        (lambda p: p.update(mean=[0.0, float("inf"), 0.0]), "Infinity"),
    ],
    ids=[
        "n_samples_infinity",
        "negative_count",
        "count_above_samples",
        "coverage_nan",
        "coverage_above_1",
        "unknown_gate",
        "clockwise_hull",
        "fallback_bin_out_of_range",
        "mean_infinity",
    ],
)
def test_forged_profile_field_is_a_value_error(saved, edit, match):
    edit_json(saved, "profile", edit)
    refused(saved, match)


def test_deeply_nested_json_is_a_value_error_not_a_recursion_error(saved):
    arrays = read_arrays(saved)
    profile = json.loads(str(arrays["profile"]))
    text = json.dumps(profile)[:-1] + ', "extra": ' + "[" * 100_000 + "]" * 100_000 + "}"
    arrays["profile"] = np.array(text)
    write_with_checksum(saved, arrays)
    refused(saved, "nested")


def test_options_infinity_is_a_value_error(saved):
    edit_json(saved, "options", lambda o: o.update(resolution=float("inf")))
    refused(saved, "Infinity")


def test_the_plain_checksum_does_not_stop_a_forgery(saved):
    # What the README says: without a key, an edit with a recomputed checksum is a new map.
    arrays = read_arrays(saved)
    arrays["z_reach"] = arrays["z_reach"] * 0.9
    write_with_checksum(saved, arrays)
    assert adr.RemapSet.load(saved).parts()["z_reach"] == tuple(arrays["z_reach"])


# --------------------------------------------------------------------- signatures (item 7)

KEY = b"the clinic's secret"


def test_signed_map_loads_with_its_key_only(remap, tmp_path):
    path = tmp_path / "signed.npz"
    remap.save(path, key=KEY)
    assert adr.RemapSet.load(path, key=KEY) == remap
    refused(path, "signed; give its key")
    refused(path, "signature mismatch", key=b"another key")


def test_key_from_the_environment_or_a_key_file(remap, tmp_path, monkeypatch):
    path = tmp_path / "signed.npz"
    monkeypatch.setenv("ADR_MAP_KEY", KEY.decode())
    remap.save(path)
    assert "signature" in read_arrays(path)
    assert adr.RemapSet.load(path) == remap
    monkeypatch.delenv("ADR_MAP_KEY")
    refused(path, "signed")
    key_file = tmp_path / "map.key"
    key_file.write_bytes(KEY + b"\n")
    monkeypatch.setenv("ADR_MAP_KEY_FILE", str(key_file))
    assert adr.RemapSet.load(path) == remap
    monkeypatch.setenv("ADR_MAP_KEY_FILE", str(tmp_path / "missing.key"))
    with pytest.raises(FileNotFoundError, match="missing.key"):
        adr.RemapSet.load(path)


def test_forgery_of_a_signed_map_is_refused_even_with_a_matching_checksum(remap, tmp_path):
    path = tmp_path / "signed.npz"
    remap.save(path, key=KEY)
    arrays = read_arrays(path)
    arrays["hull_1"] = arrays["hull_1"] * 0.9  # still a valid hull, a different map
    signature = arrays.pop("signature")
    write_with_checksum(path, arrays)  # the checksum of the forged body: it matches
    refused(path, "not signed", key=KEY)  # the signature dropped
    with zipfile.ZipFile(path, "a") as z:  # or the old signature kept
        z.writestr("signature.npy", npy_bytes(signature))
    refused(path, "signature mismatch", key=KEY)


def test_unsigned_map_is_refused_while_a_key_is_in_effect(saved):
    refused(saved, "not signed", key=KEY)


def test_signature_does_not_change_the_maps_checksum(remap, tmp_path):
    remap.save(tmp_path / "a.npz")
    remap.save(tmp_path / "b.npz", key=KEY)
    a, b = read_arrays(tmp_path / "a.npz"), read_arrays(tmp_path / "b.npz")
    assert str(a["checksum"]) == str(b["checksum"]) == adr.mapfile.map_checksum(remap)


# ----------------------------------------------------------- tables within tolerance (item 8)


def perturb_table(path, delta):
    arrays = read_arrays(path)
    table = arrays["table"].copy()
    inner = np.abs(table) < 0.5
    table[inner] += delta  # as another libm's hypot or pow would, by a rounding step or so
    arrays["table"] = table
    write_with_checksum(path, arrays)
    assert str(read_arrays(path)["checksum"]) == checksum(arrays)


def test_tables_recomputed_within_rounding_load(remap, saved):
    perturb_table(saved, 4e-16)
    loaded = adr.RemapSet.load(saved)
    assert loaded == remap
    np.testing.assert_array_equal(loaded.table, remap.table)  # recomputed, not the stored ones


def test_tables_beyond_the_tolerance_are_refused(saved):
    perturb_table(saved, 10 * TABLE_TOLERANCE)
    refused(saved, "tables do not match")
