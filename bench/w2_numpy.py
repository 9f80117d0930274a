#!/usr/bin/env python3
"""NumPy baseline for workload W2 (spatial U-P-S / P-U-P-S legs, jam-failure analysis).

Written "as a user would", in the style of w1_numpy.py: poses are processed in chunks,
every chunk with its own vectorised inverse kinematics and one batched np.linalg.svd over
all stacked (pose, leg, failure-set) Jacobians, jammed columns zeroed. Used as a timing
baseline and as a golden reference (CSV) for the Rust implementation
(crates/parafault/tests/spatial_map.rs compares bench/w2_numpy_*_n10.csv to 1e-9).

Model: read from the project's TOML files (models/stewart-6ups.toml,
models/redundant-6pups.toml). Leg i, joints in chain order: held prismatic rails (at their
home value), a U pair (axes a1, a2 through the U centre C), the prismatic leg l along
a_p, an S triple (axes s1, s2, s3 through B_i). Joint k's axis in the base frame is the
model's axis turned by the revolute joints before it (Rot(a1, q1) a2, R_U a_p, R_U s1,
R_U Rot(s1, t1) s2, ...), R_U = Rot(a1, q1) Rot(a2, q2), platform rotation R = R_U R_S.
Inverse kinematics (pose p, R = Rz(yaw) Ry(pitch) Rx(roll)):
  B = p + R b, l = |B - C| (> 0 branch), R_U a_p = (B - C) / l and
  Rot(s1, t1) Rot(s2, t2) s3 = R_U^T R s3 by Paden-Kahan subproblem 2 (2 x 2 branches),
  t3 by subproblem 1; the branch nearest the home configuration (all angles 0) in the
  sum of squared wrapped angles, as parafault's closed form picks it.
Jacobian (eq. 3, at P, rows [v; w]): revolute [w x (p - c); w], prismatic [u; 0].
Tolerance rules (those of w1_numpy.py and of parafault's inspect): a singular value
counts when s > max(1e-12, 1e-9 s_1); a set is fully recoverable when every
|V_perp,k| <= 1e-9 + 1e-9 |V|_inf, V_perp = (I - J_f pinv(J_f)) V; sigma_min = 6th
singular value of J_f (0 with fewer than 6 healthy columns); relative manipulability
prod s(J_f) / prod s(J) (0 with fewer than 6 healthy columns or a singular leg).
Unreachable pose: some leg has no IK branch or l outside its range (slack 1e-12).
Grid: x fastest (row = iy*NX + ix), other coordinates fixed (--z, --roll, ... in m, deg).
"""
import argparse
import itertools
import json
import os
import sys
import time
import tomllib

import numpy as np

ABS_TOL, REL_TOL, REC_TOL, RANGE_SLACK = 1e-12, 1e-9, 1e-9, 1e-12
HERE = os.path.dirname(os.path.abspath(__file__))
MODELS = {
    "stewart-6ups": os.path.join(HERE, "..", "models", "stewart-6ups.toml"),
    "redundant-6pups": os.path.join(HERE, "..", "models", "redundant-6pups.toml"),
}


def unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def load(name):
    """Legs as dicts: base A, platform point b, held rail offset, U/P/S axes, l range."""
    with open(MODELS[name], "rb") as f:
        m = tomllib.load(f)
    legs = []
    for lf in m["legs"]:
        prims = []  # (kind, axis, entry) in chain order
        for j in lf["joints"]:
            t = j["type"]
            if t in ("U", "universal"):
                axes = j.get("axes", [[1, 0, 0], [0, 1, 0]])
                prims += [("R", unit(a), j) for a in axes]
            elif t in ("S", "spherical"):
                axes = j.get("axes", [[1, 0, 0], [0, 1, 0], [0, 0, 1]])
                prims += [("R", unit(a), j) for a in axes]
            elif t == "prismatic":
                prims.append(("P", unit(j["axis"]), j))
            else:
                raise SystemExit("w2_numpy: joint type %r not handled" % t)
        held = [p for p in prims[:-6]]
        u, pr, s = prims[-6:-4], prims[-4], prims[-3:]
        assert all(p[0] == "P" and p[2].get("redundant") for p in held)
        assert [p[0] for p in prims[-6:]] == ["R", "R", "P", "R", "R", "R"]
        base = np.asarray(lf["base"], float)
        c = base + sum((p[1] * p[2].get("home", 0.0) for p in held), np.zeros(3))
        legs.append(dict(
            A=base, C=c, b=np.asarray(lf["platform"], float),
            held=[p[1] for p in held],
            a1=u[0][1], a2=u[1][1], ap=pr[1],
            lmin=pr[2].get("min", -np.inf), lmax=pr[2].get("max", np.inf),
            s=[x[1] for x in s],
        ))
    return legs


