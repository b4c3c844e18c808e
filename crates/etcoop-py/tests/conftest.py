"""Shared fixtures: the etcoop CLI binary (the parity reference) and a scratch directory.

The CLI is `$ETCOOP_CLI`, else `target/{debug,release}/etcoop` of the repository (built by
`cargo test --workspace`; tools/test-all.sh builds it). Outputs do not depend on the build
profile (no fast-math: debug and release give the same bits).
"""
from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[3]


def _cli() -> Path:
    env = os.environ.get("ETCOOP_CLI")
    if env:
        return Path(env)
    for profile in ("debug", "release"):
        p = REPO / "target" / profile / "etcoop"
        if p.exists():
            return p
    pytest.exit("no etcoop CLI: run `cargo build -p etcoop` or set ETCOOP_CLI", returncode=2)


@pytest.fixture(scope="session")
def cli() -> Path:
    return _cli()


def run_cli(cli: Path, *args: str, check: bool = True) -> subprocess.CompletedProcess:
    p = subprocess.run([str(cli), *args], capture_output=True, text=True)
    if check and p.returncode not in (0, 3):
        raise AssertionError(f"etcoop {' '.join(args)} failed ({p.returncode}): {p.stderr}")
    return p


def read_trace(path: Path) -> dict:
    """trace.csv as {column: array} (the CLI prints shortest round-trip numbers)."""
    lines = path.read_text().splitlines()
    names = lines[0].split(",")
    data = np.array([[float(x) for x in line.split(",")] for line in lines[1:]])
    data = data.reshape(len(lines) - 1, len(names))
    return {n: data[:, i] for i, n in enumerate(names)}


def read_summary(path: Path) -> dict:
    return json.loads(path.read_text())


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO


def n_evaluations(name: str) -> int:
    """Trigger evaluations of a full run of a built-in: duration / sample_time (read from the
    scenario, since the built-ins' parameters may change)."""
    import etcoop

    sc = etcoop.load(name)
    return round(sc["duration"] / sc["sample_time"])
