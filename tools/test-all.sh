#!/usr/bin/env bash
# Every test of the repository (the README's test command; .ci/run calls it):
#   1. cargo test --workspace   (the Rust crates; needs no Python)
#   2. the Python package crates/etcoop-py: `pip install ./crates/etcoop-py` (maturin, PEP 517)
#      in a fresh virtualenv, then its pytest suite (parity with the CLI built by step 1, custom
#      Python blocks, sweeps on rayon, a process pool, a 2-worker Dask LocalCluster and Ray,
#      the examples, every code block of docs/python.md, mypy on examples/python).
#   3. the 3-D replay checked by rerun's own CLI: target/debug/etcoop-replay writes paper-3d's
#      .rrd, `rerun rrd verify` (rerun-sdk==0.36.3 from PyPI, the CLI only: --no-deps) loads it.
# Needs the Rust toolchain, python3 (>= 3.9, with venv and pip) and PyPI. PYTHON=... picks the
# interpreter; the wheel is built in target/py (reused by the next run). ETCOOP_FREE_TEST_BUILD=1
# (set by .ci/run) deletes the test build after step 1 but for the two binaries steps 2-3 use.
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$PWD

echo "== cargo test --workspace"
cargo test --workspace

# `cargo test` built the CLI the Python parity tests compare with (target/debug/etcoop, for the
# CLI's integration tests); a separate `cargo build -p etcoop` would resolve features for one
# package only and rebuild every dependency (measured: 3 min 56 s on a clean clone).
test -x target/debug/etcoop || { echo "target/debug/etcoop was not built by cargo test" >&2; exit 1; }
test -x target/debug/etcoop-replay || { echo "target/debug/etcoop-replay was not built by cargo test" >&2; exit 1; }
du -sh target/debug | sed 's/^/disk: the test build, /'
if [ "${ETCOOP_FREE_TEST_BUILD:-0}" = 1 ]; then
    # CI (.ci/run) only: the Python half needs the two binaries, not the rest of the test build
    # (2.5 GB measured). The binaries are hard links (or copies) of files in target/debug/deps,
    # so they survive.
    find target/debug -mindepth 1 -maxdepth 1 ! -name etcoop ! -name etcoop-replay -exec rm -rf {} +
    rm -rf target/tmp
    du -sh target/debug | sed 's/^/disk: freed the test build but its two binaries, /'
fi

py=${PYTHON:-python3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "== fresh virtualenv ($("$py" --version)) + pip install ./crates/etcoop-py"
"$py" -m venv "$work/venv"
export CARGO_TARGET_DIR="$repo/target/py"
export PIP_DISABLE_PIP_VERSION_CHECK=1
start=$(date +%s)
"$work/venv/bin/pip" install --quiet ./crates/etcoop-py
echo "pip install ./crates/etcoop-py: $(( $(date +%s) - start )) s"
echo "== pip install pytest pandas dask[distributed] matplotlib tqdm mypy ray"
# mypy: tests/test_typing.py checks examples/python against the stubs (skipped without it);
# tqdm: test_notebook.py draws one real bar (the rest use a stand-in).
"$work/venv/bin/pip" install --quiet pytest pandas "dask[distributed]" matplotlib tqdm mypy
# etcoop.gym and LinearModel.to_control() (test_gym.py, test_linearize.py)
"$work/venv/bin/pip" install --quiet gymnasium control
# Ray has wheels for fewer Python versions: without it, its one test is reported as skipped.
"$work/venv/bin/pip" install --quiet ray || echo "ray is not installable here: test_ray is skipped"

echo "== pytest crates/etcoop-py/tests"
cd "$work"  # import the installed package, not the source tree
PYTHONDONTWRITEBYTECODE=1 ETCOOP_CLI="$repo/target/debug/etcoop" \
    "$work/venv/bin/python" -m pytest -p no:cacheprovider -q "$repo/crates/etcoop-py/tests"

echo "== the replay: etcoop-replay paper-3d, then rerun rrd verify (rerun-sdk==0.36.3, the viewer's CLI)"
start=$(date +%s)
"$repo/target/debug/etcoop-replay" paper-3d "$work/paper-3d.rrd"
"$work/venv/bin/pip" install --quiet --no-deps "rerun-sdk==0.36.3"
# A private config dir: analytics off, the user's rerun settings untouched.
export XDG_CONFIG_HOME="$work/rerun-config"
"$work/venv/bin/rerun" analytics disable >/dev/null 2>&1
"$work/venv/bin/rerun" --version
"$work/venv/bin/rerun" rrd verify "$work/paper-3d.rrd"
"$work/venv/bin/rerun" rrd print "$work/paper-3d.rrd" > "$work/rrd-print.txt"
for e in world/arm1 world/arm2 world/object world/desired_path world/events; do
    grep -q "$e" "$work/rrd-print.txt" || { echo "rerun rrd print: no entity $e" >&2; exit 1; }
done
echo "replay check: $(( $(date +%s) - start )) s"