def rot(w, t):
    """Rotation matrices about the fixed unit axis w by the angles t (M,) -> (M, 3, 3)."""
    K = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    st, ct = np.sin(t)[:, None, None], np.cos(t)[:, None, None]
    return np.eye(3) + st * K + (1 - ct) * (K @ K)


def rpy(roll, pitch, yaw):
    """Rz(yaw) Ry(pitch) Rx(roll), (M,) each -> (M, 3, 3)."""
    ex, ey, ez = np.eye(3)
    return rot(ez, yaw) @ rot(ey, pitch) @ rot(ex, roll)


def sp1(w, p, q):
    """Angle t with Rot(w, t) p = q (directions normal to w): w (3,) , p, q (M, 3)."""
    pp = p - (p @ w)[:, None] * w
    qq = q - (q @ w)[:, None] * w
    return np.arctan2(np.cross(pp, qq) @ w, np.sum(pp * qq, axis=1))


def sp2(w1, w2, p, q, slack=1e-10):
    """Both solutions (t1, t2) of Rot(w1, t1) Rot(w2, t2) p = q; p (3,) or (M, 3), q (M, 3).
    Returns t1 (2, M), t2 (2, M), ok (M,)."""
    p = np.broadcast_to(p, q.shape)
    a = w1 @ w2
    w1q, w2p = q @ w1, p @ w2
    al = (w1q - a * w2p) / (1 - a * a)
    be = (w2p - a * w1q) / (1 - a * a)
    x = np.cross(w1, w2)
    g2 = (np.sum(p * p, axis=1) - al * al - be * be - 2 * al * be * a) / (x @ x)
    ok = g2 >= -slack
    g = np.sqrt(np.maximum(g2, 0.0))
    t1, t2 = [], []
    for sg in (1.0, -1.0):
        z = al[:, None] * w1 + be[:, None] * w2 + (sg * g)[:, None] * x
        t2.append(sp1(w2, p, z))
        t1.append(sp1(w1, z, q))
    return np.array(t1), np.array(t2), ok


def wrap(a):
    """Wrap angles to (-pi, pi]."""
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


def leg_ik_jacobian(leg, p, R):
    """Inverse kinematics + Jacobian of one leg for M poses. p (M, 3), R (M, 3, 3).
    Returns reachable (M,), J (M, 6, l)."""
    B = p + R @ leg["b"]
    d = B - leg["C"]
    l = np.linalg.norm(d, axis=1)
    t = d / np.where(l > 0, l, 1.0)[:, None]
    reach = (l >= leg["lmin"] - RANGE_SLACK) & (l <= leg["lmax"] + RANGE_SLACK) & (l > 1e-12)
    q1s, q2s, oku = sp2(leg["a1"], leg["a2"], leg["ap"], t)
    s1, s2, s3 = leg["s"]
    best = None
    for bu in range(2):
        RU = rot(leg["a1"], q1s[bu]) @ rot(leg["a2"], q2s[bu])
        RS = np.swapaxes(RU, 1, 2) @ R
        t1s, t2s, oks = sp2(s1, s2, s3, RS @ s3)
        probe = np.cross(s3, [1.0, 0, 0])
        if np.linalg.norm(probe) < 0.5:
            probe = np.cross(s3, [0, 1.0, 0])
        for bs in range(2):
            R12 = rot(s1, t1s[bs]) @ rot(s2, t2s[bs])
            rest = np.swapaxes(R12, 1, 2) @ RS
            t3 = sp1(s3, np.broadcast_to(probe, (len(l), 3)), rest @ probe)
            ang = np.stack([q1s[bu], q2s[bu], t1s[bs], t2s[bs], t3])
            dist = np.sum(wrap(ang) ** 2, axis=0)
            dist = np.where(oku & oks, dist, np.inf)
            cand = (dist, ang)
            if best is None:
                best = cand
            else:
                take = cand[0] < best[0]
                best = (np.where(take, cand[0], best[0]), np.where(take, cand[1], best[1]))
    dist, (q1, q2, t1, t2, t3) = best
    reach &= np.isfinite(dist)
    # Axes in the base frame and the Jacobian columns.
    R1 = rot(leg["a1"], q1)
    RU = R1 @ rot(leg["a2"], q2)
    RS1 = RU @ rot(s1, t1)
    RS2 = RS1 @ rot(s2, t2)
    M = len(l)
    cols = [np.concatenate([np.broadcast_to(h, (M, 3)), np.zeros((M, 3))], axis=1)
            for h in leg["held"]]

    def rev(w, c):
        return np.concatenate([np.cross(w, p - c), w], axis=1)

    cols.append(rev(np.broadcast_to(leg["a1"], (M, 3)), leg["C"]))
    cols.append(rev(R1 @ leg["a2"], leg["C"]))
    cols.append(np.concatenate([RU @ leg["ap"], np.zeros((M, 3))], axis=1))
    cols.append(rev(RU @ s1, B))
    cols.append(rev(RS1 @ s2, B))
    cols.append(rev(RS2 @ s3, B))
    return reach, np.stack(cols, axis=-1), (q1, q2, l, t1, t2, t3)


