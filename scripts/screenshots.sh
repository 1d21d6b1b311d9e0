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
frames="$(mktemp -d)"
"$bin" render --trajectory tilt-circle --frames 81 --size 960x540 --out "$frames" \
    --gif screenshots/tilt-circle.gif --gif-width 480
rm -rf "$frames"
