"""Build settings: crates/etcoop-py is its own Cargo workspace, and .ci/run checks it with the
repository's target directory; its profiles must equal the repository's, or every dependency
is compiled twice (a difference in `debug` alone cost 9 minutes of CI)."""
from __future__ import annotations

import pytest

tomllib = pytest.importorskip("tomllib")  # Python >= 3.11


def test_profiles_equal_the_repository_workspace(repo):
    ws = tomllib.loads((repo / "Cargo.toml").read_text())["profile"]
    py = tomllib.loads((repo / "crates" / "etcoop-py" / "Cargo.toml").read_text())["profile"]
    for name in ("dev", "release"):
        assert py.get(name) == ws.get(name), name
