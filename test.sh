#!/usr/bin/env bash
# The single test command: the Rust tests (cargo test --workspace), then the Python
# package's tests (pytest, crates/parafault-py/tests) against an extension built from
# this tree into the virtual environment .venv (created on first use; maturin, numpy,
# pyarrow, pytest, matplotlib, polars, dask[distributed] and duckdb come from the package
# index).
#
# The extension is built in the dev profile, whose settings the test profile inherits
# (Cargo.toml), so it reuses the dependencies `cargo test` just compiled (all but pyo3,
# numpy and the extension itself, which maturin configures for the venv's interpreter);
# PARAFAULT_PY_PROFILE=release builds it as `pip install ./crates/parafault-py` does.
# PARAFAULT_TEST_PROFILE=release runs the Rust tests in the release profile instead
# (`cargo test --release`), sharing the dependencies with the quick start's
# `cargo run --release` and with maturin; whether that is faster cold on the 2-core CI
# machine has not been measured yet, so it is not the default.
set -euo pipefail
cd "$(dirname "$0")"

case "${PARAFAULT_TEST_PROFILE:-dev}" in
    release) cargo test --release --workspace; bin_dir=release ;;
    dev) cargo test --workspace; bin_dir=debug ;;
    *) echo "PARAFAULT_TEST_PROFILE must be release or dev" >&2; exit 2 ;;
esac

PY=${PYTHON:-python3}
VENV=${PARAFAULT_VENV:-.venv}
if [ ! -x "$VENV/bin/python" ]; then
    "$PY" -m venv "$VENV"
fi
"$VENV/bin/python" -m pip install --quiet --disable-pip-version-check \
    "maturin>=1.9.4,<2" numpy pyarrow pytest matplotlib polars "dask[distributed]" duckdb
profile=${PARAFAULT_PY_PROFILE:-dev}
VIRTUAL_ENV="$PWD/$VENV" "$VENV/bin/maturin" develop --quiet \
    -m crates/parafault-py/Cargo.toml --profile "$profile"

# the CLI binary that the tests compare against: the one cargo test just built
export PARAFAULT_BIN="${CARGO_TARGET_DIR:-$PWD/target}/$bin_dir/parafault"
set +e
"$VENV/bin/python" -m pytest -q crates/parafault-py/tests
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
    echo "pytest collected no test in crates/parafault-py/tests: that is a failure here" >&2
    exit 1
fi
exit "$rc"