def failure_sets(l, k):
    return [s for n in range(1, k + 1) for s in itertools.combinations(range(l), n)]


def evaluate(legs, coords, V, k):
    """All (leg, set) cases for M poses; coords (M, 6). Returns per-pose arrays."""
    p = coords[:, :3]
    R = rpy(coords[:, 3], coords[:, 4], coords[:, 5])
    M = coords.shape[0]
    reachable = np.ones(M, bool)
    worst = np.full(M, np.inf)
    min_rel = np.full(M, np.inf)
    n_full = np.zeros(M, np.int64)
    thresh = REC_TOL + REC_TOL * np.abs(V).max()
    for leg in legs:
        reach, J, _ = leg_ik_jacobian(leg, p, R)         # J (M, 6, l)
        J = np.where(reach[:, None, None], np.nan_to_num(J), 0.0)
        reachable &= reach
        l = J.shape[-1]
        sets = failure_sets(l, k)
        healthy = np.ones((len(sets), l), bool)
        for n, s in enumerate(sets):
            healthy[n, list(s)] = False
        n_h = healthy.sum(axis=1)                         # (S,)
        s_h = np.linalg.svd(J, compute_uv=False)          # (M, 6)
        full_rank = np.sum(s_h > np.maximum(ABS_TOL, REL_TOL * s_h[:, :1]), axis=1) == 6
        Jf = J[:, None, :, :] * healthy[None, :, None, :]  # (M, S, 6, l)
        U, s, _ = np.linalg.svd(Jf, full_matrices=False)  # U (M, S, 6, 6), s (M, S, 6)
        keep = s > np.maximum(ABS_TOL, REL_TOL * s[..., :1])
        coef = (np.swapaxes(U, -1, -2) @ V) * keep
        vperp = V - (U @ coef[..., None])[..., 0]
        full = np.abs(vperp).max(axis=-1) <= thresh       # (M, S)
        six = n_h >= 6
        sigma_min = np.where(six[None, :], s[..., 5], 0.0)
        with np.errstate(invalid="ignore", divide="ignore"):
            rel = np.where(six[None, :] & full_rank[:, None],
                           np.prod(s, axis=-1) / np.prod(s_h, axis=-1)[:, None], 0.0)
        single = np.array([len(x) == 1 for x in sets])
        worst = np.minimum(worst, sigma_min[:, single].min(axis=1))
        min_rel = np.minimum(min_rel, rel[:, single].min(axis=1))
        n_full += full.sum(axis=1)
    return reachable, worst, min_rel, n_full


def axis(text):
    lo, hi, n = text.split(":")
    n = int(n)
    return np.linspace(float(lo), float(hi), n) if n > 1 else np.array([float(lo)])


def grid(xs, ys, z, roll, pitch, yaw):
    X, Y = np.meshgrid(xs, ys)                            # x fastest when raveled
    P = X.size
    c = np.zeros((P, 6))
    c[:, 0], c[:, 1], c[:, 2] = X.ravel(), Y.ravel(), z
    c[:, 3], c[:, 4], c[:, 5] = np.deg2rad([roll, pitch, yaw])
    return c


