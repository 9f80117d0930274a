"""Robot.map: the table equals the CLI's map.parquet and the summary its summary.json on
small grids (planar with and without twist, spatial, shard, limits); the GIL is released
(a second Python thread makes progress during a map)."""

import json
import threading
import time

import numpy as np
import pyarrow.parquet as pq
import pytest

import parafault
from conftest import assert_same_files

CASES = [
    # (model, CLI flags, Python kwargs)
    (
        "paper-3prpr",
        ["--x", "-1.5:1.5:13", "--y", "-1.2:1.2:11", "--phi", "-30", "--twist", "1,2,0.873", "--threads", "1"],
        dict(x=(-1.5, 1.5, 13), y=(-1.2, 1.2, 11), phi=-30, twist=[1, 2, 0.873], threads=1, degrees=True),
    ),
    (
        "paper-3prpr",
        ["--x", "-1.5:1.5:9", "--y", "-1.2:1.2:7", "--threads", "2"],
        dict(x=(-1.5, 1.5, 9), y=(-1.2, 1.2, 7), threads=2),
    ),
    (
        "paper-3prpr",
        ["--x", "-1.5:1.5:13", "--y", "-1.2:1.2:11", "--phi", "-30", "--twist", "1,2,0.873", "--shard", "2/3"],
        dict(x=(-1.5, 1.5, 13), y=(-1.2, 1.2, 11), phi=-30, twist=[1, 2, 0.873], shard=(2, 3), degrees=True),
    ),
    (
        "stewart-6ups",
        ["--x", "-0.2:0.2:5", "--y", "-0.2:0.2:4", "--fix", "z=1,roll=2", "--phi", "5", "--twist", "0.1,0,0.05,0,0,0.2"],
        dict(x=(-0.2, 0.2, 5), y=(-0.2, 0.2, 4), fix={"z": 1, "roll": 2}, phi=5, twist=[0.1, 0, 0.05, 0, 0, 0.2], degrees=True),
    ),
    (
        "3rrr",
        ["--x", "-0.6:0.6:9", "--y", "-0.6:0.6:9", "--phi", "10", "--failures", "1"],
        dict(x=(-0.6, 0.6, 9), y=(-0.6, 0.6, 9), phi=10, failures=1, degrees=True),
    ),
]


@pytest.mark.parametrize("model,flags,kw", CASES)
def test_map_equals_cli(cli_raw, tmp_path, model, flags, kw):
    out = tmp_path / "map"
    run = cli_raw("map", model, *flags, "--out", str(out))
    assert run.returncode == 0, run.stderr
    want = pq.read_table(out / "map.parquet")
    got = parafault.load(model).map(**kw)
    assert len(got) == want.num_rows
    assert got.table.schema == want.schema
    assert got.table.equals(want)
    summary = json.loads((out / "summary.json").read_text())
    assert got.summary == summary


def test_map_limits_equals_cli(cli_raw, tmp_path):
    from conftest import REPO

    model = str(REPO / "docs" / "paper-3prpr-limited.toml")
    out = tmp_path / "map"
    run = cli_raw(
        "map", model, "--x", "-1:1:5", "--y", "-1:1:4", "--phi", "-30",
        "--twist", "1,2,0.873", "--limits", "--out", str(out),
    )
    assert run.returncode == 0, run.stderr
    got = parafault.load(model).map(
        (-1, 1, 5), (-1, 1, 4), -30, [1, 2, 0.873], limits=True, degrees=True
    )
    assert got.table.equals(pq.read_table(out / "map.parquet"))
    assert got.summary == json.loads((out / "summary.json").read_text())


def test_map_columns_are_numpy():
    m = parafault.load("paper-3prpr").map((-1, 1, 4), (-1, 1, 3), 0.0, [1, 0, 0])
    cols = m.columns()
    x, valid = cols["x"]
    assert x.dtype == np.float64 and x.shape == (12,) and valid.all()
    np.testing.assert_array_equal(x[:4], np.linspace(-1, 1, 4))
    assert cols["n_full"][0].dtype == np.int32
    assert m.summary["poses"] == 12


