"""Every ```python block of docs/python.md runs as written, in order, in one namespace (a
block may use what an earlier one defined), in a scratch directory: the page cannot rot."""
from __future__ import annotations

import re

import pytest

FENCE = re.compile(r"^```(\w*)\n(.*?)^```", re.S | re.M)


def python_blocks(text: str):
    return [body for lang, body in FENCE.findall(text) if lang == "python"]


def test_the_page_has_python_blocks(repo):
    blocks = python_blocks((repo / "docs" / "python.md").read_text())
    assert len(blocks) >= 6
    # The sweep snippet starts its own cluster: it must not wait for a scheduler that is not
    # there (the remote form is a comment, with a timeout).
    sweep = next(b for b in blocks if "etcoop.sweep(" in b)
    assert "LocalCluster(" in sweep
    for line in sweep.splitlines():
        if "tcp://" in line:
            assert line.lstrip().startswith("#") and "timeout=" in line, line


def test_every_python_block_runs(repo, tmp_path, monkeypatch):
    pytest.importorskip("pandas")
    pytest.importorskip("distributed")
    monkeypatch.chdir(tmp_path)
    namespace: dict = {"__name__": "__docs__"}
    for i, block in enumerate(python_blocks((repo / "docs" / "python.md").read_text())):
        try:
            exec(compile(block, f"docs/python.md block {i + 1}", "exec"), namespace)
        except Exception as e:  # say which block failed
            raise AssertionError(f"docs/python.md python block {i + 1} failed: {e!r}\n{block}")
    assert (tmp_path / "my.toml").is_file()
