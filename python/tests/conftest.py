"""Shared fixtures of the graspopt Python tests.

The tests compare the package with the command line. They find the CLI binary at
``$GRASPOPT_BIN`` when that is set, else at ``target/release/graspopt`` of the repository
(built by ``cargo build --release``, or by ``cargo test --release`` as ``.ci/run`` does).
A missing binary is an error, not a skip: build it first. The shipped scenarios are read
from the repository's ``scenarios/`` (this folder is ``python/tests/`` of the repository).
"""

import json
import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
SCENARIOS = sorted((REPO / "scenarios").glob("*.toml"))


def cli_path() -> pathlib.Path:
    given = os.environ.get("GRASPOPT_BIN")
    path = pathlib.Path(given) if given else REPO / "target" / "release" / "graspopt"
    if not path.is_file():
        pytest.fail(
            f"the graspopt CLI is not at {path}: run `cargo build --release` in {REPO} "
            "or set GRASPOPT_BIN to the binary"
        )
    return path


@pytest.fixture(scope="session")
def cli():
    """Runs the CLI; returns the CompletedProcess (text mode)."""
    path = cli_path()

    def run(*args, check=True):
        done = subprocess.run(
            [str(path), *map(str, args)], capture_output=True, text=True
        )
        if check and done.returncode != 0:
            raise AssertionError(
                f"graspopt {' '.join(map(str, args))} exited {done.returncode}: {done.stderr}"
            )
        return done

    return run


@pytest.fixture(scope="session")
def cli_json(cli):
    """``json.loads`` of ``graspopt analyze FILE --format json ARGS``."""

    def run(path, *args):
        return json.loads(cli("analyze", path, "--format", "json", *args).stdout)

    return run


def pytest_configure(config):
    if not SCENARIOS:
        raise pytest.UsageError(f"no scenarios under {REPO / 'scenarios'}")
