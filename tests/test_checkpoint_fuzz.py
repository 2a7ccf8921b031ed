"""Hostile checkpoints: every damaged, crafted or foreign file is refused with one line, read in
bounded time and memory, and a good one loads exactly as ``np.load`` reads it.

One small real checkpoint (an FQL, a QL and a table-less robot, two episodes) is flipped,
cut and spliced; the crafted zips are written with :mod:`zipfile` (so their CRCs are right),
the 2.5 GiB one by hand from a deflate stream made of one repeated block.
"""

from __future__ import annotations

import io
import struct
import tracemalloc
import warnings
import zipfile
import zlib
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import fleet_scenario
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import array_shapes, arrays

from fleet.cli.commands import main
from fleet.env import load_scenario
from fleet.experiments.checkpoint import (
    MAX_JSON_DEPTH,
    CheckpointError,
    checkpoint_arrays,
    load_checkpoint,
    save_checkpoint,
)
from fleet.experiments.fleet_runs import Training
from fleet.experiments.npz_entries import quoted
from fleet.experiments.train_command import curve_row

MIXED = fleet_scenario(3, seed=4, drain=6.0, max_steps=30) | {"name": "mixed"}
MIXED["robots"] = [
    r | {"policy": p} for r, p in zip(MIXED["robots"], ["fql", "ql", "fis"], strict=True)
]

FUZZ = settings(max_examples=100, deadline=None)


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("fuzz")


@pytest.fixture(scope="module")
def good(folder: Path) -> Path:
    training = Training(load_scenario(MIXED), None, 0)
    curve = [curve_row(training, training.run_episode()) for _ in range(2)]
    path = folder / "good.npz"
    save_checkpoint(training, path, curve)
    assert set(checkpoint_arrays(training, curve)) == set(_entries(path))
    return path


@pytest.fixture(scope="module")
def original(good: Path) -> dict[str, np.ndarray]:
    return load_checkpoint(good).arrays


@pytest.fixture(scope="module")
def members(good: Path) -> dict[str, bytes]:
    """``good``'s entries as ``.npy`` files."""
    return {name: _npy(array) for name, array in _entries(good).items()}


def _entries(path: Path) -> dict[str, np.ndarray]:
    with np.load(path, allow_pickle=False) as data:
        return {name: data[name] for name in data.files}


def _same(one: dict[str, np.ndarray], two: dict[str, np.ndarray]) -> bool:
    """The same entries, of the same dtypes and shapes, bit for bit."""
    return one.keys() == two.keys() and all(
        a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
        for a, b in ((one[name], two[name]) for name in one)
    )


def _refused(path: Path) -> str:
    """The one line ``path`` is refused with."""
    with pytest.raises(CheckpointError) as caught:
        load_checkpoint(path)
    (line,) = caught.value.problems
    assert line.startswith(f"{path}: not a valid checkpoint: ")
    assert len(line.splitlines()) == 1 and len(line) < len(str(path)) + 350
    return line


