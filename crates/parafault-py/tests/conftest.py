"""Shared fixtures: the CLI binary built by cargo, and a runner returning its JSON."""

import json
import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[3]


def _cli_path() -> pathlib.Path:
    env = os.environ.get("PARAFAULT_BIN")
    if env:
        return pathlib.Path(env)
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    for profile in ("debug", "release"):
        p = target / profile / "parafault"
        if p.exists():
            return p
    # not built yet (pytest run on its own): build it, as `cargo test` would
    subprocess.run(
        ["cargo", "build", "-p", "parafault-cli", "--bin", "parafault"],
        cwd=REPO,
        check=True,
    )
    return target / "debug" / "parafault"


@pytest.fixture(scope="session")
def cli_bin() -> pathlib.Path:
    p = _cli_path()
    assert p.exists(), f"CLI binary not found at {p}"
    return p


@pytest.fixture(scope="session")
def cli(cli_bin):
    """cli("recover", "paper-3prpr", ...) -> parsed JSON of `parafault ... --json`."""

    def run(*args: str):
        out = subprocess.run(
            [str(cli_bin), *args, "--json"], capture_output=True, text=True
        )
        assert out.returncode == 0, out.stderr
        return json.loads(out.stdout)

    return run


@pytest.fixture(scope="session")
def cli_raw(cli_bin):
    """cli_raw(...) -> CompletedProcess of `parafault ...` (no --json added)."""

    def run(*args: str, cwd=None):
        return subprocess.run(
            [str(cli_bin), *args], capture_output=True, text=True, cwd=cwd
        )

    return run


def assert_same_files(mine, cli_out):
    """The directory `mine` holds the files of the CLI's `cli_out`, no more and no less,
    each byte for byte (the PNG plots included); returns the file names."""
    mine, cli_out = pathlib.Path(mine), pathlib.Path(cli_out)
    files = sorted(os.listdir(cli_out))
    assert sorted(os.listdir(mine)) == files
    for f in files:
        assert (mine / f).read_bytes() == (cli_out / f).read_bytes(), f"{f} differs"
    return files
