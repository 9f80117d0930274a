"""Robot.map(wrench=) (issue 14, `map --wrench`): the table equals the CLI's
map.parquet and the summary its summary.json, also with `wrench_fail=` and written with
MapResult.write; the columns equal Robot.inspect(wrench=) at sampled poses; bad input
raises InputError; parafault.dask.map(wrench=) writes the CLI's dataset."""

import json
import os

import numpy as np
import pyarrow.parquet as pq
import pytest

import parafault
from conftest import assert_same_files

GRID = dict(x=(-1.0, 1.0, 9), y=(-0.9, 0.9, 7), failures=1)
FLAGS = ["--x", "-1:1:9", "--y", "-0.9:0.9:7", "--failures", "1"]


@pytest.mark.parametrize(
    "flags,kw",
    [
        (["--wrench", "0,9.81,0", "--modes", "broken,free"],
         dict(wrench=[0, 9.81, 0], modes=("broken", "free"))),
        (["--wrench", "0,9.81,0", "--wrench-fail", "3.l=broken"],
         dict(wrench=[0, 9.81, 0], wrench_fail={"3.l": "broken"})),
        (["--wrench", "0,9.81,0", "--wrench-box", "2,2,0.2", "--modes", "broken"],
         dict(wrench=[0, 9.81, 0], wrench_box=[2, 2, 0.2], modes=("broken",))),
    ],
)
def test_map_wrench_table_equals_cli_parquet(cli_raw, tmp_path, flags, kw):
    out = tmp_path / "map"
    run = cli_raw("map", "cable-4", *FLAGS, *flags, "--out", str(out))
    assert run.returncode == 0, run.stderr
    want = pq.read_table(out / "map.parquet")
    got = parafault.load("cable-4").map(**GRID, **kw)
    assert "wrench_feasible" in want.column_names and "wrench_scale" in want.column_names
    assert got.table.schema == want.schema
    assert got.table.equals(want)
    assert got.summary == json.loads((out / "summary.json").read_text())
    # MapResult.write: the CLI's files byte for byte
    mine = tmp_path / "mine"
    got.write(mine)
    files = assert_same_files(mine, out)
    assert "wrench_feasible.png" in files


def test_map_wrench_columns_equal_inspect_wrench():
    robot = parafault.load("cable-4")
    got = robot.map(**GRID, wrench=[0, 9.81, 0], modes=("broken",))
    cols = got.columns()
    x, _ = cols["x"]
    y, _ = cols["y"]
    feas, valid = cols["wrench_feasible"]
    scale, has_scale = cols["wrench_scale"]
    n_broken, _ = cols["n_full_wrench_broken"]
    checked = 0
    for k in range(0, len(got), 5):
        if not valid[k]:
            continue
        s = robot.inspect([x[k], y[k], 0.0], failures=1, wrench=[0, 9.81, 0]).wrench_survey
        assert bool(feas[k]) == s["feasible"]
        assert (scale[k] if has_scale[k] else None) == s["scale"]
        want = sum(f["feasible"] for f in s["failures"] if f["mode"] == "broken")
        assert n_broken[k] == want
        checked += 1
    assert checked > 5
    assert got.summary["wrench_feasible"] == int(np.sum(feas[valid]))


@pytest.mark.parametrize(
    "kw,msg",
    [
        (dict(wrench=[0, 9.81]), "wrench"),
        (dict(wrench=[0, float("nan"), 0]), "wrench"),
        (dict(wrench_fail={"3.l": "broken"}), "wrench_fail"),
        (dict(wrench=[0, 1, 0], wrench_fail={"3.l": "broken"}, modes=("broken",)), "wrench_fail"),
        (dict(wrench=[0, 1, 0], wrench_fail={"3.zz": "broken"}), "wrench_fail"),
        (dict(wrench=[0, 1, 0], wrench_fail={"3.l": "snap"}), "wrench_fail"),
    ],
)
def test_map_wrench_bad_input(kw, msg):
    with pytest.raises(parafault.InputError, match=msg):
        parafault.load("cable-4").map((-1, 1, 3), (-1, 1, 3), **kw)
    assert issubclass(parafault.InputError, ValueError)


def test_dask_map_wrench_equals_the_cli_dataset(cli_raw, tmp_path):
    distributed = pytest.importorskip("distributed")
    import parafault.dask as pdask

    grid = "x=-1:1:9,y=-0.9:0.9:7"
    cluster = distributed.LocalCluster(
        n_workers=1, processes=False, threads_per_worker=1, dashboard_address=None
    )
    with distributed.Client(cluster) as client:
        out = tmp_path / "ds"
        s = pdask.map("cable-4", grid, client, parts=3, out=out, failures=1,
                      modes=["broken"], wrench=[0, 9.81, 0])
    cluster.close()
    cli_out = tmp_path / "cli"
    r = cli_raw("map", "cable-4", "--grid", grid, "--failures", "1", "--modes", "broken",
                "--wrench", "0,9.81,0", "--format", "dataset", "--parts", "3",
                "--out", str(cli_out))
    assert r.returncode == 0, r.stderr
    for f in sorted(os.listdir(cli_out)):
        if f.endswith(".parquet") or f == "summary.json":
            assert (cli_out / f).read_bytes() == (out / f).read_bytes(), f
    assert s["wrench_feasible"] > 0 and "tolerant_wrench_broken" in s
