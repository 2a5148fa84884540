"""Shared fixtures: the repository, and the `rainbough` command the tests
hold the Python package to.

The command is `$RAINBOUGH_CLI` if set, else the release build in the
repository's `target/release/rainbough`; if neither exists and cargo is on
the PATH, it is built (`cargo build --release`). Without any of these the
tests that need it fail, saying so: they are never skipped.
"""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def repo():
    return REPO


@pytest.fixture(scope="session")
def cli():
    given = os.environ.get("RAINBOUGH_CLI")
    if given:
        path = Path(given)
        assert path.is_file(), f"RAINBOUGH_CLI={given} is not a file"
        return path
    path = REPO / "target" / "release" / "rainbough"
    if not path.is_file():
        cargo = shutil.which("cargo")
        assert cargo, (
            f"no rainbough command at {path} and no cargo to build it: "
            "run `cargo build --release` or set RAINBOUGH_CLI"
        )
        subprocess.run([cargo, "build", "--release"], cwd=REPO, check=True)
    return path
