"""mypy accepts the examples against the package's typed stubs (numpy's ArrayLike for array
arguments, NDArray[float64] for what the module returns)."""
from __future__ import annotations

import subprocess
import sys

import pytest


def test_mypy_on_the_examples_is_clean(repo):
    pytest.importorskip("mypy")
    p = subprocess.run(
        [sys.executable, "-m", "mypy", "--no-incremental", "--cache-dir", "/dev/null",
         "--ignore-missing-imports", str(repo / "examples" / "python")],
        capture_output=True, text=True, timeout=600,
    )
    assert p.returncode == 0, p.stdout + p.stderr
    assert "Success: no issues found" in p.stdout
