"""Overhead of the Python binding (README, "Python"): one `recover` call and the W1 map,
to compare with the Rust examples `recover_timing` and `map_timing`.

    pip install ./crates/parafault-py          # release build
    cargo run --release -p parafault --example recover_timing
    cargo run --release -p parafault-io --example map_timing 1   # and 2
    python bench/python_overhead.py

Prints medians (and minima) of several rounds. `--calls N` runs N recover calls once,
`--map N` one N x N map (W1's region and twist), and exits: bench/overhead.sh runs them
under callgrind at two sizes to count the instructions per call and per pose.
"""

import math
import statistics
import time

import parafault


def per_call(f, calls=2_000, rounds=10):
    out = []
    for _ in range(rounds):
        t = time.perf_counter()
        for _ in range(calls):
            f()
        out.append((time.perf_counter() - t) / calls * 1e6)
    return statistics.median(out), min(out)


def main():
    r = parafault.load("paper-3prpr")
    pose = [1.0, 0.5, math.radians(-30.0)]
    twist = [1.0, 2.0, 0.873]
    fail = {"1.d": 5.0}
    med, lo = per_call(lambda: r.recover(pose, twist, fail))
    print(f"Python recover, Table 1 case 1: median {med:.2f} us, min {lo:.2f} us per call")
    med, lo = per_call(lambda: r.recover(pose, twist, fail).dq_corr)
    print(f"  ... and reading .dq_corr (one numpy array): median {med:.2f} us, min {lo:.2f} us")
    for threads in (1,):
        times = []
        for _ in range(3):
            t = time.perf_counter()
            m = r.map((-1.5, 1.5, 1000), (-1.2, 1.2, 1000), -30, [1, 2, 0.873], threads=threads, degrees=True)
            times.append(time.perf_counter() - t)
            assert len(m) == 1_000_000
        times.sort()
        print(f"Python Robot.map W1, {threads} thread(s): median {times[1]:.3f} s, min {times[0]:.3f} s")
        t = time.perf_counter()
        m.table
        print(f"  ... building the pyarrow table: {time.perf_counter() - t:.3f} s")


def once(argv):
    r = parafault.load("paper-3prpr")
    if argv[0] == "--calls":
        pose = [1.0, 0.5, math.radians(-30.0)]
        twist = [1.0, 2.0, 0.873]
        fail = {"1.d": 5.0}
        for _ in range(int(argv[1])):
            r.recover(pose, twist, fail)
    elif argv[0] == "--map":
        n = int(argv[1])
        m = r.map((-1.5, 1.5, n), (-1.2, 1.2, n), -30, [1, 2, 0.873], threads=1, degrees=True)
        assert len(m) == n * n
    else:
        raise SystemExit(f"unknown option {argv[0]}: --calls N or --map N")


if __name__ == "__main__":
    import sys

    if len(sys.argv) > 2:
        once(sys.argv[1:])
    else:
        main()
