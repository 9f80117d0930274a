"""Issue 10 in Python: Robot.recover(...).platform is the platform-level analysis of
`parafault recover --json` (every failure mode, free and broken included), checked
against the CLI and against hand-derived facts (a freed 3-RPR actuator leaves one
uncontrolled direction orthogonal to the remaining constraint rows; a lost leg of
Fig. 2(b) keeps control; the achievable twist of Fig. 2(c) with a jammed beta is the
projection of V on leg 1's plane of twists)."""

import numpy as np
import pytest

import parafault

POSE = [0.3, -0.2, -30]
V = [1, 2, 0.873]


@pytest.mark.parametrize(
    "model,flags,fail",
    [
        ("paper-3rpr", ["--fail", "2.l=free"], {"2.l": "free"}),
        ("paper-fig2b", ["--fail", "1.alpha=broken"], {"1.alpha": "broken"}),
        ("paper-fig2c", ["--fail", "1.beta=jam", "--fail", "2.alpha=free"], {"1.beta": "jam", "2.alpha": "free"}),
        ("paper-3prpr", ["--fail", "1.d=vel:0.5"], {"1.d": "vel:0.5"}),
        ("paper-fig2c", ["--fail", "1.beta=jam", "--weights-task", "1,1,100"], {"1.beta": "jam"}),
    ],
)
def test_platform_equals_cli(cli, model, flags, fail):
    kw = {"weights_task": [1, 1, 100]} if "--weights-task" in flags else {}
    want = cli("recover", model, "--pose", "0.3,-0.2,-30", "--twist", "1,2,0.873", *flags)
    r = parafault.load(model).recover(POSE, V, fail, degrees=True, **kw)
    assert r.to_dict() == want
    assert r.platform == want["platform"]


def test_free_actuator_of_the_3rpr_is_uncontrolled():
    p = parafault.load("paper-3rpr").recover(POSE, V, {"2.l": "free"}, degrees=True).platform
    assert p["verdict"] == "uncontrolled"
    assert p["constraint_rank"] == 2
    (u,) = p["uncontrolled_directions"]
    assert abs(np.linalg.norm(u) - 1) < 1e-12
    assert p["controlled_before_failure"]


def test_broken_leg_of_fig2b_keeps_control():
    p = parafault.load("paper-fig2b").recover(POSE, V, {"3.l": "broken"}, degrees=True).platform
    assert p["verdict"] == "full"
    assert p["lost_legs"] == [3]
    assert [c["leg"] for c in p["legs"]] == [1, 2, 4]
    assert np.allclose(p["v"], V, atol=1e-12)


def test_fig2c_beta_jam_is_the_projection_on_leg_1():
    r = parafault.load("paper-fig2c")
    rec = r.recover(POSE, V, {"1.beta": "jam"}, degrees=True)
    p = rec.platform
    assert p["verdict"] == "partial"
    # leg 1 allows range([J_alpha, J_l]): V* is V's orthogonal projection on it
    j = r.leg_jacobian(POSE, 1, degrees=True)[:, :2]
    proj = j @ np.linalg.pinv(j) @ np.array(V, dtype=float)
    assert np.allclose(p["v"], proj, atol=1e-12)
    assert np.allclose(np.array(V) - np.array(p["v"]), p["dv"], atol=1e-12)


def test_bad_modes_and_weights_are_input_errors():
    r = parafault.load("paper-3rpr")
    with pytest.raises(parafault.InputError, match="passive already"):
        r.recover(POSE, V, {"1.beta": "free"}, degrees=True)
    with pytest.raises(parafault.InputError, match="not a failure mode"):
        r.recover(POSE, V, {"1.l": "loose"}, degrees=True)
    with pytest.raises(parafault.InputError, match="no leg is left"):
        r.recover(POSE, V, {f"{i}.l": "broken" for i in (1, 2, 3)}, degrees=True)
    with pytest.raises(parafault.InputError, match="weights_task"):
        r.recover(POSE, V, {"1.l": "jam"}, weights_task=[1, 0, 1], degrees=True)
