"""Build settings: crates/etcoop-py is its own Cargo workspace, and .ci/run lints it in the
workspace's lint target directory (target/lint); its profiles must equal the repository's for
every crate it builds, or every dependency is compiled twice (a difference in `debug` alone cost 9 minutes of
CI). Per-package overrides of crates outside the package's dependency tree (the repository's
unoptimised rerun stack of crates/etcoop-replay) do not matter and are not copied."""
from __future__ import annotations

import copy

import pytest

tomllib = pytest.importorskip("tomllib")  # Python >= 3.11


def _profile(manifest, crates):
    """The manifest's profiles, with the per-package overrides reduced to `*` and `crates`."""
    prof = copy.deepcopy(tomllib.loads(manifest.read_text())["profile"])
    for p in prof.values():
        pkg = p.get("package")
        if pkg is not None:
            p["package"] = {k: v for k, v in pkg.items() if k == "*" or k in crates}
    return prof


def test_profiles_equal_the_repository_workspace(repo):
    lock = tomllib.loads((repo / "crates" / "etcoop-py" / "Cargo.lock").read_text())
    crates = {p["name"] for p in lock["package"]}
    assert "pyo3" in crates and "etcoop-sim" in crates
    ws = _profile(repo / "Cargo.toml", crates)
    py = _profile(repo / "crates" / "etcoop-py" / "Cargo.toml", crates)
    for name in ("dev", "release"):
        assert py.get(name) == ws.get(name), name

