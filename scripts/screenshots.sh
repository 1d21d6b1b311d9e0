#!/usr/bin/env bash
# Regenerates the README's screenshots with prsviz itself (headless; lavapipe is enough).
# Usage: scripts/screenshots.sh
set -euo pipefail
cd "$(dirname "$0")/.."
export WGPU_BACKEND="${WGPU_BACKEND:-vulkan}"
if [ -z "${XDG_RUNTIME_DIR:-}" ] || [ ! -d "$XDG_RUNTIME_DIR" ]; then
    XDG_RUNTIME_DIR="$(mktemp -d)"
    chmod 700 "$XDG_RUNTIME_DIR"
    export XDG_RUNTIME_DIR
fi
cargo build --release --locked
bin=target/release/prsviz
# A still of a tilted pose, and the tilt-circle demo as a GIF (10 frames/s over its 8 s).
"$bin" render --alpha 10deg --beta=-6deg --z 0.09 --size 1280x720 --out screenshots/still.png
# Inclined rails: a still of paper-rails-75deg, and its ICI against z (no longer flat).
"$bin" render --preset paper-rails-75deg --alpha 8deg --beta 4deg --size 1280x720 \
    --out screenshots/still-rails-75deg.png
"$bin" plot ici-z --preset paper-rails-75deg --out screenshots/ici-z-rails-75deg.png
rm -f screenshots/ici-z-rails-75deg.csv
frames="$(mktemp -d)"
"$bin" render --trajectory tilt-circle --frames 81 --size 960x540 --out "$frames" \
    --gif screenshots/tilt-circle.gif --gif-width 480
rm -rf "$frames"
# The window, paused on tilt-circle at t = 0, under Xvfb (a fresh settings folder, so nothing
# persisted from earlier runs shows). Needs xvfb-run, xwd and ImageMagick (scripts/test.sh
# installs them).
settings="$(mktemp -d)"
XDG_DATA_HOME="$settings" xvfb-run -a -s "-screen 0 1280x800x24" bash -c '
    "$1" view --trajectory tilt-circle --exit-after 8 >/dev/null 2>&1 &
    sleep 6
    xwd -root -silent >"$2/screen.xwd"
    wait' _ "$bin" "$settings"
convert "xwd:$settings/screen.xwd" screenshots/window.png
rm -rf "$settings"
