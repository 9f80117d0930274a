"""Table 1 of the paper and the W1 fault-tolerance map, from Python.

    python examples/python/table1_and_w1.py [--n 1000] [--out DIR]

Prints the four cases of Table 1 (leg 1 of the 3-PRPR at p = (1, 0.5) m, phi = -30 deg)
and draws the W1 map (x in [-1.5, 1.5] m, y in [-1.2, 1.2] m, n x n poses, phi = -30 deg,
V = [1, 2, 0.873]): the worst sigma_min over every single joint failure, to
DIR/w1-sigma-min.png (needs matplotlib).
"""

import argparse
import pathlib
import time

import numpy as np

import parafault

TABLE1 = [
    # case, twist V, failures of leg 1
    (1, [1, 2, 0.873], {"1.d": 5.0}),
    (2, [1, 2, 0.873], {"1.alpha": "jam", "1.beta": "jam"}),
    (3, [1, 0, 0.873], {"1.l": "jam"}),
    (4, [1, 0, 0.873], {"1.d": 0.4, "1.alpha": "jam"}),  # as printed (erratum: d_c1 = 0.4)
]


def table1(robot):
    np.set_printoptions(precision=3, suppress=True)
    print("Table 1: leg 1 of the 3-PRPR at p = (1, 0.5) m, phi = -30 deg")
    for case, v, fail in TABLE1:
        r = robot.recover([1, 0.5, -30], v, fail, degrees=True)
        print(f"case {case}: V = {v}, failed {fail}")
        print(f"  V_f     = {r.v_f}")
        print(f"  V_perp  = {r.v_perp}")
        print(f"  dq_corr = {r.dq_corr}")
        print(f"  dV_r    = {r.dv_r}   verdict: {r.verdict}")


def w1(robot, n, out):
    t0 = time.perf_counter()
    m = robot.map(x=(-1.5, 1.5, n), y=(-1.2, 1.2, n), phi=-30, twist=[1, 2, 0.873], degrees=True)
    secs = time.perf_counter() - t0
    s = m.summary
    print(
        f"W1 ({n} x {n} poses, {s['sets_per_pose']} failure sets each): {secs:.3f} s, "
        f"{s['reachable']} reachable, {s['single_fault_tolerant']} fault tolerant to any single jam"
    )
    t = m.table
    sigma = t.column("worst_sigma_min").to_numpy(zero_copy_only=False).reshape(n, n)

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4.8))
    img = ax.imshow(
        np.log10(np.maximum(sigma, 1e-6)),
        origin="lower",
        extent=(-1.5, 1.5, -1.2, 1.2),
        cmap="viridis",
        aspect="auto",
    )
    fig.colorbar(img, ax=ax, label="log10 worst sigma_min over single failures")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("paper-3prpr, phi = -30 deg, V = [1, 2, 0.873]")
    out.mkdir(parents=True, exist_ok=True)
    png = out / "w1-sigma-min.png"
    fig.savefig(png, dpi=100)
    plt.close(fig)
    print(f"wrote {png}")
    return png


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=1000, help="grid points per axis (W1: 1000)")
    p.add_argument("--out", type=pathlib.Path, default=pathlib.Path("out"), help="directory of the PNG")
    a = p.parse_args()
    robot = parafault.load("paper-3prpr")
    table1(robot)
    w1(robot, a.n, a.out)


if __name__ == "__main__":
    main()
