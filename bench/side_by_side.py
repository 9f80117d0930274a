#!/usr/bin/env python3
"""W1 and W2 side by side in one run on one machine (issue 12, item 4; bench/README.md).

Runs, workload by workload and each `--runs` times, the baseline and parafault
interleaved run by run (the minimum of each is reported, and the range of the ratios of
the runs' pairs):
  - the numpy baselines bench/w1_numpy.py and bench/w2_numpy.py (one thread:
    OPENBLAS_NUM_THREADS=1; CPU seconds of their compute loop, without imports);
  - the release CLI `parafault map` on the same workloads with every file written,
    with `--threads 1` and `--threads 2` (the child's `wait4` usage: user + sys CPU, wall,
    peak RSS);
  - the W1 kernel alone (`w1_kernel avx2-agg`, the path `parafault map` runs).
and prints one Markdown table with ns per evaluation (an evaluation: one failure set of
one leg at one pose), the ratio numpy / parafault per evaluation of CPU, and the machine
(CPU model, load average before and after).

Needs the release builds:
    cargo build --workspace --release --bin parafault --example w1_kernel
and numpy in the running interpreter (the project's .venv has it):
    .venv/bin/python bench/side_by_side.py [--runs 3] [--quick]

`--quick` shrinks every grid (for a smoke test; not for the figures).
"""
import argparse
import json
import os
import platform
import re
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
REL = os.path.join(os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target")), "release")
PY = sys.executable
ENV = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")


def cpu_model():
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout
        m = re.search(r"Model name:\s*(.+)", out)
        return m.group(1).strip() if m else platform.processor()
    except (OSError, subprocess.CalledProcessError):
        return platform.processor()


def timed(cmd):
    """user+sys CPU (s), wall (s), peak RSS (MB) of one run of `cmd`.

    The child's resource usage from `wait4` (microseconds of CPU; `/usr/bin/time` rounds
    to 10 ms ticks, 3% of a W1 run of parafault)."""
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, ru = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t0
    p.returncode = os.waitstatus_to_exitcode(status)
    if p.returncode != 0:
        raise subprocess.CalledProcessError(p.returncode, cmd)
    # ru_maxrss: KiB on Linux
    return ru.ru_utime + ru.ru_stime, wall, ru.ru_maxrss / 1024


def numpy_cpu_ns(script, args):
    """ns of CPU per evaluation of a numpy baseline (its own compute timer) and its evals."""
    out = subprocess.run([PY, os.path.join(ROOT, "bench", script), "--json"] + args,
                         env=ENV, capture_output=True, text=True, check=True).stdout
    j = json.loads(out.strip().splitlines()[-1])
    secs = j.get("cpu_seconds", j["seconds"])
    return secs / j["evals"] * 1e9


def parafault_run(args, threads):
    """CPU ns/eval, wall ns/eval, peak RSS of `parafault map ARGS --threads T --out DIR`."""
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "m")
        cpu, wall, rss = timed([os.path.join(REL, "parafault"), "map"] + args
                               + ["--threads", str(threads), "--out", out])
        with open(os.path.join(out, "summary.json")) as f:
            s = json.load(f)
    evals = s["poses"] * s["sets_per_pose"]
    return cpu / evals * 1e9, wall / evals * 1e9, rss, evals


def w1_kernel_ns(reps):
    out = subprocess.run([os.path.join(REL, "examples", "w1_kernel"), "avx2-agg", str(reps)],
                         env=ENV, capture_output=True, text=True, check=True).stdout
    return float(re.search(r"([0-9.]+) ns/eval", out).group(1))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=3, help="runs per measurement (minimum kept)")
    ap.add_argument("--quick", action="store_true", help="small grids: a smoke test")
    a = ap.parse_args()
    n1, n2, nn1, nn2 = (100, 30, 50, 8) if a.quick else (1000, 300, 300, 30)
    tw2 = ["--twist", "0.1,0,0.05,0,0,0.2"]
    w1 = ["paper-3prpr", "--x", f"-1.5:1.5:{n1}", "--y", f"-1.2:1.2:{n1}", "--phi", "-30",
          "--twist", "1,2,0.873"]
    load0 = os.getloadavg()
    # (name, numpy baseline script and arguments, parafault arguments)
    rows = [("W1 paper-3prpr K=2, %dx%d" % (n1, n1), ("w1_numpy.py", ["--n", str(nn1)]), w1)]
    for model, ext in (("stewart-6ups", "0.2"), ("redundant-6pups", "0.1")):
        for k in (2, 3):
            xy = f"-{ext}:{ext}"
            npa = ["--model", model, f"--x={xy}:{nn2}", f"--y={xy}:{nn2}", "--failures", str(k)]
            for n in ((100, n2) if not a.quick else (n2,)):
                args = [model, "--x", f"{xy}:{n}", "--y", f"{xy}:{n}", "--fix", "z=1"] + tw2 \
                    + ["--failures", str(k)]
                rows.append((f"W2 {model} K={k}, {n}x{n}", ("w2_numpy.py", npa), args))
    print(f"CPU: {cpu_model()}, {os.cpu_count()} logical CPUs; load average before "
          f"{load0[0]:.2f}; numpy one thread (OPENBLAS_NUM_THREADS=1), grids "
          f"W1 {nn1}x{nn1}, W2 {nn2}x{nn2}; parafault release CLI, every file written; "
          f"min of {a.runs} runs, numpy and parafault interleaved run by run\n")
    print("| workload | numpy CPU ns/eval | parafault 1 thread CPU ns/eval | wall ns/eval "
          "1 thread / 2 threads | peak RSS 1 thread | numpy / parafault (CPU) | "
          "per interleaved run |")
    print("|---|---|---|---|---|---|---|")
    np_w1 = None
    for name, (script, npa), args in rows:
        # Each run: the baseline, then parafault with 1 and 2 threads, so that the two
        # sides of a ratio are measured seconds apart (this VM's speed drifts by minutes).
        nps, one, two = [], [], []
        for _ in range(a.runs):
            nps.append(numpy_cpu_ns(script, npa))
            one.append(parafault_run(args, 1))
            two.append(parafault_run(args, 2))
        npv, cpu = min(nps), min(r[0] for r in one)
        np_w1 = npv if np_w1 is None else np_w1
        each = sorted(n / r[0] for n, r in zip(nps, one))
        print(f"| {name} ({one[0][3]:,} evals) | {npv:,.0f} | {cpu:,.1f} | "
              f"{min(r[1] for r in one):,.1f} / {min(r[1] for r in two):,.1f} | "
              f"{max(r[2] for r in one):.0f} MB | **{npv / cpu:,.0f}x** | "
              f"{each[0]:,.0f}x-{each[-1]:,.0f}x |", flush=True)
    k = min(w1_kernel_ns(20 if not a.quick else 2) for _ in range(a.runs))
    print(f"\nW1 kernel alone (`w1_kernel avx2-agg`, per-pose aggregates): {k:.2f} ns/eval wall, "
          f"numpy W1 / kernel = {np_w1 / k:,.0f}x")
    print(f"load average after: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
