#!/usr/bin/env bash
# The Python binding's overhead in instructions (README, "Python"; issue 11): callgrind
# counts instructions, not seconds, so the figures do not depend on the machine's load.
# Each program runs at two sizes and the difference divided by the size difference is the
# cost per call (or per pose) without start-up, imports and model loading:
#   recover: Rust `recover_timing CALLS 1` against `python_overhead.py --calls CALLS`;
#   map:     Rust `map_timing 1 N 1` (the map pipeline and the summary statistics, no
#            files) and the CLI `parafault map ... --threads 1 --out DIR` (every file
#            written) against `python_overhead.py --map N` (Robot.map, one thread).
# Needs release builds: `cargo build --workspace --release --example recover_timing
# --example map_timing --bin parafault` and the extension installed in release into $PY's environment
# (`pip install ./crates/parafault-py`, or `maturin develop --release`).
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
# numpy's OpenBLAS threads spin while they wait, which callgrind counts
export OPENBLAS_NUM_THREADS=1
T=${CARGO_TARGET_DIR:-target}/release/examples
count() { # total instructions of a command under callgrind
    local out
    out=$(mktemp)
    valgrind --tool=callgrind --callgrind-out-file="$out" "$@" > /dev/null 2>&1
    awk '/^totals:/ {print $2}' "$out"
    rm -f "$out"
}
per() { echo "scale=1; ($2 - $1) / $3" | bc; }
a=$(count "$T/recover_timing" 200 1); b=$(count "$T/recover_timing" 2200 1)
c=$(count "$PY" bench/python_overhead.py --calls 200); d=$(count "$PY" bench/python_overhead.py --calls 2200)
r_rust=$(per "$a" "$b" 2000); r_py=$(per "$c" "$d" 2000)
echo "recover, instructions per call: Rust $r_rust, Python $r_py, difference $(echo "$r_py - $r_rust" | bc)"
a=$(count "$T/map_timing" 1 100 1); b=$(count "$T/map_timing" 1 300 1)
c=$(count "$PY" bench/python_overhead.py --map 100); d=$(count "$PY" bench/python_overhead.py --map 300)
m_rust=$(per "$a" "$b" 80000); m_py=$(per "$c" "$d" 80000)
cli() {
    local dir n=$1
    dir=$(mktemp -d)
    count "${T%/examples}/parafault" map paper-3prpr --x "-1.5:1.5:$n" --y "-1.2:1.2:$n" \
        --phi -30 --twist 1,2,0.873 --threads 1 --out "$dir/m"
    rm -rf "$dir"
}
e=$(cli 100); f=$(cli 300)
m_cli=$(per "$e" "$f" 80000)
echo "map (W1 region, 1 thread), instructions per pose: pipeline alone $m_rust, CLI $m_cli, Python $m_py"
echo "  Python / pipeline alone $(echo "scale=4; $m_py / $m_rust" | bc), Python / CLI $(echo "scale=4; $m_py / $m_cli" | bc)"
