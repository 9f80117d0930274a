#!/usr/bin/env python3
"""NumPy baseline for workload W1 (planar 3-PRPR manipulator, jam-failure analysis).

Written "as a user would": poses are processed in chunks, and every chunk is
evaluated with stacked numpy linear algebra (one batched SVD over all
(pose, leg, failure-set) Jacobians). Used as a timing baseline and as a golden
reference (CSV) for the Rust implementation.

Model (paper eqs. 22-23), leg i with joints q = [d, alpha, l, beta], d = 0:
  B_i = P + r (cos(phi+theta_i), sin(phi+theta_i)),  C_i = (a_ix + d, a_iy)
  alpha = atan2(C - B), l = |C - B| (l > 0 branch), beta = wrap(phi + theta_i - alpha)
  J = [[1,  l sin a + r sin(a+b), -cos a,  r sin(a+b)],
       [0, -l cos a - r cos(a+b), -sin a, -r cos(a+b)],
       [0,  1,                     0,      1        ]]
Tolerance rules (all failures are jams, failed joint velocity = 0):
  * unreachable pose     : l < 1e-12 for some leg
  * sigma_min            : 3rd singular value of J_f (failed columns zeroed)
  * rank / pinv cut-off  : singular value s kept iff s > max(1e-12, 1e-9 * s_1)
                           (pinv built from the stacked SVD with that rule; the
                           same rule is used for pinv(J) of the healthy leg)
  * recoverable          : every |V_perp,k| <= 1e-9 + 1e-9 * ||V||_inf, with
                           V_perp = (I - J_f pinv(J_f)) V (eq. 14-15; for jams the same vector
                           as dV_r of eq. 11) -- the rule of parafault's `inspect`
                           (singularity::failure_measures: zero_atol = zero_rtol = 1e-9 at
                           the scale |V|_inf), which `parafault map` uses too
  * relative manipulab.  : sqrt(det(J_f J_f^T) / det(J J^T)) = prod(s(J_f)) / prod(s(J))
Grid: x = np.linspace(-1.5, 1.5, N), y = np.linspace(-1.2, 1.2, N), x fastest
(row = iy*N + ix); phi = -30 deg; V = [1, 2, 0.873].
"""
import argparse
import itertools
import json
import sys
import time

import numpy as np

A = np.array([[-2.0, -1.5], [2.0, -1.5], [0.0, 1.5]])  # base (rail) points A_i
R = 0.25                                                 # platform radius [m]
THETA = np.deg2rad([-150.0, -30.0, 90.0])                # platform point angles
D = 0.0                                                  # fixed rail joint value
PHI = np.deg2rad(-30.0)
V = np.array([1.0, 2.0, 0.873])
ABS_TOL, REL_TOL, REC_TOL, L_MIN = 1e-12, 1e-9, 1e-9, 1e-12

# Failure sets: 4 single-joint sets first, then 6 pairs. FAILED[k, j] = joint j jammed.
SETS = [(j,) for j in range(4)] + list(itertools.combinations(range(4), 2))
FAILED = np.zeros((len(SETS), 4), dtype=bool)
for k, s in enumerate(SETS):
    FAILED[k, list(s)] = True
N_SINGLE = 4


def wrap(a):
    """Wrap angles to (-pi, pi]."""
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


def leg_ik_jacobian(px, py, phi):
    """Inverse kinematics + leg Jacobians. px, py, phi: (M,). Returns q (M,3,4), J (M,3,3,4)."""
    ang = phi[:, None] + THETA[None, :]                    # (M, 3)
    bx = px[:, None] + R * np.cos(ang)
    by = py[:, None] + R * np.sin(ang)
    cx, cy = A[None, :, 0] + D, A[None, :, 1]
    ex, ey = cx - bx, cy - by
    alpha = np.arctan2(ey, ex)
    l = np.hypot(ex, ey)
    beta = wrap(ang - alpha)
    q = np.stack([np.full_like(l, D), alpha, l, beta], axis=-1)
    sa, ca = np.sin(alpha), np.cos(alpha)
    sab, cab = np.sin(alpha + beta), np.cos(alpha + beta)
    J = np.zeros(l.shape + (3, 4))
    J[..., 0, 0] = 1.0
    J[..., 0, 1] = l * sa + R * sab
    J[..., 0, 2] = -ca
    J[..., 0, 3] = R * sab
    J[..., 1, 1] = -l * ca - R * cab
    J[..., 1, 2] = -sa
    J[..., 1, 3] = -R * cab
    J[..., 2, 1] = 1.0
    J[..., 2, 3] = 1.0
    return q, J


def svd_pinv(J, want_pinv=True):
    """Stacked SVD + pinv with the rank rule. J (..., 3, 4).
    Returns s (..., 3), U (..., 3, 3), keep mask (..., 3), pinv (..., 4, 3) or None."""
    U, s, Vh = np.linalg.svd(J, full_matrices=False)       # U (...,3,3), s (...,3), Vh (...,3,4)
    keep = s > np.maximum(ABS_TOL, REL_TOL * s[..., :1])
    if not want_pinv:
        return s, U, keep, None
    s_inv = np.where(keep, 1.0 / np.where(keep, s, 1.0), 0.0)
    pinv = np.swapaxes(Vh, -1, -2) @ (s_inv[..., :, None] * np.swapaxes(U, -1, -2))
    return s, U, keep, pinv


