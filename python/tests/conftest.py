"""Shared fixtures of the bindings' tests: the repository root (tests name files relative to
it, as the Rust tests do) and the `kcacc` binary the Rust tests built (same dev profile)."""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
DATA = pathlib.Path(__file__).resolve().parent / "data"


@pytest.fixture(scope="session")
def root():
    return ROOT


@pytest.fixture(scope="session")
def kcacc():
    """`KCACC` if set, else target/debug/kcacc (built by `cargo test`/`cargo build`)."""
    path = os.environ.get("KCACC") or str(ROOT / "target" / "debug" / "kcacc")
    if not os.path.exists(path):
        pytest.fail(f"no kcacc binary at {path}: run `cargo build` first (or set KCACC)")

    def run(*args, check=True):
        p = subprocess.run([path, *map(str, args)], cwd=ROOT, capture_output=True, text=True,
                           env=dict(os.environ, NO_COLOR="1"))
        if check and p.returncode != 0:
            raise AssertionError(f"kcacc {' '.join(map(str, args))} exited {p.returncode}:\n{p.stderr}")
        return p

    return run


@pytest.fixture(autouse=True)
def _in_root(monkeypatch):
    # Paths in diagnostics are shown as given: run from the root like the CLI calls below.
    monkeypatch.chdir(ROOT)
