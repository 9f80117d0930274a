"""Robot.map(per_set=True).write(dir) writes the files of `parafault map --per-set --out`
byte for byte (sets.csv and the PNG plots included, the N-D plots of a 4-axis grid too); Robot.map and
parafault.dask.map refuse the grids the CLI refuses without --force, naming force=True,
before allocating anything; a --format dataset directory reads in DuckDB as in pyarrow."""

import os

import pytest

import parafault
import parafault.dask as pdask
from conftest import assert_same_files

PER_SET_CASES = [
    # (model, CLI flags, Python kwargs)
    (
        "paper-3prpr",
        ["--x", "-1.5:1.5:7", "--y", "-1.2:1.2:5", "--phi", "-30", "--twist", "1,2,0.873"],
        dict(x=(-1.5, 1.5, 7), y=(-1.2, 1.2, 5), phi=-30, twist=[1, 2, 0.873], degrees=True),
    ),
    (
        "paper-3prpr",
        ["--x", "-1.5:1.5:7", "--y", "-1.2:1.2:5", "--shard", "2/3", "--failures", "1"],
        dict(x=(-1.5, 1.5, 7), y=(-1.2, 1.2, 5), shard=(2, 3), failures=1),
    ),
    (
        "redundant-6pups",
        ["--grid", "x=-0.1:0.1:3,y=-0.05:0.05:2,z=0.9:1.1:2,yaw=-10:10:2", "--twist", "0.1,0,0.05,0,0,0.2"],
        dict(grid="x=-0.1:0.1:3,y=-0.05:0.05:2,z=0.9:1.1:2,yaw=-10:10:2", twist=[0.1, 0, 0.05, 0, 0, 0.2]),
    ),
]


@pytest.mark.parametrize("model,flags,kw", PER_SET_CASES)
def test_per_set_write_equals_cli_files(cli_raw, tmp_path, model, flags, kw):
    out = tmp_path / "cli"
    run = cli_raw("map", model, *flags, "--per-set", "--threads", "1", "--out", str(out))
    assert run.returncode == 0, run.stderr
    got = tmp_path / "py"
    m = parafault.load(model).map(**kw, per_set=True, threads=2)
    assert m.summary["per_set"] is True
    m.write(got)
    files = assert_same_files(got, out)
    data = [f for f in files if not f.endswith(".png")]
    assert data == ["map.csv", "map.parquet", "sets.csv", "summary.json"]
    assert {"sigma_min.png", "recoverable.png"} <= set(files)
    if "grid" in kw:
        assert {"fault_tolerant_by_axis.png", "heatmaps_by_yaw.png"} <= set(files)
    # without per_set: no sets.csv, and the summary says so
    plain = parafault.load(model).map(**kw)
    plain.write(tmp_path / "plain")
    assert not (tmp_path / "plain" / "sets.csv").exists()
    assert plain.summary["per_set"] is False


def test_per_set_maps_are_not_dataset_parts(tmp_path):
    m = parafault.load("paper-3prpr").map((-1, 1, 3), (-1, 1, 2), per_set=True)
    with pytest.raises(parafault.InputError, match="per-set"):
        m.write_part(tmp_path / "ds")


# More poses than the CLI runs without --force: a grid of 10^8 + 1 poses. Were the rows
# allocated first, this would take more than 10 GB; the check comes before.
BIG = "x=-1:1:10001,y=-1:1:10000,z=1.0"


@pytest.mark.parametrize(
    "kw,what",
    [
        (dict(grid=BIG), "grid: 100010000 poses is more than 100000000 without force=True"),
        (dict(x=(-1, 1, 10001), y=(-1, 1, 10000)), "x, y: 100010000 poses"),
        # 10^6 poses of 168 failure sets with per_set: about 11 GB, most of it sets.csv
        (dict(grid="x=-1:1:1000,y=-1:1:1000,z=1.0", per_set=True), "about 11.0 GB (most of it sets.csv"),
    ],
)
def test_maps_past_the_cli_limits_need_force(kw, what):
    r = parafault.load("redundant-6pups")
    with pytest.raises(parafault.InputError, match="force=True") as e:
        r.map(**kw)
    assert what in str(e.value)
    assert isinstance(e.value, ValueError)
    # a shard within the limits of so large a grid runs (the limit is on the rows made)
    m = r.map(grid=BIG, shard=(1, 10**8), threads=1)
    assert len(m) == 1


def test_the_size_check_of_the_dask_driver_is_the_cli_s():
    check = parafault._parafault._check_map_size
    check(parafault.MAX_POSES_UNFORCED // 1000, 168)
    with pytest.raises(parafault.InputError, match="force=True"):
        check(parafault.MAX_POSES_UNFORCED + 1, 1)
    # the CLI's estimate: 200 bytes a pose, so 4 * 10^7 + 1 poses pass 8 GB
    with pytest.raises(parafault.InputError, match="8 GB without force=True"):
        check(40_000_001, 1)
    check(40_000_000, 1)
    check(parafault.MAX_POSES_UNFORCED + 1, 1, force=True)


def test_dask_map_refuses_a_grid_past_the_limits_before_any_task(tmp_path):
    out = tmp_path / "ds"

    class NoClient:
        def map(self, *a, **k):
            raise AssertionError("a task was submitted")

    with pytest.raises(parafault.InputError, match="force=True"):
        pdask.map("redundant-6pups", BIG, NoClient(), parts=4, out=out)
    assert not out.exists()


def test_a_dataset_reads_in_duckdb_as_in_pyarrow(cli_raw, tmp_path):
    duckdb = pytest.importorskip("duckdb")
    import pyarrow.dataset as ds

    out = tmp_path / "ds"
    run = cli_raw(
        "map", "redundant-6pups", "--grid", "x=-0.1:0.1:3,y=-0.05:0.05:2,z=0.9:1.1:2,yaw=-10:10:3",
        "--twist", "0.1,0,0.05,0,0,0.2", "--format", "dataset", "--parts", "3", "--out", str(out),
    )
    assert run.returncode == 0, run.stderr
    want = ds.dataset(str(out), format="parquet", exclude_invalid_files=True).to_table()
    con = duckdb.connect()
    rel = con.sql(f"SELECT * FROM read_parquet('{out}/*.parquet')")
    # duckdb 2 names it to_arrow_table, earlier versions arrow
    got = rel.to_arrow_table() if hasattr(rel, "to_arrow_table") else rel.arrow()
    assert got.num_rows == want.num_rows == 36
    assert got.column_names == want.column_names
    assert got.to_pylist() == want.to_pylist()
    n = con.execute(
        f"SELECT count(*) FROM read_parquet('{out}/*.parquet') WHERE single_fault_tolerant"
    ).fetchone()[0]
    summary = __import__("json").loads((out / "summary.json").read_text())
    assert n == summary["single_fault_tolerant"]
