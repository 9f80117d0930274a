"""Robot.simulate: per-controller time series equal to the CLI's timeseries.csv, the
summary equal to its summary.json, and Simulation.write(dir) the files of `parafault
simulate --out` byte for byte, plots included (planar, spatial, one controller and all
three)."""

import csv
import json
import math

import numpy as np
import pytest

import parafault
from conftest import assert_same_files

CASES = [
    # (model, CLI flags, Python args, kwargs)
    (
        "paper-3prpr",
        ["--path", "circle:0,0,0.25,-60", "--duration", "2", "--dt", "0.05", "--fail", "1.l=jam@1", "--compare"],
        ("circle:0,0,0.25,-60",),
        dict(duration=2, dt=0.05, fail={"1.l": "jam@1"}, controllers=("none", "paper", "optimal")),
    ),
    (
        "paper-3prpr",
        ["--path", "line:0,0,-30,0.2,0.1,-20", "--duration", "1", "--dt", "0.05", "--fail", "2.d=free@0.5"],
        ("line:0,0,-30,0.2,0.1,-20",),
        dict(duration=1, dt=0.05, fail={"2.d": "free@0.5"}, controllers=["paper"]),
    ),
    (
        "redundant-6pups",
        ["--path", "line:0,0,1,0,0,0,0.1,0.05,1.1,5,-5,10", "--duration", "1", "--dt", "0.05", "--fail", "1.l=jam", "--fail-at", "0.5", "--recover", "none", "--gain", "2"],
        ("line:0,0,1,0,0,0,0.1,0.05,1.1,5,-5,10",),
        dict(duration=1, dt=0.05, fail={"1.l": "jam"}, fail_at=0.5, controllers="none", gain=2.0),
    ),
    (
        "paper-fig2c",
        ["--path", "circle:0,0,0.25,-30", "--duration", "1", "--dt", "0.02", "--fail", "1.beta=jam@0.5", "--weights-task", "1,1,100"],
        ("circle:0,0,0.25,-30",),
        dict(duration=1, dt=0.02, fail={"1.beta": "jam@0.5"}, controllers=["paper"], weights_task=[1, 1, 100]),
    ),
]


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return rows


@pytest.mark.parametrize("model,flags,args,kw", CASES)
def test_simulate_equals_cli(cli_raw, tmp_path, model, flags, args, kw):
    out = tmp_path / "sim"
    run = cli_raw("simulate", model, *flags, "--out", str(out))
    assert run.returncode == 0, run.stderr
    sim = parafault.load(model).simulate(*args, **kw)
    assert sim.summary == json.loads((out / "summary.json").read_text())
    rows = read_csv(out / "timeseries.csv")
    table = sim.to_arrow()
    assert table.column_names == list(rows[0].keys())
    assert table.num_rows == len(rows)
    for c in sim.controllers:
        mine = sim.series(c)
        theirs = [r for r in rows if r["controller"] == c]
        assert len(theirs) == len(mine["t"]) > 0
        for name, values in mine.items():
            col = [r[name] for r in theirs]
            if name in ("verdict", "saturated"):
                assert values == col, name
            elif name == "task_scale":
                want = np.array([float(x) if x else np.nan for x in col])
                np.testing.assert_array_equal(values, want)
            else:
                assert values.tolist() == [float(x) for x in col], name
    # the Arrow table holds the same rows
    ts = table.column("task_scale").to_pylist()
    assert ts == [float(r["task_scale"]) if r["task_scale"] else None for r in rows]
    assert table.column("t").to_pylist() == [float(r["t"]) for r in rows]
    # str(): the CLI's table (its stdout but the closing "wrote DIR" line)
    printed = run.stdout.splitlines(keepends=True)
    assert printed[-1].startswith("wrote ")
    assert str(sim) + "\n" == "".join(printed[:-1])
    # Simulation.write: the CLI's files byte for byte, the plots included
    mine = tmp_path / "py"
    sim.write(mine)
    files = assert_same_files(mine, out)
    assert files == sorted(
        ["timeseries.csv", "summary.json", "path.svg", "path.png", "errors.png", "joints.png"]
    )


def test_simulate_structured_path_equals_string():
    r = parafault.load("paper-3prpr")
    a = r.simulate("line:0,0,-30,0.2,0.1,-20", 1, 0.05, {"1.l": "jam@0.5"})
    b = r.simulate(("line", [0, 0, -30], [0.2, 0.1, -20]), 1, 0.05, {"1.l": "jam@0.5"}, degrees=True)
    c = r.simulate(
        ("line", [0, 0, math.radians(-30)], [0.2, 0.1, math.radians(-20)]), 1, 0.05,
        {"1.l": "jam@0.5"},
    )
    for ctrl in ("none", "paper"):
        assert a.series(ctrl)["px"].tolist() == b.series(ctrl)["px"].tolist()
        np.testing.assert_allclose(a.series(ctrl)["phi"], c.series(ctrl)["phi"], atol=1e-12)
    s = a.series("paper")
    assert s["t"].dtype == np.float64 and s["uncontrolled"].dtype == np.int64
    # the paper's correction keeps the path where no correction drifts off it
    assert a.summary["paper"]["max_position_error"] < a.summary["none"]["max_position_error"]


def test_simulate_waypoints():
    r = parafault.load("paper-3prpr")
    sim = r.simulate(("waypoints", [0, 0.5, 1], [[0, 0, -0.5], [0.1, 0, -0.5], [0.1, 0.1, -0.4]]), dt=0.05)
    assert sim.summary["duration"] == 1
    assert len(sim.series("paper")["t"]) == 21


def test_simulate_bad_input():
    r = parafault.load("paper-3prpr")
    with pytest.raises(parafault.InputError, match="duration"):
        r.simulate("line:0,0,-30,0.2,0.1,-20")
    with pytest.raises(parafault.InputError, match="not a controller"):
        r.simulate("line:0,0,-30,0.2,0.1,-20", 1, controllers=["best"])
    with pytest.raises(parafault.InputError, match="not a failure mode"):
        r.simulate("line:0,0,-30,0.2,0.1,-20", 1, fail={"1.l": "loose@0.5"})
    with pytest.raises(parafault.InputError, match="has no time"):
        r.simulate("line:0,0,-30,0.2,0.1,-20", 1, fail={"1.l": "jam"})
    with pytest.raises(parafault.InputError, match="dt"):
        r.simulate("line:0,0,-30,0.2,0.1,-20", 1, dt=0)
    with pytest.raises(parafault.InputError, match="path"):
        r.simulate("spiral:1,2", 1)
    with pytest.raises(parafault.KinematicsError, match="start pose"):
        parafault.load("3rrr").simulate("line:5,5,0,5.1,5,0", 1, 0.1)


def test_simulate_weights_task_is_applied_and_checked():
    """weights_task re-plans after the failure as --weights-task does: a heavy
    orientation weight keeps the orientation error far below the unweighted run's."""
    r = parafault.load("paper-fig2c")
    args = ("circle:0,0,0.25,-30",)
    kw = dict(duration=1, dt=0.02, fail={"1.beta": "jam@0.5"}, controllers=["paper"])
    plain = r.simulate(*args, **kw).summary["max_orientation_error"]
    heavy = r.simulate(*args, weights_task=[1, 1, 100], **kw).summary["max_orientation_error"]
    assert heavy < 0.2 * plain
    for bad in ([1, 0, 1], [1, 1], [1, float("nan"), 1]):
        with pytest.raises(parafault.InputError, match="weights_task"):
            r.simulate(*args, weights_task=bad, **kw)
