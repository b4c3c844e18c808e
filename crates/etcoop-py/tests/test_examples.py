"""The examples in examples/python run and produce what they say."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

from conftest import n_evaluations


def run_example(repo, name, *args, timeout=600):
    p = subprocess.run([sys.executable, str(repo / "examples" / "python" / name), *args],
                       capture_output=True, text=True, timeout=timeout)
    assert p.returncode == 0, p.stderr
    return p.stdout


def test_paper_figure(repo, tmp_path):
    out = run_example(repo, "paper_figure.py", "--out", str(tmp_path))
    rows = {r["run"]: r for r in json.loads((tmp_path / "case1.json").read_text())}
    # The event-triggered law sends fewer frames than the time-triggered ones (one per sample).
    n_tt = n_evaluations("paper")
    assert rows["TT-AB"]["transmissions"] == rows["TT-AUAB"]["transmissions"] == n_tt
    assert rows["proposed (ET)"]["transmissions"] < n_tt
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        assert "skipping the figure" in out
    else:
        assert (tmp_path / "case1_path.png").stat().st_size > 10_000


def test_custom_controller():
    from pathlib import Path

    out = run_example(Path(__file__).resolve().parents[3], "custom_controller.py")
    assert "threshold" in out and "time-triggered" in out


def test_distributed_sweep(repo):
    pytest.importorskip("distributed")
    out = run_example(repo, "distributed_sweep.py", "--seeds", "1", "--duration", "0.5")
    assert "records identical" in out
    assert "p = 0.7" in out
