"""Shared fixtures: the `ema` binary the bindings are compared with."""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def ema_bin():
    """The command-line tool of the same checkout, built if it is not."""
    path = os.environ.get("EMA_BIN")
    if path:
        return pathlib.Path(path)
    subprocess.run(
        ["cargo", "build", "--release", "--locked", "-p", "ema-cli"],
        cwd=ROOT,
        check=True,
    )
    return ROOT / "target" / "release" / "ema"


@pytest.fixture(scope="session")
def root():
    return ROOT


def run_cli(ema_bin, *args, cwd=None, check=True):
    """Runs `ema ARGS`; returns the completed process."""
    p = subprocess.run(
        [str(ema_bin), *map(str, args)],
        cwd=cwd,
        capture_output=True,
        text=True,
    )
    if check and p.returncode != 0:
        raise AssertionError(f"ema {' '.join(map(str, args))} failed: {p.stderr}")
    return p


def cli_error(ema_bin, *args):
    """The message `ema ARGS` fails with (status 2), without `ema: error: `."""
    p = run_cli(ema_bin, *args, check=False)
    assert p.returncode == 2, (p.returncode, p.stderr)
    line = p.stderr.strip().splitlines()[-1]
    prefix = "ema: error: "
    assert line.startswith(prefix), line
    return line[len(prefix):]
