"""Shared fixtures: the CLI binary the Rust tests built (its JSON is what the package's
results must equal)."""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def cli():
    """Runs the `wormesh` binary (WORMESH_BIN, else target/debug/wormesh, else
    target/release/wormesh) and returns its standard output."""
    candidates = [os.environ.get("WORMESH_BIN"), ROOT / "target/debug/wormesh",
                  ROOT / "target/release/wormesh"]
    binary = next((str(c) for c in candidates if c and os.path.isfile(c)), None)
    if binary is None:
        pytest.fail("no wormesh binary: build it (cargo build -p wormesh-cli) or set WORMESH_BIN")

    def run(*args: str, check: bool = True) -> subprocess.CompletedProcess:
        done = subprocess.run([binary, *args], capture_output=True, text=True)
        if check and done.returncode != 0:
            raise AssertionError(f"wormesh {' '.join(args)} failed: {done.stderr}")
        return done

    return run