def evaluate(px, py, phi):
    """Evaluate all 30 (leg, set) cases for M poses. Returns per-pose arrays."""
    M = px.shape[0]
    q, J = leg_ik_jacobian(px, py, phi)                    # (M, 3, 3, 4)
    reachable = np.all(q[..., 2] >= L_MIN, axis=1)   # l >= 1e-12 on every leg

    # Healthy leg: singular values (relative manipulability).
    s_h, _, _, _ = svd_pinv(J, want_pinv=False)            # s_h (M,3,3)

    # Failed Jacobians: zero the jammed columns -> (M, 3 legs, 10 sets, 3, 4).
    healthy = ~FAILED                                      # (10, 4)
    Jf = J[:, :, None, :, :] * healthy[None, None, :, None, :]
    s_f, U_f, keep_f, _ = svd_pinv(Jf, want_pinv=False)

    # V_perp = (I - U_r U_r^T) V, since J_f pinv(J_f) = U_r U_r^T.
    coef = (np.swapaxes(U_f, -1, -2) @ V) * keep_f           # (M, 3, 10, 3)
    dVr = V - (U_f @ coef[..., None])[..., 0]
    thresh = REC_TOL + REC_TOL * np.abs(V).max()
    recoverable = np.abs(dVr).max(axis=-1) <= thresh       # (M, 3, 10)

    sigma_min = s_f[..., 2]                                # (M, 3, 10)
    rel_manip = np.prod(s_f, axis=-1) / np.prod(s_h, axis=-1)[:, :, None]
    worst_sigma = sigma_min[:, :, :N_SINGLE].reshape(M, -1).min(axis=1)
    min_rel = rel_manip[:, :, :N_SINGLE].reshape(M, -1).min(axis=1)
    n_full = recoverable.reshape(M, -1).sum(axis=1)
    return reachable, worst_sigma, min_rel, n_full


def grid(n):
    xs = np.linspace(-1.5, 1.5, n)
    ys = np.linspace(-1.2, 1.2, n)
    X, Y = np.meshgrid(xs, ys)                             # X[iy, ix] -> x fastest when raveled
    return X.ravel(), Y.ravel(), np.full(n * n, PHI)


def selftest():
    deg = np.deg2rad
    px, py, phi = np.array([1.0, 0.0]), np.array([0.5, -1.5]), np.array([deg(-30.0)] * 2)
    q, J = leg_ik_jacobian(px, py, phi)
    q_exp = np.array([0.0, deg(-143.973), 3.400, deg(-36.027)])
    J1_exp = np.array([[1, -2.000, 0.809, 0], [0, 3.000, 0.588, 0.250], [0, 1, 0, 1]])
    J2_exp = np.array([[1, 0, 1, 0], [0, 2, 0, 0.25], [0, 1, 0, 1]])
    assert np.allclose(q[0, 0], q_exp, atol=1e-3), q[0, 0]
    assert np.allclose(J[0, 0], J1_exp, atol=1e-3), J[0, 0]
    assert np.allclose(J[1, 0], J2_exp, atol=1e-3), J[1, 0]
    # Pseudo-inverse sanity: J pinv(J) = I for the full-rank healthy leg.
    _, _, _, P = svd_pinv(J)
    assert np.allclose(J @ P, np.eye(3), atol=1e-12)
    r, ws, mr, nf = evaluate(px, py, phi)
    print("selftest OK; q1 =", np.round(np.rad2deg(q[0, 0, [1, 3]]), 3), "l =", round(q[0, 0, 2], 3))
    print("  pose(1,0.5,-30deg): reachable=%s worst_sigma_min=%.6g min_rel_manip=%.6g n_full=%d"
          % (r[0], ws[0], mr[0], nf[0]))


def write_csv(path, x, y, phi, reach, ws, mr, nf):
    with open(path, "w") as f:
        f.write("x,y,phi,reachable,worst_sigma_min,min_relative_manipulability,n_full\n")
        for i in range(x.shape[0]):
            if reach[i]:
                f.write("%r,%r,%r,true,%r,%r,%d\n" % (float(x[i]), float(y[i]), float(phi[i]),
                                                     float(ws[i]), float(mr[i]), int(nf[i])))
            else:
                f.write("%r,%r,%r,false,,,\n" % (float(x[i]), float(y[i]), float(phi[i])))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=1000, help="grid points per axis (poses = n^2)")
    ap.add_argument("--chunk", type=int, default=20000, help="poses per batch")
    ap.add_argument("--out", help="optional CSV output path")
    ap.add_argument("--json", action="store_true", help="print a one-line JSON summary")
    ap.add_argument("--selftest", action="store_true", help="check known values and exit")
    args = ap.parse_args()
    if args.selftest:
        selftest()
        return 0

    x, y, phi = grid(args.n)
    P = x.shape[0]
    reach = np.empty(P, bool)
    ws, mr, nf = np.empty(P), np.empty(P), np.empty(P, np.int64)
    t0 = time.perf_counter()
    cpu0 = time.process_time()
    for a in range(0, P, args.chunk):
        b = min(a + args.chunk, P)
        reach[a:b], ws[a:b], mr[a:b], nf[a:b] = evaluate(x[a:b], y[a:b], phi[a:b])
    secs = time.perf_counter() - t0
    cpu = time.process_time() - cpu0
    evals = P * len(SETS) * 3
    us = secs / evals * 1e6

    print("n=%d poses=%d evals=%d compute=%.3f s  %.4f us/eval  (numpy %s)"
          % (args.n, P, evals, secs, us, np.__version__))
    print("reachable=%d  mean n_full=%.3f" % (reach.sum(), nf[reach].mean() if reach.any() else 0))
    if args.out:
        t1 = time.perf_counter()
        write_csv(args.out, x, y, phi, reach, ws, mr, nf)
        print("csv write %s: %.3f s" % (args.out, time.perf_counter() - t1))
    if args.json:
        print(json.dumps({"n": args.n, "poses": P, "evals": evals, "seconds": secs, "cpu_seconds": cpu,
                          "us_per_eval": us, "numpy_version": np.__version__}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
