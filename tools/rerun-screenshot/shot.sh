#!/usr/bin/env bash
# A screenshot of the rerun viewer (rerun 0.36.3, the native viewer of the PyPI wheel) showing the
# paper-3d replay, rendered in software on a machine with neither display nor GPU: docs/img/
# paper-3d-rerun.png. Not part of CI or tools/test-all.sh: run it by hand when the replay or the
# scenario changes, then look at the image before committing it.
#
#   tools/rerun-screenshot/shot.sh [OUT.png]        (default: docs/img/paper-3d-rerun.png)
#
# Needs (Debian 12 packages; as root: apt-get update && apt-get install -y ...):
#   xvfb                 the X server the viewer's window opens on (Xvfb)
#   mesa-vulkan-drivers  lavapipe, Mesa's software Vulkan driver (wgpu's adapter: llvmpipe, on the CPU)
#   libvulkan1           the Vulkan loader
#   optipng              (optional) shrinks the PNG losslessly
# plus the Rust toolchain (to build etcoop-replay), python3 with venv and PyPI: the script makes
# a virtualenv ($VENV, default /tmp/rerun-shot-venv) with rerun-sdk==0.36.3 (the `rerun` CLI,
# viewer included, and the blueprint API) and Pillow.
#
# Steps:
#   1. cargo run --release -p etcoop-replay -- paper-3d WORK/paper-3d.rrd
#   2. blueprint.py WORK/paper-3d.rrd WORK/paper-3d.rbl: the layout (whole scene; a close-up of
#      the bar's centre along +y; the tracking errors), cameras placed from the recording's
#      bounds, the time cursor following the data (so it stands at the end of the run), every
#      transmission shown.
#   3. Xvfb on a free display; `rerun WORK/paper-3d.rrd WORK/paper-3d.rbl --new --bind 127.0.0.1
#      --window-size 1200x800 --screenshot-to WORK/raw.png` with VK_ICD_FILENAMES on lavapipe.
#      The viewer draws the window at 2 pixels per point (2400x1600), saves it once the data is
#      in, and quits. rerun 0.36.3 then panics on the way out ("Failed to take store hub from
#      the Viewer", exit 102) after the screenshot is written: the script accepts that exit
#      only when the log says "Screenshot saved" and the file is there.
#   4. Pillow scales it to 1200 px wide (LANCZOS); optipng -o5 if present.
# The viewer's state and settings go to WORK (XDG_* variables), not to ~/.local/share/rerun;
# RERUN_ANALYTICS=0. Measured on the 2-core machine: about 20 s for step 3 (llvmpipe).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
out=${1:-$repo/docs/img/paper-3d-rerun.png}
venv=${VENV:-/tmp/rerun-shot-venv}
size=${WINDOW_SIZE:-1200x800}
icd=${VK_ICD_FILENAMES:-/usr/share/vulkan/icd.d/lvp_icd.x86_64.json}

for tool in Xvfb cargo python3; do
    command -v "$tool" >/dev/null || { echo "shot.sh: $tool not found (see the packages at the top of $0)" >&2; exit 2; }
done
test -f "$icd" || { echo "shot.sh: no Vulkan driver manifest $icd (apt-get install mesa-vulkan-drivers)" >&2; exit 2; }

work=$(mktemp -d)
xpid=
cleanup() {
    if [ -n "$xpid" ]; then kill "$xpid" 2>/dev/null || true; fi
    rm -rf "$work"
}
trap cleanup EXIT

if [ ! -x "$venv/bin/rerun" ]; then
    echo "== virtualenv $venv: rerun-sdk==0.36.3, pillow"
    python3 -m venv "$venv"
    "$venv/bin/pip" install -q rerun-sdk==0.36.3 pillow
fi
"$venv/bin/rerun" --version | grep -q '^rerun-cli 0\.36\.3 ' || {
    echo "shot.sh: $venv/bin/rerun is not rerun 0.36.3" >&2
    exit 2
}

echo "== recording (etcoop-replay paper-3d)"
(cd "$repo" && cargo run --release -q -p etcoop-replay -- paper-3d "$work/paper-3d.rrd")

echo "== blueprint"
"$venv/bin/python" "$here/blueprint.py" "$work/paper-3d.rrd" "$work/paper-3d.rbl"

echo "== Xvfb"
display=
for n in $(seq 90 130); do
    if [ ! -e "/tmp/.X$n-lock" ] && [ ! -e "/tmp/.X11-unix/X$n" ]; then display=$n; break; fi
done
test -n "$display" || { echo "shot.sh: no free X display in :90-:130" >&2; exit 1; }
Xvfb ":$display" -screen 0 2560x1600x24 -nolisten tcp >"$work/xvfb.log" 2>&1 &
xpid=$!
for _ in $(seq 50); do
    [ -e "/tmp/.X11-unix/X$display" ] && break
    sleep 0.1
done
[ -e "/tmp/.X11-unix/X$display" ] || { cat "$work/xvfb.log" >&2; echo "shot.sh: Xvfb did not start" >&2; exit 1; }

echo "== rerun viewer on :$display (software Vulkan: $icd)"
mkdir -m 700 "$work/run"
set +e
(
    cd "$work"
    env DISPLAY=":$display" VK_ICD_FILENAMES="$icd" WGPU_BACKEND=vulkan RERUN_ANALYTICS=0 \
        XDG_CONFIG_HOME="$work/config" XDG_DATA_HOME="$work/data" XDG_CACHE_HOME="$work/cache" \
        XDG_RUNTIME_DIR="$work/run" \
        timeout 600 "$venv/bin/rerun" paper-3d.rrd paper-3d.rbl --new --bind 127.0.0.1 \
        --renderer vulkan --window-size "$size" --screenshot-to "$work/raw.png"
) >"$work/viewer.log" 2>&1
rc=$?
set -e
if ! grep -q 'Screenshot saved' "$work/viewer.log" || [ ! -s "$work/raw.png" ]; then
    cat "$work/viewer.log" >&2
    echo "shot.sh: the viewer saved no screenshot (exit $rc)" >&2
    exit 1
fi
grep -o 'wgpu adapter backend: [^"]*"[^"]*"' "$work/viewer.log" || true
echo "viewer exit $rc (102: rerun 0.36.3's panic on quitting after --screenshot-to)"

echo "== $out"
"$venv/bin/python" - "$work/raw.png" "$out" <<'EOF'
import sys
from PIL import Image

raw, out = sys.argv[1], sys.argv[2]
im = Image.open(raw).convert("RGB")
w = 1200
im = im.resize((w, round(im.height * w / im.width)), Image.LANCZOS)
im.save(out, optimize=True)
print(f"{raw}: {Image.open(raw).size} -> {out}: {im.size}")
EOF
if command -v optipng >/dev/null; then optipng -quiet -o5 "$out"; fi
ls -l "$out"
