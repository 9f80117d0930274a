"""failure_measures on random Jacobians against numpy's SVD, and the Cauchy-Binet
identity: over all failure sets of size i of an m x n Jacobian of full row rank,
sum r^2 = C(n - m, i)."""

import itertools
import math

import numpy as np
import pytest

import parafault


def reference(j, joints, twist=None):
    m, n = j.shape
    healthy = [c for c in range(n) if c not in joints]
    jf = j[:, healthy]
    sv = np.linalg.svd(jf, compute_uv=False) if healthy else np.zeros(0)
    full = np.linalg.svd(j, compute_uv=False)
    sigma_min = sv[m - 1] if len(sv) >= m else 0.0
    r = np.prod([sv[k] if k < len(sv) else 0.0 for k in range(m)]) / np.prod(full[:m])
    out = {"sigma_min": sigma_min, "r": r}
    if twist is not None:
        v = np.asarray(twist, dtype=float)
        vp = v - jf @ (np.linalg.pinv(jf) @ v) if healthy else v
        out["v_perp_norm"] = np.linalg.norm(vp)
    return out


@pytest.mark.parametrize("m,n,k", [(3, 4, 2), (3, 6, 3), (6, 8, 2), (6, 12, 3), (2, 5, 2)])
def test_against_numpy_svd(m, n, k):
    rng = np.random.default_rng(1000 * m + n)
    for _ in range(5):
        j = rng.normal(size=(m, n))
        v = rng.normal(size=m)
        got = parafault.failure_measures(j, k, twist=v)
        sets = [c for i in range(1, k + 1) for c in itertools.combinations(range(n), i)]
        assert [tuple(x - 1 for x in g["joints"]) for g in got] == sets
        for g, s in zip(got, sets):
            ref = reference(j, s, v)
            assert g["sigma_min"] == pytest.approx(ref["sigma_min"], rel=1e-9, abs=1e-12)
            assert g["relative_manipulability"] == pytest.approx(ref["r"], rel=1e-9, abs=1e-12)
            assert g["v_perp_norm"] == pytest.approx(ref["v_perp_norm"], rel=1e-6, abs=1e-9)
            assert g["rank"] == np.linalg.matrix_rank(j[:, [c for c in range(n) if c not in s]])
            assert g["verdict"] == ("full" if g["v_perp_norm"] < 1e-8 else "partial")


@pytest.mark.parametrize("m,n", [(3, 4), (3, 5), (3, 7), (6, 8), (6, 10), (2, 6)])
def test_sum_r_squared_is_binomial(m, n):
    rng = np.random.default_rng(7 * m + n)
    j = rng.normal(size=(m, n))
    got = parafault.failure_measures(j, n - m)
    for i in range(1, n - m + 1):
        s = sum(g["relative_manipulability"] ** 2 for g in got if len(g["joints"]) == i)
        assert s == pytest.approx(math.comb(n - m, i), rel=1e-9)


def test_no_twist_gives_none():
    got = parafault.failure_measures(np.eye(3, 4), 1)
    assert len(got) == 4
    assert all(g["verdict"] is None and g["v_perp_norm"] is None for g in got)
    # locking the free 4th column keeps r = 1; locking any other drops the rank
    assert got[3]["relative_manipulability"] == pytest.approx(1.0)
    assert [g["rank"] for g in got] == [2, 2, 2, 3]


def test_list_input_and_non_contiguous():
    j = np.asfortranarray(np.random.default_rng(3).normal(size=(3, 5)))
    a = parafault.failure_measures(j, 2)
    b = parafault.failure_measures(np.ascontiguousarray(j), 2)
    assert a == b
    assert parafault.failure_measures(j.tolist(), 2) == a
    assert parafault.failure_measures([[1, 0, 0, 1], [0, 1, 0, 0], [0, 0, 1, 0]], 1)[3]["rank"] == 3
