"""Bad input raises the package's exceptions (ValueError subclasses) with the CLI's
messages; nothing panics across the boundary."""

import math

import numpy as np
import pytest

import parafault


def test_exception_classes():
    for e in (parafault.ModelError, parafault.InputError, parafault.KinematicsError):
        assert issubclass(e, ValueError)
        assert e.__module__ == "parafault"


def test_unknown_model(cli_raw):
    with pytest.raises(parafault.ModelError) as e:
        parafault.load("no-such-model")
    out = cli_raw("check", "no-such-model")
    assert out.returncode == 2
    # the CLI prints "error: <message>"; the message is the same
    assert str(e.value) in out.stderr
    assert "built-in models: paper-3prpr" in str(e.value)


def test_bad_model_file(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text("name = 'x'\ndimension = 4\n")
    with pytest.raises(parafault.ModelError, match="bad.toml"):
        parafault.load(str(f))


@pytest.fixture(scope="module")
def prpr():
    return parafault.load("paper-3prpr")


POSE = [1.0, 0.5, math.radians(-30)]


def test_wrong_twist_length(prpr):
    with pytest.raises(parafault.InputError, match=r"twist: expected 3 numbers .* got 2"):
        prpr.recover(POSE, [1, 2], {"1.d": 5.0})
    with pytest.raises(parafault.InputError, match="twist"):
        prpr.inspect(POSE, [1, 2, 3, 4])


def test_nan(prpr):
    with pytest.raises(parafault.InputError, match="not a finite number"):
        prpr.recover(POSE, [1, float("nan"), 0], {"1.d": 5.0})
    with pytest.raises(parafault.InputError, match="pose"):
        prpr.inverse_kinematics([float("nan"), 0, 0])
    with pytest.raises(parafault.InputError, match="not finite"):
        prpr.recover(POSE, [1, 2, 0], {"1.d": float("inf")})
    with pytest.raises(parafault.InputError, match="NaN"):
        parafault.failure_measures(np.array([[1.0, np.nan]]), 1)


def test_unreachable_pose(cli_raw):
    r = parafault.load("3rrr")
    with pytest.raises(parafault.KinematicsError, match="out of reach") as e:
        r.recover([5, 5, 0], [1, 0, 0], {"1.1": "jam"}, degrees=True)
    out = cli_raw("recover", "3rrr", "--pose", "5,5,0", "--twist", "1,0,0", "--fail", "1.1=jam")
    assert out.returncode == 2
    assert str(e.value).split(": ", 1)[1] in out.stderr


def test_bad_joint_and_leg(prpr):
    with pytest.raises(parafault.InputError, match=r"no joint 'x' on leg 1 \(joints: 1=d, 2=alpha, 3=l, 4=beta\)"):
        prpr.recover(POSE, [1, 2, 0], {"1.x": 5.0})
    with pytest.raises(parafault.InputError, match="leg 7 does not exist"):
        prpr.recover(POSE, [1, 2, 0], {"7.d": 5.0})
    with pytest.raises(parafault.InputError, match="names no leg"):
        prpr.recover(POSE, [1, 2, 0], {"d": 5.0})
    with pytest.raises(parafault.InputError, match="jam"):
        prpr.recover(POSE, [1, 2, 0], {"1.d": "stuck"})
    with pytest.raises(parafault.InputError, match="leg"):
        prpr.leg_jacobian(POSE, 0)
    with pytest.raises(parafault.InputError, match="weights must be > 0"):
        prpr.recover(POSE, [1, 2, 0], {"1.d": 5.0}, weights=[1, 0, 1, 1])
    with pytest.raises(parafault.InputError, match="leg 1 has 4 joints, got 2 values"):
        prpr.recover(POSE, [1, 2, 0], {"1.d": 5.0}, lambda_=[1, 2])
    with pytest.raises(parafault.InputError, match="not redundant"):
        prpr.inverse_kinematics(POSE, {"1.l": 2.0})
    with pytest.raises(parafault.InputError, match="more joints than a leg has"):
        prpr.inspect(POSE, None, 5)


def test_bad_jacobian():
    with pytest.raises(parafault.InputError, match="rows"):
        parafault.failure_measures(np.zeros((7, 8)), 1)
    with pytest.raises(parafault.InputError, match="2-D"):
        parafault.failure_measures(np.zeros(3), 1)
    with pytest.raises(parafault.InputError, match="twist"):
        parafault.failure_measures(np.eye(3), 1, twist=[1, 2])
    with pytest.raises(parafault.InputError, match="failure sets"):
        parafault.failure_measures(np.ones((3, 60)), 30)