def _npy(array: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    np.lib.format.write_array(buffer, array, allow_pickle=True)
    return buffer.getvalue()


def _zip(path: Path, members: dict[str, bytes], method: int = zipfile.ZIP_DEFLATED) -> Path:
    """``members`` (``.npy`` bytes by entry name) as an ``.npz`` at ``path``."""
    with zipfile.ZipFile(path, "w", method) as archive:
        for name, data in members.items():
            archive.writestr(f"{name}.npy", data)
    return path


def _spliced(members: dict[str, bytes], path: Path, **changes: np.ndarray | bytes | None) -> Path:
    """``members`` with entries replaced (by an array, or ``.npy`` bytes) or dropped (None),
    as an ``.npz`` at ``path``."""
    members = dict(members)
    for name, value in changes.items():
        if value is None:
            members.pop(name)
        else:
            members[name] = value if isinstance(value, bytes) else _npy(value)
    return _zip(path, members)


def test_a_good_checkpoint_loads_exactly_as_np_load_reads_it(good: Path, original: dict):
    assert _same({name: original[name] for name in _entries(good)}, _entries(good))
    assert original["ql_q"].shape == (1, 101, 101, 101, 2) and original["ql_q"].dtype == float


@FUZZ
@given(st.data())
def test_a_flipped_bit_is_refused_or_harmless(good: Path, original: dict, folder: Path, data):
    blob = bytearray(good.read_bytes())
    where = data.draw(st.integers(0, len(blob) - 1), label="byte")
    blob[where] ^= 1 << data.draw(st.integers(0, 7), label="bit")
    path = folder / "flipped.npz"
    path.write_bytes(blob)
    try:
        loaded = load_checkpoint(path).arrays
    except CheckpointError:
        _refused(path)
    else:  # a field of the zip no reader uses (a local header's sizes, a date)
        assert _same(loaded, original)


@FUZZ
@given(st.data())
def test_a_cut_file_is_refused(good: Path, folder: Path, data):
    blob = good.read_bytes()
    path = folder / "cut.npz"
    path.write_bytes(blob[: data.draw(st.integers(0, len(blob) - 1), label="length")])
    _refused(path)


@FUZZ
@given(st.text(st.characters(categories=("L", "N", "P", "S")), min_size=1, max_size=30))
def test_an_unknown_entry_is_refused_by_name(members: dict, folder: Path, name: str):
    assume(name not in members and not name.endswith(".npy"))
    line = _refused(_spliced(members, folder / "more.npz", **{name: np.zeros(3)}))
    assert line.endswith(f": not a valid checkpoint: unknown entry {quoted(name)}")


@FUZZ
@given(st.data())
def test_a_dropped_entry_is_refused(members: dict, folder: Path, data):
    name = data.draw(st.sampled_from(sorted(members)), label="entry")
    line = _refused(_spliced(members, folder / "less.npz", **{name: None}))
    assert f"entry '{name}' is missing" in line or "no 'format' entry" in line


KINDS = [np.int64, np.int32, np.uint8, np.float64, np.float32, np.bool_, np.complex128]
KINDS += ["<U3", "S3", "<M8[s]"]


@FUZZ
@given(st.data())
def test_an_entry_of_another_dtype_or_shape_is_refused(
    members: dict, original: dict, folder: Path, data
):
    name = data.draw(st.sampled_from(sorted(members)), label="entry")
    dtype, shape = st.sampled_from(KINDS), array_shapes(min_dims=0, max_dims=3, min_side=0)
    value = data.draw(arrays(dtype, shape), label="value")
    before = original[name]
    assume(value.shape != before.shape or value.dtype.kind != before.dtype.kind)
    _refused(_spliced(members, folder / "other.npz", **{name: value}))


def _header(dtype: str, shape: tuple[int, ...]) -> bytes:
    buffer = io.BytesIO()
    header = {"descr": dtype, "fortran_order": False, "shape": shape}
    np.lib.format.write_array_header_1_0(buffer, header)
    return buffer.getvalue()


@pytest.mark.parametrize(
    ("name", "value", "words"),
    [
        ("methods", np.array("fql"), "entry 'methods' is str96 of shape ()"),
        ("methods", np.array(["ql"] * 100_001), "names 100001 robots; at most 100000"),
        ("methods", _header("<f8", (10**12,)) + bytes(64), "declares 192 bytes"),
        ("curve_epsilon", _header("<f8", (10**12,)) + bytes(64), "its .npy header implies"),
        ("ql_positions", _header("<i8", (10**12, 4)), "entry 'ql_positions' declares 128"),
        ("junk", _header("<f8", (10**12,)), "unknown entry 'junk'"),
        ("traces", _header("<f8", (-3, 27, 2)), "has the shape (-3, 27, 2)"),
        ("wins", b"\x93NUMPY\x01\x00\xff\xff" + b"{" * 65535, "entry 'wins' cannot be read"),
        ("wins", b"\x93NUMPY\x03\x00" + bytes(8), ".npy version 3.0"),
        ("wins", b"PK\x03\x04" + bytes(100), "the magic string is not correct"),
        ("table", np.array([{"a": 1}] * 3, dtype=object), "holds pickled Python objects"),
        ("last_q", np.zeros(3, dtype="f8,f8"), "not one of plain items"),
        ("begins", np.zeros(3), "entry 'begins' is float64 of shape (3,); expected integers"),
        ("tied", np.zeros(4), "entry 'tied' is float64 of shape (4,); expected floats of shape"),
        ("episode_steps", _header("<i8", (10**12,)), "entry 'episode_steps' declares 128 bytes"),
        ("episodes", np.array(10**8), "entry 'episodes' is 100000000; at most 10000000"),
        ("ql_steps", np.zeros(4, dtype=np.int64), "holds 4 QL tables for 3 robots"),
        ("fql_q", np.zeros((4, 27, 2)), "holds 4 FQL tables for 3 robots"),
        (
            "scenario",
            np.array("x" * (2**22 + 4000)),
            "holds text of 16793216 bytes; at most 16789504",
        ),
        ("method", np.array("q" * 300), "entry 'method' holds text of 1200 bytes; at most 1024"),
        ("format", np.array(["arp-fleet-checkpoint"]), "entry 'format' is str640 of shape (1,)"),
        ("format", np.array("keras"), "not an arp-fleet file (format 'keras')"),
        ("version", np.array(3.0), "entry 'version' is float64 of shape (), not a single int"),
        ("scenario", np.array("[]"), "entry 'scenario' holds JSON that is an array, not an object"),
        ("rngs", np.array("{}"), "entry 'rngs' holds JSON that is an object, not an array"),
        ("rngs", np.array("[null]"), "entry 'rngs' does not hold one generator state per robot"),
        (
            "env_rng",
            np.array("7"),
            "entry 'env_rng' holds JSON that is a number or boolean, not an object",
        ),
        ("env_rng", np.array("{" + "9" * 5000), "entry 'env_rng' is not valid JSON"),
        ("scenario", np.array('{"a": ' + "1" * 5000 + "}"), "entry 'scenario' is not valid JSON"),
    ],
)
def test_a_crafted_entry_is_refused(members: dict, tmp_path: Path, name, value, words):
    path = _spliced(members, tmp_path / "crafted.npz", **{name: value})
    assert words in _refused(path)


@pytest.mark.parametrize("name", ["scenario", "rngs", "env_rng"])
@pytest.mark.parametrize(("opening", "closing"), [("[", "]"), ('{"a": ', "}")])
def test_json_nested_too_deep_is_refused(members, tmp_path, name, opening, closing):
    text = opening * 200_000 + closing * 200_000
    line = _refused(_spliced(members, tmp_path / "deep.npz", **{name: np.array(text)}))
    assert f"entry '{name}' is JSON that nests 200000 levels deep; at most {MAX_JSON_DEPTH}" in line


def test_brackets_within_json_strings_are_no_nesting(members: dict, original: dict, tmp_path):
    text = str(original["scenario"]).replace('"mixed"', '"' + '[{\\"' * 500 + '"', 1)
    path = _spliced(members, tmp_path / "brackets.npz", scenario=np.array(text))
    assert load_checkpoint(path).scenario["name"] == '[{"' * 500


def test_a_duplicated_entry_is_refused(good: Path, tmp_path: Path):
    path = tmp_path / "twice.npz"
    path.write_bytes(good.read_bytes())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # (zipfile warns of the duplicate it writes)
        with zipfile.ZipFile(path, "a") as archive:
            archive.writestr("wins.npy", _npy(np.zeros(3, dtype=np.int64)))
    assert "damaged (entry 'wins' appears twice)" in _refused(path)


def test_an_entry_of_another_compression_is_refused(good: Path, tmp_path: Path):
    members = {name: _npy(array) for name, array in _entries(good).items()}
    path = _zip(tmp_path / "bzip2.npz", members, zipfile.ZIP_BZIP2)
    assert "damaged (entry 'format' is compressed by zip method 12)" in _refused(path)


def test_a_failed_crc_is_damage(good: Path, original: dict, tmp_path: Path):
    path = tmp_path / "stored.npz"
    np.savez(path, **_entries(good))  # not compressed: the text is there as it is
    blob = bytearray(path.read_bytes())
    blob[blob.index(original["scenario"].tobytes()) + 100] ^= 1
    path.write_bytes(blob)
    assert _refused(path).endswith("damaged (entry 'scenario' fails its CRC-32 check)")


def test_a_size_deflate_could_not_give_is_refused(good: Path, tmp_path: Path):
    blob = bytearray(good.read_bytes())
    at = blob.rindex(b"wins.npy") - 46  # its entry in the zip directory, at the end
    assert blob[at : at + 4] == b"PK\x01\x02"
    blob[at + 24 : at + 28] = struct.pack("<I", 10**9)  # the size it declares, uncompressed
    path = tmp_path / "claims.npz"
    path.write_bytes(blob)
    assert "damaged (entry 'wins' declares 1000000000 bytes, more than its" in _refused(path)


@pytest.mark.parametrize(
    ("content", "name"),
    [(_npy(np.zeros(3)), "array.npy"), (b"", "empty"), (b"format,version\n", "text.csv")],
)
def test_a_file_that_is_no_zip_is_refused(tmp_path: Path, content: bytes, name: str):
    path = tmp_path / name
    path.write_bytes(content)
    assert _refused(path).endswith(": not a valid checkpoint: not an .npz archive")


GIB_2_5 = 5 * 2**29
"""Bytes of zeros in the entry the bomb adds: 2.5 GiB, deflated to 2.6 MB."""


def _bomb(good: Path, path: Path, name: str, dtype: str, shape: tuple[int, ...]) -> Path:
    """``good`` with entry ``name`` (replaced, or added) of 2.5 GiB of zeros after a true
    ``.npy`` header, its zip sizes and CRC true too: so cheap to make because deflate, flushed
    every MiB, gives the same block for every MiB of zeros."""
    header, zeros = _header(dtype, shape), bytes(2**20)
    assert np.dtype(dtype).itemsize * int(np.prod(shape)) == GIB_2_5
    deflate = zlib.compressobj(9, zlib.DEFLATED, -15)
    head = deflate.compress(header) + deflate.flush(zlib.Z_FULL_FLUSH)
    block = deflate.compress(zeros) + deflate.flush(zlib.Z_FULL_FLUSH)
    stream = head + block * (GIB_2_5 // len(zeros)) + deflate.flush()
    crc = zlib.crc32(header)
    for _ in range(GIB_2_5 // len(zeros)):
        crc = zlib.crc32(zeros, crc)
    members = io.BytesIO()
    with zipfile.ZipFile(members, "w", zipfile.ZIP_DEFLATED) as archive:
        for entry, array in _entries(good).items():
            if entry != name:
                archive.writestr(f"{entry}.npy", _npy(array))
    base = members.getvalue()
    # The zip by hand, its one more member written as zipfile would (version 2.0, no zip64).
    count, directory_size, directory_at = struct.unpack("<10xHII2x", base[-22:])
    file_name = f"{name}.npy".encode()
    sizes = struct.pack("<III", crc, len(stream), len(header) + GIB_2_5)
    local = struct.pack("<IHHHI", 0x04034B50, 20, 0, 8, 0) + sizes
    local += struct.pack("<HH", len(file_name), 0) + file_name
    central = struct.pack("<IHHHHI", 0x02014B50, 20, 20, 0, 8, 0) + sizes
    central += struct.pack("<HHHHHII", len(file_name), 0, 0, 0, 0, 0, directory_at) + file_name
    body = base[:directory_at] + local + stream
    directory = base[directory_at : directory_at + directory_size] + central
    end = struct.pack(
        "<IHHHHIIH", 0x06054B50, 0, 0, count + 1, count + 1, len(directory), len(body), 0
    )
    path.write_bytes(body + directory + end)
    return path


@pytest.mark.parametrize(
    ("name", "dtype", "shape", "words"),
    [
        ("junk", "|u1", (GIB_2_5,), "unknown entry 'junk'"),
        ("ql_positions", "<i8", (GIB_2_5 // 32, 4), "holds 83886080 states; 1 table(s)"),
        ("curve_epsilon", "<f8", (GIB_2_5 // 8,), "expected floats of shape (2,)"),
    ],
)
def test_a_zip_bomb_is_refused_before_its_data_are_read(good, tmp_path, name, dtype, shape, words):
    path = _bomb(good, tmp_path / "bomb.npz", name, dtype, shape)
    with zipfile.ZipFile(path) as archive:  # a true zip: what zipfile reads of it is right
        assert archive.getinfo(f"{name}.npy").file_size == 128 + GIB_2_5
        with archive.open(f"{name}.npy") as member:
            assert member.read(128) == _header(dtype, shape) and not any(member.read(2**20))
    tracemalloc.start()
    try:
        line = _refused(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert words in line and peak < 2**22


@pytest.mark.parametrize("command", ["eval --checkpoint", "train --resume"])
def test_the_commands_refuse_a_damaged_checkpoint_in_one_line(
    good: Path, original: dict, tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str
):
    damaged = tmp_path / "damaged.npz"
    np.savez(damaged, **_entries(good))
    blob = bytearray(damaged.read_bytes())
    blob[blob.index(original["rngs"].tobytes()) + 8] ^= 0x10
    damaged.write_bytes(blob)
    scenario = tmp_path / "mixed.yaml"
    scenario.write_text(yaml.safe_dump(MIXED, sort_keys=False))
    verb, option = command.split()
    code = main([verb, str(scenario), option, str(damaged), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert err == [
        f"{damaged}: not a valid checkpoint: damaged (entry 'rngs' fails its CRC-32 check)"
    ]


def test_a_checkpoint_for_another_fleet_is_refused_before_its_tables_are_read(
    members: dict, folder: Path
) -> None:
    """Given the scenario's fleet, the robot count bounds every entry: a crafted file of 1,000
    QL robots is refused from its header alone, not after reading what it declares."""
    crafted = _spliced(members, folder / "crowd.npz", methods=np.array(["ql"] * 1000))
    with pytest.raises(CheckpointError) as caught:
        load_checkpoint(crafted, robots=3)
    assert caught.value.problems == [f"{crafted}: trained for 1000 robots; the scenario has 3"]
