"""Robot.map(grid=..., modes=...): N-D grids as text or dict, equal to the CLI's
`map --grid` (table, summary, files), and the platform-level --modes columns."""

import json

import pyarrow.parquet as pq
import pytest

import parafault
from conftest import assert_same_files

GRID = "x=-0.1:0.1:3,y=-0.05:0.05:2,z=0.9:1.1:2,yaw=-10:10:2"
DICT = {"x": (-0.1, 0.1, 3), "y": (-0.05, 0.05, 2), "z": (0.9, 1.1, 2), "yaw": (-10, 10, 2)}
TWIST = "0.1,0,0.05,0,0,0.2"


def cli_map(cli_raw, out, *args):
    r = cli_raw("map", *args, "--threads", "1", "--out", str(out))
    assert r.returncode == 0, r.stderr
    return pq.read_table(out / "map.parquet"), json.loads((out / "summary.json").read_text())


@pytest.mark.parametrize("grid", [GRID, DICT])
def test_nd_map_equals_cli(cli_raw, tmp_path, grid):
    want, summary = cli_map(cli_raw, tmp_path / "m", "redundant-6pups", "--grid", GRID, "--twist", TWIST)
    got = parafault.load("redundant-6pups").map(grid=grid, twist=[0.1, 0, 0.05, 0, 0, 0.2], threads=1)
    assert len(got) == 24
    assert got.table.column_names[:6] == ["x", "y", "phi", "z", "roll", "pitch"]
    assert got.table.equals(want)
    assert got.summary == summary
    assert [m["coordinate"] for m in got.summary["workspace"]["marginals"]] == ["x", "y", "z", "yaw"]


def test_modes_equal_cli(cli_raw, tmp_path):
    args = ["paper-3prpr", "--grid", "x=-1.5:1.5:5,y=-1.2:1.2:4,phi=-30", "--twist", "1,2,0.873"]
    want, summary = cli_map(cli_raw, tmp_path / "m", *args, "--modes", "jam,free")
    got = parafault.load("paper-3prpr").map(
        grid={"x": (-1.5, 1.5, 5), "y": (-1.2, 1.2, 4), "phi": -30},
        twist=[1, 2, 0.873],
        modes=("jam", "free"),
        threads=1,
    )
    assert "tolerant_free" in got.table.column_names
    assert got.table.equals(want)
    assert got.summary == summary
    assert "fraction_tolerant_jam" in got.summary
    got.write(tmp_path / "w")
    files = assert_same_files(tmp_path / "w", tmp_path / "m")
    assert {"recoverable_jam.png", "recoverable_free.png"} <= set(files)


def test_grid_equals_the_shorthand():
    r = parafault.load("paper-3prpr")
    a = r.map((-1.5, 1.5, 5), (-1.2, 1.2, 4), phi=-30, degrees=True, twist=[1, 2, 0.873])
    b = r.map(grid="x=-1.5:1.5:5,y=-1.2:1.2:4,phi=-30", twist=[1, 2, 0.873])
    assert a.table.equals(b.table)
    assert a.summary == b.summary


@pytest.mark.parametrize(
    "kw",
    [
        {"grid": "x=0:1:0"},
        {"grid": "x=1:0:3"},
        {"grid": "w=0:1:2"},
        {"grid": "x=0:1:2,x=0.5"},
        {"grid": {"x": "a"}},
        {"grid": "x=0:1:2", "x": (0, 1, 2)},
        {"grid": "x=0:0.1:2", "modes": ["jam", "jam"]},
        {"grid": "x=0:0.1:2", "modes": ["lost"]},
    ],
)
def test_bad_grids_raise(kw):
    with pytest.raises(parafault.InputError):
        parafault.load("redundant-6pups").map(**kw)
