"""parafault.dask.map on a LocalCluster of two worker processes: the dataset equals the
single-machine `parafault map --grid` row for row, also with a worker killed while it
holds a task; parts merged in any order give the same summary; the dataset reads as one
table with pyarrow.dataset and polars."""

import json
import os
import random
import shutil

import pyarrow.dataset as ds
import pyarrow.parquet as pq
import pytest

import parafault
import parafault.dask as pdask

distributed = pytest.importorskip("distributed")

GRID = "x=-0.1:0.1:3,y=-0.05:0.05:2,z=0.9:1.1:2,roll=-5:5:2,pitch=0,yaw=-10:10:2"
TWIST = [0.1, 0, 0.05, 0, 0, 0.2]


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(
        n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None
    )
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


@pytest.fixture(scope="module")
def single(cli_raw, tmp_path_factory):
    out = tmp_path_factory.mktemp("single") / "map"
    r = cli_raw("map", "redundant-6pups", "--grid", GRID, "--twist", ",".join(map(str, TWIST)),
                "--threads", "1", "--out", str(out))
    assert r.returncode == 0, r.stderr
    return pq.read_table(out / "map.parquet"), json.loads((out / "summary.json").read_text())


def read(out):
    return ds.dataset(str(out), format="parquet", exclude_invalid_files=True).to_table()


def same_summary(a, b):
    """Equal but for the pose range: the histogram means too, to the last bit (the parts'
    statistics merge exactly, see dataset.rs)."""
    for k in set(a) | set(b):
        if k == "pose_range":
            continue
        assert a[k] == b[k], k


def test_dask_map_equals_the_single_machine_run(client, single, tmp_path, cli_raw):
    out = tmp_path / "ds"
    s = pdask.map(parafault.load("redundant-6pups"), GRID, client, parts=5, out=out, twist=TWIST)
    table, summary = single
    got = read(out)
    assert got.num_rows == table.num_rows == 48
    assert got.equals(table)
    same_summary(s, summary)
    assert json.loads((out / "summary.json").read_text()) == s
    # the same directory as the CLI's --format dataset, byte for byte
    cli_out = tmp_path / "cli"
    r = cli_raw("map", "redundant-6pups", "--grid", GRID, "--twist", ",".join(map(str, TWIST)),
                "--format", "dataset", "--parts", "5", "--out", str(cli_out))
    assert r.returncode == 0, r.stderr
    for f in sorted(os.listdir(cli_out)):
        if f.endswith(".parquet") or f == "summary.json":
            assert (cli_out / f).read_bytes() == (out / f).read_bytes(), f
    pl = pytest.importorskip("polars")
    frame = pl.scan_parquet(str(out / "*.parquet")).collect()
    assert frame.height == 48
    assert frame["n_full"].to_list() == table.column("n_full").to_pylist()


def test_dask_map_with_a_wrench_box_equals_the_cli_dataset(client, tmp_path, cli_raw):
    """wrench, wrench_fail and wrench_box reach every task: the dataset is the CLI's
    `--format dataset` with the same --wrench flags, byte for byte."""
    wrench, box = [0, 0, -50, 0, 0, 0], [5, 5, 5, 0.5, 0.5, 0.5]
    out = tmp_path / "ds"
    s = pdask.map("redundant-6pups", GRID, client, parts=3, out=out, twist=TWIST,
                  wrench=wrench, wrench_fail={"1.l": "broken"}, wrench_box=box)
    assert s["wrench"]["box"] == box
    cli_out = tmp_path / "cli"
    r = cli_raw("map", "redundant-6pups", "--grid", GRID, "--twist", ",".join(map(str, TWIST)),
                "--wrench", ",".join(map(str, wrench)), "--wrench-fail", "1.l=broken",
                "--wrench-box", ",".join(map(str, box)),
                "--format", "dataset", "--parts", "3", "--out", str(cli_out))
    assert r.returncode == 0, r.stderr
    names = sorted(f for f in os.listdir(cli_out) if f.endswith(".parquet") or f == "summary.json")
    assert len(names) == 4
    for f in names:
        assert (cli_out / f).read_bytes() == (out / f).read_bytes(), f
    assert "wrench_feasible" in read(out).column_names


def test_a_killed_worker_leaves_the_result_complete(client, single, tmp_path):
    marker = tmp_path / "killed"

    def hook(index, marker=str(marker)):
        # the first task of part 2 takes its worker process down while it holds the task
        if index == 2 and not os.path.exists(marker):
            open(marker, "w").close()
            os._exit(1)

    out = tmp_path / "ds"
    s = pdask.map("redundant-6pups", GRID, client, parts=4, out=out, twist=TWIST, _hook=hook)
    assert marker.exists()
    table, summary = single
    assert read(out).equals(table)
    same_summary(s, summary)


def test_parts_merged_in_shuffled_order_give_the_same_summary(client, tmp_path):
    out = tmp_path / "ds"
    want = pdask.map("redundant-6pups", GRID, client, parts=6, out=out, twist=TWIST)
    stats = sorted(os.listdir(out / "_stats"))
    for seed in range(3):
        d = tmp_path / f"s{seed}"
        (d / "_stats").mkdir(parents=True)
        order = stats[:]
        random.Random(seed).shuffle(order)
        for f in order:  # written (and so listed) in another order
            shutil.copy(out / "_stats" / f, d / "_stats" / f)
        assert parafault.finish_dataset(d) == want
    # a missing part is refused
    os.remove(d / "_stats" / stats[0])
    with pytest.raises(parafault.InputError):
        parafault.finish_dataset(d)


def test_python_m_parafault_dask_refuses_bad_input(tmp_path):
    import subprocess
    import sys

    r = subprocess.run(
        [sys.executable, "-m", "parafault.dask", "map", "redundant-6pups", "--grid", "x=0:1:0",
         "--parts", "2", "--out", str(tmp_path / "o"), "--workers", "1"],
        capture_output=True, text=True,
    )
    assert r.returncode == 2, r.stderr
    assert "grid" in r.stderr.strip().splitlines()[-1]