def test_map_bad_input():
    r = parafault.load("paper-3prpr")
    with pytest.raises(parafault.InputError, match="x: axis"):
        r.map((1, -1, 5), (0, 1, 2))
    with pytest.raises(parafault.InputError, match="twist"):
        r.map((0, 1, 2), (0, 1, 2), twist=[1, 2])
    with pytest.raises(parafault.InputError, match="shard"):
        r.map((0, 1, 2), (0, 1, 2), shard=(4, 3))
    with pytest.raises(parafault.InputError, match="threads"):
        r.map((0, 1, 2), (0, 1, 2), threads=0)
    with pytest.raises(parafault.InputError, match="failures"):
        r.map((0, 1, 2), (0, 1, 2), failures=0)
    with pytest.raises(parafault.InputError, match="fix"):
        r.map((0, 1, 2), (0, 1, 2), fix={"z": 1.0})
    with pytest.raises(parafault.InputError, match="needs twist"):
        r.map((0, 1, 2), (0, 1, 2), limits=True)


def test_gil_released_during_map():
    """A second Python thread counts while the map runs on one Rust thread: with the GIL
    held it could not run at all until the map returned."""
    r = parafault.load("paper-3prpr")
    # calibrate: a grid that takes about 0.3 s or more
    n = 200
    while True:
        t0 = time.perf_counter()
        r.map((-1.5, 1.5, n), (-1.2, 1.2, n), -0.5, [1, 2, 0.873], threads=1)
        if time.perf_counter() - t0 > 0.3 or n > 3000:
            break
        n *= 2
    ticks = []
    stop = threading.Event()

    def counter():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    result = {}

    def mapper():
        result["t0"] = time.perf_counter()
        result["m"] = r.map((-1.5, 1.5, n), (-1.2, 1.2, n), -0.5, [1, 2, 0.873], threads=1)
        result["t1"] = time.perf_counter()

    t = threading.Thread(target=counter)
    t.start()
    time.sleep(0.01)
    m = threading.Thread(target=mapper)
    m.start()
    m.join()
    stop.set()
    t.join()
    during = [x for x in ticks if result["t0"] < x < result["t1"]]
    # the counter thread ran many times while the map was in Rust
    assert len(during) >= 20, (len(during), result["t1"] - result["t0"])
    assert len(result["m"]) == n * n


WRITE_CASES = [CASES[0], CASES[2], CASES[3]]


@pytest.mark.parametrize("model,flags,kw", WRITE_CASES)
def test_write_equals_cli_files(cli_raw, tmp_path, model, flags, kw):
    """MapResult.write(dir) writes the files of `parafault map --out DIR` byte for byte
    for the same grid (planar with twist, a shard, spatial): map.csv, map.parquet,
    summary.json and the heatmaps sigma_min.png and recoverable.png."""
    out = tmp_path / "cli"
    run = cli_raw("map", model, *flags, "--out", str(out))
    assert run.returncode == 0, run.stderr
    got = tmp_path / "py"
    parafault.load(model).map(**kw).write(str(got))
    files = assert_same_files(got, out)
    assert {"sigma_min.png", "recoverable.png"} <= set(files)
    # no staging directory is left beside the output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cli", "py"]


def test_write_limits_equals_cli_files(cli_raw, tmp_path):
    from conftest import REPO

    model = str(REPO / "docs" / "paper-3prpr-limited.toml")
    out = tmp_path / "cli"
    run = cli_raw(
        "map", model, "--x", "-1:1:5", "--y", "-1:1:4", "--phi", "-30",
        "--twist", "1,2,0.873", "--limits", "--out", str(out),
    )
    assert run.returncode == 0, run.stderr
    got = tmp_path / "py"
    parafault.load(model).map(
        (-1, 1, 5), (-1, 1, 4), -30, [1, 2, 0.873], limits=True, degrees=True
    ).write(got)
    assert_same_files(got, out)


def test_write_replaces_a_directory_and_refuses_a_file(tmp_path):
    m = parafault.load("paper-3prpr").map((-1, 1, 4), (-1, 1, 3), 0.0, [1, 0, 0])
    d = tmp_path / "out"
    d.mkdir()
    (d / "old.txt").write_text("old")
    m.write(str(d))
    assert sorted(p.name for p in d.iterdir()) == [
        "map.csv", "map.parquet", "recoverable.png", "sigma_min.png", "summary.json"
    ]
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(parafault.InputError, match="not a directory"):
        m.write(str(f))
    assert f.read_text() == "x"