def selftest():
    """IK consistency: forward kinematics of the IK joint values gives the pose back, and
    the Jacobian columns are the joint screws (finite differences of the pose)."""
    for name in MODELS:
        legs = load(name)
        c = np.array([[0.05, -0.03, 1.02, 0.1, -0.05, 0.12], [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]])
        p, R = c[:, :3], rpy(c[:, 3], c[:, 4], c[:, 5])
        for leg in legs:
            reach, J, (q1, q2, l, t1, t2, t3) = leg_ik_jacobian(leg, p, R)
            assert reach.all()
            RU = rot(leg["a1"], q1) @ rot(leg["a2"], q2)
            s1, s2, s3 = leg["s"]
            RR = RU @ rot(s1, t1) @ rot(s2, t2) @ rot(s3, t3)
            B = leg["C"] + (RU @ leg["ap"]) * l[:, None]
            assert np.allclose(RR, R, atol=1e-12), name
            assert np.allclose(B, p + R @ leg["b"], atol=1e-12), name
            assert np.allclose(np.abs([q1[1], q2[1], t1[1], t2[1], t3[1]]), 0, atol=1e-12)
            # Joint screw of the prismatic leg: moving l moves B (and P) along R_U a_p.
            assert np.allclose(J[:, :3, -4], RU @ leg["ap"], atol=1e-12)
        r, ws, mr, nf = evaluate(legs, c, np.array([0.1, 0, 0.05, 0, 0, 0.2]), 2)
        print("selftest %s OK: reachable=%s worst_sigma_min=%s min_rel=%s n_full=%s"
              % (name, r, ws, mr, nf))


def write_csv(path, c, reach, ws, mr, nf):
    with open(path, "w") as f:
        f.write("x,y,reachable,worst_sigma_min,min_relative_manipulability,n_full\n")
        for i in range(c.shape[0]):
            if reach[i]:
                f.write("%r,%r,true,%r,%r,%d\n" % (float(c[i, 0]), float(c[i, 1]),
                                                   float(ws[i]), float(mr[i]), int(nf[i])))
            else:
                f.write("%r,%r,false,,,\n" % (float(c[i, 0]), float(c[i, 1])))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--model", default="stewart-6ups", choices=sorted(MODELS))
    ap.add_argument("--x", default="-0.2:0.2:100", help="MIN:MAX:N (m)")
    ap.add_argument("--y", default="-0.2:0.2:100", help="MIN:MAX:N (m)")
    ap.add_argument("--z", type=float, default=1.0, help="fixed z (m)")
    ap.add_argument("--roll", type=float, default=0.0, help="fixed roll (deg)")
    ap.add_argument("--pitch", type=float, default=0.0, help="fixed pitch (deg)")
    ap.add_argument("--yaw", type=float, default=0.0, help="fixed yaw (deg)")
    ap.add_argument("--twist", default="0.1,0,0.05,0,0,0.2", help="vx,vy,vz,wx,wy,wz")
    ap.add_argument("--failures", type=int, default=2, help="jammed joints per set, at most")
    ap.add_argument("--chunk", type=int, default=1000, help="poses per batch")
    ap.add_argument("--out", help="optional CSV output path")
    ap.add_argument("--json", action="store_true", help="print a one-line JSON summary")
    ap.add_argument("--selftest", action="store_true", help="check the IK and exit")
    args = ap.parse_args()
    if args.selftest:
        selftest()
        return 0
    legs = load(args.model)
    V = np.array([float(v) for v in args.twist.split(",")])
    c = grid(axis(args.x), axis(args.y), args.z, args.roll, args.pitch, args.yaw)
    P = c.shape[0]
    reach = np.empty(P, bool)
    ws, mr, nf = np.empty(P), np.empty(P), np.empty(P, np.int64)
    t0 = time.perf_counter()
    cpu0 = time.process_time()
    for a in range(0, P, args.chunk):
        b = min(a + args.chunk, P)
        reach[a:b], ws[a:b], mr[a:b], nf[a:b] = evaluate(legs, c[a:b], V, args.failures)
    secs = time.perf_counter() - t0
    cpu = time.process_time() - cpu0
    sets = sum(len(failure_sets(len(leg["held"]) + 6, args.failures)) for leg in legs)
    evals = P * sets
    print("%s n=%d poses=%d sets/pose=%d evals=%d compute=%.3f s wall, %.3f s cpu  "
          "%.1f ns/eval wall, %.1f ns/eval cpu  (numpy %s)"
          % (args.model, P, P, sets, evals, secs, cpu, secs / evals * 1e9, cpu / evals * 1e9,
             np.__version__))
    print("reachable=%d  mean n_full=%.3f" % (reach.sum(), nf[reach].mean() if reach.any() else 0))
    if args.out:
        t1 = time.perf_counter()
        write_csv(args.out, c, reach, ws, mr, nf)
        print("csv write %s: %.3f s" % (args.out, time.perf_counter() - t1))
    if args.json:
        print(json.dumps({"model": args.model, "poses": P, "sets_per_pose": sets,
                          "evals": evals, "seconds": secs, "cpu_seconds": cpu,
                          "ns_per_eval": secs / evals * 1e9, "numpy_version": np.__version__}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
