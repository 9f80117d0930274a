"""Every Python result equals the CLI's --json output for the same inputs (planar and
spatial). Poses are given in degrees with degrees=True, the conversion the CLI does, so
the numbers are equal to the last bit."""

import pytest

import parafault

RECOVER = [
    # (model, pose (deg), twist, CLI --fail/--leg flags, Python fail dict, kwargs)
    ("paper-3prpr", [1, 0.5, -30], [1, 2, 0.873], ["--leg", "1", "--fail", "d=5"], {"1.d": 5.0}, {}),
    ("paper-3prpr", [1, 0.5, -30], [1, 2, 0.873], ["--leg", "1", "--fail", "alpha=0", "--fail", "beta=jam"], {"1.alpha": 0, "1.beta": "jam"}, {}),
    ("paper-3prpr", [1, 0.5, -30], [1, 0, 0.873], ["--leg", "1", "--fail", "d=0.4", "--fail", "alpha=0"], {"1.d": 0.4, "1.alpha": 0.0}, {}),
    ("paper-3prpr", [1, 0.5, -30], [1, 2, 0.873], ["--fail", "1.d=5", "--fail", "2.beta=jam"], {"1.d": 5.0, "2.beta": "jam"}, {}),
    ("paper-3prpr", [1, 0.5, -30], [1, 2, 0.873], ["--leg", "1", "--fail", "d=5", "--weights", "1,2,3,4", "--lambda", "0.1,0,0,0.2"], {"1.d": 5.0}, {"weights": [1, 2, 3, 4], "lambda_": [0.1, 0, 0, 0.2]}),
    ("paper-3rpr", [0.2, -0.3, 10], [0.5, -0.2, 0.3], ["--leg", "2", "--fail", "l=jam"], {"2.l": "jam"}, {}),
    ("3rrr", [0.05, 0.02, 5], [0.1, 0.05, 0.2], ["--leg", "3", "--fail", "1=jam"], {"3.1": "jam"}, {}),
    ("stewart-6ups", [0, 0, 1, 0, 0, 0], [0.1, 0, 0, 0, 0, 0.2], ["--leg", "1", "--fail", "1=jam"], {"1.1": "jam"}, {}),
    ("redundant-6pups", [0.05, 0, 1, 5, 0, 0], [0.1, 0, 0.05, 0, 0.1, 0], ["--leg", "4", "--fail", "2=0.3"], {"4.2": 0.3}, {}),
]


def fmt(xs):
    return ",".join(str(x) for x in xs)


@pytest.mark.parametrize("model,pose,twist,flags,fail,kw", RECOVER)
def test_recover_equals_cli(cli, model, pose, twist, flags, fail, kw):
    want = cli("recover", model, "--pose", fmt(pose), "--twist", fmt(twist), *flags)
    got = parafault.load(model).recover(pose, twist, fail, degrees=True, **kw).to_dict()
    assert got == want


def test_recover_limits_equals_cli(cli):
    want = cli(
        "recover", "paper-3prpr", "--pose", "0,-1.5,-30", "--twist", "1,1,0",
        "--leg", "1", "--fail", "d=jam", "--limit", "l=0.8", "--limit", "alpha=-0.3:0.5",
    )
    got = parafault.load("paper-3prpr").recover(
        [0, -1.5, -30], [1, 1, 0], {"d": "jam"}, leg=1,
        limits={"l": 0.8, "alpha": (-0.3, 0.5)}, degrees=True,
    )
    assert got.to_dict() == want
    assert got.limited["optimal"]["saturated"] == want["limited"]["optimal"]["saturated"]


def test_recover_limits_need_limits():
    with pytest.raises(parafault.InputError, match="has no velocity limits"):
        parafault.load("paper-3prpr").recover([0, -1.5, -0.5], [1, 1, 0], {"1.d": "jam"}, limits=True)


def test_recover_held_joint_equals_cli(cli):
    want = cli(
        "recover", "paper-3prpr", "--pose", "1,0.5,-30", "--twist", "1,2,0.873",
        "--leg", "1", "--fail", "l=jam", "--joint", "1.d=0.3", "--joint", "2.d=-0.2",
    )
    r = parafault.load("paper-3prpr")
    got = r.recover(
        [1, 0.5, -30], [1, 2, 0.873], {"1.l": "jam"}, joints={"1.d": 0.3, "2.d": -0.2},
        degrees=True,
    ).to_dict()
    assert got == want


INSPECT = [
    ("paper-3prpr", [0, -1.5, -30], [1, 1, 0], 1),
    ("paper-3prpr", [1, 0.5, -30], None, 2),
    ("paper-3rpr", [0.2, -0.3, 10], [0.5, -0.2, 0.3], 3),
    ("3rrr", [0.05, 0.02, 5], None, 2),
    ("stewart-6ups", [0, 0, 1, 0, 0, 0], [0.1, 0, 0, 0, 0, 0.2], 2),
    ("redundant-6pups", [0.05, 0, 1, 5, 0, 0], None, 1),
]


