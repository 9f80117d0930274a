"""The paper's numbers through Python: eq. 25-32 (sec. 4.2) and Table 1, cases 1-4
(recomputed values of paper-values.md; the paper prints three decimals)."""

import math

import numpy as np
import pytest

import parafault

PRINT = 1e-3


@pytest.fixture(scope="module")
def prpr():
    return parafault.load("paper-3prpr")


TABLE1 = [1.0, 0.5, math.radians(-30.0)]


def close(got, want, tol=PRINT):
    np.testing.assert_allclose(np.asarray(got), np.asarray(want), rtol=0, atol=tol)


def test_eq_25_jacobian(prpr):
    j = prpr.leg_jacobian([0.0, -1.5, math.radians(-30.0)], 1)
    assert j.shape == (3, 4) and j.dtype == np.float64
    close(j, [[1, 0, 1, 0], [0, 2, 0, 0.25], [0, 1, 0, 1]], 1e-9)


def test_eq_26_to_32(prpr):
    r = prpr.recover([0.0, -1.5, -30.0], [1, 1, 0], {"1.d": "jam"}, degrees=True)
    close(r.q_dot, [0.5, 0.571, 0.5, -0.571])  # eq. 26
    close(r.q_dot_f, [0.0, 0.571, 0.5, -0.571])  # eq. 27
    close(r.v_f, [0.5, 1.0, 0.0])  # eq. 28
    close(r.dq_corr, [0.0, 0.0, 0.5, 0.0])  # eq. 29
    close(r.q_dot_r, [0.0, 0.571, 1.0, -0.571])  # eq. 30
    close(r.v_r, [1.0, 1.0, 0.0], 1e-9)  # eq. 31
    close(r.dv_f_held, [0.5, 0.0, 0.0])  # eq. 32
    assert r.verdict == "full"


def test_table_1_joint_values(prpr):
    c = prpr.inverse_kinematics(TABLE1)
    close(c[1], [0.0, math.radians(-143.973), 3.400, math.radians(-36.027)])
    assert len(c) == 3 and len(c.q) == 3


def test_table_1_case_1(prpr):
    r = prpr.recover(TABLE1, [1, 2, 0.873], {"1.d": 5.0})
    close(r.v_f, [5.086, 2.0, 0.873])
    close(r.dq_corr, [0.0, 0.707, -3.305, -0.707])
    close(r.dv_r, [0, 0, 0], 1e-9)
    assert r.verdict == "full" and r.rank_f == 3


def test_table_1_case_2(prpr):
    r = prpr.recover(TABLE1, [1, 2, 0.873], {"alpha": "jam", "beta": "jam"}, leg=1)
    close(r.v_perp, [0.0, 0.0, 0.873])
    close(r.v_f, [1.818, 0.657, 0.0])
    close(r.dq_corr, [-2.664, 0.0, 2.282, 0.0])
    close(r.dv_f, [-0.818, 1.343, 0.873])
    close(r.dv_f_held, [-0.818, 1.343, 0.0])
    assert r.verdict == "partial"
    assert r.recoverable == [True, True, False]
    assert r.rank_f == 2


def test_table_1_case_3(prpr):
    r = prpr.recover(TABLE1, [1, 0, 0.873], {"1.l": 0})
    close(r.v_f, [0.747, -0.184, 0.873])
    close(r.dq_corr, [0.387, 0.067, 0.0, -0.067])
    assert r.verdict == "full"


def test_table_1_case_4_as_printed(prpr):
    r = prpr.recover(TABLE1, [1, 0, 0.873], {"1.d": 0.4, "1.alpha": 0})
    close(r.v_f, [0.6529, 0.4388, 1.0193], 1e-4)
    close(r.dq_corr, [0.0, 0.0, 0.0592, -0.2491], 1e-4)
    close(r.dv_r, [0.2992, -0.4113, 0.1028], 1e-4)
    assert r.verdict == "partial"
    assert r.recoverable == [False, False, False]


def test_recovery_arrays_and_dict(prpr):
    r = prpr.recover(TABLE1, np.array([1.0, 2.0, 0.873]), {"1.d": 5.0})
    for name in ("q", "q_dot", "q_dot_f", "dq_corr", "q_dot_r"):
        a = getattr(r, name)
        assert isinstance(a, np.ndarray) and a.dtype == np.float64 and a.shape == (4,)
    for name in ("v_f", "dv_f", "v_perp", "v_r", "dv_r", "dv_f_held"):
        assert getattr(r, name).shape == (3,)
    assert r.jacobian.shape == (3, 4)
    d = r.to_dict()
    assert d["leg"] == 1 and d["verdict"] == "full"
    assert d["v_f"] == r.v_f.tolist()
    assert len(r.legs) == 1 and r.legs[0].leg == 1


def test_multi_leg(prpr):
    r = prpr.recover(TABLE1, [1, 2, 0.873], {"1.d": 5.0, "2.alpha": "jam"})
    assert [x.leg for x in r.legs] == [1, 2]
    assert r.verdict in ("full", "partial")
    with pytest.raises(AttributeError, match="legs"):
        r.v_f
    d = r.to_dict()
    assert set(d) == {"verdict", "legs", "platform"} and len(d["legs"]) == 2


def test_repr_prints_table_1_case_1(prpr):
    r = prpr.recover([1, 0.5, -30], [1, 2, 0.873], {"1.d": 5.0}, degrees=True)
    assert repr(r) == (
        "Recovery(verdict='full', legs=[LegRecovery(leg=1, verdict='full', "
        "v_f=[5.086, 2.000, 0.873], dq_corr=[0.000, 0.707, -3.305, -0.707])])"
    )
