"""Robot.statics (issue 14) equals `parafault statics --json` for the same inputs, and
its numbers obey the statics identities (the wrench map sends the efforts onto the
wrench held; tensions stay in their bounds)."""

import numpy as np
import pytest

import parafault

CASES = [
    # (model, pose (deg), wrench, CLI flags, Python kwargs)
    ("paper-3rpr", [0, 0, -30], [10, -5, 1], ["--fail", "1.l=free"], {"fail": {"1.l": "free"}}),
    ("paper-3rpr", [0, 0, -30], [10, -5, 1], ["--effort-limit", "2.l=-3:3"], {"effort_limits": {"2.l": (-3.0, 3.0)}}),
    ("cable-4", [0.2, 0.1, 0], [0, 9.81, 0], [], {}),
    ("cable-4", [0.2, 0.1, 0], [0, 9.81, 0], ["--fail", "3.l=broken"], {"fail": {"3.l": "broken"}}),
    ("stewart-6ups", [0, 0, 1, 0, 0, 0], [0, 0, 100, 0, 0, 0], ["--fail", "1.l=jam"], {"fail": {"1.l": "jam"}}),
]


def fmt(xs):
    return ",".join(str(x) for x in xs)


@pytest.mark.parametrize("model,pose,wrench,flags,kw", CASES)
def test_statics_equals_cli(cli, model, pose, wrench, flags, kw):
    want = cli("statics", model, "--pose", fmt(pose), "--wrench", fmt(wrench), *flags)
    got = parafault.load(model).statics(pose, wrench, degrees=True, **kw)
    assert got == want


def test_cable_tensions_in_bounds_and_wrench_map():
    r = parafault.load("cable-4").statics([0.2, 0.1, 0], [0, 9.81, 0], degrees=True)
    assert r["verdict"] == "full" and r["feasible"]
    t = np.array(r["efforts"])
    assert np.all(t >= 0.001 - 1e-6) and np.all(t <= 60 + 1e-6)
    h = np.array(r["wrench_map"])
    assert h.shape == (3, 4)
    np.testing.assert_allclose(h @ t, [0, 9.81, 0], atol=1e-6)
    assert r["wrench_closure"] is True


def test_bad_mode_is_value_error():
    with pytest.raises(ValueError, match="free"):
        parafault.load("paper-3rpr").statics([0, 0, -30], [1, 0, 0], {"1.l": "vel:2"}, degrees=True)


def test_wrench_box_equals_cli(cli):
    """statics(wrench_box=) is `statics --wrench-box --json`; inspect(wrench_box=) the
    survey of `inspect --wrench-box`."""
    want = cli("statics", "cable-4", "--pose", "0.2,0.1,5", "--wrench", "0,9.81,0",
               "--wrench-box", "2,2,0.2")
    r = parafault.load("cable-4")
    got = r.statics([0.2, 0.1, 5], [0, 9.81, 0], degrees=True, wrench_box=[2, 2, 0.2])
    assert got == want
    ws = got["wrench_set"]
    assert ws["vertices"] == 8 and ws["feasible"] and ws["box_scale"] > 1.0
    # zero box: one vertex, the single-wrench verdict
    z = r.statics([0.2, 0.1, 5], [0, 9.81, 0], degrees=True, wrench_box=[0, 0, 0])
    assert z["wrench_set"]["vertices"] == 1
    assert z["wrench_set"]["feasible"] == z["feasible"]
    want_i = cli("inspect", "cable-4", "--pose", "0.2,0.1,5", "--wrench", "0,9.81,0",
                 "--wrench-box", "2,2,0.2")
    got_i = r.inspect([0.2, 0.1, 5], wrench=[0, 9.81, 0], degrees=True, wrench_box=[2, 2, 0.2])
    assert got_i.to_dict()["wrench_survey"] == want_i["wrench_survey"]


@pytest.mark.parametrize("box", [[2, -2, 0.2], [2, float("nan"), 0.2], [2, 2]])
def test_bad_wrench_box_raises_input_error(box):
    r = parafault.load("cable-4")
    with pytest.raises(parafault.InputError, match="wrench_box"):
        r.statics([0, 0, 0], [0, 9.81, 0], wrench_box=box)
    with pytest.raises(parafault.InputError, match="wrench_box"):
        r.inspect([0, 0, 0], wrench=[0, 9.81, 0], wrench_box=box)
    with pytest.raises(parafault.InputError, match="wrench_box"):
        r.map(x=(-0.5, 0.5, 3), y=(-0.5, 0.5, 3), wrench=[0, 9.81, 0], wrench_box=box)