@pytest.mark.parametrize("model,pose,twist,k", INSPECT)
def test_inspect_equals_cli(cli, model, pose, twist, k):
    args = ["inspect", model, "--pose", fmt(pose), "--failures", str(k)]
    if twist is not None:
        args += ["--twist", fmt(twist)]
    want = cli(*args)
    got = parafault.load(model).inspect(pose, twist, k, degrees=True).to_dict()
    assert got == want


INSPECT_MODES = [
    # (model, pose (deg), twist, k, modes as the CLI's --modes)
    ("paper-fig2c", [0, 0, 0], None, 1, "jam,free,broken"),
    ("paper-fig2b", [0.1, -0.2, 10], [0.5, -0.2, 0.3], 1, "free,broken"),
    ("paper-3prpr", [1, 0.5, -30], [1, 2, 0.873], 2, "broken,jam"),
    ("stewart-6ups", [0, 0, 1, 0, 0, 0], None, 1, "free"),
]


@pytest.mark.parametrize("model,pose,twist,k,modes", INSPECT_MODES)
def test_inspect_modes_equals_cli(cli, model, pose, twist, k, modes):
    args = ["inspect", model, "--pose", fmt(pose), "--failures", str(k), "--modes", modes]
    if twist is not None:
        args += ["--twist", fmt(twist)]
    want = cli(*args)
    r = parafault.load(model)
    got = r.inspect(pose, twist, k, modes=modes.split(","), degrees=True)
    assert got.to_dict() == want
    assert set(got.tolerant) == set(modes.split(","))
    # the comma-separated string form is the same call
    assert r.inspect(pose, twist, k, modes=modes, degrees=True).to_dict() == want


def test_inspect_modes_default_is_jam(cli):
    want = cli("inspect", "paper-fig2c", "--pose", "0,0,0", "--failures", "1", "--modes", "jam")
    got = parafault.load("paper-fig2c").inspect([0, 0, 0], None, 1, degrees=True).to_dict()
    assert got == want


@pytest.mark.parametrize("modes,msg", [
    (["jam", "loose"], "'loose' is not a failure mode"),
    ("jam,jam", "'jam' is given twice"),
    ([], "at least one"),
    (3, "expected a sequence"),
])
def test_inspect_modes_bad_input(modes, msg):
    with pytest.raises(parafault.InputError, match=msg):
        parafault.load("paper-fig2c").inspect([0, 0, 0], None, 1, modes=modes)


@pytest.mark.parametrize("model,pose,wrench", [
    ("paper-fig2c", [0.3, -0.2, -30], [3, -2, 0.5]),
    ("cable-4", [0.2, 0.1, 0], [0, 9.81, 0]),
    ("cable-8", [0, 0, 1.5, 0, 0, 0], [0, 0, 98.1, 0, 0, 0]),
])
def test_inspect_wrench_equals_cli(cli, model, pose, wrench):
    want = cli("inspect", model, "--pose", fmt(pose), "--failures", "1", "--wrench", fmt(wrench))
    got = parafault.load(model).inspect(pose, None, 1, wrench=wrench, degrees=True)
    assert got.to_dict() == want
    assert got.wrench_survey["tolerant"] == want["wrench_survey"]["tolerant"]


def test_inspect_attributes():
    i = parafault.load("paper-3prpr").inspect([0, -1.5, -30], [1, 1, 0], 1, degrees=True)
    assert len(i.legs) == 3
    assert i.manipulator["controlled"] is True
    assert i.worst_single_failure_sigma_min == pytest.approx(0.0, abs=1e-9)


def test_failure_measures_equal_inspect(cli):
    """parafault.failure_measures on the leg Jacobian gives inspect's per-set measures."""
    r = parafault.load("stewart-6ups")
    pose = [0.02, -0.01, 1.05, 3, -2, 4]
    twist = [0.1, 0, 0, 0, 0, 0.2]
    want = cli("inspect", "stewart-6ups", "--pose", fmt(pose), "--twist", fmt(twist), "--failures", "2")
    for leg in want["legs"]:
        j = r.leg_jacobian(pose, leg["leg"], degrees=True)
        assert j.tolist() == leg["jacobian"]
        got = parafault.failure_measures(j, 2, twist=twist)
        # inspect adds the platform-level verdict of each jam (issue 10): not a measure
        # of the leg Jacobian alone
        per_leg = [
            {k: v for k, v in f.items() if k not in ("mode", "platform_verdict")}
            for f in leg["failures"]
        ]
        assert got == per_leg
